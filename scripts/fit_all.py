#!/usr/bin/python3
"""Tables what scripts/fit_all.sh measured: every paper target at once.

usage: scripts/fit_all.py RESULTS/fit-all STUDY.toml TABLE.md

One row per run: the joint fit's winner from each start, and the shipped --preset paper scored
by the same objective. Columns: the fitted values, each target's value (a tick where it is
within its band), the cost. Values are the study's results.csv (6 significant digits).
"""
import csv
import sys
import tomllib

out, study_file, table = sys.argv[1:4]
with open(study_file, "rb") as f:
    study = tomllib.load(f)
terms = study["optimize"]["objective"]
keys = list(study["optimize"]["keys"])
# Targets: the terms with a band and a weight (weight 0: the scenario only runs).
targets = [(k, t) for k, t in terms.items() if isinstance(t, dict) and t.get("weight", 0) > 0]
runs = [
    ("joint fit, from a 0.015 margin", "from-0.015"),
    ("joint fit, from a 0.045 margin", "from-0.045"),
    ("--preset paper as shipped", "shipped"),
]


def best(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    # Lowest cost, first on ties (the optimizer's own rule).
    return min(enumerate(rows), key=lambda ir: (float(ir[1]["cost"]), ir[0]))[1]


def within(v, t):
    if v == "":
        return False
    x = float(v)
    return t.get("min", -float("inf")) <= x <= t.get("max", float("inf"))


def band(t):
    lo, hi = t.get("min"), t.get("max")
    if lo is not None and hi is not None:
        return f"{lo} to {hi}"
    if hi is not None:
        return f"<= {hi}"
    return f">= {lo}" if lo is not None else "runs"


lines = [
    "<!-- written by scripts/fit_all.py from results/fit-all (scripts/fit_all.sh) -->",
    "",
    "Every target at once (`studies/fit-paper-all.toml`, one cross-entropy run per start, "
    f"{study['optimize']['budget']} candidates): the winner of each start and the shipped "
    "`--preset paper` under the same objective. A tick: within the target's band; fell: any "
    "scenario of the objective fell.",
    "",
    "| run | " + " | ".join(k.split(".", 1)[1] for k in keys) + " | "
    + " | ".join(f"{k} ({band(t)})" for k, t in targets) + " | met | cost |",
    "|---" * (len(keys) + len(targets) + 3) + "|",
]
summary = {}
for label, d in runs:
    r = best(f"{out}/{d}/results.csv")
    met = sum(within(r[k], t) for k, t in targets)
    missed = [k for k, t in targets if not within(r[k], t)]
    summary[d] = (met, float(r["cost"]), r["walk.zmp_margin"], missed)
    cells = [r[k] for k in keys]
    cells += [(r[k] or "none") + (" ✓" if within(r[k], t) else "") for k, t in targets]
    fell = " (fell)" if r["fell"] == "1" else ""
    lines.append(
        f"| {label} | " + " | ".join(cells) + f" | {met}/{len(targets)} | {float(r['cost']):.4g}{fell} |"
    )
n = len(targets)
a, b, c = summary["from-0.015"], summary["from-0.045"], summary["shipped"]
lines += [
    "",
    f"From the preset's margin the fit meets {a[0]} of {n} targets at margin {a[2]} (cost "
    f"{a[1]:.4g}; missed: {', '.join(a[3]) or 'none'}). From a 0.045 margin it settles at "
    f"{b[2]} and meets {b[0]} (cost {b[1]:.4g}; missed: {', '.join(b[3]) or 'none'}). The "
    f"preset as shipped meets {c[0]} (cost {c[1]:.4g}; missed: {', '.join(c[3]) or 'none'}).",
]
# The IPM of Figure 7 (a): its winner and its start (the preset's values), every term.
with open(f"{out}/ipm-figure7/results.csv") as f:
    ipm_rows = list(csv.DictReader(f))
ipm_best = best(f"{out}/ipm-figure7/results.csv")
ipm_start = ipm_rows[0]
ipm_cols = [c for c in ipm_rows[0] if c.startswith("walk.") or c.startswith("reduced.")]
rest = lambda v: "never" if v == "" else v  # noqa: E731
lines += [
    "",
    "The IPM of Figure 7 (a) on the reduced model (`studies/fit-ipm-figure7.toml`: after O a "
    "cycle with x peak-to-peak 0.15 to 0.25 m and |E| <= 0.006 J/kg at every touchdown; after A "
    "and F no rest):",
    "",
    "| IPM | " + " | ".join(ipm_cols) + " | cost |",
    "|---" * (len(ipm_cols) + 2) + "|",
]
for label, r in [("the preset's values", ipm_start), ("fitted", ipm_best)]:
    cells = [rest(r[c]) if c.endswith("rest_after") else r[c] for c in ipm_cols]
    lines.append(f"| {label} | " + " | ".join(cells) + f" | {float(r['cost']):.4g} |")
with open(table + ".partial", "w") as f:
    f.write("\n".join(lines) + "\n")
import os  # noqa: E402

os.replace(table + ".partial", table)
