"""Throughput of simulate_batch: the SIMD lanes against the scalar loop, 1 and 2 threads, and
the portable build (HEXAPILOT_NATIVE=OFF, as a wheel) against the native one, in one run.

The work (docs/throughput.md): NCT, path 1, 4 s at 1 ms (4,000 RK4 steps a run), hold, plant = model,
N runs with gains spread around the defaults. Every configuration is timed once per repeat,
in an interleaved order, and each ratio is taken within a repeat so that load changing during
the run affects both sides; the tables give medians over the repeats.

Usage::

    python bench/bench_batch.py                    # native only (the installed extension)
    python bench/bench_batch.py --portable         # also build and time the portable extension
    python bench/bench_batch.py --repeats 9 --runs 64 --output bench/batch.md

--portable builds the extension with -DHEXAPILOT_NATIVE=OFF into build/portable-py (about a
minute the first time) and times it in a subprocess that imports it in place of the installed
one (same Python sources).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PORTABLE = ROOT / "build" / "portable-py"


def genes(n: int):
    import numpy as np

    rng = np.random.default_rng(12)
    g = np.empty((n, 16))
    for i in range(6):
        kp = 900.0 * rng.uniform(0.8, 1.25, n)
        g[:, 2 * i] = 2.0 * np.sqrt(kp) * rng.uniform(0.9, 1.1, n)
        g[:, 2 * i + 1] = kp
    g[:, 12] = rng.uniform(0.7, 1.0, n)
    g[:, 13] = rng.uniform(1.0, 1.3, n)
    g[:, 14] = rng.uniform(1e-3, 1e-2, n)
    g[:, 15] = rng.uniform(1e-2, 1e-1, n)
    return g


def measure(configs: list[tuple[int, int]], runs: int) -> dict:
    """Steps/s of simulate_batch for each (threads, lanes), one timing each (this process)."""
    import hexapilot as hp

    plant = hp.Platform()
    traj = hp.trajectory("path1")
    g = genes(runs)
    out = {"simd": hp._core.simd_info()}
    for threads, lanes in configs:
        t0, c0 = time.perf_counter(), time.process_time()
        costs = hp.simulate_batch(
            plant, plant, "nct", traj, g, t_span=4.0, dt=1e-3, threads=threads, lanes=lanes
        )
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        out[f"{threads},{lanes}"] = {
            "steps_per_s": runs * 4000 / wall,
            "steps_per_cpu_s": runs * 4000 / cpu,
            "cpu_per_wall": cpu / wall,
            "costs": [float(c) for c in costs],
        }
    return out


def build_portable() -> Path:
    """The extension built with HEXAPILOT_NATIVE=OFF, next to a copy of the Python package."""
    import pybind11

    build = PORTABLE / "cmake"
    subprocess.run(
        [
            "cmake",
            "-S",
            str(ROOT),
            "-B",
            str(build),
            "-DHEXAPILOT_PYTHON=ON",
            "-DHEXAPILOT_NATIVE=OFF",
            "-DCMAKE_BUILD_TYPE=Release",
            f"-Dpybind11_DIR={pybind11.get_cmake_dir()}",
            f"-DPython_EXECUTABLE={sys.executable}",
            "-DSKBUILD_PROJECT_VERSION=0.1.0",
        ],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    subprocess.run(
        ["cmake", "--build", str(build), "-j", str(os.cpu_count() or 2), "--target", "_core"],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    pkg = PORTABLE / "pkg"
    shutil.rmtree(pkg, ignore_errors=True)
    shutil.copytree(ROOT / "python" / "hexapilot", pkg / "hexapilot")
    for so in build.glob("_core*.so"):
        shutil.copy(so, pkg / "hexapilot" / so.name)
    return pkg


def measure_in(pkg: Path | None, configs, runs) -> dict:
    env = dict(os.environ)
    if pkg is not None:
        env["PYTHONPATH"] = str(pkg) + os.pathsep + env.get("PYTHONPATH", "")
    code = (
        f"import sys, json; sys.path.insert(0, {str(Path(__file__).parent)!r}); import bench_batch as b; "
        f"print(json.dumps(b.measure({configs!r}, {runs})))"
    )
    r = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True, cwd="/"
    )
    return json.loads(r.stdout.strip().splitlines()[-1])


def main(argv=None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--runs", type=int, default=32, help="runs per batch (a multiple of 16 fills the lanes)"
    )
    parser.add_argument(
        "--portable", action="store_true", help="also build and time the portable extension"
    )
    parser.add_argument("--output", default=None, help="also write the markdown to this file")
    args = parser.parse_args(argv)

    configs = [(1, 0), (1, -1), (2, 0), (2, -1)]
    variants = {"native": None}
    if args.portable:
        variants["portable"] = build_portable()
    samples: dict[str, list[dict]] = {v: [] for v in variants}
    t_start = time.perf_counter()
    for _ in range(args.repeats):
        for name, pkg in variants.items():
            samples[name].append(measure_in(pkg, configs, args.runs))
    wall = time.perf_counter() - t_start

    def med(name, key, f=lambda d: d):
        return statistics.median(f(s)[key]["steps_per_s"] for s in samples[name])

    def ratio(name, num, den, other=None, field="steps_per_s"):
        other = other or name
        return statistics.median(
            a[num][field] / b[den][field] for a, b in zip(samples[name], samples[other])
        )

    def cpu(name, key):
        return statistics.median(s[key]["cpu_per_wall"] for s in samples[name])

    # Same results whatever the path, threads or build (to round-off).
    import numpy as np

    ref = np.array(samples["native"][0]["1,0"]["costs"])
    worst = 0.0
    for name in variants:
        for s in samples[name]:
            for key in (f"{t},{l}" for t, l in configs):
                worst = max(
                    worst, float(np.max(np.abs(np.array(s[key]["costs"]) - ref) / np.abs(ref)))
                )
    info = samples["native"][0]["simd"]
    load = os.getloadavg()
    lines = [
        f"Command: `python bench/bench_batch.py{' --portable' if args.portable else ''} --repeats {args.repeats} "
        f"--runs {args.runs}`",
        "",
        f"simulate_batch, NCT, path 1, 4 s at 1 ms, {args.runs} runs; median of {args.repeats} interleaved repeats. "
        f"Lanes: width {info['lane_width']} ({info['lane_isa']}); native build: {info['build_isa']}. "
        f"Load average at the end: {load[0]:.2f}, {load[1]:.2f}, {load[2]:.2f} on {os.cpu_count()} cores.",
        "",
        "| build | kernel | 1 thread (steps/s) | 2 threads (steps/s) | 2 threads / 1 | CPU-s per s, 1 / 2 threads "
        "| 2-thread efficiency per CPU-s |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for name in variants:
        for lanes, label in ((0, "scalar loop"), (-1, "SIMD lanes")):
            lines.append(
                f"| {name} | {label} | {med(name, f'1,{lanes}'):,.0f} | {med(name, f'2,{lanes}'):,.0f} | "
                f"x{ratio(name, f'2,{lanes}', f'1,{lanes}'):.2f} | {cpu(name, f'1,{lanes}'):.2f} / "
                f"{cpu(name, f'2,{lanes}'):.2f} | "
                f"{ratio(name, f'2,{lanes}', f'1,{lanes}', field='steps_per_cpu_s'):.2f} |"
            )
    lines += [
        "",
        "| ratio (median of per-repeat ratios) | 1 thread | 2 threads |",
        "| --- | ---: | ---: |",
    ]
    for name in variants:
        lines.append(
            f"| {name}: lanes / scalar | x{ratio(name, '1,-1', '1,0'):.2f} | x{ratio(name, '2,-1', '2,0'):.2f} |"
        )
    if args.portable:
        for lanes, label in ((-1, "lanes"), (0, "scalar")):
            for field, unit in (("steps_per_s", "steps/s"), ("steps_per_cpu_s", "steps per CPU-s")):
                lines.append(
                    f"| portable / native, {label}, {unit} | "
                    f"{ratio('portable', f'1,{lanes}', f'1,{lanes}', 'native', field):.3f} | "
                    f"{ratio('portable', f'2,{lanes}', f'2,{lanes}', 'native', field):.3f} |"
                )
    lines += [
        "",
        "CPU-s per s is the process's CPU time over the wall time (how much of the cores the run got; "
        "2.0 is both cores); the efficiency is steps per CPU-second on 2 threads over 1 thread: 1.0 means the "
        "threads cost nothing extra (no false sharing or contention), whatever the load.",
        "",
        f"Largest relative difference of any cost from the native scalar loop's: {worst:.1e}. "
        f"Benchmark wall time: {wall:.0f} s.",
    ]
    text = "\n".join(lines)
    print(text)
    if args.output:
        Path(args.output).write_text(text + "\n", encoding="utf-8")
    return text


if __name__ == "__main__":
    main()
