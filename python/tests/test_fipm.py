"""fipm from Python against fipm the command: the same bytes, the same errors, and Python
controllers in the loop (docs/python.md)."""

import filecmp
import os
from pathlib import Path

import numpy as np
import pytest

import fipm
from conftest import run_cli


def same_files(a: Path, b: Path):
    """Every file of folder a, byte for byte in b (and no other file in b)."""
    names = sorted(p.name for p in a.iterdir() if p.is_file())
    assert names == sorted(p.name for p in b.iterdir() if p.is_file())
    for n in names:
        assert filecmp.cmp(a / n, b / n, shallow=False), n
    return names


def test_a_run_writes_the_bytes_fipm_run_writes(cli, tmp_path):
    status, _ = run_cli(
        cli, "run", "push", "--duration", "2.5", "--preset", "paper",
        "--set", "push.force=120", "--set", "push.time=1.5", "--out", tmp_path / "cli",
    )
    assert status == 0
    r = fipm.run("push", preset="paper", duration=2.5,
                 set={"push.force": 120, "push.time": 1.5}, out=tmp_path / "py")
    names = same_files(tmp_path / "cli", tmp_path / "py")
    assert {"trace.csv", "qpos.csv", "steps.csv", "summary.json", "config.toml"} <= set(names)
    assert r.config["push"]["force"] == 120
    assert r.summary["preset"] == "paper" and r.mode == "fipm"


def test_the_issues_one_liner(tmp_path):
    r = fipm.run("walk", duration=3)
    assert len(r.trace["x"]) == 3000
    assert r.summary["fell"] is False
    assert r.path is None  # a temporary folder, gone
    # every column by name, and the controller's own channels
    for col in ["t", "x", "z", "pitch", "vx", "zmp", "q_ankle_r", "fell", "stance", "energy"]:
        assert col in r.trace.columns
    assert np.allclose(np.diff(r.trace["t"]), 0.001)
    assert len(r.steps) > 2 and set(r.steps["foot"]) == {"L", "R"}
    assert "root_x" in r.qpos.columns


class Zero:
    """Asks for no torque at all."""

    def tick(self, sensors):
        return [0.0] * 6


def test_a_zero_torque_controller_lets_stand_fall(tmp_path):
    r = fipm.run("stand", duration=0.5, controller=Zero(), out=tmp_path / "zero")
    held = fipm.run("stand", duration=0.5)  # the joint servos, for contrast
    z, z_held = r.trace["z"].to_numpy(), held.trace["z"].to_numpy()
    assert r.mode == "python" and r.summary["mode"] == "python"
    assert held.mode == "joint-servo" and not held.fell
    assert abs(z_held[-1] - z_held[0]) < 0.01
    # limp joints: the trunk drops until the fall detector ends the run
    assert r.fell and "trunk COM" in r.summary["fall_reason"]
    assert z[-1] < z[0] - 0.15
    assert r.trace["fell"].to_numpy()[-1] == 1
    assert (tmp_path / "zero" / "trace.csv").is_file()


class Logger:
    """Logs what it is handed as channels: the sensors' time and the feet's load."""

    channels = ["seen_t", "touch_sum"]

    def start(self, robot, config):
        self.mass, self.g = robot["mass"], robot["g"]
        self.duration = config["sim"]["duration"]

    def tick(self, s):
        self.v = [s.t, s.touch[0] + s.touch[1]]
        assert len(s.displacement) == len(s.force) == len(fipm.JOINTS) == 6
        assert len(s.quat) == 4 and len(s.gyro) == len(s.accel) == 3
        return [0.0] * 6

    def channel_values(self):
        return self.v


def test_a_python_controller_is_called_every_tick_with_the_sensors(tmp_path):
    ctl = Logger()
    r = fipm.run("stand", duration=0.2, controller=ctl, mode="logger")
    t = r.trace
    assert ctl.duration == 0.2
    assert len(t) == 200
    assert np.allclose(t["seen_t"], t["t"], atol=1e-6)  # one call per 1 ms tick, in order
    # the touch sensors read the ground's reactions as the last tick left them (the trace's
    # grf_* are MuJoCo's contact forces at the end of the tick, to 0.1 N)
    grf = (t["grf_l"] + t["grf_r"]).to_numpy()
    assert np.allclose(t["touch_sum"].to_numpy()[1:], grf[:-1], atol=0.11)
    assert 0 < grf.max() < 2 * ctl.mass * ctl.g
    assert t.columns[-2:].tolist() == ["seen_t", "touch_sum"]


def test_a_bad_key_raises_with_the_key_and_the_commands_message(cli, tmp_path):
    with pytest.raises(fipm.FipmError) as e:
        fipm.run("walk", set={"walk.nope": 1}, out=tmp_path / "bad")
    assert "walk.nope" in str(e.value)
    status, err = run_cli(cli, "run", "walk", "--set", "walk.nope=1", "--out", tmp_path / "bad2")
    assert status == 1
    assert err.strip() == f"fipm: error: {e.value}"
    assert isinstance(e.value, ValueError)
    assert not (tmp_path / "bad").exists() or not list((tmp_path / "bad").glob("*.csv"))
    with pytest.raises(fipm.FipmError, match="unknown scenario"):
        fipm.run("wlak")


def test_a_controller_that_raises_ends_its_run(tmp_path):
    class Bad:
        def tick(self, s):
            if s.t > 0.05:
                raise ZeroDivisionError("on purpose")
            return [0.0] * 6

    with pytest.raises(fipm.FipmError, match=r"failed at t = 0\.05\d s") as e:
        fipm.run("stand", duration=0.5, controller=Bad(), out=tmp_path / "bad")
    assert isinstance(e.value.__cause__, ZeroDivisionError)
    assert not (tmp_path / "bad" / "trace.csv").exists()

    class Short:
        def tick(self, s):
            return [0.0] * 5

    with pytest.raises(fipm.FipmError, match="returned 5 torques; it must return 6"):
        fipm.run("stand", duration=0.1, controller=Short())


STUDY = """scenario = "push"
modes = ["ipm", "fipm"]
duration = 2

[set]
"push.time" = 1.0

[grid]
"push.force" = [100, 400]
"""


def test_a_study_writes_the_results_fipm_study_run_writes(cli, tmp_path):
    file = tmp_path / "s.toml"
    file.write_text(STUDY)
    status, _ = run_cli(cli, "study", "run", file, "--out", tmp_path / "cli", "--threads", "1")
    assert status == 0
    s = fipm.study(file, out=tmp_path / "py", threads=2)
    cli_bytes = (tmp_path / "cli" / "results.csv").read_bytes()
    assert (tmp_path / "py" / "results.csv").read_bytes() == cli_bytes
    assert s.summary["simulated"] == 4 and s.summary["failed"] == 0
    assert list(s.results["mode"]) == ["ipm", "ipm", "fipm", "fipm"]
    # the same study as a dict
    d = fipm.study(
        {"scenario": "push", "modes": ["ipm", "fipm"], "duration": 2,
         "set": {"push.time": 1.0}, "grid": {"push.force": [100, 400]}},
        out=tmp_path / "dict",
    )
    assert (tmp_path / "dict" / "results.csv").read_bytes() == cli_bytes
    # resumable: run again, every run is reused
    again = fipm.study(file, out=tmp_path / "py")
    assert again.summary["reused"] == 4 and again.summary["simulated"] == 0
    assert (tmp_path / "py" / "results.csv").read_bytes() == cli_bytes
    with pytest.raises(fipm.FipmError, match="nope"):
        fipm.study({"scenario": "push", "modes": ["fipm"], "nope": 1}, out=tmp_path / "bad")


class Stander:
    """Joint PD on the walking start pose: takes a small push, not a large one."""

    def start(self, robot, config):
        import math

        self.arm = [c["arm"] for c in robot["cylinders"]]
        lc, lt, lh = robot["l_c"], robot["l_t"], robot["l_h"]
        z0 = config["walk"]["z0"]
        pz = z0 - lh
        knee = math.acos((pz * pz - lt * lt - lc * lc) / (2 * lt * lc))
        hip = -math.atan2(lc * math.sin(knee), lt + lc * math.cos(knee))
        self.target = [hip, knee, -(hip + knee)] * 2
        self.prev = None

    def tick(self, s):
        q = [d / a for d, a in zip(s.displacement, self.arm)]
        qd = [0.0] * 6 if self.prev is None else [(n - o) / 0.001 for n, o in zip(q, self.prev)]
        self.prev = q
        return [3000.0 * (t - x) - 30.0 * v for t, x, v in zip(self.target, q, qd)]


def test_a_python_controller_in_a_studys_modes(tmp_path):
    s = fipm.study(
        {"scenario": "push", "modes": ["stander", "fipm"], "duration": 2,
         "set": {"push.time": 1.0}, "grid": {"push.force": [40]}},
        out=tmp_path / "study", threads=2, controllers={"stander": Stander},
    )
    rows = s.results.set_index("mode")
    assert list(rows.index) == ["stander", "fipm"]
    single = fipm.run("push", duration=2, set={"push.time": 1.0, "push.force": 40},
                      controller=Stander, mode="stander")
    assert bool(rows.loc["stander", "fell"]) == single.fell
    ex = single.summary["disturbance"]["recovery"]["excursion"]
    assert rows.loc["stander", "excursion"] == pytest.approx(ex, rel=1e-5)
    with pytest.raises(fipm.FipmError, match="a class or a function"):
        fipm.study({"scenario": "push", "modes": ["one"]}, out=tmp_path / "x",
                   controllers={"one": Stander()})


def test_config_lists_every_key_as_fipm_config_does(cli):
    import subprocess

    rows = fipm.config()
    lines = subprocess.run([str(cli), "config"], capture_output=True, text=True, check=True)
    assert len(rows) == len(lines.stdout.splitlines())
    d = rows.set_index("key")
    assert d.loc["sim.duration", "unit"] == "s"
    assert d.loc["sim.duration", "range"] == "[0.001, 3600]"
    assert d.loc["stand.kp", "unit"] == "N m/rad"
    assert d.loc["sim.duration", "default"] == "10.0"
    assert "walk.ipm.placement_kp" in d.index
    assert "duration = 10.0" in fipm.config_toml()


def test_without_pandas_columns_are_numpy_arrays(tmp_path, monkeypatch):
    r = fipm.run("walk", duration=0.3, out=tmp_path / "w")
    monkeypatch.setattr(fipm, "_pd", None)
    trace = fipm.read_table(tmp_path / "w" / "trace.csv")
    assert isinstance(trace, dict) and list(trace) == list(r.trace.columns)
    assert trace["x"].dtype == float and len(trace["x"]) == 300
    assert np.array_equal(trace["x"], r.trace["x"].to_numpy())
    assert trace["stance"].dtype == object and set(trace["stance"]) <= {"D", "L", "R"}
    plain = fipm.run("stand", duration=0.1)
    assert isinstance(plain.trace, dict) and isinstance(plain.trace["z"], np.ndarray)
    assert isinstance(fipm.config(), list)
