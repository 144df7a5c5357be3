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

from hexapilot.genes import GeneBounds, check_controller, gene_bounds
from hexapilot.io import jsonable, version
from hexapilot.tuning.distributed import DaskEvaluator
from hexapilot.tuning.problem import Problem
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
    """(callable, problem or None, label, GeneBounds, description) from tune's inputs: a
    :class:`~hexapilot.tuning.problem.Problem` (or an evaluator of one, such as a
    DaskEvaluator), or a plain callable with its controller."""
    problem = evaluate if isinstance(evaluate, Problem) else getattr(evaluate, "problem", None)
    if problem is not None and not isinstance(problem, Problem):
        problem = None
    if problem is not None:
        if controller is not None and str(controller).lower() != problem.label:
            raise ValueError(f"controller: the problem tunes {problem.label!r}, not {controller!r}")
        bounds = problem.bounds if bounds is None else problem.resolve_bounds(bounds)
        if description is None:
            description = problem.describe()
        fn = problem.evaluate if evaluate is problem else evaluate
        return fn, problem, problem.label, bounds, description
    if controller is None:
        if isinstance(bounds, GeneBounds) and bounds.controller is not None:
            controller = bounds.controller
        else:
            raise ValueError("controller: needed when evaluate is a plain callable")
    controller = check_controller(controller)
    if not callable(evaluate):
        raise TypeError("evaluate: expected a tuning problem or a callable genes -> costs")
    return evaluate, None, controller, gene_bounds(controller, bounds), description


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
                    "scheduler: Dask evaluation needs a tuning problem, not a callable"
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
                "version": version(),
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
            extra={
                **dict(extra or {}),
                **(self.problem.result_extra(best) if self.problem is not None else {}),
            },
        )
