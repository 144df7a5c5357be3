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
from hexapilot.online.host import parse_address

__all__ = ["TelemetryServer"]


class TelemetryServer:
    """Serves telemetry of a running motion computer.

    Parameters
    ----------
    computer : _core.MotionComputer
        The computer (started or not).
    platform : Platform
        What it drives (the ``platform`` message).
    address : str
        ``HOST:PORT`` to listen on for subscribes (port 0: any free port, see :attr:`port`).
    rate : float
        The most frames per second a subscriber gets [Hz], at most ``MAX_RATE_HZ``.
    mode : {"mda", "dof"}
        The computer's mode, for the frames.
    watchdog_time : float
        The computer's watchdog time [s], for the frames.
    head : array_like (3,), optional
        The head point in the platform's frame [m].
    """

    def __init__(self, computer, platform, address="127.0.0.1:0", rate=tm.DEFAULT_RATE_HZ, mode="mda",
                 watchdog_time=0.2, head=None):
        host, port = address.rsplit(":", 1)
        if not (0 < rate <= tm.MAX_RATE_HZ):
            raise ValueError(f"telemetry rate must be in (0, {tm.MAX_RATE_HZ:g}] Hz, got {rate}")
        if port != "0":
            parse_address(address, "--telemetry")
        self.computer = computer
        self.platform = platform
        self.rate = float(rate)
        self.mode = mode
        self.watchdog_time = float(watchdog_time)
        self.head = list(DEFAULT_HEAD if head is None else head)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, int(port)))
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

    def platform_message(self) -> bytes:
        """The ``platform`` message."""
        return tm.encode({
            "type": "platform",
            "platform": self.platform.to_dict(),
            "head": self.head,
            "thresholds": list(_core.THRESHOLDS),
            "rate": self.rate,
        })

    def frame(self) -> bytes:
        """One ``telemetry`` frame from the newest command and the session's counters."""
        c = self.computer.latest()
        s = json.loads(self.computer.summary())
        age = self.computer.host_age
        cueing = c["cue_force"][2] != 0.0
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
                "fading": bool(cueing and c["state"] == "parking"),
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
            pass  # the viewer went away (ICMP); it will be forgotten

    def _receive(self, now: float) -> None:
        while True:
            try:
                data, addr = self.sock.recvfrom(tm.MAX_DATAGRAM_BYTES + 1)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                continue
            try:
                msg = tm.decode(data)
            except tm.TelemetryError:
                self.invalid += 1
                continue
            if msg["type"] != "subscribe":
                continue
            if addr not in self.subscribers and len(self.subscribers) >= tm.MAX_SUBSCRIBERS:
                self._send(tm.encode({"type": "refused", "reason": f"{tm.MAX_SUBSCRIBERS} viewers already"}), addr)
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
            if due:
                data = self.frame()
                for addr in due:
                    self._send(data, addr)
                    sub = self.subscribers[addr]
                    sub["next"] = max(sub["next"] + sub["period"], now)
            self._stop.wait(0.25 / self.rate)
