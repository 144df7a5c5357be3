"""The platform in the viewer's 3-D scene (viser), drawn from its own geometry.

The points come from :func:`hexapilot.geometry.geometry` (the platform's inverse kinematics:
base joints, crank tips, platform joints). Everything that moves is sent as points in the
world frame and updated together: viser applies a node's pose and its geometry at different
moments, so a plate moved by a pose would lag the legs drawn as geometry.
"""

from __future__ import annotations

import numpy as np

from hexapilot.geometry import geometry
from hexapilot.rotations import matrix_from_euler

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
        self.head = np.asarray(head, float)
        r = float(platform.radius)
        self.radius = r
        self.thickness = 0.04 * r
        home = np.asarray(platform.home_pose, float)
        g = geometry(platform, home)
        scene.set_up_direction("+z")
        # No environment map (its preparation costs seconds in a software renderer) and no
        # shadows: lines and a thin plate, lit by the default lights.
        scene.configure_environment_map(hdri=None)
        scene.configure_default_lights(enabled=True, cast_shadow=False)
        scene.add_grid(
            f"{name}/ground", width=8 * r, height=8 * r, cell_size=r / 2, section_size=2 * r
        )
        scene.add_line_segments(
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
        top, colours = self._top_segments(g, home)
        self.top = scene.add_line_segments(
            f"{name}/top", points=top, colors=colours, thickness=0.4 * self.thickness
        )
        faces = np.array([[0, 1 + i, 1 + (i + 1) % 6] for i in range(6)], np.uint32)
        self.plate = scene.add_mesh_simple(
            f"{name}/plate",
            vertices=self._plate(g),
            faces=faces,
            color=TOP_COLOUR,
            opacity=0.85,
            side="double",
        )
        self.head_point = scene.add_point_cloud(
            f"{name}/head",
            points=self._head(home),
            colors=HEAD_COLOUR,
            point_size=0.2 * r,
            point_shape="circle",
            precision="float32",
        )
        self.update(home, np.full((6, 3), 128, np.uint8))

    @staticmethod
    def _leg_segments(g: dict) -> np.ndarray:
        cranks = np.stack([g["base"], g["crank_tips"]], axis=1)
        rods = np.stack([g["crank_tips"], g["platform"]], axis=1)
        return np.concatenate([cranks, rods]).astype(np.float32)

    @staticmethod
    def _plate(g: dict) -> np.ndarray:
        return np.vstack([g["center"], g["platform"]]).astype(np.float32)

    def _head(self, u: np.ndarray) -> np.ndarray:
        return (u[:3] + matrix_from_euler(u[3:6]) @ self.head)[None].astype(np.float32)

    def _top_segments(self, g: dict, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The plate's axes (x red, y green, z blue, half a radius long) and the stem to the
        head, in the world frame, with their colours."""
        R = matrix_from_euler(u[3:6])
        c = g["center"]
        ends = c + 0.5 * self.radius * R.T
        segments = [np.stack([c, e]) for e in ends] + [np.stack([c, self._head(u)[0]])]
        colours = np.array([(220, 40, 40), (40, 170, 60), (40, 90, 220), HEAD_COLOUR], np.uint8)
        return np.array(segments, np.float32), np.repeat(colours[:, None, :], 2, axis=1)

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
        self.top.points = self._top_segments(g, u)[0]
        self.plate.vertices = self._plate(g)
        self.head_point.points = self._head(u)
