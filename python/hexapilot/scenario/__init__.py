"""Scenario files: what to simulate or tune, in TOML, validated with errors that name the field.

A scenario says which desired motion to follow (a built-in trajectory of docs/mechanism.md or a
tabulated CSV), for how long and at which step, which plant and which controller model to use
(overlays on ``Platform()``), whether a pilot is in the loop, which controller and
gains, and how to tune. Every field has a default from docs/mechanism.md (and the paper's Table I);
unknown keys, wrong types and inconsistent values are errors (:class:`ScenarioError`, a
``ValueError`` whose ``field`` attribute is the dotted name of the offending field).

Units are SI. Angles are in degrees in the file (the user's edge), in radians in memory:
fields holding angles say so in their name (``angles_deg``, ``crank_axis_angles_deg``).
The format is documented in docs/cli.md.

Typical use::

    sc = load_scenario("path1")               # a packaged scenario, or a path to a .toml file
    sc = sc.with_overrides({"pilot": {"enabled": True, "delay": 0.1}})
    plant, model = sc.make_plant(), sc.make_model()
    traj, pilot = sc.make_trajectory(), sc.make_pilot()
"""

from hexapilot.scenario.files import builtin_scenarios, load_scenario
from hexapilot.scenario.model import Scenario, scenario_from_dict
from hexapilot.scenario.schema import (
    AXIS_NAMES_DEG,
    BUILTIN_TRAJECTORIES,
    MAX_POPULATION,
    CueingConfig,
    PilotConfig,
    ScenarioError,
    TuningConfig,
    gene_bounds_array,
    parse_genes,
    read_trajectory_csv,
)

__all__ = [
    "AXIS_NAMES_DEG",
    "BUILTIN_TRAJECTORIES",
    "MAX_POPULATION",
    "CueingConfig",
    "PilotConfig",
    "Scenario",
    "ScenarioError",
    "TuningConfig",
    "builtin_scenarios",
    "gene_bounds_array",
    "load_scenario",
    "parse_genes",
    "read_trajectory_csv",
    "scenario_from_dict",
]
