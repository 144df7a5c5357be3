"""Scenario files and gains files: limits, the path's centre, names.

Independent checks: the path's centre against the trajectory's closed form (path 1 is
z = z0 + 0.1 sin(pi t) about the centre), limits against the numbers in the message.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import hexapilot as hp
from hexapilot import cli
from hexapilot.scenario import MAX_POPULATION, ScenarioError, scenario_from_dict


def run_cli(*argv) -> int:
    return cli.main([str(a) for a in argv])


# --- a population that would exhaust memory is refused at validation ---------------------------


def test_huge_population_is_refused_naming_the_limit():
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict({"trajectory": "path1", "tuning": {"population": 10**11}})
    assert info.value.field == "tuning.population"
    text = str(info.value)
    assert str(MAX_POPULATION) in text and "HEXAPILOT_MAX_POPULATION" in text


def test_tune_refuses_a_huge_population_before_writing(tmp_path, capsys):
    out = tmp_path / "t"
    rc = run_cli(
        "tune", "--scenario", "path1", "--population", "100000000000", "--out", out, "--no-progress"
    )
    assert rc == 2 and "HEXAPILOT_MAX_POPULATION" in capsys.readouterr().err
    assert not out.exists()


# --- the built-in path is built about the path's centre -----------------------------------------


def test_path_is_built_about_the_plant_home_by_default():
    base = hp.Platform().home_pose
    lowered = [float(base[0]), float(base[1]), float(base[2]) - 0.02, 0.0, 0.0, 0.0]
    sc = scenario_from_dict({"trajectory": "path1", "plant": {"home_pose": lowered}})
    np.testing.assert_allclose(sc.path_centre, lowered)
    u, _, _ = sc.make_trajectory().evaluate(0.5)
    # path 1: z = z0 + 0.1 sin(pi t) about the centre; the other axes stay at the centre.
    expected = np.array(lowered) + np.array([0, 0, 0.1 * math.sin(math.pi * 0.5), 0, 0, 0])
    np.testing.assert_allclose(u, expected, atol=1e-12)


def test_path_centre_can_be_given():
    sc = scenario_from_dict(
        {
            "trajectory": "path1",
            "path": {"centre": [0.01, 0.0, 0.35], "centre_angles_deg": [1, 0, 0]},
        }
    )
    u, _, _ = sc.make_trajectory().evaluate(0.0)
    np.testing.assert_allclose(u, [0.01, 0.0, 0.35, math.radians(1), 0.0, 0.0], atol=1e-12)
    assert sc.to_dict()["path"] == {"centre": [0.01, 0.0, 0.35], "centre_angles_deg": [1, 0, 0]}
    with pytest.raises(ScenarioError, match=r"path\.centre"):
        scenario_from_dict({"trajectory": "path1", "path": {"centre": [0, 0]}})
    with pytest.raises(ScenarioError, match="unknown key"):
        scenario_from_dict({"trajectory": "path1", "path": {"center": [0, 0, 0.3]}})


def test_tuning_problem_of_a_scenario_follows_the_path_centre(tmp_path):
    """The tuned problem simulates the same path as ``simulate`` does (same cost)."""
    from hexapilot.studies.runs import run_scenario
    from hexapilot.studies.tune import make_problem

    base = hp.Platform().home_pose
    home = [float(base[0]), float(base[1]), float(base[2]) - 0.02, 0.0, 0.0, 0.0]
    sc = scenario_from_dict(
        {
            "trajectory": "path1",
            "t_span": 0.2,
            "plant": {"home_pose": home},
            "controller": {"type": "ctc"},
        }
    )
    genes = np.tile([60.0, 900.0], 6)
    cost = make_problem(sc, "ctc", threads=1).evaluate(genes[None])[0]
    assert cost == pytest.approx(run_scenario(sc, "ctc", genes).cost, rel=1e-12)


# --- names: one name at every layer ------------------------------------------------------------


def test_mutation_rate_is_the_one_name():
    sc = scenario_from_dict({"trajectory": "path1", "tuning": {"mutation_rate": 0.05}})
    assert sc.tuning.mutation_rate == 0.05
    with pytest.raises(ScenarioError, match="renamed: write mutation_rate"):
        scenario_from_dict({"trajectory": "path1", "tuning": {"mutation_probability": 0.05}})


def test_robust_aggregate_worst_is_the_tuning_problems():
    from hexapilot.tuning import TuningProblem

    assert TuningProblem(controller="ctc", aggregate="worst").aggregate == "worst"
    with pytest.raises(ValueError, match="aggregate"):
        TuningProblem(controller="ctc", aggregate="max")


# --- a partial gains file is a clear error -----------------------------------------------------


def test_partial_gains_file_names_the_missing_genes(tmp_path, capsys):
    gains = tmp_path / "best.json"
    names = hp.gene_names("ctc")
    gains.write_text(json.dumps({"controller": "ctc", "genes": dict.fromkeys(names[:-2], 10.0)}))
    rc = run_cli(
        "simulate",
        "--scenario",
        "path1",
        "--gains-file",
        gains,
        "--t-span",
        "0.1",
        "--out",
        tmp_path / "sim",
    )
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err
    assert "kv6, kp6 are missing" in err


def test_min_delay_margin_nan_is_refused():
    from hexapilot.tuning import TuningProblem

    with pytest.raises(ValueError, match="min_delay_margin"):
        TuningProblem(controller="ctc", pilot=hp.Pilot(), min_delay_margin=float("nan"))


def test_default_error_bound_is_the_loops():
    """The documented default error bound (0.5 m) is the one simulate applies."""
    import inspect

    from hexapilot.tuning import TuningProblem

    assert inspect.signature(hp.simulate).parameters["error_bound"].default == 0.5
    assert (
        "default (0.5 m" in TuningProblem.__doc__ and "default (0.1 m" not in TuningProblem.__doc__
    )
