"""The command `hexapilot serve` (registered by hexapilot.cli): the motion computer.

It runs the C++ loop thread (docs/online.md) until ``--duration`` or Ctrl-C, parks the
platform, then exits; with ``--out`` it records the session into a run folder written in
place (so that a killed session keeps its data).
"""

from __future__ import annotations

import sys

from hexapilot import io as hio
from hexapilot._core import MPCWashout
from hexapilot.cli.options import CliError, add_platform_option, eprint, platform_from_arg
from hexapilot.online.computer import DEFAULT_SETTINGS, FORMATS, make_computer, run_session
from hexapilot.online.host import parse_address
from hexapilot.online.telemetry import DEFAULT_RATE_HZ, MAX_RATE_HZ
from hexapilot.online.telemetry_server import TelemetryServer


def register(sub) -> None:
    """Add the `serve` subcommand to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    d = DEFAULT_SETTINGS
    p = sub.add_parser(
        "serve",
        help="run the motion computer: host motion in over UDP, platform commands out at 1 kHz",
        description="The motion computer (docs/online.md): reads the host's packets (FlightGear's "
        "native FDM v24 or hexapilot's own) on --listen, cues and drives the platform at --rate in "
        "a real-time C++ thread, keeps it in its envelope, sends a command packet per tick to "
        "--send. Ctrl-C parks the platform before it exits.",
    )
    p.add_argument(
        "--listen",
        default="127.0.0.1:5500",
        metavar="HOST:PORT",
        help="where the host's packets come (default 127.0.0.1:5500)",
    )
    p.add_argument(
        "--format",
        choices=FORMATS,
        default="fgnetfdm",
        help="the host's packets (default fgnetfdm: FlightGear's native FDM v24)",
    )
    p.add_argument(
        "--mode",
        choices=("mda", "dof"),
        default="mda",
        help="mda: the host sends aircraft motion, the computer cues (default); dof: poses",
    )
    p.add_argument(
        "--send", metavar="HOST:PORT", default="", help="the command stream's destination"
    )
    p.add_argument(
        "--rate",
        type=float,
        default=d["rate"],
        metavar="HZ",
        help=f"the loop's rate (default {d['rate']:g} Hz)",
    )
    add_platform_option(p, help_tail="; default prototype")
    p.add_argument("--out", metavar="DIR", help="record the session into this run folder")
    p.add_argument("--overwrite", action="store_true", help="replace DIR if it exists")
    p.add_argument("--duration", type=float, metavar="S", help="park and stop after S seconds")
    p.add_argument(
        "--upsampling",
        choices=("hold", "linear"),
        default=d["upsampling"],
        help="the host's samples at the loop's rate (docs/online.md; default hold)",
    )
    p.add_argument(
        "--watchdog",
        type=float,
        default=d["watchdog_time"],
        metavar="S",
        help=f"host data older than this fades out and parks (default {d['watchdog_time']:g} s)",
    )
    p.add_argument(
        "--engage-after",
        type=int,
        default=d["engage_after"],
        metavar="N",
        help=f"FlightGear hosts: engage after N valid packets in a row (default {d['engage_after']})",
    )
    p.add_argument(
        "--no-auto-engage",
        action="store_true",
        help="never engage by itself (FlightGear hosts then cannot engage it)",
    )
    p.add_argument(
        "--park-on-limit",
        action="store_true",
        help="a command beyond the envelope parks (a fault) instead of being limited",
    )
    p.add_argument(
        "--actuator-delay",
        type=float,
        metavar="S",
        help="drive the simulated actuators (a pure delay, see --actuator-bandwidth) "
        "instead of the simulated mechanism",
    )
    p.add_argument(
        "--actuator-bandwidth",
        type=float,
        metavar="HZ",
        help="the simulated actuators' first-order lag (0: none)",
    )
    p.add_argument(
        "--washout",
        choices=("classical", "mpc"),
        default="classical",
        help="classical (the platform's preset washout, default) or mpc (MPCWashout's "
        "defaults: the model-predictive washout, its solves on a thread of their own)",
    )
    p.add_argument(
        "--no-realtime", action="store_true", help="do not ask for SCHED_FIFO and mlockall"
    )
    p.add_argument(
        "--telemetry",
        metavar="HOST:PORT",
        default="",
        help="serve the viewers' telemetry there (hexapilot view --live HOST:PORT; default none)",
    )
    p.add_argument(
        "--telemetry-rate",
        type=float,
        default=DEFAULT_RATE_HZ,
        metavar="HZ",
        help=f"the most telemetry frames a viewer gets per second (default {DEFAULT_RATE_HZ:g}, "
        f"at most {MAX_RATE_HZ:g})",
    )
    p.add_argument("--quiet", action="store_true", help="no status line")
    p.set_defaults(func=cmd_serve)


def _settings(args) -> dict:
    s = {
        "rate": args.rate,
        "mode": args.mode,
        "upsampling": args.upsampling,
        "watchdog_time": args.watchdog,
        "park_on_command": args.park_on_limit,
    }
    if args.format == "fgnetfdm" or args.engage_after != DEFAULT_SETTINGS["engage_after"]:
        s["engage_after"] = 0 if args.no_auto_engage else args.engage_after
    return s


def _telemetry(args, computer, platform) -> TelemetryServer | None:
    """The viewers' telemetry end on ``--telemetry``, started (None without the option)."""
    if not args.telemetry:
        return None
    try:
        server = TelemetryServer(
            computer,
            platform,
            args.telemetry,
            rate=args.telemetry_rate,
            mode=args.mode,
            watchdog_time=args.watchdog,
        )
    except ValueError as exc:  # a port in use
        raise CliError(str(exc)) from None
    return server.start()


def _actuator(args) -> dict | None:
    if args.actuator_delay is None and args.actuator_bandwidth is None:
        return None
    return {"delay": args.actuator_delay or 0.0, "bandwidth": args.actuator_bandwidth or 0.0}


def _status_line(computer):
    def show():
        age = computer.host_age
        age_text = "none" if age == float("inf") else f"{age:.2f} s"
        sys.stderr.write(
            f"\r{computer.state:9s} ticks {computer.ticks:9d}  host age {age_text:>8s}  "
        )
        sys.stderr.flush()

    return show


def _solver_line(summary) -> str:
    solver = summary.get("washout", {}).get("solver")
    if not solver:
        return ""
    return (
        f"MPC {solver['solves']} solves, p99 {solver['solve_us']['p99']} us, "
        f"{solver['late']} late, {solver['failures']} failed; "
    )


def cmd_serve(args) -> int:
    """`hexapilot serve`: run the motion computer; returns the exit code (0 parked, 1 ended
    in a fault or could not park, 2 bad input).

    Parameters
    ----------
    args : argparse.Namespace
    """
    for option in ("listen", "send"):
        value = getattr(args, option)
        if value:
            try:
                parse_address(value, f"--{option}")
            except ValueError as exc:
                raise CliError(str(exc)) from None
    if args.duration is not None and not args.duration > 0:
        raise CliError(f"--duration must be > 0 s, got {args.duration}")
    if args.telemetry:
        try:
            parse_address(args.telemetry, "--telemetry")
        except ValueError as exc:
            raise CliError(str(exc)) from None
    if not 0.0 < args.telemetry_rate <= MAX_RATE_HZ:
        raise CliError(
            f"--telemetry-rate must be in (0, {MAX_RATE_HZ:g}] Hz, got {args.telemetry_rate:g}"
        )
    platform = platform_from_arg(args.platform)
    platform_name = args.platform or "prototype"
    settings, actuator = _settings(args), _actuator(args)
    # The platform's name in the manifest too: a session killed before its first session.json
    # still says what it ran (hexapilot view).
    meta = hio.make_meta(
        "serve",
        None,
        {"listen": args.listen, "send": args.send, "platform": platform_name, **settings},
    )

    def run(out: str) -> int:
        try:
            computer = make_computer(
                platform,
                args.listen,
                format=args.format,
                send=args.send,
                out=out,
                actuator=actuator,
                washout=MPCWashout() if args.washout == "mpc" else None,
                realtime=not args.no_realtime,
                platform_name=platform_name,
                **settings,
            )
        except RuntimeError as exc:  # a socket that cannot be opened (port in use, no such address)
            raise CliError(str(exc)) from None
        if not args.quiet:
            eprint(
                f"hexapilot serve: listening on {args.listen} ({args.format}, {args.mode}); "
                + (f"telemetry on {args.telemetry}; " if args.telemetry else "")
                + "Ctrl-C parks and exits"
            )
        telemetry = _telemetry(args, computer, platform)
        try:
            result = run_session(
                computer, args.duration, None if args.quiet else _status_line(computer)
            )
        finally:
            if telemetry is not None:
                telemetry.close()
        if not args.quiet:
            sys.stderr.write("\n")
        s = result.summary
        eprint(
            f"hexapilot serve: {s['ticks']} ticks, {s['deadline_misses']} deadline misses, "
            f"tick p99 {s['tick_us']['p99']} us, latency p99 {s['latency_us']['p99']} us; "
            + _solver_line(s)
            + f"ended {result.state}"
            + (" (interrupted)" if result.interrupted else "")
        )
        return 0 if result.parked and result.state == "settled" else 1

    if not args.out:
        return run("")
    with hio.RunFolder(args.out, meta, overwrite=args.overwrite, in_place=True) as folder:
        folder.start()
        code = run(str(folder.tmp))
    return code
