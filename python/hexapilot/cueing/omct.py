"""The objective motion cueing test (OMCT), in the spirit of ICAO 9625 ed. 3, Attachment F.

The OMCT (Stroosma, van Paassen, Mulder, Hosman and Advani, AIAA 2013-4834; the criterion in
Hosman and Advani 2016, Aeronautical Journal 120:873; experience of a new user in Seehof,
Durak and Duda, DLR, AIAA 2014) measures the frequency response of the whole motion system,
from the aircraft's motion at the pilot's reference point to the simulator's motion there:
motion-cueing algorithm, platform kinematics, control and hardware. Ten tests, six direct and
four cross-couplings, at twelve log-spaced frequencies 10^(k/5), k = -5..6 (0.1 to 15.85 rad/s).

Here each point is one run of :func:`~hexapilot.cueing.cue` (washout, closed loop, head
motion) driven by a sinusoid in one input channel, long enough for a steady state; the gain
and phase come from a least-squares fit of sin, cos, a constant and a drift over whole periods
(:func:`fit_sinusoid`). docs/cueing.md, "The objective motion cueing test", says which
quantities each test compares and why.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hexapilot import _core
from hexapilot.cueing.chain import (
    MAX_CHAIN_SAMPLES,
    check_washout,
    cue,
    default_controller,
    default_washout,
    washout_kind,
    washout_settings,
    workspace_ranges,
)
from hexapilot.cueing.head import head_motion
from hexapilot.cueing.motion import AircraftMotion

#: The twelve OMCT frequencies [rad/s]: 10^(k/5), k = -5..6 (0.1 ... 15.85).
FREQUENCIES = tuple(float(10 ** (k / 5)) for k in range(-5, 7))

#: Head-motion channels, in cu.CHANNELS' order: specific force x, y, z, angular velocity x, y, z.
_FX, _FY, _FZ, _P, _Q, _R = range(6)


@dataclass(frozen=True)
class OmctTest:
    """One OMCT test: which aircraft channel is driven and which platform channel is measured.

    Attributes
    ----------
    name : str
        e.g. ``"pitch"`` or ``"pitch->surge"``.
    input_channel, output_channel : int
        0-2 specific force x, y, z; 3-5 angular velocity about x (roll), y (pitch), z (yaw), in
        the pilot's frame (the aircraft's input; the platform's output at the head).
    input_angle, output_angle : bool
        Compare the angle (the rate's phasor over j omega) rather than the rate.
    input_per_g, output_per_g : bool
        Compare the specific force in units of g (the cross-tests' angle <-> force/g).
    """

    name: str
    input_channel: int
    output_channel: int
    input_angle: bool = False
    output_angle: bool = False
    input_per_g: bool = False
    output_per_g: bool = False

    @property
    def rotational_input(self) -> bool:
        return self.input_channel >= 3


#: The ten tests of ICAO 9625 ed. 3 Attachment F: rotations (rate over rate, i.e. angle over
#: angle), translations (specific force over specific force), and the cross-tests pitch->surge
#: and roll->sway (platform specific force / g over aircraft angle: what a rotation leaks into
#: the force) and surge->pitch and sway->roll (platform angle over aircraft specific force / g:
#: tilt coordination).
TESTS = (
    OmctTest("roll", _P, _P),
    OmctTest("pitch", _Q, _Q),
    OmctTest("yaw", _R, _R),
    OmctTest("surge", _FX, _FX),
    OmctTest("sway", _FY, _FY),
    OmctTest("heave", _FZ, _FZ),
    OmctTest("pitch->surge", _Q, _FX, input_angle=True, output_per_g=True),
    OmctTest("roll->sway", _P, _FY, input_angle=True, output_per_g=True),
    OmctTest("surge->pitch", _FX, _Q, input_per_g=True, output_angle=True),
    OmctTest("sway->roll", _FY, _P, input_per_g=True, output_angle=True),
)
TEST_NAMES = tuple(t.name for t in TESTS)

#: Input amplitudes (ours; the OMCT leaves them to the operator, small enough to keep the motion
#: system linear): the angular rate of a rotational test [rad/s], the specific force of a
#: translational one [m/s^2]. 0.1 rad/s = 5.7 deg/s, 1 m/s^2 = 0.1 g.
DEFAULT_AMPLITUDES = {"rotation": 0.1, "translation": 1.0}

#: Status of a point: "ok", or why its gain and phase are not a linear response.
#: "input_limited": the washout's scale and limit clip the input (gain and phase still given);
#: "tilt_rate_limited": the tilt reached its rate limit in the fit window (still given);
#: "saturated": a crank torque reached ``torque_limit`` (still given); a loop failure
#: ("workspace", "singular", "diverged", "error_bound"): the platform could not follow, gain
#: and phase are nan.
LINEAR_STATUS = "ok"


def fit_sinusoid(t, y, omega: float) -> tuple[complex, float]:
    """Least-squares phasor of y at omega: y ~ Re(Y e^(j omega t)) + c0 + c1 (t - t_mid).

    Parameters
    ----------
    t : array_like (N,)
        Times [s], spanning whole periods for an unbiased fit.
    y : array_like (N,)
        The signal.
    omega : float
        The frequency [rad/s].

    Returns
    -------
    phasor : complex
        Y = b - j a for y ~ a sin(omega t) + b cos(omega t) (amplitude |Y|, phase arg Y).
    residual : float
        RMS of y minus the fit over the fit's RMS amplitude |Y| / sqrt(2) (0 for a pure
        sinusoid; large for a clipped or non-stationary response); nan when |Y| is 0.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    tm = t - 0.5 * (t[0] + t[-1])
    X = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t), tm])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    a, b = coef[0], coef[1]
    Y = complex(b, -a)
    rms_fit = abs(Y) / np.sqrt(2.0)
    r = float(np.sqrt(np.mean((y - X @ coef) ** 2)) / rms_fit) if rms_fit > 0 else float("nan")
    return Y, r


@dataclass
class OmctPoint:
    """One test at one frequency.

    Attributes
    ----------
    test : str
    omega : float
        [rad/s]
    amplitude : float
        Input amplitude [rad/s or m/s^2].
    status : str
        See :data:`LINEAR_STATUS`.
    gain, phase : float
        |H| and arg H [rad] of the platform's response (nan if the run failed).
    command_gain, command_phase : float
        The same for the washout's command alone (a perfect loop: the motion of u_d at the
        head), so that the loop's own share can be told apart.
    residual : float
        The output fit's relative residual (:func:`fit_sinusoid`).
    dt, duration, fit_start : float
        Step, run length and start of the fit window [s].
    message : str
        The loop's message when it failed, else "".
    """

    test: str
    omega: float
    amplitude: float
    status: str
    gain: float
    phase: float
    command_gain: float
    command_phase: float
    residual: float
    dt: float
    duration: float
    fit_start: float
    message: str = ""

    @property
    def loop_delay(self) -> float:
        """Equivalent delay of the loop at omega: -(phase - command_phase) / omega [s]."""
        d = np.angle(np.exp(1j * (self.phase - self.command_phase)))
        return float(-d / self.omega)


@dataclass
class OmctResult:
    """The whole OMCT: one :class:`OmctPoint` per test and frequency.

    Attributes
    ----------
    points : list of OmctPoint
    tests : tuple of str
    frequencies : tuple of float
        [rad/s]
    settings : dict
        Platform preset, washout parameters, amplitudes, settle and fit periods, head.
    """

    points: list
    tests: tuple
    frequencies: tuple
    settings: dict = field(default_factory=dict)

    def point(self, test: str, omega: float) -> OmctPoint:
        """The point of ``test`` nearest to ``omega``.

        Parameters
        ----------
        test : str
        omega : float
            [rad/s]
        """
        cands = [p for p in self.points if p.test == test]
        if not cands:
            raise KeyError(f"no OMCT test {test!r}; have {', '.join(self.tests)}")
        return min(cands, key=lambda p: abs(np.log(p.omega / omega)))

    def table(self, test: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(omega, gain, phase) arrays of one test, by frequency [rad/s, -, rad].

        Parameters
        ----------
        test : str
        """
        ps = sorted((p for p in self.points if p.test == test), key=lambda p: p.omega)
        return (
            np.array([p.omega for p in ps]),
            np.array([p.gain for p in ps]),
            np.array([p.phase for p in ps]),
        )

    @property
    def n_failed(self) -> int:
        """Points whose run failed (no gain or phase)."""
        return sum(1 for p in self.points if not np.isfinite(p.gain))


#: Default step: this many samples a period, within 1-5 ms.
SAMPLES_PER_PERIOD = 2500
#: The defaults of a point's settling and fit (:func:`omct_point`, :func:`run_omct`).
SETTLE_PERIODS = 1.0
SETTLE_TIME = 10.0  # [s]
FIT_PERIODS = 2

#: The fewest samples a period may have: at 2 a period (the step's Nyquist frequency) a sine
#: aliases; 8 keep the fit's four regressors well apart.
MIN_SAMPLES_PER_PERIOD = 8


def _number(value, name: str, *, lower: float, inclusive: bool = True) -> float:
    """A finite float >= (or >) lower, else TypeError / ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {type(value).__name__} {value!r}")
    x = float(value)
    if not np.isfinite(x) or x < lower or (x == lower and not inclusive):
        raise ValueError(f"{name} must be {'>=' if inclusive else '>'} {lower:g}, got {value}")
    return x


def point_samples(
    omega: float,
    dt: float | None,
    settle_periods: float,
    settle_time: float,
    fit_periods: int,
    control_period: float | None = None,
) -> tuple[float, float, float, int]:
    """(step, fit start, duration [s], samples) of one OMCT point.

    Parameters
    ----------
    omega : float
        Frequency [rad/s].
    dt, settle_periods, settle_time, fit_periods
        As :func:`omct_point`.
    control_period : float, optional
        An MPC washout's control period [s]: the default step is the next smaller one that
        divides it (one QP every whole number of steps).
    """
    step = _step_for(omega, dt, control_period)
    period = 2 * np.pi / omega
    fit_start = max(settle_periods * period, settle_time)
    duration = fit_start + fit_periods * period
    return step, fit_start, duration, int(np.ceil(duration / step)) + 1


def check_omct(
    tests,
    frequencies,
    dt: float | None,
    settle_periods: float,
    settle_time: float,
    fit_periods: int,
    names: dict | None = None,
) -> tuple[list[OmctTest], tuple[float, ...]]:
    """Every setting of an OMCT checked before any point runs: ValueError (TypeError for a value
    that is not a number) naming the setting, in ``names``' terms (a command line's options).

    Refused: an unknown or repeated test, a frequency that is not > 0 or is repeated, a step
    with fewer than :data:`MIN_SAMPLES_PER_PERIOD` samples in a period at some frequency (above
    a quarter of its Nyquist frequency), a point that would take more than the cueing chain's
    :data:`~hexapilot.cueing.chain.MAX_CHAIN_SAMPLES`, negative or non-finite settle periods or
    time, and fit periods that are not a whole number >= 1.

    Parameters
    ----------
    tests : sequence of str or OmctTest, or None
        Default all ten.
    frequencies : sequence of float, or None
        [rad/s]; default :data:`FREQUENCIES`.
    dt, settle_periods, settle_time, fit_periods
        As :func:`omct_point`.
    names : dict, optional
        What to call each setting (keys "tests", "frequencies", "dt", "settle_periods",
        "settle_time", "fit_periods"); default the keyword names.

    Returns
    -------
    (tests, frequencies)
        The tests and the frequencies, checked.
    """
    name = {
        k: k for k in ("tests", "frequencies", "dt", "settle_periods", "settle_time", "fit_periods")
    }
    name.update(names or {})
    chosen = [_test(n) for n in (TEST_NAMES if tests is None else tests)]
    twice = sorted({t.name for t in chosen if sum(u.name == t.name for u in chosen) > 1})
    if twice:
        raise ValueError(f"{name['tests']}: {', '.join(twice)} given more than once")
    freqs = tuple(FREQUENCIES if frequencies is None else frequencies)
    if not freqs or not chosen:
        raise ValueError(
            f"need at least one test ({name['tests']}) and one frequency ({name['frequencies']})"
        )
    freqs = tuple(_number(w, name["frequencies"], lower=0.0, inclusive=False) for w in freqs)
    if len(set(freqs)) != len(freqs):
        raise ValueError(
            f"{name['frequencies']}: a frequency is given more than once: {list(freqs)}"
        )
    if dt is not None:
        _number(dt, name["dt"], lower=0.0, inclusive=False)
    settle_periods = _number(settle_periods, name["settle_periods"], lower=0.0)
    settle_time = _number(settle_time, name["settle_time"], lower=0.0)
    if isinstance(fit_periods, bool) or not float(fit_periods).is_integer() or fit_periods < 1:
        raise ValueError(f"{name['fit_periods']} must be a whole number >= 1, got {fit_periods}")
    for w in freqs:
        step, _, duration, n = point_samples(w, dt, settle_periods, settle_time, int(fit_periods))
        per_period = 2 * np.pi / w / step
        if per_period < MIN_SAMPLES_PER_PERIOD:
            raise ValueError(
                f"{name['frequencies']}: {w:g} rad/s has {per_period:.3g} samples a period at the step "
                f"{step:g} s (its Nyquist frequency is {np.pi / step:.4g} rad/s); at least "
                f"{MIN_SAMPLES_PER_PERIOD} are needed: take frequencies up to "
                f"{2 * np.pi / (MIN_SAMPLES_PER_PERIOD * step):.4g} rad/s"
                + ("" if dt is None else f" or a smaller {name['dt']}")
            )
        if n > MAX_CHAIN_SAMPLES:
            raise ValueError(
                f"{name['frequencies']}: a point at {w:g} rad/s lasts {duration:.6g} s, {n:,} samples at "
                f"the step {step:g} s; at most {MAX_CHAIN_SAMPLES:,} (the cueing chain's bound): take "
                "higher frequencies" + (f" or a larger {name['dt']}" if dt is not None else "")
            )
    return chosen, freqs


def _step_for(omega: float, dt: float | None, control_period: float | None = None) -> float:
    # 2500 samples a period, within 1-5 ms: the held torque's share of the phase (measured about
    # 3 omega dt rad at 2.5 rad/s, dt = 5 ms) stays below half a degree.
    if dt is not None:
        return float(dt)
    step = float(np.clip(2 * np.pi / omega / SAMPLES_PER_PERIOD, 1e-3, 5e-3))
    if control_period is not None:
        step = control_period / np.ceil(control_period / step - 1e-9)
    return float(step)


def _phasor_ratio(test: OmctTest, omega: float, x: complex, y: complex, g: float) -> complex:
    jw = 1j * omega
    if test.input_angle:
        x = x / jw
    if test.input_per_g:
        x = x / g
    if test.output_angle:
        y = y / jw
    if test.output_per_g:
        y = y / g
    return y / x


def omct_point(
    test: OmctTest | str,
    omega: float,
    amplitude: float | None = None,
    platform=None,
    washout=None,
    controller=None,
    dt: float | None = None,
    settle_periods: float = SETTLE_PERIODS,
    settle_time: float = SETTLE_TIME,
    fit_periods: int = FIT_PERIODS,
    head=None,
    torque_limit=None,
    ranges=None,
) -> OmctPoint:
    """Run one OMCT point: a sinusoid through washout and closed loop; gain and phase at the head.

    Parameters
    ----------
    test : OmctTest or str
        One of :data:`TESTS` or its name.
    omega : float
        Frequency [rad/s], > 0.
    amplitude : float, optional
        Input amplitude: angular rate [rad/s] or specific force [m/s^2]; default
        :data:`DEFAULT_AMPLITUDES`. The input starts at 0 (a sine) from trim.
    platform : Platform, optional
        Default the prototype.
    washout : ClassicalWashout or MPCWashout, optional
        Default :func:`~hexapilot.cueing.default_washout` of the platform. With an MPCWashout the
        default step divides its control period; its aircraft future is what its ``lookahead``
        says (held constant by default, as a real-time computer knows it).
    controller : CTC or NCT, optional
        Default :func:`~hexapilot.cueing.default_controller`.
    dt : float, optional
        Step [s]; default :data:`SAMPLES_PER_PERIOD` samples a period, within 1-5 ms.
    settle_periods, settle_time : float
        The fit starts after max(settle_periods periods, settle_time seconds).
    fit_periods : int
        Whole periods fitted (>= 1).
    head : array_like (3,), optional
        The pilot's reference point in the platform's frame [m].
    torque_limit : float or (6,), optional
        Crank torque saturation [N m]; reaching it marks the point "saturated".
    ranges : ndarray (6, 2), optional
        Workspace ranges (computed once by :func:`omct` for all points).

    Returns
    -------
    OmctPoint
        A point the platform cannot follow has the loop's status and nan gain and phase.
    """
    test = _test(test)
    omega = _number(omega, "omega", lower=0.0, inclusive=False)
    check_omct(
        [test], [omega], dt, settle_periods, settle_time, fit_periods, {"frequencies": "omega"}
    )
    fit_periods = int(fit_periods)
    kind = "rotation" if test.rotational_input else "translation"
    amplitude = DEFAULT_AMPLITUDES[kind] if amplitude is None else amplitude
    amplitude = _number(amplitude, "amplitude", lower=0.0, inclusive=False)
    platform = _core.Platform() if platform is None else platform.copy()
    washout = default_washout(platform) if washout is None else check_washout(washout)
    controller = default_controller(platform) if controller is None else controller
    step, fit_start, _, n = point_samples(
        omega, dt, settle_periods, settle_time, fit_periods, _control_period(washout)
    )
    period = 2 * np.pi / omega
    t = np.arange(n) * step
    g = platform.gravity
    # The aircraft's input: trim plus a sine in one channel.
    x = amplitude * np.sin(omega * t)
    f = np.tile([0.0, 0.0, g], (n, 1))
    w = np.zeros((n, 3))
    if test.rotational_input:
        w[:, test.input_channel - 3] = x
    else:
        f[:, test.input_channel] += x
    motion = AircraftMotion(t, f, w, source={"omct": test.name, "omega_rad_s": omega})
    r = cue(
        motion,
        washout=washout,
        platform=platform,
        controller=controller,
        dt=step,
        head=head,
        torque_limit=torque_limit,
        ranges=ranges,
    )
    nan = float("nan")
    point = dict(
        test=test.name, omega=float(omega), amplitude=amplitude, dt=step, duration=float(t[-1])
    )
    if r.status != "ok":
        return OmctPoint(
            status=r.status,
            gain=nan,
            phase=nan,
            command_gain=nan,
            command_phase=nan,
            residual=nan,
            fit_start=fit_start,
            message=r.message,
            **point,
        )
    # The fit window: whole periods ending at the last sample.
    k0 = round((t[-1] - fit_periods * period) / step)
    win = slice(k0, None)
    tw = r.t[win]
    xin, _ = fit_sinusoid(tw, x[win], omega)
    out = np.hstack([r.platform_force, r.platform_rate])[:, test.output_channel]
    cf, cw = head_motion(platform, r.u_d, r.u_d_dot, r.u_d_ddot, head)
    cmd = np.hstack([cf, cw])[:, test.output_channel]
    yout, residual = fit_sinusoid(tw, out[win], omega)
    ycmd, _ = fit_sinusoid(tw, cmd[win], omega)
    H = _phasor_ratio(test, omega, xin, yout, g)
    Hc = _phasor_ratio(test, omega, xin, ycmd, g)
    status = _linearity(test, amplitude, washout, r, win, torque_limit)
    return OmctPoint(
        status=status,
        gain=float(abs(H)),
        phase=float(np.angle(H)),
        command_gain=float(abs(Hc)),
        command_phase=float(np.angle(Hc)),
        residual=residual,
        fit_start=float(tw[0]),
        **point,
    )


def _test(test) -> OmctTest:
    if isinstance(test, OmctTest):
        return test
    for t in TESTS:
        if t.name == test:
            return t
    raise ValueError(f"unknown OMCT test {test!r}; known: {', '.join(TEST_NAMES)}")


def _control_period(washout) -> float | None:
    return washout.control_period if isinstance(washout, _core.MPCWashout) else None


def _linearity(test, amplitude, washout, r, win, torque_limit) -> str:
    """Why a followed point is not a linear response, or "ok".

    The MPC scales and clips no input; its tilt-rate band is its rate limit beyond the aircraft's
    own rate, so only a translational test (no aircraft rotation) can be tilt-rate limited.
    """
    mpc = isinstance(washout, _core.MPCWashout)
    if not mpc:
        if test.rotational_input:
            i = test.input_channel - 3
            scaled, limit = washout.rate_scale[i] * amplitude, washout.rate_limit[i]
        else:
            i = test.input_channel
            scaled, limit = washout.force_scale[i] * amplitude, washout.force_limit[i]
        if scaled > limit:
            return "input_limited"
    tilt_limited = not (mpc and test.rotational_input)
    if tilt_limited and np.abs(r.tilt_rate[win]).max() >= washout.tilt_rate_limit * (1 - 1e-6):
        return "tilt_rate_limited"
    if torque_limit is not None:
        lim = np.broadcast_to(np.asarray(torque_limit, dtype=float), (6,))
        if np.any(np.abs(r.tau[win]) >= lim * (1 - 1e-9)):
            return "saturated"
    return LINEAR_STATUS


def run_omct(
    platform=None,
    washout=None,
    controller=None,
    tests=None,
    frequencies=None,
    amplitudes=None,
    dt: float | None = None,
    settle_periods: float = SETTLE_PERIODS,
    settle_time: float = SETTLE_TIME,
    fit_periods: int = FIT_PERIODS,
    head=None,
    torque_limit=None,
) -> OmctResult:
    """The objective motion cueing test: every test at every frequency.

    Parameters
    ----------
    platform : Platform, optional
        Default the prototype.
    washout : ClassicalWashout or MPCWashout, optional
        Default the platform's :func:`~hexapilot.cueing.default_washout`.
    controller : CTC or NCT, optional
        Default :func:`~hexapilot.cueing.default_controller`.
    tests : sequence of str, optional
        Names among :data:`TEST_NAMES` (default all ten).
    frequencies : sequence of float, optional
        [rad/s]; default :data:`FREQUENCIES`.
    amplitudes : mapping, optional
        {"rotation": rad/s, "translation": m/s^2} over :data:`DEFAULT_AMPLITUDES`, or
        {test name: amplitude}.
    dt, settle_periods, settle_time, fit_periods, head, torque_limit
        As :func:`omct_point`.

    Returns
    -------
    OmctResult
        Every point with its status; a point the platform cannot follow never raises.
    """
    chosen, freqs = check_omct(tests, frequencies, dt, settle_periods, settle_time, fit_periods)
    names = tuple(t.name for t in chosen)
    amps = dict(DEFAULT_AMPLITUDES)
    amps.update(amplitudes or {})
    unknown = set(amps) - set(DEFAULT_AMPLITUDES) - set(TEST_NAMES)
    if unknown:
        raise ValueError(
            f"amplitudes: unknown key(s) {sorted(unknown)}; use 'rotation', 'translation' or a test name"
        )
    for k, a in amps.items():
        _number(a, f"amplitudes[{k!r}]", lower=0.0, inclusive=False)
    platform = _core.Platform() if platform is None else platform.copy()
    washout = default_washout(platform) if washout is None else check_washout(washout)
    controller = default_controller(platform) if controller is None else controller
    ranges = workspace_ranges(platform)
    points = []
    for test in chosen:
        a = amps.get(test.name, amps["rotation" if test.rotational_input else "translation"])
        for w in freqs:
            points.append(
                omct_point(
                    test,
                    w,
                    a,
                    platform=platform,
                    washout=washout,
                    controller=controller,
                    dt=dt,
                    settle_periods=settle_periods,
                    settle_time=settle_time,
                    fit_periods=fit_periods,
                    head=head,
                    torque_limit=torque_limit,
                    ranges=ranges,
                )
            )
    settings = {
        "platform": platform.preset_name,
        "washout_kind": washout_kind(washout),
        "washout": washout_settings(washout),
        "controller": controller.kind,
        "amplitudes": {t.name: p.amplitude for t, p in zip(chosen, points[:: len(freqs)])},
        "settle_periods": settle_periods,
        "settle_time_s": settle_time,
        "fit_periods": fit_periods,
        "head": None if head is None else list(map(float, head)),
        "torque_limit": None if torque_limit is None else np.atleast_1d(torque_limit).tolist(),
    }
    return OmctResult(points=points, tests=names, frequencies=freqs, settings=settings)
