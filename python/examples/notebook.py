"""docs/python.md as a script: its Python blocks, in order (python/tests/test_examples.py
checks that each block is here and runs it). Run from the checkout:
.venv/bin/python python/examples/notebook.py (FIPM_OUT: where it writes; default results/python).
"""

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files, not windows (a notebook shows them inline anyway)
import matplotlib.pyplot as plt
import fipm

# Where this page's files go (results/ is fipm's scratch folder, ignored by git).
OUT = Path(os.environ.get("FIPM_OUT", "results/python"))
OUT.mkdir(parents=True, exist_ok=True)


r = fipm.run("walk", duration=12)  # the paper's session, FIPM, the first 12 s
print(r.line)
t = r.trace  # a DataFrame: one row per 1 ms tick, every column of trace.csv by name
fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
ax[0].plot(t.t, t.vx, label="vx (ground truth)")
ax[0].plot(t.t, t.vx_des, "--", label="vx_des")
ax[0].set_ylabel("m/s")
ax[0].legend()
ax[1].plot(t.t, t.zmp, label="measured CoP")
ax[1].plot(t.t, t.zmp_cmd, label="zmp_cmd (eq. 9)")
ax[1].set_ylabel("m from the stance ankle")
ax[1].set_xlabel("t (s)")
ax[1].legend()
fig.savefig(OUT / "walk.png", dpi=80)
print("steps:", len(r.steps), "fell:", r.summary["fell"])
print("velocity error rms:", r.summary["metrics"]["velocity_error_rms"], "m/s")


s = fipm.study(
    {
        "scenario": "push",
        "modes": ["ipm", "fipm"],
        "duration": 4,
        "set": {"push.time": 2.0},
        "grid": {"push.force": [100, 300, 500]},
    },
    out=OUT / "study",
    threads=2,
)
print(s.summary["line"])
# results.csv, one row per run: excursion (m) by push force and mode.
print(s.results.pivot(index="push.force", columns="mode", values="excursion").round(3))
print(s.results.groupby("mode").fell.mean())


import math


class CapturePoint:
    """Stands on both feet and steers the centre of pressure by the capture point."""

    name = "cp-stand"
    channels = ["capture_point", "cop_cmd"]

    def start(self, robot, config):
        self.r = robot
        self.arm = [c["arm"] for c in robot["cylinders"]]
        z0, pitch = config["walk"]["z0"], config["walk"]["pitch_des"]
        self.w = math.sqrt(robot["g"] / z0)  # the pendulum's frequency, 1/s
        hip, knee = self.inverse(0.0, z0, pitch)
        self.target = [hip, knee, -(pitch + hip + knee)] * 2  # hip, knee, flat foot; L then R
        self.q = self.qd = None
        self.x = self.xd = 0.0
        self.view_ = {"support": "D"}

    def inverse(self, x, z, pitch):  # eq. 32-35: hip and knee putting the COM at (x, z)
        lc, lt, lh = self.r["l_c"], self.r["l_t"], self.r["l_h"]
        px, pz = x - lh * math.sin(pitch), z - lh * math.cos(pitch)
        knee = math.acos((px * px + pz * pz - lt * lt - lc * lc) / (2 * lt * lc))
        beta = math.atan2(lc * math.sin(knee), lt + lc * math.cos(knee))
        return math.atan2(px, pz) - beta - pitch, knee

    def tick(self, s):
        q = [d / a for d, a in zip(s.displacement, self.arm)]  # joint angles, rad
        a = 0.001 / (0.001 + 1 / (2 * math.pi * 30))  # 30 Hz low-pass on the rates
        if self.q is None:
            self.q, self.qd = q, [0.0] * 6
        self.qd = [(1 - a) * v + a * (n - o) / 0.001 for v, n, o in zip(self.qd, q, self.q)]
        self.q = q
        pitch = s.pitch()
        lc, lt, lh = self.r["l_c"], self.r["l_t"], self.r["l_h"]
        x = (lh * math.sin(pitch) + lt * math.sin(pitch + q[0])
             + lc * math.sin(pitch + q[0] + q[1]))  # COM ahead of the left ankle, eq. 31
        b = 0.001 / (0.001 + 1 / (2 * math.pi * 15))
        self.xd = (1 - b) * self.xd + b * (x - self.x) / 0.001 if self.x else 0.0
        self.x = x
        xi = x + self.xd / self.w  # the capture point, m ahead of the ankles
        cop = min(max(2.0 * xi, self.r["heel"] + 0.02), self.r["toe"] - 0.02)
        ankle = 0.5 * self.r["mass"] * self.r["g"] * cop  # each foot's share, N m on the foot
        tau = [3000.0 * (t - v) - 60.0 * d for t, v, d in zip(self.target, q, self.qd)]
        tau[2] += ankle
        tau[5] += ankle
        self.values = [xi, cop]
        self.view_ = {"support": "D", "x_st": x, "pitch": pitch, "vx": self.xd,
                      "zmp_cmd": cop, "t_ankle": -2 * ankle}
        return tau

    def channel_values(self):
        return self.values

    def view(self):
        return self.view_


import pandas as pd

rows = []
for force in [50, 150, 400]:
    for mode, controller in [("cp-stand", CapturePoint), ("fipm", None)]:
        r = fipm.run("push", mode=mode, duration=5, set={"push.force": force},
                     controller=controller)
        recovery = r.summary["disturbance"].get("recovery") or {}
        rows.append(dict(force=force, mode=mode, fell=r.fell,
                         excursion=recovery.get("excursion")))
print(pd.DataFrame(rows).pivot(index="force", columns="mode", values=["fell", "excursion"]))
