#!/usr/bin/env bash
# Installs what fipm needs on Debian bookworm, all from Debian's own packages:
#   libmujoco-dev, libmujoco-samples  MuJoCo 2.2.2 (and mujoco-testxml, mujoco-simulate)
#   libclang-dev                      bindgen's libclang
#   python3-matplotlib                the figures, run by Debian's /usr/bin/python3 (not pip:
#                                     Debian's python3 refuses pip installs, PEP 668)
#   python3-pandas                    reading the CSV outputs as the docs show (docs/outputs.md)
#   ffmpeg, libegl1, libegl-mesa0     `fipm render`: headless EGL (Mesa) and the encoder
# with --python (scripts/python.sh, the Python package) also:
#   python3-venv, python3-numpy       the package's venv (.venv/) of /usr/bin/python3 and its arrays
#   python3-pytest                    the package's tests (python/tests/)
# and with --test (scripts/test.sh) also what only the tests need, the Python package's too:
#   slurm-wlm, munge                  tests/slurm.rs runs a study on a one-node Slurm
# Idempotent: when everything is there, it says so in one line and installs nothing. Needs
# root for apt-get: run as root, or with password-less sudo; it never asks for a password, it
# says what to run instead.
set -euo pipefail

packages=(libmujoco-dev libmujoco-samples libclang-dev python3-matplotlib python3-pandas ffmpeg libegl1 libegl-mesa0)
needs="fipm needs"
case "${1:-}" in
  --test)
    packages+=(python3-venv python3-numpy python3-pytest slurm-wlm munge)
    needs="fipm and its tests need"
    ;;
  --python)
    packages+=(python3-venv python3-numpy python3-pytest)
    needs="fipm and its Python package need"
    ;;
esac
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    if sudo -n true 2>/dev/null; then
      sudo=(sudo -n)
    else
      echo "setup: missing Debian packages: ${missing[*]}" >&2
      echo "setup: install them as root: apt-get update && apt-get install -y ${missing[*]}" >&2
      exit 1
    fi
  fi
  echo "setup: installing Debian packages: ${missing[*]}" >&2
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq "${missing[@]}" >/dev/null
else
  # Silence would leave a first-time user wondering whether it ran at all.
  echo "setup: every Debian package $needs is installed" >&2
fi
