"""Solve time of the model-predictive washout (mpc.hpp): one QP per control period.

Runs ``_core._mpc_washout`` (the C++ loop over the MPC, every solve timed inside it by the wall
clock and the thread's CPU clock) on a recorded JSBSim manoeuvre (or, without jsbsim, a synthetic
motion of the same size) for each preset, and prints the solves' p50, p99 and max with the QP's
size and horizon. The issue's budget: p99 under 2 ms at a horizon of at least 1 s.

Usage::

    python bench/bench_mpc.py            # every shipped manoeuvre of the f16 and the 737, both presets
    python bench/bench_mpc.py --quick    # one manoeuvre, one preset

The CPU-time column excludes time the thread was preempted (a loaded machine); the wall-time one is
what a real-time loop sees. Prints a markdown table (and writes it to ``--output`` if given).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

from hexapilot import _core
from hexapilot import cueing as cu

DT = 0.01  # the MPC's own rate (the control period): the loop's 1 kHz does not change the solves


def _motions(quick: bool):
    try:
        import jsbsim  # noqa: F401
    except ImportError:
        t = np.arange(0, 20, DT)
        f = np.column_stack([np.sin(t), 0.5 * np.sin(1.7 * t), 9.81 + 0.8 * np.sin(2.3 * t)])
        w = np.column_stack([0.1 * np.sin(1.3 * t), 0.1 * np.sin(0.9 * t), 0.05 * np.sin(t)])
        yield "synthetic", cu.AircraftMotion(t, f, w)
        return
    aircraft = ["f16"] if quick else ["f16", "737"]
    manoeuvres = ["doublet"] if quick else sorted(cu.MANOEUVRES)
    for a in aircraft:
        for m in manoeuvres:
            yield f"{a} {m}", cu.fly(a, m)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--output", type=Path)
    args = ap.parse_args(argv)
    mpc = cu.MPCWashout()
    size = mpc.size
    presets = ["prototype"] if args.quick else list(_core.Platform.preset_names)
    lines = [
        f"MPC defaults: horizon {size['horizon']:.2f} s, {size['variables']} variables, "
        f"{size['constraints']} constraints; load average {os.getloadavg()[0]:.1f} "
        f"on {os.cpu_count()} CPUs",
        "",
        "| motion | preset | solves | failures | wall p50 [ms] | wall p99 [ms] | wall max [ms] "
        "| CPU p50 [ms] | CPU p99 [ms] | CPU max [ms] |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for label, motion in _motions(args.quick):
        _, f, w = motion.resample(DT)
        for name in presets:
            platform = _core.Platform.preset(name)
            wo = _core._mpc_washout(mpc, platform, DT, f, w, cu.DEFAULT_HEAD)
            wall = 1e3 * np.asarray(wo["solve_times"])
            cpu = 1e3 * np.asarray(wo["solve_cpu_times"])
            c = wo["counters"]
            lines.append(
                f"| {label} | {name} | {c['solves']} | {c['solver_failures']} | "
                f"{np.percentile(wall, 50):.3f} | {np.percentile(wall, 99):.3f} | {wall.max():.3f} | "
                f"{np.percentile(cpu, 50):.3f} | {np.percentile(cpu, 99):.3f} | {cpu.max():.3f} |"
            )
            print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.output:
        args.output.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
