#!/usr/bin/python3
"""Each mode at its own best: the main job's default and tuned runs side by side.

usage: scripts/tuned.py RESULTS_DIR > tables/tuned.md

Reads studies/tuned-*.toml (the gains each mode's tuning study shipped) and the main job's
runs RESULTS_DIR/{,tuned-}RUN-MODE/summary.json; prints a Markdown table. The main job
writes it (scripts/reproduce.sh), so it moves with the runs it reads.
"""
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The paper's two modes and the capture-point baseline, in scripts/studies.py's order.
ALL_MODES = ("ipm", "fipm", "capture-point")


def fmt(v, digits=0):
    return "-" if v is None else f"{v:.{digits}f}"

TUNED_RUNS = ["walk", "step", "dumbbell", "push-fwd"]


def tuned(results):
    print("Defaults against the gains `studies/tune-*.toml` found for each mode")
    print("(`studies/tuned-*.toml`; `--config studies/tuned-fipm.toml` runs them).\n")
    for m in ALL_MODES:
        path = os.path.join(ROOT, "studies", f"tuned-{m}.toml")
        if os.path.exists(path):
            keys, section = [], ""
            with open(path) as f:
                for ln in (ln.strip() for ln in f):
                    if ln.startswith("["):
                        section = ln.strip("[]")
                    elif ln and not ln.startswith("#"):
                        keys.append(f"`{section}.{ln}`")
            print(f"- {m.upper()}: " + ", ".join(keys))
    print()
    print("| run | mode | gains | fell | vel. err rms (m/s) | displ. err max (m) | excursion (m) | back within 5 cm after (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for run in TUNED_RUNS:
        for m in ALL_MODES:
            for gains, prefix in (("default", ""), ("tuned", "tuned-")):
                p = os.path.join(results, f"{prefix}{run}-{m}", "summary.json")
                if not os.path.exists(p):
                    print(f"tuned.py: {p}: missing (the main job writes it), left out", file=sys.stderr)
                    continue
                with open(p) as f:
                    s = json.load(f)
                mt = s["metrics"]
                rec = (s.get("disturbance") or {}).get("recovery") if isinstance(s.get("disturbance"), dict) else None
                rec = rec or {}
                print(
                    f"| {run} | {m} | {gains} | {'yes' if s['fell'] else 'no'} | {fmt(mt['velocity_error_rms'], 3)} | {mt['displacement_error_max']:.3f} "
                    f"| {fmt(rec.get('excursion'), 3)} | {fmt(rec.get('back_within_5cm_after'), 2)} |"
                )
    print()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    tuned(sys.argv[1])
