"""The whole chain: aircraft motion -> washout (classical or model-predictive) -> closed loop -> the motion at the pilot's
head -> vestibular models -> metrics, one C++ pipeline stepped a sample at a time
(cpp/include/hexapilot/pipeline.hpp; docs/cueing.md, "The pipeline"). :func:`cue` runs it over a
recorded motion; :class:`hexapilot.cueing.pipeline.Pipeline` steps it from Python and
:class:`hexapilot.tuning.cueing.CueingProblem` runs its C++ batch."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hexapilot import _core
from hexapilot.controllers import controller_from_genes
from hexapilot.cueing.head import DEFAULT_HEAD
from hexapilot.cueing.metrics import POSE_AXES, CueingMetrics
from hexapilot.cueing.motion import AircraftMotion
from hexapilot.simulation import LOOP_DEFAULTS

#: The washout's angles and angular rates [rad, rad/s], by their flat names
#: (``ClassicalWashout.parameter_names``): the command line takes them and reports show them in
#: degrees and deg/s (docs/cli.md); everything else is SI everywhere.
ANGLE_PARAMETERS = {
    "tilt_limit": "deg",
    "tilt_rate_limit": "deg/s",
    "rate_limit_roll": "deg/s",
    "rate_limit_pitch": "deg/s",
    "rate_limit_yaw": "deg/s",
}


def default_controller(platform):
    """The cueing's controller on ``platform``: its preset's (:class:`~hexapilot.Preset`).

    The kind and gains come from the C++ preset record of ``platform.preset_name`` (CTC with
    kv = 60 1/s, kp = 900 1/s^2 on both presets), with the platform as the controller's model.

    Parameters
    ----------
    platform : Platform
    """
    rec = _core.Preset(platform.preset_name)
    return controller_from_genes(rec.controller, platform, rec.controller_genes)


def default_washout(platform=None):
    """The default washout for a platform: its preset's (docs/cueing.md, "Defaults per platform").

    Parameters
    ----------
    platform : Platform or str, optional
        A Platform (its ``preset_name`` picks the record, whatever its parameters), or a preset's
        name; default (None) the prototype.

    Returns
    -------
    ClassicalWashout
        A copy of the C++ preset record's washout.

    Raises
    ------
    ParameterError
        For an unknown preset name (``.parameter`` is "preset").
    """
    if platform is None:
        name = "prototype"
    elif isinstance(platform, str):
        name = platform
    else:
        name = platform.preset_name
    return _core.Preset(name).washout


#: The washouts the pipeline takes (the C++ core's ``Washout`` implementations).
WASHOUT_TYPES = (_core.ClassicalWashout, _core.MPCWashout)


def check_washout(washout):
    """A copy of ``washout`` (a snapshot), or TypeError unless a ClassicalWashout or an MPCWashout.

    Parameters
    ----------
    washout : ClassicalWashout or MPCWashout
    """
    if not isinstance(washout, WASHOUT_TYPES):
        raise TypeError(
            f"washout must be a ClassicalWashout or an MPCWashout, got {type(washout).__name__}"
        )
    return washout.copy()


def washout_kind(washout) -> str:
    """``"mpc"`` for an MPCWashout, ``"classical"`` for a ClassicalWashout.

    Parameters
    ----------
    washout : ClassicalWashout or MPCWashout
    """
    return "mpc" if isinstance(washout, _core.MPCWashout) else "classical"


def washout_settings(washout) -> dict:
    """A washout's parameters as a flat {name: float} (its ``parameter_names`` and ``to_vector``).

    Parameters
    ----------
    washout : ClassicalWashout or MPCWashout
    """
    return dict(zip(type(washout).parameter_names, map(float, washout.to_vector())))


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


#: What one sample costs through the whole chain: the peak resident memory of :func:`cue`
#: measured over 1e5 and 4e5 samples was 1.43 kB a sample (resampled motion, washout, loop
#: series, head motion, both perceptions, the result); docs/cueing.md, "Memory".
CHAIN_BYTES_PER_SAMPLE = 1500
#: The most samples one run of the chain takes (2 GiB of it), refused before anything is
#: computed: 24 minutes at 1 kHz.
MAX_CHAIN_SAMPLES = 2 * 1024**3 // CHAIN_BYTES_PER_SAMPLE


def _of_type(value, kind, name: str = "platform"):
    if not isinstance(value, kind):
        raise TypeError(f"{name} must be a {kind.__name__}, got {type(value).__name__}")
    return value


def check_step(dt, name: str = "dt") -> float:
    """``dt`` as a float, or ValueError naming ``name`` unless finite and > 0.

    Parameters
    ----------
    dt : float
        The step [s].
    name : str
        What to call it in the message (an option's name at the command line).
    """
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name} must be a number of seconds, got {type(dt).__name__}")
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"{name} must be > 0 s, got {dt}")
    return float(dt)


def chain_samples(duration: float, dt: float) -> int:
    """Samples of a run of the chain over ``duration`` at ``dt`` (those of
    :meth:`AircraftMotion.resample`).

    Parameters
    ----------
    duration : float
        The motion's length [s].
    dt : float
        The step [s].
    """
    return int(np.floor(duration / dt + 1e-9)) + 1


def check_chain_samples(duration: float, dt: float, dt_name: str = "dt") -> int:
    """The run's sample count, or ValueError (before anything is computed) above
    :data:`MAX_CHAIN_SAMPLES`, naming ``dt_name`` and the step that would do.

    Parameters
    ----------
    duration : float
        The motion's length [s].
    dt : float
        The step [s].
    dt_name : str
        What to call the step in the message (``"--dt"`` at the command line).
    """
    n = chain_samples(duration, dt)
    if n > MAX_CHAIN_SAMPLES:
        raise ValueError(
            f"{dt_name} = {dt:g} s over a {duration:g} s motion is {n:,} samples, about "
            f"{n * CHAIN_BYTES_PER_SAMPLE / 2**30:.3g} GiB through the cueing chain; at most "
            f"{MAX_CHAIN_SAMPLES:,} (2 GiB): take {dt_name} of at least "
            f"{duration / (MAX_CHAIN_SAMPLES - 1):.3g} s or a shorter motion"
        )
    return n


def check_run(motion: AircraftMotion, washout, dt, dt_name: str = "dt") -> float:
    """What the chain would refuse of a run, refused before anything is computed: the step
    (:func:`check_step`), the sample count (:func:`check_chain_samples`) and a step longer than
    the washout's tilt servo time (classical) or that does not divide its control period (MPC).
    Returns the step as a float.

    Parameters
    ----------
    motion : AircraftMotion
        The aircraft's motion.
    washout : ClassicalWashout or MPCWashout
        The washout.
    dt : float
        The step [s].
    dt_name : str
        What to call the step in the messages (``"--dt"`` at the command line).
    """
    dt = check_step(dt, dt_name)
    check_chain_samples(motion.duration, dt, dt_name)
    if isinstance(washout, _core.MPCWashout):
        ratio = washout.control_period / dt
        if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ValueError(
                f"{dt_name} = {dt:g} s does not divide the MPC's control_period, "
                f"{washout.control_period:g} s (one QP every whole number of steps)"
            )
        return dt
    if dt > washout.tilt_servo_time:
        raise ValueError(
            f"{dt_name} = {dt:g} s is longer than the washout's tilt_servo_time, "
            f"{washout.tilt_servo_time:g} s (the tilt servo needs 1/k_r >= dt)"
        )
    return dt


def check_head(head) -> np.ndarray:
    """The head point as a finite (3,) array [m], or ValueError naming ``head``.

    Parameters
    ----------
    head : array_like (3,)
        The head point in the platform's frame [m].
    """
    h = np.array(head, dtype=float)
    if h.shape != (3,) or not np.all(np.isfinite(h)):
        raise ValueError(f"head must be 3 finite numbers [m], got {head!r}")
    return h


def check_ranges(ranges) -> np.ndarray:
    """Workspace ranges as a (6, 2) array with lower < 0 < upper per axis, or ValueError naming
    the axis.

    Parameters
    ----------
    ranges : array_like (6, 2)
        [lower, upper] per pose axis [m, rad] (:func:`workspace_ranges`).
    """
    r = np.array(ranges, dtype=float)
    if r.shape != (6, 2):
        raise ValueError(
            f"ranges must have shape (6, 2) (lower, upper per pose axis), got {r.shape}"
        )
    for axis, (lo, hi) in zip(POSE_AXES, r):
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < 0.0 < hi):
            raise ValueError(
                f"ranges: the {axis} range must be finite with lower < 0 < upper, got [{lo}, {hi}]"
            )
    return r


#: The series of a :class:`CueingResult`, as the core's run returns them.
SERIES = (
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
    washout : ClassicalWashout or MPCWashout, optional
        Default :func:`default_washout` of the platform (docs/cueing.md lists the defaults and
        their sources). An ``MPCWashout`` is the pipeline's washout in the same run
        (model-predictive, docs/cueing.md "Model-predictive cueing"; with ``lookahead`` it reads
        the recorded motion's future); its solve counters go to ``settings["mpc"]``.
    platform : Platform, optional
        Default ``Platform()`` (the prototype preset); the plant and (by default) the
        controller's model.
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
    # Snapshots: another thread may change the platform or the washout while this runs.
    platform = _core.Platform() if platform is None else _of_type(platform, _core.Platform).copy()
    washout = default_washout(platform) if washout is None else check_washout(washout)
    controller = (
        default_controller(platform)
        if controller is None
        else _of_type(controller, _core.Controller, "controller")
    )
    dt = check_run(motion, washout, dt)
    head = check_head(DEFAULT_HEAD if head is None else head)
    ranges = workspace_ranges(platform) if ranges is None else check_ranges(ranges)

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
        "washout_kind": washout_kind(washout),
        "washout": washout_settings(washout),
        "controller": controller.kind,
        "genes": controller.genes.tolist(),
        "source": dict(motion.source),
    }
    if "mpc" in d:
        settings["mpc"] = dict(d["mpc"])
    return CueingResult(
        status=d["status"],
        failed_axis=failed_axis,
        message=d["message"],
        **{k: d[k] for k in SERIES},
        ranges=pipeline.ranges,
        metrics=CueingMetrics.from_core(d["metrics"]),
        settings=settings,
    )
