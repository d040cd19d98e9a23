#!/usr/bin/env bash
# Every paper target at once (issue 38): studies/fit-paper-all.toml from three independent
# starts (seeds 1, 2 and 3: the same start values, different draws), and the shipped
# --preset paper scored by the same objective (a one-candidate run of the same study at the
# preset's values). The lowest-cost winner is written to studies/fitted-paper.toml, what
# --preset paper carries (config::PAPER_GAINS; a test holds the two equal). Writes
# results/fit-all/, tables/fit-all.md and figures/fit_convergence.png. Part of
# `scripts/reproduce.sh --studies`; resumes where it stopped, and starts over a study another
# build made (scripts/study_run.sh). Then the line between the starts' winners
# (scripts/fit_between.py), tabled with them, and the objective about the winner
# (scripts/fit_near.py).
#   usage: scripts/fit_all.sh [FIPM_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
fipm=${1:-target/release/fipm}
. scripts/outfile.sh
out=results/fit-all
mkdir -p "$out"
study=studies/fit-paper-all.toml
seeds=(1 2 3)
for s in "${seeds[@]}"; do
  to "$out/seed-$s.toml" sed "s/^seed = .*/seed = $s/" "$study"
  scripts/study_run.sh "$fipm" "$out/seed-$s.toml" "$out/seed-$s"
done
# The preset as the binary carries it (its gains and foot, no [set] over them) as the start,
# and one candidate: the start itself, scored.
to "$out/shipped.toml" sed -e '/^\[set\]/,/^\[optimize\]/{/^"walk\.placement\|^"walk\.ankle\|^"walk\.lift\|^"walk\.height\|^"robot\.\|^"dumbbell\.restitution/d;/^#/d}' \
  -e 's/^budget = .*/budget = 1/' "$study"
scripts/study_run.sh "$fipm" "$out/shipped.toml" "$out/shipped"
# Between the starts' winners, on straight lines from the lowest-cost one: one valley or
# two basins? (scripts/fit_between.py writes a one-candidate study per point.)
points=$(/usr/bin/python3 scripts/fit_between.py "$out" "$study" "${seeds[@]}")
for point in $points; do
  scripts/study_run.sh "$fipm" "$point" "${point%.toml}"
done
# About the lowest-cost winner: is the objective rough there, and do the targets it meets
# stay met a little way off it? (scripts/fit_near.py: one generation within 1 % of each
# fitted range.)
to "$out/near.toml" /usr/bin/python3 scripts/fit_near.py "$study" --winner "$out" "${seeds[@]}"
scripts/study_run.sh "$fipm" "$out/near.toml" "$out/near"
# The IPM of Figure 7 (a), apart: a point foot on the reduced model.
scripts/study_run.sh "$fipm" studies/fit-ipm-figure7.toml "$out/ipm-figure7"
/usr/bin/python3 scripts/fit_all.py "$out" "$study" tables/fit-all.md figures "${seeds[@]}"
