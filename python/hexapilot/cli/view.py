"""``hexapilot view``: the platform in 3-D and the cues at the head, in the browser, from a run
folder or live from the motion computer's telemetry (docs/viewer.md)."""

from __future__ import annotations

import sys
import time
import webbrowser

from hexapilot.cli.options import CliError, eprint

__all__ = ["DEFAULT_PORT", "DEFAULT_WAIT_S", "cmd_view", "register"]

#: The page's default port (viser's own default).
DEFAULT_PORT = 8080
#: Seconds a live view waits for the motion computer's first answer.
DEFAULT_WAIT_S = 10.0


def register(sub) -> None:
    """Add the `view` subcommand to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    p = sub.add_parser(
        "view",
        help="see the platform and the cues in the browser: a run folder, or live",
        description="Serve a page (on 127.0.0.1 unless --bind says otherwise) with the "
        "platform in 3-D, each leg coloured by its use of the limits, and strip charts of the "
        "motion at the pilot's head, the aircraft's and the platform's, both perceived, with "
        "the thresholds. RUN_FOLDER (written by cue, simulate, animate or reproduce, or a "
        "session serve --out recorded) is replayed with play, pause, speed and a time slider; the page's address takes "
        "?t=SECONDS (and &run=NAME for reproduce's runs). --live follows the motion "
        "computer's telemetry (docs/online.md). Exit code 2 for a port in use, a folder that "
        "is not a run folder, or a live address that does not answer within --wait.",
    )
    p.add_argument("folder", nargs="?", metavar="RUN_FOLDER", help="the run folder to replay")
    p.add_argument("--live", metavar="HOST:PORT", help="the motion computer's telemetry address")
    p.add_argument(
        "--port",
        type=int,
        default=DEFAULT_PORT,
        help=f"the page's port (default {DEFAULT_PORT}; 0: any free port)",
    )
    p.add_argument(
        "--bind",
        default="127.0.0.1",
        metavar="ADDR",
        help="the address to serve on (default 127.0.0.1: this machine only)",
    )
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.add_argument(
        "--wait",
        type=float,
        default=DEFAULT_WAIT_S,
        metavar="S",
        help=f"live: seconds to wait for the motion computer's answer (default {DEFAULT_WAIT_S:g})",
    )
    p.add_argument(
        "--duration", type=float, metavar="S", help="serve for S seconds, then stop (for scripts)"
    )
    p.set_defaults(func=cmd_view)


def _check(args) -> None:
    if (args.folder is None) == (args.live is None):
        raise CliError("give a RUN_FOLDER to replay or --live HOST:PORT, one of the two")
    if not 0 <= args.port <= 65535:
        raise CliError(f"--port must be in 0..65535, got {args.port}")
    for option, value in (("--wait", args.wait), ("--duration", args.duration)):
        if value is not None and not value > 0:
            raise CliError(f"{option} must be > 0 s, got {value}")


def cmd_view(args) -> int:
    """`hexapilot view`: serve the page until Ctrl-C (or --duration); returns the exit code.

    0 after a normal stop, 2 for bad input: a port in use, a folder that is not a run folder,
    a run folder with no motion to show (the page says why), a live address that does not
    answer within --wait.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).
    """
    from hexapilot.online.telemetry import parse_address
    from hexapilot.viewer.runfolder import NotARunFolder, open_run_folder

    _check(args)
    replay = address = None
    if args.folder is not None:
        try:
            replay = open_run_folder(args.folder)
        except NotARunFolder as exc:
            raise CliError(str(exc)) from None
    else:
        try:
            address = parse_address(args.live, "--live")
        except ValueError as exc:
            raise CliError(str(exc)) from None

    from hexapilot.viewer.app import PortInUse, Viewer

    try:
        viewer = Viewer(args.bind, args.port)
    except PortInUse as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(f"--bind {args.bind}: cannot serve there: {exc.strerror or exc}") from None
    code = 0
    try:
        if replay is not None:
            viewer.replay(replay)
            if replay.message is not None:
                eprint(f"hexapilot view: {args.folder}: {replay.message}")
                code = 2
        else:
            live = viewer.live(address)
        print(f"hexapilot view: serving {viewer.url} (Ctrl-C to stop)", flush=True)
        if not args.no_browser:
            webbrowser.open(viewer.url)
        if address is not None:
            t0 = time.monotonic()
            viewer.run(
                duration=args.wait,
                until=lambda: live.subscriber.platform is not None,
            )
            if live.subscriber.platform is None:
                why = live.waiting_text()
                raise CliError(f"--live {args.live}: no answer within {args.wait:g} s ({why})")
            if args.duration is not None:
                args.duration = max(0.0, args.duration - (time.monotonic() - t0))
        viewer.run(duration=args.duration)
    except KeyboardInterrupt:
        print("hexapilot view: stopped", file=sys.stderr)
    finally:
        viewer.stop()
    return code
