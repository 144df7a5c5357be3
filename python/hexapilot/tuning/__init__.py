"""Tuning the computed-torque controllers: the paper's genetic algorithm and beyond.

The paper (Section 4.2, Table I) tunes the gains of CTC (Eq. 27) and NCT (Eqs. 30-32) with a
real-coded genetic algorithm whose fitness is the acceleration-error cost of Eq. 39. This
package implements that GA with DEAP, as docs/mechanism.md reads Table I, and adds what a user
needs around it. One module per part:

- :mod:`~hexapilot.tuning.problem`: what a problem is (:class:`Problem`, the protocol the
  optimisers work on) and how costs over several cases combine;
- :mod:`~hexapilot.tuning.controller`: a controller to tune (:class:`TuningProblem`), evaluated
  for a whole population in one call of the C++ batch on all cores; the composite cost; robust
  plants (:func:`mass_variants`);
- :mod:`~hexapilot.tuning.distributed`: the same on a Dask cluster (:class:`DaskEvaluator`);
- :mod:`~hexapilot.tuning.driver`: what both optimisers share (individuals, statistics, the
  run's scaffold);
- :mod:`~hexapilot.tuning.ga`: the GA (:func:`tune`), seeded and reproducible, checkpointed
  every generation so that an interrupted run resumes to exactly the uninterrupted result; its
  settings (:class:`GASettings`) in :mod:`~hexapilot.tuning.settings`;
- :mod:`~hexapilot.tuning.checkpoint`: the checkpoint, validated on resume;
- :mod:`~hexapilot.tuning.cmaes`: CMA-ES on the same cost and bounds (:func:`tune_cmaes`);
- :mod:`~hexapilot.tuning.results`: :class:`TuningResult`, and the optimiser comparison
  (:func:`comparison_table`);
- :mod:`~hexapilot.tuning.landscape`: a 2-D slice of the cost (:func:`cost_landscape`);
- :mod:`~hexapilot.tuning.cueing`: tuning the motion cueing's washout (:class:`CueingProblem`).

A scenario's tuning into a run folder, and its report, are studies
(:mod:`hexapilot.studies.tune`, :mod:`hexapilot.studies.cueing_tune`).

Gene names, bounds and intervals are in :mod:`hexapilot.genes`; the delay margins of tuned
gains in :mod:`hexapilot.analysis`.

The names below load their module on first use (PEP 562): reading a scenario's [tuning]
table (:mod:`~hexapilot.tuning.settings`) does not load DEAP.
"""

from __future__ import annotations

import importlib
from typing import Any

_SOURCES = {
    # hexapilot.genes
    "AXES": "hexapilot.genes",
    "CONTROLLERS": "hexapilot.genes",
    "CUEING_BOUNDS": "hexapilot.genes",
    "DEFAULT_BOUNDS": "hexapilot.genes",
    "PILOT_BOUNDS": "hexapilot.genes",
    "STABILITY_INTERVALS": "hexapilot.genes",
    "GeneBounds": "hexapilot.genes",
    "cueing_bounds": "hexapilot.genes",
    "gene_bounds": "hexapilot.genes",
    "gene_names": "hexapilot.genes",
    # hexapilot.tuning.checkpoint
    "CHECKPOINT_NAME": "hexapilot.tuning.checkpoint",
    "CheckpointError": "hexapilot.tuning.checkpoint",
    "load_checkpoint": "hexapilot.tuning.checkpoint",
    # hexapilot.tuning.cmaes
    "tune_cmaes": "hexapilot.tuning.cmaes",
    # hexapilot.tuning.cueing
    "CueingProblem": "hexapilot.tuning.cueing",
    # hexapilot.tuning.distributed
    "DaskEvaluator": "hexapilot.tuning.distributed",
    # hexapilot.tuning.driver
    "Individual": "hexapilot.tuning.driver",
    # hexapilot.tuning.ga
    "crossover_arithmetic": "hexapilot.tuning.ga",
    "mutate_uniform": "hexapilot.tuning.ga",
    "random_individual": "hexapilot.tuning.ga",
    "select_tournament": "hexapilot.tuning.ga",
    "tune": "hexapilot.tuning.ga",
    "vary": "hexapilot.tuning.ga",
    # hexapilot.tuning.settings
    "GASettings": "hexapilot.tuning.settings",
    "OPTIMIZERS": "hexapilot.tuning.settings",
    # hexapilot.tuning.landscape
    "CostLandscape": "hexapilot.tuning.landscape",
    "cost_landscape": "hexapilot.tuning.landscape",
    # hexapilot.tuning.problem
    "AGGREGATES": "hexapilot.tuning.problem",
    "Problem": "hexapilot.tuning.problem",
    # hexapilot.tuning.controller
    "DEFAULT_EFFORT_WEIGHT": "hexapilot.tuning.controller",
    "DEFAULT_POSITION_WEIGHT": "hexapilot.tuning.controller",
    "PILOT_ERROR_BOUND": "hexapilot.tuning.controller",
    "TuningProblem": "hexapilot.tuning.controller",
    "composite_cost": "hexapilot.tuning.controller",
    "mass_variants": "hexapilot.tuning.controller",
    # hexapilot.tuning.results
    "LOGBOOK_HEADER": "hexapilot.tuning.results",
    "TuningInterrupted": "hexapilot.tuning.results",
    "TuningResult": "hexapilot.tuning.results",
    "comparison_table": "hexapilot.tuning.results",
    "convergence": "hexapilot.tuning.results",
    "format_comparison": "hexapilot.tuning.results",
}
"""Where each public name of the package lives."""

_SUBMODULES = (
    "checkpoint",
    "cmaes",
    "controller",
    "cueing",
    "distributed",
    "driver",
    "ga",
    "landscape",
    "problem",
    "results",
    "settings",
)

__all__ = sorted(_SOURCES)


def __getattr__(name: str) -> Any:
    if name in _SOURCES:
        value = getattr(importlib.import_module(_SOURCES[name]), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | set(_SUBMODULES))
