"""The hexapilot command line: every command on a small case, and bad input.

Runs through ``hexapilot.cli.main([...])`` in-process; each test is small (short t_span,
tiny populations) so the file stays well under a minute and a half on 2 cores.
"""

from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

import hexapilot as hp
from hexapilot import cli, scenario
from hexapilot.paper import TABLE_III_CTC as PAPER_CTC
from hexapilot.paper import TABLE_IV_NCT as PAPER_NCT

CTC_GENES = ",".join(str(x) for x in PAPER_CTC["path1"])
NCT_GENES = ",".join(str(x) for x in PAPER_NCT["path1"])


def run_cli(*argv) -> int:
    return cli.main([str(a) for a in argv])


def write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def meta_of(path: Path) -> dict:
    return json.loads(path.read_text())["meta"]


# --- help ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "command", ["simulate", "tune", "reproduce", "animate", "export-mjcf", "scenarios"]
)
def test_every_command_has_help(command, capsys):
    with pytest.raises(SystemExit) as exc:
        run_cli(command, "--help")
    assert exc.value.code == 0
    assert "usage: hexapilot " + command in capsys.readouterr().out


def test_no_command_prints_help(capsys):
    assert run_cli() == 2
    assert "simulate" in capsys.readouterr().out


# --- simulate ------------------------------------------------------------------------------------


def test_simulate_writes_a_complete_run_folder(tmp_path, capsys):
    out = tmp_path / "sim"
    rc = run_cli(
        "simulate",
        "--scenario",
        "path1",
        "--controller",
        "ctc",
        "--genes",
        CTC_GENES,
        "--t-span",
        "0.5",
        "--out",
        out,
    )
    assert rc == 0
    printed = capsys.readouterr().out
    assert "status: ok" in printed and "cost F (Eq. 39)" in printed and "theta_deg" in printed
    for f in (
        "config.toml",
        "metrics.json",
        "series.csv",
        "series.npz",
        "simulation.png",
        "manifest.json",
        "COMPLETE",
    ):
        assert (out / f).is_file(), f
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "complete"
    assert manifest["meta"]["seed"] == 1 and manifest["meta"]["hexapilot_version"] == hp.__version__
    assert not (tmp_path / ".sim.partial").exists()
    # The metrics are those of the library's own run, angles in degrees.
    m = json.loads((out / "metrics.json").read_text())
    sc = scenario.load_scenario("path1").with_overrides({"t_span": 0.5})
    plant = sc.make_plant()
    ref = hp.simulate(
        plant,
        hp.CTC.from_genes(sc.make_model(), PAPER_CTC["path1"]),
        hp.trajectory("path1"),
        t_span=0.5,
        error_bound=0.5,
    )
    assert m["cost"] == pytest.approx(ref.cost, rel=1e-12)
    assert m["max_error"]["z_m"] == pytest.approx(ref.max_error[2], rel=1e-12)
    assert m["max_error"]["theta_deg"] == pytest.approx(math.degrees(ref.max_error[3]), abs=1e-12)
    assert m["meta"]["parameters"]["genes"][1] == pytest.approx(916.57)
    # The CSV says its units and carries the metadata; the npz is SI.
    lines = (out / "series.csv").read_text().splitlines()
    assert lines[0].startswith("# hexapilot_version")
    header = next(line for line in lines if not line.startswith("#")).split(",")
    assert header[0] == "t_s" and "u_theta_deg" in header and "tau1_Nm" in header
    with np.load(out / "series.npz", allow_pickle=False) as z:
        assert z["u"].shape == (501, 6)
        assert json.loads(str(z["meta"]))["command"] == "simulate"
    # The config written is a valid scenario that reproduces the run.
    again = scenario.load_scenario(out / "config.toml")
    assert again.t_span == 0.5 and again.controller == "ctc"
    np.testing.assert_allclose(again.genes, PAPER_CTC["path1"])


def test_simulate_with_pilot_and_heavier_plant_and_gains_file(tmp_path, capsys):
    gains = tmp_path / "best.json"
    gains.write_text(json.dumps({"controller": "nct", "genes": list(PAPER_NCT["path1"])}))
    out = tmp_path / "sim"
    rc = run_cli(
        "simulate",
        "--scenario",
        "path1",
        "--gains-file",
        gains,
        "--t-span",
        "0.5",
        "--pilot-delay",
        "0.05",
        "--pilot-lag",
        "0.0",
        "--platform-mass",
        "5",
        "--out",
        out,
        "--no-plots",
    )
    printed = capsys.readouterr().out
    # The paper's gains do not survive a 50 ms delay: a failure is an outcome (exit 1).
    assert rc == 1
    assert "status: ok" not in printed and "delay margin per axis" in printed
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] != "ok" and math.isinf(float(m["cost"]))
    assert min(m["delay_margin"]["delay_margin_s"]) < 0
    cfg = scenario.load_scenario(out / "config.toml")
    assert cfg.pilot.enabled and cfg.pilot.delay == 0.05
    assert cfg.make_plant().platform_mass == 5.0 and cfg.make_model().platform_mass == 1.5


def test_simulate_refuses_to_overwrite_without_flag(tmp_path, capsys):
    out = tmp_path / "sim"
    out.mkdir()
    (out / "old.txt").write_text("keep me")
    rc = run_cli(
        "simulate",
        "--scenario",
        "step",
        "--genes",
        "paper",
        "--controller",
        "ctc",
        "--t-span",
        "0.1",
        "--out",
        out,
        "--no-plots",
    )
    assert rc == 2
    assert "--overwrite" in capsys.readouterr().err
    assert (out / "old.txt").read_text() == "keep me"
    # --overwrite replaces only a folder that hexapilot wrote.
    rc = run_cli(
        "simulate",
        "--scenario",
        "step",
        "--genes",
        "paper",
        "--controller",
        "ctc",
        "--t-span",
        "0.1",
        "--out",
        out,
        "--no-plots",
        "--overwrite",
    )
    assert rc == 2 and "not a hexapilot run folder" in capsys.readouterr().err
    assert (out / "old.txt").exists()
    (out / "old.txt").unlink()
    args = [
        "simulate",
        "--scenario",
        "step",
        "--genes",
        "paper",
        "--controller",
        "ctc",
        "--t-span",
        "0.1",
        "--out",
        out,
        "--no-plots",
    ]
    assert run_cli(*args) == 0
    first = json.loads((out / "manifest.json").read_text())["meta"]["created"]
    (out / "stale.txt").write_text("from the first run")
    assert run_cli(*args, "--overwrite") == 0
    assert not (out / "stale.txt").exists() and (out / "COMPLETE").exists()
    assert json.loads((out / "manifest.json").read_text())["meta"]["created"] >= first


# --- tune ----------------------------------------------------------------------------------------


def test_tune_writes_best_and_resumes(tmp_path, capsys):
    out = tmp_path / "tune"
    rc = run_cli(
        "tune",
        "--scenario",
        "path1",
        "--controller",
        "ctc",
        "--seed",
        "3",
        "--population",
        "6",
        "--generations",
        "1",
        "--t-span",
        "0.3",
        "--out",
        out,
        "--no-progress",
        "--no-plots",
    )
    assert rc == 0
    for f in (
        "best.json",
        "logbook.csv",
        "checkpoint.json",
        "config.toml",
        "tune.json",
        "manifest.json",
        "COMPLETE",
    ):
        assert (out / f).is_file(), f
    best = json.loads((out / "best.json").read_text())
    assert best["controller"] == "ctc" and len(best["gene_vector"]) == 12
    assert best["seed"] == 3 and best["meta"]["seed"] == 3
    first_cost = float(best["cost"])
    assert math.isfinite(first_cost)
    log = (out / "logbook.csv").read_text().splitlines()
    assert log[0].startswith("# hexapilot_version")
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"
    capsys.readouterr()
    # Resume and extend by one generation: the best can only improve (hall of fame).
    rc = run_cli("tune", "--resume", out, "--generations", "2", "--no-progress", "--no-plots")
    assert rc == 0
    best2 = json.loads((out / "best.json").read_text())
    assert best2["generations"] == 2 and float(best2["cost"]) <= first_cost
    # Changing anything but the generations on resume is refused, naming the option.
    rc = run_cli("tune", "--resume", out, "--seed", "4", "--no-progress")
    assert rc == 2 and "--seed" in capsys.readouterr().err
    # The tuned gains feed simulate.
    rc = run_cli(
        "simulate",
        "--scenario",
        "path1",
        "--gains-file",
        out / "best.json",
        "--t-span",
        "0.3",
        "--out",
        tmp_path / "sim",
        "--no-plots",
    )
    assert rc == 0


def test_tune_pilot_aware_reports_delay_margin(tmp_path, capsys):
    out = tmp_path / "tune"
    rc = run_cli(
        "tune",
        "--scenario",
        "path1",
        "--controller",
        "ctc",
        "--pilot-aware",
        "--population",
        "4",
        "--generations",
        "0",
        "--t-span",
        "0.4",
        "--out",
        out,
        "--no-progress",
        "--no-plots",
    )
    assert rc == 0
    best = json.loads((out / "best.json").read_text())
    assert best["pilot"] == {"delay": 0.2, "lag": 0.1}
    assert len(best["delay_margin"]["delay_margin_s"]) == 6
    # Pilot-aware bounds admit k_p of order 10 and below.
    assert max(best["gene_vector"][1::2]) <= 10.0
    assert "delay margin per axis" in capsys.readouterr().out


def test_tune_interrupted_leaves_a_checkpoint(tmp_path, capsys, monkeypatch):
    from hexapilot import tuning

    calls = {"n": 0}
    real = tuning.TuningProblem.evaluate

    def flaky(self, genes):
        calls["n"] += 1
        if calls["n"] == 2:  # Ctrl-C during generation 1
            raise KeyboardInterrupt
        return real(self, genes)

    monkeypatch.setattr(tuning.TuningProblem, "evaluate", flaky)
    out = tmp_path / "tune"
    rc = run_cli(
        "tune",
        "--scenario",
        "path1",
        "--controller",
        "ctc",
        "--population",
        "4",
        "--generations",
        "2",
        "--t-span",
        "0.2",
        "--out",
        out,
        "--no-progress",
        "--no-plots",
    )
    assert rc == 130
    err = capsys.readouterr().err
    assert f"hexapilot tune --resume {out}" in err
    assert json.loads((out / "manifest.json").read_text())["status"] == "interrupted"
    assert (out / "checkpoint.json").exists() and not (out / "COMPLETE").exists()
    monkeypatch.setattr(tuning.TuningProblem, "evaluate", real)
    assert run_cli("tune", "--resume", out, "--no-progress", "--no-plots") == 0
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"


# --- animate and export-mjcf ---------------------------------------------------------------------


def test_animate_writes_snapshots_and_gif(tmp_path):
    out = tmp_path / "anim"
    rc = run_cli(
        "animate",
        "--scenario",
        "twist",
        "--t-span",
        "0.2",
        "--dt",
        "0.01",
        "--frames",
        "3",
        "--snapshots",
        "9",
        "--out",
        out,
    )
    assert rc == 0
    assert (out / "snapshots.png").stat().st_size > 0
    gif = (out / "animation.gif").read_bytes()
    assert gif[:6] in (b"GIF87a", b"GIF89a")
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"


def test_export_mjcf(tmp_path):
    out = tmp_path / "platform.xml"
    assert run_cli("export-mjcf", "--out", out, "--platform-mass", "5") == 0
    text = out.read_text()
    assert "<mujoco" in text and "hexapilot" in text and "platform_mass = 5.0" in text


def test_scenarios_lists_and_prints(capsys):
    assert run_cli("scenarios") == 0
    listed = capsys.readouterr().out
    for name in ("path1", "path2", "path3", "step", "twist", "robustness", "pilot"):
        assert name in listed
    assert run_cli("scenarios", "robustness") == 0
    assert "platform_mass = 5.0" in capsys.readouterr().out


# --- bad input -----------------------------------------------------------------------------------


GOOD = """\
name = "mine"
trajectory = "path1"
t_span = 1.0
dt = 0.001
"""


@pytest.mark.parametrize(
    "body, field, words",
    [
        (GOOD + "colour = 'red'\n", "colour", "unknown key"),
        (GOOD.replace("t_span = 1.0", "t_span = -1.0"), "t_span", "positive"),
        (GOOD.replace("t_span = 1.0", 't_span = "long"'), "t_span", "number"),
        (GOOD.replace("dt = 0.001", "dt = 0.0007"), "dt", "does not divide"),
        (GOOD + "[pilot]\nenabled = true\ndelay = 0.0015\n", "pilot.delay", "multiple of dt"),
        (GOOD.replace('"path1"', '"path9"'), "trajectory", "unknown value 'path9'"),
        (GOOD + "[controller]\ntype = 'pid'\n", "controller.type", "unknown value 'pid'"),
        (
            GOOD + "[tuning.bounds]\nalpha1 = [0.4, 1.0]\n",
            "tuning.bounds.alpha1",
            "stability interval",
        ),
        (
            GOOD + "[tuning.bounds]\nalpha2 = [1.0, 1.6]\n",
            "tuning.bounds.alpha2",
            "stability interval",
        ),
        (GOOD + "[tuning.bounds]\nkp = [0.0, 10.0]\n", "tuning.bounds.kp", "stability interval"),
        (GOOD + "[tuning.bounds]\nkv = [50.0, 10.0]\n", "tuning.bounds.kv", "lower bound"),
        (GOOD + "[tuning]\npopulation = 1.5\n", "tuning.population", "integer"),
        (GOOD + "[plant]\nplatform_mass = -2.0\n", "plant.platform_mass", ""),
        (GOOD + "[plant]\nwheel_count = 4\n", "plant.wheel_count", "unknown key"),
        (GOOD + "[controller]\ntype = 'nct'\ngenes = [1.0, 2.0]\n", "controller.genes", "16 genes"),
        (
            GOOD
            + "[controller]\ntype = 'nct'\ngenes = [60, 900, 60, 900, 60, 900, 60, 900, 60, 900, "
            "60, 900, 0.3, 1.2, 0.1, 0.1]\n",
            "controller.genes",
            "alpha1",
        ),
        ("t_span = [1, \n", "", "not valid TOML"),
    ],
)
def test_bad_scenario_files_fail_naming_the_field(tmp_path, capsys, body, field, words):
    f = write(tmp_path, "bad.toml", body)
    rc = run_cli(
        "simulate",
        "--scenario",
        f,
        "--genes",
        CTC_GENES,
        "--controller",
        "ctc",
        "--out",
        tmp_path / "out",
    )
    assert rc == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert str(f) in err
    if field:
        assert f"field '{field}'" in err
    assert words in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "argv, words",
    [
        (["simulate", "--scenario", "path7", "--genes", "paper"], "unknown scenario 'path7'"),
        (
            ["simulate", "--scenario", "path1", "--genes", "1,2,3", "--controller", "ctc"],
            "ctc takes 12 genes",
        ),
        (["simulate", "--scenario", "path1"], "no gains"),
        (
            ["simulate", "--scenario", "path1", "--genes", "paper", "--dt", "0.003"],
            "does not divide",
        ),
        (
            ["simulate", "--scenario", "path1", "--genes", "paper", "--pilot-delay", "0.0105"],
            "field 'pilot.delay'",
        ),
        (["tune", "--scenario", "path1", "--kp-bounds", "5,1"], "field 'tuning.bounds.kp'"),
        (["tune", "--scenario", "path1"], "--out DIR is required"),
    ],
)
def test_bad_options_fail_cleanly(tmp_path, capsys, argv, words):
    rc = run_cli(*argv, "--out", tmp_path / "o") if "required" not in words else run_cli(*argv)
    assert rc == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err


def test_unknown_controller_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as exc:
        run_cli("simulate", "--scenario", "path1", "--controller", "pid", "--out", "x")
    assert exc.value.code == 2
    assert "invalid choice: 'pid'" in capsys.readouterr().err


def test_builtin_scenarios_are_valid():
    names = scenario.builtin_scenarios()
    assert {"path1", "path2", "path3", "step", "twist", "robustness", "pilot"} <= set(names)
    for n in names:
        sc = scenario.load_scenario(n)
        assert sc.t_span > 0 and sc.dt == 1e-3
    rob = scenario.load_scenario("robustness")
    assert rob.make_plant().platform_mass == 5.0 and rob.make_model().platform_mass == 1.5
    assert scenario.load_scenario("pilot").pilot.enabled


def test_tabulated_trajectory_file(tmp_path):
    t = np.linspace(0, 0.5, 11)
    rows = ["t,x,y,z,theta_deg,phi_deg,psi_deg"] + [
        f"{x},0,0,{0.346 + 0.01 * x},0,0,{2.0 * x}" for x in t
    ]
    (tmp_path / "traj.csv").write_text("\n".join(rows) + "\n")
    f = write(
        tmp_path,
        "tab.toml",
        """\
        name = "recorded"
        trajectory_file = "traj.csv"
        [controller]
        type = "ctc"
        """,
    )
    sc = scenario.load_scenario(f)
    assert sc.t_span == pytest.approx(0.5)
    u = sc.make_trajectory().evaluate(0.5)[0]
    assert u[5] == pytest.approx(math.radians(1.0))
    assert (
        run_cli(
            "simulate", "--scenario", f, "--genes", CTC_GENES, "--out", tmp_path / "o", "--no-plots"
        )
        == 0
    )


# --- reproduce -----------------------------------------------------------------------------------


def test_reproduce_quick_tiny(tmp_path, capsys):
    out = tmp_path / "rep"
    rc = run_cli(
        "reproduce",
        "--out",
        out,
        "--quick",
        "--population",
        "4",
        "--generations",
        "0",
        "--t-span",
        "0.5",
        "--landscape-grid",
        "3",
        "--gif-frames",
        "3",
        "--no-progress",
    )
    assert rc == 0
    report = (out / "REPORT.md").read_text()
    for words in (
        "The paper's claims beside ours",
        "Work-energy",
        "delay margin",
        "Why ours differs",
        "Table III",
        "Table IV",
        "T = 0.2 s, t_lag = 0.1 s",
        "Unknown payloads: Fig. 9 and the payload sweep",
        "Adaptive CTC on the 5 kg plant",
    ):
        assert words in report, words
    figs = out / "figures"
    for name in (
        "fig3_work_energy",
        "fig4_twist_snapshots",
        "fig6_path1_pose",
        "fig7_path2_pose",
        "fig8_path3_pose",
        "fig9_path1_error",
        "fig10_mass_robustness",
        "fig11_step",
        "fig12_pilot",
        "cost_landscape_paper",
        "fig9_payload",
        "payload_sweep",
        "mass_estimate",
    ):
        assert (figs / f"{name}.png").stat().st_size > 0, name
    assert (figs / "fig4_twist_animation.gif").exists()
    for f in (
        "tableIII_ctc.csv",
        "tableIV_nct.csv",
        "tableIII_ctc.md",
        "payload.md",
        "summary.json",
        "work_energy.csv",
        "manifest.json",
        "COMPLETE",
    ):
        assert (out / f).exists(), f
    s = json.loads((out / "summary.json").read_text())
    assert s["work_energy"]["relative"] < 1e-6
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"
    assert not (tmp_path / ".rep.partial").exists()


def test_tune_on_a_local_dask_cluster_equals_local(tmp_path):
    distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] missing")
    args = [
        "tune",
        "--scenario",
        "path1",
        "--controller",
        "ctc",
        "--seed",
        "5",
        "--population",
        "4",
        "--generations",
        "1",
        "--t-span",
        "0.2",
        "--no-progress",
        "--no-plots",
    ]
    assert run_cli(*args, "--out", tmp_path / "local") == 0
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        assert (
            run_cli(
                *args, "--out", tmp_path / "dask", "--dask-scheduler", cluster.scheduler_address
            )
            == 0
        )
    local = json.loads((tmp_path / "local" / "best.json").read_text())
    dask = json.loads((tmp_path / "dask" / "best.json").read_text())
    assert dask["gene_vector"] == local["gene_vector"] and dask["cost"] == local["cost"]
