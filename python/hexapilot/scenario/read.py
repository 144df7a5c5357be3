"""One validator per table of a scenario file, and :func:`scenario_fields` that runs them: a scenario
dictionary (file units) to the fields of a :class:`~hexapilot.scenario.model.Scenario`."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from hexapilot.genes import (
    CONTROLLERS,
    DEFAULT_BOUNDS,
    GENE_KINDS,
    PILOT_BOUNDS,
    admissible,
    cueing_bounds,
    interval_text,
)
from hexapilot.scenario.schema import (
    _CONTROLLER,
    _CUEING,
    _CUEING_REFUSED,
    _CUEING_REFUSED_TUNING,
    _PATH,
    _PILOT,
    _RENAMED,
    _START,
    _TOP,
    _TUNING,
    BUILTIN_TRAJECTORIES,
    MAX_POPULATION,
    CueingConfig,
    PilotConfig,
    ScenarioError,
    TuningConfig,
    _Checker,
    _multiple_of,
    parse_genes,
    read_trajectory_csv,
)
from hexapilot.simulation import LOOP_DEFAULTS
from hexapilot.tuning.controller import COSTS, default_cost
from hexapilot.tuning.problem import AGGREGATES
from hexapilot.tuning.settings import OPTIMIZERS


def scenario_fields(
    d: dict, source: str = "<dict>", base_dir: Path | None = None
) -> dict[str, Any]:
    """Validate a scenario dictionary (file units): the fields of its
    :class:`~hexapilot.scenario.model.Scenario`.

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
        Naming the offending field.
    """
    c = _Checker(source)
    c.table("", d)
    for old, new in _RENAMED.items():
        table, key = old.split(".")
        if isinstance(d.get(table), dict) and key in d[table]:
            c.fail(old, f"renamed: write {new.split('.')[1]} instead")
    c.keys("", d, _TOP)
    raw: dict[str, Any] = {}
    name = c.string("name", d.get("name", Path(source).stem if source else "scenario"))
    description = c.string("description", d.get("description", ""))
    raw.update(name=name, description=description)
    cueing = None
    if "cueing" in d:
        cueing = _read_cueing(c, d, base_dir, raw)
        motion = _read_cueing_motion(c, d, cueing, raw)
    else:
        motion = _read_motion(c, d, name, base_dir, raw)
    start_pose, start_velocity = _read_start(c, d, raw)
    plant, model, same = _read_platforms(c, d, raw)
    path_centre = _read_path(c, d, motion["trajectory_file"], plant, raw)
    pilot = _read_pilot(c, d, raw)
    controller, genes = _read_controller(c, d, raw)
    tuning = _read_tuning(c, d, pilot, raw)
    if cueing is not None:
        if pilot.enabled:
            c.fail("pilot.enabled", "a cueing scenario has no pilot block in the loop")
        if controller == "nct" and genes is None:
            c.fail("controller.genes", "a cueing scenario with an NCT needs its genes")
        _check_cueing_bounds(c, cueing, controller, motion["dt"])
        for key in _CUEING_REFUSED_TUNING:  # the round trip must not write them back
            raw["tuning"].pop(key, None)
    if pilot.enabled or tuning.pilot_aware:  # the pilot is used: its delay must fit the step
        dt, t_span = motion["dt"], motion["t_span"]
        if pilot.delay > 0 and not _multiple_of(pilot.delay, dt):
            c.fail("pilot.delay", f"the delay {pilot.delay:g} s is not a multiple of dt = {dt:g} s")
        if pilot.delay >= t_span:
            c.fail(
                "pilot.delay",
                f"the delay {pilot.delay:g} s is not shorter than t_span = {t_span:g} s",
            )
    return dict(
        name=name,
        description=description,
        **motion,
        start_pose=start_pose,
        start_velocity=start_velocity,
        path_centre=path_centre,
        plant_overrides=plant,
        model_overrides=model,
        model_same_as_plant=same,
        pilot=pilot,
        controller=controller,
        genes=genes,
        tuning=tuning,
        source=source,
        raw=raw,
        cueing=cueing,
    )


def _manoeuvre(c: _Checker, fname: str, v: Any, base_dir: Path | None) -> str:
    """One manoeuvre of [cueing]: "aircraft/manoeuvre" of cueing.fly, or a motion CSV file
    (returned as an absolute path; the file is read and checked now)."""
    from hexapilot.cueing import AIRCRAFT, MANOEUVRES, AircraftMotion

    c.string(fname, v)
    if v.endswith(".csv"):
        path = Path(v)
        if not path.is_absolute():
            path = (base_dir or Path.cwd()) / path
        try:
            AircraftMotion.from_csv(path)
        except (OSError, ValueError) as exc:
            c.fail(fname, str(exc))
        return str(path)
    aircraft, _, man = v.partition("/")
    if aircraft not in AIRCRAFT or man not in MANOEUVRES:
        c.fail(
            fname,
            f"{v!r} is neither 'aircraft/manoeuvre' (aircraft {', '.join(AIRCRAFT)}; "
            f"manoeuvres {', '.join(MANOEUVRES)}) nor a .csv motion file",
        )
    return v


def _read_cueing(c: _Checker, d: dict, base_dir: Path | None, raw: dict) -> CueingConfig:
    """[cueing]: the manoeuvres to tune the washout on, those held out, the genes and bounds."""
    cd = c.table("cueing", d["cueing"])
    c.keys("cueing", cd, _CUEING)
    for key in _CUEING_REFUSED:
        if key in d:
            c.fail(key, "a cueing scenario's motion is its [cueing] manoeuvres: remove this key")
    for key in _CUEING_REFUSED_TUNING:
        if key in d.get("tuning", {}):
            c.fail(
                f"tuning.{key}",
                "does not apply to a cueing scenario (its cost is the cueing cost of "
                "hexapilot.cueing.metrics; bounds go in [cueing.bounds])",
            )
    dflt = CueingConfig()
    lists = {}
    for key in ("manoeuvres", "holdout"):
        v = cd.get(key, [])
        if not isinstance(v, list):
            c.fail(f"cueing.{key}", f"must be a list of strings, got {type(v).__name__} {v!r}")
        lists[key] = [_manoeuvre(c, f"cueing.{key}[{i}]", x, base_dir) for i, x in enumerate(v)]
        if len(set(lists[key])) != len(lists[key]):
            c.fail(f"cueing.{key}", "a manoeuvre is named twice")
    if not lists["manoeuvres"]:
        c.fail("cueing.manoeuvres", "missing or empty: name at least one manoeuvre to tune on")
    both = sorted(set(lists["manoeuvres"]) & set(lists["holdout"]))
    if both:
        c.fail("cueing.holdout", f"{', '.join(both)} is tuned on: a held-out manoeuvre is not")
    duration = None
    if "duration" in cd:
        duration = c.number("cueing.duration", cd["duration"], positive=True)
    genes = None
    if "genes" in cd:
        if not isinstance(cd["genes"], list) or not cd["genes"]:
            c.fail("cueing.genes", "must be a non-empty list of washout parameter names")
        genes = [c.string(f"cueing.genes[{i}]", g) for i, g in enumerate(cd["genes"])]
    bd = c.table("cueing.bounds", cd.get("bounds", {}))
    bounds = {k: tuple(c.vector(f"cueing.bounds.{k}", v, 2)) for k, v in bd.items()}
    cfg = CueingConfig(
        manoeuvres=lists["manoeuvres"],
        holdout=lists["holdout"],
        duration=duration,
        genes=genes,
        tune_controller=c.boolean(
            "cueing.tune_controller", cd.get("tune_controller", dflt.tune_controller)
        ),
        aggregate=c.string(
            "cueing.aggregate", cd.get("aggregate", dflt.aggregate), choices=AGGREGATES
        ),
        head=c.vector("cueing.head", cd.get("head", dflt.head), 3),
        bounds=bounds,
    )
    raw["cueing"] = {
        k: v
        for k, v in dataclasses.asdict(cfg).items()
        if v is not None and not (k == "bounds" and not v)
    }
    raw["cueing"]["bounds"] = {k: list(v) for k, v in cfg.bounds.items()}
    return cfg


def _read_cueing_motion(c: _Checker, d: dict, cueing: CueingConfig, raw: dict) -> dict:
    """The step, hold and torque limit of a cueing scenario; t_span is its longest manoeuvre."""
    from hexapilot.cueing import AIRCRAFT, MANOEUVRES, AircraftMotion

    spans = []
    for m in cueing.manoeuvres:
        if m.endswith(".csv"):
            spans.append(AircraftMotion.from_csv(m).duration)
        else:
            aircraft, _, man = m.partition("/")
            spans.append(cueing.duration or MANOEUVRES[man] or AIRCRAFT[aircraft]["takeoff_s"])
    dt = c.number("dt", d.get("dt", LOOP_DEFAULTS["dt"]), positive=True)
    if dt > min(spans):
        c.fail("dt", f"the step {dt:g} s is longer than the shortest manoeuvre, {min(spans):g} s")
    hold = c.boolean("hold", d.get("hold", LOOP_DEFAULTS["hold"]))
    error_bound = c.number(
        "error_bound", d.get("error_bound", LOOP_DEFAULTS["error_bound"]), positive=True
    )
    raw.update(dt=dt, hold=hold, error_bound=error_bound)
    torque_limit = None
    if "torque_limit" in d:
        torque_limit = c.number("torque_limit", d["torque_limit"], positive=True)
        raw["torque_limit"] = torque_limit
    return dict(
        trajectory=None,
        trajectory_file=None,
        t_span=float(max(spans)),
        dt=dt,
        hold=hold,
        error_bound=error_bound,
        torque_limit=torque_limit,
    )


def _check_cueing_bounds(c: _Checker, cueing: CueingConfig, controller: str, dt: float) -> None:
    """[cueing.genes] and [cueing.bounds] against the documented ranges (the gene named)."""
    try:
        bounds = cueing_bounds(
            cueing.genes, cueing.bounds, controller if cueing.tune_controller else None
        )
    except ValueError as exc:
        text = str(exc)
        where = "cueing.genes" if text.startswith("genes") else "cueing.bounds"
        for k in cueing.bounds:
            if f"'{k}" in text or f"gene {k!r}" in text:
                where = f"cueing.bounds.{k}"
        c.fail(where, text)
    if "tilt_servo_time" in bounds.names:
        lo = bounds.lower[bounds.names.index("tilt_servo_time")]
        if lo < dt:
            c.fail(
                "cueing.bounds.tilt_servo_time",
                f"lower bound {lo:g} s is below the step dt = {dt:g} s",
            )


def _read_motion(c: _Checker, d: dict, name: str, base_dir: Path | None, raw: dict) -> dict:
    """The desired motion (a built-in trajectory or a CSV file, not both), the time span and
    step, the hold, the error bound and the torque limit."""
    traj, tfile = d.get("trajectory"), d.get("trajectory_file")
    if traj is not None and tfile is not None:
        c.fail("trajectory_file", "give either 'trajectory' or 'trajectory_file', not both")
    trajectory_file = None
    if tfile is not None:
        c.string("trajectory_file", tfile)
        trajectory_file = Path(tfile)
        if not trajectory_file.is_absolute():
            trajectory_file = (base_dir or Path.cwd()) / trajectory_file
        if not trajectory_file.is_file():
            c.fail("trajectory_file", f"no such file: {trajectory_file}")
        default_span = float(read_trajectory_csv(trajectory_file, c.source)[0][-1])
        raw["trajectory_file"] = str(trajectory_file)
    else:
        if traj is None and name not in BUILTIN_TRAJECTORIES:
            c.fail(
                "trajectory",
                "missing: give 'trajectory' (one of "
                f"{', '.join(BUILTIN_TRAJECTORIES)}) or 'trajectory_file'",
            )
        traj = c.string(
            "trajectory", traj if traj is not None else name, choices=tuple(BUILTIN_TRAJECTORIES)
        )
        raw["trajectory"] = traj
        default_span = BUILTIN_TRAJECTORIES[traj]
    t_span = c.number("t_span", d["t_span"], positive=True) if "t_span" in d else default_span
    dt = c.number("dt", d.get("dt", LOOP_DEFAULTS["dt"]), positive=True)
    if dt > t_span:
        c.fail("dt", f"the step {dt:g} s is longer than t_span = {t_span:g} s")
    if not _multiple_of(t_span, dt):
        c.fail("dt", f"the step {dt:g} s does not divide t_span = {t_span:g} s")
    hold = c.boolean("hold", d.get("hold", LOOP_DEFAULTS["hold"]))
    error_bound = c.number(
        "error_bound", d.get("error_bound", LOOP_DEFAULTS["error_bound"]), positive=True
    )
    raw.update(t_span=t_span, dt=dt, hold=hold, error_bound=error_bound)
    torque_limit = None
    if "torque_limit" in d:
        torque_limit = c.number("torque_limit", d["torque_limit"], positive=True)
        raw["torque_limit"] = torque_limit
    return dict(
        trajectory=None if tfile is not None else traj,
        trajectory_file=trajectory_file,
        t_span=t_span,
        dt=dt,
        hold=hold,
        error_bound=error_bound,
        torque_limit=torque_limit,
    )


def _pose(c: _Checker, table: str, s: dict, keys: tuple[str, str], default) -> tuple[list, list]:
    """(position [m], angles [deg]) of a pose table, each defaulting to ``default``'s."""
    home = np.asarray(default, float)
    pos = c.vector(f"{table}.{keys[0]}", s.get(keys[0], list(home[:3])), 3)
    ang = c.vector(f"{table}.{keys[1]}", s.get(keys[1], list(np.degrees(home[3:]))), 3)
    return pos, ang


def _read_start(c: _Checker, d: dict, raw: dict) -> tuple[np.ndarray | None, np.ndarray | None]:
    """[start]: the initial pose and velocity (default: at rest at the home pose)."""
    start_pose = start_velocity = None
    if "start" not in d:
        return None, None
    s = c.table("start", d["start"])
    c.keys("start", s, _START)
    raw["start"] = {}
    if "position" in s or "angles_deg" in s:
        from hexapilot._core import Platform

        pos, ang = _pose(c, "start", s, ("position", "angles_deg"), Platform().home_pose)
        start_pose = np.array(pos + list(np.radians(ang)))
        raw["start"].update(position=pos, angles_deg=ang)
    if "velocity" in s or "angular_rates_deg" in s:
        vel, rates = _pose(c, "start", s, ("velocity", "angular_rates_deg"), np.zeros(6))
        start_velocity = np.array(vel + list(np.radians(rates)))
        raw["start"].update(velocity=vel, angular_rates_deg=rates)
    return start_pose, start_velocity


def _read_platforms(c: _Checker, d: dict, raw: dict) -> tuple[dict, dict, bool]:
    """[plant] and [model]: overlays on a preset (``preset``, default the prototype), validated now."""
    from hexapilot._core import Platform

    allowed = set(Platform.parameter_names) | {"crank_axis_angles_deg", "preset", "limits"}
    plant = dict(c.table("plant", d.get("plant", {})))
    c.keys("plant", plant, allowed)
    model = dict(c.table("model", d.get("model", {})))
    same = c.boolean("model.same_as_plant", model.pop("same_as_plant", False))
    c.keys("model", model, allowed)
    if same and model:
        c.fail("model.same_as_plant", "with same_as_plant = true the model takes no other keys")
    _make_platform(plant, "plant", c.source)
    _make_platform(model, "model", c.source)
    raw["plant"] = copy.deepcopy(plant)
    raw["model"] = dict(copy.deepcopy(model), **({"same_as_plant": True} if same else {}))
    return plant, model, same


def _read_path(c: _Checker, d: dict, trajectory_file, plant: dict, raw: dict) -> np.ndarray | None:
    """[path]: the pose a built-in trajectory is built about (default: the plant's home)."""
    p = c.table("path", d.get("path", {}))
    c.keys("path", p, _PATH)
    if trajectory_file is not None:
        if p:
            c.fail("path", "a trajectory_file is tabulated as it is: [path] does not apply")
        return None
    home = _make_platform(plant, "plant", c.source).home_pose
    pos, ang = _pose(c, "path", p, ("centre", "centre_angles_deg"), home)
    if p:
        raw["path"] = {k: v for k, v in (("centre", pos), ("centre_angles_deg", ang)) if k in p}
    return np.array(pos + list(np.radians(ang)))


def _read_pilot(c: _Checker, d: dict, raw: dict) -> PilotConfig:
    """[pilot]: the pilot block of Eqs. 44-45."""
    pd = c.table("pilot", d.get("pilot", {}))
    c.keys("pilot", pd, _PILOT)
    pilot = PilotConfig(
        enabled=c.boolean("pilot.enabled", pd.get("enabled", False)),
        delay=c.number("pilot.delay", pd.get("delay", PilotConfig.delay), nonneg=True),
        lag=c.number("pilot.lag", pd.get("lag", PilotConfig.lag), nonneg=True),
    )
    raw["pilot"] = {"enabled": pilot.enabled, "delay": pilot.delay, "lag": pilot.lag}
    return pilot


def _read_controller(c: _Checker, d: dict, raw: dict) -> tuple[str, np.ndarray | None]:
    """[controller]: its type and optional genes."""
    cd = c.table("controller", d.get("controller", {}))
    c.keys("controller", cd, _CONTROLLER)
    controller = c.string("controller.type", cd.get("type", "nct"), choices=CONTROLLERS)
    genes = None
    if "genes" in cd:
        if not isinstance(cd["genes"], list):
            c.fail("controller.genes", "must be a list of numbers")
        c.vector("controller.genes", cd["genes"])
        genes = parse_genes(cd["genes"], controller, "controller.genes", c.source)
    raw["controller"] = {"type": controller}
    if genes is not None:
        raw["controller"]["genes"] = [float(g) for g in genes]
    return controller, genes


def _read_tuning(c: _Checker, d: dict, pilot: PilotConfig, raw: dict) -> TuningConfig:
    """[tuning]: optimiser, Table I's settings, cost, robust plants, bounds."""
    td = c.table("tuning", d.get("tuning", {}))
    c.keys("tuning", td, _TUNING)
    dflt = TuningConfig()
    population = c.integer("tuning.population", td.get("population", dflt.population), minimum=2)
    if population > MAX_POPULATION:
        c.fail(
            "tuning.population",
            f"{population} individuals exceed the limit of "
            f"{MAX_POPULATION} (about 1 KB each per generation; raise the limit with the "
            "environment variable HEXAPILOT_MAX_POPULATION)",
        )
    masses = _as_list(c, "tuning.robust_masses", td.get("robust_masses", []))
    tun = TuningConfig(
        optimizer=c.string("tuning.optimizer", td.get("optimizer", "ga"), choices=OPTIMIZERS),
        population=population,
        generations=c.integer(
            "tuning.generations", td.get("generations", dflt.generations), minimum=0
        ),
        crossover_rate=c.number(
            "tuning.crossover_rate", td.get("crossover_rate", dflt.crossover_rate), lo=0.0, hi=1.0
        ),
        mutation_rate=c.number(
            "tuning.mutation_rate", td.get("mutation_rate", dflt.mutation_rate), lo=0.0, hi=1.0
        ),
        tournament_size=c.integer(
            "tuning.tournament_size", td.get("tournament_size", dflt.tournament_size), minimum=1
        ),
        hall_of_fame=c.integer(
            "tuning.hall_of_fame", td.get("hall_of_fame", dflt.hall_of_fame), minimum=1
        ),
        seed=c.integer("tuning.seed", td.get("seed", dflt.seed), minimum=0),
        cost=c.string("tuning.cost", td.get("cost", default_cost(bool(masses))), choices=COSTS),
        robust_masses=[
            c.number(f"tuning.robust_masses[{i}]", m, positive=True) for i, m in enumerate(masses)
        ],
        robust_aggregate=c.string(
            "tuning.robust_aggregate",
            td.get("robust_aggregate", dflt.robust_aggregate),
            choices=AGGREGATES,
        ),
        pilot_aware=c.boolean("tuning.pilot_aware", td.get("pilot_aware", False)),
    )
    bd = c.table("tuning.bounds", td.get("bounds", {}))
    c.keys("tuning.bounds", bd, set(GENE_KINDS))
    # Pilot-aware bounds when tuning sees the pilot (tuning.pilot_aware, or the pilot enabled).
    base = PILOT_BOUNDS if (tun.pilot_aware or pilot.enabled) else DEFAULT_BOUNDS
    for group, default in base.items():
        fname = f"tuning.bounds.{group}"
        lo, hi = c.vector(fname, bd[group], 2) if group in bd else default
        if not (admissible(group, lo) and admissible(group, hi)):
            c.fail(
                fname, f"[{lo:g}, {hi:g}] is outside the stability interval {interval_text(group)}"
            )
        if lo > hi:
            c.fail(fname, f"the lower bound {lo:g} is above the upper bound {hi:g}")
        tun.bounds[group] = (float(lo), float(hi))
    names = [f.name for f in dataclasses.fields(tun) if f.name not in ("robust_masses", "bounds")]
    raw["tuning"] = {k: getattr(tun, k) for k in names}
    if "cost" not in td:  # defaulted: re-derived from the robust masses when they change
        del raw["tuning"]["cost"]
    raw["tuning"]["robust_masses"] = list(tun.robust_masses)
    # Only the groups the file sets: the others follow the defaults (which depend on
    # whether the pilot is in the loop), so that overrides re-resolve them.
    raw["tuning"]["bounds"] = {k: list(tun.bounds[k]) for k in bd}
    return tun


def _as_list(c: _Checker, field: str, v) -> list:
    if not isinstance(v, list):
        c.fail(field, f"must be a list of numbers, got {type(v).__name__} {v!r}")
    return v


def _make_platform(overrides: dict, table: str, source: str):
    """A [plant] or [model] table's platform: its ``preset`` (default the prototype) with the table
    overlaid (file units: degrees; ``limits`` a table of SI numbers)."""
    from hexapilot.params_io import platform_from_dict

    values = {}
    for key, value in overrides.items():
        if key == "crank_axis_angles_deg":
            values["crank_axis_angles"] = np.radians(np.asarray(value, float))
        else:
            values[key] = np.asarray(value, float) if isinstance(value, list) else value
    try:
        return platform_from_dict(values)
    except (ValueError, TypeError) as exc:
        name = getattr(exc, "parameter", None)
        if name == "crank_axis_angles" and "crank_axis_angles_deg" in overrides:
            name = "crank_axis_angles_deg"
        raise ScenarioError(f"{table}.{name}" if name else table, str(exc), source) from None
