"""Wall time of the paper's genetic algorithm (Table I) on this machine.

The full Table I GA is population 100 and 100 generations after the initial one, about
10,000 cost evaluations (fewer: unchanged clones are not re-evaluated), each a closed-loop run
of t_span = 4 s at dt = 1 ms (4,000 RK4 steps) through hexapilot.simulate_batch on all cores.
The goal for one path and one controller: under 90 s.

Usage::

    python bench/bench_ga.py                      # path1, NCT, Table I settings
    python bench/bench_ga.py --quick              # population 20, 5 generations
    python bench/bench_ga.py --scenario path2 --controller ctc --threads 1
    python bench/bench_ga.py --json out.json      # also write the figures as JSON
    python bench/bench_ga.py --lanes 0            # the scalar loop instead of the SIMD lanes

Prints the wall time, evaluations, evaluations per second and simulated steps per second,
the best cost and genes, and the time spent outside simulate_batch (GA overhead).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np

import hexapilot as hp
from hexapilot import tuning


class TimedEvaluate:
    """Wrap a problem's evaluate to measure the time spent inside simulate_batch."""

    def __init__(self, problem: tuning.TuningProblem):
        self.problem = problem
        self.seconds = 0.0
        self.calls = 0

    def __call__(self, genes: np.ndarray) -> np.ndarray:
        t0 = time.perf_counter()
        costs = self.problem.evaluate(genes)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        return costs


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="path1", help="trajectory name (default path1)")
    parser.add_argument("--controller", default="nct", choices=("ctc", "nct"))
    parser.add_argument("--population", type=int, default=100)
    parser.add_argument("--generations", type=int, default=100)
    parser.add_argument("--quick", action="store_true", help="population 20, 5 generations")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--threads", type=int, default=None, help="default: all cores")
    parser.add_argument("--t-span", type=float, default=None, help="default: the scenario's")
    parser.add_argument("--dt", type=float, default=1e-3)
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--json", default=None, help="write the figures to this JSON file")
    parser.add_argument(
        "--lanes",
        type=int,
        default=-1,
        help="simulate_batch's kernel: -1 the widest SIMD lanes (default), 0 scalar, 2/4/8",
    )
    args = parser.parse_args(argv)
    if args.quick:
        args.population, args.generations = 20, 5

    problem = tuning.TuningProblem(
        controller=args.controller,
        trajectory=args.scenario,
        t_span=args.t_span,
        dt=args.dt,
        threads=args.threads,
        lanes=args.lanes,
    )
    t_span = args.t_span if args.t_span is not None else hp.trajectory(args.scenario).default_t_span
    steps = round(t_span / args.dt)
    timed = TimedEvaluate(problem)
    t0, cpu0 = time.perf_counter(), time.process_time()
    result = tuning.tune(
        timed,
        args.controller,
        bounds=problem.bounds,
        population=args.population,
        generations=args.generations,
        seed=args.seed,
        progress=not args.no_progress,
        description=problem.describe(),
    )
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0

    figures = {
        "scenario": args.scenario,
        "controller": args.controller,
        "population": args.population,
        "generations": args.generations,
        "seed": args.seed,
        "threads": args.threads or os.cpu_count(),
        "lanes": args.lanes,
        "simd": hp._core.simd_info(),
        "t_span": t_span,
        "dt": args.dt,
        "wall_time_s": wall,
        "cpu_time_s": cpu,
        "evaluations": result.evaluations,
        "evals_per_second": result.evaluations / wall,
        "steps_per_second": result.evaluations * steps / wall,
        "simulate_batch_s": timed.seconds,
        "overhead_s": wall - timed.seconds,
        "best_cost": result.best_cost,
        "best_genes": result.best,
        "failed_in_last_generation": result.logbook[-1]["n_failed"],
        "version": hp.__version__,
        "machine": f"{platform.machine()} {os.cpu_count()} cores, {platform.python_version()}",
    }
    print(
        f"GA {args.controller} on {args.scenario}: population {args.population}, "
        f"{args.generations} generations, t_span {t_span} s, dt {args.dt} s, "
        f"threads {figures['threads']}, lanes {args.lanes} ({figures['simd']['lane_isa'] if args.lanes else 'scalar'})"
    )
    print(f"  wall time        {wall:9.2f} s   (goal for Table I: < 25 s)")
    print(
        f"  CPU time         {cpu:9.2f} s   ({cpu / wall:.2f} CPU-s per s; on {figures['threads']} free cores: "
        f"about {cpu / figures['threads']:.1f} s)"
    )
    print(f"  evaluations      {result.evaluations:9d}")
    print(f"  evaluations/s    {figures['evals_per_second']:9.1f}")
    print(f"  steps/s          {figures['steps_per_second']:9.0f}")
    print(f"  in simulate_batch{timed.seconds:9.2f} s, GA overhead {figures['overhead_s']:.2f} s")
    print(f"  best cost        {result.best_cost:.6g} (Eq. 39)")
    print("  best genes       " + ", ".join(f"{k}={v:.4g}" for k, v in result.best.items()))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(figures, f, indent=1)
    return figures


if __name__ == "__main__":
    main()
