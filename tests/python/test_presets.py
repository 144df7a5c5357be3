"""Platform presets: "prototype" (what Platform() gives) and "full_scale", a consistently scaled
rotary 6-RSU; the full-scale one passes the physics checks the C++ tests make on the prototype.
The preset record (washout, controller, limits) through the bindings: the name a platform
keeps, the limits and the leg margins.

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
    """The physics below on the full-scale preset: the prototype's (Platform()) is proven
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
    a, b = hp.Platform.preset("prototype"), hp.Platform()
    for name in hp.Platform.parameter_names:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.to_dict() == b.to_dict()


def test_full_scale_is_the_prototype_scaled_with_a_cockpit_payload():
    f, q = hp.Platform.preset("full_scale"), hp.Platform()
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
    rp = workspace_ranges(hp.Platform(), tol=1e-5)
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


def test_each_preset_has_its_record_and_default_washout():
    from hexapilot import cueing as cu

    for name in PRESETS:
        rec = hp.Preset(name)
        assert (rec.name, rec.controller) == (name, "ctc")
        np.testing.assert_array_equal(rec.controller_genes, [60.0, 900.0] * 6)
        p = hp.Platform.preset(name)
        assert p.preset_name == name
        want = rec.washout.to_vector()
        np.testing.assert_array_equal(cu.default_washout(p).to_vector(), want)
        np.testing.assert_array_equal(cu.default_washout(name).to_vector(), want)
        c = cu.default_controller(p)
        assert c.kind == "ctc"
        np.testing.assert_array_equal(c.genes, rec.controller_genes)
    # The full-scale washout differs from the prototype's in exactly docs/cueing.md's fields.
    full, proto = hp.Preset("full_scale").washout, hp.Preset("prototype").washout
    names = cu.ClassicalWashout.parameter_names
    differ = {
        n.rsplit("_", 1)[0] for n, a, b in zip(names, full.to_vector(), proto.to_vector()) if a != b
    }
    assert differ == {"force_scale", "force_limit", "hp_frequency", "hp_break", "tilt"}
    assert full.tilt_limit == pytest.approx(np.radians(15.0))
    np.testing.assert_array_equal(proto.to_vector(), cu.ClassicalWashout().to_vector())
    for bad in (lambda: hp.Preset("huge"), lambda: cu.default_washout("huge")):
        with pytest.raises(hp.ParameterError, match=r"huge.*full_scale") as e:
            bad()
        assert e.value.parameter == "preset"


def test_a_full_scale_platform_with_another_cockpit_keeps_its_name_and_washout(tmp_path):
    """The name travels: attribute changes, copies, dicts, TOML, a scenario's [plant] table;
    nothing compares parameters (before, a 751 kg cockpit got the prototype's washout)."""
    import copy

    from hexapilot import cueing as cu
    from hexapilot.scenario import load_scenario, scenario_from_dict

    f = hp.Platform.preset("full_scale")
    f.platform_mass = 751.0
    sc = load_scenario("path1").to_dict()
    sc["plant"] = {"preset": "full_scale", "platform_mass": 751.0}
    kept = [
        f,
        f.copy(),
        copy.deepcopy(f),
        hp.Platform.from_dict(f.to_dict()),
        hp.Platform.from_dict({"preset": "full_scale", "platform_mass": 751.0}),
        hp.Platform.from_toml(f.to_toml(tmp_path / "f.toml")),
        scenario_from_dict(sc).make_plant(),
    ]
    want = hp.Preset("full_scale").washout.to_vector()
    for q in kept:
        assert (q.preset_name, q.platform_mass) == ("full_scale", 751.0)
        np.testing.assert_array_equal(cu.default_washout(q).to_vector(), want)
        assert q.limits.torque_max == hp.Platform.preset("full_scale").limits.torque_max
    assert 'preset = "full_scale"' in (tmp_path / "f.toml").read_text()
    assert "preset='full_scale'" in repr(f)
    # A dict or update cannot move a platform to another preset.
    for bad in (
        lambda: hp.Platform.from_dict({"preset": "prototype"}, base=f),
        lambda: f.update({"preset": "prototype"}),
        lambda: hp.Platform.from_dict({"preset": 4}),
    ):
        with pytest.raises(hp.ParameterError) as e:
            bad()
        assert e.value.parameter == "preset"
    assert f.preset_name == "full_scale"


# --- limits and leg margins ----------------------------------------------------------------------


@pytest.fixture(scope="module", params=PRESETS)
def each(request):
    """Both presets: the limits and leg margins are new surface, bound here."""
    return hp.Platform.preset(request.param)


def test_limits_are_read_only_values_changed_through_the_platform(tmp_path):
    p = hp.Platform()
    lim = p.limits
    assert (
        list(hp.Limits.names)
        == list(lim.to_dict())
        == [
            "crank_angle_min",
            "crank_angle_max",
            "crank_rate_max",
            "torque_max",
            "rod_angle_max",
            "park_margin",
        ]
    )
    for name in hp.Limits.names:
        assert isinstance(getattr(lim, name), float)
    assert lim.park_pose.shape == (6,) and not lim.park_pose.flags.writeable
    with pytest.raises(AttributeError):
        lim.torque_max = 3.0
    p.limits = {"torque_max": 3.0}
    assert p.limits.torque_max == 3.0 and lim.torque_max != 3.0  # lim is a snapshot
    q = hp.Platform()
    q.limits = p.limits  # a Limits is accepted whole
    assert q.limits.to_dict() == p.limits.to_dict()
    assert p.to_dict()["limits"]["torque_max"] == 3.0
    assert hp.Platform.from_toml(p.to_toml(tmp_path / "p.toml")).limits.torque_max == 3.0
    p.update({"limits": {"crank_rate_max": 2.0}, "platform_mass": 2.0})
    assert (p.limits.crank_rate_max, p.limits.torque_max, p.platform_mass) == (2.0, 3.0, 2.0)


@pytest.mark.parametrize(
    ("values", "field"),
    [
        ({"torque_max": -1.0}, "limits.torque_max"),
        ({"torque_max": float("nan")}, "limits.torque_max"),
        ({"crank_rate_max": 0.0}, "limits.crank_rate_max"),
        ({"crank_angle_max": -1.2}, "limits.crank_angle_max"),  # above home's cranks
        ({"crank_angle_min": -0.5}, "limits.crank_angle_min"),
        ({"rod_angle_max": 0.0}, "limits.rod_angle_max"),
        ({"park_margin": 2.0}, "limits.park_margin"),
        ({"torque_max": "big"}, "limits.torque_max"),
        ({"torque_max": True}, "limits.torque_max"),
        ({"wheels": 4.0}, "limits.wheels"),
    ],
)
def test_a_refused_limit_names_its_field_and_changes_nothing(values, field):
    p = hp.Platform()
    before = p.to_dict()
    with pytest.raises(hp.ParameterError) as e:
        p.limits = values
    assert e.value.parameter == field and field in str(e.value)
    with pytest.raises(hp.ParameterError) as e:
        p.update({"limits": values})
    assert e.value.parameter == field
    assert p.to_dict() == before
    with pytest.raises(TypeError, match="limits must be"):
        p.limits = 3.0


def test_a_mechanism_change_is_checked_against_the_limits():
    """The home pose must keep every crank inside the stops (a limit is not silently broken)."""
    p = hp.Platform()
    with pytest.raises(hp.ParameterError) as e:
        p.home_pose = p.home_pose + [0, 0, -0.25, 0, 0, 0]  # the cranks below the level stop
    assert e.value.parameter == "limits.crank_angle_max"
    p.limits = {"crank_angle_max": 0.5}
    p.home_pose = p.home_pose + [0, 0, -0.2, 0, 0, 0]
    assert p.preset_name == "prototype"


def _rod_ends(p, u, home_q):
    """The two rod ends' misalignments [rad] (6,) each, written from docs/mechanism.md alone:
    q's angles, R_n = Rz(alpha) Ry(beta), R'_n = R_n Rz(gamma) Ry(lambda), rod = R'_n e_x."""
    from hexapilot.rotations import matrix_from_euler, ry, rz

    def rods(q):
        beta, gamma, lam = q[6:12], q[12:18], q[18:24]
        in_crank = [rz(g) @ ry(lm) @ [1.0, 0, 0] for g, lm in zip(gamma, lam)]
        inertial = [rz(a) @ ry(b) @ r for a, b, r in zip(p.crank_axis_angles, beta, in_crank)]
        return np.array(in_crank), np.array(inertial) @ matrix_from_euler(q[3:6])

    c0, p0 = rods(home_q)
    pins = np.array([[0.0, 1, 0] - c[1] * c for c in c0])
    pins /= np.linalg.norm(pins, axis=1)[:, None]
    c1, p1 = rods(p.inverse_kinematics(u))
    lower = np.arcsin(np.abs(np.sum(pins * c1, axis=1)))
    upper = np.arccos(np.clip(np.sum(p0 * p1, axis=1), -1, 1))
    return lower, upper


def test_leg_margins_against_an_independent_route(each):
    rng = np.random.default_rng(7)
    lim = each.limits
    home_q = each.inverse_kinematics(each.home_pose)
    beta0 = home_q[6:12]
    for u in random_poses(each, 20, rng, dx=0.06, da=0.2):
        v = rng.uniform(-0.3, 0.3, 6) * np.r_[[each.radius / 0.15] * 3, [1.0] * 3]
        tau = rng.uniform(-2, 2, 6) * lim.torque_max
        m = each.leg_margins(u, tau, v)
        beta = each.inverse_kinematics(u)[6:12]
        d = beta - beta0
        share = np.where(
            d >= 0, d / (lim.crank_angle_max - beta0), -d / (beta0 - lim.crank_angle_min)
        )
        np.testing.assert_allclose(m.crank_angle, share, rtol=1e-12, atol=1e-14)
        rate = np.abs(each.dependent_rates(u, v)[:6]) / lim.crank_rate_max
        np.testing.assert_allclose(m.crank_rate, rate, rtol=1e-10, atol=1e-14)
        lower, upper = _rod_ends(each, u, home_q)
        np.testing.assert_allclose(m.rod_angle_crank * lim.rod_angle_max, lower, atol=1e-9)
        np.testing.assert_allclose(m.rod_angle_platform * lim.rod_angle_max, upper, atol=1e-7)
        np.testing.assert_allclose(m.torque, np.abs(tau) / lim.torque_max, rtol=1e-15)
        parts = [m.crank_angle, m.crank_rate, m.rod_angle_crank, m.rod_angle_platform, m.torque]
        np.testing.assert_array_equal(m.worst, np.max(parts, axis=0))
        assert m.worst.max() > 0.1  # the check compares something


def test_leg_margins_at_rest_default_and_errors(each):
    tau = each.inverse_dynamics(each.home_pose, np.zeros(6), np.zeros(6))
    m = each.leg_margins(each.home_pose, tau)
    assert m.crank_rate.tolist() == [0.0] * 6 and np.abs(m.crank_angle).max() < 1e-12
    with pytest.raises(hp.WorkspaceError, match="leg"):
        each.leg_margins(each.home_pose + [0, 0, each.radius * 3, 0, 0, 0], tau)
    with pytest.raises(ValueError, match="tau must have shape"):
        each.leg_margins(each.home_pose, np.zeros(5))
    with pytest.raises(ValueError, match="u_dot has a non-finite"):
        each.leg_margins(each.home_pose, tau, [np.nan] * 6)


def test_the_park_pose_settles_every_crank_just_above_the_lower_stop(each):
    lim = each.limits
    q = each.inverse_kinematics(lim.park_pose)
    np.testing.assert_allclose(q[6:12], lim.crank_angle_max - lim.park_margin, atol=1e-9)
    assert lim.park_pose[2] < each.home_pose[2] - each.radius  # well below home
    np.testing.assert_allclose(lim.park_pose[[0, 1, 3, 4, 5]], 0.0, atol=1e-9)  # symmetric layout


@pytest.mark.parametrize(
    "name", ["path1", "path2", "path3", "step", "twist", "pilot", "robustness"]
)
def test_the_prototype_limits_cover_every_shipped_paths_reference(name):
    """docs/mechanism.md, "Limits": the references stay inside the stops and ask at most 1 / 1.5
    of the rate, rod-end and torque limits (their rule: the largest need times 1.5)."""
    from hexapilot.scenario import load_scenario

    sc = load_scenario(name)
    plant, traj = sc.make_plant(), sc.make_trajectory()
    assert plant.preset_name == "prototype"
    angle = rest = 0.0
    for t in np.arange(0.0, sc.t_span, 0.02):
        u, v, a = traj.evaluate(t)
        m = plant.leg_margins(u, plant.inverse_dynamics(u, v, a), v)
        angle = max(angle, m.crank_angle.max())
        rest = max(rest, m.crank_rate.max(), m.rod_angle_crank.max(), m.rod_angle_platform.max())
        rest = max(rest, m.torque.max())
    assert 0.0 < angle < 1.0
    assert 0.05 < rest < 1 / 1.5 + 1e-3
