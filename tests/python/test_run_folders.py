"""Run folders under hostile use: refused commands change nothing, checkpoints are validated,
one command at a time per folder, I/O errors are messages.

Every case goes through ``hexapilot.cli.main`` in-process, on tiny runs.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
from pathlib import Path

import pytest

from hexapilot import cli

TINY = [
    "--scenario",
    "path1",
    "--controller",
    "ctc",
    "--population",
    "4",
    "--t-span",
    "0.2",
    "--no-progress",
    "--no-plots",
]


def run_cli(*argv) -> int:
    return cli.main([str(a) for a in argv])


def snapshot(folder: Path) -> dict[str, str]:
    """Every file of a folder (hidden ones too) with the SHA-256 of its content."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture
def finished_run(tmp_path):
    """A complete two-generation tune run folder."""
    out = tmp_path / "tune"
    assert run_cli("tune", *TINY, "--generations", "2", "--out", out) == 0
    return out


def edit_checkpoint(out: Path, change) -> None:
    path = out / "checkpoint.json"
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))


# --- a refused --resume changes nothing ---------------------------------------------------------


def test_refused_resume_changes_nothing(finished_run, capsys):
    before = snapshot(finished_run)
    # Fewer generations than the checkpoint holds: refused.
    assert (
        run_cli(
            "tune", "--resume", finished_run, "--generations", "1", "--no-progress", "--no-plots"
        )
        == 2
    )
    assert "generation" in capsys.readouterr().err
    assert snapshot(finished_run) == before
    assert (finished_run / "COMPLETE").exists()
    assert json.loads((finished_run / "manifest.json").read_text())["status"] == "complete"


# --- the checkpoint is validated on --resume ----------------------------------------------------


def _hof_cost_minus_one(d):
    d["hall_of_fame"][0]["cost"] = -1


def _nan_cost(d):
    d["population"]["costs"][0] = float("nan")


def _cut_population(d):
    d["population"]["genes"] = d["population"]["genes"][:2]
    d["population"]["costs"] = d["population"]["costs"][:2]


def _gene_out_of_bounds(d):
    d["population"]["genes"][0][1] = 1e9


def _structural(d):
    del d["rng_state"]


def _old_version(d):
    d["format"] = "hexapilot-ga-checkpoint/1"


@pytest.mark.parametrize(
    "damage, words",
    [
        (_hof_cost_minus_one, "changed after it was written"),
        (_nan_cost, "changed after it was written"),
        (_cut_population, "changed after it was written"),
        (_gene_out_of_bounds, "changed after it was written"),
        (_structural, "changed after it was written"),
        (_old_version, "hexapilot-ga-checkpoint/1"),
    ],
    ids=[
        "hof_cost_-1",
        "nan_cost",
        "cut_population",
        "gene_out_of_bounds",
        "structural",
        "old_version",
    ],
)
def test_resume_refuses_a_damaged_checkpoint(finished_run, capsys, damage, words):
    edit_checkpoint(finished_run, damage)
    before = snapshot(finished_run)
    rc = run_cli(
        "tune", "--resume", finished_run, "--generations", "3", "--no-progress", "--no-plots"
    )
    err = capsys.readouterr().err
    assert rc == 2, err
    assert words in err and "Traceback" not in err
    assert snapshot(finished_run) == before


def test_resume_refuses_a_checkpoint_that_is_not_json(finished_run, capsys):
    (finished_run / "checkpoint.json").write_text('{"format": "hexapilot-ga-checkpoint/2", ')
    assert run_cli("tune", "--resume", finished_run, "--no-progress", "--no-plots") == 2
    assert "damaged" in capsys.readouterr().err


def test_checkpoint_checks_name_what_is_wrong(finished_run):
    """Past the SHA-256 (a checkpoint consistently re-signed), the content is checked."""
    from hexapilot import tuning
    from hexapilot.tuning import checkpoint as ck

    data = tuning.load_checkpoint(finished_run)
    bounds = tuning.GeneBounds.from_dict(data["config"]["bounds"], tuning.gene_names("ctc"))
    ck.validate_checkpoint(data, 4, 10, bounds, finished_run)  # the real one passes
    cases = [
        (_hof_cost_minus_one, "best cost differs from the logbook"),
        (_nan_cost, "a cost must be a finite number"),
        (_cut_population, "2 individuals, the run has 4"),
        (_gene_out_of_bounds, "gene kp1 = 1000000000.0 is outside its bounds"),
        (_structural, "missing or malformed field"),
    ]
    for damage, words in cases:
        bad = json.loads(json.dumps(data))
        damage(bad)
        with pytest.raises(ck.CheckpointError, match=words):
            ck.validate_checkpoint(bad, 4, 10, bounds, finished_run)


# --- one command per run folder -------------------------------------------------------------------


def test_a_second_tune_on_a_locked_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "tune"
    lock = os.open(tmp_path / ".tune.lock", os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as a running `tune` holds it
        assert run_cli("tune", *TINY, "--generations", "0", "--out", out) == 2
        assert "being written by another hexapilot command" in capsys.readouterr().err
        assert not out.exists()
    finally:
        os.close(lock)
    assert run_cli("tune", *TINY, "--generations", "0", "--out", out) == 0


def test_the_lock_is_held_while_tuning_runs(tmp_path, monkeypatch):
    """During a run, another process cannot take the folder's lock."""
    from hexapilot import tuning

    seen = {}
    real = tuning.TuningProblem.evaluate

    def probe(self, genes):
        fd = os.open(tmp_path / ".tune.lock", os.O_RDWR)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            seen["locked"] = False
        except BlockingIOError:
            seen["locked"] = True
        finally:
            os.close(fd)
        return real(self, genes)

    monkeypatch.setattr(tuning.TuningProblem, "evaluate", probe)
    assert run_cli("tune", *TINY, "--generations", "0", "--out", tmp_path / "tune") == 0
    assert seen["locked"] is True
    assert not (tmp_path / ".tune.lock").exists()  # released and removed at the end


# --- I/O errors are messages, no manifest left at "running" -------------------------------------


def test_out_naming_a_file_is_a_message(tmp_path, capsys):
    f = tmp_path / "file.txt"
    f.write_text("not a folder")
    for command in (
        ["tune", *TINY, "--generations", "0"],
        ["simulate", "--scenario", "path1", "--genes", "paper", "--t-span", "0.1"],
    ):
        assert run_cli(*command, "--out", f) == 2
        err = capsys.readouterr().err
        assert "is a file" in err and "Traceback" not in err
    assert f.read_text() == "not a folder"


def test_unwritable_parent_is_a_message(tmp_path, capsys):
    """A parent folder the command may not create is a message (exit 2), not a traceback: a
    read-only folder, or for root (whom permission bits do not stop) a folder in sysfs."""
    if os.geteuid() == 0:
        parent = Path("/sys/hexapilot-unwritable")
        assert run_cli("tune", *TINY, "--generations", "0", "--out", parent / "x" / "t") == 2
        err = capsys.readouterr().err
        assert "cannot write the output folder" in err and "Traceback" not in err
        assert not parent.exists()
        return
    parent = tmp_path / "ro"
    parent.mkdir()
    parent.chmod(0o500)
    try:
        assert run_cli("tune", *TINY, "--generations", "0", "--out", parent / "x" / "t") == 2
        assert "Traceback" not in capsys.readouterr().err
    finally:
        parent.chmod(0o700)


def test_an_io_error_mid_run_leaves_a_failed_manifest(tmp_path, capsys, monkeypatch):
    """A full disk while writing best.json: exit 2 with a message, manifest "failed"."""
    from hexapilot.tuning import results

    def full(self, run_dir):
        raise OSError(28, "No space left on device", str(run_dir))

    monkeypatch.setattr(results.TuningResult, "save", full)
    out = tmp_path / "tune"
    assert run_cli("tune", *TINY, "--generations", "0", "--out", out) == 2
    err = capsys.readouterr().err
    assert "No space left on device" in err and "Traceback" not in err
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "failed" and "No space left" in manifest["error"]


def test_an_unreachable_dask_scheduler_is_a_message(tmp_path, capsys, monkeypatch):
    pytest.importorskip("dask.distributed")
    from hexapilot.tuning import distributed

    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT", 1)
    out = tmp_path / "tune"
    rc = run_cli(
        "tune", *TINY, "--generations", "0", "--out", out, "--dask-scheduler", "tcp://127.0.0.1:9"
    )
    err = capsys.readouterr().err
    assert rc == 2 and "cannot reach the Dask scheduler" in err and "Traceback" not in err
    manifest = out / "manifest.json"  # refused before the folder was started, or failed
    assert not manifest.exists() or json.loads(manifest.read_text())["status"] == "failed"


# --- numbers the options refuse ------------------------------------------------------------------


def test_threads_zero_is_refused_before_the_folder_exists(tmp_path, capsys):
    out = tmp_path / "tune"
    assert run_cli("tune", *TINY, "--generations", "0", "--threads", "0", "--out", out) == 2
    assert "--threads must be >= 1" in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / ".tune.lock").exists()


@pytest.mark.parametrize("option", ["--population", "--threads"])
def test_reproduce_refuses_zero_instead_of_replacing_it(tmp_path, capsys, option):
    out = tmp_path / "rep"
    assert run_cli("reproduce", "--quick", option, "0", "--out", out, "--no-progress") == 2
    assert f"{option} must be >= " in capsys.readouterr().err
    assert not out.exists()


# --- a resumed reproduce keeps its CMA-ES against GA table --------------------------------------


def test_resumed_reproduce_keeps_the_optimizer_comparison(tmp_path):
    args = [
        "reproduce",
        "--quick",
        "--population",
        "4",
        "--generations",
        "1",
        "--t-span",
        "0.5",
        "--landscape-grid",
        "2",
        "--gif-frames",
        "2",
        "--no-progress",
    ]
    first = tmp_path / "first"
    assert run_cli(*args, "--out", first) == 0
    fresh = json.loads((first / "summary.json").read_text())["optimizer_comparison"]
    assert fresh["rows"], "a fresh run has the table"
    # An interrupted run leaves its finished tuning in .NAME.partial; a rerun reuses it.
    partial = tmp_path / ".second.partial"
    partial.mkdir()
    os.rename(first / "tuning", partial / "tuning")
    second = tmp_path / "second"
    assert run_cli(*args, "--out", second) == 0
    summary = json.loads((second / "summary.json").read_text())
    assert all(v["reused"] for v in summary["tuning"].values())
    assert summary["optimizer_comparison"]["rows"] == fresh["rows"]
    assert "| evaluations | GA | CMA-ES |" in (second / "REPORT.md").read_text()
