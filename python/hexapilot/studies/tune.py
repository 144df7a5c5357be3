"""A scenario's tuning as the CLI runs it: the problem of a scenario, the optimiser's call,
and the records added to the run folder (best.json with the run's metadata and, with a
pilot, the delay margins; logbook.csv with ``#`` metadata lines)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from hexapilot.analysis import delay_margin, linearized_gains
from hexapilot.io import read_json, write_csv, write_json
from hexapilot.scenario import Scenario, read_trajectory_csv
from hexapilot.tuning.cmaes import tune_cmaes
from hexapilot.tuning.controller import TuningProblem, mass_variants, pilot_params
from hexapilot.tuning.ga import tune
from hexapilot.tuning.results import TuningResult

__all__ = ["delay_margin_of", "make_problem", "run_tuning", "stamp_tuning_folder"]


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


def delay_margin_of(controller: str, genes: Any, pilot: Any) -> dict:
    """The delay margins of gains with a pilot, as a dict (margins in s, phase in degrees).

    For NCT, the small-error gains k delta^(alpha - 1) (:func:`hexapilot.linearized_gains`).

    Parameters
    ----------
    controller : {"ctc", "nct"}
        The controller.
    genes : array_like (G,)
        Its genes.
    pilot : Pilot
        The pilot block.
    """
    return delay_margin(*linearized_gains(genes, controller), pilot).as_dict()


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
