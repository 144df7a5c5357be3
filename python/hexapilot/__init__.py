"""hexapilot: simulate and tune the motion platform of a flight simulator.

A 6-RSU (rotary Stewart, HEXA-type) platform with its Lagrangian dynamics reduced to the six
task-space equations, computed-torque controllers (CTC, NCT), a pilot in the loop and
genetic-algorithm tuning, after "Emulation of pilot control behavior across a Stewart
platform simulator". The C++ core is hexapilot._core; this package re-exports it. The
modules and the way data flows through them are described in docs/architecture.md.
"""

from hexapilot._core import (
    ForwardKinematicsError,
    LegMargins,
    Limits,
    ParameterError,
    Pilot,
    Platform,
    Preset,
    SingularConfigurationError,
    Trajectory,
    WorkspaceError,
    __version__,
    cost_weights,
)
from hexapilot.adaptive import AdaptiveCTC, IntegralCTC, IntegralNCT, NeuroFuzzy
from hexapilot.analysis import DelayMargin, delay_margin, effective_gains, linearized_gains
from hexapilot.controllers import CTC, NCT, controller_from_genes
from hexapilot.genes import gene_names
from hexapilot.simulation import (
    SimulationResult,
    simulate,
    simulate_batch,
    simulate_batch_metrics,
    tabulated,
    trajectory,
)

__all__ = [
    "CTC",
    "NCT",
    "AdaptiveCTC",
    "DelayMargin",
    "ForwardKinematicsError",
    "IntegralCTC",
    "IntegralNCT",
    "LegMargins",
    "Limits",
    "NeuroFuzzy",
    "ParameterError",
    "Pilot",
    "Platform",
    "Preset",
    "SimulationResult",
    "SingularConfigurationError",
    "Trajectory",
    "WorkspaceError",
    "__version__",
    "controller_from_genes",
    "cost_weights",
    "delay_margin",
    "effective_gains",
    "gene_names",
    "linearized_gains",
    "simulate",
    "simulate_batch",
    "simulate_batch_metrics",
    "tabulated",
    "trajectory",
]
