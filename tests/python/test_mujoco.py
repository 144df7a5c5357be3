"""MuJoCo as an independent physics engine for hexapilot's mechanism.

The model comes from hexapilot.mjcf.to_mjcf. MuJoCo knows nothing of the reduction of
Eq. 24: it simulates 13 bodies in a kinematic tree (24 dofs) with 18 soft equality
constraints. The checks here:

- the exported geometry: body frames and loop closures at hexapilot's IK solutions;
- state conventions (free-joint quaternion and body-frame angular velocity vs Euler rates);
- inverse dynamics: MuJoCo's mass matrix, bias forces and constraint Jacobian, with the
  constraint forces solved out exactly, give hexapilot's torques (static and moving);
- hexapilot's CTC drives the MuJoCo plant around path 1 as it drives its own plant.
"""

from __future__ import annotations

import numpy as np
import pytest

import hexapilot as hp
from hexapilot import mjcf, rotations

mujoco = pytest.importorskip("mujoco")

PATH1_CTC = np.array(
    [60.55, 916.57, 74.33, 1381.22, 93.49, 2185.08, 38.34, 367.44, 56.77, 805.65, 65.62, 1076.48]
)  # the paper's Table III gains for path 1, (kv1, kp1, ..., kv6, kp6)

# home and a few tilted/shifted poses (m, rad)
POSES = [
    [0.0, 0.0, 0.346, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.346, 0.1, 0.0, 0.0],
    [0.0, 0.0, 0.346, 0.0, -0.12, 0.0],
    [0.0, 0.0, 0.346, 0.0, 0.0, 0.2],
    [0.02, -0.015, 0.37, 0.08, -0.06, 0.1],
    [-0.025, 0.02, 0.32, -0.1, 0.09, -0.15],
]


@pytest.fixture(scope="module")
def platform():
    return hp.Platform()


@pytest.fixture(scope="module")
def model(platform):
    return mujoco.MjModel.from_xml_string(mjcf.to_mjcf(platform))


@pytest.fixture()
def data(model):
    return mujoco.MjData(model)


def _rot(axis: int, a: float) -> np.ndarray:
    """Elementary rotation about x (0), y (1) or z (2), written here for the test."""
    c, s = np.cos(a), np.sin(a)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(3)
    R[i, i] = R[j, j] = c
    R[i, j], R[j, i] = -s, s
    return R


def _full_mass_matrix(model, data) -> np.ndarray:
    M = np.zeros((model.nv, model.nv))
    try:  # MuJoCo >= 3.3: mj_fullM(m, d, dst)
        mujoco.mj_fullM(model, data, M)
    except TypeError:  # older: mj_fullM(m, dst, qM)
        mujoco.mj_fullM(model, M, data.qM)
    return M


def _site_id(model, name: str) -> int:
    return model.site(name).id


def _loop_jacobian(model, data) -> np.ndarray:
    """(18, nv) Jacobian of the rod-tip minus platform-joint positions, from mj_jacSite."""
    J = np.zeros((18, model.nv))
    jp_tip, jp_joint = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for n in range(6):
        mujoco.mj_jacSite(model, data, jp_tip, None, _site_id(model, f"rod_tip_{n + 1}"))
        mujoco.mj_jacSite(model, data, jp_joint, None, _site_id(model, f"platform_joint_{n + 1}"))
        J[3 * n : 3 * n + 3] = jp_tip - jp_joint
    return J


def _crank_dofs(model) -> list[int]:
    return [int(model.joint(f"beta_{n + 1}").dofadr[0]) for n in range(6)]


def mujoco_inverse_dynamics(model, data, platform, u, u_dot, u_ddot):
    """Crank torques by MuJoCo's dynamics, the constraint forces solved out.

    1. State from hexapilot's IK and dependent rates, mj_forward (kinematics, M, bias).
    2. Accelerations: the platform's free-joint qacc from (u, u_dot, u_ddot); the hinge
       accelerations close the loops at acceleration level, from MuJoCo's own site
       accelerations (mj_rnePostConstraint + mj_objectAcceleration), which are affine in
       the hinge accelerations with the loop Jacobian as slope.
    3. M qacc + qfrc_bias = B tau + J_loop^T rho: 24 equations, 6 + 18 unknowns, solved
       exactly.
    """
    q = platform.inverse_kinematics(u)
    q_dot = np.concatenate([u_dot, platform.dependent_rates(u, u_dot)])
    mjcf.set_state(model, data, q, q_dot)
    mujoco.mj_forward(model, data)
    J = _loop_jacobian(model, data)
    _, _, qacc_platform = mjcf.free_joint_from_pose(u, u_dot, u_ddot)
    free = slice(int(model.joint("platform").dofadr[0]), int(model.joint("platform").dofadr[0]) + 6)
    hinges = np.setdiff1d(np.arange(model.nv), np.arange(model.nv)[free])
    qacc = np.zeros(model.nv)
    qacc[free] = qacc_platform
    data.qacc[:] = qacc
    mujoco.mj_rnePostConstraint(model, data)
    gap_acc = np.empty(18)
    a_tip, a_joint = np.empty(6), np.empty(6)
    for n in range(6):
        mujoco.mj_objectAcceleration(
            model, data, mujoco.mjtObj.mjOBJ_SITE, _site_id(model, f"rod_tip_{n + 1}"), a_tip, 0
        )
        mujoco.mj_objectAcceleration(
            model,
            data,
            mujoco.mjtObj.mjOBJ_SITE,
            _site_id(model, f"platform_joint_{n + 1}"),
            a_joint,
            0,
        )
        gap_acc[3 * n : 3 * n + 3] = a_tip[3:] - a_joint[3:]
    qacc[hinges] = -np.linalg.solve(J[:, hinges], gap_acc)
    rhs = _full_mass_matrix(model, data) @ qacc + data.qfrc_bias
    B = np.zeros((model.nv, 6))
    B[_crank_dofs(model), np.arange(6)] = 1.0
    sol = np.linalg.solve(np.hstack([B, J.T]), rhs)
    return sol[:6]


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


# ------------------------------------------------------------------------------------------
# The exported model
# ------------------------------------------------------------------------------------------
def test_model_structure(platform, model):
    assert (model.nq, model.nv, model.nu, model.neq) == (25, 24, 6, 6)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert model.opt.timestep == pytest.approx(1e-3)
    np.testing.assert_allclose(model.opt.gravity, [0.0, 0.0, -platform.gravity])
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert np.all(model.eq_type == mujoco.mjtEq.mjEQ_CONNECT)
    np.testing.assert_allclose(model.eq_solref[:, 0], 2e-3)
    assert np.all(model.eq_solimp[:, :2] >= 0.9999 - 1e-12)
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    total = platform.platform_mass + 6 * (platform.crank_mass + platform.rod_mass)
    assert model.body_mass.sum() == pytest.approx(total, rel=1e-14)
    for n in range(6):
        assert model.actuator_gear[n, 0] == 1.0
        assert model.actuator_trnid[n, 0] == model.joint(f"beta_{n + 1}").id
    # zero axial inertias are floored at the documented value, the rest untouched
    rod = model.body("rod_1").id
    np.testing.assert_allclose(model.body_inertia[rod][1:], platform.rod_inertia[1:], rtol=1e-12)
    assert model.body_inertia[rod][0] == pytest.approx(mjcf.DEFAULT_AXIAL_INERTIA)


def test_reference_configuration_is_home_at_rest(platform, model, data):
    q0 = platform.inverse_kinematics(platform.home_pose)
    for state in ("qpos0", "key"):
        if state == "qpos0":
            mujoco.mj_resetData(model, data)
        else:
            mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(mjcf.pose_from_state(data.qpos), platform.home_pose, atol=1e-15)
        assert data.qpos[model.joint("beta_3").qposadr[0]] == pytest.approx(q0[8], abs=1e-15)
        assert np.max(np.abs(mjcf.loop_closure_gaps(model, data))) < 1e-14


@pytest.mark.parametrize("u", POSES)
def test_frames_and_loop_closure_at_ik(platform, model, data, u):
    """Body frames are Rz(alpha) Ry(beta) and R_n Rz(gamma) Ry(lambda); loops closed."""
    q = platform.inverse_kinematics(u)
    mjcf.set_state(model, data, q)
    mujoco.mj_forward(model, data)
    alpha = platform.crank_axis_angles
    for n in range(6):
        R_n = _rot(2, alpha[n]) @ _rot(1, q[6 + n])
        R_rod = R_n @ _rot(2, q[12 + n]) @ _rot(1, q[18 + n])
        np.testing.assert_allclose(
            data.xmat[model.body(f"crank_{n + 1}").id].reshape(3, 3), R_n, atol=1e-15
        )
        np.testing.assert_allclose(
            data.xmat[model.body(f"rod_{n + 1}").id].reshape(3, 3), R_rod, atol=2e-15
        )
    # MuJoCo's own equality-constraint violation (efc_pos of the 18 connect rows)
    assert data.ne == 18
    assert np.max(np.abs(data.efc_pos[: data.ne])) < 1e-14
    assert np.max(np.abs(mjcf.loop_closure_gaps(model, data))) < 1e-14


def test_bad_options_are_errors(platform):
    with pytest.raises(ValueError, match="timestep"):
        mjcf.to_mjcf(platform, timestep=0.0)
    with pytest.raises(ValueError, match="integrator"):
        mjcf.to_mjcf(platform, integrator="rk45")
    with pytest.raises(ValueError, match="axial_inertia"):
        mjcf.to_mjcf(platform, axial_inertia=-1.0)
    with pytest.raises(ValueError, match="solimp"):
        mjcf.to_mjcf(platform, solimp=(0.9, 0.95))


def test_write_mjcf_round_trip(platform, tmp_path):
    path = mjcf.write_mjcf(
        platform, tmp_path / "hexa.xml", integrator="implicitfast", timestep=5e-4
    )
    m = mujoco.MjModel.from_xml_path(str(path))
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.timestep == pytest.approx(5e-4)
    np.testing.assert_allclose(m.eq_solref[:, 0], 1e-3)


# ------------------------------------------------------------------------------------------
# State conventions
# ------------------------------------------------------------------------------------------
def test_euler_quaternion_round_trip():
    rng = np.random.default_rng(1)
    for _ in range(20):
        angles = rng.uniform(-1.2, 1.2, 3)
        R = rotations.matrix_from_euler(angles)
        np.testing.assert_allclose(
            R, _rot(1, angles[0]) @ _rot(0, angles[1]) @ _rot(2, angles[2]), atol=1e-15
        )
        quat = rotations.quat_from_matrix(R)
        R_mj = np.zeros(9)
        mujoco.mju_quat2Mat(R_mj, quat)
        np.testing.assert_allclose(R_mj.reshape(3, 3), R, atol=1e-15)
        np.testing.assert_allclose(rotations.euler_from_matrix(R), angles, atol=1e-14)


def test_state_mapping_against_mujoco_integration(platform, model, data):
    """u_dot <-> qvel by MuJoCo's own integration of qpos; constraint velocities vanish."""
    u = np.array(POSES[4])
    u_dot = np.array([0.05, -0.03, 0.08, 0.4, -0.3, 0.5])
    q = platform.inverse_kinematics(u)
    q_dot = np.concatenate([u_dot, platform.dependent_rates(u, u_dot)])
    mjcf.set_state(model, data, q, q_dot)
    u_back, u_dot_back = mjcf.pose_from_state(data.qpos, data.qvel)
    np.testing.assert_allclose(u_back, u, atol=1e-15)
    np.testing.assert_allclose(u_dot_back, u_dot, atol=1e-14)
    h = 1e-6
    ends = []
    for sign in (1.0, -1.0):
        qpos = data.qpos.copy()
        mujoco.mj_integratePos(model, qpos, data.qvel, sign * h)
        ends.append(mjcf.pose_from_state(qpos))
    np.testing.assert_allclose((ends[0] - ends[1]) / (2 * h), u_dot, atol=1e-8)
    mujoco.mj_forward(model, data)
    # hexapilot's dependent rates keep MuJoCo's loops closed at velocity level
    assert np.max(np.abs(_loop_jacobian(model, data) @ data.qvel)) < 1e-14


def test_free_joint_acceleration_by_differences():
    """qacc of free_joint_from_pose is d(qvel)/dt along u(t) = u + s u_dot + s^2/2 u_ddot."""
    u = np.array(POSES[5])
    u_dot = np.array([0.1, 0.0, -0.05, 0.7, -0.4, 0.9])
    u_ddot = np.array([1.0, -2.0, 0.5, 3.0, 4.0, -5.0])
    _, _, qacc = mjcf.free_joint_from_pose(u, u_dot, u_ddot)
    h = 1e-5
    v = [
        mjcf.free_joint_from_pose(u + s * u_dot + 0.5 * s * s * u_ddot, u_dot + s * u_ddot)[1]
        for s in (h, -h)
    ]
    np.testing.assert_allclose((v[0] - v[1]) / (2 * h), qacc, atol=1e-8)


def test_actuator_sign(model, data):
    mujoco.mj_resetData(model, data)
    data.ctrl[:] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    mujoco.mj_forward(model, data)
    dof = _crank_dofs(model)
    assert data.qfrc_actuator[dof[0]] == pytest.approx(1.0)
    assert np.count_nonzero(data.qfrc_actuator) == 1


# ------------------------------------------------------------------------------------------
# Dynamics: holding torques and inverse dynamics
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("u", POSES)
def test_static_holding_torques(platform, model, data, u):
    tau_mj = mujoco_inverse_dynamics(model, data, platform, u, np.zeros(6), np.zeros(6))
    tau_hp = platform.inverse_dynamics(u, np.zeros(6), np.zeros(6))
    assert _rel(tau_mj, tau_hp) < 1e-9


def test_static_holding_torques_heavy_payload(platform):
    p = platform.copy()
    p.platform_mass = 5.0
    p.platform_com = [0.01, 0.0, 0.03]
    m = mujoco.MjModel.from_xml_string(mjcf.to_mjcf(p))
    d = mujoco.MjData(m)
    for u in POSES[:3]:
        tau_mj = mujoco_inverse_dynamics(m, d, p, u, np.zeros(6), np.zeros(6))
        assert _rel(tau_mj, p.inverse_dynamics(u, np.zeros(6), np.zeros(6))) < 1e-9


def test_inverse_dynamics_in_motion(platform, model, data):
    """Mass matrix, velocity products and gravity: MuJoCo vs hexapilot while moving.

    The MuJoCo model floors the zero axial inertias at DEFAULT_AXIAL_INERTIA; a copy of the
    platform with the same floors must agree to round-off, and the default one (zero axial
    inertia) to ~1e-7: the floor does not spoil the comparisons.
    """
    floored = platform.copy()
    floored.rod_inertia = np.maximum(platform.rod_inertia, mjcf.DEFAULT_AXIAL_INERTIA)
    floored.crank_inertia = np.maximum(platform.crank_inertia, mjcf.DEFAULT_AXIAL_INERTIA)
    rng = np.random.default_rng(7)
    for u in POSES[1:]:
        u_dot = rng.normal(size=6) * np.array([0.2, 0.2, 0.3, 1.0, 1.0, 1.0])
        u_ddot = rng.normal(size=6) * np.array([2.0, 2.0, 3.0, 10.0, 10.0, 10.0])
        tau_mj = mujoco_inverse_dynamics(model, data, platform, np.array(u), u_dot, u_ddot)
        assert _rel(tau_mj, floored.inverse_dynamics(u, u_dot, u_ddot)) < 1e-9
        assert _rel(tau_mj, platform.inverse_dynamics(u, u_dot, u_ddot)) < 1e-6


def test_forward_dynamics_through_the_soft_constraints(platform, model, data):
    """MuJoCo's own forward step (its constraint solver) at a consistent state.

    Its equality constraints are soft (impedance below 1): accelerations agree with the
    exact reduced model only to about (1 - d) relative, here 1e-4.
    """
    u = np.array(POSES[4])
    u_dot = np.array([0.05, -0.03, 0.08, 0.4, -0.3, 0.5])
    tau = platform.inverse_dynamics(u, u_dot, np.zeros(6)) + np.array(
        [0.2, -0.1, 0.1, 0.0, -0.2, 0.1]
    )
    q = platform.inverse_kinematics(u)
    mjcf.set_state(model, data, q, np.concatenate([u_dot, platform.dependent_rates(u, u_dot)]))
    data.ctrl[:] = tau
    mujoco.mj_forward(model, data)
    u_ddot_hp = platform.forward_dynamics(u, u_dot, tau)
    _, _, qacc_hp = mjcf.free_joint_from_pose(u, u_dot, u_ddot_hp)
    assert _rel(data.qacc[:6], qacc_hp) < 1e-3


# ------------------------------------------------------------------------------------------
# hexapilot's CTC drives the MuJoCo plant
# ------------------------------------------------------------------------------------------
def run_ctc_on_mujoco(model, data, controller, traj, t_span: float):
    """Torques from MuJoCo's state each step (zero-order hold), mj_step with RK4.

    Returns the real errors e = u_d - u (n+1, 6) and the worst loop-closure gap (m).
    """
    dt = model.opt.timestep
    n = round(t_span / dt)
    mujoco.mj_resetData(model, data)
    mujoco.mj_forward(model, data)
    errors = np.empty((n + 1, 6))
    worst_gap = 0.0
    for k in range(n + 1):
        u, u_dot = mjcf.pose_from_state(data.qpos, data.qvel)
        u_d, u_d_dot, u_d_ddot = traj.evaluate(k * dt)
        errors[k] = u_d - u
        worst_gap = max(worst_gap, float(np.max(np.abs(mjcf.loop_closure_gaps(model, data)))))
        if k == n:
            break
        data.ctrl[:] = controller.torque(u, u_dot, u_d, u_d_dot, u_d_ddot)
        mujoco.mj_step(model, data)
    return errors, worst_gap


def test_ctc_tracks_path1_on_mujoco_as_on_hexapilot(platform, model, data):
    t_span = 1.5
    controller = hp.CTC(platform, PATH1_CTC[0::2], PATH1_CTC[1::2])
    traj = hp.trajectory("path1")
    e_mj, worst_gap = run_ctc_on_mujoco(model, data, controller, traj, t_span)
    res = hp.simulate(platform, controller, traj, t_span=t_span, hold=True)
    assert res.ok
    max_mj = np.max(np.abs(e_mj), axis=0)
    max_hp = np.asarray(res.max_error)
    # the z error (from the initial velocity error of path 1) is the same on both plants
    assert max_mj[2] == pytest.approx(max_hp[2], rel=1e-3)
    assert 1e-3 < max_mj[2] < 5e-3
    # the other axes stay at round-off level on both (well below a micrometre / microradian)
    assert np.max(max_mj[[0, 1, 3, 4, 5]]) < 1e-9
    # the whole error history agrees to far below its size
    assert np.max(np.abs(e_mj - res.e)) < 1e-6
    # MuJoCo's soft loops drift, but stay closed to well under a micrometre
    assert worst_gap < 1e-6
