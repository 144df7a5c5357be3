"""The Platform's Python surface: parameters, the binding of kinematics and dynamics, bad input.

The physics is proven on the core (tests/cpp/test_kinematics.cpp, test_dynamics.cpp) and on the
full-scale preset (test_presets.py); here the binding: parameters against docs/mechanism.md,
shapes, the order of q, inputs, copies, TOML and errors that name what is wrong.
"""

import math

import numpy as np
import pytest

import hexapilot as hp


@pytest.fixture(scope="module")
def p():
    return hp.Platform()


# --- parameters -------------------------------------------------------------------------------


def test_default_is_mechanism_md(p):
    deg = np.radians
    base = [-10, 10, 110, 130, 230, 250]
    plat = [-50, 50, 70, 170, 190, 290]
    np.testing.assert_allclose(
        p.base_joints,
        [[0.2 * math.cos(deg(a)), 0.2 * math.sin(deg(a)), 0] for a in base],
        atol=1e-15,
    )
    np.testing.assert_allclose(p.crank_axis_angles, deg(base), atol=1e-15)
    np.testing.assert_allclose(
        p.platform_joints,
        [[0.15 * math.cos(deg(a)), 0.15 * math.sin(deg(a)), 0] for a in plat],
        atol=1e-15,
    )
    assert (p.crank_length, p.crank_mass, p.rod_length, p.rod_mass, p.platform_mass) == (
        0.18,
        0.039,
        0.30,
        0.065,
        1.5,
    )
    assert (p.crank_com, p.rod_com, p.gravity) == (0.09, 0.15, 9.81)
    np.testing.assert_allclose(p.crank_inertia, [0, 0.039 * 0.18**2 / 12, 0.039 * 0.18**2 / 12])
    np.testing.assert_allclose(p.rod_inertia, [0, 0.065 * 0.3**2 / 12, 0.065 * 0.3**2 / 12])
    np.testing.assert_allclose(
        p.platform_inertia, np.diag([1.5 * 0.15**2 / 4, 1.5 * 0.15**2 / 4, 1.5 * 0.15**2 / 2])
    )
    np.testing.assert_allclose(p.home_pose, [0, 0, 0.346, 0, 0, 0])
    assert p.radius == pytest.approx(0.15)
    np.testing.assert_allclose(hp.cost_weights(p), [1, 1, 1, 0.15, 0.15, 0.15])
    assert hp.Platform().platform_mass == hp.Platform().platform_mass


def test_every_parameter_is_a_validated_attribute():
    p = hp.Platform()
    for name in hp.Platform.parameter_names:
        value = getattr(p, name)
        setattr(p, name, value)  # round trip through the setter
        np.testing.assert_array_equal(getattr(p, name), value)
    p.platform_mass = 5.0
    assert p.platform_mass == 5.0
    with pytest.raises(ValueError, match="platform_mass"):
        p.platform_mass = -1.0
    assert p.platform_mass == 5.0  # unchanged on error
    with pytest.raises(ValueError, match="crank_length"):
        p.crank_length = 0.0
    with pytest.raises(ValueError, match=r"cannot reach home_pose: leg 1: .* m longer"):
        p.home_pose = [0, 0, 0.8, 0, 0, 0]  # out of reach
    with pytest.raises(ValueError, match="base_joints must have shape"):
        p.base_joints = np.zeros((5, 3))
    with pytest.raises(TypeError, match="gravity"):
        p.gravity = "strong"
    # Arrays are handed out read-only: writing into a copy would silently change nothing.
    with pytest.raises(ValueError, match="read-only"):
        p.base_joints[0, 2] = 0.01


def test_toml_round_trip_and_unknown_keys(tmp_path):
    p = hp.Platform()
    p.platform_mass = 2.25
    p.platform_com = [0.0, 0.0, 0.02]
    path = p.to_toml(tmp_path / "platform.toml")
    q = hp.Platform.from_toml(path)
    for name in hp.Platform.parameter_names:
        np.testing.assert_array_equal(getattr(q, name), getattr(p, name))
    (tmp_path / "bad.toml").write_text("[platform]\nplatform_mas = 2.0\n")
    with pytest.raises(ValueError, match="platform_mas"):
        hp.Platform.from_toml(tmp_path / "bad.toml")
    (tmp_path / "neg.toml").write_text("[platform]\nrod_mass = -2.0\n")
    with pytest.raises(ValueError, match="rod_mass"):
        hp.Platform.from_toml(tmp_path / "neg.toml")


# --- kinematics and dynamics through the binding ----------------------------------------------
# The physics (loop closure at random poses, forward kinematics, the Jacobian and the crank
# Jacobian against finite differences, Mbar against the dense projection, hbar as Lagrange's
# equations, energy, free motion, virtual work and symmetry) is proven on the core by
# tests/cpp/test_kinematics.cpp and test_dynamics.cpp, and on the full-scale preset by
# test_presets.py. What the binding adds is checked here: shapes and dtypes, the order of q
# (Eq. 9) and of the partitions, the units of docs/mechanism.md, inputs of every sequence type,
# fresh output arrays, and that two bindings of one quantity agree.


def test_home_angles_in_the_order_of_q(p):
    """q = [u | beta 1..6 | gamma 1..6 | lambda 1..6] in radians: docs/mechanism.md's home angles
    (in degrees there) land in their slots."""
    q = np.degrees(p.inverse_kinematics(p.home_pose))
    np.testing.assert_allclose(q[6:12], -51.636, atol=1e-3)
    np.testing.assert_allclose(q[12:18], [-68.243, 68.243] * 3, atol=1e-3)
    np.testing.assert_allclose(q[18:24], -69.754, atol=1e-3)


def test_kinematics_shapes_inputs_and_copies(p):
    u = p.home_pose + np.array([0.01, -0.02, 0.03, 0.05, -0.04, 0.1])
    q = p.inverse_kinematics(list(u))  # any sequence of six numbers
    assert q.shape == (24,) and q.dtype == np.float64 and q.flags.c_contiguous
    np.testing.assert_array_equal(q[:6], u)  # q starts with u itself
    closure = p.loop_closure(q)
    assert closure.shape == (18,) and np.abs(closure).max() < 1e-12
    fk = p.forward_kinematics(tuple(q[6:12]))
    assert fk.shape == (6,)
    np.testing.assert_allclose(fk, u, atol=1e-11)
    np.testing.assert_allclose(p.forward_kinematics(q[6:12], guess=u + 0.001), u, atol=1e-11)
    q[:] = 0.0  # an output is the caller's own array: the next call is unaffected
    np.testing.assert_array_equal(p.inverse_kinematics(u)[:6], u)


def test_jacobian_partitions_follow_the_order_of_q(p):
    """Eq. 20 with A_u = the first six columns of A and V = [beta | gamma | lambda]: the binding's
    constraint_jacobian, dependent_rates and crank_jacobian describe the same layout."""
    u = p.home_pose + np.array([-0.02, 0.01, 0.02, -0.05, 0.08, -0.1])
    u_dot = np.array([0.1, -0.2, 0.15, 0.3, -0.1, 0.2])
    q = p.inverse_kinematics(u)
    A = p.constraint_jacobian(q)
    assert A.shape == (18, 24) and A.dtype == np.float64
    V_dot = -np.linalg.solve(A[:, 6:], A[:, :6] @ u_dot)
    rates = p.dependent_rates(u, u_dot)
    assert rates.shape == (18,)
    np.testing.assert_allclose(rates, V_dot, atol=1e-12)
    J = p.crank_jacobian(u)
    assert J.shape == (6, 6)
    np.testing.assert_allclose(J @ u_dot, V_dot[:6], atol=1e-12)  # beta_dot = J u_dot


def test_dynamics_shapes_argument_order_and_the_two_models_agree(p):
    """reduced_dynamics, full_dynamics, inverse/forward dynamics and energy at one pose: their
    shapes, the order of their arguments (a round trip), and Mbar, Bbar from the full model's
    layout (one dense projection, so that q's order and the full model's agree)."""
    u = p.home_pose + np.array([0.015, 0.01, -0.02, 0.04, 0.06, -0.08])
    v, a = np.array([0.2, -0.1, 0.1, -0.3, 0.2, 0.1]), np.array([1.0, -2.0, 0.5, 2.0, -1.0, 3.0])
    Mbar, hbar, Bbar = p.reduced_dynamics(u, v)
    assert Mbar.shape == (6, 6) and hbar.shape == (6,) and Bbar.shape == (6, 6)
    np.testing.assert_allclose(Bbar, p.crank_jacobian(u).T, atol=1e-12)
    q = p.inverse_kinematics(u)
    A = p.constraint_jacobian(q)
    Ac = np.vstack([np.eye(6), -np.linalg.solve(A[:, 6:], A[:, :6])])  # A Ac = 0
    M, h, B, Adq = p.full_dynamics(q, Ac @ v)
    assert M.shape == (24, 24) and h.shape == (24,) and B.shape == (24, 6) and Adq.shape == (18,)
    np.testing.assert_allclose(Mbar, Ac.T @ M @ Ac, rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(Bbar, Ac.T @ B, atol=1e-12)
    tau = p.inverse_dynamics(u, v, a)
    assert tau.shape == (6,)
    np.testing.assert_allclose(p.forward_dynamics(u, v, tau), a, atol=1e-10)
    T, U = p.energy(u, v)
    assert isinstance(T, float) and isinstance(U, float)
    assert pytest.approx(0.5 * v @ Mbar @ v, rel=1e-13) == T


# --- bad input ---------------------------------------------------------------------------------


def test_workspace_error_names_legs_and_gap(p):
    u = p.home_pose + [0, 0, 0.2, 0, 0, 0]
    with pytest.raises(hp.WorkspaceError, match=r"leg 1: .* 0\.\d+ m longer") as info:
        p.inverse_kinematics(u)
    assert isinstance(info.value, ValueError)
    for n in range(1, 7):
        assert f"leg {n}" in str(info.value)
    with pytest.raises(hp.WorkspaceError):
        p.reduced_dynamics(u, np.zeros(6))


@pytest.mark.parametrize(
    "call",
    [
        lambda p: p.inverse_kinematics([0, 0, 0.3]),
        lambda p: p.inverse_kinematics(np.zeros((2, 6))),
        lambda p: p.reduced_dynamics(p.home_pose, [0, 0, np.nan, 0, 0, 0]),
        lambda p: p.forward_dynamics(p.home_pose, np.zeros(6), [np.inf] * 6),
        lambda p: p.loop_closure(np.zeros(23)),
        lambda p: p.forward_kinematics(np.zeros(7)),
    ],
)
def test_bad_shapes_and_non_finite_are_value_errors(p, call):
    with pytest.raises(
        ValueError, match=r"(u|u_dot|tau|q|beta) (must have shape|has a non-finite)"
    ):
        call(p)


def test_non_numeric_is_type_error(p):
    with pytest.raises(TypeError, match="u must be an array of numbers"):
        p.inverse_kinematics("home")
    with pytest.raises(TypeError, match="u_dot"):
        p.energy(p.home_pose, {"a": 1})


def test_singular_configuration_raises_with_condition():
    p = hp.Platform()
    legs, bbar = p.condition_numbers(p.home_pose)
    assert np.all(np.isfinite(legs)) and 1 < bbar < 10
    p.condition_limit = legs.max() * 1.0001  # just above home: a tilted pose exceeds it
    tilted = p.home_pose + [0, 0, 0, 0.1, 0.05, 0]
    with pytest.raises(
        hp.SingularConfigurationError, match=r"leg \d's A_vn has condition number"
    ) as info:
        p.reduced_dynamics(tilted, np.zeros(6))
    assert isinstance(info.value, ValueError)
    assert info.value.condition > p.condition_limit


def test_forward_kinematics_failure_is_clear(p):
    with pytest.raises(
        hp.ForwardKinematicsError, match=r"did not converge|another assembly mode|outside"
    ):
        p.forward_kinematics(np.full(6, 1.5))
    with pytest.raises(ValueError, match="max_iterations"):
        p.forward_kinematics(np.zeros(6), max_iterations=0)


def test_copies_are_independent():
    import copy

    p = hp.Platform()
    q = copy.deepcopy(p)
    q.platform_mass = 3.0
    assert p.platform_mass == 1.5 and p.copy().platform_mass == 1.5


# --- whole parameter sets --------------------------------------------------------------------------


def _halved(p):
    """Every length and the home height halved: a consistent mechanism at half the scale."""
    d = p.to_dict()
    out = {
        k: (np.asarray(d[k]) * 0.5).tolist()
        for k in (
            "base_joints",
            "platform_joints",
            "crank_length",
            "crank_com",
            "rod_length",
            "rod_com",
        )
    }
    home = list(d["home_pose"])
    home[2] *= 0.5
    out["home_pose"] = home
    return out


def test_a_coupled_change_of_several_lengths_is_validated_as_a_whole(tmp_path):
    p = hp.Platform()
    half = _halved(p)
    q = hp.Platform.from_dict(half)
    assert q.crank_length == p.crank_length / 2 and q.home_pose[2] == p.home_pose[2] / 2
    # Half the geometry at the same masses: the static torques (m g l) halve.
    tau = p.inverse_dynamics(p.home_pose, np.zeros(6), np.zeros(6))
    tau_half = q.inverse_dynamics(q.home_pose, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(tau_half, tau / 2, rtol=1e-12)
    # A valid Platform saved with to_toml reads back.
    back = hp.Platform.from_toml(q.to_toml(tmp_path / "half.toml"))
    assert back.to_dict() == q.to_dict()
    # update overlays the same set in place.
    p.update(half)
    assert p.to_dict() == q.to_dict()


def test_a_refused_set_leaves_the_platform_unchanged_and_names_the_field():
    p = hp.Platform()
    before = p.to_dict()
    with pytest.raises(hp.ParameterError, match="crank_length") as info:
        p.update({"platform_mass": 3.0, "crank_length": -1.0})
    assert info.value.parameter == "crank_length"
    assert p.to_dict() == before
    with pytest.raises(hp.ParameterError, match="unknown platform parameter 'wheels'"):
        p.update({"wheels": 4})
    with pytest.raises(ValueError, match="platform parameter 'rod_mass'"):
        hp.Platform.from_dict({"rod_mass": "heavy"})
    with pytest.raises(TypeError, match="values must be a mapping"):
        hp.Platform.from_dict([("rod_mass", 1.0)])
    base = hp.Platform.from_dict({"platform_mass": 2.0})
    q = hp.Platform.from_dict({"gravity": 1.62}, base=base)
    assert (q.platform_mass, q.gravity, base.gravity) == (2.0, 1.62, 9.81)


def test_scenario_plant_table_is_validated_as_a_whole():
    from hexapilot.scenario import ScenarioError, load_scenario, scenario_from_dict

    sc = load_scenario("path1")
    d = sc.to_dict()
    d["plant"] = _halved(hp.Platform())
    plant = scenario_from_dict(d).make_plant()
    assert plant.rod_length == 0.15
    d["plant"] = {"platform_mass": -2.0, "gravity": 1.0}
    with pytest.raises(ScenarioError, match=r"plant\.platform_mass"):
        scenario_from_dict(d)


# --- magnitudes and the inertia of a real body ----------------------------------------------------


@pytest.mark.parametrize(
    "name, value",
    [
        ("platform_mass", 1e308),
        ("crank_mass", 1e300),
        ("rod_mass", 1e300),
        ("gravity", 1e308),
        ("platform_com", [0.0, 0.0, 1e308]),
        ("platform_inertia", np.eye(3) * 1e300),
    ],
)
def test_huge_parameters_are_refused_naming_the_limit(name, value):
    p = hp.Platform()
    with pytest.raises(ValueError, match=rf"{name} must .*limit"):
        setattr(p, name, value)
    # Just below the limits the dynamics stay finite (the products the limits bound).
    q = hp.Platform()
    q.update(
        {"platform_mass": 1e9, "platform_inertia": q.platform_inertia * 1e9 / 1.5, "gravity": 1e3}
    )
    M, h, _ = q.reduced_dynamics(q.home_pose, np.full(6, 0.5))
    assert np.isfinite(M).all() and np.isfinite(h).all()


def test_platform_inertia_must_obey_the_triangle_inequality():
    p = hp.Platform()
    c, s = math.cos(0.4), math.sin(0.4)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    with pytest.raises(ValueError, match=r"platform_inertia violates the triangle inequality"):
        p.platform_inertia = R @ np.diag([0.01, 0.01, 0.03]) @ R.T
    p.platform_inertia = np.diag([0.01, 0.01, 0.02])  # a flat disc: the equality holds
