#!/usr/bin/python3
"""Tables what scripts/reproduce.sh's laws_and_robot measured: Figure 7 (b) against Figure 12 on
the paper's controller as the sole's toe shortens, on the laws alone and on the whole robot.

usage: scripts/laws_vs_robot.py RESULTS/laws-vs-robot > TABLE.md

Per toe scale (robot.toe_scale, the toe's distance from the ankle times the model file's):
the reduced model's E before A's first touchdown (Figure 7 (b)), its displacement error over
Figure 12's session and the share of ticks its ZMP sits on the clamp; the whole robot's
displacement error over the same session under --preset paper, and with the
position_feedback departure alone on. A tick: within the paper's band (E 0.035-0.065 J/kg,
displacement <= 0.1 m).
"""
import csv
import json
import sys

root = sys.argv[1]


def sweep(name):
    with open(f"{root}/{name}/sweep.csv") as f:
        return {r["value"]: r for r in csv.DictReader(f)}


robot, position = sweep("robot"), sweep("robot-position")


def disp(r):
    if r["fell"] == "1":
        return "fell"
    v = float(r["displacement_error_max"])
    return f"{v:.3f}" + (" ✓" if v <= 0.1 else "")


print("<!-- written by scripts/laws_vs_robot.py from results/laws-vs-robot (scripts/reproduce.sh) -->")
print()
print(
    "| toe scale | laws alone: E before A's first touchdown (J/kg) | laws alone: displacement "
    "over the session (m) | laws alone: share of ticks on the ZMP clamp | robot: displacement (m) "
    "| robot with position_feedback: displacement (m) |"
)
print("|---|---|---|---|---|---|")
for value in robot:
    with open(f"{root}/reduced-{value}/summary.json") as f:
        m = json.load(f)["metrics"]
    e = m["a_energy_before_touchdown"]
    e_cell = "none" if e is None else f"{e:.4f}" + (" ✓" if 0.035 <= e <= 0.065 else "")
    d = m["session_displacement_error_max"]
    d_cell = f"{d:.3f}" + (" ✓" if d <= 0.1 else "")
    print(
        f"| {value} | {e_cell} | {d_cell} | {m['session_zmp_at_limit']:.3f} | {disp(robot[value])} "
        f"| {disp(position[value])} |"
    )
