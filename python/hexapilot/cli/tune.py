"""``hexapilot tune``: options -> scenario -> tuning run folder (resumable, validated first)."""

from __future__ import annotations

import math
from pathlib import Path

from hexapilot.cli import gains
from hexapilot.cli.options import (
    CliError,
    add_scenario_options,
    eprint,
    floats,
    pair,
    scenario_from_args,
)
from hexapilot.genes import CONTROLLERS
from hexapilot.io import read_json
from hexapilot.scenario import load_scenario
from hexapilot.studies import cueing_tune, runs
from hexapilot.studies import tune as tune_study
from hexapilot.tuning.checkpoint import CheckpointError
from hexapilot.tuning.controller import COSTS
from hexapilot.tuning.problem import AGGREGATES
from hexapilot.tuning.results import TuningInterrupted
from hexapilot.tuning.settings import OPTIMIZERS

# --- tune --------------------------------------------------------------------------------------


__all__ = ["cmd_tune", "register"]

_TUNE_SAVED = (
    "controller",
    "seed",
    "optimizer",
    "population",
    "generations",
    "cost",
    "robust_masses",
    "robust_aggregate",
    "pilot_aware",
    "kv_bounds",
    "kp_bounds",
)
_SCENARIO_OPTIONS = (
    "scenario",
    "t_span",
    "dt",
    "pilot_delay",
    "pilot_lag",
    "platform_mass",
    "model_mass",
)


def _resume_setup(args):
    """(scenario, settings, out) of ``tune --resume DIR``; nothing is written."""
    out = Path(args.resume)
    if args.out is not None and Path(args.out).resolve() != out.resolve():
        raise CliError("--resume DIR continues in DIR; do not give a different --out")
    for f in ("config.toml", "tune.json", "checkpoint.json"):
        if not (out / f).is_file():
            raise CliError(f"--resume: {out} has no {f}; is it a hexapilot tune folder?")
    try:
        saved = read_json(out / "tune.json")["settings"]
    except (ValueError, KeyError, TypeError) as exc:
        raise CliError(f"--resume: {out}/tune.json is damaged ({exc})") from None
    given = {k: getattr(args, k) for k in _TUNE_SAVED if getattr(args, k) not in (None, False)}
    for k, v in given.items():
        if k != "generations" and v != saved.get(k):
            raise CliError(
                f"--resume: --{k.replace('_', '-')} {v} differs from the run's "
                f"{saved.get(k)!r} (only --generations may change)"
            )
    overridden = [o for o in _SCENARIO_OPTIONS if getattr(args, o) not in (None, "path1")]
    if overridden or args.pilot or args.no_pilot:
        raise CliError(
            "--resume takes the scenario from DIR/config.toml; do not give scenario options"
        )
    settings = dict(saved)
    if args.generations is not None:
        settings["generations"] = args.generations
    if settings["optimizer"] == "cmaes":
        raise CliError("--resume: CMA-ES runs keep no checkpoint; start a new run")
    return load_scenario(out / "config.toml"), settings, out


def _tune_overrides(args) -> dict:
    """The scenario overrides of tune's options."""
    t = {k: getattr(args, k) for k in ("cost", "optimizer", "robust_aggregate") if getattr(args, k)}
    t.update(
        {
            k: getattr(args, k)
            for k in ("population", "generations", "seed", "robust_masses")
            if getattr(args, k) is not None
        }
    )
    if args.pilot_aware:
        t["pilot_aware"] = True
    bounds = {g: getattr(args, f"{g}_bounds") for g in ("kv", "kp") if getattr(args, f"{g}_bounds")}
    if bounds:
        t["bounds"] = bounds
    o: dict = {"tuning": t}
    if args.controller:
        o["controller"] = {"type": args.controller}
    return o


def _tune_setup(args):
    """(scenario, settings dict, out folder, resume?) for ``hexapilot tune``; nothing is
    written, so that a refused command changes nothing."""
    if args.threads is not None and args.threads < 1:
        raise CliError(f"--threads must be >= 1, got {args.threads}")
    if args.resume is not None:
        return (*_resume_setup(args), True)
    if args.out is None:
        raise CliError("--out DIR is required (or --resume DIR)")
    sc = scenario_from_args(args).with_overrides(_tune_overrides(args))
    t = sc.tuning
    settings = {
        "controller": sc.controller,
        "seed": t.seed,
        "optimizer": t.optimizer,
        "population": t.population,
        "generations": t.generations,
        "cost": t.cost,
        "robust_masses": list(t.robust_masses),
        "robust_aggregate": t.robust_aggregate,
        "pilot_aware": t.pilot_aware or sc.pilot.enabled,
        "kv_bounds": list(t.bounds["kv"]),
        "kp_bounds": list(t.bounds["kp"]),
    }
    out = Path(args.out)
    if out.is_dir() and any(out.iterdir()) and not args.overwrite:
        hint = ""
        if (out / "checkpoint.json").exists():
            hint = f"; to continue it: hexapilot tune --resume {out}"
        raise CliError(
            f"output folder {out} exists and is not empty (use --overwrite to start afresh{hint})"
        )
    return sc, settings, out, False


def cmd_tune(args) -> int:
    """``hexapilot tune``: tune a controller (or a cueing scenario's washout) into a run folder,
    or resume one; a refused command writes nothing.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    sc, st, out, resume = _tune_setup(args)
    study = tune_study.tune_scenario if sc.cueing is None else cueing_tune.tune_cueing_scenario
    try:
        done = study(
            sc,
            st,
            out,
            resume=resume,
            how={"resume": f"hexapilot tune --resume {out}"},
            threads=args.threads,
            overwrite=args.overwrite,
            progress=not args.no_progress,
            scheduler=args.dask_scheduler,
            figures=not args.no_plots,
            log=eprint,
        )
    except TuningInterrupted as exc:
        eprint(f"interrupted: the checkpoint of generation {exc.generation} is in {out}")
        eprint(f"resume with: hexapilot tune --resume {out}")
        return 130
    except (FileExistsError, CheckpointError) as exc:
        raise CliError(str(exc)) from None
    if sc.cueing is None:
        _print_tuning(done.result, done.best, done.run, done.problem, out)
    else:
        _print_cueing(done.result, done.summary, out)
    if not math.isfinite(done.result.best_cost):
        eprint(
            "no gene vector gave a successful run (every cost is inf): widen the bounds, "
            "or run more generations"
            if sc.cueing is None
            else "no washout gave a successful run on every manoeuvre (every cost is inf)"
        )
        return 1
    return 0


def _print_tuning(result, best: dict, res, problem, out: Path) -> None:
    print(
        f"best cost {result.best_cost:.6g} after {result.evaluations} evaluations "
        f"({result.wall_time:.1f} s, {result.evals_per_second:.0f} evaluations/s)"
    )
    print("best genes: " + gains.format_genes(result.best_genes))
    if problem.pilot is not None:
        dm = best["delay_margin"]["delay_margin_s"]
        print("delay margin per axis with the pilot (s): " + ", ".join(f"{x:.4g}" for x in dm))
    print(runs.format_metrics(res, "the best gains on the scenario:"))
    print(f"wrote {out}/best.json")


def register(sub) -> None:
    """Add the `tune` subcommand to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    p = sub.add_parser(
        "tune",
        help="tune a controller's gains (GA of Table I or CMA-ES)",
        description="Tune CTC or NCT gains on a scenario with the genetic "
        "algorithm of Table I (or CMA-ES). Writes DIR/best.json, "
        "logbook.csv, a checkpoint every generation, and figures. "
        "Ctrl-C leaves the checkpoint; --resume DIR continues.",
    )
    add_scenario_options(p, default="path1")
    p.add_argument("--controller", choices=CONTROLLERS, help="default: the scenario's")
    p.add_argument("--seed", type=int, help="random seed (default: the scenario's, 1)")
    p.add_argument("--out", metavar="DIR", help="the run folder (required unless --resume)")
    p.add_argument("--overwrite", action="store_true", help="start afresh in an existing DIR")
    p.add_argument("--resume", metavar="DIR", help="continue the interrupted run in DIR")
    p.add_argument("--optimizer", choices=OPTIMIZERS, help="default: ga (Table I)")
    p.add_argument("--population", type=int, metavar="N", help="default: 100 (Table I)")
    p.add_argument("--generations", type=int, metavar="N", help="default: 100 (Table I)")
    p.add_argument(
        "--threads", type=int, metavar="N", help="evaluation threads (default: all cores)"
    )
    p.add_argument(
        "--dask-scheduler",
        metavar="ADDR",
        help="evaluate on a Dask distributed cluster (e.g. tcp://host:8786)",
    )
    p.add_argument(
        "--cost",
        choices=COSTS,
        help="paper: Eq. 39 (default); composite: adds position error and effort",
    )
    p.add_argument(
        "--robust-masses",
        type=floats,
        metavar="KG,KG,...",
        help="robust tuning: cost over plants with these platform masses",
    )
    p.add_argument(
        "--robust-aggregate",
        choices=AGGREGATES,
        help="how robust tuning combines the plants' costs (default worst)",
    )
    p.add_argument(
        "--pilot-aware",
        action="store_true",
        help="evaluate with the pilot in the loop and search low gains",
    )
    p.add_argument("--kv-bounds", type=pair, metavar="LO,HI", help="bounds of every k_v")
    p.add_argument("--kp-bounds", type=pair, metavar="LO,HI", help="bounds of every k_p")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.set_defaults(func=cmd_tune)


def _print_cueing(result, summary: dict, out: Path) -> None:
    print(
        f"best cost {result.best_cost:.6g} after {result.evaluations} evaluations "
        f"({result.wall_time:.1f} s, {result.evals_per_second:.1f} evaluations/s)"
    )
    for r in summary["manoeuvres"]:
        print(
            f"{r['name']:<16} {r['role']:<9} default {r['default']['cost']:.4g}  tuned "
            f"{r['tuned']['cost']:.4g}  verdict {r['verdict']}"
        )
    print(f"generalises: {summary['generalises']}; wrote {out}/REPORT.md")
