"""`hexapilot omct`: the objective motion cueing test and the transport delay into a run folder.

Compute first (:func:`~hexapilot.cueing.omct.run_omct`,
:func:`~hexapilot.cueing.delay.transport_delay`), then write: ``omct.csv``, ``omct.md`` (the
table), ``omct.png`` (Bode-style), ``delay.csv`` and ``REPORT.md`` with the delay beside
14 CFR Part 60's limits and the verdicts computed from the numbers.
"""

from __future__ import annotations

import time

import numpy as np

from hexapilot import io as hio
from hexapilot.cli.options import add_platform_option, platform_from_arg
from hexapilot.cueing.chain import default_washout
from hexapilot.cueing.delay import PART60_TRANSPORT_DELAY, DelayResult, transport_delay
from hexapilot.cueing.omct import FREQUENCIES, TEST_NAMES, TESTS, OmctResult, run_omct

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


def register(sub) -> None:
    """Add the `omct` subcommand to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    from hexapilot.cli.cue import _set_option

    p = sub.add_parser(
        "omct",
        help="objective motion cueing test (ICAO 9625) and transport delay (14 CFR Part 60)",
        description="Drive the cueing chain (washout, closed loop, motion at the pilot's head) with "
        "sinusoids: the ten OMCT tests at twelve frequencies, gain and phase per point; step "
        "tests for the transport delay, beside Part 60's limits (docs/cueing.md).",
    )
    add_platform_option(p, help_tail="; default prototype, with its preset's default washout")
    _set_option(p)
    p.add_argument(
        "--tests",
        metavar="NAME,...",
        help=f"a subset of the tests ({', '.join(TEST_NAMES)}); default all",
    )
    p.add_argument(
        "--frequencies",
        metavar="W1,W2,...",
        help="frequencies [rad/s] instead of the twelve 0.1 ... 15.85 rad/s",
    )
    p.add_argument(
        "--rotation-amplitude", type=float, metavar="RAD_S", help="rotational input amplitude"
    )
    p.add_argument(
        "--translation-amplitude", type=float, metavar="M_S2", help="translational input amplitude"
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="six frequencies, 5 s settle, one fitted period (a few seconds)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the figure")
    p.add_argument("--out", required=True, metavar="DIR", help="the run folder to write")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace DIR if it exists (only once the new run is complete)",
    )
    p.set_defaults(func=cmd_omct)


def _floats(text: str, option: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"{option} {text!r}: not a comma-separated list of numbers") from None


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


def cmd_omct(args) -> int:
    """`hexapilot omct`: the OMCT and the transport delay into a run folder; returns the exit code.

    0 when every point was followed (statuses of nonlinearity included), 1 when some point's
    run failed (its status is in the table), 2 for bad input.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).
    """
    from hexapilot.cli.cue import platform_name, washout_from_settings

    platform = platform_from_arg(args.platform)
    washout = washout_from_settings(args.set, default_washout(platform))
    kw = dict(QUICK) if args.quick else {}
    if args.frequencies:
        kw["frequencies"] = _floats(args.frequencies, "--frequencies")
    tests = None
    if args.tests:
        tests = [x.strip() for x in args.tests.split(",") if x.strip()]
        unknown = [x for x in tests if x not in TEST_NAMES]
        if unknown:
            raise ValueError(f"--tests: unknown {unknown}; known: {', '.join(TEST_NAMES)}")
    amplitudes = {}
    for key, value, option in (
        ("rotation", args.rotation_amplitude, "--rotation-amplitude"),
        ("translation", args.translation_amplitude, "--translation-amplitude"),
    ):
        if value is not None:
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{option} must be > 0, got {value}")
            amplitudes[key] = value
    label = platform_name(platform, args.platform)
    params = {"platform": args.platform or "prototype", "quick": args.quick, "tests": tests}
    params.update({k: list(v) if isinstance(v, tuple) else v for k, v in kw.items()})
    meta = hio.make_meta("omct", None, params)
    with hio.RunFolder(args.out, meta, overwrite=args.overwrite) as run:
        t0 = time.perf_counter()
        r = run_omct(platform, washout, tests=tests, amplitudes=amplitudes, **kw)
        d = transport_delay(platform, washout, amplitudes=amplitudes)
        wall = time.perf_counter() - t0
        hio.write_csv(run.path("omct.csv"), OMCT_HEADER, omct_rows(r), meta)
        hio.write_markdown(run.path("omct.md"), omct_markdown(r), meta)
        hio.write_csv(
            run.path("delay.csv"),
            ["axis", "amplitude", "delay_s", "command_delay_s", "threshold", "status"],
            [
                [a.test, a.amplitude, a.delay, a.command_delay, a.threshold, a.status]
                for a in d.axes
            ],
            meta,
        )
        figures = []
        if not args.no_plots:
            from hexapilot import plots as base_plots
            from hexapilot.plots import cueing as plots

            figures.append(
                base_plots.save_figure(plots.plot_omct(r, label), run.path("omct.png"), meta)
            )
        hio.write_markdown(run.path("REPORT.md"), report(r, d, label, wall, figures), meta)
        out = run.out
    verdicts = d.verdicts()
    print(
        f"OMCT: {len(r.points)} points, {r.n_failed} not followed; transport delay "
        f"{1e3 * d.worst:.1f} ms ("
        + ", ".join(f"{k}: {'pass' if v else 'FAIL'}" for k, v in verdicts.items())
        + f"); {wall:.2f} s"
    )
    print(f"wrote {out}")
    return 0 if r.n_failed == 0 else 1
