#!/usr/bin/env bash
# The trade-off between Figure 7 (b) and Figure 12 on the paper's controller: at each ZMP
# limit (walk.zmp_margin), the unstated gains fitted to Figure 12 by studies/fit-paper.toml,
# then every figure's targets measured at those gains: Figure 7 on the reduced model
# (fipm phase-plane), Figure 12 on the paper's session and on a profile the fit never saw,
# Figure 14 on the dumbbell. (What --preset paper carries is scripts/fit_all.sh's fit of every
# target at once, the foot among its keys.) Writes results/fit-front/, tables/fit-front.md and
# figures/fit_front.png. Part of `scripts/reproduce.sh --studies`; resumes where it stopped, and
# starts over a study another build made (scripts/study_run.sh).
#   usage: scripts/fit_front.sh [FIPM_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
fipm=${1:-target/release/fipm}
. scripts/outfile.sh
out=results/fit-front
mkdir -p "$out"
margins=(0.015 0.025 0.035 0.045 0.05)
for m in "${margins[@]}"; do
  dir=$out/margin-$m
  # The shipped study at this margin (its [set] line), written beside its results.
  to "$out/fit-paper-$m.toml" sed "s/^\"walk.zmp_margin\" = .*/\"walk.zmp_margin\" = $m/" studies/fit-paper.toml
  scripts/study_run.sh "$fipm" "$out/fit-paper-$m.toml" "$dir/study"
  # The model file's foot, as the study ran (--preset paper carries the fitted one).
  tuned=(--preset paper --config "$dir/study/tuned-fipm.toml" --set "walk.zmp_margin=$m"
    --set robot.heel_scale=1.0 --set robot.toe_scale=1.0)
  to "$dir/phase-report.txt" "$fipm" phase-plane "${tuned[@]}" --out "$dir/phase"
  "$fipm" run walk "${tuned[@]}" --out "$dir/walk"
  "$fipm" run walk "${tuned[@]}" --out "$dir/walk-unseen" --profile profiles/walk-0.3.csv --duration 22
  "$fipm" run dumbbell "${tuned[@]}" --out "$dir/dumbbell"
done
/usr/bin/python3 scripts/fit_front.py "$out" tables/fit-front.md figures "${margins[@]}"
