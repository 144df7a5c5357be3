"""The closed loop from Python: trajectories and runs (a thin layer over ``_core``).

Compute first, plot second: :func:`simulate` returns a :class:`SimulationResult` holding arrays;
plotting lives in :mod:`hexapilot.plots`. :func:`simulate_batch` returns the costs of N gene
vectors, :func:`simulate_batch_metrics` their scalar metrics (one return type each).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from hexapilot import _core
from hexapilot._core import Pilot, Platform, Trajectory

__all__ = [
    "LOOP_DEFAULTS",
    "SERIES",
    "SimulationResult",
    "map_threads",
    "simulate",
    "simulate_batch",
    "simulate_batch_metrics",
    "tabulated",
    "trajectory",
]

trajectory = _core.trajectory

LOOP_DEFAULTS = MappingProxyType(dict(_core.loop_defaults()))
"""The closed loop's defaults, the C++ core's (``LoopSettings`` in loop.hpp): ``dt`` [s],
``hold``, ``error_bound`` [m], ``t_span`` [s] (a trajectory's own span is used instead) and
``max_series_bytes``. Every default of a step, a hold or an error bound in the package reads
them here."""


def tabulated(t: Sequence[float], u: Sequence[Sequence[float]], bc_type="not-a-knot") -> Trajectory:
    """A trajectory through sampled poses, e.g. recorded aircraft motion.

    A cubic spline per axis (``scipy.interpolate.CubicSpline``): position, velocity and
    acceleration are continuous and mutually consistent. Before ``t[0]`` and after ``t[-1]`` the
    end pose is held at rest.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing times [s], n >= 2 (n >= 4 for the default boundary condition).
    u : array_like, shape (n, 6)
        Poses [m, rad].
    bc_type : str or tuple
        ``CubicSpline``'s boundary condition; "clamped" starts and ends at rest.

    Returns
    -------
    Trajectory
        Usable wherever a built-in :func:`trajectory` is (``simulate``, ``simulate_batch``).

    Notes
    -----
    This is ``hexapilot.tabulated`` (it used to be reached as ``Trajectory.tabulated``, a
    method assigned onto the extension's class; it is now a plain function of this module).
    """
    from scipy.interpolate import CubicSpline

    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"t must be a 1-D array of at least 2 times, got shape {t.shape}")
    if u.shape != (t.size, 6):
        raise ValueError(f"u must have shape ({t.size}, 6) to match t, got {u.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(u))):
        raise ValueError("t and u must be finite")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise ValueError(
            f"t must be strictly increasing: t[{i + 1}] = {t[i + 1]} <= t[{i}] = {t[i]}"
        )
    if t.size < 4 and bc_type == "not-a-knot":
        bc_type = "natural"
    spline = CubicSpline(t, u, axis=0, bc_type=bc_type)
    # PPoly coefficients c[j, k, i]: segment k, power 3 - j, axis i -> (k, j, i) row-major.
    coeffs = np.ascontiguousarray(np.transpose(spline.c, (1, 0, 2)))
    return Trajectory._piecewise_cubic(list(spline.x), coeffs.ravel().tolist())


@dataclass
class SimulationResult:
    """One closed-loop run. Time series have one row per sample (n_steps + 1, cut at a failure).

    Attributes
    ----------
    t : ndarray (n,)
        Sample times [s].
    u, u_dot, u_ddot : ndarray (n, 6)
        Plant pose, velocity, and acceleration under the torque applied from each sample.
    u_d, u_d_dot, u_d_ddot : ndarray (n, 6)
        Desired pose and its derivatives.
    e, e_dot : ndarray (n, 6)
        Real error u_d - u and its rate.
    e_pilot, e_pilot_dot : ndarray (n, 6)
        What the controller saw (equal to e, e_dot without a pilot).
    tau : ndarray (n, 6)
        Crank torques applied [N m]; beta: crank angles [rad].
    cost : float
        F of Eq. 39 (inf if the run failed).
    max_error, rms_error : ndarray (6,)
        Per axis over the samples [m, rad].
    torque_squared : ndarray (6,)
        Integral of tau_n^2 dt per actuator.
    status : str
        "ok", "diverged", "error_bound", "workspace" or "singular".
    failure_time : float
        When the run failed [s] (nan if ok).

    Attributes
    ----------
    message : str
        Why the run failed (empty if ok).
    dt, t_span : float
        Step and duration [s].
    settings : dict
        Trajectory, controller, genes, hold, pilot and error bound of the run.
    estimates : ndarray (n, k)
        An augmented controller's state at each sample (:mod:`hexapilot.adaptive`): k = 10
        payload parameters theta_hat for AdaptiveCTC, k = 6 integrals of e for IntegralCTC/NCT,
        k = 6 fuzzy compensations f for NeuroFuzzy; k = 0 for CTC and NCT.
    """

    t: np.ndarray
    u: np.ndarray
    u_dot: np.ndarray
    u_ddot: np.ndarray
    u_d: np.ndarray
    u_d_dot: np.ndarray
    u_d_ddot: np.ndarray
    e_pilot: np.ndarray
    e_pilot_dot: np.ndarray
    tau: np.ndarray
    beta: np.ndarray
    cost: float
    max_error: np.ndarray
    rms_error: np.ndarray
    torque_squared: np.ndarray
    status: str
    failure_time: float
    message: str
    dt: float
    t_span: float
    settings: dict = field(default_factory=dict)
    estimates: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def e(self) -> np.ndarray:
        return self.u_d - self.u

    @property
    def e_dot(self) -> np.ndarray:
        return self.u_d_dot - self.u_dot

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def __repr__(self) -> str:
        return (
            f"SimulationResult(status={self.status!r}, cost={self.cost:.6g}, samples={self.t.size}, "
            f"max_error={np.array2string(self.max_error, precision=3)})"
        )


SERIES = (
    "t",
    "u",
    "u_dot",
    "u_ddot",
    "u_d",
    "u_d_dot",
    "u_d_ddot",
    "e_pilot",
    "e_pilot_dot",
    "tau",
    "beta",
    "estimates",
)
"""The time series of a :class:`SimulationResult` (arrays with one row per sample)."""

_FIELDS = [
    *SERIES,
    "cost",
    "max_error",
    "rms_error",
    "torque_squared",
    "status",
    "failure_time",
    "message",
    "dt",
    "t_span",
]


def simulate(
    plant: Platform,
    controller: _core.Controller,
    traj: Trajectory,
    t_span: float | None = None,
    dt: float = LOOP_DEFAULTS["dt"],
    pilot: Pilot | None = None,
    start=None,
    hold: bool = LOOP_DEFAULTS["hold"],
    torque_limit=None,
    error_bound: float = LOOP_DEFAULTS["error_bound"],
    weights=None,
    max_series_bytes: float | None = None,
) -> SimulationResult:
    """Run the closed loop once (C++, fixed-step RK4).

    Parameters
    ----------
    plant : Platform
        The simulated mechanism.
    controller : CTC or NCT
        The controller, with its own model.
    traj : Trajectory
        The desired motion (:func:`trajectory` or :func:`tabulated`).
    t_span : float, optional
        Duration [s]; default the trajectory's (4 s, 2 s for the step). Must be a multiple of dt.
    dt : float
        Step [s].
    pilot : Pilot, optional
        The pilot block between the real and the seen error; its delay must be a multiple of dt.
    start : (u0, u0_dot), optional
        Initial state; default at rest at the plant's home pose.
    hold : bool
        True: controller sampled once per step and held (digital, 1/dt). False: evaluated at
        every RK4 stage (the continuous-time law).
    torque_limit : float or array_like (6,), optional
        Saturate each crank torque to +-limit [N m].
    error_bound : float
        The run fails with status "error_bound" once max_n w_n |e_n| exceeds this [m].
    weights : array_like (6,), optional
        Cost weights w_n of Eq. 39; default [1, 1, 1, r, r, r].
    max_series_bytes : float, optional
        The most memory the time series may take [bytes]; default 1 GiB (488 bytes a sample,
        about 2.2 million samples). A longer run is refused (ValueError) before anything is
        allocated; raise this to allow it, or use :func:`simulate_batch`, which keeps no series.

    Returns
    -------
    SimulationResult
    """
    d = _core._simulate(
        plant,
        controller,
        traj,
        t_span,
        dt,
        pilot,
        start,
        hold,
        torque_limit,
        error_bound,
        weights,
        max_series_bytes,
    )
    settings = dict(
        trajectory=traj.name,
        controller=controller.kind,
        genes=controller.genes.tolist(),
        hold=hold,
        pilot=None if pilot is None else {"delay": pilot.delay, "lag": pilot.lag},
        error_bound=error_bound,
    )
    return SimulationResult(**{k: d[k] for k in _FIELDS}, settings=settings)


def _batch(
    plant,
    model,
    controller,
    traj,
    genes,
    t_span,
    dt,
    pilot,
    start,
    hold,
    threads,
    torque_limit,
    error_bound,
    weights,
    lanes,
) -> dict:
    genes = np.asarray(genes, dtype=float)
    if genes.ndim == 1:
        genes = genes[None, :]
    threads = 0 if threads is None else check_threads(threads)
    lanes = _whole(lanes, "lanes")
    if lanes < -1:  # a width the CPU does not run is the core's refusal, naming it
        raise ValueError(
            f"lanes must be -1 (the widest this CPU runs), 0 (the scalar loop) or a lane width "
            f"(_core.simd_info()), got {lanes}"
        )
    return _core._simulate_batch(
        plant,
        model,
        controller,
        traj,
        genes,
        t_span,
        dt,
        pilot,
        start,
        hold,
        threads,
        torque_limit,
        error_bound,
        weights,
        lanes=lanes,
    )


def simulate_batch(
    plant: Platform,
    model: Platform,
    controller: str,
    traj: Trajectory,
    genes,
    t_span: float | None = None,
    dt: float = LOOP_DEFAULTS["dt"],
    pilot: Pilot | None = None,
    start=None,
    hold: bool = LOOP_DEFAULTS["hold"],
    threads: int | None = None,
    torque_limit=None,
    error_bound: float = LOOP_DEFAULTS["error_bound"],
    weights=None,
    lanes: int = -1,
) -> np.ndarray:
    """Costs of N gain vectors on one scenario, in C++ on a pool of threads (GIL released).

    Parameters
    ----------
    plant, model : Platform
        The simulated mechanism and the controllers' model.
    controller : {"ctc", "nct"}
        The controller of every row.
    traj : Trajectory
        The desired motion, shared by every row.
    genes : array_like, shape (N, G)
        G = 12 (CTC) or 16 (NCT), gene order of docs/mechanism.md. Every row is validated first.
    threads : int, optional
        Worker threads (default: all cores). Results do not depend on it.
    lanes : int
        The kernel: -1 (default) the widest SIMD lanes this CPU runs (``_core.simd_info()``)
        when there are at least as many rows as lanes, else the scalar loop (where a block of
        lanes would be mostly empty it is the faster one); 0 the scalar loop of
        :func:`simulate` one run after another (bit-identical to it), or a lane width 2, 4 or
        8. Lanes equal the scalar loop to 1e-12 relative (docs/throughput.md).
    t_span, dt, pilot, start, hold, torque_limit, error_bound, weights
        As in :func:`simulate`, shared by every row.

    Returns
    -------
    ndarray (N,)
        Eq. 39 per row [m/s] (inf for failed runs). :func:`simulate_batch_metrics` gives the
        other scalar metrics too.
    """
    return _batch(
        plant,
        model,
        controller,
        traj,
        genes,
        t_span,
        dt,
        pilot,
        start,
        hold,
        threads,
        torque_limit,
        error_bound,
        weights,
        lanes,
    )["cost"]


def simulate_batch_metrics(
    plant: Platform,
    model: Platform,
    controller: str,
    traj: Trajectory,
    genes,
    t_span: float | None = None,
    dt: float = LOOP_DEFAULTS["dt"],
    pilot: Pilot | None = None,
    start=None,
    hold: bool = LOOP_DEFAULTS["hold"],
    threads: int | None = None,
    torque_limit=None,
    error_bound: float = LOOP_DEFAULTS["error_bound"],
    weights=None,
    lanes: int = -1,
) -> dict:
    """The scalar metrics of N gain vectors on one scenario (as :func:`simulate_batch`).

    Parameters
    ----------
    plant, model, controller, traj, genes, t_span, dt, pilot, start, hold, threads, lanes
        As in :func:`simulate_batch`.
    torque_limit, error_bound, weights
        As in :func:`simulate`, shared by every row.

    Returns
    -------
    dict
        ``cost`` (N,) [m/s], ``max_error``, ``rms_error`` (N, 6) [m, rad],
        ``torque_squared`` (N, 6) [N^2 m^2 s], ``status`` (N,) str array and
        ``failure_time`` (N,) [s].
    """
    d = _batch(
        plant,
        model,
        controller,
        traj,
        genes,
        t_span,
        dt,
        pilot,
        start,
        hold,
        threads,
        torque_limit,
        error_bound,
        weights,
        lanes,
    )
    d["status"] = np.array(d["status"])
    return d


def _whole(value, name: str) -> int:
    """``value`` as an int if it is a whole number (not a bool), else TypeError naming it."""
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not ok:
        raise TypeError(f"{name} must be a whole number, got {type(value).__name__} {value!r}")
    return int(value)


def check_threads(threads, name: str = "threads") -> int:
    """A worker-thread count: a whole number >= 1 (not a bool, not 2.5), else an error naming
    ``name``.

    Parameters
    ----------
    threads : int
        The count.
    name : str
        What to call it in the message.
    """
    n = _whole(threads, name)
    if n < 1:
        raise ValueError(f"{name} must be >= 1, got {threads}")
    return n


def map_threads(fn: Callable[[Any], Any], jobs: Iterable[Any], threads: int | None = None) -> list:
    """``[fn(job) for job in jobs]`` on a pool of Python threads, in the jobs' order: the one
    thread pool of the package's Python side, for work whose heavy part is C++ that releases
    the GIL (a run, a washout). One worker or one job runs in the calling thread.

    Parameters
    ----------
    fn : callable job -> result
        What to run per job.
    jobs : iterable
        The jobs.
    threads : int, optional
        Worker threads (None: one per core); results do not depend on it.
    """
    jobs = list(jobs)
    workers = check_threads(threads) if threads is not None else (os.cpu_count() or 1)
    if workers == 1 or len(jobs) <= 1:
        return [fn(job) for job in jobs]
    with ThreadPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        return list(pool.map(fn, jobs))
