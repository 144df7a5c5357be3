"""The whole chain: aircraft motion -> classical washout (C++) -> closed loop (C++) -> the motion at
the pilot's head -> vestibular models -> metrics (docs/cueing.md)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hexapilot import _core
from hexapilot.controllers import CTC
from hexapilot.cueing.head import DEFAULT_HEAD, head_motion
from hexapilot.cueing.metrics import POSE_AXES, CueingMetrics, cueing_metrics
from hexapilot.cueing.motion import AircraftMotion
from hexapilot.cueing.perception import perceive
from hexapilot.simulation import LOOP_DEFAULTS, simulate

#: The default controller: CTC with kv = 60 /s, kp = 900 /s^2 on every axis (critically damped
#: error dynamics at 30 rad/s, the gains of the C++ loop tests).
DEFAULT_GAINS = {"kv": 60.0, "kp": 900.0}


def default_controller(platform):
    """CTC with :data:`DEFAULT_GAINS` on the platform as its own model."""
    return CTC(platform, [DEFAULT_GAINS["kv"]] * 6, [DEFAULT_GAINS["kp"]] * 6)


#: Washout defaults per platform preset (docs/cueing.md, "Defaults per platform"): keyword
#: arguments over ``ClassicalWashout()``'s own defaults, which are the prototype's. The
#: full-scale platform has four times the travel, so it takes the published full-size starting
#: point w_n = 2.5 rad/s, lower break frequencies, more of the force and a 15 deg tilt limit.
PRESET_WASHOUTS = {
    "prototype": {},
    "full_scale": {
        "force_scale": [0.7, 0.7, 0.7],
        "force_limit": [4.0, 4.0, 4.0],
        "hp_frequency": [2.5, 2.5, 3.0],
        "hp_break": [0.5, 0.5, 1.0],
        "tilt_limit": float(np.radians(15.0)),
    },
}


def platform_preset(platform) -> str | None:
    """The name of the preset whose every parameter equals ``platform``'s, or None.

    Parameters
    ----------
    platform : Platform
    """
    d = platform.to_dict()
    for name in _core.Platform.preset_names:
        if _core.Platform.preset(name).to_dict() == d:
            return name
    return None


def default_washout(platform=None):
    """The default washout for a platform: its preset's (:data:`PRESET_WASHOUTS`).

    Parameters
    ----------
    platform : Platform or str, optional
        A Platform, or a preset's name; default (None) the prototype. A Platform that equals no
        preset gets ``ClassicalWashout()`` (the prototype's defaults).

    Returns
    -------
    ClassicalWashout
    """
    if platform is None:
        name = "prototype"
    elif isinstance(platform, str):
        name = platform
        _core.Platform.preset(name)  # an unknown name is a ParameterError naming it
    else:
        name = platform_preset(platform) or "prototype"
    return _core.ClassicalWashout(**PRESET_WASHOUTS[name])


def workspace_ranges(platform, tol: float = 1e-4) -> np.ndarray:
    """Pure-axis ranges about home: (6, 2) [lower < 0, upper > 0] per pose axis [m, rad].

    Bisection on inverse kinematics along each axis of u alone (up to 1 m or 1 rad), in C++
    (cueing.hpp's ``workspace_ranges``); a combined pose can leave the workspace earlier.

    Parameters
    ----------
    platform : Platform
    tol : float
        Bisection tolerance [m or rad].

    Returns
    -------
    ndarray (6, 2)
    """
    return _core.workspace_ranges(platform, tol)


@dataclass
class CueingResult:
    """One cueing run; series have one row per loop sample (cut at a failure).

    Attributes
    ----------
    status : str
        The loop's: "ok", "workspace", "singular", "diverged" or "error_bound".
    failed_axis : str or None
        On failure, the pose axis that ran out: the largest share of its pure-axis range in the
        last achieved pose or in the command of the failing step.
    message : str
        The loop's message, with the axis and how far it was commanded.
    t : ndarray (N,) [s]
    u, u_dot, u_ddot : ndarray (N, 6)
        Achieved pose and derivatives.
    u_d, u_d_dot, u_d_ddot : ndarray (N, 6)
        Commanded (the washout's reference).
    tau : ndarray (N, 6) [N m]
    aircraft_force, aircraft_rate : ndarray (N, 3)
        The aircraft's specific force [m/s^2] and angular velocity [rad/s] at the head, pilot's frame.
    platform_force, platform_rate : ndarray (N, 3)
        The same on the platform (from the achieved motion).
    perceived_aircraft_force, perceived_aircraft_rate, perceived_platform_force,
    perceived_platform_rate : ndarray (N, 3)
        After the otolith and canal models.
    tilt, tilt_rate, tilt_target : ndarray (N, 2)
        The washout's tilt coordination (pitch theta, roll phi) [rad, rad/s].
    ranges : ndarray (6, 2)
        Pure-axis workspace ranges used for ``workspace_used``.
    metrics : CueingMetrics
    settings : dict
    """

    status: str
    failed_axis: str | None
    message: str
    t: np.ndarray
    u: np.ndarray
    u_dot: np.ndarray
    u_ddot: np.ndarray
    u_d: np.ndarray
    u_d_dot: np.ndarray
    u_d_ddot: np.ndarray
    tau: np.ndarray
    aircraft_force: np.ndarray
    aircraft_rate: np.ndarray
    platform_force: np.ndarray
    platform_rate: np.ndarray
    perceived_aircraft_force: np.ndarray
    perceived_aircraft_rate: np.ndarray
    perceived_platform_force: np.ndarray
    perceived_platform_rate: np.ndarray
    tilt: np.ndarray
    tilt_rate: np.ndarray
    tilt_target: np.ndarray
    ranges: np.ndarray
    metrics: CueingMetrics
    settings: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def __repr__(self) -> str:
        return (
            f"CueingResult(status={self.status!r}, samples={self.t.size}, cost={self.metrics.cost:.4g}"
            + (f", failed_axis={self.failed_axis!r}" if self.failed_axis else "")
            + ")"
        )


@dataclass(frozen=True)
class PreparedMotion:
    """The aircraft's side of the chain at one step, computed once per motion and step (a
    tuning problem keeps one per manoeuvre).

    Attributes
    ----------
    t : ndarray (n,)
        Sample times from 0 [s] (``AircraftMotion.resample``).
    force, rate : ndarray (n, 3)
        The aircraft's specific force [m/s^2] and angular velocity [rad/s] at the head, pilot's
        frame.
    perceived : ndarray (n, 6)
        What the pilot would perceive of them: otolith (3), then canals (3).
    """

    t: np.ndarray
    force: np.ndarray
    rate: np.ndarray
    perceived: np.ndarray


def prepare_motion(motion: AircraftMotion, dt: float) -> PreparedMotion:
    """The aircraft's side of the chain: ``motion`` resampled at ``dt`` and perceived.

    Parameters
    ----------
    motion : AircraftMotion
        The aircraft's motion at the pilot's head (pilot's frame).
    dt : float
        The step [s].
    """
    tk, f, w = motion.resample(dt)
    perceived = np.hstack(perceive(tk, f, w)) if tk.size >= 2 else np.zeros((tk.size, 6))
    return PreparedMotion(t=tk, force=f, rate=w, perceived=perceived)


def wash(
    prepared: PreparedMotion, washout, platform, dt: float, home: np.ndarray, head=None
) -> dict:
    """The washout (C++, classical or model-predictive) on the prepared motion: its sampled
    reference and tilt.

    Parameters
    ----------
    prepared : PreparedMotion
        The aircraft's side (:func:`prepare_motion`).
    washout : ClassicalWashout or MPCWashout
        The washout.
    platform : Platform
        The platform (its gravity; the MPC's workspace and prediction).
    dt : float
        The step [s].
    home : ndarray (6,)
        The platform's home pose [m, rad].
    head : array_like (3,), optional
        The head point in the platform's frame [m] the MPC predicts the motion at; default
        :data:`~hexapilot.cueing.head.DEFAULT_HEAD`.

    Returns
    -------
    dict
        ``trajectory`` (a sampled Trajectory), ``u``, ``u_dot``, ``u_ddot`` (N, 6), ``tilt``,
        ``tilt_rate``, ``tilt_target`` (N, 2: pitch theta, roll phi; for the MPC the reference's own
        angles from home and the static tilt of the aircraft's force); the MPC adds its solve
        statistics (``solve_times``, ``solve_cpu_times`` [s], ``statuses``, ``iterations``,
        ``counters``).

    Raises
    ------
    ValueError
        A washout the core refuses.
    TypeError
        Neither a ClassicalWashout nor an MPCWashout.
    """
    if isinstance(washout, _core.MPCWashout):
        head = DEFAULT_HEAD if head is None else head
        wo = _core._mpc_washout(washout, platform, dt, prepared.force, prepared.rate, head)
        wo["tilt"] = wo["u"][:, 3:5] - np.asarray(home, dtype=float)[3:5]
        wo["tilt_rate"] = wo["u_dot"][:, 3:5]
        return wo
    if isinstance(washout, _core.ClassicalWashout):
        return _core._washout(washout, home, platform.gravity, dt, prepared.force, prepared.rate)
    raise TypeError(
        f"washout must be a ClassicalWashout or an MPCWashout, got {type(washout).__name__}"
    )


def washout_settings(washout) -> dict:
    """A washout's parameters as a flat {name: float} (its ``parameter_names`` and ``to_vector``).

    Parameters
    ----------
    washout : ClassicalWashout or MPCWashout
    """
    return dict(zip(type(washout).parameter_names, map(float, washout.to_vector())))


def mpc_summary(wo: dict) -> dict:
    """The MPC's solve statistics of :func:`wash`'s result, as plain numbers.

    Parameters
    ----------
    wo : dict
        :func:`wash`'s result for an MPCWashout.

    Returns
    -------
    dict
        The counters, the statuses' counts, and the wall and CPU solve times' p50, p99 and max [s].
    """
    out = dict(wo["counters"])
    for key, name in (("solve_times", "solve_time"), ("solve_cpu_times", "solve_cpu_time")):
        t = np.asarray(wo[key])
        out[f"{name}_p50_s"] = float(np.percentile(t, 50))
        out[f"{name}_p99_s"] = float(np.percentile(t, 99))
        out[f"{name}_max_s"] = float(t.max())
    return out


@dataclass
class ChainRun:
    """The platform's side of one run of the chain (:func:`follow`).

    Attributes
    ----------
    run : SimulationResult
        The closed loop on the washout's reference, from rest at its first pose.
    platform_force, platform_rate : ndarray (N, 3)
        The platform's motion at the head (from the achieved motion).
    perceived_aircraft, perceived_platform : ndarray (N, 6)
        Both perceived (otolith, then canals), cut at the loop's last sample.
    metrics : CueingMetrics
    """

    run: object
    platform_force: np.ndarray
    platform_rate: np.ndarray
    perceived_aircraft: np.ndarray
    perceived_platform: np.ndarray
    metrics: CueingMetrics


def follow(
    prepared: PreparedMotion,
    wo: dict,
    platform,
    controller,
    *,
    dt: float,
    head,
    hold: bool,
    torque_limit,
    home: np.ndarray,
    ranges: np.ndarray,
) -> ChainRun:
    """The closed loop (C++) on the washout's reference, the motion at the head, both
    perceptions and the metrics: the chain after the washout, the same for :func:`cue` and a
    tuning problem.

    Parameters
    ----------
    prepared : PreparedMotion
        The aircraft's side.
    wo : dict
        The washout's output (:func:`wash`).
    platform : Platform
        The plant (and by default the controller's model).
    controller : CTC or NCT
        The controller.
    dt : float
        The step [s].
    head : array_like (3,)
        The head point in the platform's frame [m].
    hold : bool
        Controller sampled and held per step.
    torque_limit : float or (6,) or None
        Saturate crank torques [N m].
    home : ndarray (6,)
        The platform's home pose [m, rad].
    ranges : ndarray (6, 2)
        Pure-axis workspace ranges (:func:`workspace_ranges`).
    """
    res = simulate(
        platform,
        controller,
        wo["trajectory"],
        t_span=(prepared.t.size - 1) * dt,
        dt=dt,
        start=(wo["u"][0], np.zeros(6)),
        hold=hold,
        torque_limit=torque_limit,
    )
    n = res.t.size
    f_pl, w_pl = head_motion(platform, res.u, res.u_dot, res.u_ddot, head)
    if n >= 2:
        perceived_aircraft = prepared.perceived[:n]
        perceived_platform = np.hstack(perceive(res.t, f_pl, w_pl))
    else:
        perceived_aircraft = np.zeros((n, 6))
        perceived_platform = np.zeros((n, 6))
    metrics = cueing_metrics(
        res.t,
        perceived_aircraft,
        perceived_platform,
        res.u,
        home,
        ranges,
        res.tau,
        res.status == "ok",
    )
    return ChainRun(res, f_pl, w_pl, perceived_aircraft, perceived_platform, metrics)


def _shares(u_row, home, ranges):
    d = np.asarray(u_row) - home
    return np.where(d >= 0.0, d / ranges[:, 1], d / ranges[:, 0]), d


def _failed_axis(u_achieved, u_commanded, home, ranges):
    """The pose axis that ran out: the largest share of its range, achieved or commanded."""
    sa, da = _shares(u_achieved, home, ranges)
    sc, dc = _shares(u_commanded, home, ranges)
    i = int(np.argmax(np.maximum(sa, sc)))
    return POSE_AXES[i], (float(sa[i]), float(da[i])), (float(sc[i]), float(dc[i]))


def cue(
    motion: AircraftMotion,
    washout=None,
    platform=None,
    controller=None,
    dt: float = LOOP_DEFAULTS["dt"],
    head=None,
    hold: bool = LOOP_DEFAULTS["hold"],
    torque_limit=None,
    ranges=None,
) -> CueingResult:
    """Run the whole cueing chain once.

    Parameters
    ----------
    motion : AircraftMotion
        The aircraft's motion at the pilot's head (pilot's frame), resampled linearly at dt.
    washout : ClassicalWashout or MPCWashout, optional
        Default :func:`default_washout` of the platform (docs/cueing.md lists the defaults and
        their sources). An ``MPCWashout`` runs the model-predictive washout (its solve statistics
        go to ``settings["mpc"]``).
    platform : Platform, optional
        Default ``Platform.default()``; the plant and (by default) the controller's model.
    controller : CTC or NCT, optional
        Default :func:`default_controller`.
    dt : float
        The loop's and the washout's step [s].
    head : array_like (3,), optional
        Head point in the platform's frame [m]; default :data:`~hexapilot.cueing.head.DEFAULT_HEAD`.
    hold : bool
        Controller sampled and held per step (True) or evaluated at every RK4 stage.
    torque_limit : float or (6,), optional
        Saturate crank torques [N m].
    ranges : ndarray (6, 2), optional
        Workspace ranges (default :func:`workspace_ranges`, computed once per call).

    Returns
    -------
    CueingResult
        A run the platform cannot follow ends with its status (never an exception) and names
        the axis in ``failed_axis`` and ``message``.
    """
    if not isinstance(motion, AircraftMotion):
        raise TypeError(f"motion must be an AircraftMotion, got {type(motion).__name__}")
    platform = _core.Platform.default() if platform is None else platform
    washout = default_washout(platform) if washout is None else washout
    controller = default_controller(platform) if controller is None else controller
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be > 0 s, got {dt}")
    head = DEFAULT_HEAD if head is None else head
    home = np.asarray(platform.home_pose, dtype=float)
    ranges = workspace_ranges(platform) if ranges is None else np.asarray(ranges, dtype=float)

    # The aircraft's side, the washout (C++), then the loop (C++) on its sampled reference, from
    # rest at u_d(0), the motion at the head and both perceptions.
    prepared = prepare_motion(motion, dt)
    wo = wash(prepared, washout, platform, dt, home, head)
    chain = follow(
        prepared,
        wo,
        platform,
        controller,
        dt=dt,
        head=head,
        hold=hold,
        torque_limit=torque_limit,
        home=home,
        ranges=ranges,
    )
    res = chain.run
    n = res.t.size
    failed_axis, message = None, res.message
    if res.status != "ok":
        k = min(n, prepared.t.size - 1)  # the command of the step that failed
        failed_axis, (sa, da), (sc, dc) = _failed_axis(res.u[-1], wo["u"][k], home, ranges)
        message = (
            f"{res.status} at t = {res.failure_time:.3f} s: {failed_axis} ran out, at {da:+.4g} from home "
            f"({100 * sa:.0f}% of its range) with {dc:+.4g} ({100 * sc:.0f}%) commanded; {res.message}"
        )
    settings = {
        "dt": dt,
        "hold": hold,
        "head": list(map(float, head)),
        "washout_kind": "mpc" if isinstance(washout, _core.MPCWashout) else "classical",
        "washout": washout_settings(washout),
        "controller": controller.kind,
        "genes": controller.genes.tolist(),
        "source": dict(motion.source),
    }
    if isinstance(washout, _core.MPCWashout):
        settings["mpc"] = mpc_summary(wo)
    return CueingResult(
        status=res.status,
        failed_axis=failed_axis,
        message=message,
        t=res.t,
        u=res.u,
        u_dot=res.u_dot,
        u_ddot=res.u_ddot,
        u_d=res.u_d,
        u_d_dot=res.u_d_dot,
        u_d_ddot=res.u_d_ddot,
        tau=res.tau,
        aircraft_force=prepared.force[:n],
        aircraft_rate=prepared.rate[:n],
        platform_force=chain.platform_force,
        platform_rate=chain.platform_rate,
        perceived_aircraft_force=chain.perceived_aircraft[:, :3],
        perceived_aircraft_rate=chain.perceived_aircraft[:, 3:],
        perceived_platform_force=chain.perceived_platform[:, :3],
        perceived_platform_rate=chain.perceived_platform[:, 3:],
        tilt=wo["tilt"][:n],
        tilt_rate=wo["tilt_rate"][:n],
        tilt_target=wo["tilt_target"][:n],
        ranges=ranges,
        metrics=chain.metrics,
        settings=settings,
    )
