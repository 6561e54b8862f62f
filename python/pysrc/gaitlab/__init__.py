"""gaitlab from Python: plan a walking pattern (Huang et al. 2001), simulate it, run studies.

Every function takes a scenario as a path (``str`` or ``os.PathLike``), TOML text, a ``dict``
(the same tables as a scenario file) or ``None`` for the built-in default (the paper's Fig. 5),
plus overrides ``set={"gait.h_ao": 0.2}`` checked exactly like ``gaitlab --set``. The work runs
in Rust with the GIL released. Arrays are numpy, SI units and radians; ``.frame()`` gives a
pandas DataFrame (pandas optional). Errors raise :class:`GaitlabError` with the CLI's message.

>>> import gaitlab
>>> r = gaitlab.run(set={"gait.steps": 4})
>>> r.summary["outcome"], r.tau.shape[1]
('walked', 12)
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _gaitlab

__all__ = [
    "GaitlabError",
    "JOINT_NAMES",
    "Plan",
    "Run",
    "Study",
    "default_scenario",
    "plan",
    "run",
    "sweep",
]

GaitlabError = _gaitlab.GaitlabError
JOINT_NAMES: Tuple[str, ...] = tuple(_gaitlab.joint_names())
__version__: str = _gaitlab.__version__

Scenario = Union[None, str, "os.PathLike[str]", Mapping[str, Any]]
Overrides = Union[None, Mapping[str, Any], Sequence[str]]


def default_scenario() -> str:
    """The built-in default scenario (Fig. 5) as commented TOML, to start a new one from."""
    return _gaitlab.default_scenario()


def _scenario(s: Scenario) -> Tuple[str, str]:
    if s is None:
        return "default", ""
    if isinstance(s, Mapping):
        return "json", json.dumps(s)
    if isinstance(s, os.PathLike):
        return "path", os.fspath(s)
    if isinstance(s, str):
        # TOML text has a key (=) or a table ([...]) on some line; a path has neither.
        if "\n" in s or "=" in s:
            return "text", s
        return "path", s
    raise TypeError(f"scenario: a path, TOML text, a dict or None, not {type(s).__name__}")


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"override value {v!r}: a number, bool, string, list or dict")


def _sets(s: Overrides) -> list:
    if s is None:
        return []
    if isinstance(s, Mapping):
        return [f"{k}={_toml_value(v)}" for k, v in s.items()]
    if isinstance(s, str):
        return [s]
    return [str(x) for x in s]


class _Table:
    """Columns of f64 at a fixed rate: ``columns`` (names), ``data`` (rows × columns)."""

    def __init__(self, columns: Sequence[str], data: bytes, summary: Dict[str, Any]):
        self._summary = summary
        self.columns: Tuple[str, ...] = tuple(columns)
        self.data: np.ndarray = np.frombuffer(data, dtype="<f8").reshape(-1, len(self.columns))
        self._index = {c: i for i, c in enumerate(self.columns)}

    def column(self, name: str) -> np.ndarray:
        """One column by name."""
        try:
            return self.data[:, self._index[name]]
        except KeyError:
            raise KeyError(f"no column {name!r}; columns: {', '.join(self.columns)}") from None

    def _joints(self, prefix: str) -> np.ndarray:
        return np.column_stack([self.column(prefix + j) for j in JOINT_NAMES])

    @property
    def t(self) -> np.ndarray:
        """Time, s."""
        return self.column("t")

    @property
    def q(self) -> np.ndarray:
        """Joint angles, n × 12, rad (planned for a Plan, measured for a Run)."""
        return self._joints("q_")

    @property
    def qd(self) -> np.ndarray:
        """Joint speeds, n × 12, rad/s."""
        return self._joints("qd_")

    @property
    def zmp(self) -> np.ndarray:
        """ZMP (x, y), n × 2, m."""
        return np.column_stack([self.column("zmp_x"), self.column("zmp_y")])

    @property
    def margin(self) -> np.ndarray:
        """Stability margin, m."""
        return self.column("margin")

    @property
    def summary(self) -> Dict[str, Any]:
        """The plan's figures (Plan) or ``summary.json`` (Run), as a dict."""
        return self._summary

    def frame(self):
        """The table as a pandas DataFrame (needs pandas), indexed by time."""
        import pandas as pd

        return pd.DataFrame(self.data, columns=list(self.columns)).set_index("t")


class Plan(_Table):
    """A planned walking pattern sampled at ``rate`` Hz (no simulation).

    ``q``, ``qd``: n × 12 joint angles and speeds (columns in :data:`JOINT_NAMES` order);
    ``hip``: n × 3; ``zmp``: n × 2 planned ZMP; ``margin``: planned stability margin, m;
    ``support``: 0 double, 1 left, 2 right; ``summary``: the plan's figures (margin, hip
    heights and the searched hip parameters)."""

    @property
    def hip(self) -> np.ndarray:
        return np.column_stack([self.column(c) for c in ("hip_x", "hip_y", "hip_z")])

    @property
    def support(self) -> np.ndarray:
        return self.column("support")


class Run(_Table):
    """A simulated run, every simulator step (``sim.dt``, 0.5 ms by default: the rate the
    summary's figures are computed at).

    ``q``, ``q_planned``, ``qd``, ``tau``: n × 12 (rad, rad/s, N m); ``zmp``, ``zmp_planned``:
    n × 2 (m; NaN where no foot touches); ``margin``, ``margin_planned``: m;
    ``foot_wrench``: n × 2 × 6 (left, right; force N and torque N m about the ankle centre,
    world axes); ``summary``: ``summary.json`` as a dict (outcome, margins, every joint's
    figures, ``sizing``, touchdowns and lift-offs)."""

    @property
    def q_planned(self) -> np.ndarray:
        return self._joints("q_planned_")

    @property
    def tau(self) -> np.ndarray:
        return self._joints("tau_")

    @property
    def zmp_planned(self) -> np.ndarray:
        return np.column_stack([self.column("zmp_planned_x"), self.column("zmp_planned_y")])

    @property
    def margin_planned(self) -> np.ndarray:
        return self.column("margin_planned")

    @property
    def foot_wrench(self) -> np.ndarray:
        parts = ("fx", "fy", "fz", "mx", "my", "mz")
        return np.stack(
            [np.column_stack([self.column(f"{s}_foot_{c}") for c in parts]) for s in ("l", "r")],
            axis=1,
        )


class Study:
    """A sweep's output folder: ``cases`` (id → ``summary.json`` dict; a case without a
    feasible plan is absent), ``table`` (the rows of ``summary.csv`` as dicts), ``frame()``."""

    def __init__(self, out: Path, report: str):
        self.out = out
        self.report = report
        self.cases: Dict[str, Dict[str, Any]] = {}
        for d in sorted((out / "cases").iterdir()):
            f = d / "summary.json"
            if f.is_file():
                self.cases[d.name] = json.loads(f.read_text())
        with open(out / "summary.csv", newline="") as f:
            self.table = list(csv.DictReader(f))

    def frame(self):
        """``summary.csv`` as a pandas DataFrame (needs pandas)."""
        import pandas as pd

        return pd.read_csv(self.out / "summary.csv")


def plan(scenario: Scenario = None, *, set: Overrides = None, rate: float = 1000.0) -> Plan:
    """The walking pattern of ``scenario`` sampled at ``rate`` Hz (``gaitlab plan``)."""
    kind, value = _scenario(scenario)
    cols, data, summary = _gaitlab.plan(kind, value, _sets(set), float(rate))
    return Plan(cols, data, json.loads(summary))


def run(
    scenario: Scenario = None,
    *,
    set: Overrides = None,
    duration: Optional[float] = None,
    log: Union[None, str, "os.PathLike[str]"] = None,
) -> Run:
    """Plan and simulate ``scenario`` (``gaitlab run``); ``log`` writes its MCAP log. A fall
    is not an error: ``summary["fell"]`` and ``summary["outcome"]`` say it."""
    kind, value = _scenario(scenario)
    cols, data, summary = _gaitlab.run(
        kind,
        value,
        _sets(set),
        None if duration is None else float(duration),
        None if log is None else os.fspath(log),
    )
    return Run(cols, data, json.loads(summary))


def sweep(file: Union[str, "os.PathLike[str]"], out: Union[str, "os.PathLike[str]"], *, jobs: Optional[int] = None) -> Study:
    """Run a sweep file into folder ``out`` (``gaitlab sweep``; a rerun resumes)."""
    jobs = jobs if jobs is not None else (os.cpu_count() or 1)
    report = _gaitlab.sweep(os.fspath(file), os.fspath(out), int(jobs))
    return Study(Path(out), report)
