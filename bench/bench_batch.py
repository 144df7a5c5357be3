"""Throughput of simulate_batch: the SIMD lanes against the scalar loop, 1 and 2 threads, the
portable build (HEXAPILOT_NATIVE=OFF, as a wheel) against the native one, and this tree against
another git revision (the before and after of a change), in one run.

The work (docs/throughput.md): NCT, path 1, 4 s at 1 ms (4,000 RK4 steps a run), hold, plant = model,
N runs with gains spread around the defaults. Every configuration is timed once per repeat,
in an interleaved order, and each ratio is taken within a repeat so that load changing during
the run affects both sides; the tables give medians over the repeats.

Usage::

    python bench/bench_batch.py                    # native only (the installed extension)
    python bench/bench_batch.py --portable         # also build and time the portable extension
    python bench/bench_batch.py --repeats 9 --runs 64 --output bench/batch.md
    python bench/bench_batch.py --against main     # this tree against main, both built here

--portable builds the extension with -DHEXAPILOT_NATIVE=OFF into build/portable-py (about a
minute the first time) and times it in a subprocess that imports it in place of the installed
one (same Python sources).

--against REF builds, with the same CMake settings (Release, native), both the extension of
this work tree into build/bench-tree and that of the git revision REF (``git archive``) into
build/bench-<sha>, each beside its own Python package, and times them in alternating
subprocesses; the installed extension is not used, so that a stale build cannot be timed as
"after". Each repeat also times one row alone in lanes of the CPU's width and on the scalar loop
(where a block of lanes is mostly empty).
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


def measure(configs: list[tuple], runs: int) -> dict:
    """Steps/s of simulate_batch for each (threads, lanes) on ``runs`` rows, or (threads,
    lanes, rows), one timing each (this process). lanes "W" is the CPU's widest lanes, named
    explicitly (simulate_batch's own -1 may take the scalar loop for few rows)."""
    import hexapilot as hp

    plant = hp.Platform()
    traj = hp.trajectory("path1")
    info = hp._core.simd_info()
    out = {"simd": info, "package": str(Path(hp.__file__).resolve().parent)}
    for config in configs:
        threads, lanes, rows = (*config, runs)[:3]
        g = genes(rows)
        width = info["lane_width"] if lanes == "W" else lanes
        t0, c0 = time.perf_counter(), time.process_time()
        costs = hp.simulate_batch(
            plant, plant, "nct", traj, g, t_span=4.0, dt=1e-3, threads=threads, lanes=width
        )
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        out[key(threads, lanes, rows if len(config) > 2 else None)] = {
            "steps_per_s": rows * 4000 / wall,
            "steps_per_cpu_s": rows * 4000 / cpu,
            "cpu_per_wall": cpu / wall,
            "costs": [float(c) for c in costs],
        }
    return out


def key(threads, lanes, rows=None) -> str:
    return f"{threads},{lanes}" if rows is None else f"{threads},{lanes},{rows}"


def build_portable() -> Path:
    """The extension built with HEXAPILOT_NATIVE=OFF, next to a copy of the Python package."""
    return build_extension(ROOT, PORTABLE, native=False)


def build_revision(ref: str) -> tuple[str, Path]:
    """The extension of git revision ``ref`` (its short SHA and package folder), built like
    this tree's (:func:`build_extension`) from ``git archive`` into build/bench-<sha>."""
    sha = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--short", ref],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    dest = ROOT / "build" / f"bench-{sha}"
    src = dest / "src"
    if not (src / "CMakeLists.txt").exists():
        shutil.rmtree(src, ignore_errors=True)
        src.mkdir(parents=True)
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", "--format=tar", sha],
            check=True,
            capture_output=True,
        ).stdout
        subprocess.run(["tar", "-x", "-C", str(src)], input=archive, check=True)
    return sha, build_extension(src, dest, native=True)


def build_extension(src: Path, dest: Path, native: bool) -> Path:
    """The extension of the sources ``src`` built into dest/cmake (Release; -march=native or
    portable), next to a copy of their Python package in dest/pkg."""
    import pybind11

    build = dest / "cmake"
    subprocess.run(
        [
            "cmake",
            "-S",
            str(src),
            "-B",
            str(build),
            "-DHEXAPILOT_PYTHON=ON",
            f"-DHEXAPILOT_NATIVE={'ON' if native else 'OFF'}",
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
    pkg = dest / "pkg"
    shutil.rmtree(pkg, ignore_errors=True)
    shutil.copytree(src / "python" / "hexapilot", pkg / "hexapilot")
    for so in build.glob("_core*.so"):
        shutil.copy(so, pkg / "hexapilot" / so.name)
    return pkg


def measure_in(pkg: Path | None, configs, runs) -> dict:
    """:func:`measure` in a subprocess that imports hexapilot from ``pkg`` (None: the installed
    one). An editable install's import hook (a .pth file) would take precedence over
    PYTHONPATH, so with ``pkg`` the subprocess runs without the site module (-S), the
    environment's site-packages appended to its path for numpy; the package it imported is
    checked."""
    import site

    env = dict(os.environ)
    command = [sys.executable]
    if pkg is not None:
        path = [str(pkg), *site.getsitepackages()]
        if env.get("PYTHONPATH"):
            path.append(env["PYTHONPATH"])
        env["PYTHONPATH"] = os.pathsep.join(path)
        command.append("-S")
    code = (
        f"import sys, json; sys.path.insert(0, {str(Path(__file__).parent)!r}); import bench_batch as b; "
        f"print(json.dumps(b.measure({configs!r}, {runs})))"
    )
    r = subprocess.run(
        [*command, "-c", code], env=env, capture_output=True, text=True, check=True, cwd="/"
    )
    out = json.loads(r.stdout.strip().splitlines()[-1])
    if pkg is not None and not Path(out["package"]).is_relative_to(pkg):
        raise RuntimeError(f"timed {out['package']} instead of the package in {pkg}")
    return out


def main(argv=None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--runs", type=int, default=32, help="runs per batch (a multiple of 16 fills the lanes)"
    )
    parser.add_argument(
        "--portable", action="store_true", help="also build and time the portable extension"
    )
    parser.add_argument(
        "--against",
        metavar="REF",
        default=None,
        help="also build and time git revision REF (e.g. main), this tree built alike",
    )
    parser.add_argument("--output", default=None, help="also write the markdown to this file")
    args = parser.parse_args(argv)

    configs: list[tuple] = [(1, 0), (1, -1), (2, 0), (2, -1)]
    variants: dict[str, Path | None] = {}
    if args.against:
        configs += [(1, 0, 1), (1, "W", 1)]
        variants["this tree"] = build_extension(ROOT, ROOT / "build" / "bench-tree", native=True)
        sha, pkg = build_revision(args.against)
        variants[f"{args.against} ({sha})"] = pkg
    else:
        variants["native"] = None
    if args.portable:
        variants["portable"] = build_portable()
    names = list(variants)
    first = names[0]
    samples: dict[str, list[dict]] = {v: [] for v in variants}
    t_start = time.perf_counter()
    for r in range(args.repeats):
        # Alternate which variant goes first, so that neither always runs on a warmer machine.
        for name in names if r % 2 == 0 else names[::-1]:
            samples[name].append(measure_in(variants[name], configs, args.runs))
    wall = time.perf_counter() - t_start

    def med(name, k):
        return statistics.median(s[k]["steps_per_s"] for s in samples[name])

    def ratio(name, num, den, other=None, field="steps_per_s"):
        other = other or name
        return statistics.median(
            a[num][field] / b[den][field] for a, b in zip(samples[name], samples[other])
        )

    def cpu(name, k):
        return statistics.median(s[k]["cpu_per_wall"] for s in samples[name])

    # Same results whatever the path, threads or build (to round-off).
    import numpy as np

    ref = np.array(samples[first][0]["1,0"]["costs"])
    worst = 0.0
    for name in variants:
        for s in samples[name]:
            for k in (key(*c) for c in configs if len(c) == 2):
                worst = max(
                    worst, float(np.max(np.abs(np.array(s[k]["costs"]) - ref) / np.abs(ref)))
                )
    info = samples[first][0]["simd"]
    load = os.getloadavg()
    flags = (" --portable" if args.portable else "") + (
        f" --against {args.against}" if args.against else ""
    )
    lines = [
        f"Command: `python bench/bench_batch.py{flags} --repeats {args.repeats} --runs {args.runs}`",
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
    if args.against:
        lines += [
            "",
            "| build | one row, 1 thread: scalar loop (steps/s) | in lanes of width "
            f"{info['lane_width']} (steps/s) | lanes / scalar |",
            "| --- | ---: | ---: | ---: |",
        ]
        for name in names[:2]:
            lines.append(
                f"| {name} | {med(name, '1,0,1'):,.0f} | {med(name, '1,W,1'):,.0f} | "
                f"x{ratio(name, '1,W,1', '1,0,1'):.2f} |"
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
    if args.against:
        new, old = names[0], names[1]
        for lanes, label in ((-1, "lanes"), (0, "scalar")):
            for field, unit in (("steps_per_s", "steps/s"), ("steps_per_cpu_s", "steps per CPU-s")):
                lines.append(
                    f"| {new} / {old}, {label}, {unit} | "
                    f"{ratio(new, f'1,{lanes}', f'1,{lanes}', old, field):.3f} | "
                    f"{ratio(new, f'2,{lanes}', f'2,{lanes}', old, field):.3f} |"
                )
    if args.portable:
        for lanes, label in ((-1, "lanes"), (0, "scalar")):
            for field, unit in (("steps_per_s", "steps/s"), ("steps_per_cpu_s", "steps per CPU-s")):
                lines.append(
                    f"| portable / {first}, {label}, {unit} | "
                    f"{ratio('portable', f'1,{lanes}', f'1,{lanes}', first, field):.3f} | "
                    f"{ratio('portable', f'2,{lanes}', f'2,{lanes}', first, field):.3f} |"
                )
    lines += [
        "",
        "CPU-s per s is the process's CPU time over the wall time (how much of the cores the run got; "
        "2.0 is both cores); the efficiency is steps per CPU-second on 2 threads over 1 thread: 1.0 means the "
        "threads cost nothing extra (no false sharing or contention), whatever the load.",
        "",
        f"Largest relative difference of any cost from the {first} scalar loop's: {worst:.1e}. "
        f"Benchmark wall time: {wall:.0f} s.",
    ]
    text = "\n".join(lines)
    print(text)
    if args.output:
        Path(args.output).write_text(text + "\n", encoding="utf-8")
    return text


if __name__ == "__main__":
    main()
