"""The whole chain: aircraft motion -> classical washout -> closed loop -> the motion at the pilot's
head -> vestibular models -> metrics, one C++ pipeline stepped a sample at a time
(cpp/include/hexapilot/pipeline.hpp; docs/cueing.md, "The pipeline"). :func:`cue` runs it over a
recorded motion; :class:`hexapilot.cueing.pipeline.Pipeline` steps it from Python and
:class:`hexapilot.tuning.cueing.CueingProblem` runs its C++ batch."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hexapilot import _core
from hexapilot.controllers import CTC
from hexapilot.cueing.head import DEFAULT_HEAD
from hexapilot.cueing.metrics import POSE_AXES, CueingMetrics
from hexapilot.cueing.motion import AircraftMotion
from hexapilot.simulation import LOOP_DEFAULTS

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


#: The series of a :class:`CueingResult`, as the core's run returns them.
_SERIES = (
    "t",
    "u",
    "u_dot",
    "u_ddot",
    "u_d",
    "u_d_dot",
    "u_d_ddot",
    "tau",
    "aircraft_force",
    "aircraft_rate",
    "platform_force",
    "platform_rate",
    "perceived_aircraft_force",
    "perceived_aircraft_rate",
    "perceived_platform_force",
    "perceived_platform_rate",
    "tilt",
    "tilt_rate",
    "tilt_target",
)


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
    washout : ClassicalWashout, optional
        Default :func:`default_washout` of the platform (docs/cueing.md lists the defaults and
        their sources).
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
    if ranges is not None:
        ranges = np.asarray(ranges, dtype=float)

    # The pipeline over the resampled motion, a sample at a time in C++: the washout, the loop
    # from rest at u_d(0), the motion at the head, both perceptions and the metrics.
    _, f_air, w_air = motion.resample(dt)
    pipeline = _core.CueingPipeline(
        platform, controller, washout, dt, head, hold, torque_limit, ranges, "simulated"
    )
    d = pipeline.run(f_air, w_air)
    failed_axis = None if d["failed_axis"] is None else POSE_AXES[d["failed_axis"]]
    settings = {
        "dt": dt,
        "hold": hold,
        "head": list(map(float, head)),
        "washout": dict(
            zip(_core.ClassicalWashout.parameter_names, map(float, washout.to_vector()))
        ),
        "controller": controller.kind,
        "genes": controller.genes.tolist(),
        "source": dict(motion.source),
    }
    return CueingResult(
        status=d["status"],
        failed_axis=failed_axis,
        message=d["message"],
        **{k: d[k] for k in _SERIES},
        ranges=pipeline.ranges,
        metrics=CueingMetrics.from_core(d["metrics"]),
        settings=settings,
    )
