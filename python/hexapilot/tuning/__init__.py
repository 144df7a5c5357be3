"""Tuning the computed-torque controllers: the paper's genetic algorithm and beyond.

The paper (Section 4.2, Table I) tunes the gains of CTC (Eq. 27) and NCT (Eqs. 30-32) with a
real-coded genetic algorithm whose fitness is the acceleration-error cost of Eq. 39. This
package implements that GA with DEAP, as docs/mechanism.md reads Table I, and adds what a user
needs around it. One module per part:

- :mod:`~hexapilot.tuning.controller`: the problem to tune (:class:`TuningProblem`), evaluated for
  a whole population in one call of the C++ batch on all cores; the composite cost; robust
  plants (:func:`mass_variants`);
- :mod:`~hexapilot.tuning.distributed`: the same on a Dask cluster (:class:`DaskEvaluator`);
- :mod:`~hexapilot.tuning.driver`: what both optimisers share (individuals, statistics, the
  run's scaffold);
- :mod:`~hexapilot.tuning.ga`: the GA (:func:`tune`), seeded and reproducible, checkpointed
  every generation so that an interrupted run resumes to exactly the uninterrupted result;
- :mod:`~hexapilot.tuning.checkpoint`: the checkpoint, validated on resume;
- :mod:`~hexapilot.tuning.cmaes`: CMA-ES on the same cost and bounds (:func:`tune_cmaes`);
- :mod:`~hexapilot.tuning.results`: :class:`TuningResult`, and the optimiser comparison
  (:func:`comparison_table`);
- :mod:`~hexapilot.tuning.landscape`: a 2-D slice of the cost (:func:`cost_landscape`);
- :mod:`~hexapilot.studies.tune`: a scenario's tuning, as the CLI runs it;
- :mod:`~hexapilot.tuning.cueing`: tuning the motion cueing's washout (:class:`CueingProblem`),
  and :mod:`~hexapilot.studies.cueing_tune`, a cueing scenario's tuning and report.

Gene names, bounds and intervals are in :mod:`hexapilot.genes`; the delay margins of tuned
gains in :mod:`hexapilot.analysis`.
"""

from hexapilot.genes import (
    AXES,
    CONTROLLERS,
    DEFAULT_BOUNDS,
    PILOT_BOUNDS,
    STABILITY_INTERVALS,
    GeneBounds,
    gene_bounds,
    gene_names,
)
from hexapilot.tuning.checkpoint import CHECKPOINT_NAME, CheckpointError, load_checkpoint
from hexapilot.tuning.cmaes import tune_cmaes
from hexapilot.tuning.controller import (
    DEFAULT_EFFORT_WEIGHT,
    DEFAULT_POSITION_WEIGHT,
    PILOT_ERROR_BOUND,
    TuningProblem,
    composite_cost,
    mass_variants,
)
from hexapilot.tuning.cueing import CUEING_BOUNDS, CueingBounds, CueingProblem, cueing_bounds
from hexapilot.tuning.distributed import DaskEvaluator
from hexapilot.tuning.driver import Individual
from hexapilot.tuning.ga import (
    GASettings,
    crossover_arithmetic,
    mutate_uniform,
    random_individual,
    select_tournament,
    tune,
    vary,
)
from hexapilot.tuning.landscape import CostLandscape, cost_landscape
from hexapilot.tuning.results import (
    LOGBOOK_HEADER,
    TuningInterrupted,
    TuningResult,
    comparison_table,
    convergence,
    format_comparison,
)

__all__ = [
    "AXES",
    "CHECKPOINT_NAME",
    "CONTROLLERS",
    "CUEING_BOUNDS",
    "DEFAULT_BOUNDS",
    "DEFAULT_EFFORT_WEIGHT",
    "DEFAULT_POSITION_WEIGHT",
    "LOGBOOK_HEADER",
    "PILOT_BOUNDS",
    "PILOT_ERROR_BOUND",
    "STABILITY_INTERVALS",
    "CheckpointError",
    "CostLandscape",
    "CueingBounds",
    "CueingProblem",
    "DaskEvaluator",
    "GASettings",
    "GeneBounds",
    "Individual",
    "TuningInterrupted",
    "TuningProblem",
    "TuningResult",
    "comparison_table",
    "composite_cost",
    "convergence",
    "cost_landscape",
    "crossover_arithmetic",
    "cueing_bounds",
    "format_comparison",
    "gene_bounds",
    "gene_names",
    "load_checkpoint",
    "mass_variants",
    "mutate_uniform",
    "random_individual",
    "select_tournament",
    "tune",
    "tune_cmaes",
    "vary",
]
