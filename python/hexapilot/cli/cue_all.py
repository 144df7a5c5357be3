"""``hexapilot cue-all``: default against tuned cueing, every shipped manoeuvre, every platform
preset (docs/cueing.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hexapilot import io as hio
from hexapilot.cueing.flight import AIRCRAFT, MANOEUVRES

__all__ = ["cmd_cue_all", "register"]


def register(sub) -> None:
    """Add the `cue-all` subcommand to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    from hexapilot._core import Platform
    from hexapilot.studies.cue_all import QUICK, SETTINGS_SCENARIO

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
    p.add_argument(
        "--mpc",
        action="store_true",
        help="add the model-predictive washout (MPCWashout's defaults), its future held and "
        "recorded (look-ahead), and its goals against the tuned classical washout; writes "
        "cue_all_mpc.csv too",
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
    from hexapilot._core import MPCWashout, Platform
    from hexapilot.plots import cueing as cueing_plots
    from hexapilot.scenario import MAX_POPULATION, load_scenario
    from hexapilot.studies import cue_all
    from hexapilot.studies.cue_all import SETTINGS_SCENARIO

    quick = cue_all.QUICK if args.quick else {}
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
    if settings["population"] is not None and settings["population"] > MAX_POPULATION:
        raise ValueError(
            f"--population: at most {MAX_POPULATION} (the scenarios' cap, "
            f"HEXAPILOT_MAX_POPULATION), got {settings['population']}"
        )
    duration = args.duration if args.duration is not None else quick.get("duration")
    if duration is not None and not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"--duration: must be > 0 s, got {duration}")
    platforms = list(args.platform or Platform.preset_names)
    names = list(args.manoeuvres or cue_all.shipped_manoeuvres())
    for option, given in (("--platform", platforms), ("--manoeuvres", names)):
        twice = sorted({x for x in given if given.count(x) > 1})
        if twice:
            raise ValueError(f"{option}: {', '.join(twice)} given more than once")
    for n in names:
        a, _, m = n.partition("/")
        if a not in AIRCRAFT or m not in MANOEUVRES:
            raise ValueError(
                f"--manoeuvres: {n!r} is not aircraft/manoeuvre of {sorted(AIRCRAFT)} x "
                f"{list(MANOEUVRES)}"
            )
    params = {
        "quick": args.quick,
        "mpc": args.mpc,
        "platforms": platforms,
        "manoeuvres": names,
        "duration": duration,
        **settings,
    }
    meta = hio.make_meta("cue-all", seed, params)
    with hio.RunFolder(args.out, meta, overwrite=args.overwrite) as run:
        with tempfile.TemporaryDirectory() as tmp:
            motions = cue_all.record_all(Path(tmp), names, duration)
            summary = cue_all.compare_all(
                motions,
                platforms,
                threads=args.threads,
                progress=not args.no_progress,
                mpc=MPCWashout() if args.mpc else None,
                **settings,
            )
            from hexapilot.studies.cueing_tune import MOTIONS_FOLDER

            for f in Path(tmp).iterdir():
                hio.write_atomic(run.path(MOTIONS_FOLDER, f.name), f.read_bytes())
        hio.write_json(run.path("cue_all.json"), summary.as_dict(), meta)
        hio.write_csv(run.path("cue_all.csv"), cue_all.CSV_HEADER, cue_all.csv_rows(summary), meta)
        if args.mpc:
            hio.write_csv(
                run.path("cue_all_mpc.csv"),
                cue_all.MPC_CSV_HEADER,
                cue_all.mpc_csv_rows(summary),
                meta,
            )
        figure = None
        if not args.no_plots:
            base_plots.save_figure(cueing_plots.plot_costs(summary), run.path("cost.png"), meta)
            figure = "cost.png"
        hio.write_markdown(run.path("REPORT.md"), cue_all.render_markdown(summary, figure), meta)
        out = run.out
    for r in summary.rows:
        print(
            f"{r.manoeuvre:<14} {r.platform:<10} default {r.default['cost']:.4g} "
            f"({r.default['status']})  tuned {r.tuned['cost']:.4g} ({r.tuned['status']})  "
            f"better {r.verdict}"
        )
        if r.goals is not None:
            g = r.goals
            print(
                f"{'':<14} {'':<10} MPC {r.mpc['cost']:.4g} ({r.mpc['status']})  look-ahead "
                f"{r.mpc_lookahead['cost']:.4g}  goals: cost {g['cost']}, range {g['range']}, "
                f"workspace {g['workspace']}"
            )
    print(f"wrote {out}/REPORT.md")
    return 0
