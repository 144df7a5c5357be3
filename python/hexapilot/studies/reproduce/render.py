"""Render: the files and figures of ``reproduce`` from its computation and summary."""

from __future__ import annotations

import numpy as np

from hexapilot import plots
from hexapilot.genes import gene_names
from hexapilot.io import write_csv, write_json, write_markdown, write_npz
from hexapilot.paper import PATHS, paper_genes
from hexapilot.plots import animate
from hexapilot.studies import runs as _sim
from hexapilot.studies.payload import payload_figures, payload_table
from hexapilot.studies.reproduce.compute import CONTROLLERS, FIG10_MASSES, Computation, axis_gains
from hexapilot.studies.reproduce.report import CONTROLLER_LABEL, table_markdown
from hexapilot.studies.runs import paper_table

__all__ = ["write_files"]


def write_files(run, meta: dict, comp: Computation, summary: dict) -> None:
    """Tables III-IV, time series, work-energy, landscape, gains and every figure.

    Parameters
    ----------
    run : RunFolder
        The run folder being written.
    meta : dict
        The run's metadata, stamped on every file.
    comp : Computation
        What was computed.
    summary : dict
        Its numbers (:func:`~hexapilot.studies.reproduce.compute.summarize`).
    """
    _write_data(run, meta, comp, summary)
    _write_figures(run, meta, comp)


def _write_data(run, meta: dict, comp: Computation, summary: dict) -> None:
    for c in CONTROLLERS:
        label = paper_table(c).split()[1]
        table = summary["tables"][c]
        write_csv(
            run.path(f"table{label}_{c}.csv"), table["header"], table["rows"], meta, fmt="{:.6g}"
        )
        write_markdown(run.path(f"table{label}_{c}.md"), table_markdown(table, c), meta)
    if comp.payload is not None:
        write_markdown(run.path("payload.md"), payload_table(comp.payload) + "\n", meta)
    for (p, c), res in comp.sims.items():
        _sim.write_series(run.path, res, f"series/{p}_{c}", meta)
    _sim.write_series(run.path, comp.twist, "series/twist_ctc", meta)
    t_we, W, dE = comp.work_energy
    write_csv(
        run.path("work_energy.csv"),
        ["t_s", "work_J", "energy_change_J", "difference_J"],
        np.c_[t_we, W, dE, W - dE].tolist(),
        meta,
    )
    land, land_c = comp.land, comp.land_c
    write_npz(
        run.path("cost_landscape.npz"),
        {
            "kp": land.kp,
            "kv": land.kv,
            "cost_paper": land.cost,
            "cost_composite": land_c.cost,
            "base_genes": land.base_genes,
            "axis": np.array(land.axis),
        },
        meta,
    )
    for name, j in comp.named_jobs().items():
        write_json(
            run.path("gains", f"{name}.json"),
            {
                "controller": j["controller"],
                "genes": j["genes"],
                "gene_names": gene_names(j["controller"]),
                "cost": j["cost"],
                "evaluations": j["evaluations"],
            },
            meta,
        )


def _fig10_runs(comp: Computation, unit: str) -> dict:
    label = {**CONTROLLER_LABEL, "robust": "robust NCT"}
    return {
        f"{label[c]}, {unit}{m:g} kg": comp.rob[(m, c)]
        for m in FIG10_MASSES
        for c in ("nct", "ctc", "robust")
    }


def _pilot_notes(comp: Computation) -> list[str]:
    notes = [f"pilot T = {comp.pilot.delay:g} s, t_lag = {comp.pilot.lag:g} s"]
    z = 2
    for c in CONTROLLERS:
        nominal = comp.margins[f"path1_{c}"]["delay_margin_s"][z]
        aware = comp.margins[f"pilot_{c}"]["delay_margin_s"][z]
        notes.append(
            f"{CONTROLLER_LABEL[c]} z-axis delay margin: nominal {nominal * 1e3:.0f} "
            f"ms, pilot-aware {aware * 1e3:.0f} ms"
        )
    return notes


def _write_figures(run, meta: dict, comp: Computation) -> None:
    def fig(f, name):
        plots.save_figure(f, run.path("figures", name), meta)

    if comp.payload is not None:  # fig9_payload, payload_sweep, mass_estimate
        payload_figures(comp.payload, run.path("figures", "fig9_payload.png").parent, meta)
    sims = comp.sims
    for i, p in enumerate(PATHS):
        pair = {"CTC (tuned)": sims[(p, "ctc")], "NCT (tuned)": sims[(p, "nct")]}
        fig(
            plots.plot_pose(pair, f"Fig. {6 + i}: pose against desired pose, {p}"),
            f"fig{6 + i}_{p}_pose.png",
        )
        fig(
            plots.plot_error(
                {"CTC": sims[(p, "ctc")], "NCT": sims[(p, "nct")]}, f"tracking error, {p}"
            ),
            f"error_{p}.png",
        )
    fig(
        plots.plot_error(
            {"NCT": sims[("path1", "nct")], "CTC": sims[("path1", "ctc")]},
            "Fig. 9: position error on path 1 (tuned NCT and CTC)",
        ),
        "fig9_path1_error.png",
    )
    masses = " and ".join(f"{m:g}" for m in FIG10_MASSES)
    fig(
        plots.plot_response(
            _fig10_runs(comp, "plant "),
            f"Fig. 10: path 1, plant platform {masses} kg, model 1.5 kg",
        ),
        "fig10_mass_robustness.png",
    )
    fig(
        plots.plot_error(
            _fig10_runs(comp, ""),
            f"Fig. 10 (errors): path 1, plant platform {masses} kg, model 1.5 kg",
        ),
        "fig10_mass_robustness_error.png",
    )
    fig(
        plots.plot_response(
            {"CTC": comp.steps["ctc"], "NCT": comp.steps["nct"]},
            "Fig. 11: step of 0.05 m in z (path-1 gains)",
        ),
        "fig11_step.png",
    )
    fig(
        plots.plot_response(
            {f"{k} {CONTROLLER_LABEL[c]}": r for (k, c), r in comp.with_pilot.items()},
            "Fig. 12: path 1 with the pilot in the loop",
            notes=_pilot_notes(comp),
        ),
        "fig12_pilot.png",
    )
    t_we, W, dE = comp.work_energy
    fig(
        plots.plot_work_energy(
            t_we, W, dE, "Fig. 3: work against total energy, twist (CTC, path-1 gains)"
        ),
        "fig3_work_energy.png",
    )
    animate.write_animation(
        comp.twist_sc.make_plant(),
        comp.twist,
        run.path("figures"),
        trajectory_name="twist",
        n_snapshots=9,
        gif_frames=comp.st.gif_frames,
        fps=12,
        meta=meta,
        title="Fig. 4: twist about z",
        prefix="fig4_twist_",
    )
    _write_landscapes(fig, comp)
    for name, j in comp.named_jobs().items():
        curve = name == "path1_nct_cmaes" or name.startswith(PATHS)
        if curve and len(j["logbook"]) >= 2:  # a curve needs at least two generations
            fig(plots.plot_logbook(j["logbook"], f"convergence, {name}"), f"convergence_{name}.png")


def _write_landscapes(fig, comp: Computation) -> None:
    best = axis_gains(comp.jobs[("path1", "ctc")]["genes"])
    marks = {f"paper ({paper_table('ctc')})": axis_gains(paper_genes("ctc", "path1"))}
    for land, cost, name in (
        (comp.land, "Eq. 39 cost", "paper"),
        (comp.land_c, "composite cost", "composite"),
    ):
        fig(
            plots.plot_cost_landscape(
                land.kp,
                land.kv,
                land.cost,
                best=best,
                marks=marks,
                title=f"{cost} over (k_p3, k_v3), z axis, path 1, CTC",
            ),
            f"cost_landscape_{name}.png",
        )
