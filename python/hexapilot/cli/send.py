"""The command `hexapilot send` (registered by hexapilot.cli): a host that streams a recorded
motion to a motion computer in real time."""

from __future__ import annotations

from hexapilot.cli.options import CliError, eprint
from hexapilot.online.computer import FORMATS
from hexapilot.online.host import load_motion, parse_address, send_motion


def register(sub) -> None:
    """Add the `send` subcommand to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    p = sub.add_parser(
        "send",
        help="stream a recorded motion to a motion computer in real time",
        description="Stream a recorded aircraft motion (a motion CSV, a `hexapilot cue` run folder "
        "or a recorded session) to `hexapilot serve` in real time, as FlightGear's native FDM "
        "packet or hexapilot's MDA packet (which also asks to engage first and to park last).",
    )
    p.add_argument(
        "source", metavar="SOURCE", help="a motion CSV, a cue run folder or a recorded session"
    )
    p.add_argument(
        "--to", required=True, metavar="HOST:PORT", help="the motion computer's --listen"
    )
    p.add_argument(
        "--format", choices=FORMATS, default="fgnetfdm", help="the packets (default fgnetfdm)"
    )
    p.add_argument(
        "--rate", type=float, default=60.0, metavar="HZ", help="packets per second (default 60)"
    )
    p.add_argument(
        "--no-engage", action="store_true", help="hexapilot packets: do not ask to engage or park"
    )
    p.set_defaults(func=cmd_send)


def cmd_send(args) -> int:
    """`hexapilot send`: returns the exit code (0 sent, 2 bad input).

    Parameters
    ----------
    args : argparse.Namespace
    """
    try:
        parse_address(args.to, "--to")
        motion = load_motion(args.source)
    except (ValueError, FileNotFoundError) as exc:
        raise CliError(str(exc)) from None
    n = send_motion(
        motion, args.to, args.format, args.rate, engage=not args.no_engage, park=not args.no_engage
    )
    eprint(
        f"hexapilot send: {n} packets ({motion.duration:.2f} s at {args.rate:g} Hz) to {args.to}"
    )
    return 0
