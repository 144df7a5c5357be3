"""What a tuning problem is: the :class:`Problem` protocol the optimisers, their checkpoints and
the Dask evaluator work on, whatever is tuned.

Two problems implement it: :class:`~hexapilot.tuning.controller.TuningProblem` (a controller's
gains on a trajectory) and :class:`~hexapilot.tuning.cueing.CueingProblem` (the washout's
parameters over manoeuvres). The driver (:mod:`~hexapilot.tuning.driver`) asks a problem for
its costs, bounds, records and its own checks; it never asks which problem it is.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np

from hexapilot.genes import GeneBounds

__all__ = ["AGGREGATES", "Problem", "aggregate_costs"]

AGGREGATES = ("worst", "mean")
"""How a problem combines its costs over several cases (plants, manoeuvres): the worst
(largest) or the mean; a failure (inf) in any case gives inf either way."""


def aggregate_costs(per_case: np.ndarray, aggregate: str) -> np.ndarray:
    """Costs (N,) from costs per gene vector and case (N, C) by ``aggregate``; inf where any
    case failed (a non-finite cost).

    Parameters
    ----------
    per_case : array (N, C)
        Cost of each gene vector (row) in each case (column).
    aggregate : {"worst", "mean"}
        :data:`AGGREGATES`.
    """
    if aggregate not in AGGREGATES:
        raise ValueError(
            f"aggregate: unknown aggregate {aggregate!r}; expected one of {AGGREGATES}"
        )
    per_case = np.asarray(per_case, dtype=float)
    agg = per_case.max(axis=1) if aggregate == "worst" else per_case.mean(axis=1)
    return np.where(np.isfinite(per_case).all(axis=1) & np.isfinite(agg), agg, np.inf)


@runtime_checkable
class Problem(Protocol):
    """A population of gene vectors to costs, with its bounds and its records.

    Attributes
    ----------
    label : str
        What a run records as the tuned "controller": a controller's name
        (:data:`hexapilot.genes.CONTROLLERS`) or "cueing".
    bounds : GeneBounds
        The search bounds, in gene order.
    """

    @property
    def label(self) -> str: ...

    @property
    def bounds(self) -> GeneBounds: ...

    def evaluate(self, genes: np.ndarray) -> np.ndarray:
        """Costs (N,) of gene vectors; inf for a failed run.

        Parameters
        ----------
        genes : array (N, G)
            Gene vectors in gene order.
        """
        ...

    def describe(self) -> dict[str, Any]:
        """Every setting that decides the costs, for a run's records (a resumed run compares
        it); without what does not (threads)."""
        ...

    def to_spec(self) -> dict[str, Any]:
        """Everything needed to rebuild the problem in another process, as plain data."""
        ...

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any]) -> Problem:
        """The problem :meth:`to_spec` described.

        Parameters
        ----------
        spec : mapping
            As :meth:`to_spec` returns.
        """
        ...

    def resolve_bounds(self, bounds: Any) -> GeneBounds:
        """Bounds given to an optimiser, resolved against the problem (ValueError when the
        problem does not take them).

        Parameters
        ----------
        bounds : GeneBounds, mapping or array (G, 2)
            The bounds or overrides given.
        """
        ...

    def result_extra(self, best: np.ndarray) -> dict[str, Any]:
        """What a result records beyond the cost.

        Parameters
        ----------
        best : array (G,)
            The best gene vector.
        """
        ...
