"""Benchmark of the motion computer in real time on loopback (docs/online.md).

    python bench/bench_online.py --minutes 5               # quiet: the computer and its host only
    python bench/bench_online.py --minutes 5 --load ga     # with a GA on every core beside it
    python bench/bench_online.py --delay                   # the Part 60 transport delay through UDP
    python bench/bench_online.py --minutes 0.2 --delay     # a quick look (about 30 s)
    python bench/bench_online.py --minutes 5 --washout mpc # the MPC in the loop (its solves)

The soak: `hexapilot serve`'s computer (in this process; its loop is a C++ thread with
SCHED_FIFO where allowed) at 1 kHz on the prototype, recording into a temporary session folder,
its command stream sent to a drain socket; the host a thread streaming FlightGear packets of
JSBSim's F-16 turn and doublet in a loop at 60 Hz. Printed: tick compute time p50, p99, max;
deadline misses and their rate; input-to-output latency (a datagram's kernel arrival to the send
of the first command that used it) p50, p99, max; the load average before and after; against the
targets (tick p99 < 50 us, max < 500 us; no miss in 5 minutes quiet, < 0.01 % loaded; latency
p99 < 1.5 ms). With ``--washout mpc`` the computer runs the model-predictive washout
(MPCWashout's defaults; its solves on a thread of their own, docs/online.md): also printed, its
solves, the solve time p50, p99, max (wall and the solver thread's CPU time), the solves whose
plan was not back within the control period (late), the solver's failures and the washout
failures the computer fell back from.

The transport delay: the objective motion cueing test's step of each direct channel
(hexapilot.cueing.delay.DELAY_TESTS, DEFAULT_AMPLITUDES), sent as hexapilot MDA packets at
500 Hz to the running computer; the platform's motion at the head comes back in the command
stream. The delay is from the step's send to the first command whose platform response passes
10 % of the commanded response's peak (the commanded motion at the head from the pose commands by
finite differences), beside delay.py's offline figure and 14 CFR Part 60's limits.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from hexapilot import _core
from hexapilot.cueing.delay import DELAY_TESTS, PART60_TRANSPORT_DELAY, transport_delay
from hexapilot.cueing.flight import fly
from hexapilot.cueing.head import head_motion
from hexapilot.cueing.omct import DEFAULT_AMPLITUDES
from hexapilot.online import packets as pk
from hexapilot.online.computer import make_computer, park_and_stop

TARGETS = {
    "tick_p99_us": 50.0,
    "tick_max_us": 500.0,
    "miss_rate_loaded": 1e-4,
    "latency_p99_us": 1500.0,
}


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


class Drain:
    """Receives the command stream (so the computer's sends are real) and keeps the newest."""

    def __init__(self, keep: bool = False):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.1)
        self.address = f"127.0.0.1:{self.sock.getsockname()[1]}"
        self.keep = keep
        self.records: list[tuple[float, bytes]] = []
        self.count = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        while not self._stop.is_set():
            try:
                data = self.sock.recv(2048)
            except TimeoutError:
                continue
            self.count += 1
            if self.keep:
                self.records.append((time.monotonic(), data))

    def close(self):
        self._stop.set()
        self._thread.join()
        self.sock.close()


def _host(port: int, packets: list[bytes], stop: threading.Event, rate: float = 60.0):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        t0 = time.monotonic()
        k = 0
        while not stop.is_set():
            sock.sendto(packets[k % len(packets)], ("127.0.0.1", port))
            k += 1
            delay = t0 + k / rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)


def _ga_load(seconds: float):
    """A GA on every core beside the computer: `hexapilot tune` on path1, big enough to last."""
    out = tempfile.mkdtemp(prefix="bench_online_ga_")
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "hexapilot.cli",
            "tune",
            "--scenario",
            "path1",
            "--population",
            "200",
            "--generations",
            "1000",
            "--seed",
            "1",
            "--out",
            str(Path(out) / "ga"),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def _washout(kind: str):
    return _core.MPCWashout() if kind == "mpc" else None


def soak(minutes: float, load: str | None, washout: str = "classical") -> dict:
    p = _core.Platform()
    motion = [fly("f16", m, rate=60.0) for m in ("turn", "doublet")]
    packets = []
    for mo in motion:
        t, f, w = mo.resample(1.0 / 60.0)
        packets += [pk.fgnetfdm_from_motion(f[k], w[k]) for k in range(t.size)]
    folder = Path(tempfile.mkdtemp(prefix="bench_online_"))
    drain = Drain()
    mc = make_computer(
        p, "127.0.0.1:0", send=drain.address, out=str(folder), washout=_washout(washout)
    )
    before = _load()
    ga = _ga_load(minutes * 60) if load == "ga" else None
    if ga is not None:
        time.sleep(5.0)  # let the GA's workers start
    stop = threading.Event()
    mc.start()
    host = threading.Thread(target=_host, args=(mc.port, packets, stop), daemon=True)
    host.start()
    t0 = time.monotonic()
    loads = []
    while time.monotonic() - t0 < minutes * 60:
        mc.wait(5.0)
        loads.append(os.getloadavg()[0])
    stop.set()
    host.join()
    park_and_stop(mc)
    if ga is not None:
        ga.terminate()
        ga.wait()
    drain.close()
    s = json.loads((folder / "session.json").read_text())
    return {
        "minutes": minutes,
        "load": load or "quiet",
        "loadavg_before": before,
        "loadavg_during_median": float(np.median(loads)) if loads else float("nan"),
        "loadavg_after": _load(),
        "realtime": s["realtime"],
        "ticks": s["ticks"],
        "deadline_misses": s["deadline_misses"],
        "miss_rate": s["deadline_misses"] / max(1, s["ticks"]),
        "max_miss_streak": s["max_miss_streak"],
        "tick_us": s["tick_us"],
        "wake_late_us": s["wake_late_us"],
        "latency_us": s["latency_us"],
        "commands_received": drain.count,
        "washout": washout,
        "washout_summary": s.get("washout", {}),
        "states": [x["state"] for x in s["states"]],
        "folder": str(folder),
    }


def _first_crossing(t, y, threshold, t0):
    k = np.flatnonzero((t >= t0) & (np.abs(y) >= threshold))
    return float(t[k[0]] - t0) if k.size else float("nan")


def delay_through_udp(rate: float = 500.0, fraction: float = 0.1) -> dict:
    """The OMCT's step test of each direct channel, sent through UDP to the running computer."""
    p = _core.Platform()
    g = p.gravity
    settings = {
        "translation_bounds": (0.5, 2.0, 20.0),
        "rotation_bounds": (1.0, 4.0, 40.0),
        "fade_time": 0.3,
    }
    results = {}
    for test in DELAY_TESTS:
        drain = Drain(keep=True)
        mc = make_computer(p, "127.0.0.1:0", format="hexapilot", send=drain.address, **settings)
        mc.start()
        amp = DEFAULT_AMPLITUDES["rotation" if test.rotational_input else "translation"]
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            addr = ("127.0.0.1", mc.port)
            t0 = time.monotonic()
            k = 0
            step_at = engaged_since = None
            while True:
                now = time.monotonic() - t0
                f, w = np.array([0.0, 0.0, g]), np.zeros(3)
                if mc.state == "engaged" and engaged_since is None:
                    engaged_since = now
                if step_at is None and engaged_since is not None and now - engaged_since > 1.0:
                    step_at = time.monotonic()  # the fade-in is over: the step
                if step_at is not None:
                    if test.rotational_input:
                        w[test.input_channel - 3] = amp
                    else:
                        f[test.input_channel] += amp
                sock.sendto(
                    pk.encode_host_packet(
                        k, now, "mda", "engage" if k == 0 else None, force=f, rate=w
                    ),
                    addr,
                )
                k += 1
                if step_at is not None and time.monotonic() - step_at > 1.5:
                    break
                if now > 20:
                    break
                delay = t0 + k / rate - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
        park_and_stop(mc)
        drain.close()
        if step_at is None:
            results[test.name] = {"status": "never engaged"}
            continue
        arr = np.array([r[0] for r in drain.records])
        cmds = pk.decode_commands(b"".join(r[1] for r in drain.records))
        keep = cmds["state"] == 2
        t_rx, c = arr[keep], cmds[keep]
        out = np.hstack([c["platform_force"], c["platform_rate"]])[:, test.output_channel]
        u = c["pose_command"]
        dt = 1.0 / mc.rate
        ud = np.gradient(u, dt, axis=0)
        udd = np.gradient(ud, dt, axis=0)
        cf, cw = head_motion(p, u, ud, udd)
        cmd = np.hstack([cf, cw])[:, test.output_channel]
        pre = t_rx < step_at
        out0, cmd0 = np.median(out[pre][-200:]), np.median(cmd[pre][-200:])
        threshold = fraction * float(np.abs(cmd[~pre] - cmd0).max())
        results[test.name] = {
            "delay_s": _first_crossing(t_rx, out - out0, threshold, step_at),
            "command_delay_s": _first_crossing(t_rx, cmd - cmd0, threshold, step_at),
        }
    offline = transport_delay(p)
    worst = max((r.get("delay_s", float("inf")) for r in results.values()), default=float("nan"))
    return {
        "rate_hz": rate,
        "axes": results,
        "offline": {a.test: a.delay for a in offline.axes},
        "worst_s": worst,
        "part60": {k: worst <= v for k, v in PART60_TRANSPORT_DELAY.items()},
        "loadavg": _load(),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=5.0, help="soak length (default 5)")
    ap.add_argument("--load", choices=("ga",), help="a GA beside the computer")
    ap.add_argument("--delay", action="store_true", help="also the transport delay through UDP")
    ap.add_argument("--no-soak", action="store_true", help="only the transport delay")
    ap.add_argument(
        "--washout",
        choices=("classical", "mpc"),
        default="classical",
        help="the computer's washout (default classical)",
    )
    args = ap.parse_args(argv)
    report = {}
    if not args.no_soak:
        r = soak(args.minutes, args.load, args.washout)
        report["soak"] = r
        t, lat = r["tick_us"], r["latency_us"]
        print(
            f"soak {r['minutes']:g} min ({r['load']}, washout {r['washout']}), "
            f"load average before {r['loadavg_before']}, "
            f"median during {r['loadavg_during_median']:.2f}, after {r['loadavg_after']}; realtime {r['realtime']}"
        )
        print(
            "| ticks | misses (rate) | tick p50 / p99 / max [us] | latency p50 / p99 / max [us] |"
        )
        print("| ---: | ---: | ---: | ---: |")
        print(
            f"| {r['ticks']} | {r['deadline_misses']} ({100 * r['miss_rate']:.4f} %) | "
            f"{t['p50']} / {t['p99']} / {t['max']} | {lat['p50']} / {lat['p99']} / {lat['max']} |"
        )
        print(
            f"targets: tick p99 < {TARGETS['tick_p99_us']} us ({'met' if t['p99'] < 50 else 'NOT met'}), "
            f"max < {TARGETS['tick_max_us']} us ({'met' if t['max'] < 500 else 'NOT met'}), "
            f"latency p99 < {TARGETS['latency_p99_us']} us ({'met' if lat['p99'] < 1500 else 'NOT met'})"
        )
        print(f"states: {' -> '.join(r['states'])}; max miss streak {r['max_miss_streak']}")
        w = r["washout_summary"]
        solver = w.get("solver")
        if solver:
            sw, sc = solver["solve_us"], solver["solve_cpu_us"]
            print(
                "| solves | late (missed the control period) | solver failures | washout failures "
                "| solve p50 / p99 / max [us] | solve CPU p50 / p99 / max [us] |"
            )
            print("| ---: | ---: | ---: | ---: | ---: | ---: |")
            print(
                f"| {solver['solves']} | {solver['late']} | {solver['failures']} | "
                f"{w['failures']} | {sw['p50']} / {sw['p99']} / {sw['max']} | "
                f"{sc['p50']} / {sc['p99']} / {sc['max']} |"
            )
            print(
                f"solver thread SCHED_FIFO: {solver['solver_realtime']}; control period "
                f"{1e3 * solver['control_period_s']:g} ms"
            )
    if args.delay or args.no_soak:
        d = delay_through_udp()
        report["delay"] = d
        print(
            f"transport delay through UDP (host at {d['rate_hz']:g} Hz), load average {d['loadavg']}:"
        )
        print("| axis | online [ms] | commanded [ms] | offline delay.py [ms] |")
        print("| --- | ---: | ---: | ---: |")
        for name, r in d["axes"].items():
            print(
                f"| {name} | {1e3 * r.get('delay_s', float('nan')):.1f} | "
                f"{1e3 * r.get('command_delay_s', float('nan')):.1f} | {1e3 * d['offline'][name]:.1f} |"
            )
        print(f"worst {1e3 * d['worst_s']:.1f} ms; Part 60: {d['part60']}")
    print(json.dumps(report, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
