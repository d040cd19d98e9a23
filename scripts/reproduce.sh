#!/usr/bin/env bash
# The main job: set-up, build, run every scenario in both modes into results/, regenerate
# figures/ (Figures 6, 7, 12, 13, 14) and the IPM/FIPM comparison table.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
fipm=target/release/fipm
rm -rf results
mkdir -p results
$fipm info > results/info.txt
$fipm info --json > results/info.json
$fipm bench > results/bench.txt
$fipm run stand --out results/stand --duration 10
$fipm phase-plane --out results/phase --mujoco > results/phase-report.txt
for mode in fipm ipm; do
  $fipm run walk --mode "$mode" --out "results/walk-$mode"
  $fipm run step --mode "$mode" --out "results/step-$mode" --duration 20
  $fipm run dumbbell --mode "$mode" --out "results/dumbbell-$mode"
  $fipm run push --mode "$mode" --out "results/push-fwd-$mode" --duration 8
  $fipm run push --mode "$mode" --out "results/push-back-$mode" --duration 8 --set push.force=-150
  $fipm run kick --mode "$mode" --out "results/kick-$mode" --duration 8
  for ground in snow stones; do
    $fipm run "$ground" --mode "$mode" --out "results/$ground-step-$mode" --duration 25 --profile profiles/onto-stones-then-step.csv
    $fipm run "$ground" --mode "$mode" --out "results/$ground-walk-$mode" --duration 22 --profile profiles/walk-0.3.csv
  done
done
# Gain comparison between IPM and FIPM (parallel; same bytes whatever the thread count).
$fipm sweep dumbbell --out results/sweep-placement-kp --param walk.placement_kp --values 0.05,0.1,0.2,0.3 > results/sweep-placement-kp.txt
$fipm sweep walk --out results/sweep-ankle-dt --param walk.ankle_dt --values 0.15,0.2,0.3,0.4 --modes fipm > results/sweep-ankle-dt.txt
python3 scripts/figures.py results figures
python3 scripts/compare.py results > results/comparison.md
cat results/comparison.md
