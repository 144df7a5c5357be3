"""hexapilot's Platform and closed loop against the independent NumPy model of tests/reference/.

tests/reference/numpy_reference.py is written from docs/mechanism.md alone (dense matrices, per-body
Lagrangian, its own IK and RK4 loop). Agreement to round-off between the two is evidence
that both implement the mechanism as specified; the reference is itself checked against
finite differences and the work-energy balance here, so that it is not taken on trust.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import hexapilot as hp
from hexapilot.paper import TABLE_III_CTC

_REF_PATH = Path(__file__).resolve().parents[1] / "reference" / "numpy_reference.py"


def _load_reference():
    spec = importlib.util.spec_from_file_location("numpy_reference", _REF_PATH)
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("numpy_reference", module)
    spec.loader.exec_module(module)
    return module


nr = _load_reference()

REL = 1e-10  # relative agreement asked of the model quantities
SPAN = np.array([0.03, 0.03, 0.04, 0.12, 0.12, 0.15])  # pose spread about home, m and rad


@pytest.fixture(scope="module")
def platform():
    return hp.Platform()


@pytest.fixture(scope="module")
def params(platform):
    return nr.Params.from_platform(platform)


def _rel(a, b) -> float:
    """max |a - b| / max |b| (absolute when b is zero)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(np.max(np.abs(b)), 1e-300)
    return float(np.max(np.abs(a - b)) / scale)


def _states(platform, count=8, seed=20240605):
    """Random reachable poses about home, with random rates and accelerations."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        u = platform.home_pose + rng.uniform(-1.0, 1.0, 6) * SPAN
        try:
            platform.inverse_kinematics(u)
        except hp.WorkspaceError:
            continue
        u_dot = rng.normal(size=6) * np.array([0.2, 0.2, 0.3, 1.0, 1.0, 1.0])
        u_ddot = rng.normal(size=6) * np.array([2.0, 2.0, 3.0, 10.0, 10.0, 10.0])
        out.append((u, u_dot, u_ddot))
    return out


STATES = _states(hp.Platform())


# ------------------------------------------------------------------------------------------
# The reference's own defaults (typed from docs/mechanism.md) are hexapilot's defaults
# ------------------------------------------------------------------------------------------
def test_default_parameters_match_mechanism_md(platform):
    ref = nr.Params.prototype()
    for name in (
        "base_joints",
        "crank_axis_angles",
        "platform_joints",
        "crank_inertia",
        "rod_inertia",
        "platform_com",
        "platform_inertia",
        "home_pose",
    ):
        np.testing.assert_allclose(
            getattr(platform, name), getattr(ref, name), rtol=0, atol=1e-15, err_msg=name
        )
    for name in (
        "crank_length",
        "crank_mass",
        "crank_com",
        "rod_length",
        "rod_mass",
        "rod_com",
        "platform_mass",
        "gravity",
    ):
        assert getattr(platform, name) == pytest.approx(getattr(ref, name), rel=1e-15), name


def test_home_angles_of_mechanism_md(params):
    q = nr.inverse_kinematics(params, params.home_pose)
    deg = np.degrees(q[6:])
    np.testing.assert_allclose(deg[:6], -51.636, atol=5e-4)
    np.testing.assert_allclose(deg[12:], -69.754, atol=5e-4)
    np.testing.assert_allclose(deg[6:12], [-68.243, 68.243] * 3, atol=5e-4)


# ------------------------------------------------------------------------------------------
# Kinematics
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("k", range(len(STATES)))
def test_inverse_kinematics_and_loop_closure(platform, params, k):
    u, _, _ = STATES[k]
    q_ref = nr.inverse_kinematics(params, u)
    q = platform.inverse_kinematics(u)
    np.testing.assert_allclose(q, q_ref, rtol=0, atol=1e-13)
    assert np.max(np.abs(nr.loop_closure(params, q))) < 1e-15
    # both loop-closure functions agree away from the solution too
    rng = np.random.default_rng(k)
    q_off = q + rng.normal(scale=0.01, size=24)
    np.testing.assert_allclose(
        platform.loop_closure(q_off), nr.loop_closure(params, q_off), atol=1e-15
    )
    np.testing.assert_allclose(
        platform.constraint_jacobian(q_off), nr.constraint_jacobian(params, q_off), atol=1e-14
    )


def test_unreachable_pose_is_an_error_in_both(platform, params):
    u = platform.home_pose + np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.0])
    with pytest.raises(hp.WorkspaceError):
        platform.inverse_kinematics(u)
    with pytest.raises(nr.WorkspaceError, match="leg"):
        nr.inverse_kinematics(params, u)


def test_reference_jacobian_is_the_derivative_of_its_loop_closure(params):
    """Self-check of the reference: A against central differences of f."""
    u, _, _ = STATES[0]
    q = nr.inverse_kinematics(params, u)
    A = nr.constraint_jacobian(params, q)
    h = 1e-6
    A_fd = np.column_stack(
        [
            (nr.loop_closure(params, q + h * e) - nr.loop_closure(params, q - h * e)) / (2 * h)
            for e in np.eye(24)
        ]
    )
    np.testing.assert_allclose(A, A_fd, atol=1e-9)


@pytest.mark.parametrize("k", range(len(STATES)))
def test_dependent_rates_and_crank_jacobian(platform, params, k):
    u, u_dot, _ = STATES[k]
    assert _rel(platform.dependent_rates(u, u_dot), nr.dependent_rates(params, u, u_dot)) < REL
    assert _rel(platform.crank_jacobian(u), nr.crank_jacobian(params, u)) < REL


# ------------------------------------------------------------------------------------------
# Dynamics
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("k", range(len(STATES)))
def test_reduced_dynamics(platform, params, k):
    u, u_dot, _ = STATES[k]
    M, h, B = platform.reduced_dynamics(u, u_dot)
    M_ref, h_ref, B_ref = nr.reduced_dynamics(params, u, u_dot)
    assert _rel(M, M_ref) < REL
    assert _rel(h, h_ref) < REL
    assert _rel(B, B_ref) < REL


@pytest.mark.parametrize("k", range(len(STATES)))
def test_full_dynamics(platform, params, k):
    u, u_dot, _ = STATES[k]
    q = nr.inverse_kinematics(params, u)
    q_dot = np.concatenate([u_dot, nr.dependent_rates(params, u, u_dot)])
    for name, got, want in zip(
        ("M", "h", "B", "Adot qdot"),
        platform.full_dynamics(q, q_dot),
        nr.full_dynamics(params, q, q_dot),
        strict=True,
    ):
        assert _rel(got, want) < REL, name


@pytest.mark.parametrize("k", range(len(STATES)))
def test_inverse_and_forward_dynamics(platform, params, k):
    u, u_dot, u_ddot = STATES[k]
    tau = platform.inverse_dynamics(u, u_dot, u_ddot)
    assert _rel(tau, nr.inverse_dynamics(params, u, u_dot, u_ddot)) < REL
    assert (
        _rel(platform.forward_dynamics(u, u_dot, tau), nr.forward_dynamics(params, u, u_dot, tau))
        < REL
    )
    assert _rel(nr.forward_dynamics(params, u, u_dot, tau), u_ddot) < 1e-9


@pytest.mark.parametrize("k", range(len(STATES)))
def test_energy(platform, params, k):
    u, u_dot, _ = STATES[k]
    T, U = platform.energy(u, u_dot)
    T_ref, U_ref = nr.energy(params, u, u_dot)
    assert pytest.approx(T_ref, rel=REL) == T
    assert pytest.approx(U_ref, rel=REL) == U


def test_static_holding_torques_at_home(platform, params):
    """docs/mechanism.md: equal and negative at home (positive tau pushes the crank tip down)."""
    u = params.home_pose
    tau_ref = nr.inverse_dynamics(params, u, np.zeros(6), np.zeros(6))
    assert np.all(tau_ref < 0)
    np.testing.assert_allclose(tau_ref, tau_ref[0], rtol=1e-12)
    assert _rel(platform.inverse_dynamics(u, np.zeros(6), np.zeros(6)), tau_ref) < REL


def test_reference_work_energy_balance(params):
    """Self-check of the reference: d(T + U)/dt = tau . beta_dot along its own motion.

    With u_ddot from forward dynamics under a constant tau, the power balance holds only if
    Mbar, hbar (velocity products and gravity) and Bbar are mutually consistent.
    """
    u, u_dot, _ = STATES[3]
    tau = np.array([0.3, -0.2, 0.1, -0.4, 0.25, -0.1]) + nr.inverse_dynamics(
        params, u, np.zeros(6), np.zeros(6)
    )
    u_ddot = nr.forward_dynamics(params, u, u_dot, tau)
    J_beta = nr.crank_jacobian(params, u)
    power = tau @ (J_beta @ u_dot)
    h = 1e-4

    def total(s):
        # second-order Taylor path through the state: exact to O(h^3) in E(s)
        us = u + s * u_dot + 0.5 * s * s * u_ddot
        uds = u_dot + s * u_ddot
        return sum(nr.energy(params, us, uds))

    dE = (total(h) - total(-h)) / (2 * h)
    assert dE == pytest.approx(power, rel=1e-6, abs=1e-9)


def test_reference_mass_matrix_is_symmetric_positive_definite(params):
    for u, u_dot, _ in STATES:
        M, _, _ = nr.reduced_dynamics(params, u, u_dot)
        np.testing.assert_allclose(M, M.T, atol=1e-15)
        assert np.min(np.linalg.eigvalsh(M)) > 0


def test_modified_platform_agrees(platform):
    """The parameters flow through: a heavier, off-centre platform, other link inertias."""
    p = platform.copy()
    p.platform_mass = 5.0
    p.platform_com = [0.01, -0.005, 0.02]
    p.platform_inertia = np.array([[0.03, 0.001, 0.0], [0.001, 0.035, -0.002], [0.0, -0.002, 0.06]])
    p.rod_inertia = [2e-6, 5e-4, 4.99e-4]
    p.crank_com = 0.07
    params = nr.Params.from_platform(p)
    for u, u_dot, _ in STATES[:3]:
        M, h, B = p.reduced_dynamics(u, u_dot)
        M_ref, h_ref, B_ref = nr.reduced_dynamics(params, u, u_dot)
        assert _rel(M, M_ref) < REL
        assert _rel(h, h_ref) < REL
        assert _rel(B, B_ref) < REL
        assert _rel(p.energy(u, u_dot), nr.energy(params, u, u_dot)) < REL


# ------------------------------------------------------------------------------------------
# Closed loop: NumPy RK4 + ZOH CTC against hp.simulate
# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def numpy_run(params):
    g = np.array(TABLE_III_CTC["path1"])
    return nr.simulate_ctc(params, g[0::2], g[1::2], t_span=0.5, dt=1e-3)


def test_closed_loop_equals_hexapilot(platform, numpy_run):
    g = np.array(TABLE_III_CTC["path1"])
    res = hp.simulate(
        platform, hp.CTC(platform, g[0::2], g[1::2]), hp.trajectory("path1"), t_span=0.5, hold=True
    )
    assert res.status == "ok"
    np.testing.assert_allclose(res.t, numpy_run["t"], rtol=0, atol=1e-12)
    for key in ("u_d", "u_d_dot", "u_d_ddot"):
        assert _rel(getattr(res, key), numpy_run[key]) < 1e-12, key
    for key in ("u", "u_dot", "u_ddot", "tau"):
        assert _rel(getattr(res, key), numpy_run[key]) < 1e-9, key
    assert res.cost == pytest.approx(numpy_run["cost"], rel=1e-9)


def test_cost_rules():
    """Eq. 39's quadrature on a known integrand: |a_d - a| = 1 + t, weights [1, 0, ...]."""
    dt, n = 0.01, 100
    t = dt * np.arange(n + 1)
    a_d = np.zeros((n + 1, 6))
    a = np.zeros((n + 1, 6))
    a[:, 0] = -(1.0 + t)
    w = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    # exact integral over [0, 1] is 1.5; the left rule misses dt/2 of the slope
    assert nr.cost_eq39(a_d, a, dt, w, rule="trapezoid") == pytest.approx(1.5, rel=1e-13)
    assert nr.cost_eq39(a_d, a, dt, w, rule="left") == pytest.approx(1.5 - dt / 2, rel=1e-13)
    with pytest.raises(ValueError, match="rule"):
        nr.cost_eq39(a_d, a, dt, w, rule="simpson")


def test_closed_loop_reference_is_sensible(numpy_run, params):
    """CTC with an exact model: u_ddot = u_ddot_d + Kv e_dot + Kp e at every sample."""
    g = np.array(TABLE_III_CTC["path1"])
    kv, kp = g[0::2], g[1::2]
    e = numpy_run["u_d"] - numpy_run["u"]
    e_dot = numpy_run["u_d_dot"] - numpy_run["u_dot"]
    np.testing.assert_allclose(
        numpy_run["u_ddot"], numpy_run["u_d_ddot"] + kv * e_dot + kp * e, rtol=0, atol=1e-9
    )
    # from rest, the initial z-velocity error 0.1 pi m/s decays with the z gains
    assert 1e-3 < np.max(np.abs(e[:, 2])) < 5e-3
    assert np.max(np.abs(e[:, [0, 1, 3, 4, 5]])) < 1e-12
    assert numpy_run["cost"] > 0


def test_bench_compare_smoke(capsys):
    """bench/bench_compare.py runs (briefly) and prints its table: it cannot rot."""
    spec = importlib.util.spec_from_file_location(
        "bench_compare", _REF_PATH.parents[2] / "bench" / "bench_compare.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--quick", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "| hexapilot `simulate` (C++ loop) |" in out
    assert "NumPy reference" in out
