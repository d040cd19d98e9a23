#!/usr/bin/env bash
# The main job: set-up, build, run every scenario in both modes into results/, film the
# dumbbell run, run the shipped studies, regenerate figures/ (Figures 6, 7, 12-18), the
# IPM/FIPM table and the studies' tables (results/comparison.md, results/studies.md).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
if [ ! -x target/release/fipm ]; then
  echo "reproduce: building fipm (the first build takes about 2 minutes on 2 cores)" >&2
fi
cargo build --release
fipm=target/release/fipm
rm -rf results
mkdir -p results
$fipm info > results/info.txt
$fipm info --json > results/info.json
$fipm bench > results/bench.txt
$fipm run stand --out results/stand --duration 10
# Figure 11 from the model's joint limits.
$fipm workspace --out results/workspace > results/workspace.txt
# Figure 7 on the paper's laws (the reduced model runs the walking controller's [walk] keys),
# and on our defaults with the whole robot in MuJoCo beside it.
$fipm phase-plane --preset paper --out results/phase > results/phase-report.txt
$fipm phase-plane --out results/phase-default --mujoco > results/phase-default-report.txt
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
# Figures 12 and 14 on the paper's controller (--preset paper: every departure off, every
# reading on), beside ours above.
for mode in fipm ipm; do
  $fipm run walk --mode "$mode" --preset paper --out "results/paper-walk-$mode"
  $fipm run step --mode "$mode" --preset paper --out "results/paper-step-$mode" --duration 20
  $fipm run dumbbell --mode "$mode" --preset paper --out "results/paper-dumbbell-$mode"
done
# Watching the robot: the dumbbell run of each mode as a video, and Figure 13's time-lapse
# frames (the 2 s after the release at dumbbell.release_time = 1.5 s).
for mode in fipm ipm; do
  $fipm render "results/dumbbell-$mode" --out "results/dumbbell-$mode.mp4"
done
$fipm render results/dumbbell-fipm --out results/dumbbell-fipm-stills --stills 1.5:3.5:8 --width 400 --height 480
# What each departure from the paper buys (README, "Departures from the paper").
$fipm ablation --out results/ablation
cp results/ablation/ablation.md results/ablation.md
# Gain comparison between IPM and FIPM (parallel; same bytes whatever the thread count).
$fipm sweep dumbbell --out results/sweep-placement-kp --param walk.placement_kp --values 0.05,0.1,0.2,0.3 > results/sweep-placement-kp.txt
$fipm sweep walk --out results/sweep-ankle-dt --param walk.ankle_dt --values 0.15,0.2,0.3,0.4 --modes fipm > results/sweep-ankle-dt.txt
# Studies (studies/*.toml, README "Studies"): each mode tuned on its own, the push and
# dumbbell envelopes, Monte Carlo robustness. The tuned gains are shipped as config files.
for s in tune-ipm tune-fipm envelope-push-forward envelope-push-backward envelope-dumbbell montecarlo-walk; do
  $fipm study run "studies/$s.toml" --out "results/studies/$s"
done
for mode in ipm fipm; do
  cp "results/studies/tune-$mode/tuned-$mode.toml" "studies/tuned-$mode.toml"
  tuned=(--mode "$mode" --config "studies/tuned-$mode.toml")
  $fipm run walk "${tuned[@]}" --out "results/tuned-walk-$mode"
  $fipm run step "${tuned[@]}" --out "results/tuned-step-$mode" --duration 20
  $fipm run dumbbell "${tuned[@]}" --out "results/tuned-dumbbell-$mode"
  $fipm run push "${tuned[@]}" --out "results/tuned-push-fwd-$mode" --duration 8
done
# Figures 12 and 14's runs side by side (fipm compare: metrics.md, and the overlay drawn by
# scripts/plot_compare.py as results/compare-*/compare.png); scripts/figures.py draws
# Figures 12 and 14 from these folders.
$fipm compare results/walk-fipm results/walk-ipm results/tuned-walk-fipm results/tuned-walk-ipm --out results/compare-walk > /dev/null
$fipm compare results/paper-walk-fipm results/paper-walk-ipm --out results/compare-paper-walk > /dev/null
$fipm compare results/dumbbell-fipm results/dumbbell-ipm --out results/compare-dumbbell > /dev/null
$fipm compare results/paper-dumbbell-fipm results/paper-dumbbell-ipm --out results/compare-paper-dumbbell > /dev/null
for c in walk paper-walk dumbbell paper-dumbbell; do
  /usr/bin/python3 scripts/plot_compare.py "results/compare-$c"
done
# The envelopes and the Monte Carlo again, each mode at its own tuned gains.
for s in envelope-push-forward envelope-push-backward envelope-dumbbell montecarlo-walk; do
  $fipm study run "studies/$s-tuned.toml" --out "results/studies/$s-tuned"
done
# Debian's python3 and python3-matplotlib (scripts/setup.sh), whatever python3 is on PATH.
/usr/bin/python3 scripts/figures.py results figures
/usr/bin/python3 scripts/studies.py results figures > results/studies.md
/usr/bin/python3 scripts/compare.py results > results/comparison.md
cat results/comparison.md results/studies.md
