#!/usr/bin/env python3
"""Tables and figures of the shipped studies (studies/*.toml), from a results folder.

usage: scripts/studies.py RESULTS_DIR FIGURES_DIR > RESULTS_DIR/studies.md

Reads RESULTS_DIR/studies/<study>/results.csv (fipm study run), RESULTS_DIR/step-*/steps.csv
(touchdown times, for push phases) and the default and tuned runs RESULTS_DIR/{,tuned-}*-*/;
prints Markdown tables and writes Figures 16 (push envelope), 17 (dumbbell envelope) and 18
(Monte Carlo) as SVG and PNG. Studies whose results are missing are skipped with a note.
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from figures import plt, read_csv, save  # noqa: E402

MODES = ("ipm", "fipm")
COLORS = {"ipm": "tab:orange", "fipm": "tab:blue"}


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


def touchdowns(results, mode):
    path = os.path.join(results, f"step-{mode}", "steps.csv")
    return [float(t) for t in read_csv(path)["t"]] if os.path.exists(path) else []


def phase(t, tds):
    """Fraction of the step cycle since the last touchdown of the unpushed gait."""
    for a, b in zip(tds, tds[1:]):
        if a <= t < b:
            return (t - a) / (b - a)
    return float("nan")


def fmt(v, digits=0):
    return "-" if v is None else f"{v:.{digits}f}"


def push_envelope(results, out_dir):
    data = {}
    for direction in ("forward", "backward"):
        d = study(results, f"envelope-push-{direction}")
        if d is None:
            return
        data[direction] = rows(d)
    times = sorted({float(r["push.time"]) for r in data["forward"]})
    print("## Push-recovery envelope\n")
    print("Largest 0.1 s trunk push survived, N (`studies/envelope-push-*.toml`, bisection to 10 N;")
    print("`>1500` where the search's top did not topple it). Phase: fraction of the step cycle")
    print("since the last touchdown of the unpushed gait (`results/step-*/steps.csv`).\n")
    print("| push time (s) | " + " | ".join(f"{m.upper()} phase | {m.upper()} forward | {m.upper()} backward" for m in MODES) + " |")
    print("|---|" + "---|---|---|" * len(MODES))
    grid = {}
    for t in times:
        cells = []
        for m in MODES:
            tds = touchdowns(results, m)
            cells.append(f"{phase(t, tds):.2f}")
            for direction in ("forward", "backward"):
                r = next(r for r in data[direction] if r["mode"] == m and float(r["push.time"]) == t)
                limit, bracket = num(r["limit"]), num(r["bracket"])
                grid[(m, direction, t)] = limit
                cells.append(">1500" if bracket is None else fmt(limit))
        print(f"| {t:.2f} | " + " | ".join(cells) + " |")
    print()
    for m in MODES:
        for direction in ("forward", "backward"):
            v = [grid[(m, direction, t)] or 0.0 for t in times]
            print(f"- {m.upper()} {direction}: {min(v):.0f} to {max(v):.0f} N (mean {sum(v) / len(v):.0f} N)")
    print()
    labels = [f"{m.upper()} {direction}" for m in MODES for direction in ("forward", "backward")]
    matrix = [[grid[(m, direction, t)] or 0.0 for t in times] for m in MODES for direction in ("forward", "backward")]
    fig, ax = plt.subplots(figsize=(10, 3.6))
    im = ax.imshow(matrix, aspect="auto", cmap="viridis", vmin=0)
    for i, row in enumerate(matrix):
        for j, v in enumerate(row):
            ax.text(j, i, f"{v:.0f}", ha="center", va="center", fontsize=7, color="w" if v < 0.6 * max(map(max, matrix)) else "k")
    tds = touchdowns(results, "fipm")
    ax.set_xticks(range(len(times)), [f"{t:.2f}\n({phase(t, tds):.2f})" for t in times], fontsize=7)
    ax.set_yticks(range(len(labels)), labels, fontsize=8)
    ax.set_xlabel("push time, s (FIPM step phase)")
    fig.colorbar(im, ax=ax, label="largest push survived (N, 0.1 s)")
    ax.set_title("Figure 16: push-recovery envelope while stepping in place (fipm study, bisection to 10 N)", fontsize=10)
    fig.tight_layout()
    save(fig, out_dir, "fig16_push_envelope")


def dumbbell_envelope(results, out_dir):
    d = study(results, "envelope-dumbbell")
    if d is None:
        return
    rs = rows(d)
    angles = sorted({float(r["dumbbell.angle_deg"]) for r in rs})
    print("## Dumbbell envelope\n")
    print("Heaviest dumbbell survived, kg, on the 0.85 m rope (`studies/envelope-dumbbell.toml`,")
    print("bisection to 0.5 kg; `>50` where 50 kg did not topple it).\n")
    print("| pull-up angle (deg) | " + " | ".join(m.upper() for m in MODES) + " |")
    print("|---|" + "---|" * len(MODES))
    fig, ax = plt.subplots(figsize=(6, 4))
    for m in MODES:
        pts = []
        for a in angles:
            r = next(r for r in rs if r["mode"] == m and float(r["dumbbell.angle_deg"]) == a)
            pts.append((a, num(r["limit"]) or 0.0, num(r["bracket"]) is None))
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", color=COLORS[m], label=m.upper())
        for a, v, capped in pts:
            if capped:
                ax.annotate("≥", (a, v), xytext=(3, 3), textcoords="offset points", fontsize=8, color=COLORS[m])
    for a in angles:
        cells = []
        for m in MODES:
            r = next(r for r in rs if r["mode"] == m and float(r["dumbbell.angle_deg"]) == a)
            cells.append(">50" if num(r["bracket"]) is None else fmt(num(r["limit"]), 1))
        print(f"| {a:.0f} | " + " | ".join(cells) + " |")
    print()
    ax.axhline(10, color="k", linestyle=":", linewidth=0.7, label="the paper's 10 kg")
    ax.set_xlabel("pull-up angle (deg)")
    ax.set_ylabel("heaviest dumbbell survived (kg)")
    ax.set_title("Figure 17: dumbbell envelope (fipm study)", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, out_dir, "fig17_dumbbell_envelope")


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


def montecarlo(results, out_dir):
    d = study(results, "montecarlo-walk")
    if d is None:
        return
    rs = rows(d)
    print("## Monte Carlo robustness\n")
    print("The default walk under 200 seeded samples of model error and sensor noise, the same")
    print("samples for both modes (`studies/montecarlo-walk.toml`). Success: no fall, no error;")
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
            # The same bins for both modes, over both modes' range.
            every = [float(r[key]) for r in rs if r[key] and r["fell"] == "0" and not r["error"]]
            lo_, hi_ = min(every), max(every)
            edges = [lo_ + (hi_ - lo_) * k / 30 for k in range(31)]
            ax.hist([float(r[key]) for r in ok if r[key]], bins=edges, alpha=0.6, color=COLORS[m], label=m.upper())
            ax.set_xlabel(label, fontsize=8)
    print()
    # Which perturbation matters: the fall rate of each mode in the lower and upper half of
    # each sampled axis (samples are paired, so both modes see the same halves).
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
    fig.suptitle("Figure 18: Monte Carlo robustness of the default walk, 200 samples of model error and sensor noise per mode (fipm study)", fontsize=10)
    fig.tight_layout()
    save(fig, out_dir, "fig18_montecarlo")


TUNED_RUNS = ["walk", "step", "dumbbell", "push-fwd"]


def tuned(results):
    print("## Each mode at its own best\n")
    print("Defaults against the gains `studies/tune-*.toml` found for each mode")
    print("(`studies/tuned-*.toml`; `--config studies/tuned-fipm.toml` runs them).\n")
    for m in MODES:
        path = os.path.join("studies", f"tuned-{m}.toml")
        if os.path.exists(path):
            with open(path) as f:
                lines = [ln.strip() for ln in f if ln.strip() and not ln.startswith("#") and not ln.startswith("[")]
            print(f"- {m.upper()}: " + ", ".join(f"`walk.{ln}`" for ln in lines))
    print()
    print("| run | mode | gains | fell | vel. err rms (m/s) | displ. err max (m) | excursion (m) | back within 5 cm after (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for run in TUNED_RUNS:
        for m in MODES:
            for gains, prefix in (("default", ""), ("tuned", "tuned-")):
                p = os.path.join(results, f"{prefix}{run}-{m}", "summary.json")
                if not os.path.exists(p):
                    continue
                with open(p) as f:
                    s = json.load(f)
                mt = s["metrics"]
                rec = (s.get("disturbance") or {}).get("recovery") if isinstance(s.get("disturbance"), dict) else None
                rec = rec or {}
                print(
                    f"| {run} | {m} | {gains} | {'yes' if s['fell'] else 'no'} | {mt['velocity_error_rms']:.3f} | {mt['displacement_error_max']:.3f} "
                    f"| {fmt(rec.get('excursion'), 3)} | {fmt(rec.get('back_within_5cm_after'), 2)} |"
                )
    print()


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    results, out_dir = sys.argv[1], sys.argv[2]
    os.makedirs(out_dir, exist_ok=True)
    tuned(results)
    push_envelope(results, out_dir)
    dumbbell_envelope(results, out_dir)
    montecarlo(results, out_dir)


if __name__ == "__main__":
    main()
