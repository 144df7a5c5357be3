"""The ``hexapilot`` command line: simulate, tune, reproduce, animate, export-mjcf, scenarios, fly, cue,
cue-all, omct, view.

Every command that writes results writes a run folder: the scenario used (``config.toml``),
results as CSV / npz / JSON, figures as PNG, and ``manifest.json`` last (with ``status``).
``simulate``, ``animate`` and ``reproduce`` write into a hidden ``.NAME.partial`` folder and
rename it to NAME at the end; ``tune`` writes in place (so that an interrupted run leaves its
checkpoint) and its manifest says ``running``, ``interrupted`` or ``complete``.

Degrees appear only here and in files meant for people (CSV, Markdown, plots); the library
works in radians. Bad input (scenario files, options) exits with code 2 and a message on
stderr naming the field; set HEXAPILOT_TRACEBACK=1 to see tracebacks.

See docs/cli.md.
"""

from __future__ import annotations

import argparse
import os
import sys

from hexapilot.cli import (
    animate,
    cue,
    cue_all,
    export_mjcf,
    omct,
    reproduce,
    scenarios,
    send,
    serve,
    simulate,
    tune,
    view,
)
from hexapilot.cli.options import CliError, eprint
from hexapilot.io import RunFolderError, version
from hexapilot.scenario import ScenarioError

__all__ = ["build_parser", "main"]


# --- parser ------------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="hexapilot",
        description="Simulate and tune the 6-RSU motion platform of a flight simulator "
        "(computed-torque CTC and NCT controllers, pilot in the loop, GA tuning).",
        epilog="Units: SI; angles in degrees on the command line and in output tables. "
        "See docs/cli.md.",
    )
    ap.add_argument("--version", action="version", version=f"hexapilot {version()}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    for command in (
        simulate,
        tune,
        reproduce,
        animate,
        export_mjcf,
        scenarios,
        cue,
        cue_all,
        omct,
        serve,
        send,
        view,
    ):
        command.register(sub)  # fly and cue come from cli/cue.py (docs/cueing.md)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hexapilot`` console script. Returns the exit code:
    0 success, 1 a run that ended in failure (e.g. diverged), 2 bad input, 130 interrupted.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: sys.argv[1:]).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    debug = os.environ.get("HEXAPILOT_TRACEBACK", "") not in ("", "0")
    try:
        return int(args.func(args) or 0)
    except (ScenarioError, CliError) as exc:
        if debug:
            raise
        eprint(f"hexapilot {args.command}: error: {exc}")
        return 2
    except RunFolderError as exc:
        if debug:
            raise
        eprint(f"hexapilot {args.command}: error: {_run_folder_message(exc)}")
        return 2
    except KeyboardInterrupt:
        eprint(f"hexapilot {args.command}: interrupted")
        return 130
    except BrokenPipeError:  # e.g. `hexapilot simulate ... | head`: the run itself is written
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except ValueError as exc:  # the library's own validation of a value we passed on
        if debug:
            raise
        eprint(f"hexapilot {args.command}: error: {exc}")
        return 2
    except OSError as exc:  # unwritable or missing folder, full disk, unreachable scheduler
        if debug:
            raise
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        eprint(f"hexapilot {args.command}: error: {exc.strerror or exc}{where}")
        return 2
    except MemoryError:
        if debug:
            raise
        eprint(
            f"hexapilot {args.command}: error: out of memory; ask for a smaller run "
            "(shorter --t-span, smaller population)"
        )
        return 2


def _run_folder_message(exc: RunFolderError) -> str:
    """A refused run folder in the command line's terms: how to fix it with --out, --overwrite."""
    if exc.reason == "exists":
        return f"{exc} (use --overwrite to replace it)"
    if exc.reason == "not_run_folder":
        return f"--overwrite: {exc}"
    if exc.reason == "inside_run":
        return f"--out: {exc}; choose a folder outside it"
    if exc.reason == "locked":
        return f"{exc}; wait for it to finish or choose another --out"
    return str(exc)
