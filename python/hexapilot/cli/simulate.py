"""``hexapilot simulate``: one scenario with given gains into a run folder (docs/cli.md)."""

from __future__ import annotations

from hexapilot.cli import gains
from hexapilot.cli.options import (
    add_gains_options,
    add_out_options,
    add_scenario_options,
    scenario_from_args,
)
from hexapilot.io import RunFolder, make_meta
from hexapilot.studies import runs

__all__ = ["cmd_simulate", "register"]


# --- simulate ----------------------------------------------------------------------------------


def cmd_simulate(args) -> int:
    """``hexapilot simulate``: one scenario with given gains; exit 1 if the run failed.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from hexapilot import plots

    sc = scenario_from_args(args)
    kind, genes, origin = gains.resolve_genes(sc, args.controller, args.genes, args.gains_file)
    sc, params = runs.with_gains(sc, kind, genes, origin)
    params.update(hold=sc.hold, pilot=sc.raw["pilot"], plant=sc.raw["plant"], model=sc.raw["model"])
    meta = make_meta("simulate", sc.tuning.seed, params)
    with RunFolder(args.out, meta, overwrite=args.overwrite) as run:
        res, m = runs.run_and_record(run, meta, sc, kind, genes)
        if not args.no_plots and len(res.t) > 1:
            fig = plots.plot_simulation(res, f"{sc.name}, {kind.upper()}")
            plots.save_figure(fig, run.path("simulation.png"), meta)
        out = run.out
    print(
        runs.format_metrics(
            res, f"scenario {sc.name} ({sc.source}), controller {kind}, gains from {origin}"
        )
    )
    if "delay_margin" in m:
        print(
            "delay margin per axis (s):",
            ", ".join(f"{x:.4g}" for x in m["delay_margin"]["delay_margin_s"]),
        )
    print(f"wrote {out}")
    return 0 if res.status == "ok" else 1


# --- reproduce ---------------------------------------------------------------------------------


# --- animate -----------------------------------------------------------------------------------


# --- export-mjcf -------------------------------------------------------------------------------


# --- scenarios ---------------------------------------------------------------------------------


def register(sub) -> None:
    """Add the `simulate` subcommand to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    p = sub.add_parser(
        "simulate",
        help="run one scenario with given gains; print the metrics",
        description="Run one scenario with given gains: prints the cost (Eq. 39),"
        " max and RMS error per axis (angles in degrees) and the "
        "status; writes config.toml, metrics.json, series.csv/npz "
        "and simulation.png. Exit code 1 if the run failed.",
    )
    add_scenario_options(p)
    add_gains_options(p)
    add_out_options(p)
    p.add_argument("--no-plots", action="store_true", help="skip the figure")
    p.set_defaults(func=cmd_simulate)
