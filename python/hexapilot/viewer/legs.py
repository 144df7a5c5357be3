"""Each leg's use of its limits, as the viewer shows it, and the colour it is drawn in.

A leg's use is the largest of its fractions of the platform's own limits (``platform.limits``;
1 = at a limit, above 1 beyond it), computed by the core (``platform.leg_margins``): the crank
angle's share of the travel from home to the stop on the side it moved to, the crank rate, both
rod ends' misalignment from their home directions, and the torque. The colour goes from green
(at rest at home) through yellow (:data:`WARN`) to red (at a limit and beyond).
"""

from __future__ import annotations

import numpy as np

__all__ = ["COLOURS", "LIMIT_NAMES", "WARN", "leg_colours", "leg_use"]

#: The use at which a leg turns yellow; at 1 (the limit) it is red.
WARN = 0.7
#: Green, yellow, red (RGB 0-255): a leg's colour at use 0, WARN and 1.
COLOURS = np.array([[40, 170, 60], [235, 190, 0], [220, 30, 30]], dtype=float)
#: ``LegMargins``' fields, in the order they are compared, and the words the page uses for them.
LIMIT_NAMES = {
    "crank_angle": "crank angle",
    "crank_rate": "crank rate",
    "rod_angle_crank": "lower rod end",
    "rod_angle_platform": "upper rod end",
    "torque": "torque",
}


def leg_use(platform, u, u_dot, tau) -> tuple[np.ndarray, list[str]]:
    """Each leg's largest fraction of its limits at one state, and which limit that is.

    Parameters
    ----------
    platform : Platform
        The mechanism, with its limits.
    u, u_dot : array_like (6,)
        Pose and its rate [m, rad, /s].
    tau : array_like (6,)
        Crank torques [N m].

    Returns
    -------
    use : ndarray (6,)
        0 at home at rest, 1 at a limit (``platform.leg_margins(u, tau, u_dot).worst``).
    nearest : list of str (6,)
        Per leg, the words of :data:`LIMIT_NAMES` for the limit it is nearest.

    Raises
    ------
    WorkspaceError
        ``u`` is outside the workspace.
    """
    m = platform.leg_margins(np.asarray(u, float), np.asarray(tau, float), np.asarray(u_dot, float))
    parts = np.array([getattr(m, k) for k in LIMIT_NAMES])
    words = list(LIMIT_NAMES.values())
    return np.asarray(m.worst, float), [words[i] for i in np.argmax(parts, axis=0)]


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
