#!/usr/bin/python3
"""Bad input, fuzzed: mutated study files and odd command lines, each run by fipm in a scratch
folder, counted by outcome. A panic (exit 101), a hang (20 s), an exit other than 0, 1 or 2,
or a refused study that left files in its --out is listed.

usage: scripts/fuzz_cli.py [SEED [STUDIES]]   (default 1 200; fipm: $FIPM or target/release/fipm)
"""
import os, random, subprocess, sys, shutil, tempfile, time
random.seed(int(sys.argv[1]) if len(sys.argv) > 1 else 1)
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
F = os.environ.get("FIPM", os.path.join(ROOT, "target/release/fipm"))
env = dict(os.environ, FIPM_MODELS=os.path.join(ROOT, "models"))
base = open(os.path.join(ROOT, "studies/example.toml")).read().splitlines()
SCRATCH = tempfile.mkdtemp(prefix="fipm-fuzz-")
keys = ["scenario", "modes", "duration", "preset", "profile", "configs", "[set]", "[grid]", "[random]", "[search]", "[optimize]",
        '"push.force"', '"walk.placement_kp"', '"push.time"', "lo", "hi", "tol", "scan", "samples", "seed", "step", "jitter", "[search.survival]",
        "key", "budget", "objective", "keys", '"walk.ipm.placement_kp"', '"sim.timestep"', '"dumbbell.angle_deg"']
vals = ["0", "-1", "1e300", "1e-300", "nan", "inf", '"x"', "[]", "[1, 1]", "[0.1, 0.2]", "{}", "4294967295", "7.0", "7.5", '{ min = 0, max = 1 }', "true", '"fipm"', '["ipm"]', '["nope"]', "3", "0.001", '"/dev/zero"', '"step"', '"walk"', '{ "walk.placement_kp" = [0.0, 0.4] }']
stats = {"runs": 0, "panic": 0, "hang": 0, "ok": 0, "refused": 0, "other": 0}
bad = []
def run(args, cwd, timeout=20):
    t = time.time()
    try:
        p = subprocess.run([F] + args, cwd=cwd, env=env, capture_output=True, timeout=timeout, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return None, ""
    return p.returncode, p.stderr.decode(errors="replace")
for i in range(int(sys.argv[2]) if len(sys.argv) > 2 else 200):
    d = f"{SCRATCH}/w{i}"
    shutil.rmtree(d, ignore_errors=True); os.makedirs(d)
    lines = list(base)
    for _ in range(random.randint(1, 4)):
        op = random.random()
        if op < 0.4 and lines:
            lines[random.randrange(len(lines))] = f"{random.choice(keys)} = {random.choice(vals)}"
        elif op < 0.7:
            lines.insert(random.randrange(len(lines)+1), random.choice([f"{random.choice(keys)} = {random.choice(vals)}", random.choice(keys)]))
        elif lines:
            del lines[random.randrange(len(lines))]
    open(f"{d}/s.toml", "w").write("\n".join(lines) + "\n")
    code, err = run(["study", "run", "s.toml", "--out", "o", "--threads", "1"], d)
    stats["runs"] += 1
    if code is None: stats["hang"] += 1; bad.append((i, "timeout (may be a long valid study)", "\n".join(lines)))
    elif code == 101 or "panicked" in err: stats["panic"] += 1; bad.append((i, err[-400:], "\n".join(lines)))
    elif code == 0: stats["ok"] += 1
    elif code == 1: stats["refused"] += 1
    else: stats["other"] += 1; bad.append((i, f"exit {code}: {err[-200:]}", ""))
    if code == 1 and os.path.exists(f"{d}/o") and os.listdir(f"{d}/o"):
        left = os.listdir(f"{d}/o")
        if not os.path.exists(f"{d}/o/study-spec.json"):
            bad.append((i, f"refused but left {left}", err[-200:]))
    shutil.rmtree(d, ignore_errors=True)
# odd command lines
cmds = [["run"], ["run", "walk"], ["run", "fly", "--out", "o"], ["run", "step", "--out", ""], ["run", "step", "--out", "/"], ["run", "step", "--out", "o", "--set"],
        ["run", "step", "--out", "o", "--set", "="], ["run", "step", "--out", "o", "--set", "walk.=1"], ["run", "step", "--out", "o", "--set", "walk.ipm.=1"],
        ["run", "step", "--out", "o", "--set", "walk.ipm.x.y=1"], ["run", "step", "--out", "o", "--mode", ""], ["run", "step", "--out", "o", "--duration", "nan"],
        ["run", "step", "--out", "o", "--duration", "1e9"], ["sweep", "step", "--param", "walk.z0", "--values", "", "--out", "o"], ["compare", "a", "--out", "o"],
        ["render", "nope", "--out", "o.mp4"], ["render", "nope", "--out", "o", "--stills", "1:0:3"], ["study", "merge", "--out", "o"], ["config", "--set", "preset=x"],
        ["phase-plane", "--out", "o", "--set", "phase.trigger_speed=0.7"], ["bench", "--study", "/dev/zero"], ["run", "step", "--out", "o", "--config", "/tmp"],
        ["run", "step", "--out", "o", "--set", "walk={placement_kp=0.3}", "--duration", "0.1"], ["run", "step", "--out", "o/../o", "--duration", "0.1"],
        ["run", "step", "--out", "o", "--profile", "/dev/zero"], ["workspace", "--out", "o", "--set", "walk.z0=5"],
        # Issue 37's round: --from a FIFO or a device, an existing single-file --out, counts past their bound, links planted
        # in an output folder (the setup below makes fifo, notes.txt and l/ with a dangling .fipm-lock), a whole float seed.
        ["run", "step", "--out", "o", "--from", "/dev/zero"], ["run", "step", "--out", "o", "--from", "fifo"],
        ["run", "step", "--out", "o", "--from", "notes.txt"], ["run", "step", "--out", ".", "--from", "notes.txt"],
        ["render", "nope", "--out", "notes.txt"], ["render", "nope", "--out", "s", "--stills", "0:1:100000000"],
        ["run", "walk", "--out", "o", "--duration", "3", "--save-state-at", ",".join(str(k / 100) for k in range(101))],
        ["run", "stand", "--out", "l", "--duration", "0.1"], ["run", "stand", "--out", "o", "--duration", "0.1", "--set", "noise.seed=7.0"],
        ["run", "stand", "--out", "o", "--duration", "0.1", "--set", "noise.seed=7.5"], ["study", "run", "nope.toml", "--out", "o", "--restart"]]
for c in cmds:
    d = f"{SCRATCH}/c"; shutil.rmtree(d, ignore_errors=True); os.makedirs(d)
    os.mkfifo(f"{d}/fifo"); open(f"{d}/notes.txt", "w").write("mine")
    os.makedirs(f"{d}/l"); open(f"{d}/l/.fipm-outputs", "w").write(""); os.symlink(f"{d}/outside", f"{d}/l/.fipm-lock")
    code, err = run(c, d)
    stats["runs"] += 1
    if os.path.lexists(f"{d}/outside") or open(f"{d}/notes.txt").read() != "mine":
        bad.append((c, "wrote outside its folder or over notes.txt (left: wrote outside)", err[-200:]))
    if code is None: stats["hang"] += 1; bad.append((c, "timeout", ""))
    elif code == 101 or "panicked" in err: stats["panic"] += 1; bad.append((c, err[-300:], ""))
    elif code not in (0, 1, 2): stats["other"] += 1; bad.append((c, f"exit {code}", err[-200:]))
shutil.rmtree(SCRATCH, ignore_errors=True)
print(stats)
for b in bad[:20]: print(b)
sys.exit(1 if stats["panic"] or stats["other"] or any("left" in str(b[1]) for b in bad) else 0)
