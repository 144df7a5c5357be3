"""``hexapilot export-mjcf``: the mechanism as a MuJoCo MJCF model (docs/cli.md)."""

from __future__ import annotations

from pathlib import Path

from hexapilot.cli.options import CliError
from hexapilot.io import now_iso, version
from hexapilot.scenario import load_scenario

__all__ = ["cmd_export_mjcf", "register"]


def cmd_export_mjcf(args) -> int:
    """``hexapilot export-mjcf``: the mechanism as MJCF, written atomically.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from hexapilot._core import Platform
    from hexapilot.io import write_atomic
    from hexapilot.mjcf import to_mjcf

    if args.scenario is not None:
        plant = load_scenario(args.scenario).make_plant()
    else:
        plant = Platform()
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


def register(sub) -> None:
    """Add the `export-mjcf` subcommand to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    p = sub.add_parser(
        "export-mjcf",
        help="write the mechanism as a MuJoCo MJCF model",
        description="Write the platform (default: Platform(), or a "
        "scenario's plant) as MJCF for MuJoCo (hexapilot.mjcf).",
    )
    p.add_argument("--out", required=True, metavar="FILE.xml")
    p.add_argument("--scenario", metavar="NAME|FILE.toml", help="take the scenario's plant")
    p.add_argument("--platform-mass", type=float, metavar="KG")
    p.add_argument("--overwrite", action="store_true")
    p.set_defaults(func=cmd_export_mjcf)
