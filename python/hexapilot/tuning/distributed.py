"""Evaluating a tuning problem on a Dask distributed cluster (:class:`DaskEvaluator`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from hexapilot.tuning.problem import Problem

__all__ = ["CONNECT_TIMEOUT", "DaskEvaluator"]

CONNECT_TIMEOUT = 10
"""Seconds to wait for a Dask scheduler before giving up (a ConnectionError)."""


def _evaluate_chunk(kind: type, spec: Mapping[str, Any], genes: np.ndarray) -> np.ndarray:
    """Worker side of :class:`DaskEvaluator`: rebuild the problem (its class travels by
    reference, its settings as plain data), evaluate one chunk."""
    return kind.from_spec(spec).evaluate(genes)


class DaskEvaluator:
    """Evaluate a tuning problem (:class:`~hexapilot.tuning.problem.Problem`) on a Dask
    distributed cluster.

    The population is split into chunks; each chunk is one task in which a worker rebuilds
    the problem from plain data (its ``to_spec``: a Platform is a pybind11
    object that does not pickle, so its parameters travel instead) and calls
    :func:`hexapilot.simulate_batch` on it. Costs come back in population order and equal
    the local path's. Workers need hexapilot installed; run them with one Dask thread each
    (``dask worker ADDRESS --nthreads 1``) and let simulate_batch use the machine's cores
    (``problem.threads``, default all).

    Parameters
    ----------
    problem : TuningProblem or CueingProblem
        What to evaluate (a :class:`~hexapilot.tuning.cueing.CueingProblem` travels with its
        recorded motions).
    scheduler : str or distributed.Client
        Scheduler address ("tcp://host:8786") or a connected Client (not closed by us).
    chunks : int, optional
        Number of chunks per population; default the number of workers.
    """

    def __init__(self, problem: Problem, scheduler: Any, chunks: int | None = None) -> None:
        from dask.distributed import Client

        self.problem = problem
        self._own_client = not isinstance(scheduler, Client)
        if self._own_client:
            try:
                self.client = Client(scheduler, timeout=CONNECT_TIMEOUT)
            except (OSError, TimeoutError) as exc:
                raise ConnectionError(
                    f"scheduler: cannot reach the Dask scheduler {scheduler!r} within "
                    f"{CONNECT_TIMEOUT} s ({exc})"
                ) from None
        else:
            self.client = scheduler
        self.chunks = chunks
        self._spec = problem.to_spec()
        self._kind = type(problem)

    def __call__(self, genes: np.ndarray) -> np.ndarray:
        """Costs (N,) of genes (N, G), like the problem's ``evaluate``.

        Parameters
        ----------
        genes : array, shape (N, G)
            Gene vectors in gene order.
        """
        genes = np.ascontiguousarray(genes, dtype=float)
        if len(genes) == 0:
            return np.empty(0)
        n_chunks = self.chunks or max(1, len(self.client.scheduler_info()["workers"]))
        parts = [p for p in np.array_split(genes, min(n_chunks, len(genes))) if len(p)]
        futures = [
            self.client.submit(_evaluate_chunk, self._kind, self._spec, part, pure=False)
            for part in parts
        ]
        return np.concatenate(self.client.gather(futures))

    evaluate = __call__

    def close(self) -> None:
        """Close the client if this evaluator opened it."""
        if self._own_client:
            self.client.close()

    def __enter__(self) -> DaskEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
