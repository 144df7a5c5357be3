"""The one Python Euler rotation (hexapilot.rotations) against the C++ core's.

The C++ inverse kinematics places platform joint n at r + R_p p_n with its own R_p (Eq. 1)
and solves the crank angles so that every rod has its length. Rebuilding the crank tips
from those angles (Eq. 2) and the platform joints with the Python R_p must then give rods of
exactly the rod length: a different rotation (another order, a sign) would not.
"""

from __future__ import annotations

import numpy as np
import pytest

import hexapilot as hp
from hexapilot.plots.animate import geometry
from hexapilot.rotations import euler_from_matrix, matrix_from_euler, rx, ry, rz

POSES = [
    [0.0, 0.0, 0.0, 0.08, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.08, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.2],
    [0.01, -0.02, 0.01, 0.06, -0.05, 0.15],
]


@pytest.mark.parametrize("offset", POSES)
def test_python_rotation_closes_the_cpp_inverse_kinematics(offset):
    p = hp.Platform()
    u = np.asarray(p.home_pose, float) + np.asarray(offset)
    g = geometry(p, u)  # crank tips from the C++ IK's beta; joints with the Python R_p
    rods = np.linalg.norm(g["platform"] - g["crank_tips"], axis=1)
    np.testing.assert_allclose(rods, p.rod_length, rtol=0, atol=1e-12)


@pytest.mark.parametrize("offset", POSES[:3])
def test_a_wrong_order_would_not_close(offset):
    """The check above can fail: Rz Rx Ry (reversed order) leaves the rods off length."""
    p = hp.Platform()
    u = np.asarray(p.home_pose, float) + np.asarray(offset) + np.array([0, 0, 0, 0.05, 0.05, 0])
    beta = p.inverse_kinematics(u)[6:12]
    alpha = np.asarray(p.crank_axis_angles, float)
    tips = (
        np.asarray(p.base_joints)
        + p.crank_length
        * np.c_[np.cos(alpha) * np.cos(beta), np.sin(alpha) * np.cos(beta), -np.sin(beta)]
    )
    wrong = rz(u[5]) @ rx(u[4]) @ ry(u[3])
    rods = np.linalg.norm(u[:3] + np.asarray(p.platform_joints) @ wrong.T - tips, axis=1)
    assert np.max(np.abs(rods - p.rod_length)) > 1e-6


def test_euler_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(50):
        angles = rng.uniform([-np.pi, -1.4, -np.pi], [np.pi, 1.4, np.pi])
        R = matrix_from_euler(angles)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(euler_from_matrix(R), angles, atol=1e-12)
