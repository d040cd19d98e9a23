#!/usr/bin/python3
"""Draws the runs of a `fipm compare` folder on shared axes: DIR/compare.png.

usage: scripts/plot_compare.py DIR

Panels: displacement from each run's start (m), velocity (m/s), trunk COM height above the
floor (mm), pitch (rad), stance CoP from the ankle (mm, dots: it jumps at load changes).
A run that fell ends in an x. Labels are fipm compare's: the mode and the configuration
keys whose values differ between the runs.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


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
    series = {r["label"]: {c: [] for c in ("t", "x", "vx", "z", "pitch", "zmp")} for r in runs}
    for row in rows:
        s = series[row["label"]]
        for c in s:
            s[c].append(float(row[c]))
    panels = [
        ("displacement from\nthe start (m)", lambda s: [v - s["x"][0] for v in s["x"]], "-"),
        ("velocity (m/s)", lambda s: s["vx"], "-"),
        ("trunk COM height\nabove the floor (mm)", lambda s: [v * 1000 for v in s["z"]], "-"),
        ("pitch (rad)", lambda s: s["pitch"], "-"),
        ("stance CoP from\nthe ankle (mm)", lambda s: [v * 1000 for v in s["zmp"]], "."),
    ]
    fig, ax = plt.subplots(len(panels), 1, figsize=(10.5, 10), sharex=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, run in enumerate(runs):
        s = series[run["label"]]
        c = colors[i % len(colors)]
        label = run["label"] + (f" (fell at {float(run['fall_time']):.2f} s)" if run["fell"] == "1" else "")
        for a, (_, values, style) in zip(ax, panels):
            ys = values(s)
            if style == ".":
                a.plot(s["t"], ys, ".", color=c, markersize=1.2, label=label)
            else:
                a.plot(s["t"], ys, color=c, linewidth=0.9, label=label)
            if run["fell"] == "1" and ys:
                a.plot(s["t"][-1], ys[-1], "x", color=c, markersize=9, markeredgewidth=2)
    for a, (name, _, _) in zip(ax, panels):
        a.set_ylabel(name, fontsize=9)
        a.grid(alpha=0.3)
    ax[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    ax[-1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False, markerscale=6)
    ax[-1].set_xlabel("t (s)")
    scenarios = sorted({r["scenario"] for r in runs})
    fig.suptitle(f"fipm compare: {', '.join(scenarios)}, {len(runs)} runs; x: a fall", fontsize=10)
    fig.tight_layout()
    path = os.path.join(folder, "compare.png")
    fig.savefig(path + ".partial.png", dpi=110)
    os.replace(path + ".partial.png", path)
    print(f"plot_compare: wrote {path}")


if __name__ == "__main__":
    main()
