"""The motion computer from Python (docs/online.md): build it, run a session, park on the way out.

The loop itself is C++ (``_core.MotionComputer``: its own thread, no Python and no GIL in a
tick); this module only builds it from a platform, the platform's cueing defaults and the
settings, and runs a session: start, wait (the GIL released), and on Ctrl-C or at the end of
the duration ask for a park and wait until the platform has settled (or faulted) before the
loop stops.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from hexapilot import _core
from hexapilot.cueing.chain import default_controller, default_washout
from hexapilot.io import jsonable

__all__ = [
    "DEFAULT_SETTINGS",
    "FORMATS",
    "SessionResult",
    "make_computer",
    "make_replay",
    "park_and_stop",
    "replay_session",
    "run_session",
    "session_platform",
    "washout_kind",
]

#: The host packet formats: FlightGear's native FDM (v24) and hexapilot's own.
FORMATS = ("fgnetfdm", "hexapilot")
#: The C++ defaults of every setting, by the keyword names the computer takes (one owner: the
#: core's structs).
DEFAULT_SETTINGS = dict(_core.motion_settings_defaults())
#: The longest a park may take before the loop is stopped anyway [s] (beyond any profile the
#: default bounds give for the shipped platforms, and the fade).
PARK_TIMEOUT_S = 30.0


def _settings(format: str, settings: Mapping) -> dict:
    if format not in FORMATS:
        raise ValueError(f"format must be one of {', '.join(FORMATS)}, got {format!r}")
    unknown = sorted(set(settings) - set(DEFAULT_SETTINGS))
    if unknown:
        raise ValueError(
            f"unknown motion computer setting(s) {', '.join(unknown)}; known: {', '.join(DEFAULT_SETTINGS)}"
        )
    s = {"format": format, **settings}
    # FlightGear cannot send an engage command: it engages by itself unless told otherwise;
    # a hexapilot host engages by command unless an automatic engage is asked for.
    if format == "hexapilot" and "engage_after" not in settings:
        s["engage_after"] = 0
    return s


def make_computer(
    platform,
    listen: str,
    *,
    format: str = "fgnetfdm",
    send: str = "",
    out: str = "",
    controller=None,
    washout=None,
    actuator: Mapping | None = None,
    washout_fault: Mapping | None = None,
    realtime: bool = True,
    platform_name: str = "",
    meta: Mapping | None = None,
    **settings,
):
    """A motion computer, its sockets open, not started.

    Parameters
    ----------
    platform : Platform
        The mechanism (the simulated plant, the envelope's limits and its park pose).
    listen : str
        ``HOST:PORT`` the host's packets come to (port 0: any free port, see ``.port``).
    format : {"fgnetfdm", "hexapilot"}
        The host's packets.
    send : str
        ``HOST:PORT`` of the command stream ("" none).
    out : str
        The session folder to record into (it must exist; "" records nothing).
    controller : Controller, optional
        Default :func:`~hexapilot.cueing.chain.default_controller` of the platform.
    washout : ClassicalWashout or MPCWashout, optional
        Any washout of the cueing pipeline (an MPCWashout solves on a thread of its own,
        docs/online.md); default :func:`~hexapilot.cueing.chain.default_washout` of the
        platform.
    actuator : mapping, optional
        The simulated drive instead of the simulated mechanism: ``delay`` [s], ``bandwidth``
        [Hz], ``fail_after`` (ticks).
    washout_fault : mapping, optional
        A test double: the washout fails on cue (``kind`` "failed" or "nonfinite", ``at`` its
        step since a reset, ``count``, ``every_reset``); docs/online.md, "Washout failures".
    realtime : bool
        Ask for SCHED_FIFO and mlockall (refused: said once, it runs anyway).
    platform_name : str
        For session.json.
    meta : mapping, optional
        Stamped into session.json's ``settings`` beside the settings themselves.
    **settings
        Any of :data:`DEFAULT_SETTINGS` (rate, mode, upsampling, watchdog_time, ...).

    Returns
    -------
    _core.MotionComputer
    """
    s = _settings(format, settings)
    controller = default_controller(platform) if controller is None else controller
    washout = default_washout(platform) if washout is None else washout
    record = {
        **DEFAULT_SETTINGS,
        **s,
        "actuator": dict(actuator) if actuator else None,
        "washout": washout_kind(washout),
        "washout_fault": dict(washout_fault) if washout_fault else None,
    }
    if isinstance(washout, _core.MPCWashout):
        record["mpc"] = washout.to_dict()  # what a replay rebuilds the MPC from
    # What a replay needs to rebuild the computer: the platform itself, beside the caller's meta.
    record["meta"] = {"platform": platform.to_dict(), **dict(meta or {})}
    return _core.MotionComputer(
        platform,
        controller,
        washout,
        listen,
        send=send,
        out=str(out),
        realtime=realtime,
        actuator=dict(actuator) if actuator else None,
        washout_fault=dict(washout_fault) if washout_fault else None,
        settings_json=json.dumps(jsonable(record), allow_nan=False),
        platform_name=platform_name,
        **s,
    )


def make_replay(
    platform,
    *,
    format: str = "fgnetfdm",
    controller=None,
    washout=None,
    actuator=None,
    washout_fault=None,
    **settings,
):
    """The computer's tick stepped by hand (``_core.MotionReplay``), for replaying a session.

    Parameters
    ----------
    platform : Platform
    format : {"fgnetfdm", "hexapilot"}
    controller : Controller, optional
    washout : ClassicalWashout, optional
    actuator : mapping, optional
    washout_fault : mapping, optional
    **settings
        As :func:`make_computer`.
    """
    s = _settings(format, settings)
    controller = default_controller(platform) if controller is None else controller
    washout = default_washout(platform) if washout is None else washout
    return _core.MotionReplay(
        platform,
        controller,
        washout,
        actuator=dict(actuator) if actuator else None,
        washout_fault=dict(washout_fault) if washout_fault else None,
        **s,
    )


def washout_kind(washout) -> str:
    """The name a session records for its washout: "classical" or "mpc".

    Parameters
    ----------
    washout : ClassicalWashout or MPCWashout

    Returns
    -------
    str
    """
    if isinstance(washout, _core.ClassicalWashout):
        return "classical"
    if isinstance(washout, _core.MPCWashout):
        return "mpc"
    raise TypeError(
        f"washout must be a ClassicalWashout or an MPCWashout, got {type(washout).__name__}"
    )


@dataclass
class SessionResult:
    """How a session ended.

    Attributes
    ----------
    summary : dict
        session.json's content at the end.
    state : str
        The computer's last state.
    interrupted : bool
        Ended by Ctrl-C.
    parked : bool
        The platform was settled (or latched in a fault, parked) when the loop stopped.
    """

    summary: dict = field(default_factory=dict)
    state: str = "settled"
    interrupted: bool = False
    parked: bool = True


def park_and_stop(computer, timeout: float = PARK_TIMEOUT_S, poll: float = 0.02) -> bool:
    """Ask for a park, wait until settled or fault (at most ``timeout`` s), stop the loop.

    Parameters
    ----------
    computer : _core.MotionComputer
    timeout : float
        The longest wait [s].
    poll : float
        The wait between looks at the state [s].

    Returns
    -------
    bool
        Parked (settled or fault) before the loop stopped.
    """
    if computer.running:
        computer.request("park")
    deadline = time.monotonic() + timeout
    parked = False
    while computer.running and time.monotonic() < deadline:
        if computer.state in ("settled", "fault"):
            parked = True
            break
        computer.wait(poll)
    parked = parked or computer.state in ("settled", "fault")
    computer.stop()
    return parked


def run_session(
    computer,
    duration: float | None = None,
    on_tick: Callable[[], None] | None = None,
    poll: float = 0.1,
) -> SessionResult:
    """Start the computer and run until ``duration`` or Ctrl-C, then park and stop.

    Parameters
    ----------
    computer : _core.MotionComputer
    duration : float, optional
        Seconds to run before parking (None: until Ctrl-C).
    on_tick : callable, optional
        Called every ``poll`` seconds from this thread (e.g. a progress line).
    poll : float
        [s]

    Returns
    -------
    SessionResult
    """
    computer.start()
    t0 = time.monotonic()
    interrupted = False
    try:
        while duration is None or time.monotonic() - t0 < duration:
            if computer.wait(poll):
                break  # the loop ended by itself
            if on_tick is not None:
                on_tick()
    except KeyboardInterrupt:
        interrupted = True
    parked = park_and_stop(computer)
    return SessionResult(
        summary=json.loads(computer.summary()),
        state=computer.state,
        interrupted=interrupted,
        parked=parked,
    )


def session_platform(summary: Mapping):
    """The Platform a session ran (from session.json's settings.meta.platform), or None.

    Parameters
    ----------
    summary : mapping
        session.json's content.
    """
    d = (summary.get("settings") or {}).get("meta", {}).get("platform")
    return None if d is None else _core.Platform.from_dict(d)


def replay_session(session, platform=None, controller=None, washout=None):
    """A recorded session's datagrams fed again at their recorded ticks, with the recorded
    deadline misses, through the computer's tick (``_core.MotionReplay``): the commands it gives.

    Parameters
    ----------
    session : Session
        From :func:`~hexapilot.online.session.read_session`.
    platform : Platform, optional
        Default the session's own (:func:`session_platform`).
    controller : Controller, optional
        Default the platform's default controller (what ``serve`` runs).
    washout : ClassicalWashout or MPCWashout, optional
        Default the session's (the platform's default washout, or the MPCWashout whose
        parameters session.json's settings record under ``mpc``).

    Returns
    -------
    ndarray of COMMAND_DTYPE, one row per recorded tick
    """
    from hexapilot.online.packets import decode_commands

    settings = dict(session.summary.get("settings") or {})
    platform = session_platform(session.summary) if platform is None else platform
    if platform is None:
        raise ValueError(f"{session.folder}: session.json names no platform; pass platform=")
    if washout is None and settings.get("washout") == "mpc":
        washout = _core.MPCWashout(**(settings.get("mpc") or {}))  # the session's MPC
    keys = {k: settings[k] for k in DEFAULT_SETTINGS if k in settings}
    fmt = keys.pop("format", "fgnetfdm")
    replay = make_replay(
        platform,
        format=fmt,
        controller=controller,
        washout=washout,
        actuator=settings.get("actuator"),
        washout_fault=settings.get("washout_fault"),
        **keys,
    )
    inputs, ticks = session.inputs, session.ticks
    requests = {}
    for e in session.events:
        if e.get("event") == "request":
            requests.setdefault(int(e["tick"]), []).append(e["command"])
    n = min(len(session.commands), len(ticks))
    out = bytearray()
    i = 0
    missed = False
    for k in range(n):
        for command in requests.get(k, ()):
            replay.request(command)
        while i < len(inputs) and int(inputs[i]["tick"]) == k:
            replay.receive(
                session.datagram(i)
                if int(inputs[i]["size"]) <= 408
                else b"\0" * int(inputs[i]["size"])
            )
            i += 1
        out += replay.tick(missed)
        missed = bool(ticks[k]["missed"])
    return decode_commands(bytes(out))
