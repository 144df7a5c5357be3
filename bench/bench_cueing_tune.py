"""Benchmark of washout tuning: cueing evaluations per second of a CueingProblem (the C++ batch of
cueing runs: one and two threads, the loop in SIMD lanes or the scalar loop), against the plain
lane loop (simulate_batch) of the same runs and steps in the same run, and a full GA's wall time.

    python bench/bench_cueing_tune.py            # the F-16 doublet (10 s at 1 kHz), a few minutes
    python bench/bench_cueing_tune.py --quick    # 3 s of it, population 10, 3 generations

Prints a markdown table: medians of repeats, the ways of evaluating interleaved in each repeat so
that the shared machine's noise hits them alike; ratios are within one run. The issue's targets:
at least 200 evaluations per second on two threads, i.e. a cueing step at most 1.5 times a plain
lane-loop step.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

import hexapilot as hp
from hexapilot import _core, tuning
from hexapilot import cueing as cu
from hexapilot.scenario import load_scenario
from hexapilot.tuning.cueing import CueingProblem


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 s of motion, a small GA")
    ap.add_argument("--repeats", type=int, default=5, help="repeats of each evaluation timing")
    ap.add_argument("--batch", type=int, default=64, help="gene vectors per timed evaluation")
    ap.add_argument(
        "--population", type=int, default=None, help="GA population (default the scenario's)"
    )
    ap.add_argument(
        "--generations", type=int, default=None, help="GA generations (default the scenario's)"
    )
    args = ap.parse_args(argv)
    sc = load_scenario("cue_f16_doublet")
    duration = 3.0 if args.quick else None
    repeats = 2 if args.quick else args.repeats
    population = args.population or (10 if args.quick else sc.tuning.population)
    generations = args.generations or (3 if args.quick else sc.tuning.generations)
    threads = (1, min(2, os.cpu_count() or 1))

    motion = cu.fly("f16", "doublet", duration=duration)
    problems = {
        (th, lanes): CueingProblem(
            [motion], genes=sc.cueing.genes, dt=sc.dt, threads=th, lanes=lanes
        )
        for th in threads
        for lanes in (-1, 0)
    }
    pr = problems[(1, -1)]
    rng = np.random.default_rng(1)
    genes = rng.uniform(pr.bounds.lower, pr.bounds.upper, (args.batch, pr.n_genes))
    steps = motion.resample(sc.dt)[0].size - 1
    # The plain lane loop: as many CTC runs of as many steps, on path1 (no cueing around it).
    platform = pr.platform
    ctc_genes = np.tile([60.0, 900.0] * 6, (args.batch, 1))
    path1 = hp.trajectory("path1")
    times: dict[str, list[float]] = {}
    for _ in range(repeats):
        for (th, lanes), p in problems.items():
            a = time.perf_counter()
            p.evaluate(genes)
            kind = "lanes" if lanes else "scalar loop"
            times.setdefault(f"cueing, {kind}, {th} thread(s)", []).append(time.perf_counter() - a)
        for th in threads:
            a = time.perf_counter()
            hp.simulate_batch(
                platform,
                platform,
                "ctc",
                path1,
                ctc_genes,
                t_span=steps * sc.dt,
                dt=sc.dt,
                threads=th,
            )
            times.setdefault(f"plain lane loop (simulate_batch), {th} thread(s)", []).append(
                time.perf_counter() - a
            )

    simd = _core.simd_info()
    print(
        f"F-16 doublet, {motion.duration:g} s at dt = {sc.dt:g} s ({steps} steps), {pr.n_genes} "
        f"genes, batches of {args.batch}, median of {repeats}; lanes {simd['lane_width']} wide "
        f"({simd['lane_isa']}); load average {os.getloadavg()[0]:.2f}\n"
    )
    print("| evaluation | evaluations/s | steps/s |")
    print("| --- | ---: | ---: |")
    for name, ts in times.items():
        m = statistics.median(ts)
        print(f"| {name} | {args.batch / m:.1f} | {args.batch * steps / m / 1e6:.2f}M |")
    for th in threads:
        cue_t = times[f"cueing, lanes, {th} thread(s)"]
        plain_t = times[f"plain lane loop (simulate_batch), {th} thread(s)"]
        ratio = statistics.median([c / p for c, p in zip(cue_t, plain_t)])
        print(
            f"\n{th} thread(s): a cueing step costs x{ratio:.2f} a plain lane-loop step "
            f"(same run; target at most x1.5)"
        )

    problem = problems[(threads[-1], -1)]
    t0, c0 = time.perf_counter(), time.process_time()
    result = tuning.tune(
        problem, population=population, generations=generations, seed=1, progress=False
    )
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    print(
        f"\nfull GA (population {population}, generations {generations}, {threads[-1]} threads): "
        f"{result.evaluations} evaluations in {wall:.1f} s wall ({cpu:.1f} s CPU), "
        f"{result.evaluations / wall:.1f} evaluations/s; best cost {result.best_cost:.4g} "
        f"against the default's {pr.evaluate(pr.default_genes()[None])[0]:.4g}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
