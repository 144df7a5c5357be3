"""CMA-ES (the ``cma`` package) on the same cost and bounds as the GA (beyond the paper)."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from deap import tools

from hexapilot.genes import STABILITY_INTERVALS, GeneBounds, gene_kind
from hexapilot.io import jsonable
from hexapilot.tuning.driver import Individual, Session, evaluate_invalid, statistics
from hexapilot.tuning.problem import Problem
from hexapilot.tuning.results import TuningResult, new_logbook

__all__ = ["tune_cmaes"]

_CMA_PENALTY = 1e10
"""Cost given to CMA-ES for a failed run (it ranks; costs of real runs are O(1) m/s)."""


class _Coordinates:
    """Map CMA-ES's normalised x in [0, 1]^G to genes and back.

    Gains and thresholds (kv, kp, delta1, delta2: positive, spanning decades) are
    log-scaled, gene = lo (hi/lo)^x; the exponents alpha1, alpha2 and every gene whose lower
    bound is 0 (a washout scale, the augmentations' rates and integral gains) are linear,
    gene = lo + x (hi - lo). ``scale="linear"`` makes every gene linear.
    """

    def __init__(self, bounds: GeneBounds, scale: str) -> None:
        if scale not in ("log", "linear"):
            raise ValueError(f"scale: expected 'log' or 'linear', got {scale!r}")
        self.lo, self.hi = np.array(bounds.lower), np.array(bounds.upper)
        kinds = [gene_kind(n) for n in bounds.names]
        self.log = np.array([scale == "log" and k not in STABILITY_INTERVALS for k in kinds])
        self.log &= self.lo > 0  # a bound at 0 (a washout scale) cannot be log-scaled

    def genes(self, x: np.ndarray) -> np.ndarray:
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        ratio = np.where(self.log, self.hi / np.where(self.log, self.lo, 1.0), 1.0)
        g = np.where(self.log, self.lo * ratio**x, self.lo + x * (self.hi - self.lo))
        return np.clip(g, self.lo, self.hi)


def tune_cmaes(
    evaluate: Problem | Callable[[np.ndarray], np.ndarray],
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
    on_start: Callable[[], None] | None = None,
) -> TuningResult:
    """Tune the same genes with CMA-ES (the ``cma`` package) on the same cost and bounds.

    CMA-ES works in normalised coordinates x in [0, 1]^G (cma's bound handling keeps x
    there): kv, kp, delta1, delta2 are log-scaled between their bounds and alpha1, alpha2
    (and genes with a lower bound of 0) linear (``scale="linear"``: all linear), so one step size fits genes spanning decades.
    It starts at x = 0.5 (the geometric middle of the gain bounds) with step ``sigma0``.
    Each CMA-ES generation is one batch evaluation; failed runs get the cost 1e10.
    It stops at ``evaluations`` (the last generation may overshoot by less than one
    population) or on cma's own termination criteria (reported in ``extra["stop"]``).

    Parameters
    ----------
    evaluate, controller, bounds, scheduler, description
        As in :func:`~hexapilot.tuning.tune`.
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
    on_start : callable, optional
        Called once every check has passed and before anything is written.

    Returns
    -------
    TuningResult
        ``optimizer = "cmaes"``; the logbook has a "sigma" column.
    """
    import cma

    recorded = {
        "evaluations": int(evaluations),
        "population": population,
        "sigma0": float(sigma0),
        "scale": scale,
    }
    with Session(
        "cmaes", evaluate, controller, bounds, scheduler, description, seed, recorded
    ) as session:
        coords = _Coordinates(session.bounds, scale)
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
        if on_start is not None:
            on_start()
        es = cma.CMAEvolutionStrategy(np.full(session.bounds.size, 0.5), float(sigma0), opts)
        result = _run_cmaes(session, es, coords, int(evaluations), progress)
    if run_dir is not None:
        result.save(run_dir)
    return result


def _run_cmaes(
    session: Session, es: Any, coords: _Coordinates, evaluations: int, progress: bool
) -> TuningResult:
    """Ask, evaluate in one batch, tell, until cma stops; the result at the end."""
    stats, hof, logbook = statistics(), tools.HallOfFame(10), new_logbook(("sigma",))
    n_evals, gen = 0, 0
    bar = session.progress(progress, evaluations, "eval")
    try:
        while not es.stop():
            xs = es.ask()
            genes = coords.genes(np.array(xs))
            pop = [Individual(g) for g in genes]
            nevals = evaluate_invalid(session.fn, pop)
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
    return session.result(
        hof,
        logbook,
        n_evals,
        time.perf_counter() - session.t0,
        gen,
        genes,
        costs,
        {"stop": {k: jsonable(v) for k, v in es.stop().items()}},
    )
