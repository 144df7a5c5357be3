"""The platform and its legs along a run, for drawing: the points come from
:func:`hexapilot.geometry.geometry`, the pictures from plots/."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from hexapilot.geometry import geometry

__all__ = ["frame_indices", "geometry", "snapshot_times", "write_animation"]


def snapshot_times(trajectory_name: str | None, t_end: float, n: int = 9) -> np.ndarray:
    """Times of the Fig. 4-like snapshots: for the twist (psi = 0.2 sin(pi t)) frames 1-5 go
    from rest to the peak twist (t = 0 .. 0.5 s) and 6-9 back (0.625 .. 1 s); for any other
    run, n frames evenly spread over the run.

    Parameters
    ----------
    trajectory_name : str or None
        The run's built-in trajectory ("twist" has its own frames).
    t_end : float
        The run's end [s].
    n : int
        Number of frames.
    """
    if trajectory_name == "twist" and t_end >= 1.0:
        return np.linspace(0.0, 1.0, n)
    return np.linspace(0.0, t_end, n)


def frame_indices(t: np.ndarray, times: Sequence[float]) -> np.ndarray:
    """Indices of the samples of ``t`` nearest to ``times``.

    Parameters
    ----------
    t : ndarray (n,)
        Sample times [s].
    times : sequence of float
        Wanted times [s].
    """
    t = np.asarray(t, float)
    return np.array([int(np.argmin(np.abs(t - x))) for x in times])


def write_animation(
    platform,
    result,
    out_dir: str | Path,
    *,
    trajectory_name: str | None = None,
    n_snapshots: int = 9,
    gif_frames: int = 60,
    fps: int = 15,
    meta: Mapping | None = None,
    title: str = "",
    prefix: str = "",
) -> dict[str, Path]:
    """Write ``snapshots.png`` (a grid of ``n_snapshots`` frames) and ``animation.gif``
    (``gif_frames`` frames spread over the run) of ``result`` (a simulate result) into
    ``out_dir``. The poses drawn are the plant's, ``result.u``. Returns the paths.

    Parameters
    ----------
    platform : Platform
        The plant of the run.
    result : SimulationResult
        The run.
    out_dir : path
        Folder to write into.
    trajectory_name : str, optional
        The run's built-in trajectory (for the snapshot times).
    n_snapshots, gif_frames, fps : int
        Snapshot frames, GIF frames, GIF frames per second.
    meta : mapping, optional
        Metadata stamped on the files.
    title : str
        Figure title.
    prefix : str
        Prefix of the file names.
    """
    from hexapilot import plots

    out_dir = Path(out_dir)
    t = np.asarray(result.t, float)
    times = snapshot_times(trajectory_name, float(t[-1]), n_snapshots)
    idx = frame_indices(t, times)
    geoms = [geometry(platform, result.u[i]) for i in idx]
    labels = (
        [f"psi = {np.degrees(result.u[i, 5]):.1f} deg" for i in idx]
        if trajectory_name == "twist"
        else None
    )
    fig = plots.plot_snapshots(geoms, t[idx], title=title, labels=labels)
    snap = plots.save_figure(fig, out_dir / f"{prefix}snapshots.png", meta)
    gidx = np.unique(np.linspace(0, len(t) - 1, max(2, gif_frames)).round().astype(int))
    ggeoms = [geometry(platform, result.u[i]) for i in gidx]
    gif = plots.animate_platform(
        ggeoms, t[gidx], out_dir / f"{prefix}animation.gif", fps=fps, title=title, meta=meta
    )
    return {"snapshots": snap, "animation": gif}
