#!/usr/bin/python3
"""The objective close about a fitted point, as a study of one generation.

usage: scripts/fit_near.py STUDY.toml --at TUNED.toml          (the point a tuned file holds)
       scripts/fit_near.py STUDY.toml --winner RESULTS SEED...   (the lowest-cost start's winner)

Where independent starts end at different costs, are they in different minima, or is the
objective rough, so that a winner is partly a lucky draw? And does a target the point meets
stay met a little way off it? Prints STUDY with its [set] at the point, each fitted key's
bounds narrowed to the point +/- NEAR of the key's own fitted range (clipped to that range,
rounded inward to the 4 significant digits every candidate is rounded to), and one
generation of SAMPLES candidates (budget = population), for the caller to write and run.
The optimizer's first candidate is its start, the point itself, rescored; the others are
drawn about it (normal, sd a quarter of the narrowed bounds, clipped to them) and scored by
the fit's own objective. scripts/reproduce.sh runs it at studies/fitted-paper.toml
(--preset paper) for docs/replication.md; scripts/fit_all.sh at the winner for
tables/fit-all.md.
"""
import math
import os
import re
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fit_records import NEAR, NEAR_SAMPLES, lowest, pin, winners  # noqa: E402

SEED = 1


def usage():
    sys.exit(__doc__)


def inward(x, up):
    """x rounded to 4 significant digits, up (or down) so that it stays inside a bound."""
    if x == 0:
        return 0.0
    step = 10.0 ** (math.floor(math.log10(abs(x))) - 3)
    n = x / step
    n = math.ceil(n - 1e-9) if up else math.floor(n + 1e-9)
    return float(f"{n * step:.4g}")


def load(path):
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        sys.exit(f"{path}: cannot read it as TOML: {e}")


if len(sys.argv) < 4:
    usage()
study_file, how = sys.argv[1:3]
study = load(study_file)
with open(study_file, encoding="utf-8") as f:
    body = f.read()
ranges = study["optimize"]["keys"]
keys = sorted(ranges)

if how == "--at" and len(sys.argv) == 4:
    source = sys.argv[3]
    tuned = load(source)
    at = {}
    for key in keys:
        section, name = key.split(".", 1)
        v = tuned.get(section, {}).get(name)
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            sys.exit(f"{source}: no number for {key!r}, a key {study_file} fits: give [{section}] {name} = VALUE")
        at[key] = float(v)
elif how == "--winner" and len(sys.argv) > 4:
    out, seeds = sys.argv[3], sys.argv[4:]
    source = f"{out} (seeds {', '.join(seeds)})"
    found = winners(out, seeds, keys)
    at = found[lowest(seeds, {s: w[0] for s, w in found.items()})][1]
else:
    usage()

bounds = []
for key in keys:
    lo, hi = ranges[key]
    v = at[key]
    if not lo <= v <= hi:
        sys.exit(
            f"{source}: {key} = {v!r} is outside [{lo}, {hi}], the range {study_file} fits it in: "
            "give a point inside it, or widen the range"
        )
    half = NEAR * (hi - lo)
    b_lo, b_hi = min(v, inward(max(lo, v - half), up=True)), max(v, inward(min(hi, v + half), up=False))
    bounds.append(f'"{key}" = [{b_lo!r}, {b_hi!r}]')
    body = pin(body, study, study_file, key, v)
# [set]'s comment is the fit's (where its start is pinned): not this study's.
body = re.sub(r"(^\[set\]\n)(?:#.*\n)+", r"\1", body, count=1, flags=re.M)
body, n = re.subn(r"^keys = \{.*\}$", "keys = { " + ", ".join(bounds) + " }", body, flags=re.M)
if n != 1:
    sys.exit(f"{study_file}: [optimize] keys must be one line, `keys = {{ ... }}`")
body = re.sub(r"^population = .*\n", "", body, flags=re.M)
for name, value in (("budget", f"{NEAR_SAMPLES}\npopulation = {NEAR_SAMPLES}"), ("seed", SEED)):
    body, n = re.subn(rf"^{name} = .*$", f"{name} = {value}", body, count=1, flags=re.M)
    if n != 1:
        sys.exit(f"{study_file}: [optimize] has no line `{name} = ...`")
sys.stdout.write(
    f"# Written by scripts/fit_near.py from {study_file}: its objective about the point of\n"
    f"# {source}, each fitted value within {NEAR:.0%} of its fitted range of the point; one\n"
    f"# generation of {NEAR_SAMPLES} candidates, the first the point itself.\n" + body
)
