#!/usr/bin/env bash
# Installs what fipm needs on Debian bookworm: MuJoCo 2.2.2 (libmujoco-dev, and
# libmujoco-samples for mujoco-testxml), libclang for bindgen, matplotlib for the figures.
# Idempotent: silent and quick when everything is already there.
set -euo pipefail

packages=(libmujoco-dev libmujoco-samples libclang-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  echo "setup: installing ${missing[*]}" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
fi

if ! python3 -c "import matplotlib" 2>/dev/null; then
  echo "setup: installing matplotlib" >&2
  python3 -m pip install --quiet --disable-pip-version-check --root-user-action=ignore "matplotlib>=3.7,<4"
fi
