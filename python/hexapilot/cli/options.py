"""The options every command shares, the scenario they make, and the config file written."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hexapilot.genes import CONTROLLERS
from hexapilot.scenario import PilotConfig, builtin_scenarios, load_scenario

__all__ = [
    "CliError",
    "add_gains_options",
    "add_out_options",
    "add_platform_option",
    "add_scenario_options",
    "eprint",
    "floats",
    "pair",
    "platform_from_arg",
    "scenario_from_args",
]


class CliError(Exception):
    """A user error the command line reports on stderr with exit code 2 (no traceback)."""


# --- option helpers ----------------------------------------------------------------------------


def eprint(*a) -> None:
    print(*a, file=sys.stderr)


def floats(text: str) -> list[float]:
    """A comma-separated list of numbers (an argparse type).

    Parameters
    ----------
    text : str
        The option's value.
    """
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"not a comma-separated list of numbers: {text!r}"
        ) from None


def pair(text: str) -> list[float]:
    """LOW,HIGH (an argparse type).

    Parameters
    ----------
    text : str
        The option's value.
    """
    v = floats(text)
    if len(v) != 2:
        raise argparse.ArgumentTypeError(f"need LOW,HIGH, got {text!r}")
    return v


def add_scenario_options(p: argparse.ArgumentParser, *, default: str | None = None):
    """The options that choose and override a scenario.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    default : str, optional
        The default scenario (None: --scenario is required).
    """
    p.add_argument(
        "--scenario",
        default=default,
        required=default is None,
        metavar="NAME|FILE.toml",
        help=f"a built-in scenario ({', '.join(builtin_scenarios())}) or a scenario "
        f"TOML file{f' (default: {default})' if default else ''}",
    )
    p.add_argument("--t-span", type=float, metavar="S", help="duration (s); overrides t_span")
    p.add_argument("--dt", type=float, metavar="S", help="fixed step (s); overrides dt")
    p.add_argument(
        "--pilot-delay",
        type=float,
        metavar="S",
        help="pilot transport delay T (s); enables the pilot (Eq. 44)",
    )
    p.add_argument(
        "--pilot-lag",
        type=float,
        metavar="S",
        help="pilot lag constant t_lag (s); enables the pilot (Eq. 44)",
    )
    p.add_argument(
        "--pilot",
        action="store_true",
        help="put the scenario's pilot in the loop (default T = "
        f"{PilotConfig().delay:g} s, t_lag = {PilotConfig().lag:g} s)",
    )
    p.add_argument("--no-pilot", action="store_true", help="take the pilot out of the loop")
    p.add_argument(
        "--platform-mass",
        type=float,
        metavar="KG",
        help="the plant's platform mass (kg); the controller's model keeps its own",
    )
    p.add_argument(
        "--model-mass", type=float, metavar="KG", help="the controller model's platform mass (kg)"
    )
    add_platform_option(
        p,
        help_tail=": the base of the plant and of the controller's model, under the scenario's "
        "[plant] and [model] tables",
    )


def add_platform_option(p: argparse.ArgumentParser, *, help_tail: str = ""):
    """--platform NAME|FILE.toml: a preset or a platform TOML file (:func:`platform_from_arg`).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    help_tail : str
        Appended to the help text (what the platform is used for).
    """
    from hexapilot._core import Platform

    p.add_argument(
        "--platform",
        metavar="NAME|FILE.toml",
        help=f"a platform preset ({', '.join(Platform.preset_names)}; docs/mechanism.md) or a "
        f"platform TOML file (Platform.to_toml's [platform] table){help_tail}",
    )


def platform_from_arg(text: str | None, option: str = "--platform"):
    """The Platform a ``--platform`` value names: a preset's name, or a TOML file's path.

    Parameters
    ----------
    text : str or None
        A name in ``Platform.preset_names`` or the path of a TOML file with one ``[platform]``
        table (``Platform.from_toml``); None gives the prototype.
    option : str
        The option's name, for error messages.

    Returns
    -------
    Platform

    Raises
    ------
    CliError
        For an unknown name or a file that does not exist or does not hold a valid platform,
        naming the option and the value.
    """
    from hexapilot._core import Platform

    if text is None:
        return Platform()
    if text in Platform.preset_names:
        return Platform.preset(text)
    path = Path(text)
    if not path.is_file():
        raise CliError(
            f"{option} {text!r}: not a platform preset ({', '.join(Platform.preset_names)}) "
            "nor an existing TOML file"
        )
    try:
        return Platform.from_toml(path)
    except (ValueError, TypeError, OSError) as exc:
        raise CliError(f"{option} {text}: {exc}") from None


def add_gains_options(p: argparse.ArgumentParser, required: bool = True):
    """--controller, --genes and --gains-file.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    required : bool
        Whether the command needs gains (else the paper's are the default).
    """
    p.add_argument(
        "--controller",
        choices=CONTROLLERS,
        help="ctc (Eq. 27) or nct (Eqs. 30-32); default: the scenario's, or the gains file's",
    )
    g = p.add_argument_group(
        "gains" + ("" if required else " (default: the paper's Table III path-1 CTC gains)")
    )
    g.add_argument(
        "--genes",
        metavar="G1,G2,...|paper",
        help="comma-separated genes in docs/mechanism.md's order (ctc: kv1,kp1,...,"
        "kv6,kp6; nct: those 12 then alpha1,alpha2,delta1,delta2), or 'paper' "
        "for the paper's Table III/IV gains of the scenario's path",
    )
    g.add_argument(
        "--gains-file",
        metavar="best.json",
        help="a JSON file with 'genes' (and 'controller'), e.g. tune's best.json",
    )


def add_out_options(p: argparse.ArgumentParser):
    """--out and --overwrite.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    """
    p.add_argument("--out", required=True, metavar="DIR", help="the run folder to write")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace DIR if it exists (only once the new run is complete)",
    )


def scenario_from_args(args):
    """Load the scenario and apply the command-line overrides (validated like the file).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (those of :func:`add_scenario_options`).
    """
    sc = load_scenario(args.scenario)
    if getattr(args, "platform", None) is not None:
        sc = _on_platform(sc, platform_from_arg(args.platform))
    o: dict = {}
    if args.t_span is not None:
        o["t_span"] = args.t_span
    if args.dt is not None:
        o["dt"] = args.dt
    pilot: dict = {}
    if args.pilot or args.pilot_delay is not None or args.pilot_lag is not None:
        pilot["enabled"] = True
    if args.pilot_delay is not None:
        pilot["delay"] = args.pilot_delay
    if args.pilot_lag is not None:
        pilot["lag"] = args.pilot_lag
    if args.no_pilot:
        if pilot:
            raise CliError("--no-pilot contradicts --pilot/--pilot-delay/--pilot-lag")
        pilot["enabled"] = False
    if pilot:
        o["pilot"] = pilot
    if args.platform_mass is not None:
        o["plant"] = {"platform_mass": args.platform_mass}
    if args.model_mass is not None:
        if sc.model_same_as_plant:
            raise CliError("--model-mass: the scenario's model is the plant (same_as_plant)")
        o["model"] = {"platform_mass": args.model_mass}
    return sc.with_overrides(o) if o else sc


def _on_platform(sc, platform):
    """The scenario with ``platform`` as the base of its plant and model (their tables win)."""
    base = platform.to_dict()
    o = {}
    for table in ("plant",) + (() if sc.model_same_as_plant else ("model",)):
        own = dict(sc.raw.get(table) or {})
        merged = {
            k: v
            for k, v in base.items()
            if not (k == "crank_axis_angles" and "crank_axis_angles_deg" in own)
        }
        merged.update(own)
        o[table] = merged
    return sc.with_overrides(o)
