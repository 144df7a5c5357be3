"""hexapilot against a plain NumPy implementation and MuJoCo, in one run on one machine.

What is timed (path 1, dt = 1 ms, fixed-step RK4, one thread unless said otherwise):

- hexapilot: ``hp.simulate`` (CTC with the paper's Table III gains, zero-order hold; the
  whole loop in C++), and ``hp.simulate_batch`` (the GA's evaluation) on 1 and 2 threads;
- NumPy: ``tests/reference/numpy_reference.py``'s closed loop (same IK, same reduced model, same RK4
  and zero-order-hold CTC, checked equal to hp.simulate by tests/python/test_numpy_reference.py);
- MuJoCo: ``mj_step`` with its RK4 integrator on the model of ``hexapilot.mjcf.to_mjcf``,
  holding the platform at home with a PD hold inside MuJoCo (crank spring-dampers about the
  home angles plus the static holding torques), ``nstep`` steps per call so that Python is
  not in the loop. Also, for information, MuJoCo driven by hexapilot's CTC from
  Python each step (the loop of tests/python/test_mujoco.py).

Each figure is the median over repeated runs. Loop closure: hexapilot's is the worst
|f(q)| at the IK solutions of the run's poses; MuJoCo's the worst rod-tip-to-platform-joint
gap over its run (its equality constraints are soft). Single evaluations of the reduced
dynamics and IK are timed through Python (the C++ microbenchmark is bench/bench_core.cpp).

Usage::

    python bench/bench_compare.py            # about 1-2 minutes
    python bench/bench_compare.py --quick    # a few seconds, for a smoke test

Prints a markdown table (and writes it to ``--output`` if given).
"""

from __future__ import annotations

import argparse
import os
import platform as _platform_mod
import statistics
import sys
import time
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "reference"))
import numpy_reference as nr

import hexapilot as hp
from hexapilot import mjcf
from hexapilot.paper import TABLE_III_CTC

GENES = np.array(TABLE_III_CTC["path1"])  # Table III, path 1: (kv1, kp1, ..., kv6, kp6)
DT = 1e-3
HOLD_STIFFNESS = 50.0  # N m/rad, MuJoCo crank PD hold
HOLD_DAMPING = 1.0  # N m s/rad


def cpu_model() -> str:
    """CPU model name from /proc/cpuinfo (or platform.processor())."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return _platform_mod.processor() or "unknown"


def per_call_seconds(fn, number: int, repeats: int) -> float:
    """Median seconds per call of fn() (timeit, ``number`` calls per repeat)."""
    return min(timeit.repeat(fn, number=number, repeat=repeats)) / number


# ------------------------------------------------------------------------------------------
def make_runs(platform, params, hp_span: float, np_span: float, batch: int):
    """The timed workloads, as {name: (callable, steps per call)}, and their setup data."""
    import_error = None
    try:
        import mujoco
    except ImportError as exc:  # MuJoCo is optional here
        mujoco, import_error = None, exc
    kv, kp = GENES[0::2], GENES[1::2]
    controller = hp.CTC(platform, kv, kp)
    traj = hp.trajectory("path1")
    n_hp = round(hp_span / DT)
    n_np = round(np_span / DT)
    rng = np.random.default_rng(0)
    genes = GENES * rng.uniform(0.8, 1.2, size=(batch, GENES.size))  # a population about Table III

    runs = {
        "simulate": (
            lambda: hp.simulate(platform, controller, traj, t_span=hp_span, dt=DT, hold=True),
            n_hp,
        ),
        "batch_1": (
            lambda: hp.simulate_batch(
                platform, platform, "ctc", traj, genes, t_span=hp_span, dt=DT, threads=1
            ),
            n_hp * batch,
        ),
        "batch_2": (
            lambda: hp.simulate_batch(
                platform, platform, "ctc", traj, genes, t_span=hp_span, dt=DT, threads=2
            ),
            n_hp * batch,
        ),
        "numpy": (lambda: nr.simulate_ctc(params, kv, kp, t_span=np_span, dt=DT), n_np),
    }
    setup = {"controller": controller, "traj": traj, "genes": genes, "mujoco": mujoco}
    if mujoco is not None:
        model = mujoco.MjModel.from_xml_string(
            mjcf.to_mjcf(platform, timestep=DT, integrator="RK4")
        )
        data = mujoco.MjData(model)
        hold = platform.inverse_dynamics(platform.home_pose, np.zeros(6), np.zeros(6))
        # PD hold inside MuJoCo (no Python in the loop): each crank a spring-damper about its
        # home angle (passive joint stiffness and damping), plus the static holding torques.
        # A constant torque alone is an unstable open-loop equilibrium (it falls after ~3 s).
        q0 = platform.inverse_kinematics(platform.home_pose)
        for n in range(6):
            joint = model.joint(f"beta_{n + 1}")
            model.jnt_stiffness[joint.id] = HOLD_STIFFNESS
            model.qpos_spring[joint.qposadr[0]] = q0[6 + n]
            model.dof_damping[joint.dofadr[0]] = HOLD_DAMPING

        def reset():
            mujoco.mj_resetData(model, data)
            data.ctrl[:] = hold
            mujoco.mj_forward(model, data)

        def mj_run():
            reset()
            mujoco.mj_step(model, data, nstep=n_hp)

        runs["mujoco"] = (mj_run, n_hp)
        setup.update(model=model, data=data, reset=reset)
    else:
        setup["import_error"] = import_error
    return runs, setup


def time_paired(runs: dict, repeats: dict) -> dict:
    """Steps/s of every workload, interleaved: repeat r runs each workload once in turn.

    Interleaving makes the ratios robust to load that changes during the benchmark (the
    machine is shared); ratios are taken within a repeat, then the median over repeats.
    """
    rates = {name: [] for name in runs}
    for r in range(max(repeats.values())):
        for name, (fn, steps) in runs.items():
            if r < repeats.get(name, 0):
                t0 = time.perf_counter()
                fn()
                rates[name].append(steps / (time.perf_counter() - t0))
    return rates


def ratio(rates: dict, a: str, b: str) -> float:
    """Median over repeats of rate[a] / rate[b], pairing the repeats both have."""
    k = min(len(rates[a]), len(rates[b]))
    return statistics.median(x / y for x, y in zip(rates[a][:k], rates[b][:k], strict=True))


def loop_closures(platform, params, setup, hp_span: float, np_span: float, ctc_span: float) -> dict:
    """Worst loop closures over the runs (untimed passes), and checks of the runs."""
    out = {}
    res = hp.simulate(
        platform, setup["controller"], setup["traj"], t_span=hp_span, dt=DT, hold=True
    )
    if not res.ok:
        raise RuntimeError(f"hp.simulate failed: {res.status} {res.message}")
    out["hp"] = max(
        float(np.max(np.abs(platform.loop_closure(platform.inverse_kinematics(u))))) for u in res.u
    )
    out["hp_cost"], out["hp_max_ez"] = res.cost, float(res.max_error[2])
    costs = hp.simulate_batch(
        platform, platform, "ctc", setup["traj"], setup["genes"], t_span=hp_span, dt=DT, threads=2
    )
    if not np.all(np.isfinite(costs)):
        raise RuntimeError("simulate_batch: some runs failed")
    g = GENES
    run = nr.simulate_ctc(params, g[0::2], g[1::2], t_span=np_span, dt=DT)
    out["np"] = max(
        float(np.max(np.abs(nr.loop_closure(params, nr.inverse_kinematics(params, u)))))
        for u in run["u"]
    )
    out["np_cost"] = run["cost"]
    ref = hp.simulate(
        platform, setup["controller"], setup["traj"], t_span=np_span, dt=DT, hold=True
    )
    out["np_vs_hp_cost"] = abs(run["cost"] - ref.cost) / ref.cost
    mujoco = setup["mujoco"]
    if mujoco is None:
        return out
    model, data, reset = setup["model"], setup["data"], setup["reset"]
    n = round(hp_span / DT)
    reset()
    worst = 0.0
    for _ in range(n):
        mujoco.mj_step(model, data)
        worst = max(worst, float(np.max(np.abs(mjcf.loop_closure_gaps(model, data)))))
    out["mj_hold"] = worst
    out["mj_hold_drift"] = float(
        np.max(np.abs(mjcf.pose_from_state(data.qpos) - platform.home_pose))
    )
    # hexapilot's CTC driving MuJoCo from Python, one torque per step (as in test_mujoco.py),
    # without the PD hold
    stiffness, damping = model.jnt_stiffness.copy(), model.dof_damping.copy()
    model.jnt_stiffness[:] = 0.0
    model.dof_damping[:] = 0.0
    reset()
    worst, max_ez = 0.0, 0.0
    m_ctc = round(ctc_span / DT)
    t0 = time.perf_counter()
    for k in range(m_ctc):
        u, u_dot = mjcf.pose_from_state(data.qpos, data.qvel)
        u_d, u_d_dot, u_d_ddot = setup["traj"].evaluate(k * DT)
        max_ez = max(max_ez, abs(u_d[2] - u[2]))
        data.ctrl[:] = setup["controller"].torque(u, u_dot, u_d, u_d_dot, u_d_ddot)
        mujoco.mj_step(model, data)
        worst = max(worst, float(np.max(np.abs(mjcf.loop_closure_gaps(model, data)))))
    out["mj_ctc_steps"] = m_ctc / (time.perf_counter() - t0)  # includes the gap checks
    out["mj_ctc"], out["mj_ctc_max_ez"] = worst, max_ez
    model.jnt_stiffness[:], model.dof_damping[:] = stiffness, damping
    out["mj_version"] = mujoco.__version__
    return out


def bench_single_calls(platform, params, repeats: int) -> dict:
    """Seconds per call through Python (best of ``repeats``)."""
    u = platform.home_pose + np.array([0.01, -0.01, 0.02, 0.05, -0.04, 0.03])
    u_dot = np.array([0.05, -0.02, 0.1, 0.3, -0.2, 0.1])
    return {
        "hp_reduced": per_call_seconds(lambda: platform.reduced_dynamics(u, u_dot), 2000, repeats),
        "hp_ik": per_call_seconds(lambda: platform.inverse_kinematics(u), 2000, repeats),
        "np_reduced": per_call_seconds(lambda: nr.reduced_dynamics(params, u, u_dot), 50, repeats),
        "np_ik": per_call_seconds(lambda: nr.inverse_kinematics(params, u), 200, repeats),
    }


# ------------------------------------------------------------------------------------------
def fmt_rate(x: float) -> str:
    return f"{x:,.0f}"


def fmt_time(s: float) -> str:
    return f"{s * 1e6:.2f} us" if s < 1e-3 else f"{s * 1e3:.2f} ms"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    parser.add_argument(
        "--repeats", type=int, default=None, help="repeats per figure (default 7, quick 2)"
    )
    parser.add_argument("--output", type=Path, default=None, help="also write the markdown here")
    args = parser.parse_args(argv)

    quick = args.quick
    repeats = args.repeats or (2 if quick else 7)
    hp_span = 1.0 if quick else 4.0  # s of path 1 per hexapilot / MuJoCo run
    np_span = 0.05 if quick else 0.5  # s of path 1 per NumPy run
    np_repeats = 1 if quick else 3
    batch = 8 if quick else 32
    ctc_span = 0.2 if quick else 2.0

    platform = hp.Platform()
    params = nr.Params.from_platform(platform)
    t_start = time.perf_counter()
    runs, setup = make_runs(platform, params, hp_span, np_span, batch)
    for fn, _ in runs.values():  # warm up (first-call costs, caches)
        if fn is not runs["numpy"][0]:
            fn()
    rates = time_paired(
        runs,
        {
            "simulate": repeats,
            "batch_1": max(2, repeats // 2),
            "batch_2": max(2, repeats // 2),
            "numpy": np_repeats,
            "mujoco": repeats,
        },
    )
    med = {k: statistics.median(v) for k, v in rates.items()}
    checks = loop_closures(platform, params, setup, hp_span, np_span, ctc_span)
    calls = bench_single_calls(platform, params, repeats)
    wall = time.perf_counter() - t_start
    have_mj = "mujoco" in runs

    r_np = ratio(rates, "simulate", "numpy")
    lines = [
        f"Machine: {cpu_model()}, nproc = {os.cpu_count()}; Python {_platform_mod.python_version()}, "
        f"NumPy {np.__version__}, hexapilot {hp.__version__}"
        + (f", MuJoCo {checks['mj_version']}" if have_mj else ", MuJoCo not installed"),
        "",
        f"Path 1, dt = 1 ms, RK4, CTC with the Table III gains; median of {repeats} interleaved runs "
        f"of {hp_span:g} s (NumPy: {np_repeats} runs of {np_span:g} s).",
        "",
        "| engine (one thread unless noted) | steps/s | `simulate` / this | worst loop closure (m) |",
        "| --- | ---: | ---: | ---: |",
        f"| hexapilot `simulate` (C++ loop) | {fmt_rate(med['simulate'])} | 1 | {checks['hp']:.1e} |",
        f"| hexapilot `simulate_batch`, threads=1 | {fmt_rate(med['batch_1'])} | "
        f"{ratio(rates, 'simulate', 'batch_1'):.2f} | (same loop) |",
        f"| hexapilot `simulate_batch`, threads=2 (total) | {fmt_rate(med['batch_2'])} | "
        f"{ratio(rates, 'simulate', 'batch_2'):.2f} | (same loop) |",
        f"| NumPy reference (tests/reference/numpy_reference.py) | {fmt_rate(med['numpy'])} | **{r_np:.0f}** | {checks['np']:.1e} |",
    ]
    if have_mj:
        r_mj = ratio(rates, "simulate", "mujoco")
        lines += [
            f"| MuJoCo `mj_step`, RK4, PD hold at home | {fmt_rate(med['mujoco'])} | **{r_mj:.1f}** | "
            f"{checks['mj_hold']:.1e} |",
            f"| MuJoCo `mj_step`, RK4, hexapilot CTC from Python (untimed pass, with checks) | "
            f"{fmt_rate(checks['mj_ctc_steps'])} | {med['simulate'] / checks['mj_ctc_steps']:.0f} | "
            f"{checks['mj_ctc']:.1e} |",
        ]
    lines += [
        "",
        "| one call through Python | hexapilot | NumPy | NumPy / hexapilot |",
        "| --- | ---: | ---: | ---: |",
        f"| reduced dynamics (Mbar, hbar, Bbar) | {fmt_time(calls['hp_reduced'])} | "
        f"{fmt_time(calls['np_reduced'])} | {calls['np_reduced'] / calls['hp_reduced']:.0f} |",
        f"| inverse kinematics | {fmt_time(calls['hp_ik'])} | {fmt_time(calls['np_ik'])} | "
        f"{calls['np_ik'] / calls['hp_ik']:.0f} |",
        "",
        f"| GA evaluations (`simulate_batch`, {batch} CTC runs of {hp_span:g} s) | evaluations/s |",
        "| --- | ---: |",
        f"| threads = 1 | {med['batch_1'] / (hp_span / DT):.1f} |",
        f"| threads = 2 | {med['batch_2'] / (hp_span / DT):.1f} (per-repeat ratio to 1 thread: x{ratio(rates, 'batch_2', 'batch_1'):.2f}) |",
        "",
        f"Goals: hexapilot >= 100x NumPy: {'met' if r_np >= 100 else 'NOT met'} ({r_np:.0f}x); "
        + (
            f">= 8x MuJoCo RK4: {'met' if r_mj >= 8 else 'NOT met'} ({r_mj:.1f}x)."
            if have_mj
            else ">= 8x MuJoCo RK4: not measured (mujoco not installed)."
        ),
        f"Same work: the NumPy loop's cost of Eq. 39 over {np_span:g} s is {checks['np_cost']:.10g}, "
        f"hexapilot's {checks['np_vs_hp_cost']:.1e} relative from it.",
    ]
    if have_mj:
        lines.append(
            f"MuJoCo's PD hold ({HOLD_STIFFNESS:g} N m/rad, {HOLD_DAMPING:g} N m s/rad per crank, plus the "
            f"holding torques) ends {checks['mj_hold_drift']:.1e} (m, rad) from home after "
            f"{hp_span:g} s; driven by hexapilot's CTC for {ctc_span:g} s its max |e_z| is "
            f"{checks['mj_ctc_max_ez']:.4e} m (hexapilot's plant: {checks['hp_max_ez']:.4e} m over {hp_span:g} s)."
        )
    lines += [
        "Single calls include the Python binding overhead; the C++ microbenchmark is "
        "bench/bench_core.cpp (Google Benchmark).",
        f"Benchmark wall time: {wall:.0f} s.",
    ]
    text = "\n".join(lines)
    print(text)
    if args.output:
        args.output.write_text(text + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
