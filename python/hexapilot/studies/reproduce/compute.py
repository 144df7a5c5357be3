"""Compute: the tuning runs, the simulations and the measurements of ``reproduce``, and the
summary of numbers that every file, figure and sentence is rendered from.

:func:`compute` runs everything (tuning jobs are reused from the partial folder when they are
finished there) and returns a :class:`Computation` holding the results; :func:`summarize`
reduces it to plain numbers (summary.json).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexapilot._core import Pilot
from hexapilot.analysis import linearized_gains
from hexapilot.genes import BASE_CONTROLLERS, gene_names
from hexapilot.io import jsonable, read_json, version, write_json
from hexapilot.paper import PATHS, ROBUST_MASSES, paper_genes
from hexapilot.scenario import load_scenario
from hexapilot.studies import payload as _payload
from hexapilot.studies import runs as _sim
from hexapilot.studies import tune as _tuning
from hexapilot.studies.reproduce.settings import Settings
from hexapilot.tuning import comparison_table, cost_landscape
from hexapilot.tuning.results import read_logbook

__all__ = ["CONTROLLERS", "FIG10_MASSES", "Computation", "compute", "summarize"]

CONTROLLERS = BASE_CONTROLLERS  # the paper's two, tuned on every path
FIG10_MASSES = ROBUST_MASSES[1:]  # the plants off the nominal 1.5 kg
LANDSCAPE_AXIS = 2  # z: path 1 moves in z only
# The mass estimate is "within" the plant's mass at 5 % (docs/adaptive.md).
ESTIMATE_TOLERANCE = 0.05


def _scenario(name: str, st: Settings, **overrides):
    sc = load_scenario(name)
    o = dict(overrides)
    if st.t_span is not None:
        o["t_span"] = st.t_span
    return sc.with_overrides(o) if o else sc


# --- tuning jobs, reused from a partial folder --------------------------------------------------


def _tune_job(
    run, name: str, sc, controller: str, st: Settings, log, *, robust=None, optimizer: str = "ga"
) -> dict:
    """Tune (or reuse the finished tuning in the partial folder); returns a job record."""
    folder = run.path("tuning", name, ".keep").parent
    problem = _tuning.make_problem(sc, controller, threads=st.threads, robust_masses=robust)
    job = {
        "scenario": sc.to_dict(),
        "controller": controller,
        "optimizer": optimizer,
        "seed": st.seed,
        "population": st.population,
        "generations": st.generations,
        "robust_masses": list(robust or []),
        "version": version(),
    }
    job_file = folder / "job.json"
    prev = read_json(job_file) if job_file.exists() else None
    prev_job = {k: v for k, v in (prev or {}).items() if k not in ("meta", "done")}
    same = prev_job == json.loads(json.dumps(jsonable(job)))
    t0 = time.perf_counter()
    if same and (folder / "best.json").exists() and prev.get("done"):
        best = read_json(folder / "best.json")
        log(f"{name}: reused the finished tuning in the partial folder (cost {best['cost']})")
        genes = np.array(_sim.genes_from_best(best), float)
        return {
            "name": name,
            "controller": controller,
            "genes": genes,
            "cost": float(best["cost"]),
            "evaluations": best.get("evaluations"),
            "wall_time": best.get("wall_time"),
            "problem": problem,
            "reused": True,
            "logbook": read_logbook(folder / "logbook.csv"),
        }
    resume = same and optimizer == "ga" and (folder / "checkpoint.json").exists()
    write_json(job_file, dict(job, done=False), run.meta)
    what = f"{optimizer.upper()} {controller.upper()} on {sc.name}"
    if robust:
        what += f" (worst over platform masses {list(robust)} kg)"
    if problem.pilot is not None:
        what += f" (pilot T = {problem.pilot.delay:g} s, t_lag = {problem.pilot.lag:g} s)"
    log(
        f"{name}: {what}, population {st.population}, generations {st.generations}"
        + (" (resumed)" if resume else "")
    )
    res = _tuning.run_tuning(
        problem,
        sc,
        folder,
        seed=st.seed,
        optimizer=optimizer,
        population=st.population,
        generations=st.generations,
        resume=resume,
        overwrite=True,
        progress=st.progress,
    )
    _tuning.stamp_tuning_folder(folder, res, problem, run.meta)
    write_json(job_file, dict(job, done=True), run.meta)
    log(
        f"{name}: best cost {res.best_cost:.6g} after {res.evaluations} evaluations "
        f"({time.perf_counter() - t0:.1f} s, {res.evals_per_second:.0f} evaluations/s)"
    )
    rows = [dict(r) for r in res.logbook]
    return {
        "name": name,
        "controller": controller,
        "genes": np.array(res.best_genes, float),
        "cost": float(res.best_cost),
        "evaluations": res.evaluations,
        "wall_time": res.wall_time,
        "problem": problem,
        "reused": False,
        "logbook": rows,
        "result": res,
    }


# --- measurements ------------------------------------------------------------------------------


def _errors(res, t_from: float = 0.0) -> dict:
    """Max |e| of the translations (m) and rotations (deg) over t >= t_from."""
    t = np.asarray(res.t)
    mask = t >= t_from - 1e-12
    if not mask.any():
        return {"position_m": math.nan, "rotation_deg": math.nan}
    e = np.abs(np.asarray(res.e)[mask])
    return {"position_m": float(e[:, :3].max()), "rotation_deg": float(np.degrees(e[:, 3:].max()))}


def _run_record(res, t_span: float) -> dict:
    m = _sim.result_metrics(res)
    m["max_error_all"] = _errors(res)
    m["max_error_after_first_period"] = _errors(res, t_from=min(2.0, t_span / 2))
    return m


def _near_span(land, tolerance: float = 0.05) -> dict:
    """The (k_p, k_v) ranges of the grid points within ``tolerance`` of the slice's minimum."""
    c = np.asarray(land.cost, float)
    near = c <= np.min(c) * (1 + tolerance)
    kv_idx, kp_idx = np.nonzero(near)
    kp, kv = np.asarray(land.kp)[kp_idx], np.asarray(land.kv)[kv_idx]
    return {
        "kp": [float(kp.min()), float(kp.max())],
        "kv": [float(kv.min()), float(kv.max())],
        "kp_ratio": float(kp.max() / kp.min()),
        "kv_ratio": float(kv.max() / kv.min()),
    }


def _optimizer_comparison(ga_job: dict, cma_job: dict) -> list[dict]:
    """Best cost within budgets of evaluations, GA against CMA-ES, from the jobs' logbooks
    (the same whether the tuning ran now or was reused from the partial folder)."""
    return comparison_table({"GA": ga_job["logbook"], "CMA-ES": cma_job["logbook"]})


def _geometric_mean(x) -> float:
    return float(np.exp(np.mean(np.log(np.asarray(x, float)))))


def _gains(genes) -> tuple[np.ndarray, np.ndarray]:
    """(kp, kv) per axis of a gene vector (the genes' own, not the small-error gains)."""
    g = dict(zip(gene_names("ctc"), np.asarray(genes, float)))
    kp = np.array([g[f"kp{n}"] for n in range(1, 7)])
    kv = np.array([g[f"kv{n}"] for n in range(1, 7)])
    return kp, kv


def _gain_ratios(comp: Computation) -> dict:
    """NCT against CTC gains per path (geometric means over the axes), ours and the paper's."""
    ours, paper = {}, {}
    for p in PATHS:
        kp_c, kv_c = _gains(comp.jobs[(p, "ctc")]["genes"])
        kp_n, kv_n = _gains(comp.jobs[(p, "nct")]["genes"])
        small_kp = linearized_gains(comp.jobs[(p, "nct")]["genes"], "nct")[0]
        ours[p] = {
            "kp": _geometric_mean(kp_n / kp_c),
            "kv": _geometric_mean(kv_n / kv_c),
            "small_error_kp": _geometric_mean(small_kp / kp_c),
            "effort": float(np.sum(comp.sims[(p, "nct")].torque_squared))
            / float(np.sum(comp.sims[(p, "ctc")].torque_squared)),
        }
        kp_pc, _ = _gains(paper_genes("ctc", p))
        kp_pn, _ = _gains(paper_genes("nct", p))
        paper[p] = {"kp": _geometric_mean(kp_pn / kp_pc)}
    return {"ours": ours, "paper": paper}


def _tables(comp: Computation) -> dict:
    """Tables III (CTC) and IV (NCT): the paper's gains beside ours, with their costs on our
    mechanism: {"ctc": {"header", "rows"}, "nct": ...}."""
    out = {}
    for c in CONTROLLERS:
        rows = []
        for p in PATHS:
            pr, ours = comp.paper_runs[(p, c)], comp.sims[(p, c)]
            rows.append([p, "paper", *paper_genes(c, p), float(pr.cost), str(pr.status)])
            rows.append(
                [
                    p,
                    "ours",
                    *map(float, comp.jobs[(p, c)]["genes"]),
                    float(ours.cost),
                    str(ours.status),
                ]
            )
        header = ["path", "source", *gene_names(c), "cost_on_our_mechanism", "status"]
        out[c] = {"header": header, "rows": rows}
    return out


# --- the computation -----------------------------------------------------------------------------


@dataclass
class Computation:
    """Everything ``reproduce`` computed (runs are :class:`hexapilot.SimulationResult`).

    Attributes
    ----------
    st : Settings
        The settings.
    scen : dict path -> Scenario
        The scenarios of paths 1-3.
    jobs : dict (path, controller) -> job
        Tuning on paths 1-3 (job: genes, cost, evaluations, logbook, problem, reused).
    pilot_jobs : dict controller -> job
        Pilot-aware tuning on path 1.
    robust_job, cma_job : job
        Robust NCT tuning and CMA-ES (NCT, path 1).
    pilot : Pilot
        The default pilot.
    sims, paper_runs : dict (path, controller) -> run
        Our tuned gains and the paper's on their paths.
    rob : dict (mass, controller) -> run
        Fig. 10: path-1 gains on plants of other platform masses.
    step_sc, steps : Scenario, dict controller -> run
        Fig. 11: the step scenario and its runs.
    with_pilot : dict (which, controller) -> run
        Fig. 12: nominal and pilot-aware gains with the pilot.
    margins : dict name -> delay margins
        Of every tuned controller and of the paper's gains.
    twist_sc, twist : Scenario, run
        Fig. 3 and 4.
    work_energy : (t, W, dE)
        Work and energy change along the twist [s, J, J].
    land, land_c : CostLandscape
        The Eq. 39 and composite cost over (kp3, kv3).
    payload : PayloadComparison
        Fig. 9 on our mechanism, the payload sweep and the adaptive CTC's mass estimate
        (:func:`hexapilot.studies.payload.compare_payloads`, Table III/IV path-1 gains; a few seconds,
        the same in ``--quick``).
    """

    st: Settings
    scen: dict
    jobs: dict
    pilot_jobs: dict
    robust_job: dict
    cma_job: dict
    pilot: Any
    sims: dict
    paper_runs: dict
    rob: dict
    step_sc: Any
    steps: dict
    with_pilot: dict
    margins: dict
    twist_sc: Any
    twist: Any
    work_energy: tuple
    land: Any
    land_c: Any
    payload: Any = None

    def named_jobs(self) -> dict[str, dict]:
        """Every tuning job by its folder name."""
        return {
            **{f"{p}_{c}": j for (p, c), j in self.jobs.items()},
            **{f"pilot_{c}": j for c, j in self.pilot_jobs.items()},
            "robust_nct": self.robust_job,
            "path1_nct_cmaes": self.cma_job,
        }


def compute(run, st: Settings, log) -> Computation:
    """Tune, simulate and measure everything ``reproduce`` reports.

    Parameters
    ----------
    run : RunFolder
        The partial run folder (tuning runs go to its tuning/ folder).
    st : Settings
        The settings.
    log : callable
        Progress lines.
    """
    pilot_cfg = load_scenario("pilot").pilot
    pilot = Pilot(delay=pilot_cfg.delay, lag=pilot_cfg.lag)
    scen = {p: _scenario(p, st) for p in PATHS}
    tuned = _tune_all(run, st, log, scen)
    log("simulating the tuned controllers")
    runs = _simulate_all(st, scen, *tuned)
    margins = _margins(pilot, *tuned)
    log(f"cost landscape, {st.landscape_grid} x {st.landscape_grid} per cost")
    land, land_c = _landscapes(st, scen, tuned[0])
    log("payload comparison: Fig. 9, the payload sweep, the adaptive CTC's mass estimate")
    pay = _payload.compare_payloads(threads=st.threads or 2)
    return Computation(
        payload=pay,
        st=st,
        scen=scen,
        jobs=tuned[0],
        pilot_jobs=tuned[1],
        robust_job=tuned[2],
        cma_job=tuned[3],
        pilot=pilot,
        margins=margins,
        land=land,
        land_c=land_c,
        **runs,
    )


def _tune_all(run, st: Settings, log, scen: dict) -> tuple[dict, dict, dict, dict]:
    """The tuning jobs: paths 1-3 (CTC, NCT), pilot-aware, robust NCT, CMA-ES."""
    jobs = {
        (p, c): _tune_job(run, f"{p}_{c}", scen[p], c, st, log) for p in PATHS for c in CONTROLLERS
    }
    pilot_sc = _scenario("pilot", st)
    pilot_jobs = {c: _tune_job(run, f"pilot_{c}", pilot_sc, c, st, log) for c in CONTROLLERS}
    # Robust tuning simulates three plants per gene vector: in --quick, a smaller search.
    st_rob = st
    if st.quick:
        st_rob = Settings(
            **dict(
                st.as_dict(),
                population=max(2, st.population // 2),
                generations=max(0, min(st.generations, 3)),
            )
        )
    robust_job = _tune_job(
        run, "robust_nct", _scenario("robustness", st), "nct", st_rob, log, robust=ROBUST_MASSES
    )
    cma_job = _tune_job(run, "path1_nct_cmaes", scen["path1"], "nct", st, log, optimizer="cmaes")
    return jobs, pilot_jobs, robust_job, cma_job


def _simulate_all(st: Settings, scen: dict, jobs, pilot_jobs, robust_job, cma_job) -> dict:
    """Every run of the figures: Figs. 6-9 (tuned and paper gains), 10, 11, 12, 3-4."""
    path1 = jobs[("path1", "ctc")]["genes"], jobs[("path1", "nct")]["genes"]
    sims = {
        (p, c): _sim.run_scenario(scen[p], c, jobs[(p, c)]["genes"])
        for p in PATHS
        for c in CONTROLLERS
    }
    paper_runs = {
        (p, c): _sim.run_scenario(scen[p], c, np.array(paper_genes(c, p)))
        for p in PATHS
        for c in CONTROLLERS
    }
    # Fig. 10: plant platform 1.8 and 5 kg, model nominal 1.5 kg, path-1 gains.
    rob = {}
    for m in FIG10_MASSES:
        for c, g in zip(CONTROLLERS, path1):
            rob[(m, c)] = _sim.run_scenario(scen["path1"], c, g, platform_mass=m)
        rob[(m, "robust")] = _sim.run_scenario(
            scen["path1"], "nct", robust_job["genes"], platform_mass=m
        )
    # Fig. 11: the step, path-1 gains.
    short = st.t_span is None or st.t_span <= 2.0
    step_sc = _scenario("step", st) if short else load_scenario("step")
    steps = {c: _sim.run_scenario(step_sc, c, g) for c, g in zip(CONTROLLERS, path1)}
    # Fig. 12: path 1 with the pilot: the nominal gains, and the pilot-aware ones.
    pilot_sc = _scenario("pilot", st)
    with_pilot = {}
    for c, g in zip(CONTROLLERS, path1):
        with_pilot[("nominal", c)] = _sim.run_scenario(scen["path1"], c, g, pilot=True)
        with_pilot[("pilot-aware", c)] = _sim.run_scenario(
            pilot_sc, c, pilot_jobs[c]["genes"], pilot=True
        )
    # Fig. 3: the work-energy balance on the twist (path-1 CTC gains).
    twist_sc = _scenario("twist", st)
    twist = _sim.run_scenario(twist_sc, "ctc", path1[0])
    work_energy = _sim.work_energy(twist_sc.make_plant(), twist, hold=twist_sc.hold)
    return dict(
        sims=sims,
        paper_runs=paper_runs,
        rob=rob,
        step_sc=step_sc,
        steps=steps,
        with_pilot=with_pilot,
        twist_sc=twist_sc,
        twist=twist,
        work_energy=work_energy,
    )


def _margins(pilot, jobs, pilot_jobs, robust_job, cma_job) -> dict:
    """Delay margins with the default pilot of every tuned controller and the paper's."""
    margins = {
        f"{p}_{c}": _tuning.delay_margin_of(c, j["genes"], pilot) for (p, c), j in jobs.items()
    }
    for c, j in pilot_jobs.items():
        margins[f"pilot_{c}"] = _tuning.delay_margin_of(c, j["genes"], pilot)
    margins["robust_nct"] = _tuning.delay_margin_of("nct", robust_job["genes"], pilot)
    for p in PATHS:
        for c in CONTROLLERS:
            margins[f"paper_{p}_{c}"] = _tuning.delay_margin_of(c, paper_genes(c, p), pilot)
    return margins


def _landscapes(st: Settings, scen: dict, jobs: dict):
    """The Eq. 39 and composite costs over (k_p, k_v) of the z axis, path 1, CTC, about the
    tuned gains."""
    base = jobs[("path1", "ctc")]["genes"]
    land = cost_landscape(
        jobs[("path1", "ctc")]["problem"], base, axis=LANDSCAPE_AXIS, n=st.landscape_grid
    )
    composite = scen["path1"].with_overrides({"tuning": {"cost": "composite"}})
    comp_prob = _tuning.make_problem(composite, "ctc", threads=st.threads)
    land_c = cost_landscape(comp_prob, base, axis=LANDSCAPE_AXIS, n=st.landscape_grid)
    return land, land_c


def axis_gains(genes, axis: int = LANDSCAPE_AXIS) -> tuple[float, float]:
    """(kp, kv) of one axis of a gene vector (0..5: x, y, z, theta, phi, psi).

    Parameters
    ----------
    genes : array_like (G,)
        A gene vector.
    axis : int
        The axis.
    """
    g = dict(zip(gene_names("ctc"), np.asarray(genes, float)))
    return g[f"kp{axis + 1}"], g[f"kv{axis + 1}"]


# --- the summary ---------------------------------------------------------------------------------


def _payload_summary(pc) -> dict:
    """The payload comparison's numbers: late errors, first failures, verdicts, estimate."""
    key = "{}_{}_{}".format
    t, m_hat = pc.mass_estimate["path1"]
    rel = np.abs(np.asarray(m_hat) - pc.estimate_mass) / pc.estimate_mass
    outside = np.flatnonzero(~(rel <= ESTIMATE_TOLERANCE))
    if outside.size == 0:
        within_from = float(t[0])
    elif outside[-1] + 1 < len(t):
        within_from = float(t[outside[-1] + 1])
    else:
        within_from = math.nan  # outside at the end
    i = int(np.flatnonzero(np.isclose(pc.masses, pc.estimate_mass))[0])
    return {
        "model_mass_kg": pc.model_mass,
        "masses_kg": pc.masses,
        "com_offset_m": pc.com_offset,
        "paths": list(pc.paths),
        "controllers": list(pc.controllers),
        "criterion_m": pc.criterion,
        "late_error_m": {key(*k): v for k, v in pc.late_error.items()},
        "status": {key(*k): v for k, v in pc.status.items()},
        "first_failure_kg": {key(*k): v for k, v in pc.first_failure.items()},
        "verdicts": [
            {"claim": v.claim, "criterion": v.criterion, "holds": v.holds, "evidence": v.evidence}
            for v in pc.verdicts
        ],
        "adaptive_ctc": {
            "plant_mass_kg": pc.estimate_mass,
            "late_error_m": float(pc.late_error[("path1", "centred", "adaptive_ctc")][i]),
            "mass_estimate_final_kg": float(m_hat[-1]),
            "mass_estimate_relative_error": float(rel[-1]),
            "tolerance": ESTIMATE_TOLERANCE,
            "within_tolerance_from_s": within_from,
        },
        "excitation": {
            p: {k: v for k, v in e.items() if k != "rms"} for p, e in pc.excitation.items()
        },
    }


def summarize(comp: Computation) -> dict:
    """The numbers of everything computed, as plain data (summary.json).

    Parameters
    ----------
    comp : Computation
        From :func:`compute`.
    """
    st, span1 = comp.st, comp.scen["path1"].t_span
    _, W, dE = comp.work_energy
    rec = _run_record
    land, land_c = comp.land, comp.land_c
    return {
        "settings": st.as_dict(),
        "tuning": {
            name: {
                "cost": j["cost"],
                "evaluations": j["evaluations"],
                "wall_time_s": j["wall_time"],
                "genes": j["genes"],
                "reused": j["reused"],
                "cost_kind": j["problem"].cost,
            }
            for name, j in comp.named_jobs().items()
        },
        "runs": {f"{p}_{c}": rec(r, comp.scen[p].t_span) for (p, c), r in comp.sims.items()},
        "paper_gains_on_our_mechanism": {
            f"{p}_{c}": rec(r, comp.scen[p].t_span) for (p, c), r in comp.paper_runs.items()
        },
        "mass_robustness": {f"{c}_{m:g}kg": rec(r, span1) for (m, c), r in comp.rob.items()},
        "step": {c: rec(r, comp.step_sc.t_span) for c, r in comp.steps.items()},
        "pilot": {
            "delay_s": comp.pilot.delay,
            "lag_s": comp.pilot.lag,
            "runs": {f"{k}_{c}": rec(r, span1) for (k, c), r in comp.with_pilot.items()},
        },
        "delay_margins": comp.margins,
        "work_energy": {
            "max_abs_W_minus_dE_J": float(np.max(np.abs(W - dE))),
            "max_abs_dE_J": float(np.max(np.abs(dE))),
            "relative": float(np.max(np.abs(W - dE)) / max(np.max(np.abs(dE)), 1e-300)),
            "rule": "hold: W_k+1 = W_k + tau_k . (beta_k+1 - beta_k) (exact for a torque held "
            "over the step); E = T + U from Platform.energy",
        },
        "landscape": {
            "axis": "xyz"[LANDSCAPE_AXIS],
            "near_minimum_1pct_paper": land.near_minimum(0.01),
            "near_minimum_5pct_paper": land.near_minimum(0.05),
            "near_minimum_1pct_composite": land_c.near_minimum(0.01),
            "near_minimum_5pct_composite": land_c.near_minimum(0.05),
            "minimum_paper": land.minimum(),
            "minimum_composite": land_c.minimum(),
            "near_5pct_span_paper": _near_span(land),
            "near_5pct_span_composite": _near_span(land_c),
        },
        "optimizer_comparison": {
            "rows": _optimizer_comparison(comp.jobs[("path1", "nct")], comp.cma_job)
        },
        "effort": {f"{p}_{c}": float(np.sum(r.torque_squared)) for (p, c), r in comp.sims.items()},
        "gain_ratios": _gain_ratios(comp),
        "tables": _tables(comp),
        "payload": _payload_summary(comp.payload),
    }
