"""The platform in the viewer's 3-D scene (viser), drawn from its own geometry.

The points come from :func:`hexapilot.geometry.geometry` (the platform's inverse
kinematics: base joints, crank tips, platform joints); the top plate, its axes and the head
point are children of one frame node that moves with the pose, so a frame sends the legs'
segments and one pose.
"""

from __future__ import annotations

import numpy as np

from hexapilot.geometry import geometry
from hexapilot.rotations import matrix_from_euler, quat_from_matrix

__all__ = ["PlatformDrawing", "camera_for"]

BASE_COLOUR = (120, 120, 130)
TOP_COLOUR = (70, 110, 200)
HEAD_COLOUR = (240, 120, 20)


def _ring(points: np.ndarray) -> np.ndarray:
    """Segments (N, 2, 3) joining the points in order, closed."""
    return np.stack([points, np.roll(points, -1, axis=0)], axis=1)


def camera_for(platform) -> tuple[np.ndarray, np.ndarray]:
    """A camera position and the point it looks at that frame the platform [m].

    Parameters
    ----------
    platform : Platform
        The mechanism shown.
    """
    r = float(platform.radius)
    z = float(platform.home_pose[2])
    return np.array([3.2 * r, -3.6 * r, 1.0 * z + 2.2 * r]), np.array([0.0, 0.0, 0.45 * z])


class PlatformDrawing:
    """The platform's nodes in a viser scene.

    Parameters
    ----------
    scene : viser SceneApi
        The server's scene (shared by every page) or one page's.
    platform : Platform
        The mechanism drawn.
    head : array_like (3,)
        The head point in the platform's frame [m].
    name : str
        The scene node under which everything is drawn.
    """

    def __init__(self, scene, platform, head, name: str = "/platform"):
        self.platform = platform
        r = float(platform.radius)
        self.thickness = 0.04 * r
        home = np.asarray(platform.home_pose, float)
        g = geometry(platform, home)
        scene.set_up_direction("+z")
        # No environment map (its preparation costs seconds in a software renderer) and no
        # shadows: lines and a thin plate, lit by the default lights.
        scene.configure_environment_map(hdri=None)
        scene.configure_default_lights(enabled=True, cast_shadow=False)
        self.grid = scene.add_grid(
            f"{name}/ground", width=8 * r, height=8 * r, cell_size=r / 2, section_size=2 * r
        )
        self.base = scene.add_line_segments(
            f"{name}/base",
            points=_ring(g["base"]).astype(np.float32),
            colors=BASE_COLOUR,
            thickness=0.6 * self.thickness,
        )
        self.legs = scene.add_line_segments(
            f"{name}/legs",
            points=self._leg_segments(g),
            colors=np.full((12, 2, 3), 128, np.uint8),
            thickness=self.thickness,
        )
        self.top = scene.add_frame(
            f"{name}/top", axes_length=0.5 * r, axes_radius=0.15 * self.thickness
        )
        joints = np.asarray(platform.platform_joints, float)
        vertices = np.vstack([np.zeros(3), joints]).astype(np.float32)
        faces = np.array([[0, 1 + i, 1 + (i + 1) % 6] for i in range(6)], np.uint32)
        scene.add_mesh_simple(
            f"{name}/top/plate",
            vertices=vertices,
            faces=faces,
            color=TOP_COLOUR,
            opacity=0.85,
            side="double",
        )
        h = np.asarray(head, float)
        scene.add_line_segments(
            f"{name}/top/stem",
            points=np.array([[[0.0, 0.0, 0.0], h]], np.float32),
            colors=HEAD_COLOUR,
            thickness=0.3 * self.thickness,
        )
        scene.add_icosphere(f"{name}/top/head", radius=0.12 * r, color=HEAD_COLOUR, position=h)
        self.update(home, np.full((6, 3), 128, np.uint8))

    @staticmethod
    def _leg_segments(g: dict) -> np.ndarray:
        cranks = np.stack([g["base"], g["crank_tips"]], axis=1)
        rods = np.stack([g["crank_tips"], g["platform"]], axis=1)
        return np.concatenate([cranks, rods]).astype(np.float32)

    def update(self, u, colours) -> None:
        """Move the drawing to pose ``u`` with legs coloured ``colours``.

        Parameters
        ----------
        u : array_like (6,)
            The pose [m, rad].
        colours : array_like (6, 3) of uint8
            Each leg's RGB colour (crank and rod alike).
        """
        u = np.asarray(u, float)
        g = geometry(self.platform, u)
        c = np.asarray(colours, np.uint8)
        self.legs.points = self._leg_segments(g)
        self.legs.colors = np.repeat(np.concatenate([c, c])[:, None, :], 2, axis=1)
        self.top.position = u[:3]
        self.top.wxyz = quat_from_matrix(matrix_from_euler(u[3:6]))
