"""Shared plumbing of the CLI and of ``hexapilot reproduce`` (private).

- Run folders that are never half-written silently (:class:`RunFolder`): everything goes to a
  hidden ``.NAME.partial`` sibling, ``manifest.json`` is written last with ``status =
  "complete"``, and the folder is renamed to NAME only then.
- Output writers that stamp every file with the run's metadata (hexapilot version, seed,
  parameters): JSON (a ``meta`` key), CSV (``#`` comment lines), npz (a ``meta`` JSON string),
  PNG (text chunks, see plots.save_figure), Markdown (an HTML comment).
- Running a scenario with given gains, the metrics in user units (degrees), the
  work-energy balance of Fig. 3, and the paper's Tables III-IV for comparison.
"""

from __future__ import annotations

import csv
import datetime as _dt
import io
import json
import math
import os
import platform as _platform
import shutil
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np

from hexapilot.scenario import AXIS_NAMES_DEG, Scenario, ScenarioError, parse_genes

# The paper's Table III (CTC) and Table IV (NCT), gene order of MECHANISM.md.
PAPER_CTC = {
    "path1": [60.55, 916.57, 74.33, 1381.22, 93.49, 2185.08, 38.34, 367.44, 56.77, 805.65,
              65.62, 1076.48],
    "path2": [150.55, 5666.32, 129.22, 4174.40, 160.33, 6429.39, 76.34, 1456.9, 186.77, 8720.74,
              197.08, 9710.12],
    "path3": [90.55, 2049.82, 69.22, 1197.80, 90.33, 2039.84, 97.34, 2368.68, 86.77, 1882.24,
              75.08, 1409.24],
}
PAPER_NCT = {
    "path1": [62.55, 978.12, 71.33, 1272.00, 90.49, 2047.1, 42.34, 448.16, 58.77, 863.47, 67.62,
              1143.1, 0.91, 1.46, 0.03, 0.3],
    "path2": [54.53, 743.92, 76.20, 1452.30, 60.3, 909.89, 86.34, 1863.6, 96.8, 2341.1, 33.01,
              273.57, 0.95, 1.21, 0.03, 0.03],
    "path3": [50.85, 646.43, 30.25, 228.76, 29.85, 222.75, 32.45, 263.25, 33.48, 280.22, 25.08,
              157.25, 0.85, 1.47, 1.47, 0.08],
}


class CliError(Exception):
    """A user error the CLI reports on stderr with exit code 2 (no traceback)."""


def version() -> str:
    try:
        from hexapilot import __version__

        return str(__version__)
    except Exception:  # pragma: no cover
        return "unknown"


def now_iso() -> str:
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


def make_meta(command: str, seed, parameters: Mapping | None = None, **extra) -> dict:
    """The metadata stamped on every output file."""
    meta = {
        "hexapilot_version": version(),
        "command": command,
        "seed": seed,
        "created": now_iso(),
        "python": _platform.python_version(),
        "parameters": dict(parameters or {}),
    }
    meta.update(extra)
    return meta


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return [_jsonable(v) for v in x.tolist()]
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return x if math.isfinite(x) else ("inf" if x > 0 else "-inf" if x < 0 else "nan")
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, Path):
        return str(x)
    return x


def write_json(path: Path, obj: Mapping, meta: Mapping | None = None) -> Path:
    """JSON with a ``meta`` key; non-finite floats become the strings "inf"/"nan"."""
    d = dict(obj)
    if meta is not None:
        d["meta"] = meta
    tmp = Path(str(path) + ".tmp")
    tmp.write_text(json.dumps(_jsonable(d), indent=2) + "\n")
    os.replace(tmp, path)
    return Path(path)


def read_json(path: Path) -> dict:
    return json.loads(Path(path).read_text())


def _meta_lines(meta: Mapping | None) -> str:
    if not meta:
        return ""
    return "".join(f"# {k}: {json.dumps(_jsonable(v), sort_keys=True)}\n" for k, v in meta.items())


def write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence], meta=None,
              fmt: str = "{:.10g}") -> Path:
    """CSV with the metadata as leading ``# key: value`` comment lines."""
    buf = io.StringIO()
    buf.write(_meta_lines(meta))
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([fmt.format(v) if isinstance(v, (float, np.floating)) else v for v in r])
    Path(path).write_text(buf.getvalue())
    return Path(path)


def write_markdown(path: Path, text: str, meta=None) -> Path:
    head = ""
    if meta:
        head = "<!-- " + json.dumps(_jsonable(meta), sort_keys=True).replace("--", "- -") + " -->\n"
    Path(path).write_text(head + text)
    return Path(path)


def write_npz(path: Path, arrays: Mapping[str, np.ndarray], meta=None) -> Path:
    """npz of arrays plus ``meta`` as a JSON string (load with allow_pickle=False)."""
    data = {k: np.asarray(v) for k, v in arrays.items()}
    data["meta"] = np.array(json.dumps(_jsonable(meta or {}), sort_keys=True))
    with open(path, "wb") as f:
        np.savez_compressed(f, **data)
    return Path(path)


def write_text_atomic(path: Path, text: str) -> None:
    tmp = Path(str(path) + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


# ---------------------------------------------------------------------------------------------
# Run folders


def check_out_dir(out: Path, overwrite: bool) -> None:
    """Refuse an existing non-empty ``out`` unless ``overwrite``; even then, replace only a
    folder that a hexapilot command wrote (it has a manifest.json), never anything else."""
    if not out.exists() or (out.is_dir() and not any(out.iterdir())):
        return
    if not overwrite:
        raise CliError(f"output folder {out} exists and is not empty (use --overwrite to "
                       "replace it)")
    if not out.is_dir() or not (out / "manifest.json").is_file():
        raise CliError(f"--overwrite: {out} is not a hexapilot run folder (no manifest.json); "
                       "refusing to replace it")


class RunFolder:
    """Write a run into ``.NAME.partial`` next to NAME, then publish it as NAME.

    ``manifest.json`` (files, metadata, ``status: "complete"``) is written last; the folder is
    renamed to NAME only after that, replacing an existing NAME when ``overwrite`` is set.
    If the run fails, NAME is untouched and the partial folder is left for inspection (its
    manifest, if any, says ``status: "failed"``). ``keep_partial=True`` reuses an existing
    partial folder (``hexapilot reproduce`` resumes its tuning runs from it).
    """

    def __init__(self, out: str | Path, meta: Mapping, overwrite: bool = False,
                 keep_partial: bool = False):
        self.out = Path(out).resolve()
        check_out_dir(self.out, overwrite)
        self.meta = dict(meta)
        self.overwrite = overwrite
        self.tmp = self.out.parent / f".{self.out.name}.partial"
        self.out.parent.mkdir(parents=True, exist_ok=True)
        if self.tmp.exists() and not keep_partial:
            shutil.rmtree(self.tmp)
        self.tmp.mkdir(exist_ok=True)
        self.published = False

    def path(self, *parts: str) -> Path:
        p = self.tmp.joinpath(*parts)
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def _files(self) -> list[dict]:
        files = []
        for p in sorted(self.tmp.rglob("*")):
            if p.is_file() and p.name != "manifest.json":
                files.append({"path": str(p.relative_to(self.tmp)), "bytes": p.stat().st_size})
        return files

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            try:
                write_json(self.tmp / "manifest.json",
                           {"status": "failed", "error": f"{exc_type.__name__}: {exc}",
                            "files": self._files()}, self.meta)
            except OSError:
                pass
            return False
        self.publish()
        return False

    def publish(self) -> Path:
        self.meta["finished"] = now_iso()
        write_json(self.tmp / "manifest.json", {"status": "complete", "files": self._files()},
                   self.meta)
        (self.tmp / "COMPLETE").write_text(self.meta["finished"] + "\n")
        if self.out.exists():
            trash = self.out.parent / f".{self.out.name}.old"
            if trash.exists():
                shutil.rmtree(trash)
            os.replace(self.out, trash) if self.out.is_dir() else self.out.unlink()
            os.replace(self.tmp, self.out)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(self.tmp, self.out)
        self.published = True
        return self.out


# ---------------------------------------------------------------------------------------------
# Gains


def load_gains_file(path: str | Path, controller: str | None) -> tuple[str, np.ndarray]:
    """(controller, genes) from a best.json / gains JSON: {"controller": ..., "genes": [...]}."""
    path = Path(path)
    try:
        d = read_json(path)
    except OSError as exc:
        raise CliError(f"--gains-file: cannot read {path}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise CliError(f"--gains-file: {path} is not valid JSON: {exc}") from None
    genes = genes_from_best(d) if isinstance(d, dict) else None
    if genes is None:
        raise CliError(f"--gains-file: {path} has no 'genes' (a list, or a map of gene names)")
    kind = d.get("controller")
    if kind is None:
        kind = {12: "ctc", 16: "nct"}.get(len(genes))
    if controller is not None and kind is not None and controller != kind:
        raise CliError(f"--gains-file: {path} holds {kind} gains, but --controller is "
                       f"{controller}")
    kind = kind or controller
    if kind not in ("ctc", "nct"):
        raise CliError(f"--gains-file: {path}: unknown controller {kind!r}")
    return kind, parse_genes(genes, kind, field="genes", source=str(path))


def resolve_genes(sc: Scenario, controller: str | None, genes: str | None,
                  gains_file: str | None) -> tuple[str, np.ndarray, str]:
    """The controller and genes of a run, and where they came from.

    ``genes`` may be a comma-separated list or ``paper`` (the paper's Table III/IV gains of
    the scenario's path; for other scenarios, those of path 1).
    """
    if genes is not None and gains_file is not None:
        raise CliError("give either --genes or --gains-file, not both")
    if gains_file is not None:
        kind, g = load_gains_file(gains_file, controller)
        return kind, g, f"gains file {gains_file}"
    kind = controller or sc.controller
    if genes is not None:
        if genes.strip().lower() == "paper":
            path = sc.trajectory if sc.trajectory in PAPER_CTC else "path1"
            table = PAPER_CTC if kind == "ctc" else PAPER_NCT
            return kind, np.array(table[path], float), \
                f"the paper's Table {'III' if kind == 'ctc' else 'IV'}, {path}"
        return kind, parse_genes(genes, kind, field="--genes"), "--genes"
    if sc.genes is not None and kind == sc.controller:
        return kind, sc.genes, f"scenario {sc.source} (controller.genes)"
    raise CliError("no gains: give --genes (comma-separated, or 'paper' for the paper's "
                   "Tables III/IV) or --gains-file best.json")


# ---------------------------------------------------------------------------------------------
# Simulation


def simulate(sc: Scenario, controller: str, genes, *, platform_mass: float | None = None,
             pilot: bool | None = None, t_span: float | None = None):
    """Run scenario ``sc`` with ``controller`` and ``genes``; the plant's platform mass may be
    overridden (the model keeps the scenario's); ``pilot`` forces it on/off."""
    import hexapilot as hp

    plant = sc.make_plant(platform_mass=platform_mass)
    ctrl = sc.make_controller(genes, controller)
    use_pilot = sc.pilot.enabled if pilot is None else pilot
    kwargs = dict(t_span=sc.t_span if t_span is None else t_span, dt=sc.dt,
                  pilot=sc.make_pilot(force=True) if use_pilot else None,
                  start=sc.make_start(), hold=sc.hold, error_bound=sc.error_bound)
    if sc.torque_limit is not None:
        kwargs["torque_limit"] = sc.torque_limit
    return hp.simulate(plant, ctrl, sc.make_trajectory(), **kwargs)


def result_metrics(res) -> dict:
    """The run's scalars in user units: angles in degrees (keys say so)."""
    def deg6(a):
        a = np.asarray(a, float).copy()
        a[3:] = np.degrees(a[3:])
        return a

    m = {
        "status": str(res.status),
        "message": str(getattr(res, "message", "")),
        "failure_time_s": float(getattr(res, "failure_time", math.nan)),
        "cost": float(res.cost),
        "max_error": dict(zip(AXIS_NAMES_DEG, deg6(res.max_error).tolist())),
        "rms_error": dict(zip(AXIS_NAMES_DEG, deg6(res.rms_error).tolist())),
        "torque_squared_N2m2s": np.asarray(res.torque_squared, float).tolist(),
        "max_abs_torque_Nm": float(np.max(np.abs(res.tau))) if len(res.tau) else math.nan,
        "samples": int(len(res.t)),
    }
    return m


def format_metrics(res, heading: str = "") -> str:
    """A printable table of cost, max and RMS error per axis (angles in degrees), status."""
    m = result_metrics(res)
    lines = [heading] if heading else []
    st = m["status"]
    if st != "ok":
        st += f" at t = {m['failure_time_s']:.4f} s"
        if m["message"]:
            st += f" ({m['message']})"
    lines.append(f"status: {st}")
    lines.append(f"cost F (Eq. 39): {m['cost']:.6g} m/s")
    lines.append(f"{'axis':<10}{'max |e|':>14}{'RMS e':>14}")
    for key in AXIS_NAMES_DEG:
        lines.append(f"{key:<10}{m['max_error'][key]:>14.4e}{m['rms_error'][key]:>14.4e}")
    lines.append(f"max |tau|: {m['max_abs_torque_Nm']:.4g} N m")
    return "\n".join(lines)


SERIES_COLUMNS = (
    ["t_s"]
    + [f"u_{a}" for a in AXIS_NAMES_DEG]
    + [f"u_d_{a}" for a in AXIS_NAMES_DEG]
    + [f"e_{a}" for a in AXIS_NAMES_DEG]
    + [f"u_dot_{a}" for a in ("x_m_s", "y_m_s", "z_m_s", "theta_deg_s", "phi_deg_s", "psi_deg_s")]
    + [f"tau{n}_Nm" for n in range(1, 7)]
    + [f"beta{n}_deg" for n in range(1, 7)]
)


def write_series(folder_path, res, stem: str, meta) -> list[Path]:
    """The time series as CSV (angles in degrees, units in the column names) and npz (SI)."""
    def deg(a):
        a = np.asarray(a, float).copy()
        a[:, 3:] = np.degrees(a[:, 3:])
        return a

    t = np.asarray(res.t, float)[:, None]
    table = np.hstack([t, deg(res.u), deg(res.u_d), deg(res.e), deg(res.u_dot),
                       np.asarray(res.tau, float), np.degrees(np.asarray(res.beta, float))])
    csv_path = write_csv(folder_path(f"{stem}.csv"), SERIES_COLUMNS, table.tolist(), meta)
    arrays = {k: np.asarray(getattr(res, k)) for k in
              ("t", "u", "u_dot", "u_ddot", "u_d", "u_d_dot", "u_d_ddot", "e", "e_dot",
               "e_pilot", "e_pilot_dot", "tau", "beta") if hasattr(res, k)}
    npz_path = write_npz(folder_path(f"{stem}.npz"), arrays, meta)
    return [csv_path, npz_path]


def work_energy(platform, res, hold: bool = True):
    """The work-energy balance of the paper's Fig. 3 (Eqs. 25-26) along a run.

    Returns (t, W, dE): W(t) = int_0^t tau . beta_dot dt and dE = (T + U) - (T0 + U0) from
    ``platform.energy``. With the torque held over each step (hold=True) the work of step k is
    exactly tau_k . (beta_{k+1} - beta_k); otherwise the trapezoid rule on tau . beta_dot with
    beta_dot = J_beta u_dot.
    """
    t = np.asarray(res.t, float)
    u, v = np.asarray(res.u, float), np.asarray(res.u_dot, float)
    tau, beta = np.asarray(res.tau, float), np.asarray(res.beta, float)
    E = np.array([sum(platform.energy(u[k], v[k])) for k in range(len(t))])
    if hold:
        dw = np.einsum("ij,ij->i", tau[:-1], np.diff(beta, axis=0))
    else:
        bdot = np.array([platform.dependent_rates(u[k], v[k])[:6] for k in range(len(t))])
        p = np.einsum("ij,ij->i", tau, bdot)
        dw = 0.5 * (p[1:] + p[:-1]) * np.diff(t)
    W = np.r_[0.0, np.cumsum(dw)]
    return t, W, E - E[0]


def eprint(*a):
    print(*a, file=sys.stderr)


def fmt_genes(g) -> str:
    return ",".join(f"{x:.6g}" for x in np.asarray(g, float))


def check_scenario_value(field: str, cond: bool, message: str, source: str = ""):
    if not cond:
        raise ScenarioError(field, message, source)


# ---------------------------------------------------------------------------------------------
# Adapter to hexapilot.tuning (written by another hand; called, never edited here)

AGGREGATE_TO_TUNING = {"worst": "max", "mean": "mean"}


def _delay_margins_work() -> bool:
    """Whether tuning.delay_margins runs with this build's hp.delay_margin.

    tuning.delay_margins does ``np.asarray(hp.delay_margin(...), dtype=float)``, which fails
    where hp.delay_margin returns a DelayMargin object; tuning.tune would then raise after the
    whole run when a pilot is in the loop. If so we hand tune a plain callable (same cost,
    same bounds, same description, so the same checkpoints) and compute the margins here.
    """
    import hexapilot as hp
    from hexapilot import tuning

    try:
        tuning.delay_margins([1.0, 1.0] * 6, "ctc", hp.Pilot(delay=0.01, lag=0.01))
        return True
    except Exception:
        return False


def make_problem(sc: Scenario, controller: str, *, threads: int | None = None,
                 robust_masses: Sequence[float] | None = None, t_span: float | None = None):
    """A tuning.TuningProblem for scenario ``sc``: its trajectory, plant and model, pilot (when
    ``tuning.pilot_aware`` or the pilot is enabled), bounds, cost, robust plants."""
    from hexapilot import tuning
    from hexapilot.scenario import read_trajectory_csv

    import dataclasses

    extra = {}
    if sc.start_pose is not None or sc.start_velocity is not None:
        if "start" not in {f.name for f in dataclasses.fields(tuning.TuningProblem)}:
            raise CliError(f"{sc.source}: this tuning module starts at rest at the home pose; "
                           "remove [start]")
        extra["start"] = sc.make_start()
    plant = sc.make_plant()
    same = sc.model_same_as_plant or sc.plant_overrides == sc.model_overrides
    model = plant if same else sc.make_model()
    use_pilot = sc.tuning.pilot_aware or sc.pilot.enabled
    pilot = sc.make_pilot(force=True) if use_pilot else None
    if sc.trajectory_file is not None:
        traj = read_trajectory_csv(sc.trajectory_file, sc.source)
    else:
        traj = sc.trajectory
    masses = list(robust_masses if robust_masses is not None else sc.tuning.robust_masses)
    plants = None
    if masses:
        plants = tuning.mass_variants(masses, plant)
        model = sc.make_model()
    groups = ("kv", "kp") if controller == "ctc" else tuple(sc.tuning.bounds)
    bounds = {g: sc.tuning.bounds[g] for g in groups}
    return tuning.TuningProblem(
        controller=controller, trajectory=traj, plant=plant, model=model,
        t_span=sc.t_span if t_span is None else t_span, dt=sc.dt, pilot=pilot, hold=sc.hold,
        bounds=bounds, cost=sc.tuning.cost, plants=plants,
        aggregate=AGGREGATE_TO_TUNING[sc.tuning.robust_aggregate], threads=threads,
        torque_limit=sc.torque_limit, error_bound=sc.error_bound, **extra)


def run_tuning(problem, sc: Scenario, run_dir: Path | None, *, seed: int, optimizer: str,
               population: int, generations: int, resume: bool = False,
               overwrite: bool = False, progress: bool = True, scheduler: str | None = None):
    """Run tuning.tune (GA, Table I settings from the scenario) or tuning.tune_cmaes (a budget
    of population x (generations + 1) evaluations) on ``problem``; returns the TuningResult."""
    from hexapilot import tuning

    fn = problem
    evaluator = None
    if problem.pilot is not None and not _delay_margins_work():
        if scheduler is not None:
            evaluator = tuning.DaskEvaluator(problem, scheduler)
            fn = evaluator.__call__  # a plain callable: tune does not see .problem
            scheduler = None
        else:
            fn = problem.evaluate  # a bound method: tune does not see the problem
    common = dict(bounds=problem.bounds, seed=int(seed), progress=progress, scheduler=scheduler)
    if fn is not problem:
        common["description"] = problem.describe()
    try:
        if optimizer == "ga":
            return tuning.tune(
                fn, problem.controller, population=int(population),
                generations=int(generations), crossover_rate=sc.tuning.crossover_rate,
                mutation_rate=sc.tuning.mutation_probability,
                tournament_size=sc.tuning.tournament_size, run_dir=run_dir, resume=resume,
                overwrite=overwrite, **common)
        return tuning.tune_cmaes(
            fn, problem.controller, evaluations=int(population) * (int(generations) + 1),
            population=int(population), run_dir=run_dir, **common)
    finally:
        if evaluator is not None:
            evaluator.close()


def delay_margin_of(controller_kind: str, genes, pilot) -> dict:
    """hp.delay_margin of gains with a pilot, as a dict (margins in s, phase in degrees).

    For NCT, the small-error gains k delta^(alpha - 1) (hp.effective_gains)."""
    import hexapilot as hp

    ctrl = hp.controller_from_genes(controller_kind, hp.Platform.default(), genes)
    return hp.delay_margin(ctrl, pilot=pilot).as_dict()


def genes_from_best(d: Mapping) -> list[float] | None:
    """The gene vector of a best.json (tuning's: "gene_vector" or a "genes" name->value map;
    ours: a "genes" list)."""
    if "gene_vector" in d:
        return [float(x) for x in d["gene_vector"]]
    g = d.get("genes")
    if isinstance(g, Mapping):
        kind = d.get("controller") or ("nct" if len(g) == 16 else "ctc")
        from hexapilot.scenario import gene_names

        return [float(g[n]) for n in gene_names(kind)]
    if isinstance(g, list):
        return [float(x) for x in g]
    return None


def tuning_pilot_dict(problem) -> dict | None:
    p = getattr(problem, "pilot", None)
    return None if p is None else {"delay": float(p.delay), "lag": float(p.lag)}


def stamp_tuning_folder(folder: Path, result, problem, meta) -> tuple[dict, list[dict]]:
    """Add our metadata to what tuning.TuningResult.save wrote in ``folder``: best.json gets
    a ``meta`` key (and with a pilot, its parameters and the delay margins per axis);
    logbook.csv is rewritten with ``#`` metadata lines. Returns (best dict, logbook rows)."""
    folder = Path(folder)
    best = read_json(folder / "best.json") if (folder / "best.json").exists() else \
        _jsonable(result.summary())
    best["controller"] = result.controller
    pilot = getattr(problem, "pilot", None)
    if pilot is not None:
        best["pilot"] = {"delay": float(pilot.delay), "lag": float(pilot.lag)}
        best["delay_margin"] = delay_margin_of(result.controller, result.best_genes, pilot)
    write_json(folder / "best.json", best, meta)
    rows = [dict(r) for r in result.logbook]
    header = list(result.logbook.header or (rows[0].keys() if rows else []))
    write_csv(folder / "logbook.csv", header, [[r.get(k) for k in header] for r in rows], meta,
              fmt="{!r}")
    return best, rows
