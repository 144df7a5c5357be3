"""A cueing run as a study: the run's REPORT.md and figures, from :func:`~hexapilot.cueing.cue`'s
result (``hexapilot cue``, docs/cueing.md)."""

from __future__ import annotations

import numpy as np

from hexapilot.cueing.chain import ANGLE_PARAMETERS
from hexapilot.cueing.metrics import POSE_AXES
from hexapilot.cueing.perception import CHANNELS

__all__ = ["platform_name", "report", "write_figures"]


def report(r, motion, washout, meta, wall, figures, platform_name="prototype") -> str:
    """REPORT.md of a cueing run: per channel the perceived error, false-cue time and shape
    correlation, the workspace used, the peak torques, the cost and the washout's parameters.

    Parameters
    ----------
    r : CueingResult
        The run (:func:`~hexapilot.cueing.cue`).
    motion : AircraftMotion
        The aircraft's motion it ran on.
    washout : ClassicalWashout or MPCWashout
        The washout it ran with.
    meta : dict
        The run's metadata.
    wall : float
        Wall time of the run [s].
    figures : list of Path
        Figures written (shown or linked).
    platform_name : str
        How the report names the platform (:func:`platform_name`).
    """
    m = r.metrics
    src = motion.source
    what = (
        f"{src.get('aircraft')} {src.get('manoeuvre')} (JSBSim {src.get('jsbsim')})"
        if "aircraft" in src
        else f"recorded motion {src.get('file', '')}"
    )
    lines = [
        f"# Motion cueing: {what}",
        "",
        f"Status: **{r.status}**" + (f" ({r.message})" if r.status != "ok" else "") + ".",
        (
            f"{r.t.size} samples at dt = {r.settings['dt']:g} s; head at {r.settings['head']} m in the platform's "
            f"frame; platform {platform_name}; controller {r.settings['controller']}; wall time {wall:.3f} s."
        ),
        "",
        (
            "Frames, models and metrics are defined in docs/cueing.md. Perceived errors are in units of the "
            "perception thresholds."
        ),
        "",
        "| channel | RMS perceived error [thresholds] | false-cue time [s] | shape correlation |",
        "| --- | ---: | ---: | ---: |",
    ]
    for i, c in enumerate(CHANNELS):
        lines.append(
            f"| {c} | {m.rms_error[i]:.3g} | {m.false_cue_time[i]:.3g} | {m.correlation[i]:.3f} |"
        )
    lines += ["", "| pose axis | share of its range used |", "| --- | ---: |"]
    lines += [f"| {a} | {m.workspace_used[i]:.3f} |" for i, a in enumerate(POSE_AXES)]
    lines += [
        "",
        f"Peak crank torques [N m]: {', '.join(f'{x:.3g}' for x in m.peak_torque)}.",
        f"Cost (mean over channels of RMS error + false-cue share): **{m.cost:.4g}**.",
        "",
        "## Washout parameters",
        "",
        "| parameter | value |",
        "| --- | ---: |",
    ]
    for k, v in zip(type(washout).parameter_names, washout.to_vector()):
        unit = ANGLE_PARAMETERS.get(k)  # angles in degrees, as --set takes them
        lines.append(f"| {k} [{unit}] | {np.degrees(v):.6g} |" if unit else f"| {k} | {v:.6g} |")
    if figures:
        lines += ["", "## Figures", ""] + [
            f"![{p.stem}]({p.name})" for p in figures if p.suffix == ".png"
        ]
        lines += [f"- [{p.name}]({p.name})" for p in figures if p.suffix == ".gif"]
    return "\n".join(lines) + "\n"


def platform_name(platform, given: str | None) -> str:
    """How a report names the platform: its preset's name, and the file it came from if any.

    Parameters
    ----------
    platform : Platform
    given : str or None
        The platform as the user named it (a preset or a TOML file), or None.
    """
    name = platform.preset_name
    return name if given is None or given == name else f"{name} (from {given})"


def write_figures(r, washout, platform, run, meta, animation: bool):
    """The run's figures (specific force, angular velocity, perceived, tilt, workspace) and,
    with ``animation``, its snapshots and GIF, written into the run folder; returns their paths.

    Parameters
    ----------
    r : CueingResult
        The run.
    washout : ClassicalWashout or MPCWashout
        Its washout (the tilt-rate limit drawn).
    platform : Platform
        Its platform (home pose, geometry).
    run : RunFolder
        The run folder being written.
    meta : dict
        The run's metadata.
    animation : bool
        Also write the snapshots and the animation.
    """
    from hexapilot import plots as base_plots
    from hexapilot.plots import cueing as plots

    home = np.asarray(platform.home_pose)
    made = [
        base_plots.save_figure(plots.plot_specific_force(r), run.path("specific_force.png"), meta),
        base_plots.save_figure(
            plots.plot_angular_velocity(r), run.path("angular_velocity.png"), meta
        ),
        base_plots.save_figure(plots.plot_perceived(r), run.path("perceived.png"), meta),
        base_plots.save_figure(
            plots.plot_tilt(r, washout.tilt_rate_limit), run.path("tilt.png"), meta
        ),
        base_plots.save_figure(plots.plot_workspace(r, home), run.path("workspace.png"), meta),
    ]
    if animation:
        from hexapilot.plots import animate

        files = animate.write_animation(
            platform,
            r,
            run.tmp,
            n_snapshots=6,
            gif_frames=60,
            fps=15,
            meta=meta,
            title="platform under the washout",
        )
        made += [files["snapshots"], files["animation"]]
    return made
