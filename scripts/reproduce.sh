#!/usr/bin/env bash
# The main job: set-up, build, run every scenario into results/, regenerate figures/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
fipm=target/release/fipm
mkdir -p results
$fipm info > results/info.txt
$fipm bench > results/bench.txt
$fipm run stand --out results/stand --duration 10
$fipm phase-plane --out results/phase > results/phase-report.txt
for mode in fipm ipm; do
  $fipm run walk --mode "$mode" --out "results/walk-$mode"
  $fipm run step --mode "$mode" --out "results/step-$mode" --duration 20
done
python3 scripts/figures.py results figures
python3 scripts/compare.py results > results/comparison.md
cat results/comparison.md
