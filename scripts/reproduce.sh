#!/usr/bin/env bash
# The main job, and the statistical studies.
#
#   scripts/reproduce.sh            every paper figure (6, 7, 11-15), the ablation, the sweeps
#                                   and the IPM/FIPM tables: runs into results/, redraws
#                                   figures/, rewrites tables/ and the generated blocks of the
#                                   documents (scripts/docs.py)
#   scripts/reproduce.sh --studies  the statistical studies (studies/*.toml): each mode tuned
#                                   on its own (rewrites studies/tuned-*.toml), push and dumbbell
#                                   envelopes, Monte Carlo, at the default and the tuned gains;
#                                   Figures 16-18 and tables/studies.md. Says first, for each
#                                   study, whether it resumes, is complete, is new, or starts
#                                   over (another build of fipm or another version of its file
#                                   made its folder: `fipm study run --restart` empties it of
#                                   what the study wrote); then resumes where it stopped.
#
# Both leave the working tree as they found it when nothing changed (same inputs, same
# bytes). results/ is fipm's scratch (ignored by git): each fipm command replaces only its
# own outputs there, so files you add to results/ stay. A line per step says which step,
# how far, and an estimate of the time left.
set -euo pipefail
cd "$(dirname "$0")/.."

what=main
case "${1:-}" in
  "") ;;
  --studies) what=studies ;;
  *)
    echo "usage: $0 [--studies]" >&2
    exit 2
    ;;
esac

scripts/setup.sh
if [ ! -x target/release/fipm ]; then
  echo "reproduce: building fipm (the first build takes about 2 minutes on 2 cores)" >&2
fi
cargo build --release
fipm=target/release/fipm
py=/usr/bin/python3 # Debian's python3 and python3-matplotlib (scripts/setup.sh)
mkdir -p results tables

# Progress: each step's weight is its time in seconds on a 2-core machine; the estimate of
# the time left scales the remaining weights by how fast the done ones went here.
start=$(date +%s)
done_weight=0
total_weight=0
steps=()
weights=()
plan() { weights+=("$1"); steps+=("$2"); total_weight=$((total_weight + $1)); }
k=0
step() {
  local weight=$1 label=$2
  shift 2
  k=$((k + 1))
  local now elapsed left
  now=$(date +%s)
  elapsed=$((now - start))
  if [ "$done_weight" -gt 0 ]; then
    left=$(((total_weight - done_weight) * elapsed / done_weight))
    left="about $((left / 60)) min $((left % 60)) s left"
  else
    left="about $((total_weight / 60)) min left on a 2-core machine"
  fi
  printf 'reproduce: [%d/%d] %s (%d min %02d s in; %s)\n' "$k" "${#steps[@]}" "$label" \
    $((elapsed / 60)) $((elapsed % 60)) "$left" >&2
  "$@"
  done_weight=$((done_weight + weight))
}

# to FILE COMMAND...: COMMAND's stdout into FILE, whole, never through a link.
. scripts/outfile.sh

# The walking controllers every comparison runs: the paper's two modes and the capture-point
# baseline (control/src/controller/capture.rs).
MODES=(fipm ipm capture-point)

main_job() {
  plan 2 "model info and Figure 11's workspace"
  plan 3 "Figure 7 on the reduced model and on the whole robot"
  for mode in "${MODES[@]}"; do
    plan 40 "the scenarios, $mode, default laws"
    plan 35 "Figures 12, 14 and 15 on the paper's controller, $mode"
    plan 15 "each mode at its own tuned gains, $mode"
  done
  plan 15 "Figure 13's frames"
  plan 160 "the ablation"
  plan 60 "the gain sweeps"
  plan 30 "Figure 7 (b) against Figure 12 as the toe shortens: the laws alone and the robot"
  plan 140 "the paper preset's targets a little way off it"
  plan 10 "comparisons, figures and tables"

  step 2 "${steps[0]}" info_and_workspace
  step 3 "${steps[1]}" figure7
  local i=2
  for mode in "${MODES[@]}"; do
    step 40 "${steps[$i]}" scenarios "$mode"
    step 35 "${steps[$((i + 1))]}" paper_scenarios "$mode"
    step 15 "${steps[$((i + 2))]}" tuned_scenarios "$mode"
    i=$((i + 3))
  done
  step 15 "${steps[$i]}" "$fipm" render results/dumbbell-fipm --out results/dumbbell-fipm-stills \
    --stills 1.5:3.5:8 --width 400 --height 480
  step 160 "${steps[$((i + 1))]}" ablation
  step 60 "${steps[$((i + 2))]}" sweeps
  step 30 "${steps[$((i + 3))]}" laws_and_robot
  step 140 "${steps[$((i + 4))]}" near_preset
  step 10 "${steps[$((i + 5))]}" main_tables
}

info_and_workspace() {
  to results/info.txt $fipm info
  to results/info.json $fipm info --json
  to results/workspace.txt $fipm workspace --out results/workspace
}

# Figure 7 on the paper's laws (the reduced model, each mode at its own [walk] values), and
# on our defaults with the whole robot in MuJoCo beside it.
figure7() {
  to results/phase-report.txt $fipm phase-plane --preset paper --out results/phase
  to results/phase-default-report.txt $fipm phase-plane --out results/phase-default --mujoco
}

# What each departure from the paper buys, and each reading.
ablation() {
  to results/ablation.txt $fipm ablation --out results/ablation
}

# Gain comparison between IPM and FIPM (parallel; same bytes whatever the thread count).
sweeps() {
  to results/sweep-placement-kp.txt $fipm sweep dumbbell --out results/sweep-placement-kp \
    --param walk.placement_kp --values 0.05,0.1,0.2,0.3
  to results/sweep-ankle-dt.txt $fipm sweep walk --out results/sweep-ankle-dt \
    --param walk.ankle_dt --values 0.15,0.2,0.3,0.4 --modes fipm
}

# Figure 7 (b) against Figure 12 on the paper's controller as the sole's toe shortens: the
# laws alone (the reduced model, which walks Figure 12's session beside Figure 7's pushes),
# the whole robot, and the robot with the position_feedback departure alone on, at our
# default position gain (issue 38: where the two figures conflict, which side the cause is).
laws_and_robot() {
  local toes=0.5,0.6,0.65,0.7,0.8,0.9,1.0 t gain
  local out=results/laws-vs-robot
  mkdir -p "$out"
  for t in ${toes//,/ }; do
    $fipm run reduced --preset paper --set "robot.toe_scale=$t" --out "$out/reduced-$t" > /dev/null
  done
  gain=$($fipm config --toml | awk '/^\[/{w = ($0 == "[walk]")} w && $1 == "position_gain" {print $3}')
  to "$out/robot.txt" $fipm sweep walk --preset paper --modes fipm --param robot.toe_scale \
    --values "$toes" --out "$out/robot"
  to "$out/robot-position.txt" $fipm sweep walk --preset paper --modes fipm \
    --set "walk.position_gain=$gain" --param robot.toe_scale --values "$toes" \
    --out "$out/robot-position"
}

# The joint fit's objective at the shipped preset and 31 points about it, each fitted value
# within 1 % of its fitted range (scripts/fit_near.py): does a target the preset meets stay
# met a little way off it? docs/replication.md's "near the preset" column.
near_preset() {
  to results/near-preset.toml $py scripts/fit_near.py studies/fit-paper-all.toml \
    --at studies/fitted-paper.toml
  scripts/study_run.sh "$fipm" results/near-preset.toml results/near-preset > /dev/null
}

scenarios() {
  local mode=$1
  $fipm run walk --mode "$mode" --out "results/walk-$mode"
  # Figure 12's targets on a profile no fit saw (docs/replication.md).
  $fipm run walk --mode "$mode" --out "results/walk-unseen-$mode" --duration 14 \
    --profile profiles/fast-0.5.csv
  $fipm run step --mode "$mode" --out "results/step-$mode" --duration 20
  # 20 s: Figure 14 (a)'s return is read to the end of a 20 s run (docs/replication.md).
  $fipm run dumbbell --mode "$mode" --out "results/dumbbell-$mode" --duration 20
  $fipm run push --mode "$mode" --out "results/push-fwd-$mode" --duration 8
  $fipm run push --mode "$mode" --out "results/push-back-$mode" --duration 8 --set push.force=-150
  $fipm run kick --mode "$mode" --out "results/kick-$mode" --duration 8
  for ground in snow stones; do
    $fipm run "$ground" --mode "$mode" --out "results/$ground-step-$mode" --duration 25 \
      --profile profiles/onto-stones-then-step.csv
    $fipm run "$ground" --mode "$mode" --out "results/$ground-walk-$mode" --duration 22 \
      --profile profiles/walk-0.3.csv
  done
}

# Figures 12 and 14 on the paper's controller (--preset paper: every departure off, every
# reading on), beside ours; and, for the FIPM (the paper's robot), Figure 15's disturbances.
# The capture point under the preset walks on the same shared settings (pendulum point,
# swing, timing) with its own laws.
paper_scenarios() {
  local mode=$1
  local paper=(--mode "$mode" --preset paper)
  $fipm run walk "${paper[@]}" --out "results/paper-walk-$mode"
  $fipm run walk "${paper[@]}" --out "results/paper-walk-unseen-$mode" --duration 14 \
    --profile profiles/fast-0.5.csv
  $fipm run step "${paper[@]}" --out "results/paper-step-$mode" --duration 20
  $fipm run dumbbell "${paper[@]}" --out "results/paper-dumbbell-$mode" --duration 20
  if [ "$mode" = fipm ]; then
    $fipm run push "${paper[@]}" --out "results/paper-push-fwd-$mode" --duration 8
    $fipm run push "${paper[@]}" --out "results/paper-push-back-$mode" --duration 8 \
      --set push.force=-150
    $fipm run kick "${paper[@]}" --out "results/paper-kick-$mode" --duration 8
    for ground in snow stones; do
      $fipm run "$ground" "${paper[@]}" --out "results/paper-$ground-walk-$mode" --duration 22 \
        --profile profiles/walk-0.3.csv
    done
  fi
}

# Each mode at the gains its tuning study shipped (studies/tuned-MODE.toml, rewritten by
# --studies).
tuned_scenarios() {
  local mode=$1
  local tuned=(--mode "$mode" --config "studies/tuned-$mode.toml")
  $fipm run walk "${tuned[@]}" --out "results/tuned-walk-$mode"
  $fipm run step "${tuned[@]}" --out "results/tuned-step-$mode" --duration 20
  $fipm run dumbbell "${tuned[@]}" --out "results/tuned-dumbbell-$mode" --duration 20
  $fipm run push "${tuned[@]}" --out "results/tuned-push-fwd-$mode" --duration 8
}

# The runs side by side (fipm compare: metrics.md, and the overlay drawn by
# scripts/plot_compare.py); Figures 6, 7, 11-15 by scripts/figures.py; the tables the
# documents show, in tables/.
main_tables() {
  $fipm compare results/walk-fipm results/walk-ipm results/walk-capture-point \
    results/tuned-walk-fipm results/tuned-walk-ipm results/tuned-walk-capture-point \
    --out results/compare-walk > /dev/null
  $fipm compare results/paper-walk-fipm results/paper-walk-ipm results/paper-walk-capture-point \
    --out results/compare-paper-walk > /dev/null
  $fipm compare results/dumbbell-fipm results/dumbbell-ipm results/dumbbell-capture-point \
    --out results/compare-dumbbell > /dev/null
  $fipm compare results/paper-dumbbell-fipm results/paper-dumbbell-ipm \
    results/paper-dumbbell-capture-point --out results/compare-paper-dumbbell > /dev/null
  for c in walk paper-walk dumbbell paper-dumbbell; do
    $py scripts/plot_compare.py "results/compare-$c"
  done
  $py scripts/figures.py results figures
  to tables/comparison.md $py scripts/compare.py results
  to tables/tuned.md $py scripts/tuned.py results
  to tables/replication.md $py scripts/replication.py results
  to tables/laws-vs-robot.md $py scripts/laws_vs_robot.py results/laws-vs-robot
  to tables/config.txt $fipm config
  to tables/ablation.md cat results/ablation/ablation.md
  for f in phase-report phase-default-report workspace sweep-placement-kp sweep-ankle-dt; do
    to "tables/$f.txt" cat "results/$f.txt"
  done
  for c in walk paper-walk dumbbell paper-dumbbell; do
    to "tables/compare-$c.md" cat "results/compare-$c/metrics.md"
  done
  $py scripts/docs.py
}

studies_job() {
  local tuning=(tune-ipm tune-fipm tune-capture-point)
  local envelopes=(envelope-push-forward envelope-push-backward envelope-dumbbell montecarlo-walk)
  for s in "${tuning[@]}"; do plan 300 "study $s"; done
  for s in "${envelopes[@]}"; do plan 500 "study $s"; done
  for s in "${envelopes[@]}"; do plan 500 "study $s-tuned"; done
  plan 400 "the Figure 7 (b) / Figure 12 trade-off (scripts/fit_front.sh)"
  plan 1700 "every target in one objective, three starts (scripts/fit_all.sh)"
  plan 10 "Figures 16-18 and tables/studies.md"
  studies_status
  local i=0
  for s in "${tuning[@]}"; do
    step 300 "${steps[$i]}" scripts/study_run.sh "$fipm" "studies/$s.toml" "results/studies/$s"
    i=$((i + 1))
  done
  for mode in ipm fipm capture-point; do
    to "studies/tuned-$mode.toml" cat "results/studies/tune-$mode/tuned-$mode.toml"
    # The unpushed gait at the gains just written, which the tuned push envelopes' phases
    # are read from (scripts/studies.py): the main job's run was made at the old file's.
    $fipm run step --mode "$mode" --config "studies/tuned-$mode.toml" \
      --out "results/tuned-step-$mode" --duration 20 > /dev/null
  done
  for s in "${envelopes[@]}"; do
    step 500 "${steps[$i]}" scripts/study_run.sh "$fipm" "studies/$s.toml" "results/studies/$s"
    i=$((i + 1))
  done
  for s in "${envelopes[@]}"; do
    step 500 "${steps[$i]}" scripts/study_run.sh "$fipm" "studies/$s-tuned.toml" \
      "results/studies/$s-tuned"
    i=$((i + 1))
  done
  step 400 "${steps[$i]}" scripts/fit_front.sh "$fipm"
  i=$((i + 1))
  step 1700 "${steps[$i]}" scripts/fit_all.sh "$fipm"
  i=$((i + 1))
  step 10 "${steps[$i]}" studies_tables
}

# Before anything runs: what each study's folder holds against this build and its file
# (`fipm study status`), so a rebuild's start-overs are said up front. The tuned envelopes
# read studies/tuned-*.toml, which the tuning rewrites: checked again when they run. The
# fit scripts' studies (results/fit-front, results/fit-all) are said as each starts.
# (Bash's scoping: it reads studies_job's tuning and envelopes.)
studies_status() {
  local s
  for s in "${tuning[@]}" "${envelopes[@]}" "${envelopes[@]/%/-tuned}"; do
    printf 'reproduce: study %s: %s\n' "$s" \
      "$($fipm study status "studies/$s.toml" --out "results/studies/$s")" >&2
  done
  printf 'reproduce: study fit-ipm-figure7: %s\n' \
    "$($fipm study status studies/fit-ipm-figure7.toml --out results/fit-all/ipm-figure7)" >&2
  local seed
  for seed in 1 2 3; do
    to "results/.fit-paper-all-$seed.toml" sed "s/^seed = .*/seed = $seed/" studies/fit-paper-all.toml
    printf 'reproduce: study fit-paper-all seed %s: %s\n' "$seed" \
      "$($fipm study status "results/.fit-paper-all-$seed.toml" --out "results/fit-all/seed-$seed")" >&2
    rm -f "results/.fit-paper-all-$seed.toml"
  done
}

studies_tables() {
  to tables/studies.md $py scripts/studies.py results figures
  $py scripts/docs.py
}

case $what in
  main) main_job ;;
  studies) studies_job ;;
esac
elapsed=$(($(date +%s) - start))
echo "reproduce: done in $((elapsed / 60)) min $((elapsed % 60)) s" >&2
