"""Tuning the cueing: CueingProblem against cue(), failures, bounds, resume, the
cueing scenarios and the report's verdicts. Short synthetic manoeuvres, small populations."""

import json
import math
import pickle

import numpy as np
import pytest

from hexapilot import cueing as cu
from hexapilot import scenario, tuning
from hexapilot.cli import main
from hexapilot.genes import cueing_bounds
from hexapilot.scenario import ScenarioError
from hexapilot.studies.cueing_tune import (
    compare_cueing,
    motion_file_name,
    render_cueing_report,
    verdict,
)
from hexapilot.tuning.cueing import CueingProblem

DT = 2e-3
GENES = ["hp_frequency_x", "hp_break_x", "force_scale_x", "tilt_frequency", "rot_frequency_roll"]


def _motion(kind="surge", duration=2.0):
    t = np.arange(0.0, duration + 1e-9, 0.01)
    f = np.zeros((t.size, 3))
    f[:, 2] = 9.81
    w = np.zeros((t.size, 3))
    if kind == "surge":  # a forward push and a roll-rate pulse
        f[:, 0] = np.where((t > 0.3) & (t < 1.2), 1.5, 0.0)
        w[:, 0] = np.where((t > 0.8) & (t < 1.5), 0.1, 0.0)
    elif kind == "sway":
        f[:, 1] = 0.8 * np.sin(3.0 * t)
        w[:, 2] = 0.05 * np.sin(2.0 * t)
    elif kind == "heave_step":  # 0.6 g of sustained extra heave
        f[:, 2] += np.where(t > 0.3, 6.0, 0.0)
    return cu.AircraftMotion(t, f, w, source={"file": f"{kind}.csv"})


def test_cost_equals_cue_cost():
    """The problem's cost (the C++ batch, threads) is cue()'s for the same washout: to the bit on
    the scalar loop (one pipeline, cueing_batch runs it), to round-off in the SIMD lanes."""
    ms = {"surge": _motion("surge"), "sway": _motion("sway")}
    pr = CueingProblem(ms, genes=GENES, dt=DT, threads=2, lanes=0)
    rng = np.random.default_rng(4)
    genes = np.vstack([pr.default_genes(), rng.uniform(pr.bounds.lower, pr.bounds.upper, (3, 5))])
    per = pr.evaluate_per_motion(genes)
    lanes = CueingProblem(ms, genes=GENES, dt=DT, threads=2).evaluate_per_motion(genes)
    np.testing.assert_allclose(lanes, per, rtol=1e-12, atol=0)
    for i, g in enumerate(genes):
        vec = cu.ClassicalWashout().to_vector()
        names = list(cu.ClassicalWashout.parameter_names)
        for n, v in zip(GENES, g):
            vec[names.index(n)] = v
        for k, m in enumerate(ms.values()):
            r = cu.cue(m, washout=cu.ClassicalWashout.from_vector(vec), dt=DT)
            assert r.ok
            assert per[i, k] == r.metrics.cost
    assert np.allclose(pr.evaluate(genes), per.mean(axis=1), rtol=1e-14)
    worst = CueingProblem(ms, genes=GENES, dt=DT, aggregate="worst", threads=1)
    assert np.allclose(worst.evaluate(genes), per.max(axis=1), rtol=1e-12)


def test_tuning_controller_gains_with_the_washout():
    m = _motion("surge")
    pr = CueingProblem([m], genes=["hp_frequency_x"], tune_controller=True, dt=DT)
    assert pr.gene_names[0] == "hp_frequency_x" and pr.gene_names[1:3] == ("kv1", "kp1")
    g = pr.default_genes().copy()
    g[1:] = np.tile([30.0, 400.0], 6)
    ctc = cu.default_controller(pr.platform).__class__(pr.platform, [30.0] * 6, [400.0] * 6)
    r = cu.cue(m, dt=DT, controller=ctc)
    assert pr.evaluate(g[None])[0] == pytest.approx(r.metrics.cost, rel=1e-12)


def test_failures_cost_inf():
    """Leaving the workspace (checked by cue()'s status) and a sagging platform cost inf."""
    m = _motion("heave_step")
    genes = ["force_scale_z", "force_limit_z", "hp_frequency_z", "hp_break_z"]
    pr = CueingProblem([m], genes=genes, dt=DT)
    out = np.array([1.0, 5.0, 0.5, 0.1])
    r = cu.cue(
        m,
        washout=cu.ClassicalWashout(
            force_scale=1.0, force_limit=5.0, hp_frequency=0.5, hp_break=0.1
        ),
        dt=DT,
    )
    assert r.status == "workspace" and r.failed_axis == "z (heave)"
    costs = pr.evaluate(np.vstack([out, pr.default_genes()]))
    assert math.isinf(costs[0]) and math.isfinite(costs[1])
    weak = CueingProblem([m], genes=genes, dt=DT, torque_limit=0.05)
    assert cu.cue(m, dt=DT, torque_limit=0.05).status != "ok"
    assert math.isinf(weak.evaluate(weak.default_genes()[None])[0])
    # one failed manoeuvre makes the combined cost inf, whatever the others
    both = CueingProblem({"a": m, "b": _motion("sway")}, genes=genes, dt=DT)
    assert math.isinf(both.evaluate(out[None])[0])


def test_bounds_refused_naming_the_gene():
    with pytest.raises(ValueError, match="hp_frequency_x"):
        cueing_bounds(overrides={"hp_frequency_x": (-1.0, 3.0)})
    with pytest.raises(ValueError, match="tilt_limit"):
        cueing_bounds(overrides={"tilt_limit": (0.1, 2.0)})  # beyond pi/2
    with pytest.raises(ValueError, match="hp_damping_x"):
        cueing_bounds(overrides={"hp_damping": (0.0, 1.0)})  # every axis; the first named
    with pytest.raises(ValueError, match="kp"):
        cueing_bounds(overrides={"kp": (-5.0, 10.0)}, controller="ctc")
    with pytest.raises(ValueError, match="not a washout parameter"):
        cueing_bounds(["hp_frequncy"])
    pr = CueingProblem([_motion()], genes=GENES, dt=DT)
    bad = pr.default_genes()
    bad[2] = 7.0  # force_scale_x above its search bound 1
    with pytest.raises(ValueError, match="force_scale_x"):
        pr.evaluate(bad[None])
    with pytest.raises(ValueError, match="tilt_servo_time"):
        CueingProblem([_motion()], genes=["tilt_servo_time"], dt=0.05)


def test_resume_of_an_interrupted_cueing_ga(tmp_path):
    pr = CueingProblem([_motion()], genes=GENES, dt=DT, threads=1)
    settings = dict(population=6, generations=3, seed=7, progress=False)
    full = tuning.tune(pr, **settings)

    class Interrupt:
        def __init__(self, problem, after):
            self.problem, self.calls, self.after = problem, 0, after

        def __call__(self, genes):
            self.calls += 1
            if self.calls > self.after:
                raise KeyboardInterrupt
            return self.problem.evaluate(genes)

    with pytest.raises(tuning.TuningInterrupted):
        tuning.tune(Interrupt(pr, 2), run_dir=tmp_path, **settings)
    resumed = tuning.tune(pr, run_dir=tmp_path, resume=True, **settings)
    assert resumed.controller == "cueing" and resumed.gene_names == tuple(GENES)
    assert resumed.best_cost == full.best_cost
    assert np.array_equal(resumed.best_genes, full.best_genes)
    assert [r["best"] for r in resumed.logbook] == [r["best"] for r in full.logbook]
    other = CueingProblem([_motion("sway")], genes=GENES, dt=DT)
    with pytest.raises(tuning.CheckpointError, match="motions"):
        tuning.tune(other, run_dir=tmp_path, resume=True, **settings)


def test_cmaes_on_a_cueing_problem():
    pr = CueingProblem([_motion()], genes=["force_scale_x", "hp_frequency_x"], dt=DT)
    r = tuning.tune_cmaes(pr, evaluations=12, population=6, seed=2, progress=False)
    assert r.optimizer == "cmaes" and np.all(pr.bounds.contains(r.best_genes))
    assert r.best_cost == pytest.approx(pr.evaluate(r.best_genes[None])[0], rel=1e-12)


def _write(tmp_path, body):
    p = tmp_path / "c.toml"
    p.write_text(body)
    return p


def test_cueing_scenarios_round_trip_and_refusals(tmp_path):
    names = scenario.builtin_scenarios()
    for ac in cu.AIRCRAFT:
        for man in cu.MANOEUVRES:
            assert f"cue_{ac}_{man}" in names
    sc = scenario.load_scenario("cue_several")
    assert len(sc.cueing.manoeuvres) > 1 and sc.cueing.holdout
    back = scenario.load_scenario(_write(tmp_path, sc.to_toml()))
    assert back.to_dict() == sc.to_dict() and back.cueing == sc.cueing
    base = '[controller]\ntype = "ctc"\n[cueing]\nmanoeuvres = ["f16/doublet"]\n'
    cases = {
        base + "colour = 1\n": "cueing.colour",
        base + "[cueing.bounds]\nhp_damping = [0.0, 1.0]\n": "cueing.bounds.hp_damping",
        base + 'genes = ["hp_frequncy"]\n': "cueing.genes",
        base + 'holdout = ["f16/doublet"]\n': "cueing.holdout",
        base.replace("f16/doublet", "f16/loop"): "cueing.manoeuvres[0]",
        'trajectory = "path1"\n' + base: "trajectory",
        base + '[tuning]\ncost = "paper"\n': "tuning.cost",
        base.replace('"ctc"', '"nct"'): "controller.genes",
    }
    for body, field in cases.items():
        with pytest.raises(ScenarioError) as exc:
            scenario.load_scenario(_write(tmp_path, body))
        assert exc.value.field == field, (body, exc.value)


def test_verdict_says_no():
    assert verdict(1.0, 0.995) == "no"  # 0.5 % is below the 1 % criterion
    assert verdict(1.0, math.inf) == "no"
    assert verdict(1.0, 1.2) == "no"
    assert verdict(1.0, 0.98) == "yes" and verdict(math.inf, 3.0) == "yes"
    # "tuned" = the defaults: no improvement anywhere, so neither better nor generalising
    pr = CueingProblem({"surge": _motion()}, genes=GENES, dt=DT)
    summary = compare_cueing(pr, pr.default_genes(), {"surge": _motion(), "sway": _motion("sway")})
    assert [r["verdict"] for r in summary["manoeuvres"]] == ["no", "no"]
    assert summary["generalises"] == "no" and summary["better_on_all_tuned"] == "no"
    text = render_cueing_report(json.loads(json.dumps(summary)), "t")
    assert "generalises: no" in text and "| sway | held out |" in text
    assert "| sway | yaw |" in text  # the per-channel table


def test_tune_command_on_a_cueing_scenario(tmp_path, capsys):
    files = [_motion(k).to_csv(tmp_path / f"{k}.csv") for k in ("surge", "sway")]
    body = (
        f'dt = {DT}\n[controller]\ntype = "ctc"\n[cueing]\nmanoeuvres = ["{files[0]}"]\n'
        f'holdout = ["{files[1]}"]\ngenes = {json.dumps(GENES[:3])}\n'
        "[tuning]\npopulation = 6\ngenerations = 1\n"
    )
    out = tmp_path / "run"
    assert (
        main(
            [
                "tune",
                "--scenario",
                str(_write(tmp_path, body)),
                "--out",
                str(out),
                "--no-progress",
                "--no-plots",
            ]
        )
        == 0
    ), capsys.readouterr()
    cached = sorted(p.name for p in (out / "motions").iterdir())
    assert cached == sorted(motion_file_name(str(f)) for f in files)
    assert [n[: n.index("-")] for n in cached] == ["surge", "sway"]  # the stem, then the digest
    summary = json.loads((out / "cueing_report.json").read_text())
    assert [r["role"] for r in summary["manoeuvres"]] == ["tuned on", "held out"]
    assert "## Default against tuned" in (out / "REPORT.md").read_text()
    best = json.loads((out / "best.json").read_text())
    assert best["controller"] == "cueing" and set(best["genes"]) == set(GENES[:3])
    # resume reads the cached motions (the same samples, checked against the checkpoint)
    assert (
        main(["tune", "--resume", str(out), "--generations", "2", "--no-progress", "--no-plots"])
        == 0
    ), capsys.readouterr()


def test_spec_crosses_process_boundaries():
    """What a Dask worker rebuilds (plain JSON data) gives the same costs and description."""
    from hexapilot.tuning.distributed import _evaluate_chunk

    pr = CueingProblem(
        {"surge": _motion(), "sway": _motion("sway")},
        genes=GENES[:2],
        tune_controller=True,
        dt=DT,
        torque_limit=5.0,
    )
    spec = json.loads(json.dumps(pr.to_spec()))
    rng = np.random.default_rng(0)
    genes = np.vstack(
        [pr.default_genes(), rng.uniform(pr.bounds.lower, pr.bounds.upper, (2, pr.n_genes))]
    )
    costs = pr.evaluate(genes)
    assert np.isfinite(costs[0])
    kind = pickle.loads(pickle.dumps(CueingProblem))  # the class travels by reference
    assert np.array_equal(_evaluate_chunk(kind, spec, genes), costs)
    assert CueingProblem.from_spec(spec).describe() == pr.describe()


def test_cueing_ga_on_a_local_dask_cluster_equals_local():
    distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] missing")
    pr = CueingProblem([_motion()], genes=GENES[:3], dt=DT, threads=1)
    settings = dict(population=4, generations=1, seed=5, progress=False)
    local = tuning.tune(pr, **settings)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        remote = tuning.tune(pr, scheduler=cluster.scheduler_address, **settings)
    assert remote.best_cost == local.best_cost
    assert np.array_equal(remote.best_genes, local.best_genes)


def test_every_washout_parameter_has_a_unit():
    """Each of the washout's parameters has a unit (a field added without one fails), and the
    angle limits are the ones written in radians: the default tilt limit, in rad, is a few degrees."""
    from hexapilot.genes import CUEING_BOUNDS, CUEING_UNITS, washout_unit

    assert set(CUEING_UNITS) == set(CUEING_BOUNDS)
    for n in cu.ClassicalWashout.parameter_names:
        assert washout_unit(n), n
    assert washout_unit("kp3") == ""
    w = cu.ClassicalWashout()
    vec = dict(zip(cu.ClassicalWashout.parameter_names, w.to_vector()))
    assert washout_unit("tilt_limit") == "rad" and washout_unit("rate_limit_yaw") == "rad/s"
    assert math.radians(1.0) < vec["tilt_limit"] < math.radians(30.0)
