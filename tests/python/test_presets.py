"""Platform presets: "prototype" is the default, "full_scale" a consistently scaled rotary 6-RSU,
and the full-scale one passes the physics checks the C++ tests make on the prototype.

The checks are written scale-free (poses and tolerances in units of the platform's radius and
weight): loop closure and forward kinematics, Mbar against the dense projection and SPD,
static torques against virtual work, energy in free motion, and closed-loop tracking.
"""

import numpy as np
import pytest
from physics_checks import free_fall

import hexapilot as hp
from hexapilot.cueing import workspace_ranges

PRESETS = list(hp.Platform.preset_names)
SCALE = 4.0  # docs/mechanism.md, "Presets": every length of the prototype x4


@pytest.fixture(scope="module", params=["full_scale"])
def p(request):
    """The physics below on the full-scale preset: the prototype's (Platform.default()) is proven
    by the C++ tests (tests/cpp/test_kinematics.cpp, test_dynamics.cpp, test_loop.cpp)."""
    return hp.Platform.preset(request.param)


def random_poses(p, n, rng, dx=0.04, da=0.15):
    """Random reachable poses about home, translations scaled with the platform's size."""
    s = p.radius / 0.15
    out = []
    while len(out) < n:
        u = p.home_pose + np.r_[rng.uniform(-dx * s, dx * s, 3), rng.uniform(-da, da, 3)]
        try:
            p.inverse_kinematics(u)
        except hp.WorkspaceError:
            continue
        out.append(u)
    return out


def total_mass(p):
    return p.platform_mass + 6 * (p.crank_mass + p.rod_mass)


# --- the presets themselves --------------------------------------------------------------------


def test_the_preset_names():
    assert PRESETS == ["prototype", "full_scale"]


def test_prototype_equals_default_in_every_parameter():
    a, b = hp.Platform.preset("prototype"), hp.Platform.default()
    for name in hp.Platform.parameter_names:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.to_dict() == b.to_dict()


def test_full_scale_is_the_prototype_scaled_with_a_cockpit_payload():
    f, q = hp.Platform.preset("full_scale"), hp.Platform.default()
    for name in [
        "base_joints",
        "platform_joints",
        "crank_length",
        "crank_com",
        "rod_length",
        "rod_com",
    ]:
        np.testing.assert_allclose(
            getattr(f, name), SCALE * np.asarray(getattr(q, name)), err_msg=name
        )
    np.testing.assert_allclose(f.home_pose, q.home_pose * [1, 1, SCALE, 1, 1, 1])
    np.testing.assert_array_equal(f.crank_axis_angles, q.crank_axis_angles)
    assert (f.gravity, f.condition_limit) == (q.gravity, q.condition_limit)
    # Inertias from the stated bodies (docs/mechanism.md): slender links, a solid 2.0 x 1.6 x 1.2 m box.
    for link in ("crank", "rod"):
        m, length = getattr(f, f"{link}_mass"), getattr(f, f"{link}_length")
        np.testing.assert_allclose(
            getattr(f, f"{link}_inertia"), [0, m * length**2 / 12, m * length**2 / 12]
        )
    m, (a, b, c) = f.platform_mass, (2.0, 1.6, 1.2)
    assert 500 <= m <= 1000
    np.testing.assert_allclose(
        f.platform_inertia,
        np.diag([m * (b * b + c * c), m * (a * a + c * c), m * (a * a + b * b)]) / 12,
    )
    np.testing.assert_allclose(f.platform_com, [0, 0, 0.5])


def test_full_scale_workspace_is_the_prototypes_scaled():
    """Inverse kinematics is invariant under a uniform scaling of every length: the pure-axis
    ranges scale by 4 in translation and stay equal in rotation (bisection tolerance 1e-4)."""
    rf = workspace_ranges(hp.Platform.preset("full_scale"), tol=1e-5)
    rp = workspace_ranges(hp.Platform.default(), tol=1e-5)
    capped = SCALE * np.abs(rp[:3]) >= 1.0  # the bisection searches 1 m at most (heave down)
    np.testing.assert_allclose(rf[:3][~capped], SCALE * rp[:3][~capped], atol=1e-4)
    np.testing.assert_allclose(np.abs(rf[:3][capped]), 1.0, atol=1e-4)
    np.testing.assert_allclose(rf[3:], rp[3:], atol=1e-4)
    assert 0.3 <= rf[2, 1] <= 0.5  # heave up: a cockpit platform's stroke


def test_an_unknown_preset_is_an_error_naming_it():
    with pytest.raises(
        hp.ParameterError, match=r"unknown platform preset 'huge'.*prototype, full_scale"
    ):
        hp.Platform.preset("huge")


# --- the same physics on every preset ---------------------------------------------------------


def test_loop_closure_and_forward_kinematics(p):
    rng = np.random.default_rng(1)
    for u in random_poses(p, 40, rng):
        q = p.inverse_kinematics(u)
        assert np.abs(p.loop_closure(q)).max() < 1e-12 * p.radius / 0.15
        np.testing.assert_allclose(p.forward_kinematics(q[6:12]), u, atol=1e-10)


def test_mbar_is_the_dense_projection_and_spd(p):
    rng = np.random.default_rng(2)
    for u in random_poses(p, 4, rng):
        u_dot = rng.uniform(-0.3, 0.3, 6)
        q = p.inverse_kinematics(u)
        A = p.constraint_jacobian(q)
        Ac = np.vstack([np.eye(6), -np.linalg.solve(A[:, 6:], A[:, :6])])
        M, _h, B, _ = p.full_dynamics(q, Ac @ u_dot)
        Mbar, _hbar, Bbar = p.reduced_dynamics(u, u_dot)
        np.testing.assert_allclose(Mbar, Ac.T @ M @ Ac, rtol=1e-10, atol=1e-12 * np.abs(Mbar).max())
        np.testing.assert_allclose(Bbar, Ac.T @ B, atol=1e-12)
        np.testing.assert_allclose(Mbar, Mbar.T, atol=1e-12 * np.abs(Mbar).max())
        assert np.all(np.linalg.eigvalsh(Mbar) > 0)


def test_static_torques_against_virtual_work(p):
    home, zero = p.home_pose, np.zeros(6)
    tau0 = p.inverse_dynamics(home, zero, zero)
    np.testing.assert_allclose(tau0, tau0[0], rtol=1e-10)  # the six legs alike, by symmetry
    assert np.all(tau0 < 0)
    eps = 1e-6
    gradU = np.array(
        [
            (p.energy(home + e, zero)[1] - p.energy(home - e, zero)[1]) / (2 * eps)
            for e in np.eye(6) * eps
        ]
    )
    Bbar = p.reduced_dynamics(home, zero)[2]
    np.testing.assert_allclose(Bbar @ tau0, gradU, atol=1e-7 * np.abs(gradU).max())
    # The vertical load lies between the platform's weight and everything's.
    assert p.gravity * p.platform_mass < gradU[2] < p.gravity * total_mass(p)


def test_free_motion_conserves_energy(p):
    s = p.radius / 0.15
    u, v = p.home_pose.copy(), np.array([0.001 * s, -0.002 * s, 0.003 * s, 0.01, -0.02, 0.03])
    T, drift = free_fall(p, u, v)
    # Falling for 0.15 s gains about m g^2 t^2 / 2 of kinetic energy: the test really moves.
    assert 0.1 * total_mass(p) * p.gravity**2 * 0.15**2 / 2 < T
    assert drift < 1e-6 * T


@pytest.mark.parametrize("path", ["path1", "path3"])
def test_exact_model_tracks_at_truncation_level(p, path):
    """CTC with the plant as its model, continuous law, started on the path: e'' + Kv e' + Kp e = 0
    has e = 0; what remains is RK4's truncation error, far below 1e-9 m or rad."""
    traj = hp.trajectory(path, home=p.home_pose)
    u0, v0, _ = traj.evaluate(0.0)
    res = hp.simulate(p, hp.CTC(p, [60.0] * 6, [900.0] * 6), traj, hold=False, start=(u0, v0))
    assert res.ok, res.message
    assert np.abs(res.e).max() < 1e-9
    assert np.ptp(res.u, axis=0).max() > 1e-2  # it moved


def test_each_preset_has_its_default_washout():
    from hexapilot import cueing as cu

    assert set(cu.PRESET_WASHOUTS) == set(PRESETS)
    for name in PRESETS:
        assert cu.platform_preset(hp.Platform.preset(name)) == name
        want = cu.ClassicalWashout(**cu.PRESET_WASHOUTS[name]).to_vector()
        np.testing.assert_array_equal(
            cu.default_washout(hp.Platform.preset(name)).to_vector(), want
        )
        np.testing.assert_array_equal(cu.default_washout(name).to_vector(), want)
    # the full-scale washout really differs; a platform equal to no preset gets the prototype's
    assert np.any(cu.default_washout("full_scale").to_vector() != cu.ClassicalWashout().to_vector())
    other = hp.Platform.from_dict({"platform_mass": 2.0})
    assert cu.platform_preset(other) is None
    np.testing.assert_array_equal(
        cu.default_washout(other).to_vector(), cu.ClassicalWashout().to_vector()
    )
    with pytest.raises(hp.ParameterError, match="huge"):
        cu.default_washout("huge")
