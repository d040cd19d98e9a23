#!/usr/bin/env bash
# Measures what depends on the machine, and writes it where the documents read it:
#   tables/timing.md  the wall time of the two set-up commands (scripts/test.sh and
#                     scripts/reproduce.sh) from a fresh clone of this checkout's HEAD
#   tables/bench.txt  `fipm bench`: the co-simulation's speed against bare mj_step
#   python/bench-tick.txt  what a controller's tick costs in Python beyond Rust
#                     (scripts/bench_python.py, on the package scripts/python.sh installs)
# then rewrites the documents' generated blocks (scripts/docs.py). Not part of the main job:
# its numbers differ from machine to machine and run to run, so the main job leaves them be.
#   usage: scripts/measure.sh [--bench-only]
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/outfile.sh
here=$(pwd)
mkdir -p tables

if [ "${1:-}" != "--bench-only" ]; then
  clone=$(mktemp -d "${TMPDIR:-/tmp}/fipm-measure.XXXXXX")
  trap 'rm -rf "$clone"' EXIT
  git clone -q "$here" "$clone/fipm"
  measured=$(cd "$clone/fipm" && git rev-parse --short HEAD)
  seconds() {
    local t0 t1
    t0=$(date +%s)
    (cd "$clone/fipm" && "$@" > "$clone/log.txt" 2>&1) || {
      echo "measure: $* failed; its output:" >&2
      tail -20 "$clone/log.txt" >&2
      exit 1
    }
    t1=$(date +%s)
    echo $((t1 - t0))
  }
  fmt() { printf '%d min %02d s' $(($1 / 60)) $(($1 % 60)); }
  test_s=$(seconds scripts/test.sh)
  main_s=$(seconds scripts/reproduce.sh)
  # Same inputs, same bytes: the main job rewrote figures/, tables/ and the documents'
  # blocks with what the clone already carried.
  dirty=$(cd "$clone/fipm" && git status --porcelain --untracked-files=no | wc -l)
  cpu=$(lscpu | sed -n 's/^Model name: *//p' | head -1)
  timing() {
    echo "| command (fresh clone of $measured) | wall time |"
    echo "|---|---|"
    echo "| \`scripts/test.sh\` (set-up, build, every test) | $(fmt "$test_s") |"
    echo "| \`scripts/reproduce.sh\` (the main job, once built) | $(fmt "$main_s") |"
    echo
    echo "Measured by \`scripts/measure.sh\` on $(nproc) cores ($cpu), Debian's packages already installed."
    echo "Files the main job changed in the clone's tracked tree: $dirty."
  }
  to tables/timing.md timing
fi

cargo build --release -q
to tables/bench.txt target/release/fipm bench
scripts/python.sh
to python/bench-tick.txt .venv/bin/python scripts/bench_python.py
/usr/bin/python3 scripts/docs.py
