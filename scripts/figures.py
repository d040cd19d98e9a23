#!/usr/bin/env python3
"""Regenerates the figures from the CSV traces of a results folder.

usage: scripts/figures.py RESULTS_DIR FIGURES_DIR

Reads RESULTS_DIR/{phase,walk-fipm,walk-ipm,...}/ as written by scripts/reproduce.sh and
writes each figure as SVG and PNG into FIGURES_DIR (written beside, then renamed into place).
Figures whose inputs are missing are skipped with a note.
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "fipm"  # deterministic SVG ids
import matplotlib.pyplot as plt  # noqa: E402

G = None  # gravity, m/s^2, read from the run's info.json (the model's) by main()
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


def figure6(out_dir, z0):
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


PHASE_LEVELS = [0.1, 0.05, 0.03, 0.003, 0.0, -0.003]


def plot_broken(ax, x, v, ev, color, style="-", linewidth=1.0, jumps=False, label=None):
    """Draws a phase trajectory broken at touchdowns ("TD"), where the state jumps to the new
    ankle (C -> D in Figure 7); `jumps` joins the two sides with a dotted line."""
    start = 0
    for k in range(1, len(x) + 1):
        if k == len(x) or ev[k] == "TD":
            last = k == len(x)
            ax.plot(x[start:k], v[start:k], style, color=color, linewidth=linewidth, label=label if last else None)
            if jumps and not last:
                ax.plot([x[k - 1], x[k]], [v[k - 1], v[k]], color=color, linestyle=":", linewidth=0.8)
            start = k


def finish_phase_axes(ax, title):
    ax.axhline(0, color="k", linewidth=0.5)
    ax.axvline(0, color="k", linewidth=0.5)
    ax.set_xlim(-0.35, 0.35)
    ax.set_ylim(-0.8, 0.8)
    ax.set_xlabel("x_st: COM relative to the stance ankle (m)")
    ax.set_title(title)


def figure7(results, out_dir, z0):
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
        iso_curves(ax, PHASE_LEVELS, z0, (-0.35, 0.35), color="0.75", linewidth=0.7)
        plot_broken(ax, x, v, ev, "tab:blue", linewidth=1.1, jumps=True)
        for k, e in enumerate(ev):
            if e in ("A", "F", "O"):
                ax.plot(x[k - 1], v[k - 1], "ko", markersize=4)
                offset = {"A": (-14, 4), "F": (-14, -12), "O": (-14, 4)}[e]
                ax.annotate(e, (x[k - 1], v[k - 1]), xytext=offset, textcoords="offset points", fontsize=10)
                ax.plot(x[k], v[k], "k^", markersize=4)
            elif e == "TD":
                ax.plot(x[k], v[k], "s", color="tab:orange", markersize=3)
        finish_phase_axes(ax, title)
    axes[0].set_ylabel("xdot_st (m/s)")
    fig.suptitle(
        "Figure 7: IPM versus FIPM in the phase plane (reduced model, fipm phase-plane)\n"
        "pushes A, F, O: dot before, triangle after; squares: touchdowns; grey: E = 0.1, 0.05, 0.03, 0.003, 0, -0.003",
        fontsize=10,
    )
    fig.subplots_adjust(top=0.84)
    save(fig, out_dir, "fig7_ipm_vs_fipm")


def figure7_mujoco(results, out_dir, z0):
    path = os.path.join(results, "phase", "mujoco.csv")
    if not os.path.exists(path):
        print(f"figures: skip Figure 7 MuJoCo overlay ({path} missing)")
        return
    d = read_csv(path)
    colors = {"A": "tab:red", "F": "tab:green", "O": "tab:purple"}
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    for ax, model, title in zip(axes, ["ipm", "fipm"], ["(c) IPM", "(d) FIPM"]):
        iso_curves(ax, PHASE_LEVELS, z0, (-0.35, 0.35), label=False, color="0.8", linewidth=0.6)
        for push, color in colors.items():
            for source, style in (("mujoco", "-"), ("reduced", "--")):
                idx = [i for i in range(len(d["t"])) if d["model"][i] == model and d["push"][i] == push and d["source"][i] == source]
                x = [float(d["x"][i]) for i in idx]
                v = [float(d["xdot"][i]) for i in idx]
                ev = [d["event"][i] for i in idx]
                plot_broken(ax, x, v, ev, color, style=style, linewidth=0.9, label=f"{push} {source}")
                if idx and source == "mujoco":
                    ax.plot(x[0], v[0], "o", color=color, markersize=4)
        finish_phase_axes(ax, title)
        ax.legend(fontsize=7, loc="lower right")
    axes[0].set_ylabel("xdot_st (m/s)")
    fig.suptitle(
        "Figure 7 beyond the paper: the whole robot in MuJoCo (solid, the controller's view) pushed by A, F, O while\n"
        "stepping in place, and the reduced model's prediction from the same state (dashed); dots: state after the push",
        fontsize=10,
    )
    fig.subplots_adjust(top=0.84)
    save(fig, out_dir, "fig7_mujoco_vs_reduced")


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


def figure14(results, out_dir, mode, robot):
    base = os.path.join(results, f"dumbbell-{mode}")
    if not os.path.exists(os.path.join(base, "trace.csv")):
        print(f"figures: skip Figure 14 {mode} ({base} missing)")
        return
    d = read_csv(os.path.join(base, "trace.csv"))
    st = read_csv(os.path.join(base, "steps.csv"))
    db = read_csv(os.path.join(base, "dumbbell.csv"))
    t = floats(d["t"])
    x0 = float(d["x"][0])
    tdb = floats(db["t"])
    fx = floats(db["fx_on_robot"])
    impact = next((tt for tt, f in zip(tdb, fx) if abs(f) > 1.0), None)
    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    ax[0].plot(t, [0.0] * len(t), **DESIRED, label="desired")
    ax[0].plot(t, [float(v) - x0 for v in d["x"]], **ACTUAL, label="actual")
    ax[0].set_ylabel("(a) distance (m)")
    ax[1].plot(t, floats(d["vx_des"]), **DESIRED, label="v_d")
    ax[1].plot(t, floats(d["vx"]), **ACTUAL, label="actual")
    ax[1].set_ylabel("(b) velocity (m/s)")
    zmp = [float(v) * 1000 for v in d["zmp"]]
    ax[2].plot(t, zmp, color="tab:blue", linewidth=0.6, label="stance CoP (contact forces)")
    ax[2].plot(t, [float(v) * 1000 for v in d["zmp_cmd"]], color="tab:green", linewidth=0.6, label="commanded (eq. 9)")
    for edge in (robot["heel"] * 1000, robot["toe"] * 1000):
        ax[2].axhline(edge, color="k", linewidth=0.6, linestyle=":")
    ax[2].set_ylabel("(c) stance ZMP (mm)")
    if st:
        ax[3].plot(floats(st["t"]), [float(v) * 1000 for v in st["foot_error"]], "o", color="tab:blue", markersize=4, label="at touchdown")
    ax[3].axhline(0, color="k", linewidth=0.5)
    ax[3].set_ylabel("(d) two-foot error (mm)")
    ax[3].set_xlabel("t (s)")
    for a in ax:
        if impact is not None:
            a.axvline(impact, color="tab:red", linewidth=0.8, alpha=0.6)
        a.legend(loc="upper right", fontsize=7)
        a.grid(alpha=0.3)
    fig.suptitle(f"Figure 14: dumbbell impact while stepping in place, {mode.upper()} (red line: impact)")
    fig.tight_layout()
    save(fig, out_dir, f"fig14_dumbbell_{mode}")


def figure13(results, out_dir, info):
    base = os.path.join(results, "dumbbell-fipm")
    if not os.path.exists(os.path.join(base, "trace.csv")):
        print("figures: skip Figure 13 (dumbbell-fipm missing)")
        return
    robot = info["robot"]
    with open(os.path.join(base, "summary.json")) as f:
        summary = __import__("json").load(f)
    d = read_csv(os.path.join(base, "trace.csv"))
    db = read_csv(os.path.join(base, "dumbbell.csv"))
    release = summary["disturbance"]["config"]["release_time"]
    rope = summary["disturbance"]["config"]["rope"]
    t = floats(d["t"])
    frames = [release + 2.0 * k / 7 for k in range(8)]
    lt, lc, lh, H = robot["l_t"], robot["l_c"], robot["l_h"], robot["foot_height"]
    heel, toe = robot["heel"], robot["toe"]
    fig, axes = plt.subplots(1, len(frames), figsize=(16, 3.6), sharey=True)
    hook = None
    for ax, tf in zip(axes, frames):
        i = min(range(len(t)), key=lambda k: abs(t[k] - tf))
        hx, hz, p = float(d["hip_x"][i]), float(d["hip_z"][i]), float(d["pitch"][i])
        top = (hx + info["trunk_top"] * math.sin(p), hz + info["trunk_top"] * math.cos(p))
        ax.plot([hx, top[0]], [hz, top[1]], color="tab:blue", linewidth=5, solid_capstyle="round")
        for side, color in (("l", "0.2"), ("r", "0.55")):
            qh, qk, qa = (float(d[f"q_{j}_{side}"][i]) for j in ("hip", "knee", "ankle"))
            a_t, a_c = p + qh, p + qh + qk
            knee = (hx - lt * math.sin(a_t), hz - lt * math.cos(a_t))
            ankle = (knee[0] - lc * math.sin(a_c), knee[1] - lc * math.cos(a_c))
            a_f = a_c + qa
            sole = (ankle[0] - H * math.sin(a_f), ankle[1] - H * math.cos(a_f))
            h = (sole[0] + heel * math.cos(a_f), sole[1] - heel * math.sin(a_f))
            to = (sole[0] + toe * math.cos(a_f), sole[1] - toe * math.sin(a_f))
            ax.plot([hx, knee[0], ankle[0]], [hz, knee[1], ankle[1]], color=color, linewidth=2.5)
            ax.plot([ankle[0], h[0], to[0], ankle[0]], [ankle[1], h[1], to[1], ankle[1]], color=color, linewidth=1.5)
        j = min(range(len(db["t"])), key=lambda k: abs(float(db["t"][k]) - tf))
        bx, bz = float(db["x"][j]), float(db["z"][j])
        if hook is None:
            hook = (float(db["x"][0]) - rope * math.sin(math.radians(summary["disturbance"]["config"]["angle_deg"])), None)
        ax.add_patch(plt.Circle((bx, bz), 0.06, color="tab:red"))
        ax.plot([hook[0], bx], [bz + math.sqrt(max(rope * rope - (bx - hook[0]) ** 2, 0)), bz], color="0.6", linewidth=0.8)
        ax.axhline(0, color="k", linewidth=1)
        ax.set_xlim(-0.45, 0.75)
        ax.set_ylim(-0.02, 1.75)
        ax.set_aspect("equal")
        ax.set_title(f"t = {tf:.2f} s", fontsize=9)
        ax.set_xticks([])
    axes[0].set_ylabel("z (m)")
    fig.suptitle("Figure 13: time-lapse of the first 2 s after the dumbbell's release (FIPM), from trace.csv and dumbbell.csv")
    save(fig, out_dir, "fig13_dumbbell_timelapse")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    results, out_dir = sys.argv[1], sys.argv[2]
    if not os.path.isdir(results):
        sys.exit(f"figures: results folder {results!r} does not exist (run scripts/reproduce.sh)")
    os.makedirs(out_dir, exist_ok=True)
    # The model's numbers (gravity, foot, trunk) and the reduced model's pendulum height come
    # from the run's own outputs, never from constants repeated here.
    global G
    with open(os.path.join(results, "info.json")) as f:
        info = json.load(f)
    G = info["robot"]["g"]
    phase_summary = os.path.join(results, "phase", "summary.json")
    if os.path.exists(phase_summary):
        with open(phase_summary) as f:
            z0 = json.load(f)["z0"]
        figure6(out_dir, z0)
        figure7(results, out_dir, z0)
        figure7_mujoco(results, out_dir, z0)
    else:
        print(f"figures: skip Figures 6 and 7 ({phase_summary} missing)")
    for mode in ("fipm", "ipm"):
        figure12(results, out_dir, mode)
        figure14(results, out_dir, mode, info["robot"])
    figure13(results, out_dir, info)


if __name__ == "__main__":
    main()
