"""The platform's drawn geometry: where its joints and crank tips are at a pose, for the
figures (plots/) and the viewer (viewer/) alike.

For a pose u the dependent coordinates come from ``q = platform.inverse_kinematics(u)``;
then, per leg n (docs/mechanism.md):

- base joint b_n = ``platform.base_joints[n]``;
- crank tip b_n + l [cos(alpha_n) cos(beta_n), sin(alpha_n) cos(beta_n), -sin(beta_n)]
  (R_n = Rz(alpha_n) Ry(beta_n) applied to r_n = [l, 0, 0], Eq. 2);
- platform joint r_p + R_p p_n with R_p = Ry(theta) Rx(phi) Rz(psi) (Eq. 1).
"""

from __future__ import annotations

import numpy as np

from hexapilot.rotations import matrix_from_euler

__all__ = ["geometry"]


def geometry(platform, u) -> dict:
    """Points to draw for pose ``u`` (6,): base joints, crank tips, platform joints (6, 3) m,
    the platform centre (3,) and its body x axis (3,), and the crank angles beta (6,) rad.

    Parameters
    ----------
    platform : Platform
        The mechanism drawn.
    u : array_like (6,)
        The pose [m, rad].
    """
    u = np.asarray(u, dtype=float)
    q = platform.inverse_kinematics(u)
    beta = q[6:12]
    b = np.asarray(platform.base_joints, float)
    alpha = np.asarray(platform.crank_axis_angles, float)
    crank = float(platform.crank_length)
    cb = np.cos(beta)
    tips = b + crank * np.c_[np.cos(alpha) * cb, np.sin(alpha) * cb, -np.sin(beta)]
    R = matrix_from_euler(u[3:6])
    p = np.asarray(platform.platform_joints, float)
    top = u[:3] + p @ R.T
    return {
        "base": b,
        "crank_tips": tips,
        "platform": top,
        "center": u[:3].copy(),
        "x_axis": R[:, 0].copy(),
        "beta": beta,
    }
