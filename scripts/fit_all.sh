#!/usr/bin/env bash
# Every paper target at once, one optimizer run per start (issue 28): studies/fit-paper-all.toml
# from its own start (ZMP margin 0.015, fipm's gains) and from a 0.045 margin (where Figure
# 7 (b)'s E is within its band), and the shipped --preset paper scored by the same objective
# (a one-candidate run of the same study at the preset's values). Writes results/fit-all/ and
# tables/fit-all.md. Part of `scripts/reproduce.sh --studies`; resumes where it stopped, and starts over a study
# another build made (scripts/study_run.sh).
#   usage: scripts/fit_all.sh [FIPM_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
fipm=${1:-target/release/fipm}
out=results/fit-all
mkdir -p "$out"
study=studies/fit-paper-all.toml
scripts/study_run.sh "$fipm" "$study" "$out/from-0.015"
sed 's/^"walk.zmp_margin" = .*/"walk.zmp_margin" = 0.045/' "$study" > "$out/from-0.045.toml"
scripts/study_run.sh "$fipm" "$out/from-0.045.toml" "$out/from-0.045"
# The preset as the binary carries it (its gains and margin, no [set] over them) as the
# start, and one candidate: the start itself, scored.
sed -e '/^\[set\]/,/^\[optimize\]/{/^"walk\./d;/^#/d}' -e 's/^budget = .*/budget = 1/' "$study" \
  > "$out/shipped.toml"
scripts/study_run.sh "$fipm" "$out/shipped.toml" "$out/shipped"
# The IPM of Figure 7 (a), apart: a point foot on the reduced model.
scripts/study_run.sh "$fipm" studies/fit-ipm-figure7.toml "$out/ipm-figure7"
/usr/bin/python3 scripts/fit_all.py "$out" "$study" tables/fit-all.md
