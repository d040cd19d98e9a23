#!/usr/bin/env bash
# The trade-off between Figure 7 (b) and Figure 12 on the paper's controller: at each ZMP
# limit (walk.zmp_margin), the unstated gains fitted to Figure 12 by studies/fit-paper.toml,
# then every figure's targets measured at those gains: Figure 7 on the reduced model
# (fipm phase-plane), Figure 12 on the paper's session and on a profile the fit never saw,
# Figure 14 on the dumbbell. Writes results/fit-front/, tables/fit-front.md and
# figures/fit_front.png. Part of `scripts/reproduce.sh --studies`; resumes where it stopped, and
# starts over a study another build made (scripts/study_run.sh).
#   usage: scripts/fit_front.sh [FIPM_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
fipm=${1:-target/release/fipm}
out=results/fit-front
mkdir -p "$out"
margins=(0.015 0.025 0.035 0.045 0.05)
for m in "${margins[@]}"; do
  dir=$out/margin-$m
  # The shipped study at this margin (its [set] line), written beside its results.
  sed "s/^\"walk.zmp_margin\" = .*/\"walk.zmp_margin\" = $m/" studies/fit-paper.toml > "$out/fit-paper-$m.toml"
  scripts/study_run.sh "$fipm" "$out/fit-paper-$m.toml" "$dir/study"
  tuned=(--preset paper --config "$dir/study/tuned-fipm.toml" --set "walk.zmp_margin=$m")
  "$fipm" phase-plane "${tuned[@]}" --out "$dir/phase" > "$dir/phase-report.txt"
  "$fipm" run walk "${tuned[@]}" --out "$dir/walk"
  "$fipm" run walk "${tuned[@]}" --out "$dir/walk-unseen" --profile profiles/walk-0.3.csv --duration 22
  "$fipm" run dumbbell "${tuned[@]}" --out "$dir/dumbbell"
done
/usr/bin/python3 scripts/fit_front.py "$out" tables/fit-front.md figures "${margins[@]}"
# The preset's own margin's gains: what --preset paper carries (config::PAPER_GAINS, which a
# test holds to this file).
{
  echo "# The gains the paper does not give, fitted to Figure 12 under the paper's laws at the"
  echo "# preset's ZMP margin (walk.zmp_margin = 0.015) by studies/fit-paper.toml, as"
  echo "# scripts/fit_front.sh runs it (its 0.015 row of tables/fit-front.md). --preset paper carries"
  echo "# these values (config::PAPER_GAINS; tests/paper_preset.rs checks they are this file's)."
  grep -v '^#' "$out/margin-0.015/study/tuned-fipm.toml"
} > studies/fitted-paper.toml.partial
mv studies/fitted-paper.toml.partial studies/fitted-paper.toml
