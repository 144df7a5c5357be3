"""Tuning the computed-torque controllers: the paper's genetic algorithm and beyond.

The paper (Section 4.2, Table I) tunes the gains of CTC (Eq. 27) and NCT (Eqs. 30-32) with a
real-coded genetic algorithm whose fitness is the acceleration-error cost of Eq. 39. This
module implements that GA with DEAP, exactly as MECHANISM.md reads Table I, and adds what a
user needs around it:

- gene bounds per controller, documented per gene and checked against the stability
  intervals (:func:`gene_bounds`);
- the problem to tune, evaluated for a whole population in one call of the C++ batch
  :func:`hexapilot.simulate_batch` on all cores (:class:`TuningProblem`), or on a Dask
  cluster (:class:`DaskEvaluator`);
- the GA itself, seeded and reproducible, checkpointed every generation to JSON so that an
  interrupted run resumes to exactly the result of an uninterrupted one (:func:`tune`);
- CMA-ES on the same cost and bounds, and a side-by-side table of best cost against number
  of evaluations (:func:`tune_cmaes`, :func:`comparison_table`);
- robust tuning over several plants, pilot-aware tuning with the delay margin of the result,
  a composite cost, and a 2-D slice of the cost landscape (:func:`cost_landscape`).

Gene order (MECHANISM.md)
-------------------------
CTC, 12 genes: ``kv1, kp1, kv2, kp2, ..., kv6, kp6`` (axis n = x, y, z, theta, phi, psi).
NCT, 16 genes: those 12, then ``alpha1, alpha2, delta1, delta2``.

Default bounds (:data:`DEFAULT_BOUNDS`), per gene kind
------------------------------------------------------
========  ===============  ======  ===================================================
gene      bounds           unit    why
========  ===============  ======  ===================================================
kv<n>     [10, 250]        1/s     Tables III-IV: 25 ... 197
kp<n>     [50, 10000]      1/s^2   Tables III-IV: 157 ... 9710
alpha1    [0.5, 1.0]       -       Eq. 30, the stability interval (Section 4)
alpha2    [1.0, 1.5]       -       Eq. 31, the stability interval
delta1    [1e-3, 1.5]      m, rad  Eq. 30 threshold, > 0; Table IV: 0.03 ... 1.47
delta2    [1e-3, 1.5]      m/s     Eq. 31 threshold, > 0; Table IV: 0.03 ... 0.3
========  ===============  ======  ===================================================

For the angular axes (n = 4, 5, 6) the error is in rad, so delta1 is in rad and delta2 in
rad/s there; the same delta serves all six axes, as in the paper.

Pilot-aware bounds (:data:`PILOT_BOUNDS`)
-----------------------------------------
With the pilot block of Eq. 44 in the loop (default T = 0.2 s, t_lag = 0.1 s), the error
dynamics per axis are e'' + H_e(s) (kv e' + kp e) = 0, stable only for small gains: the lag
alone needs kv > t_lag kp (Routh) and the delay shrinks the region further. The loop
tolerates T = 0.2 s only for about kv in [0.5, 5] 1/s and kp below about 5 1/s^2 (total
delay tolerated: kv = 1, kp = 0.5: 0.94 s; kv = 2, kp = 1: 0.56 s; kv = 60, kp = 900: 17 ms).
So pilot-aware tuning draws kv in [0.1, 5] 1/s and kp in [0.01, 5] 1/s^2 (the other genes
keep their default bounds): 85 % of uniform draws of one axis are then stable with the
default pilot, and 36 % of whole gene vectors (all six axes); with kv, kp up to 10 it would
be 27 % and 0 %. A :class:`TuningProblem` with a pilot uses these bounds unless told
otherwise, and gives cost inf to gains whose linearised loop is unstable with the pilot
(``min_delay_margin``).

Reading of Table I (MECHANISM.md)
---------------------------------
Tournament selection of size 3; the selected individuals are cloned and paired in order,
each pair mated with probability 0.75 by arithmetic crossover (each child gene
w x1 + (1 - w) x2, w ~ U[0, 1] drawn per gene, exactly DEAP's ``cxBlend`` with alpha = 0);
then every gene of every child is redrawn uniformly within its bounds with probability 0.02.
No elitism (Table I has none); the hall of fame keeps the best individuals ever seen and the
best of them is the result. Only individuals whose genes changed are evaluated again.

Randomness
----------
Every random draw of the GA comes from one private :class:`random.Random` seeded with
``seed`` (the operators here are DEAP's, rewritten to take that generator), so global random
state and the number of threads do not matter. CMA-ES draws from a private
:class:`numpy.random.Generator` seeded with ``seed``.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json
import math
import os
import random
import sys
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from deap import base, tools

import hexapilot as hp
from hexapilot.platform_io import platform_from_dict, platform_to_dict

__all__ = [
    "AXES",
    "CONTROLLERS",
    "DEFAULT_BOUNDS",
    "DEFAULT_EFFORT_WEIGHT",
    "DEFAULT_POSITION_WEIGHT",
    "PILOT_BOUNDS",
    "STABILITY_INTERVALS",
    "CostLandscape",
    "DaskEvaluator",
    "GASettings",
    "GeneBounds",
    "Individual",
    "TuningInterrupted",
    "TuningProblem",
    "TuningResult",
    "comparison_table",
    "convergence",
    "cost_landscape",
    "crossover_arithmetic",
    "delay_margins",
    "format_comparison",
    "gene_bounds",
    "gene_names",
    "linearized_gains",
    "load_checkpoint",
    "mass_variants",
    "mutate_uniform",
    "select_tournament",
    "tune",
    "tune_cmaes",
    "vary",
]

# --------------------------------------------------------------------------------------------
# Genes and their bounds
# --------------------------------------------------------------------------------------------

CONTROLLERS = ("ctc", "nct")
"""Controller names: CTC (Eq. 27) and NCT (Eqs. 30-32)."""

AXES = ("x", "y", "z", "theta", "phi", "psi")
"""Task-space axes, in the order of u (MECHANISM.md)."""

DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "kv": (10.0, 250.0),  # 1/s, Tables III-IV
    "kp": (50.0, 10000.0),  # 1/s^2, Tables III-IV
    "alpha1": (0.5, 1.0),  # Eq. 30 stability interval
    "alpha2": (1.0, 1.5),  # Eq. 31 stability interval
    "delta1": (1e-3, 1.5),  # m (rad on the angles), Eq. 30
    "delta2": (1e-3, 1.5),  # m/s (rad/s on the angles), Eq. 31
}
"""Default bounds per gene kind (lower, upper), at the scale of the paper's Tables III-IV."""

PILOT_BOUNDS: dict[str, tuple[float, float]] = {
    **DEFAULT_BOUNDS,
    "kv": (0.1, 5.0),  # 1/s: the pilot loop tolerates T = 0.2 s for kv ~ 0.5..5
    "kp": (0.01, 5.0),  # 1/s^2: ... and kp below ~5
}
"""Pilot-aware bounds: admit the small gains that survive the default pilot (module doc)."""

STABILITY_INTERVALS: dict[str, tuple[float, float]] = {"alpha1": (0.5, 1.0), "alpha2": (1.0, 1.5)}
"""Intervals of the NCT exponents for which Section 4 proves stability."""

DEFAULT_POSITION_WEIGHT = 100.0
"""Composite cost: weight of the weighted RMS position error, 1/s (module doc of the cost)."""

DEFAULT_EFFORT_WEIGHT = 1.0
"""Composite cost: weight of the summed integral of squared torque, (m/s) / (N^2 m^2 s)."""


def _check_controller(controller: str) -> str:
    if not isinstance(controller, str) or controller.lower() not in CONTROLLERS:
        raise ValueError(f"controller: unknown controller {controller!r}; expected 'ctc' or 'nct'")
    return controller.lower()


def gene_names(controller: str) -> tuple[str, ...]:
    """Names of the genes of a controller, in gene order.

    Parameters
    ----------
    controller : {"ctc", "nct"}

    Returns
    -------
    tuple of str
        ``("kv1", "kp1", ..., "kv6", "kp6")`` for CTC (12), plus
        ``("alpha1", "alpha2", "delta1", "delta2")`` for NCT (16).
    """
    controller = _check_controller(controller)
    names = []
    for n in range(1, 7):
        names += [f"kv{n}", f"kp{n}"]
    if controller == "nct":
        names += ["alpha1", "alpha2", "delta1", "delta2"]
    return tuple(names)


def _gene_kind(name: str) -> str:
    """'kv3' -> 'kv', 'alpha1' -> 'alpha1'."""
    if name.startswith(("kv", "kp")) and name[2:].isdigit():
        return name[:2]
    return name


@dataclasses.dataclass(frozen=True)
class GeneBounds:
    """Lower and upper bounds of every gene of one controller.

    Build one with :func:`gene_bounds`. Construction validates: every bound finite, lower <=
    upper, gains and thresholds > 0, alpha1 within [0.5, 1] and alpha2 within [1, 1.5];
    a violation raises ValueError naming the gene. lower == upper fixes a gene.

    Attributes
    ----------
    controller : {"ctc", "nct"}
    lower, upper : ndarray, shape (G,)
        In gene order (:func:`gene_names`); units per gene in the module docstring.
    """

    controller: str
    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        controller = _check_controller(self.controller)
        object.__setattr__(self, "controller", controller)
        names = gene_names(controller)
        lower = np.array(self.lower, dtype=float).reshape(-1)
        upper = np.array(self.upper, dtype=float).reshape(-1)
        if lower.shape != (len(names),) or upper.shape != (len(names),):
            raise ValueError(
                f"bounds: {controller} has {len(names)} genes, got lower {lower.shape} and "
                f"upper {upper.shape}"
            )
        for name, lo, hi in zip(names, lower, upper):
            _check_gene_bounds(name, lo, hi)
        lower.setflags(write=False)
        upper.setflags(write=False)
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    @property
    def names(self) -> tuple[str, ...]:
        """Gene names, in gene order."""
        return gene_names(self.controller)

    @property
    def size(self) -> int:
        """Number of genes G."""
        return len(self.lower)

    def contains(self, genes: np.ndarray) -> np.ndarray:
        """Whether each row of ``genes`` (N, G) lies within the bounds: bool (N,)."""
        genes = np.atleast_2d(np.asarray(genes, dtype=float))
        return np.all((genes >= self.lower) & (genes <= self.upper), axis=1)

    def to_dict(self) -> dict[str, list[float]]:
        """``{gene name: [lower, upper]}``, in gene order (JSON-serialisable)."""
        return {n: [float(lo), float(hi)] for n, lo, hi in zip(self.names, self.lower, self.upper)}

    @classmethod
    def from_dict(cls, controller: str, bounds: Mapping[str, Sequence[float]]) -> GeneBounds:
        """Inverse of :meth:`to_dict`: every gene must be present."""
        names = gene_names(controller)
        missing = [n for n in names if n not in bounds]
        if missing:
            raise ValueError(f"bounds: missing genes {missing}")
        return cls(controller, [bounds[n][0] for n in names], [bounds[n][1] for n in names])


def _check_gene_bounds(name: str, lo: float, hi: float) -> None:
    """Raise ValueError naming ``name`` if [lo, hi] is not admissible for that gene."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"gene {name!r}: bounds must be finite, got [{lo}, {hi}]")
    if lo > hi:
        raise ValueError(f"gene {name!r}: lower bound {lo} > upper bound {hi}")
    kind = _gene_kind(name)
    if kind in STABILITY_INTERVALS:
        a, b = STABILITY_INTERVALS[kind]
        if lo < a or hi > b:
            raise ValueError(
                f"gene {name!r}: bounds [{lo}, {hi}] leave its stability interval [{a}, {b}]"
            )
    elif lo <= 0.0:
        raise ValueError(f"gene {name!r}: lower bound must be > 0, got {lo}")


def gene_bounds(
    controller: str = "nct",
    overrides: Mapping[str, Sequence[float]] | np.ndarray | GeneBounds | None = None,
    *,
    pilot_aware: bool = False,
) -> GeneBounds:
    """Bounds of the genes of a controller: the defaults, overlaid with user overrides.

    Parameters
    ----------
    controller : {"ctc", "nct"}
    overrides : mapping, array (G, 2), GeneBounds or None
        A mapping ``{key: (lower, upper)}`` whose keys are gene names (``"kp3"``,
        ``"alpha1"``) or the group names ``"kv"`` and ``"kp"`` (all six axes); group keys
        apply first, gene keys after. An array (G, 2) of [lower, upper] rows replaces all.
        A GeneBounds is returned as is (after checking its controller).
    pilot_aware : bool
        Start from :data:`PILOT_BOUNDS` (small gains) instead of :data:`DEFAULT_BOUNDS`.

    Returns
    -------
    GeneBounds

    Raises
    ------
    ValueError
        An unknown key, or bounds outside a gene's admissible range (naming the gene).
    """
    controller = _check_controller(controller)
    names = gene_names(controller)
    if isinstance(overrides, GeneBounds):
        if overrides.controller != controller:
            raise ValueError(
                f"bounds: given for controller {overrides.controller!r}, needed {controller!r}"
            )
        return overrides
    table = PILOT_BOUNDS if pilot_aware else DEFAULT_BOUNDS
    lower = np.array([table[_gene_kind(n)][0] for n in names])
    upper = np.array([table[_gene_kind(n)][1] for n in names])
    if overrides is None:
        return GeneBounds(controller, lower, upper)
    if not isinstance(overrides, Mapping):
        arr = np.asarray(overrides, dtype=float)
        if arr.shape != (len(names), 2):
            raise ValueError(f"bounds: expected shape ({len(names)}, 2), got {arr.shape}")
        return GeneBounds(controller, arr[:, 0], arr[:, 1])
    unknown = [k for k in overrides if k not in ("kv", "kp") and k not in names]
    if unknown:
        raise ValueError(f"bounds: unknown gene(s) {unknown} for {controller}; genes are {names}")
    ordered = [k for k in overrides if k in ("kv", "kp")] + [
        k for k in overrides if k not in ("kv", "kp")
    ]
    for key in ordered:
        value = overrides[key]
        try:
            lo, hi = (float(v) for v in value)
        except (TypeError, ValueError):
            raise ValueError(f"gene {key!r}: bounds must be a pair (lower, upper), got {value!r}")
        for i, n in enumerate(names):
            if n == key or _gene_kind(n) == key:
                lower[i], upper[i] = lo, hi
    return GeneBounds(controller, lower, upper)


# --------------------------------------------------------------------------------------------
# GA operators (DEAP's, drawing from a private random.Random)
# --------------------------------------------------------------------------------------------


class FitnessMin(base.Fitness):
    """DEAP fitness of one cost to minimise (a failed run has cost inf)."""

    weights = (-1.0,)


class Individual(list):
    """One chromosome: a list of G floats (genes in gene order) with a DEAP fitness."""

    def __init__(self, genes=()):
        super().__init__(float(g) for g in genes)
        self.fitness = FitnessMin()

    def clone(self) -> Individual:
        """A copy with the same genes and fitness."""
        other = Individual(self)
        if self.fitness.valid:
            other.fitness.values = self.fitness.values
        return other


def _random_individual(bounds: GeneBounds, rng: random.Random) -> Individual:
    return Individual(rng.uniform(lo, hi) for lo, hi in zip(bounds.lower, bounds.upper))


def select_tournament(
    individuals: Sequence[Individual], k: int, tournament_size: int, rng: random.Random
) -> list[Individual]:
    """Tournament selection: ``k`` times, the best of ``tournament_size`` drawn with replacement.

    The same draws as :func:`deap.tools.selTournament`, from ``rng``. Returns references.
    """
    chosen = []
    for _ in range(k):
        aspirants = [rng.choice(individuals) for _ in range(tournament_size)]
        chosen.append(max(aspirants, key=lambda ind: ind.fitness))
    return chosen


def crossover_arithmetic(
    ind1: Individual, ind2: Individual, rng: random.Random, bounds: GeneBounds | None = None
) -> tuple[Individual, Individual]:
    """Arithmetic crossover in place: per gene, w ~ U[0, 1], children w-blends of the parents.

    ``x1' = (1 - w) x1 + w x2`` and ``x2' = w x1 + (1 - w) x2``, as
    :func:`deap.tools.cxBlend` with alpha = 0 (one w per gene). The children lie between
    their parents; with ``bounds`` they are also clipped to the bounds (only rounding can
    put them outside).
    """
    for i, (x1, x2) in enumerate(zip(ind1, ind2)):
        w = rng.random()
        ind1[i] = (1.0 - w) * x1 + w * x2
        ind2[i] = w * x1 + (1.0 - w) * x2
    if bounds is not None:
        for ind in (ind1, ind2):
            for i, (lo, hi) in enumerate(zip(bounds.lower, bounds.upper)):
                ind[i] = min(max(ind[i], float(lo)), float(hi))
    return ind1, ind2


def mutate_uniform(
    ind: Individual, bounds: GeneBounds, probability: float, rng: random.Random
) -> tuple[Individual, bool]:
    """Uniform mutation in place: each gene redrawn in its bounds with ``probability``.

    Returns
    -------
    (Individual, bool)
        The individual and whether any gene was redrawn.
    """
    changed = False
    for i, (lo, hi) in enumerate(zip(bounds.lower, bounds.upper)):
        if rng.random() < probability:
            ind[i] = rng.uniform(float(lo), float(hi))
            changed = True
    return ind, changed


def vary(
    selected: Sequence[Individual],
    bounds: GeneBounds,
    crossover_rate: float,
    mutation_rate: float,
    rng: random.Random,
) -> list[Individual]:
    """Offspring of the selected parents: clone, mate pairs, mutate every child.

    The structure of :func:`deap.algorithms.varAnd` with mutpb = 1 and indpb =
    ``mutation_rate``: pairs (0, 1), (2, 3), ... mate with probability ``crossover_rate``
    (an odd last one does not), then every child goes through :func:`mutate_uniform`. The
    fitness of a child is invalidated only if crossover or mutation changed it, so unchanged
    clones are not evaluated again.
    """
    offspring = [ind.clone() for ind in selected]
    for i in range(1, len(offspring), 2):
        if rng.random() < crossover_rate:
            crossover_arithmetic(offspring[i - 1], offspring[i], rng, bounds)
            del offspring[i - 1].fitness.values
            del offspring[i].fitness.values
    for child in offspring:
        _, changed = mutate_uniform(child, bounds, mutation_rate, rng)
        if changed and child.fitness.valid:
            del child.fitness.values
    return offspring


# --------------------------------------------------------------------------------------------
# Platforms across process boundaries, and the problem to tune
# --------------------------------------------------------------------------------------------


def mass_variants(
    masses: Sequence[float] = (1.5, 1.8, 5.0), base_platform: hp.Platform | None = None
) -> list[hp.Platform]:
    """Copies of a platform with different platform masses, for robust tuning.

    Only ``platform_mass`` changes (kg), as in the paper's Fig. 10; the inertia stays.
    """
    base_platform = hp.Platform.default() if base_platform is None else base_platform
    plants = []
    for m in masses:
        p = base_platform.copy()
        p.platform_mass = float(m)
        plants.append(p)
    return plants


def _pilot_params(pilot: Any) -> dict[str, float] | None:
    """{'delay': T, 'lag': t_lag} of a pilot given as hp.Pilot, mapping or (T, t_lag)."""
    if pilot is None:
        return None
    if isinstance(pilot, Mapping):
        return {"delay": float(pilot["delay"]), "lag": float(pilot["lag"])}
    if isinstance(pilot, (tuple, list)):
        return {"delay": float(pilot[0]), "lag": float(pilot[1])}
    return {"delay": float(pilot.delay), "lag": float(pilot.lag)}


def _make_pilot(pilot: Any) -> Any:
    """An hp.Pilot from any form accepted by :func:`_pilot_params` (None stays None)."""
    if pilot is None or isinstance(pilot, getattr(hp, "Pilot", ())):
        return pilot
    p = _pilot_params(pilot)
    return hp.Pilot(delay=p["delay"], lag=p["lag"])


_COSTS = ("paper", "composite")
PILOT_ERROR_BOUND = 0.3
"""Default error bound [m] of a TuningProblem with a pilot (see TuningProblem)."""
_AGGREGATES = ("max", "mean")


@dataclasses.dataclass
class TuningProblem:
    """What to tune: a controller on a scenario, with the plant, model, pilot and cost.

    :meth:`evaluate` maps a population of genes to costs with one call of
    :func:`hexapilot.simulate_batch` per plant (all local cores by default).

    Parameters
    ----------
    controller : {"ctc", "nct"}
    trajectory : str, (t, u) or hp.Trajectory
        A scenario name of :func:`hexapilot.trajectory` ("path1", "path2", "path3", "step",
        "twist"), or tabulated arrays t (n,) [s] and u (n, 6) [m, rad]
        (:meth:`hexapilot.Trajectory.tabulated`). Names and arrays cross process boundaries
        (Dask); a Trajectory object works locally only (it does not pickle).
    plant : Platform, optional
        The simulated mechanism; default :meth:`hexapilot.Platform.default`.
    model : Platform, optional
        The controller's model; default the plant itself (same object: the C++ loop may
        then share the controller's evaluation with the first RK4 stage). With ``plants``
        the default is the nominal :meth:`hexapilot.Platform.default`.
    t_span : float, optional
        Simulated time [s]; default the trajectory's (4 s paths, 2 s step).
    dt : float
        Fixed step [s].
    pilot : hp.Pilot, mapping {"delay", "lag"}, (T, t_lag) or None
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
    cost : {"paper", "composite"}
        "paper": Eq. 39, F = sum_n w_n int |e_n''| dt [m/s]. "composite":
        ``F + position_weight * sum_n w_n rms(e_n) + effort_weight * sum_n int tau_n^2 dt``,
        from simulate_batch(metrics=True); w_n = :func:`hexapilot.cost_weights` (1 for the
        translations, the platform radius 0.15 m for the angles) so the position term is in
        m. See :func:`composite_cost` for the default weights and why.
    position_weight, effort_weight : float
        Weights of the composite cost (ignored by "paper").
    plants : sequence of Platform, optional
        Robust tuning: the cost of a gene vector is aggregated over these plants (the model
        stays ``model``). See :func:`mass_variants`.
    aggregate : {"max", "mean"}
        How costs over ``plants`` combine (a failure on any plant gives inf either way).
    threads : int, optional
        Threads of simulate_batch (None: all cores). Results do not depend on it.
    torque_limit : float, optional
        Passed to simulate_batch [N m].
    error_bound : float, optional
        Passed to simulate_batch: a run whose weighted error exceeds it [m] fails (cost
        inf). None: simulate_batch's default (0.1 m) without a pilot, and 0.3 m with one:
        from rest on path 1 the default pilot sees nothing for 0.2 s while the desired pose
        rises at 0.31 m/s, so even gains it tolerates (kv = 2, kp = 1) reach 0.17 m of error
        and would all fail at 0.1 m.
    min_delay_margin : float, optional
        With a pilot: gene vectors whose linearised loop (:func:`delay_margins`) has, on some
        axis, a delay margin below this [s] get cost inf without being simulated. None: 0 s
        with a pilot (every axis stable with it), no check without one. Why: on path 1 only z
        is excited, so an unstable x, y or angle loop grows from round-off and never shows in
        a 4 s run; without this check the GA happily returns such gains.
    """

    controller: str = "nct"
    trajectory: Any = "path1"
    plant: Any = None
    model: Any = None
    t_span: float | None = None
    dt: float = 1e-3
    pilot: Any = None
    start: Any = None
    hold: bool = True
    bounds: Any = None
    cost: str = "paper"
    position_weight: float = DEFAULT_POSITION_WEIGHT
    effort_weight: float = DEFAULT_EFFORT_WEIGHT
    plants: Sequence[Any] | None = None
    aggregate: str = "max"
    threads: int | None = None
    torque_limit: float | None = None
    error_bound: float | None = None
    min_delay_margin: float | None = None

    def __post_init__(self) -> None:
        self.controller = _check_controller(self.controller)
        if self.cost not in _COSTS:
            raise ValueError(f"cost: unknown cost {self.cost!r}; expected one of {_COSTS}")
        if self.aggregate not in _AGGREGATES:
            raise ValueError(
                f"aggregate: unknown aggregate {self.aggregate!r}; expected one of {_AGGREGATES}"
            )
        if self.plants is not None:
            self.plants = list(self.plants)
            if not self.plants:
                raise ValueError("plants: empty list")
            if self.model is None:
                self.model = hp.Platform.default()
            if self.plant is None:
                self.plant = self.plants[0]
        if self.plant is None:
            self.plant = hp.Platform.default()
        if self.model is None:
            self.model = self.plant
        self.pilot = _make_pilot(self.pilot)
        if self.error_bound is None and self.pilot is not None:
            self.error_bound = PILOT_ERROR_BOUND
        if self.min_delay_margin is None and self.pilot is not None:
            self.min_delay_margin = 0.0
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
            self._trajectory = hp.trajectory(self.trajectory)
            self._tabulated = None
        elif isinstance(self.trajectory, hp.Trajectory):
            self._trajectory = self.trajectory  # local use only: it does not pickle
            self._tabulated = None
        else:
            t, u = self.trajectory
            t = np.ascontiguousarray(t, dtype=float)
            u = np.ascontiguousarray(u, dtype=float)
            self._tabulated = (t, u)
            self._trajectory = hp.Trajectory.tabulated(t, u)

    @property
    def n_genes(self) -> int:
        """Number of genes G of the controller."""
        return self.bounds.size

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
        return hp.simulate_batch(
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
            metrics=metrics,
            torque_limit=self.torque_limit,
            **optional,
        )

    def evaluate(self, genes: np.ndarray) -> np.ndarray:
        """Cost of each gene vector.

        Parameters
        ----------
        genes : array, shape (N, G)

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
                    hp.cost_weights(plant),
                    self.position_weight,
                    self.effort_weight,
                )
            per_plant.append(np.where(np.isfinite(costs), costs, np.inf))
        stacked = np.vstack(per_plant)
        agg = stacked.max(axis=0) if self.aggregate == "max" else stacked.mean(axis=0)
        out[keep] = np.where(np.isfinite(agg), agg, np.inf)
        return out

    def admissible(self, genes: np.ndarray) -> np.ndarray:
        """Rows of genes (N, G) that pass the ``min_delay_margin`` check: bool (N,)."""
        genes = np.atleast_2d(np.asarray(genes, dtype=float))
        if self.min_delay_margin is None:
            return np.ones(len(genes), dtype=bool)
        return np.array(
            [
                np.all(
                    delay_margins(g, self.controller, self.pilot).delay_margin
                    >= self.min_delay_margin
                )
                for g in genes
            ],
            dtype=bool,
        )

    __call__ = evaluate

    def to_spec(self) -> dict[str, Any]:
        """Everything needed to rebuild the problem elsewhere, as plain JSON-able data.

        Platforms become parameter dicts (:func:`platform_to_dict`), the pilot
        {"delay", "lag"}, a tabulated trajectory its arrays. :meth:`from_spec` inverts it.
        """
        spec = self._common_spec()
        if isinstance(self.trajectory, hp.Trajectory):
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
        return spec

    def describe(self) -> dict[str, Any]:
        """The problem for a run's records: :meth:`to_spec` with a tabulated trajectory
        reduced to its length and SHA-256, and without ``threads`` (results do not depend on
        it). Resuming a run compares this."""
        spec = self._common_spec()
        if isinstance(self.trajectory, hp.Trajectory):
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
            "plant": platform_to_dict(self.plant) if self.plants is None else None,
            "model": None if self.model is self.plant else platform_to_dict(self.model),
            "plants": None if self.plants is None else [platform_to_dict(p) for p in plants],
            "t_span": self.t_span,
            "dt": self.dt,
            "pilot": _pilot_params(self.pilot),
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
        """Rebuild a problem from :meth:`to_spec`'s output."""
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
            plant=plant,
            model=model,
            t_span=spec["t_span"],
            dt=spec["dt"],
            pilot=spec["pilot"],
            start=spec.get("start"),
            hold=spec["hold"],
            bounds=GeneBounds.from_dict(spec["controller"], spec["bounds"]),
            cost=spec["cost"],
            position_weight=spec["position_weight"],
            effort_weight=spec["effort_weight"],
            plants=plants,
            aggregate=spec["aggregate"],
            threads=spec.get("threads"),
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
    """Composite cost from simulate_batch(metrics=True).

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


def _evaluate_chunk(spec: Mapping[str, Any], genes: np.ndarray) -> np.ndarray:
    """Worker side of :class:`DaskEvaluator`: rebuild the problem, evaluate one chunk."""
    return TuningProblem.from_spec(spec).evaluate(genes)


class DaskEvaluator:
    """Evaluate a :class:`TuningProblem` on a Dask distributed cluster.

    The population is split into chunks; each chunk is one task in which a worker rebuilds
    the problem from plain data (:meth:`TuningProblem.to_spec`: a Platform is a pybind11
    object that does not pickle, so its parameters travel instead) and calls
    :func:`hexapilot.simulate_batch` on it. Costs come back in population order and equal
    the local path's. Workers need hexapilot installed; run them with one Dask thread each
    (``dask worker ADDRESS --nthreads 1``) and let simulate_batch use the machine's cores
    (``problem.threads``, default all).

    Parameters
    ----------
    problem : TuningProblem
    scheduler : str or distributed.Client
        Scheduler address ("tcp://host:8786") or a connected Client (not closed by us).
    chunks : int, optional
        Number of chunks per population; default the number of workers.
    """

    def __init__(self, problem: TuningProblem, scheduler: Any, chunks: int | None = None):
        from dask.distributed import Client

        self.problem = problem
        self._own_client = not isinstance(scheduler, Client)
        self.client = Client(scheduler) if self._own_client else scheduler
        self.chunks = chunks
        self._spec = problem.to_spec()

    def __call__(self, genes: np.ndarray) -> np.ndarray:
        """Costs (N,) of genes (N, G), like :meth:`TuningProblem.evaluate`."""
        genes = np.ascontiguousarray(genes, dtype=float)
        if len(genes) == 0:
            return np.empty(0)
        n_chunks = self.chunks or max(1, len(self.client.scheduler_info()["workers"]))
        parts = [p for p in np.array_split(genes, min(n_chunks, len(genes))) if len(p)]
        futures = [
            self.client.submit(_evaluate_chunk, self._spec, part, pure=False) for part in parts
        ]
        return np.concatenate(self.client.gather(futures))

    evaluate = __call__

    def close(self) -> None:
        """Close the client if this evaluator opened it."""
        if self._own_client:
            self.client.close()

    def __enter__(self) -> DaskEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --------------------------------------------------------------------------------------------
# JSON helpers: safe, atomic files
# --------------------------------------------------------------------------------------------


def _encode_cost(c: float | None) -> Any:
    """Finite -> float, inf -> "inf", None (not evaluated) -> None."""
    if c is None:
        return None
    return float(c) if math.isfinite(c) else ("inf" if c > 0 else "-inf")


def _decode_cost(c: Any) -> float | None:
    if c is None:
        return None
    return float(c)  # float("inf") parses "inf"


def _jsonable(obj: Any) -> Any:
    """Plain JSON data: arrays -> lists, NaN -> None, +-inf -> "inf"/"-inf"."""
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        if math.isnan(f):
            return None
        return f if math.isfinite(f) else ("inf" if f > 0 else "-inf")
    return obj


def _write_atomic(path: Path, text: str) -> None:
    """Write text to path atomically: temp file in the same folder, fsync, os.replace."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", encoding="utf-8", newline="") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    try:  # make the rename itself durable
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:
        pass


def _write_json(path: Path, obj: Any) -> None:
    _write_atomic(path, json.dumps(_jsonable(obj), indent=1, allow_nan=False) + "\n")


# --------------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------------

LOGBOOK_HEADER = ("gen", "nevals", "evaluations", "n_failed", "min", "mean", "max", "std", "best")
"""Columns of the logbook: generation, evaluations in it and in total, failed (inf) costs in
the population, min/mean/max/std of its finite costs, best cost ever (hall of fame)."""


def _new_logbook(extra: Sequence[str] = ()) -> tools.Logbook:
    lb = tools.Logbook()
    lb.header = list(LOGBOOK_HEADER) + list(extra)
    return lb


def _logbook_from_records(records: Sequence[Mapping[str, Any]], extra=()) -> tools.Logbook:
    lb = _new_logbook(extra)
    for rec in records:
        lb.record(**{k: (math.nan if v is None else v) for k, v in rec.items()})
    return lb


def _logbook_csv(logbook: tools.Logbook) -> str:
    buf = io.StringIO()
    header = list(logbook.header)
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    for rec in logbook:  # repr: floats round-trip exactly (nan, inf as such)
        writer.writerow(
            [repr(v) if isinstance(v, float) else v for v in (rec.get(k) for k in header)]
        )
    return buf.getvalue()


@dataclasses.dataclass
class TuningResult:
    """What a tuning run found.

    Attributes
    ----------
    controller : {"ctc", "nct"}
    gene_names : tuple of str
    best_genes : ndarray (G,)
        Best gene vector ever evaluated (hall of fame's first).
    best_cost : float
    logbook : deap.tools.Logbook
        One record per generation, columns :data:`LOGBOOK_HEADER` (CMA-ES adds "sigma").
    hall_of_fame : list of (ndarray (G,), float)
        Best distinct individuals ever seen, best first.
    evaluations : int
        Cost evaluations (simulations per plant) over the whole run.
    wall_time : float
        Seconds spent, summed over resumed sessions.
    seed : int
    optimizer : {"ga", "cmaes"}
    generations : int
        Generations completed (the initial population is generation 0).
    population, population_costs : ndarray (N, G), (N,)
        Final population and its costs.
    config : dict
        Settings, bounds, seed, controller, problem description, hexapilot version.
    extra : dict
        E.g. "delay_margin" (6,) [s] for pilot-aware tuning, CMA-ES's "stop" reasons.
    """

    controller: str
    gene_names: tuple[str, ...]
    best_genes: np.ndarray
    best_cost: float
    logbook: tools.Logbook
    hall_of_fame: list[tuple[np.ndarray, float]]
    evaluations: int
    wall_time: float
    seed: int
    optimizer: str
    generations: int
    population: np.ndarray
    population_costs: np.ndarray
    config: dict[str, Any]
    extra: dict[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def evals_per_second(self) -> float:
        """Evaluations per second of wall time."""
        return self.evaluations / self.wall_time if self.wall_time > 0 else math.nan

    @property
    def best(self) -> dict[str, float]:
        """``{gene name: value}`` of the best genes."""
        return {n: float(g) for n, g in zip(self.gene_names, self.best_genes)}

    def controller_for(self, model: Any) -> Any:
        """An hp.CTC or hp.NCT with the best genes and the given model Platform."""
        cls = hp.CTC if self.controller == "ctc" else hp.NCT
        return cls.from_genes(model, self.best_genes)

    def summary(self) -> dict[str, Any]:
        """The content of best.json (JSON-serialisable)."""
        problem = self.config.get("problem") or {}
        return _jsonable(
            {
                "controller": self.controller,
                "optimizer": self.optimizer,
                "genes": self.best,
                "gene_vector": self.best_genes,
                "cost": self.best_cost,
                "scenario": (problem.get("trajectory") or {}).get("name"),
                "seed": self.seed,
                "version": self.config.get("version"),
                "generations": self.generations,
                "evaluations": self.evaluations,
                "wall_time": self.wall_time,
                "evals_per_second": self.evals_per_second,
                "hall_of_fame": [{"genes": g, "cost": c} for g, c in self.hall_of_fame],
                "extra": self.extra,
                "config": self.config,
            }
        )

    def save(self, run_dir: str | os.PathLike) -> None:
        """Write ``best.json`` (genes with names, cost, controller, scenario, seed, version,
        config) and ``logbook.csv`` into ``run_dir`` (created if needed), atomically."""
        run_dir = Path(run_dir)
        run_dir.mkdir(parents=True, exist_ok=True)
        _write_json(run_dir / "best.json", self.summary())
        _write_atomic(run_dir / "logbook.csv", _logbook_csv(self.logbook))


class TuningInterrupted(KeyboardInterrupt):
    """Tuning was interrupted (Ctrl-C); the last checkpoint is in ``run_dir`` (or none).

    Attributes
    ----------
    run_dir : Path or None
    generation : int or None
        Last generation saved (-1: the initial population, not yet evaluated; None: no
        run_dir, nothing saved).
    """

    def __init__(self, message: str, run_dir: Path | None, generation: int | None):
        super().__init__(message)
        self.run_dir = run_dir
        self.generation = generation


# --------------------------------------------------------------------------------------------
# The genetic algorithm
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class GASettings:
    """Table I's GA settings, as MECHANISM.md reads them.

    Attributes
    ----------
    population : int
        Individuals per generation (Table I: 100).
    generations : int
        Generations after the initial one (Table I: 100).
    crossover_rate : float
        Probability that a pair mates (Table I: 0.75).
    mutation_rate : float
        Probability that a gene of a child is redrawn uniformly (Table I: 0.02).
    tournament_size : int
        Individuals per tournament (our reading: 3).
    hall_of_fame : int
        Best distinct individuals kept.
    """

    population: int = 100
    generations: int = 100
    crossover_rate: float = 0.75
    mutation_rate: float = 0.02
    tournament_size: int = 3
    hall_of_fame: int = 10

    def __post_init__(self) -> None:
        for name in ("population", "tournament_size", "hall_of_fame"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name}: must be >= 1, got {getattr(self, name)}")
        if int(self.generations) < 0:
            raise ValueError(f"generations: must be >= 0, got {self.generations}")
        for name in ("crossover_rate", "mutation_rate"):
            if not 0.0 <= float(getattr(self, name)) <= 1.0:
                raise ValueError(f"{name}: must be in [0, 1], got {getattr(self, name)}")


def _finite(values: Sequence[float]) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    return v[np.isfinite(v)]


def _stat(fn: Callable[[np.ndarray], float]) -> Callable[[Sequence[float]], float]:
    def compute(values):
        v = _finite(values)
        return float(fn(v)) if len(v) else math.nan

    return compute


def _statistics() -> tools.Statistics:
    stats = tools.Statistics(key=lambda ind: ind.fitness.values[0])
    stats.register("n_failed", lambda v: int(np.sum(~np.isfinite(np.asarray(v, dtype=float)))))
    stats.register("min", _stat(np.min))
    stats.register("mean", _stat(np.mean))
    stats.register("max", _stat(np.max))
    stats.register("std", _stat(np.std))
    return stats


def _evaluate_invalid(evaluate: Callable, individuals: Sequence[Individual]) -> int:
    """Evaluate, in one batch call, the individuals whose fitness is invalid."""
    invalid = [ind for ind in individuals if not ind.fitness.valid]
    if not invalid:
        return 0
    genes = np.array(invalid, dtype=float)
    costs = np.asarray(evaluate(genes), dtype=float).reshape(-1)
    if costs.shape != (len(invalid),):
        raise ValueError(f"evaluate: returned {costs.shape} costs for {len(invalid)} genes")
    for ind, c in zip(invalid, costs):
        ind.fitness.values = (float(c) if math.isfinite(c) else math.inf,)
    return len(invalid)


def _hof_to_json(hof: tools.HallOfFame) -> list[dict[str, Any]]:
    return [{"genes": list(ind), "cost": _encode_cost(ind.fitness.values[0])} for ind in hof]


def _hof_from_json(items: Sequence[Mapping[str, Any]], maxsize: int) -> tools.HallOfFame:
    hof = tools.HallOfFame(maxsize)
    for item in items:  # best first; rebuild the internal lists exactly (ties keep order)
        ind = Individual(item["genes"])
        ind.fitness.values = (_decode_cost(item["cost"]),)
        hof.items.append(ind)
    hof.keys = [ind.fitness for ind in reversed(hof.items)]
    return hof


def _population_to_json(pop: Sequence[Individual]) -> dict[str, Any]:
    return {
        "genes": [list(ind) for ind in pop],
        "costs": [
            _encode_cost(ind.fitness.values[0]) if ind.fitness.valid else None for ind in pop
        ],
    }


def _population_from_json(data: Mapping[str, Any]) -> list[Individual]:
    pop = []
    for genes, cost in zip(data["genes"], data["costs"]):
        ind = Individual(genes)
        if cost is not None:
            ind.fitness.values = (_decode_cost(cost),)
        pop.append(ind)
    return pop


def _rng_state_to_json(state: tuple) -> list:
    version, internal, gauss = state
    return [version, list(internal), gauss]


def _rng_state_from_json(data: Sequence) -> tuple:
    version, internal, gauss = data
    return (version, tuple(internal), gauss)


CHECKPOINT_NAME = "checkpoint.json"
_CHECKPOINT_FORMAT = "hexapilot-ga-checkpoint/1"


def load_checkpoint(run_dir: str | os.PathLike) -> dict[str, Any]:
    """Read a run folder's GA checkpoint (JSON; never pickle).

    Returns
    -------
    dict
        "format", "config", "generation" (last completed; -1: initial population not yet
        evaluated), "population" {"genes", "costs"}, "hall_of_fame", "logbook" (records),
        "rng_state", "evaluations", "wall_time".
    """
    path = Path(run_dir) / CHECKPOINT_NAME
    if not path.exists():
        raise FileNotFoundError(f"resume: no checkpoint {path}")
    with open(path, encoding="utf-8") as f:
        data = json.load(f)
    if data.get("format") != _CHECKPOINT_FORMAT:
        raise ValueError(f"resume: {path} is not a hexapilot GA checkpoint")
    return data


def _compare_config(saved: Mapping[str, Any], current: Mapping[str, Any], prefix: str = "") -> None:
    """Raise ValueError naming the first field where two configurations differ."""
    for key in sorted(set(saved) | set(current)):
        name = f"{prefix}{key}"
        if key not in saved or key not in current:
            raise ValueError(f"resume: setting {name!r} differs from the checkpoint's")
        a, b = saved[key], current[key]
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            _compare_config(a, b, prefix=f"{name}.")
        elif a != b:
            shown = lambda v: repr(v) if len(repr(v)) < 80 else repr(v)[:77] + "..."
            raise ValueError(
                f"resume: setting {name!r} differs from the checkpoint's "
                f"(checkpoint {shown(a)}, now {shown(b)})"
            )


def _resolve(evaluate: Any, controller: str | None, bounds: Any, description: Any):
    """(callable, problem or None, controller, GeneBounds, description) from tune's inputs."""
    problem = (
        evaluate if isinstance(evaluate, TuningProblem) else getattr(evaluate, "problem", None)
    )
    if problem is not None and not isinstance(problem, TuningProblem):
        problem = None
    if problem is not None:
        if controller is not None and _check_controller(controller) != problem.controller:
            raise ValueError(
                f"controller: {controller!r} differs from the problem's {problem.controller!r}"
            )
        controller = problem.controller
        if bounds is None:
            bounds = problem.bounds
        else:
            bounds = gene_bounds(controller, bounds, pilot_aware=problem.pilot is not None)
        if description is None:
            description = problem.describe()
        fn = problem.evaluate if evaluate is problem else evaluate
    else:
        if controller is None:
            if isinstance(bounds, GeneBounds):
                controller = bounds.controller
            else:
                raise ValueError("controller: needed when evaluate is a plain callable")
        controller = _check_controller(controller)
        bounds = gene_bounds(controller, bounds)
        fn = evaluate
        if not callable(fn):
            raise TypeError("evaluate: expected a TuningProblem or a callable genes -> costs")
    return fn, problem, controller, bounds, description


def _pilot_extra(problem: TuningProblem | None, genes: np.ndarray) -> dict[str, Any]:
    if problem is None or problem.pilot is None:
        return {}
    extra: dict[str, Any] = {"pilot": _pilot_params(problem.pilot)}
    try:
        extra["delay_margin"] = delay_margins(genes, problem.controller, problem.pilot).as_dict()
    except (AttributeError, NotImplementedError) as exc:
        warnings.warn(f"delay margin not reported: {exc}", stacklevel=3)
        extra["delay_margin"] = None
    return extra


def tune(
    evaluate: TuningProblem | Callable[[np.ndarray], np.ndarray],
    controller: str | None = None,
    *,
    bounds: Any = None,
    population: int = 100,
    generations: int = 100,
    crossover_rate: float = 0.75,
    mutation_rate: float = 0.02,
    tournament_size: int = 3,
    hall_of_fame: int = 10,
    seed: int = 1,
    run_dir: str | os.PathLike | None = None,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
    scheduler: Any = None,
    description: Mapping[str, Any] | None = None,
) -> TuningResult:
    """Tune a controller's genes with the paper's genetic algorithm (Table I).

    Generation 0 is ``population`` individuals drawn uniformly within the bounds; each of
    the ``generations`` that follow is tournament selection, arithmetic crossover of pairs
    and uniform mutation of every child (module docstring), then one batch evaluation of
    the individuals whose genes changed. The hall of fame keeps the best ever.

    Parameters
    ----------
    evaluate : TuningProblem or callable
        A problem (its :meth:`TuningProblem.evaluate` is the fitness, its bounds the
        bounds), a :class:`DaskEvaluator`, or any callable mapping genes (N, G) to costs
        (N,) (non-finite = failed = inf). It is called once per generation.
    controller : {"ctc", "nct"}, optional
        Needed with a plain callable (unless ``bounds`` is a GeneBounds).
    bounds : GeneBounds, mapping or array (G, 2), optional
        Overrides of the gene bounds (:func:`gene_bounds`); default the problem's or
        :data:`DEFAULT_BOUNDS`.
    population, generations : int
        Table I: 100 and 100.
    crossover_rate, mutation_rate : float
        Table I: 0.75 (per pair) and 0.02 (per gene).
    tournament_size : int
        3 (our reading of Table I).
    hall_of_fame : int
        Number of best distinct individuals kept.
    seed : int
        Seeds the private random.Random that every GA draw comes from.
    run_dir : path, optional
        Folder for the checkpoint (``checkpoint.json``, written atomically after the
        initial sampling and after every generation), and at the end ``best.json`` and
        ``logbook.csv``. None: nothing is written.
    resume : bool
        Continue the run checkpointed in ``run_dir``. Every setting, the bounds, seed,
        controller, problem description and hexapilot version must equal the
        checkpoint's (ValueError naming the field), except ``generations``, which may grow
        to extend a finished run. The result equals the uninterrupted run's.
    overwrite : bool
        Allow starting afresh in a ``run_dir`` that already holds a checkpoint.
    progress : bool
        Show a tqdm bar with generation, best cost and evaluations per second.
    scheduler : str or distributed.Client, optional
        With a TuningProblem: evaluate on this Dask cluster (:class:`DaskEvaluator`).
    description : mapping, optional
        Describes a plain callable's problem in the records (a TuningProblem describes
        itself).

    Returns
    -------
    TuningResult

    Raises
    ------
    TuningInterrupted
        On Ctrl-C (a KeyboardInterrupt); the checkpoint in ``run_dir`` resumes the run.
    """
    settings = GASettings(
        population=int(population),
        generations=int(generations),
        crossover_rate=float(crossover_rate),
        mutation_rate=float(mutation_rate),
        tournament_size=int(tournament_size),
        hall_of_fame=int(hall_of_fame),
    )
    fn, problem, controller, bounds, description = _resolve(
        evaluate, controller, bounds, description
    )
    dask_evaluator = None
    if scheduler is not None:
        if problem is None:
            raise ValueError("scheduler: Dask evaluation needs a TuningProblem")
        dask_evaluator = DaskEvaluator(problem, scheduler)
        fn = dask_evaluator
    config = _jsonable(
        {
            "optimizer": "ga",
            "controller": controller,
            "seed": int(seed),
            "settings": {
                k: v for k, v in dataclasses.asdict(settings).items() if k != "generations"
            },
            "bounds": bounds.to_dict(),
            "problem": dict(description) if description is not None else None,
            "version": hp.__version__,
        }
    )
    run_path = Path(run_dir) if run_dir is not None else None
    try:
        return _run_ga(
            fn,
            problem,
            controller,
            bounds,
            settings,
            int(seed),
            config,
            run_path,
            resume,
            overwrite,
            progress,
        )
    finally:
        if dask_evaluator is not None:
            dask_evaluator.close()


def _run_ga(
    fn, problem, controller, bounds, settings, seed, config, run_path, resume, overwrite, progress
) -> TuningResult:
    rng = random.Random(seed)
    stats = _statistics()

    def checkpoint(gen: int) -> None:
        if run_path is None:
            return
        _write_json(
            run_path / CHECKPOINT_NAME,
            {
                "format": _CHECKPOINT_FORMAT,
                "config": config,
                "generation": gen,
                "population": _population_to_json(pop),
                "hall_of_fame": _hof_to_json(hof),
                "logbook": [dict(rec) for rec in logbook],
                "rng_state": _rng_state_to_json(rng.getstate()),
                "evaluations": evaluations,
                "wall_time": prior_time + (time.perf_counter() - t0),
            },
        )

    # Start afresh, or restore the state saved at the end of the last completed generation
    t0 = time.perf_counter()
    if resume:
        if run_path is None:
            raise ValueError("resume: needs run_dir")
        saved = load_checkpoint(run_path)
        _compare_config(saved["config"], config)
        gen_done = int(saved["generation"])
        if gen_done > settings.generations:
            raise ValueError(
                f"generations: the checkpoint is already at generation {gen_done}, "
                f"beyond the {settings.generations} asked for"
            )
        pop = _population_from_json(saved["population"])
        hof = _hof_from_json(saved["hall_of_fame"], settings.hall_of_fame)
        logbook = _logbook_from_records(saved["logbook"])
        rng.setstate(_rng_state_from_json(saved["rng_state"]))
        evaluations = int(saved["evaluations"])
        prior_time = float(saved["wall_time"])
    else:
        if run_path is not None:
            run_path.mkdir(parents=True, exist_ok=True)
            if (run_path / CHECKPOINT_NAME).exists() and not overwrite:
                raise FileExistsError(
                    f"run_dir: {run_path} already holds a checkpoint; resume it "
                    f"(resume=True) or pass overwrite=True"
                )
        pop = [_random_individual(bounds, rng) for _ in range(settings.population)]
        hof = tools.HallOfFame(settings.hall_of_fame)
        logbook = _new_logbook()
        evaluations = 0
        prior_time = 0.0
        gen_done = -1
        checkpoint(-1)

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(
            total=settings.generations + 1,
            initial=max(gen_done + 1, 0),
            unit="gen",
            desc=f"GA {controller}",
            file=sys.stderr,
            dynamic_ncols=True,
        )
    session_evals, session_t0 = 0, time.perf_counter()

    def advance(gen: int, nevals: int) -> None:
        nonlocal evaluations, session_evals
        evaluations += nevals
        session_evals += nevals
        hof.update(pop)
        record = stats.compile(pop)
        logbook.record(
            gen=gen, nevals=nevals, evaluations=evaluations, best=hof[0].fitness.values[0], **record
        )
        checkpoint(gen)
        if bar is not None:
            rate = session_evals / max(time.perf_counter() - session_t0, 1e-9)
            bar.set_postfix(best=f"{hof[0].fitness.values[0]:.5g}", evals_s=f"{rate:.0f}")
            bar.update(1)

    try:
        # Generation 0: evaluate the initial population (unless restored evaluated)
        if gen_done < 0:
            nevals = _evaluate_invalid(fn, pop)
            gen_done = 0
            advance(0, nevals)
        # Generations: select, vary, evaluate the changed, keep the best ever
        for gen in range(gen_done + 1, settings.generations + 1):
            selected = select_tournament(pop, len(pop), settings.tournament_size, rng)
            offspring = vary(selected, bounds, settings.crossover_rate, settings.mutation_rate, rng)
            nevals = _evaluate_invalid(fn, offspring)
            pop[:] = offspring
            gen_done = gen
            advance(gen, nevals)
    except KeyboardInterrupt as exc:
        if bar is not None:
            bar.close()
        saved_gen = gen_done if run_path is not None else None
        where = (
            f"checkpoint of generation {saved_gen} in {run_path}; resume with resume=True"
            if run_path is not None
            else "no run_dir, nothing saved"
        )
        raise TuningInterrupted(f"tuning interrupted: {where}", run_path, saved_gen) from exc
    if bar is not None:
        bar.close()

    wall_time = prior_time + (time.perf_counter() - t0)
    best = hof[0]
    result = TuningResult(
        controller=controller,
        gene_names=bounds.names,
        best_genes=np.array(best, dtype=float),
        best_cost=float(best.fitness.values[0]),
        logbook=logbook,
        hall_of_fame=[(np.array(ind, dtype=float), float(ind.fitness.values[0])) for ind in hof],
        evaluations=evaluations,
        wall_time=wall_time,
        seed=seed,
        optimizer="ga",
        generations=gen_done,
        population=np.array(pop, dtype=float),
        population_costs=np.array([ind.fitness.values[0] for ind in pop], dtype=float),
        config=config,
        extra=_pilot_extra(problem, np.array(best, dtype=float)),
    )
    if run_path is not None:
        result.save(run_path)
    return result


# --------------------------------------------------------------------------------------------
# CMA-ES (beyond the paper)
# --------------------------------------------------------------------------------------------

_CMA_PENALTY = 1e10
"""Cost given to CMA-ES for a failed run (it ranks; costs of real runs are O(1) m/s)."""


class _Coordinates:
    """Map CMA-ES's normalised x in [0, 1]^G to genes and back.

    Gains and thresholds (kv, kp, delta1, delta2: positive, spanning decades) are
    log-scaled, gene = lo (hi/lo)^x; the exponents alpha1, alpha2 are linear,
    gene = lo + x (hi - lo). ``scale="linear"`` makes every gene linear.
    """

    def __init__(self, bounds: GeneBounds, scale: str):
        if scale not in ("log", "linear"):
            raise ValueError(f"scale: expected 'log' or 'linear', got {scale!r}")
        self.lo, self.hi = np.array(bounds.lower), np.array(bounds.upper)
        kinds = [_gene_kind(n) for n in bounds.names]
        self.log = np.array([scale == "log" and k not in STABILITY_INTERVALS for k in kinds])

    def genes(self, x: np.ndarray) -> np.ndarray:
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        ratio = np.where(self.log, self.hi / self.lo, 1.0)
        g = np.where(self.log, self.lo * ratio**x, self.lo + x * (self.hi - self.lo))
        return np.clip(g, self.lo, self.hi)


def tune_cmaes(
    evaluate: TuningProblem | Callable[[np.ndarray], np.ndarray],
    controller: str | None = None,
    *,
    bounds: Any = None,
    evaluations: int = 10000,
    population: int | None = None,
    sigma0: float = 0.3,
    scale: str = "log",
    seed: int = 1,
    run_dir: str | os.PathLike | None = None,
    progress: bool = True,
    scheduler: Any = None,
    description: Mapping[str, Any] | None = None,
) -> TuningResult:
    """Tune the same genes with CMA-ES (the ``cma`` package) on the same cost and bounds.

    CMA-ES works in normalised coordinates x in [0, 1]^G (cma's bound handling keeps x
    there): kv, kp, delta1, delta2 are log-scaled between their bounds and alpha1, alpha2
    linear (``scale="linear"``: all linear), so one step size fits genes spanning decades.
    It starts at x = 0.5 (the geometric middle of the gain bounds) with step ``sigma0``.
    Each CMA-ES generation is one batch evaluation; failed runs get the cost 1e10.
    It stops at ``evaluations`` (the last generation may overshoot by less than one
    population) or on cma's own termination criteria (reported in ``extra["stop"]``).

    Parameters
    ----------
    evaluate, controller, bounds, scheduler, description
        As in :func:`tune`.
    evaluations : int
        Budget of cost evaluations (Table I's GA spends about 10,000).
    population : int, optional
        CMA-ES population per generation; default cma's 4 + 3 ln G.
    sigma0 : float
        Initial step size in normalised coordinates.
    scale : {"log", "linear"}
    seed : int
        Seeds the private numpy Generator that all of cma's samples come from.
    run_dir : path, optional
        Writes best.json and logbook.csv at the end (no checkpoints).
    progress : bool
        tqdm bar over evaluations.

    Returns
    -------
    TuningResult
        ``optimizer = "cmaes"``; the logbook has a "sigma" column.
    """
    import cma

    fn, problem, controller, bounds, description = _resolve(
        evaluate, controller, bounds, description
    )
    dask_evaluator = None
    if scheduler is not None:
        if problem is None:
            raise ValueError("scheduler: Dask evaluation needs a TuningProblem")
        fn = dask_evaluator = DaskEvaluator(problem, scheduler)
    coords = _Coordinates(bounds, scale)
    gen_rng = np.random.default_rng(seed)
    opts = {
        "bounds": [0.0, 1.0],
        "maxfevals": int(evaluations),
        "seed": math.nan,  # no global seeding: samples come from gen_rng
        "randn": lambda *shape: gen_rng.standard_normal(shape),
        "verbose": -9,
    }
    if population is not None:
        opts["popsize"] = int(population)
    config = _jsonable(
        {
            "optimizer": "cmaes",
            "controller": controller,
            "seed": int(seed),
            "settings": {
                "evaluations": int(evaluations),
                "population": population,
                "sigma0": float(sigma0),
                "scale": scale,
            },
            "bounds": bounds.to_dict(),
            "problem": dict(description) if description is not None else None,
            "version": hp.__version__,
        }
    )
    t0 = time.perf_counter()
    es = cma.CMAEvolutionStrategy(np.full(bounds.size, 0.5), float(sigma0), opts)
    stats = _statistics()
    hof = tools.HallOfFame(10)
    logbook = _new_logbook(("sigma",))
    n_evals, gen = 0, 0
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(
            total=int(evaluations),
            unit="eval",
            desc=f"CMA-ES {controller}",
            file=sys.stderr,
            dynamic_ncols=True,
        )
    try:
        while not es.stop():
            xs = es.ask()
            genes = coords.genes(np.array(xs))
            pop = [Individual(g) for g in genes]
            nevals = _evaluate_invalid(fn, pop)
            costs = np.array([ind.fitness.values[0] for ind in pop])
            es.tell(xs, np.where(np.isfinite(costs), costs, _CMA_PENALTY).tolist())
            n_evals += nevals
            hof.update(pop)
            logbook.record(
                gen=gen,
                nevals=nevals,
                evaluations=n_evals,
                best=hof[0].fitness.values[0],
                sigma=float(es.sigma),
                **stats.compile(pop),
            )
            gen += 1
            if bar is not None:
                bar.set_postfix(best=f"{hof[0].fitness.values[0]:.5g}")
                bar.update(nevals)
    finally:
        if bar is not None:
            bar.close()
        if dask_evaluator is not None:
            dask_evaluator.close()
    best = hof[0]
    result = TuningResult(
        controller=controller,
        gene_names=bounds.names,
        best_genes=np.array(best, dtype=float),
        best_cost=float(best.fitness.values[0]),
        logbook=logbook,
        hall_of_fame=[(np.array(ind, dtype=float), float(ind.fitness.values[0])) for ind in hof],
        evaluations=n_evals,
        wall_time=time.perf_counter() - t0,
        seed=int(seed),
        optimizer="cmaes",
        generations=gen,
        population=genes,
        population_costs=costs,
        config=config,
        extra={
            "stop": {k: _jsonable(v) for k, v in es.stop().items()},
            **_pilot_extra(problem, np.array(best, dtype=float)),
        },
    )
    if run_dir is not None:
        result.save(run_dir)
    return result


# --------------------------------------------------------------------------------------------
# Comparing optimisers: best cost against evaluations
# --------------------------------------------------------------------------------------------


def convergence(result: TuningResult) -> tuple[np.ndarray, np.ndarray]:
    """(evaluations, best cost so far) after each generation of a run, from its logbook."""
    return (
        np.array(result.logbook.select("evaluations"), dtype=float),
        np.array(result.logbook.select("best"), dtype=float),
    )


def comparison_table(
    results: Mapping[str, TuningResult], evaluations: Sequence[int] | None = None
) -> list[dict[str, float]]:
    """Best cost reached within given numbers of evaluations, one column per optimiser.

    Parameters
    ----------
    results : mapping name -> TuningResult
        E.g. ``{"GA": tune(...), "CMA-ES": tune_cmaes(...)}``.
    evaluations : sequence of int, optional
        Budgets (rows); default 100, 200, 500, 1000, ... up to the largest run.

    Returns
    -------
    list of dict
        Rows ``{"evaluations": E, name: best cost within E evaluations (nan if the run had
        not finished a generation by then)}``. Resolution: one generation.
    """
    curves = {name: convergence(r) for name, r in results.items()}
    if evaluations is None:
        top = max((c[0][-1] for c in curves.values() if len(c[0])), default=0)
        evaluations = []
        for k in range(30):  # 100, 200, 500, 1000, 2000, 5000, ...
            e = (1, 2, 5)[k % 3] * 10 ** (2 + k // 3)
            if e > top:
                break
            evaluations.append(e)
        if not evaluations or evaluations[-1] < top:
            evaluations.append(int(top))
    rows = []
    for budget in evaluations:
        row: dict[str, float] = {"evaluations": int(budget)}
        for name, (evals, best) in curves.items():
            mask = evals <= budget
            row[name] = float(best[mask].min()) if mask.any() else math.nan
        rows.append(row)
    return rows


def format_comparison(rows: Sequence[Mapping[str, float]]) -> str:
    """A Markdown table of :func:`comparison_table`'s rows."""
    if not rows:
        return ""
    names = [k for k in rows[0] if k != "evaluations"]
    lines = [
        "| evaluations | " + " | ".join(names) + " |",
        "| ---: | " + " | ".join("---:" for _ in names) + " |",
    ]
    for row in rows:
        cells = ["" if math.isnan(row[n]) else f"{row[n]:.6g}" for n in names]
        lines.append(f"| {row['evaluations']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# The cost landscape
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass
class CostLandscape:
    """A 2-D slice of the cost over (k_p, k_v) of one axis, the other genes fixed.

    Attributes
    ----------
    axis : int
        0..5 (x, y, z, theta, phi, psi).
    kp : ndarray (n_kp,)
        k_p values [1/s^2] (columns).
    kv : ndarray (n_kv,)
        k_v values [1/s] (rows).
    cost : ndarray (n_kv, n_kp)
        cost[i, j] at (kv[i], kp[j]); inf where the run failed.
    base_genes : ndarray (G,)
    """

    axis: int
    kp: np.ndarray
    kv: np.ndarray
    cost: np.ndarray
    base_genes: np.ndarray

    def minimum(self) -> tuple[float, float, float]:
        """(kp, kv, cost) at the smallest cost of the grid."""
        i, j = np.unravel_index(np.argmin(self.cost), self.cost.shape)
        return float(self.kp[j]), float(self.kv[i]), float(self.cost[i, j])

    def near_minimum(self, tolerance: float = 0.01) -> float:
        """Fraction of the grid whose cost is within ``tolerance`` (relative) of the minimum:
        close to 1 means the cost leaves these gains nearly undetermined."""
        c_min = np.min(self.cost)
        return float(np.mean(self.cost <= c_min * (1.0 + tolerance)))


def cost_landscape(
    evaluate: TuningProblem | Callable[[np.ndarray], np.ndarray],
    base_genes: Sequence[float],
    axis: int = 2,
    kp: Sequence[float] | None = None,
    kv: Sequence[float] | None = None,
    *,
    n: int = 21,
    bounds: GeneBounds | None = None,
) -> CostLandscape:
    """Cost over a grid of (k_p, k_v) of one axis, every other gene at ``base_genes``.

    All grid points are evaluated in one batch call. For the plot, see the CLI/plots module.

    Parameters
    ----------
    evaluate : TuningProblem or callable genes (N, G) -> costs (N,)
    base_genes : array (G,)
        The other genes (gene order); G = 12 (CTC) or 16 (NCT).
    axis : int
        0..5: x, y, z, theta, phi, psi (the genes kv<axis+1>, kp<axis+1>).
    kp, kv : arrays, optional
        Grid values; default ``n`` log-spaced values over the bounds (the problem's, or
        ``bounds``, or :data:`DEFAULT_BOUNDS`).
    n : int
        Grid size per direction when kp/kv are not given.
    bounds : GeneBounds, optional

    Returns
    -------
    CostLandscape

    Notes
    -----
    What the slice shows for Eq. 39. Path 1 starts at rest while z_d' = 0.1 pi m/s, so the
    z axis starts with a velocity error v0 = 0.314 m/s; with the model equal to the plant the
    closed loop is e'' + kv e' + kp e = 0 (Eq. 28). Then int |e''| dt >= |e'(end) - e'(0)|
    = v0, with near-equality for any heavily damped response; and since e(t) = (v0 / w)
    f(w t; zeta) with w = sqrt(kp) and zeta = kv / (2 sqrt(kp)), F = v0 int |f''| depends on
    zeta alone, not on the bandwidth w. Measured (CTC, path 1, z axis, the other genes at
    Table III's): along zeta = 1, F stays within 0.384..0.420 m/s while kv goes from 10 to
    250 (kp from 25 to 15625) and the RMS error falls from 6.95 mm to 0.05 mm; F falls with
    zeta (0.56 at zeta = 0.5, 0.41 at 1, 0.35 at 2), and its minimum over kv in [10, 250],
    kp in [50, 1e4] is the corner kv = 250, kp = 50 (F = 0.302). So Eq. 39 fixes the damping
    and leaves the gains' scale nearly undetermined (what the GA returns is then set by the
    bounds and by discretisation): the composite cost (:func:`composite_cost`) fixes it.
    :meth:`CostLandscape.near_minimum` measures the flatness.
    """
    base = np.asarray(base_genes, dtype=float).reshape(-1)
    if not 0 <= int(axis) <= 5:
        raise ValueError(f"axis: expected 0..5, got {axis}")
    axis = int(axis)
    if bounds is None:
        if isinstance(evaluate, TuningProblem):
            bounds = evaluate.bounds
        else:
            bounds = gene_bounds("ctc" if len(base) == 12 else "nct")
    fn = evaluate.evaluate if isinstance(evaluate, TuningProblem) else evaluate
    i_kv, i_kp = 2 * axis, 2 * axis + 1
    if kp is None:
        kp = np.geomspace(bounds.lower[i_kp], bounds.upper[i_kp], n)
    if kv is None:
        kv = np.geomspace(bounds.lower[i_kv], bounds.upper[i_kv], n)
    kp, kv = np.asarray(kp, dtype=float), np.asarray(kv, dtype=float)
    grid_kv, grid_kp = np.meshgrid(kv, kp, indexing="ij")
    genes = np.tile(base, (grid_kv.size, 1))
    genes[:, i_kv] = grid_kv.ravel()
    genes[:, i_kp] = grid_kp.ravel()
    cost = np.asarray(fn(genes), dtype=float).reshape(grid_kv.shape)
    return CostLandscape(axis, kp, kv, np.where(np.isfinite(cost), cost, np.inf), base)


# --------------------------------------------------------------------------------------------
# Pilot in the loop: delay margins of tuned gains
# --------------------------------------------------------------------------------------------


def linearized_gains(genes: Sequence[float], controller: str) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis linear gains (kp (6,) [1/s^2], kv (6,) [1/s]) of a gene vector.

    CTC: the genes themselves. NCT: its gains near zero error (|e| <= delta1,
    |e'| <= delta2, Eqs. 30-31), where it is linear: kp delta1^(alpha1 - 1) and
    kv delta2^(alpha2 - 1); that is the regime a stability margin is about.
    """
    controller = _check_controller(controller)
    g = np.asarray(genes, dtype=float).reshape(-1)
    if len(g) != len(gene_names(controller)):
        raise ValueError(f"genes: {controller} has {len(gene_names(controller))}, got {len(g)}")
    kv, kp = g[0:12:2].copy(), g[1:12:2].copy()
    if controller == "nct":
        alpha1, alpha2, delta1, delta2 = g[12:16]
        kp *= delta1 ** (alpha1 - 1.0)
        kv *= delta2 ** (alpha2 - 1.0)
    return kp, kv


def delay_margins(genes: Sequence[float], controller: str, pilot: Any) -> Any:
    """Stability margins of tuned gains with a pilot, by :func:`hexapilot.delay_margin`.

    The loop is e'' + H_e(s) (kv e' + kp e) = 0 per axis with the gains of
    :func:`linearized_gains`.

    Returns
    -------
    hexapilot.DelayMargin
        Per axis: crossover, phase margin, ``delay_margin`` (extra delay tolerated on top of
        the pilot's T [s]; negative: unstable), ``stable``.

    Raises
    ------
    NotImplementedError
        If this build of hexapilot has no delay_margin.
    """
    if not hasattr(hp, "delay_margin"):
        raise NotImplementedError("hexapilot.delay_margin is not available in this build")
    kp, kv = linearized_gains(genes, controller)
    return hp.delay_margin(kp, kv, _make_pilot(pilot))
