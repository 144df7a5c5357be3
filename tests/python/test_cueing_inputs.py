"""Hostile inputs on the cueing surface, each refused or handled as the docs say: the motion CSV
reader and writer, cue()'s snapshots and bounds, the OMCT and the transport delay, the washout's
pickle, cue-all's and tune's run folders, and values coerced silently before."""

import json
import math
import pickle
import subprocess
import sys
import threading
import tracemalloc

import numpy as np
import pytest

import hexapilot as hp
from hexapilot import cueing as cu
from hexapilot.cli import main
from hexapilot.cueing import chain
from hexapilot.cueing import motion as mo
from hexapilot.cueing import omct as om
from hexapilot.studies import cueing_tune as ct
from hexapilot.tuning.cueing import CueingProblem

G = 9.81


def _motion(t0=0.0, duration=2.0, step=0.01, push=1.5, source=None):
    t = t0 + np.arange(0.0, duration + 1e-9, step)
    f = np.zeros((t.size, 3))
    f[:, 2] = G
    f[:, 0] = np.where((t - t0 > 0.3) & (t - t0 < 1.2), push, 0.0)
    w = np.zeros((t.size, 3))
    w[:, 0] = np.where((t - t0 > 0.8) & (t - t0 < 1.5), 0.1, 0.0)
    return cu.AircraftMotion(t, f, w, source=source or {"file": "m.csv"})


def _gone(tmp_path, name):
    """Neither the run folder nor its hidden partial one exists."""
    return not (tmp_path / name).exists() and not (tmp_path / f".{name}.partial").exists()


# --- the motion CSV ------------------------------------------------------------------------------


def test_to_csv_reads_back_every_sample_even_at_epoch_times(tmp_path):
    """9 significant digits collapsed 1.7e9 s + 10 ms steps into duplicate times."""
    m = _motion(t0=1.7e9, duration=1.0)
    back = cu.AircraftMotion.from_csv(m.to_csv(tmp_path / "m.csv"))
    np.testing.assert_array_equal(back.t, m.t)
    np.testing.assert_array_equal(back.specific_force, m.specific_force)
    np.testing.assert_array_equal(back.angular_velocity, m.angular_velocity)


def test_to_csv_killed_mid_write_leaves_the_old_file_whole(tmp_path, monkeypatch):
    """The writer goes through the atomic writer: a write that dies leaves the old file, and a
    truncated new one never replaces it (it read back as a shorter motion)."""
    path = _motion().to_csv(tmp_path / "m.csv")
    old = path.read_bytes()
    real = np.savetxt

    def dies_halfway(fh, data, **kw):
        real(fh, data[: len(data) // 2], **kw)
        raise KeyboardInterrupt  # killed

    monkeypatch.setattr(mo.np, "savetxt", dies_halfway)
    with pytest.raises(KeyboardInterrupt):
        _motion(duration=3.0).to_csv(path)
    assert path.read_bytes() == old
    # `fly --overwrite` writes through the same writer.
    monkeypatch.setattr("hexapilot.cli.cue.fly", lambda *a, **k: _motion(source={}))
    assert main(["fly", "--aircraft", "737", "--out", str(path), "--overwrite"]) != 0
    assert path.read_bytes() == old
    assert [f.name for f in tmp_path.iterdir()] == ["m.csv"]  # no temporary file left behind


def _write(path, text, encoding="utf-8"):
    path.write_bytes(text.encode(encoding) if isinstance(text, str) else text)
    return path


HEADER = "t_s,fx_m_s2,fy_m_s2,fz_m_s2,p_rad_s,q_rad_s,r_rad_s"
ROWS = "".join(f"{0.01 * k:.2f},0,0,9.81,0,0,0\n" for k in range(5))


def test_the_csv_reader_takes_what_the_docs_say_and_names_what_it_refuses(tmp_path):
    # A UTF-8 byte-order mark (spreadsheets write one) is not part of the first column's name.
    m = cu.AircraftMotion.from_csv(_write(tmp_path / "bom.csv", "\ufeff" + HEADER + "\n" + ROWS))
    assert m.t.size == 5
    # Extra columns are ignored, whatever they hold.
    text = HEADER + ",note\n" + "".join(ln + ",gusty\n" for ln in ROWS.splitlines())
    assert cu.AircraftMotion.from_csv(_write(tmp_path / "x.csv", text)).t.size == 5
    refused = {
        "latin1.csv": (
            _write(tmp_path / "latin1.csv", "# caf\xe9\n" + HEADER + "\n" + ROWS, "latin-1"),
            "not UTF-8",
        ),
        "twice.csv": (
            _write(tmp_path / "twice.csv", HEADER + ",fx_m_s2\n" + ROWS.replace("\n", ",1\n")),
            "fx_m_s2 is named more than once",
        ),
        "roll.csv": (
            _write(tmp_path / "roll.csv", HEADER + ",roll_rad\n" + ROWS.replace("\n", ",0\n")),
            "roll_rad without pitch_rad, yaw_rad",
        ),
        "word.csv": (
            _write(tmp_path / "word.csv", HEADER + "\n" + ROWS.replace("9.81", "up", 1)),
            "column fz_m_s2: 'up' is not a number",
        ),
    }
    for name, (path, match) in refused.items():
        with pytest.raises(ValueError, match=match) as e:
            cu.AircraftMotion.from_csv(path)
        assert name in str(e.value)


def test_the_csv_reader_counts_rows_before_parsing_any(tmp_path, monkeypatch):
    """A long file is refused from its row count, before any row is parsed (a 2 h log at 1 kHz
    passed 4 GiB while parsing): a bad row after the limit is not what is reported."""
    monkeypatch.setattr(mo, "MAX_SAMPLES", 100)
    rows = "".join(f"{0.01 * k:.2f},0,0,9.81,0,0,0\n" for k in range(150)) + "x,x,x,x,x,x,x\n"
    with pytest.raises(ValueError, match="more than 100 samples") as e:
        cu.AircraftMotion.from_csv(_write(tmp_path / "long.csv", HEADER + "\n" + rows))
    assert "long.csv" in str(e.value)
    assert mo.MAX_SAMPLES == 100 < 2_000_000


# --- cue(): snapshots, bounds --------------------------------------------------------------------


class _Meddling(cu.AircraftMotion):
    """A motion whose resampling changes the platform and the washout: what another thread can
    do while cue() runs with the GIL released."""

    def __init__(self, base, platform, washout):
        super().__init__(base.t, base.specific_force, base.angular_velocity, source=base.source)
        self._victims = (platform, washout)

    def resample(self, dt):
        out = super().resample(dt)
        platform, washout = self._victims
        platform.gravity = 1.62
        platform.home_pose = platform.home_pose + [0, 0, -0.01, 0, 0, 0]
        washout.hp_frequency = [9.0, 9.0, 9.0]
        return out


def test_cue_runs_on_a_snapshot_of_its_inputs():
    base = _motion()
    ref = cu.cue(base, platform=hp.Platform(), washout=cu.ClassicalWashout(), dt=2e-3)
    p, w = hp.Platform(), cu.ClassicalWashout()
    r = cu.cue(_Meddling(base, p, w), platform=p, washout=w, dt=2e-3)
    assert p.gravity == 1.62  # the inputs did change during the run ...
    np.testing.assert_array_equal(r.u, ref.u)  # ... and the run did not see it
    np.testing.assert_array_equal(r.perceived_platform_force, ref.perceived_platform_force)
    assert r.metrics.cost == ref.metrics.cost


def test_a_cueing_problem_keeps_its_own_platform():
    m = _motion()
    p = hp.Platform()
    pr = CueingProblem([m], genes=["hp_frequency_x"], platform=p, dt=2e-3, threads=1)
    ref = CueingProblem([m], genes=["hp_frequency_x"], dt=2e-3, threads=1)
    p.platform_mass = 4.0  # the caller's platform, changed after the problem was made
    p.home_pose = p.home_pose + [0, 0, -0.01, 0, 0, 0]
    g = np.array([[3.0], [5.0]])
    np.testing.assert_array_equal(pr.evaluate(g), ref.evaluate(g))
    assert pr.platform.platform_mass == 1.5


def test_the_washout_run_reads_a_copy_not_the_object_other_threads_change():
    """_washout releases the GIL: a thread flipping the washout's gains meanwhile must not mix
    two washouts into one reference (each run equals one of the two unmixed runs)."""
    t = np.arange(0.0, 100.0, 1e-3)  # long enough for the other thread to get in
    f = np.column_stack([np.sin(t), np.cos(0.5 * t), G + 0 * t])
    w = np.column_stack([0.1 * np.sin(t), 0 * t, 0.05 * np.cos(t)])
    home = hp.Platform().home_pose
    # force_scale is read at every sample (the filters' coefficients only once, at the start).
    a, b = cu.ClassicalWashout(force_scale=0.5), cu.ClassicalWashout(force_scale=0.8)
    ua = hp._core._washout(a, home, G, 1e-3, f, w)["u"]
    ub = hp._core._washout(b, home, G, 1e-3, f, w)["u"]
    shared, stop = cu.ClassicalWashout(force_scale=0.5), threading.Event()

    def flip():
        while not stop.is_set():
            shared.force_scale = 0.8
            shared.force_scale = 0.5

    th = threading.Thread(target=flip)
    th.start()
    try:
        for _ in range(3):
            u = hp._core._washout(shared, home, G, 1e-3, f, w)["u"]
            assert np.array_equal(u, ua) or np.array_equal(u, ub)
    finally:
        stop.set()
        th.join()


def test_cue_refuses_a_run_too_long_for_memory_before_computing(monkeypatch):
    """cue(dt=1e-7) passed 4 GiB before any refusal, which then named options cue has not."""
    m = _motion(duration=10.0)
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match=r"dt = 1e-07 s .* samples") as e:
            cu.cue(m, dt=1e-7)
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert peak < 20e6 and "max_series_bytes" not in str(e.value)
    monkeypatch.setattr(chain, "MAX_CHAIN_SAMPLES", 1000)
    with pytest.raises(ValueError, match="at most 1,000"):
        cu.cue(_motion(duration=1.0), dt=1e-3)  # 1001 samples
    with pytest.raises(ValueError, match=r"motions\['m\.csv'\].*at most 1,000"):
        CueingProblem([_motion(duration=1.0)], genes=["hp_frequency_x"], dt=1e-3)


def test_cue_checks_ranges_head_and_types():
    m = _motion(duration=0.5)
    ok = cu.workspace_ranges(hp.Platform())
    for ranges, match in [
        (np.zeros((6, 2)), r"x \(surge\) range"),
        (ok[:5], r"shape \(6, 2\)"),
        (np.where(np.eye(6, 2, dtype=bool), np.nan, ok), "finite"),
    ]:
        with pytest.raises(ValueError, match=match):
            cu.cue(m, ranges=ranges)
    with pytest.raises(ValueError, match="head must be 3 finite numbers"):
        cu.cue(m, head=[0, 0, np.inf])
    for kw, match in [
        ({"washout": "strong"}, "washout must be a ClassicalWashout or an MPCWashout, got str"),
        ({"platform": hp.Platform().to_dict()}, "platform must be a Platform, got dict"),
        ({"controller": 3}, "controller must be a Controller, got int"),
        ({"dt": "1ms"}, "dt must be a number of seconds, got str"),
    ]:
        with pytest.raises(TypeError, match=match):
            cu.cue(m, **kw)


# --- the OMCT and the transport delay ------------------------------------------------------------


def test_the_omct_refuses_frequencies_its_step_cannot_sample():
    """At 1000 rad/s a 5 ms step has 1.3 samples a period: the fit aliased and said "ok"."""
    with pytest.raises(ValueError, match=r"Nyquist frequency is 628\.3 rad/s"):
        om.omct_point("heave", 1000.0, dt=5e-3, settle_time=0.0, fit_periods=1)
    with pytest.raises(ValueError, match=r"frequencies: 10000 rad/s has 0\.628 samples a period"):
        om.run_omct(tests=["heave"], frequencies=[1e4])
    p = om.omct_point("heave", 150.0, dt=5e-3, settle_time=0.2, fit_periods=1)  # 8.4 a period
    assert p.status == "ok"


def test_the_omct_checks_every_setting_before_any_point_runs():
    for kw, match in [
        ({"frequencies": [1e-4]}, "lasts 188496 s, 37,699,113 samples"),
        ({"frequencies": [1.0, 1.0]}, "a frequency is given more than once"),
        ({"tests": ["heave", "heave"]}, "heave given more than once"),
        ({"settle_time": -1.0}, "settle_time must be >= 0"),
        ({"settle_time": float("nan")}, "settle_time must be >= 0"),
        ({"settle_periods": -0.5}, "settle_periods must be >= 0"),
        ({"fit_periods": 1.5}, "fit_periods must be a whole number"),
        ({"amplitudes": {"heave": 0.0}}, r"amplitudes\['heave'\] must be > 0"),
    ]:
        with pytest.raises(ValueError, match=match):
            om.run_omct(**{"tests": ["heave"], "frequencies": [1.0], **kw})
    with pytest.raises(TypeError, match="frequencies must be a number, got bool"):
        om.run_omct(tests=["heave"], frequencies=[True])


def test_the_transport_delay_measures_something_or_says_it_could_not():
    """A zero, negative or unknown amplitude is refused (zero "passed" every Part 60 limit);
    a washout that passes nothing of a step gives no delay and fails the verdicts."""
    for amps, match in [
        ({"rotation": 0.0}, "must be > 0"),
        ({"translation": -1.0}, "must be > 0"),
        ({"spin": 1.0}, "unknown key"),
    ]:
        with pytest.raises(ValueError, match=match):
            cu.transport_delay(amplitudes=amps)
    with pytest.raises(TypeError, match="must be a number, got bool"):
        cu.transport_delay(amplitudes={"rotation": True})
    with pytest.raises(ValueError, match=r"dt = 1e-09 s .* samples"):
        cu.transport_delay(dt=1e-9)  # refused from the count, before 2e9 samples are allocated
    with pytest.raises(TypeError, match="dt must be a number of seconds, got str"):
        cu.transport_delay(dt="1ms")
    deaf = cu.ClassicalWashout(rate_scale=[0.0, 0.5, 0.5])
    d = cu.transport_delay(washout=deaf, duration=1.0)
    roll = next(a for a in d.axes if a.test == "roll")
    assert roll.status == "no_response" and math.isnan(roll.delay)
    assert d.worst == math.inf and not any(d.verdicts().values())


# --- the washout's pickle ------------------------------------------------------------------------


def test_a_washout_pickle_is_checked_like_any_input():
    """A short, long, non-finite or invalid state is a ValueError (a short one was read past its
    end, a NaN taken), and no truncation of a real pickle crashes the interpreter (checked in a
    child process, which a crash would kill)."""
    w = cu.ClassicalWashout(hp_frequency=[3.0, 3.5, 4.5])
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(w)).to_vector(), w.to_vector())
    good = list(w.to_vector())
    fresh = cu.ClassicalWashout.__new__(cu.ClassicalWashout)
    for state, match in [
        ((good[:2],), r"shape \(32,\)"),
        ((good + [1.0],), r"shape \(32,\)"),
        ((good[:5] + [float("nan")] + good[6:],), "non-finite"),
        ((good[:2] + [-1.0] + good[3:],), "washout.force_scale_z"),
        ((good, good), "1-tuple"),
    ]:
        with pytest.raises(ValueError, match=match):
            fresh.__setstate__(state)
    code = (
        "import pickle, hexapilot.cueing as cu\n"
        "s = pickle.dumps(cu.ClassicalWashout())\n"
        "for k in range(1, len(s)):\n"
        "    try:\n"
        "        pickle.loads(s[:k])\n"
        "    except Exception:\n"
        "        pass\n"
        "print('alive')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "alive" in out.stdout, out.stderr


# --- the commands: refused before anything is written --------------------------------------------


def test_refused_commands_write_nothing(tmp_path, capsys):
    csv = str(_motion().to_csv(tmp_path / "m.csv"))
    cases = [
        (["cue", "--csv", csv, "--dt", "0"], "--dt must be > 0"),
        (["cue", "--csv", csv, "--dt", "1e-7"], "--dt = 1e-07 s over a 2 s motion"),
        (["cue", "--csv", csv, "--dt", "0.2"], "tilt_servo_time"),
        (["cue", "--csv", csv, "--head", "0,0"], "--head must be X,Y,Z"),
        (["cue", "--csv", csv, "--set", "tilt_limit=nan"], "not a finite number"),
        (["cue", "--csv", csv, "--set", "hp_break_x=1", "--set", "hp_break_x=2"], "more than once"),
        (["omct", "--frequencies", "-1"], "--frequencies must be > 0"),
        (["omct", "--frequencies", "0.0001"], "--frequencies: a point at 0.0001 rad/s"),
        (["omct", "--tests", "heave,heave"], "--tests: heave given more than once"),
        (["cue", "--aircraft", "f16", "--duration", "-1"], "--duration must be > 0"),
        (["cue", "--csv", csv, "--set", "tilt_limit=95"], "tilt_limit was given as 95 deg"),
        (["cue-all", "--population", str(10**9)], "--population: at most"),
        (["cue-all", "--platform", "prototype", "prototype"], "--platform: prototype given more"),
        (["cue-all", "--manoeuvres", "f16/doublet", "f16/doublet"], "--manoeuvres: f16/doublet"),
    ]
    for i, (argv, match) in enumerate(cases):
        name = f"run{i}"
        assert main([*argv, "--out", str(tmp_path / name)]) == 2, argv
        assert match in capsys.readouterr().err, argv
        assert _gone(tmp_path, name), argv


def test_out_inside_a_run_folder_is_refused(tmp_path, capsys):
    csv = str(_motion().to_csv(tmp_path / "m.csv"))
    argv = ["cue", "--csv", csv, "--no-plots", "--dt", "0.002"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    assert main([*argv, "--out", str(tmp_path / "a" / "inner")]) == 2
    err = capsys.readouterr().err
    assert "--out:" in err and "inside the run folder" in err
    assert not (tmp_path / "a" / "inner").exists()


def test_set_takes_angles_in_degrees_as_the_command_line_does(tmp_path):
    """docs/cli.md: angles are in degrees on the command line (tilt_rate_limit=3 ran at
    172 deg/s)."""
    from hexapilot.cli.cue import washout_from_settings

    w = washout_from_settings(["tilt_rate_limit=3", "tilt_limit=12", "rate_limit_yaw=20"])
    assert w.tilt_rate_limit == pytest.approx(math.radians(3))
    assert w.tilt_limit == pytest.approx(math.radians(12))
    assert w.rate_limit[2] == pytest.approx(math.radians(20))
    w = washout_from_settings(["hp_frequency_x=3", "force_limit_z=2.5"])  # SI
    assert (w.hp_frequency[0], w.force_limit[2]) == (3.0, 2.5)
    out = tmp_path / "r"
    csv = str(_motion().to_csv(tmp_path / "m.csv"))
    assert (
        main(["cue", "--csv", csv, "--no-plots", "--set", "tilt_rate_limit=3", "--out", str(out)])
        == 0
    )
    params = json.loads((out / "manifest.json").read_text())["meta"]["parameters"]
    assert params["washout"]["tilt_rate_limit"] == pytest.approx(math.radians(3))
    report = (out / "REPORT.md").read_text()  # shown as it was given, with its unit
    assert "| tilt_rate_limit [deg/s] | 3 |" in report and "| hp_frequency_x | " in report


# --- tuning the cueing: the motion cache and the resume check ------------------------------------


def _scenario(tmp_path, tuned, held, genes=("hp_frequency_x", "force_scale_x")):
    body = (
        f'dt = 0.002\n[controller]\ntype = "ctc"\n[cueing]\nmanoeuvres = {json.dumps(tuned)}\n'
        f"holdout = {json.dumps(held)}\ngenes = {json.dumps(list(genes))}\n"
        "[tuning]\npopulation = 4\ngenerations = 1\n"
    )
    p = tmp_path / "c.toml"
    p.write_text(body)
    return str(p)


def test_two_motion_files_of_one_name_are_two_manoeuvres(tmp_path, capsys):
    """The motion cache and the problem were keyed by file name: a held-out turn.csv from
    another folder got the tuned-on one's samples, and the report said "generalises"."""
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    tuned = str(_motion(push=1.5).to_csv(tmp_path / "a" / "turn.csv"))
    held = str(_motion(push=-0.7).to_csv(tmp_path / "b" / "turn.csv"))
    assert ct.motion_file_name(tuned) != ct.motion_file_name(held)
    jsb = ct.motion_file_name("f16/doublet")
    assert jsb == "f16_doublet.csv" != ct.motion_file_name(str(tmp_path / "f16_doublet.csv"))
    out = tmp_path / "run"
    argv = ["tune", "--scenario", _scenario(tmp_path, [tuned], [held]), "--out", str(out)]
    assert main([*argv, "--no-progress", "--no-plots"]) == 0, capsys.readouterr()
    rows = json.loads((out / "cueing_report.json").read_text())["manoeuvres"]
    assert [r["role"] for r in rows] == ["tuned on", "held out"]
    assert [r["name"] for r in rows] == [tuned, held]  # each named by its path
    assert rows[0]["default"]["cost"] != rows[1]["default"]["cost"]  # two motions, two costs
    for r, path in zip(rows, (tuned, held)):
        assert (
            r["default"]["cost"] == cu.cue(cu.AircraftMotion.from_csv(path), dt=0.002).metrics.cost
        )
    assert len(list((out / "motions").glob("*.csv"))) == 2


def test_a_resumed_tune_refuses_an_edited_held_out_motion(tmp_path, capsys):
    tuned = str(_motion(push=1.5).to_csv(tmp_path / "surge.csv"))
    held = str(_motion(push=-0.7).to_csv(tmp_path / "back.csv"))
    out = tmp_path / "run"
    argv = ["tune", "--scenario", _scenario(tmp_path, [tuned], [held]), "--out", str(out)]
    assert main([*argv, "--no-progress", "--no-plots"]) == 0, capsys.readouterr()
    cached = out / "motions" / ct.motion_file_name(held)
    edited = cu.AircraftMotion.from_csv(cached)
    edited.specific_force[:, 0] *= 2.0
    edited.to_csv(cached)
    resume = ["tune", "--resume", str(out), "--generations", "2", "--no-progress", "--no-plots"]
    assert main(resume) == 2
    err = capsys.readouterr().err
    assert cached.name in err and "not the one the run started with" in err


# --- values that were coerced silently -----------------------------------------------------------


def test_values_are_refused_rather_than_coerced():
    p = hp.Platform()
    traj = hp.trajectory("path1")
    genes = np.tile(hp.CTC(p, [60.0] * 6, [900.0] * 6).genes, (2, 1))
    batch = dict(t_span=0.01)
    with pytest.raises(ValueError, match="lanes must be -1"):
        hp.simulate_batch(p, p, "ctc", traj, genes, lanes=-2, **batch)
    with pytest.raises(TypeError, match=r"lanes must be a whole number, got float 2\.5"):
        hp.simulate_batch(p, p, "ctc", traj, genes, lanes=2.5, **batch)
    with pytest.raises(TypeError, match="threads must be a whole number"):
        hp.simulate_batch(p, p, "ctc", traj, genes, threads=1.5, **batch)
    with pytest.raises(TypeError, match=r"memberships must be a whole number, got float 2\.9"):
        hp.NeuroFuzzy(p, [60.0] * 6, [900.0] * 6, memberships=2.9)
    with pytest.raises(ValueError, match="threads must be >= 1, got 0"):
        CueingProblem([_motion()], genes=["hp_frequency_x"], threads=0)
    bools = [
        (lambda: setattr(p, "platform_mass", True), "platform_mass must be a number, got bool"),
        (lambda: cu.ClassicalWashout(tilt_limit=True), "washout.tilt_limit must be a number"),
        (lambda: cu.ClassicalWashout(hp_break=True), "washout.hp_break must be a number"),
        (
            lambda: hp.CTC(p, [True] * 6, [900.0] * 6),
            "kv must be an array of numbers, got booleans",
        ),
        (lambda: hp.Pilot(delay=True), "delay must be a number, got bool"),
        (lambda: setattr(p, "limits", {"torque_max": True}), "limits.torque_max must be a number"),
    ]
    for f, match in bools:
        with pytest.raises((TypeError, ValueError), match=match):
            f()
    assert p.platform_mass == 1.5


def test_a_one_element_array_is_not_a_number():
    """A one-element array was taken as a number (and a washout field's one value broadcast to
    its three axes); a three-element array was refused as "not a real number"."""
    p, w = hp.Platform(), cu.ClassicalWashout()
    for f, match in [
        (lambda: setattr(p, "platform_mass", np.array([2.0])), r"got an array of shape \(1,\)"),
        (lambda: setattr(w, "tilt_limit", np.array([0.1])), r"got an array of shape \(1,\)"),
        (lambda: setattr(w, "hp_frequency", np.array([3.0])), r"shape \(3,\), got shape \(1,\)"),
    ]:
        with pytest.raises((TypeError, ValueError), match=match):
            f()
    assert p.platform_mass == 1.5 and w.tilt_limit == cu.ClassicalWashout().tilt_limit
    w.hp_frequency = np.array([3.0, 4.0, 5.0])  # an array of the field's shape
    w.force_scale = np.float64(0.5)  # a NumPy number stands for the three axes
    assert w.hp_frequency.tolist() == [3.0, 4.0, 5.0] and w.force_scale.tolist() == [0.5] * 3
    p.platform_mass = np.float64(2.0)
    assert p.platform_mass == 2.0


def test_wrong_types_are_named_type_errors_not_binding_dumps():
    for f, match in [
        (lambda: hp.Platform.preset(3), "name must be a str, got int"),
        (lambda: hp.Preset(None), "name must be a str, got NoneType"),
        (lambda: hp.trajectory(3), "name must be a str, got int"),
        (lambda: setattr(cu.ClassicalWashout(), "tilt_limit", "x"), "washout.tilt_limit must be"),
        (lambda: hp.Pilot(lag="x"), "lag must be a number, got str"),
    ]:
        with pytest.raises(TypeError, match=match) as e:
            f()
        assert "incompatible" not in str(e.value)
