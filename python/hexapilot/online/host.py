"""Hosts for the motion computer: stream a recorded motion in real time (``hexapilot send``),
or fly a shipped manoeuvre in JSBSim in real time with JSBSim emitting FlightGear's packet
itself (``hexapilot fly --live``).

Pacing: a packet k is sent at t0 + k / rate on the monotonic clock (``time.sleep`` to an
absolute target, so the stream does not drift). Loopback or any UDP address the user names.
"""

from __future__ import annotations

import contextlib
import socket
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from hexapilot.cueing.motion import AircraftMotion
from hexapilot.online.packets import encode_host_packet, fgnetfdm_from_motion
from hexapilot.online.session import read_session
from hexapilot.online.telemetry import parse_address

__all__ = ["fly_live", "load_motion", "parse_address", "send_motion"]


def load_motion(source) -> AircraftMotion:
    """The aircraft's motion a source holds: a motion CSV (docs/cueing.md), a ``hexapilot cue``
    run folder (its motion.csv), or a recorded session (its aircraft samples at the loop's rate).

    Parameters
    ----------
    source : path

    Returns
    -------
    AircraftMotion

    Raises
    ------
    FileNotFoundError, ValueError
        Nothing there, or nothing with a motion in it (named).
    """
    path = Path(source)
    if path.is_file():
        return AircraftMotion.from_csv(path)
    if (path / "motion.csv").is_file():
        return AircraftMotion.from_csv(path / "motion.csv")
    if (path / "commands.bin").is_file():
        s = read_session(path)
        if s.commands.size < 2:
            raise ValueError(f"{path}: the recorded session has fewer than two ticks")
        if s.summary.get("mode", "mda") != "mda":
            raise ValueError(f"{path}: a DOF session carries poses, not an aircraft's motion")
        return AircraftMotion(
            s.t,
            np.asarray(s.commands["aircraft_force"], dtype=float),
            np.asarray(s.commands["aircraft_rate"], dtype=float),
            source={"session": str(path)},
        )
    raise FileNotFoundError(
        f"{path}: not a motion CSV, a cue run folder (motion.csv) or a recorded session (commands.bin)"
    )


def send_motion(
    motion: AircraftMotion,
    to: str,
    format: str = "fgnetfdm",
    rate: float = 60.0,
    engage: bool = True,
    park: bool = True,
    on_packet: Callable[[int, float], None] | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> int:
    """Stream a motion to a motion computer in real time.

    Parameters
    ----------
    motion : AircraftMotion
        Resampled linearly at ``rate``.
    to : str
        ``HOST:PORT`` of the computer.
    format : {"fgnetfdm", "hexapilot"}
        FlightGear's packet (the attitude from the motion's, level when it has none) or
        hexapilot's MDA packet.
    rate : float
        Packets per second [Hz], 1..1000.
    engage, park : bool
        hexapilot packets: ask to engage with the first packet and to park with the last.
    on_packet : callable, optional
        Called with (packet index, motion time [s]) after each send.
    clock : callable
        The pacing clock [s] (monotonic).

    Returns
    -------
    int
        Packets sent.
    """
    if format not in ("fgnetfdm", "hexapilot"):
        raise ValueError(f"format must be fgnetfdm or hexapilot, got {format!r}")
    if not (np.isfinite(rate) and 1.0 <= rate <= 1000.0):
        raise ValueError(f"rate must be in 1..1000 Hz, got {rate}")
    host, port = parse_address(to, "--to")
    t, f, w = motion.resample(1.0 / rate)
    att = None
    if motion.attitude is not None:
        ts = motion.t - motion.t[0]
        att = np.column_stack([np.interp(t, ts, motion.attitude[:, i]) for i in range(3)])
    n = t.size
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        start = clock()
        for k in range(n):
            if format == "fgnetfdm":
                data = fgnetfdm_from_motion(f[k], w[k], None if att is None else att[k])
            else:
                command = "engage" if engage and k == 0 else "park" if park and k == n - 1 else None
                data = encode_host_packet(k, float(t[k]), "mda", command, force=f[k], rate=w[k])
            with contextlib.suppress(OSError):  # nothing listening yet: the stream goes on
                sock.sendto(data, (host, port))
            if on_packet is not None:
                on_packet(k, float(t[k]))
            delay = start + (k + 1) / rate - clock()
            if delay > 0:
                time.sleep(delay)
    return n


def fly_live(
    aircraft: str,
    to: str,
    manoeuvre: str | None = None,
    duration: float | None = None,
    rate: float = 60.0,
    model_rate: float = 120.0,
    clock: Callable[[], float] = time.monotonic,
) -> int:
    """Fly a shipped manoeuvre in JSBSim in real time; JSBSim itself sends FlightGear's native
    FDM packet (v24) to ``to`` at ``rate`` through its FLIGHTGEAR output directive.

    Parameters
    ----------
    aircraft : str
        One of :data:`hexapilot.cueing.flight.AIRCRAFT`.
    to : str
        ``HOST:PORT`` (an IPv4 address).
    manoeuvre : str, optional
        One of :data:`hexapilot.cueing.flight.MANOEUVRES`; default the flight module's.
    duration : float, optional
        [s]; default the manoeuvre's.
    rate : float
        Packets per second [Hz] (JSBSim's output rate, in simulated time).
    model_rate : float
        JSBSim's integration rate [Hz].
    clock : callable
        The pacing clock [s].

    Returns
    -------
    int
        JSBSim steps run.
    """
    from hexapilot.cueing import flight

    host, port = parse_address(to, "--live")
    manoeuvre = flight.DEFAULT_MANOEUVRE if manoeuvre is None else manoeuvre
    if aircraft not in flight.AIRCRAFT:
        raise ValueError(
            f"unknown aircraft {aircraft!r}: expected one of {', '.join(flight.AIRCRAFT)}"
        )
    if manoeuvre not in flight.MANOEUVRES:
        raise ValueError(
            f"unknown manoeuvre {manoeuvre!r}: expected one of {', '.join(flight.MANOEUVRES)}"
        )
    if duration is None:
        duration = flight.MANOEUVRES[manoeuvre] or flight.AIRCRAFT[aircraft]["takeoff_s"]
    jsbsim = flight._import_jsbsim()
    with tempfile.TemporaryDirectory() as tmp:
        directive = Path(tmp) / "flightgear_out.xml"
        directive.write_text(
            f'<?xml version="1.0"?>\n<output name="{host}" type="FLIGHTGEAR" port="{port}" '
            f'protocol="UDP" rate="{rate:g}"/>\n'
        )
        with flight._quiet():
            fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
            fdm.set_debug_level(0)
            fdm.load_model(aircraft)
            fdm.disable_output()  # no CSV logs; the directive below adds the one output wanted
            fdm.set_output_directive(str(directive))  # before run_ic, which opens the outputs
            fdm.set_dt(1.0 / model_rate)
            flight._set_up(fdm, jsbsim, aircraft, manoeuvre)
            fdm.enable_output()
        law = flight._law(fdm, aircraft, manoeuvre, 1.0 / model_rate)
        n = round(duration * model_rate)
        start = clock()
        for k in range(n):
            law(k / model_rate)  # the commands for the step from t_k, as flight.fly_logged flies
            fdm.run()
            delay = start + (k + 1) / model_rate - clock()
            if delay > 0:
                time.sleep(delay)
    return n
