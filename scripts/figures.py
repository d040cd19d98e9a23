#!/usr/bin/env python3
"""Regenerates the figures from the CSV traces of a results folder.

usage: scripts/figures.py RESULTS_DIR FIGURES_DIR

Reads RESULTS_DIR/{phase,walk-fipm,walk-ipm,...}/ as written by scripts/reproduce.sh and
writes each figure as SVG and PNG into FIGURES_DIR (written beside, then renamed into place).
Figures whose inputs are missing are skipped with a note.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "fipm"  # deterministic SVG ids
import matplotlib.pyplot as plt  # noqa: E402

G = 9.81
DESIRED = dict(color="tab:red", linestyle="--", linewidth=1.2)
ACTUAL = dict(color="tab:blue", linewidth=1.0)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}
    cols = {k: [] for k in rows[0]}
    for r in rows:
        for k, v in r.items():
            cols[k].append(v)
    return cols


def floats(col):
    return [float(v) for v in col]


def save(fig, out_dir, name):
    for ext in ("svg", "png"):
        final = os.path.join(out_dir, f"{name}.{ext}")
        tmp = os.path.join(out_dir, f".{name}.partial.{ext}")
        fig.savefig(tmp, dpi=130, metadata={"Date": None} if ext == "svg" else {"Software": None})
        os.replace(tmp, final)
    plt.close(fig)
    print(f"figures: {name}.svg/.png")


def iso_curves(ax, levels, z0, xlim, label=True, **style):
    """Orbit-energy curves E = xdot^2/2 - g/(2 z0) x^2 (eq. 28)."""
    n = 400
    w2 = G / z0
    for e in levels:
        for sign in (1, -1):
            xs, vs = [], []
            for i in range(n + 1):
                x = xlim[0] + (xlim[1] - xlim[0]) * i / n
                v2 = 2 * e + w2 * x * x
                if v2 >= 0:
                    xs.append(x)
                    vs.append(sign * math.sqrt(v2))
                elif xs:
                    ax.plot(xs, vs, **style)
                    xs, vs = [], []
            if xs:
                ax.plot(xs, vs, **style)
        if label:
            x_l = xlim[1] * 0.92
            v_l = math.sqrt(max(2 * e + w2 * x_l * x_l, 0))
            ax.annotate(f"E={e:g}", (x_l, v_l), fontsize=7, color=style.get("color", "k"))


def figure6(out_dir, z0=0.7):
    fig, ax = plt.subplots(figsize=(6, 5))
    iso_curves(ax, [0, 0.3, 0.6, 0.9, -0.3, -0.6, -0.9], z0, (-0.6, 0.6), color="0.3", linewidth=0.9)
    ax.axhline(0, color="k", linewidth=0.5)
    ax.axvline(0, color="k", linewidth=0.5)
    for q, (x, y) in {"I": (0.35, 1.5), "II": (-0.45, 1.5), "III": (-0.45, -1.5), "IV": (0.35, -1.5)}.items():
        ax.text(x, y, q, fontsize=11)
    ax.set_xlim(-0.6, 0.6)
    ax.set_ylim(-2.0, 2.0)
    ax.set_xlabel("x_st (m)")
    ax.set_ylabel("xdot_st (m/s)")
    ax.set_title(f"Figure 6: passive linear inverted pendulum, z0 = {z0} m (eq. 28)")
    save(fig, out_dir, "fig6_phase_plane")


def figure7(results, out_dir, z0=0.7):
    path = os.path.join(results, "phase", "phase.csv")
    if not os.path.exists(path):
        print(f"figures: skip Figure 7 ({path} missing)")
        return
    d = read_csv(path)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    for ax, model, title in zip(axes, ["ipm", "fipm"], ["(a) IPM", "(b) FIPM"]):
        idx = [i for i, m in enumerate(d["model"]) if m == model]
        x = [float(d["x"][i]) for i in idx]
        v = [float(d["xdot"][i]) for i in idx]
        ev = [d["event"][i] for i in idx]
        iso_curves(ax, [0.1, 0.05, 0.03, 0.003, 0.0, -0.003], z0, (-0.35, 0.35), color="0.75", linewidth=0.7)
        # Break the line at touchdowns: the state jumps to the new ankle (C -> D).
        start = 0
        for k in range(1, len(x) + 1):
            if k == len(x) or ev[k] == "TD":
                ax.plot(x[start:k], v[start:k], color="tab:blue", linewidth=1.1)
                if k < len(x):
                    ax.plot([x[k - 1], x[k]], [v[k - 1], v[k]], color="tab:blue", linestyle=":", linewidth=0.8)
                start = k
        for k, e in enumerate(ev):
            if e in ("A", "F", "O"):
                ax.plot(x[k - 1], v[k - 1], "ko", markersize=4)
                offset = {"A": (-14, 4), "F": (-14, -12), "O": (-14, 4)}[e]
                ax.annotate(e, (x[k - 1], v[k - 1]), xytext=offset, textcoords="offset points", fontsize=10)
                ax.plot(x[k], v[k], "k^", markersize=4)
            elif e == "TD":
                ax.plot(x[k], v[k], "s", color="tab:orange", markersize=3)
        ax.axhline(0, color="k", linewidth=0.5)
        ax.axvline(0, color="k", linewidth=0.5)
        ax.set_xlim(-0.35, 0.35)
        ax.set_ylim(-0.8, 0.8)
        ax.set_xlabel("x_st: COM relative to the stance ankle (m)")
        ax.set_title(title)
    axes[0].set_ylabel("xdot_st (m/s)")
    fig.suptitle(
        "Figure 7: IPM versus FIPM in the phase plane (reduced model, fipm phase-plane)\n"
        "pushes A, F, O: dot before, triangle after; squares: touchdowns; grey: E = 0.1, 0.05, 0.03, 0.003, 0, -0.003",
        fontsize=10,
    )
    save(fig, out_dir, "fig7_ipm_vs_fipm")


def figure12(results, out_dir, mode):
    path = os.path.join(results, f"walk-{mode}", "trace.csv")
    if not os.path.exists(path):
        print(f"figures: skip Figure 12 {mode} ({path} missing)")
        return
    d = read_csv(path)
    t = floats(d["t"])
    x = floats(d["x"])
    vd = floats(d["vx_des"])
    x_des = [x[0]]
    for i in range(1, len(t)):
        x_des.append(x_des[-1] + vd[i - 1] * (t[i] - t[i - 1]))
    z = floats(d["z"])
    z_target = z[0]
    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    ax[0].plot(t, x_des, **DESIRED, label="desired (integral of v_d)")
    ax[0].plot(t, x, **ACTUAL, label="actual")
    ax[0].set_ylabel("(a) distance (m)")
    ax[1].plot(t, vd, **DESIRED, label="v_d")
    ax[1].plot(t, floats(d["vx"]), **ACTUAL, label="actual")
    ax[1].set_ylabel("(b) velocity (m/s)")
    ax[2].plot(t, [z_target * 1000] * len(t), **DESIRED, label="target")
    ax[2].plot(t, [v * 1000 for v in z], **ACTUAL, label="actual")
    ax[2].set_ylabel("(c) trunk COM height (mm)")
    ax[3].plot(t, [0.0] * len(t), **DESIRED, label="target")
    ax[3].plot(t, floats(d["pitch"]), **ACTUAL, label="actual")
    ax[3].set_ylabel("(d) pitch (rad)")
    ax[3].set_xlabel("t (s)")
    for a in ax:
        a.legend(loc="upper right", fontsize=7)
        a.grid(alpha=0.3)
    fig.suptitle(f"Figure 12: velocity tracking, {mode.upper()} (fipm run walk --mode {mode})")
    fig.tight_layout()
    save(fig, out_dir, f"fig12_walk_{mode}")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    results, out_dir = sys.argv[1], sys.argv[2]
    if not os.path.isdir(results):
        sys.exit(f"figures: results folder {results!r} does not exist (run scripts/reproduce.sh)")
    os.makedirs(out_dir, exist_ok=True)
    figure6(out_dir)
    figure7(results, out_dir)
    for mode in ("fipm", "ipm"):
        figure12(results, out_dir, mode)


if __name__ == "__main__":
    main()
