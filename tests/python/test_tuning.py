"""Tests of hexapilot.tuning: GA operators, reproducibility, checkpoints, backends, costs.

Most tests use a synthetic cost with the evaluate signature (genes (N, G) -> costs (N,)), so
they test the optimiser and not the simulator; the ones marked ``real`` run small closed
loops through hexapilot.simulate_batch (t_span 0.5 s or less).
"""

from __future__ import annotations

import json
import math
import random
import zipfile

import numpy as np
import pytest
from deap import tools

import hexapilot as hp
from hexapilot import tuning as tn
from hexapilot.io import jsonable

# A synthetic cost: log-distance of the gains to (kv, kp) = (60, 900), plus the NCT genes'
# distance to (0.9, 1.2, 0.03, 0.3); a run "fails" (inf) when kp1 > 9000.
TARGET = np.log(np.tile([60.0, 900.0], 6))


def synthetic(genes):
    genes = np.asarray(genes, dtype=float)
    cost = ((np.log(genes[:, :12]) - TARGET) ** 2).sum(axis=1)
    if genes.shape[1] == 16:
        cost += (genes[:, 12] - 0.9) ** 2 + (genes[:, 13] - 1.2) ** 2
        cost += (np.log(genes[:, 14] / 0.03)) ** 2 + (np.log(genes[:, 15] / 0.3)) ** 2
    cost[genes[:, 1] > 9000.0] = np.inf
    return cost


class Interrupting:
    """The synthetic cost, raising KeyboardInterrupt on call number ``at`` (1-based)."""

    def __init__(self, at):
        self.at, self.calls = at, 0

    def __call__(self, genes):
        self.calls += 1
        if self.calls == self.at:
            raise KeyboardInterrupt
        return synthetic(genes)


def comparable(result):
    """Everything deterministic about a result (not the wall time)."""
    records = [dict(r) for r in result.logbook]
    return {
        "best_genes": result.best_genes.tolist(),
        "best_cost": result.best_cost,
        "evaluations": result.evaluations,
        "population": result.population.tolist(),
        "costs": result.population_costs.tolist(),
        "hof": [(g.tolist(), c) for g, c in result.hall_of_fame],
        "logbook": json.dumps(jsonable(records), sort_keys=True),
    }


# ---------------------------------------------------------------------------- genes, bounds


def test_gene_names_follow_mechanism_md_and_the_core():
    names = tn.gene_names("nct")
    assert names[:4] == ("kv1", "kp1", "kv2", "kp2")
    assert names[12:] == ("alpha1", "alpha2", "delta1", "delta2")
    assert tn.gene_names("ctc") == names[:12]
    for c in ("ctc", "nct"):
        assert tuple(hp.gene_names(c)) == tn.gene_names(c)


def test_default_bounds_are_at_the_paper_scale():
    b = tn.gene_bounds("nct")
    d = b.to_dict()
    assert d["kv3"] == [10.0, 250.0] and d["kp6"] == [50.0, 10000.0]
    assert d["alpha1"] == [0.5, 1.0] and d["alpha2"] == [1.0, 1.5]
    assert d["delta1"][0] > 0 and d["delta2"][0] > 0
    # Tables III and IV (path 1) lie inside
    table3 = [
        60.55,
        916.57,
        74.33,
        1381.22,
        93.49,
        2185.08,
        38.34,
        367.44,
        56.77,
        805.65,
        65.62,
        1076.48,
    ]
    assert tn.gene_bounds("ctc").contains(table3).all()


def test_pilot_bounds_admit_small_gains():
    b = tn.gene_bounds("ctc", pilot_aware=True).to_dict()
    assert b["kp1"][0] <= 0.1 and b["kp1"][1] >= 5.0
    assert b["kv1"][0] <= 0.5
    # ... and gains that the default pilot tolerates are inside (kv = 1, kp = 0.5)
    assert tn.gene_bounds("ctc", pilot_aware=True).contains([1.0, 0.5] * 6).all()


def test_bounds_are_overridable_by_gene_and_group():
    b = tn.gene_bounds("nct", {"kp": (10, 20), "kp3": (1, 2), "alpha1": (0.6, 0.7)})
    d = b.to_dict()
    assert d["kp1"] == [10.0, 20.0] and d["kp3"] == [1.0, 2.0] and d["alpha1"] == [0.6, 0.7]
    arr = np.column_stack([b.lower, b.upper])
    assert tn.gene_bounds("nct", arr).to_dict() == d


@pytest.mark.parametrize(
    "overrides, gene",
    [
        ({"alpha1": (0.4, 1.0)}, "alpha1"),
        ({"alpha1": (0.5, 1.1)}, "alpha1"),
        ({"alpha2": (0.9, 1.5)}, "alpha2"),
        ({"alpha2": (1.0, 1.6)}, "alpha2"),
        ({"kp3": (0.0, 10.0)}, "kp3"),
        ({"kv": (-1.0, 10.0)}, "kv1"),
        ({"delta2": (0.0, 1.0)}, "delta2"),
        ({"delta1": (0.5, 0.1)}, "delta1"),
        ({"kv4": (30.0, 20.0)}, "kv4"),
        ({"kv5": (1.0, math.inf)}, "kv5"),
        ({"kq1": (1.0, 2.0)}, "kq1"),
    ],
)
def test_bad_bounds_are_rejected_naming_the_gene(overrides, gene):
    with pytest.raises(ValueError, match=gene):
        tn.gene_bounds("nct", overrides)


def test_unknown_controller_is_rejected():
    with pytest.raises(ValueError, match="controller"):
        tn.gene_bounds("pid")


# ---------------------------------------------------------------------------- GA operators


def random_population(bounds, n, rng):
    pop = [tn.random_individual(bounds, rng) for _ in range(n)]
    for ind in pop:
        ind.fitness.values = (rng.random(),)
    return pop


def test_operators_respect_bounds():
    rng = random.Random(0)
    bounds = tn.gene_bounds("nct", {"kp": (50, 50.0000001), "alpha1": (1.0, 1.0)})
    pop = random_population(bounds, 40, rng)
    assert bounds.contains(np.array(pop)).all()
    for _ in range(50):
        pop = tn.vary(pop, bounds, 1.0, 0.5, rng)
        assert bounds.contains(np.array(pop)).all()
        for ind in pop:
            ind.fitness.values = (rng.random(),)
    a, b = tn.Individual(bounds.lower), tn.Individual(bounds.upper)
    x, y = tn.crossover_arithmetic(a.clone(), b.clone(), rng, bounds)
    assert np.all((np.array(x) >= bounds.lower) & (np.array(x) <= bounds.upper))
    assert np.all((np.array(y) >= bounds.lower) & (np.array(y) <= bounds.upper))


def test_crossover_is_deaps_cxblend_with_alpha_zero():
    mine, theirs = random.Random(5), random.Random(5)
    a = tn.Individual(np.linspace(1, 16, 16))
    b = tn.Individual(np.linspace(30, 2, 16))
    x1, x2 = tn.crossover_arithmetic(a.clone(), b.clone(), mine)
    state = random.getstate()
    try:
        random.setstate(theirs.getstate())
        y1, y2 = tools.cxBlend(list(a), list(b), alpha=0.0)
    finally:
        random.setstate(state)
    assert list(x1) == list(y1) and list(x2) == list(y2)
    # each child gene is a convex combination of the parents' genes
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    assert np.all((np.array(x1) >= lo) & (np.array(x1) <= hi))


def test_tournament_is_deaps_seltournament():
    rng = random.Random(9)
    bounds = tn.gene_bounds("ctc")
    pop = random_population(bounds, 20, rng)
    mine, theirs = random.Random(11), random.Random(11)
    chosen = tn.select_tournament(pop, 20, 3, mine)
    state = random.getstate()
    try:
        random.setstate(theirs.getstate())
        expected = tools.selTournament(pop, 20, 3)
    finally:
        random.setstate(state)
    assert [id(c) for c in chosen] == [id(e) for e in expected]


def test_crossover_and_mutation_rates():
    rng = random.Random(1)
    bounds = tn.gene_bounds("nct")
    n = 4000
    pop = random_population(bounds, n, rng)
    # crossover alone: a pair mates with probability 0.75 (both children invalidated)
    kids = tn.vary(pop, bounds, 0.75, 0.0, rng)
    mated = sum(not kids[i].fitness.valid for i in range(0, n, 2)) / (n // 2)
    assert all(kids[i].fitness.valid == kids[i + 1].fitness.valid for i in range(0, n, 2))
    assert abs(mated - 0.75) < 4 * math.sqrt(0.75 * 0.25 / (n // 2))
    # mutation alone: every gene redrawn with probability 0.02
    redrawn = 0
    for ind in pop:
        before = list(ind)
        tn.mutate_uniform(ind, bounds, 0.02, rng)
        redrawn += sum(a != b for a, b in zip(before, ind))
    p = redrawn / (n * bounds.size)
    assert abs(p - 0.02) < 4 * math.sqrt(0.02 * 0.98 / (n * bounds.size))
    # without either, children are unchanged clones that keep their fitness
    kids = tn.vary(pop, bounds, 0.0, 0.0, rng)
    assert all(k.fitness.valid for k in kids) and [list(k) for k in kids] == [list(p) for p in pop]


# ---------------------------------------------------------------------------- the GA


def test_seeded_run_is_reproducible_and_seed_matters():
    kwargs = {"population": 20, "generations": 6, "progress": False}
    a = tn.tune(synthetic, "nct", seed=4, **kwargs)
    random.seed(123)  # global state must not matter
    np.random.seed(123)
    b = tn.tune(synthetic, "nct", seed=4, **kwargs)
    c = tn.tune(synthetic, "nct", seed=5, **kwargs)
    assert comparable(a) == comparable(b)
    assert a.best_cost != c.best_cost


def test_ga_improves_on_its_initial_population():
    r = tn.tune(synthetic, "nct", population=30, generations=15, seed=2, progress=False)
    gen0 = r.logbook[0]
    assert r.best_cost < 0.7 * gen0["min"]
    assert r.logbook[-1]["mean"] < gen0["mean"]
    assert r.best_cost == min(rec["best"] for rec in r.logbook)


def test_only_invalid_individuals_are_evaluated():
    sizes = []

    def counting(genes):
        sizes.append(len(genes))
        return synthetic(genes)

    r = tn.tune(counting, "nct", population=50, generations=10, seed=1, progress=False)
    assert len(sizes) == 11 and sizes[0] == 50  # one batch call per generation
    assert all(s < 50 for s in sizes[1:])  # unchanged clones are not re-evaluated
    assert r.evaluations == sum(sizes) == r.logbook[-1]["evaluations"]


def test_logbook_has_statistics_and_failures():
    r = tn.tune(synthetic, "ctc", population=40, generations=2, seed=3, progress=False)
    rec = r.logbook[0]
    assert set(tn.LOGBOOK_HEADER) <= set(rec)
    costs0 = synthetic(np.array(r.population))  # final population, consistent
    assert np.allclose(costs0, r.population_costs)
    assert rec["n_failed"] > 0  # kp1 > 9000 happens in a uniform sample of [50, 10000]
    assert math.isfinite(rec["max"])  # statistics over the finite costs only


@pytest.mark.parametrize("interrupt_at", [1, 2, 5])
def test_resume_equals_uninterrupted(tmp_path, interrupt_at):
    kwargs = {"population": 16, "generations": 6, "seed": 7, "progress": False}
    full = tn.tune(synthetic, "nct", **kwargs)
    run = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt) as info:
        tn.tune(Interrupting(interrupt_at), "nct", run_dir=run, **kwargs)
    assert isinstance(info.value, tn.TuningInterrupted)
    assert info.value.generation == interrupt_at - 2  # -1: initial population saved only
    # the checkpoint is valid JSON, not a pickle
    raw = (run / tn.CHECKPOINT_NAME).read_bytes()
    assert not raw.startswith(b"\x80")
    ckpt = json.loads(raw)
    assert ckpt["generation"] == interrupt_at - 2
    assert not zipfile.is_zipfile(run / tn.CHECKPOINT_NAME)
    resumed = tn.tune(synthetic, "nct", run_dir=run, resume=True, **kwargs)
    assert comparable(resumed) == comparable(full)
    best = json.loads((run / "best.json").read_text())
    assert best["cost"] == full.best_cost and best["controller"] == "nct" and best["seed"] == 7
    assert list(best["genes"]) == list(tn.gene_names("nct"))
    assert (run / "logbook.csv").read_text().splitlines()[0].split(",") == list(tn.LOGBOOK_HEADER)


def test_resume_can_extend_a_finished_run(tmp_path):
    kwargs = {"population": 12, "seed": 3, "progress": False}
    full = tn.tune(synthetic, "ctc", generations=5, **kwargs)
    tn.tune(synthetic, "ctc", generations=2, run_dir=tmp_path, **kwargs)
    extended = tn.tune(synthetic, "ctc", generations=5, run_dir=tmp_path, resume=True, **kwargs)
    assert comparable(extended) == comparable(full)


@pytest.mark.parametrize(
    "change, field",
    [
        ({"population": 13}, "settings.population"),
        ({"seed": 4}, "seed"),
        ({"mutation_rate": 0.05}, "settings.mutation_rate"),
        ({"bounds": {"kp": (60, 9000)}}, "bounds.kp1"),
        ({"description": {"scenario": "path2"}}, "problem"),
    ],
)
def test_resume_refuses_different_settings(tmp_path, change, field):
    kwargs = {
        "population": 12,
        "generations": 2,
        "seed": 3,
        "progress": False,
        "description": {"scenario": "path1"},
    }
    tn.tune(synthetic, "ctc", run_dir=tmp_path, **kwargs)
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        tn.tune(synthetic, "ctc", run_dir=tmp_path, resume=True, **{**kwargs, **change})


def test_run_dir_is_not_overwritten_silently(tmp_path):
    kwargs = {"population": 8, "generations": 1, "seed": 3, "progress": False}
    tn.tune(synthetic, "ctc", run_dir=tmp_path, **kwargs)
    with pytest.raises(FileExistsError):
        tn.tune(synthetic, "ctc", run_dir=tmp_path, **kwargs)
    tn.tune(synthetic, "ctc", run_dir=tmp_path, overwrite=True, **kwargs)
    with pytest.raises(FileNotFoundError):
        tn.tune(synthetic, "ctc", run_dir=tmp_path / "empty", resume=True, **kwargs)


def test_progress_bar_shows_best_and_rate(capsys):
    tn.tune(synthetic, "ctc", population=8, generations=2, seed=1, progress=True)
    err = capsys.readouterr().err
    assert "best=" in err and "evals_s=" in err


# ---------------------------------------------------------------------------- CMA-ES, tables


def test_cmaes_improves_is_reproducible_and_stays_in_bounds():
    kwargs = {"evaluations": 400, "seed": 3, "progress": False}
    a = tn.tune_cmaes(synthetic, "nct", **kwargs)
    np.random.seed(0)
    b = tn.tune_cmaes(synthetic, "nct", **kwargs)
    assert a.best_cost == b.best_cost and np.array_equal(a.best_genes, b.best_genes)
    assert a.best_cost < 0.2 * a.logbook[0]["min"]
    assert tn.gene_bounds("nct").contains(a.best_genes).all()
    assert 400 <= a.evaluations < 400 + 20


def test_comparison_table_reads_best_against_evaluations():
    ga = tn.tune(synthetic, "ctc", population=20, generations=10, seed=1, progress=False)
    es = tn.tune_cmaes(synthetic, "ctc", evaluations=200, seed=1, progress=False)
    rows = tn.comparison_table({"GA": ga, "CMA-ES": es}, evaluations=[20, 100, 200])
    assert [r["evaluations"] for r in rows] == [20, 100, 200]
    assert rows[0]["GA"] == ga.logbook[0]["best"]
    assert rows[-1]["CMA-ES"] == es.best_cost or rows[-1]["CMA-ES"] >= es.best_cost
    assert all(rows[i]["GA"] >= rows[i + 1]["GA"] for i in range(2))
    text = tn.format_comparison(rows)
    assert text.startswith("| evaluations | GA | CMA-ES |")


# ---------------------------------------------------------------------------- landscape, pilot


def test_cost_landscape_grid():
    base = np.tile([60.0, 900.0], 6)
    land = tn.cost_landscape(synthetic, base, axis=2, n=7)
    assert land.cost.shape == (7, 7) and land.kp[0] == 50.0 and land.kv[-1] == 250.0
    kp, _, c = land.minimum()
    assert c == land.cost.min() and 200 < kp < 4000
    assert 0 < land.near_minimum(0.5) < 1


def test_linearized_gains_of_nct():
    genes = list(np.tile([2.0, 3.0], 6)) + [0.5, 1.5, 0.04, 0.25]
    kp, kv = hp.linearized_gains(genes, "nct")
    assert np.allclose(kp, 3.0 * 0.04**-0.5) and np.allclose(kv, 2.0 * 0.25**0.5)


# ---------------------------------------------------------------------------- real closed loops


def small_problem(**kw):
    kw.setdefault("t_span", 0.3)
    return tn.TuningProblem(**kw)


def test_problem_evaluates_in_one_batch_and_inf_for_failures():
    prob = small_problem(controller="ctc")
    genes = np.array([np.tile([60.0, 900.0], 6), np.tile([1e-3, 1e-3], 6)])
    costs = prob.evaluate(genes)
    assert costs.shape == (2,) and math.isfinite(costs[0])
    with pytest.raises(ValueError, match="genes"):
        prob.evaluate(genes[:, :10])


def test_real_ga_improves_and_ignores_thread_count():
    runs = [
        tn.tune(
            small_problem(controller="nct", t_span=0.5, threads=threads),
            population=12,
            generations=3,
            seed=1,
            progress=False,
        )
        for threads in (1, 2)
    ]
    assert comparable(runs[0]) == comparable(runs[1])
    r = runs[0]
    assert r.best_cost < r.logbook[0]["mean"]
    assert r.best_cost <= r.logbook[0]["min"]
    assert r.config["problem"]["trajectory"] == {"name": "path1"}


def test_spec_round_trip_gives_the_same_costs():
    prob = small_problem(controller="ctc", plants=tn.mass_variants((1.5, 5.0)), aggregate="mean")
    again = tn.TuningProblem.from_spec(json.loads(json.dumps(prob.to_spec())))
    genes = np.array([np.tile([60.0, 900.0], 6), np.tile([30.0, 300.0], 6)])
    assert np.array_equal(prob.evaluate(genes), again.evaluate(genes))
    assert again.describe() == prob.describe()


def test_dask_path_equals_local_path():
    distributed = pytest.importorskip("dask.distributed")
    prob = small_problem(controller="nct", threads=1)
    rng = np.random.default_rng(0)
    b = prob.bounds
    genes = b.lower + rng.random((7, b.size)) * (b.upper - b.lower)
    local = prob.evaluate(genes)
    cluster = distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    )
    with cluster, distributed.Client(cluster) as client:
        remote = tn.DaskEvaluator(prob, client, chunks=3)(genes)
        r_local = tn.tune(prob, population=6, generations=1, seed=2, progress=False)
        r_dask = tn.tune(
            prob, population=6, generations=1, seed=2, progress=False, scheduler=client
        )
    assert np.array_equal(local, remote)
    assert comparable(r_local) == comparable(r_dask)


def test_robust_cost_is_worst_or_mean_over_plants():
    plants = tn.mass_variants((1.5, 1.8, 5.0))
    genes = np.array([np.tile([60.0, 900.0], 6), np.tile([20.0, 100.0], 6)])
    each = np.array(
        [
            small_problem(controller="ctc", plant=p, model=hp.Platform()).evaluate(genes)
            for p in plants
        ]
    )
    # cost="paper": robust tuning's default is the composite cost (tuning.default_cost)
    worst = small_problem(controller="ctc", plants=plants, cost="paper").evaluate(genes)
    mean = small_problem(controller="ctc", plants=plants, aggregate="mean", cost="paper").evaluate(
        genes
    )
    assert np.allclose(worst, each.max(axis=0)) and np.allclose(mean, each.mean(axis=0))


def test_composite_cost_adds_error_and_effort():
    genes = np.array([np.tile([60.0, 900.0], 6)])
    paper = small_problem(controller="ctc").evaluate(genes)
    comp = small_problem(controller="ctc", cost="composite").evaluate(genes)
    plant = hp.Platform()
    m = hp.simulate_batch_metrics(plant, plant, "ctc", hp.trajectory("path1"), genes, t_span=0.3)
    expected = (
        m["cost"]
        + tn.DEFAULT_POSITION_WEIGHT * m["rms_error"] @ hp.cost_weights(plant)
        + tn.DEFAULT_EFFORT_WEIGHT * m["torque_squared"].sum(axis=1)
    )
    assert np.allclose(comp, expected) and comp[0] > paper[0]


def test_pilot_aware_tuning_reports_delay_margin(tmp_path):
    prob = small_problem(controller="ctc", pilot=hp.Pilot(delay=0.2, lag=0.1))
    assert prob.bounds.to_dict()["kp1"] == list(tn.PILOT_BOUNDS["kp"])
    r = tn.tune(prob, population=8, generations=1, seed=1, progress=False, run_dir=tmp_path)
    dm = r.extra["delay_margin"]
    assert len(dm["delay_margin_s"]) == 6 and dm["delay"] == 0.2
    assert json.loads((tmp_path / "best.json").read_text())["extra"]["delay_margin"] == dm


def test_interrupt_without_run_dir_saves_nothing():
    with pytest.raises(tn.TuningInterrupted) as info:
        tn.tune(Interrupting(2), "ctc", population=8, generations=3, progress=False)
    assert info.value.run_dir is None and info.value.generation is None


def test_pilot_problem_rejects_unstable_gains_without_simulating():
    prob = small_problem(controller="ctc", pilot={"delay": 0.2, "lag": 0.1})
    assert prob.min_delay_margin == 0.0 and prob.error_bound == tn.PILOT_ERROR_BOUND
    table3 = np.array(
        [
            60.55,
            916.57,
            74.33,
            1381.22,
            93.49,
            2185.08,
            38.34,
            367.44,
            56.77,
            805.65,
            65.62,
            1076.48,
        ]
    )
    stable = np.tile([2.0, 1.0], 6)  # tolerates 0.56 s of total delay
    assert list(prob.admissible(np.array([table3, stable]))) == [False, True]
    costs = prob.evaluate(np.array([table3, stable]))
    assert costs[0] == np.inf and math.isfinite(costs[1])


def test_start_on_the_trajectory_removes_the_initial_error():
    genes = np.array([np.tile([60.0, 900.0], 6)])
    rest = small_problem(controller="ctc").evaluate(genes)
    on = small_problem(controller="ctc", start="trajectory").evaluate(genes)
    assert on[0] < 0.1 * rest[0]
    with pytest.raises(ValueError, match="start"):
        small_problem(start="moving")


def test_resume_refuses_fewer_generations_than_done(tmp_path):
    kwargs = {"population": 8, "seed": 3, "progress": False}
    tn.tune(synthetic, "ctc", generations=3, run_dir=tmp_path, **kwargs)
    with pytest.raises(ValueError, match="generations"):
        tn.tune(synthetic, "ctc", generations=2, run_dir=tmp_path, resume=True, **kwargs)


def test_problem_lanes_reach_the_batch_and_agree_with_the_scalar_loop():
    # lanes=0 is the scalar loop of simulate (bit-identical to single runs); the default lanes
    # give the same costs to round-off, and the setting is part of the problem's spec.
    p = hp.Platform()
    rng = np.random.default_rng(5)
    genes = np.column_stack([rng.uniform(20, 80, 6), rng.uniform(300, 1500, 6)]).ravel()
    genes = np.tile(genes, (3, 1)) * rng.uniform(0.8, 1.2, (3, 12))
    scalar = tn.TuningProblem(controller="ctc", trajectory="path1", t_span=0.5, lanes=0)
    lanes = tn.TuningProblem(controller="ctc", trajectory="path1", t_span=0.5)
    c0, c1 = scalar.evaluate(genes), lanes.evaluate(genes)
    singles = [
        hp.simulate(p, hp.CTC.from_genes(p, g), hp.trajectory("path1"), t_span=0.5).cost
        for g in genes
    ]
    np.testing.assert_array_equal(c0, singles)
    np.testing.assert_allclose(c1, c0, rtol=1e-12, atol=0)
    assert scalar.to_spec()["lanes"] == 0 and lanes.to_spec()["lanes"] == -1
