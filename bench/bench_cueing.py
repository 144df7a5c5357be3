"""Benchmark of a cueing run: the 30 s 737 turn at 1 kHz through the C++ pipeline (washout, loop,
head motion, perception, metrics), against a plain closed loop of the same length with the same
controller, in the same run.

    python bench/bench_cueing.py            # about 30 s
    python bench/bench_cueing.py --quick    # a few seconds

Prints a markdown table (medians of repeats, the stages interleaved in each repeat so that the
shared machine's noise hits them alike) and the ratios within the run. The issue's target:
cue() at most 1.2 times a plain simulate() of the same length with the same controller.
"""

from __future__ import annotations

import argparse
import os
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
    washout = cu.default_washout(platform)
    ranges = cu.workspace_ranges(platform)
    _, f, w = motion.resample(dt)
    n_steps = f.shape[0] - 1
    # The same reference as a plain trajectory: the loop alone does exactly the pipeline's loop work.
    r0 = cu.cue(motion, washout, platform, ctrl, dt=dt, ranges=ranges)
    assert r0.ok, r0.message
    reference = _core._sampled_trajectory(dt, r0.u_d, r0.u_d_dot, r0.u_d_ddot)
    path1 = hp.trajectory("path1")

    names = (
        "cue()",
        "the pipeline alone (C++ run over the series)",
        "simulate(), the same reference",
        "simulate(), path1",
        "washout alone",
        "Pipeline.push from Python, a sample at a time",
    )
    times: dict[str, list[float]] = {k: [] for k in names}
    stream = min(f.shape[0], 3000)  # the Python stepping API on the first 3 s
    for _ in range(repeats):
        a = time.perf_counter()
        r = cu.cue(motion, washout, platform, ctrl, dt=dt, ranges=ranges)
        b = time.perf_counter()
        p = _core.CueingPipeline(platform, ctrl, washout, dt, None, True, None, ranges, "simulated")
        p.run(f, w)
        c = time.perf_counter()
        hp.simulate(
            platform, ctrl, reference, t_span=n_steps * dt, dt=dt, start=(r0.u_d[0], np.zeros(6))
        )
        d = time.perf_counter()
        hp.simulate(platform, ctrl, path1, t_span=n_steps * dt, dt=dt)
        e = time.perf_counter()
        _core._washout(washout, platform.home_pose, platform.gravity, dt, f, w)
        g = time.perf_counter()
        s = cu.Pipeline(platform, washout, ctrl, dt=dt, ranges=ranges)
        s.reset(f[0], w[0])
        for k in range(1, stream):
            s.push(f[k], w[k])
        h = time.perf_counter()
        for k, v in zip(names, (b - a, c - b, d - c, e - d, g - e, (h - g) * f.shape[0] / stream)):
            times[k].append(v)
        assert r.ok

    print(
        f"737 turn, {duration:g} s at dt = {dt * 1e3:g} ms ({n_steps} steps), median of {repeats}; "
        f"JSBSim at 120 Hz (first fly() {fly_s:.3f} s); load average {os.getloadavg()[0]:.2f}\n"
    )
    print("| stage | median [ms] | runs/s | real time x |")
    print("| --- | ---: | ---: | ---: |")
    for k, v in times.items():
        m = statistics.median(v)
        print(f"| {k} | {1e3 * m:.1f} | {1 / m:.1f} | {duration / m:.0f} |")
    ratio = statistics.median(
        [x / y for x, y in zip(times["cue()"], times["simulate(), the same reference"])]
    )
    ratio1 = statistics.median([x / y for x, y in zip(times["cue()"], times["simulate(), path1"])])
    print(
        f"\ncue() over simulate() on the same reference (same steps, same controller, same run): "
        f"x{ratio:.2f} (on path1: x{ratio1:.2f}); target at most x1.2"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
