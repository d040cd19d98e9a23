#!/usr/bin/python3
"""Prints a Markdown table comparing IPM and FIPM from the summaries of a results folder.

usage: scripts/compare.py RESULTS_DIR
"""
import json
import os
import sys


def load(path):
    with open(path) as f:
        return json.load(f)


def fmt(v, unit=""):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.3f}{unit}"
    return f"{v}{unit}"


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    results = sys.argv[1]
    runs = sorted(d for d in os.listdir(results) if os.path.exists(os.path.join(results, d, "summary.json")))
    print("| run | mode | fell (t) | steps | height p99 (m) | pitch max (rad) | vel. err rms (m/s) | displ. err max (m) | ZMP min..max (m) | x_sw min..max (m) | rest after stop (s) | excursion (m) | back within 5 cm after (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for run in runs:
        s = load(os.path.join(results, run, "summary.json"))
        m = s.get("metrics")
        if not isinstance(m, dict) or "steps" not in m:
            continue
        fell = f"yes ({s['fall_time']:.2f} s)" if s["fell"] else "no"
        rec = (s.get("disturbance") or {}).get("recovery") or {}
        print(
            f"| {run} | {s['mode']} | {fell} | {m['steps']} | {fmt(m['height_error_p99'])} | {fmt(m['pitch_error_max_abs'])} "
            f"| {fmt(m['velocity_error_rms'])} | {fmt(m['displacement_error_max'])} | {fmt(m['zmp_min'])}..{fmt(m['zmp_max'])} "
            f"| {fmt(m['x_sw_min'])}..{fmt(m['x_sw_max'])} | {fmt(m['rest_after_stop'])} "
            f"| {fmt(rec.get('excursion'))} | {fmt(rec.get('back_within_5cm_after'))} |"
        )
    for folder in ("phase", "phase-default"):
        path = os.path.join(results, folder, "summary.json")
        if not os.path.exists(path):
            continue
        p = load(path)
        off = [d for d, on in p["departures"] if not on]
        print()
        print(
            f"Reduced model (Figure 7, `results/{folder}`), preset {p['preset']} (departures off: {', '.join(off) or 'none'}), "
            f"z0 {p['z0']} m, ZMP limits {p['zmp_limits']} m ({p['zmp_limits_source']}):"
        )
        print()
        print("| model | push | E after (J/kg) | E after ZMP | E before 1st touchdown | 1st touchdown (s) | steps | excursion (m) | rest after (s) | end (m) | cycle x p-p (m) | cycle E p-p (J/kg) | cycle period (s) |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for model in ("ipm", "fipm"):
            for r in p[model]:
                c = r["cycle"] or {}
                print(
                    f"| {model} | {r['name']} | {fmt(r['energy_after'])} | {fmt(r['energy_after_zmp'])} | {fmt(r['energy_before_touchdown'])} "
                    f"| {fmt(r['first_touchdown'])} | {r['steps']} | {fmt(r['excursion'])} | {fmt(r['rest_after'])} | {fmt(r['final_offset'])} "
                    f"| {fmt(c.get('x_peak_to_peak'))} | {fmt(c.get('energy_peak_to_peak'))} | {fmt(c.get('period'))} |"
                )

if __name__ == "__main__":
    main()
