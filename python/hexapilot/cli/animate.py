"""``hexapilot animate``: snapshots and a GIF of a scenario's run (docs/cli.md)."""

from __future__ import annotations

import numpy as np

from hexapilot.cli import gains
from hexapilot.cli.options import (
    CliError,
    add_gains_options,
    add_out_options,
    add_scenario_options,
    scenario_from_args,
)
from hexapilot.io import RunFolder, make_meta
from hexapilot.paper import paper_genes
from hexapilot.studies import runs

__all__ = ["cmd_animate", "register"]


def cmd_animate(args) -> int:
    """``hexapilot animate``: snapshots and a GIF of a run.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from hexapilot.plots import animate

    sc = scenario_from_args(args)
    if args.genes is None and args.gains_file is None and sc.genes is None:
        kind = args.controller or "ctc"
        genes = np.array(paper_genes(kind, "path1"))
        origin = f"the paper's {runs.paper_table(kind)}, path 1 (default)"
    else:
        kind, genes, origin = gains.resolve_genes(sc, args.controller, args.genes, args.gains_file)
    if args.frames < 2 or args.snapshots < 1 or args.fps < 1:
        raise CliError("--frames must be >= 2, --snapshots and --fps >= 1")
    sc, params = runs.with_gains(sc, kind, genes, origin)
    params.update(frames=args.frames, snapshots=args.snapshots, fps=args.fps)
    meta = make_meta("animate", sc.tuning.seed, params)
    with RunFolder(args.out, meta, overwrite=args.overwrite) as run:
        res, _ = runs.run_and_record(run, meta, sc, kind, genes)
        files = animate.write_animation(
            sc.make_plant(),
            res,
            run.tmp,
            trajectory_name=sc.trajectory,
            n_snapshots=args.snapshots,
            gif_frames=args.frames,
            fps=args.fps,
            meta=meta,
            title=f"{sc.name}, {kind.upper()}",
        )
        out = run.out
    print(
        f"status: {res.status}; snapshots {files['snapshots'].name}, animation "
        f"{files['animation'].name}"
    )
    print(f"wrote {out}")
    return 0 if res.status == "ok" else 1


def register(sub) -> None:
    """Add the `animate` subcommand to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    p = sub.add_parser(
        "animate",
        help="3D snapshots (Fig. 4-like) and an animated GIF",
        description="Simulate a scenario and draw the platform and its legs: "
        "snapshots.png (a grid of 9 frames; for the twist 1-5 the "
        "first phase, 6-9 its reverse) and animation.gif.",
    )
    add_scenario_options(p, default="twist")
    add_gains_options(p, required=False)
    add_out_options(p)
    p.add_argument("--frames", type=int, default=60, help="GIF frames (default 60)")
    p.add_argument("--fps", type=int, default=15, help="GIF frames per second (default 15)")
    p.add_argument("--snapshots", type=int, default=9, help="snapshot frames (default 9)")
    p.set_defaults(func=cmd_animate)
