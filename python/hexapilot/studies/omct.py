"""The objective motion cueing test and the transport delay as a study: the OMCT's table, the delay
beside 14 CFR Part 60's limits, and REPORT.md with the verdicts computed from the numbers
(``hexapilot omct``, docs/cueing.md).

Compute first (:func:`~hexapilot.cueing.omct.run_omct`,
:func:`~hexapilot.cueing.delay.transport_delay`), then render from the results: ``omct.csv``
(:func:`omct_rows`), ``omct.md`` (:func:`omct_markdown`), ``delay.csv`` and ``REPORT.md``
(:func:`report`).
"""

from __future__ import annotations

import numpy as np

from hexapilot.cueing.delay import PART60_TRANSPORT_DELAY, DelayResult
from hexapilot.cueing.omct import FREQUENCIES, TESTS, OmctResult

__all__ = ["OMCT_HEADER", "QUICK", "delay_markdown", "omct_markdown", "omct_rows", "report"]

#: ``--quick``: every other OMCT frequency, a 5 s settle and one fitted period.
QUICK = {"frequencies": FREQUENCIES[::2], "settle_time": 5.0, "fit_periods": 1}

OMCT_HEADER = [
    "test",
    "omega_rad_s",
    "amplitude",
    "status",
    "gain",
    "phase_deg",
    "command_gain",
    "command_phase_deg",
    "loop_delay_ms",
    "residual",
    "dt_s",
    "duration_s",
]


def omct_rows(r: OmctResult) -> list[list]:
    """The OMCT table's rows (``OMCT_HEADER``), degrees and milliseconds at this edge.

    Parameters
    ----------
    r : OmctResult
    """
    return [
        [
            p.test,
            p.omega,
            p.amplitude,
            p.status,
            p.gain,
            float(np.degrees(p.phase)),
            p.command_gain,
            float(np.degrees(p.command_phase)),
            1e3 * p.loop_delay,
            p.residual,
            p.dt,
            p.duration,
        ]
        for p in r.points
    ]


def omct_markdown(r: OmctResult) -> str:
    """The OMCT as Markdown: one table per test (gain, phase in degrees, status per frequency).

    Parameters
    ----------
    r : OmctResult
    """
    lines = []
    for test in r.tests:
        lines += [
            f"### {test}",
            "",
            "| omega [rad/s] | gain | phase [deg] | washout alone: gain | phase [deg] | status |",
            "| ---: | ---: | ---: | ---: | ---: | --- |",
        ]
        for p in sorted((p for p in r.points if p.test == test), key=lambda p: p.omega):
            lines.append(
                f"| {p.omega:.3f} | {p.gain:.4g} | {np.degrees(p.phase):.1f} | {p.command_gain:.4g} "
                f"| {np.degrees(p.command_phase):.1f} | {p.status} |"
            )
        lines.append("")
    return "\n".join(lines)


def delay_markdown(d: DelayResult) -> str:
    """The delay section: per axis, the worst, and the verdict against each Part 60 limit.

    Parameters
    ----------
    d : DelayResult
    """
    ms = 1e3
    lines = [
        f"Step of each channel of the aircraft's motion at t = {d.settings['step_time_s']:g} s from "
        f"trim; delay = time until the platform's response at the head first exceeds "
        f"{100 * d.fraction:g} % of the peak of the washout's commanded response (resolution: "
        f"the step dt = {ms * d.dt:g} ms).",
        "",
        "| axis | step | delay [ms] | washout alone [ms] | status |",
        "| --- | ---: | ---: | ---: | --- |",
    ]
    lines += [
        f"| {a.test} | {a.amplitude:g} | {ms * a.delay:.1f} | {ms * a.command_delay:.1f} | {a.status} |"
        for a in d.axes
    ]
    verdicts = d.verdicts()
    lines += [
        "",
        f"Worst: **{ms * d.worst:.1f} ms**.",
        "",
        "| 14 CFR Part 60 limit (test 4.a.2, Transport Delay) | limit [ms] | measured [ms] | verdict |",
        "| --- | ---: | ---: | --- |",
    ]
    lines += [
        f"| {k} | {ms * v:.0f} | {ms * d.worst:.1f} | {'pass' if verdicts[k] else 'FAIL'} |"
        for k, v in PART60_TRANSPORT_DELAY.items()
    ]
    lines += [
        "",
        "Part 60 times the whole simulator from the pilot's control; this is the motion system's "
        "share (washout and closed loop), with no flight model, host computer, sensor or "
        "actuator latency in it (docs/cueing.md).",
    ]
    return "\n".join(lines)


def _phase_delay_line(r: OmctResult) -> str:
    """The loop's phase-derived equivalent delay at the highest frequency of each direct test."""
    direct = [t.name for t in TESTS if t.input_channel == t.output_channel and t.name in r.tests]
    parts = []
    for name in direct:
        ps = [p for p in r.points if p.test == name and np.isfinite(p.gain)]
        if ps:
            p = max(ps, key=lambda p: p.omega)
            parts.append(f"{name} {1e3 * p.loop_delay:.2f} ms at {p.omega:.3g} rad/s")
    if not parts:
        return "Phase-derived: no direct test was followed."
    return (
        "Phase-derived (the loop's share, -(phase - washout phase) / omega, at each direct test's "
        "highest frequency): " + "; ".join(parts) + "."
    )


def report(r: OmctResult, d: DelayResult, platform_label: str, wall: float, figures) -> str:
    """REPORT.md of an ``omct`` run.

    Parameters
    ----------
    r : OmctResult
    d : DelayResult
    platform_label : str
        The platform's name in the report.
    wall : float
        Wall time of the computation [s].
    figures : list of Path
        Figures written (linked).
    """
    counts = {}
    for p in r.points:
        counts[p.status] = counts.get(p.status, 0) + 1
    status = ", ".join(f"{n} {k}" for k, n in sorted(counts.items()))
    lines = [
        f"# Objective motion cueing test and transport delay: platform {platform_label}",
        "",
        f"{len(r.points)} points ({len(r.tests)} tests x {len(r.frequencies)} frequencies): {status}. "
        f"Wall time {wall:.2f} s.",
        "",
        "In the spirit of ICAO 9625 ed. 3, Attachment F (the OMCT; docs/cueing.md says what each "
        "test compares): each point drives the whole chain (aircraft motion -> washout -> closed "
        "loop -> motion at the pilot's head) with a sinusoid, settles, and fits gain and phase over "
        "whole periods. 'washout alone' is the commanded motion (a perfect loop). A point with a "
        "loop failure has no gain; 'input_limited', 'tilt_rate_limited' and 'saturated' points "
        "are not linear responses.",
        "",
        "## Transport delay",
        "",
        delay_markdown(d),
        "",
        _phase_delay_line(r),
        "",
        "## OMCT",
        "",
    ]
    lines += [f"![{p.stem}]({p.name})" for p in figures] + ([""] if figures else [])
    lines += [
        omct_markdown(r),
        "## Washout parameters",
        "",
        "| parameter | value |",
        "| --- | ---: |",
    ]
    lines += [f"| {k} | {v:.6g} |" for k, v in r.settings["washout"].items()]
    return "\n".join(lines) + "\n"
