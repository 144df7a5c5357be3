"""The validated :class:`Scenario` and what it builds: plant, model, pilot, trajectory, start
and controller."""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexapilot.scenario.read import _make_platform, scenario_fields
from hexapilot.scenario.schema import (
    CueingConfig,
    PilotConfig,
    ScenarioError,
    TuningConfig,
    read_trajectory_csv,
)


@dataclass
class Scenario:
    """A validated scenario. Build with :func:`load_scenario` or :func:`scenario_from_dict`.

    All values are SI and radians; ``start_pose`` and ``start_velocity`` are (6,) or None;
    ``path_centre`` (6,) is the pose a built-in trajectory is built about (default the
    plant's home pose; None with a trajectory file).
    ``raw`` is the normalised dictionary (file units: degrees) that :meth:`to_dict` returns.

    Attributes
    ----------
    name, description : str
        The scenario's name and one-line description.
    trajectory : str or None
        A built-in trajectory (None with ``trajectory_file``).
    trajectory_file : Path or None
        A tabulated CSV trajectory.
    t_span, dt : float
        Duration and step [s].
    hold : bool
        Zero-order hold of the torque over a step.
    error_bound : float
        A run fails once the weighted error exceeds it [m].
    torque_limit : float or None
        Crank torque saturation [N m].
    start_pose, start_velocity : ndarray (6,) or None
        Initial state [m, rad, m/s, rad/s] (None: at rest at home).
    path_centre : ndarray (6,) or None
        The pose a built-in trajectory is built about [m, rad].
    plant_overrides, model_overrides : dict
        The [plant] and [model] overlays (file units).
    model_same_as_plant : bool
        The model is the plant itself.
    pilot : PilotConfig
        The pilot block.
    controller : {"ctc", "nct"}
        The controller.
    genes : ndarray (G,) or None
        The controller's genes.
    tuning : TuningConfig
        How to tune.
    source : str
        The file or name it came from.
    raw : dict
        The normalised dictionary (file units) that :meth:`to_dict` returns.
    cueing : CueingConfig or None
        A cueing scenario's [cueing] table (docs/cueing.md, "Tuning the cueing"): then
        ``trajectory`` is None and ``t_span`` is its longest manoeuvre; None otherwise.
    """

    name: str
    description: str
    trajectory: str | None
    trajectory_file: Path | None
    t_span: float
    dt: float
    hold: bool
    error_bound: float
    torque_limit: float | None
    start_pose: np.ndarray | None
    start_velocity: np.ndarray | None
    path_centre: np.ndarray | None
    plant_overrides: dict[str, Any]
    model_overrides: dict[str, Any]
    model_same_as_plant: bool
    pilot: PilotConfig
    controller: str
    genes: np.ndarray | None
    tuning: TuningConfig
    source: str
    raw: dict
    cueing: CueingConfig | None = None

    # -- builders -------------------------------------------------------------------------
    def make_plant(self, platform_mass: float | None = None):
        """The plant: Platform() with the [plant] overlay (and an optional mass).

        Parameters
        ----------
        platform_mass : float, optional
            Override the plant's platform mass [kg].
        """
        p = _make_platform(self.plant_overrides, "plant", self.source)
        if platform_mass is not None:
            p.platform_mass = float(platform_mass)
        return p

    def make_model(self):
        """The controller's model: nominal Platform() with the [model] overlay, or the
        plant itself when ``model.same_as_plant = true``."""
        if self.model_same_as_plant:
            return self.make_plant()
        return _make_platform(self.model_overrides, "model", self.source)

    def make_pilot(self, force: bool = False):
        """hp.Pilot(delay, lag) if the pilot is enabled (or ``force``), else None.

        Parameters
        ----------
        force : bool
            Return the pilot even if it is not enabled.
        """
        from hexapilot._core import Pilot

        if not (self.pilot.enabled or force):
            return None
        return Pilot(delay=self.pilot.delay, lag=self.pilot.lag)

    def make_trajectory(self):
        """hp.trajectory(name) about the path's centre, or hp.tabulated from the CSV file."""
        from hexapilot.simulation import tabulated, trajectory

        if self.trajectory_file is not None:
            t, u = read_trajectory_csv(self.trajectory_file, self.source)
            return tabulated(t, u)
        return trajectory(self.trajectory, home=self.path_centre)

    def make_start(self):
        """(u0, u0_dot) or None (at rest at the home pose)."""
        if self.start_pose is None and self.start_velocity is None:
            return None
        plant = self.make_plant()
        u0 = plant.home_pose if self.start_pose is None else self.start_pose
        v0 = np.zeros(6) if self.start_velocity is None else self.start_velocity
        return (np.asarray(u0, float), np.asarray(v0, float))

    def make_controller(self, genes=None, controller: str | None = None):
        """hp.CTC / hp.NCT from genes (default: the scenario's genes) on the model.

        Parameters
        ----------
        genes : array_like (G,), optional
            The genes (default: the scenario's).
        controller : {"ctc", "nct"}, optional
            The controller (default: the scenario's).
        """
        from hexapilot.controllers import controller_from_genes

        kind = controller or self.controller
        g = self.genes if genes is None else np.asarray(genes, float)
        if g is None:
            raise ScenarioError(
                "controller.genes",
                "no gains given (set controller.genes or pass genes)",
                self.source,
            )
        return controller_from_genes(kind, self.make_model(), g)

    def bounds_overrides(self, controller: str | None = None) -> dict:
        """The [tuning.bounds] groups the scenario sets for ``controller``'s gene kinds:
        those differing from the generic defaults it was filled with (the rest are the
        controller's own, :func:`hexapilot.genes.default_bounds`).

        Parameters
        ----------
        controller : str, optional
            The controller (default: the scenario's).
        """
        from hexapilot.genes import DEFAULT_BOUNDS, PILOT_BOUNDS, gene_kind, gene_names

        generic = (
            PILOT_BOUNDS if (self.tuning.pilot_aware or self.pilot.enabled) else DEFAULT_BOUNDS
        )
        kinds = {gene_kind(n) for n in gene_names(controller or self.controller)}
        return {
            k: tuple(map(float, v))
            for k, v in self.tuning.bounds.items()
            if k in kinds and tuple(map(float, v)) != tuple(map(float, generic[k]))
        }

    def gene_bounds(self, controller: str | None = None) -> np.ndarray:
        """(G, 2) per-gene search bounds: the controller's defaults with the scenario's
        [tuning.bounds] (:meth:`bounds_overrides`), as the tuning uses them.

        Parameters
        ----------
        controller : str, optional
            The controller (default: the scenario's).
        """
        from hexapilot.genes import gene_bounds

        controller = controller or self.controller
        b = gene_bounds(
            controller,
            self.bounds_overrides(controller),
            pilot_aware=self.tuning.pilot_aware or self.pilot.enabled,
        )
        return np.column_stack([b.lower, b.upper])

    # -- round trip -----------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The normalised scenario (every field, file units), ready for tomli_w.

        ``tuning.cost`` only when the scenario names it: its default follows
        ``tuning.robust_masses`` (:func:`hexapilot.tuning.controller.default_cost`)."""
        return copy.deepcopy(self.raw)

    def to_toml(self) -> str:
        """The normalised scenario as TOML text (:meth:`to_dict`)."""
        import tomli_w

        return tomli_w.dumps(self.to_dict())

    def with_overrides(self, overrides: dict) -> Scenario:
        """A new scenario with ``overrides`` (nested dict, file units) merged in, revalidated.

        Parameters
        ----------
        overrides : dict
            Nested like the file, in file units.
        """
        d = _deep_merge(self.to_dict(), overrides)
        return scenario_from_dict(d, source=self.source, base_dir=_base_dir(self.source))


def scenario_from_dict(d: dict, source: str = "<dict>", base_dir: Path | None = None) -> Scenario:
    """Validate a scenario dictionary (file units) and build a :class:`Scenario`.

    Parameters
    ----------
    d : dict
        The scenario as read from TOML (degrees where the key says so).
    source : str
        The file or name it came from (in error messages).
    base_dir : Path, optional
        Folder that a relative ``trajectory_file`` is relative to (default: the current one).

    Raises
    ------
    ScenarioError
        Naming the offending field (:func:`~hexapilot.scenario.read.scenario_fields`).
    """
    return Scenario(**scenario_fields(d, source, base_dir))


def _base_dir(source: str) -> Path:
    p = Path(source)
    return p.parent if p.suffix == ".toml" else Path.cwd()


def _deep_merge(a: dict, b: dict) -> dict:
    out = dict(a)
    for k, v in b.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = v
    return out
