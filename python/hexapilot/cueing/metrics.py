"""Metrics of a cueing run, per axis, and the cost built from them (docs/cueing.md, "Metrics").

Perceived channels (:data:`~hexapilot.cueing.perception.CHANNELS`): specific force x, y, z and
angular velocity roll, pitch, yaw, at the head, pilot's frame. With p_a the aircraft's and p_s
the platform's perceived series and theta the thresholds:

- rms_error = sqrt(mean((p_s - p_a)^2)) / theta  [thresholds]
- false_cue_time: time during which the platform's cue |c_s| > theta while the aircraft's cue
  c_a is below theta or of the other sign [s]; a cue is the change from the first sample,
  c = p(t) - p(0) (the first sample is trim: on z it holds the otolith's K g)
- correlation: Pearson correlation of p_s and p_a (shape, whatever the scale) [-]; nan when
  the aircraft's cue |c_a| never exceeds its threshold (nothing to follow), 0 when p_s is constant
- workspace_used: per pose axis (X, Y, Z, theta, phi, psi) the largest excursion of the
  achieved pose from home, over the pure-axis range in that direction [-] (1 = at the edge)
- peak_torque: per actuator, max |tau| [N m]

cost = mean over the six channels of (rms_error + false_cue_time / duration), inf if the run
failed. Lower is better; it is the cost a tuning of the washout minimises, and every term is in
units a pilot's threshold gives meaning to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexapilot.cueing.perception import CHANNELS, THRESHOLDS
from hexapilot.genes import AXES

#: Pose axes of u (:data:`hexapilot.genes.AXES`), in order, with the motion each is.
POSE_AXES = tuple(
    f"{a} ({motion})" for a, motion in zip(AXES, ("surge", "sway", "heave", "pitch", "roll", "yaw"))
)


@dataclass
class CueingMetrics:
    """Per-channel metrics (6,) over CHANNELS, per pose axis (6,) and per actuator (6,).

    Attributes
    ----------
    rms_error : ndarray (6,) [thresholds]
    false_cue_time : ndarray (6,) [s]
    correlation : ndarray (6,) [-], nan where the aircraft's cue stays below threshold
    workspace_used : ndarray (6,) [-], per pose axis
    peak_torque : ndarray (6,) [N m], per actuator
    duration : float [s]
    cost : float
    """

    rms_error: np.ndarray
    false_cue_time: np.ndarray
    correlation: np.ndarray
    workspace_used: np.ndarray
    peak_torque: np.ndarray
    duration: float
    cost: float

    def as_dict(self) -> dict:
        """Plain floats and lists, keyed by channel (for JSON and reports)."""

        def ch(a):
            return {c: float(v) for c, v in zip(CHANNELS, a)}

        return {
            "rms_error_thresholds": ch(self.rms_error),
            "false_cue_time_s": ch(self.false_cue_time),
            "correlation": ch(self.correlation),
            "workspace_used": {a: float(v) for a, v in zip(POSE_AXES, self.workspace_used)},
            "peak_torque_Nm": [float(v) for v in self.peak_torque],
            "duration_s": self.duration,
            "cost": self.cost,
        }


def _correlation(a: np.ndarray, b: np.ndarray) -> float:
    a, b = a - a.mean(), b - b.mean()
    d = np.sqrt((a * a).sum() * (b * b).sum())
    return float((a * b).sum() / d) if d > 1e-300 else 0.0


def cueing_metrics(
    t, perceived_aircraft, perceived_platform, u, home, ranges, tau, ok: bool
) -> CueingMetrics:
    """The metrics of one run.

    Parameters
    ----------
    t : (N,) [s]; perceived_aircraft, perceived_platform : (N, 6) over CHANNELS;
    u : (N, 6) achieved pose; home : (6,); ranges : (6, 2) [lower < 0, upper > 0] pure-axis
    ranges about home; tau : (N, 6) [N m]; ok : whether the run completed.
    """
    t = np.asarray(t)
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    pa, ps = np.asarray(perceived_aircraft), np.asarray(perceived_platform)
    rms = np.sqrt(np.mean((ps - pa) ** 2, axis=0)) / THRESHOLDS
    ca, cs = pa - pa[:1], ps - ps[:1]  # cues: changes from trim
    felt = np.abs(cs) > THRESHOLDS
    wrong = (np.abs(ca) <= THRESHOLDS) | (np.sign(cs) != np.sign(ca))
    false = (felt & wrong).sum(axis=0) * dt
    corr = np.array(
        [
            _correlation(ps[:, i], pa[:, i]) if np.any(np.abs(ca[:, i]) > THRESHOLDS[i]) else np.nan
            for i in range(6)
        ]
    )
    d = np.asarray(u) - np.asarray(home)
    used = np.maximum(d.max(axis=0) / ranges[:, 1], d.min(axis=0) / ranges[:, 0])
    peak = np.abs(tau).max(axis=0) if len(tau) else np.zeros(6)
    duration = float(t[-1] - t[0]) if t.size > 1 else 0.0
    cost = float(np.mean(rms + false / max(duration, dt))) if ok else float("inf")
    return CueingMetrics(rms, false, corr, used, peak, duration, cost)


def metrics_summary(status: str, metrics: CueingMetrics) -> dict[str, Any]:
    """One run's metrics reduced to plain numbers, the one reduction the reports use: the
    status, the cost, the RMS perceived error averaged over the channels [thresholds], the
    false-cue time summed over them [s], the correlation averaged over the channels that have
    a cue (nan if none), the largest share of a pose range used, the largest peak crank torque
    [N m], and per channel the RMS error and the false-cue time.

    Parameters
    ----------
    status : str
        The run's status ("ok", "workspace", ...).
    metrics : CueingMetrics
        Its metrics (:func:`cueing_metrics`).
    """
    m = metrics
    corr = m.correlation[np.isfinite(m.correlation)]
    return {
        "status": status,
        "cost": float(m.cost),
        "rms_error": float(np.mean(m.rms_error)),
        "false_cue_time": float(np.sum(m.false_cue_time)),
        "correlation": float(np.mean(corr)) if corr.size else math.nan,
        "workspace_used": float(np.max(m.workspace_used)),
        "peak_torque": float(np.max(m.peak_torque)),
        "rms_error_per_channel": [float(v) for v in m.rms_error],
        "false_cue_time_per_channel": [float(v) for v in m.false_cue_time],
    }
