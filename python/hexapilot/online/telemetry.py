"""The motion computer's telemetry for viewers: its wire format (docs/online.md, "Telemetry"),
a decoder that checks every datagram, encoders (for tests and reference senders) and a
subscriber.

UDP, one UTF-8 JSON object per datagram, every message with ``"type"`` and ``"version"``:

- ``subscribe`` (viewer -> server, about once a second): keeps the viewer on the server's
  list; ``"platform": true`` asks for the ``platform`` message.
- ``platform`` (server -> viewer, answering a subscribe that asks for it): what a viewer needs
  to draw: the platform's parameters (``Platform.to_dict()``), the head point, the perception
  thresholds, the telemetry rate.
- ``telemetry`` (server -> each live subscriber, at a bounded rate, never queued): the state,
  the poses, crank angles and torques, the motion at the head, the counters, the watchdog.
- ``refused`` (server -> viewer): a subscribe that the server will not serve, and why.

SI units and radians throughout. A datagram is hostile until :func:`decode` has checked it: the
size, UTF-8, strict JSON (no NaN or Infinity), the type, the version, and every field's type,
length, range and finiteness; an error names the field. Fields this version does not know are
ignored (a newer server may add some); a missing or malformed known field is an error.
"""

from __future__ import annotations

import json
import math
import socket
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

__all__ = [
    "DEFAULT_RATE_HZ",
    "HEAD_SERIES",
    "MAX_DATAGRAM_BYTES",
    "MAX_RATE_HZ",
    "MAX_SUBSCRIBERS",
    "MAX_TELEMETRY_BYTES",
    "MESSAGE_TYPES",
    "MODES",
    "STATES",
    "SUBSCRIBER_TIMEOUT_S",
    "SUBSCRIBE_INTERVAL_S",
    "TELEMETRY_DIGITS",
    "VERSION",
    "TelemetryError",
    "TelemetrySubscriber",
    "decode",
    "encode",
    "parse_address",
]

#: The format's version: a datagram of another version is refused (named in the error).
VERSION = 1
#: Message types.
MESSAGE_TYPES = ("subscribe", "platform", "telemetry", "refused")
#: The motion computer's states (docs/online.md).
STATES = ("settled", "engaging", "engaged", "parking", "fault")
#: The host's modes: aircraft specific force and rates for the computer's own cueing ("mda"),
#: or platform poses ("dof").
MODES = ("mda", "dof")
#: The motion at the pilot's head, each (3,) in the pilot's frame: specific force [m/s^2] and
#: angular velocity [rad/s] of the aircraft and of the platform, and both perceived (after the
#: otolith and canal models). The same names as a ``hexapilot cue`` run's series.
HEAD_SERIES = (
    "aircraft_force",
    "aircraft_rate",
    "platform_force",
    "platform_rate",
    "perceived_aircraft_force",
    "perceived_aircraft_rate",
    "perceived_platform_force",
    "perceived_platform_rate",
)
#: Telemetry rate a subscriber gets unless it asks for less [Hz], and the most it may ask for.
DEFAULT_RATE_HZ = 30.0
MAX_RATE_HZ = 60.0
#: A viewer subscribes again every SUBSCRIBE_INTERVAL_S [s]; the server forgets a subscriber
#: silent for SUBSCRIBER_TIMEOUT_S [s] and serves at most MAX_SUBSCRIBERS at once.
SUBSCRIBE_INTERVAL_S = 1.0
SUBSCRIBER_TIMEOUT_S = 3.0
MAX_SUBSCRIBERS = 8
#: The largest telemetry datagram [bytes] (a sender's buffer; a typical one is about 1 KB, and
#: under 1472 bytes, one Ethernet frame's UDP payload, it is never fragmented), and the largest
#: of any message: one IPv4 UDP datagram.
MAX_TELEMETRY_BYTES = 4096
MAX_DATAGRAM_BYTES = 65507


class TelemetryError(ValueError):
    """A datagram that is not a valid message of this format; the message names the field."""


# --- field checks ------------------------------------------------------------------------------


def _need(d: Mapping, key: str, where: str) -> Any:
    if key not in d:
        raise TelemetryError(f"{where}: missing field '{key}'")
    return d[key]


def _number(v: Any, field: str, *, lo: float = -math.inf, hi: float = math.inf) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise TelemetryError(f"{field} must be a number, got {type(v).__name__}")
    x = float(v)
    if not math.isfinite(x):
        raise TelemetryError(f"{field} must be finite, got {x}")
    if not (lo <= x <= hi):
        raise TelemetryError(f"{field} must be in [{lo:g}, {hi:g}], got {x:g}")
    return x


def _count(v: Any, field: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise TelemetryError(f"{field} must be a whole number, got {v!r}")
    if v < 0:
        raise TelemetryError(f"{field} must be >= 0, got {v}")
    return int(v)


def _vector(v: Any, n: int, field: str) -> np.ndarray:
    if not isinstance(v, list) or len(v) != n:
        got = f"{len(v)} values" if isinstance(v, list) else type(v).__name__
        raise TelemetryError(f"{field} must be a list of {n} numbers, got {got}")
    return np.array([_number(x, f"{field}[{i}]") for i, x in enumerate(v)])


def _text(v: Any, field: str, choices: tuple[str, ...] | None = None) -> str:
    if not isinstance(v, str):
        raise TelemetryError(f"{field} must be a string, got {type(v).__name__}")
    if choices is not None and v not in choices:
        raise TelemetryError(f"{field} must be one of {', '.join(choices)}, got {v!r}")
    return v


def _object(v: Any, field: str) -> Mapping:
    if not isinstance(v, dict):
        raise TelemetryError(f"{field} must be an object, got {type(v).__name__}")
    return v


# --- the messages ------------------------------------------------------------------------------


def _subscribe(d: Mapping) -> dict:
    rate = _number(_need(d, "rate", "subscribe"), "subscribe.rate", lo=0.0, hi=1e9)
    if rate <= 0.0:
        raise TelemetryError(f"subscribe.rate must be > 0 Hz, got {rate:g}")
    want = _need(d, "platform", "subscribe")
    if not isinstance(want, bool):
        raise TelemetryError(f"subscribe.platform must be true or false, got {want!r}")
    return {"type": "subscribe", "version": VERSION, "rate": rate, "platform": want}


def _platform(d: Mapping) -> dict:
    params = _object(_need(d, "platform", "platform"), "platform.platform")
    return {
        "type": "platform",
        "version": VERSION,
        "platform": dict(params),
        "head": _vector(_need(d, "head", "platform"), 3, "platform.head"),
        "thresholds": _vector(_need(d, "thresholds", "platform"), 6, "platform.thresholds"),
        "rate": _number(_need(d, "rate", "platform"), "platform.rate", lo=0.0, hi=MAX_RATE_HZ),
    }


def _counters(v: Any) -> dict:
    c = _object(v, "telemetry.counters")
    where = "telemetry.counters"
    packets = _object(_need(c, "packets", where), f"{where}.packets")
    rejected = _object(_need(packets, "rejected", f"{where}.packets"), f"{where}.packets.rejected")
    return {
        "ticks": _count(_need(c, "ticks", where), f"{where}.ticks"),
        "deadline_misses": _count(_need(c, "deadline_misses", where), f"{where}.deadline_misses"),
        "telemetry_dropped": _count(
            _need(c, "telemetry_dropped", where), f"{where}.telemetry_dropped"
        ),
        "packets": {
            "received": _count(_need(packets, "received", f"{where}.packets"), "packets.received"),
            "accepted": _count(_need(packets, "accepted", f"{where}.packets"), "packets.accepted"),
            "rejected": {
                _text(k, f"{where}.packets.rejected key"): _count(
                    n, f"{where}.packets.rejected.{k}"
                )
                for k, n in rejected.items()
            },
        },
    }


def _watchdog(v: Any) -> dict:
    w = _object(v, "telemetry.watchdog")
    age = _need(w, "age", "telemetry.watchdog")
    fading = _need(w, "fading", "telemetry.watchdog")
    if not isinstance(fading, bool):
        raise TelemetryError(f"telemetry.watchdog.fading must be true or false, got {fading!r}")
    return {
        "age": None if age is None else _number(age, "telemetry.watchdog.age", lo=0.0),
        "timeout": _number(
            _need(w, "timeout", "telemetry.watchdog"), "telemetry.watchdog.timeout", lo=0.0
        ),
        "fading": fading,
    }


def _telemetry(d: Mapping) -> dict:
    w = "telemetry"
    fault = _need(d, "fault", w)
    head = _object(_need(d, "head", w), "telemetry.head")
    out = {
        "type": "telemetry",
        "version": VERSION,
        "seq": _count(_need(d, "seq", w), "telemetry.seq"),
        "time": _number(_need(d, "time", w), "telemetry.time"),
        "state": _text(_need(d, "state", w), "telemetry.state", STATES),
        "fault": None if fault is None else _text(fault, "telemetry.fault"),
        "mode": _text(_need(d, "mode", w), "telemetry.mode", MODES),
    }
    for key in ("pose", "pose_rate", "pose_command", "crank_angle", "torque"):
        out[key] = _vector(_need(d, key, w), 6, f"telemetry.{key}")
    out["head"] = {
        k: _vector(_need(head, k, "telemetry.head"), 3, f"telemetry.head.{k}") for k in HEAD_SERIES
    }
    out["counters"] = _counters(_need(d, "counters", w))
    out["watchdog"] = _watchdog(_need(d, "watchdog", w))
    return out


def _refused(d: Mapping) -> dict:
    return {
        "type": "refused",
        "version": VERSION,
        "reason": _text(_need(d, "reason", "refused"), "refused.reason"),
    }


_CHECKS: dict[str, Callable[[Mapping], dict]] = {
    "subscribe": _subscribe,
    "platform": _platform,
    "telemetry": _telemetry,
    "refused": _refused,
}


def _no_constants(name: str):
    raise TelemetryError(f"{name} is not a JSON number (the format has no NaN or Infinity)")


def decode(data: bytes) -> dict:
    """One datagram as a checked message.

    Parameters
    ----------
    data : bytes
        The datagram's payload.

    Returns
    -------
    dict
        ``type`` (one of :data:`MESSAGE_TYPES`), ``version`` and the type's fields
        (docs/online.md); vectors as float arrays of their stated length, counters as ints.

    Raises
    ------
    TelemetryError
        A datagram too large, not UTF-8, not one JSON object, of an unknown type or another
        version, or with a missing or malformed field (named).
    """
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise TypeError(f"data must be bytes, got {type(data).__name__}")
    data = bytes(data)
    if len(data) > MAX_DATAGRAM_BYTES:
        raise TelemetryError(f"datagram of {len(data)} bytes, more than {MAX_DATAGRAM_BYTES}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise TelemetryError(f"datagram is not UTF-8: {exc.reason} at byte {exc.start}") from None
    try:
        d = json.loads(text, parse_constant=_no_constants)
    except json.JSONDecodeError as exc:
        raise TelemetryError(f"datagram is not JSON: {exc.msg} at character {exc.pos}") from None
    except RecursionError:
        raise TelemetryError("datagram is nested too deeply") from None
    if not isinstance(d, dict):
        raise TelemetryError(f"datagram must be a JSON object, got {type(d).__name__}")
    kind = _need(d, "type", "datagram")
    version = _need(d, "version", "datagram")
    if isinstance(version, bool) or not isinstance(version, int):
        raise TelemetryError(f"version must be a whole number, got {version!r}")
    if version != VERSION:
        raise TelemetryError(f"version {version} is not this decoder's version {VERSION}")
    if kind not in _CHECKS:
        raise TelemetryError(f"type must be one of {', '.join(MESSAGE_TYPES)}, got {kind!r}")
    msg = _CHECKS[kind](d)
    if kind == "telemetry" and len(data) > MAX_TELEMETRY_BYTES:
        raise TelemetryError(
            f"telemetry datagram of {len(data)} bytes, more than {MAX_TELEMETRY_BYTES}"
        )
    return msg


def _plain(v: Any, digits: int | None) -> Any:
    """JSON-ready values: arrays to lists, numpy scalars to Python numbers, floats rounded to
    ``digits`` significant digits (None: exact)."""
    if isinstance(v, Mapping):
        return {str(k): _plain(x, digits) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_plain(x, digits) for x in (v.tolist() if isinstance(v, np.ndarray) else v)]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(f"{float(v):.{digits}g}") if digits else float(v)
    return v


#: Significant digits of a telemetry frame's numbers (float32 round trip; the other messages
#: are written exactly, so that a platform rebuilt from its message equals the sender's).
TELEMETRY_DIGITS = 9


def encode(message: Mapping) -> bytes:
    """A message as its datagram, checked as :func:`decode` would check it.

    Parameters
    ----------
    message : mapping
        ``type`` and the type's fields (``version`` is added); vectors as sequences or arrays.

    Returns
    -------
    bytes
        Compact UTF-8 JSON; a telemetry frame's floats with :data:`TELEMETRY_DIGITS`
        significant digits, other messages' exact.

    Raises
    ------
    TelemetryError
        The message would not decode (a field named), or is too large for its datagram.
    """
    digits = TELEMETRY_DIGITS if message.get("type") == "telemetry" else None
    d = _plain({**message, "version": VERSION}, digits)
    try:
        data = json.dumps(d, separators=(",", ":"), allow_nan=False).encode("utf-8")
    except ValueError as exc:  # NaN or infinity
        raise TelemetryError(f"message has a value that is not finite: {exc}") from None
    decode(data)
    return data


def parse_address(text: str, what: str = "address") -> tuple[str, int]:
    """``HOST:PORT`` as (host, port).

    Parameters
    ----------
    text : str
        ``HOST:PORT`` (an IPv4 address or a name, a port in 1..65535).
    what : str
        How an error names the value (e.g. ``"--live"``).

    Raises
    ------
    ValueError
        Not HOST:PORT, or a port out of range.
    """
    host, sep, port = str(text).rpartition(":")
    if not sep or not host or not port.isdigit() or not (1 <= int(port) <= 65535):
        raise ValueError(f"{what} must be HOST:PORT with a port in 1..65535, got {text!r}")
    return host, int(port)


# --- the subscriber ----------------------------------------------------------------------------


class TelemetrySubscriber:
    """A viewer's end of the telemetry: subscribes every :data:`SUBSCRIBE_INTERVAL_S` and
    receives on a thread of its own.

    Parameters
    ----------
    address : (str, int)
        The server's telemetry address.
    on_message : callable, optional
        Called on the receiving thread with each valid ``platform`` and ``telemetry`` message.
    rate : float
        The rate asked for [Hz] (the server may send less).

    Notes
    -----
    The socket is connected to ``address``, so that on this host a port with nothing behind it
    shows as ``refused_by_host`` (an ICMP port unreachable) rather than as silence alone.
    ``invalid`` counts the datagrams that did not decode, ``last_error`` keeps the newest error.
    """

    def __init__(
        self,
        address: tuple[str, int],
        on_message: Callable[[dict], None] | None = None,
        rate: float = DEFAULT_RATE_HZ,
    ):
        self.address = address
        self.rate = float(rate)
        self.on_message = on_message
        self.platform: dict | None = None
        self.latest: dict | None = None
        self.refused: str | None = None
        self.refused_by_host = False
        self.received = 0
        self.invalid = 0
        self.last_error: str | None = None
        self.last_arrival: float | None = None
        self._stop = threading.Event()
        family = socket.AF_INET6 if ":" in address[0] else socket.AF_INET
        self._sock = socket.socket(family, socket.SOCK_DGRAM)
        self._sock.connect(address)
        self._sock.settimeout(0.1)
        self._thread = threading.Thread(target=self._run, name="telemetry", daemon=True)

    def start(self) -> TelemetrySubscriber:
        """Start subscribing and receiving; returns self."""
        self._thread.start()
        return self

    def close(self) -> None:
        """Stop the thread and close the socket (idempotent)."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self._sock.close()

    def _subscribe(self) -> None:
        try:
            self._sock.send(
                encode({"type": "subscribe", "rate": self.rate, "platform": self.platform is None})
            )
        except OSError:  # refused (nothing listens) or the network is down: say so, go on
            self.refused_by_host = True

    def _run(self) -> None:
        next_subscribe = 0.0
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= next_subscribe:
                self._subscribe()
                next_subscribe = now + SUBSCRIBE_INTERVAL_S
            try:
                data = self._sock.recv(MAX_DATAGRAM_BYTES + 1)
            except TimeoutError:
                continue
            except ConnectionRefusedError:
                self.refused_by_host = True
                continue
            except OSError:
                if self._stop.is_set():
                    return
                continue
            self._receive(data)

    def _receive(self, data: bytes) -> None:
        try:
            msg = decode(data)
        except TelemetryError as exc:
            self.invalid += 1
            self.last_error = str(exc)
            return
        self.refused_by_host = False
        self.last_arrival = time.monotonic()
        if msg["type"] == "refused":
            self.refused = msg["reason"]
            return
        if msg["type"] == "platform":
            self.platform = msg
        elif msg["type"] == "telemetry":
            self.latest = msg
            self.refused = None
            self.received += 1
        else:
            return
        if self.on_message is not None:
            self.on_message(msg)
