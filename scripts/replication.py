#!/usr/bin/python3
"""The replication table: every claim of the paper's Figures 6, 7, 11, 12, 14 and 15 that a
number can test, the band we read from the paper's words, the value on the paper's controller
(--preset paper) and on our defaults, and a verdict by the band.

usage: scripts/replication.py RESULTS > tables/replication.md

RESULTS is the main job's results/ (scripts/reproduce.sh): nothing here runs a simulation,
and every number comes from a file a run wrote there. docs/replication.md shows the table
(a generated block, scripts/docs.py) beside where each band comes from.
"""
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fit_records import NEAR  # noqa: E402


def load_json(root, *parts):
    with open(os.path.join(root, *parts), encoding="utf-8") as f:
        return json.load(f)


def columns(root, run, name):
    """The columns of a run's CSV file `name`, as lists of strings by header."""
    with open(os.path.join(root, run, name), encoding="utf-8", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {h: [r[i] for r in body] for i, h in enumerate(header)}


def floats(values):
    return [float(v) if v not in ("", "nan", "NaN") else math.nan for v in values]


# --- what each claim measures, from a run's folder (or the reduced model's summary) -------


def phase(root, preset):
    """The reduced model's Figure 7 summary: the paper's laws, or our defaults'."""
    return load_json(root, "phase" if preset == "paper" else "phase-default", "summary.json")


def push_of(summary, mode, name):
    return next(p for p in summary[mode] if p["name"] == name)


def summary(root, run):
    return load_json(root, run, "summary.json")


def metric(run, key):
    def get(root):
        return summary(root, run)["metrics"][key]

    return get


def fell(run):
    def get(root):
        return bool(summary(root, run)["fell"])

    return get


class Dumbbell:
    """Figure 14's numbers from a dumbbell run's summary: MuJoCo's trunk COM for the
    position (`disturbance.recovery`), the controller's commanded ZMP and two-foot error, as
    the paper plots (the `ctrl_*_disturbance` metrics)."""

    def __init__(self, root, run):
        s = summary(root, run)
        self.fell = s["fell"]
        rec = s["disturbance"]["recovery"]
        self.excursion_signed = rec["excursion_signed"]
        self.offset_after_8s = rec["offset_after_8s_max"]
        self.end = s["duration"]
        m = s["metrics"]
        self.zmp_p99 = m["ctrl_zmp_cmd_p99_after_disturbance"]
        self.first_error = m["ctrl_foot_error_first_after_disturbance"]
        self.error_before = m["ctrl_foot_error_max_abs_before_disturbance"]

    def back_from_8s(self):
        """Largest |x - x at the impact| from 8 s after the impact to the end, m."""
        return nan_if_none(self.offset_after_8s)

    def zmp_p99_after(self):
        return nan_if_none(self.zmp_p99)

    def first_foot_error_after(self):
        return nan_if_none(self.first_error)

    def foot_error_before(self):
        return nan_if_none(self.error_before)


def nan_if_none(v):
    return math.nan if v is None else v


def dumbbell(run, what):
    def get(root):
        d = Dumbbell(root, run)
        if d.fell:
            return "fell"
        return what(d)

    return get


def workspace(root, what):
    ws = columns(root, "workspace", "figure11.csv")
    rows = list(zip(ws["sweep"], floats(ws["pitch"]), floats(ws["z"]), floats(ws["x_sw_min"]), floats(ws["x_sw_max"])))
    return what(rows)


def pitch0_range(rows):
    r = next(r for r in rows if r[0] == "pitch" and abs(r[1]) < 1e-9)
    return (r[3], r[4])


def widest_height(rows):
    h = [r for r in rows if r[0] == "height" and math.isfinite(r[3]) and math.isfinite(r[4])]
    return max(h, key=lambda r: r[4] - r[3])[2]


# --- the claims ---------------------------------------------------------------------------

# Each: figure, the paper's words (short), the band as text, the test of a value, how to get
# the value for the paper preset and for our defaults (None: the same run serves both, as
# geometry does), the reading a verdict rests on, and, where the claim is a term of the joint
# fit's objective (studies/fit-paper-all.toml), the term (the "near the preset" column).
def between(lo, hi):
    return lambda v: isinstance(v, float) and lo <= v <= hi


def at_most(hi):
    return lambda v: isinstance(v, float) and abs(v) <= hi


def is_false(v):
    return v is False


CLAIMS = [
    (
        "6",
        "\"Whatever state the passive linear inverted pendulum is in, it will ultimately fall down\"",
        "not a main-job number: tests/phase_plane.rs (passive_orbit_energy_is_conserved)",
        None,
        None,
        None,
        "-",
    ),
    (
        "7 (a)",
        "A: \"IPM coasts on E = 0.1\" until its next touchdown",
        "IPM's E before the first touchdown 0.085-0.115 J/kg",
        between(0.085, 0.115),
        lambda root: push_of(phase(root, "paper"), "ipm", "A")["energy_before_touchdown"],
        lambda root: push_of(phase(root, "default"), "ipm", "A")["energy_before_touchdown"],
        "the reduced model (the laws alone)",
    ),
    (
        "7 (a)",
        "O: the IPM \"cycles R-S-T-U ... moving about 0.2 m back and forth\"",
        "IPM's x peak-to-peak over whole steps after O 0.15-0.25 m",
        between(0.15, 0.25),
        lambda root: push_of(phase(root, "paper"), "ipm", "O")["cycle"]["x_peak_to_peak"],
        lambda root: push_of(phase(root, "default"), "ipm", "O")["cycle"]["x_peak_to_peak"],
        "the reduced model",
    ),
    (
        "7 (b)",
        "A: \"FIPM's ankle brings E to about 0.05 before that touchdown\"",
        "FIPM's E before the first touchdown 0.035-0.065 J/kg",
        between(0.035, 0.065),
        lambda root: push_of(phase(root, "paper"), "fipm", "A")["energy_before_touchdown"],
        lambda root: push_of(phase(root, "default"), "fipm", "A")["energy_before_touchdown"],
        "the reduced model",
        "reduced.a_energy_before_touchdown",
    ),
    (
        "7 (b)",
        "F: \"FIPM's ankle alone brings E to 0\"",
        "FIPM's abs(E) before the first touchdown <= 0.005 J/kg",
        at_most(0.005),
        lambda root: push_of(phase(root, "paper"), "fipm", "F")["energy_before_touchdown"],
        lambda root: push_of(phase(root, "default"), "fipm", "F")["energy_before_touchdown"],
        "the reduced model",
        "reduced.f_energy_before_touchdown",
    ),
    (
        "7 (b)",
        "O: \"FIPM stands still\"",
        "FIPM at rest within 2 s of the push (s)",
        lambda v: isinstance(v, float) and v <= 2.0,
        lambda root: push_of(phase(root, "paper"), "fipm", "O")["rest_after"],
        lambda root: push_of(phase(root, "default"), "fipm", "O")["rest_after"],
        "the reduced model",
        "reduced.o_rest_after",
    ),
    (
        "11 (a)",
        "\"when the body pitch angle is 0 rad, the range x_sw is at its largest, from -200 to 200 mm\"",
        "x_sw's ends at pitch 0, z0 0.7 m within 10 mm of -0.200 and +0.200 m",
        lambda v: abs(v[0] + 0.2) <= 0.01 and abs(v[1] - 0.2) <= 0.01,
        lambda root: workspace(root, pitch0_range),
        None,
        "the model's geometry and joint limits (models/README.md)",
    ),
    (
        "11 (b)",
        "\"the range of x_sw is largest when the body height is just above 684 mm\"",
        "the widest range at a height of 0.684-0.700 m",
        between(0.684, 0.700),
        lambda root: workspace(root, widest_height),
        None,
        "the model's geometry",
    ),
    (
        "12",
        "\"displacement tracking error about 0.1 m\"",
        "largest displacement error <= 0.1 m",
        at_most(0.1),
        metric("paper-walk-fipm", "displacement_error_max"),
        metric("walk-fipm", "displacement_error_max"),
        "profiles/walk.csv, our reading of the paper's v_d",
        "walk.displacement_error_max",
    ),
    (
        "12",
        "height \"about 700 mm\" within 5 mm",
        "p99 of the height error <= 5 mm",
        at_most(0.005),
        metric("paper-walk-fipm", "height_error_p99"),
        metric("walk-fipm", "height_error_p99"),
        "-",
        "walk.height_error_p99",
    ),
    (
        "12",
        "pitch error \"about 0.1 rad\"",
        "largest pitch error <= 0.1 rad",
        at_most(0.1),
        metric("paper-walk-fipm", "pitch_error_max_abs"),
        metric("walk-fipm", "pitch_error_max_abs"),
        "-",
        "walk.pitch_error_max_abs",
    ),
    (
        "12",
        "the biped walks the session",
        "no fall",
        is_false,
        fell("paper-walk-fipm"),
        fell("walk-fipm"),
        "-",
    ),
] + [
    # The same targets on a profile no fit saw: 0.5 m/s, the top of the paper's range.
    (
        "12",
        f"{words}, on a profile no fit saw (profiles/fast-0.5.csv: 0.5 m/s)",
        band,
        test,
        get("paper-walk-unseen-fipm"),
        get("walk-unseen-fipm"),
        "-",
    )
    for words, band, test, get in [
        (
            "displacement error \"about 0.1 m\"",
            "largest displacement error <= 0.1 m",
            at_most(0.1),
            lambda run: metric(run, "displacement_error_max"),
        ),
        (
            "height within 5 mm",
            "p99 of the height error <= 5 mm",
            at_most(0.005),
            lambda run: metric(run, "height_error_p99"),
        ),
        (
            "pitch error \"about 0.1 rad\"",
            "largest pitch error <= 0.1 rad",
            at_most(0.1),
            lambda run: metric(run, "pitch_error_max_abs"),
        ),
        ("the biped walks it", "no fall", is_false, fell),
    ]
] + [
    (
        "14 (a)",
        "\"moves backward upon the dumbbell's impact\"",
        "pushed back by at least 2 cm (m, signed)",
        lambda v: isinstance(v, float) and v <= -0.02,
        dumbbell("paper-dumbbell-fipm", lambda d: d.excursion_signed),
        dumbbell("dumbbell-fipm", lambda d: d.excursion_signed),
        "dumbbell.restitution (a reading: models/README.md, Dumbbell)",
        "dumbbell.excursion_signed",
    ),
    (
        "14 (a)",
        "\"before returning automatically to its original position\"",
        "within 1 cm of where it stood from 8 s after the impact to the end of 20 s (largest offset, m)",
        at_most(0.01),
        dumbbell("paper-dumbbell-fipm", lambda d: d.back_from_8s() if d.end >= 19.99 else "run < 20 s"),
        dumbbell("dumbbell-fipm", lambda d: d.back_from_8s() if d.end >= 19.99 else "run < 20 s"),
        "rest_descent (stepping in place at rest); dumbbell.restitution",
        "dumbbell.offset_after_8s_max",
    ),
    (
        "14 (c)",
        "\"the stance foot ZMP fluctuates continuously in a range of about +/-50 mm\"",
        "p99 of abs(zmp_cmd) (eq. 9) from the impact to the end <= 60 mm",
        at_most(0.06),
        dumbbell("paper-dumbbell-fipm", Dumbbell.zmp_p99_after),
        dumbbell("dumbbell-fipm", Dumbbell.zmp_p99_after),
        "dumbbell.restitution",
        "dumbbell.ctrl_zmp_cmd_p99_after_disturbance",
    ),
    (
        "14 (d)",
        "two-foot error \"about 100 mm\" at the impact, \"more than the ZMP wave of 50 mm\"",
        "abs(two-foot error) at the first touchdown after the impact 70-150 mm",
        between(0.07, 0.15),
        dumbbell("paper-dumbbell-fipm", Dumbbell.first_foot_error_after),
        dumbbell("dumbbell-fipm", Dumbbell.first_foot_error_after),
        "dumbbell.restitution",
        "dumbbell.ctrl_foot_error_first_after_disturbance",
    ),
    (
        "14 (d)",
        "before the impact the error is \"near the ZMP size\"",
        "largest abs(two-foot error) before the impact <= 50 mm",
        at_most(0.05),
        dumbbell("paper-dumbbell-fipm", Dumbbell.foot_error_before),
        dumbbell("dumbbell-fipm", Dumbbell.foot_error_before),
        "-",
        "dumbbell.ctrl_foot_error_max_abs_before_disturbance",
    ),
] + [
    (
        "15",
        f"{what}: \"balanced as well\"",
        "no fall",
        is_false,
        fell(f"paper-{run}-fipm"),
        fell(f"{run}-fipm"),
        "-",
    )
    for what, run in [
        ("hand push (150 N forward)", "push-fwd"),
        ("hand push (150 N backward)", "push-back"),
        ("foot kick", "kick"),
        ("snow ground", "snow-walk"),
        ("stone ground", "stones-walk"),
    ]
]


# --- the ground under the claims ----------------------------------------------------------
# Every number above assumes feet that hold: the controller measures the body from a stance
# foot it takes as fixed, so a sliding foot moves the robot unseen. Per run, MuJoCo's own
# slide of the loaded feet where they press (summary.json's slip.slide_*), held by the
# floor test's bound (tests/floor.rs: under 2 mm over any stance, 5 mm net over the run);
# beside it, how far a sole's middle moved, which a sole rocking over a stone also moves.
STANCE_SLIDE, NET_SLIDE = 0.002, 0.005
GROUND_RUNS = [
    ("12, walking (floor)", "walk"),
    ("12, a profile no fit saw (floor)", "walk-unseen"),
    ("14, dumbbell (floor)", "dumbbell"),
    ("15, hand push forward (floor)", "push-fwd"),
    ("15, foot kick (floor)", "kick"),
    ("15, snow", "snow-walk"),
    ("15, stones", "stones-walk"),
]


def ground(root, run):
    """(slide per stance, net slide, sole middle's motion per stance), m; None if not run."""
    try:
        slip = summary(root, run).get("slip") or {}
    except FileNotFoundError:
        return None
    return slip.get("slide_stance_max"), slip.get("slide_net_max_abs"), slip.get("slip_stance_max")


def ground_cells(v):
    if v is None or v[0] is None:
        return ["missing", "-"]
    stance, net, middle = v
    held = stance < STANCE_SLIDE and abs(net) < NET_SLIDE
    return [f"{1000 * stance:.2f} / {1000 * net:.2f} / {1000 * middle:.2f}", "hold" if held else "slide"]


def ground_table(root):
    out = [
        "| run | paper preset: slide per stance / net / sole middle per stance (mm) | feet | our defaults: the same (mm) | feet |",
        "|---|---|---|---|---|",
    ]
    for what, run in GROUND_RUNS:
        cells = ground_cells(ground(root, f"paper-{run}-fipm")) + ground_cells(ground(root, f"{run}-fipm"))
        out.append(f"| {what} | " + " | ".join(cells) + " |")
    return out


# --- a little way off the preset ---------------------------------------------------------
# results/near-preset (scripts/reproduce.sh runs scripts/fit_near.py): the joint fit's
# objective at the preset, its first candidate, and at points about it, each fitted value
# within NEAR of its fitted range. Does a claim the preset meets stay met a little way off it?
NEAR_RUN = "near-preset"


def near_rows(root):
    """The near study's candidates, the preset first; None where it was not run."""
    try:
        with open(os.path.join(root, NEAR_RUN, "results.csv"), encoding="utf-8", newline="") as f:
            return list(csv.DictReader(f))
    except FileNotFoundError:
        return None


def near_cell(rows, term, test, preset_value):
    """How many of the near study's candidates meet the claim's band, by its own test."""
    if term is None:
        return "-"
    if rows is None:
        return f"missing {NEAR_RUN}/results.csv"
    if term not in rows[0]:
        sys.exit(
            f"{NEAR_RUN}/results.csv: no column {term!r}: the claim names a term that "
            "studies/fit-paper-all.toml's objective does not have; mend the claim's term"
        )
    values = [float(r[term]) if r[term] != "" else None for r in rows]
    start = values[0]
    if isinstance(preset_value, float) and (
        start is None or not math.isclose(start, preset_value, rel_tol=1e-5, abs_tol=1e-12)
    ):
        sys.exit(
            f"{NEAR_RUN}/results.csv: its first candidate's {term} is {start}, but the preset's "
            f"own run gives {preset_value}: the study did not score the preset these runs used. "
            "Either studies/fitted-paper.toml and --preset paper (config::PAPER_GAINS) differ "
            "(tests/paper_preset.rs holds them equal), or results/ holds runs of two builds: "
            "run scripts/reproduce.sh whole with one build"
        )
    met = sum(v is not None and test(v) for v in values)
    fell = sum(r["fell"] == "1" for r in rows)
    known = [v for v in values if v is not None]
    spread = f", {show(min(known))} to {show(max(known))}" if known else ""
    falls = f", {fell} fell" if fell else ""
    return f"{met} of {len(values)}{spread}{falls}"


def show(v):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "fell" if v else "no fall"
    if isinstance(v, str):
        return v
    if isinstance(v, tuple):
        return "{:+.3f} to {:+.3f}".format(*v)
    return "{:.3g}".format(v)


def value(get, root):
    """A claim's value from the files, or what kept it from being measured."""
    try:
        v = get(root)
    except FileNotFoundError as e:
        return f"missing {os.path.relpath(e.filename, root)}"
    return v


def verdict(test, v):
    if test is None or isinstance(v, str) and v.startswith("missing"):
        return "-"
    return "reproduced" if test(v) else "not"


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    root = sys.argv[1]
    out = [
        "| Figure | the paper | band (our reading) | paper preset | verdict | near the preset: within the band | our defaults | verdict | rests on |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    counts = {"paper": 0, "default": 0, "claims": 0, "near": 0, "held": 0}
    near = near_rows(root)
    for fig, words, band, test, paper, ours, rests, *term in CLAIMS:
        term = term[0] if term else None
        pv = value(paper, root) if paper else None
        dv = value(ours, root) if ours else (pv if paper else None)
        vp, vd = verdict(test, pv), verdict(test, dv)
        if test is not None:
            counts["claims"] += 1
            counts["paper"] += vp == "reproduced"
            counts["default"] += vd == "reproduced"
        cell = near_cell(near, term, test, pv)
        if term is not None and near is not None and vp == "reproduced":
            counts["near"] += 1
            counts["held"] += cell.startswith(f"{len(near)} of ")
        out.append(
            f"| {fig} | {words} | {band} | {show(pv)} | {vp} | {cell} | {show(dv)} | {vd} | {rests} |"
        )
    out.append("")
    out.append(
        f"Reproduced by the band: the paper preset {counts['paper']} of {counts['claims']} claims, "
        f"our defaults {counts['default']} of {counts['claims']}."
    )
    if near is not None:
        out.append("")
        out.append(
            "Near the preset: the joint fit's objective (studies/fit-paper-all.toml) at the preset "
            f"and {len(near) - 1} points about it, each fitted value drawn within {NEAR:.0%} of its "
            f"fitted range (results/{NEAR_RUN}, scripts/fit_near.py); how many of the {len(near)} meet "
            "each band that is a term of it, and their values' range. Of the "
            f"{counts['near']} such claims the preset reproduces, {counts['held']} hold at every "
            "one of those points; the others are met at the preset but not all about it."
        )
    out.append("")
    out.append(
        "The ground under them: the FIPM's loaded feet on each surface, by MuJoCo's slide where "
        f"they press (they hold: under {1000 * STANCE_SLIDE:g} mm over any stance and "
        f"{1000 * NET_SLIDE:g} mm net over the run, the floor test's bound).")
    out.append("")
    out.extend(ground_table(root))
    print("\n".join(out))


if __name__ == "__main__":
    main()
