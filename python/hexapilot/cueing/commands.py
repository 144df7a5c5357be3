"""The command-line commands `hexapilot fly`, `hexapilot cue`, `hexapilot cue-all` and
`hexapilot omct` (registered by hexapilot.cli).

Compute first, render second: ``cmd_cue`` runs :func:`~hexapilot.cueing.cue`, then writes the
run folder (REPORT.md, metrics.json, series.npz, motion.csv, figures, an animation).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hexapilot import io as hio
from hexapilot._core import ClassicalWashout
from hexapilot.cli.options import add_platform_option, platform_from_arg
from hexapilot.cueing.chain import cue, default_washout
from hexapilot.cueing.flight import AIRCRAFT, DEFAULT_MANOEUVRE, MANOEUVRES, fly
from hexapilot.cueing.metrics import POSE_AXES
from hexapilot.cueing.motion import AircraftMotion
from hexapilot.cueing.perception import CHANNELS


def register(sub) -> None:
    """Add the `fly`, `cue`, `cue-all` and `omct` subcommands to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    p = sub.add_parser(
        "fly",
        help="fly a JSBSim manoeuvre and record it to CSV",
        description="Fly a trimmed manoeuvre in JSBSim (hexapilot[aircraft]) and write the "
        "motion at the pilot's head (pilot's frame) as CSV (docs/cueing.md).",
    )
    _source_options(p, csv=False)
    p.add_argument("--out", required=True, metavar="FILE.csv")
    p.add_argument("--overwrite", action="store_true")
    p.set_defaults(func=cmd_fly)

    p = sub.add_parser(
        "cue",
        help="aircraft motion through washout and loop to what the pilot perceives",
        description="Run the cueing chain (classical washout, closed loop, head motion, "
        "vestibular models) on a JSBSim manoeuvre or a CSV; write a run folder.",
    )
    _source_options(p, csv=True)
    p.add_argument(
        "--dt",
        type=float,
        default=1e-3,
        help="loop and washout step [s] (default 0.001)",
    )
    p.add_argument("--head", metavar="X,Y,Z", help="head point in the platform's frame [m]")
    add_platform_option(p, help_tail="; default prototype, with its preset's default washout")
    _set_option(p)
    p.add_argument("--no-plots", action="store_true", help="skip figures and the animation")
    p.add_argument("--no-animation", action="store_true", help="skip the animation only")
    p.add_argument("--out", required=True, metavar="DIR", help="the run folder to write")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace DIR if it exists (only once the new run is complete)",
    )
    p.set_defaults(func=cmd_cue)

    from hexapilot.cueing.omct_command import register_omct

    register_omct(sub)
    _register_cue_all(sub)


def _register_cue_all(sub) -> None:
    from hexapilot._core import Platform
    from hexapilot.cueing.compare import QUICK, SETTINGS_SCENARIO

    p = sub.add_parser(
        "cue-all",
        help="default against tuned cueing, every shipped manoeuvre, every platform preset",
        description="Fly every shipped manoeuvre once, then per manoeuvre and platform run the "
        "preset's default washout and one tuned by the GA on that manoeuvre; write REPORT.md, "
        "cue_all.csv, cue_all.json and cost.png (docs/cueing.md).",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="the run folder to write")
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"about half a minute: dt {QUICK['dt']:g} s, population {QUICK['population']}, "
        f"{QUICK['generations']} generations (default: {SETTINGS_SCENARIO}'s settings)",
    )
    p.add_argument(
        "--seed", type=int, metavar="N", help=f"GA seed (default: {SETTINGS_SCENARIO}'s, 1)"
    )
    p.add_argument(
        "--platform",
        nargs="+",
        choices=list(Platform.preset_names),
        metavar="NAME",
        help=f"platform presets ({', '.join(Platform.preset_names)}; default all)",
    )
    p.add_argument("--threads", type=int, metavar="N", help="evaluation threads")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--no-plots", action="store_true", help="skip the figure")
    p.add_argument("--overwrite", action="store_true", help="replace DIR if it exists")
    # Hidden options for tests and experiments.
    p.add_argument("--manoeuvres", nargs="+", help=argparse.SUPPRESS)
    p.add_argument("--duration", type=float, help=argparse.SUPPRESS)
    p.add_argument("--population", type=int, help=argparse.SUPPRESS)
    p.add_argument("--generations", type=int, help=argparse.SUPPRESS)
    p.set_defaults(func=cmd_cue_all)


def cmd_cue_all(args) -> int:
    """`hexapilot cue-all`: default against tuned cueing per manoeuvre and platform.

    Returns the exit code: 0 (a case whose run failed is reported in the table, not an error).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).
    """
    import tempfile

    from hexapilot import plots as base_plots
    from hexapilot._core import Platform
    from hexapilot.cueing import compare
    from hexapilot.cueing.compare import SETTINGS_SCENARIO
    from hexapilot.scenario import load_scenario

    quick = compare.QUICK if args.quick else {}
    seed = args.seed if args.seed is not None else load_scenario(SETTINGS_SCENARIO).tuning.seed
    settings = {
        "population": args.population if args.population is not None else quick.get("population"),
        "generations": args.generations
        if args.generations is not None
        else quick.get("generations"),
        "seed": seed,
        "dt": quick.get("dt"),
    }
    for option, value, least in (
        ("--population", settings["population"], 2),
        ("--generations", settings["generations"], 0),
        ("--threads", args.threads, 1),
    ):
        if value is not None and value < least:
            raise ValueError(f"{option}: must be >= {least}, got {value}")
    duration = args.duration if args.duration is not None else quick.get("duration")
    if duration is not None and not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"--duration: must be > 0 s, got {duration}")
    platforms = list(dict.fromkeys(args.platform or Platform.preset_names))
    names = args.manoeuvres or compare.shipped_manoeuvres()
    for n in names:
        a, _, m = n.partition("/")
        if a not in AIRCRAFT or m not in MANOEUVRES:
            raise ValueError(
                f"--manoeuvres: {n!r} is not aircraft/manoeuvre of {sorted(AIRCRAFT)} x "
                f"{list(MANOEUVRES)}"
            )
    params = {
        "quick": args.quick,
        "platforms": platforms,
        "manoeuvres": names,
        "duration": duration,
        **settings,
    }
    meta = hio.make_meta("cue-all", seed, params)
    with hio.RunFolder(args.out, meta, overwrite=args.overwrite) as run:
        with tempfile.TemporaryDirectory() as tmp:
            motions = compare.record_all(Path(tmp), names, duration)
            summary = compare.compare_all(
                motions,
                platforms,
                threads=args.threads,
                progress=not args.no_progress,
                **settings,
            )
            from hexapilot.tuning.cueing_command import MOTIONS_FOLDER

            for f in Path(tmp).iterdir():
                run.path(MOTIONS_FOLDER, f.name).write_bytes(f.read_bytes())
        hio.write_json(run.path("cue_all.json"), summary.as_dict(), meta)
        hio.write_csv(run.path("cue_all.csv"), compare.CSV_HEADER, compare.csv_rows(summary), meta)
        figure = None
        if not args.no_plots:
            base_plots.save_figure(compare.plot_costs(summary), run.path("cost.png"), meta)
            figure = "cost.png"
        hio.write_markdown(run.path("REPORT.md"), compare.render_markdown(summary, figure), meta)
        out = run.out
    for r in summary.rows:
        print(
            f"{r.manoeuvre:<14} {r.platform:<10} default {r.default['cost']:.4g} "
            f"({r.default['status']})  tuned {r.tuned['cost']:.4g} ({r.tuned['status']})  "
            f"better {r.verdict}"
        )
    print(f"wrote {out}/REPORT.md")
    return 0


def _set_option(p) -> None:
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a washout parameter by its flat name (e.g. hp_frequency_x=3, tilt_rate_limit=0.05; "
        "SI units) over the platform's default washout; repeatable",
    )


def _source_options(p, csv: bool) -> None:
    p.add_argument(
        "--aircraft",
        choices=sorted(AIRCRAFT),
        help=f"JSBSim aircraft; alone it flies the {DEFAULT_MANOEUVRE}",
    )
    p.add_argument(
        "--manoeuvre",
        choices=list(MANOEUVRES),
        help=f"the manoeuvre (default: {DEFAULT_MANOEUVRE})",
        default=None,
    )
    p.add_argument("--duration", type=float, help="seconds to fly (default: the manoeuvre's)")
    p.add_argument("--rate", type=float, default=120.0, help="JSBSim rate [Hz] (default 120)")
    if csv:
        p.add_argument(
            "--csv",
            metavar="FILE.csv",
            help="recorded motion instead of JSBSim (docs/cueing.md)",
        )


def _motion(args) -> AircraftMotion:
    csv = getattr(args, "csv", None)
    if csv and args.aircraft:
        raise ValueError("give either --csv or --aircraft, not both")
    if csv:
        return AircraftMotion.from_csv(csv)
    if not args.aircraft:
        raise ValueError(
            "give --aircraft ("
            + ", ".join(sorted(AIRCRAFT))
            + ")"
            + (" or --csv" if hasattr(args, "csv") else "")
        )
    return fly(args.aircraft, args.manoeuvre, duration=args.duration, rate=args.rate)


def cmd_fly(args) -> int:
    """`hexapilot fly`: record a JSBSim manoeuvre to a motion CSV; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).
    """
    out = Path(args.out)
    if out.exists() and not args.overwrite:
        raise ValueError(f"{out} exists (use --overwrite)")
    m = _motion(args)
    m.to_csv(out)
    print(
        f"{m.source['aircraft']} {m.source['manoeuvre']}: {m.t.size} samples over {m.duration:g} s at "
        f"{m.source['rate_hz']:g} Hz; wrote {out}"
    )
    return 0


def washout_from_settings(items, base=None) -> ClassicalWashout:
    """A ClassicalWashout from NAME=VALUE strings over the flat parameter names.

    Parameters
    ----------
    items : sequence of str
        ``NAME=VALUE`` settings over ``ClassicalWashout.parameter_names``.
    base : ClassicalWashout, optional
        The values not set (default ``ClassicalWashout()``).
    """
    names = list(ClassicalWashout.parameter_names)
    v = (ClassicalWashout() if base is None else base).to_vector()
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or name.strip() not in names:
            raise ValueError(
                f"--set {item!r}: expected NAME=VALUE with NAME one of {', '.join(names)}"
            )
        try:
            v[names.index(name.strip())] = float(value)
        except ValueError:
            raise ValueError(f"--set {item!r}: {value!r} is not a number") from None
    return ClassicalWashout.from_vector(v)


def _report(r, motion, washout, meta, wall, figures, platform_name="prototype") -> str:
    m = r.metrics
    src = motion.source
    what = (
        f"{src.get('aircraft')} {src.get('manoeuvre')} (JSBSim {src.get('jsbsim')})"
        if "aircraft" in src
        else f"recorded motion {src.get('file', '')}"
    )
    lines = [
        f"# Motion cueing: {what}",
        "",
        f"Status: **{r.status}**" + (f" ({r.message})" if r.status != "ok" else "") + ".",
        (
            f"{r.t.size} samples at dt = {r.settings['dt']:g} s; head at {r.settings['head']} m in the platform's "
            f"frame; platform {platform_name}; controller {r.settings['controller']}; wall time {wall:.3f} s."
        ),
        "",
        (
            "Frames, models and metrics are defined in docs/cueing.md. Perceived errors are in units of the "
            "perception thresholds."
        ),
        "",
        "| channel | RMS perceived error [thresholds] | false-cue time [s] | shape correlation |",
        "| --- | ---: | ---: | ---: |",
    ]
    for i, c in enumerate(CHANNELS):
        lines.append(
            f"| {c} | {m.rms_error[i]:.3g} | {m.false_cue_time[i]:.3g} | {m.correlation[i]:.3f} |"
        )
    lines += ["", "| pose axis | share of its range used |", "| --- | ---: |"]
    lines += [f"| {a} | {m.workspace_used[i]:.3f} |" for i, a in enumerate(POSE_AXES)]
    lines += [
        "",
        f"Peak crank torques [N m]: {', '.join(f'{x:.3g}' for x in m.peak_torque)}.",
        f"Cost (mean over channels of RMS error + false-cue share): **{m.cost:.4g}**.",
        "",
        "## Washout parameters",
        "",
        "| parameter | value |",
        "| --- | ---: |",
    ]
    lines += [
        f"| {k} | {v:.6g} |" for k, v in zip(ClassicalWashout.parameter_names, washout.to_vector())
    ]
    if figures:
        lines += ["", "## Figures", ""] + [
            f"![{p.stem}]({p.name})" for p in figures if p.suffix == ".png"
        ]
        lines += [f"- [{p.name}]({p.name})" for p in figures if p.suffix == ".gif"]
    return "\n".join(lines) + "\n"


def platform_name(platform, given: str | None) -> str:
    """How a report names the platform: its preset's name, and the file it came from if any.

    Parameters
    ----------
    platform : Platform
    given : str or None
        The ``--platform`` value.
    """
    name = platform.preset_name
    return name if given is None or given == name else f"{name} (from {given})"


def cmd_cue(args) -> int:
    """`hexapilot cue`: a manoeuvre or CSV through washout and loop into a run folder.

    Returns the exit code (0 if the run is ok, 1 if it ended with a failure status).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).
    """
    platform = platform_from_arg(args.platform)
    washout = washout_from_settings(args.set, default_washout(platform))
    head = None
    if args.head:
        head = [float(x) for x in args.head.split(",")]
        if len(head) != 3:
            raise ValueError(f"--head must be X,Y,Z, got {args.head!r}")
    motion = _motion(args)
    params = {
        "source": dict(motion.source),
        "platform": args.platform or "prototype",
        "dt": args.dt,
        "head": head,
        "washout": dict(zip(ClassicalWashout.parameter_names, map(float, washout.to_vector()))),
    }
    meta = hio.make_meta("cue", None, params)
    with hio.RunFolder(args.out, meta, overwrite=args.overwrite) as run:
        t0 = time.perf_counter()
        r = cue(motion, washout=washout, platform=platform, dt=args.dt, head=head)
        wall = time.perf_counter() - t0
        motion.to_csv(run.path("motion.csv"))
        hio.write_json(
            run.path("metrics.json"),
            {
                "status": r.status,
                "failed_axis": r.failed_axis,
                "message": r.message,
                "wall_time_s": wall,
                **r.metrics.as_dict(),
            },
            meta,
        )
        series = {
            k: getattr(r, k)
            for k in [
                "t",
                "u",
                "u_dot",
                "u_ddot",
                "u_d",
                "u_d_dot",
                "u_d_ddot",
                "tau",
                "aircraft_force",
                "aircraft_rate",
                "platform_force",
                "platform_rate",
                "perceived_aircraft_force",
                "perceived_aircraft_rate",
                "perceived_platform_force",
                "perceived_platform_rate",
                "tilt",
                "tilt_rate",
                "tilt_target",
                "ranges",
            ]
        }
        hio.write_npz(run.path("series.npz"), series, meta)
        figures = []
        if not args.no_plots and r.t.size > 1:
            figures = _figures(r, washout, platform, run, meta, animation=not args.no_animation)
        hio.write_markdown(
            run.path("REPORT.md"),
            _report(
                r, motion, washout, meta, wall, figures, platform_name(platform, args.platform)
            ),
            meta,
        )
        out = run.out
    print(
        f"status {r.status}"
        + (f" ({r.message})" if r.status != "ok" else "")
        + f"; cost {r.metrics.cost:.4g}; "
        f"workspace used up to {np.max(r.metrics.workspace_used):.2f} of the range"
    )
    print(f"wrote {out}")
    return 0 if r.status == "ok" else 1


def _figures(r, washout, platform, run, meta, animation: bool):
    from hexapilot import plots as base_plots
    from hexapilot.cueing import plots

    home = np.asarray(platform.home_pose)
    made = [
        base_plots.save_figure(plots.plot_specific_force(r), run.path("specific_force.png"), meta),
        base_plots.save_figure(
            plots.plot_angular_velocity(r), run.path("angular_velocity.png"), meta
        ),
        base_plots.save_figure(plots.plot_perceived(r), run.path("perceived.png"), meta),
        base_plots.save_figure(
            plots.plot_tilt(r, washout.tilt_rate_limit), run.path("tilt.png"), meta
        ),
        base_plots.save_figure(plots.plot_workspace(r, home), run.path("workspace.png"), meta),
    ]
    if animation:
        from hexapilot import animate

        files = animate.write_animation(
            platform,
            r,
            run.tmp,
            n_snapshots=6,
            gif_frames=60,
            fps=15,
            meta=meta,
            title="platform under the washout",
        )
        made += [files["snapshots"], files["animation"]]
    return made
