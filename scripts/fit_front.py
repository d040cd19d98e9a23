#!/usr/bin/python3
"""Tables and draws the trade-off that scripts/fit_front.sh measured.

usage: scripts/fit_front.py RESULTS/fit-front TABLE.md FIGURES_DIR MARGIN...

Each row: one ZMP margin, the gains studies/fit-paper.toml fitted there, and each paper
target measured at those gains, with whether it is met. The figure: Figure 7 (b)'s E before
the touchdown against Figure 12's displacement error, the target bands shaded.
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "fipm"  # deterministic SVG ids
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from outfile import save_figure, write_text  # noqa: E402

# The paper's targets (REFERENCE.md, issue 28), as (low, high); None: unbounded.
TARGETS = {
    "fig7_fipm_A_E": (0.035, 0.065),
    "fig7_fipm_F_E": (-0.005, 0.005),
    "fig12_height_p99": (None, 0.005),
    "fig12_pitch_max": (None, 0.1),
    "fig12_displacement": (None, 0.1),
    "fig14_zmp_cmd_p99": (None, 0.06),
    "fig14_foot_error": (0.07, 0.15),
}


def load(path):
    with open(path) as f:
        return json.load(f)


def p99_abs(trace, column):
    with open(trace, newline="") as f:
        xs = sorted(abs(float(r[column])) for r in csv.DictReader(f))
    return xs[min(len(xs) - 1, int(0.99 * len(xs)))]


def met(name, v):
    if v is None:
        return False
    lo, hi = TARGETS[name]
    return (lo is None or v >= lo) and (hi is None or v <= hi)


def row(base, margin):
    d = os.path.join(base, f"margin-{margin}")
    tuned = {}
    with open(os.path.join(d, "study", "tuned-fipm.toml")) as f:
        for line in f:
            if "=" in line and not line.startswith("#"):
                k, v = line.split("=")
                tuned[k.strip()] = float(v)
    phase = load(os.path.join(d, "phase", "summary.json"))
    fipm = {r["name"]: r for r in phase["fipm"]}
    walk = load(os.path.join(d, "walk", "summary.json"))
    unseen = load(os.path.join(d, "walk-unseen", "summary.json"))
    db = load(os.path.join(d, "dumbbell", "summary.json"))
    rec = (db.get("disturbance") or {}).get("recovery") or {}
    values = {
        "fig7_fipm_A_E": fipm["A"]["energy_before_touchdown"],
        # F: the paper's ankle alone stops the body, no step: with no touchdown, the energy
        # it is left with (at rest, 0) is what counts.
        "fig7_fipm_F_E": fipm["F"]["energy_before_touchdown"]
        if fipm["F"]["first_touchdown"] is not None
        else fipm["F"]["energy_residual"],
        "fig12_height_p99": None if walk["fell"] else walk["metrics"]["height_error_p99"],
        "fig12_pitch_max": None if walk["fell"] else walk["metrics"]["pitch_error_max_abs"],
        "fig12_displacement": None if walk["fell"] else walk["metrics"]["displacement_error_max"],
        "fig14_zmp_cmd_p99": p99_abs(os.path.join(d, "dumbbell", "trace.csv"), "zmp_cmd"),
        "fig14_foot_error": db["metrics"]["foot_error_max_abs"],
    }
    return {
        "margin": margin,
        "zmp_limit": phase["zmp_limits"][1],
        "tuned": tuned,
        "values": values,
        "unseen_displacement": None if unseen["fell"] else unseen["metrics"]["displacement_error_max"],
        "walk_fell": walk["fell"],
        "dumbbell_back": rec.get("back_within_5cm_after"),
        "dumbbell_offset": rec.get("final_offset"),
    }


def fmt(v, d=3):
    return "-" if v is None else f"{v:.{d}f}"


def main():
    if len(sys.argv) < 5:
        sys.exit(__doc__)
    base, table, figs, margins = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
    rows = [row(base, m) for m in margins]
    names = list(TARGETS)
    lines = [
        "| ZMP margin (m) | toe limit (m) | fitted placement kp, ki, ankle dT, lift, height wn | "
        + " | ".join(names)
        + " | walk on an unseen profile: displacement (m) | dumbbell: back within 5 cm after (s), final offset (m) | targets met |",
        "|---|---|---|" + "---|" * len(names) + "---|---|---|",
    ]
    for r in rows:
        t = r["tuned"]
        gains = ", ".join(
            f"{t.get(k, float('nan')):.4g}"
            for k in ("placement_kp", "placement_ki", "ankle_dt", "lift_height", "height_wn")
        )
        cells = [f"{fmt(r['values'][n], 4)}{'' if met(n, r['values'][n]) else ' ✗'}" for n in names]
        count = sum(met(n, r["values"][n]) for n in names)
        lines.append(
            f"| {r['margin']} | {fmt(r['zmp_limit'])} | {gains} | " + " | ".join(cells)
            + f" | {fmt(r['unseen_displacement'])} | {fmt(r['dumbbell_back'])}, {fmt(r['dumbbell_offset'])} | {count} of {len(names)} |"
        )
    bands = ", ".join(
        f"{n} {'' if lo is None else f'>= {lo} '}{'' if hi is None else f'<= {hi}'}".strip()
        for n, (lo, hi) in TARGETS.items()
    )
    lines += [
        "",
        f"Targets: {bands} (✗: missed). fig7_fipm_F_E is the energy before the first touchdown, or the energy left"
        " when the ankle stopped the body without a step. The gains are studies/fit-paper.toml's winner at each margin.",
    ]
    write_text(table, "\n".join(lines) + "\n")

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    lo, hi = TARGETS["fig7_fipm_A_E"]
    ax.axvspan(lo, hi, color="tab:green", alpha=0.12, label="Figure 7 (b) target: E before touchdown")
    ax.axhspan(0, TARGETS["fig12_displacement"][1], color="tab:blue", alpha=0.12, label="Figure 12 target: displacement error")
    xs = [r["values"]["fig7_fipm_A_E"] for r in rows]
    ys = [r["values"]["fig12_displacement"] if r["values"]["fig12_displacement"] is not None else float("nan") for r in rows]
    ax.plot(xs, ys, "o-", color="black", label="paper's controller, gains fitted per ZMP limit")
    for k, (r, x, y) in enumerate(zip(rows, xs, ys)):
        # Alternately above and below: neighbouring margins sit close together.
        ax.annotate(f"margin {r['margin']} m", (x, y), textcoords="offset points",
                    xytext=(6, 6 if k % 2 else -12), fontsize=8)
    ax.set_xlabel("Figure 7 (b): FIPM's E before the first touchdown after push A (J/kg)")
    ax.set_ylabel("Figure 12: displacement error max (m)")
    ax.set_title("One robot, two figures: the ZMP limit trades Figure 7 (b) against Figure 12", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_ylim(bottom=0)
    fig.tight_layout()
    for ext in ("png", "svg"):
        kw = {"metadata": {"Date": None}} if ext == "svg" else {"metadata": {"Software": None}}
        save_figure(fig, os.path.join(figs, f"fit_front.{ext}"), dpi=120, **kw)


if __name__ == "__main__":
    main()
