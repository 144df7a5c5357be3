"""The problem to tune: a controller on a scenario, with plant, model, pilot and cost.

:class:`TuningProblem` maps a population of genes to costs with one call of the C++ batch
(:func:`hexapilot.simulate_batch`) per plant; :func:`composite_cost` is the cost beyond
Eq. 39; :func:`mass_variants` builds the plants of robust tuning (Fig. 10).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from hexapilot import simulation
from hexapilot._core import Pilot, Platform, Trajectory, cost_weights, simd_info
from hexapilot.analysis import delay_margin, linearized_gains
from hexapilot.controllers import controller_from_genes
from hexapilot.genes import AUGMENTED, GeneBounds, check_controller, gene_bounds, gene_names
from hexapilot.paper import ROBUST_MASSES
from hexapilot.params_io import platform_from_dict, platform_to_dict
from hexapilot.simulation import LOOP_DEFAULTS
from hexapilot.tuning.problem import AGGREGATES, aggregate_costs

__all__ = [
    "COSTS",
    "DEFAULT_EFFORT_WEIGHT",
    "DEFAULT_POSITION_WEIGHT",
    "PILOT_ERROR_BOUND",
    "TuningProblem",
    "composite_cost",
    "default_cost",
    "make_pilot",
    "mass_variants",
    "pilot_params",
]

DEFAULT_POSITION_WEIGHT = 100.0
"""Composite cost: weight of the weighted RMS position error, 1/s (see :func:`composite_cost`)."""

DEFAULT_EFFORT_WEIGHT = 1.0
"""Composite cost: weight of the summed integral of squared torque, (m/s) / (N^2 m^2 s)."""

COSTS = ("paper", "composite")
"""Costs: "paper" (Eq. 39) and "composite" (:func:`composite_cost`)."""


def default_cost(robust: bool) -> str:
    """The default cost: "paper" (Eq. 39) on one plant, "composite" for robust tuning.

    Why. Eq. 39 integrates |e''|, an acceleration error: a plant heavier than the model
    sags by a steady offset that costs it nothing once settled, so the worst Eq. 39 cost
    over plants of 1.5, 1.8 and 5 kg need not be the 5 kg plant's (in a full ``reproduce``
    the 5 kg plant cost 0.316 m/s against the nominal 0.341 and robust tuning ended at the
    nominal cost). The composite cost adds the weighted RMS position error, which the sag
    raises, so the worst plant is the one that tracks worst. The paper's own runs (one
    plant each) keep Eq. 39.

    Parameters
    ----------
    robust : bool
        Whether the cost is aggregated over several plants.
    """
    return "composite" if robust else "paper"


def mass_variants(
    masses: Sequence[float] = ROBUST_MASSES, base_platform: Platform | None = None
) -> list[Platform]:
    """Copies of a platform with different platform masses, for robust tuning.

    Only ``platform_mass`` changes (kg), as in the paper's Fig. 10; the inertia stays.

    Parameters
    ----------
    masses : sequence of float
        Platform masses [kg]; default the paper's Fig. 10 (:data:`hexapilot.paper.ROBUST_MASSES`).
    base_platform : Platform, optional
        The platform to copy; default ``Platform()`` (the prototype preset).
    """
    base_platform = Platform() if base_platform is None else base_platform
    plants = []
    for m in masses:
        p = base_platform.copy()
        p.platform_mass = float(m)
        plants.append(p)
    return plants


def pilot_params(pilot: Any) -> dict[str, float] | None:
    """{'delay': T, 'lag': t_lag} of a pilot given as Pilot, mapping or (T, t_lag).

    Parameters
    ----------
    pilot : Pilot, mapping {"delay", "lag"}, (T, t_lag) or None
        The pilot block of Eq. 44 (T, t_lag in s); None stays None.
    """
    if pilot is None:
        return None
    if isinstance(pilot, Mapping):
        return {"delay": float(pilot["delay"]), "lag": float(pilot["lag"])}
    if isinstance(pilot, (tuple, list)):
        return {"delay": float(pilot[0]), "lag": float(pilot[1])}
    return {"delay": float(pilot.delay), "lag": float(pilot.lag)}


def make_pilot(pilot: Any) -> Any:
    """An Pilot from any form accepted by :func:`pilot_params` (None stays None).

    Parameters
    ----------
    pilot : Pilot, mapping {"delay", "lag"}, (T, t_lag) or None
        The pilot block of Eq. 44.
    """
    if pilot is None or isinstance(pilot, Pilot):
        return pilot
    p = pilot_params(pilot)
    return Pilot(delay=p["delay"], lag=p["lag"])


PILOT_ERROR_BOUND = 0.3
"""Default error bound [m] of a TuningProblem with a pilot (see TuningProblem)."""


@dataclasses.dataclass
class TuningProblem:
    """What to tune: a controller on a scenario, with the plant, model, pilot and cost.

    :meth:`evaluate` maps a population of genes to costs with one call of
    :func:`hexapilot.simulate_batch` per plant (all local cores by default).

    Parameters
    ----------
    controller : str
        A name of :data:`hexapilot.genes.CONTROLLERS`: "ctc", "nct", or an augmented
        controller ("integral_ctc", "integral_nct", "adaptive_ctc", "neuro_fuzzy": their
        gains and adaptation rates are genes, docs/adaptive.md; bounds
        :func:`hexapilot.genes.default_bounds`). A gene row the controller rejects
        (ki >= kv kp, kv^2 < 4 kp for the adaptive law) costs inf without being simulated.
    trajectory : str, (t, u) or Trajectory
        A scenario name of :func:`hexapilot.trajectory` ("path1", "path2", "path3", "step",
        "twist"), or tabulated arrays t (n,) [s] and u (n, 6) [m, rad]
        (:func:`hexapilot.tabulated`). Names and arrays cross process boundaries
        (Dask); a Trajectory object works locally only (it does not pickle).
    path_centre : array (6,), optional
        With a named trajectory: the pose [m, rad] its path is built about
        (:func:`hexapilot.trajectory`'s ``home``); default the plant's home pose.
    plant : Platform, optional
        The simulated mechanism; default ``Platform()`` (the prototype preset).
    model : Platform, optional
        The controller's model; default the plant itself (same object: the C++ loop may
        then share the controller's evaluation with the first RK4 stage). With ``plants``
        the default is the nominal ``Platform()`` (the prototype preset).
    t_span : float, optional
        Simulated time [s]; default the trajectory's (4 s paths, 2 s step).
    dt : float
        Fixed step [s].
    pilot : Pilot, mapping {"delay", "lag"}, (T, t_lag) or None
        Pilot block in the loop (Eqs. 44-45). With a pilot and no ``bounds``, the
        pilot-aware bounds :data:`PILOT_BOUNDS` are used.
    start : None, "trajectory" or (u0 (6,), u0_dot (6,))
        Initial state: None, at rest at the plant's home pose (the paper's runs: path 1
        then starts with a velocity error of 0.1 pi m/s on z); "trajectory", on the desired
        trajectory at t = 0 (no initial error); or explicit arrays [m, rad, m/s, rad/s].
    hold : bool
        Passed to simulate_batch (zero-order hold of the torque over a step).
    bounds : GeneBounds, mapping, array (G, 2) or None
        Gene bounds (:func:`gene_bounds`); resolved to a GeneBounds at construction.
    cost : {"paper", "composite"} or None
        None (default): :func:`default_cost`, "composite" with ``plants`` (robust tuning:
        Eq. 39 is blind to a steady sag) and "paper" without. "paper": Eq. 39, F = sum_n w_n int |e_n''| dt [m/s]. "composite":
        ``F + position_weight * sum_n w_n rms(e_n) + effort_weight * sum_n int tau_n^2 dt``,
        from simulate_batch_metrics; w_n = :func:`hexapilot.cost_weights` (1 for the
        translations, the platform radius 0.15 m for the angles) so the position term is in
        m. See :func:`composite_cost` for the default weights and why.
    position_weight, effort_weight : float
        Weights of the composite cost (ignored by "paper").
    plants : sequence of Platform, optional
        Robust tuning: the cost of a gene vector is aggregated over these plants (the model
        stays ``model``). See :func:`mass_variants`.
    aggregate : {"worst", "mean"}
        How costs over ``plants`` combine: the largest or the mean (a failure on any plant gives inf either way).
    threads : int, optional
        Threads of simulate_batch (None: all cores). Results do not depend on it.
    lanes : int
        simulate_batch's kernel: -1 (default) the widest SIMD lanes of this CPU for every
        batch, however few its rows (simulate_batch's own -1 takes the scalar loop for fewer
        rows than lanes), so that a row's cost does not depend on the rows evaluated with it;
        0 the scalar loop, or a lane width 2, 4 or 8 (docs/throughput.md). Costs agree to
        about 1e-13 relative, which can reorder near-ties in the GA's selection.
    torque_limit : float, optional
        Passed to simulate_batch [N m].
    error_bound : float, optional
        Passed to simulate_batch: a run whose weighted error exceeds it [m] fails (cost
        inf). None: simulate_batch's default (0.5 m, from the C++ loop) without a pilot, and 0.3 m with one:
        from rest on path 1 the default pilot sees nothing for 0.2 s while the desired pose
        rises at 0.31 m/s, so even gains it tolerates (kv = 2, kp = 1) reach 0.17 m of error
        and would all fail at 0.1 m.
    min_delay_margin : float, optional
        With a pilot: gene vectors whose linearised loop (:func:`hexapilot.delay_margin`) has, on some
        axis, a delay margin below this [s] get cost inf without being simulated. Must not be
        NaN (a ValueError: NaN would make every cost inf). None: 0 s
        with a pilot (every axis stable with it), no check without one. Why: on path 1 only z
        is excited, so an unstable x, y or angle loop grows from round-off and never shows in
        a 4 s run; without this check the GA happily returns such gains.
    """

    controller: str = "nct"
    trajectory: Any = "path1"
    path_centre: Any = None
    plant: Any = None
    model: Any = None
    t_span: float | None = None
    dt: float = LOOP_DEFAULTS["dt"]
    pilot: Any = None
    start: Any = None
    hold: bool = LOOP_DEFAULTS["hold"]
    bounds: Any = None
    cost: str | None = None
    position_weight: float = DEFAULT_POSITION_WEIGHT
    effort_weight: float = DEFAULT_EFFORT_WEIGHT
    plants: Sequence[Any] | None = None
    aggregate: str = "worst"
    threads: int | None = None
    lanes: int = -1
    torque_limit: float | None = None
    error_bound: float | None = None
    min_delay_margin: float | None = None

    def __post_init__(self) -> None:
        self.controller = check_controller(self.controller)
        if self.cost is None:
            self.cost = default_cost(self.plants is not None)
        if self.cost not in COSTS:
            raise ValueError(f"cost: unknown cost {self.cost!r}; expected one of {COSTS}")
        if self.aggregate not in AGGREGATES:
            raise ValueError(
                f"aggregate: unknown aggregate {self.aggregate!r}; expected one of {AGGREGATES}"
            )
        if self.plants is not None:
            self.plants = list(self.plants)
            if not self.plants:
                raise ValueError("plants: empty list")
            if self.model is None:
                self.model = Platform()
            if self.plant is None:
                self.plant = self.plants[0]
        if self.plant is None:
            self.plant = Platform()
        if self.model is None:
            self.model = self.plant
        self.pilot = make_pilot(self.pilot)
        if self.error_bound is None and self.pilot is not None:
            self.error_bound = PILOT_ERROR_BOUND
        if self.min_delay_margin is None and self.pilot is not None:
            self.min_delay_margin = 0.0
        if self.min_delay_margin is not None and math.isnan(float(self.min_delay_margin)):
            raise ValueError("min_delay_margin: must be a number of seconds or None, got nan")
        if self.start is not None and not (
            isinstance(self.start, str) and self.start == "trajectory"
        ):
            if isinstance(self.start, str):
                raise ValueError(
                    f"start: expected None, 'trajectory' or (u0, u0_dot), got {self.start!r}"
                )
            u0, u0_dot = (np.asarray(a, dtype=float) for a in self.start)
            if u0.shape != (6,) or u0_dot.shape != (6,):
                raise ValueError(
                    f"start: expected two (6,) arrays, got {u0.shape} and {u0_dot.shape}"
                )
            self.start = (u0, u0_dot)
        self.bounds = gene_bounds(self.controller, self.bounds, pilot_aware=self.pilot is not None)
        if isinstance(self.trajectory, str):
            if self.path_centre is None:
                self.path_centre = self.plant.home_pose
            self.path_centre = np.array(self.path_centre, dtype=float).reshape(6)
            self._trajectory = simulation.trajectory(self.trajectory, home=self.path_centre)
            self._tabulated = None
        elif isinstance(self.trajectory, Trajectory):
            self._trajectory = self.trajectory  # local use only: it does not pickle
            self._tabulated = None
        else:
            t, u = self.trajectory
            t = np.ascontiguousarray(t, dtype=float)
            u = np.ascontiguousarray(u, dtype=float)
            self._tabulated = (t, u)
            self._trajectory = simulation.tabulated(t, u)

    @property
    def label(self) -> str:
        """What the tuning records as the tuned "controller": the controller's name."""
        return self.controller

    @property
    def n_genes(self) -> int:
        """Number of genes G of the controller."""
        return self.bounds.size

    def resolve_bounds(self, bounds: Any) -> GeneBounds:
        """Bounds given to an optimiser: overrides of the controller's (:func:`gene_bounds`,
        pilot-aware with a pilot).

        Parameters
        ----------
        bounds : GeneBounds, mapping or array (G, 2)
            As :func:`gene_bounds` takes them.
        """
        return gene_bounds(self.controller, bounds, pilot_aware=self.pilot is not None)

    def result_extra(self, best: np.ndarray) -> dict[str, Any]:
        """With a pilot: its parameters and the best genes' delay margins per axis
        (:func:`hexapilot.delay_margin`; None with the error when the gains have none).

        Parameters
        ----------
        best : array (G,)
            The best gene vector.
        """
        if self.pilot is None:
            return {}
        extra: dict[str, Any] = {"pilot": pilot_params(self.pilot)}
        try:
            margin = delay_margin(*linearized_gains(best, self.controller), self.pilot)
        except ValueError as exc:  # e.g. a gain of 0: no margin to report
            extra["delay_margin"] = None
            extra["delay_margin_error"] = str(exc)
        else:
            extra["delay_margin"] = margin.as_dict()
        return extra

    @property
    def gene_names(self) -> tuple[str, ...]:
        """Gene names in gene order."""
        return self.bounds.names

    def _plants(self) -> list[Any]:
        return self.plants if self.plants is not None else [self.plant]

    def _batch(self, plant: Any, genes: np.ndarray, metrics: bool) -> Any:
        optional = {} if self.error_bound is None else {"error_bound": self.error_bound}
        if isinstance(self.start, str):
            u0, u0_dot, _ = self._trajectory.evaluate(0.0)
            start = (np.asarray(u0, dtype=float), np.asarray(u0_dot, dtype=float))
        else:
            start = self.start
        run = simulation.simulate_batch_metrics if metrics else simulation.simulate_batch
        return run(
            plant,
            self.model,
            self.controller,
            self._trajectory,
            genes,
            t_span=self.t_span,
            dt=self.dt,
            pilot=self.pilot,
            start=start,
            hold=self.hold,
            threads=self.threads,
            lanes=self.lanes if self.lanes != -1 else simd_info()["lane_width"],
            torque_limit=self.torque_limit,
            **optional,
        )

    def evaluate(self, genes: np.ndarray) -> np.ndarray:
        """Cost of each gene vector.

        Parameters
        ----------
        genes : array, shape (N, G)
            Gene vectors in gene order.

        Returns
        -------
        ndarray, shape (N,)
            The cost chosen by ``cost`` [m/s], aggregated over ``plants``; inf for a run
            that failed (or any non-finite cost).
        """
        genes = np.ascontiguousarray(genes, dtype=float)
        if genes.ndim != 2 or genes.shape[1] != self.n_genes:
            raise ValueError(f"genes: expected shape (N, {self.n_genes}), got {genes.shape}")
        out = np.full(len(genes), np.inf)
        keep = self.admissible(genes)
        if not keep.any():
            return out
        per_plant = []
        for plant in self._plants():
            if self.cost == "paper":
                costs = np.asarray(self._batch(plant, genes[keep], metrics=False), dtype=float)
            else:
                costs = composite_cost(
                    self._batch(plant, genes[keep], metrics=True),
                    cost_weights(plant),
                    self.position_weight,
                    self.effort_weight,
                )
            per_plant.append(np.where(np.isfinite(costs), costs, np.inf))
        out[keep] = aggregate_costs(np.vstack(per_plant).T, self.aggregate)
        return out

    def admissible(self, genes: np.ndarray) -> np.ndarray:
        """Rows of genes (N, G) that the controller accepts and that pass the
        ``min_delay_margin`` check: bool (N,).

        Parameters
        ----------
        genes : array, shape (N, G) or (G,)
            Gene vectors in gene order.
        """
        genes = np.atleast_2d(np.asarray(genes, dtype=float))
        keep = np.ones(len(genes), dtype=bool)
        if self.controller in AUGMENTED:  # per-row conditions: the core's own check decides
            keep &= np.array([self._accepted(g) for g in genes], dtype=bool)
        if self.min_delay_margin is None:
            return keep
        return keep & np.array(
            [
                np.all(
                    delay_margin(*linearized_gains(g, self.controller), self.pilot).delay_margin
                    >= self.min_delay_margin
                )
                for g in genes
            ],
            dtype=bool,
        )

    def _accepted(self, g: np.ndarray) -> bool:
        try:
            controller_from_genes(self.controller, self.model, g)
        except ValueError:
            return False
        return True

    __call__ = evaluate

    def to_spec(self) -> dict[str, Any]:
        """Everything needed to rebuild the problem elsewhere, as plain JSON-able data.

        Platforms become parameter dicts (:func:`platform_to_dict`), the pilot
        {"delay", "lag"}, a tabulated trajectory its arrays. :meth:`from_spec` inverts it.
        """
        spec = self._common_spec()
        if isinstance(self.trajectory, Trajectory):
            raise TypeError(
                "trajectory: a Trajectory object cannot cross process boundaries; give the "
                "scenario name or the tabulated (t, u) arrays"
            )
        if self._tabulated is None:
            spec["trajectory"] = {"name": self.trajectory}
        else:
            spec["trajectory"] = {
                "t": self._tabulated[0].tolist(),
                "u": self._tabulated[1].tolist(),
            }
        spec["threads"] = self.threads
        spec["lanes"] = self.lanes
        return spec

    def describe(self) -> dict[str, Any]:
        """The problem for a run's records: :meth:`to_spec` with a tabulated trajectory
        reduced to its length and SHA-256, and without ``threads`` (results do not depend on
        it). Resuming a run compares this."""
        spec = self._common_spec()
        if isinstance(self.trajectory, Trajectory):
            spec["trajectory"] = {"object": repr(self.trajectory)}
        elif self._tabulated is None:
            spec["trajectory"] = {"name": self.trajectory}
        else:
            t, u = self._tabulated
            digest = hashlib.sha256(t.tobytes() + u.tobytes()).hexdigest()
            spec["trajectory"] = {"tabulated_samples": len(t), "sha256": digest}
        return spec

    def _common_spec(self) -> dict[str, Any]:
        plants = self._plants()
        return {
            "controller": self.controller,
            "path_centre": None if self.path_centre is None else self.path_centre.tolist(),
            "plant": platform_to_dict(self.plant) if self.plants is None else None,
            "model": None if self.model is self.plant else platform_to_dict(self.model),
            "plants": None if self.plants is None else [platform_to_dict(p) for p in plants],
            "t_span": self.t_span,
            "dt": self.dt,
            "pilot": pilot_params(self.pilot),
            "start": self.start
            if self.start is None or isinstance(self.start, str)
            else [self.start[0].tolist(), self.start[1].tolist()],
            "hold": self.hold,
            "bounds": self.bounds.to_dict(),
            "cost": self.cost,
            "position_weight": self.position_weight,
            "effort_weight": self.effort_weight,
            "aggregate": self.aggregate,
            "torque_limit": self.torque_limit,
            "error_bound": self.error_bound,
            "min_delay_margin": self.min_delay_margin,
        }

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any]) -> TuningProblem:
        """Rebuild a problem from :meth:`to_spec`'s output.

        Parameters
        ----------
        spec : mapping
            As :meth:`to_spec` returns.
        """
        traj = spec["trajectory"]
        trajectory = traj["name"] if "name" in traj else (traj["t"], traj["u"])
        plants = None
        if spec.get("plants") is not None:
            plants = [platform_from_dict(p) for p in spec["plants"]]
            plant = None
        else:
            plant = platform_from_dict(spec["plant"])
        model = None if spec.get("model") is None else platform_from_dict(spec["model"])
        return cls(
            controller=spec["controller"],
            trajectory=trajectory,
            path_centre=spec.get("path_centre"),
            plant=plant,
            model=model,
            t_span=spec["t_span"],
            dt=spec["dt"],
            pilot=spec["pilot"],
            start=spec.get("start"),
            hold=spec["hold"],
            bounds=GeneBounds.from_dict(spec["bounds"], gene_names(spec["controller"])),
            cost=spec["cost"],
            position_weight=spec["position_weight"],
            effort_weight=spec["effort_weight"],
            plants=plants,
            aggregate=spec["aggregate"],
            threads=spec.get("threads"),
            lanes=spec.get("lanes", -1),
            torque_limit=spec["torque_limit"],
            error_bound=spec.get("error_bound"),
            min_delay_margin=spec.get("min_delay_margin"),
        )


def composite_cost(
    metrics: Mapping[str, np.ndarray],
    weights: np.ndarray,
    position_weight: float = DEFAULT_POSITION_WEIGHT,
    effort_weight: float = DEFAULT_EFFORT_WEIGHT,
) -> np.ndarray:
    """Composite cost from :func:`hexapilot.simulate_batch_metrics`.

    ``cost + position_weight * rms_error @ weights + effort_weight * sum(torque_squared)``:
    Eq. 39's F [m/s], plus the weighted RMS error [m] times ``position_weight`` [1/s], plus
    the summed integral of squared torque [N^2 m^2 s] times ``effort_weight``
    [(m/s) / (N^2 m^2 s)]. Failed runs (non-finite F) stay inf.

    Why these terms and default weights. From path 1's initial velocity error, F depends
    (up to discretisation) only on each axis' damping ratio zeta = kv / (2 sqrt(kp)), not on
    its bandwidth sqrt(kp) (:func:`cost_landscape`): minimising F alone drives kv to its upper
    bound and kp to its lower one. The RMS error falls with bandwidth and the effort rises
    with it, so together they fix it. ``position_weight = 100`` 1/s: 1 mm of weighted RMS
    error costs 0.1 m/s, a third of path 1's unavoidable F ~ 0.31 m/s. ``effort_weight = 1``:
    the effort term is mostly the gravity-holding torque (about 13 N^2 m^2 s on path 1,
    the same for every gain, so it shifts the cost without changing the ranking); what the
    gains change is a few tenths, comparable with the other terms. On path 1 (CTC, z axis,
    the other genes at Table III's) the composite optimum over kv in [10, 250], kp in
    [50, 10^4] is interior, kv ~ 80 1/s and kp ~ 480 1/s^2 (zeta ~ 1.8), where F alone
    picks the corner kv = 250, kp = 50. With effort_weight <= 0.1 the effort no longer
    counts and kv goes back to its bound.

    Parameters
    ----------
    metrics : mapping with "cost" (N,), "rms_error" (N, 6), "torque_squared" (N, 6)
        From :func:`hexapilot.simulate_batch_metrics`.
    weights : array (6,)
        w_n of Eq. 39 (:func:`hexapilot.cost_weights`).
    """
    f = np.asarray(metrics["cost"], dtype=float)
    rms = np.asarray(metrics["rms_error"], dtype=float)
    effort = np.asarray(metrics["torque_squared"], dtype=float)
    total = (
        f
        + position_weight * rms @ np.asarray(weights, dtype=float)
        + effort_weight * effort.sum(axis=1)
    )
    return np.where(np.isfinite(f) & np.isfinite(total), total, np.inf)


# --------------------------------------------------------------------------------------------
# Dask backend
# --------------------------------------------------------------------------------------------
