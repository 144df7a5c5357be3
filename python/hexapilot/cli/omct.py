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
from hexapilot.cueing.delay import check_amplitudes, transport_delay
from hexapilot.cueing.omct import (
    FIT_PERIODS,
    SETTLE_PERIODS,
    SETTLE_TIME,
    TEST_NAMES,
    check_omct,
    run_omct,
)
from hexapilot.studies import omct as omct_study


def register(sub) -> None:
    """Add the `omct` subcommand to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    from hexapilot.cli.cue import _set_option, _washout_option

    p = sub.add_parser(
        "omct",
        help="objective motion cueing test (ICAO 9625) and transport delay (14 CFR Part 60)",
        description="Drive the cueing chain (washout, closed loop, motion at the pilot's head) with "
        "sinusoids: the ten OMCT tests at twelve frequencies, gain and phase per point; step "
        "tests for the transport delay, beside Part 60's limits (docs/cueing.md).",
    )
    add_platform_option(p, help_tail="; default prototype, with its preset's default washout")
    _set_option(p)
    _washout_option(p)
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


def cmd_omct(args) -> int:
    """`hexapilot omct`: the OMCT and the transport delay into a run folder; returns the exit code.

    0 when every point was followed (statuses of nonlinearity included), 1 when some point's
    run failed (its status is in the table), 2 for bad input.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).
    """
    from hexapilot.cli.cue import washout_from_args
    from hexapilot.studies.cue import platform_name

    platform = platform_from_arg(args.platform)
    washout = washout_from_args(args, platform)
    kw = dict(omct_study.QUICK) if args.quick else {}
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
    # Every refusal before the run folder is opened, in this command's options.
    check_omct(
        tests,
        kw.get("frequencies"),
        kw.get("dt"),
        kw.get("settle_periods", SETTLE_PERIODS),
        kw.get("settle_time", SETTLE_TIME),
        kw.get("fit_periods", FIT_PERIODS),
        {"tests": "--tests", "frequencies": "--frequencies"},
    )
    check_amplitudes(amplitudes)
    label = platform_name(platform, args.platform)
    params = {
        "platform": args.platform or "prototype",
        "washout_kind": args.washout,
        "quick": args.quick,
        "tests": tests,
    }
    params.update({k: list(v) if isinstance(v, tuple) else v for k, v in kw.items()})
    meta = hio.make_meta("omct", None, params)
    with hio.RunFolder(args.out, meta, overwrite=args.overwrite) as run:
        t0 = time.perf_counter()
        r = run_omct(platform, washout, tests=tests, amplitudes=amplitudes, **kw)
        d = transport_delay(platform, washout, amplitudes=amplitudes)
        wall = time.perf_counter() - t0
        hio.write_csv(run.path("omct.csv"), omct_study.OMCT_HEADER, omct_study.omct_rows(r), meta)
        hio.write_markdown(run.path("omct.md"), omct_study.omct_markdown(r), meta)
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
        hio.write_markdown(
            run.path("REPORT.md"), omct_study.report(r, d, label, wall, figures), meta
        )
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
