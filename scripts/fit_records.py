"""The joint fit's records as scripts/fit_all.py and scripts/fit_between.py both read them:
one rule for a start's winner and for the lowest-cost start, so the line the fit scores and
the table that reports it start from the same candidate; and the study about a fitted point
(scripts/fit_near.py) as the tables that report it (scripts/fit_all.py, scripts/replication.py)
describe it. And the one way fit_between.py and fit_near.py write a study about a point:
its start pinned in [set]."""
import csv
import re
import sys

NEAR = 0.01  # scripts/fit_near.py: each fitted value within this share of its range, either side
NEAR_SAMPLES = 32  # scripts/fit_near.py: candidates, the point and the points about it


def rows_of(out, d):
    """The candidates of OUT/D/results.csv (fipm study run), in evaluation order."""
    with open(f"{out}/{d}/results.csv") as f:
        return list(csv.DictReader(f))


def best(rows):
    """(index, row) of the lowest cost, first on ties: the optimizer's own rule."""
    return min(enumerate(rows), key=lambda ir: (float(ir[1]["cost"]), ir[0]))


def lowest(seeds, cost):
    """The seed whose winner costs least, the first given on ties."""
    return min(seeds, key=lambda s: (cost[s], seeds.index(s)))


def winners(out, seeds, keys):
    """Each start's winner: seed -> (cost, {key: value}), from OUT/seed-SEED/results.csv."""
    found = {}
    for s in seeds:
        try:
            _, row = best(rows_of(out, f"seed-{s}"))
        except FileNotFoundError:
            sys.exit(f"{out}/seed-{s}/results.csv: missing: run that start first (scripts/fit_all.sh)")
        found[s] = (float(row["cost"]), {k: float(row[k]) for k in keys})
    return found


def pin(text, study, study_file, key, value):
    """The study's TEXT with its [set] line for KEY at VALUE (the first line for the key:
    [set] comes before [optimize]); a study that does not pin KEY in [set] is refused."""
    if key not in study.get("set", {}):
        sys.exit(f"{study_file}: [set] has no line for {key!r}: the start must be pinned")
    pattern = re.compile(rf'^"{re.escape(key)}" = .*$', re.M)
    return pattern.sub(lambda _: f'"{key}" = {value!r}', text, count=1)
