#!/usr/bin/python3
"""Tables what scripts/fit_all.sh measured: every paper target at once, from three starts.

usage: scripts/fit_all.py RESULTS/fit-all STUDY.toml TABLE.md FIGURES_DIR SEED...

Writes TABLE.md: the winner of each start (seed) and the shipped --preset paper under the
same objective (the fitted values, each target's value with a tick where it is within its
band, the cost); how each start's best cost fell with the candidates it evaluated; and
whether the starts agree: per target, the spread of the winners' values against the
target's own tolerance (the miss that costs 1, 1 / weight); along the straight line from the
lowest-cost winner to each other start's (scripts/fit_between.py's points, where they were
run), whether the cost rises between them (separate minima) or not (one valley); about the
lowest-cost winner (scripts/fit_near.py's study, where it was run), how much the cost and
each target move, and how many points meet each band. Where the lowest-cost winner misses a target, tables what meeting it costs the rest (the
front over every start's candidates) and draws FIGURES_DIR/fit_missed_fronts.png. Draws
FIGURES_DIR/fit_convergence.png and writes studies/fitted-paper.toml from the lowest-cost winner (what
--preset paper carries). Values are the studies' results.csv (6 significant digits).
"""
import json
import os
import statistics
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fit_records import NEAR, best, lowest, rows_of  # noqa: E402
from outfile import save_figure, write_text  # noqa: E402

out, study_file, table, figdir = sys.argv[1:5]
seeds = sys.argv[5:]
with open(study_file, "rb") as f:
    study = tomllib.load(f)
terms = study["optimize"]["objective"]
keys = sorted(study["optimize"]["keys"])
budget = study["optimize"]["budget"]
restart_after = study["optimize"].get("restart_after")
population = study["optimize"].get("population")
width = f", {population} a generation" if population else ""
restarts = (
    f"; each restarts, twice as wide, after {restart_after} generations without a gain"
    if restart_after
    else ""
)
# Targets: the terms with a band and a weight (weight 0: the scenario only runs).
targets = [(k, t) for k, t in terms.items() if isinstance(t, dict) and t.get("weight", 0) > 0]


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


def short(k):
    return k.split(".", 1)[1]


# "shipped": the preset the fitting binary carried (before this fit's result is built in, the
# previous one; after, this one).
runs = [(f"seed {s}", f"seed-{s}") for s in seeds] + [
    ("--preset paper of the build that fitted", "shipped")
]
results = {d: rows_of(out, d) for _, d in runs}
lines = [
    "<!-- written by scripts/fit_all.py from results/fit-all (scripts/fit_all.sh) -->",
    "",
    f"Every target at once (`studies/fit-paper-all.toml`, {budget} candidates{width} from each of "
    f"{len(seeds)} starts, seeds {', '.join(seeds)}{restarts}): the winner of each start and the "
    "`--preset paper` of the build that ran the fit, under the same objective. A tick: within the target's band; fell: any "
    "scenario of the objective fell.",
    "",
    "| run | " + " | ".join(short(k) for k in keys) + " | "
    + " | ".join(f"{k} ({band(t)})" for k, t in targets) + " | met | cost |",
    "|---" * (len(keys) + len(targets) + 3) + "|",
]
winners = {}
for label, d in runs:
    i, r = best(results[d])
    winners[d] = (i, r)
    met = sum(within(r[k], t) for k, t in targets)
    cells = [r.get(k, "") for k in keys]
    cells += [(r[k] or "none") + (" ✓" if within(r[k], t) else "") for k, t in targets]
    fell = " (fell)" if r["fell"] == "1" else ""
    lines.append(
        f"| {label} | " + " | ".join(cells) + f" | {met}/{len(targets)} | {float(r['cost']):.4g}{fell} |"
    )

# How each start's best cost fell: after the first n candidates.
marks = sorted({m for m in (8, 16, 32, 64, 128, 192, 256, 320, budget) if m <= budget})
lines += [
    "",
    "Best cost after the first n candidates of each start, the candidate that won, and the "
    "candidate each of its descents began with (after the first, a restart):",
    "",
    "| start | " + " | ".join(f"n = {m}" for m in marks) + " | winner | descents from candidate |",
    "|---" * (len(marks) + 3) + "|",
]
curves = {}
for s in seeds:
    d = f"seed-{s}"
    costs = [float(r["cost"]) for r in results[d]]
    run_best, curve = float("inf"), []
    for c in costs:
        run_best = min(run_best, c)
        curve.append(run_best)
    curves[s] = curve
    cells = [f"{curve[m - 1]:.4g}" for m in marks]
    # Where each descent began: fipm names a candidate's descent where the search restarts
    # (results.csv's descent column, with restart_after); without restarts there is one.
    if restart_after:
        descents = [int(r["descent"]) for r in results[d]]
        starts = [i for i, k in enumerate(descents) if i == 0 or k != descents[i - 1]]
    else:
        starts = [0]
    lines.append(
        f"| seed {s} | " + " | ".join(cells) + f" | {winners[d][0]} | {', '.join(map(str, starts))} |"
    )

# What the fit cost, in what does not depend on the machine or on how often the study was
# run: the runs it recorded (DIR/runs/, one file a distinct run) and their MuJoCo steps, each
# record's own (a rerun that finds every run recorded reads them, and counts the same).
lines += [
    "",
    "What each start cost, the same on any machine: the distinct runs it simulated (a term "
    "whose scenario another term of the candidate already ran reads that run) and their MuJoCo "
    "steps (tables/bench.txt gives the loop's speed in steps per second, against bare MuJoCo's):",
    "",
    "| start | runs simulated | MuJoCo steps | steps a candidate |",
    "|---|---|---|---|",
]
for s in seeds:
    d = os.path.join(out, f"seed-{s}", "runs")
    records = [name for name in sorted(os.listdir(d)) if name.endswith(".json") and not name.startswith(".")]
    steps = 0
    for name in records:
        with open(os.path.join(d, name)) as f:
            steps += json.load(f)["outcome"]["physics_steps"]
    n = len(results[f"seed-{s}"])
    lines.append(f"| seed {s} | {len(records)} | {steps} | {steps / n:.0f} |")

# Do the starts agree? Per target, the spread of the winners' values against its tolerance.
lines += [
    "",
    "Do the starts agree? Per target, the winners' values (lowest, highest) and their spread "
    "against the target's tolerance (the miss that costs 1):",
    "",
    "| target | lowest | highest | spread | tolerance | agree |",
    "|---|---|---|---|---|---|",
]
agree_n = 0
for k, t in targets:
    vals = [winners[f"seed-{s}"][1][k] for s in seeds]
    if any(v == "" for v in vals):
        lines.append(f"| {k} | - | - | - | {1 / t['weight']:.4g} | no (a start has none) |")
        continue
    xs = [float(v) for v in vals]
    spread, tol = max(xs) - min(xs), 1 / t["weight"]
    ok = spread <= tol
    agree_n += ok
    lines.append(
        f"| {k} | {min(xs):.4g} | {max(xs):.4g} | {spread:.4g} | {tol:.4g} | {'yes' if ok else 'no'} |"
    )
key_spread = []
for k in keys:
    lo, hi = study["optimize"]["keys"][k]
    xs = [float(winners[f"seed-{s}"][1][k]) for s in seeds]
    key_spread.append(f"{short(k)} {min(xs):.4g} to {max(xs):.4g} ({(max(xs) - min(xs)) / (hi - lo):.0%} of its range)")
costs = {s: float(winners[f"seed-{s}"][1]["cost"]) for s in seeds}
best_seed = lowest(seeds, costs)
lines += [
    "",
    f"The starts agree on {agree_n} of {len(targets)} targets. Their winners' values: "
    + "; ".join(key_spread)
    + f". The lowest cost is seed {best_seed}'s ({costs[best_seed]:.4g}); its winner is "
    "studies/fitted-paper.toml, what `--preset paper` carries.",
]

# Between the starts: the straight line from the lowest-cost winner to each other start's
# (scripts/fit_between.py's one-candidate studies, t = 1/8 ... 7/8). A cost along it above
# both ends is higher ground between them: the starts sit in separate minima, which more
# candidates from the same starts need not bring together; a line no higher than its ends
# is one valley.
for other in seeds:
    if other == best_seed:
        continue
    inner = [f"between-{best_seed}-{other}-{k}" for k in range(1, 8)]
    if not all(os.path.isdir(f"{out}/{d}") for d in inner):
        continue
    pts = [(0.0, winners[f"seed-{best_seed}"][1])]
    pts += [(k / 8, rows_of(out, d)[0]) for k, d in enumerate(inner, start=1)]
    pts.append((1.0, winners[f"seed-{other}"][1]))
    ends = max(float(pts[0][1]["cost"]), float(pts[-1][1]["cost"]))
    top = max(pts[1:-1], key=lambda p: float(p[1]["cost"]))
    ridge = float(top[1]["cost"]) - ends
    shape = (
        f"its highest point (t = {top[0]:g}, cost {float(top[1]['cost']):.4g}) is {ridge:.4g} above "
        "the higher end: higher ground between them, the starts in separate minima"
        if ridge > 0
        else "no point of it is above its higher end: one valley"
    )
    lines += [
        "",
        f"Between seed {best_seed}'s winner (t = 0) and seed {other}'s (t = 1), the fit's keys on a "
        f"straight line (scripts/fit_between.py): {shape}.",
        "",
        "| t | " + " | ".join(short(k) for k, _ in targets) + " | met | cost |",
        "|---" * (len(targets) + 3) + "|",
    ]
    for t, r in pts:
        cells = [(r[k] or "none") + (" ✓" if within(r[k], tt) else "") for k, tt in targets]
        met = sum(within(r[k], tt) for k, tt in targets)
        fell = " (fell)" if r["fell"] == "1" else ""
        lines.append(f"| {t:g} | " + " | ".join(cells) + f" | {met}/{len(targets)} | {float(r['cost']):.4g}{fell} |")

# About the winner: the same objective at the winner and points within NEAR of each fitted
# range of it (scripts/fit_near.py, run by scripts/fit_all.sh into OUT/near). Where the cost
# moves as much there as between the starts' winners, the winner is partly a lucky draw of a
# rough objective; where a target's values near the winner spread much less than between the
# starts, the starts disagree on it because they sit in different minima.
if os.path.isdir(f"{out}/near"):
    near = rows_of(out, "near")
    me = winners[f"seed-{best_seed}"][1]
    if any(float(near[0][k]) != float(me[k]) for k in keys + ["cost"]):
        sys.exit(
            f"{out}/near/results.csv: its first candidate is not seed {best_seed}'s winner, or "
            f"scores it otherwise: {out}/near.toml was written about another winner, or by another "
            "build; remove that folder (fipm study run --restart) and rerun scripts/fit_all.sh"
        )
    near_costs = sorted(float(r["cost"]) for r in near)
    rank = 1 + sum(c < float(me["cost"]) for c in near_costs)
    start_costs = sorted(costs.values())
    apart = []
    lines += [
        "",
        f"About seed {best_seed}'s winner: the objective at it and at {len(near) - 1} points about it, "
        f"each fitted value drawn within {NEAR:.0%} of its fitted range (scripts/fit_near.py). "
        f"Their cost runs from {near_costs[0]:.4g} to {near_costs[-1]:.4g} (median "
        f"{statistics.median(near_costs):.4g}); {rank - 1} of the {len(near) - 1} points cost "
        f"less than the winner's {float(me['cost']):.4g}. The starts' winners cost {start_costs[0]:.4g} to "
        f"{start_costs[-1]:.4g}. Per target, how many of the points meet its band, their values, "
        "and their spread against the target's tolerance beside the starts' winners' spread:",
        "",
        "| target | winner | within the band | lowest | highest | "
        "spread near the winner / tolerance | starts' spread / tolerance |",
        "|---|---|---|---|---|---|---|",
    ]
    for k, t in targets:
        vals = [float(r[k]) for r in near if r[k] != ""]
        starts_v = [winners[f"seed-{s2}"][1][k] for s2 in seeds]
        tol = 1 / t["weight"]
        # Spreads in tolerances (None: a point or a start has no value), shown at 3 digits.
        close = (max(vals) - min(vals)) / tol if vals else None
        far = (
            (max(map(float, starts_v)) - min(map(float, starts_v))) / tol
            if all(v != "" for v in starts_v)
            else None
        )
        shown = lambda x: "-" if x is None else f"{x:.3g}"  # noqa: E731
        inside = sum(within(r[k], t) for r in near)
        lines.append(
            f"| {k} | {me[k] or 'none'} | {inside} of {len(near)} | {min(vals):.4g} | "
            f"{max(vals):.4g} | {shown(close)} | {shown(far)} |"
            if vals
            else f"| {k} | none | 0 of {len(near)} | - | - | - | {shown(far)} |"
        )
        # Disagree: as the agreement table says it, the starts' spread beyond the tolerance.
        if close is not None and far is not None and far > 1:
            apart.append((short(k), far, close))
    # The verdict: on each target the starts disagree on (spread over its tolerance), is the
    # gap between them beyond what the objective moves about the winner?
    said = []
    for name, far, close in apart:
        said.append(
            (
                f"on {name} the starts spread {far:.3g} tolerances, {far / close:.3g} times its spread "
                "about the winner: separate minima"
                if close > 0
                else f"on {name} the starts spread {far:.3g} tolerances, and its value does not move "
                "about the winner: separate minima"
            )
            if far > close
            else f"on {name} the starts spread {far:.3g} tolerances, no more than about the winner: "
            "the roughness of the objective"
        )
    lines += [
        "",
        f"The cost moves by {near_costs[-1] - near_costs[0]:.3g} within {NEAR:.0%} of the winner's "
        f"values, and the starts' winners differ by {start_costs[-1] - start_costs[0]:.3g}"
        + (f"; {'; '.join(said)}." if said else "; the starts agree on every target."),
    ]

# Where a target is missed: what meeting it would cost the rest. Every candidate the three
# starts evaluated (none that fell), as this target's share of the cost against the rest of
# it; the front is the candidates no other beats on both. Drawn from the fit's own
# candidates, which gather near each start's optimum: the front is exact where they are
# dense and an upper bound on the trade-off elsewhere.
def term_cost(v, t):
    x = float(v)
    lo, hi = t.get("min"), t.get("max")
    below = max(lo - x, 0.0) if lo is not None else 0.0
    above = max(x - hi, 0.0) if hi is not None else 0.0
    return t["weight"] * (below + above)


best_row = winners[f"seed-{best_seed}"][1]
# (A target the winner has no value for cannot be placed against the others: left out.)
missed = [(k, t) for k, t in targets if best_row[k] != "" and not within(best_row[k], t)]
candidates = [r for s in seeds for r in results[f"seed-{s}"] if r["fell"] != "1"]
fronts = {}
for k, t in missed:
    pts = sorted(
        ((term_cost(r[k], t), float(r["cost"]) - term_cost(r[k], t), r) for r in candidates if r[k] != ""),
        key=lambda p: (p[0], p[1]),
    )
    front, lowest = [], float("inf")
    for p in pts:
        if p[1] < lowest - 1e-12:
            front.append(p)
            lowest = p[1]
    if front:
        fronts[k] = (pts, front)
missed = [(k, t) for k, t in missed if k in fronts]
if missed:
    lines += [
        "",
        f"Where the winner misses a target: what meeting it costs the rest. Over the "
        f"{len(candidates)} candidates of the three starts that did not fall, the ones no other "
        "beats both on this target's cost and on the rest of the cost (the front, from the "
        "target's band outward); the targets each of them misses. The candidates gather near "
        "each start's optimum, so the front is measured there and an upper bound farther off.",
    ]
    for k, t in missed:
        pts, front = fronts[k]
        reach = [p for p in front if p[0] == 0.0]
        verdict = (
            f"met at a cost of {reach[0][1]:.4g} to the rest, by the candidate with "
            + ", ".join(f"{short(k2)} {reach[0][2][k2]}" for k2 in keys)
            if reach
            else f"no candidate that stands meets it (closest {front[0][2][k]})"
        )
        lines += [
            "",
            f"{k} ({band(t)}): {verdict}.",
            "",
            f"| {short(k)} | its cost | the rest's cost | also missed |",
            "|---|---|---|---|",
        ]
        for own, rest_cost, r in reversed(front):
            also = ", ".join(short(k2) for k2, t2 in targets if k2 != k and not within(r[k2], t2))
            lines.append(f"| {r[k]} | {own:.4g} | {rest_cost:.4g} | {also or '-'} |")

# The IPM of Figure 7 (a): its winner and its start (the preset's values), every term.
ipm_rows = rows_of(out, "ipm-figure7")
_, ipm_best = best(ipm_rows)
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
write_text(table, "\n".join(lines) + "\n")

# The convergence figure: best cost so far against candidates evaluated, one line a start.
fig, ax = plt.subplots(figsize=(7, 4.2))
for s in seeds:
    ax.plot(range(1, len(curves[s]) + 1), curves[s], label=f"seed {s}")
shipped = float(winners["shipped"][1]["cost"])
ax.axhline(
    shipped, color="gray", ls="--", label=f"--preset paper of the build that fitted ({shipped:.3g})"
)
ax.set_yscale("log")
ax.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
ax.yaxis.set_minor_formatter(matplotlib.ticker.ScalarFormatter())
ax.set_xlabel("candidates evaluated")
ax.set_ylabel("best cost so far (1 = one target missed\nby its tolerance; a fall costs 1000)")
ax.set_title("Every paper target at once: the fit from three starts\n(studies/fit-paper-all.toml)")
ax.grid(True, which="both", alpha=0.3)
ax.legend()
fig.tight_layout()
png = os.path.join(figdir, "fit_convergence.png")
save_figure(fig, png, dpi=110)

# The fronts of the missed targets, one panel each: every candidate and the front.
if missed:
    ncol = min(2, len(missed))
    nrow = (len(missed) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.6 * ncol, 4.3 * nrow), squeeze=False)
    for ax in axes.flat[len(missed):]:
        ax.set_visible(False)
    for ax, (k, t) in zip(axes.flat, missed):
        pts, front = fronts[k]
        ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=6, color="0.7", label="candidates")
        ax.plot([p[0] for p in front], [p[1] for p in front], "o-", color="C3", ms=3, label="front")
        ax.plot(
            [term_cost(best_row[k], t)],
            [float(best_row["cost"]) - term_cost(best_row[k], t)],
            "*",
            color="k",
            ms=11,
            label="the preset (lowest cost)",
        )
        ax.set_xlabel(f"{short(k)}: its cost\n(band {band(t)}; 1 = a miss by {1 / t['weight']:.3g})")
        ax.set_ylabel("the rest of the cost")
        ax.set_yscale("log")
        # Around the front: candidates far beyond it (a few cost hundreds) are left out.
        xs, ys = [p[0] for p in front], [p[1] for p in front]
        ax.set_xlim(-0.05 * max(xs + [1.0]), 1.25 * max(xs + [1.0]))
        ax.set_ylim(0.8 * max(min(ys), 1e-3), 4.0 * max(max(ys), 1e-3))
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(
        "What meeting each missed target costs the rest: every candidate of the three starts\n"
        "that did not fall (studies/fit-paper-all.toml); the front: none beats it on both"
    )
    fig.tight_layout()
    png = os.path.join(figdir, "fit_missed_fronts.png")
    save_figure(fig, png, dpi=110)

# The winner, as --preset paper carries it.
d = f"{out}/seed-{best_seed}"
with open(f"{d}/tuned-fipm.toml") as f:
    tuned = [line for line in f if not line.startswith("#")]
header = [
    "# The values the paper does not give, fitted to every target at once under the paper's laws\n",
    f"# by studies/fit-paper-all.toml (seed {best_seed}, the lowest cost of seeds {', '.join(seeds)};\n",
    "# tables/fit-all.md), as scripts/fit_all.sh runs it. --preset paper carries these values\n",
    "# (config::PAPER_GAINS; tests/paper_preset.rs checks they are this file's).\n",
]
write_text("studies/fitted-paper.toml", "".join(header + tuned))
