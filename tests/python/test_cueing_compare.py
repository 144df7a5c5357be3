"""`hexapilot cue-all`: default against tuned per manoeuvre and platform. Short
synthetic manoeuvres and tiny GAs through compare_all's arguments; one short JSBSim flight
for the command."""

import dataclasses
import json
import math
import re

import numpy as np
import pytest

import hexapilot as hp
from hexapilot import cueing as cu
from hexapilot import scenario
from hexapilot.cli import main
from hexapilot.plots import cueing as cueing_plots
from hexapilot.studies import cue_all
from hexapilot.studies.cueing_tune import verdict

DT = 2e-3


def _surge(duration=1.5):
    t = np.arange(0.0, duration + 1e-9, 0.01)
    f = np.zeros((t.size, 3))
    f[:, 2] = 9.81
    f[:, 0] = np.where((t > 0.3) & (t < 1.0), 1.5, 0.0)
    w = np.zeros((t.size, 3))
    w[:, 0] = np.where((t > 0.5) & (t < 1.2), 0.1, 0.0)
    return cu.AircraftMotion(t, f, w, source={"file": "surge.csv"})


@pytest.fixture(scope="module")
def summary():
    return cue_all.compare_all(
        {"surge": _surge()},
        ("prototype", "full_scale"),
        population=4,
        generations=1,
        seed=3,
        dt=DT,
        threads=2,
    )


def test_default_cost_is_cues_and_the_verdict_follows_the_stated_criterion(summary):
    assert [(r.manoeuvre, r.platform) for r in summary.rows] == [
        ("surge", "prototype"),
        ("surge", "full_scale"),
    ]
    m = _surge()
    for r in summary.rows:
        # independent route: cue() straight on the preset with its default washout
        p = hp.Platform.preset(r.platform)
        ref = cu.cue(m, washout=cu.default_washout(p), platform=p, dt=DT)
        assert r.default["status"] == ref.status == "ok"
        assert r.default["cost"] == pytest.approx(ref.metrics.cost, rel=1e-12)
        assert r.default["rms_error_per_channel"] == pytest.approx(
            list(ref.metrics.rms_error), rel=1e-12
        )
        assert r.default["workspace_used"] == pytest.approx(np.max(ref.metrics.workspace_used))
        # the tuned washout run by cue() again, from the reported genes alone
        w = cu.default_washout(p).to_vector()
        names = list(cu.ClassicalWashout.parameter_names)
        for g, v in r.tuned_genes.items():
            w[names.index(g)] = v
        tuned = cu.cue(m, washout=cu.ClassicalWashout.from_vector(w), platform=p, dt=DT)
        assert r.tuned["cost"] == pytest.approx(tuned.metrics.cost, rel=1e-12)
        assert r.verdict == verdict(r.default["cost"], r.tuned["cost"])
        # the verdict against the criterion as the report states it to the reader
        factor = float(re.search(r"at most ([0-9.]+) times the default", summary.criterion)[1])
        d, t = r.default["cost"], r.tuned["cost"]
        better = math.isfinite(t) and (math.isinf(d) or t <= factor * d)
        assert r.verdict == ("yes" if better else "no")
    # the two presets differ (their default washouts and workspaces), so do their defaults
    assert summary.rows[0].default["cost"] != summary.rows[1].default["cost"]


def test_render_and_csv_from_the_summary(summary):
    text = cue_all.render_markdown(summary, "cost.png")
    assert "| surge | prototype |" in text and "![default and tuned cost](cost.png)" in text
    rows = cue_all.csv_rows(summary)
    assert len(rows) == 4 and all(len(r) == len(cue_all.CSV_HEADER) for r in rows)
    assert json.loads(json.dumps(summary.as_dict()))["rows"][0]["platform"] == "prototype"
    cueing_plots.plot_costs(summary).clf()


def test_a_failing_case_shows_its_status():
    """A torque limit the platform sags under: every run fails, the table says so."""
    sc = dataclasses.replace(scenario.load_scenario(cue_all.SETTINGS_SCENARIO), torque_limit=0.05)
    s = cue_all.compare_all(
        {"surge": _surge(1.0)}, ("prototype",), population=2, generations=0, dt=DT, scenario=sc
    )
    (r,) = s.rows
    assert r.default["status"] != "ok" and math.isinf(r.default["cost"])
    assert r.verdict == "no"
    text = cue_all.render_markdown(s)
    assert f"| {r.default['status']} / {r.tuned['status']} |" in text
    cueing_plots.plot_costs(s).clf()


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="platform"):
        cue_all.compare_all({"surge": _surge()}, ("moon",), population=2, generations=0)
    with pytest.raises(ValueError, match="population"):
        cue_all.compare_all({"surge": _surge()}, population=1, generations=0)


def test_the_command_writes_its_files(tmp_path, capsys):
    out = tmp_path / "all"
    argv = ["cue-all", "--out", str(out), "--quick", "--no-progress", "--seed", "2"]
    argv += ["--platform", "prototype", "--manoeuvres", "f16/doublet", "--duration", "1"]
    argv += ["--population", "2", "--generations", "0"]
    assert main(argv) == 0, capsys.readouterr()
    names = {p.name for p in out.iterdir()}
    assert {"REPORT.md", "cue_all.csv", "cue_all.json", "cost.png", "motions"} <= names
    data = json.loads((out / "cue_all.json").read_text())
    assert data["settings"]["seed"] == 2 and data["settings"]["population"] == 2
    assert [r["manoeuvre"] for r in data["rows"]] == ["f16/doublet"]
    assert "| f16/doublet | prototype |" in (out / "REPORT.md").read_text()


@pytest.mark.parametrize(
    "extra, named",
    [
        (["--platform", "moon"], "--platform"),
        (["--population", "1"], "--population"),
        (["--threads", "0"], "--threads"),
        (["--manoeuvres", "f16/loop"], "--manoeuvres"),
        (["--duration", "-1"], "--duration"),
    ],
)
def test_the_command_refuses_bad_options(tmp_path, capsys, extra, named):
    try:
        code = main(["cue-all", "--out", str(tmp_path / "x")] + extra)
    except SystemExit as exc:  # argparse's own refusals (a choice) exit 2 too
        code = exc.code
    assert code == 2
    assert named in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
