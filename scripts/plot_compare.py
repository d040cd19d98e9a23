#!/usr/bin/python3
"""Draws the runs of a `fipm compare` folder on shared axes: DIR/compare.png.

usage: scripts/plot_compare.py DIR

Panels, MuJoCo's ground truth: the trunk COM's displacement from each run's start (m) with
the desired displacement (dashed), the trunk COM velocity (m/s) with v_d (dashed), the trunk
COM height above the floor (mm), the trunk pitch (rad), the stance CoP from the ankle (mm,
dots: it jumps at load changes). A dotted vertical line marks a run's disturbance (the
pulse's start, the dumbbell's hit); a run that fell ends in an x. Labels are fipm compare's:
the controller and the configuration keys whose values differ between the runs and that
the run reads.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from outfile import save_figure  # noqa: E402


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    folder = sys.argv[1]
    try:
        with open(os.path.join(folder, "runs.csv")) as f:
            runs = list(csv.DictReader(f))
        with open(os.path.join(folder, "overlay.csv")) as f:
            rows = list(csv.DictReader(f))
    except FileNotFoundError as e:
        sys.exit(f"plot_compare: {e.filename} missing: give a folder `fipm compare --out` wrote")
    columns = ("t", "x", "vx", "z", "pitch", "zmp", "v_d", "x_des")
    series = {r["label"]: {c: [] for c in columns} for r in runs}
    for row in rows:
        s = series[row["label"]]
        for c in s:
            s[c].append(float(row[c]))
    # Each panel: its axis label, the run's values, the style, and the desired values
    # drawn dashed beside them (none: nothing desired).
    panels = [
        (
            "trunk COM displacement\nfrom the start (m)",
            lambda s: [v - s["x"][0] for v in s["x"]],
            "-",
            lambda s: s["x_des"],
        ),
        ("trunk COM velocity\n(MuJoCo) (m/s)", lambda s: s["vx"], "-", lambda s: s["v_d"]),
        ("trunk COM height\nabove the floor (mm)", lambda s: [v * 1000 for v in s["z"]], "-", None),
        ("trunk pitch (rad)", lambda s: s["pitch"], "-", None),
        ("stance CoP from\nthe ankle (mm)", lambda s: [v * 1000 for v in s["zmp"]], ".", None),
    ]
    fig, ax = plt.subplots(len(panels), 1, figsize=(10.5, 10), sharex=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, run in enumerate(runs):
        s = series[run["label"]]
        c = colors[i % len(colors)]
        label = run["label"] + (f" (fell at {float(run['fall_time']):.2f} s)" if run["fell"] == "1" else "")
        disturbed = run.get("disturbance_time", "")
        for a, (_, values, style, desired) in zip(ax, panels):
            ys = values(s)
            if style == ".":
                a.plot(s["t"], ys, ".", color=c, markersize=1.2, label=label)
            else:
                a.plot(s["t"], ys, color=c, linewidth=0.9, label=label)
            if desired is not None:
                a.plot(s["t"], desired(s), "--", color=c, linewidth=0.8, alpha=0.7)
            if disturbed:
                a.axvline(float(disturbed), color=c, linestyle=":", linewidth=1.0)
            if run["fell"] == "1" and ys:
                a.plot(s["t"][-1], ys[-1], "x", color=c, markersize=9, markeredgewidth=2)
    for a, (name, _, _, _) in zip(ax, panels):
        a.set_ylabel(name, fontsize=9)
        a.grid(alpha=0.3)
    ax[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    ax[-1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False, markerscale=6)
    ax[-1].set_xlabel("t (s)")
    scenarios = sorted({r["scenario"] for r in runs})
    keys = ["dashed: desired (v_d, and its sum)"]
    if any(r.get("disturbance_time", "") for r in runs):
        keys.append("dotted: the disturbance")
    if any(r["fell"] == "1" for r in runs):
        keys.append("x: a fall")
    title = f"fipm compare: {', '.join(scenarios)}, {len(runs)} runs; {'; '.join(keys)}"
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = os.path.join(folder, "compare.png")
    save_figure(fig, path, dpi=110)
    print(f"plot_compare: wrote {path}")


if __name__ == "__main__":
    main()
