"""fipm from Python: runs, studies and controllers written in Python.

A thin layer over the native module ``fipm._fipm`` (PyO3, ``python/src/lib.rs``), which calls
the fipm library itself: :func:`run` is ``fipm run``, :func:`study` is ``fipm study run``,
:func:`config` is ``fipm config``, :func:`bench` is ``fipm bench --scenario``. Every run
writes the run folder ``fipm run`` writes (into a temporary folder when ``out`` is None) and
its files are read back here, so a run's columns are the CSV files' bytes, by name.

Columns come as a pandas DataFrame where pandas is installed, else as a dict of numpy arrays
(an empty field is NaN; a word column such as ``stance`` stays text). See docs/python.md.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import tempfile
import tomllib
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from . import _fipm
from ._fipm import JOINTS, FipmError, Sensors

try:  # pandas where it is installed (Debian's python3-pandas), numpy arrays otherwise
    import pandas as _pd
except ImportError:  # pragma: no cover - depends on the machine
    _pd = None

__all__ = [
    "JOINTS",
    "FipmError",
    "Sensors",
    "Run",
    "StudyResult",
    "run",
    "study",
    "config",
    "config_toml",
    "bench",
    "read_table",
    "SCENARIOS",
]
__version__ = _fipm.__version__

#: The scenarios ``fipm run`` knows.
SCENARIOS = ("stand", "walk", "step", "dumbbell", "push", "kick", "snow", "stones", "reduced")


def _value(v: Any) -> str:
    """A ``--set`` value as fipm reads it (TOML): true/false, numbers, strings, arrays."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, np.integer, np.floating)):
        return repr(float(v)) if isinstance(v, (float, np.floating)) else str(int(v))
    if isinstance(v, str):
        return v
    return json.dumps(v)


def _sets(set: Mapping[str, Any] | list[str] | None) -> list[str]:
    """``set={"walk.z0": 0.68}`` or ``["walk.z0=0.68"]`` as the ``--set`` list, in order."""
    if set is None:
        return []
    if isinstance(set, Mapping):
        return [f"{k}={_value(v)}" for k, v in set.items()]
    return [str(s) for s in set]


def _column(values: list[str]) -> np.ndarray:
    """A CSV column as floats (an empty field NaN), or as text if any field is not a number."""
    try:
        return np.array([float(v) if v != "" else math.nan for v in values], dtype=float)
    except ValueError:
        return np.array(values, dtype=object)


def read_table(path: str | os.PathLike):
    """A CSV file fipm wrote: a pandas DataFrame, or without pandas a dict of numpy arrays."""
    if _pd is not None:
        return _pd.read_csv(path)
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    return {name: _column([r[k] for r in body]) for k, name in enumerate(header)}


class Run:
    """One run as ``fipm run`` wrote it.

    ``trace`` (one row per 1 ms tick), ``steps`` (one per touchdown) and ``qpos`` give every
    column by name; ``summary`` is summary.json, ``config`` the complete configuration
    (config.toml, as a dict; ``config_toml`` its text), ``mode`` the controller's name,
    ``tables`` every CSV file of the folder by name (``phase`` for ``reduced``,
    ``dumbbell`` for the dumbbell), ``path`` the folder (None when it was temporary), and
    ``line`` what ``fipm run`` prints last.
    """

    def __init__(self, folder: Path, mode: str, line: str, keep: bool):
        self.path = folder if keep else None
        self.mode = mode
        self.line = line
        self.summary = json.loads((folder / "summary.json").read_text())
        self.config_toml = (folder / "config.toml").read_text()
        self.config = tomllib.loads(self.config_toml)
        self.tables = {p.stem: read_table(p) for p in sorted(folder.glob("*.csv"))}

    @property
    def trace(self):
        return self.tables.get("trace")

    @property
    def steps(self):
        return self.tables.get("steps")

    @property
    def qpos(self):
        return self.tables.get("qpos")

    @property
    def fell(self) -> bool:
        return bool(self.summary["fell"])

    def __repr__(self) -> str:
        return f"<fipm.Run {self.line!r}>"


def _controllers(controller, name: str | None) -> tuple[str | None, dict | None]:
    if controller is None:
        return name, None
    name = name or getattr(controller, "name", None) or "python"
    return name, {name: controller}


def run(
    scenario: str,
    mode: str | None = None,
    preset: str | None = None,
    duration: float | None = None,
    set: Mapping[str, Any] | list[str] | None = None,
    profile: str | os.PathLike | None = None,
    out: str | os.PathLike | None = None,
    *,
    controller: Any = None,
    config: str | os.PathLike | None = None,
    model: str | os.PathLike | None = None,
    save_state_at: list[float] | None = None,
    from_state: str | os.PathLike | None = None,
) -> Run:
    """Runs ``scenario`` as ``fipm run SCENARIO`` does, with the same options.

    ``mode``: a controller by name (``fipm``, ``ipm``, ``joint-servo``; None: the
    scenario's own, as the command's default: ``joint-servo`` for ``stand``, ``fipm``
    otherwise). ``set``: a dict of configuration keys (or a list of ``KEY=VALUE``), applied
    after ``preset`` and ``config`` as ``--set`` is. ``out``: write the run folder there (the
    same bytes ``fipm run --out`` writes); None: a temporary folder, read and removed.

    ``controller``: a controller written in Python instead: an object with
    ``tick(sensors)`` returning six torques in :data:`JOINTS` order (or a class or function
    that makes one); ``mode`` (else its ``name`` attribute, else ``"python"``) is its name in
    the summary. Docs: docs/python.md.
    """
    name, controllers = _controllers(controller, mode)
    args = dict(
        mode=name,
        preset=preset,
        duration=None if duration is None else float(duration),
        sets=_sets(set),
        profile=None if profile is None else os.fspath(profile),
        config=None if config is None else os.fspath(config),
        model=None if model is None else os.fspath(model),
        save_at=[float(t) for t in (save_state_at or [])],
        controllers=controllers,
    )
    args["from"] = None if from_state is None else os.fspath(from_state)
    if out is not None:
        folder = Path(out)
        mode_name, line = _fipm.run_scenario(scenario, os.fspath(folder), **args)
        return Run(folder, mode_name, line, keep=True)
    with tempfile.TemporaryDirectory(prefix="fipm-run-") as tmp:
        folder = Path(tmp) / "run"
        mode_name, line = _fipm.run_scenario(scenario, os.fspath(folder), **args)
        return Run(folder, mode_name, line, keep=False)


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(k: str) -> str:
    return k if _BARE_KEY.match(k) else json.dumps(k)


def _toml_scalar(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_scalar(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_scalar(x)}" for k, x in v.items()) + "}"
    raise FipmError(f"a study value {v!r}: give numbers, strings, booleans, lists or dicts")


def _toml(d: Mapping[str, Any], prefix: str = "") -> str:
    """A study dict as the TOML file it stands for (tables for nested dicts)."""
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, Mapping):
            tables.append((k, v))
        else:
            lines.append(f"{_toml_key(k)} = {_toml_scalar(v)}")
    text = "\n".join(lines) + ("\n" if lines else "")
    for k, v in tables:
        name = f"{prefix}.{_toml_key(k)}" if prefix else _toml_key(k)
        text += f"\n[{name}]\n" + _toml(v, name)
    return text


class StudyResult:
    """A study as ``fipm study run`` wrote it: ``results`` (results.csv), ``summary`` (the
    line it ends with, and how many runs it simulated, reused and lost, and its wall time),
    ``record`` (study.json) and ``path`` (the folder)."""

    def __init__(self, folder: Path, summary: dict):
        self.path = folder
        self.summary = summary
        self.results = read_table(folder / "results.csv")
        self.record = json.loads((folder / "study.json").read_text())

    def __repr__(self) -> str:
        return f"<fipm.StudyResult {self.path}: {self.summary['line']}>"


def study(
    path_or_dict: str | os.PathLike | Mapping[str, Any],
    out: str | os.PathLike,
    threads: int | None = None,
    *,
    controllers: Mapping[str, Callable[[], Any]] | None = None,
    traces: bool = False,
    shard: str | None = None,
    model: str | os.PathLike | None = None,
    restart: bool = False,
) -> StudyResult:
    """Runs (or resumes) a study as ``fipm study run FILE --out OUT`` does.

    ``path_or_dict``: a study file, or a dict with a study file's keys (``{"scenario":
    "push", "modes": ["fipm"], "grid": {"push.force": [50, 150]}}``; paths in it are
    relative to the working folder, as in a file). ``controllers``: Python controllers by
    name, each a class or function that makes one controller for each run; the study's
    ``modes`` name them beside ``fipm`` and ``ipm``. ``threads``: as ``--threads`` (None:
    one per core); the results do not depend on it.
    """
    out = Path(out)
    kw = dict(
        threads=threads,
        shard=shard,
        traces=traces,
        model=None if model is None else os.fspath(model),
        restart=restart,
        controllers=dict(controllers) if controllers else None,
    )
    if isinstance(path_or_dict, Mapping):
        with tempfile.TemporaryDirectory(prefix="fipm-study-") as tmp:
            file = Path(tmp) / "study.toml"
            file.write_text(_toml(path_or_dict))
            line, sim, reused, failed, wall = _fipm.run_study(os.fspath(file), os.fspath(out), **kw)
    else:
        line, sim, reused, failed, wall = _fipm.run_study(
            os.fspath(path_or_dict), os.fspath(out), **kw
        )
    summary = dict(line=line, simulated=sim, reused=reused, failed=failed, wall_time=wall)
    return StudyResult(out, summary)


_UNIT = re.compile(r",\s*([^,()]+?)\s*(?:\(|\.\s|\.$|;)")


def _unit(doc: str) -> str:
    """The unit a key's meaning states after its first comma (``Simulated duration, s.``)."""
    m = _UNIT.search(doc)
    if not m:
        return ""
    u = m.group(1)
    return u if len(u) <= 12 and re.fullmatch(r"[A-Za-z0-9/^ .*-]+", u) else ""


def config(config: str | os.PathLike | None = None, set=None):
    """Every configuration key as ``fipm config`` lists it: key, default, unit, range and
    meaning (the defaults, or those of ``config`` and ``set``). A DataFrame with pandas,
    else a list of dicts."""
    rows = [
        dict(key=k, default=v, unit=_unit(doc), range=r or "", meaning=doc)
        for k, v, doc, r in _fipm.config_keys(
            None if config is None else os.fspath(config), _sets(set)
        )
    ]
    if _pd is not None:
        return _pd.DataFrame(rows, columns=["key", "default", "unit", "range", "meaning"])
    return rows


def config_toml(config: str | os.PathLike | None = None, set=None) -> str:
    """The complete configuration as a file (``fipm config --toml``)."""
    return _fipm.config_toml(None if config is None else os.fspath(config), _sets(set))


def bench(
    scenario: str = "stand",
    *,
    mode: str | None = None,
    controller: Any = None,
    set=None,
) -> dict:
    """``fipm bench --scenario SCENARIO`` (stand, step or walk), of a built-in controller by
    ``mode`` or of a Python ``controller`` (a class or function that makes one per round):
    the bench's fields (``overhead_us_per_tick``: the loop's time beyond bare ``mj_step``
    per 1 ms tick), as ``fipm bench --json`` prints them."""
    name, controllers = _controllers(controller, mode)
    with tempfile.TemporaryDirectory(prefix="fipm-bench-") as tmp:
        text = _fipm.bench_scenario(
            scenario, tmp, mode=name, sets=_sets(set), controllers=controllers
        )
    return json.loads(text)
