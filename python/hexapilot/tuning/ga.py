"""The paper's genetic algorithm (Section 4.2, Table I) with DEAP, checkpointed every generation.

Reading of Table I (docs/mechanism.md): tournament selection of size 3; the selected
individuals are cloned and paired in order, each pair mated with probability 0.75 by
arithmetic crossover (each child gene w x1 + (1 - w) x2, w ~ U[0, 1] drawn per gene, exactly
DEAP's ``cxBlend`` with alpha = 0); then every gene of every child is redrawn uniformly within
its bounds with probability 0.02. No elitism (Table I has none); the hall of fame keeps the
best individuals ever seen and the best of them is the result. Only individuals whose genes
changed are evaluated again.

Every random draw comes from one private :class:`random.Random` seeded with ``seed`` (the
operators are DEAP's, rewritten to take that generator), so global random state and the
number of threads do not matter; an interrupted run resumed from its checkpoint ends exactly
where the uninterrupted run does.
"""

from __future__ import annotations

import dataclasses
import os
import random
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from deap import tools

from hexapilot.genes import GeneBounds
from hexapilot.paper import TABLE_I
from hexapilot.tuning.checkpoint import (
    CHECKPOINT_NAME,
    compare_config,
    load_checkpoint,
    restore_state,
    save_checkpoint,
    validate_checkpoint,
)
from hexapilot.tuning.driver import Individual, Session, evaluate_invalid, statistics
from hexapilot.tuning.problem import Problem
from hexapilot.tuning.results import (
    TuningInterrupted,
    TuningResult,
    logbook_from_records,
    new_logbook,
)
from hexapilot.tuning.settings import GASettings

__all__ = [
    "crossover_arithmetic",
    "mutate_uniform",
    "random_individual",
    "select_tournament",
    "tune",
    "vary",
]


def random_individual(bounds: GeneBounds, rng: random.Random) -> Individual:
    """An individual drawn uniformly within the bounds, from ``rng``.

    Parameters
    ----------
    bounds : GeneBounds
        The gene bounds.
    rng : random.Random
        The GA's generator.
    """
    return Individual(rng.uniform(lo, hi) for lo, hi in zip(bounds.lower, bounds.upper))


def select_tournament(
    individuals: Sequence[Individual], k: int, tournament_size: int, rng: random.Random
) -> list[Individual]:
    """Tournament selection: ``k`` times, the best of ``tournament_size`` drawn with replacement.

    The same draws as :func:`deap.tools.selTournament`, from ``rng``. Returns references.

    Parameters
    ----------
    individuals : sequence of Individual
        The evaluated population.
    k : int
        How many to select.
    tournament_size : int
        Aspirants per tournament.
    rng : random.Random
        The GA's generator.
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

    Parameters
    ----------
    ind1, ind2 : Individual
        The parents, changed in place into the children.
    rng : random.Random
        The GA's generator.
    bounds : GeneBounds, optional
        Clip the children to these.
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

    Parameters
    ----------
    ind : Individual
        Changed in place.
    bounds : GeneBounds
        The gene bounds.
    probability : float
        Per gene (Table I's mutation rate, 0.02).
    rng : random.Random
        The GA's generator.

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

    Parameters
    ----------
    selected : sequence of Individual
        The selected parents (cloned, not changed).
    bounds : GeneBounds
        The gene bounds.
    crossover_rate, mutation_rate : float
        Per pair and per gene (Table I: 0.75 and 0.02).
    rng : random.Random
        The GA's generator.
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


def tune(
    evaluate: Problem | Callable[[np.ndarray], np.ndarray],
    controller: str | None = None,
    *,
    bounds: Any = None,
    population: int = TABLE_I["population"],
    generations: int = TABLE_I["generations"],
    crossover_rate: float = TABLE_I["crossover_rate"],
    mutation_rate: float = TABLE_I["mutation_rate"],
    tournament_size: int = TABLE_I["tournament_size"],
    hall_of_fame: int = 10,
    seed: int = 1,
    run_dir: str | os.PathLike | None = None,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
    scheduler: Any = None,
    description: Mapping[str, Any] | None = None,
    on_start: Callable[[], None] | None = None,
) -> TuningResult:
    """Tune a controller's genes with the paper's genetic algorithm (Table I).

    Generation 0 is ``population`` individuals drawn uniformly within the bounds; each of
    the ``generations`` that follow is tournament selection, arithmetic crossover of pairs
    and uniform mutation of every child (module docstring), then one batch evaluation of
    the individuals whose genes changed. The hall of fame keeps the best ever.

    Parameters
    ----------
    evaluate : Problem or callable
        A tuning problem (:class:`~hexapilot.tuning.problem.Problem`: its ``evaluate`` is the
        fitness, its bounds the bounds, its label the result's ``controller``; a
        :class:`~hexapilot.tuning.TuningProblem`, or a
        :class:`~hexapilot.tuning.cueing.CueingProblem` whose label is "cueing"), a
        :class:`DaskEvaluator` of one, or any callable
        mapping genes (N, G) to costs (N,) (non-finite = failed = inf). It is called once per
        generation.
    controller : {"ctc", "nct"}, optional
        Needed with a plain callable (unless ``bounds`` is a GeneBounds).
    bounds : GeneBounds, mapping or array (G, 2), optional
        Overrides of the gene bounds (:func:`~hexapilot.genes.gene_bounds`); default the
        problem's or :data:`~hexapilot.genes.DEFAULT_BOUNDS`.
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
        Continue the run checkpointed in ``run_dir``. The checkpoint is validated
        (:func:`~hexapilot.tuning.checkpoint.load_checkpoint`) and every setting, the bounds,
        seed, controller, problem description and hexapilot version must equal the
        checkpoint's (ValueError naming the field), except ``generations``, which may grow
        to extend a finished run. The result equals the uninterrupted run's.
    overwrite : bool
        Allow starting afresh in a ``run_dir`` that already holds a checkpoint.
    progress : bool
        Show a tqdm bar with generation, best cost and evaluations per second.
    scheduler : str or distributed.Client, optional
        With a problem: evaluate on this Dask cluster (:class:`DaskEvaluator`).
    description : mapping, optional
        Describes a plain callable's problem in the records (a problem describes
        itself).
    on_start : callable, optional
        Called once every check has passed and before anything is written (the CLI marks
        its run folder "running" then): a refused run changes nothing.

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
    recorded = {k: v for k, v in dataclasses.asdict(settings).items() if k != "generations"}
    run_path = Path(run_dir) if run_dir is not None else None
    with Session(
        "ga", evaluate, controller, bounds, scheduler, description, seed, recorded
    ) as session:
        state = _initial_state(session, settings, run_path, resume, overwrite)
        if on_start is not None:
            on_start()
        return _run_ga(session, settings, state, run_path, progress)


def _initial_state(
    session: Session, settings: GASettings, run_path: Path | None, resume: bool, overwrite: bool
) -> dict[str, Any]:
    """The GA's state to start from: restored from the checkpoint (validated first) or
    fresh. Nothing is written here."""
    rng = random.Random(session.seed)
    if resume:
        if run_path is None:
            raise ValueError("resume: needs run_dir")
        saved = load_checkpoint(run_path)
        compare_config(saved["config"], session.config)
        validate_checkpoint(
            saved,
            settings.population,
            settings.hall_of_fame,
            session.bounds,
            run_path / CHECKPOINT_NAME,
        )
        gen_done = int(saved["generation"])
        if gen_done > settings.generations:
            raise ValueError(
                f"generations: the checkpoint is already at generation {gen_done}, "
                f"beyond the {settings.generations} asked for"
            )
        pop, hof, rng_state = restore_state(saved, settings.hall_of_fame)
        rng.setstate(rng_state)
        return dict(
            rng=rng,
            pop=pop,
            hof=hof,
            logbook=logbook_from_records(saved["logbook"]),
            evaluations=int(saved["evaluations"]),
            prior_time=float(saved["wall_time"]),
            gen_done=gen_done,
            fresh=False,
        )
    if run_path is not None and (run_path / CHECKPOINT_NAME).exists() and not overwrite:
        raise FileExistsError(
            f"run_dir: {run_path} already holds a checkpoint; resume it "
            f"(resume=True) or pass overwrite=True"
        )
    pop = [random_individual(session.bounds, rng) for _ in range(settings.population)]
    return dict(
        rng=rng,
        pop=pop,
        hof=tools.HallOfFame(settings.hall_of_fame),
        logbook=new_logbook(),
        evaluations=0,
        prior_time=0.0,
        gen_done=-1,
        fresh=True,
    )


def _run_ga(
    session: Session,
    settings: GASettings,
    state: dict[str, Any],
    run_path: Path | None,
    progress: bool,
) -> TuningResult:
    """Generations from the state's on, checkpointed after each; the result at the end."""
    pop, hof, logbook, rng = state["pop"], state["hof"], state["logbook"], state["rng"]
    stats, t0 = statistics(), time.perf_counter()

    def checkpoint(gen: int) -> None:
        if run_path is not None:
            save_checkpoint(
                run_path,
                dict(
                    config=session.config,
                    generation=gen,
                    population=pop,
                    hall_of_fame=hof,
                    logbook=logbook,
                    rng_state=rng.getstate(),
                    evaluations=state["evaluations"],
                    wall_time=state["prior_time"] + (time.perf_counter() - t0),
                ),
            )

    if state["fresh"]:
        if run_path is not None:
            run_path.mkdir(parents=True, exist_ok=True)
        checkpoint(-1)
    bar = session.progress(
        progress, settings.generations + 1, "gen", initial=max(state["gen_done"] + 1, 0)
    )
    session_evals, session_t0 = 0, time.perf_counter()

    def advance(gen: int, nevals: int) -> None:
        nonlocal session_evals
        state["evaluations"] += nevals
        session_evals += nevals
        hof.update(pop)
        logbook.record(
            gen=gen,
            nevals=nevals,
            evaluations=state["evaluations"],
            best=hof[0].fitness.values[0],
            **stats.compile(pop),
        )
        state["gen_done"] = gen
        checkpoint(gen)
        if bar is not None:
            rate = session_evals / max(time.perf_counter() - session_t0, 1e-9)
            bar.set_postfix(best=f"{hof[0].fitness.values[0]:.5g}", evals_s=f"{rate:.0f}")
            bar.update(1)

    try:
        # Generation 0: evaluate the initial population (unless restored evaluated)
        if state["gen_done"] < 0:
            advance(0, evaluate_invalid(session.fn, pop))
        # Generations: select, vary, evaluate the changed, keep the best ever
        for gen in range(state["gen_done"] + 1, settings.generations + 1):
            selected = select_tournament(pop, len(pop), settings.tournament_size, rng)
            offspring = vary(
                selected, session.bounds, settings.crossover_rate, settings.mutation_rate, rng
            )
            nevals = evaluate_invalid(session.fn, offspring)
            pop[:] = offspring
            advance(gen, nevals)
    except KeyboardInterrupt as exc:
        saved_gen = state["gen_done"] if run_path is not None else None
        where = (
            f"checkpoint of generation {saved_gen} in {run_path}; resume with resume=True"
            if run_path is not None
            else "no run_dir, nothing saved"
        )
        raise TuningInterrupted(f"tuning interrupted: {where}", run_path, saved_gen) from exc
    finally:
        if bar is not None:
            bar.close()
    result = session.result(
        hof,
        logbook,
        state["evaluations"],
        state["prior_time"] + (time.perf_counter() - t0),
        state["gen_done"],
        np.array(pop, dtype=float),
        np.array([ind.fitness.values[0] for ind in pop], dtype=float),
    )
    if run_path is not None:
        result.save(run_path)
    return result
