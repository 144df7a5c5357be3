"""The cueing chain without JSBSim: frames, vestibular models and washout channels against
scipy.signal, head motion against finite differences, CSV input, and a run that fails."""

import numpy as np
import pytest
from scipy import signal
from scipy.spatial.transform import Rotation

import hexapilot as hp
from hexapilot import _core
from hexapilot import cueing as cu
from hexapilot.cueing import perception as pc

G = 9.81


# Frames ------------------------------------------------------------------------------------
def test_body_to_pilot_round_trips_and_puts_trim_on_plus_z():
    rng = np.random.default_rng(1)
    v = rng.normal(size=(50, 3))
    np.testing.assert_array_equal(cu.body_to_pilot(cu.body_to_pilot(v)), v)
    np.testing.assert_allclose(cu.body_to_pilot([0.2, 0.0, -G]), [0.2, 0.0, G])
    # A proper rotation (it maps angular velocities like forces): x right-handed cross products.
    a, b = v[:25], v[25:]
    np.testing.assert_allclose(
        cu.body_to_pilot(np.cross(a, b)),
        np.cross(cu.body_to_pilot(a), cu.body_to_pilot(b)),
    )
    # A right-wing-down roll rate (body p > 0) is about the pilot's +x too; nose-up (q > 0) is -y.
    np.testing.assert_allclose(cu.body_to_pilot([0.1, 0.2, 0.3]), [0.1, -0.2, -0.3])
    with pytest.raises(ValueError, match="shape"):
        cu.body_to_pilot([1.0, 2.0])


# Vestibular models: transfer functions, static gains and corners ---------------------------
def _direct_otolith(w):
    o = pc.OTOLITH
    s = 1j * w
    return o["K"] * (1 + o["tau_a"] * s) / ((1 + o["tau_L"] * s) * (1 + o["tau_S"] * s))


def _direct_canal(w, axis):
    T_L, T_S, T_a = pc.CANAL["T_L"][axis], pc.CANAL["T_S"], pc.CANAL["T_a"]
    s = 1j * w
    return T_L * T_a * s**2 / ((1 + T_L * s) * (1 + T_S * s) * (1 + T_a * s))


def test_otolith_transfer_function_gain_and_corners():
    num, den = pc.otolith_transfer_function()
    o = pc.OTOLITH
    assert np.polyval(num, 0) / np.polyval(den, 0) == pytest.approx(o["K"], rel=1e-12)
    np.testing.assert_allclose(
        np.sort(np.roots(den)), np.sort([-1 / o["tau_L"], -1 / o["tau_S"]]), rtol=1e-12
    )
    np.testing.assert_allclose(np.roots(num), [-1 / o["tau_a"]], rtol=1e-12)
    w = np.array([1e-3, 1 / o["tau_a"], 1 / o["tau_L"], 1 / o["tau_S"], 10.0])
    _, h = signal.freqs(num, den, worN=w)
    np.testing.assert_allclose(h, _direct_otolith(w), rtol=1e-12)
    assert pc.THRESHOLDS.shape == (6,)


def test_vestibular_constants_are_the_literature_values():
    # The published numbers (vestibular.hpp's sources), typed here from the sources, not the code.
    assert pc.OTOLITH == {"K": 0.4, "tau_a": 13.2, "tau_L": 5.33, "tau_S": 0.66}
    assert pc.CANAL == {"T_L": (6.1, 5.3, 10.2), "T_S": 0.1, "T_a": 30.0}
    # Benson, Spencer and Stott 1986 (translation); Benson, Hutt and Brown 1989 (rotation).
    np.testing.assert_allclose(
        pc.THRESHOLDS, [0.063, 0.057, 0.154, *np.radians([2.04, 2.07, 1.5])], rtol=1e-15
    )
    assert pc.CHANNELS == ("x", "y", "z", "roll", "pitch", "yaw")


def _state_space_response(model, w):
    A, B, C, D = model
    return np.array([(C @ np.linalg.solve(1j * wi * np.eye(len(A)) - A, B))[0, 0] + D for wi in w])


def test_vestibular_state_space_models_equal_the_transfer_functions():
    # The core's realisations (used by the MPC's prediction) against the closed-form H(j w).
    w = np.logspace(-3, 2, 41)
    np.testing.assert_allclose(
        _state_space_response(_core.otolith_state_space(), w), _direct_otolith(w), rtol=1e-10
    )
    for axis in range(3):
        np.testing.assert_allclose(
            _state_space_response(_core.canal_state_space(axis), w),
            _direct_canal(w, axis),
            rtol=1e-9,
            atol=1e-14,
        )
    with pytest.raises(ValueError, match="axis"):
        _core.canal_state_space(3)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_canal_transfer_function_gain_and_corners(axis):
    num, den = pc.canal_transfer_function(axis)
    T_L = pc.CANAL["T_L"][axis]
    assert np.polyval(num, 0) == 0.0  # no response to a constant rate
    np.testing.assert_allclose(
        np.sort(np.roots(den)),
        np.sort([-1 / T_L, -1 / pc.CANAL["T_S"], -1 / pc.CANAL["T_a"]]),
        rtol=1e-10,
    )
    w = np.array([1e-3, 1 / pc.CANAL["T_a"], 1 / T_L, 1.0, 1 / pc.CANAL["T_S"], 100.0])
    _, h = signal.freqs(num, den, worN=w)
    np.testing.assert_allclose(h, _direct_canal(w, axis), rtol=1e-12)
    assert abs(h[3]) == pytest.approx(1.0, abs=0.1)  # the pass band between 1/T_L and 1/T_S


def test_perceive_step_and_frequency_response_match_scipy():
    dt = 0.01
    t = np.arange(0, 60, dt)
    step = (t > 0).astype(float)
    x = np.column_stack([step, 0 * t, 0 * t])
    pf, pw = cu.perceive(t, x, x)
    # The step response (lsim of the sampled step: the input ramps over the first step, as the
    # bilinear transform assumes).
    _, y_oto, _ = signal.lsim(pc.otolith_transfer_function(), step, t)
    _, y_scc, _ = signal.lsim(pc.canal_transfer_function(0), step, t)
    assert y_oto[-1] == pytest.approx(pc.OTOLITH["K"], rel=1e-3)  # static gain
    np.testing.assert_allclose(pf[1:, 0], y_oto[1:], atol=5e-3 * pc.OTOLITH["K"])
    np.testing.assert_allclose(pw[1:, 0], y_scc[1:], atol=5e-3)
    # Sinusoids at 0.3 and 2 rad/s: gain and phase of the last periods against freqs.
    for w in (0.3, 2.0):
        t2 = np.arange(0, 200, dt)
        s = np.sin(w * t2)
        x = np.column_stack([s, s, s])
        pf, pw = cu.perceive(t2, x, x)
        late = t2 > 120
        basis = np.column_stack([np.sin(w * t2[late]), np.cos(w * t2[late])])
        for y, (num, den) in (
            (pf[:, 2], pc.otolith_transfer_function()),
            (pw[:, 2], pc.canal_transfer_function(2)),
        ):
            a, b = np.linalg.lstsq(basis, y[late], rcond=None)[0]
            h = signal.freqs(num, den, worN=[w])[1][0]
            assert complex(a, b) == pytest.approx(h, abs=2e-3 * abs(h) + 1e-4)
    # Steady state from the first sample: trim stays at K g.
    t3 = np.arange(0, 5, dt)
    f = np.tile([0.0, 0.0, G], (t3.size, 1))
    pf, pw = cu.perceive(t3, f, 0 * f)
    np.testing.assert_allclose(pf[:, 2], pc.OTOLITH["K"] * G, rtol=1e-12)
    with pytest.raises(ValueError, match="evenly"):
        cu.perceive(np.r_[0.0, 0.1, 0.3], f[:3], f[:3])


# Head motion --------------------------------------------------------------------------------
def test_static_tilt_gives_g_sin_tilt():
    p = hp.Platform()
    u = np.tile(np.asarray(p.home_pose, float), (2, 1))
    u[0, 3] = 0.1  # pitch theta (nose down)
    u[1, 4] = -0.07  # roll phi
    f, w = cu.head_motion(p, u, 0 * u, 0 * u, head=[0.1, -0.2, 0.5])
    np.testing.assert_allclose(f[0], [-G * np.sin(0.1), 0, G * np.cos(0.1)], atol=1e-12)
    np.testing.assert_allclose(f[1], [0, G * np.sin(-0.07), G * np.cos(0.07)], atol=1e-12)
    np.testing.assert_allclose(w, 0, atol=1e-15)


def test_head_motion_matches_finite_differences():
    p = hp.Platform()
    head = np.array([0.05, -0.03, 0.4])
    h = 1e-4
    t = np.arange(0, 2, h)

    def pose(t):
        return np.column_stack(
            [
                0.02 * np.sin(1.3 * t),
                0.01 * np.cos(2.1 * t),
                0.35 + 0.015 * np.sin(0.7 * t),
                0.1 * np.sin(1.1 * t),
                0.08 * np.cos(1.7 * t),
                0.2 * np.sin(0.9 * t),
            ]
        )

    u = pose(t)
    ud = np.gradient(u, h, axis=0)
    udd = np.gradient(ud, h, axis=0)
    f, w = cu.head_motion(p, u, ud, udd, head)
    # Independent: R = Ry Rx Rz from scipy (intrinsic Y-X-Z), head position differentiated twice.
    R = Rotation.from_euler("YXZ", u[:, 3:6]).as_matrix()
    ph = u[:, :3] + R @ head
    a = np.gradient(np.gradient(ph, h, axis=0), h, axis=0)
    f_ref = np.einsum("nji,nj->ni", R, a + [0, 0, G])
    Rd = np.gradient(R, h, axis=0)
    W = np.einsum("nji,njk->nik", R, Rd)  # R^T R_dot = [omega_body]x
    w_ref = np.column_stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]])
    k = slice(10, -10)
    np.testing.assert_allclose(f[k], f_ref[k], atol=1e-5)
    np.testing.assert_allclose(w[k], w_ref[k], atol=1e-6)


# Aircraft motion and its CSV ----------------------------------------------------------------
def _motion(n=200, dt=0.01):
    t = np.arange(n) * dt
    f = np.column_stack([0.3 * np.sin(t), 0.1 * np.cos(2 * t), G + 0.5 * np.sin(3 * t)])
    w = np.column_stack([0.05 * np.sin(t), -0.02 * t, 0.01 * np.cos(t)])
    return cu.AircraftMotion(t, f, w, attitude=np.zeros((n, 3)), source={"made": "test"})


def test_csv_round_trips(tmp_path):
    m = _motion()
    m2 = cu.AircraftMotion.from_csv(m.to_csv(tmp_path / "m.csv"))
    for k in ("t", "specific_force", "angular_velocity", "attitude"):
        np.testing.assert_allclose(getattr(m2, k), getattr(m, k), rtol=1e-8, atol=1e-12)


HEADER = "t_s,fx_m_s2,fy_m_s2,fz_m_s2,p_rad_s,q_rad_s,r_rad_s"


@pytest.mark.parametrize(
    "rows,match",
    [
        (
            ["0,0,0,9.8,0,0,0", "0.1,0,0,9.8,0,0,0", "0.1,0,0,9.8,0,0,0"],
            "duplicate time at sample 2",
        ),
        (
            ["0,0,0,9.8,0,0,0", "0.2,0,0,9.8,0,0,0", "0.1,0,0,9.8,0,0,0"],
            "unsorted time at sample 2",
        ),
        (
            [
                "0,0,0,9.8,0,0,0",
                "0.1,0,0,9.8,0,0,0",
                "0.2,0,0,9.8,0,0,0",
                "0.9,0,0,9.8,0,0,0",
            ],
            "gap of 0.7 s after t = 0.2",
        ),
        (
            ["0,0,0,9.8,0,0,0", "0.1,0,nan,9.8,0,0,0", "0.2,0,0,9.8,0,0,0"],
            "column fy_m_s2 is not finite .* row 2",
        ),
        (["0,0,0,9.8,0,0,0", "0.1,0,x,9.8,0,0,0"], "not a number"),
        (["0,0,0,9.8,0,0,0", "0.1,0,0,9.8,0,0"], "data row 2 has 6 values"),
    ],
)
def test_bad_csv_is_refused(tmp_path, rows, match):
    path = tmp_path / "bad.csv"
    path.write_text("\n".join([HEADER, *rows]) + "\n")
    with pytest.raises(ValueError, match=match):
        cu.AircraftMotion.from_csv(path)


def test_csv_missing_column_is_named(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("t_s,fx_m_s2,fz_m_s2,p_rad_s,q_rad_s,r_rad_s\n0,0,9.8,0,0,0\n0.1,0,9.8,0,0,0\n")
    with pytest.raises(ValueError, match=r"missing column.*fy_m_s2"):
        cu.AircraftMotion.from_csv(path)
    with pytest.raises(ValueError, match="specific_force must have shape"):
        cu.AircraftMotion([0, 1], np.zeros((3, 3)), np.zeros((2, 3)))


# The washout through Python ---------------------------------------------------------------
def test_washout_parameters_are_validated_by_name():
    with pytest.raises(ValueError, match="hp_frequency_y must be > 0"):
        cu.ClassicalWashout(hp_frequency=[1.0, -2.0, 1.0])
    with pytest.raises(ValueError, match="tilt_damping must be > 0"):
        cu.ClassicalWashout(tilt_damping=0.0)
    with pytest.raises(ValueError, match="rate_limit_yaw must be > 0"):
        cu.ClassicalWashout(rate_limit=[0.1, 0.1, -0.1])
    with pytest.raises(TypeError, match="unknown parameter 'hp_freq'"):
        cu.ClassicalWashout(hp_freq=1.0)
    w = cu.ClassicalWashout(tilt_rate_limit=0.03)
    with pytest.raises(ValueError, match="tilt_limit"):
        w.tilt_limit = -0.1
    assert w.tilt_limit > 0  # unchanged
    v = w.to_vector()
    assert len(v) == len(cu.ClassicalWashout.parameter_names) == cu.ClassicalWashout.bounds.shape[0]
    assert cu.ClassicalWashout.from_vector(v).to_vector().tolist() == v.tolist()


def _run_washout(w, f, rate, dt):
    return _core._washout(w, hp.Platform().home_pose, G, dt, f, rate)


def test_translational_high_pass_against_scipy_and_back_to_neutral():
    dt = 1e-3
    t = np.arange(0, 20, dt)
    w = cu.ClassicalWashout()
    a_in = 1.5 * (t > 0.5) * (1 - np.exp(-(t - 0.5).clip(0)))  # a sustained surge of 1.5 m/s^2
    a_in = np.minimum(a_in, 1.0) + 0.3 * np.sin(2 * t) * (t > 0.5)
    f = np.column_stack([0 * t, 0 * t, G + a_in / w.force_scale[2]])
    out = _run_washout(w, f, 0 * f, dt)
    wn, ze, wb = w.hp_frequency[2], w.hp_damping[2], w.hp_break[2]
    den = np.polymul([1, 2 * ze * wn, wn**2], [1, wb])
    _, z_ref, _ = signal.lsim(([1, 0], den), a_in, t)  # p = s / den a_in
    z = out["u"][:, 2] - 0.346
    assert np.max(np.abs(z - z_ref)) < 5e-3 * np.max(np.abs(z_ref))
    _, acc_ref, _ = signal.lsim(([1, 0, 0, 0], den), a_in, t)  # a_p = s^3 / den a_in
    assert np.max(np.abs(out["u_ddot"][:, 2] - acc_ref)[10:]) < 1e-2 * np.max(np.abs(acc_ref))
    # Frequency response of the acceleration channel at 3 rad/s.
    s = 0.5 * np.sin(3 * t)
    out = _run_washout(w, np.column_stack([0 * t, 0 * t, G + s / w.force_scale[2]]), 0 * f, dt)
    late = t > 10
    basis = np.column_stack([np.sin(3 * t[late]), np.cos(3 * t[late])])
    a, b = np.linalg.lstsq(basis, out["u_ddot"][late, 2], rcond=None)[0]
    h = signal.freqs([1, 0, 0, 0], den, worN=[3.0])[1][0]
    assert complex(a, b) / 0.5 == pytest.approx(h, abs=5e-3)
    # A sustained acceleration leaves the platform back at neutral.
    out = _run_washout(w, np.column_stack([0 * t, 0 * t, G + 1.0 + 0 * t]), 0 * f, dt)
    step = _run_washout(w, np.column_stack([0 * t, 0 * t, G + (t > 0.1)]), 0 * f, dt)
    assert np.max(np.abs(step["u"][:, 2] - 0.346)) > 1e-3
    assert abs(step["u"][-1, 2] - 0.346) < 1e-5 and abs(step["u_dot"][-1, 2]) < 1e-5


def test_tilt_low_pass_and_rotational_high_pass_against_scipy():
    dt = 1e-3
    t = np.arange(0, 15, dt)
    w = cu.ClassicalWashout(tilt_rate_limit=10.0)
    fx = 1.2 * np.sin(0.8 * t) * (t > 1)
    f = np.column_stack([fx / w.force_scale[0], 0 * t, G + 0 * t])
    rate = np.column_stack([0.1 * np.sin(1.5 * t) * (t > 1), 0 * t, 0 * t])
    out = _run_washout(w, f, rate, dt)
    wl, zl = w.tilt_frequency, w.tilt_damping
    _, lp, _ = signal.lsim(([wl**2], [1, 2 * zl * wl, wl**2]), fx, t)
    np.testing.assert_allclose(out["tilt_target"][:, 0], -np.arcsin(lp / G), atol=2e-4)
    wr, zr = w.rot_frequency[0], w.rot_damping[0]
    _, phi_hp, _ = signal.lsim(([1, 0], [1, 2 * zr * wr, wr**2]), w.rate_scale[0] * rate[:, 0], t)
    np.testing.assert_allclose(out["u"][:, 4], phi_hp, atol=2e-3 * np.max(np.abs(phi_hp)))


def test_the_washout_binding_series_shapes_and_units():
    """The washout's rate limit and its nose-up tilt under a sustained surge are proven on the
    core (tests/cpp/test_washout.cpp, SustainedSurgeTiltsNoseUpWithinTheRateLimit). Through
    the binding: one row per input sample for every series, the reference a sampled
    Trajectory, angles in radians (a limit of 1 deg/s given in rad/s is the rate that holds,
    and is reached), and the tilt felt at the head as g sin(tilt)."""
    dt = 1e-3
    t = np.arange(0, 12, dt)
    limit = np.radians(1.0)
    w = cu.ClassicalWashout(tilt_rate_limit=limit)
    f = np.column_stack([3.0 * (t > 0.2), 0 * t, G + 0 * t])
    out = _run_washout(w, f, 0 * f, dt)
    assert isinstance(out["trajectory"], hp.Trajectory)
    for key, cols in (("u", 6), ("u_dot", 6), ("u_ddot", 6), ("force_scaled", 3)):
        assert out[key].shape == (t.size, cols), key
    for key in ("tilt", "tilt_rate", "tilt_target"):
        assert out[key].shape == (t.size, 2), key
    peak = np.max(np.abs(out["tilt_rate"][:, 0]))
    assert 0.99 * limit < peak <= limit * (1 + 1e-12)
    assert out["u"][-1, 3] < 0  # theta < 0 is nose up: the pilot is pressed into the seat
    p = hp.Platform()
    fp, _ = cu.head_motion(p, out["u"][-1:], 0 * out["u"][-1:], 0 * out["u"][-1:], [0, 0, 0])
    assert fp[0, 0] == pytest.approx(G * np.sin(-out["u"][-1, 3]))  # the cue felt, g sin(tilt)


# The whole chain on synthetic motion ----------------------------------------------------------
def test_cue_follows_a_gentle_manoeuvre_and_reports_metrics():
    m = _motion(n=301, dt=0.01)
    r = cu.cue(m)
    assert r.status == "ok" and r.failed_axis is None
    assert r.t.size == 3001 and r.u.shape == r.u_d.shape == (3001, 6)
    assert r.perceived_platform_force.shape == (3001, 3)
    assert np.all(r.metrics.workspace_used < 1.0)
    assert np.isfinite(r.metrics.cost)
    # The loop tracked its reference.
    assert np.max(np.abs(r.u - r.u_d)) < 1e-3


def test_cue_heave_above_the_high_pass_arrives_with_its_gain_and_phase():
    # Pure heave at 20 rad/s: the head's specific force is s_f H(j w) times the aircraft's, H the
    # translational high-pass (the loop tracks its reference closely), and so the correlation of
    # the shapes is cos(arg H).
    w0 = 20.0
    t = np.arange(0, 4, 0.002)
    f = np.column_stack([0 * t, 0 * t, G + np.sin(w0 * t)])
    r = cu.cue(cu.AircraftMotion(t, f, 0 * f))
    wo = cu.ClassicalWashout()
    wn, ze, wb = wo.hp_frequency[2], wo.hp_damping[2], wo.hp_break[2]
    h = signal.freqs([1, 0, 0, 0], np.polymul([1, 2 * ze * wn, wn**2], [1, wb]), worN=[w0])[1][0]
    late = r.t > 2.0
    basis = np.column_stack([np.sin(w0 * r.t[late]), np.cos(w0 * r.t[late])])
    a, b = np.linalg.lstsq(basis, r.platform_force[late, 2] - G, rcond=None)[0]
    assert complex(a, b) == pytest.approx(wo.force_scale[2] * h, abs=0.02)
    c = np.corrcoef(r.platform_force[late, 2], r.aircraft_force[late, 2])[0, 1]
    assert c == pytest.approx(np.cos(np.angle(h)), abs=0.03)


def test_cue_a_manoeuvre_the_platform_cannot_follow_names_the_axis():
    t = np.arange(0, 4, 0.01)
    f = np.column_stack([0 * t, 0 * t, G + 8.0 * (t > 0.5)])  # a sustained 0.8 g vertical push
    m = cu.AircraftMotion(t, f, 0 * f)
    w = cu.ClassicalWashout(force_scale=1.0, force_limit=10.0, hp_frequency=0.8, hp_break=0.2)
    r = cu.cue(m, washout=w)
    assert r.status in ("workspace", "singular")
    assert r.failed_axis == "z (heave)"
    assert "z (heave)" in r.message and r.metrics.cost == float("inf")
    assert r.t.size < 4001


@pytest.mark.parametrize(
    "func",
    [
        cu.cue,
        cu.fly,
        cu.head_motion,
        cu.perceive,
        cu.AircraftMotion,
        cu.workspace_ranges,
    ],
    ids=lambda f: f.__qualname__,
)
def test_every_cueing_argument_is_documented(func):
    import inspect
    import re

    target = func.__init__ if inspect.isclass(func) else func
    doc = inspect.getdoc(func) or ""
    params = [n for n in inspect.signature(target).parameters if n not in ("self", "cls")]
    undocumented = [n for n in params if not re.search(rf"(^|[\s,]){n}\b", doc)]
    assert not undocumented, f"{func.__qualname__}: undocumented {undocumented}"


def test_metrics_against_hand_computed_series():
    from hexapilot.cueing.metrics import cueing_metrics

    th = cu.THRESHOLDS
    t = np.arange(0, 10, 0.1)  # 100 samples, dt = 0.1 s
    pa = np.zeros((100, 6))
    ps = np.zeros((100, 6))
    pa[:, 2] = ps[:, 2] = 3.9  # trim on z: no cue
    pa[20:40, 0] = 2 * th[0]  # the aircraft's surge cue for 2 s
    ps[20:40, 0] = 1.5 * th[0]  # the platform's, weaker, same sign
    ps[50:60, 0] = -2 * th[0]  # then a 1 s false cue (the aircraft has none)
    ps[70:75, 3] = 3 * th[3]  # a 0.5 s roll cue the aircraft never gave
    home = np.zeros(6)
    u = np.zeros((100, 6))
    u[30, 2], u[40, 0] = 0.05, -0.1
    ranges = np.tile([-0.2, 0.1], (6, 1))
    tau = np.ones((100, 6))
    tau[10, 4] = -7.0
    m = cueing_metrics(t, pa, ps, u, home, ranges, tau, ok=True)
    rms_x = np.sqrt((20 * (0.5 * th[0]) ** 2 + 10 * (2 * th[0]) ** 2) / 100) / th[0]
    assert m.rms_error[0] == pytest.approx(rms_x)
    assert m.false_cue_time[0] == pytest.approx(1.0)
    assert m.false_cue_time[3] == pytest.approx(0.5)
    assert m.false_cue_time[2] == 0.0  # z's trim is not a cue
    assert np.isnan(m.correlation[3]) and np.isnan(m.correlation[2])  # nothing to follow
    assert m.workspace_used[2] == pytest.approx(0.5) and m.workspace_used[0] == pytest.approx(0.5)
    assert m.peak_torque[4] == 7.0
    assert m.cost == pytest.approx(np.mean(m.rms_error + m.false_cue_time / 9.9))
    assert cueing_metrics(t, pa, ps, u, home, ranges, tau, ok=False).cost == float("inf")


def test_sampled_trajectory_holds_the_acceleration_between_samples():
    rng = np.random.default_rng(3)
    u, v, a = (rng.normal(size=(5, 6)) for _ in range(3))
    traj = _core._sampled_trajectory(0.1, u, v, a)
    ud, vd, ad = traj.evaluate(0.23)  # sample 2, tau = 0.03
    np.testing.assert_allclose(ad, a[2])
    np.testing.assert_allclose(vd, v[2] + 0.03 * a[2], atol=1e-14)
    np.testing.assert_allclose(ud, u[2] + 0.03 * v[2] + 0.5 * 0.03**2 * a[2], atol=1e-14)
    assert traj.default_t_span == pytest.approx(0.4)
    with pytest.raises(ValueError, match="as many"):
        _core._sampled_trajectory(0.1, u, v[:4], a)
