#!/usr/bin/python3
"""Regenerates the figures from the CSV traces of a results folder, or plots one run.

usage: scripts/figures.py RESULTS_DIR FIGURES_DIR
       scripts/figures.py run RUN_DIR [OUT_DIR]

The first form reads RESULTS_DIR/{phase,walk-fipm,walk-ipm,...}/ as written by
scripts/reproduce.sh and writes each figure as SVG and PNG into FIGURES_DIR (written beside,
then renamed into place); figures whose inputs are missing are skipped with a note.
The second plots any folder `fipm run --out` wrote (displacement, velocity, height, pitch,
stance ZMP against time) into OUT_DIR (default RUN_DIR) as run.svg and run.png.
Run with Debian's /usr/bin/python3 and python3-matplotlib (scripts/setup.sh installs it).
"""
import csv
import json
import math
import os
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "fipm"  # deterministic SVG ids
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from outfile import save_figure  # noqa: E402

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
        save_figure(
            fig,
            os.path.join(out_dir, f"{name}.{ext}"),
            dpi=130,
            metadata={"Date": None} if ext == "svg" else {"Software": None},
        )
    plt.close(fig)
    print(f"figures: {name}.svg/.png", file=sys.stderr)


def iso_curves(ax, levels, z0, xlim, label=True, ylim=(-2.0, 2.0), **style):
    """Orbit-energy curves E = xdot^2/2 - g/(2 z0) x^2 (eq. 28). E > 0 is drawn as xdot(x),
    E < 0 as x(xdot), so that neither has a gap at its turning point."""
    n = 400
    w2 = G / z0
    for e in levels:
        for sign in (1, -1):
            if e >= 0:
                xs = [xlim[0] + (xlim[1] - xlim[0]) * i / n for i in range(n + 1)]
                vs = [sign * math.sqrt(2 * e + w2 * x * x) for x in xs]
            else:
                vs = [ylim[0] + (ylim[1] - ylim[0]) * i / n for i in range(n + 1)]
                xs = [sign * math.sqrt((v * v - 2 * e) / w2) for v in vs]
            ax.plot(xs, vs, **style)
        if label and e != 0:
            # Where the orbit crosses an axis: xdot = sqrt(2E) at x = 0 for E > 0, x =
            # sqrt(-2E z0 / g) at rest for E < 0 (written upright beside it: those sit close).
            if e > 0:
                ax.annotate(f"E = {e:g} J/kg", (0.0, math.sqrt(2 * e)), xytext=(3, 2), textcoords="offset points", fontsize=7, color="0.3")
            else:
                ax.annotate(f"E = {e:g} J/kg", (math.sqrt(-2 * e / w2), 0.0), xytext=(-11, 4), textcoords="offset points", fontsize=7, color="0.3", rotation=90, va="bottom")


def direction_arrows(ax, levels, z0, **style):
    """Arrows along the orbits in the direction of motion: xdot' = x'' = (g / z0) x."""
    w2 = G / z0
    for e in levels:
        for sx in (1, -1):
            for sv in (1, -1):
                if e > 0:
                    x = 0.15 * sx
                    v = sv * math.sqrt(2 * e + w2 * x * x)
                elif e < 0:
                    v = 1.0 * sv
                    x = sx * math.sqrt((v * v - 2 * e) / w2)
                else:
                    x = 0.3 * sx
                    v = sv * math.sqrt(w2) * abs(x)
                dx, dv = v, w2 * x
                norm = math.hypot(dx / 1.2, dv / 4.0)
                ax.annotate("", (x + 0.02 * dx / norm, v + 0.067 * dv / norm), (x, v), arrowprops=dict(arrowstyle="->", **style))


def figure6(out_dir, z0):
    fig, ax = plt.subplots(figsize=(6.5, 5.2))
    iso_curves(ax, [0, 0.3, 0.6, 0.9, -0.3, -0.6, -0.9], z0, (-0.6, 0.6), color="0.3", linewidth=0.9)
    direction_arrows(ax, [0.3, 0.0, -0.3], z0, color="0.15", linewidth=1.0)
    ax.axhline(0, color="k", linewidth=0.5)
    ax.axvline(0, color="k", linewidth=0.5)
    for q, (x, y) in {"I": (0.45, 1.6), "II": (-0.5, 1.6), "III": (-0.5, -1.7), "IV": (0.45, -1.7)}.items():
        ax.text(x, y, q, fontsize=11)
    ax.set_xlim(-0.6, 0.6)
    ax.set_ylim(-2.0, 2.0)
    ax.set_xlabel("x_st: COM relative to the stance ankle (m)")
    ax.set_ylabel("xdot_st (m/s)")
    ax.set_title(f"Figure 6: passive linear inverted pendulum, z0 = {z0} m (eq. 28);\norbital energy E = xdot^2/2 - g x^2/(2 z0), arrows: direction of motion", fontsize=9)
    fig.tight_layout()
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


PUSH_COLORS = {"A": "tab:red", "F": "tab:green", "O": "tab:purple"}
# Touchdowns drawn after each push in Figure 7.
STEPS = 3


def figure7(results, out_dir, z0, folder, name, laws):
    path = os.path.join(results, folder, "phase.csv")
    if not os.path.exists(path):
        print(f"figures: skip {name} ({path} missing)")
        return
    d = read_csv(path)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    for ax, model, title in zip(axes, ["ipm", "fipm"], ["(a) IPM", "(b) FIPM"]):
        iso_curves(ax, [e for e in PHASE_LEVELS if e >= 0.03], z0, (-0.35, 0.35), color="0.75", linewidth=0.7)
        iso_curves(ax, [e for e in PHASE_LEVELS if e < 0.03], z0, (-0.35, 0.35), label=False, color="0.75", linewidth=0.7)
        # Each push is its own episode from the paper's state (A, F: approaching on E = 0;
        # O: at rest over the support); its first row is the state before the push.
        for push, color in PUSH_COLORS.items():
            idx = [i for i, m in enumerate(d["model"]) if m == model and d["push"][i] == push]
            x = [float(d["x"][i]) for i in idx]
            v = [float(d["xdot"][i]) for i in idx]
            ev = [d["event"][i] for i in idx]
            if not idx:
                continue
            # The first STEPS touchdowns after the push: later steps pile up unreadably on the
            # IPM's side (it keeps stepping), and the paper's figure shows the first ones.
            tds_all = [k for k, e in enumerate(ev) if e == "TD"]
            if len(tds_all) > STEPS:
                cut = tds_all[STEPS]
                x, v, ev = x[:cut], v[:cut], ev[:cut]
            plot_broken(ax, x[1:], v[1:], ev[1:], color, linewidth=1.0, jumps=True, label=f"after {push}")
            ax.plot([x[0], x[1]], [v[0], v[1]], color=color, linewidth=1.0)
            ax.plot(x[0], v[0], "ko", markersize=4)
            ax.plot(x[1], v[1], "k^", markersize=4)
            offset = {"A": (-30, 18), "F": (-30, -22), "O": (22, 18)}[push]
            ax.annotate(push, (x[0], v[0]), xytext=offset, textcoords="offset points", fontsize=10,
                        fontweight="bold", arrowprops=dict(arrowstyle="-", color="0.4", linewidth=0.6))
            tds = [k for k, e in enumerate(ev) if e == "TD"]
            ax.plot([x[k] for k in tds], [v[k] for k in tds], "s", color=color, markersize=3)
        finish_phase_axes(ax, title)
        ax.legend(fontsize=7, loc="lower right")
    axes[0].set_ylabel("xdot_st: COM velocity (m/s)")
    fig.suptitle(
        f"Figure 7: IPM versus FIPM in the phase plane, reduced model on {laws} (fipm phase-plane), the first {STEPS} steps after each push.\n"
        "A, F, O: the pushes, each from the paper's state (dot: before, triangle: after); squares: touchdowns, dotted: the jump to the new ankle.\n"
        "Grey: orbits of orbital energy E = xdot^2/2 - g x^2/(2 z0) about the stance ankle (eq. 28), the one definition drawn and labelled.",
        fontsize=9,
    )
    fig.subplots_adjust(top=0.83)
    save(fig, out_dir, name)


def figure7_mujoco(results, out_dir, z0):
    path = os.path.join(results, "phase-default", "mujoco.csv")
    if not os.path.exists(path):
        print(f"figures: skip Figure 7 MuJoCo overlay ({path} missing)")
        return
    d = read_csv(path)
    with open(os.path.join(results, "phase-default", "mujoco-summary.json")) as f:
        summary = json.load(f)
    fell = {(c["push"], c["model"]): c["fell"] for c in summary}
    before = {(c["push"], c["model"]): c["before_push"] for c in summary}
    paper = {c["push"]: c["paper_state"] for c in summary}
    colors = PUSH_COLORS
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    for ax, model, title in zip(axes, ["ipm", "fipm"], ["(c) IPM", "(d) FIPM"]):
        iso_curves(ax, PHASE_LEVELS, z0, (-0.35, 0.35), label=False, color="0.8", linewidth=0.6)
        for push, color in colors.items():
            for source, style in (("mujoco", "-"), ("reduced", "--")):
                idx = [i for i in range(len(d["t"])) if d["model"][i] == model and d["push"][i] == push and d["source"][i] == source]
                x = [float(d["x"][i]) for i in idx]
                v = [float(d["xdot"][i]) for i in idx]
                ev = [d["event"][i] for i in idx]
                falls = " (fell)" if source == "mujoco" and fell.get((push, model)) else ""
                plot_broken(ax, x, v, ev, color, style=style, linewidth=0.9, label=f"{push} {source}{falls}")
                if idx and source == "mujoco":
                    ax.plot(x[0], v[0], "o", color=color, markersize=4)
            # Where the push started: the state found (triangle) and the paper's (cross).
            b = before.get((push, model))
            if b and b[0] is not None:
                ax.plot(b[0], b[1], "^", color=color, markersize=6)
            if push in paper:
                ax.plot(paper[push][0], paper[push][1], "x", color=color, markersize=8, mew=1.5)
        finish_phase_axes(ax, title)
        ax.legend(fontsize=7, loc="lower right")
    axes[0].set_ylabel("xdot_st: COM velocity (m/s)")
    fig.suptitle(
        "Figure 7 beyond the paper: the whole robot in MuJoCo (solid, the controller's view) pushed by A, F, O from the paper's states\n"
        "(x: the paper's; triangle: the tick nearest it, A and F while a walk at 0.2 m/s stops, O stepping in place at rest), and the\n"
        "reduced model's prediction from the state after the push (dashed); dots: state after the push",
        fontsize=10,
    )
    fig.subplots_adjust(top=0.82)
    save(fig, out_dir, "fig7_mujoco_vs_reduced")


MODE_COLORS = {"fipm": "tab:blue", "ipm": "tab:orange", "capture-point": "tab:green"}
# Figure 14's touchdown markers, one per mode (filled for the FIPM).
MODE_MARKERS = {"fipm": "o", "ipm": "s", "capture-point": "^"}
# Figure 12's height (mm) and pitch (rad) axes: this far either side of the target.
HEIGHT_SPAN = 40
PITCH_SPAN = 0.15


def load_compare(results, name):
    """The runs of a `fipm compare` folder (results/NAME, which scripts/reproduce.sh writes):
    per run, its overlay columns (t, x, vx, z, pitch, zmp: every tick, as its trace has them),
    its summary, its folder and its mode, in the order compared; None if the folder is missing."""
    folder = os.path.join(results, name)
    if not os.path.exists(os.path.join(folder, "runs.csv")):
        print(f"figures: {folder} missing (fipm compare ... --out {folder})", file=sys.stderr)
        return None
    with open(os.path.join(folder, "runs.csv"), newline="") as f:
        runs = list(csv.DictReader(f))
    series = {r["label"]: {} for r in runs}
    with open(os.path.join(folder, "overlay.csv"), newline="") as f:
        for row in csv.DictReader(f):
            d = series[row["label"]]
            for k, v in row.items():
                if k != "label":
                    d.setdefault(k, []).append(v)
    out = []
    for r in runs:
        with open(os.path.join(r["folder"], "summary.json")) as f:
            summary = json.load(f)
        out.append((series[r["label"]], summary, r["folder"], r["mode"]))
    return out


def sole(robot, base):
    """The heel and toe (m from the ankle) of the run in folder `base`: the model file's
    (`robot`, from info.json) scaled by the run's `[robot]` (its config.toml)."""
    with open(os.path.join(base, "config.toml"), "rb") as f:
        r = tomllib.load(f).get("robot", {})
    return robot["heel"] * r.get("heel_scale", 1.0), robot["toe"] * r.get("toe_scale", 1.0)


def run_label(summary, gains):
    s = summary["mode"].upper() + (f", {gains}" if gains else "")
    return s + (f" (fell at {summary['fall_time']:.2f} s)" if summary["fell"] else "")


def modes_named(modes):
    """The modes a figure shows, in its order, each once: "IPM, FIPM and CAPTURE-POINT"."""
    names = []
    for m in modes:
        if m.upper() not in names:
            names.append(m.upper())
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def mark_fall(ax, d, summary, ys, color):
    """Where a run fell: an x at its last logged value, and a vertical line at the time (the
    value may lie beyond a clipped axis): a fall is a result, drawn."""
    if summary["fell"] and ys:
        ax.plot(float(d["t"][-1]), ys[-1], "x", color=color, markersize=9, markeredgewidth=2, clip_on=True)
        ax.axvline(float(summary["fall_time"]), color=color, linestyle="-.", linewidth=0.8)


def figure12(results, out_dir, robot, preset="default"):
    """Both modes on the same axes and time span; on our laws each at its default and at its
    own tuned gains (studies/tuned-*.toml)."""
    prefix = "paper-" if preset == "paper" else ""
    compared = load_compare(results, f"compare-{prefix}walk")
    if not compared:
        print(f"figures: skip Figure 12 ({preset})")
        return
    # The runs fipm compare read, in its order; a folder named tuned-* ran its mode's tuned gains.
    loaded = []
    for d, summary, base, m in compared:
        tuned = os.path.basename(os.path.normpath(base)).startswith("tuned-")
        gains = "tuned gains" if tuned else ("default gains" if not prefix else "")
        loaded.append(((d, summary, base), m, gains, "--" if tuned else "-"))
    fig, ax = plt.subplots(4, 1, figsize=(10.5, 9.5), sharex=True)
    # The desired motion is the profile's, the same for every run: drawn once, from the
    # longest run (a fallen run's trace stops at the fall).
    longest = max(loaded, key=lambda r: len(r[0][0]["t"]))[0]
    ref = longest[0]
    t = floats(ref["t"])
    vd = floats(read_csv(os.path.join(longest[2], "trace.csv"))["vx_des"])
    x_des = [float(ref["x"][0])]
    for i in range(1, len(t)):
        x_des.append(x_des[-1] + vd[i - 1] * (t[i] - t[i - 1]))
    z_target = float(ref["z"][0]) * 1000
    ax[0].plot(t, x_des, color="k", linestyle=":", linewidth=1.2, label="desired (integral of v_d)")
    ax[1].plot(t, vd, color="k", linestyle=":", linewidth=1.2, label="v_d")
    ax[2].axhline(z_target, color="k", linestyle=":", linewidth=1.0, label=f"standing height ({z_target:.0f} mm)")
    ax[3].axhline(0, color="k", linestyle=":", linewidth=1.0, label="target (0)")
    for (d, summary, _), m, gains, ls in loaded:
        tt = floats(d["t"])
        style = dict(color=MODE_COLORS[m], linestyle=ls, linewidth=0.9, label=run_label(summary, gains))
        for a, ys in ((ax[0], floats(d["x"])), (ax[1], floats(d["vx"])), (ax[2], [v * 1000 for v in floats(d["z"])]), (ax[3], floats(d["pitch"]))):
            a.plot(tt, ys, **style)
            mark_fall(a, d, summary, ys, MODE_COLORS[m])
    ax[0].set_ylabel("(a) distance (m)")
    ax[1].set_ylabel("(b) velocity (m/s)")
    # The paper's 700 mm is z0, the pendulum's height above the ankle; the trace's z is the
    # trunk COM above the floor.
    ax[2].set_ylabel(f"(c) trunk COM height above\nthe floor (mm, +-{HEIGHT_SPAN} shown)")
    ax[2].text(0.01, 0.04, f"the paper's z0 = 700 mm is the COM above the ankle, which is H = {robot['foot_height'] * 1000:.0f} mm above the floor (fipm info)",
               transform=ax[2].transAxes, fontsize=7, color="0.3")
    ax[3].set_ylabel(f"(d) pitch (rad, +-{PITCH_SPAN} shown)")
    ax[3].set_xlabel("t (s)")
    ax[0].set_xlim(t[0], t[-1])
    # A fall drags height and pitch far off; the axes keep the walking runs' scale.
    ax[2].set_ylim(z_target - HEIGHT_SPAN, z_target + HEIGHT_SPAN)
    ax[3].set_ylim(-PITCH_SPAN, PITCH_SPAN)
    for a in ax:
        a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
        a.grid(alpha=0.3)
    laws = "the paper's laws (--preset paper)" if preset == "paper" else "our default laws, each mode at its default and its own tuned gains"
    fig.suptitle(f"Figure 12: velocity tracking over the paper's session (fipm run walk), {modes_named(m for _, m, _, _ in loaded)},\n{laws}" + ("; x and dash-dot line: a fall" if any(summary["fell"] for (_, summary, _), _, _, _ in loaded) else ""), fontsize=10)
    fig.tight_layout()
    save(fig, out_dir, f"fig12_{prefix.replace('-', '_')}walk")


def figure14(results, out_dir, robot, preset="default"):
    """Both modes on the same axes and limits."""
    prefix = "paper-" if preset == "paper" else ""
    compared = load_compare(results, f"compare-{prefix}dumbbell")
    if not compared:
        print(f"figures: skip Figure 14 ({preset})")
        return
    loaded = [((d, summary, base), m) for d, summary, base, m in compared]
    fig, ax = plt.subplots(4, 1, figsize=(10.5, 9), sharex=True)
    impact = None
    for (d, summary, base), m in loaded:
        c = MODE_COLORS[m]
        t = floats(d["t"])
        x0 = float(d["x"][0])
        db = read_csv(os.path.join(base, "dumbbell.csv"))
        hit = next((tt for tt, f in zip(floats(db["t"]), floats(db["fx_on_robot"])) if abs(f) > 1.0), None)
        impact = hit if impact is None else impact
        label = run_label(summary, "")
        xs = [float(v) - x0 for v in d["x"]]
        ax[0].plot(t, xs, color=c, linewidth=1.0, label=label)
        mark_fall(ax[0], d, summary, xs, c)
        ax[1].plot(t, floats(d["vx"]), color=c, linewidth=1.0, label=label)
        # Dots, as in Figure 15: the CoP's one-tick jumps at load changes are not joined.
        ax[2].plot(t, [float(v) * 1000 for v in d["zmp"]], ".", color=c, markersize=1.2, label=f"{m.upper()} stance CoP (contact forces)")
        st = read_csv(os.path.join(base, "steps.csv"))
        if st:
            ax[3].plot(floats(st["t"]), [float(v) * 1000 for v in st["foot_error"]], MODE_MARKERS[m], color=c, markersize=4,
                       mfc=c if m == "fipm" else "none", label=f"{m.upper()} at each touchdown")
    ax[0].axhline(0, color="k", linestyle=":", linewidth=1.0, label="desired (where it stood)")
    ax[1].axhline(0, color="k", linestyle=":", linewidth=1.0, label="v_d = 0")
    # The sole these runs stood on: the model file's (info.json) as their [robot] scales made it.
    heel, toe = (v * 1000 for v in sole(robot, loaded[0][0][2]))
    ax[2].axhline(heel, color="k", linewidth=0.6, linestyle=":", label=f"heel / toe ({heel:+.0f} / {toe:+.0f} mm)")
    ax[2].axhline(toe, color="k", linewidth=0.6, linestyle=":")
    ax[3].axhline(0, color="k", linewidth=0.5)
    ax[0].set_ylabel("(a) distance from\nthe start (m)")
    ax[1].set_ylabel("(b) velocity (m/s)")
    ax[2].set_ylabel("(c) stance ZMP,\nfrom the ankle (mm)")
    ax[3].set_ylabel("(d) two-foot error:\nplaced minus neutral (mm)")
    ax[3].set_xlabel("t (s)")
    # The sign, for either direction of impact: positive is ahead of the neutral point.
    ax[3].text(1.02, 0.02, "positive: the foot placed\nahead of the neutral point\n(brakes a forward motion,\nspeeds up a backward one)",
               transform=ax[3].transAxes, fontsize=7, color="0.3", va="bottom")
    for a in ax:
        if impact is not None:
            a.axvline(impact, color="tab:red", linewidth=0.8, alpha=0.6)
        a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False, markerscale=3 if a is ax[2] else 1)
        a.grid(alpha=0.3)
    laws = "the paper's laws (--preset paper)" if preset == "paper" else "our default laws"
    fig.suptitle(f"Figure 14: dumbbell impact while stepping in place (fipm run dumbbell),\n{modes_named(m for _, m in loaded)}, {laws}; red line: impact", fontsize=10)
    fig.tight_layout()
    save(fig, out_dir, f"fig14_{prefix.replace('-', '_')}dumbbell")


def figure11(results, out_dir):
    path = os.path.join(results, "workspace", "figure11.csv")
    if not os.path.exists(path):
        print(f"figures: skip Figure 11 ({path} missing)")
        return
    rows = read_csv(path)
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for a, sweep, col, label in ((ax[0], "pitch", "pitch", "(a) body pitch (rad)"),
                                 (ax[1], "height", "z", "(b) body height z_st (mm)")):
        pick = [i for i, s in enumerate(rows["sweep"]) if s == sweep and rows["x_sw_min"][i] != ""]
        scale = 1000.0 if sweep == "height" else 1.0
        xs = [float(rows[col][i]) * scale for i in pick]
        a.plot(xs, [float(rows["x_sw_max"][i]) * 1000 for i in pick], color="tab:blue", label="largest x_sw (model)")
        a.plot(xs, [float(rows["x_sw_min"][i]) * 1000 for i in pick], color="tab:orange", label="smallest x_sw (model)")
        for v in (-200, 200):
            a.axhline(v, color="k", linestyle=":", linewidth=0.8,
                      label="paper: -200 / +200 mm at pitch 0, 700 mm" if v > 0 else None)
        if sweep == "height":
            a.axvline(684, color="tab:red", linewidth=0.8, label="paper: range falls below 684 mm")
        a.set_xlabel(label)
        a.set_ylabel("swing foot placement x_sw (mm)")
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="best")
    fig.suptitle("Figure 11: x_sw range from the model's joint limits (fipm workspace), against the paper's numbers")
    fig.tight_layout()
    save(fig, out_dir, "fig11_workspace")


def figure13(results, out_dir):
    base = os.path.join(results, "dumbbell-fipm-stills")
    stills = sorted(f for f in os.listdir(base) if f.startswith("still-") and f.endswith(".png")) if os.path.isdir(base) else []
    if not stills:
        print(f"figures: skip Figure 13 (no stills in {base}: fipm render ... --stills)")
        return
    first = mpimg.imread(os.path.join(base, stills[0]))
    aspect = first.shape[1] / first.shape[0]
    fig, axes = plt.subplots(1, len(stills), figsize=(3.0 * aspect * len(stills), 3.0 + 0.9))
    for ax, name in zip(axes, stills):
        ax.imshow(mpimg.imread(os.path.join(base, name)))
        ax.set_title(f"t = {int(name[6:12]) / 1000:.2f} s", fontsize=9)
        ax.axis("off")
    with open(os.path.join(results, "dumbbell-fipm", "config.toml")) as f:
        catch = next((ln.split("=")[1].strip() for ln in f if ln.strip().startswith("catch_after")), "?")
    fig.suptitle("Figure 13: the 2 s after the dumbbell's release, FIPM, rendered by MuJoCo from qpos.csv (fipm render --stills); stance leg orange, swing leg blue.\n"
                 f"The dumbbell is back up in the last frames: the experimenter's catch ({catch} s after the first contact) returns it to its pulled-up pose in one tick.",
                 fontsize=9)
    fig.subplots_adjust(left=0.005, right=0.995, bottom=0.01, top=0.80, wspace=0.02)
    save(fig, out_dir, "fig13_dumbbell_timelapse")


FIG15_ROWS = [
    ("push-fwd", "(a) 150 N push on the trunk"),
    ("kick", "(b) 100 N kick on the left calf"),
    ("snow-walk", "(c) walking on snow"),
    ("stones-walk", "(d) walking over stones"),
]
MODE_STYLE = {m: dict(color=c, linewidth=0.9) for m, c in MODE_COLORS.items()}


def desired_x(t, vd, x0):
    x = [x0]
    for i in range(1, len(t)):
        x.append(x[-1] + vd[i - 1] * (t[i] - t[i - 1]))
    return x


def figure15(results, out_dir):
    # The paper's two modes in every row; the capture-point baseline beside them where it ran.
    rows = [(name, title) for name, title in FIG15_ROWS if all(os.path.exists(os.path.join(results, f"{name}-{m}", "trace.csv")) for m in ("fipm", "ipm"))]
    if not rows:
        print("figures: skip Figure 15 (no push/kick/snow/stones runs in both modes)")
        return
    shown = [m for m in MODE_STYLE if all(os.path.exists(os.path.join(results, f"{name}-{m}", "trace.csv")) for name, _ in rows)]
    fig, ax = plt.subplots(len(rows), 3, figsize=(14, 2.6 * len(rows)), squeeze=False)
    for r, (name, title) in enumerate(rows):
        for mode in shown:
            style = MODE_STYLE[mode]
            base = os.path.join(results, f"{name}-{mode}")
            d = read_csv(os.path.join(base, "trace.csv"))
            with open(os.path.join(base, "summary.json")) as f:
                summary = json.load(f)
            t = floats(d["t"])
            x = floats(d["x"])
            vd = floats(d["vx_des"])
            label = mode.upper() + (f" (fell at {summary['fall_time']:.2f} s)" if summary["fell"] else "")
            ax[r][0].plot(t, [v - x[0] for v in x], **style, label=label)
            ax[r][1].plot(t, floats(d["vx"]), **style, label=label)
            # Dots, not a line: the CoP jumps to the toe or heel for a tick as a foot takes
            # or sheds load, and lines joining those jumps hid the stance-phase values.
            ax[r][2].plot(t, [float(v) * 1000 for v in d["zmp"]], ".", color=style["color"], markersize=1.0, label=label)
            if mode == "fipm":
                ax[r][0].plot(t, [v - x[0] for v in desired_x(t, vd, x[0])], **DESIRED, label="desired")
                ax[r][1].plot(t, vd, **DESIRED, label="v_d")
                lo, hi = summary["metrics"]["zmp_limits"]
                for k, lim in enumerate((lo, hi)):
                    ax[r][2].axhline(lim * 1000, color="k", linestyle=":", linewidth=0.6,
                                     label=f"ZMP limits ({lo * 1000:+.0f} / {hi * 1000:+.0f} mm)" if k == 0 else None)
                rec = (summary.get("disturbance") or {}).get("recovery") if isinstance(summary.get("disturbance"), dict) else None
                if rec and rec.get("t") is not None:
                    for a in ax[r]:
                        a.axvline(rec["t"], color="tab:red", linewidth=0.8, alpha=0.6)
        ax[r][0].set_ylabel(f"{title}\ndisplacement (m)", fontsize=9)
        ax[r][1].set_ylabel("velocity (m/s)", fontsize=9)
        ax[r][2].set_ylabel("stance ZMP (mm)", fontsize=9)
        for a in ax[r]:
            a.grid(alpha=0.3)
            a.tick_params(labelsize=9)
        ax[r][2].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False, markerscale=8)
    for a in ax[-1]:
        a.set_xlabel("t (s)")
    colors = ", ".join(f"{m.upper()} ({MODE_COLORS[m].removeprefix('tab:')})" for m in shown)
    fig.suptitle(f"Figure 15: other disturbances, {colors};\nred dashed: desired; red line: the push or kick; stance ZMP from the contact forces (dots)", fontsize=10)
    fig.tight_layout()
    save(fig, out_dir, "fig15_disturbances")


def plot_run(run_dir, out_dir):
    """Any run folder: what its trace holds, against time."""
    trace = os.path.join(run_dir, "trace.csv")
    if not os.path.exists(trace) or not os.path.exists(os.path.join(run_dir, "summary.json")):
        sys.exit(f"figures: {run_dir!r} is not a finished run folder (no trace.csv and summary.json)")
    with open(os.path.join(run_dir, "summary.json")) as f:
        summary = json.load(f)
    d = read_csv(trace)
    t = floats(d["t"])
    x = floats(d["x"])
    vd = floats(d["vx_des"])
    fig, ax = plt.subplots(5, 1, figsize=(10, 11), sharex=True)
    ax[0].plot(t, [v - x[0] for v in desired_x(t, vd, x[0])], **DESIRED, label="desired (integral of v_d)")
    ax[0].plot(t, [v - x[0] for v in x], **ACTUAL, label="actual")
    ax[0].set_ylabel("displacement (m)")
    ax[1].plot(t, vd, **DESIRED, label="v_d")
    ax[1].plot(t, floats(d["vx"]), **ACTUAL, label="actual")
    ax[1].set_ylabel("velocity (m/s)")
    z_target = summary["metrics"].get("z_target")
    if z_target is not None:
        ax[2].axhline(z_target * 1000, **DESIRED, label="target")
    ax[2].plot(t, [v * 1000 for v in floats(d["z"])], **ACTUAL, label="actual")
    ax[2].set_ylabel("trunk COM height (mm)")
    ax[3].plot(t, floats(d["pitch"]), **ACTUAL, label="actual")
    ax[3].set_ylabel("pitch (rad)")
    ax[4].plot(t, [float(v) * 1000 for v in d["zmp"]], color="tab:blue", linewidth=0.5, label="stance CoP (contact forces)")
    ax[4].plot(t, [float(v) * 1000 for v in d["zmp_cmd"]], color="tab:green", linewidth=0.5, label="commanded (eq. 9)")
    limits = summary["metrics"].get("zmp_limits")
    if limits:
        for k, lim in enumerate(limits):
            ax[4].axhline(lim * 1000, color="k", linestyle=":", linewidth=0.6, label="ZMP limits" if k == 0 else None)
    ax[4].set_ylabel("stance ZMP (mm)")
    ax[4].set_xlabel("t (s)")
    for a in ax:
        a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
        a.grid(alpha=0.3)
    fell = f"fell at t = {summary['fall_time']:.3f} s" if summary["fell"] else "did not fall"
    fig.suptitle(f"{os.path.basename(os.path.normpath(run_dir))}: {summary['scenario']} ({summary['mode']}), {fell}")
    fig.tight_layout()
    os.makedirs(out_dir, exist_ok=True)
    save(fig, out_dir, "run")


def main():
    if len(sys.argv) in (3, 4) and sys.argv[1] == "run":
        run_dir = sys.argv[2]
        plot_run(run_dir, sys.argv[3] if len(sys.argv) == 4 else run_dir)
        return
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
        figure7(results, out_dir, z0, "phase", "fig7_ipm_vs_fipm", "the paper's laws, --preset paper")
        figure7(results, out_dir, z0, "phase-default", "fig7_default_laws", "our default laws")
        figure7_mujoco(results, out_dir, z0)
    else:
        print(f"figures: skip Figures 6 and 7 ({phase_summary} missing)")
    for preset in ("paper", "default"):
        figure12(results, out_dir, info["robot"], preset)
        figure14(results, out_dir, info["robot"], preset)
    figure11(results, out_dir)
    figure13(results, out_dir)
    figure15(results, out_dir)


if __name__ == "__main__":
    main()
