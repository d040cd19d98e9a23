"""What one tick of a controller written in Python costs beyond the same controller in Rust.

Times `stand` with its joint servos (`joint-servo`, Rust) and with the same law written in
Python (`PythonServo`: a PD servo per joint on the angles from the rod displacements,
stand.kp and stand.kd, the stand pose of stand.z0), each by fipm.bench: `fipm bench`'s
rounds, with bare mj_step in lock step taken out of the loop's time. Prints both loops' time
beyond the physics per 1 ms tick and their difference. scripts/measure.sh writes its output
to python/bench-tick.txt, which docs/benchmark.md shows.

  usage: .venv/bin/python scripts/bench_python.py [ROUNDS [ROUND_SECONDS]]
"""

import math
import platform
import sys

import fipm


class PythonServo:
    """stand's joint servos in Python: kp (target - q) - kd qd, rates by a 30 Hz filter."""

    name = "python-servo"

    def start(self, robot, config):
        s = config["stand"]
        self.kp, self.kd = s["kp"], s["kd"]
        self.arm = [c["arm"] for c in robot["cylinders"]]
        lc, lt, lh = robot["l_c"], robot["l_t"], robot["l_h"]
        px, pz = 0.0, s["z0"] - lh
        knee = math.acos((px * px + pz * pz - lt * lt - lc * lc) / (2 * lt * lc))
        hip = math.atan2(px, pz) - math.atan2(lc * math.sin(knee), lt + lc * math.cos(knee))
        self.target = [hip, knee, -(hip + knee)] * 2
        self.a = 0.001 / (0.001 + 1 / (2 * math.pi * 30))
        self.q = None

    def tick(self, s):
        q = [d / a for d, a in zip(s.displacement, self.arm)]
        if self.q is None:
            self.q, self.qd = q, [0.0] * 6
        a = self.a
        self.qd = [(1 - a) * v + a * (n - o) * 1000.0 for v, n, o in zip(self.qd, q, self.q)]
        self.q = q
        return [self.kp * (t - x) - self.kd * d for t, x, d in zip(self.target, q, self.qd)]


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
    sets = {"bench.rounds": rounds, "bench.round_seconds": seconds}
    rust = fipm.bench("stand", mode="joint-servo", set=sets)
    py = fipm.bench("stand", controller=PythonServo, set=sets)
    for r in (rust, py):
        print(
            f"stand, {r['controller']:12}: {r['overhead_us_per_tick']:.2f} us a tick beyond the"
            f" physics, in the loop {r['loop_ratio']:.3f} of bare mj_step's speed"
        )
    print(
        f"a Python tick costs {py['overhead_us_per_tick'] - rust['overhead_us_per_tick']:.1f} us"
        f" more than the same servos in Rust (CPython {platform.python_version()}; {rounds}"
        f" rounds of {seconds:g} s, the median round of each; scripts/bench_python.py)"
    )


if __name__ == "__main__":
    main()
