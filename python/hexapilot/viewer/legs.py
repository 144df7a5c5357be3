"""Each leg's use of its limits, and the colour the viewer draws it in.

A leg's use is the largest of its fractions of the limits (1 = at a limit, above 1 beyond it):
the crank angle's share of the travel from home to the stop on the side it moved to, the crank
rate, both rod ends' misalignment from their home directions, and the torque. The colour goes
from green (at rest at home) through yellow (:data:`WARN`) to red (at a limit and beyond).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from hexapilot.geometry import geometry
from hexapilot.rotations import matrix_from_euler

__all__ = ["COLOURS", "WARN", "leg_colours", "leg_usage"]

#: The use at which a leg turns yellow; at 1 (the limit) it is red.
WARN = 0.7
#: Green, yellow, red (RGB 0-255): a leg's colour at use 0, WARN and 1.
COLOURS = np.array([[40, 170, 60], [235, 190, 0], [220, 30, 30]], dtype=float)


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angles between rows of unit vectors a and b (N, 3) [rad], accurate near 0."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.einsum("ij,ij->i", a, b))


def _rod_directions(platform, q: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each rod's unit direction in its crank's frame, Rz(gamma) Ry(lambda) e_x, and in the
    platform's frame, R_p^T (p_n - crank tip_n) / l'; both (6, 3)."""
    gamma, lam = q[12:18], q[18:24]
    in_crank = np.c_[np.cos(gamma) * np.cos(lam), np.sin(gamma) * np.cos(lam), -np.sin(lam)]
    g = geometry(platform, u)
    R = matrix_from_euler(u[3:6])
    in_platform = (g["platform"] - g["crank_tips"]) @ R / platform.rod_length
    return in_crank, in_platform


def leg_usage(platform, u, u_dot, tau, limits: Mapping[str, float]) -> np.ndarray:
    """Each leg's largest fraction of its limits at one state.

    Parameters
    ----------
    platform : Platform
        The mechanism.
    u, u_dot : array_like (6,)
        Pose and its rate [m, rad, /s].
    tau : array_like (6,)
        Crank torques [N m].
    limits : mapping
        ``crank_angle_min``, ``crank_angle_max`` [rad], ``crank_rate_max`` [rad/s],
        ``torque_max`` [N m], ``rod_angle_max`` [rad].

    Returns
    -------
    ndarray (6,)
        0 at home at rest, 1 at a limit.
    """
    u, u_dot, tau = (np.asarray(a, float) for a in (u, u_dot, tau))
    home = np.asarray(platform.home_pose, float)
    q, q_home = platform.inverse_kinematics(u), platform.inverse_kinematics(home)
    beta, beta_home = q[6:12], q_home[6:12]
    d = beta - beta_home
    crank = np.where(
        d >= 0.0,
        d / (limits["crank_angle_max"] - beta_home),
        -d / (beta_home - limits["crank_angle_min"]),
    )
    rate = np.abs(platform.dependent_rates(u, u_dot)[:6]) / limits["crank_rate_max"]
    rc, rp = _rod_directions(platform, q, u)
    rc0, rp0 = _rod_directions(platform, q_home, home)
    rods = np.maximum(_angle(rc, rc0), _angle(rp, rp0)) / limits["rod_angle_max"]
    torque = np.abs(tau) / limits["torque_max"]
    return np.max(np.vstack([crank, rate, rods, torque]), axis=0)


def leg_colours(usage) -> np.ndarray:
    """The colour of each leg for its use: green at 0, yellow at :data:`WARN`, red from 1.

    Parameters
    ----------
    usage : array_like (6,)
        Each leg's fraction of its limits.

    Returns
    -------
    ndarray (6, 3) of uint8
        RGB.
    """
    x = np.clip(np.asarray(usage, float), 0.0, 1.0)
    lo = np.clip(x / WARN, 0.0, 1.0)[:, None]
    hi = np.clip((x - WARN) / (1.0 - WARN), 0.0, 1.0)[:, None]
    c = np.where(
        (x <= WARN)[:, None],
        COLOURS[0] + lo * (COLOURS[1] - COLOURS[0]),
        COLOURS[1] + hi * (COLOURS[2] - COLOURS[1]),
    )
    return np.round(c).astype(np.uint8)
