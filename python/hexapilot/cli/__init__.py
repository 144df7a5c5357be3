"""The ``hexapilot`` command line: simulate, tune, reproduce, animate, export-mjcf, scenarios, fly, cue,
cue-all, omct.

Every command that writes results writes a run folder: the scenario used (``config.toml``),
results as CSV / npz / JSON, figures as PNG, and ``manifest.json`` last (with ``status``).
``simulate``, ``animate`` and ``reproduce`` write into a hidden ``.NAME.partial`` folder and
rename it to NAME at the end; ``tune`` writes in place (so that an interrupted run leaves its
checkpoint) and its manifest says ``running``, ``interrupted`` or ``complete``.

Degrees appear only here and in files meant for people (CSV, Markdown, plots); the library
works in radians. Bad input (scenario files, options) exits with code 2 and a message on
stderr naming the field; set HEXAPILOT_TRACEBACK=1 to see tracebacks.

See docs/cli.md.
"""

from __future__ import annotations

import argparse
import os
import sys

from hexapilot.cli.commands import (
    cmd_animate,
    cmd_export_mjcf,
    cmd_reproduce,
    cmd_scenarios,
    cmd_simulate,
)
from hexapilot.cli.options import (
    add_gains_options,
    add_out_options,
    add_scenario_options,
    eprint,
    floats,
    pair,
)
from hexapilot.cli.tune import cmd_tune
from hexapilot.cueing import commands as cueing_commands
from hexapilot.genes import CONTROLLERS
from hexapilot.io import CliError, version
from hexapilot.scenario import ScenarioError

__all__ = ["build_parser", "main"]


# --- parser ------------------------------------------------------------------------------------


def _add_simulate(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="run one scenario with given gains; print the metrics",
        description="Run one scenario with given gains: prints the cost (Eq. 39),"
        " max and RMS error per axis (angles in degrees) and the "
        "status; writes config.toml, metrics.json, series.csv/npz "
        "and simulation.png. Exit code 1 if the run failed.",
    )
    add_scenario_options(p)
    add_gains_options(p)
    add_out_options(p)
    p.add_argument("--no-plots", action="store_true", help="skip the figure")
    p.set_defaults(func=cmd_simulate)


def _add_tune(sub) -> None:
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
    p.add_argument("--optimizer", choices=("ga", "cmaes"), help="default: ga (Table I)")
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
        choices=("paper", "composite"),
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
        choices=("worst", "mean"),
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


def _add_reproduce(sub) -> None:
    p = sub.add_parser(
        "reproduce",
        help="the paper's Section 5 end to end, with REPORT.md",
        description="Tune CTC and NCT on paths 1-3 (Tables III-IV), draw Figs. "
        "3, 4, 6-12 and the cost landscape, and write REPORT.md "
        "setting the paper's claims beside ours.",
    )
    add_out_options(p)
    p.add_argument(
        "--quick",
        action="store_true",
        help="a run of a couple of minutes (population 20, 5 generations)",
    )
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--threads", type=int, metavar="N", help="evaluation threads")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    # Hidden options for tests and experiments.
    p.add_argument("--population", type=int, help=argparse.SUPPRESS)
    p.add_argument("--generations", type=int, help=argparse.SUPPRESS)
    p.add_argument("--t-span", type=float, help=argparse.SUPPRESS)
    p.add_argument("--landscape-grid", type=int, help=argparse.SUPPRESS)
    p.add_argument("--gif-frames", type=int, help=argparse.SUPPRESS)
    p.set_defaults(func=cmd_reproduce)


def _add_animate(sub) -> None:
    p = sub.add_parser(
        "animate",
        help="3D snapshots (Fig. 4-like) and an animated GIF",
        description="Simulate a scenario and draw the platform and its legs: "
        "snapshots.png (a grid of 9 frames; for the twist 1-5 the "
        "first phase, 6-9 its reverse) and animation.gif.",
    )
    add_scenario_options(p, default="twist")
    add_gains_options(p, required=False)
    add_out_options(p)
    p.add_argument("--frames", type=int, default=60, help="GIF frames (default 60)")
    p.add_argument("--fps", type=int, default=15, help="GIF frames per second (default 15)")
    p.add_argument("--snapshots", type=int, default=9, help="snapshot frames (default 9)")
    p.set_defaults(func=cmd_animate)


def _add_export_mjcf(sub) -> None:
    p = sub.add_parser(
        "export-mjcf",
        help="write the mechanism as a MuJoCo MJCF model",
        description="Write the platform (default: Platform(), or a "
        "scenario's plant) as MJCF for MuJoCo (hexapilot.mjcf).",
    )
    p.add_argument("--out", required=True, metavar="FILE.xml")
    p.add_argument("--scenario", metavar="NAME|FILE.toml", help="take the scenario's plant")
    p.add_argument("--platform-mass", type=float, metavar="KG")
    p.add_argument("--overwrite", action="store_true")
    p.set_defaults(func=cmd_export_mjcf)


def _add_scenarios(sub) -> None:
    p = sub.add_parser(
        "scenarios",
        help="list the built-in scenarios, or print one",
        description="Without NAME: list the built-in scenarios. With NAME "
        "(or a file): validate it and print its TOML.",
    )
    p.add_argument("name", nargs="?", metavar="NAME|FILE.toml")
    p.set_defaults(func=cmd_scenarios)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="hexapilot",
        description="Simulate and tune the 6-RSU motion platform of a flight simulator "
        "(computed-torque CTC and NCT controllers, pilot in the loop, GA tuning).",
        epilog="Units: SI; angles in degrees on the command line and in output tables. "
        "See docs/cli.md.",
    )
    ap.add_argument("--version", action="version", version=f"hexapilot {version()}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    _add_simulate(sub)
    _add_tune(sub)
    _add_reproduce(sub)
    _add_animate(sub)
    _add_export_mjcf(sub)
    _add_scenarios(sub)
    cueing_commands.register(sub)  # `fly`, `cue`, `cue-all` and `omct` (docs/cueing.md)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hexapilot`` console script. Returns the exit code:
    0 success, 1 a run that ended in failure (e.g. diverged), 2 bad input, 130 interrupted.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: sys.argv[1:]).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    debug = os.environ.get("HEXAPILOT_TRACEBACK", "") not in ("", "0")
    try:
        return int(args.func(args) or 0)
    except (ScenarioError, CliError) as exc:
        if debug:
            raise
        eprint(f"hexapilot {args.command}: error: {exc}")
        return 2
    except KeyboardInterrupt:
        eprint(f"hexapilot {args.command}: interrupted")
        return 130
    except BrokenPipeError:  # e.g. `hexapilot simulate ... | head`: the run itself is written
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except ValueError as exc:  # the library's own validation of a value we passed on
        if debug:
            raise
        eprint(f"hexapilot {args.command}: error: {exc}")
        return 2
    except OSError as exc:  # unwritable or missing folder, full disk, unreachable scheduler
        if debug:
            raise
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        eprint(f"hexapilot {args.command}: error: {exc.strerror or exc}{where}")
        return 2
    except MemoryError:
        if debug:
            raise
        eprint(
            f"hexapilot {args.command}: error: out of memory; ask for a smaller run "
            "(shorter --t-span, smaller population)"
        )
        return 2
