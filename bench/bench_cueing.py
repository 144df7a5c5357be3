"""Benchmark of a cueing run: a 30 s manoeuvre at 1 kHz through the classical washout and the
closed loop (both C++), and the whole chain with head motion, vestibular models and metrics.

    python bench/bench_cueing.py            # about 20 s
    python bench/bench_cueing.py --quick    # a few seconds

Prints a markdown table (median of repeats, runs per second; the stages interleaved in each
repeat so that machine noise hits them alike).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import hexapilot as hp
from hexapilot import _core
from hexapilot import cueing as cu


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 s of motion, 3 repeats")
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args(argv)
    duration = 3.0 if args.quick else 30.0
    repeats = 3 if args.quick else args.repeats
    dt = 1e-3

    t0 = time.perf_counter()
    motion = cu.fly("737", "turn", duration=duration)
    fly_s = time.perf_counter() - t0
    platform = hp.Platform()
    ctrl = cu.default_controller(platform)
    washout = cu.ClassicalWashout()
    ranges = cu.workspace_ranges(platform)
    home = np.asarray(platform.home_pose)
    _, f, w = motion.resample(dt)
    n_steps = f.shape[0] - 1

    path1 = hp.trajectory("path1")
    times = {
        "washout": [],
        "loop": [],
        "washout + loop": [],
        "cue()": [],
        "fly()": [],
        "reference: loop on path1": [],
    }
    for _ in range(repeats):
        a = time.perf_counter()
        wo = _core._washout(washout, home, platform.gravity, dt, f, w)
        b = time.perf_counter()
        res = hp.simulate(
            platform,
            ctrl,
            wo["trajectory"],
            t_span=n_steps * dt,
            dt=dt,
            start=(wo["u"][0], np.zeros(6)),
        )
        c = time.perf_counter()
        r = cu.cue(motion, washout, platform, ctrl, dt=dt, ranges=ranges)
        d = time.perf_counter()
        cu.fly("737", "turn", duration=duration)
        e = time.perf_counter()
        hp.simulate(platform, ctrl, path1, t_span=n_steps * dt, dt=dt)
        f_ = time.perf_counter()
        times["reference: loop on path1"].append(f_ - e)
        times["washout"].append(b - a)
        times["loop"].append(c - b)
        times["washout + loop"].append(c - a)
        times["cue()"].append(d - c)
        times["fly()"].append(e - d)
        assert res.status == "ok" and r.status == "ok"

    print(
        f"737 coordinated turn, {duration:g} s at dt = {dt * 1e3:g} ms ({n_steps} steps), "
        f"median of {repeats}; JSBSim at 120 Hz (first fly() {fly_s:.3f} s)\n"
    )
    print("| stage | median [ms] | runs/s | real time x |")
    print("| --- | ---: | ---: | ---: |")
    for k, v in times.items():
        m = statistics.median(v)
        print(f"| {k} | {1e3 * m:.1f} | {1 / m:.1f} | {duration / m:.0f} |")
    m = statistics.median(times["washout + loop"])
    ref = statistics.median(times["reference: loop on path1"])
    print(f"\nwashout + loop over the plain loop on path1 (same steps, same run): x{m / ref:.2f}")
    print(
        f"\nwashout + loop: {n_steps / m / 1e3:.0f}k steps/s; "
        f"{'under' if m < 0.1 * duration / 30.0 else 'OVER'} the 0.1 s per 30 s target"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
