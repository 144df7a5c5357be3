"""Tuning the motion cueing: the classical washout's parameters (and optionally the controller's
gains) against what the pilot perceives, over one or several manoeuvres (docs/cueing.md,
"Tuning the cueing").

:class:`CueingProblem` maps a population of gene vectors to costs. A gene vector is a subset of
:attr:`ClassicalWashout.parameter_names <hexapilot.cueing.ClassicalWashout>` (the others stay at
the base washout's values), optionally followed by the controller's genes. The cost of one gene
vector on one manoeuvre is :func:`hexapilot.cueing.metrics.cueing_metrics`' ``cost`` (the mean
over the six perceived channels of the RMS perceived error in thresholds plus the share of the
time with a false cue), exactly what :func:`hexapilot.cueing.cue` reports; over several
manoeuvres the costs are combined by ``aggregate``. A run that leaves the workspace, meets a
singular pose, diverges, or any washout or controller the core refuses, costs inf.

Why not :func:`hexapilot.simulate_batch` and its SIMD lanes: those run many gene vectors of a
controller along *one* reference trajectory, and here every individual's washout makes its own
reference. Each evaluation is one C++ washout run and one C++ closed loop (both release the
GIL), run on a pool of threads, then the head's motion, the platform's perception and the
metrics in NumPy; the aircraft's perception, the resampled motion and the workspace ranges are
computed once per problem.

Search bounds (:data:`CUEING_BOUNDS`, per field of ``ClassicalWashout``; every axis of a
per-axis field gets the same) lie inside the validity bounds of
``ClassicalWashout.bounds``; bounds outside them are refused naming the gene.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

import hexapilot as hp
from hexapilot import _core
from hexapilot.controllers import controller_from_genes
from hexapilot.cueing.chain import default_washout, workspace_ranges
from hexapilot.cueing.head import DEFAULT_HEAD, head_motion
from hexapilot.cueing.metrics import cueing_metrics
from hexapilot.cueing.motion import AircraftMotion
from hexapilot.cueing.perception import perceive
from hexapilot.genes import (
    DEFAULT_BOUNDS,
    check_controller,
    check_gene_bounds,
    gene_kind,
    gene_names,
)
from hexapilot.params_io import platform_from_dict, platform_to_dict
from hexapilot.simulation import simulate
from hexapilot.tuning.problem import AGGREGATES

__all__ = [
    "CUEING_BOUNDS",
    "CUEING_LABEL",
    "CueingBounds",
    "CueingProblem",
    "cueing_bounds",
    "washout_field",
]

CUEING_LABEL = "cueing"
"""What a cueing run records as its "controller" (the tuned object) in configurations and results."""

CUEING_BOUNDS: dict[str, tuple[float, float]] = {
    "force_scale": (0.1, 1.0),  # -
    "force_limit": (0.5, 5.0),  # m/s^2
    "hp_frequency": (0.5, 10.0),  # rad/s
    "hp_damping": (0.5, 2.0),  # -
    "hp_break": (0.1, 5.0),  # rad/s
    "tilt_frequency": (0.5, 10.0),  # rad/s
    "tilt_damping": (0.5, 2.0),  # -
    "tilt_limit": (math.radians(1.0), math.radians(20.0)),  # rad
    "tilt_rate_limit": (math.radians(0.5), math.radians(6.0)),  # rad/s
    "tilt_servo_time": (0.02, 0.5),  # s (>= dt is checked against the problem's step)
    "rate_scale": (0.1, 1.0),  # -
    "rate_limit": (0.1, 1.0),  # rad/s
    "rot_frequency": (0.2, 5.0),  # rad/s
    "rot_damping": (0.5, 2.0),  # -
}
"""Default search bounds per field of ClassicalWashout (lower, upper), in its units: around the
defaults and the published starting values of docs/cueing.md (scales 0.3-0.7, high-pass
frequencies 2.5-5 rad/s, damping 0.7-1, break frequencies 0.2-2 rad/s), wide enough for a small
and a large platform, and inside the validity bounds. The controller's genes, when tuned, take
:data:`hexapilot.genes.DEFAULT_BOUNDS`."""

_AXIS_SUFFIXES = ("_x", "_y", "_z", "_roll", "_pitch", "_yaw")


def washout_field(name: str) -> str:
    """The field of a washout parameter: ``"hp_frequency_z"`` -> ``"hp_frequency"``.

    Parameters
    ----------
    name : str
        A name of ``ClassicalWashout.parameter_names`` (a field name is returned as is).
    """
    for s in _AXIS_SUFFIXES:
        if name.endswith(s) and name[: -len(s)] in CUEING_BOUNDS:
            return name[: -len(s)]
    return name


def _validity() -> dict[str, tuple[float, float, bool]]:
    """Per washout parameter: (lower, upper, lower_is_open) from ClassicalWashout.bounds."""
    out = {}
    for n, (lo, hi) in zip(_core.ClassicalWashout.parameter_names, _core.ClassicalWashout.bounds):
        out[n] = (float(lo), float(hi), not washout_field(n).endswith("_scale"))
    return out


@dataclasses.dataclass(frozen=True)
class CueingBounds:
    """Search bounds of a cueing problem's genes (washout parameters, then controller genes).

    Build one with :func:`cueing_bounds`. It offers what the GA, CMA-ES and checkpoints use of a
    :class:`~hexapilot.genes.GeneBounds`: ``names``, ``lower``, ``upper``, ``size``,
    :meth:`contains`, :meth:`to_dict`.

    Attributes
    ----------
    names : tuple of str
        Gene names: washout parameters (``ClassicalWashout.parameter_names``) then, when the
        controller is tuned, its genes (:func:`hexapilot.genes.gene_names`).
    lower, upper : ndarray (G,)
        In each gene's unit (docs/cueing.md's parameter table, docs/mechanism.md's genes).
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        names = tuple(str(n) for n in self.names)
        lower = np.array(self.lower, dtype=float).reshape(-1)
        upper = np.array(self.upper, dtype=float).reshape(-1)
        if lower.shape != (len(names),) or upper.shape != (len(names),):
            raise ValueError(
                f"bounds: {len(names)} genes, got lower {lower.shape} and upper {upper.shape}"
            )
        if len(set(names)) != len(names):
            raise ValueError(f"genes: a gene is named twice in {list(names)}")
        validity = _validity()
        for n, lo, hi in zip(names, lower, upper):
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ValueError(f"gene {n!r}: bounds must be finite, got [{lo}, {hi}]")
            if lo > hi:
                raise ValueError(f"gene {n!r}: lower bound {lo:g} > upper bound {hi:g}")
            if n in validity:
                vlo, vhi, open_lo = validity[n]
                bad_lo = lo <= vlo if open_lo else lo < vlo
                if bad_lo or hi > vhi or (hi == vhi and n == "tilt_limit"):
                    left = "(" if open_lo else "["
                    right = ")" if n == "tilt_limit" or math.isinf(vhi) else "]"
                    raise ValueError(
                        f"gene {n!r}: bounds [{lo:g}, {hi:g}] leave its documented range "
                        f"{left}{vlo:g}, {vhi:g}{right} (ClassicalWashout.bounds)"
                    )
            elif gene_kind(n) in DEFAULT_BOUNDS:
                check_gene_bounds(n, lo, hi)
            else:
                raise ValueError(
                    f"gene {n!r}: not a washout parameter "
                    f"({', '.join(_core.ClassicalWashout.parameter_names)}) nor a controller gene"
                )
        lower.setflags(write=False)
        upper.setflags(write=False)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    @property
    def size(self) -> int:
        """Number of genes G."""
        return len(self.names)

    def contains(self, genes: np.ndarray) -> np.ndarray:
        """Whether each row of ``genes`` (N, G) lies within the bounds: bool (N,).

        Parameters
        ----------
        genes : array, shape (N, G) or (G,)
            Gene vectors in gene order.
        """
        genes = np.atleast_2d(np.asarray(genes, dtype=float))
        return np.all((genes >= self.lower) & (genes <= self.upper), axis=1)

    def check(self, genes: np.ndarray) -> np.ndarray:
        """``genes`` as an (N, G) array, or ValueError naming the first gene outside its bounds.

        Parameters
        ----------
        genes : array, shape (N, G)
            Gene vectors in gene order.
        """
        genes = np.ascontiguousarray(genes, dtype=float)
        if genes.ndim != 2 or genes.shape[1] != self.size:
            raise ValueError(f"genes: expected shape (N, {self.size}), got {genes.shape}")
        bad = np.argwhere(~((genes >= self.lower) & (genes <= self.upper)))
        if bad.size:
            i, j = bad[0]
            raise ValueError(
                f"genes[{i}]: gene {self.names[j]} = {genes[i, j]!r} is outside its bounds "
                f"[{self.lower[j]:g}, {self.upper[j]:g}]"
            )
        return genes

    def to_dict(self) -> dict[str, list[float]]:
        """``{gene name: [lower, upper]}``, in gene order (JSON-serialisable)."""
        return {n: [float(lo), float(hi)] for n, lo, hi in zip(self.names, self.lower, self.upper)}

    @classmethod
    def from_dict(cls, bounds: Mapping[str, Sequence[float]]) -> CueingBounds:
        """Inverse of :meth:`to_dict` (gene order is the mapping's).

        Parameters
        ----------
        bounds : mapping gene name -> (lower, upper)
            As :meth:`to_dict` returns.
        """
        names = list(bounds)
        return cls(tuple(names), [bounds[n][0] for n in names], [bounds[n][1] for n in names])


def cueing_bounds(
    genes: Sequence[str] | None = None,
    overrides: Mapping[str, Sequence[float]] | None = None,
    controller: str | None = None,
) -> CueingBounds:
    """The search bounds of a cueing problem: :data:`CUEING_BOUNDS` overlaid with overrides.

    Parameters
    ----------
    genes : sequence of str, optional
        Washout parameters to tune (names of ``ClassicalWashout.parameter_names``, or field names
        such as ``"hp_frequency"`` for all its axes); default all 32.
    overrides : mapping, optional
        ``{name: (lower, upper)}``: a parameter, a field (all its axes), a controller gene
        (``"kp3"``) or gene kind (``"kv"``); fields and kinds apply first.
    controller : {"ctc", "nct"}, optional
        Append this controller's genes (tuned with the washout), with
        :data:`hexapilot.genes.DEFAULT_BOUNDS`.

    Raises
    ------
    ValueError
        An unknown name, or bounds outside a gene's documented range (naming the gene).
    """
    all_names = tuple(_core.ClassicalWashout.parameter_names)
    if genes is None:
        names = list(all_names)
    else:
        if isinstance(genes, str):
            genes = [genes]
        names = []
        for g in genes:
            expanded = [n for n in all_names if n == g or washout_field(n) == g]
            if not expanded:
                raise ValueError(
                    f"genes: {g!r} is not a washout parameter; parameters are {', '.join(all_names)}"
                )
            names += [n for n in expanded if n not in names]
    lower = [CUEING_BOUNDS[washout_field(n)][0] for n in names]
    upper = [CUEING_BOUNDS[washout_field(n)][1] for n in names]
    if controller is not None:
        cnames = gene_names(check_controller(controller))
        names += list(cnames)
        lower += [DEFAULT_BOUNDS[gene_kind(n)][0] for n in cnames]
        upper += [DEFAULT_BOUNDS[gene_kind(n)][1] for n in cnames]
    overrides = dict(overrides or {})
    groups = {washout_field(n) for n in names} | {gene_kind(n) for n in names}
    unknown = [k for k in overrides if k not in names and k not in groups]
    if unknown:
        raise ValueError(f"bounds: unknown gene(s) {unknown}; genes are {names}")
    ordered = [k for k in overrides if k not in names] + [k for k in overrides if k in names]
    for key in ordered:
        try:
            lo, hi = (float(v) for v in overrides[key])
        except (TypeError, ValueError):
            raise ValueError(
                f"gene {key!r}: bounds must be a pair (lower, upper), got {overrides[key]!r}"
            ) from None
        for i, n in enumerate(names):
            if n == key or washout_field(n) == key or gene_kind(n) == key:
                lower[i], upper[i] = lo, hi
    return CueingBounds(tuple(names), lower, upper)


def _motion_name(m: AircraftMotion, i: int) -> str:
    s = m.source or {}
    if "aircraft" in s and "manoeuvre" in s:
        return f"{s['aircraft']}/{s['manoeuvre']}"
    if "file" in s:
        return os.path.basename(str(s["file"]))
    return f"motion{i}"


def _motion_digest(m: AircraftMotion) -> str:
    data = np.ascontiguousarray(np.column_stack([m.t, m.specific_force, m.angular_velocity]))
    return hashlib.sha256(data.tobytes()).hexdigest()


@dataclasses.dataclass
class _Prepared:
    """One manoeuvre as every evaluation uses it (computed once)."""

    t: np.ndarray
    force: np.ndarray
    rate: np.ndarray
    perceived: np.ndarray  # (n, 6) the aircraft's, otolith then canal


@dataclasses.dataclass
class CueingProblem:
    """What to tune in motion cueing: washout parameters (and optionally the controller's
    gains) over one or several manoeuvres, on a platform, under its limits.

    :meth:`evaluate` maps a population of genes (N, G) to costs (N,): per manoeuvre the cost of
    :func:`hexapilot.cueing.cue` with the gene vector's washout and controller (the metric
    ``cost`` of :mod:`hexapilot.cueing.metrics`), combined over the manoeuvres by
    ``aggregate``; inf when any run fails.

    Parameters
    ----------
    motions : sequence of AircraftMotion, or mapping name -> AircraftMotion
        The manoeuvres to tune on (pilot's frame). Record JSBSim manoeuvres once
        (:func:`hexapilot.cueing.fly`) and pass them here: nothing is recorded in the loop.
    genes : sequence of str, optional
        The washout parameters to tune (parameter or field names, :func:`cueing_bounds`);
        default all 32.
    washout : ClassicalWashout, optional
        The base washout: the value of every parameter not tuned; default the platform's
        preset's (:func:`hexapilot.cueing.default_washout`).
    platform : Platform, optional
        The plant and the controller's model; default ``Platform()`` (the prototype preset).
    controller : {"ctc", "nct"}
        The controller in the loop.
    controller_genes : array_like (G_c,), optional
        Its genes when not tuned (and the base when they are); default the platform's preset's
        (:class:`hexapilot.Preset`: CTC), so needed for another kind.
    tune_controller : bool
        Append the controller's genes to the tuned ones (bounds
        :data:`hexapilot.genes.DEFAULT_BOUNDS`).
    bounds : mapping or CueingBounds, optional
        Overrides of the search bounds (:func:`cueing_bounds`); resolved to a
        :class:`CueingBounds` at construction.
    dt : float
        Step of the washout and the loop [s]; each motion is resampled at it.
    hold : bool
        Controller sampled and held per step (as :func:`hexapilot.cueing.cue`).
    head : array_like (3,), optional
        The head point in the platform's frame [m]; default
        :data:`hexapilot.cueing.head.DEFAULT_HEAD`.
    torque_limit : float, optional
        Saturate each crank torque to +-limit [N m] (a platform sagging under it and leaving
        its workspace costs inf).
    aggregate : {"mean", "worst"}
        How the manoeuvres' costs combine.
    threads : int, optional
        Worker threads (None: all cores). Costs do not depend on it.
    """

    motions: Any
    genes: Sequence[str] | None = None
    washout: Any = None
    platform: Any = None
    controller: str = "ctc"
    controller_genes: Any = None
    tune_controller: bool = False
    bounds: Any = None
    dt: float = 1e-3
    hold: bool = True
    head: Any = None
    torque_limit: float | None = None
    aggregate: str = "mean"
    threads: int | None = None

    def __post_init__(self) -> None:
        if isinstance(self.motions, AircraftMotion):
            self.motions = [self.motions]
        if isinstance(self.motions, Mapping):
            self.names = tuple(str(k) for k in self.motions)
            self.motions = list(self.motions.values())
        else:
            self.motions = list(self.motions)
            self.names = tuple(_motion_name(m, i) for i, m in enumerate(self.motions))
        if not self.motions:
            raise ValueError("motions: no manoeuvre to tune on")
        for i, m in enumerate(self.motions):
            if not isinstance(m, AircraftMotion):
                raise TypeError(f"motions[{i}]: expected an AircraftMotion, got {type(m).__name__}")
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"motions: names must differ, got {list(self.names)}")
        if self.aggregate not in AGGREGATES:
            raise ValueError(
                f"aggregate: unknown aggregate {self.aggregate!r}; expected one of {AGGREGATES}"
            )
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt: must be > 0 s, got {self.dt}")
        self.controller = check_controller(self.controller)
        self.platform = hp.Platform() if self.platform is None else self.platform
        self.washout = (
            default_washout(self.platform) if self.washout is None else self.washout.copy()
        )
        if self.controller_genes is None:
            rec = _core.Preset(self.platform.preset_name)
            if self.controller != rec.controller:
                raise ValueError(
                    f"controller_genes: needed for {self.controller!r} in the loop (the preset "
                    f"{rec.name!r} gives genes for {rec.controller!r})"
                )
            self.controller_genes = rec.controller_genes
        self.controller_genes = np.array(self.controller_genes, dtype=float).reshape(-1)
        controller_from_genes(self.controller, self.platform, self.controller_genes)  # validates
        self.head = np.array(DEFAULT_HEAD if self.head is None else self.head, dtype=float)
        if not isinstance(self.bounds, CueingBounds):
            self.bounds = cueing_bounds(
                self.genes, self.bounds, self.controller if self.tune_controller else None
            )
        n_wash = sum(n in _validity() for n in self.bounds.names)
        self._washout_index = [
            list(_core.ClassicalWashout.parameter_names).index(n)
            for n in self.bounds.names[:n_wash]
        ]
        self._n_washout = n_wash
        if "tilt_servo_time" in self.bounds.names:
            lo = self.bounds.lower[self.bounds.names.index("tilt_servo_time")]
            if lo < self.dt:
                raise ValueError(
                    f"gene 'tilt_servo_time': lower bound {lo:g} s is below the step dt = "
                    f"{self.dt:g} s (the servo needs 1/k_r >= dt)"
                )
        self._home = np.asarray(self.platform.home_pose, dtype=float)
        self._ranges = workspace_ranges(self.platform)
        self._prepared = []
        for m in self.motions:
            tk, f, w = m.resample(self.dt)
            pf, pw = perceive(tk, f, w)
            self._prepared.append(_Prepared(tk, f, w, np.hstack([pf, pw])))

    # -- genes ------------------------------------------------------------------------------
    @property
    def n_genes(self) -> int:
        """Number of genes G."""
        return self.bounds.size

    @property
    def gene_names(self) -> tuple[str, ...]:
        """Gene names in gene order."""
        return self.bounds.names

    @property
    def label(self) -> str:
        """What the tuning records as the tuned "controller": :data:`CUEING_LABEL`."""
        return CUEING_LABEL

    def default_genes(self) -> np.ndarray:
        """The base washout's (and controller's) values of the tuned genes, (G,)."""
        vec = self.washout.to_vector()
        out = [vec[i] for i in self._washout_index]
        if self.bounds.size > self._n_washout:
            out += list(self.controller_genes)
        return np.array(out, dtype=float)

    def washout_for(self, genes: Sequence[float]):
        """The ClassicalWashout of one gene vector (the base washout's other values).

        Parameters
        ----------
        genes : array_like (G,)
            One gene vector.
        """
        g = np.asarray(genes, dtype=float)
        vec = np.array(self.washout.to_vector(), dtype=float)
        vec[self._washout_index] = g[: self._n_washout]
        return _core.ClassicalWashout.from_vector(vec)

    def controller_for(self, genes: Sequence[float]):
        """The controller of one gene vector (the fixed gains unless they are tuned).

        Parameters
        ----------
        genes : array_like (G,)
            One gene vector.
        """
        g = np.asarray(genes, dtype=float)
        cg = g[self._n_washout :] if self.bounds.size > self._n_washout else self.controller_genes
        return controller_from_genes(self.controller, self.platform, cg)

    # -- evaluation -------------------------------------------------------------------------
    def _one(self, genes: np.ndarray, k: int) -> float:
        """The cost of one gene vector on manoeuvre k: cue()'s computation, aircraft side shared."""
        try:
            washout = self.washout_for(genes)
            controller = self.controller_for(genes)
            p = self._prepared[k]
            wo = _core._washout(
                washout, self._home, self.platform.gravity, self.dt, p.force, p.rate
            )
        except ValueError:
            return math.inf  # a washout or controller the core refuses
        res = simulate(
            self.platform,
            controller,
            wo["trajectory"],
            t_span=(p.t.size - 1) * self.dt,
            dt=self.dt,
            start=(wo["u"][0], np.zeros(6)),
            hold=self.hold,
            torque_limit=self.torque_limit,
        )
        if res.status != "ok" or res.t.size != p.t.size:
            return math.inf
        f_pl, w_pl = head_motion(self.platform, res.u, res.u_dot, res.u_ddot, self.head)
        pfs, pws = perceive(res.t, f_pl, w_pl)
        m = cueing_metrics(
            res.t,
            p.perceived,
            np.hstack([pfs, pws]),
            res.u,
            self._home,
            self._ranges,
            res.tau,
            True,
        )
        return m.cost if math.isfinite(m.cost) else math.inf

    def evaluate_per_motion(self, genes: np.ndarray) -> np.ndarray:
        """Cost of each gene vector on each manoeuvre, (N, M); inf for a failed run.

        Parameters
        ----------
        genes : array, shape (N, G)
            Gene vectors in gene order, within the bounds (ValueError naming the gene if not).
        """
        genes = self.bounds.check(genes)
        jobs = [(i, k) for i in range(len(genes)) for k in range(len(self._prepared))]
        out = np.full((len(genes), len(self._prepared)), math.inf)
        workers = self.threads or os.cpu_count() or 1
        if workers <= 1 or len(jobs) <= 1:
            for i, k in jobs:
                out[i, k] = self._one(genes[i], k)
            return out
        with ThreadPoolExecutor(max_workers=workers) as pool:
            costs = list(pool.map(lambda job: self._one(genes[job[0]], job[1]), jobs))
        for (i, k), c in zip(jobs, costs):
            out[i, k] = c
        return out

    def evaluate(self, genes: np.ndarray) -> np.ndarray:
        """Cost of each gene vector, combined over the manoeuvres.

        Parameters
        ----------
        genes : array, shape (N, G)
            Gene vectors in gene order, within the bounds (ValueError naming the gene if not).

        Returns
        -------
        ndarray, shape (N,)
            The mean (or worst) over the manoeuvres of the cueing cost [thresholds]; inf when
            any run failed.
        """
        per = self.evaluate_per_motion(genes)
        agg = per.max(axis=1) if self.aggregate == "worst" else per.mean(axis=1)
        return np.where(np.isfinite(per).all(axis=1), agg, math.inf)

    __call__ = evaluate

    # -- records and process boundaries -----------------------------------------------------
    def _common_spec(self) -> dict[str, Any]:
        return {
            "kind": CUEING_LABEL,
            "names": list(self.names),
            "washout": [float(v) for v in self.washout.to_vector()],
            "platform": platform_to_dict(self.platform),
            "controller": self.controller,
            "controller_genes": self.controller_genes.tolist(),
            "tune_controller": bool(self.tune_controller),
            "bounds": self.bounds.to_dict(),
            "dt": self.dt,
            "hold": self.hold,
            "head": self.head.tolist(),
            "torque_limit": self.torque_limit,
            "aggregate": self.aggregate,
        }

    def describe(self) -> dict[str, Any]:
        """The problem for a run's records: every setting, each motion reduced to its samples
        and SHA-256 (resuming a run compares this); without ``threads``."""
        spec = self._common_spec()
        spec["motions"] = [
            {"name": n, "samples": int(m.t.size), "sha256": _motion_digest(m)}
            for n, m in zip(self.names, self.motions)
        ]
        return spec

    def to_spec(self) -> dict[str, Any]:
        """Everything needed to rebuild the problem elsewhere (Dask), as plain data; inverted
        by :meth:`from_spec`."""
        spec = self._common_spec()
        spec["motions"] = [
            {
                "name": n,
                "t": m.t.tolist(),
                "specific_force": m.specific_force.tolist(),
                "angular_velocity": m.angular_velocity.tolist(),
            }
            for n, m in zip(self.names, self.motions)
        ]
        spec["threads"] = self.threads
        return spec

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any]) -> CueingProblem:
        """Rebuild a problem from :meth:`to_spec`'s output.

        Parameters
        ----------
        spec : mapping
            As :meth:`to_spec` returns.
        """
        motions = {
            m["name"]: AircraftMotion(m["t"], m["specific_force"], m["angular_velocity"])
            for m in spec["motions"]
        }
        return cls(
            motions=motions,
            washout=_core.ClassicalWashout.from_vector(spec["washout"]),
            platform=platform_from_dict(spec["platform"]),
            controller=spec["controller"],
            controller_genes=spec["controller_genes"],
            tune_controller=spec["tune_controller"],
            bounds=CueingBounds.from_dict(spec["bounds"]),
            dt=spec["dt"],
            hold=spec["hold"],
            head=spec["head"],
            torque_limit=spec["torque_limit"],
            aggregate=spec["aggregate"],
            threads=spec.get("threads"),
        )
