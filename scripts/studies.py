#!/usr/bin/python3
"""Tables and figures of the shipped studies (studies/*.toml), from a results folder.

usage: scripts/studies.py RESULTS_DIR FIGURES_DIR > RESULTS_DIR/studies.md

Reads RESULTS_DIR/studies/<study>/results.csv (fipm study run) and RESULTS_DIR/step-*/steps.csv
and RESULTS_DIR/tuned-step-*/steps.csv (touchdown times, for push phases); prints Markdown
tables and writes Figures 16 (push envelope), 17 (dumbbell envelope) and 18 (Monte Carlo) as
SVG and PNG. Studies whose results are missing are skipped with a note.
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from figures import plt, read_csv, save  # noqa: E402

# The paper's two modes and the capture-point baseline (control/src/controller/capture.rs), in every
# table's order; a study that did not run a mode leaves it out (present()).
ALL_MODES = ("ipm", "fipm", "capture-point")
MODES = ALL_MODES
COLORS = {"ipm": "tab:orange", "fipm": "tab:blue", "capture-point": "tab:green"}


def present(rs):
    """Sets MODES to the modes the rows `rs` ran, in ALL_MODES's order."""
    global MODES
    ran = {r["mode"] for r in rs}
    MODES = tuple(m for m in ALL_MODES if m in ran)
    return MODES


def study(results, name):
    path = os.path.join(results, "studies", name, "results.csv")
    if not os.path.exists(path):
        print(f"studies: skip {name} ({path} missing)", file=sys.stderr)
        return None
    return read_csv(path)


def rows(d):
    keys = list(d)
    return [dict(zip(keys, vals)) for vals in zip(*(d[k] for k in keys))]


def num(v):
    return float(v) if v not in ("", None) else None


def touchdowns(results, mode, tuned):
    """The unpushed gait's touchdowns, s: the main job's stepping in place at the gains the
    study ran (its defaults, or studies/tuned-MODE.toml for the -tuned studies)."""
    path = os.path.join(results, f"{'tuned-' if tuned else ''}step-{mode}", "steps.csv")
    if not os.path.exists(path):
        sys.exit(f"studies: {path} is missing: the push phases are read from it; run scripts/reproduce.sh first")
    return [float(t) for t in read_csv(path)["t"]]


def phase(t, tds):
    """Fraction of the step cycle since the last touchdown of the unpushed gait."""
    for a, b in zip(tds, tds[1:]):
        if a <= t < b:
            return (t - a) / (b - a)
    return float("nan")


def fmt(v, digits=0):
    return "-" if v is None else f"{v:.{digits}f}"


def survival(results, name):
    """Survival curves of a search study: {(mode, cell value): [(level, survived, samples, lo, hi)]}."""
    path = os.path.join(results, "studies", name, "survival.csv")
    if not os.path.exists(path):
        return None
    curves = {}
    for r in rows(read_csv(path)):
        cell_key = next(k for k in r if k not in ("mode", "value", "samples", "survived", "rate", "rate_lo", "rate_hi"))
        curves.setdefault((r["mode"], float(r[cell_key])), []).append(
            (float(r["value"]), int(r["survived"]), int(r["samples"]), float(r["rate_lo"]), float(r["rate_hi"]))
        )
    return curves


def survival_text(results, name, unit, what):
    """SURVIVAL_TEXT filled in from the study's own spec (DIR/study.json)."""
    with open(os.path.join(results, "studies", name, "study.json")) as f:
        sv = json.load(f)["study"]["search"]["survival"]
    jitter = ", ".join(f"`{k}` up to {w * 1000:g} ms early or late (uniform)" if k.endswith("time") else f"`{k}` +-{w:g} (uniform)" for k, w in sv["jitter"].items())
    return SURVIVAL_TEXT.format(step=f"every {sv['step']:g} {unit}", samples=sv["samples"], jitter=f"{what} {jitter}")


def half(r, digits):
    """The 50 % value and its interval as table text: `v [lo, hi]`."""
    v, lo, hi = (num(r.get(k, "")) for k in ("survival_50", "survival_50_lo", "survival_50_hi"))
    return "-" if v is None else f"{fmt(v, digits)} [{fmt(lo, digits)}, {fmt(hi, digits)}]"


SURVIVAL_TEXT = (
    "The **50 % value** comes from the survival curve: at each level ({step}), {samples} runs with the {jitter};\n"
    "the same {samples} offsets at every level and in every mode; the levels run from two where every\n"
    "run survives up to two where every run falls. The 50 % value is where the curve first drops to one\n"
    "half (linear between levels); in brackets, the nearest levels either side whose survival rate is\n"
    "above (below) one half at 95 % (Wilson's interval); `-` where the curve has no such level.\n"
)


def band(ax, xs, cells, curves, keys, color, label):
    """Over the cells: the ragged band of the survival curve, from the lowest level where a
    jittered run fell to the highest where one survived (below it all survived, above it all
    fell), shaded; the 50 % value dashed."""
    if not curves:
        return
    nan = float("nan")
    lo, hi = [], []
    for k in keys:
        levels = curves.get(k, [])
        falls = [v for v, ok, n, *_ in levels if ok < n]
        lives = [v for v, ok, n, *_ in levels if ok > 0]
        lo.append(min(falls) if falls else nan)
        hi.append(max(lives) if lives else nan)
    # One mode hatched, so that where the bands overlap both stay visible.
    hatched = label == MODES[1].upper()
    ax.fill_between(xs, lo, hi, facecolor=color if not hatched else "none", edgecolor=color, alpha=0.18 if not hatched else 0.45,
                    hatch="///" if hatched else None, linewidth=0, label=f"{label}: some jittered runs fall, some survive")
    v = [num(c.get("survival_50", "")) for c in cells]
    ax.plot(xs, [x if x is not None else nan for x in v], "--", color=color, linewidth=1.2, label=f"{label} 50 % survival")


def push_envelope(results, out_dir, tuned=False):
    suffix, gains = ("-tuned", "each mode at its own tuned gains") if tuned else ("", "the default gains")
    data = {}
    for direction in ("forward", "backward"):
        d = study(results, f"envelope-push-{direction}{suffix}")
        if d is None:
            return
        data[direction] = rows(d)
    present(data["forward"])
    curves = {d: survival(results, f"envelope-push-{d}{suffix}") for d in ("forward", "backward")}
    times = sorted({float(r["push.time"]) for r in data["forward"]})
    print(f"## Push-recovery envelope, {gains}\n")
    print("Per cell (mode, push time, direction), for a 0.1 s trunk push while stepping in place")
    print(f"(`studies/envelope-push-*{suffix}.toml`): the **robust limit**, the largest force with no fall at")
    print("or below it on a 10 N scan up from 0 N, and in brackets the **bisected limit** (bisection")
    print("to 10 N from 0-1500 N), which assumes falls are monotone in the force; where the two")
    print("differ the robot falls at some force below one it survives. `>1500`: the search's top")
    print("did not topple it. Phase: fraction of the step cycle since the last touchdown of the")
    print(f"unpushed gait at the same gains (`results/{'tuned-' if tuned else ''}step-*/steps.csv`), each mode at its own.")
    if curves["forward"]:
        print(survival_text(results, f"envelope-push-forward{suffix}", "N", "push time"))
    else:
        print()
    cols = ["phase", "forward, N", "backward, N"] + (["forward 50 %, N", "backward 50 %, N"] if curves["forward"] else [])
    print("| push time (s) | " + " | ".join(f"{m.upper()} {c}" for m in MODES for c in cols) + " |")
    print("|---|" + "---|" * (len(cols) * len(MODES)))
    grid = {}
    for t in times:
        cells, halves = [], []
        for m in MODES:
            tds = touchdowns(results, m, tuned)
            cells.append(f"{phase(t, tds):.2f}")
            halves = []
            for direction in ("forward", "backward"):
                r = next(r for r in data[direction] if r["mode"] == m and float(r["push.time"]) == t)
                limit, bracket = num(r["limit"]), num(r["bracket"])
                robust = num(r.get("robust_limit", ""))
                grid[(m, direction, t)] = (robust, limit, r)
                if bracket is None and robust == limit:
                    cells.append(">1500")
                else:
                    cells.append(f"{fmt(robust)} ({'>1500' if bracket is None else fmt(limit)})")
                halves.append(half(r, 0))
            if curves["forward"]:
                cells.extend(halves)
        print(f"| {t:.2f} | " + " | ".join(cells) + " |")
    print()
    for m in MODES:
        for direction in ("forward", "backward"):
            rob = [grid[(m, direction, t)][0] or 0.0 for t in times]
            bis = [grid[(m, direction, t)][1] or 0.0 for t in times]
            lower = sum(1 for a, b in zip(rob, bis) if a < b)
            line = f"- {m.upper()} {direction}: robust {min(rob):.0f} to {max(rob):.0f} N (mean {sum(rob) / len(rob):.0f} N); bisected {min(bis):.0f} to {max(bis):.0f} N; robust below bisected in {lower} of {len(times)} cells"
            hv = [num(grid[(m, direction, t)][2].get("survival_50", "")) for t in times]
            hv = [x for x in hv if x is not None]
            if hv:
                line += f"; 50 % value {min(hv):.0f} to {max(hv):.0f} N (mean {sum(hv) / len(hv):.0f} N)"
            print(line)
    print()
    # Each mode against its own phase, in phase order: the robust limit as a line, the
    # bisected one as open markers above it where a fall hides below it, the 50 % value of
    # the survival curve dashed over its interval.
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), sharey=True)
    for ax, direction in zip(axes, ("forward", "backward")):
        for m in MODES:
            tds = touchdowns(results, m, tuned)
            pts = sorted((phase(t, tds), t) for t in times)
            ph = [p[0] for p in pts]
            g = [grid[(m, direction, t)] for _, t in pts]
            ax.plot(ph, [x[0] or 0.0 for x in g], "o-", color=COLORS[m], label=f"{m.upper()} robust limit")
            ax.plot(ph, [x[1] or 0.0 for x in g], "^", mfc="none", color=COLORS[m], label=f"{m.upper()} bisected limit")
            band(ax, ph, [x[2] for x in g], curves[direction], [(m, t) for _, t in pts], COLORS[m], m.upper())
        ax.set_title(f"{direction} push", fontsize=10)
        ax.set_xlabel("step phase at the push (each mode's own; 0 = touchdown)", fontsize=9)
        ax.set_xlim(0, 1)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("push force (N, for 0.1 s)")
    axes[1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(f"Figure 16: push-recovery envelope while stepping in place, {gains}", fontsize=11)
    fig.tight_layout()
    save(fig, out_dir, "fig16_push_envelope" + suffix.replace("-", "_"))


def dumbbell_envelope(results, out_dir, tuned=False):
    suffix, gains = ("-tuned", "each mode at its own tuned gains") if tuned else ("", "the default gains")
    d = study(results, "envelope-dumbbell" + suffix)
    if d is None:
        return
    rs = rows(d)
    present(rs)
    curves = survival(results, "envelope-dumbbell" + suffix)
    angles = sorted({float(r["dumbbell.angle_deg"]) for r in rs})
    print(f"## Dumbbell envelope, {gains}\n")
    print(f"Heaviest dumbbell survived, kg, on the 0.85 m rope (`studies/envelope-dumbbell{suffix}.toml`):")
    print("the robust limit (no fall at or below it on a 1 kg scan up from 0.5 kg) and in brackets")
    print("the bisected limit (to 0.5 kg); `>50` where 50 kg did not topple it.")
    if curves:
        print(survival_text(results, "envelope-dumbbell" + suffix, "kg", "release time"))
    else:
        print()
    cols = ["limit, kg"] + (["50 %, kg"] if curves else [])
    print("| pull-up angle (deg) | " + " | ".join(f"{m.upper()} {c}" for m in MODES for c in cols) + " |")
    print("|---|" + "---|" * (len(cols) * len(MODES)))
    fig, ax = plt.subplots(figsize=(8.5, 4.6))
    table = {}
    for m in MODES:
        pts = []
        for a in angles:
            r = next(r for r in rs if r["mode"] == m and float(r["dumbbell.angle_deg"]) == a)
            limit, bracket, robust = num(r["limit"]), num(r["bracket"]), num(r.get("robust_limit", ""))
            pts.append((a, robust or 0.0, limit or 0.0, r))
            text = ">50" if bracket is None and robust == limit else f"{fmt(robust, 1)} ({'>50' if bracket is None else fmt(limit, 1)})"
            table[(m, a)] = [text] + ([half(r, 1)] if curves else [])
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", color=COLORS[m], label=f"{m.upper()} robust limit")
        ax.plot([p[0] for p in pts], [p[2] for p in pts], "^", mfc="none", color=COLORS[m], label=f"{m.upper()} bisected limit")
        band(ax, [p[0] for p in pts], [p[3] for p in pts], curves, [(m, p[0]) for p in pts], COLORS[m], m.upper())
    for a in angles:
        print(f"| {a:.0f} | " + " | ".join(c for m in MODES for c in table[(m, a)]) + " |")
    print()
    ax.axhline(10, color="k", linestyle=":", linewidth=0.7, label="the paper's 10 kg")
    ax.set_xlabel("pull-up angle (deg)")
    ax.set_ylabel("dumbbell mass (kg)")
    fig.suptitle(f"Figure 17: dumbbell envelope while stepping in place, {gains}", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, out_dir, "fig17_dumbbell_envelope" + suffix.replace("-", "_"))


def mcnemar(b, c):
    """Exact two-sided McNemar test: the binomial probability of a split at least as uneven
    as b : c of the b + c discordant pairs, when either mode is as likely to be the one that
    survives."""
    n = b + c
    if n == 0:
        return 1.0
    k = min(b, c)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2 ** n
    return min(1.0, 2 * tail)


def wilson(k, n, z=1.96):
    if n == 0:
        return (float("nan"),) * 3
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return p, c - h, c + h


MC_METRICS = [
    ("velocity_error_rms", "velocity error rms (m/s)"),
    ("displacement_error_max", "displacement error max (m)"),
    ("height_error_p99", "height error p99 (m)"),
    ("pitch_error_max_abs", "pitch error max (rad)"),
]


def montecarlo(results, out_dir, tuned=False):
    suffix, gains = ("-tuned", "each mode at its own tuned gains") if tuned else ("", "the default gains")
    d = study(results, "montecarlo-walk" + suffix)
    if d is None:
        return
    rs = rows(d)
    present(rs)
    print(f"## Monte Carlo robustness, {gains}\n")
    print("The default walk under 200 seeded samples of model error and sensor noise, the same")
    print(f"samples for every mode (`studies/montecarlo-walk{suffix}.toml`). Success: no fall, no error;")
    print("95 % interval by Wilson's score. Metrics: median and 90th percentile over the runs")
    print("that did not fall.\n")
    print("| mode | runs | success | 95 % interval | " + " | ".join(f"{label} median / p90" for _, label in MC_METRICS) + " |")
    print("|---|---|---|---|" + "---|" * len(MC_METRICS))
    fig, axes = plt.subplots(1, len(MC_METRICS) + 1, figsize=(16, 3.4))
    for i, m in enumerate(MODES):
        mine = [r for r in rs if r["mode"] == m]
        ok = [r for r in mine if r["fell"] == "0" and not r["error"]]
        p, lo, hi = wilson(len(ok), len(mine))
        cells = []
        for key, _ in MC_METRICS:
            v = sorted(float(r[key]) for r in ok if r[key])
            q = lambda f: v[min(len(v) - 1, int(f * (len(v) - 1) + 0.5))] if v else float("nan")  # noqa: E731
            cells.append(f"{q(0.5):.3f} / {q(0.9):.3f}")
        print(f"| {m.upper()} | {len(mine)} | {100 * p:.1f} % | {100 * lo:.1f}-{100 * hi:.1f} % | " + " | ".join(cells) + " |")
        axes[0].bar(i, 100 * p, color=COLORS[m])
        axes[0].errorbar(i, 100 * p, yerr=[[100 * (p - lo)], [100 * (hi - p)]], color="k", capsize=4)
        for ax, (key, label) in zip(axes[1:], MC_METRICS):
            # The same bins for every mode, over every mode's range.
            every = [float(r[key]) for r in rs if r[key] and r["fell"] == "0" and not r["error"]]
            lo_, hi_ = min(every), max(every)
            edges = [lo_ + (hi_ - lo_) * k / 30 for k in range(31)]
            # As shares of the mode's surviving runs: the modes survive in unequal numbers.
            vals = [float(r[key]) for r in ok if r[key]]
            ax.hist(vals, bins=edges, weights=[1 / len(vals)] * len(vals) if vals else None, alpha=0.6, color=COLORS[m], label=f"{m.upper()} ({len(vals)} survived)")
            ax.set_xlabel(label, fontsize=8)
            ax.set_ylabel("share of the mode's surviving runs", fontsize=7)
    print()
    # Paired: the same samples run in every mode.
    survived = {}
    for r in rs:
        survived[(r["mode"], r["sample"])] = r["fell"] == "0" and not r["error"]
    samples = sorted({s for (_, s) in survived})
    # The FIPM against each other mode that ran.
    for other in (m for m in MODES if m != "fipm"):
        if "fipm" not in MODES:
            break
        both = sum(1 for s in samples if survived.get((other, s)) and survived.get(("fipm", s)))
        none = sum(1 for s in samples if not survived.get((other, s)) and not survived.get(("fipm", s)))
        only_fipm = sum(1 for s in samples if survived.get(("fipm", s)) and not survived.get((other, s)))
        only_other = sum(1 for s in samples if survived.get((other, s)) and not survived.get(("fipm", s)))
        print(f"Paired, the FIPM against the {other.upper()} (the same {len(samples)} samples): both survive {both}, neither {none},")
        print(f"only the FIPM {only_fipm}, only the {other.upper()} {only_other}; exact McNemar test on the {only_fipm + only_other}")
        print(f"discordant pairs: p = {mcnemar(only_fipm, only_other):.2g} (two-sided).\n")
    # Which perturbation matters: the fall rate of each mode in the lower and upper half of
    # each sampled axis (samples are paired, so every mode sees the same halves).
    axes_sampled = [k for k in d if k not in ("mode", "sample", "fell", "fall_time", "error", "noise.seed") and "." in k]
    print("Falls by half of each sampled range (below / above its median), per mode:\n")
    print("| axis | " + " | ".join(f"{m.upper()} falls, low half | {m.upper()} falls, high half" for m in MODES) + " |")
    print("|---|" + "---|---|" * len(MODES))
    for key in axes_sampled:
        cells = []
        for m in MODES:
            mine = sorted((float(r[key]), r["fell"] == "1" or bool(r["error"])) for r in rs if r["mode"] == m)
            half = len(mine) // 2
            lo, hi = mine[:half], mine[half:]
            cells += [f"{sum(f for _, f in lo)}/{len(lo)}", f"{sum(f for _, f in hi)}/{len(hi)}"]
        print(f"| `{key}` | " + " | ".join(cells) + " |")
    print()
    axes[0].set_xticks(range(len(MODES)), [m.upper() for m in MODES])
    axes[0].set_ylabel("success rate (%), 95 % interval")
    axes[0].set_ylim(0, 105)
    axes[1].legend(fontsize=8)
    fig.suptitle(f"Figure 18: Monte Carlo robustness of the default walk, {gains}, 200 samples of model error and sensor noise per mode (fipm study)", fontsize=10)
    fig.tight_layout()
    save(fig, out_dir, "fig18_montecarlo" + suffix.replace("-", "_"))


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    results, out_dir = sys.argv[1], sys.argv[2]
    os.makedirs(out_dir, exist_ok=True)
    for at_tuned in (False, True):
        push_envelope(results, out_dir, at_tuned)
        dumbbell_envelope(results, out_dir, at_tuned)
        montecarlo(results, out_dir, at_tuned)


if __name__ == "__main__":
    main()
