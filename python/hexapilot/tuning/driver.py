"""What the GA and CMA-ES share: individuals, statistics, one batch evaluation, and the
scaffold of a tuning run (:class:`Session`: inputs resolved to a callable and bounds, the
Dask evaluator, the run's configuration, the progress bar, the :class:`TuningResult`).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from deap import base, tools

import hexapilot as hp
from hexapilot.analysis import delay_margin, linearized_gains
from hexapilot.genes import GeneBounds, check_controller, gene_bounds
from hexapilot.io import jsonable
from hexapilot.tuning.controller import TuningProblem, pilot_params
from hexapilot.tuning.cueing import CueingProblem
from hexapilot.tuning.distributed import DaskEvaluator
from hexapilot.tuning.results import TuningResult

__all__ = ["FitnessMin", "Individual", "Session", "evaluate_invalid", "statistics"]


class FitnessMin(base.Fitness):
    """DEAP fitness of one cost to minimise (a failed run has cost inf)."""

    weights = (-1.0,)


class Individual(list):
    """One chromosome: a list of G floats (genes in gene order) with a DEAP fitness.

    Parameters
    ----------
    genes : iterable of float
        The genes, in gene order.
    """

    def __init__(self, genes=()) -> None:
        super().__init__(float(g) for g in genes)
        self.fitness = FitnessMin()

    def clone(self) -> Individual:
        """A copy with the same genes and fitness."""
        other = Individual(self)
        if self.fitness.valid:
            other.fitness.values = self.fitness.values
        return other


def _finite(values: Sequence[float]) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    return v[np.isfinite(v)]


def _stat(fn: Callable[[np.ndarray], float]) -> Callable[[Sequence[float]], float]:
    def compute(values):
        v = _finite(values)
        return float(fn(v)) if len(v) else math.nan

    return compute


def statistics() -> tools.Statistics:
    """DEAP statistics of a population's costs: failed (inf) count, min/mean/max/std of the
    finite ones (the logbook's columns)."""
    stats = tools.Statistics(key=lambda ind: ind.fitness.values[0])
    stats.register("n_failed", lambda v: int(np.sum(~np.isfinite(np.asarray(v, dtype=float)))))
    stats.register("min", _stat(np.min))
    stats.register("mean", _stat(np.mean))
    stats.register("max", _stat(np.max))
    stats.register("std", _stat(np.std))
    return stats


def evaluate_invalid(evaluate: Callable, individuals: Sequence[Individual]) -> int:
    """Evaluate, in one batch call, the individuals whose fitness is invalid.

    Parameters
    ----------
    evaluate : callable genes (N, G) -> costs (N,)
        The cost; non-finite costs become inf (failed).
    individuals : sequence of Individual
        The population; only those without a valid fitness are evaluated.

    Returns
    -------
    int
        The number of evaluations.
    """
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


def _resolve(evaluate: Any, controller: str | None, bounds: Any, description: Any):
    """(callable, problem or None, controller, GeneBounds, description) from tune's inputs."""
    cueing = _cueing_problem(evaluate)
    if cueing is not None:
        return _resolve_cueing(evaluate, cueing, controller, bounds, description)
    problem = (
        evaluate if isinstance(evaluate, TuningProblem) else getattr(evaluate, "problem", None)
    )
    if problem is not None and not isinstance(problem, TuningProblem):
        problem = None
    if problem is not None:
        if controller is not None and check_controller(controller) != problem.controller:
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
        controller = check_controller(controller)
        bounds = gene_bounds(controller, bounds)
        fn = evaluate
        if not callable(fn):
            raise TypeError("evaluate: expected a TuningProblem or a callable genes -> costs")
    return fn, problem, controller, bounds, description


def _cueing_problem(evaluate: Any) -> CueingProblem | None:
    """The CueingProblem behind ``evaluate`` (itself or a DaskEvaluator's), or None."""
    if isinstance(evaluate, CueingProblem):
        return evaluate
    problem = getattr(evaluate, "problem", None)
    return problem if isinstance(problem, CueingProblem) else None


def _resolve_cueing(evaluate: Any, problem: CueingProblem, controller, bounds, description):
    """_resolve for a cueing problem: its label stands for the controller, its CueingBounds
    for the bounds (overrides are refused: they belong to the problem)."""
    if controller is not None and controller != problem.label:
        raise ValueError(
            f"controller: a cueing problem tunes {problem.label!r}, not {controller!r}"
        )
    if bounds is not None and bounds is not problem.bounds:
        raise ValueError("bounds: give a cueing problem's bounds to CueingProblem(bounds=...)")
    if description is None:
        description = problem.describe()
    fn = problem.evaluate if evaluate is problem else evaluate
    return fn, problem, problem.label, problem.bounds, description


def _pilot_extra(problem: Any, genes: np.ndarray) -> dict[str, Any]:
    if not isinstance(problem, TuningProblem) or problem.pilot is None:
        return {}
    extra: dict[str, Any] = {"pilot": pilot_params(problem.pilot)}
    try:
        margin = delay_margin(*linearized_gains(genes, problem.controller), problem.pilot)
    except ValueError as exc:  # e.g. a gain of 0: no margin to report
        extra["delay_margin"] = None
        extra["delay_margin_error"] = str(exc)
    else:
        extra["delay_margin"] = margin.as_dict()
    return extra


class Session:
    """The scaffold of one tuning run, shared by :func:`~hexapilot.tuning.tune` (GA) and
    :func:`~hexapilot.tuning.tune_cmaes`.

    Parameters
    ----------
    optimizer : {"ga", "cmaes"}
        Which optimiser runs.
    evaluate, controller, bounds, scheduler, description
        As in :func:`~hexapilot.tuning.tune`.
    seed : int
        The run's seed.
    settings : mapping
        The optimiser's settings, recorded in the configuration.

    Notes
    -----
    Use as a context manager: the Dask evaluator (if any) is closed on exit.
    """

    def __init__(
        self, optimizer, evaluate, controller, bounds, scheduler, description, seed, settings
    ) -> None:
        fn, problem, controller, bounds, description = _resolve(
            evaluate, controller, bounds, description
        )
        self.fn, self.problem, self.controller, self.bounds = fn, problem, controller, bounds
        self.optimizer, self.seed = optimizer, int(seed)
        self.dask: DaskEvaluator | None = None
        if scheduler is not None:
            if problem is None:
                raise ValueError(
                    "scheduler: Dask evaluation needs a TuningProblem or a CueingProblem"
                )
            self.fn = self.dask = DaskEvaluator(problem, scheduler)
        self.config = jsonable(
            {
                "optimizer": optimizer,
                "controller": controller,
                "seed": self.seed,
                "settings": dict(settings),
                "bounds": bounds.to_dict(),
                "problem": dict(description) if description is not None else None,
                "version": hp.__version__,
            }
        )
        self.t0 = time.perf_counter()

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.dask is not None:
            self.dask.close()

    def progress(self, show: bool, total: int, unit: str, initial: int = 0) -> Any:
        """A tqdm bar on stderr (or None when ``show`` is false).

        Parameters
        ----------
        show : bool
            Whether to show it.
        total, initial : int
            Its length and start.
        unit : str
            "gen" or "eval".
        """
        if not show:
            return None
        from tqdm.auto import tqdm

        label = {"ga": "GA", "cmaes": "CMA-ES"}[self.optimizer]
        return tqdm(
            total=total,
            initial=initial,
            unit=unit,
            desc=f"{label} {self.controller}",
            file=sys.stderr,
            dynamic_ncols=True,
        )

    def result(
        self,
        hof,
        logbook,
        evaluations: int,
        wall_time: float,
        generations: int,
        population: np.ndarray,
        costs: np.ndarray,
        extra: Mapping | None = None,
    ) -> TuningResult:
        """The :class:`TuningResult` of the run, best = the hall of fame's first.

        Parameters
        ----------
        hof : deap.tools.HallOfFame
            The best individuals ever seen.
        logbook : deap.tools.Logbook
            One record per generation.
        evaluations : int
            Cost evaluations of the whole run.
        wall_time : float
            Seconds, summed over resumed sessions.
        generations : int
            Generations completed.
        population, costs : ndarray (N, G), (N,)
            The final population and its costs.
        extra : mapping, optional
            Optimiser-specific results (the pilot's delay margins are added here).
        """
        best = np.array(hof[0], dtype=float)
        return TuningResult(
            controller=self.controller,
            gene_names=self.bounds.names,
            best_genes=best,
            best_cost=float(hof[0].fitness.values[0]),
            logbook=logbook,
            hall_of_fame=[(np.array(i, dtype=float), float(i.fitness.values[0])) for i in hof],
            evaluations=int(evaluations),
            wall_time=float(wall_time),
            seed=self.seed,
            optimizer=self.optimizer,
            generations=int(generations),
            population=np.asarray(population, dtype=float),
            population_costs=np.asarray(costs, dtype=float),
            config=self.config,
            extra={**dict(extra or {}), **_pilot_extra(self.problem, best)},
        )
