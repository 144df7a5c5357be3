"""A scenario's tuning as the CLI runs it: the problem of a scenario, the optimiser's call,
and the records added to the run folder (best.json with the run's metadata and, with a
pilot, the delay margins; logbook.csv with ``#`` metadata lines)."""

from __future__ import annotations

import dataclasses
import random
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hexapilot.io import RunFolder, make_meta, read_json, write_csv, write_json
from hexapilot.scenario import Scenario, read_trajectory_csv
from hexapilot.studies.runs import delay_margin_of, result_metrics, run_scenario, write_config
from hexapilot.tuning.cmaes import tune_cmaes
from hexapilot.tuning.controller import TuningProblem, mass_variants, pilot_params
from hexapilot.tuning.ga import tune
from hexapilot.tuning.results import TuningInterrupted, TuningResult

__all__ = [
    "TunedScenario",
    "describe_tuning",
    "finish_tuning",
    "make_problem",
    "run_tuning",
    "seed_everything",
    "stamp_tuning_folder",
    "tune_in_folder",
    "tune_scenario",
]


def make_problem(
    sc: Scenario,
    controller: str,
    *,
    threads: int | None = None,
    robust_masses: Sequence[float] | None = None,
    t_span: float | None = None,
) -> TuningProblem:
    """The :class:`TuningProblem` of scenario ``sc``.

    Its trajectory, plant and model, pilot (when ``tuning.pilot_aware`` or the pilot is
    enabled), bounds, cost and robust plants.

    Parameters
    ----------
    sc : Scenario
        The scenario.
    controller : str
        The controller to tune (:data:`hexapilot.genes.CONTROLLERS`).
    threads : int, optional
        Evaluation threads (None: all cores).
    robust_masses : sequence of float, optional
        Platform masses [kg] of robust tuning (default: the scenario's).
    t_span : float, optional
        Duration [s] (default: the scenario's).
    """
    plant = sc.make_plant()
    same = sc.model_same_as_plant or sc.plant_overrides == sc.model_overrides
    model = plant if same else sc.make_model()
    use_pilot = sc.tuning.pilot_aware or sc.pilot.enabled
    if sc.trajectory_file is not None:
        traj = read_trajectory_csv(sc.trajectory_file, sc.source)
    else:
        traj = sc.trajectory
    masses = list(robust_masses if robust_masses is not None else sc.tuning.robust_masses)
    plants = None
    if masses:
        plants = mass_variants(masses, plant)
        model = sc.make_model()
    return TuningProblem(
        controller=controller,
        trajectory=traj,
        path_centre=None if sc.trajectory_file is not None else sc.path_centre,
        plant=plant,
        model=model,
        t_span=sc.t_span if t_span is None else t_span,
        dt=sc.dt,
        pilot=sc.make_pilot(force=True) if use_pilot else None,
        start=sc.make_start(),
        hold=sc.hold,
        # the groups the scenario sets; the rest are the controller's own defaults
        # (genes.default_bounds: adaptive_ctc searches a narrower kv, kp box)
        bounds=sc.bounds_overrides(controller),
        # a cost the scenario names; else the default for one plant or several (default_cost)
        cost=sc.tuning.cost if "cost" in sc.to_dict().get("tuning", {}) else None,
        plants=plants,
        aggregate=sc.tuning.robust_aggregate,
        threads=threads,
        torque_limit=sc.torque_limit,
        error_bound=sc.error_bound,
    )


def run_tuning(
    problem: TuningProblem,
    sc: Scenario,
    run_dir: Path | None,
    *,
    seed: int,
    optimizer: str,
    population: int,
    generations: int,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
    scheduler: str | None = None,
    on_start: Callable[[], None] | None = None,
) -> TuningResult:
    """Run the GA (Table I settings from the scenario) or CMA-ES on ``problem``.

    CMA-ES gets a budget of population x (generations + 1) evaluations, the GA's.

    Parameters
    ----------
    problem : TuningProblem
        What to tune.
    sc : Scenario
        The scenario (its GA settings).
    run_dir : Path, optional
        The run folder (checkpoints, best.json, logbook.csv).
    seed : int
        The seed.
    optimizer : {"ga", "cmaes"}
        The optimiser.
    population, generations : int
        Sizes of the run.
    resume, overwrite, progress, scheduler, on_start
        As in :func:`hexapilot.tuning.tune`.
    """
    common = dict(seed=int(seed), progress=progress, scheduler=scheduler, on_start=on_start)
    if optimizer == "ga":
        return tune(
            problem,
            population=int(population),
            generations=int(generations),
            crossover_rate=sc.tuning.crossover_rate,
            mutation_rate=sc.tuning.mutation_rate,
            tournament_size=sc.tuning.tournament_size,
            hall_of_fame=sc.tuning.hall_of_fame,
            run_dir=run_dir,
            resume=resume,
            overwrite=overwrite,
            **common,
        )
    return tune_cmaes(
        problem,
        evaluations=int(population) * (int(generations) + 1),
        population=int(population),
        run_dir=run_dir,
        **common,
    )


def stamp_tuning_folder(
    folder: Path, result: TuningResult, problem: TuningProblem, meta: dict
) -> tuple[dict, list[dict]]:
    """Add the run's metadata to what :meth:`TuningResult.save` wrote in ``folder``.

    best.json gets a ``meta`` key (and with a pilot, its parameters and the delay margins
    per axis); logbook.csv is rewritten with ``#`` metadata lines.

    Parameters
    ----------
    folder : Path
        The run folder.
    result : TuningResult
        The run's result (already saved there).
    problem : TuningProblem or CueingProblem
        What was tuned.
    meta : dict
        The run's metadata.

    Returns
    -------
    (dict, list of dict)
        best.json's content and the logbook's rows.
    """
    folder = Path(folder)
    best = read_json(folder / "best.json")
    best["controller"] = result.controller
    if getattr(problem, "pilot", None) is not None:  # a CueingProblem has none
        best["pilot"] = pilot_params(problem.pilot)
        best["delay_margin"] = delay_margin_of(result.controller, result.best_genes, problem.pilot)
    write_json(folder / "best.json", best, meta)
    rows = [dict(r) for r in result.logbook]
    header = list(result.logbook.header or (rows[0].keys() if rows else []))
    write_csv(
        folder / "logbook.csv", header, [[r.get(k) for k in header] for r in rows], meta, fmt="{!r}"
    )
    return best, rows


def seed_everything(seed: int) -> None:
    """Seed Python's and numpy's global generators (DEAP draws from ``random``).

    Parameters
    ----------
    seed : int
        The seed.
    """
    random.seed(seed)
    np.random.seed(seed % (2**32))


def tune_in_folder(
    problem: Any,
    sc: Scenario,
    st: dict,
    run: RunFolder,
    *,
    resume: bool,
    how: dict,
    on_start: Callable[[], None],
    overwrite: bool = False,
    progress: bool = True,
    scheduler: str | None = None,
) -> TuningResult:
    """Run a scenario's tuning into its locked, in-place run folder (a scenario's and a cueing
    scenario's tuning share this).

    On an interruption (Ctrl-C) the manifest says ``interrupted``, with ``how`` (how to resume),
    and :class:`~hexapilot.tuning.TuningInterrupted` propagates.

    Parameters
    ----------
    problem : TuningProblem or CueingProblem
        What is tuned.
    sc : Scenario
        The scenario it came from.
    st : dict
        The resolved tuning settings (seed, optimizer, population, generations).
    run : RunFolder
        The run folder, written in place.
    resume : bool
        Resume from the folder's checkpoint.
    how : dict
        Extra manifest keys (how to resume).
    on_start : callable
        Called once every check has passed, before the folder changes.
    overwrite, progress, scheduler
        As in :func:`run_tuning`.
    """
    try:
        return run_tuning(
            problem,
            sc,
            run.out,
            seed=st["seed"],
            optimizer=st["optimizer"],
            population=st["population"],
            generations=st["generations"],
            resume=resume,
            overwrite=overwrite,
            progress=progress,
            scheduler=scheduler,
            on_start=on_start,
        )
    except TuningInterrupted as exc:
        run.write_manifest("interrupted", generation=exc.generation, **how)
        run.published = True  # the manifest says what happened; keep it
        raise


def describe_tuning(sc: Scenario, st: dict, problem: TuningProblem) -> str:
    """One line saying what is tuned, how and on what.

    Parameters
    ----------
    sc : Scenario
        The scenario.
    st : dict
        The resolved tuning settings.
    problem : TuningProblem
        What is tuned.
    """
    kind = st["controller"]
    masses = st["robust_masses"]
    pilot = problem.pilot
    return (
        f"tuning {kind} on {sc.name} with {st['optimizer']} (population {st['population']}, "
        f"generations {st['generations']}, seed {st['seed']}, cost {st['cost']}"
        + (f", plants with platform mass {masses} kg" if masses else "")
        + (f", pilot T = {pilot.delay:g} s, t_lag = {pilot.lag:g} s" if pilot else "")
        + ")"
    )


@dataclasses.dataclass
class TunedScenario:
    """What :func:`tune_scenario` computed and wrote.

    Attributes
    ----------
    result : TuningResult
        The optimiser's result.
    best : dict
        best.json's content.
    run : SimulationResult
        The best gains run on the scenario.
    problem : TuningProblem
        What was tuned.
    """

    result: TuningResult
    best: dict
    run: Any
    problem: TuningProblem


def finish_tuning(
    run: RunFolder, sc: Scenario, result: TuningResult, problem, meta: dict, figures: bool
):
    """best.json and logbook.csv stamped, the best gains run on the scenario, the figures,
    and the complete manifest. Returns best.json's content and the best gains' run.

    Parameters
    ----------
    run : RunFolder
        The run folder.
    sc : Scenario
        The scenario tuned on.
    result : TuningResult
        The optimiser's result.
    problem : TuningProblem
        What was tuned.
    meta : dict
        The run's metadata.
    figures : bool
        Draw convergence.png and best_run.png.
    """
    from hexapilot import plots

    out, kind, st = run.out, result.controller, meta["parameters"]
    best, rows = stamp_tuning_folder(out, result, problem, meta)
    # The best gains on the scenario (with the pilot if tuned with it).
    sc_run = sc.with_overrides({"pilot": {"enabled": True}}) if problem.pilot else sc
    res = run_scenario(sc_run, kind, result.best_genes)
    write_json(out / "best_run.json", result_metrics(res), meta)
    if figures:
        if rows:
            plots.save_figure(
                plots.plot_logbook(rows, f"{st['optimizer']} {kind} on {sc.name}"),
                out / "convergence.png",
                meta,
            )
        if len(res.t) > 1:
            plots.save_figure(
                plots.plot_simulation(res, f"{sc.name}, tuned {kind.upper()}"),
                out / "best_run.png",
                meta,
            )
    run.publish(
        evaluations=result.evaluations,
        wall_time_s=result.wall_time,
        evals_per_second=result.evals_per_second,
    )
    return best, res


def tune_scenario(
    sc: Scenario,
    st: dict,
    out: Path,
    *,
    resume: bool = False,
    how: dict | None = None,
    threads: int | None = None,
    overwrite: bool = False,
    progress: bool = True,
    scheduler: str | None = None,
    figures: bool = True,
    log: Callable[[str], None] | None = None,
) -> TunedScenario:
    """Tune a scenario's controller into a run folder written in place (or resume it).

    Writes config.toml, tune.json, the checkpoint every generation, best.json, logbook.csv,
    best_run.json and the figures; the manifest says ``running``, then ``complete`` (or
    ``interrupted``: :class:`~hexapilot.tuning.TuningInterrupted` propagates).

    Parameters
    ----------
    sc : Scenario
        The scenario.
    st : dict
        The resolved settings (as tune.json records them): controller, seed, optimizer,
        population, generations, cost, robust_masses, robust_aggregate, pilot_aware and the
        kv, kp bounds.
    out : Path
        The run folder.
    resume : bool
        Continue the run checkpointed in ``out``.
    how : dict, optional
        Manifest keys saying how to resume.
    threads : int, optional
        Evaluation threads (None: all cores).
    overwrite : bool
        Start afresh in an existing run folder.
    progress : bool
        Show a progress bar.
    scheduler : str, optional
        A Dask scheduler's address.
    figures : bool
        Draw the figures.
    log : callable str -> None, optional
        Where the line saying what is tuned goes.
    """
    problem = make_problem(sc, st["controller"], threads=threads)
    params = {
        "scenario": sc.name,
        "scenario_source": sc.source,
        **st,
        "bounds": problem.bounds.to_dict(),
        "pilot": pilot_params(problem.pilot),
        "threads": threads,
        "dask_scheduler": scheduler,
    }
    meta = make_meta("tune", st["seed"], params)
    how = dict(how or {})
    with RunFolder(out, meta, overwrite=overwrite, in_place=True, check=not resume) as run:

        def on_start() -> None:  # every check passed: from here on the folder changes
            run.start(how)
            if not resume:
                write_config(run.path("config.toml"), meta, sc)
            write_json(run.path("tune.json"), {"settings": st}, meta)

        seed_everything(st["seed"])
        if log is not None:
            log(describe_tuning(sc, st, problem))
        result = tune_in_folder(
            problem,
            sc,
            st,
            run,
            resume=resume,
            how=how,
            on_start=on_start,
            overwrite=overwrite,
            progress=progress,
            scheduler=scheduler,
        )
        best, res = finish_tuning(run, sc, result, problem, meta, figures)
    return TunedScenario(result=result, best=best, run=res, problem=problem)
