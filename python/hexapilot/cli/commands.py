"""The other commands: ``simulate``, ``reproduce``, ``animate``, ``export-mjcf``, ``scenarios``."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from hexapilot import runs
from hexapilot.cli.options import scenario_from_args, write_config
from hexapilot.io import CliError, RunFolder, make_meta, now_iso, version, write_json
from hexapilot.paper import paper_genes
from hexapilot.scenario import builtin_scenarios, load_scenario

__all__ = ["cmd_animate", "cmd_export_mjcf", "cmd_reproduce", "cmd_scenarios", "cmd_simulate"]

# --- simulate ----------------------------------------------------------------------------------


def _with_gains(sc, kind: str, genes, origin: str):
    """The scenario with its controller and genes set, and the run's parameters."""
    sc = sc.with_overrides({"controller": {"type": kind, "genes": [float(g) for g in genes]}})
    params = {
        "scenario": sc.name,
        "controller": kind,
        "genes": genes,
        "gains_from": origin,
        "t_span": sc.t_span,
        "dt": sc.dt,
    }
    return sc, params


def _run_and_record(run, meta: dict, sc, kind: str, genes):
    """Run the scenario into ``run``: config.toml, metrics.json (with the wall time and, with
    the pilot, the delay margins), series.csv/npz. Returns the result and its metrics."""
    write_config(run.path("config.toml"), meta, sc)
    t0 = time.perf_counter()
    res = runs.run_scenario(sc, kind, genes)
    m = runs.result_metrics(res)
    m["wall_time_s"] = time.perf_counter() - t0
    if sc.pilot.enabled:
        from hexapilot.tuning.command import delay_margin_of

        m["delay_margin"] = delay_margin_of(kind, genes, sc.make_pilot())
    write_json(run.path("metrics.json"), m, meta)
    runs.write_series(run.path, res, "series", meta)
    return res, m


def cmd_simulate(args) -> int:
    """``hexapilot simulate``: one scenario with given gains; exit 1 if the run failed.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from hexapilot import plots

    sc = scenario_from_args(args)
    kind, genes, origin = runs.resolve_genes(sc, args.controller, args.genes, args.gains_file)
    sc, params = _with_gains(sc, kind, genes, origin)
    params.update(hold=sc.hold, pilot=sc.raw["pilot"], plant=sc.raw["plant"], model=sc.raw["model"])
    meta = make_meta("simulate", sc.tuning.seed, params)
    with RunFolder(args.out, meta, overwrite=args.overwrite) as run:
        res, m = _run_and_record(run, meta, sc, kind, genes)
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


def cmd_reproduce(args) -> int:
    """``hexapilot reproduce``: the paper's Section 5 end to end (:mod:`hexapilot.reproduce`).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from hexapilot import reproduce

    return reproduce.run(args)


# --- animate -----------------------------------------------------------------------------------


def cmd_animate(args) -> int:
    """``hexapilot animate``: snapshots and a GIF of a run.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from hexapilot import animate

    sc = scenario_from_args(args)
    if args.genes is None and args.gains_file is None and sc.genes is None:
        kind = args.controller or "ctc"
        genes = np.array(paper_genes(kind, "path1"))
        origin = f"the paper's {runs.paper_table(kind)}, path 1 (default)"
    else:
        kind, genes, origin = runs.resolve_genes(sc, args.controller, args.genes, args.gains_file)
    if args.frames < 2 or args.snapshots < 1 or args.fps < 1:
        raise CliError("--frames must be >= 2, --snapshots and --fps >= 1")
    sc, params = _with_gains(sc, kind, genes, origin)
    params.update(frames=args.frames, snapshots=args.snapshots, fps=args.fps)
    meta = make_meta("animate", sc.tuning.seed, params)
    with RunFolder(args.out, meta, overwrite=args.overwrite) as run:
        res, _ = _run_and_record(run, meta, sc, kind, genes)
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


# --- export-mjcf -------------------------------------------------------------------------------


def cmd_export_mjcf(args) -> int:
    """``hexapilot export-mjcf``: the mechanism as MJCF, written atomically.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    import hexapilot as hp
    from hexapilot.io import write_atomic
    from hexapilot.mjcf import to_mjcf

    if args.scenario is not None:
        plant = load_scenario(args.scenario).make_plant()
    else:
        plant = hp.Platform()
    if args.platform_mass is not None:
        try:
            plant.platform_mass = args.platform_mass
        except ValueError as exc:
            raise CliError(f"--platform-mass: {exc}") from None
    out = Path(args.out)
    if out.exists() and not args.overwrite:
        raise CliError(f"{out} exists (use --overwrite)")
    if out.is_dir():
        raise CliError(f"--out {out} is a folder; give the file to write (FILE.xml)")
    out.parent.mkdir(parents=True, exist_ok=True)
    text = to_mjcf(plant)
    stamp = (
        f"<!-- written by hexapilot {version()} export-mjcf at {now_iso()}; "
        f"platform_mass = {plant.platform_mass} kg -->\n"
    )
    if text.startswith("<?xml"):
        head, _, rest = text.partition("\n")
        text = head + "\n" + stamp + rest
    else:
        text = stamp + text
    write_atomic(out, text)
    print(f"wrote {out}")
    return 0


# --- scenarios ---------------------------------------------------------------------------------


def cmd_scenarios(args) -> int:
    """``hexapilot scenarios``: list the packaged scenarios, or validate and print one.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from importlib import resources

    if args.name:
        sc = load_scenario(args.name)  # validates
        if args.name in builtin_scenarios():
            print(
                (resources.files("hexapilot") / "scenarios" / f"{args.name}.toml").read_text(),
                end="",
            )
        else:
            print(sc.to_toml(), end="")
        return 0
    for name in builtin_scenarios():
        sc = load_scenario(name)
        print(f"{name:<12} {sc.description}")
    return 0
