"""The optimisers' names and Table I's GA settings as a validated record (:class:`GASettings`).

Apart from :mod:`~hexapilot.tuning.ga` so that a scenario's [tuning] table can be read and
checked without loading DEAP.
"""

from __future__ import annotations

import dataclasses

from hexapilot.paper import TABLE_I

__all__ = ["OPTIMIZERS", "GASettings"]

OPTIMIZERS = ("ga", "cmaes")
"""The optimisers: the GA of Table I (:func:`~hexapilot.tuning.tune`) and CMA-ES
(:func:`~hexapilot.tuning.tune_cmaes`)."""


@dataclasses.dataclass(frozen=True)
class GASettings:
    """Table I's GA settings, as docs/mechanism.md reads them.

    Attributes
    ----------
    population : int
        Individuals per generation (Table I: 100).
    generations : int
        Generations after the initial one (Table I: 100).
    crossover_rate : float
        Probability that a pair mates (Table I: 0.75).
    mutation_rate : float
        Probability that a gene of a child is redrawn uniformly (Table I: 0.02).
    tournament_size : int
        Individuals per tournament (our reading: 3).
    hall_of_fame : int
        Best distinct individuals kept.
    """

    population: int = TABLE_I["population"]
    generations: int = TABLE_I["generations"]
    crossover_rate: float = TABLE_I["crossover_rate"]
    mutation_rate: float = TABLE_I["mutation_rate"]
    tournament_size: int = TABLE_I["tournament_size"]
    hall_of_fame: int = 10

    def __post_init__(self) -> None:
        for name in ("population", "tournament_size", "hall_of_fame"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name}: must be >= 1, got {getattr(self, name)}")
        if int(self.generations) < 0:
            raise ValueError(f"generations: must be >= 0, got {self.generations}")
        for name in ("crossover_rate", "mutation_rate"):
            if not 0.0 <= float(getattr(self, name)) <= 1.0:
                raise ValueError(f"{name}: must be in [0, 1], got {getattr(self, name)}")
