"""The closed loop through the Python API, against closed forms and derivations.

Every expected value below is computed independently of the loop (a linear ODE, a derivation
from Eq. 24, the work-energy principle, spline error bounds, ...), never copied from a run.
The runs are short (t_span 0.5-4 s at dt = 1 ms, about 15 ms of C++ per 1000 steps).

Conventions used in the derivations (docs/mechanism.md): the plant is Mbar u'' + hbar = Bbar tau
(Eq. 24); CTC applies tau = Bbar_m^-1 (Mbar_m a + hbar_m) with a = u_d'' + Kv e' + Kp e and
e = u_d - u (Eq. 27), the subscript m meaning "the controller's model".
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import solve_ivp

import hexapilot as hp

G = 9.81
KV, KP = 60.0, 900.0  # zeta = KV / (2 sqrt(KP)) = 1: critically damped, w_n = 30 rad/s
NCT_SHAPE = {"alpha1": 0.9, "alpha2": 1.2, "delta1": 0.03, "delta2": 0.3}


@pytest.fixture(scope="module")
def p():
    return hp.Platform()


def ctc(model, kv=KV, kp=KP):
    return hp.CTC(model, [kv] * 6, [kp] * 6)


def nct(model, kv=KV, kp=KP, **shape):
    s = dict(NCT_SHAPE, **shape)
    return hp.NCT(model, [kv] * 6, [kp] * 6, s["alpha1"], s["alpha2"], s["delta1"], s["delta2"])


def on_path(traj):
    """The start state on the trajectory: (u_d(0), u_d_dot(0))."""
    u, v, _ = traj.evaluate(0.0)
    return (u, v)


# --------------------------------------------------------------------------------------------
# 1. Plant == model: the continuous law tracks at truncation level; the held law within a
#    bound derived from the sampling.
# --------------------------------------------------------------------------------------------

# Paths 1-3 with CTC and NCT are proven on the core (tests/cpp/test_loop.cpp,
# ExactModelContinuousLawTracksToTruncationLevel); the twist, a rotation, is not.
CASES_EXACT = [("ctc", "twist")]


@pytest.mark.parametrize("kind,path", CASES_EXACT)
def test_exact_model_continuous_law_tracks_at_truncation_level(p, kind, path):
    """Plant == model, hold=False, start on the path: e(0) = e'(0) = 0 and Eq. 28 (Eq. 33 for
    NCT) is e'' + Kv(e') e' + Kp(e) e = 0, whose solution is e = 0. What remains is RK4's
    local truncation error (O(h^5) per step) filtered by the stable loop: about 1e-11 m at
    1 ms. Bound: 1e-10 (m or rad) on every axis over the whole default t_span (4 s).
    For NCT, |e| < delta1 and |e'| < delta2 throughout, so its gains are the constants
    k delta^(alpha - 1) (here under-damped but stable)."""
    traj = hp.trajectory(path)
    c = ctc(p) if kind == "ctc" else nct(p, delta1=0.01, delta2=0.1)
    res = hp.simulate(p, c, traj, hold=False, start=on_path(traj))
    assert res.ok, res.message
    assert res.t[-1] == pytest.approx(traj.default_t_span)
    err = np.abs(res.e).max()
    assert err < 1e-10, f"{kind} {path}: max |e| = {err:.3g}"
    # The path really moves (a trivial e = 0 from a motionless path would prove nothing).
    assert np.ptp(res.u, axis=0).max() > 1e-3


def feedforward_torque_rate(p, traj, t, eps=1e-5):
    """G(t) = Mbar^-1 Bbar d(tau_d)/dt along the desired path, tau_d = inverse dynamics of
    (u_d, u_d', u_d''): the rate at which the torque the path needs changes, as an
    acceleration (central differences; relative error ~1e-9)."""
    out = np.empty((t.size, 6))
    for i, s in enumerate(t):
        u, v, _ = traj.evaluate(float(s))
        M, _, B = p.reduced_dynamics(u, v)
        tp = p.inverse_dynamics(*traj.evaluate(float(s) + eps))
        tm = p.inverse_dynamics(*traj.evaluate(float(s) - eps))
        out[i] = np.linalg.solve(M, B @ ((tp - tm) / (2 * eps)))
    return out


@pytest.mark.parametrize("path", ["path1", "path2", "path3"])
def test_exact_model_held_law_error_matches_sampling_bound(p, path):
    """Plant == model, hold=True (torque sampled at t_k, held over [t_k, t_k + h)), start on
    the path, CTC kv = 60, kp = 900 (critically damped).

    Derivation. At t_k the applied acceleration equals the commanded one exactly. Over the
    step the torque is frozen while the torque the law would command, ~tau_d(t) (inverse
    dynamics along the path, since e ~ 1e-5), moves on. The applied acceleration is then
    M^-1 (B tau_k - h) = a_cmd(t) - M^-1 B (tau_d(t) - tau_k) = a_cmd(t) - s G(t) + O(s^2),
    s = t - t_k, with G = M^-1 B d(tau_d)/dt (the "jerk" of the feedforward: on path 1 it is
    ~9x the path's own jerk 0.1 pi^3, because the gravity-holding torque acts through a
    Jacobian that changes as the platform rises). So
        e'' + kv e' + kp e = s(t) G(t),
    s a sawtooth in [0, h) of mean h/2. Its zero-mean part, at 2 pi / h = 6283 rad/s, is
    filtered out by the 30 rad/s loop (O(h^2) smaller), leaving d = (h/2) G. The critically
    damped impulse response t exp(-30 t) is >= 0 with L1 norm 1/kp, hence
        |e_i(t)| <= (h/2) max|G_i| / kp      (the bound),
    and e_i is close to the output of 1/(s^2 + kv s + kp) driven by (h/2) G_i (the shape).
    Checked: max|e_i| <= 1.05 bound (5% for the neglected O(h^2) terms and the held
    feedback), max|e_i| >= bound / 10 (a hold-free or wrong-step sampling would be far
    below/above), and e within 5% of the predicted shape. Axes whose bound is at round-off
    (< 1e-9, e.g. x on path 1, which symmetry keeps at 0) are only checked to stay tiny."""
    h = 1e-3
    traj = hp.trajectory(path)
    res = hp.simulate(p, ctc(p), traj, t_span=1.0, dt=h, hold=True, start=on_path(traj))
    assert res.ok, res.message
    Gd = feedforward_torque_rate(p, traj, res.t)
    bound = (h / 2) * np.abs(Gd).max(axis=0) / KP
    loop = signal.lti([h / 2], [1.0, KV, KP])
    pred = np.column_stack([signal.lsim(loop, Gd[:, j], res.t)[1] for j in range(6)])
    err = np.abs(res.e).max(axis=0)
    live = bound > 1e-9
    assert live.any()
    for j in np.flatnonzero(live):
        assert err[j] <= 1.05 * bound[j], f"axis {j}: {err[j]:.3g} > bound {bound[j]:.3g}"
        assert err[j] >= bound[j] / 10, (
            f"axis {j}: {err[j]:.3g} absurdly below bound {bound[j]:.3g}"
        )
        shape_err = np.abs(res.e[:, j] - pred[:, j]).max()
        assert shape_err <= 0.05 * np.abs(pred[:, j]).max(), (
            f"axis {j}: shape off by {shape_err:.3g}"
        )
    assert np.all(err[~live] < 1e-12)


# --------------------------------------------------------------------------------------------
# 2. NCT with unit exponents is CTC.
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("delta1,delta2", [(1e-3, 1e-2), (10.0, 10.0), (1e-9, 1e-9)])
@pytest.mark.parametrize("hold", [True, False])
def test_nct_with_unit_exponents_is_ctc(p, delta1, delta2, hold):
    """Eqs. 30-31 with alpha1 = alpha2 = 1: k |e|^0 = k and k delta^0 = k whatever delta, so
    NCT is CTC (Eq. 27). Path 3 from rest at home with distinct gains per axis, so that the
    errors cross every threshold. Equal to round-off (1e-13 relative)."""
    kv = [60.0, 50.0, 40.0, 30.0, 70.0, 65.0]
    kp = [900.0, 800.0, 700.0, 600.0, 1000.0, 1100.0]
    traj = hp.trajectory("path3")
    a = hp.simulate(p, hp.CTC(p, kv, kp), traj, t_span=1.0, hold=hold)
    b = hp.simulate(p, hp.NCT(p, kv, kp, 1.0, 1.0, delta1, delta2), traj, t_span=1.0, hold=hold)
    assert a.ok and b.ok
    for f in ("u", "u_dot", "tau", "u_ddot"):
        x, y = getattr(a, f), getattr(b, f)
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-13 * max(1.0, np.abs(x).max()), err_msg=f)
    assert b.cost == pytest.approx(a.cost, rel=1e-13)


# --------------------------------------------------------------------------------------------
# 4. RK4 is fourth order.
# --------------------------------------------------------------------------------------------


def test_rk4_is_fourth_order(p):
    """hold=False makes the closed loop a smooth ODE in (u, u'), so classical RK4's global
    error is C h^4: halving dt divides it by 2^4 = 16. Scenario well above round-off: path 1
    from rest at home (an initial velocity error of 0.1 pi m/s), kv = 20, kp = 100, 0.5 s.
    Error of the final state against dt_ref = 0.125 ms (1/8 of the finest step; its own
    error is 8^4 = 4096 times smaller). Ratios must be within [12, 20]."""
    traj = hp.trajectory("path1")
    c = ctc(p, kv=20.0, kp=100.0)
    T = 0.5
    ref = hp.simulate(p, c, traj, t_span=T, dt=1.25e-4, hold=False)
    errs = []
    for dt in (4e-3, 2e-3, 1e-3):
        r = hp.simulate(p, c, traj, t_span=T, dt=dt, hold=False)
        assert r.ok and r.t[-1] == pytest.approx(T)
        errs.append(np.abs(np.r_[r.u[-1] - ref.u[-1], r.u_dot[-1] - ref.u_dot[-1]]).max())
    errs = np.array(errs)
    assert errs[-1] > 1e-13, "errors must be well above round-off for the test to mean anything"
    ratios = errs[:-1] / errs[1:]
    print("RK4 errors", errs, "ratios", ratios)
    assert np.all((ratios > 12) & (ratios < 20)), ratios


# --------------------------------------------------------------------------------------------
# 5. Mass mismatch: a steady sag, predicted.
# --------------------------------------------------------------------------------------------


def mismatch_plant(p, mass):
    q = p.copy()
    q.platform_mass = mass
    return q


@pytest.mark.parametrize("mass", [5.0, 1.8])
def test_mass_mismatch_steady_sag_on_the_step(p, mass):
    """Plant platform mass m' (5 kg, and 1.8 kg of the paper's Fig. 10), model 1.5 kg, all
    else equal. Derivation: Bbar depends on the geometry only, so it is the same in both;
    the platform's centre of mass is the body origin, so its translational part has no
    velocity terms and M' - M = dm [I3 0; 0 0], h' - h = dm g e_z (dm = m' - 1.5 kg; the
    legs, identical, cancel at the same state). Substituting Eq. 27 (model M) into the
    plant's Eq. 24 with u'' = u_d'' - e'':
        M' e'' + M (Kv e' + Kp e) = dm (u_d''_xyz + g e_z).
    On poses with x = y = 0 and no rotation the layout's mirror and 3-fold symmetry decouple
    z from the other axes (M_zi = 0), so the z row is scalar. At rest at the step's target
    (u_d'' = 0, e' = e'' = 0): e_z = dm g / (M_zz kp), with M_zz the MODEL's Mbar (the
    model's inertia multiplies the PD term), at the final pose. For NCT with |e_z| < delta1
    the gain is kp delta1^(alpha1 - 1). Checked within 0.5% at t = 2 s; the plant's M'_zz
    would give a different number (the test shows it is off by > 10%)."""
    plant = mismatch_plant(p, mass)
    dm = mass - p.platform_mass
    traj = hp.trajectory("step")
    rows = []
    for c in (ctc(p), nct(p)):
        res = hp.simulate(plant, c, traj, hold=True)
        assert res.ok, res.message
        u_end = res.u[-1]
        Mm, _, _ = p.reduced_dynamics(u_end, np.zeros(6))
        Mplant, _, _ = plant.reduced_dynamics(u_end, np.zeros(6))
        kp_eff = KP if c.kind == "ctc" else KP * NCT_SHAPE["delta1"] ** (NCT_SHAPE["alpha1"] - 1)
        pred = dm * G / (Mm[2, 2] * kp_eff)
        wrong = dm * G / (Mplant[2, 2] * kp_eff)
        if c.kind == "nct":
            assert pred < NCT_SHAPE["delta1"]  # the constant-gain branch applies
        sag = res.e[-1, 2]
        assert abs(res.e_dot[-1, 2]) < 1e-3 * abs(sag) * 30  # settled (quasi-static)
        assert sag == pytest.approx(pred, rel=5e-3), (c.kind, sag, pred)
        assert abs(wrong - pred) > 0.1 * pred
        # Bounded, and the other axes stay decoupled (round-off).
        assert np.abs(res.e[:, [0, 1, 3, 4, 5]]).max() < 1e-12
        rows.append(
            (c.kind, np.abs(res.e[:, 2]).max(), np.abs(res.e[res.t > 1.0, 2]).max(), sag, pred)
        )
    print(f"\nstep, plant {mass} kg / model {p.platform_mass} kg")
    print(
        f"{'ctrl':5s} {'max|e_z| [m]':>14s} {'max|e_z|, t>1 s':>16s} {'sag [m]':>12s} {'predicted':>12s}"
    )
    for r in rows:
        print(f"{r[0]:5s} {r[1]:14.6g} {r[2]:16.6g} {r[3]:12.6g} {r[4]:12.6g}")


@pytest.mark.parametrize("mass", [5.0, 1.8])
def test_mass_mismatch_on_path1(p, mass):
    """The same derivation on path 1 (z = z0 + 0.1 sin(w t)), where u_d'' = -0.1 w^2 sin is
    10% of g at w = pi:
    (a) the scalar z-row equation M'_zz e'' + M_zz (kv e' + kp e) = dm (g + z_d''), with
        both Mbar_zz evaluated at the pose u_d - e e_z, integrated independently (solve_ivp)
        from the run's start (rest at home: e = 0, e' = z_d'(0)), matches the measured e_z
        within 1% of its peak (hold=False: the continuous law of the derivation);
    (b) slowly (w = pi/4, where the neglected kv w / kp and M'/M w^2 / kp are < 5%), the
        quasi-static sag dm (g + z_d'') / (M_zz kp) matches e_z after the start transient
        (t > 1.5 s) within 3%.
    NCT's worst error is compared with CTC's in a printed table (not asserted)."""
    plant = mismatch_plant(p, mass)
    dm = mass - p.platform_mass

    traj = hp.trajectory("path1")
    res = hp.simulate(plant, ctc(p), traj, t_span=2.0, hold=False)
    assert res.ok, res.message

    def mzz(platform, t, e):
        u = traj.evaluate(float(t))[0]
        return platform.reduced_dynamics(u - np.array([0, 0, e, 0, 0, 0]), np.zeros(6))[0][2, 2]

    def rhs(t, y):
        e, ed = y
        zdd = traj.evaluate(float(t))[2][2]
        return [ed, (dm * (G + zdd) - mzz(p, t, e) * (KV * ed + KP * e)) / mzz(plant, t, e)]

    e0 = traj.evaluate(0.0)[1][2] - 0.0  # z_d'(0) - 0: the plant starts at rest
    sol = solve_ivp(
        rhs, (0.0, 2.0), [0.0, e0], t_eval=res.t, rtol=1e-9, atol=1e-12, method="DOP853"
    )
    ez = res.e[:, 2]
    assert np.abs(ez - sol.y[0]).max() < 0.01 * np.abs(ez).max()

    slow = hp.trajectory("path1", frequency=math.pi / 4)
    rows = []
    for c in (ctc(p), nct(p)):
        rs = hp.simulate(plant, c, slow, t_span=4.0, hold=True)
        rf = hp.simulate(plant, c, traj, t_span=2.0, hold=True)
        assert rs.ok and rf.ok
        rows.append(
            (
                c.kind,
                np.abs(rf.e[:, 2]).max(),
                np.abs(rs.e[:, 2]).max(),
                np.abs(rs.e[rs.t > 1.5, 2]).max(),
            )
        )
        if c.kind != "ctc":
            continue
        k = rs.t > 1.5
        Mzz = np.array([p.reduced_dynamics(u, np.zeros(6))[0][2, 2] for u in rs.u[k]])
        pred = dm * (G + rs.u_d_ddot[k, 2]) / (Mzz * KP)
        assert np.abs(rs.e[k, 2] - pred).max() < 0.03 * np.abs(pred).max()
    print(f"\npath1, plant {mass} kg / model {p.platform_mass} kg: worst |e_z| [m]")
    print(f"{'ctrl':5s} {'w = pi':>12s} {'w = pi/4':>12s} {'pi/4, t>1.5':>12s}")
    for r in rows:
        print(f"{r[0]:5s} {r[1]:12.6g} {r[2]:12.6g} {r[3]:12.6g}")


# --------------------------------------------------------------------------------------------
# 6. Batch runs.
# --------------------------------------------------------------------------------------------


def ctc_genes(rng, n):
    g = np.empty((n, 12))
    g[:, 0::2] = rng.uniform(10.0, 80.0, (n, 6))
    g[:, 1::2] = rng.uniform(100.0, 2000.0, (n, 6))
    return g


def nct_genes(rng, n):
    g = np.empty((n, 16))
    g[:, :12] = ctc_genes(rng, n)
    g[:, 12] = rng.uniform(0.5, 1.0, n)
    g[:, 13] = rng.uniform(1.0, 1.5, n)
    g[:, 14] = rng.uniform(1e-3, 0.1, n)
    g[:, 15] = rng.uniform(1e-2, 1.0, n)
    return g


@pytest.mark.parametrize("kind", ["ctc", "nct"])
@pytest.mark.parametrize("pilot", [None, (0.01, 0.005)])
@pytest.mark.parametrize("lanes", [0, -1])
def test_batch_equals_single_runs_whatever_the_threads(p, kind, pilot, lanes):
    """simulate_batch with lanes=0 runs the same loop as simulate, so its results are
    bit-identical (==); the SIMD lanes (lanes=-1, the default) equal it to 1e-12 relative
    (1e-9 for runs that fail, whose round-off has grown), with identical statuses and failure
    times. Each row's run is independent of the thread that computes it, so threads=1 and
    threads=2 agree exactly. Plant != model (mass 2 kg) so both code paths of the
    controller's model are used; with the pilot some rows fail (inf) and must agree too.
    simulate_batch_metrics returns the documented keys with shapes (N,), (N, 6)."""
    rng = np.random.default_rng(42)
    genes = (ctc_genes if kind == "ctc" else nct_genes)(rng, 5)
    plant = mismatch_plant(p, 2.0)
    pil = None if pilot is None else hp.Pilot(*pilot)
    traj = hp.trajectory("path2")
    kw = {"t_span": 0.4, "pilot": pil, "hold": True}
    c1 = hp.simulate_batch(plant, p, kind, traj, genes, threads=1, lanes=lanes, **kw)
    c2 = hp.simulate_batch(plant, p, kind, traj, genes, threads=2, lanes=lanes, **kw)
    singles = [hp.simulate(plant, hp.controller_from_genes(kind, p, g), traj, **kw) for g in genes]
    cs = np.array([r.cost for r in singles])
    ok = np.array([r.status == "ok" for r in singles])

    def same(a, b, rows_ok):
        if lanes == 0:
            return np.array_equal(a, b)
        a, b = np.asarray(a), np.asarray(b)
        rel = np.where(rows_ok, 1e-12, 1e-9).reshape((-1,) + (1,) * (a.ndim - 1))
        scale = (
            np.abs(b).max(axis=tuple(range(1, b.ndim)), keepdims=True) if b.ndim > 1 else np.abs(b)
        )
        finite = np.isfinite(b)
        return np.array_equal(np.isinf(a), np.isinf(b)) and bool(
            np.all(
                np.abs(a - b)[finite]
                <= np.broadcast_to(rel * scale + 1e-12 * (b.ndim > 1), b.shape)[finite]
            )
        )

    assert c1.shape == (5,)
    assert np.array_equal(c1, c2)
    assert same(c1, cs, ok)
    m = hp.simulate_batch_metrics(plant, p, kind, traj, genes, threads=2, lanes=lanes, **kw)
    assert set(m) >= {"cost", "max_error", "rms_error", "torque_squared", "status", "failure_time"}
    assert m["cost"].shape == (5,) and m["status"].shape == (5,) and m["failure_time"].shape == (5,)
    for key in ("max_error", "rms_error", "torque_squared"):
        assert m[key].shape == (5, 6)
        assert same(m[key], np.array([getattr(r, key) for r in singles]), ok), key
    assert np.array_equal(m["cost"], c1)
    assert m["status"].tolist() == [r.status for r in singles]
    ft = np.array([r.failure_time for r in singles])
    assert np.array_equal(np.isnan(m["failure_time"]), np.isnan(ft))
    assert np.array_equal(m["failure_time"][~np.isnan(ft)], ft[~np.isnan(ft)])
    assert np.all(np.isnan(m["failure_time"][m["status"] == "ok"]))
    assert np.all(np.isinf(m["cost"][m["status"] != "ok"]))


def test_run_metrics_follow_their_documented_rules(p):
    """The scalars recomputed from the series with the rules of loop.hpp: cost (Eq. 39) =
    sum over the steps k < N of dt w . |u_d''(t_k) - u''(t_k)| (left rectangle), w = [1, 1,
    1, r, r, r] with r = 0.15 m; int tau^2 dt likewise; max and RMS |e| over the samples.
    Summation order may differ: 1e-12 relative."""
    traj = hp.trajectory("path3")
    res = hp.simulate(p, nct(p), traj, t_span=1.0)
    dt = res.t[1] - res.t[0]
    w = hp.cost_weights(p)
    assert np.allclose(w, [1, 1, 1, 0.15, 0.15, 0.15], rtol=1e-12)
    cost = dt * (np.abs(res.u_d_ddot - res.u_ddot)[:-1] @ w).sum()
    assert res.cost == pytest.approx(cost, rel=1e-12)
    np.testing.assert_allclose(res.torque_squared, dt * (res.tau[:-1] ** 2).sum(axis=0), rtol=1e-12)
    np.testing.assert_allclose(res.max_error, np.abs(res.e).max(axis=0), rtol=1e-15)
    np.testing.assert_allclose(res.rms_error, np.sqrt((res.e**2).mean(axis=0)), rtol=1e-12)
    # The recorded acceleration is the plant's under the recorded torque (Eq. 24).
    for k in (0, 250, 1000):
        np.testing.assert_allclose(
            res.u_ddot[k],
            p.forward_dynamics(res.u[k], res.u_dot[k], res.tau[k]),
            rtol=1e-9,
            atol=1e-9,
        )
    # A weight vector of one's own is used as given.
    w2 = np.array([2.0, 0.0, 1.0, 0.0, 0.3, 0.0])
    r2 = hp.simulate(p, nct(p), traj, t_span=1.0, weights=w2)
    assert r2.cost == pytest.approx(
        dt * (np.abs(r2.u_d_ddot - r2.u_ddot)[:-1] @ w2).sum(), rel=1e-12
    )


def test_batch_invalid_genes_name_the_row_and_gene(p):
    """Every row is validated before any run; the error names the row and the gene."""
    traj = hp.trajectory("path1")
    g = ctc_genes(np.random.default_rng(1), 4)
    g[2, 5] = -1.0  # kp3 of row 2
    with pytest.raises(ValueError, match=r"genes\[2\].*kp3"):
        hp.simulate_batch(p, p, "ctc", traj, g, t_span=0.1)
    g = nct_genes(np.random.default_rng(2), 3)
    g[1, 12] = 0.4  # alpha1 of row 1, outside [0.5, 1]
    with pytest.raises(ValueError, match=r"genes\[1\].*alpha1"):
        hp.simulate_batch(p, p, "nct", traj, g, t_span=0.1)
    g = nct_genes(np.random.default_rng(3), 3)
    g[0, 15] = 0.0  # delta2 of row 0
    with pytest.raises(ValueError, match=r"genes\[0\].*delta2"):
        hp.simulate_batch(p, p, "nct", traj, g, t_span=0.1)
    with pytest.raises(ValueError, match=r"\(N, 16\)"):
        hp.simulate_batch(p, p, "nct", traj, ctc_genes(np.random.default_rng(4), 2), t_span=0.1)
    with pytest.raises(ValueError, match="threads"):
        hp.simulate_batch(
            p, p, "ctc", traj, ctc_genes(np.random.default_rng(4), 2), t_span=0.1, threads=0
        )


# --------------------------------------------------------------------------------------------
# 7. Every failure status, from an input that causes it.
# --------------------------------------------------------------------------------------------


def assert_failed(res, status, traj):
    assert res.status == status, (res.status, res.message)
    assert not res.ok
    assert res.cost == math.inf
    assert math.isfinite(res.failure_time)
    assert status in res.message
    n = res.t.size
    for f in ("u", "u_dot", "u_ddot", "u_d", "e_pilot", "tau", "beta"):
        assert getattr(res, f).shape == (n, 6), f
    if n:
        # Cut at the failure: the rows are the samples before it, and nothing after.
        assert res.t[-1] < res.failure_time <= res.t[-1] + res.dt + 1e-12
        assert np.array_equal(res.t, np.arange(n) * res.dt)
        np.testing.assert_allclose(res.u_d, traj.evaluate(res.t)[0], rtol=0, atol=1e-15)


def highest_z(p):
    """The top of the vertical travel at x = y = 0, no rotation (bisection on IK)."""
    lo, hi = p.home_pose[2], p.home_pose[2] + 0.5
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        try:
            p.inverse_kinematics(np.array([0, 0, mid, 0, 0, 0.0]))
            lo = mid
        except hp.WorkspaceError:
            hi = mid
    return lo


def test_failure_workspace(p):
    """Path 1 with a 0.2 m amplitude asks for z above the top of the vertical travel
    (about z0 + 0.11 m, docs/mechanism.md): the run ends with "workspace" as the plant's z
    crosses that top, which we find by bisection on the inverse kinematics: the last
    recorded z is below it, and one step of motion takes it above."""
    traj = hp.trajectory("path1", amplitude=0.2)
    res = hp.simulate(p, ctc(p), traj)
    assert_failed(res, "workspace", traj)
    zmax = highest_z(p)
    assert 0.1 < zmax - p.home_pose[2] < 0.12
    z, vz = res.u[-1, 2], res.u_dot[-1, 2]
    assert z <= zmax < z + res.dt * abs(vz) * 1.05 + 1e-9
    m = hp.simulate_batch_metrics(p, p, "ctc", traj, ctc(p).genes[None])
    assert m["status"][0] == "workspace" and m["failure_time"][0] == res.failure_time
    assert m["cost"][0] == math.inf


def test_failure_error_bound(p):
    """Plant == model, path 1 from rest at home: e_z' (0) = 0.1 pi and the critically damped
    loop gives e_z(t) = 0.1 pi t exp(-30 t) (peak 3.85 mm at 1/30 s). With error_bound =
    2 mm the run fails at the first sample where e_z > 2 mm, which the closed form predicts
    (to within the step); the step at t = 0 beyond a 1 cm bound fails at once, with no rows."""
    traj = hp.trajectory("path1")
    res = hp.simulate(p, ctc(p), traj, error_bound=0.002, hold=False)
    assert_failed(res, "error_bound", traj)
    tt = np.arange(0, 0.2, 1e-3)
    ez = 0.1 * math.pi * tt * np.exp(-30 * tt)
    t_pred = tt[np.argmax(ez > 0.002)]
    assert res.failure_time == pytest.approx(t_pred, abs=1.5e-3)
    assert res.failure_time == pytest.approx(res.t[-1] + res.dt)
    assert np.abs(res.e).max() <= 0.002

    step = hp.trajectory("step")
    r0 = hp.simulate(p, ctc(p), step, error_bound=0.01)
    assert_failed(r0, "error_bound", step)
    assert r0.t.size == 0 and r0.failure_time == 0.0


def test_failure_singular(p):
    """A condition_limit just above the home pose's (max over the legs' A_vn and the scaled
    Bbar, Platform.condition_numbers) is exceeded once path 3 tilts the platform: "singular".
    Every recorded sample is within the limit (else it would have stopped there)."""
    q = p.copy()
    legs, bbar = q.condition_numbers(q.home_pose)
    q.condition_limit = 1.02 * max(legs.max(), bbar)
    traj = hp.trajectory("path3")
    res = hp.simulate(q, ctc(q), traj)
    assert_failed(res, "singular", traj)
    worst = [max(q.condition_numbers(u)[0].max(), q.condition_numbers(u)[1]) for u in res.u]
    assert max(worst) <= q.condition_limit
    assert worst[-1] > 0.99 * q.condition_limit  # it failed as it reached the limit
    m = hp.simulate_batch_metrics(q, q, "ctc", traj, ctc(q).genes[None])
    assert m["status"][0] == "singular" and m["failure_time"][0] == res.failure_time


def test_condition_limit_below_home_reports_the_actual_condition(p):
    """Refusing a condition_limit below the home pose's conditioning must report the real
    worst leg and its condition number (from Platform.condition_numbers), not a default."""
    q = p.copy()
    legs, _ = q.condition_numbers(q.home_pose)
    with pytest.raises(ValueError) as info:
        q.condition_limit = 0.5 * legs.max()
    assert f"{legs.max():.3g}" in str(info.value), str(info.value)


def test_failure_diverged(p):
    """kp = 1e308 is finite and accepted, but kp e overflows to inf at the first nonzero
    error (the first RK4 stage from home on path 1): a non-finite torque is "diverged"."""
    traj = hp.trajectory("path1")
    res = hp.simulate(p, ctc(p, kp=1e308), traj)
    assert_failed(res, "diverged", traj)
    assert res.failure_time < 0.01
    m = hp.simulate_batch_metrics(p, p, "ctc", traj, ctc(p, kp=1e308).genes[None])
    assert m["status"][0] == "diverged" and m["cost"][0] == math.inf


# --------------------------------------------------------------------------------------------
# 8. Work-energy (Eqs. 25-26, Fig. 3) on the twist.
# --------------------------------------------------------------------------------------------


def test_work_energy_on_the_twist(p):
    """No dissipation in the model, so d(T + U)/dt = tau . beta' (Bbar = (d beta/du)^T makes
    tau . beta' the actuators' power): W(t) = (T + U)(t) - (T + U)(0).
    hold=True: tau is constant over each step, so the work over the step is exactly
    tau_k . (beta_{k+1} - beta_k): W_k = sum_{j<k} tau_j . (beta_{j+1} - beta_j) has no
    quadrature error, and W - dE is only RK4's error in the state (O(h^4)): within 1e-9 of
    the energy swing, and at least 8x smaller at half the step.
    hold=False: tau varies within the step, and W by the trapezoid rule on
    P = tau . beta' (beta' = dependent_rates[:6]) has, by Euler-Maclaurin, the error
    (h^2/12) (P'(t) - P'(0)) + O(h^4); with P' from the samples, that correction must
    account for 95% of the gap W_trap - dE (the rest is O(h^4) and the RK4 state error)."""
    traj = hp.trajectory("twist")
    T = 2.0
    gaps = []
    for dt in (1e-3, 5e-4):
        res = hp.simulate(p, ctc(p), traj, t_span=T, dt=dt, hold=True)
        assert res.ok
        E = np.array([sum(p.energy(u, v)) for u, v in zip(res.u, res.u_dot)])
        dE = E - E[0]
        W = np.concatenate(
            [[0.0], np.cumsum(np.einsum("ij,ij->i", res.tau[:-1], np.diff(res.beta, axis=0)))]
        )
        swing = np.ptp(dE)
        assert swing > 1e-3  # the twist moves energy in and out (J)
        gaps.append(np.abs(W - dE).max())
        assert gaps[-1] < 1e-9 * swing, (dt, gaps[-1], swing)
    assert gaps[1] < gaps[0] / 8

    dt = 1e-3
    res = hp.simulate(p, ctc(p), traj, t_span=T, dt=dt, hold=False)
    E = np.array([sum(p.energy(u, v)) for u, v in zip(res.u, res.u_dot)])
    beta_dot = np.array([p.dependent_rates(u, v)[:6] for u, v in zip(res.u, res.u_dot)])
    P = np.einsum("ij,ij->i", res.tau, beta_dot)
    W = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * dt)])
    P_dot = np.gradient(P, dt, edge_order=2)
    correction = dt**2 / 12 * (P_dot - P_dot[0])
    gap = W - (E - E[0])
    assert np.abs(gap).max() > 1e-6 * np.ptp(E)  # a real quadrature error, far above round-off
    assert np.abs(gap - correction).max() < 0.05 * np.abs(gap).max()


# --------------------------------------------------------------------------------------------
# 10. Tabulated trajectories.
# --------------------------------------------------------------------------------------------


def test_tabulated_reproduces_path1_to_spline_accuracy(p):
    """Samples of path 1 every 10 ms through hp.tabulated (cubic splines). Hall &
    Meyer's bounds for cubic spline interpolation of f with spacing H: |s - f| <= 5/384 H^4
    |f''''|, |s' - f'| <= 1/24 H^3 |f''''|, |s'' - f''| <= 3/8 H^2 |f''''|, here
    |f''''| = 0.1 pi^4; checked with the default not-a-knot ends and the complete spline
    (bc_type clamped at the true end velocities). Outside the samples: held at rest."""
    path = hp.trajectory("path1")
    H = 0.01
    t = np.arange(0.0, 4.0 + H / 2, H)
    u = path.evaluate(t)[0]
    f4 = 0.1 * math.pi**4
    bounds = [5 / 384 * H**4 * f4, H**3 / 24 * f4, 3 / 8 * H**2 * f4]
    tf = np.linspace(0.0, 4.0, 4001)
    exact = path.evaluate(tf)
    v0, v1 = path.evaluate(0.0)[1], path.evaluate(4.0)[1]
    for tab in (hp.tabulated(t, u), hp.tabulated(t, u, bc_type=((1, v0), (1, v1)))):
        got = tab.evaluate(tf)
        for order, (x, y, b) in enumerate(zip(exact, got, bounds)):
            err = np.abs(x - y).max()
            assert err <= b, (order, err, b)
            assert err > b / 1000  # really an interpolation, not the analytic path
        end = tab.evaluate(5.0)
        np.testing.assert_allclose(end[0], u[-1], atol=1e-12)
        assert np.all(end[1] == 0) and np.all(end[2] == 0)


def test_tabulated_bad_input_is_refused():
    t = np.linspace(0.0, 1.0, 5)
    u = np.tile([0, 0, 0.346, 0, 0, 0.0], (5, 1))
    bad_t = t.copy()
    bad_t[3] = bad_t[2]
    with pytest.raises(ValueError, match="increasing"):
        hp.tabulated(bad_t, u)
    with pytest.raises(ValueError, match="increasing"):
        hp.tabulated(t[::-1], u)
    with pytest.raises(ValueError, match="shape"):
        hp.tabulated(t, u[:, :5])
    with pytest.raises(ValueError, match="shape"):
        hp.tabulated(t, u[:4])
    with pytest.raises(ValueError, match="shape"):
        hp.tabulated(t[:, None], u)
    nan_u = u.copy()
    nan_u[2, 4] = np.nan
    with pytest.raises(ValueError, match="finite"):
        hp.tabulated(t, nan_u)
    nan_t = t.copy()
    nan_t[1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        hp.tabulated(nan_t, u)


def test_simulate_on_a_tabulated_path(p):
    """Plant == model, hold=False, start on the path: the plant follows the spline with
    e ~ 1e-11 (test 1), so it moves like the analytic path 1 within the spline's position
    error 5/384 H^4 |f''''| (H = 10 ms) plus the two truncation errors (1e-10)."""
    path = hp.trajectory("path1")
    H = 0.01
    t = np.arange(0.0, 4.0 + H / 2, H)
    tab = hp.tabulated(t, path.evaluate(t)[0])
    a = hp.simulate(p, ctc(p), path, t_span=2.0, hold=False, start=on_path(path))
    b = hp.simulate(p, ctc(p), tab, t_span=2.0, hold=False, start=on_path(tab))
    assert a.ok and b.ok
    assert np.abs(b.e).max() < 1e-10
    assert np.abs(a.u - b.u).max() <= 5 / 384 * H**4 * 0.1 * math.pi**4 + 2e-10


# --------------------------------------------------------------------------------------------
# 11. Torque saturation.
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("hold", [True, False])
def test_torque_limit_clips_and_matters(p, hold):
    """The step from rest needs about 4.1 N m at t = 0 (kp e = 45 m/s^2 on top of gravity):
    with torque_limit = 1.5 N m every applied torque is within the limit, the first one is
    the unsaturated law clipped (same state at t = 0), the plant's recorded acceleration is
    the one the clipped torque produces (forward dynamics), and the response is slower
    (the error decaying from 5 cm stays larger at every later sample of the first 0.25 s).
    A per-actuator limit applies per actuator; a limit never reached changes nothing."""
    traj = hp.trajectory("step")
    free = hp.simulate(p, ctc(p), traj, t_span=0.5, hold=hold)
    L = 1.5
    assert np.abs(free.tau).max() > 2 * L
    sat = hp.simulate(p, ctc(p), traj, t_span=0.5, hold=hold, torque_limit=L)
    assert sat.ok
    assert np.abs(sat.tau).max() <= L
    assert np.array_equal(sat.tau[0], np.clip(free.tau[0], -L, L))
    for k in (0, 20, 100):
        np.testing.assert_allclose(
            sat.u_ddot[k],
            p.forward_dynamics(sat.u[k], sat.u_dot[k], sat.tau[k]),
            rtol=1e-9,
            atol=1e-9,
        )
    assert np.all(np.abs(sat.tau[:20]) == L)  # saturated for a while, not a single sample
    assert np.all(sat.e[1:250, 2] > free.e[1:250, 2])
    limits = np.array([L, L, L, L, L, 2 * L])
    per = hp.simulate(p, ctc(p), traj, t_span=0.5, hold=hold, torque_limit=limits)
    assert np.all(np.abs(per.tau).max(axis=0) <= limits)
    assert np.abs(per.tau[:, 5]).max() > L
    loose = hp.simulate(p, ctc(p), traj, t_span=0.5, hold=hold, torque_limit=1e6)
    assert np.array_equal(loose.u, free.u) and np.array_equal(loose.tau, free.tau)
    with pytest.raises(ValueError, match="torque_limit"):
        hp.simulate(p, ctc(p), traj, t_span=0.5, torque_limit=0.0)


# --------------------------------------------------------------------------------------------
# 12. Start states.
# --------------------------------------------------------------------------------------------


def test_default_start_is_rest_at_the_plants_home(p):
    """Without start, the plant starts at rest at ITS home pose (here moved, while the
    controller's model keeps the default home)."""
    plant = p.copy()
    plant.home_pose = np.array([0.005, -0.003, 0.36, 0.01, 0.0, 0.02])
    res = hp.simulate(plant, ctc(p), hp.trajectory("path1"), t_span=0.05)
    assert np.array_equal(res.u[0], plant.home_pose)
    assert np.array_equal(res.u_dot[0], np.zeros(6))
    np.testing.assert_allclose(
        res.beta[0], plant.inverse_kinematics(plant.home_pose)[6:12], atol=1e-12
    )


def test_given_start_is_used(p):
    traj = hp.trajectory("path2")
    u0 = p.home_pose + np.array([0.002, 0, -0.01, 0.01, 0, 0])
    v0 = np.array([0.01, 0.0, 0.02, 0.0, -0.05, 0.0])
    res = hp.simulate(p, ctc(p), traj, t_span=0.05, start=(u0, v0))
    assert np.array_equal(res.u[0], u0) and np.array_equal(res.u_dot[0], v0)


def test_bad_start_states_are_refused(p):
    traj = hp.trajectory("path1")
    c = ctc(p)
    far = p.home_pose + np.array([0, 0, 1.0, 0, 0, 0])
    with pytest.raises(hp.WorkspaceError, match="start"):
        hp.simulate(p, c, traj, t_span=0.05, start=(far, np.zeros(6)))
    with pytest.raises(hp.WorkspaceError):
        hp.simulate_batch(p, p, "ctc", traj, c.genes[None], t_span=0.05, start=(far, np.zeros(6)))
    for start in (
        (np.zeros(5), np.zeros(6)),
        (p.home_pose, np.zeros(7)),
        (p.home_pose,),
        (p.home_pose, np.zeros(6), np.zeros(6)),
        (np.zeros((6, 1)), np.zeros(6)),
        (p.home_pose, np.full(6, np.nan)),
    ):
        with pytest.raises(ValueError, match="start"):
            hp.simulate(p, c, traj, t_span=0.05, start=start)


def test_non_sequence_start_names_start(p):
    """api.md: non-numeric input -> TypeError naming the argument."""
    with pytest.raises(TypeError, match="start"):
        hp.simulate(p, ctc(p), hp.trajectory("path1"), t_span=0.05, start=5)


# --- runs on a snapshot, bounded memory, arguments named -----------------------------------------


def _mutate_while(run, target, name, values, settle=0.02):
    """Run ``run()`` in a thread; once it has started (``settle`` s later), keep assigning
    ``values`` to ``target.name`` from this thread until it ends. Returns (result, changes)."""
    import threading
    import time

    out = {}
    th = threading.Thread(target=lambda: out.setdefault("result", run()))
    th.start()
    time.sleep(settle)
    changes = 0
    while th.is_alive():
        setattr(target, name, values[changes % len(values)])
        changes += 1
    th.join()
    return out["result"], changes


def test_batch_works_on_a_snapshot_of_the_platform(p):
    # Plant and model mutated by another thread during the batch: results as if nothing had
    # changed (before the fix, most rows changed).
    traj = hp.trajectory("path1")
    genes = ctc_genes(np.random.default_rng(8), 40)
    plant = p.copy()
    expected = hp.simulate_batch(plant, plant, "ctc", traj, genes, threads=2)
    got, changes = _mutate_while(
        lambda: hp.simulate_batch(plant, plant, "ctc", traj, genes, threads=2),
        plant,
        "platform_mass",
        [3.0, 6.0, 1.5],
    )
    plant.platform_mass = 1.5
    assert changes > 10  # the other thread did run during the batch
    np.testing.assert_array_equal(got, expected)


def test_simulate_works_on_a_snapshot_of_the_platform(p):
    traj = hp.trajectory("path1")
    plant = p.copy()
    expected = hp.simulate(plant, ctc(p), traj, t_span=100.0).u
    got, changes = _mutate_while(
        lambda: hp.simulate(plant, ctc(p), traj, t_span=100.0), plant, "platform_mass", [4.0, 1.5]
    )
    plant.platform_mass = 1.5
    assert changes > 10
    np.testing.assert_array_equal(got.u, expected)


def test_a_series_beyond_its_memory_limit_is_refused_before_allocating(p):
    traj = hp.trajectory("path1")
    # 500 s at 1 ms: 244 MB of series, within the 1 GiB default; 5000 s is not.
    with pytest.raises(ValueError, match=r"2\.27 GiB.*max_series_bytes = 1\.074e\+09"):
        hp.simulate(p, ctc(p), traj, t_span=5000.0)
    with pytest.raises(ValueError, match="raise max_series_bytes"):
        hp.simulate(p, ctc(p), traj, t_span=1.0, max_series_bytes=1e4)
    res = hp.simulate(p, ctc(p), traj, t_span=1.0, max_series_bytes=1001 * 61 * 8)
    assert res.u.shape == (1001, 6) and res.u.base is not None  # a view of the series, not a copy


def test_too_many_steps_are_refused_for_that_reason(p):
    traj = hp.trajectory("path1")
    with pytest.raises(ValueError, match="above the limit of 2000000000 steps"):
        hp.simulate_batch(p, p, "ctc", traj, ctc_genes(np.random.default_rng(1), 1), t_span=3e6)


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"t_span": "4"}, "t_span"),
        ({"dt": "0.001"}, "dt"),
        ({"pilot": {"delay": 0.2}}, "pilot"),
        ({"error_bound": "big"}, "error_bound"),
        ({"torque_limit": "x"}, "torque_limit"),
    ],
)
def test_wrong_argument_types_are_type_errors_naming_the_argument(p, kw, name):
    traj = hp.trajectory("path1")
    with pytest.raises(TypeError, match=rf"^{name} must be"):
        hp.simulate(p, ctc(p), traj, **kw)
    with pytest.raises(TypeError, match=rf"^{name} must be"):
        hp.simulate_batch(p, p, "ctc", traj, ctc_genes(np.random.default_rng(2), 1), **kw)


@pytest.mark.parametrize(
    "t", [np.float64(0.7), np.float32(0.7), np.int64(1), np.array(0.7), 0.7, 1]
)
def test_evaluate_takes_any_real_scalar(t):
    traj = hp.trajectory("path1")
    u, v, a = traj.evaluate(t)
    assert u.shape == v.shape == a.shape == (6,)
    z0 = traj.home[2]
    tt = float(np.float32(t)) if isinstance(t, np.float32) else float(t)
    assert u[2] == pytest.approx(z0 + 0.1 * math.sin(math.pi * tt), abs=1e-12)
    with pytest.raises(TypeError, match=r"^t must be"):
        traj.evaluate("0.7")


def test_trajectory_and_pilot_arguments_are_checked_in_the_core():
    with pytest.raises(TypeError, match=r"^amplitude must be a number"):
        hp.trajectory("path1", amplitude="big")
    with pytest.raises(ValueError, match=r"^frequency must be finite and >= 0"):
        hp.trajectory("path1", frequency=-1.0)
    assert hp.trajectory("path1", amplitude=0.0).amplitude == 0.0
    with pytest.raises(ValueError, match="pilot lag must be >= 0"):
        hp.Pilot(0.2, -0.1)


def test_simd_info_names_the_lanes_and_every_width_equals_the_scalar_loop(p):
    """simd_info says which lanes simulate_batch takes; each width the CPU runs gives the scalar
    loop's costs to 1e-12 relative (NCT with exponents != 1, so the lanes' pow is used), and a
    width the CPU cannot run is a ValueError naming it."""
    info = hp._core.simd_info()
    assert info["lane_width"] in info["lane_widths"] and 2 in info["lane_widths"]
    assert info["lane_isa"] in ("avx512f", "avx2+fma", "sse2")
    assert info["build_isa"] in ("avx512f", "avx2", "sse2")
    genes = nct_genes(np.random.default_rng(3), 11)
    traj = hp.trajectory("path1")
    ref = hp.simulate_batch(p, p, "nct", traj, genes, t_span=0.3, lanes=0)
    assert np.all(np.isfinite(ref))
    for w in info["lane_widths"]:
        c = hp.simulate_batch(p, p, "nct", traj, genes, t_span=0.3, lanes=w)
        assert np.max(np.abs(c - ref) / ref) <= 1e-12, w
    with pytest.raises(ValueError, match="lane width 3"):
        hp.simulate_batch(p, p, "nct", traj, genes, t_span=0.3, lanes=3)
