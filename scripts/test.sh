#!/usr/bin/env bash
# The test command: set-up, then every test (release build: the physics tests simulate
# tens of seconds).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --test
# The documents: every generated block equals the file it is generated from, every cited
# file exists (scripts/docs.py).
/usr/bin/python3 scripts/docs.py --check
# The examples as binaries first: tests/examples.rs runs them.
cargo build --release --examples
# The controller's crate alone first (control/, `fipm-control`): it builds and passes its
# tests without MuJoCo (no mujoco-rs-sys, no bindgen, no build script; control/tests/alone.rs).
cargo test --release -p fipm-control --all-targets "$@"
cargo test --release -p fipm --all-targets "$@"
# The Python package (python/): built and installed into .venv/, then its tests (pytest),
# against the command just built (target/release/fipm). Skipped when cargo test is given a
# filter: the filter names Rust tests.
if [ $# -eq 0 ]; then
  scripts/python.sh
  .venv/bin/python -m pytest -q python/tests
fi
