#!/usr/bin/python3
"""The line between two starts' winners of the joint fit, as one-candidate studies.

usage: scripts/fit_between.py RESULTS/fit-all STUDY.toml SEED...

Where independent starts end apart, is it one valley they have not yet crossed, or two
basins with a ridge between them? For each start other than the lowest-cost one, writes the
points t = 1/8, ..., 7/8 of the straight line (in the fit's own keys) from the lowest-cost
start's winner (t = 0) to that start's winner (t = 1) as studies of one candidate:
RESULTS/fit-all/between-A-B-K.toml, STUDY with its [set] at the point and budget 1 (the
first candidate of a study is its start, scored). Prints their names, one a line, for
scripts/fit_all.sh to run (a symbolic link at a name is refused); scripts/fit_all.py tables them. The ends are not rescored: they
are the winners, in their starts' results.csv.
"""
import os
import re
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fit_records import lowest, pin, winners  # noqa: E402
from outfile import write_text  # noqa: E402

POINTS = 8  # segments of each line: 7 points inside it

out, study_file = sys.argv[1:3]
seeds = sys.argv[3:]
with open(study_file, "rb") as f:
    study = tomllib.load(f)
with open(study_file, encoding="utf-8") as f:
    text = f.read()
keys = sorted(study["optimize"]["keys"])


found = winners(out, seeds, keys)
base = lowest(seeds, {s: w[0] for s, w in found.items()})
for other in seeds:
    if other == base:
        continue
    a, b = found[base][1], found[other][1]
    for k in range(1, POINTS):
        t = k / POINTS
        body = text
        for key in keys:
            v = a[key] + t * (b[key] - a[key])
            body = pin(body, study, study_file, key, v)
        body = re.sub(r"^budget = .*$", "budget = 1", body, count=1, flags=re.M)
        name = f"{out}/between-{base}-{other}-{k}.toml"
        write_text(name, body)
        print(name)
