"""A cueing scenario's tuning as ``hexapilot tune`` runs it: the manoeuvres recorded once per run
(and cached in the run folder), the :class:`~hexapilot.tuning.cueing.CueingProblem`, and the
report setting default against tuned per manoeuvre and metric, on the manoeuvres tuned on and
on those held out (generalisation).

The report is a summary of numbers (:func:`compare_cueing`, written as ``cueing_report.json``)
rendered to Markdown (:func:`render_cueing_report`); its verdicts come from :func:`verdict`, a
stated criterion on the costs: "better" when the tuned cost is finite and at most
``1 - IMPROVEMENT`` times the default's (or the default failed), "no" otherwise.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import re
import shutil
import tempfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hexapilot.cueing import CHANNELS, AircraftMotion, cue, fly, workspace_ranges
from hexapilot.cueing.metrics import metrics_summary
from hexapilot.genes import washout_unit
from hexapilot.io import RunFolder, make_meta, read_json, write_json, write_markdown
from hexapilot.scenario import Scenario
from hexapilot.studies.runs import write_config
from hexapilot.studies.tune import seed_everything, stamp_tuning_folder, tune_in_folder
from hexapilot.tuning.cueing import CueingProblem

__all__ = [
    "IMPROVEMENT",
    "MOTIONS_FOLDER",
    "MOTIONS_RECORD",
    "REPORT_METRICS",
    "TunedCueing",
    "check_cached_motions",
    "compare_cueing",
    "display_name",
    "make_cueing_problem",
    "motion_file_name",
    "record_manoeuvres",
    "render_cueing_report",
    "tune_cueing_scenario",
    "verdict",
]

MOTIONS_FOLDER = "motions"
"""Sub-folder of a cueing tune run where every manoeuvre is cached as a motion CSV."""

MOTIONS_RECORD = "motions.json"
"""The SHA-256 of every cached manoeuvre's file, written when the run starts; a resumed run
checks the cache against it (:func:`check_cached_motions`)."""

IMPROVEMENT = 0.01
"""The verdict's criterion: tuned is "better" when its cost is at most (1 - IMPROVEMENT) times
the default's, a relative reduction of at least 1 % (differences below that are within what a
different seed or step changes)."""

REPORT_METRICS = (
    ("cost", "cost", "-"),
    ("rms_error", "RMS perceived error, mean over channels", "thresholds"),
    ("false_cue_time", "false-cue time, summed over channels", "s"),
    ("correlation", "correlation, mean over channels with a cue", "-"),
    ("workspace_used", "workspace used, largest share", "-"),
    ("peak_torque", "peak crank torque", "N m"),
)
"""The report's metrics (key, what, unit), reduced from :class:`~hexapilot.cueing.CueingMetrics`
by :func:`hexapilot.cueing.metrics.metrics_summary`; lower is better for all but the correlation."""


def motion_file_name(name: str) -> str:
    """The cache file of a manoeuvre: ``"f16/doublet"`` -> ``"f16_doublet.csv"``; a motion CSV
    ``".../a/turn.csv"`` -> ``"turn-<12 hex digits of its path's SHA-256>.csv"``, so that two
    files of one name in different folders, or a CSV named like a JSBSim manoeuvre's cache
    file, never share a cache entry.

    Parameters
    ----------
    name : str
        A manoeuvre of a [cueing] table (``"aircraft/manoeuvre"`` or a CSV path).
    """
    if name.endswith(".csv"):
        digest = hashlib.sha256(str(Path(name)).encode("utf-8")).hexdigest()[:12]
        return re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(name).stem) + f"-{digest}.csv"
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name) + ".csv"


def display_name(name: str, names: Iterable[str] = ()) -> str:
    """How a manoeuvre is named in problems and reports: ``"f16/doublet"``, a CSV's file name,
    or its whole path when another of ``names`` has a file of the same name.

    Parameters
    ----------
    name : str
        A manoeuvre of a [cueing] table.
    names : iterable of str
        All the run's manoeuvres (tuned on and held out).
    """
    if not name.endswith(".csv"):
        return name
    same = [n for n in names if n.endswith(".csv") and Path(n).name == Path(name).name]
    return str(name) if len(set(same)) > 1 else Path(name).name


def _file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def record_manoeuvres(
    names: Iterable[str], folder: Path, duration: float | None = None
) -> dict[str, AircraftMotion]:
    """Each manoeuvre read from ``folder`` if cached there, else recorded (JSBSim) or read (a
    CSV), written there and read back, so that a resumed run sees exactly the same samples.

    Parameters
    ----------
    names : iterable of str
        Manoeuvres of a [cueing] table: ``"aircraft/manoeuvre"`` or a motion CSV path.
    folder : Path
        The cache (created if needed): one :func:`motion_file_name` CSV per manoeuvre.
    duration : float, optional
        Recorded time of the JSBSim manoeuvres [s] (default each one's).

    Returns
    -------
    dict
        :func:`display_name` -> AircraftMotion, in the order of ``names``.

    Raises
    ------
    ValueError
        A manoeuvre named twice.
    """
    names = list(names)
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"manoeuvre {', '.join(twice)} is named more than once")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for name in names:
        cached = folder / motion_file_name(name)
        if not cached.is_file():
            if name.endswith(".csv"):
                motion = AircraftMotion.from_csv(name)
            else:
                aircraft, _, manoeuvre = name.partition("/")
                motion = fly(aircraft, manoeuvre, duration=duration)
            motion.to_csv(cached)
        out[display_name(name, names)] = AircraftMotion.from_csv(cached)
    return out


def check_cached_motions(run: Path, names: Iterable[str]) -> None:
    """A resumed run's cached manoeuvres, every one (tuned on and held out), against the SHA-256
    recorded when the run started (``motions.json``): ValueError naming the file that is missing
    or changed, before anything is read or written.

    Parameters
    ----------
    run : Path
        The run folder.
    names : iterable of str
        The run's manoeuvres.
    """
    record = run / MOTIONS_RECORD
    if not record.is_file():
        raise ValueError(
            f"{record}: missing, so the cached manoeuvres cannot be checked; start afresh "
            "(--overwrite)"
        )
    saved = read_json(record).get("sha256", {})
    for name in names:
        f = run / MOTIONS_FOLDER / motion_file_name(name)
        if not f.is_file():
            raise ValueError(f"{f}: the cached manoeuvre {name!r} is missing")
        if saved.get(f.name) != _file_digest(f):
            raise ValueError(
                f"{f}: the cached manoeuvre {name!r} is not the one the run started with "
                f"(SHA-256 {_file_digest(f)[:12]}..., recorded {str(saved.get(f.name))[:12]}...)"
            )


def make_cueing_problem(
    sc: Scenario, motions: Mapping[str, AircraftMotion], *, threads: int | None = None
) -> CueingProblem:
    """The :class:`CueingProblem` of a cueing scenario on its recorded manoeuvres.

    Parameters
    ----------
    sc : Scenario
        A scenario with a [cueing] table.
    motions : mapping name -> AircraftMotion
        The manoeuvres tuned on (:func:`record_manoeuvres`).
    threads : int, optional
        Evaluation threads (None: all cores).
    """
    if sc.cueing is None:
        raise ValueError(f"{sc.source}: not a cueing scenario (no [cueing] table)")
    cfg = sc.cueing
    return CueingProblem(
        motions=dict(motions),
        genes=cfg.genes,
        platform=sc.make_plant(),
        controller=sc.controller,
        controller_genes=sc.genes,
        tune_controller=cfg.tune_controller,
        bounds=cfg.bounds,
        dt=sc.dt,
        hold=sc.hold,
        head=cfg.head,
        torque_limit=sc.torque_limit,
        aggregate=cfg.aggregate,
        threads=threads,
    )


def verdict(default_cost: float, tuned_cost: float, improvement: float = IMPROVEMENT) -> str:
    """ "yes" when the tuned cost is better than the default's by the stated criterion, else "no".

    Better: the tuned cost is finite and either the default failed (inf) or
    ``tuned <= (1 - improvement) * default``.

    Parameters
    ----------
    default_cost, tuned_cost : float
        The cueing costs of the default and the tuned parameters on one manoeuvre (inf: failed).
    improvement : float
        The smallest relative reduction that counts, in [0, 1) (default :data:`IMPROVEMENT`).
    """
    if not 0.0 <= improvement < 1.0:
        raise ValueError(f"improvement: must be in [0, 1), got {improvement}")
    if math.isnan(default_cost) or math.isnan(tuned_cost) or not math.isfinite(tuned_cost):
        return "no"
    if not math.isfinite(default_cost):
        return "yes"
    return "yes" if tuned_cost <= (1.0 - improvement) * default_cost else "no"


def compare_cueing(
    problem: CueingProblem,
    tuned_genes: Sequence[float],
    motions: Mapping[str, AircraftMotion],
    improvement: float = IMPROVEMENT,
) -> dict[str, Any]:
    """Default against tuned on every manoeuvre, by :func:`hexapilot.cueing.cue` (an independent
    route from the problem's evaluation), reduced to a summary of numbers with verdicts.

    Parameters
    ----------
    problem : CueingProblem
        What was tuned (its base washout and controller are "default").
    tuned_genes : array_like (G,)
        The tuned gene vector.
    motions : mapping name -> AircraftMotion
        Every manoeuvre to report: those of ``problem`` ("tuned on") and any others ("held
        out").
    improvement : float
        The verdict's criterion (:func:`verdict`).

    Returns
    -------
    dict
        "criterion" (text), "improvement", "genes" (name -> {"default", "tuned", "bounds"}),
        "manoeuvres" (one record per manoeuvre: "name", "role", "default" and "tuned" metrics
        of :data:`REPORT_METRICS` with the per-channel RMS errors and false-cue times, and
        "verdict"), "better_on_all_tuned" and "generalises" ("yes"/"no"; None without held-out
        manoeuvres).
    """
    default_genes = problem.default_genes()
    tuned_genes = np.asarray(tuned_genes, dtype=float)
    ranges = workspace_ranges(problem.platform)
    common = dict(
        platform=problem.platform,
        dt=problem.dt,
        head=problem.head,
        hold=problem.hold,
        torque_limit=problem.torque_limit,
        ranges=ranges,
    )
    records = []
    for name, motion in motions.items():
        row: dict[str, Any] = {
            "name": name,
            "role": "tuned on" if name in problem.names else "held out",
        }
        for label, g in (("default", default_genes), ("tuned", tuned_genes)):
            r = cue(
                motion,
                washout=problem.washout_for(g),
                controller=problem.controller_for(g),
                **common,
            )
            row[label] = metrics_summary(r.status, r.metrics)
        row["verdict"] = verdict(row["default"]["cost"], row["tuned"]["cost"], improvement)
        records.append(row)
    tuned = [r["verdict"] for r in records if r["role"] == "tuned on"]
    held = [r["verdict"] for r in records if r["role"] == "held out"]
    return {
        "criterion": (
            f"better: the tuned cost is finite and at most {1 - improvement:g} times the "
            "default's (or the default failed); generalises: better on every held-out manoeuvre"
        ),
        "improvement": improvement,
        "genes": {
            n: {"default": float(d), "tuned": float(t), "bounds": [float(lo), float(hi)]}
            for n, d, t, lo, hi in zip(
                problem.gene_names,
                default_genes,
                tuned_genes,
                problem.bounds.lower,
                problem.bounds.upper,
            )
        },
        "manoeuvres": records,
        "better_on_all_tuned": "yes" if tuned and all(v == "yes" for v in tuned) else "no",
        "generalises": None if not held else ("yes" if all(v == "yes" for v in held) else "no"),
    }


def _num(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return f"{v:.4g}"


def render_cueing_report(summary: Mapping[str, Any], title: str) -> str:
    """REPORT.md of a cueing tune run, from :func:`compare_cueing`'s summary alone.

    Parameters
    ----------
    summary : mapping
        As :func:`compare_cueing` returns (or its JSON, ``cueing_report.json``).
    title : str
        The report's heading.
    """
    lines = [f"# {title}", "", f"Verdicts: {summary['criterion']}.", ""]
    gen = summary["generalises"]
    lines += [
        f"- better on every manoeuvre tuned on: **{summary['better_on_all_tuned']}**",
        f"- generalises (better on every held-out manoeuvre): "
        f"**{'no held-out manoeuvre' if gen is None else gen}**",
        "",
        "## Default against tuned, per manoeuvre",
        "",
        "| manoeuvre | role | default cost | tuned cost | change | status (default / tuned) | "
        "verdict |",
        "| --- | --- | ---: | ---: | ---: | --- | --- |",
    ]
    for r in summary["manoeuvres"]:
        d, t = r["default"]["cost"], r["tuned"]["cost"]
        change = (t - d) / d if math.isfinite(d) and math.isfinite(t) and d > 0 else math.nan
        word = "better" if r["role"] == "tuned on" else "generalises"
        lines.append(
            f"| {r['name']} | {r['role']} | {_num(d)} | {_num(t)} | "
            f"{'-' if math.isnan(change) else f'{100 * change:+.1f} %'} | "
            f"{r['default']['status']} / {r['tuned']['status']} | {word}: {r['verdict']} |"
        )
    lines += [
        "",
        "## Per manoeuvre and metric",
        "",
        "| manoeuvre | metric | unit | default | tuned |",
        "| --- | --- | --- | ---: | ---: |",
    ]
    for r in summary["manoeuvres"]:
        for key, what, unit in REPORT_METRICS:
            lines.append(
                f"| {r['name']} | {what} | {unit} | {_num(r['default'][key])} | "
                f"{_num(r['tuned'][key])} |"
            )
    lines += [
        "",
        "## Per manoeuvre and perceived channel",
        "",
        "| manoeuvre | channel | RMS error, default [thresholds] | tuned | "
        "false-cue time, default [s] | tuned |",
        "| --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for r in summary["manoeuvres"]:
        d, t = r["default"], r["tuned"]
        for i, ch in enumerate(CHANNELS):
            lines.append(
                f"| {r['name']} | {ch} | {_num(d['rms_error_per_channel'][i])} | "
                f"{_num(t['rms_error_per_channel'][i])} | "
                f"{_num(d['false_cue_time_per_channel'][i])} | "
                f"{_num(t['false_cue_time_per_channel'][i])} |"
            )
    lines += [
        "",
        "## The tuned parameters",
        "",
        "| gene | unit | default | tuned | search bounds |",
        "| --- | --- | ---: | ---: | --- |",
    ]
    for n, g in summary["genes"].items():
        lo, hi = g["bounds"]
        unit = washout_unit(n) or "-"
        lines.append(
            f"| {n} | {unit} | {_num(g['default'])} | {_num(g['tuned'])} | [{lo:.4g}, {hi:.4g}] |"
        )
    lines += ["", "Washout parameters not listed keep their defaults (docs/cueing.md).", ""]
    return "\n".join(lines)


@dataclasses.dataclass
class TunedCueing:
    """What :func:`tune_cueing_scenario` computed and wrote.

    Attributes
    ----------
    result : TuningResult
        The optimiser's result.
    summary : dict
        :func:`compare_cueing`'s summary (``cueing_report.json``).
    problem : CueingProblem
        What was tuned.
    """

    result: Any
    summary: dict
    problem: CueingProblem


def tune_cueing_scenario(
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
) -> TunedCueing:
    """Tune a cueing scenario's washout into a run folder written in place (or resume one).

    Every manoeuvre (tuned on and held out) is recorded once, before the run starts, into a
    temporary folder and read back; the run folder keeps the copies in ``motions/``, which a
    resumed run reads instead of recording again. After the tuning: ``best.json``,
    ``logbook.csv``, ``cueing_report.json`` (the summary of numbers), ``REPORT.md`` (rendered
    from it) and ``convergence.png``. An interruption leaves the manifest ``interrupted``
    (:class:`~hexapilot.tuning.TuningInterrupted` propagates).

    Parameters
    ----------
    sc : Scenario
        The cueing scenario.
    st : dict
        The run's settings (as ``tune.json`` records them).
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
        Draw convergence.png.
    log : callable str -> None, optional
        Where the line saying what is tuned goes.

    Raises
    ------
    ValueError, OSError
        A manoeuvre that cannot be recorded or read (naming it), before anything is written.
    """
    from hexapilot import plots

    cfg = sc.cueing
    unused = ("robust_masses", "robust_aggregate", "pilot_aware", "kv_bounds", "kp_bounds")
    st = {k: v for k, v in st.items() if k not in unused}
    st.update(controller="cueing", cost="cueing")
    names = list(cfg.manoeuvres) + list(cfg.holdout)
    how = dict(how or {})
    with tempfile.TemporaryDirectory() as tmp:
        cache = out / MOTIONS_FOLDER if resume else Path(tmp)
        if resume:
            check_cached_motions(out, names)
        try:
            motions = record_manoeuvres(names, cache, cfg.duration)
        except (OSError, ValueError) as exc:
            raise ValueError(f"recording the manoeuvres: {exc}") from None
        digests = {p.name: _file_digest(p) for p in sorted(cache.glob("*.csv"))}
        tuned_on = [display_name(n, names) for n in cfg.manoeuvres]
        problem = make_cueing_problem(sc, {n: motions[n] for n in tuned_on}, threads=threads)
        params = {
            "scenario": sc.name,
            "scenario_source": sc.source,
            **st,
            "bounds": problem.bounds.to_dict(),
            "manoeuvres": tuned_on,
            "holdout": [n for n in motions if n not in tuned_on],
            "threads": threads,
            "dask_scheduler": scheduler,
        }
        meta = make_meta("tune", st["seed"], params)
        with RunFolder(out, meta, overwrite=overwrite, in_place=True, check=not resume) as run:

            def on_start() -> None:  # every check passed: from here on the folder changes
                run.start(how)
                if not resume:
                    write_config(run.path("config.toml"), meta, sc)
                    shutil.copytree(cache, run.path(MOTIONS_FOLDER))
                    write_json(run.path(MOTIONS_RECORD), {"sha256": digests}, meta)
                write_json(run.path("tune.json"), {"settings": st}, meta)

            seed_everything(st["seed"])
            if log is not None:
                log(
                    f"tuning the washout ({problem.n_genes} genes) on {', '.join(tuned_on)} with "
                    f"{st['optimizer']} (population {st['population']}, generations "
                    f"{st['generations']}, seed {st['seed']}, cueing cost, {cfg.aggregate})"
                )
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
            _, rows = stamp_tuning_folder(run.out, result, problem, meta)
            summary = compare_cueing(problem, result.best_genes, motions)
            write_json(run.out / "cueing_report.json", summary, meta)
            write_markdown(
                run.out / "REPORT.md",
                render_cueing_report(summary, f"Cueing tuned: {sc.name}"),
                meta,
            )
            if figures and rows:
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
    return TunedCueing(result=result, summary=summary, problem=problem)
