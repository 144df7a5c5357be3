"""``hexapilot scenarios``: list the packaged scenarios, or validate and print one (docs/cli.md)."""

from __future__ import annotations

from hexapilot.scenario import builtin_scenarios, load_scenario

__all__ = ["cmd_scenarios", "register"]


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


def register(sub) -> None:
    """Add the `scenarios` subcommand to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers
        The ``hexapilot`` parser's subcommands.
    """
    p = sub.add_parser(
        "scenarios",
        help="list the built-in scenarios, or print one",
        description="Without NAME: list the built-in scenarios. With NAME "
        "(or a file): validate it and print its TOML.",
    )
    p.add_argument("name", nargs="?", metavar="NAME|FILE.toml")
    p.set_defaults(func=cmd_scenarios)
