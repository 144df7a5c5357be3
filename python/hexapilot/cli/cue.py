"""The commands `hexapilot fly` and `hexapilot cue` (registered by hexapilot.cli).

Compute first, render second: ``cmd_cue`` runs :func:`~hexapilot.cueing.cue`, then writes the
run folder (REPORT.md, metrics.json, series.npz, motion.csv, figures, an animation).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from hexapilot import io as hio
from hexapilot._core import ClassicalWashout, MPCWashout
from hexapilot.cli.options import add_platform_option, platform_from_arg
from hexapilot.cueing.chain import (
    ANGLE_PARAMETERS,
    SERIES,
    check_head,
    check_run,
    cue,
    default_washout,
    washout_settings,
)
from hexapilot.cueing.flight import AIRCRAFT, DEFAULT_MANOEUVRE, MANOEUVRES, fly
from hexapilot.cueing.motion import AircraftMotion
from hexapilot.online.host import fly_live
from hexapilot.studies import cue as cue_study


def register(sub) -> None:
    """Add the `fly` and `cue` subcommands to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    p = sub.add_parser(
        "fly",
        help="fly a JSBSim manoeuvre and record it to CSV",
        description="Fly a trimmed manoeuvre in JSBSim (hexapilot[aircraft]) and write the "
        "motion at the pilot's head (pilot's frame) as CSV (docs/cueing.md); or, with --live, fly "
        "it in real time with JSBSim sending FlightGear's native FDM packet to a motion computer "
        "(docs/online.md).",
    )
    _source_options(p, csv=False)
    out = p.add_mutually_exclusive_group(required=True)
    out.add_argument("--out", metavar="FILE.csv")
    out.add_argument(
        "--live",
        metavar="HOST:PORT",
        help="fly in real time, JSBSim sending FlightGear's packet here (`hexapilot serve`)",
    )
    p.add_argument(
        "--live-rate",
        type=float,
        default=60.0,
        metavar="HZ",
        help="--live: packets per second (default 60)",
    )
    p.add_argument("--overwrite", action="store_true")
    p.set_defaults(func=cmd_fly)

    p = sub.add_parser(
        "cue",
        help="aircraft motion through washout and loop to what the pilot perceives",
        description="Run the cueing chain (classical or model-predictive washout, closed loop, "
        "head motion, vestibular models) on a JSBSim manoeuvre or a CSV; write a run folder.",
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
    _washout_option(p)
    p.add_argument("--out", required=True, metavar="DIR", help="the run folder to write")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace DIR if it exists (only once the new run is complete)",
    )
    p.set_defaults(func=cmd_cue)


def _washout_option(p) -> None:
    p.add_argument(
        "--washout",
        choices=["classical", "mpc"],
        default="classical",
        help="classical (the platform's preset washout) or mpc (MPCWashout's defaults, "
        "model-predictive, the aircraft's future held constant; --set then names its "
        "parameters, e.g. horizon_steps=20, lookahead=1 for the recorded future)",
    )


def washout_from_args(args, platform):
    """The washout of ``--washout`` and ``--set`` (:func:`washout_from_settings`) on ``platform``.

    Parameters
    ----------
    args : argparse.Namespace
        With ``washout`` ("classical" or "mpc") and ``set``.
    platform : Platform
        Its preset's washout is the classical base.
    """
    base = MPCWashout() if args.washout == "mpc" else default_washout(platform)
    return washout_from_settings(args.set, base)


def _set_option(p) -> None:
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a washout parameter by its flat name over the platform's default washout, e.g. "
        "hp_frequency_x=3 (rad/s), tilt_rate_limit=2.5 (deg/s); angles and angular rates ("
        + ", ".join(ANGLE_PARAMETERS)
        + ") in degrees and deg/s, everything else SI; repeatable",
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
    for option, value in (("--duration", args.duration), ("--rate", args.rate)):
        if value is not None and not (np.isfinite(value) and value > 0):
            raise ValueError(f"{option} must be > 0, got {value}")
    return fly(args.aircraft, args.manoeuvre, duration=args.duration, rate=args.rate)


def cmd_fly(args) -> int:
    """`hexapilot fly`: record a JSBSim manoeuvre to a motion CSV; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).
    """
    if args.live:
        return _fly_live(args)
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


def _fly_live(args) -> int:
    if not args.aircraft:
        raise ValueError("give --aircraft (" + ", ".join(sorted(AIRCRAFT)) + ")")
    if not args.live_rate > 0:
        raise ValueError(f"--live-rate must be > 0 Hz, got {args.live_rate}")
    n = fly_live(
        args.aircraft,
        args.live,
        args.manoeuvre,
        duration=args.duration,
        rate=args.live_rate,
        model_rate=args.rate,
    )
    print(
        f"{args.aircraft}: flew {n} JSBSim steps in real time, FlightGear packets at "
        f"{args.live_rate:g} Hz to {args.live}"
    )
    return 0


def washout_from_settings(items, base=None):
    """A washout from NAME=VALUE strings over its flat parameter names (angles in degrees, as
    :data:`~hexapilot.cueing.chain.ANGLE_PARAMETERS` names them).

    Parameters
    ----------
    items : sequence of str
        ``NAME=VALUE`` settings over the washout's ``parameter_names``.
    base : ClassicalWashout or MPCWashout, optional
        The values not set, and the kind (default ``ClassicalWashout()``).
    """
    base = ClassicalWashout() if base is None else base
    kind = type(base)
    names = list(kind.parameter_names)
    v = base.to_vector()
    seen = set()
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or name not in names:
            raise ValueError(
                f"--set {item!r}: expected NAME=VALUE with NAME one of {', '.join(names)}"
            )
        if name in seen:
            raise ValueError(f"--set {name}: given more than once")
        seen.add(name)
        try:
            x = float(value)
        except ValueError:
            raise ValueError(f"--set {item!r}: {value!r} is not a number") from None
        if not np.isfinite(x):
            raise ValueError(f"--set {item!r}: {value!r} is not a finite number")
        v[names.index(name)] = np.radians(x) if name in ANGLE_PARAMETERS else x
    try:
        return kind.from_vector(v)
    except ValueError as e:  # name the option, and an angle as it was given, in degrees
        given = [n for n in seen if n in ANGLE_PARAMETERS and n in str(e)]
        said = "".join(
            f" ({n} was given as {np.degrees(v[names.index(n)]):g} {ANGLE_PARAMETERS[n]})"
            for n in given
        )
        raise ValueError(f"--set: {e}{said}") from None


def cmd_cue(args) -> int:
    """`hexapilot cue`: a manoeuvre or CSV through washout and loop into a run folder.

    Returns the exit code (0 if the run is ok, 1 if it ended with a failure status).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).
    """
    platform = platform_from_arg(args.platform)
    washout = washout_from_args(args, platform)
    head = None
    if args.head:
        try:
            head = check_head([float(x) for x in args.head.split(",")]).tolist()
        except ValueError:
            raise ValueError(f"--head must be X,Y,Z in metres, got {args.head!r}") from None
    motion = _motion(args)
    check_run(motion, washout, args.dt, "--dt")  # every refusal before the folder is opened
    params = {
        "source": dict(motion.source),
        "platform": args.platform or "prototype",
        "dt": args.dt,
        "head": head,
        "washout_kind": args.washout,
        "washout": washout_settings(washout),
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
                **({"mpc": r.settings["mpc"]} if "mpc" in r.settings else {}),
            },
            meta,
        )
        series = {k: getattr(r, k) for k in (*SERIES, "ranges")}
        hio.write_npz(run.path("series.npz"), series, meta)
        figures = []
        if not args.no_plots and r.t.size > 1:
            figures = cue_study.write_figures(
                r, washout, platform, run, meta, animation=not args.no_animation
            )
        hio.write_markdown(
            run.path("REPORT.md"),
            cue_study.report(
                r,
                motion,
                washout,
                meta,
                wall,
                figures,
                cue_study.platform_name(platform, args.platform),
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
