"""A scenario's run: its gains, its simulation, and its results in user units.

Running a scenario (:func:`run_scenario`), the metrics in user units (degrees,
:func:`result_metrics`), the time series as CSV and npz (:func:`write_series`), the work-energy
balance of Fig. 3 (:func:`work_energy`), the genes of a best.json (:func:`genes_from_best`) and a
run's records (:func:`run_and_record`: config.toml, metrics.json, series).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hexapilot.analysis import delay_margin, linearized_gains
from hexapilot.genes import CONTROLLERS, gene_names
from hexapilot.io import write_atomic, write_csv, write_json, write_npz
from hexapilot.scenario import AXIS_NAMES_DEG, Scenario
from hexapilot.simulation import SERIES, simulate

__all__ = [
    "SERIES_COLUMNS",
    "delay_margin_of",
    "format_metrics",
    "genes_from_best",
    "paper_table",
    "result_metrics",
    "run_and_record",
    "run_scenario",
    "with_gains",
    "work_energy",
    "write_config",
    "write_series",
]


def paper_table(controller: str) -> str:
    """The paper's table of a controller's tuned gains: "Table III" (CTC) or "Table IV" (NCT).

    Parameters
    ----------
    controller : {"ctc", "nct"}
        The controller.
    """
    return {"ctc": "Table III", "nct": "Table IV"}[controller]


# ---------------------------------------------------------------------------------------------
# Simulation
def run_scenario(
    sc: Scenario,
    controller: str,
    genes,
    *,
    platform_mass: float | None = None,
    pilot: bool | None = None,
    t_span: float | None = None,
):
    """Run scenario ``sc`` with ``controller`` and ``genes``.

    Parameters
    ----------
    sc : Scenario
        What to run.
    controller : {"ctc", "nct"}
        The controller.
    genes : array_like (G,)
        Its genes.
    platform_mass : float, optional
        The plant's platform mass [kg] (the model keeps the scenario's).
    pilot : bool, optional
        Force the pilot on or off (default: the scenario's).
    t_span : float, optional
        Duration [s] (default: the scenario's).

    Returns
    -------
    SimulationResult
    """
    plant = sc.make_plant(platform_mass=platform_mass)
    ctrl = sc.make_controller(genes, controller)
    use_pilot = sc.pilot.enabled if pilot is None else pilot
    kwargs = dict(
        t_span=sc.t_span if t_span is None else t_span,
        dt=sc.dt,
        pilot=sc.make_pilot(force=True) if use_pilot else None,
        start=sc.make_start(),
        hold=sc.hold,
        error_bound=sc.error_bound,
    )
    if sc.torque_limit is not None:
        kwargs["torque_limit"] = sc.torque_limit
    return simulate(plant, ctrl, sc.make_trajectory(), **kwargs)


def result_metrics(res) -> dict:
    """The run's scalars in user units: angles in degrees (keys say so).

    Parameters
    ----------
    res : SimulationResult
        A run.
    """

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
        "samples": len(res.t),
    }
    return m


def format_metrics(res, heading: str = "") -> str:
    """A printable table of cost, max and RMS error per axis (angles in degrees), status.

    Parameters
    ----------
    res : SimulationResult
        A run.
    heading : str
        A first line.
    """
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
    """The time series as CSV (angles in degrees, units in the column names) and npz (SI).

    Parameters
    ----------
    folder_path : callable
        Maps a file name to its path in the run folder (:meth:`RunFolder.path`).
    res : SimulationResult
        A run.
    stem : str
        File name without extension.
    meta : mapping
        The run's metadata.
    """

    def deg(a):
        a = np.asarray(a, float).copy()
        a[:, 3:] = np.degrees(a[:, 3:])
        return a

    t = np.asarray(res.t, float)[:, None]
    table = np.hstack(
        [
            t,
            deg(res.u),
            deg(res.u_d),
            deg(res.e),
            deg(res.u_dot),
            np.asarray(res.tau, float),
            np.degrees(np.asarray(res.beta, float)),
        ]
    )
    csv_path = write_csv(folder_path(f"{stem}.csv"), SERIES_COLUMNS, table.tolist(), meta)
    arrays = {k: np.asarray(getattr(res, k)) for k in (*SERIES, "e", "e_dot") if hasattr(res, k)}
    npz_path = write_npz(folder_path(f"{stem}.npz"), arrays, meta)
    return [csv_path, npz_path]


def work_energy(platform, res, hold: bool = True):
    """The work-energy balance of the paper's Fig. 3 (Eqs. 25-26) along a run.

    Returns (t, W, dE): W(t) = int_0^t tau . beta_dot dt and dE = (T + U) - (T0 + U0) from
    ``platform.energy``. With the torque held over each step (hold=True) the work of step k is
    exactly tau_k . (beta_{k+1} - beta_k); otherwise the trapezoid rule on tau . beta_dot with
    beta_dot = J_beta u_dot.

    Parameters
    ----------
    platform : Platform
        The plant of the run.
    res : SimulationResult
        A run.
    hold : bool
        Whether the torque was held over each step (the run's ``hold``).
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


def genes_from_best(d: Mapping, source: str = "") -> list[float] | None:
    """The gene vector of a best.json ("gene_vector", or "genes" as a name -> value map or a
    list); None if there is none.

    Parameters
    ----------
    d : mapping
        The file's content.
    source : str
        The file (for messages).

    Raises
    ------
    ValueError
        A map of genes missing some (naming them), or values that are not numbers.
    """
    if "gene_vector" in d:
        return _numbers(d["gene_vector"], "gene_vector", source)
    g = d.get("genes")
    if isinstance(g, Mapping):
        kind = d.get("controller") or ("nct" if len(g) == len(gene_names("nct")) else "ctc")
        if kind not in CONTROLLERS:
            raise ValueError(f"{source}: unknown controller {kind!r}")
        missing = [n for n in gene_names(kind) if n not in g]
        if missing:
            raise ValueError(
                f"{source}: the {kind} genes {', '.join(missing)} are "
                f"missing (a {kind} gains file names all of {', '.join(gene_names(kind))})"
            )
        return _numbers([g[n] for n in gene_names(kind)], "genes", source)
    if isinstance(g, list):
        return _numbers(g, "genes", source)
    return None


def _numbers(values, field: str, source: str) -> list[float]:
    try:
        return [float(x) for x in values]
    except (TypeError, ValueError):
        raise ValueError(f"{source}: '{field}' must hold numbers, got {values!r}") from None


# --- a run's records ---------------------------------------------------------------------------


def write_config(path: Path, meta: dict, sc) -> None:
    """Write the scenario as run (every default filled in) as ``config.toml``, atomically.

    Parameters
    ----------
    path : Path
        The file.
    meta : dict
        The run's metadata (a header comment).
    sc : Scenario
        The scenario as run.
    """
    head = (
        f"# hexapilot {meta['hexapilot_version']}, command {meta['command']}, seed "
        f"{meta['seed']}, created {meta['created']}\n# The scenario as run (all defaults "
        "filled in); give it back with --scenario FILE.\n"
    )
    write_atomic(path, head + sc.to_toml())


def with_gains(sc, kind: str, genes, origin: str):
    """The scenario with its controller and genes set, and the run's parameters.

    Parameters
    ----------
    sc : Scenario
        The scenario.
    kind : str
        The controller (:data:`hexapilot.genes.CONTROLLERS`).
    genes : array_like (G,)
        Its genes.
    origin : str
        Where the genes come from (recorded in the parameters).
    """
    sc = sc.with_overrides({"controller": {"type": kind, "genes": [float(g) for g in genes]}})
    params = {
        "scenario": sc.name,
        "controller": kind,
        "genes": genes,
        "gains_from": origin,
        "t_span": sc.t_span,
        "dt": sc.dt,
    }
    return sc, params


def run_and_record(run, meta: dict, sc, kind: str, genes):
    """Run the scenario into ``run``: config.toml, metrics.json (with the wall time and, with
    the pilot, the delay margins), series.csv/npz. Returns the result and its metrics.

    Parameters
    ----------
    run : RunFolder
        The run folder being written.
    meta : dict
        The run's metadata.
    sc : Scenario
        The scenario (its controller and genes set: :func:`with_gains`).
    kind : str
        The controller.
    genes : array_like (G,)
        Its genes.
    """
    write_config(run.path("config.toml"), meta, sc)
    t0 = time.perf_counter()
    res = run_scenario(sc, kind, genes)
    m = result_metrics(res)
    m["wall_time_s"] = time.perf_counter() - t0
    if sc.pilot.enabled:
        m["delay_margin"] = delay_margin_of(kind, genes, sc.make_pilot())
    write_json(run.path("metrics.json"), m, meta)
    write_series(run.path, res, "series", meta)
    return res, m


def delay_margin_of(controller: str, genes: Any, pilot: Any) -> dict:
    """The delay margins of gains with a pilot, as a dict (margins in s, phase in degrees).

    For NCT, the small-error gains k delta^(alpha - 1) (:func:`hexapilot.linearized_gains`).

    Parameters
    ----------
    controller : {"ctc", "nct"}
        The controller.
    genes : array_like (G,)
        Its genes.
    pilot : Pilot
        The pilot block.
    """
    return delay_margin(*linearized_gains(genes, controller), pilot).as_dict()
