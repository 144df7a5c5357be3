"""Strip charts of the motion at the pilot's head (viser's uPlot charts).

Four charts over the last :data:`WINDOW_S` seconds: the specific force and the angular velocity
of the reference (the aircraft, or the commanded pose where a run has no aircraft) and of the
platform, then both perceived, the perceived reference drawn with a band of +-1 perception
threshold about it: where the platform's perceived cue leaves the band, the pilot can tell the
difference (docs/cueing.md, "Perception").
"""

from __future__ import annotations

import numpy as np

__all__ = ["CHARTS", "MAX_POINTS", "WINDOW_S", "CueCharts", "window"]

#: Seconds of history in a chart, and the most points a chart is sent per series (a browser
#: redraws 4 charts of 100 points several times faster than of 300).
WINDOW_S = 8.0
MAX_POINTS = 100
#: Each chart: title, the head series of the reference and of the platform, unit, the
#: thresholds' slice (None: no band), and the unit's scale from SI (rad/s shown in deg/s).
CHARTS = (
    ("specific force at the head [m/s²]", "aircraft_force", "platform_force", None, 1.0),
    ("angular velocity at the head [deg/s]", "aircraft_rate", "platform_rate", None, 180 / np.pi),
    (
        "perceived specific force [m/s²], band ±1 threshold",
        "perceived_aircraft_force",
        "perceived_platform_force",
        slice(0, 3),
        1.0,
    ),
    (
        "perceived angular velocity [deg/s], band ±1 threshold",
        "perceived_aircraft_rate",
        "perceived_platform_rate",
        slice(3, 6),
        180 / np.pi,
    ),
)
AXIS_COLOURS = ("#d62728", "#2ca02c", "#1f77b4")
FORCE_AXES = ("x", "y", "z")
RATE_AXES = ("roll", "pitch", "yaw")


def window(
    t: np.ndarray, now: float, span: float = WINDOW_S, points: int = MAX_POINTS
) -> np.ndarray:
    """Indices of the samples of ``t`` in (now - span, now], at most ``points`` of them evenly
    picked (the newest always among them); at least two where ``t`` has two.

    Parameters
    ----------
    t : ndarray (N,)
        Increasing sample times [s].
    now : float
        The window's end [s].
    span : float
        The window's length [s].
    points : int
        The most indices returned.
    """
    hi = int(np.searchsorted(t, now, side="right"))
    lo = int(np.searchsorted(t, now - span, side="right"))
    hi = max(hi, min(2, t.size))
    lo = min(lo, hi - min(2, t.size))
    step = max(1, -(-(hi - lo) // points))
    return np.arange(hi - 1, lo - 1, -step)[::-1]


def _series(reference: str, axes: tuple[str, ...], band: bool) -> list[dict]:
    out = [{"label": "t [s]"}]
    for i, a in enumerate(axes):
        out.append({"label": f"{reference} {a}", "stroke": AXIS_COLOURS[i], "width": 1.5})
    for i, a in enumerate(axes):
        out.append(
            {"label": f"platform {a}", "stroke": AXIS_COLOURS[i], "width": 1.5, "dash": (5, 4)}
        )
    if band:
        for i, a in enumerate(axes):
            for edge in ("-", "+"):
                out.append(
                    {
                        "label": f"{a} {edge}threshold",
                        "stroke": AXIS_COLOURS[i] + "55",
                        "width": 0.5,
                    }
                )
    return out


class CueCharts:
    """The four strip charts in a viser GUI.

    Parameters
    ----------
    gui : viser GuiApi
        The server's GUI (shared by every page) or one page's.
    reference : str
        What the reference cues are: "aircraft" or "commanded".
    thresholds : array_like (6,)
        Perception thresholds (force x, y, z [m/s^2]; roll, pitch, yaw [rad/s]).
    """

    def __init__(self, gui, reference: str, thresholds):
        self.reference = reference
        self.thresholds = np.asarray(thresholds, float)
        self.handles = [
            gui.add_markdown(
                f"Solid: {reference} · dashed: platform · red x, roll · green y, pitch · "
                "blue z, yaw"
            )
        ]
        self.charts = []
        empty = np.zeros(2)
        for title, _, _, band, _ in CHARTS:
            axes = FORCE_AXES if "force" in title else RATE_AXES
            series = _series(reference, axes, band is not None)
            bands = None
            if band is not None:  # series 7 .. 12: (lo, hi) per axis
                bands = tuple(
                    {"series": (8 + 2 * i, 7 + 2 * i), "fill": AXIS_COLOURS[i] + "22"}
                    for i in range(3)
                )
            self.charts.append(
                gui.add_uplot(
                    data=tuple(empty for _ in series),
                    series=tuple(series),
                    bands=bands,
                    title=title,
                    scales={"x": {"time": False}},
                    legend={"show": False},
                    cursor={"show": False},
                    aspect=2.2,
                )
            )
        self.handles += self.charts

    def update(self, t: np.ndarray, cues: dict) -> None:
        """Show ``cues`` over times ``t`` (the window already cut).

        Parameters
        ----------
        t : ndarray (n,)
            Times [s], increasing, n >= 2.
        cues : dict of str to ndarray (n, 3)
            The head series by name (SI units).
        """
        t = np.asarray(t, float)
        for handle, (_, ref, plat, band, scale) in zip(self.charts, CHARTS):
            r, p = scale * np.asarray(cues[ref], float), scale * np.asarray(cues[plat], float)
            data = [t, *r.T, *p.T]
            if band is not None:
                thr = scale * self.thresholds[band]
                for i in range(3):
                    data += [r[:, i] - thr[i], r[:, i] + thr[i]]
            handle.data = tuple(data)
