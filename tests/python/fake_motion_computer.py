"""A small stand-in for the motion computer's telemetry end, written from docs/online.md
("Telemetry"), for the viewer's tests and bench/bench_viewer.py.

It keeps at most MAX_SUBSCRIBERS subscribers (forgetting one silent for SUBSCRIBER_TIMEOUT_S),
answers a subscribe that asks for it with the ``platform`` message, and sends each subscriber
telemetry at min(its rate, the server's rate), from a thread of its own, on a non-blocking
socket (a frame that cannot go is dropped and counted). The motion is a slow sway about the
home pose; the state goes settled -> engaging -> engaged. It stops by itself after
``duration`` seconds. Loopback only.
"""

from __future__ import annotations

import socket
import threading
import time

import numpy as np

import hexapilot as hp
from hexapilot.cueing.head import DEFAULT_HEAD, head_motion
from hexapilot.cueing.perception import OTOLITH, THRESHOLDS
from hexapilot.online import telemetry as tm

#: The sway: amplitudes of x, y, z [m] and theta, phi, psi [rad], at SWAY_HZ.
SWAY = np.array([0.01, 0.01, 0.008, 0.03, 0.03, 0.05])
SWAY_HZ = 0.5


def sway(platform, t: float):
    """Pose, rate and acceleration (6,) of the sway at time t [s]."""
    w = 2.0 * np.pi * SWAY_HZ
    phase = np.arange(6) * 0.7
    home = np.asarray(platform.home_pose, float)
    u = home + SWAY * np.sin(w * t + phase)
    return u, SWAY * w * np.cos(w * t + phase), -SWAY * w * w * np.sin(w * t + phase)


class FakeMotionComputer:
    """The telemetry end of a motion computer, on 127.0.0.1.

    Parameters
    ----------
    duration : float
        Seconds after which it stops by itself.
    rate : float
        Its telemetry rate [Hz].
    platform : Platform, optional
        What it drives (default the prototype).
    answer : bool
        False: receive subscribes but never answer (a server that hangs).
    """

    def __init__(self, duration=20.0, rate=tm.DEFAULT_RATE_HZ, platform=None, answer=True):
        self.platform = platform or hp.Platform.preset("prototype")
        self.duration = float(duration)
        self.rate = float(rate)
        self.answer = answer
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.address = self.sock.getsockname()
        self.subscribers: dict[tuple, dict] = {}
        self.sent = 0
        self.dropped = 0
        self.subscribes = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._t0 = time.monotonic()

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self.stop()

    def stop(self):
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self.sock.close()

    def platform_message(self) -> bytes:
        return tm.encode(
            {
                "type": "platform",
                "platform": self.platform.to_dict(),
                "head": list(DEFAULT_HEAD),
                "thresholds": THRESHOLDS,
                "rate": self.rate,
            }
        )

    def frame(self, seq: int, t: float) -> bytes:
        p = self.platform
        u, ud, udd = sway(p, t)
        q = p.inverse_kinematics(u)
        tau = p.inverse_dynamics(u, ud, udd)
        f, w = head_motion(p, u[None], ud[None], udd[None], DEFAULT_HEAD)
        state = "settled" if t < 0.5 else "engaging" if t < 1.0 else "engaged"
        head = {
            "aircraft_force": 1.2 * f[0],
            "aircraft_rate": 1.2 * w[0],
            "platform_force": f[0],
            "platform_rate": w[0],
            # Not the otolith and canal models: gains that keep the numbers in their range.
            "perceived_aircraft_force": OTOLITH["K"] * 1.2 * f[0],
            "perceived_aircraft_rate": 1.2 * w[0],
            "perceived_platform_force": OTOLITH["K"] * f[0],
            "perceived_platform_rate": w[0],
        }
        ticks = int(t * 1000)
        return tm.encode(
            {
                "type": "telemetry",
                "seq": seq,
                "time": t,
                "state": state,
                "fault": None,
                "mode": "mda",
                "pose": u,
                "pose_rate": ud,
                "pose_command": u,
                "crank_angle": q[6:12],
                "torque": tau,
                "head": head,
                "counters": {
                    "ticks": ticks,
                    "deadline_misses": ticks // 5000,
                    "telemetry_dropped": self.dropped,
                    "packets": {
                        "received": ticks // 10,
                        "accepted": ticks // 10 - ticks // 2000,
                        "rejected": {"size": ticks // 2000},
                    },
                },
                "watchdog": {"age": 0.004, "timeout": 0.5, "fading": False},
            }
        )

    def _receive(self, now: float):
        while True:
            try:
                data, addr = self.sock.recvfrom(tm.MAX_DATAGRAM_BYTES + 1)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # an ICMP error of an earlier send: the subscriber went away
                continue
            try:
                msg = tm.decode(data)
            except tm.TelemetryError:
                continue
            if msg["type"] != "subscribe" or not self.answer:
                continue
            self.subscribes += 1
            if addr not in self.subscribers and len(self.subscribers) >= tm.MAX_SUBSCRIBERS:
                self._send(
                    tm.encode(
                        {"type": "refused", "reason": f"{tm.MAX_SUBSCRIBERS} viewers already"}
                    ),
                    addr,
                )
                continue
            sub = self.subscribers.setdefault(addr, {"next": now})
            sub["seen"] = now
            sub["period"] = 1.0 / min(msg["rate"], self.rate)
            if msg["platform"]:
                self._send(self.platform_message(), addr)

    def _send(self, data: bytes, addr) -> None:
        try:
            self.sock.sendto(data, addr)
            self.sent += 1
        except (BlockingIOError, InterruptedError):
            self.dropped += 1  # never queued
        except OSError:
            pass

    def _run(self):
        seq = 0
        period = 1.0 / self.rate
        while not self._stop.is_set():
            now = time.monotonic()
            t = now - self._t0
            if t > self.duration:
                return
            self._receive(now)
            for addr, sub in list(self.subscribers.items()):
                if now - sub["seen"] > tm.SUBSCRIBER_TIMEOUT_S:
                    del self.subscribers[addr]
            due = [a for a, s in self.subscribers.items() if now >= s["next"]]
            if due:
                data = self.frame(seq, t)
                seq += 1
                for addr in due:
                    self._send(data, addr)
                    s = self.subscribers[addr]
                    s["next"] = max(s["next"] + s["period"], now)
            self._stop.wait(min(period, 0.01) / 2)
