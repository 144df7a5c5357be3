"""The settings of the paper's Section 5 end to end (``hexapilot reproduce``) and its log."""

from __future__ import annotations

import time
from dataclasses import dataclass

__all__ = ["Log", "Settings"]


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
