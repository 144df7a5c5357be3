"""The viewer without a browser: run folders read back (against the files the commands wrote
and closed forms), a session the motion computer recorded (against its commands read here with struct, its
rates against its poses), cut and broken sessions, refused or explained when they hold no motion, the legs' use of their limits
against the limits themselves, the colours, the charts' window, and `hexapilot view`'s bad
input (exit 2)."""

import json
import shutil
import socket
import struct

import numpy as np
import pytest
from recorded_session import record_session

import hexapilot as hp
from hexapilot import cueing as cu
from hexapilot.cli import main
from hexapilot.io import RunFolder, make_meta, write_json
from hexapilot.online.telemetry import HEAD_SERIES
from hexapilot.paper import paper_genes
from hexapilot.rotations import matrix_from_euler
from hexapilot.studies import runs
from hexapilot.viewer.charts import window
from hexapilot.viewer.legs import COLOURS, WARN, leg_colours, leg_use
from hexapilot.viewer.runfolder import BrokenRun, NotARunFolder, open_run_folder


@pytest.fixture(scope="module")
def cue_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cue")
    t = np.arange(0, 2, 0.01)
    f = np.column_stack([0.8 * np.sin(2 * t), 0.3 * np.sin(t), 9.81 + 0.5 * np.sin(3 * t)])
    w = np.column_stack([0.05 * np.sin(t), 0.03 * np.sin(2 * t), 0 * t])
    csv = cu.AircraftMotion(t, f, w).to_csv(tmp / "m.csv")
    out = tmp / "run"
    assert (
        main(["cue", "--csv", str(csv), "--out", str(out), "--no-plots", "--head", "0,0,0.3"]) == 0
    )
    return out


@pytest.fixture(scope="module")
def simulate_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "run"
    args = ["simulate", "--scenario", "path1", "--genes", "paper", "--t-span", "1"]
    assert main([*args, "--out", str(out), "--no-plots"]) == 0
    return out


def test_a_cue_run_reads_back_as_written(cue_run):
    replay = open_run_folder(cue_run)
    assert replay.command == "cue" and replay.message is None and list(replay.runs) == ["run"]
    m = replay.load()
    s = np.load(cue_run / "series.npz")
    for k in ("t", "u", "u_dot", "u_d", "tau"):
        np.testing.assert_array_equal(getattr(m, k), s[k])
    for k in HEAD_SERIES:
        np.testing.assert_array_equal(m.cues[k], s[k])
    assert m.platform.to_dict() == hp.Platform.preset("prototype").to_dict()
    np.testing.assert_array_equal(m.head, [0, 0, 0.3])
    assert m.reference == "aircraft" and m.notes == [] and m.duration == s["t"][-1]
    assert m.index(0.0) == 0 and m.index(1e9) == m.t.size - 1
    assert m.index(m.t[10] + 1e-9) == 10 and m.index(m.t[10] - 1e-9) == 9


def test_a_simulate_run_gets_the_head_motion_of_pure_heave(simulate_run):
    """path1 moves Z alone: at the head the specific force is (0, 0, g + Z_ddot) and the angular
    velocity zero, for the achieved pose (platform) and the commanded one (reference)."""
    m = open_run_folder(simulate_run).load()
    s = np.load(simulate_run / "series.npz")
    assert m.reference == "commanded" and m.t.size == s["t"].size
    assert np.ptp(s["u"][:, 2]) > 1e-3 and np.max(np.abs(s["u"][:, [0, 1, 3, 4, 5]])) < 1e-9
    g = hp.Platform.preset("prototype").gravity
    for name, acc in (("platform_force", s["u_ddot"]), ("aircraft_force", s["u_d_ddot"])):
        np.testing.assert_allclose(m.cues[name][:, 2], g + acc[:, 2], rtol=0, atol=1e-9)
        np.testing.assert_allclose(m.cues[name][:, :2], 0.0, atol=1e-9)
    for name in ("platform_rate", "aircraft_rate", "perceived_platform_rate"):
        np.testing.assert_allclose(m.cues[name], 0.0, atol=1e-9)
    # The otolith model's static gain K on a constant force: the first sample (steady state).
    np.testing.assert_allclose(
        m.cues["perceived_platform_force"][0, 2], 0.4 * m.cues["platform_force"][0, 2], rtol=1e-9
    )


def _reproduce_like(folder, sims):
    """A folder laid out as `hexapilot reproduce` lays it: manifest, series/NAME.npz."""
    meta = make_meta("reproduce", 1, {})
    with RunFolder(folder, meta) as run:
        for name, res in sims.items():
            runs.write_series(run.path, res, f"series/{name}", meta)
    return folder


def test_a_reproduce_folder_offers_each_run_on_its_scenario_s_plant(tmp_path):
    from hexapilot.scenario import load_scenario

    sims = {}
    for name, scenario in (("path2_ctc", "path2"), ("twist_ctc", "twist")):
        sc = load_scenario(scenario).with_overrides({"t_span": 0.3})
        sims[name] = runs.run_scenario(sc, "ctc", paper_genes("ctc", "path1"))
    replay = open_run_folder(_reproduce_like(tmp_path / "rep", sims))
    assert replay.command == "reproduce" and list(replay.runs) == ["path2_ctc", "twist_ctc"]
    m = replay.load("twist_ctc")
    np.testing.assert_array_equal(m.u, sims["twist_ctc"].u)
    assert m.title == "reproduce: twist_ctc"
    with pytest.raises(KeyError):
        replay.load("path9_ctc")


def test_not_a_run_folder_raises(tmp_path):
    with pytest.raises(NotARunFolder, match="does not exist"):
        open_run_folder(tmp_path / "nothing")
    (tmp_path / "f").write_text("x")
    with pytest.raises(NotARunFolder, match="is a file"):
        open_run_folder(tmp_path / "f")
    (tmp_path / "plain").mkdir()
    with pytest.raises(NotARunFolder, match=r"no manifest\.json"):
        open_run_folder(tmp_path / "plain")


def test_a_run_folder_without_motion_says_why(tmp_path):
    folder = tmp_path / "tuned"
    with RunFolder(folder, make_meta("tune", 1, {})) as run:
        write_json(run.path("best.json"), {"genes": [1, 2]})
    replay = open_run_folder(folder)
    assert replay.runs == {} and "hexapilot tune" in replay.message
    assert "records no motion" in replay.message
    with pytest.raises(BrokenRun, match="records no motion"):
        replay.load()


@pytest.fixture(scope="module")
def session_run(tmp_path_factory):
    return record_session(tmp_path_factory.mktemp("serve") / "session")


def _recorded(raw: bytes, tick: int, offset: int, n: int) -> np.ndarray:
    """n doubles of tick ``tick``'s command at ``offset`` (docs/online.md's layout, read here
    with struct)."""
    return np.array(struct.unpack_from(f"<{n}d", raw, COMMAND_BYTES * tick + offset))


#: The command packet's size and its fields' offsets (docs/online.md, "The command stream").
COMMAND_BYTES = 608
OFFSETS = {
    "time": (24, 1),
    "torque": (128, 6),
    "pose_command": (176, 6),
    "pose": (224, 6),
    "pose_rate": (272, 6),
    "aircraft_force": (416, 3),
    "platform_rate": (488, 3),
    "perceived_platform_force": (560, 3),
}


def test_a_recorded_session_is_replayed_from_its_own_records(session_run):
    replay = open_run_folder(session_run)
    assert replay.message is None and replay.command == "serve" and list(replay.runs) == ["session"]
    m = replay.load()
    raw = (session_run / "commands.bin").read_bytes()
    n = len(raw) // COMMAND_BYTES
    assert n > 2000 and m.notes == []  # a complete session of a few seconds at 1 kHz
    # Every 5th tick and the last (200 Hz of a 1 kHz session), each the recorded command.
    ticks = np.rint(m.t * 1000).astype(int)
    assert ticks[0] == 0 and ticks[-1] == n - 1 and np.all(np.diff(ticks[:-1]) == 5)
    for k in (0, len(ticks) // 3, len(ticks) // 2, len(ticks) - 1):
        tick = int(ticks[k])
        assert _recorded(raw, tick, *OFFSETS["time"])[0] == m.t[k]
        for name, got in (
            ("pose", m.u[k]),
            ("pose_rate", m.u_dot[k]),
            ("pose_command", m.u_d[k]),
            ("torque", m.tau[k]),
            ("aircraft_force", m.cues["aircraft_force"][k]),
            ("platform_rate", m.cues["platform_rate"][k]),
            ("perceived_platform_force", m.cues["perceived_platform_force"][k]),
        ):
            np.testing.assert_array_equal(got, _recorded(raw, tick, *OFFSETS[name]), err_msg=name)
    # The platform session.json records (the prototype), the state of every sample and the
    # session's events, the state changes marked.
    assert m.platform.to_dict() == hp.Platform.preset("prototype").to_dict()
    runs = [x for i, x in enumerate(m.states) if i == 0 or x != m.states[i - 1]]
    changes = ["engaging", "engaged", "parking", "settled"]  # engaging with packet 0, or after
    assert runs[runs[0] == "settled" :] == changes
    marked = [(t, what) for t, what, mark in m.events if mark]
    assert [w for _, w in marked] == [f"state {x}" for x in ["settled", *changes]]
    assert marked[0][0] == 0.0  # the state it started in
    for (t, what), state in zip(marked[1:], changes):
        first = m.t[np.flatnonzero(m.states == state)[0]]  # its first sample, 5 ms apart
        assert t <= first < t + 0.0051, what
    # The platform's angular velocity at the head is its pose's: skew(w) = R^T dR/dt, with dR/dt
    # by central differences along the pose's rate.
    engaged = np.flatnonzero(m.states == "engaged")
    assert np.ptp(m.u[engaged, 3]) > 1e-3  # the doublet pitched the platform
    h = 1e-6
    for k in engaged[:: max(1, engaged.size // 20)]:
        u, ud = m.u[k], m.u_dot[k]
        dr = (matrix_from_euler((u + h * ud)[3:]) - matrix_from_euler((u - h * ud)[3:])) / (2 * h)
        skew = matrix_from_euler(u[3:]).T @ dr
        w = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
        np.testing.assert_allclose(m.cues["platform_rate"][k], w, atol=1e-6)


def _session_copy(session_run, tmp_path, name):
    d = tmp_path / name
    shutil.copytree(session_run, d)
    return d


def test_a_cut_or_broken_session_says_what_it_lacks(session_run, tmp_path):
    # Killed mid-write: a partial last record and no session.json; shown up to its last whole
    # tick, the platform from the manifest's --platform, and the page says so.
    d = _session_copy(session_run, tmp_path, "killed")
    raw = (d / "commands.bin").read_bytes()
    whole = len(raw) // COMMAND_BYTES // 2
    (d / "commands.bin").write_bytes(raw[: whole * COMMAND_BYTES + 100])
    (d / "session.json").unlink()
    m = open_run_folder(d).load()
    assert m.duration == pytest.approx((whole - 1) / 1000)
    assert m.platform.to_dict() == hp.Platform.preset("prototype").to_dict()
    assert "did not end cleanly" in m.notes[0] and f"{m.duration:.2f} s" in m.notes[0]
    # Broken: each says what.
    cases = {
        "garbled": (lambda d: _garble(d), r"commands\.bin does not read: command packet 3"),
        "empty": (lambda d: (d / "commands.bin").write_bytes(b""), r"holds 0 tick"),
        "gone": (lambda d: (d / "commands.bin").unlink(), r"commands\.bin .* is missing"),
        "nan": (lambda d: _nan_pose(d, 700), r"pose is not finite at 0\.700 s"),
        "unknown": (lambda d: _no_platform(d), r"the session's mechanism is unknown"),
    }
    for name, (spoil, words) in cases.items():
        d = _session_copy(session_run, tmp_path, name)
        spoil(d)
        with pytest.raises(BrokenRun, match=words):
            open_run_folder(d).load()


def _garble(d):
    raw = bytearray((d / "commands.bin").read_bytes())
    raw[3 * COMMAND_BYTES : 3 * COMMAND_BYTES + 4] = b"JUNK"
    (d / "commands.bin").write_bytes(bytes(raw))


def _nan_pose(d, tick):
    raw = bytearray((d / "commands.bin").read_bytes())
    struct.pack_into("<d", raw, COMMAND_BYTES * tick + OFFSETS["pose"][0] + 8, float("nan"))
    (d / "commands.bin").write_bytes(bytes(raw))


def _no_platform(d):
    (d / "session.json").unlink()
    m = json.loads((d / "manifest.json").read_text())
    del m["meta"]["parameters"]["platform"]
    (d / "manifest.json").write_text(json.dumps(m))


def test_broken_run_folders_say_what_is_broken(tmp_path, cue_run):
    import shutil

    bad = tmp_path / "manifest"
    bad.mkdir()
    (bad / "manifest.json").write_text("{not json")
    assert "manifest.json does not read" in open_run_folder(bad).message

    def broken_copy(name):
        d = tmp_path / name
        shutil.copytree(cue_run, d)
        return d

    d = broken_copy("no_series")
    (d / "series.npz").unlink()
    with pytest.raises(BrokenRun, match=r"series\.npz is missing"):
        open_run_folder(d).load()
    d = broken_copy("garbled")
    (d / "series.npz").write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(BrokenRun, match=r"series\.npz does not read"):
        open_run_folder(d).load()
    d = broken_copy("nan")
    s = dict(np.load(d / "series.npz"))
    s["u"][5, 2] = np.nan
    np.savez(d / "series.npz", **s)
    with pytest.raises(BrokenRun, match="u has values that are not finite"):
        open_run_folder(d).load()
    d = broken_copy("lost_platform")
    m = json.loads((d / "manifest.json").read_text())
    m["meta"]["parameters"]["platform"] = "gone.toml"
    (d / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(BrokenRun, match=r"'gone\.toml', which is neither a preset"):
        open_run_folder(d).load()


def test_a_failed_run_is_shown_with_its_status(tmp_path, cue_run):
    import shutil

    d = tmp_path / "failed"
    shutil.copytree(cue_run, d)
    m = json.loads((d / "metrics.json").read_text())
    m.update(status="workspace", message="workspace at t = 1.2 s: z ran out")
    (d / "metrics.json").write_text(json.dumps(m))
    man = json.loads((d / "manifest.json").read_text())
    man["status"] = "failed"
    (d / "manifest.json").write_text(json.dumps(man))
    notes = open_run_folder(d).load().notes
    assert notes[0] == "the run folder's manifest says 'failed'"
    assert "status workspace: workspace at t = 1.2 s: z ran out" in notes[1]


# --- legs ----------------------------------------------------------------------------------


def test_leg_use_is_zero_at_home_at_rest_without_torque():
    p = hp.Platform.preset("prototype")
    use, _ = leg_use(p, p.home_pose, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(use, 0, atol=1e-12)


def test_leg_use_of_torque_and_rate_alone_names_the_limit():
    p = hp.Platform.preset("prototype")
    tau_max = p.limits.torque_max
    tau = np.array([0, 0, 0.5, 0, -0.75, 0]) * tau_max
    use, nearest = leg_use(p, p.home_pose, np.zeros(6), tau)
    np.testing.assert_allclose(use, np.abs(tau) / tau_max, atol=1e-12)
    assert nearest[2] == nearest[4] == "torque"
    # A heave rate: every crank turns at beta_dot = (d beta / dZ) Z_dot, by finite differences.
    h, v = 1e-6, 0.05
    du = np.zeros(6)
    du[2] = h
    dbeta = (
        p.inverse_kinematics(p.home_pose + du)[6:12] - p.inverse_kinematics(p.home_pose - du)[6:12]
    ) / (2 * h)
    ud = np.zeros(6)
    ud[2] = v
    use, nearest = leg_use(p, p.home_pose, ud, np.zeros(6))
    np.testing.assert_allclose(use, np.abs(dbeta * v) / p.limits.crank_rate_max, rtol=1e-6)
    assert nearest == ["crank rate"] * 6


def test_leg_use_of_a_rod_end_against_the_angle_between_rods():
    """A pure yaw turns the platform's rod ends: the upper end's misalignment is the angle
    between the rod at the pose and at home, both in the platform's frame, from the joints'
    positions (geometry) alone; a leg's use is at least that over rod_angle_max."""
    from hexapilot.geometry import geometry
    from hexapilot.rotations import matrix_from_euler

    p = hp.Platform.preset("prototype")
    home = np.asarray(p.home_pose, float)
    u = home.copy()
    u[5] = 0.15

    def rods_in_platform(pose):
        g = geometry(p, pose)
        r = (g["platform"] - g["crank_tips"]) @ matrix_from_euler(pose[3:6])
        return r / np.linalg.norm(r, axis=1, keepdims=True)

    a, b = rods_in_platform(u), rods_in_platform(home)
    upper = np.arccos(np.clip(np.einsum("ij,ij->i", a, b), -1, 1))
    use, _ = leg_use(p, u, np.zeros(6), np.zeros(6))
    assert np.all(use >= upper / p.limits.rod_angle_max - 1e-7)
    assert use.max() > 0.05


def test_leg_use_outside_the_workspace_raises():
    p = hp.Platform.preset("prototype")
    with pytest.raises(hp.WorkspaceError):
        leg_use(p, p.home_pose + np.r_[0, 0, 3 * p.radius, 0, 0, 0], np.zeros(6), np.zeros(6))


def test_leg_colours_go_green_yellow_red():
    c = leg_colours([0.0, WARN / 2, WARN, (1 + WARN) / 2, 1.0, 3.0])
    np.testing.assert_array_equal(c[0], COLOURS[0])
    np.testing.assert_array_equal(c[1], np.round((COLOURS[0] + COLOURS[1]) / 2))
    np.testing.assert_array_equal(c[2], COLOURS[1])
    np.testing.assert_array_equal(c[3], np.round((COLOURS[1] + COLOURS[2]) / 2))
    np.testing.assert_array_equal(c[4], COLOURS[2])
    np.testing.assert_array_equal(c[5], COLOURS[2])
    assert c.dtype == np.uint8


# --- charts --------------------------------------------------------------------------------


def test_window_picks_the_last_span_evenly_newest_included():
    t = np.arange(0, 20, 0.001)
    w = window(t, 15.0, span=10.0, points=300)
    assert w.size <= 300 and t[w[-1]] == pytest.approx(15.0) and t[w[0]] > 5.0 - 1e-9
    assert t[w[0]] < 5.0 + 10.0 / 299 + 1e-9 and np.all(np.diff(w) == w[1] - w[0])
    assert window(t, 0.0).size == 2 and window(t[:1], 0.0).size == 1
    np.testing.assert_array_equal(window(t[:50], 0.040, points=300), np.arange(41))


# --- hexapilot view: bad input ------------------------------------------------------------


def test_view_refuses_what_is_not_a_run_folder(tmp_path, capsys):
    assert main(["view", str(tmp_path), "--no-browser", "--port", "0"]) == 2
    assert "is not a hexapilot run folder (no manifest.json)" in capsys.readouterr().err
    assert main(["view", "--no-browser"]) == 2
    assert "give a RUN_FOLDER to replay or --live HOST:PORT" in capsys.readouterr().err
    assert main(["view", str(tmp_path), "--live", "127.0.0.1:1", "--no-browser"]) == 2
    assert main(["view", "--live", "nowhere", "--no-browser"]) == 2
    assert "--live must be HOST:PORT" in capsys.readouterr().err


def test_view_refuses_a_port_in_use(simulate_run, capsys):
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    try:
        port = s.getsockname()[1]
        assert main(["view", str(simulate_run), "--no-browser", "--port", str(port)]) == 2
        assert f"port {port} on 127.0.0.1 is in use" in capsys.readouterr().err
    finally:
        s.close()


def test_view_live_with_nothing_behind_the_address(capsys):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    code = main(
        ["view", "--live", f"127.0.0.1:{port}", "--no-browser", "--port", "0", "--wait", "1.5"]
    )
    err = capsys.readouterr().err
    assert code == 2, err
    assert f"--live 127.0.0.1:{port}: no answer within 1.5 s" in err
    assert "nothing listens there" in err


def test_view_of_a_run_without_motion_says_so_and_exits_2(tmp_path, capsys):
    folder = tmp_path / "tuned"
    with RunFolder(folder, make_meta("tune", 1, {})) as run:
        write_json(run.path("best.json"), {"genes": [1, 2]})
    assert main(["view", str(folder), "--no-browser", "--port", "0", "--duration", "0.5"]) == 2
    captured = capsys.readouterr()
    assert "serving http://127.0.0.1:" in captured.out
    assert "written by `hexapilot tune`, which records no motion" in captured.err


def test_a_washout_failure_event_reads_in_words():
    from hexapilot.viewer.runfolder import _event_text

    text = _event_text({"event": "washout_failure", "reason": "late", "failures": 1})
    assert text.startswith("washout failure (late)")
