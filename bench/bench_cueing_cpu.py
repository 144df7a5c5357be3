"""CPU-time ratios of the cueing pipeline, for a loaded machine: the CPU time a single-threaded
run uses is far less sensitive to other processes than its wall time.

    python bench/bench_cueing_cpu.py            # a few minutes
    python bench/bench_cueing_cpu.py --quick    # 3 s of each manoeuvre, 3 repeats

Prints, with the load average: cue() of the 737 turn against simulate() on the same reference
with the same controller (thread CPU time; the issue's target: at most x1.2), and a batch of
cueing runs of the F-16 doublet against a plain lane-loop batch (simulate_batch) of as many runs
and steps, one thread (process CPU time; target: a cueing step at most x1.5 a lane-loop step),
and the same two batches on two threads in wall time (the issue's 200 evaluations per second on
two threads; wall time needs two free cores). Interleaved repeats, medians of the per-repeat
ratios.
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
from hexapilot.scenario import load_scenario
from hexapilot.tuning.cueing import CueingProblem


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 s of each manoeuvre, 3 repeats")
    ap.add_argument("--rows", type=int, default=16, help="gene vectors per batch")
    ap.add_argument("--no-threads", action="store_true", help="skip the two-thread wall-time batch")
    args = ap.parse_args(argv)
    repeats = 3 if args.quick else 7
    dt = 1e-3

    motion = cu.fly("737", "turn", duration=3.0 if args.quick else 30.0)
    p = hp.Platform()
    ctrl, washout = cu.default_controller(p), cu.default_washout(p)
    ranges = cu.workspace_ranges(p)
    r0 = cu.cue(motion, washout, p, ctrl, dt=dt, ranges=ranges)
    assert r0.ok, r0.message
    reference = _core._sampled_trajectory(dt, r0.u_d, r0.u_d_dot, r0.u_d_ddot)
    n = r0.t.size - 1
    cue_t, sim_t = [], []
    for _ in range(repeats):
        t = time.thread_time()
        cu.cue(motion, washout, p, ctrl, dt=dt, ranges=ranges)
        cue_t.append(time.thread_time() - t)
        t = time.thread_time()
        hp.simulate(p, ctrl, reference, t_span=n * dt, dt=dt, start=(r0.u_d[0], np.zeros(6)))
        sim_t.append(time.thread_time() - t)
    ratio = statistics.median([a / b for a, b in zip(cue_t, sim_t)])
    print(
        f"load {os.getloadavg()[0]:.1f}: 737 turn, {motion.duration:g} s at 1 kHz, median of "
        f"{repeats}: cue() {1e3 * statistics.median(cue_t):.1f} ms CPU, simulate() on the same "
        f"reference {1e3 * statistics.median(sim_t):.1f} ms CPU: x{ratio:.3f} (target at most x1.2)"
    )

    sc = load_scenario("cue_f16_doublet")
    doublet = cu.fly("f16", "doublet", **({"duration": 3.0} if args.quick else {}))
    problem = CueingProblem([doublet], genes=sc.cueing.genes, dt=sc.dt, threads=1)
    rng = np.random.default_rng(1)
    genes = rng.uniform(problem.bounds.lower, problem.bounds.upper, (args.rows, problem.n_genes))
    steps = doublet.resample(sc.dt)[0].size - 1
    ctc = np.tile([60.0, 900.0] * 6, (args.rows, 1))
    path1 = hp.trajectory("path1")
    batch_t, lane_t = [], []
    for _ in range(max(3, repeats - 2)):
        t = time.process_time()
        problem.evaluate(genes)
        batch_t.append(time.process_time() - t)
        t = time.process_time()
        hp.simulate_batch(p, p, "ctc", path1, ctc, t_span=steps * sc.dt, dt=sc.dt, threads=1)
        lane_t.append(time.process_time() - t)
    mb, ml = statistics.median(batch_t), statistics.median(lane_t)
    ratio = statistics.median([a / b for a, b in zip(batch_t, lane_t)])
    simd = _core.simd_info()
    print(
        f"load {os.getloadavg()[0]:.1f}: F-16 doublet, {doublet.duration:g} s, {args.rows} rows, "
        f"one thread, lanes {simd['lane_width']} wide: cueing batch {args.rows / mb:.1f} "
        f"evaluations per CPU-second ({args.rows * steps / mb / 1e6:.2f}M steps/s), plain lane "
        f"loop {args.rows * steps / ml / 1e6:.2f}M steps/s: x{ratio:.3f} (target at most x1.5)"
    )
    if args.no_threads:
        return 0
    problem2 = CueingProblem([doublet], genes=sc.cueing.genes, dt=sc.dt, threads=2)
    rows2 = 2 * args.rows
    genes2 = rng.uniform(problem.bounds.lower, problem.bounds.upper, (rows2, problem.n_genes))
    ctc2 = np.tile([60.0, 900.0] * 6, (rows2, 1))
    batch_w, lane_w = [], []
    for _ in range(max(3, repeats - 2)):
        t = time.perf_counter()
        problem2.evaluate(genes2)
        batch_w.append(time.perf_counter() - t)
        t = time.perf_counter()
        hp.simulate_batch(p, p, "ctc", path1, ctc2, t_span=steps * sc.dt, dt=sc.dt, threads=2)
        lane_w.append(time.perf_counter() - t)
    mb, ml = statistics.median(batch_w), statistics.median(lane_w)
    ratio = statistics.median([a / b for a, b in zip(batch_w, lane_w)])
    print(
        f"load {os.getloadavg()[0]:.1f}: F-16 doublet, {doublet.duration:g} s, {rows2} rows, "
        f"two threads, wall time: cueing batch {rows2 / mb:.1f} evaluations/s "
        f"({rows2 * steps / mb / 1e6:.2f}M steps/s), plain lane loop "
        f"{rows2 * steps / ml / 1e6:.2f}M steps/s: x{ratio:.3f} (target 200 evaluations/s of "
        f"the 10 s doublet)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
