"""Figures: the only module of hexapilot that imports matplotlib (Agg backend).

Compute first, plot second: every function takes result objects (anything with the
attributes of ``hp.simulate``'s result: ``t``, ``u``, ``u_dot``, ``u_d``, ``u_d_dot``, ``e``,
``tau``, ``status``) or plain arrays, draws a figure and returns it; ``save_figure`` writes
it as PNG with the run's metadata (seed, hexapilot version, parameters) in the PNG's text
chunks. Angles are drawn in degrees (the edge); everything arrives in SI radians.
"""

from __future__ import annotations

import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.colors import LogNorm

from hexapilot.genes import AXES
from hexapilot.io import write_atomic

__all__ = [
    "animate_platform",
    "plot_cost_landscape",
    "plot_error",
    "plot_logbook",
    "plot_pose",
    "plot_response",
    "plot_simulation",
    "plot_snapshots",
    "plot_work_energy",
    "save_figure",
]

AXIS_LABELS = ("x", "y", "z", r"$\theta$ (pitch)", r"$\phi$ (roll)", r"$\psi$ (yaw)")
_COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def _deg(a: np.ndarray) -> np.ndarray:
    """Copy of an (n, 6) pose-like array with the three angle columns in degrees."""
    out = np.array(a, dtype=float, copy=True)
    out[:, 3:] = np.degrees(out[:, 3:])
    return out


def _min_span(ax, span: float) -> None:
    """Widen the y range to at least ``span`` (so that round-off noise looks flat)."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - span / 2, mid + span / 2)


def save_figure(fig, path: str | Path, meta: Mapping | None = None, dpi: int = 120) -> Path:
    """Save ``fig`` as PNG with ``meta`` (JSON) in its Description text chunk; close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (closed afterwards).
    path : path
        The PNG file, written atomically.
    meta : mapping, optional
        The run's metadata, stored in the Description text chunk.
    dpi : int
        Resolution.
    """
    path = Path(path)
    md = {"Software": "hexapilot"}
    if meta:
        md["Description"] = json.dumps(meta, default=str, sort_keys=True)
        if "hexapilot_version" in meta:
            md["Software"] = f"hexapilot {meta['hexapilot_version']}"
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata=md)
    write_atomic(path, buf.getvalue())
    plt.close(fig)
    return path


def _status_note(label: str, res) -> str:
    st = getattr(res, "status", "ok")
    if st == "ok":
        return label
    ft = getattr(res, "failure_time", float("nan"))
    return f"{label} [{st} at t = {ft:.3f} s]"


def plot_pose(results: Mapping[str, object], title: str = "", desired: bool = True):
    """Pose against desired pose (the paper's Figs. 6-8): six panels, x, y, z in m and
    theta, phi, psi in degrees; one line per labelled result, the desired motion dashed.

    Parameters
    ----------
    results : mapping label -> SimulationResult
        The runs to draw.
    title : str
        Figure title.
    desired : bool
        Also draw the desired pose.
    """
    fig, axes = plt.subplots(2, 3, figsize=(12, 6), sharex=True)
    first = max(results.values(), key=lambda r: len(r.t))  # the longest run
    for i, ax in enumerate(axes.flat):
        if desired:
            ax.plot(first.t, _deg(first.u_d)[:, i], "k--", lw=1.2, label="desired")
        for j, (label, res) in enumerate(results.items()):
            ax.plot(
                res.t,
                _deg(res.u)[:, i],
                color=_COLORS[j % len(_COLORS)],
                lw=1.0,
                label=_status_note(label, res),
            )
        ax.set_title(AXIS_LABELS[i])
        ax.set_ylabel("m" if i < 3 else "deg")
        ax.grid(alpha=0.3)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3), useOffset=False)
        _min_span(ax, 2e-3 if i < 3 else 0.2)  # at least +-1 mm, +-0.1 deg
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=8, loc="upper right")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_error(results: Mapping[str, object], title: str = ""):
    """Tracking error e = u_d - u (the paper's Fig. 9), one colour per result: position (mm;
    z solid, x dotted, y dash-dot) and rotation (deg; theta solid, phi dotted, psi dash-dot).

    Parameters
    ----------
    results : mapping label -> SimulationResult
        The runs to draw.
    title : str
        Figure title.
    """
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    styles = ((2, "-"), (0, ":"), (1, "-."))
    for j, (label, res) in enumerate(results.items()):
        c = _COLORS[j % len(_COLORS)]
        e = _deg(res.e)
        for i, ls in styles:
            lab = _status_note(label, res) if i == 2 else "_nolegend_"
            axes[0].plot(res.t, 1e3 * e[:, i], ls, color=c, lw=1.0, label=lab)
            axes[1].plot(res.t, e[:, 3 + (i + 1) % 3], ls, color=c, lw=1.0)
    axes[0].set_ylabel("position error (mm)\nz solid, x dotted, y dash-dot")
    axes[1].set_ylabel("rotation error (deg)\ntheta solid, phi dotted,\npsi dash-dot")
    axes[1].set_xlabel("t (s)")
    _min_span(axes[0], 2e-3)  # mm: at least +-1 um
    _min_span(axes[1], 2e-4)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2, loc="upper right")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_response(
    results: Mapping[str, object], title: str = "", desired: bool = True, notes: Sequence[str] = ()
):
    """Position, rotation and velocity (the paper's Figs. 10-12), one colour per result.

    Rows: z (m); x solid, y dotted (m); theta solid, phi dotted, psi dash-dot (deg); the
    translational velocity, z solid, x dotted, y dash-dot (m/s). The desired motion is dashed
    black. A failed run's lines end at its failure (noted in the legend).

    Parameters
    ----------
    results : mapping label -> SimulationResult
        The runs to draw.
    title : str
        Figure title.
    desired : bool
        Also draw the desired pose.
    notes : sequence of str, optional
        Lines of text under the title.
    """
    fig, axes = plt.subplots(
        4, 1, figsize=(9, 10.5), sharex=True, gridspec_kw={"height_ratios": [3, 1.5, 1.5, 2]}
    )
    first = max(results.values(), key=lambda r: len(r.t))  # the longest run
    if desired:
        ud = _deg(first.u_d)
        axes[0].plot(first.t, ud[:, 2], "k--", lw=1.2, label="desired")
        axes[1].plot(first.t, ud[:, 0], "k--", lw=1.0)
        axes[1].plot(first.t, ud[:, 1], "k--", lw=1.0)
        for i in range(3, 6):
            axes[2].plot(first.t, ud[:, i], "k--", lw=1.0)
        axes[3].plot(first.t, first.u_d_dot[:, 2], "k--", lw=1.2)
    for j, (label, res) in enumerate(results.items()):
        c = _COLORS[j % len(_COLORS)]
        u, v = _deg(res.u), np.asarray(res.u_dot)
        axes[0].plot(res.t, u[:, 2], color=c, lw=1.1, label=_status_note(label, res))
        axes[1].plot(res.t, u[:, 0], "-", color=c, lw=0.9)
        axes[1].plot(res.t, u[:, 1], ":", color=c, lw=0.9)
        for i, ls in zip(range(3, 6), ("-", ":", "-.")):
            axes[2].plot(res.t, u[:, i], ls, color=c, lw=0.9)
        for i, ls in ((2, "-"), (0, ":"), (1, "-.")):
            axes[3].plot(res.t, v[:, i], ls, color=c, lw=1.0 if i == 2 else 0.8)
    axes[0].set_ylabel("z (m)")
    axes[1].set_ylabel("x solid,\ny dotted (m)")
    axes[2].set_ylabel("theta solid, phi\ndotted, psi dash-dot\n(deg)")
    axes[3].set_ylabel("velocity (m/s)\nz solid, x dotted,\ny dash-dot")
    axes[3].set_xlabel("t (s)")
    for ax, span in zip(axes, (2e-3, 2e-3, 0.2, 2e-3)):
        ax.grid(alpha=0.3)
        _min_span(ax, span)
    axes[0].legend(fontsize=7, ncol=2, loc="lower left")
    if notes:
        axes[1].text(
            0.01,
            0.04,
            "\n".join(notes),
            transform=axes[1].transAxes,
            fontsize=7,
            va="bottom",
            bbox=dict(facecolor="white", alpha=0.85, lw=0),
        )
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_simulation(res, title: str = ""):
    """One run (``hexapilot simulate``): pose against desired, the error, the torques.

    Parameters
    ----------
    res : SimulationResult
        The run.
    title : str
        Figure title.
    """
    fig, axes = plt.subplots(3, 2, figsize=(12, 9), sharex=True)
    u, ud, e = _deg(res.u), _deg(res.u_d), _deg(res.e)
    for i in range(3):
        axes[0, 0].plot(res.t, u[:, i], color=_COLORS[i], label="xyz"[i])
        axes[0, 0].plot(res.t, ud[:, i], "--", color=_COLORS[i], lw=0.8)
        axes[0, 1].plot(res.t, u[:, 3 + i], color=_COLORS[i], label=AXES[3 + i])
        axes[0, 1].plot(res.t, ud[:, 3 + i], "--", color=_COLORS[i], lw=0.8)
        axes[1, 0].plot(res.t, 1e3 * e[:, i], color=_COLORS[i], label="e_" + "xyz"[i])
        axes[1, 1].plot(res.t, e[:, 3 + i], color=_COLORS[i], label="e_" + AXES[3 + i])
    for n in range(6):
        ax = axes[2, 0] if n < 3 else axes[2, 1]
        ax.plot(res.t, res.tau[:, n], lw=0.9, label=f"tau_{n + 1}")
    axes[0, 0].set_ylabel("position (m), desired dashed")
    axes[0, 1].set_ylabel("rotation (deg), desired dashed")
    axes[1, 0].set_ylabel("position error (mm)")
    axes[1, 1].set_ylabel("rotation error (deg)")
    axes[2, 0].set_ylabel("crank torque (N m)")
    axes[2, 1].set_ylabel("crank torque (N m)")
    for ax, span in zip(axes.flat[:4], (2e-3, 0.2, 2e-3, 2e-4)):
        _min_span(ax, span)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3, loc="upper right")
    for ax in axes[2]:
        ax.set_xlabel("t (s)")
    fig.suptitle(_status_note(title, res))
    fig.tight_layout()
    return fig


def plot_work_energy(t, work, energy, title: str = ""):
    """Work of the actuators against total energy (the paper's Fig. 3).

    ``work`` is W(t) = int tau . beta_dot dt; ``energy`` is (T + U) - (T0 + U0) (J).
    The lower panel shows their difference.

    Parameters
    ----------
    t : ndarray (n,)
        Times [s].
    work, energy : ndarray (n,)
        Work done by the torques and change of total energy [J].
    title : str
        Figure title.
    """
    t, work, energy = (np.asarray(x, float) for x in (t, work, energy))
    fig, axes = plt.subplots(
        2, 1, figsize=(9, 6), sharex=True, gridspec_kw={"height_ratios": [3, 1]}
    )
    axes[0].plot(t, energy, lw=2.0, label="total energy (T + U) - (T0 + U0)")
    axes[0].plot(t, work, "--", lw=1.2, label=r"work $\int \tau \cdot \dot\beta\, dt$")
    axes[0].set_ylabel("J")
    axes[0].legend(loc="upper right")
    axes[1].plot(t, work - energy, color="C3", lw=1.0)
    axes[1].set_ylabel("W - dE (J)")
    axes[1].set_xlabel("t (s)")
    axes[1].ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_cost_landscape(kp, kv, cost, best=None, title: str = "", marks: Mapping | None = None):
    """A 2-D slice of the cost over (k_p, k_v) for one axis (log colour scale).

    Parameters
    ----------
    kp : (n_p,) array, kv : (n_v,) array
        Grid values of the axis' gains.
    cost : (n_v, n_p) array
        Cost at each (kv[i], kp[j]); inf where the run failed (drawn white).
    best : (kp, kv) or None
        A point to mark (e.g. the tuned gains).
    title : str
        Figure title.
    marks : {label: (kp, kv)}
        More points to mark.
    """
    kp, kv, cost = np.asarray(kp, float), np.asarray(kv, float), np.asarray(cost, float)
    fig, ax = plt.subplots(figsize=(7.5, 6))
    finite = np.isfinite(cost) & (cost > 0)
    c = np.where(finite, cost, np.nan)
    if finite.any():
        lo, hi = np.nanmin(c), np.nanmax(c)
        norm = LogNorm(vmin=lo, vmax=max(hi, lo * 1.0001))
        m = ax.pcolormesh(kp, kv, c, shading="nearest", norm=norm, cmap="viridis")
        fig.colorbar(m, ax=ax, label="cost F (Eq. 39)")
        if hi > lo * 1.0001:
            levels = np.geomspace(lo, hi, 12)
            ax.contour(kp, kv, c, levels=levels, colors="w", linewidths=0.5, alpha=0.6)
        # Where the cost is within 5% of the slice's minimum: how flat the valley is.
        near = (np.where(finite, cost, np.inf) <= 1.05 * lo).astype(float)
        ax.contourf(kp, kv, near, levels=[0.5, 1.5], colors="none", hatches=["//"])
        ax.contour(kp, kv, near, levels=[0.5], colors="r", linewidths=1.0)
        ax.plot([], [], "r-", label="within 5% of the minimum (hatched)")
    for label, (p, v) in (marks or {}).items():
        ax.plot(p, v, "o", ms=7, mfc="none", mew=1.5, label=label)
    if best is not None:
        ax.plot(*best, "r*", ms=12, label="tuned")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("$k_p$ (1/s$^2$)")
    ax.set_ylabel("$k_v$ (1/s)")
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(title)
    fig.tight_layout()
    return fig


def plot_logbook(rows: Sequence[Mapping], title: str = ""):
    """Convergence of a tuning run: best (min) and mean cost per generation.

    ``rows`` are dicts with ``gen`` and ``best`` or ``min`` (optionally ``mean``/``avg``), as in
    tuning's logbook.

    Parameters
    ----------
    rows : sequence of mappings
        The logbook's records (gen, evaluations, min, best, ...).
    title : str
        Figure title.
    """
    gen = np.array([float(r["gen"]) for r in rows])
    fig, ax = plt.subplots(figsize=(7, 4))
    key = "best" if rows and "best" in rows[0] else "min"
    best = np.array([float(r[key]) for r in rows])
    ax.plot(gen, np.minimum.accumulate(best), "o-", ms=3, label="best so far")
    mean_key = next((k for k in ("mean", "avg") if rows and k in rows[0]), None)
    if mean_key:
        avg = np.array(
            [float(r[mean_key]) if r[mean_key] not in (None, "") else np.nan for r in rows]
        )
        avg = np.where(np.isfinite(avg), avg, np.nan)
        ax.plot(gen, avg, ".-", ms=3, alpha=0.7, label="population mean (finite)")
    ax.set_yscale("log")
    ax.set_xlabel("generation")
    ax.set_ylabel("cost F")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper right")
    ax.set_title(title)
    fig.tight_layout()
    return fig


# --- the 3D view of the mechanism (geometry from hexapilot.animate) --------------------------


def _draw_frame(ax, g: Mapping, limits, title: str = ""):
    """Draw one configuration: base and platform polygons, cranks and rods."""
    ax.cla()
    base, tips, top = g["base"], g["crank_tips"], g["platform"]
    cyc = np.r_[np.arange(6), 0]
    ax.plot(*base[cyc].T, color="0.4", lw=1.5)
    ax.plot(*top[cyc].T, color="C0", lw=2.0)
    ax.add_collection3d(_poly(top, "C0"))
    for n in range(6):
        ax.plot(*np.c_[base[n], tips[n]], color="C3", lw=2.5)  # crank
        ax.plot(*np.c_[tips[n], top[n]], color="C2", lw=1.5)  # rod
    ax.scatter(*base.T, color="k", s=8)
    ax.scatter(*tips.T, color="C3", s=8)
    # The platform's body x axis, to see the twist.
    c, x = g["center"], g["x_axis"]
    ax.plot(*np.c_[c, c + 0.1 * x], color="k", lw=1.2)
    (x0, x1), (y0, y1), (z0, z1) = limits
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_zlim(z0, z1)
    ax.set_box_aspect((x1 - x0, y1 - y0, z1 - z0))
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_zticks([])
    ax.view_init(elev=22, azim=-60)
    if title:
        ax.set_title(title, fontsize=9)


def _poly(points, color):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    return Poly3DCollection([points], facecolor=color, alpha=0.25, edgecolor="none")


def _limits(geoms: Sequence[Mapping]):
    pts = np.concatenate(
        [np.concatenate([g["base"], g["crank_tips"], g["platform"]]) for g in geoms]
    )
    lo, hi = pts.min(0), pts.max(0)
    pad = 0.02
    return tuple((lo[i] - pad, hi[i] + pad) for i in range(3))


def plot_snapshots(
    geoms: Sequence[Mapping],
    times: Sequence[float],
    title: str = "",
    labels: Sequence[str] | None = None,
):
    """A grid of 3D snapshots (the paper's Fig. 4: 9 frames, 1-5 one phase, 6-9 its reverse).

    ``geoms`` are dicts from :func:`hexapilot.geometry.geometry` (``base``, ``crank_tips``,
    ``platform``: (6, 3) m; ``center``, ``x_axis``: (3,)).

    Parameters
    ----------
    geoms : sequence of mappings
        Frames of :func:`hexapilot.geometry.geometry`.
    times : sequence of float
        Their times [s].
    title : str
        Figure title.
    labels : sequence of str, optional
        One label per frame.
    """
    n = len(geoms)
    cols = 3 if n <= 9 else 4
    rows = int(np.ceil(n / cols))
    fig = plt.figure(figsize=(3.6 * cols, 3.4 * rows))
    lim = _limits(geoms)
    for k, (g, t) in enumerate(zip(geoms, times)):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        lab = labels[k] if labels else ""
        _draw_frame(ax, g, lim, f"{k + 1}: t = {t:.3f} s {lab}".strip())
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def animate_platform(
    geoms: Sequence[Mapping],
    times: Sequence[float],
    path: str | Path,
    fps: int = 20,
    title: str = "",
    meta: Mapping | None = None,
) -> Path:
    """Write an animated GIF (PillowWriter) of the platform along a run.

    Parameters
    ----------
    geoms : sequence of mappings
        Frames of :func:`hexapilot.geometry.geometry`.
    times : sequence of float
        Their times [s].
    path : path
        The GIF file.
    fps : int
        Frames per second.
    title : str
        Figure title.
    meta : mapping, optional
        The run's metadata.
    """
    path = Path(path)
    fig = plt.figure(figsize=(5, 5))
    ax = fig.add_subplot(111, projection="3d")
    lim = _limits(geoms)
    md = {"Software": "hexapilot"}
    if meta:
        md["Comment"] = json.dumps(meta, default=str, sort_keys=True)
    writer = PillowWriter(fps=fps, metadata=md)
    with writer.saving(fig, str(path), dpi=80):
        for g, t in zip(geoms, times):
            _draw_frame(ax, g, lim, f"{title}  t = {t:.2f} s".strip())
            writer.grab_frame()
    plt.close(fig)
    if meta:  # PillowWriter drops metadata: put it in the GIF's comment extension
        from PIL import Image, ImageSequence

        with Image.open(path) as im:
            frames = [f.copy() for f in ImageSequence.Iterator(im)]
            duration = im.info.get("duration", int(1000 / fps))
        frames[0].save(
            path,
            save_all=True,
            append_images=frames[1:],
            loop=0,
            duration=duration,
            comment=md["Comment"].encode(),
        )
    return path
