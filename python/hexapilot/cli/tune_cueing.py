"""``hexapilot tune`` on a cueing scenario: manoeuvres recorded once into the run folder, the
washout tuned on them, and REPORT.md setting default against tuned (docs/cueing.md)."""

from __future__ import annotations

import math
import shutil
import tempfile
from pathlib import Path

from hexapilot.cli.options import eprint, seed_everything, write_config
from hexapilot.cli.tune import tune_in_folder
from hexapilot.io import CliError, RunFolder, make_meta, write_json, write_markdown

__all__ = ["cmd_tune_cueing"]


def cmd_tune_cueing(args, sc, st: dict, out: Path, resume: bool) -> int:
    """Tune a cueing scenario's washout into a run folder (or resume one).

    Every manoeuvre (tuned on and held out) is recorded once, before the run starts, into a
    temporary folder and read back; the run folder keeps the copies in ``motions/``, which a
    resumed run reads instead of recording again. After the tuning: ``best.json``,
    ``logbook.csv``, ``cueing_report.json`` (the summary of numbers), ``REPORT.md`` (rendered
    from it) and ``convergence.png``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``hexapilot tune``.
    sc : Scenario
        The cueing scenario.
    st : dict
        The run's settings (as ``tune.json`` records them).
    out : Path
        The run folder.
    resume : bool
        Continue the run checkpointed in ``out``.
    """
    from hexapilot import plots
    from hexapilot.studies import cueing_tune
    from hexapilot.studies import tune as tune_study

    cfg = sc.cueing
    unused = ("robust_masses", "robust_aggregate", "pilot_aware", "kv_bounds", "kp_bounds")
    st = {k: v for k, v in st.items() if k not in unused}
    st.update(controller="cueing", cost="cueing")
    names = list(cfg.manoeuvres) + list(cfg.holdout)
    with tempfile.TemporaryDirectory() as tmp:
        cache = out / cueing_tune.MOTIONS_FOLDER if resume else Path(tmp)
        try:
            motions = cueing_tune.record_manoeuvres(names, cache, cfg.duration)
        except (OSError, ValueError) as exc:
            raise CliError(f"recording the manoeuvres: {exc}") from None
        tuned_on = [cueing_tune.display_name(n) for n in cfg.manoeuvres]
        problem = cueing_tune.make_cueing_problem(
            sc, {n: motions[n] for n in tuned_on}, threads=args.threads
        )
        params = {
            "scenario": sc.name,
            "scenario_source": sc.source,
            **st,
            "bounds": problem.bounds.to_dict(),
            "manoeuvres": tuned_on,
            "holdout": [n for n in motions if n not in tuned_on],
            "threads": args.threads,
            "dask_scheduler": args.dask_scheduler,
        }
        meta = make_meta("tune", st["seed"], params)
        how = {"resume": f"hexapilot tune --resume {out}"}
        with RunFolder(out, meta, overwrite=args.overwrite, in_place=True, check=not resume) as run:

            def on_start() -> None:  # every check passed: from here on the folder changes
                run.start(how)
                if not resume:
                    write_config(run.path("config.toml"), meta, sc)
                    shutil.copytree(cache, run.path(cueing_tune.MOTIONS_FOLDER))
                write_json(run.path("tune.json"), {"settings": st}, meta)

            seed_everything(st["seed"])
            eprint(
                f"tuning the washout ({problem.n_genes} genes) on {', '.join(tuned_on)} with "
                f"{st['optimizer']} (population {st['population']}, generations "
                f"{st['generations']}, seed {st['seed']}, cueing cost, {cfg.aggregate})"
            )
            result = tune_in_folder(problem, sc, st, args, run, out, resume, how, on_start)
            if result is None:
                return 130
            _, rows = tune_study.stamp_tuning_folder(run.out, result, problem, meta)
            summary = cueing_tune.compare_cueing(problem, result.best_genes, motions)
            write_json(run.out / "cueing_report.json", summary, meta)
            write_markdown(
                run.out / "REPORT.md",
                cueing_tune.render_cueing_report(summary, f"Cueing tuned: {sc.name}"),
                meta,
            )
            if not args.no_plots and rows:
                plots.save_figure(
                    plots.plot_logbook(rows, f"{st['optimizer']} washout on {sc.name}"),
                    run.out / "convergence.png",
                    meta,
                )
            run.publish(
                evaluations=result.evaluations,
                wall_time_s=result.wall_time,
                evals_per_second=result.evals_per_second,
            )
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
    if not math.isfinite(result.best_cost):
        eprint("no washout gave a successful run on every manoeuvre (every cost is inf)")
        return 1
    return 0
