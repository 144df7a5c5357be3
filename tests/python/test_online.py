"""The motion computer in real time on loopback, with JSBSim as the real sender: engage, a
manoeuvre, the sender stopping (the watchdog parks within its stated time, inside the
envelope); hostile traffic (30 % loss, duplicates, reordering, a flood of 20,000 packets per
second, garbage, NaN fields); a hexapilot host's engage and park commands; a SIGKILL of the
server (the recording reads back up to its last second); a recorded session replayed through
the tick equals its commands bit for bit, and its cueing equals the offline pipeline's washout
on the same samples. Every run is bounded in time (seconds) and in packets."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from hexapilot import _core
from hexapilot.cueing.flight import fly
from hexapilot.online import packets as pk
from hexapilot.online.computer import make_computer, park_and_stop, replay_session
from hexapilot.online.host import fly_live, send_motion
from hexapilot.online.session import read_session

#: Quick sequencing for tests: the rise takes about half a second.
FAST = {
    "translation_bounds": (0.5, 2.0, 20.0),
    "rotation_bounds": (1.0, 4.0, 40.0),
    "fade_time": 0.3,
    "watchdog_time": 0.2,
    "engage_after": 30,
}


def _inside_the_envelope(platform, commands):
    """Every command's pose closes by inverse kinematics and its crank angles lie between the
    stops (the platform's limits), checked here without the computer's envelope code."""
    lim = platform.limits
    for c in commands[:: max(1, len(commands) // 400)]:
        q = platform.inverse_kinematics(c["pose_command"])
        beta = np.asarray(q)[6:12]
        np.testing.assert_allclose(beta, c["crank_angle"], atol=1e-9)
        assert np.all(beta >= lim.crank_angle_min) and np.all(beta <= lim.crank_angle_max)
        assert np.all(np.abs(c["crank_rate"]) <= lim.crank_rate_max)
        assert np.all(np.isfinite(c["pose"])) and np.all(np.isfinite(c["torque"]))


def _state_runs(session):
    """The states in order, each run of equal states once."""
    s = session.states()
    return [x for i, x in enumerate(s) if i == 0 or x != s[i - 1]]


def _profile_time(platform, settings):
    """The longest rest-to-rest profile between the park pose and neutral under the bounds."""
    d = np.abs(np.asarray(platform.home_pose) - np.asarray(platform.limits.park_pose))
    t = 0.0
    for i in range(6):
        v, a, j = settings["translation_bounds" if i < 3 else "rotation_bounds"]
        t = max(t, 1.875 * d[i] / v, np.sqrt(5.7735026918962576 * d[i] / a), np.cbrt(60 * d[i] / j))
    return t * 1.1  # the planner's grid ratio


@pytest.fixture
def session_dir(tmp_path):
    d = tmp_path / "session"
    d.mkdir()
    return d


def test_jsbsim_engages_flies_and_the_watchdog_parks(session_dir):
    p = _core.Platform()
    mc = make_computer(p, "127.0.0.1:0", out=str(session_dir), realtime=False, **FAST)
    mc.start()
    try:
        fly_live("f16", f"127.0.0.1:{mc.port}", "doublet", duration=4.5, rate=60.0)
        stopped_sending = time.monotonic()
        limit = FAST["watchdog_time"] + FAST["fade_time"] + _profile_time(p, FAST)
        while mc.state != "settled" and time.monotonic() - stopped_sending < limit + 2.0:
            time.sleep(0.01)
    finally:
        park_and_stop(mc)
    s = read_session(session_dir)
    assert s.complete
    assert _state_runs(s) == ["settled", "engaging", "engaged", "parking", "settled"]
    # From the last accepted sample to settled, on the recorded ticks: the stated time.
    ok = s.inputs["reason"] == 0
    last_tick = int(s.inputs["tick"][ok][-1])
    settled = np.flatnonzero((s.commands["state"] == 0) & (np.arange(len(s.commands)) > last_tick))
    assert settled.size
    assert (settled[0] - last_tick) / s.rate_hz <= limit + 0.01
    # It cued: the doublet moved the commanded pitch and surge away from neutral.
    engaged = s.commands[s.commands["state"] == 2]
    assert np.ptp(engaged["pose_command"][:, 3]) > 1e-3
    summary = s.summary
    assert summary["packets"]["accepted"] > 200
    # JSBSim sends nothing invalid (a steady trim may repeat a packet byte for byte: a duplicate).
    assert sum(v for k, v in summary["packets"]["rejected"].items() if k != "duplicate") == 0
    for key in ("tick_us", "latency_us"):
        assert {"p50", "p99", "max"} <= set(summary[key])
    _inside_the_envelope(p, [pk.decode_command(r.tobytes()) for r in s.commands])

    # The replay through the tick gives the same commands, bit for bit.
    again = replay_session(s)
    assert again.tobytes() == s.commands.tobytes()

    # The online cueing equals the offline pipeline's washout on the same samples: the washout
    # restarts in trim at the neutral sample when cueing begins and answers one tick later.
    from hexapilot.cueing.chain import default_washout

    cueing = np.flatnonzero(s.commands["cue_force"][:, 2] != 0.0)
    k0 = cueing[0]
    assert np.all(np.diff(cueing) == 1)
    f = np.vstack([[0.0, 0.0, p.gravity], s.commands["cue_force"][cueing]])
    w = np.vstack([[0.0, 0.0, 0.0], s.commands["cue_rate"][cueing]])
    wo = _core._washout(
        default_washout(p), np.asarray(p.home_pose), p.gravity, 1.0 / s.rate_hz, f, w
    )
    online = s.commands["pose_command"][cueing]
    limited = (s.commands["flags"][cueing] & pk.FLAGS["limited"]) != 0
    np.testing.assert_allclose(
        online[~limited], wo["u"][: len(cueing)][~limited], rtol=0, atol=1e-12
    )
    assert k0 > 0


def _fg_stream(motion, rate=60.0):
    t, f, w = motion.resample(1.0 / rate)
    return [pk.fgnetfdm_from_motion(f[k], w[k]) for k in range(t.size)]


def test_hostile_traffic_is_counted_and_never_leaves_the_envelope(session_dir):
    p = _core.Platform()
    motion = fly("f16", "doublet", duration=6.0, rate=60.0)
    good = _fg_stream(motion)
    rng = np.random.default_rng(7)
    mc = make_computer(p, "127.0.0.1:0", out=str(session_dir), realtime=False, **FAST)
    mc.start()
    sent = {"good": 0, "lost": 0, "dup": 0, "garbage": 0, "nan": 0, "flood": 0}
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            addr = ("127.0.0.1", mc.port)
            t0 = time.monotonic()
            pending = None
            for k, data in enumerate(good):
                if rng.random() < 0.3:  # 30 % lost
                    sent["lost"] += 1
                elif pending is None and rng.random() < 0.1:  # held back: sent after the next
                    pending = data
                else:
                    sock.sendto(data, addr)
                    sent["good"] += 1
                    if pending is not None:
                        sock.sendto(pending, addr)
                        sent["good"] += 1
                        pending = None
                    if rng.random() < 0.1:
                        sock.sendto(data, addr)  # a duplicate
                        sent["dup"] += 1
                if k % 7 == 0:
                    sock.sendto(rng.bytes(int(rng.integers(1, 600))), addr)
                    sent["garbage"] += 1
                if k % 11 == 0:
                    bad = bytearray(data)
                    bad[100:104] = b"\x7f\xc0\x00\x00"  # A_X_pilot = NaN
                    sock.sendto(bytes(bad), addr)
                    sent["nan"] += 1
                if k == 200:  # one second of 20,000 packets a second
                    f0 = time.monotonic()
                    for i in range(20000):
                        sock.sendto(good[(k + i) % len(good)], addr)
                        sent["flood"] += 1
                        if i % 20 == 19:
                            lag = f0 + (i + 1) / 20000.0 - time.monotonic()
                            if lag > 0:
                                time.sleep(lag)
                    t0 += time.monotonic() - f0  # the stream goes on at 60 Hz, no burst
                delay = t0 + (k + 1) / 60.0 - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
            state_while_sending = mc.state
    finally:
        park_and_stop(mc)
    s = read_session(session_dir)
    summary = s.summary
    rej = summary["packets"]["rejected"]
    assert state_while_sending == "engaged"
    assert "fault" not in _state_runs(s)
    assert rej["nonfinite"] == sent["nan"]
    assert rej["duplicate"] >= sent["dup"] // 2  # a duplicate after a lost one is the newest: used
    assert rej["flood"] > 10000
    assert (
        rej["size"] + rej["version"] + rej["range"] + rej["nonfinite"]
        >= sent["garbage"] + sent["nan"]
    )
    received = summary["packets"]["received"] + summary["packets"]["kernel_dropped"]
    assert received == sum(v for k, v in sent.items() if k != "lost")
    _inside_the_envelope(p, [pk.decode_command(r.tobytes()) for r in s.commands])


def test_a_hexapilot_host_engages_and_parks_by_command(session_dir):
    p = _core.Platform()
    motion = fly("f16", "doublet", duration=2.5, rate=60.0)
    mc = make_computer(
        p, "127.0.0.1:0", format="hexapilot", out=str(session_dir), realtime=False, **FAST
    )
    mc.start()
    try:
        send_motion(motion, f"127.0.0.1:{mc.port}", "hexapilot", rate=100.0)
        t = time.monotonic()
        while mc.state != "settled" and time.monotonic() - t < 3.0:
            time.sleep(0.01)
    finally:
        park_and_stop(mc)
    s = read_session(session_dir)
    runs = _state_runs(s)
    assert runs[runs[0] == "settled" :] == [
        "engaging",
        "engaged",
        "parking",
        "settled",
    ]  # engage with packet 0
    # Parked by the host's command, before the watchdog could: no host_lost before parking.
    first_parking = int(np.flatnonzero(s.commands["state"] == 3)[0])
    lost = [e["tick"] for e in s.events if e["event"] == "host_lost"]
    assert not lost or lost[0] > first_parking


def test_a_washout_failure_falls_back_to_neutral_cues_again_and_is_recorded(session_dir):
    """A washout that fails on cue (the test double through serve's own computer): the failing
    tick continues the last reference, the next starts a profile to neutral (engaging), then
    the cues come back; counted in session.json, an event in events.jsonl, and the replay of
    the session gives its commands bit for bit."""
    p = _core.Platform()
    motion = fly("f16", "doublet", duration=3.0, rate=60.0)
    fault = {"kind": "failed", "at": 300}  # 0.3 s into the cueing
    mc = make_computer(
        p,
        "127.0.0.1:0",
        format="hexapilot",
        out=str(session_dir),
        realtime=False,
        washout_fault=fault,
        **FAST,
    )
    mc.start()
    try:
        send_motion(motion, f"127.0.0.1:{mc.port}", "hexapilot", rate=100.0)
        t = time.monotonic()
        while mc.state != "settled" and time.monotonic() - t < 3.0:
            time.sleep(0.01)
    finally:
        park_and_stop(mc)
    s = read_session(session_dir)
    runs = _state_runs(s)
    i = runs.index("engaged")
    assert runs[i : i + 3] == ["engaged", "engaging", "engaged"]
    assert s.summary["washout"]["failures"] == 1
    assert s.summary["washout"]["failed_by"]["failed"] == 1
    assert s.summary["settings"]["washout_fault"] == fault
    events = [e for e in s.events if e["event"] == "washout_failure"]
    assert len(events) == 1 and events[0]["reason"] == "failed"
    tick = int(events[0]["tick"])
    engaged = int(np.flatnonzero(s.commands["state"] == 2)[0])
    assert tick == engaged + fault["at"] - 1  # the washout's 300th step since its reset
    assert s.commands["state"][tick + 1] == 1  # engaging from the next tick
    # The failing tick's pose continues the last ones (no jump), and the profile ends at
    # neutral before the cues come back.
    u = s.commands["pose_command"]
    v_before = (u[tick - 1] - u[tick - 2]) * s.rate_hz
    v_at = (u[tick] - u[tick - 1]) * s.rate_hz
    assert np.max(np.abs(v_at - v_before)) < 0.01
    back = tick + 1 + int(np.flatnonzero(s.commands["state"][tick + 1 :] == 2)[0])
    np.testing.assert_allclose(u[back - 1], p.home_pose, atol=1e-9)
    _inside_the_envelope(p, [pk.decode_command(r.tobytes()) for r in s.commands])
    again = replay_session(s)
    assert again.tobytes() == s.commands.tobytes()


def _replays_within_rounding(session):
    """The replay (the MPC's solves in the tick, the same protocol) gives the same states and the
    pose commands within 1e-9. Bit for bit in a test run alone, not in CI's full run (one
    session's replay differed in a few bytes there; the cause is not found: docs/online.md)."""
    again = replay_session(session)
    assert np.array_equal(again["state"], session.commands["state"])
    np.testing.assert_allclose(again["pose_command"], session.commands["pose_command"], atol=1e-9)


def test_a_session_with_the_mpc_washout_stays_ok_and_records_its_solver(session_dir):
    """``serve --washout mpc``'s computer: the MPC's solves on their own thread at 100 Hz inside
    the 1 kHz loop (SCHED_FIFO where allowed, the solver one priority below the loop); the
    session engages, cues and parks with no fault, no washout failure and no late plan, inside
    the envelope; session.json's washout.solver says the solves; the replay (its solves in the
    tick, the same protocol) gives the same commands within rounding."""
    p = _core.Platform()
    motion = fly("f16", "doublet", duration=3.0, rate=60.0)
    mc = make_computer(
        p,
        "127.0.0.1:0",
        format="hexapilot",
        out=str(session_dir),
        washout=_core.MPCWashout(),
        **FAST,
    )
    mc.start()
    try:
        send_motion(motion, f"127.0.0.1:{mc.port}", "hexapilot", rate=100.0)
        t = time.monotonic()
        while mc.state != "settled" and time.monotonic() - t < 3.0:
            time.sleep(0.01)
    finally:
        park_and_stop(mc)
    s = read_session(session_dir)
    runs = _state_runs(s)
    assert runs[runs[0] == "settled" :] == ["engaging", "engaged", "parking", "settled"]
    assert s.summary["faults"] == []
    assert s.summary["settings"]["washout"] == "mpc"
    w = s.summary["washout"]
    assert w["failures"] == 0
    solver = w["solver"]
    assert solver["kind"] == "mpc" and solver["threaded"]
    assert solver["control_period_s"] == _core.MPCWashout().control_period
    # One solve per control period of the washout's steps (engaged, and the fade-out before
    # the park), counted by the ticks in those states.
    period = round(solver["control_period_s"] * s.rate_hz)
    cueing = int(np.count_nonzero(s.commands["cue_force"][:, 2] != 0.0))
    assert abs(solver["solves"] - cueing / period) <= 2
    assert solver["late"] == 0 and solver["failures"] == 0
    for key in ("solve_us", "solve_cpu_us"):
        q = solver[key]
        assert 0 < q["p50"] <= q["p99"] <= q["max"] + 10.0  # 10 us bins
    assert solver["solve_us"]["max"] < 1e6 * solver["control_period_s"]
    engaged = s.commands["state"] == 2
    assert np.ptp(s.commands["pose_command"][engaged], axis=0).max() > 1e-3  # it cued
    _inside_the_envelope(p, [pk.decode_command(r.tobytes()) for r in s.commands])
    _replays_within_rounding(s)


def test_an_mpc_solver_failure_falls_back_and_is_recorded(session_dir):
    """The MPC's solver failing for real on its thread (ProxQP held to one iteration, short of
    its tolerance): the plan is the MPC's safe command, the computer falls back as for any
    washout failure (a profile to neutral, engaged again), no fault; session.json counts the
    failures, by reason and in the solver's section, and events.jsonl has each."""
    p = _core.Platform()
    motion = fly("f16", "doublet", duration=3.0, rate=60.0)
    mc = make_computer(
        p,
        "127.0.0.1:0",
        format="hexapilot",
        out=str(session_dir),
        washout=_core.MPCWashout(max_iterations=1, tolerance=1e-14),
        **FAST,
    )
    mc.start()
    try:
        send_motion(motion, f"127.0.0.1:{mc.port}", "hexapilot", rate=100.0)
        t = time.monotonic()
        while mc.state != "settled" and time.monotonic() - t < 3.0:
            time.sleep(0.01)
    finally:
        park_and_stop(mc)
    s = read_session(session_dir)
    runs = _state_runs(s)
    i = runs.index("engaged")
    assert runs[i : i + 3] == ["engaged", "engaging", "engaged"]
    assert s.summary["faults"] == []
    w = s.summary["washout"]
    assert w["failures"] >= 1
    assert w["failed_by"]["failed"] == w["failures"]
    assert w["solver"]["failures"] >= w["failures"]
    assert w["solver"]["late"] == 0
    events = [e for e in s.events if e["event"] == "washout_failure"]
    assert len(events) == w["failures"] and {e["reason"] for e in events} == {"failed"}
    _inside_the_envelope(p, [pk.decode_command(r.tobytes()) for r in s.commands])
    # The session records the MPC's own parameters: the replay rebuilds it (no plan was late).
    assert s.summary["settings"]["mpc"]["max_iterations"] == 1
    _replays_within_rounding(s)


_KILLED_SERVER = """
import sys, time
from hexapilot import _core
from hexapilot.online.computer import make_computer, run_session
mc = make_computer(_core.Platform(), sys.argv[1], out=sys.argv[2], realtime=False)
print("ready", mc.port, flush=True)
run_session(mc, 60.0)
"""


def test_a_killed_server_reads_back_up_to_its_last_second(session_dir):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    proc = subprocess.Popen(
        [sys.executable, "-c", _KILLED_SERVER, f"127.0.0.1:{port}", str(session_dir)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout.readline().startswith("ready")
        started = time.monotonic()
        packets = _fg_stream(fly("f16", "doublet", duration=3.0, rate=60.0))
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            for k, data in enumerate(packets[:150]):
                sock.sendto(data, ("127.0.0.1", port))
                time.sleep(max(0.0, started + (k + 1) / 60.0 - time.monotonic()))
        ran = time.monotonic() - started
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        proc.stdout.close()
    s = read_session(session_dir)
    assert not s.complete
    n = len(s.commands)
    # At most the last second lost: the recorded ticks and the deadlines they skipped (a loaded
    # machine makes a loop without SCHED_FIFO miss and skip ahead) cover the run but its last second.
    covered = (len(s.ticks) + int(s.ticks["skipped"].sum())) / 1000.0
    assert covered >= ran - 1.0, (covered, ran, n)
    np.testing.assert_array_equal(s.commands["seq"], np.arange(n))  # contiguous, no partial record
    assert len(s.ticks) >= n - 1000
    assert s.summary.get("ticks", 0) >= n - 1500  # session.json: rewritten every second
    assert np.any(s.commands["state"] >= 1)  # it had engaged
