"""``hexapilot reproduce``: the paper's Section 5 end to end, and REPORT.md (docs/cli.md)."""

from __future__ import annotations

import argparse

from hexapilot.cli.options import add_out_options

__all__ = ["cmd_reproduce", "register"]


def cmd_reproduce(args) -> int:
    """``hexapilot reproduce``: the paper's Section 5 end to end (:mod:`hexapilot.studies.reproduce`).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from hexapilot.studies import reproduce

    return reproduce.run(args)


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
