"""The settings of ``hexapilot reproduce`` and its log."""

from __future__ import annotations

import time
from dataclasses import dataclass

from hexapilot.io import CliError
from hexapilot.paper import TABLE_I

__all__ = ["Log", "Settings", "settings_from_args"]


@dataclass
class Settings:
    """The settings of a ``reproduce`` run.

    Attributes
    ----------
    quick : bool
        The --quick settings (population 20, 5 generations).
    seed : int
        The seed of every run.
    population, generations : int
        GA sizes of every tuning run.
    t_span : float or None
        Duration of every run [s] (None: each scenario's own).
    landscape_grid : int
        Grid points per direction of the cost landscape.
    gif_frames : int
        Frames of the twist's animation.
    threads : int or None
        Evaluation threads.
    progress : bool
        Show progress bars.
    """

    quick: bool
    seed: int
    population: int
    generations: int
    t_span: float | None  # None: each scenario's own (4 s paths and twist, 2 s step)
    landscape_grid: int
    gif_frames: int
    threads: int | None
    progress: bool

    def as_dict(self) -> dict:
        """The settings as a plain dict."""
        return dict(self.__dict__)


def settings_from_args(args) -> Settings:
    """The settings of ``hexapilot reproduce`` from its options, checked (CliError).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``hexapilot reproduce``.
    """
    quick = bool(args.quick)
    s = Settings(
        quick=quick,
        seed=int(args.seed),
        population=args.population
        if args.population is not None
        else (20 if quick else TABLE_I["population"]),
        generations=args.generations
        if args.generations is not None
        else (5 if quick else TABLE_I["generations"]),
        t_span=args.t_span,
        landscape_grid=args.landscape_grid
        if args.landscape_grid is not None
        else (11 if quick else 21),
        gif_frames=args.gif_frames if args.gif_frames is not None else (24 if quick else 60),
        threads=args.threads,
        progress=not args.no_progress,
    )
    if s.population < 2 or s.generations < 0:
        raise CliError(
            f"--population must be >= 2 and --generations >= 0, got "
            f"{s.population} and {s.generations}"
        )
    if s.threads is not None and s.threads < 1:
        raise CliError(f"--threads must be >= 1, got {s.threads}")
    if s.landscape_grid < 2 or s.gif_frames < 2:
        raise CliError("--landscape-grid and --gif-frames must be >= 2")
    if s.t_span is not None and s.t_span <= 0.2:
        raise CliError("--t-span must be longer than the pilot's 0.2 s delay")
    return s


class Log:
    """Progress lines with the time since the start, on stdout."""

    def __init__(self) -> None:
        self.t0 = time.perf_counter()

    def __call__(self, msg: str) -> None:
        """Print ``msg`` with the elapsed time.

        Parameters
        ----------
        msg : str
            The line.
        """
        print(f"[{time.perf_counter() - self.t0:7.1f} s] {msg}", flush=True)
