"""Export a Platform to MuJoCo (MJCF) and map states between hexapilot and MuJoCo.

The exported model is the same mechanism as hexapilot's Lagrangian model (docs/mechanism.md):

- ``platform``: a free body (free joint ``platform``) whose frame is the platform centre,
  with the platform's mass, centre of mass and full inertia; a site ``platform_joint_<n>`` at
  each platform joint p_n.
- per leg n = 1..6, bodies ``crank_<n>`` and ``rod_<n>``:

  * ``crank_<n>`` sits at the base joint b_n, hinge ``beta_<n>`` about its local y axis, so
    that its frame is R_n = Rz(alpha_n) Ry(beta_n) (Eq. 2);
  * ``rod_<n>`` sits at the crank tip r_n = [l, 0, 0], hinges ``gamma_<n>`` then
    ``lambda_<n>`` in the paper's order, so that its frame is R_n' = R_n Rz(gamma_n)
    Ry(lambda_n) (Eqs. 3-4); a site ``rod_tip_<n>`` at r_n' = [l', 0, 0].

- the 18 loop closures (Eqs. 5-8) as six equality ``connect`` constraints ``loop_<n>``
  between ``rod_tip_<n>`` and ``platform_joint_<n>``, with stiff ``solref``/``solimp``.
- six ``motor`` actuators ``tau_<n>`` on ``beta_<n>``, gear 1: ``ctrl`` is the crank torque
  in N m, positive in +beta (pushing the crank tip down), as hexapilot's tau.
- gravity (0, 0, -g), contacts disabled, geoms purely visual (no mass, no collisions).

MuJoCo joint values are hexapilot's angles: the bodies are placed at the home pose's IK
solution and every hinge's ``ref`` is its home angle, so ``qpos`` of ``beta_<n>`` is beta_n,
and ``mj_resetData`` starts the model at rest at the home pose with closed loops (keyframe
``home`` holds the same state).

Zero principal inertias (the slender links' axial inertias) are raised to a small positive
``axial_inertia`` (default 1e-10 kg m^2, about 2e-7 of the rod's transverse inertia
4.9e-4 kg m^2), because MuJoCo requires positive inertias. It has no effect on static
torques; the crank's axial inertia never enters the dynamics (the crank only turns about
its y axis), and the rod's changes Mbar by about 1e-7 relative (inverse-dynamics
torques by under 1e-7).

Free-joint conventions (MuJoCo): ``qpos[0:3]`` is the platform centre in the world frame,
``qpos[3:7]`` the unit quaternion (w, x, y, z) of R_p; ``qvel[0:3]`` the world-frame linear
velocity of the centre, ``qvel[3:6]`` the angular velocity in the platform (body) frame.
:func:`pose_from_state` and :func:`set_state` convert to and from hexapilot's
u = [X, Y, Z, theta, phi, psi] with R_p = Ry(theta) Rx(phi) Rz(psi) and its rates u_dot.

This module does not import mujoco: the string is plain XML, and the helpers only read and
write ``model``/``data`` arrays.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from hexapilot.rotations import (
    euler_axes,
    euler_from_matrix,
    matrix_from_euler,
    matrix_from_quat,
    quat_from_matrix,
    ry,
    rz,
)

__all__ = [
    "DEFAULT_AXIAL_INERTIA",
    "DEFAULT_SOLIMP",
    "free_joint_from_pose",
    "loop_closure_gaps",
    "pose_from_state",
    "set_state",
    "to_mjcf",
    "write_mjcf",
]

N_LEGS = 6

DEFAULT_AXIAL_INERTIA = 1e-10
"""Floor (kg m^2) for principal inertias: MuJoCo needs them positive, hexapilot's are 0."""

DEFAULT_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
"""Equality-constraint impedance (dmin, dmax, width, midpoint, power): MuJoCo's maximum."""

_INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")


# ------------------------------------------------------------------------------------------
# MJCF writer
# ------------------------------------------------------------------------------------------
def _fmt(values) -> str:
    """Space-separated numbers with round-trip precision."""
    return " ".join(repr(float(v)) for v in np.atleast_1d(values))


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return value


def to_mjcf(
    platform,
    *,
    timestep: float = 1e-3,
    integrator: str = "RK4",
    axial_inertia: float = DEFAULT_AXIAL_INERTIA,
    solref=None,
    solimp=DEFAULT_SOLIMP,
    solver_tolerance: float = 1e-10,
    solver_iterations: int = 100,
    model_name: str = "hexapilot",
) -> str:
    """Write an MJCF (MuJoCo XML) model of the platform's mechanism.

    Parameters
    ----------
    platform : hexapilot.Platform
        The mechanism: geometry, masses, inertias, gravity and home pose are read from it.
    timestep : float, optional
        MuJoCo's ``option/timestep``, s. Default 1e-3 (hexapilot's dt).
    integrator : {"RK4", "Euler", "implicit", "implicitfast"}, optional
        MuJoCo's ``option/integrator``. Default "RK4" (fixed-step classical Runge-Kutta).
    axial_inertia : float, optional
        Floor in kg m^2 for every principal inertia of the cranks and rods; MuJoCo needs
        them positive and hexapilot's slender links have zero axial inertia. Default 1e-10.
    solref : tuple of 2 float, optional
        Equality-constraint ``solref`` (time constant in s, damping ratio). Default
        (2 * timestep, 1.0): the stiffest MuJoCo allows at this step (``refsafe``).
    solimp : tuple of 5 float, optional
        Equality-constraint ``solimp`` (dmin, dmax, width, midpoint, power). Default
        (0.9999, 0.9999, 0.001, 0.5, 2): MuJoCo's highest impedance, a near-hard constraint.
    solver_tolerance : float, optional
        ``option/tolerance`` of the constraint solver (Newton). Default 1e-10.
    solver_iterations : int, optional
        ``option/iterations``. Default 100.
    model_name : str, optional
        ``mujoco/@model``.

    Returns
    -------
    str
        The MJCF document. Load it with ``mujoco.MjModel.from_xml_string``.

    Raises
    ------
    ValueError
        On a non-positive timestep or axial inertia, an unknown integrator, a malformed
        solref/solimp, or a home pose outside the workspace (hexapilot.WorkspaceError).

    Notes
    -----
    Hinge ``qpos`` values are hexapilot's angles (beta_n, gamma_n, lambda_n), and the
    model's reference configuration (``qpos0``, keyframe ``home``) is the IK solution at
    ``platform.home_pose``. Actuator n is ``ctrl[n]`` = tau_n, N m, about the crank axis.
    """
    timestep = _check_positive("timestep", timestep)
    axial_inertia = _check_positive("axial_inertia", axial_inertia)
    if integrator not in _INTEGRATORS:
        raise ValueError(f"integrator must be one of {_INTEGRATORS}, got {integrator!r}")
    if solref is None:
        solref = (2.0 * timestep, 1.0)
    solref = np.asarray(solref, dtype=float)
    solimp = np.asarray(solimp, dtype=float)
    if solref.shape != (2,) or not np.all(np.isfinite(solref)):
        raise ValueError(f"solref must be 2 finite numbers, got {solref.tolist()}")
    if solimp.shape != (5,) or not np.all(np.isfinite(solimp)):
        raise ValueError(f"solimp must be 5 finite numbers, got {solimp.tolist()}")
    solver_tolerance = _check_positive("solver_tolerance", solver_tolerance)
    if int(solver_iterations) < 1:
        raise ValueError(f"solver_iterations must be >= 1, got {solver_iterations!r}")
    options = f'timestep="{timestep!r}" integrator="{integrator}"'
    solver = (int(solver_iterations), solver_tolerance)
    # The home configuration: bodies are placed there, hinge refs are its angles.
    q0 = np.asarray(platform.inverse_kinematics(platform.home_pose), dtype=float)
    lines = _header(platform, model_name, options, solver, solref, solimp, axial_inertia)
    lines += _platform_body(platform)
    for n in range(N_LEGS):
        lines += _leg_bodies(platform, n, q0, axial_inertia)
    lines.append("  </worldbody>")
    lines += _constraints_actuators_keyframe(q0)
    return "\n".join(lines)


def _header(platform, model_name, options, solver, solref, solimp, axial_inertia) -> list[str]:
    """The model's header: compiler, options, defaults, the base."""
    b = np.asarray(platform.base_joints, dtype=float)
    g = float(platform.gravity)
    iterations, tolerance = solver
    return [
        f'<mujoco model="{model_name}">',
        "  <!-- Written by hexapilot.mjcf.to_mjcf: the 6-RSU platform of docs/mechanism.md.",
        "       qpos of beta_n/gamma_n/lambda_n are hexapilot's angles (rad); ctrl = crank",
        "       torques tau_n (N m); qpos0 and keyframe 'home' are the home pose at rest.",
        f"       Zero principal link inertias raised to {axial_inertia!r} kg m^2. -->",
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option {options} gravity="0 0 {-g!r}"'
        f' solver="Newton" iterations="{iterations}"'
        f' tolerance="{tolerance!r}">',
        '    <flag contact="disable"/>',
        "  </option>",
        "  <default>",
        '    <geom contype="0" conaffinity="0" group="1"/>',
        f'    <equality solref="{_fmt(solref)}" solimp="{_fmt(solimp)}"/>',
        "  </default>",
        '  <visual><global offwidth="1280" offheight="960"/></visual>',
        "  <worldbody>",
        '    <light pos="0 0 2" dir="0 0 -1"/>',
        '    <geom name="base" type="cylinder" pos="0 0 -0.005" size="'
        f'{_fmt([1.2 * np.max(np.hypot(b[:, 0], b[:, 1])), 0.005])}" rgba="0.5 0.5 0.5 1"/>',
    ]


def _platform_body(platform) -> list[str]:
    """The platform: a free body at the home pose, with a site at each platform joint."""
    pj = np.asarray(platform.platform_joints, dtype=float)
    I_p = np.asarray(platform.platform_inertia, dtype=float)
    com_p = np.asarray(platform.platform_com, dtype=float)
    mp = float(platform.platform_mass)
    u0 = np.asarray(platform.home_pose, dtype=float)
    quat_p0 = quat_from_matrix(matrix_from_euler(u0[3:]))
    radius = float(np.mean(np.hypot(pj[:, 0], pj[:, 1])))
    lines = [
        f'    <body name="platform" pos="{_fmt(u0[:3])}" quat="{_fmt(quat_p0)}">',
        '      <freejoint name="platform"/>',
        f'      <inertial pos="{_fmt(com_p)}" mass="{mp!r}" fullinertia="'
        f'{_fmt([I_p[0, 0], I_p[1, 1], I_p[2, 2], I_p[0, 1], I_p[0, 2], I_p[1, 2]])}"/>',
        f'      <geom name="platform" type="cylinder" size="{_fmt([radius, 0.004])}"'
        ' rgba="0.2 0.4 0.8 0.8"/>',
    ]
    for n in range(N_LEGS):
        lines.append(
            f'      <site name="platform_joint_{n + 1}" pos="{_fmt(pj[n])}" size="0.008"/>'
        )
    lines.append("    </body>")
    return lines


def _leg_bodies(platform, n: int, q0: np.ndarray, axial_inertia: float) -> list[str]:
    """Leg n's crank and rod bodies, placed at the home configuration q0."""
    b = np.asarray(platform.base_joints, dtype=float)
    alpha = np.asarray(platform.crank_axis_angles, dtype=float)
    l, lr = float(platform.crank_length), float(platform.rod_length)
    c, cr = float(platform.crank_com), float(platform.rod_com)
    m, mr = float(platform.crank_mass), float(platform.rod_mass)
    I_c = np.maximum(np.asarray(platform.crank_inertia, dtype=float), axial_inertia)
    I_r = np.maximum(np.asarray(platform.rod_inertia, dtype=float), axial_inertia)
    beta0, gamma0, lam0 = q0[6:12], q0[12:18], q0[18:24]
    link_r = 0.006  # visual radius of the links, m
    k = n + 1
    # crank frame at home: Rz(alpha) Ry(beta0); hinge about local y, ref beta0
    quat_c = quat_from_matrix(rz(alpha[n]) @ ry(beta0[n]))
    # rod frame at home relative to the crank: Rz(gamma0) Ry(lambda0). MuJoCo applies a
    # body's joints in order, each about its axis in the body frame after the previous
    # joints, starting from that home frame: gamma's axis z of Rz(gamma0) is
    # Ry(lambda0)^T e_z in it, so that the frame is Rz(gamma) Ry(lambda) for all angles.
    quat_r = quat_from_matrix(rz(gamma0[n]) @ ry(lam0[n]))
    gamma_axis = ry(lam0[n]).T @ np.array([0.0, 0.0, 1.0])
    return [
        f'    <body name="crank_{k}" pos="{_fmt(b[n])}" quat="{_fmt(quat_c)}">',
        f'      <joint name="beta_{k}" type="hinge" axis="0 1 0" ref="{_fmt(beta0[n])}"/>',
        f'      <inertial pos="{_fmt([c, 0, 0])}" mass="{m!r}" diaginertia="{_fmt(I_c)}"/>',
        f'      <geom name="crank_{k}" type="capsule" fromto="0 0 0 {l!r} 0 0"'
        f' size="{link_r!r}" rgba="0.8 0.3 0.2 1"/>',
        f'      <body name="rod_{k}" pos="{_fmt([l, 0, 0])}" quat="{_fmt(quat_r)}">',
        "        <!-- gamma turns about the crank frame's z axis, lambda about the rod's y;"
        " axes are in this body's home frame -->",
        f'        <joint name="gamma_{k}" type="hinge" axis="{_fmt(gamma_axis)}"'
        f' ref="{_fmt(gamma0[n])}"/>',
        f'        <joint name="lambda_{k}" type="hinge" axis="0 1 0" ref="{_fmt(lam0[n])}"/>',
        f'        <inertial pos="{_fmt([cr, 0, 0])}" mass="{mr!r}" diaginertia="{_fmt(I_r)}"/>',
        f'        <geom name="rod_{k}" type="capsule" fromto="0 0 0 {lr!r} 0 0"'
        f' size="{0.7 * link_r!r}" rgba="0.9 0.8 0.2 1"/>',
        f'        <site name="rod_tip_{k}" pos="{_fmt([lr, 0, 0])}" size="0.006"/>',
        "      </body>",
        "    </body>",
    ]


def _constraints_actuators_keyframe(q0: np.ndarray) -> list[str]:
    """The 18 loop closures (six connects), the six motors, and the home keyframe."""
    lines = ["  <equality>"]
    for n in range(N_LEGS):
        k = n + 1
        lines.append(
            f'    <connect name="loop_{k}" site1="rod_tip_{k}" site2="platform_joint_{k}"/>'
        )
    lines.append("  </equality>")

    lines.append("  <actuator>")
    for n in range(N_LEGS):
        k = n + 1
        lines.append(f'    <motor name="tau_{k}" joint="beta_{k}" gear="1"/>')
    lines.append("  </actuator>")

    qpos_home = _qpos_from_q(q0)
    lines += [
        "  <keyframe>",
        f'    <key name="home" qpos="{_fmt(qpos_home)}"/>',
        "  </keyframe>",
        "</mujoco>",
        "",
    ]
    return lines


def write_mjcf(platform, path: str | os.PathLike, **options) -> Path:
    """Write :func:`to_mjcf` of ``platform`` to a file, atomically (:func:`hexapilot.io.write_atomic`).

    Parameters
    ----------
    platform : hexapilot.Platform
    path : str or path-like
        Output file (conventionally ``*.xml``); parent directories must exist.
    **options
        Keyword options of :func:`to_mjcf` (timestep, integrator, axial_inertia, solref,
        solimp, solver_tolerance, solver_iterations, model_name).

    Returns
    -------
    pathlib.Path
        The path written.
    """
    from hexapilot.io import write_atomic

    return write_atomic(Path(path), to_mjcf(platform, **options))


# ------------------------------------------------------------------------------------------
# State mapping
# ------------------------------------------------------------------------------------------
def _qpos_from_q(q: np.ndarray) -> np.ndarray:
    """qpos in the exported model's order: platform (7), then beta, gamma, lambda per leg."""
    qpos = np.empty(7 + 3 * N_LEGS)
    qpos[:3] = q[:3]
    qpos[3:7] = quat_from_matrix(matrix_from_euler(q[3:6]))
    for n in range(N_LEGS):
        qpos[7 + 3 * n : 10 + 3 * n] = (q[6 + n], q[12 + n], q[18 + n])
    return qpos


def _check_vector(name: str, value, size: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be numeric, shape ({size},)") from exc
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def free_joint_from_pose(u, u_dot=None, u_ddot=None):
    """MuJoCo free-joint position, velocity and acceleration of a hexapilot pose.

    Parameters
    ----------
    u : array_like, shape (6,)
        [X, Y, Z (m), theta, phi, psi (rad)].
    u_dot : array_like, shape (6,), optional
        Rates (m/s, rad/s); default zero.
    u_ddot : array_like, shape (6,), optional
        Accelerations (m/s^2, rad/s^2); default zero.

    Returns
    -------
    qpos : ndarray, shape (7,)
        Position and quaternion (w, x, y, z).
    qvel : ndarray, shape (6,)
        World linear velocity, body-frame angular velocity omega_b = R_p^T E angle_rates.
    qacc : ndarray, shape (6,)
        World linear acceleration, d omega_b / dt = R_p^T (E angle_acc + alpha_vp), with
        alpha_vp = phi_dot (omega_1 x e_2) + psi_dot (omega_12 x e_3) (the axes turn).
    """
    u = _check_vector("u", u, 6)
    u_dot = np.zeros(6) if u_dot is None else _check_vector("u_dot", u_dot, 6)
    u_ddot = np.zeros(6) if u_ddot is None else _check_vector("u_ddot", u_ddot, 6)
    R = matrix_from_euler(u[3:])
    E = euler_axes(u[3:])
    r = u_dot[3:]
    w1 = r[0] * E[:, 0]
    w12 = w1 + r[1] * E[:, 1]
    alpha_vp = r[1] * np.cross(w1, E[:, 1]) + r[2] * np.cross(w12, E[:, 2])
    qpos = np.concatenate([u[:3], quat_from_matrix(R)])
    qvel = np.concatenate([u_dot[:3], R.T @ E @ r])
    qacc = np.concatenate([u_ddot[:3], R.T @ (E @ u_ddot[3:] + alpha_vp)])
    return qpos, qvel, qacc


def pose_from_state(qpos, qvel=None):
    """hexapilot's pose u and rates u_dot from the platform's free-joint state.

    Parameters
    ----------
    qpos : array_like
        ``data.qpos`` of a model from :func:`to_mjcf` (the first 7 entries are used).
    qvel : array_like, optional
        ``data.qvel`` (the first 6 entries are used).

    Returns
    -------
    u : ndarray, shape (6,)
        [X, Y, Z (m), theta, phi, psi (rad)], R_p = Ry(theta) Rx(phi) Rz(psi).
    u_dot : ndarray, shape (6,)
        Rates (m/s, rad/s); only when ``qvel`` is given.

    Raises
    ------
    ValueError
        At cos(phi) = 0, where the Euler rates are undefined.
    """
    qpos = np.asarray(qpos, dtype=float)
    R = matrix_from_quat(qpos[3:7])
    angles = euler_from_matrix(R)
    u = np.concatenate([qpos[:3], angles])
    if qvel is None:
        return u
    qvel = np.asarray(qvel, dtype=float)
    G = R.T @ euler_axes(angles)  # omega_b = G angle_rates
    if abs(np.cos(angles[1])) < 1e-9:
        raise ValueError(f"Euler rates undefined at phi = {angles[1]!r} rad (gimbal lock)")
    u_dot = np.concatenate([qvel[:3], np.linalg.solve(G, qvel[3:6])])
    return u, u_dot


def _joint_addresses(model):
    """(qpos, qvel) addresses of the free joint and of beta_n, gamma_n, lambda_n."""
    names = ["platform"] + [
        f"{j}_{n + 1}" for j in ("beta", "gamma", "lambda") for n in range(N_LEGS)
    ]
    qadr, vadr = [], []
    for name in names:
        jnt = model.joint(name)
        qadr.append(int(jnt.qposadr[0]))
        vadr.append(int(jnt.dofadr[0]))
    return qadr, vadr


def set_state(model, data, q, q_dot=None) -> None:
    """Set MuJoCo's ``qpos``/``qvel`` from hexapilot coordinates (e.g. an IK solution).

    Parameters
    ----------
    model : mujoco.MjModel
        A model from :func:`to_mjcf`.
    data : mujoco.MjData
        Its data; ``qpos`` and ``qvel`` are written (call ``mj_forward`` afterwards).
    q : array_like, shape (24,)
        [u | beta_1..6 | gamma_1..6 | lambda_1..6], e.g. ``platform.inverse_kinematics(u)``.
    q_dot : array_like, shape (24,), optional
        [u_dot | beta_dot | gamma_dot | lambda_dot], e.g.
        ``np.concatenate([u_dot, platform.dependent_rates(u, u_dot)])``; default zero.
    """
    q = _check_vector("q", q, 24)
    q_dot = np.zeros(24) if q_dot is None else _check_vector("q_dot", q_dot, 24)
    qadr, vadr = _joint_addresses(model)
    qpos_p, qvel_p, _ = free_joint_from_pose(q[:6], q_dot[:6])
    data.qpos[qadr[0] : qadr[0] + 7] = qpos_p
    data.qvel[vadr[0] : vadr[0] + 6] = qvel_p
    for i in range(3 * N_LEGS):
        data.qpos[qadr[1 + i]] = q[6 + i]
        data.qvel[vadr[1 + i]] = q_dot[6 + i]


def loop_closure_gaps(model, data) -> np.ndarray:
    """Loop-closure violations of MuJoCo's state: rod tip minus platform joint, per leg.

    Parameters
    ----------
    model : mujoco.MjModel
        A model from :func:`to_mjcf`.
    data : mujoco.MjData
        With positions computed (after ``mj_forward``, ``mj_kinematics`` or ``mj_step``).

    Returns
    -------
    ndarray, shape (6, 3)
        World-frame gaps in m (zero when the loops are closed).
    """
    gaps = np.empty((N_LEGS, 3))
    for n in range(N_LEGS):
        tip = data.site_xpos[model.site(f"rod_tip_{n + 1}").id]
        joint = data.site_xpos[model.site(f"platform_joint_{n + 1}").id]
        gaps[n] = tip - joint
    return gaps
