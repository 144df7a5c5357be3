"""Tuning the augmented controllers: their genes, bounds and costs.

The costs of the batch (through TuningProblem) are checked against single runs of
``hp.simulate`` with the controller built from the same genes (an independent path: the
Python classes of hexapilot.adaptive set the augmentation field by field)."""

from __future__ import annotations

import numpy as np
import pytest

import hexapilot as hp
from hexapilot import _core
from hexapilot import tuning as tn
from hexapilot.controllers import controller_from_genes
from hexapilot.genes import AUGMENTED, default_bounds, gene_bounds, gene_names
from hexapilot.paper import paper_genes
from hexapilot.scenario import ScenarioError, scenario_from_dict
from hexapilot.studies.tune import make_problem
from hexapilot.tuning.controller import mass_variants


def _single_cost(plant, model, controller, genes, t_span):
    ctrl = controller_from_genes(controller, model, genes)
    return hp.simulate(plant, ctrl, hp.trajectory("path1"), t_span=t_span).cost


@pytest.mark.parametrize("controller", AUGMENTED)
def test_augmentation_bounds_are_the_cores(controller):
    b = gene_bounds(controller)
    n = len(_core.adaptation_gene_bounds(controller))
    assert b.names == gene_names(controller)
    np.testing.assert_array_equal(
        np.column_stack([b.lower[-n:], b.upper[-n:]]), _core.adaptation_gene_bounds(controller)
    )


def test_adaptive_box_admits_the_law_on_most_draws():
    # The adaptive law needs kv^2 >= 4 kp per axis; its box must make that common.
    kv, kp = default_bounds("adaptive_ctc")["kv"], default_bounds("adaptive_ctc")["kp"]
    rng = np.random.default_rng(0)
    draws_kv = rng.uniform(*kv, (20000, 6))
    draws_kp = rng.uniform(*kp, (20000, 6))
    assert np.mean(np.all(draws_kv**2 >= 4 * draws_kp, axis=1)) > 0.3


def test_small_ga_on_adaptive_ctc_costs_equal_single_runs():
    model = hp.Platform()
    (plant,) = mass_variants([3.0])
    problem = tn.TuningProblem(
        controller="adaptive_ctc", plant=plant, model=model, t_span=0.5, threads=2
    )
    res = tn.tune(problem, population=8, generations=2, seed=3, progress=False)
    assert np.isfinite(res.best_cost)
    assert problem.bounds.contains(res.best_genes).all()
    single = _single_cost(plant, model, "adaptive_ctc", res.best_genes, 0.5)
    assert res.best_cost == pytest.approx(single, rel=1e-10)
    # and random admissible rows, with the adaptation rates far from the defaults
    rng = np.random.default_rng(4)
    g = rng.uniform(problem.bounds.lower, problem.bounds.upper, (12, problem.n_genes))
    costs = problem.evaluate(g)
    ok = np.isfinite(costs)
    assert ok.sum() >= 2
    for row, c in zip(g[ok][:3], costs[ok][:3]):
        assert c == pytest.approx(_single_cost(plant, model, "adaptive_ctc", row, 0.5), rel=1e-10)


@pytest.mark.parametrize("controller", ["neuro_fuzzy", "integral_ctc", "integral_nct"])
def test_batch_costs_of_the_other_augmented_controllers_equal_single_runs(controller):
    model = hp.Platform()
    (plant,) = mass_variants([2.5])
    problem = tn.TuningProblem(controller=controller, plant=plant, model=model, t_span=0.4)
    g = np.array(paper_genes("nct" if controller == "integral_nct" else "ctc", "path1"))
    aug = {"neuro_fuzzy": [500.0] * 6, "integral_ctc": [3000.0] * 6, "integral_nct": [500.0] * 6}
    genes = np.concatenate([g, aug[controller]])[None, :]
    cost = problem.evaluate(genes)[0]
    assert np.isfinite(cost)
    assert cost == pytest.approx(_single_cost(plant, model, controller, genes[0], 0.4), rel=1e-10)


def test_rows_the_controller_rejects_cost_inf_without_raising():
    # kv^2 < 4 kp on one axis (the adaptive law's real Lambda); ki >= kv kp (Hurwitz).
    model = hp.Platform()
    ctc = np.array(paper_genes("ctc", "path1"))
    bad = ctc.copy()
    bad[1] = bad[0] ** 2  # kp1 = kv1^2 > kv1^2 / 4
    with pytest.raises(ValueError, match="kv1"):
        controller_from_genes("adaptive_ctc", model, np.concatenate([bad, [20, 0.5, 0.05]]))
    p = tn.TuningProblem(controller="adaptive_ctc", t_span=0.2)
    costs = p.evaluate(np.array([np.concatenate([g, [20, 0.5, 0.05]]) for g in (ctc, bad)]))
    assert np.isfinite(costs[0]) and costs[1] == np.inf
    pi = tn.TuningProblem(controller="integral_ctc", t_span=0.2)
    ki = np.full(6, 100.0)
    ki_bad = ki.copy()
    ki_bad[2] = 1.01 * ctc[4] * ctc[5]  # ki3 above kv3 kp3
    costs = pi.evaluate(np.array([np.concatenate([ctc, k]) for k in (ki, ki_bad)]))
    assert np.isfinite(costs[0]) and costs[1] == np.inf


def test_cmaes_tunes_adaptive_ctc_within_its_bounds():
    problem = tn.TuningProblem(controller="adaptive_ctc", t_span=0.3)
    res = tn.tune_cmaes(problem, evaluations=24, population=8, seed=2, progress=False)
    assert np.isfinite(res.best_cost)
    assert problem.bounds.contains(res.best_genes).all()


def _scenario(tuning=None, controller="adaptive_ctc"):
    d = {"name": "t", "trajectory": "path1", "controller": {"type": controller}}
    if tuning is not None:
        d["tuning"] = tuning
    return scenario_from_dict(d)


def test_scenario_tunes_an_augmented_controller_with_its_own_box():
    sc = _scenario({"bounds": {"rate_mass": [1.0, 50.0]}})
    p = make_problem(sc, "adaptive_ctc")
    b = p.bounds.to_dict()
    assert b["rate_mass"] == [1.0, 50.0]
    assert b["kv3"] == list(default_bounds("adaptive_ctc")["kv"])  # the controller's box
    assert b["rate_inertia"] == list(default_bounds("adaptive_ctc")["rate_inertia"])
    # a user's kv bounds win over the controller's box
    p = make_problem(_scenario({"bounds": {"kv": [80.0, 200.0]}}), "adaptive_ctc")
    assert p.bounds.to_dict()["kv1"] == [80.0, 200.0]
    # the same scenario tunes CTC with the generic defaults
    assert make_problem(sc, "ctc").bounds.to_dict()["kv1"] == list(default_bounds("ctc")["kv"])


@pytest.mark.parametrize(
    "bounds, field",
    [
        ({"rate_mass": [-1.0, 5.0]}, "tuning.bounds.rate_mass"),
        ({"gamma": [10.0, 1.0]}, "tuning.bounds.gamma"),
        ({"rates": [1.0, 2.0]}, "tuning.bounds"),
    ],
)
def test_scenario_rejects_bad_augmentation_bounds_naming_the_field(bounds, field):
    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
        _scenario({"bounds": bounds})


def test_scenario_runs_an_augmented_controller_from_its_genes():
    g = list(paper_genes("ctc", "path1")) + [20.0, 0.5, 0.05]
    d = {
        "name": "t",
        "trajectory": "path1",
        "controller": {"type": "adaptive_ctc", "genes": g},
    }
    sc = scenario_from_dict(d)
    ctrl = sc.make_controller()
    assert isinstance(ctrl, hp.AdaptiveCTC)
    np.testing.assert_allclose(ctrl.genes, g)
    with pytest.raises(ScenarioError, match=r"controller\.genes"):
        scenario_from_dict(dict(d, controller={"type": "adaptive_ctc", "genes": g[:12]}))


def test_robust_tuning_defaults_to_a_cost_that_sees_the_sag():
    # Robust tuning (several plants) defaults to the composite cost; one plant keeps Eq. 39.
    plants = mass_variants([1.5, 5.0])
    robust = tn.TuningProblem(controller="nct", plants=plants)
    assert robust.cost == "composite"
    assert tn.TuningProblem(controller="nct").cost == "paper"
    assert _scenario({"robust_masses": [1.5, 5.0]}, "nct").tuning.cost == "composite"
    assert _scenario({}, "nct").tuning.cost == "paper"
    assert _scenario({"robust_masses": [1.5], "cost": "paper"}, "nct").tuning.cost == "paper"
    # robust masses added later (the CLI's --robust-masses) or by make_problem's argument
    one = _scenario({}, "nct")
    later = one.with_overrides({"tuning": {"robust_masses": [1.5, 5.0]}})
    assert later.tuning.cost == "composite"
    assert make_problem(one, "nct", robust_masses=[1.5, 5.0]).cost == "composite"
    assert make_problem(one, "nct").cost == "paper"
    named = _scenario({"cost": "paper"}, "nct")
    assert make_problem(named, "nct", robust_masses=[1.5, 5.0]).cost == "paper"
    genes = np.array(paper_genes("nct", "path1"))[None, :]
    nominal = hp.Platform()
    # the 5 kg plant sags (a steady z offset of several mm on the 1.5 kg model) ...
    res = hp.simulate(plants[1], hp.NCT.from_genes(nominal, genes[0]), hp.trajectory("path1"))
    assert np.abs(res.e[res.t >= 3.0, 2]).min() > 3e-3
    # ... and costs more than the nominal plant, also without the effort term (which grows
    # with the platform's weight whatever the gains): the position error sees the sag.
    for effort_weight in (robust.effort_weight, 0.0):
        costs = [
            tn.TuningProblem(
                controller="nct",
                plant=p,
                model=nominal,
                cost=robust.cost,
                effort_weight=effort_weight,
            ).evaluate(genes)[0]
            for p in plants
        ]
        assert costs[1] > 1.5 * costs[0]


def test_adaptive_ctc_learns_a_five_kilogram_payload_on_path1():
    # The adaptive CTC's claim (docs/adaptive.md) through Python: Table III path-1 gains, 1.5 kg model, 5 kg plant:
    # late error (last quarter) below 1 mm and the mass estimate within 5 % at the end; CTC on
    # the same plant sags by more than 5 mm.
    from hexapilot.studies.payload import payload_plant

    model = hp.Platform()
    plant = payload_plant(model, 5.0)
    g = np.array(paper_genes("ctc", "path1"))
    res = hp.simulate(plant, hp.AdaptiveCTC(model, g[0::2], g[1::2]), hp.trajectory("path1"))
    late = res.t >= 3.0
    assert res.ok
    assert np.linalg.norm(res.e[late, :3], axis=1).max() < 1e-3
    assert abs(hp.adaptive.mass_estimate(res)[-1] - 5.0) < 0.05 * 5.0
    ctc = hp.simulate(plant, hp.CTC(model, g[0::2], g[1::2]), hp.trajectory("path1"))
    assert np.linalg.norm(ctc.e[late, :3], axis=1).max() > 5e-3


def test_scenario_gene_bounds_are_the_tunings():
    sc = _scenario({"bounds": {"rate_mass": [1.0, 50.0]}})
    for c in ("adaptive_ctc", "nct", "ctc"):
        b = make_problem(sc, c).bounds
        np.testing.assert_array_equal(sc.gene_bounds(c), np.column_stack([b.lower, b.upper]))
