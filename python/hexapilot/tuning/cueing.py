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

Each evaluation is one run of the C++ cueing pipeline (cpp/include/hexapilot/pipeline.hpp,
``cueing_batch``): every gene vector on every manoeuvre, on the core's threads with the GIL
released, the closed loop in SIMD lanes (one lane per run: each individual's washout makes its
own reference), the washout, head motion, perception and metrics beside it a sample at a time;
the resampled motions and the workspace ranges are computed once per problem.

Search bounds (:data:`hexapilot.genes.CUEING_BOUNDS`, per field of ``ClassicalWashout``; every axis of a
per-axis field gets the same) lie inside the validity bounds of
``ClassicalWashout.bounds``; bounds outside them are refused naming the gene.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from hexapilot import _core
from hexapilot.controllers import controller_from_genes
from hexapilot.cueing.chain import (
    check_chain_samples,
    check_head,
    default_washout,
    workspace_ranges,
)
from hexapilot.cueing.head import DEFAULT_HEAD
from hexapilot.cueing.motion import AircraftMotion
from hexapilot.genes import GeneBounds, check_controller, cueing_bounds
from hexapilot.params_io import platform_from_dict, platform_to_dict
from hexapilot.simulation import LOOP_DEFAULTS, check_threads
from hexapilot.tuning.problem import AGGREGATES, aggregate_costs

__all__ = [
    "CUEING_LABEL",
    "CueingProblem",
]

CUEING_LABEL = "cueing"
"""What a cueing run records as its "controller" (the tuned object) in configurations and results."""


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
        The washout parameters to tune (parameter or field names, :func:`~hexapilot.genes.cueing_bounds`);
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
    bounds : mapping or GeneBounds, optional
        Overrides of the search bounds (:func:`~hexapilot.genes.cueing_bounds`); resolved to a
        :class:`~hexapilot.genes.GeneBounds` at construction.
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
    lanes : int
        The loop's kernel: -1 (default) the widest SIMD lanes this CPU runs, 0 the scalar loop,
        or a lane width 2, 4 or 8 (as :func:`hexapilot.simulate_batch`). Costs equal the
        scalar loop's to round-off.
    """

    motions: Any
    genes: Sequence[str] | None = None
    washout: Any = None
    platform: Any = None
    controller: str = "ctc"
    controller_genes: Any = None
    tune_controller: bool = False
    bounds: Any = None
    dt: float = LOOP_DEFAULTS["dt"]
    hold: bool = LOOP_DEFAULTS["hold"]
    head: Any = None
    torque_limit: float | None = None
    aggregate: str = "mean"
    threads: int | None = None
    lanes: int = -1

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
        if self.threads is not None:
            self.threads = check_threads(self.threads)
        self.controller = check_controller(self.controller)
        # A copy: the problem caches the platform's home and ranges, so another thread or a
        # later change of the caller's platform must not reach its runs.
        if self.platform is not None and not isinstance(self.platform, _core.Platform):
            raise TypeError(f"platform must be a Platform, got {type(self.platform).__name__}")
        self.platform = _core.Platform() if self.platform is None else self.platform.copy()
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
        self.head = check_head(DEFAULT_HEAD if self.head is None else self.head)
        for name, m in zip(self.names, self.motions):  # before anything is resampled
            try:
                check_chain_samples(m.duration, self.dt)
            except ValueError as e:
                raise ValueError(f"motions[{name!r}]: {e}") from None
        if not isinstance(self.bounds, GeneBounds):
            self.bounds = cueing_bounds(
                self.genes, self.bounds, self.controller if self.tune_controller else None
            )
        n_wash = sum(n in _core.ClassicalWashout.parameter_names for n in self.bounds.names)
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
        self._ranges = workspace_ranges(self.platform)
        self._base = controller_from_genes(self.controller, self.platform, self.controller_genes)
        self._motions = [tuple(m.resample(self.dt)[1:]) for m in self.motions]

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

    def resolve_bounds(self, bounds: Any) -> GeneBounds:
        """Bounds given to an optimiser: only the problem's own (give overrides to
        ``CueingProblem(bounds=...)``, where they are checked against the step).

        Parameters
        ----------
        bounds : GeneBounds
            The problem's bounds (anything else is refused).
        """
        if bounds is not self.bounds:
            raise ValueError("bounds: give a cueing problem's bounds to CueingProblem(bounds=...)")
        return self.bounds

    def result_extra(self, best: np.ndarray) -> dict[str, Any]:
        """Nothing beyond the cost (a cueing result records its genes and cost).

        Parameters
        ----------
        best : array (G,)
            The best gene vector.
        """
        return {}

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
    def evaluate_per_motion(self, genes: np.ndarray) -> np.ndarray:
        """Cost of each gene vector on each manoeuvre, (N, M); inf for a failed run or a washout
        or controller the core refuses.

        Parameters
        ----------
        genes : array, shape (N, G)
            Gene vectors in gene order, within the bounds (ValueError naming the gene if not).
        """
        genes = self.bounds.check(genes)
        rows = np.tile(np.asarray(self.washout.to_vector(), dtype=float), (len(genes), 1))
        rows[:, self._washout_index] = genes[:, : self._n_washout]
        tuned = self.bounds.size > self._n_washout
        d = _core._cueing_batch(
            self.platform,
            self.platform,
            self._base,
            rows,
            np.ascontiguousarray(genes[:, self._n_washout :]) if tuned else None,
            self._motions,
            self.dt,
            self.head,
            self.hold,
            self.torque_limit,
            self._ranges,
            int(self.threads or 0),
            int(self.lanes),
        )
        return np.asarray(d["cost"], dtype=float)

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
        return aggregate_costs(self.evaluate_per_motion(genes), self.aggregate)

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
        spec["lanes"] = self.lanes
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
            bounds=GeneBounds.from_dict(spec["bounds"]),
            dt=spec["dt"],
            hold=spec["hold"],
            head=spec["head"],
            torque_limit=spec["torque_limit"],
            aggregate=spec["aggregate"],
            threads=spec.get("threads"),
            lanes=spec.get("lanes", -1),
        )
