"""A plain NumPy model of the 6-RSU platform and its CTC closed loop.

This module is written from docs/mechanism.md and the paper's Sections 2-4 alone,
independently of hexapilot's C++ core, the way a careful Python user would write it:
dense NumPy matrices, the legs vectorised where that is natural, no compiled code.
It serves two purposes:

1. the speed baseline of ``bench/bench_compare.py`` (equal work: the same closed-form
   IK, the same reduced Lagrangian model and the same RK4 closed loop as hexapilot), and
2. an independent physics check of hexapilot (``tests/python/test_numpy_reference.py``).

Model (SI units, radians)
-------------------------
Generalized coordinates (Eq. 9, A2)::

    q = [X_p Y_p Z_p theta phi psi | beta_1..6 | gamma_1..6 | lambda_1..6]   (24,)

R_p = Ry(theta) Rx(phi) Rz(psi) (Eq. 1), crank R_n = Rz(alpha_n) Ry(beta_n) (Eq. 2),
rod R_n' = R_n Rz(gamma_n) Ry(lambda_n) (Eqs. 3-4), loop closure (Eqs. 5-8)
f_n = r_p + R_p p_n - b_n - R_n r_n - R_n' r_n' = 0.

Dynamics: every one of the 13 bodies contributes through its centre-of-mass velocity
Jacobian J_v (3, 24) and angular velocity Jacobian J_w (3, 24), both in the inertial frame:

    M = sum m J_v^T J_v + J_w^T I_w J_w                       (from T of Eq. A3)
    h = sum J_v^T m (a_vp + g e_z) + J_w^T (I_w alpha_vp + w x I_w w)

where a_vp, alpha_vp are the velocity-product parts of the body's acceleration and angular
acceleration (Jdot qdot). This is the Lagrangian of Eq. A1-A3 written per body
(d/dt dT/dqdot - dT/dq + dU/dq = M qddot + h). The unreduced equations of motion are

    M qddot + h = B tau + A^T rho           (Eq. 21; B = d beta / d q, (24, 6))

and the reduction (Eqs. 20-24) uses the null-space basis A^c = [I; -A_v^-1 A_u] (24, 6)
with dense matrices:

    Mbar = A^cT M A^c,   hbar = A^cT (h + M [0; c]),   Bbar = A^cT B = J_beta^T,
    c = -A_v^-1 (Adot qdot)   (the velocity-product part of the dependent accelerations).

Closed loop: CTC (Eq. 27) sampled once per step (zero-order hold), the plant (equal to the
model) integrated with the classical fixed-step RK4. The controller's model evaluation at
the start of a step is the plant's first RK4 stage and is computed once (four model
evaluations per step), as hexapilot does. Cost (Eq. 39): integrated over the samples
of sum_n w_n |u_ddot_d,n - u_ddot_n|, with u_ddot at sample k the plant's acceleration
under the torque applied from t_k, w = [1, 1, 1, r, r, r], r = 0.15 m, summed with the
left rectangle rule over the steps (hexapilot's rule; the trapezoid rule is an option of
:func:`cost_eq39`).

Run ``python bench/numpy_reference.py`` for one path-1 run and its timing.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

N_LEGS = 6
N_Q = 24
E_X = np.array([1.0, 0.0, 0.0])
E_Y = np.array([0.0, 1.0, 0.0])
E_Z = np.array([0.0, 0.0, 1.0])


class WorkspaceError(ValueError):
    """A pose the legs cannot reach (|K| > sqrt(a^2 + b^2) for some leg)."""


# ------------------------------------------------------------------------------------------
# Parameters
# ------------------------------------------------------------------------------------------
def _polar(radius: float, angles_deg: list[float]) -> np.ndarray:
    """Points at ``radius`` in the plane z = 0, at the polar angles (degrees). (6, 3) m."""
    a = np.radians(angles_deg)
    return np.column_stack([radius * np.cos(a), radius * np.sin(a), np.zeros_like(a)])


@dataclasses.dataclass
class Params:
    """Geometry and inertia of the mechanism (docs/mechanism.md, SI units).

    Attributes
    ----------
    base_joints : ndarray, shape (6, 3)
        Crank revolute joints b_n in the inertial frame, m.
    crank_axis_angles : ndarray, shape (6,)
        alpha_n of Eq. 2, rad.
    platform_joints : ndarray, shape (6, 3)
        Platform joints p_n in the platform frame, m.
    crank_length, crank_mass, crank_com : float
        l (m), m (kg), distance of the crank's centre of mass from its joint along x_n (m).
    crank_inertia : ndarray, shape (3,)
        Principal inertia about the crank's centre of mass in the crank frame, kg m^2.
    rod_length, rod_mass, rod_com : float
        l' (m), m' (kg), distance of the rod's centre of mass from the crank tip (m).
    rod_inertia : ndarray, shape (3,)
        Principal inertia about the rod's centre of mass in the rod frame, kg m^2.
    platform_mass : float
        m_p, kg.
    platform_com : ndarray, shape (3,)
        Platform centre of mass in the platform frame, m.
    platform_inertia : ndarray, shape (3, 3)
        Platform inertia about its centre of mass in the platform frame, kg m^2.
    gravity : float
        g along -Z, m/s^2.
    home_pose : ndarray, shape (6,)
        u0, m and rad.
    """

    base_joints: np.ndarray
    crank_axis_angles: np.ndarray
    platform_joints: np.ndarray
    crank_length: float
    crank_mass: float
    crank_com: float
    crank_inertia: np.ndarray
    rod_length: float
    rod_mass: float
    rod_com: float
    rod_inertia: np.ndarray
    platform_mass: float
    platform_com: np.ndarray
    platform_inertia: np.ndarray
    gravity: float
    home_pose: np.ndarray

    @classmethod
    def prototype(cls) -> Params:
        """The prototype preset's mechanism, typed in from docs/mechanism.md (not read from hexapilot)."""
        base_deg = [-10.0, 10.0, 110.0, 130.0, 230.0, 250.0]
        l, m = 0.18, 0.039
        lr, mr = 0.30, 0.065
        mp, r = 1.5, 0.15
        return cls(
            base_joints=_polar(0.20, base_deg),
            crank_axis_angles=np.radians(base_deg),
            platform_joints=_polar(0.15, [-50.0, 50.0, 70.0, 170.0, 190.0, 290.0]),
            crank_length=l,
            crank_mass=m,
            crank_com=l / 2,
            crank_inertia=np.array([0.0, m * l**2 / 12, m * l**2 / 12]),
            rod_length=lr,
            rod_mass=mr,
            rod_com=lr / 2,
            rod_inertia=np.array([0.0, mr * lr**2 / 12, mr * lr**2 / 12]),
            platform_mass=mp,
            platform_com=np.zeros(3),
            platform_inertia=np.diag([mp * r**2 / 4, mp * r**2 / 4, mp * r**2 / 2]),
            gravity=9.81,
            home_pose=np.array([0.0, 0.0, 0.346, 0.0, 0.0, 0.0]),
        )

    @classmethod
    def from_platform(cls, platform) -> Params:
        """Copy the parameters of a ``hexapilot.Platform`` (attribute by attribute)."""
        kw = {}
        for f in dataclasses.fields(cls):
            value = getattr(platform, f.name)
            kw[f.name] = np.array(value, dtype=float) if np.ndim(value) else float(value)
        return cls(**kw)


# ------------------------------------------------------------------------------------------
# Rotations
# ------------------------------------------------------------------------------------------
def _rotation(a, i: int, j: int, sign: float) -> np.ndarray:
    """Elementary rotations, shape (..., 3, 3): cos on (i, i), (j, j), sin on (i, j), (j, i)."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    k = 3 - i - j
    R[..., k, k] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -sign * s
    R[..., j, i] = sign * s
    return R


def rot_x(a) -> np.ndarray:
    """Rotation matrices about x, shape (..., 3, 3), for angles of shape (...) in rad."""
    return _rotation(a, 1, 2, 1.0)


def rot_y(a) -> np.ndarray:
    """Rotation matrices about y, shape (..., 3, 3), for angles of shape (...) in rad."""
    return _rotation(a, 0, 2, -1.0)


def rot_z(a) -> np.ndarray:
    """Rotation matrices about z, shape (..., 3, 3), for angles of shape (...) in rad."""
    return _rotation(a, 0, 1, 1.0)


def platform_rotation(angles) -> np.ndarray:
    """R_p = Ry(theta) Rx(phi) Rz(psi) (Eq. 1) for angles = (theta, phi, psi) in rad."""
    theta, phi, psi = angles
    return rot_y(theta) @ rot_x(phi) @ rot_z(psi)


def euler_axes(angles) -> np.ndarray:
    """Inertial-frame axes of the three Euler rotations, as columns, shape (3, 3).

    omega_p = E @ [theta_dot, phi_dot, psi_dot]: E = [e_y, Ry(theta) e_x, Ry Rx(phi) e_z].
    """
    theta, phi, _ = angles
    ry = rot_y(theta)
    return np.column_stack([E_Y, ry @ E_X, ry @ rot_x(phi) @ E_Z])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (shape (..., 3)); several times faster than np.cross."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def _cross_matrix(v: np.ndarray) -> np.ndarray:
    """[v]x such that [v]x w = v x w, for v of shape (..., 3)."""
    z = np.zeros(v.shape[:-1])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack([z, -w, y, w, z, -x, -y, x, z], axis=-1).reshape(v.shape[:-1] + (3, 3))


# ------------------------------------------------------------------------------------------
# Kinematics
# ------------------------------------------------------------------------------------------
def inverse_kinematics(params: Params, u) -> np.ndarray:
    """Closed-form inverse kinematics (docs/mechanism.md's branch, Eqs. 10-14).

    Parameters
    ----------
    params : Params
    u : array_like, shape (6,)
        Pose [X_p, Y_p, Z_p, theta, phi, psi], m and rad.

    Returns
    -------
    q : ndarray, shape (24,)
        [u | beta_1..6 | gamma_1..6 | lambda_1..6], rad.

    Raises
    ------
    WorkspaceError
        If a leg cannot reach (|K| > sqrt(a^2 + b^2)), naming the leg and the excess.
    """
    u = np.asarray(u, dtype=float)
    l, lr = params.crank_length, params.rod_length
    alpha = params.crank_axis_angles
    # d = r_p + R_p p_n - b_n for all legs, (6, 3)
    d = u[:3] + params.platform_joints @ platform_rotation(u[3:]).T - params.base_joints
    a = d[:, 0] * np.cos(alpha) + d[:, 1] * np.sin(alpha)
    b = -d[:, 2]
    K = (np.einsum("ij,ij->i", d, d) + l**2 - lr**2) / (2 * l)
    rho = np.hypot(a, b)
    if np.any(np.abs(K) > rho):
        n = int(np.argmax(np.abs(K) - rho))
        raise WorkspaceError(
            f"pose {u.tolist()} is outside the workspace: leg {n + 1} misses by "
            f"|K| - sqrt(a^2 + b^2) = {abs(K[n]) - rho[n]:.3e} m"
        )
    beta = np.arctan2(b, a) + np.arccos(K / rho)
    # w = R_n^T (d - R_n r_n) / l' = R_n^T d / l' - (l / l') e_x
    Rn = rot_z(alpha) @ rot_y(beta)
    w = (np.einsum("nji,nj->ni", Rn, d) - l * E_X) / lr
    gamma = np.arctan2(w[:, 1], w[:, 0])
    lam = np.arctan2(-w[:, 2], np.hypot(w[:, 0], w[:, 1]))
    return np.concatenate([u, beta, gamma, lam])


class _Frames:
    """Leg and platform frames at q: rotations, axes and link vectors (inertial frame)."""

    def __init__(self, params: Params, q: np.ndarray):
        u = q[:6]
        beta, gamma, lam = q[6:12], q[12:18], q[18:24]
        self.Rp = platform_rotation(u[3:])
        self.E = euler_axes(u[3:])
        self.P = params.platform_joints @ self.Rp.T  # R_p p_n, (6, 3)
        Rz_a = rot_z(params.crank_axis_angles)
        self.Rn = Rz_a @ rot_y(beta)  # crank frames (6, 3, 3)
        Rg = self.Rn @ rot_z(gamma)  # frames after the gamma hinge
        self.Rr = Rg @ rot_y(lam)  # rod frames R_n' (6, 3, 3)
        self.x_n = self.Rn[:, :, 0]  # crank direction
        self.y_n = self.Rn[:, :, 1]  # beta axis (fixed in the base)
        self.z_n = self.Rn[:, :, 2]  # gamma axis
        self.k_n = Rg[:, :, 1]  # lambda axis
        self.x_r = self.Rr[:, :, 0]  # rod direction
        self.crank = params.crank_length * self.x_n  # R_n r_n
        self.rod = params.rod_length * self.x_r  # R_n' r_n'


def loop_closure(params: Params, q) -> np.ndarray:
    """Loop closures f_n = r_p + R_p p_n - b_n - R_n r_n - R_n' r_n' (Eqs. 5-8).

    Returns
    -------
    f : ndarray, shape (18,)
        Leg by leg: [f_1x, f_1y, f_1z, f_2x, ...], m.
    """
    q = np.asarray(q, dtype=float)
    fr = _Frames(params, q)
    f = q[:3] + fr.P - params.base_joints - fr.crank - fr.rod
    return f.reshape(-1)


def constraint_jacobian(params: Params, q) -> np.ndarray:
    """A = d f / d q (Eq. 18), rows leg by leg as in :func:`loop_closure`, shape (18, 24)."""
    q = np.asarray(q, dtype=float)
    fr = _Frames(params, q)
    return _constraint_jacobian(fr)


def _constraint_jacobian(fr: _Frames) -> np.ndarray:
    A = np.zeros((N_LEGS, 3, N_Q))
    A[:, :, 0:3] = np.eye(3)
    # d(R_p p_n)/d angle_i = e_i x (R_p p_n)
    A[:, :, 3:6] = -_cross_matrix(fr.P) @ fr.E
    legs = np.arange(N_LEGS)
    A[legs, :, 6 + legs] = -_cross(fr.y_n, fr.crank + fr.rod)
    A[legs, :, 12 + legs] = -_cross(fr.z_n, fr.rod)
    A[legs, :, 18 + legs] = -_cross(fr.k_n, fr.rod)
    return A.reshape(3 * N_LEGS, N_Q)


def _euler_velocity_products(E, angle_rates):
    """Angular velocity and the velocity-product part of the angular acceleration.

    For a chain of three rotations with inertial-frame axes E[:, i] (each axis fixed in the
    frame that rotates with the rotations before it): omega = E rates, and
    alpha_vp = r_2 (omega_1 x e_2) + r_3 (omega_12 x e_3).
    """
    w1 = angle_rates[..., 0, None] * E[..., 0]
    w12 = w1 + angle_rates[..., 1, None] * E[..., 1]
    w = w12 + angle_rates[..., 2, None] * E[..., 2]
    alpha_vp = angle_rates[..., 1, None] * _cross(w1, E[..., 1]) + angle_rates[
        ..., 2, None
    ] * _cross(w12, E[..., 2])
    return w, alpha_vp


def _full_model(params: Params, q: np.ndarray, q_dot: np.ndarray, fr: _Frames | None = None):
    """M (24, 24), h (24,), A (18, 24) and Adot qdot (18,) at (q, q_dot)."""
    if fr is None:
        fr = _Frames(params, q)
    g = params.gravity
    legs = np.arange(N_LEGS)
    M = np.zeros((N_Q, N_Q))
    h = np.zeros(N_Q)

    # --- platform: omega = E [theta_dot, phi_dot, psi_dot]; CoM at r_p + R_p c
    w_p, alpha_p = _euler_velocity_products(fr.E, q_dot[3:6])
    s = fr.Rp @ params.platform_com
    Jv = np.zeros((3, 6))
    Jv[:, :3] = np.eye(3)
    Jv[:, 3:] = -_cross_matrix(s) @ fr.E
    Jw = np.zeros((3, 6))
    Jw[:, 3:] = fr.E
    I_w = fr.Rp @ params.platform_inertia @ fr.Rp.T
    a_vp = _cross(alpha_p, s) + _cross(w_p, _cross(w_p, s))
    mp = params.platform_mass
    M[:6, :6] += mp * Jv.T @ Jv + Jw.T @ I_w @ Jw
    h[:6] += Jv.T @ (mp * (a_vp + g * E_Z)) + Jw.T @ (I_w @ alpha_p + _cross(w_p, I_w @ w_p))

    # --- leg coordinates (beta_n, gamma_n, lambda_n) and their columns in q
    cols = np.stack([6 + legs, 12 + legs, 18 + legs], axis=1)  # (6, 3)
    rates = q_dot[cols]  # (6, 3)
    axes = np.stack([fr.y_n, fr.z_n, fr.k_n], axis=2)  # (6, 3 xyz, 3 joints)
    w_r, alpha_r = _euler_velocity_products(axes, rates)
    w_c = rates[:, 0, None] * fr.y_n  # crank angular velocity

    # --- cranks: rotation about the fixed axis y_n, CoM at c x_n
    s_c = params.crank_com * fr.x_n
    Jv_c = _cross(fr.y_n, s_c)  # (6, 3): column beta_n
    Ic_w = fr.Rn @ (params.crank_inertia[:, None] * np.swapaxes(fr.Rn, 1, 2))
    a_c = _cross(w_c, _cross(w_c, s_c))
    m = params.crank_mass
    M[6 + legs, 6 + legs] += m * np.einsum("ni,ni->n", Jv_c, Jv_c) + np.einsum(
        "ni,nij,nj->n", fr.y_n, Ic_w, fr.y_n
    )
    h[6 + legs] += np.einsum("ni,ni->n", Jv_c, m * (a_c + g * E_Z)) + np.einsum(
        "ni,ni->n", fr.y_n, _cross(w_c, np.einsum("nij,nj->ni", Ic_w, w_c))
    )

    # --- rods: CoM at b_n + R_n r_n + c' x_n'
    s_r = params.rod_com * fr.x_r
    Jv_r = np.empty((N_LEGS, 3, 3))  # (leg, xyz, joint)
    Jv_r[:, :, 0] = _cross(fr.y_n, fr.crank + s_r)
    Jv_r[:, :, 1] = _cross(fr.z_n, s_r)
    Jv_r[:, :, 2] = _cross(fr.k_n, s_r)
    Ir_w = fr.Rr @ (params.rod_inertia[:, None] * np.swapaxes(fr.Rr, 1, 2))
    a_r = _cross(w_c, _cross(w_c, fr.crank)) + _cross(alpha_r, s_r) + _cross(w_r, _cross(w_r, s_r))
    mr = params.rod_mass
    M_leg = mr * np.einsum("nij,nik->njk", Jv_r, Jv_r) + np.einsum(
        "nij,nik,nkl->njl", axes, Ir_w, axes
    )
    Iw_r = np.einsum("nij,nj->ni", Ir_w, w_r)
    h_leg = np.einsum("nij,ni->nj", Jv_r, mr * (a_r + g * E_Z)) + np.einsum(
        "nij,ni->nj", axes, np.einsum("nij,nj->ni", Ir_w, alpha_r) + _cross(w_r, Iw_r)
    )
    M[cols[:, :, None], cols[:, None, :]] += M_leg
    h[cols] += h_leg

    # --- constraints: A and Adot qdot = d^2 f/dt^2 at zero qddot
    A = _constraint_jacobian(fr)
    w_p_x_P = _cross(w_p, fr.P)
    Adq = (
        _cross(alpha_p, fr.P)
        + _cross(w_p, w_p_x_P)
        - _cross(w_c, _cross(w_c, fr.crank))
        - _cross(alpha_r, fr.rod)
        - _cross(w_r, _cross(w_r, fr.rod))
    ).reshape(-1)
    return M, h, A, Adq


def actuation_matrix() -> np.ndarray:
    """B of Eq. 21 with the sign of M qddot + h = B tau + A^T rho: d beta / d q, (24, 6)."""
    B = np.zeros((N_Q, N_LEGS))
    B[6:12, :] = np.eye(N_LEGS)
    return B


def full_dynamics(params: Params, q, q_dot):
    """Unreduced equations of motion M qddot + h = B tau + A^T rho (Eq. 21).

    Parameters
    ----------
    q, q_dot : array_like, shape (24,)
        Coordinates and their rates (the rates should satisfy A q_dot = 0).

    Returns
    -------
    M : ndarray, shape (24, 24)
    h : ndarray, shape (24,)
        Velocity products and gravity, N or N m.
    B : ndarray, shape (24, 6)
    Adq : ndarray, shape (18,)
        Adot q_dot, m/s^2.
    """
    q = np.asarray(q, dtype=float)
    q_dot = np.asarray(q_dot, dtype=float)
    M, h, _, Adq = _full_model(params, q, q_dot)
    return M, h, actuation_matrix(), Adq


def dependent_rates(params: Params, u, u_dot) -> np.ndarray:
    """[beta_dot | gamma_dot | lambda_dot] = -A_v^-1 A_u u_dot (Eq. 20), shape (18,)."""
    q = inverse_kinematics(params, u)
    A = constraint_jacobian(params, q)
    return -np.linalg.solve(A[:, 6:], A[:, :6] @ np.asarray(u_dot, dtype=float))


def _reduce(params: Params, q: np.ndarray, u_dot: np.ndarray):
    """Mbar, hbar, Bbar (Eq. 24) at the IK solution q and the pose rates u_dot."""
    fr = _Frames(params, q)
    A = _constraint_jacobian(fr)
    A_u, A_v = A[:, :6], A[:, 6:]
    J = -np.linalg.solve(A_v, A_u)  # (18, 6): V_dot = J u_dot (Eq. 20)
    q_dot = np.concatenate([u_dot, J @ u_dot])
    M, h, _, Adq = _full_model(params, q, q_dot, fr)
    c = -np.linalg.solve(A_v, Adq)  # V_ddot = J u_ddot + c
    Ac = np.vstack([np.eye(6), J])  # null-space basis, A Ac = 0 (Eq. 22)
    Mbar = Ac.T @ M @ Ac
    hbar = Ac.T @ (h + M[:, 6:] @ c)
    Bbar = J[:6].T  # Ac^T B = (d beta / d u)^T
    return Mbar, hbar, Bbar


def reduced_dynamics(params: Params, u, u_dot):
    """The reduced model Mbar u_ddot + hbar = Bbar tau (Eq. 24).

    Parameters
    ----------
    u, u_dot : array_like, shape (6,)
        Pose (m, rad) and its rates (m/s, rad/s).

    Returns
    -------
    Mbar : ndarray, shape (6, 6)
    hbar : ndarray, shape (6,)
    Bbar : ndarray, shape (6, 6)
        (d beta / d u)^T.
    """
    q = inverse_kinematics(params, u)
    return _reduce(params, q, np.asarray(u_dot, dtype=float))


def crank_jacobian(params: Params, u) -> np.ndarray:
    """d beta / d u, shape (6, 6)."""
    q = inverse_kinematics(params, u)
    A = constraint_jacobian(params, q)
    return -np.linalg.solve(A[:, 6:], A[:, :6])[:6]


def inverse_dynamics(params: Params, u, u_dot, u_ddot) -> np.ndarray:
    """Crank torques tau (N m) that produce u_ddot at (u, u_dot): Bbar tau = Mbar u_ddot + hbar."""
    Mbar, hbar, Bbar = reduced_dynamics(params, u, u_dot)
    return np.linalg.solve(Bbar, Mbar @ np.asarray(u_ddot, dtype=float) + hbar)


def forward_dynamics(params: Params, u, u_dot, tau) -> np.ndarray:
    """Pose accelerations u_ddot that the crank torques tau (N m) produce at (u, u_dot)."""
    Mbar, hbar, Bbar = reduced_dynamics(params, u, u_dot)
    return np.linalg.solve(Mbar, Bbar @ np.asarray(tau, dtype=float) - hbar)


def energy(params: Params, u, u_dot):
    """Kinetic and potential energy (T, U) in J of all 13 bodies (U = 0 at Z = 0)."""
    u = np.asarray(u, dtype=float)
    u_dot = np.asarray(u_dot, dtype=float)
    q = inverse_kinematics(params, u)
    q_dot = np.concatenate([u_dot, dependent_rates(params, u, u_dot)])
    M, _, _, _ = _full_model(params, q, q_dot)
    T = 0.5 * q_dot @ M @ q_dot
    fr = _Frames(params, q)
    z_p = u[2] + (fr.Rp @ params.platform_com)[2]
    z_c = params.base_joints[:, 2] + params.crank_com * fr.x_n[:, 2]
    z_r = params.base_joints[:, 2] + fr.crank[:, 2] + params.rod_com * fr.x_r[:, 2]
    U = params.gravity * (
        params.platform_mass * z_p + params.crank_mass * z_c.sum() + params.rod_mass * z_r.sum()
    )
    return float(T), float(U)


# ------------------------------------------------------------------------------------------
# Trajectory, controller, closed loop
# ------------------------------------------------------------------------------------------
def path1(t: float, z0: float = 0.346):
    """Path 1 (Eq. 41): z = z0 + 0.1 sin(pi t). Returns u_d, u_d_dot, u_d_ddot, each (6,)."""
    w = math.pi
    u_d = np.array([0.0, 0.0, z0 + 0.1 * math.sin(w * t), 0.0, 0.0, 0.0])
    u_d_dot = np.array([0.0, 0.0, 0.1 * w * math.cos(w * t), 0.0, 0.0, 0.0])
    u_d_ddot = np.array([0.0, 0.0, -0.1 * w * w * math.sin(w * t), 0.0, 0.0, 0.0])
    return u_d, u_d_dot, u_d_ddot


def ctc_torque(Mbar, hbar, Bbar, kv, kp, u, u_dot, u_d, u_d_dot, u_d_ddot) -> np.ndarray:
    """Computed-torque law (Eq. 27): tau = Bbar^-1 (Mbar (u_d_ddot + Kv e_dot + Kp e) + hbar)."""
    e = u_d - u
    e_dot = u_d_dot - u_dot
    return np.linalg.solve(Bbar, Mbar @ (u_d_ddot + kv * e_dot + kp * e) + hbar)


def simulate_ctc(
    params: Params,
    kv,
    kp,
    t_span: float = 0.5,
    dt: float = 1e-3,
    trajectory=path1,
    start=None,
) -> dict:
    """CTC closed loop, zero-order hold, fixed-step RK4; plant and model equal.

    Parameters
    ----------
    params : Params
        Plant and controller model.
    kv, kp : array_like, shape (6,)
        Diagonal gains of Eq. 27, 1/s and 1/s^2.
    t_span : float
        Simulated time, s (rounded to a whole number of steps).
    dt : float
        Step, s.
    trajectory : callable
        ``trajectory(t) -> (u_d, u_d_dot, u_d_ddot)``.
    start : tuple of array_like, optional
        (u, u_dot) at t = 0; default: at rest at the home pose.

    Returns
    -------
    dict
        ``t`` (n+1,), ``u``, ``u_dot``, ``u_ddot``, ``u_d``, ``u_d_dot``, ``u_d_ddot``,
        ``tau`` (n+1, 6), ``cost`` (Eq. 39, left rectangle rule over the steps) and
        ``cost_trapezoid`` (the same integral by the trapezoid rule).
    """
    kv = np.asarray(kv, dtype=float)
    kp = np.asarray(kp, dtype=float)
    n = round(t_span / dt)
    if start is None:
        u = params.home_pose.astype(float).copy()
        u_dot = np.zeros(6)
    else:
        u, u_dot = (np.array(x, dtype=float) for x in start)
    out = {
        k: np.empty((n + 1, 6))
        for k in ("u", "u_dot", "u_ddot", "u_d", "u_d_dot", "u_d_ddot", "tau")
    }
    t = dt * np.arange(n + 1)

    def accel(x_u, x_ud, tau):
        Mbar, hbar, Bbar = reduced_dynamics(params, x_u, x_ud)
        return np.linalg.solve(Mbar, Bbar @ tau - hbar)

    for k in range(n + 1):
        # controller, sampled at t_k; its model evaluation is also the plant's stage 1
        u_d, u_d_dot, u_d_ddot = trajectory(t[k])
        Mbar, hbar, Bbar = reduced_dynamics(params, u, u_dot)
        tau = ctc_torque(Mbar, hbar, Bbar, kv, kp, u, u_dot, u_d, u_d_dot, u_d_ddot)
        a1 = np.linalg.solve(Mbar, Bbar @ tau - hbar)
        for key, val in (
            ("u", u),
            ("u_dot", u_dot),
            ("u_ddot", a1),
            ("u_d", u_d),
            ("u_d_dot", u_d_dot),
            ("u_d_ddot", u_d_ddot),
            ("tau", tau),
        ):
            out[key][k] = val
        if k == n:
            break
        # RK4 with the torque held over [t_k, t_k + dt]
        v1 = u_dot
        v2 = u_dot + 0.5 * dt * a1
        a2 = accel(u + 0.5 * dt * v1, v2, tau)
        v3 = u_dot + 0.5 * dt * a2
        a3 = accel(u + 0.5 * dt * v2, v3, tau)
        v4 = u_dot + dt * a3
        a4 = accel(u + dt * v3, v4, tau)
        u = u + dt / 6.0 * (v1 + 2 * v2 + 2 * v3 + v4)
        u_dot = u_dot + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)

    out["t"] = t
    w = cost_weights(params)
    out["cost"] = cost_eq39(out["u_d_ddot"], out["u_ddot"], dt, w, rule="left")
    out["cost_trapezoid"] = cost_eq39(out["u_d_ddot"], out["u_ddot"], dt, w, rule="trapezoid")
    return out


def cost_weights(params: Params) -> np.ndarray:
    """w_n of Eq. 39: [1, 1, 1, r, r, r], r the mean platform-joint radius (m)."""
    r = float(np.mean(np.hypot(params.platform_joints[:, 0], params.platform_joints[:, 1])))
    return np.array([1.0, 1.0, 1.0, r, r, r])


def cost_eq39(u_d_ddot, u_ddot, dt: float, weights, rule: str = "left") -> float:
    """F = sum_n w_n int |u_ddot_d,n - u_ddot_n| dt over the samples (Eq. 39), in m/s.

    Parameters
    ----------
    u_d_ddot, u_ddot : array_like, shape (n+1, 6)
        Desired and plant accelerations at t_0..t_n (u_ddot at t_k under the torque applied
        from t_k).
    dt : float
        Step, s.
    weights : array_like, shape (6,)
        w_n (1 for translations, m for angles).
    rule : {"left", "trapezoid"}
        "left" (hexapilot's rule): dt * sum over the steps k = 0..n-1 of the integrand at
        t_k. "trapezoid": dt * (sum over all samples - half the first and last).
    """
    g = np.abs(np.asarray(u_d_ddot) - np.asarray(u_ddot)) @ np.asarray(weights)
    if rule == "left":
        return float(dt * g[:-1].sum())
    if rule == "trapezoid":
        return float(dt * (g.sum() - 0.5 * (g[0] + g[-1])))
    raise ValueError(f"rule must be 'left' or 'trapezoid', got {rule!r}")


def main() -> None:
    """One path-1 run with the paper's Table III gains; print cost and steps per second."""
    from hexapilot.paper import TABLE_III_CTC  # the gains only: the model above is our own

    params = Params.prototype()
    genes = np.array(TABLE_III_CTC["path1"])
    kv, kp = genes[0::2], genes[1::2]
    t0 = time.perf_counter()
    res = simulate_ctc(params, kv, kp, t_span=0.5)
    elapsed = time.perf_counter() - t0
    n = len(res["t"]) - 1
    print(
        f"path1, 0.5 s, dt = 1 ms: cost = {res['cost']:.6e}, "
        f"max |e_z| = {np.max(np.abs(res['u_d'][:, 2] - res['u'][:, 2])):.3e} m, "
        f"{n / elapsed:.0f} steps/s"
    )


if __name__ == "__main__":
    main()
