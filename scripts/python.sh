#!/usr/bin/env bash
# The Python package: builds the extension module (python/, PyO3) with maturin and installs
# the package `fipm` into .venv/, a venv of Debian's /usr/bin/python3 that sees Debian's
# numpy, pandas and matplotlib (--system-site-packages). Run it after scripts/setup.sh;
# run it again after any change to the Rust code. Then: .venv/bin/python -c "import fipm".
#   usage: scripts/python.sh
set -euo pipefail
cd "$(dirname "$0")/.."
py=/usr/bin/python3 # Debian's: its numpy, pandas and matplotlib (scripts/setup.sh --python)
scripts/setup.sh --python
for m in venv numpy; do
  if ! "$py" -c "import $m" 2>/dev/null; then
    echo "python: $py has no $m: run scripts/setup.sh --python (Debian's python3-venv, python3-numpy)" >&2
    exit 1
  fi
done
if [ ! -x .venv/bin/python ]; then
  "$py" -m venv --system-site-packages .venv
fi
# maturin from PyPI, into the venv only (>= 1.9.4: it tells pyo3 it builds an extension).
if ! .venv/bin/python -c "import maturin" 2>/dev/null; then
  .venv/bin/python -m pip install -q "maturin>=1.9.4,<2"
fi
rm -rf target/wheels
# The workspace's target/ and Cargo.lock. The wheel links Debian's libmujoco where it is (a
# plain linux wheel for this machine, no copies of the system libraries: --auditwheel skip).
.venv/bin/maturin build --release -q --compatibility linux --auditwheel skip -i .venv/bin/python -m python/Cargo.toml -o target/wheels
.venv/bin/python -m pip install -q --force-reinstall --no-deps target/wheels/fipm-*.whl
echo "python: installed fipm into .venv ($(.venv/bin/python -c 'import fipm; print(fipm.__version__)'))" >&2
