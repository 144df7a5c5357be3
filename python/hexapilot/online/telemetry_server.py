"""The motion computer's telemetry end (docs/online.md, "Telemetry"): viewers subscribe over
UDP and get ``telemetry`` frames at a bounded rate, made from the newest command the
recorder's writer thread has drained, on a thread of their own: never the loop's thread, never
a lock the loop takes. A frame that cannot go at once is dropped and counted, never queued.

The wire format, its constants and its checks are :mod:`hexapilot.online.telemetry`'s.
"""

from __future__ import annotations

import json
import math
import socket
import threading
import time

from hexapilot import _core
from hexapilot.cueing.head import DEFAULT_HEAD
from hexapilot.online import telemetry as tm

__all__ = ["TelemetryServer"]


class TelemetryServer:
    """Serves the telemetry of a running motion computer.

    Parameters
    ----------
    computer : _core.MotionComputer
        The computer (started or not).
    platform : Platform
        What it drives (the ``platform`` message).
    address : str
        ``HOST:PORT`` to listen on for subscribes (port 0: any free port, see :attr:`port`).
    rate : float
        The most frames per second a subscriber gets [Hz], in (0, ``MAX_RATE_HZ``].
    mode : {"mda", "dof"}
        The computer's mode, for the frames.
    watchdog_time : float
        The computer's watchdog time [s], for the frames.
    head : array_like (3,), optional
        The head point in the platform's frame [m]; default ``DEFAULT_HEAD``.

    Notes
    -----
    ``sent``, ``dropped`` (a full socket buffer: the frame is not queued) and ``invalid``
    (datagrams that did not decode) count what happened; a viewer beyond ``MAX_SUBSCRIBERS``
    gets a ``refused`` message.
    """

    def __init__(
        self,
        computer,
        platform,
        address: str = "127.0.0.1:0",
        rate: float = tm.DEFAULT_RATE_HZ,
        mode: str = "mda",
        watchdog_time: float = 0.2,
        head=None,
    ):
        if not (0.0 < float(rate) <= tm.MAX_RATE_HZ):
            raise ValueError(f"telemetry rate must be in (0, {tm.MAX_RATE_HZ:g}] Hz, got {rate}")
        if mode not in tm.MODES:
            raise ValueError(f"telemetry mode must be one of {tm.MODES}, got {mode!r}")
        host, port = _address(address)
        self.computer = computer
        self.platform = platform
        self.rate = float(rate)
        self.mode = mode
        self.watchdog_time = float(watchdog_time)
        self.head = [float(x) for x in (DEFAULT_HEAD if head is None else head)]
        self.sock = socket.socket(
            socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_DGRAM
        )
        try:
            self.sock.bind((host, port))
        except OSError as exc:
            self.sock.close()
            raise ValueError(
                f"--telemetry {address}: cannot listen there ({exc.strerror})"
            ) from None
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.subscribers: dict[tuple, dict] = {}
        self.sent = 0
        self.dropped = 0
        self.invalid = 0
        self.seq = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="telemetry", daemon=True)

    def start(self) -> TelemetryServer:
        """Start serving; returns self."""
        self._thread.start()
        return self

    def close(self) -> None:
        """Stop the thread and close the socket (idempotent)."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self.sock.close()

    def __enter__(self) -> TelemetryServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    def platform_message(self) -> bytes:
        """The ``platform`` message."""
        return tm.encode(
            {
                "type": "platform",
                "platform": self.platform.to_dict(),
                "head": self.head,
                "thresholds": list(_core.THRESHOLDS),
                "rate": self.rate,
            }
        )

    def frame(self) -> bytes | None:
        """One ``telemetry`` frame from the newest command and the session's counters (None
        before the loop's first command has been drained: there is nothing to show yet)."""
        c = self.computer.latest()
        if c is None:
            return None
        s = json.loads(self.computer.summary())
        age = self.computer.host_age
        msg = {
            "type": "telemetry",
            "seq": self.seq,
            "time": c["time"],
            "state": c["state"],
            "fault": c["fault"],
            "mode": self.mode,
            "pose": c["pose"],
            "pose_rate": c["pose_rate"],
            "pose_command": c["pose_command"],
            "crank_angle": c["crank_angle_measured"],
            "torque": c["torque"],
            "head": {k: c[k] for k in tm.HEAD_SERIES},
            "counters": {
                "ticks": s["ticks"],
                "deadline_misses": s["deadline_misses"],
                "telemetry_dropped": self.dropped,
                "packets": {
                    "received": s["packets"]["received"],
                    "accepted": s["packets"]["accepted"],
                    "rejected": {k: v for k, v in s["packets"]["rejected"].items() if v},
                },
            },
            "watchdog": {
                "age": None if math.isinf(age) else age,
                "timeout": self.watchdog_time,
                # the watchdog fired: the host went quiet while the cues were live, so they fade
                # out while the platform parks
                "fading": bool(c["state"] == "parking" and age > self.watchdog_time),
            },
        }
        self.seq += 1
        return tm.encode(msg)

    def _send(self, data: bytes, addr) -> None:
        try:
            self.sock.sendto(data, addr)
            self.sent += 1
        except (BlockingIOError, InterruptedError):
            self.dropped += 1  # never queued
        except OSError:
            pass  # the viewer went away (ICMP port unreachable); it expires

    def _receive(self, now: float) -> None:
        while True:
            try:
                data, addr = self.sock.recvfrom(tm.MAX_DATAGRAM_BYTES + 1)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                continue  # an ICMP error of an earlier send
            try:
                msg = tm.decode(data)
            except tm.TelemetryError:
                self.invalid += 1
                continue
            if msg["type"] != "subscribe":
                self.invalid += 1
                continue
            if addr not in self.subscribers and len(self.subscribers) >= tm.MAX_SUBSCRIBERS:
                reason = f"{tm.MAX_SUBSCRIBERS} viewers already"
                self._send(tm.encode({"type": "refused", "reason": reason}), addr)
                continue
            sub = self.subscribers.setdefault(addr, {"next": now})
            sub["seen"] = now
            sub["period"] = 1.0 / min(msg["rate"], self.rate)
            if msg["platform"]:
                self._send(self.platform_message(), addr)

    def _run(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            self._receive(now)
            for addr, sub in list(self.subscribers.items()):
                if now - sub["seen"] > tm.SUBSCRIBER_TIMEOUT_S:
                    del self.subscribers[addr]
            due = [a for a, s in self.subscribers.items() if now >= s["next"]]
            data = self.frame() if due else None
            if data is not None:
                for addr in due:
                    self._send(data, addr)
                    sub = self.subscribers[addr]
                    sub["next"] = max(sub["next"] + sub["period"], now)
            self._stop.wait(0.25 / self.rate)


def _address(text: str) -> tuple[str, int]:
    """HOST:PORT for the telemetry's socket (port 0 allowed: any free port)."""
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ValueError(f"--telemetry must be HOST:PORT with a port in 0..65535, got {text!r}")
    return host.strip("[]"), int(port)
