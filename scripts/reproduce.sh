#!/usr/bin/env bash
# The main job: set-up, build, run every scenario into results/, regenerate figures/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
fipm=target/release/fipm
mkdir -p results
$fipm info > results/info.txt
$fipm run stand --out results/stand --duration 10
echo "reproduce: results in results/"
