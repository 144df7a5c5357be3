"""The pilot in the loop (Eqs. 44-45) and the delay margin, through the Python API.

H_e(s) = exp(-T s) / (t_lag s + 1) between the real error e = u_d - u and the error the
controller sees (res.e_pilot, res.e_pilot_dot). The discretisation is that of pilot.hpp and
docs/pilot.md; every expected value here is computed independently (scipy's exact
first-order-hold response, closed forms, the characteristic equation).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import optimize, signal

import hexapilot as hp

H = 1e-3  # dt of every run here


@pytest.fixture(scope="module")
def p():
    return hp.Platform()


def ctc(model, kv, kp):
    return hp.CTC(model, [kv] * 6, [kp] * 6)


# A gentle loop (kv = 10, kp = 25: critically damped at 5 rad/s) whose delay margin (129 ms)
# survives the pilots used below; path 1 from rest at home gives a real, smooth error.
GENTLE = (10.0, 25.0)


def run(p, pilot, hold, t_span=1.0, traj="path1", gains=GENTLE, **kw):
    return hp.simulate(
        p, ctc(p, *gains), hp.trajectory(traj), t_span=t_span, dt=H, pilot=pilot, hold=hold, **kw
    )


# --------------------------------------------------------------------------------------------
# 3. The pilot block's discretisation.
# --------------------------------------------------------------------------------------------


def test_the_pilot_crosses_the_binding_in_seconds(p):
    """The pilot block's identities (T = 0, t_lag = 0 is exactly no pilot; a pure delay shifts
    the seen error by exactly D samples, e(0) held before it) are proven on the core
    (tests/cpp/test_loop.cpp). Through the binding: the delay is in seconds (the same 50 ms is
    50 samples at 1 ms and 25 at 2 ms), e_pilot and e_pilot_dot are (n+1, 6) series and, with
    no pilot, the real error itself; Pilot() is docs/mechanism.md's default pilot."""
    for dt, D in ((1e-3, 50), (2e-3, 25)):
        res = hp.simulate(
            p, ctc(p, *GENTLE), hp.trajectory("path1"), t_span=0.5, dt=dt, pilot=hp.Pilot(0.05, 0.0)
        )
        assert res.ok, res.message
        assert res.e_pilot.shape == res.e_pilot_dot.shape == res.e.shape == (res.t.size, 6)
        assert np.array_equal(res.e_pilot[D:], res.e[:-D]), dt
        assert np.array_equal(res.e_pilot[:D], np.repeat(res.e[:1], D, axis=0)), dt
    bare = run(p, None, True, t_span=0.5)
    assert np.array_equal(bare.e_pilot, bare.e) and np.array_equal(bare.e_pilot_dot, bare.e_dot)
    assert (hp.Pilot().delay, hp.Pilot().lag) == (0.2, 0.1)  # T and t_lag of docs/mechanism.md


def lag_response(x, t, lag, y0):
    """Exact response of y' = (x - y)/t_lag to the piecewise-linear interpolation of the
    samples x (scipy.signal.lsim interpolates linearly between samples and uses the matrix
    exponential), from y(0) = y0; one column per axis."""
    sys = signal.StateSpace([[-1.0 / lag]], [[1.0 / lag]], [[1.0]], [[0.0]])
    return np.column_stack([signal.lsim(sys, x[:, j], t, X0=[y0[j]])[1] for j in range(x.shape[1])])


@pytest.mark.parametrize("hold", [True, False])
def test_pure_lag_is_the_exact_first_order_response(p, hold):
    """T = 0, t_lag = 50 ms: e_pilot is the exact first-order response to the linear
    interpolation of the sampled real error, starting at e(0) (its input's past value);
    e_pilot_dot is the same lag applied to e_dot, starting at 0. Independent reference:
    scipy's lsim. Agreement to 1e-8 of the signal's size (both are exact up to round-off)."""
    lag = 0.05
    res = run(p, hp.Pilot(delay=0.0, lag=lag), hold)
    assert res.ok, res.message
    y = lag_response(res.e, res.t, lag, res.e[0])
    assert np.abs(y - res.e_pilot).max() <= 1e-8 * np.abs(res.e_pilot).max()
    yd = lag_response(res.e_dot, res.t, lag, np.zeros(6))
    assert np.abs(yd - res.e_pilot_dot).max() <= 1e-8 * np.abs(res.e_pilot_dot).max()
    # A real lag: the seen error differs from the real one by a lot more than that.
    assert np.abs(res.e_pilot - res.e).max() > 0.1 * np.abs(res.e).max()


def lag_after_delay(x, t, D, lag, y0):
    """The exact H_e output for a signal x sampled on t whose delayed copy is the constant
    y0 before t = T = t[D] (so the lag, started at y0, stays there) and x(t - T) after:
    the lag's exact response, from y0 at T, to the linear interpolation of x[0], x[1], ...
    A jump of the delayed signal at T (x[0] != y0) is a jump at T, not a ramp over
    [T - h, T]."""
    out = np.repeat(np.asarray(y0, float)[None, :], t.size, axis=0)
    out[D:] = lag_response(x[: t.size - D], t[: t.size - D], lag, y0)
    return out


@pytest.mark.parametrize("hold", [True, False])
def test_delay_then_lag_is_the_exact_response_to_the_delayed_error(p, hold):
    """T = 30 dt then t_lag = 20 ms, path 1 from rest at home (e(0) = 0, e_dot(0) = 0.1 pi
    on z). Exact H_e with pilot.hpp's own conventions: the delayed error is e(0) before
    t = T and e(t - T) after; the delayed derivative is 0 before T ("so the delayed
    derivative is 0 there") and e_dot(t - T) after, so it JUMPS at T (a sample) from 0 to
    e_dot(0). Both channels must be the lag's exact response to those signals (linear
    between samples), to 1e-8 of their size. The error channel only has a kink at T,
    which linear interpolation between samples represents exactly."""
    D, lag = 30, 0.02
    res = run(p, hp.Pilot(delay=D * H, lag=lag), hold)
    assert np.abs(res.e_dot[0]).max() > 0.1
    y = lag_after_delay(res.e, res.t, D, lag, res.e[0])
    assert np.abs(y - res.e_pilot).max() <= 1e-8 * np.abs(res.e_pilot).max()
    # The seen error is exactly e(0) up to and including sample D, so its derivative is 0 there.
    assert np.all(res.e_pilot[: D + 1] == res.e[0])
    assert np.all(res.e_pilot_dot[: D + 1] == 0.0), (
        f"e_pilot is constant up to t = T, but e_pilot_dot[D] = {res.e_pilot_dot[D].tolist()}"
    )
    yd = lag_after_delay(res.e_dot, res.t, D, lag, np.zeros(6))
    gap = np.abs(yd - res.e_pilot_dot).max()
    assert gap <= 1e-8 * np.abs(res.e_pilot_dot).max(), (
        f"derivative channel off by {gap:.3g} (max {np.abs(res.e_pilot_dot).max():.3g}): the "
        "delayed derivative is ramped from 0 to e_dot(0) over [T - h, T] instead of jumping at T"
    )


def test_loop_with_a_delayed_pilot_converges_at_second_order(p):
    """hold=False with a pilot: the lag is exact for inputs linear between samples, and the
    delayed error is interpolated linearly between its samples at the RK4 stages, so the
    loop's global error is O(h^2): halving dt divides it by ~4. Checked from a start with a
    position error only (e_dot(0) = 0) and from one with a velocity error, where the
    delayed derivative jumps at t = T; T is a sample, so the jump is no reason to lose an
    order. Ratios over dt = 4, 2, 1 ms against dt = 0.125 ms must exceed 3."""
    traj = hp.trajectory("path1")
    c = ctc(p, *GENTLE)
    u0, v0, _ = traj.evaluate(0.0)
    pil = hp.Pilot(delay=0.016, lag=0.02)
    T = 0.5
    ratios = {}
    for name, dz, dvz in (("position error", 0.002, 0.0), ("velocity error", 0.0, 0.05)):
        start = (u0 + np.array([0, 0, dz, 0, 0, 0]), v0 + np.array([0, 0, dvz, 0, 0, 0]))
        ref = hp.simulate(p, c, traj, t_span=T, dt=1.25e-4, hold=False, pilot=pil, start=start)
        errs = []
        for dt in (4e-3, 2e-3, 1e-3):
            r = hp.simulate(p, c, traj, t_span=T, dt=dt, hold=False, pilot=pil, start=start)
            errs.append(np.abs(np.r_[r.u[-1] - ref.u[-1], r.u_dot[-1] - ref.u_dot[-1]]).max())
        ratios[name] = np.array(errs[:-1]) / np.array(errs[1:])
    print("convergence ratios", ratios)
    for name, r in ratios.items():
        assert np.all(r > 3), (name, r)


@pytest.mark.parametrize("hold", [True, False])
def test_derivative_channel_is_the_derivative_of_the_seen_error(p, hold):
    """The lag's output y obeys y' = (x - y)/t_lag exactly, x its (delayed) input, so at the
    samples the true derivative of what the controller sees is (x_k - y_k)/t_lag. The
    derivative channel filters e_dot instead of differentiating, so it differs only by the
    discretisation: its input is the linear interpolation of the sampled e_dot, where y' is
    driven by the piecewise-constant slopes (e_{k+1} - e_k)/h; the lag (a positive filter
    of unit gain) of the difference d(t) is the discrepancy. On step k, d is linear:
    - its mean is the trapezoid error (h/12) (e''(t_{k+1}-) - e''(t_k+)), passed at most at
      its largest: (h/12) max_k |within-step change of e''|;
    - its zero-mean part, slope (e_dot_{k+1} - e_dot_k)/h ~ e'', leaves h^2/(12 t_lag) e''
      at the end of each step through the lag's exponential weight, which accumulates to
      at most (h^2 / (12 t_lag)) max|e''|.
    Bound: the sum of the two (checked to 1.2x, plus 1e-9 relative). With hold=True e''
    drifts within each step under the held torque (by h G, G ~ 30 m/s^3 on path 1, see
    test_loop) and jumps back at the sample, so the first term does not telescope. The
    within-step change comes from the series: the right limit at t_k is the recorded u''
    (torque of sample k), the left limit at t_{k+1} is forward_dynamics at sample k+1 under
    the torque of sample k (hold=True) or the recorded u''[k+1] (hold=False).
    Cases: t_lag = 50 ms with no delay (from rest at home), and with a 40-step delay from a
    start with a position error only, so that the delayed derivative has no jump at T (the
    jump is the subject of test_delay_then_lag_is_the_exact_response_to_the_delayed_error).
    Central differences of e_pilot agree with e_pilot_dot to that bound plus 1e-3 relative
    (the differencing error h^2/6 |y'''|)."""
    lag = 0.05
    traj = hp.trajectory("path1")
    u0, v0, _ = traj.evaluate(0.0)
    for D, start in ((0, None), (40, (u0 + np.array([0, 0, 0.003, 0, 0, 0]), v0))):
        res = run(p, hp.Pilot(delay=D * H, lag=lag), hold, start=start)
        assert res.ok, res.message
        y, yd = res.e_pilot, res.e_pilot_dot
        x = res.e if D == 0 else np.vstack([np.repeat(res.e[:1], D, axis=0), res.e[:-D]])
        exact = (x - y) / lag
        scale = np.abs(yd).max()
        assert scale > 1e-3
        if hold:
            left = np.array(
                [
                    p.forward_dynamics(res.u[k + 1], res.u_dot[k + 1], res.tau[k])
                    for k in range(res.t.size - 1)
                ]
            )
        else:
            left = res.u_ddot[1:]
        within = (res.u_d_ddot[1:] - left) - (res.u_d_ddot[:-1] - res.u_ddot[:-1])
        e2 = np.abs(res.u_d_ddot - res.u_ddot).max()
        bound = 1.2 * (H / 12 * np.abs(within).max() + H * H / (12 * lag) * e2) + 1e-9 * scale
        assert np.abs(exact - yd).max() <= bound
        fd = (y[2:] - y[:-2]) / (2 * H)
        assert np.abs(fd - yd[1:-1]).max() <= bound + 1e-3 * scale


def test_delay_not_a_multiple_of_dt_is_refused(p):
    """A delay that is not a whole number of steps is refused (not interpolated), by both
    entry points, with a message naming the delay and the step."""
    traj = hp.trajectory("path1")
    c = ctc(p, *GENTLE)
    pil = hp.Pilot(delay=0.0015, lag=0.1)
    with pytest.raises(ValueError, match=r"delay 0\.0015.*dt = 0\.001"):
        hp.simulate(p, c, traj, t_span=0.1, dt=1e-3, pilot=pil)
    with pytest.raises(ValueError, match=r"delay 0\.0015"):
        hp.simulate_batch(p, p, "ctc", traj, c.genes[None], t_span=0.1, dt=1e-3, pilot=pil)
    # The same delay is fine with a step that divides it.
    assert hp.simulate(p, c, traj, t_span=0.1, dt=5e-4, pilot=pil).ok


def test_pilot_parameters_are_validated():
    for kw in ({"delay": -0.1}, {"lag": -0.01}, {"delay": math.nan}, {"lag": math.inf}):
        with pytest.raises(ValueError, match="delay" if "delay" in kw else "lag"):
            hp.Pilot(**kw)
    pil = hp.Pilot()
    assert (pil.delay, pil.lag) == (0.2, 0.1)  # docs/mechanism.md defaults


# --------------------------------------------------------------------------------------------
# 9. The delay margin.
# --------------------------------------------------------------------------------------------


def open_loop(w, kp, kv, T, lag):
    """L(j w) of e'' + H_e (kv e' + kp e) = 0: exp(-j w T) (kv j w + kp) / ((j w)^2 (lag j w + 1))."""
    s = 1j * w
    return np.exp(-s * T) * (kv * s + kp) / (s * s * (lag * s + 1))


def independent_margin(kp, kv, T, lag):
    """Crossover by root-finding on |L(j w)| = 1 (brentq on the magnitude, not the cubic the
    code uses); phase margin = 180 deg + phase of L(j w_c) = angle of -L_rational(j w_c)
    minus T w_c, where the rational part's phase atan(kv w/kp) - pi - atan(lag w) lies in
    (-3 pi/2, -pi/2), so the angle of its negative is in (-pi/2, pi/2) and np.angle needs
    no unwrapping; margin = PM / w_c."""

    def f(w):
        return abs(open_loop(w, kp, kv, 0.0, lag)) - 1.0

    wc = optimize.brentq(f, 1e-6, 1e6, xtol=1e-14, rtol=1e-14)
    pm = np.angle(-open_loop(wc, kp, kv, 0.0, lag)) - T * wc
    return wc, pm, pm / wc


def test_delay_margin_delay_only_is_22_ms(p):
    """kv = 60, kp = 900 with a pure delay: |L| = 1 at w^4 = kv^2 w^2 + kp^2, w_c = 61.75
    rad/s, PM = atan(kv w_c / kp) = 76.3 deg, margin 21.6 ms (docs/mechanism.md: about 22 ms).
    Compared with the independent computation, and: at T = margin, s = j w_c is a root of
    the characteristic equation s^2 + exp(-s T)(kv s + kp) = 0."""
    kv, kp = 60.0, 900.0
    x = (kv**2 + math.sqrt(kv**4 + 4 * kp**2)) / 2  # closed form, x = w_c^2
    for pilot in (None, hp.Pilot(delay=0.0, lag=0.0)):
        dm = hp.delay_margin(kp, kv, pilot)
        wc, pm, margin = independent_margin(kp, kv, 0.0, 0.0)
        np.testing.assert_allclose(dm.crossover, math.sqrt(x), rtol=1e-12)
        np.testing.assert_allclose(dm.crossover, wc, rtol=1e-10)
        np.testing.assert_allclose(dm.phase_margin, pm, rtol=1e-10)
        np.testing.assert_allclose(dm.delay_margin, margin, rtol=1e-10)
        assert 0.021 < dm.worst < 0.022 and dm.stable.all()
        s = 1j * dm.crossover[0]
        T = dm.delay_margin[0]
        assert abs(s * s + np.exp(-s * T) * (kv * s + kp)) < 1e-8 * abs(s * s)


@pytest.mark.parametrize("T,lag", [(0.05, 0.02), (0.2, 0.1), (0.1, 0.0), (0.0, 0.1)])
def test_delay_margin_with_a_pilot_matches_independent_computation(T, lag):
    """Per axis (different gains on each), against the independent crossover and phase;
    T + margin puts the root of s^2 (lag s + 1) + exp(-s T')(kv s + kp) exactly at j w_c."""
    kv = np.array([10.0, 2.0, 60.0, 5.0, 1.0, 30.0])
    kp = np.array([25.0, 1.0, 900.0, 4.0, 0.3, 200.0])
    dm = hp.delay_margin(kp, kv, hp.Pilot(delay=T, lag=lag))
    for i in range(6):
        wc, pm, margin = independent_margin(kp[i], kv[i], T, lag)
        assert dm.crossover[i] == pytest.approx(wc, rel=1e-9)
        assert dm.phase_margin[i] == pytest.approx(pm, rel=1e-9, abs=1e-12)
        assert dm.delay_margin[i] == pytest.approx(margin, rel=1e-9, abs=1e-12)
        assert bool(dm.stable[i]) == (pm > 0)
        s, Tt = 1j * wc, T + dm.delay_margin[i]
        assert abs(s * s * (lag * s + 1) + np.exp(-s * Tt) * (kv[i] * s + kp[i])) < 1e-8 * abs(
            s * s
        )
    np.testing.assert_allclose(dm.max_total_delay, T + dm.delay_margin)
    assert dm.worst == dm.delay_margin.min()


def test_lag_only_stability_is_routh(p):
    """T = 0: the characteristic polynomial is t_lag s^3 + s^2 + kv s + kp, stable (Routh)
    iff kv > t_lag kp. Both sides, 10% from the boundary, against delay_margin's verdict and
    numpy's roots; and the paper-scale gains kv = 60, kp = 900 fail at t_lag = 0.1 s
    (60 < 90), as docs/mechanism.md warns."""
    lag = 0.1
    for kp in (25.0, 900.0, 5.0):
        for factor, stable in ((1.1, True), (0.9, False)):
            kv = factor * lag * kp
            roots = np.roots([lag, 1.0, kv, kp])
            assert (roots.real.max() < 0) == stable
            dm = hp.delay_margin(kp, kv, hp.Pilot(delay=0.0, lag=lag))
            assert dm.stable.all() == stable and (dm.delay_margin > 0).all() == stable
    assert not hp.delay_margin(900.0, 60.0, hp.Pilot(delay=0.0, lag=0.1)).stable.any()
    assert np.roots([0.1, 1.0, 60.0, 900.0]).real.max() > 0


def rightmost_root(kp, kv, T, lag, s0):
    """Newton on s^2 (lag s + 1) + exp(-s T) (kv s + kp) = 0 from s0."""
    s = complex(s0)
    for _ in range(100):
        f = s * s * (lag * s + 1) + np.exp(-s * T) * (kv * s + kp)
        df = 2 * s * (lag * s + 1) + lag * s * s + np.exp(-s * T) * (kv - T * (kv * s + kp))
        s -= f / df
    return s


@pytest.mark.parametrize("hold", [True, False])
def test_delay_margin_in_the_time_domain(p, hold):
    """Plant == model: CTC makes each axis e'' = -H_e (kv e' + kp e) exactly (the
    feedforward u_d'' is not delayed), so the error is the free response of the delayed
    loop. kv = 10, kp = 25 with a pilot lag of 20 ms tolerate a total delay of about 112 ms
    (62 ms = 62 dt beyond T = 50 ms: far more than the half-step the sampling adds). A 2 mm
    step error with a total delay 10% below that decays; 10% above, it grows. The
    envelope's exponential rate (fit to the peaks after 1.5 s) matches the real part of the
    rightmost root of the characteristic equation (Newton from j w_c) within 10%."""
    kv, kp = GENTLE
    lag = 0.02
    dm = hp.delay_margin(kp, kv, hp.Pilot(delay=0.05, lag=lag))
    T_max = float(dm.max_total_delay[0])
    assert dm.delay_margin[0] > 40 * H
    traj = "step"
    for factor, grows in ((0.9, False), (1.1, True)):
        T = round(factor * T_max / H) * H
        res = hp.simulate(
            p,
            ctc(p, kv, kp),
            hp.trajectory(traj, amplitude=0.002),
            t_span=4.0,
            dt=H,
            pilot=hp.Pilot(delay=T, lag=lag),
            hold=hold,
        )
        assert res.ok, res.message
        ez = np.abs(res.e[:, 2])
        first, last = ez[res.t < 1.0].max(), ez[res.t >= 3.0].max()
        if grows:
            assert last > 2 * first
        else:
            assert last < 0.2 * first
        s = rightmost_root(kp, kv, T, lag, 1j * dm.crossover[0])
        peaks, _ = signal.find_peaks(ez)
        k = res.t[peaks] > 1.5
        rate = np.polyfit(res.t[peaks][k], np.log(ez[peaks][k]), 1)[0]
        assert (rate > 0) == grows and (s.real > 0) == grows
        assert rate == pytest.approx(s.real, rel=0.1), (T, rate, s)


def test_paper_scale_gains_do_not_survive_the_default_pilot(p):
    """docs/mechanism.md's warning, in numbers and in a run: kv = 60, kp = 900 with T = 0.2 s,
    t_lag = 0.1 s have a negative margin (the loop is unstable even without the delay,
    60 < 0.1 * 900), and the closed loop blows up (the run fails) within a few seconds."""
    c = ctc(p, 60.0, 900.0)
    dm = hp.delay_margin(c, pilot=hp.Pilot())
    assert not dm.stable.any() and dm.worst < 0
    res = hp.simulate(p, c, hp.trajectory("path1"), t_span=4.0, pilot=hp.Pilot())
    assert not res.ok and res.status in ("error_bound", "workspace", "diverged", "singular")


def test_delay_margin_of_an_nct_uses_its_small_error_gains(p):
    """For NCT the gains that govern small errors are k_p delta1^(alpha1-1) and
    k_v delta2^(alpha2-1) (Eqs. 30-31 below the thresholds)."""
    c = hp.NCT(p, [10.0] * 6, [25.0] * 6, 0.8, 1.3, 0.01, 0.2)
    pil = hp.Pilot(delay=0.05, lag=0.02)
    a = hp.delay_margin(c, pilot=pil)
    b = hp.delay_margin(25.0 * 0.01 ** (0.8 - 1), 10.0 * 0.2 ** (1.3 - 1), pil)
    np.testing.assert_allclose(a.delay_margin, b.delay_margin, rtol=1e-14)
    with pytest.raises(ValueError):
        hp.delay_margin(c, 10.0, pil)
    with pytest.raises(ValueError, match="kp"):
        hp.delay_margin(-1.0, 10.0, pil)
