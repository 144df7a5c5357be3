"""``hexapilot reproduce``: the paper's Section 5 end to end, and REPORT.md (docs/cli.md)."""

from __future__ import annotations

import argparse

from hexapilot._core import Pilot
from hexapilot.cli.options import CliError, add_out_options
from hexapilot.paper import TABLE_I
from hexapilot.studies.reproduce.settings import Settings

__all__ = ["cmd_reproduce", "register", "settings_from_args"]


def cmd_reproduce(args) -> int:
    """``hexapilot reproduce``: the paper's Section 5 end to end (:mod:`hexapilot.studies.reproduce`).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from hexapilot.studies import reproduce

    return reproduce.run(settings_from_args(args), args.out, overwrite=args.overwrite)


def register(sub) -> None:
    """Add the `reproduce` subcommand to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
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


def settings_from_args(args) -> Settings:
    """The settings of ``hexapilot reproduce`` from its options, checked (CliError).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``hexapilot reproduce``.
    """
    quick = bool(args.quick)
    s = Settings(
        quick=quick,
        seed=int(args.seed),
        population=args.population
        if args.population is not None
        else (20 if quick else TABLE_I["population"]),
        generations=args.generations
        if args.generations is not None
        else (5 if quick else TABLE_I["generations"]),
        t_span=args.t_span,
        landscape_grid=args.landscape_grid
        if args.landscape_grid is not None
        else (11 if quick else 21),
        gif_frames=args.gif_frames if args.gif_frames is not None else (24 if quick else 60),
        threads=args.threads,
        progress=not args.no_progress,
    )
    if s.population < 2 or s.generations < 0:
        raise CliError(
            f"--population must be >= 2 and --generations >= 0, got "
            f"{s.population} and {s.generations}"
        )
    if s.threads is not None and s.threads < 1:
        raise CliError(f"--threads must be >= 1, got {s.threads}")
    if s.landscape_grid < 2 or s.gif_frames < 2:
        raise CliError("--landscape-grid and --gif-frames must be >= 2")
    delay = Pilot().delay  # the default pilot's, which the pilot-aware runs use
    if s.t_span is not None and s.t_span <= delay:
        raise CliError(f"--t-span must be longer than the pilot's {delay:g} s delay")
    return s
