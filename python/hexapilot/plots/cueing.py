"""Figures of a cueing run (the only module of hexapilot.cueing that imports matplotlib).

Compute first (:func:`hexapilot.cueing.cue`, :func:`hexapilot.cueing.omct.run_omct`), plot second:
every function takes a :class:`~hexapilot.cueing.CueingResult` (or an
:class:`~hexapilot.cueing.omct.OmctResult`) and returns a matplotlib Figure.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hexapilot.cueing.metrics import POSE_AXES
from hexapilot.cueing.perception import CHANNELS, THRESHOLDS

_FORCE_LABELS = [f"f_{c} [m/s²]" for c in CHANNELS[:3]]
_RATE_LABELS = [f"{c} rate [deg/s]" for c in CHANNELS[3:]]


def _pairs(t, a, b, labels, names, title, scale=1.0, thresholds=None):
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(t, scale * a[:, i], label=names[0], lw=1.2)
        ax.plot(t, scale * b[:, i], label=names[1], lw=1.0)
        if thresholds is not None:
            for s in (1, -1):
                ax.axhline(s * scale * thresholds[i], color="0.6", lw=0.6, ls=":")
        ax.set_ylabel(labels[i])
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def plot_specific_force(r, title=""):
    """Aircraft against platform specific force at the head, pilot's frame.

    Parameters
    ----------
    r : CueingResult
        The run (:func:`~hexapilot.cueing.cue`).
    title : str
        The figure's title (empty: none).
    """
    return _pairs(
        r.t,
        r.aircraft_force,
        r.platform_force,
        _FORCE_LABELS,
        ("aircraft", "platform"),
        title or "specific force at the head",
    )


def plot_angular_velocity(r, title=""):
    """Aircraft against platform angular velocity at the head [deg/s].

    Parameters
    ----------
    r : CueingResult
        The run (:func:`~hexapilot.cueing.cue`).
    title : str
        The figure's title (empty: none).
    """
    return _pairs(
        r.t,
        r.aircraft_rate,
        r.platform_rate,
        _RATE_LABELS,
        ("aircraft", "platform"),
        title or "angular velocity",
        scale=np.degrees(1.0),
    )


def plot_perceived(r, title=""):
    """Perceived (otolith and canal outputs) in the aircraft against on the platform; the thresholds
    dotted about zero (not drawn for f_z, which sits at K g).

    Parameters
    ----------
    r : CueingResult
        The run (:func:`~hexapilot.cueing.cue`).
    title : str
        The figure's title (empty: none).
    """
    fig, axes = plt.subplots(3, 2, figsize=(12, 7), sharex=True)
    for i in range(3):
        for j, (a, b, lab, sc) in enumerate(
            (
                (
                    r.perceived_aircraft_force,
                    r.perceived_platform_force,
                    _FORCE_LABELS[i],
                    1.0,
                ),
                (
                    r.perceived_aircraft_rate,
                    r.perceived_platform_rate,
                    _RATE_LABELS[i],
                    np.degrees(1.0),
                ),
            )
        ):
            ax = axes[i, j]
            ax.plot(r.t, sc * a[:, i], label="perceived, aircraft", lw=1.2)
            ax.plot(r.t, sc * b[:, i], label="perceived, platform", lw=1.0)
            th = THRESHOLDS[3 * j + i] * sc
            if i < 2 or j == 1:
                for s in (1, -1):
                    ax.axhline(s * th, color="0.6", lw=0.6, ls=":")
            ax.set_ylabel("perceived " + lab)
            ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize=8)
    fig.suptitle(title or "perceived motion (otoliths left, canals right)")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def plot_tilt(r, rate_limit: float, title=""):
    """Tilt coordination: target and achieved tilt, and its rate against the limit [deg, deg/s].

    Parameters
    ----------
    r : CueingResult
        The run (:func:`~hexapilot.cueing.cue`).
    rate_limit : float
        The washout's tilt-rate limit [rad/s], drawn as a bound.
    title : str
        The figure's title (empty: none).
    """
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    for j, name in enumerate(("pitch tilt theta", "roll tilt phi")):
        axes[0, j].plot(r.t, np.degrees(r.tilt_target[:, j]), label="target asin(f/g)", lw=1.0)
        axes[0, j].plot(r.t, np.degrees(r.tilt[:, j]), label="tilt (rate-limited)", lw=1.2)
        axes[0, j].set_ylabel(f"{name} [deg]")
        axes[1, j].plot(r.t, np.degrees(r.tilt_rate[:, j]), lw=1.0)
        for s in (1, -1):
            axes[1, j].axhline(s * np.degrees(rate_limit), color="r", lw=0.8, ls="--")
        axes[1, j].set_ylabel(f"{name} rate [deg/s]")
        axes[1, j].set_xlabel("t [s]")
        for ax in axes[:, j]:
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title or "tilt coordination (dashed: the rate limit)")
    fig.tight_layout()
    return fig


def plot_workspace(r, home, title=""):
    """Each pose axis' excursion from home over its pure-axis range (1 = the edge).

    Parameters
    ----------
    r : CueingResult
        The run (:func:`~hexapilot.cueing.cue`).
    home : array_like (6,)
        The platform's home pose [m, rad].
    title : str
        The figure's title (empty: none).
    """
    d = r.u - np.asarray(home)
    share = np.where(d >= 0, d / r.ranges[:, 1], d / r.ranges[:, 0])
    fig, ax = plt.subplots(figsize=(9, 4))
    for i in range(6):
        ax.plot(r.t, share[:, i], label=POSE_AXES[i], lw=1.0)
    ax.axhline(1.0, color="r", lw=0.8, ls="--")
    ax.set_ylim(0, max(1.1, float(np.max(share)) * 1.05 if share.size else 1.1))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("share of the range used")
    ax.legend(ncol=3, fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title(title or f"workspace use (status: {r.status})")
    fig.tight_layout()
    return fig


def plot_omct(r, title=""):
    """Bode-style figure of an OMCT: gain and phase per test against log frequency.

    Parameters
    ----------
    r : OmctResult
        From :func:`hexapilot.cueing.omct.run_omct`.
    title : str
        Figure title (e.g. the platform's name).

    Returns
    -------
    matplotlib.figure.Figure
        One column per test (gain above, phase in degrees below); the washout alone (a perfect
        loop) dashed; points that are not linear responses ringed, failed points absent.
    """
    n = len(r.tests)
    cols = min(n, 5)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(2 * rows, cols, figsize=(3.2 * cols, 4.6 * rows), squeeze=False)
    for k, test in enumerate(r.tests):
        ps = sorted((p for p in r.points if p.test == test), key=lambda p: p.omega)
        w = np.array([p.omega for p in ps])
        g = np.array([p.gain for p in ps])
        ph = np.degrees([p.phase for p in ps])
        gc = np.array([p.command_gain for p in ps])
        phc = np.degrees([p.command_phase for p in ps])
        odd = np.array([p.status != "ok" and np.isfinite(p.gain) for p in ps])
        ag, ap = axes[2 * (k // cols), k % cols], axes[2 * (k // cols) + 1, k % cols]
        ag.loglog(w, g, "o-", ms=3, label="platform")
        ag.loglog(w, gc, "--", lw=1, label="washout alone")
        # Phases are wrapped to (-180, 180]: markers, not lines, so a wrap draws no false jump.
        ap.semilogx(w, ph, "o", ms=4)
        ap.semilogx(w, phc, "+", ms=7, color="C1")
        if odd.any():
            ag.loglog(w[odd], g[odd], "o", mfc="none", ms=8, color="C3", label="not linear")
            ap.semilogx(w[odd], ph[odd], "o", mfc="none", ms=8, color="C3")
        ag.set_title(test, fontsize=9)
        ap.set_ylim(-190, 190)
        ap.set_yticks([-180, -90, 0, 90, 180])
        ap.set_xlabel("omega [rad/s]")
        for a in (ag, ap):
            a.grid(alpha=0.3, which="both")
        if k % cols == 0:
            ag.set_ylabel("gain")
            ap.set_ylabel("phase [deg]")
    axes[0, 0].legend(fontsize=7)
    for k in range(n, rows * cols):
        axes[2 * (k // cols), k % cols].axis("off")
        axes[2 * (k // cols) + 1, k % cols].axis("off")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_costs(summary):
    """Bars of the default and tuned cost per manoeuvre (log scale), one panel per platform; a
    failed run (inf) is a hatched bar to the panel's top, labelled "failed".

    Parameters
    ----------
    summary : CueAllSummary
        As :func:`hexapilot.studies.cue_all.compare_all` returns.

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = list(dict.fromkeys(r.manoeuvre for r in summary.rows))
    fig, axes = plt.subplots(
        len(summary.platforms), 1, figsize=(9, 3.2 * len(summary.platforms)), squeeze=False
    )
    finite = [
        c for r in summary.rows for c in (r.default["cost"], r.tuned["cost"]) if math.isfinite(c)
    ]
    top = 1.5 * max(finite) if finite else 1.0
    bottom = 0.5 * min(finite) if finite and min(finite) > 0 else 0.01
    x = np.arange(len(names))
    for ax, pname in zip(axes[:, 0], summary.platforms):
        by = {r.manoeuvre: r for r in summary.rows if r.platform == pname}
        for k, (case, colour) in enumerate((("default", "0.6"), ("tuned", "C0"))):
            vals = [by[n].__dict__[case]["cost"] if n in by else math.nan for n in names]
            h = [v if math.isfinite(v) else top for v in vals]
            bars = ax.bar(x + (k - 0.5) * 0.38, h, 0.38, color=colour, label=case)
            for b, v in zip(bars, vals):
                if not math.isfinite(v):
                    b.set_hatch("//")
                    b.set_alpha(0.4)
                    ax.text(
                        b.get_x() + b.get_width() / 2,
                        top,
                        "failed",
                        ha="center",
                        va="top",
                        fontsize=7,
                        rotation=90,
                    )
        ax.set_xticks(x, names, rotation=20, fontsize=8)
        ax.set_ylabel("cueing cost [-]")
        ax.set_title(pname, fontsize=10)
        ax.set_yscale("log")
        ax.set_ylim(bottom, top * 1.5)
        ax.legend(fontsize=8)
    fig.suptitle("Default against tuned cueing cost (lower is better)", fontsize=11)
    fig.tight_layout()
    return fig
