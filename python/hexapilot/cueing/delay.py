"""Transport delay from the aircraft's motion to the platform's, through washout and closed loop,
beside the limits of 14 CFR Part 60 (docs/cueing.md, "Transport delay").

14 CFR Part 60, Appendix A (aeroplanes), Table A2A, test 4.a.2 "Transport Delay": 300 ms or
less after controller movement for Levels A and B, 150 ms for Levels C and D; Appendix C
(helicopters), Table C2A, 4.a.2: 150 ms (Level B) and 100 ms (Levels C and D). Part 60 times
the whole simulator, from the pilot's control to the motion system's response, flight model
and host computer included; what this measures is the motion system's share, from the
aircraft's motion (the flight model's output) to the platform's motion at the pilot's head.

Measurement, the Appendix A style applied to the motion path: a step of one channel of the
aircraft's motion at t0, from trim; the delay is the time from t0 until the platform's
response at the head first exceeds ``fraction`` (10 %) of the peak of the washout's own
(commanded) response in that channel. The commanded motion's own crossing time is reported
beside it: what the washout alone takes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hexapilot import _core
from hexapilot.cueing.chain import (
    check_chain_samples,
    check_step,
    check_washout,
    cue,
    default_controller,
    default_washout,
    washout_kind,
)
from hexapilot.cueing.head import head_motion
from hexapilot.cueing.motion import AircraftMotion
from hexapilot.cueing.omct import DEFAULT_AMPLITUDES, TESTS
from hexapilot.simulation import LOOP_DEFAULTS

#: 14 CFR Part 60's transport-delay limits [s]: (category, levels) -> limit (Appendix A
#: Table A2A and Appendix C Table C2A, test 4.a.2).
PART60_TRANSPORT_DELAY = {
    "aeroplane, Levels A and B": 0.300,
    "aeroplane, Levels C and D": 0.150,
    "helicopter, Level B": 0.150,
    "helicopter, Levels C and D": 0.100,
}

#: The step tests: the six direct OMCT channels.
DELAY_TESTS = tuple(t for t in TESTS if t.input_channel == t.output_channel)


@dataclass
class DelayAxis:
    """One step test.

    Attributes
    ----------
    test : str
        The channel stepped and measured (roll, pitch, yaw, surge, sway, heave).
    amplitude : float
        The step [rad/s or m/s^2].
    delay : float
        From the step to the platform's first response above the threshold [s]; nan if the
        run failed or never crossed.
    command_delay : float
        The same for the washout's commanded motion (a perfect loop) [s].
    threshold : float
        ``fraction`` of the commanded response's peak [m/s^2 or rad/s].
    status : str
        The run's status ("ok", or the loop's failure), or "no_response" when the washout's
        command does not move on this axis (a zero scale): no delay is measured, and the worst
        delay is then inf.
    """

    test: str
    amplitude: float
    delay: float
    command_delay: float
    threshold: float
    status: str


@dataclass
class DelayResult:
    """Transport delay per axis, the worst of them and the verdicts against Part 60.

    Attributes
    ----------
    axes : list of DelayAxis
    dt : float
        The step of the runs [s] (the resolution of every delay).
    fraction : float
        Threshold as a share of the commanded response's peak.
    settings : dict
    """

    axes: list
    dt: float
    fraction: float
    settings: dict = field(default_factory=dict)

    @property
    def worst(self) -> float:
        """The largest delay over the axes [s] (inf if any axis failed or never responded)."""
        d = [a.delay for a in self.axes]
        return float("inf") if not all(np.isfinite(d)) else float(max(d))

    def verdicts(self) -> dict:
        """{limit name: True when :attr:`worst` <= the limit} over :data:`PART60_TRANSPORT_DELAY`."""
        return {k: bool(self.worst <= v) for k, v in PART60_TRANSPORT_DELAY.items()}


def _first_crossing(t, y, threshold, t0):
    k = np.flatnonzero((t >= t0) & (np.abs(y) >= threshold))
    return float(t[k[0]] - t0) if k.size else float("nan")


def check_amplitudes(amplitudes) -> dict:
    """The step amplitudes over :data:`~hexapilot.cueing.omct.DEFAULT_AMPLITUDES`: only the keys
    "rotation" [rad/s] and "translation" [m/s^2], each a finite number > 0; else ValueError
    (TypeError for a value that is not a number) naming it. A zero step would "pass" every
    Part 60 limit without measuring anything.

    Parameters
    ----------
    amplitudes : mapping or None
        {"rotation": rad/s, "translation": m/s^2}, either or both.
    """
    amps = dict(DEFAULT_AMPLITUDES)
    given = dict(amplitudes or {})
    unknown = sorted(set(given) - set(DEFAULT_AMPLITUDES))
    if unknown:
        raise ValueError(
            f"amplitudes: unknown key(s) {unknown}; expected {sorted(DEFAULT_AMPLITUDES)}"
        )
    for key, a in given.items():
        if isinstance(a, bool) or not isinstance(a, (int, float, np.integer, np.floating)):
            raise TypeError(f"amplitudes[{key!r}] must be a number, got {type(a).__name__}")
        if not (np.isfinite(a) and a > 0):
            raise ValueError(f"amplitudes[{key!r}] must be > 0, got {a}")
        amps[key] = float(a)
    return amps


def transport_delay(
    platform=None,
    washout=None,
    controller=None,
    amplitudes=None,
    dt: float = LOOP_DEFAULTS["dt"],
    step_time: float = 0.5,
    duration: float = 2.0,
    fraction: float = 0.1,
    head=None,
) -> DelayResult:
    """Step each direct channel of the aircraft's motion; time the platform's first response.

    Parameters
    ----------
    platform : Platform, optional
        Default the prototype.
    washout : ClassicalWashout or MPCWashout, optional
        Default the platform's :func:`~hexapilot.cueing.default_washout`. An MPCWashout's
        control period must be a whole number of steps dt; with ``lookahead`` it sees the step
        coming (a recorded run's bound, not a real-time delay).
    controller : CTC or NCT, optional
        Default :func:`~hexapilot.cueing.default_controller`.
    amplitudes : mapping, optional
        {"rotation": rad/s, "translation": m/s^2} over the OMCT's
        :data:`~hexapilot.cueing.omct.DEFAULT_AMPLITUDES` (:func:`check_amplitudes`).
    dt : float
        Step of the washout and loop [s]: the resolution of the delay.
    step_time : float
        When the step comes, after trim [s].
    duration : float
        Length of each run [s], > step_time.
    fraction : float
        Threshold as a share of the commanded response's peak, in (0, 1).
    head : array_like (3,), optional
        The pilot's reference point in the platform's frame [m].

    Returns
    -------
    DelayResult
    """
    if not (0.0 < fraction < 1.0):
        raise ValueError(f"fraction must be in (0, 1), got {fraction}")
    dt = check_step(dt)
    if not (0.0 < step_time < duration):
        raise ValueError(f"need 0 < step_time < duration, got {step_time} and {duration} s")
    check_chain_samples(duration, dt)  # before the inputs are allocated
    amps = check_amplitudes(amplitudes)
    platform = _core.Platform() if platform is None else platform.copy()  # a snapshot
    washout = default_washout(platform) if washout is None else check_washout(washout)
    controller = default_controller(platform) if controller is None else controller
    n = round(duration / dt) + 1
    t = np.arange(n) * dt
    on = t >= step_time - 0.5 * dt
    g = platform.gravity
    axes = []
    for test in DELAY_TESTS:
        a = amps["rotation" if test.rotational_input else "translation"]
        f = np.tile([0.0, 0.0, g], (n, 1))
        w = np.zeros((n, 3))
        if test.rotational_input:
            w[on, test.input_channel - 3] = a
        else:
            f[on, test.input_channel] += a
        r = cue(
            AircraftMotion(t, f, w, source={"delay": test.name}),
            washout=washout,
            platform=platform,
            controller=controller,
            dt=dt,
            head=head,
        )
        if r.status != "ok":
            axes.append(DelayAxis(test.name, a, float("nan"), float("nan"), float("nan"), r.status))
            continue
        out = np.hstack([r.platform_force, r.platform_rate])[:, test.output_channel]
        cf, cw = head_motion(platform, r.u_d, r.u_d_dot, r.u_d_ddot, head)
        cmd = np.hstack([cf, cw])[:, test.output_channel]
        out, cmd = out - out[0], cmd - cmd[0]
        threshold = fraction * float(np.abs(cmd).max())
        if not threshold > 0.0:  # the washout passes nothing of this step: nothing to time
            axes.append(DelayAxis(test.name, a, float("nan"), float("nan"), 0.0, "no_response"))
            continue
        axes.append(
            DelayAxis(
                test.name,
                a,
                _first_crossing(r.t, out, threshold, step_time),
                _first_crossing(r.t, cmd, threshold, step_time),
                threshold,
                r.status,
            )
        )
    settings = {
        "step_time_s": step_time,
        "duration_s": duration,
        "amplitudes": amps,
        "washout_kind": washout_kind(washout),
    }
    return DelayResult(axes=axes, dt=dt, fraction=fraction, settings=settings)
