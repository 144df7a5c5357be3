"""The platform's motion at the pilot's head: specific force and angular velocity.

For a pose series u = [X Y Z theta phi psi] (notation.md) with R_p = Ry(theta) Rx(phi) Rz(psi)
and omega = E [theta_dot phi_dot psi_dot] (inertial, Eq. A5), a head point h fixed in the
platform's frame moves with

    a_h = X_ddot + alpha x (R_p h) + omega x (omega x (R_p h)),   alpha = E beta_ddot + E_dot beta_dot,

and the pilot feels the specific force f = R_p^T (a_h - g), g = (0, 0, -g), and the angular
velocity R_p^T omega, both in the pilot's frame (the platform's body frame). Computed by the
pipeline's head-motion stage in C++ (cpp/include/hexapilot/cueing.hpp, ``HeadMotion``).
"""

from __future__ import annotations

import numpy as np

from hexapilot import _core

#: The default head point in the platform's frame [m]: above the platform's centre.
DEFAULT_HEAD = (0.0, 0.0, 0.25)


def head_motion(platform, u, u_dot, u_ddot, head=None) -> tuple[np.ndarray, np.ndarray]:
    """Specific force and angular velocity at the head, in the pilot's frame.

    Parameters
    ----------
    platform : Platform
        Supplies gravity [m/s^2].
    u, u_dot, u_ddot : array_like (N, 6)
        Pose, its rate and acceleration [m, rad, /s, /s^2].
    head : array_like (3,), optional
        The head point in the platform's frame [m]; default :data:`DEFAULT_HEAD`.

    Returns
    -------
    specific_force : ndarray (N, 3) [m/s^2]
    angular_velocity : ndarray (N, 3) [rad/s] about the pilot's x (roll), y (pitch), z (yaw)
    """
    u, ud, udd = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (u, u_dot, u_ddot))
    for name, a in (("u", u), ("u_dot", ud), ("u_ddot", udd)):
        if a.ndim != 2 or a.shape[1] != 6 or a.shape[0] != u.shape[0]:
            raise ValueError(f"{name} must have shape ({u.shape[0]}, 6), got {a.shape}")
    h = np.asarray(DEFAULT_HEAD if head is None else head, dtype=float)
    if h.shape != (3,) or not np.all(np.isfinite(h)):
        raise ValueError(f"head must be a finite (3,) point in the platform's frame [m], got {h!r}")
    return _core.head_motion(u, ud, udd, h, platform.gravity)
