"""The scenario schema: field checkers, the configuration records, the key sets of each
table, genes and tabulated trajectories as a scenario reads them."""

from __future__ import annotations

import csv
import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hexapilot import _core
from hexapilot.genes import (
    AXES,
    DEFAULT_BOUNDS,
    admissible,
    gene_kind,
    gene_names,
    interval_text,
)
from hexapilot.tuning.settings import GASettings

#: Built-in desired motions (docs/mechanism.md, "Scenarios"), with their default t_span in s.
BUILTIN_TRAJECTORIES = {
    name: _core.trajectory(name).default_t_span
    for name in ("path1", "path2", "path3", "step", "twist")
}
"""The built-in trajectories and their default spans [s] (the core's)."""

MAX_POPULATION = int(os.environ.get("HEXAPILOT_MAX_POPULATION", "100000"))
"""Largest ``tuning.population`` a scenario may ask for (about 1 KB of memory per individual
and generation in Python, and one simulation each): raise it with the environment variable
HEXAPILOT_MAX_POPULATION."""

#: Names of the six task-space axes with their user units (angles in degrees).
AXIS_NAMES_DEG = tuple(f"{a}_m" for a in AXES[:3]) + tuple(f"{a}_deg" for a in AXES[3:])


class ScenarioError(ValueError):
    """A scenario file or value is malformed or inconsistent.

    Parameters
    ----------
    field : str
        Dotted name of the offending field, or "".
    message : str
        What is wrong.
    source : str
        The file or scenario name.

    Attributes
    ----------
    field : str
        Dotted name of the offending field (``"tuning.population"``), or ``""``.
    source : str
        The file or scenario name it came from.
    """

    def __init__(self, field: str, message: str, source: str = ""):
        self.field = field
        self.source = source
        where = f"{source}: " if source else ""
        what = f"field '{field}': " if field else ""
        super().__init__(f"{where}{what}{message}")


def gene_bounds_array(controller: str, bounds: dict) -> np.ndarray:
    """Per-gene bounds, shape (G, 2), from per-group bounds {"kv": (lo, hi), ...}.

    Parameters
    ----------
    controller : {"ctc", "nct"}
        The controller.
    bounds : dict
        (lower, upper) per gene kind (:data:`hexapilot.genes.GENE_KINDS`).
    """
    return np.array([bounds[gene_kind(n)] for n in gene_names(controller)], dtype=float)


# ---------------------------------------------------------------------------------------------
# Field checkers: each returns the clean value or raises ScenarioError naming the field.


class _Checker:
    def __init__(self, source: str):
        self.source = source

    def fail(self, field: str, message: str):
        raise ScenarioError(field, message, self.source)

    def number(self, field, v, *, positive=False, nonneg=False, lo=None, hi=None) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(field, f"must be a number, got {type(v).__name__} {v!r}")
        v = float(v)
        if not math.isfinite(v):
            self.fail(field, f"must be finite, got {v}")
        if positive and v <= 0:
            self.fail(field, f"must be positive, got {v:g}")
        if nonneg and v < 0:
            self.fail(field, f"must not be negative, got {v:g}")
        if lo is not None and v < lo:
            self.fail(field, f"must be at least {lo:g}, got {v:g}")
        if hi is not None and v > hi:
            self.fail(field, f"must be at most {hi:g}, got {v:g}")
        return v

    def integer(self, field, v, *, minimum=None) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(field, f"must be an integer, got {type(v).__name__} {v!r}")
        if minimum is not None and v < minimum:
            self.fail(field, f"must be at least {minimum}, got {v}")
        return int(v)

    def boolean(self, field, v) -> bool:
        if not isinstance(v, bool):
            self.fail(field, f"must be true or false, got {type(v).__name__} {v!r}")
        return v

    def string(self, field, v, choices=None) -> str:
        if not isinstance(v, str):
            self.fail(field, f"must be a string, got {type(v).__name__} {v!r}")
        if choices is not None and v not in choices:
            self.fail(field, f"unknown value {v!r}; choose one of {', '.join(choices)}")
        return v

    def vector(self, field, v, n=None) -> list[float]:
        if not isinstance(v, list):
            self.fail(field, f"must be a list of numbers, got {type(v).__name__} {v!r}")
        if n is not None and len(v) != n:
            self.fail(field, f"must have {n} numbers, got {len(v)}")
        return [self.number(f"{field}[{i}]", x) for i, x in enumerate(v)]

    def table(self, field, v) -> dict:
        if not isinstance(v, dict):
            self.fail(field, f"must be a table, got {type(v).__name__} {v!r}")
        return v

    def keys(self, prefix, d, allowed):
        for k in d:
            if k not in allowed:
                name = f"{prefix}.{k}" if prefix else k
                self.fail(name, f"unknown key; allowed here: {', '.join(sorted(allowed))}")


# ---------------------------------------------------------------------------------------------


@dataclass
class PilotConfig:
    """The pilot block H_e = exp(-T s) / (t_lag s + 1) (Eqs. 44-45) of a scenario.

    Attributes
    ----------
    enabled : bool
        Whether the pilot is in the loop.
    delay : float
        T [s].
    lag : float
        t_lag [s].
    """

    enabled: bool = False
    delay: float = _core.Pilot().delay
    lag: float = _core.Pilot().lag


@dataclass(frozen=True)
class TuningConfig(GASettings):
    """How to tune: Table I's GA settings (:class:`~hexapilot.tuning.GASettings`) by default,
    the optimiser (GA or CMA-ES), seed, cost, robust plants, the pilot and the bounds.

    Attributes
    ----------
    population, generations, crossover_rate, mutation_rate, tournament_size, hall_of_fame
        As in :class:`~hexapilot.tuning.GASettings` (Table I).
    optimizer : {"ga", "cmaes"}
        The optimiser.
    seed : int
        The seed of the run.
    cost : {"paper", "composite"}
        The cost; when the file does not name one, "paper" (Eq. 39) for one plant and
        "composite" for robust tuning (:func:`hexapilot.tuning.controller.default_cost`).
    robust_masses : list of float
        Platform masses [kg] of robust tuning (empty: one plant).
    robust_aggregate : {"worst", "mean"}
        How the plants' costs combine.
    pilot_aware : bool
        Tune with the pilot in the loop.
    bounds : dict kind -> (lower, upper)
        Search bounds per gene kind.
    """

    optimizer: str = "ga"
    seed: int = 1
    cost: str = "paper"
    robust_masses: list[float] = field(default_factory=list)
    robust_aggregate: str = "worst"
    pilot_aware: bool = False
    bounds: dict[str, tuple[float, float]] = field(default_factory=lambda: dict(DEFAULT_BOUNDS))


def _default_head() -> tuple[float, float, float]:
    """The cueing chain's default head point (loaded with the cueing domain only when a [cueing]
    table is read: a plain scenario does not load scipy.signal)."""
    from hexapilot.cueing.head import DEFAULT_HEAD

    return DEFAULT_HEAD


@dataclass
class CueingConfig:
    """The [cueing] table of a cueing scenario: what ``hexapilot tune`` tunes the washout on
    (docs/cueing.md, "Tuning the cueing").

    Attributes
    ----------
    manoeuvres : list of str
        What to tune on: ``"aircraft/manoeuvre"`` of :func:`hexapilot.cueing.fly`
        (``"f16/doublet"``) or a motion CSV file (absolute path once validated).
    holdout : list of str
        Manoeuvres not tuned on, on which the report sets default against tuned
        (generalisation); same forms, none of ``manoeuvres``.
    duration : float or None
        Recorded time of every JSBSim manoeuvre [s] (None: each manoeuvre's default).
    genes : list of str or None
        Washout parameters (or fields) to tune; None: all 32.
    tune_controller : bool
        Tune the controller's gains with the washout.
    aggregate : {"mean", "worst"}
        How the manoeuvres' costs combine.
    head : list of float (3,)
        The head point in the platform's frame [m].
    bounds : dict name -> (lower, upper)
        Search bound overrides (parameter, field, controller gene or gene kind).
    """

    manoeuvres: list[str] = field(default_factory=list)
    holdout: list[str] = field(default_factory=list)
    duration: float | None = None
    genes: list[str] | None = None
    tune_controller: bool = False
    aggregate: str = "mean"
    head: list[float] = field(default_factory=lambda: list(_default_head()))
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)


def read_trajectory_csv(path: Path, source: str = "") -> tuple[np.ndarray, np.ndarray]:
    """Read a tabulated trajectory: header ``t,x,y,z,theta_deg,phi_deg,psi_deg`` (s, m, deg).

    Returns times (n,) from 0 and poses (n, 6) in SI (radians).

    Parameters
    ----------
    path : Path
        The CSV file.
    source : str
        The scenario naming it (for messages).
    """
    want = ["t", *AXES[:3], *(f"{a}_deg" for a in AXES[3:])]
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(line for line in f if not line.startswith("#")))
    except OSError as exc:
        raise ScenarioError(
            "trajectory_file", f"cannot read {path}: {exc.strerror}", source
        ) from None
    if not rows or [c.strip() for c in rows[0]] != want:
        raise ScenarioError(
            "trajectory_file", f"{path}: the header must be {','.join(want)}", source
        )
    try:
        data = np.array([[float(c) for c in r] for r in rows[1:] if r], dtype=float)
    except ValueError as exc:
        raise ScenarioError("trajectory_file", f"{path}: {exc}", source) from None
    if data.ndim != 2 or data.shape[0] < 2 or data.shape[1] != 7:
        raise ScenarioError("trajectory_file", f"{path}: need at least 2 rows of 7 numbers", source)
    t = data[:, 0]
    if abs(t[0]) > 1e-12 or np.any(np.diff(t) <= 0):
        raise ScenarioError(
            "trajectory_file", f"{path}: times must start at 0 and increase", source
        )
    u = data[:, 1:].copy()
    u[:, 3:] = np.radians(u[:, 3:])
    return t, u


def _multiple_of(x: float, dt: float) -> bool:
    n = round(x / dt)
    return abs(n * dt - x) <= 1e-9 * max(1.0, abs(x))


def parse_genes(
    text_or_list, controller: str, field: str = "genes", source: str = ""
) -> np.ndarray:
    """Genes from a comma-separated string or list, checked against their intervals.

    Parameters
    ----------
    text_or_list : str or sequence of float
        ``"60.55,916.57,..."`` or a list; length 12 (ctc) or 16 (nct).
    controller : {"ctc", "nct"}
        The controller.
    field : str
        The field named in errors.
    source : str
        The file named in errors.
    """
    if isinstance(text_or_list, str):
        try:
            vals = [float(x) for x in text_or_list.replace(" ", "").split(",") if x]
        except ValueError:
            raise ScenarioError(
                field, f"not a comma-separated list of numbers: {text_or_list!r}", source
            ) from None
    else:
        vals = [float(x) for x in text_or_list]
    names = gene_names(controller)
    if len(vals) != len(names):
        raise ScenarioError(
            field,
            f"{controller} takes {len(names)} genes ({', '.join(names)}), got {len(vals)}",
            source,
        )
    for name, v in zip(names, vals):
        if not math.isfinite(v):
            raise ScenarioError(field, f"gene {name} must be finite, got {v}", source)
        if not admissible(name, v):
            raise ScenarioError(
                field,
                f"gene {name} = {v:g} is outside its stability interval {interval_text(name)}",
                source,
            )
    return np.array(vals, dtype=float)


_TOP = {
    "name",
    "description",
    "trajectory",
    "trajectory_file",
    "t_span",
    "dt",
    "hold",
    "error_bound",
    "torque_limit",
    "start",
    "path",
    "plant",
    "model",
    "pilot",
    "controller",
    "tuning",
    "cueing",
}
_START = {"position", "angles_deg", "velocity", "angular_rates_deg"}
_PATH = {"centre", "centre_angles_deg"}
_PILOT = {"enabled", "delay", "lag"}
_CONTROLLER = {"type", "genes"}
_TUNING = {f.name for f in dataclasses.fields(TuningConfig)}
_CUEING = {f.name for f in dataclasses.fields(CueingConfig)}
_CUEING_REFUSED = ("trajectory", "trajectory_file", "t_span", "start", "path")
"""Top-level keys a cueing scenario refuses: its motion is its [cueing] manoeuvres."""
_CUEING_REFUSED_TUNING = ("cost", "robust_masses", "robust_aggregate", "pilot_aware", "bounds")
"""[tuning] keys a cueing scenario refuses: its cost is the cueing cost, its bounds are in
[cueing.bounds]."""
_RENAMED = {"tuning.mutation_probability": "tuning.mutation_rate"}
