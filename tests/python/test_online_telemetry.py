"""The motion computer's telemetry end (online/telemetry_server.py) against the viewers' own
decoder and subscriber (online/telemetry.py, docs/online.md "Telemetry"): what a viewer gets
from a running computer, at the rate it asked for and never more, and the refusals."""

from __future__ import annotations

import socket
import time

import numpy as np
import pytest

from hexapilot import _core
from hexapilot.cueing.flight import fly
from hexapilot.online import telemetry as tm
from hexapilot.online.computer import make_computer
from hexapilot.online.host import send_motion
from hexapilot.online.telemetry_server import TelemetryServer

# The engage and park profiles' bounds (velocity, acceleration, jerk) raised so that a short
# session engages, as tests/python/test_online.py does.
FAST = {
    "translation_bounds": (0.5, 2.0, 20.0),
    "rotation_bounds": (1.0, 4.0, 40.0),
    "fade_time": 0.3,
    "watchdog_time": 0.2,
}


def _wait(predicate, timeout: float) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


@pytest.fixture
def computer():
    mc = make_computer(_core.Platform(), "127.0.0.1:0", format="hexapilot", realtime=False, **FAST)
    mc.start()
    yield mc
    mc.stop()


def test_a_viewer_gets_the_platform_and_frames_of_a_session_that_engages(computer):
    platform = _core.Platform()
    frames = []
    with TelemetryServer(computer, platform, rate=30.0, watchdog_time=FAST["watchdog_time"]) as srv:
        sub = tm.TelemetrySubscriber(("127.0.0.1", srv.port), on_message=frames.append, rate=30.0)
        sub.start()
        try:
            assert _wait(lambda: sub.platform is not None and sub.received >= 3, 10.0)
            motion = fly("f16", "doublet", duration=2.5, rate=60.0)
            send_motion(motion, f"127.0.0.1:{computer.port}", "hexapilot", rate=100.0)
            assert _wait(lambda: sub.latest["state"] == "settled", 15.0)
            time.sleep(0.2)
        finally:
            sub.close()
    # the platform message: the mechanism the computer drives and the core's thresholds
    assert sub.platform["platform"] == platform.to_dict()
    np.testing.assert_array_equal(sub.platform["thresholds"], _core.THRESHOLDS)
    tele = [f for f in frames if f["type"] == "telemetry"]
    seqs = [f["seq"] for f in tele]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
    ticks = [f["counters"]["ticks"] for f in tele]
    assert ticks == sorted(ticks) and ticks[-1] > ticks[0]
    states = {f["state"] for f in tele}
    assert {"settled", "engaged"} <= states, states
    engaged = [f for f in tele if f["state"] == "engaged"]
    # before the host engages it the platform rests at its park pose; engaged, it moves about
    # its home pose and stays where the mechanism can go
    np.testing.assert_allclose(tele[0]["pose"], platform.limits.park_pose, atol=1e-6)
    assert max(np.abs(f["pose"] - platform.home_pose).max() for f in engaged) > 1e-3
    for f in engaged:
        platform.inverse_kinematics(f["pose"])  # raises outside the workspace
    assert tele[-1]["counters"]["packets"]["accepted"] > 0
    assert (
        tele[-1]["counters"]["packets"]["accepted"] <= tele[-1]["counters"]["packets"]["received"]
    )
    # each frame's time agrees with its tick count at the loop's rate (1 kHz)
    for f in tele:
        assert f["time"] <= f["counters"]["ticks"] / computer.rate + 1e-9


def test_the_rate_is_the_one_asked_for_and_never_more(computer):
    counts = {}
    with TelemetryServer(computer, _core.Platform(), rate=50.0) as srv:
        subs = {
            r: tm.TelemetrySubscriber(("127.0.0.1", srv.port), rate=r) for r in (5.0, 20.0, 60.0)
        }
        for s in subs.values():
            s.start()
        try:
            assert _wait(lambda: all(s.received > 0 for s in subs.values()), 10.0)
            start = {r: s.received for r, s in subs.items()}
            window = 3.0
            time.sleep(window)
            counts = {r: s.received - start[r] for r, s in subs.items()}
        finally:
            for s in subs.values():
                s.close()
    # a subscriber gets at most min(its rate, the server's) frames a second (+1 for the edges)
    for asked, n in counts.items():
        assert n <= min(asked, 50.0) * window + 1, (asked, n)
    # and the slower one gets fewer than the faster ones: the rate is per subscriber
    assert counts[5.0] < counts[20.0]


def test_beyond_the_most_viewers_a_viewer_is_refused_and_garbage_is_counted(computer):
    with TelemetryServer(computer, _core.Platform()) as srv:
        subs = [
            tm.TelemetrySubscriber(("127.0.0.1", srv.port), rate=5.0)
            for _ in range(tm.MAX_SUBSCRIBERS + 1)
        ]
        for s in subs[:-1]:
            s.start()
        try:
            assert _wait(lambda: len(srv.subscribers) == tm.MAX_SUBSCRIBERS, 10.0)
            subs[-1].start()
            assert _wait(lambda: subs[-1].refused is not None, 10.0)
            assert str(tm.MAX_SUBSCRIBERS) in subs[-1].refused
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                for data in (b"\xff\x00garbage", b'{"type": "telemetry"}', b"{}"):
                    s.sendto(data, ("127.0.0.1", srv.port))
            assert _wait(lambda: srv.invalid >= 3, 5.0)
        finally:
            for s in subs:
                s.close()


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"rate": 0.0}, "telemetry rate"),
        ({"rate": tm.MAX_RATE_HZ * 2}, "telemetry rate"),
        ({"mode": "pose"}, "telemetry mode"),
        ({"address": "localhost"}, "HOST:PORT"),
        ({"address": "127.0.0.1:99999"}, "HOST:PORT"),
    ],
)
def test_bad_settings_are_refused_by_name(computer, kwargs, words):
    with pytest.raises(ValueError, match=words):
        TelemetryServer(computer, _core.Platform(), **kwargs)


def test_a_port_in_use_is_refused_by_name(computer):
    with (
        TelemetryServer(computer, _core.Platform()) as srv,
        pytest.raises(ValueError, match="cannot listen"),
    ):
        TelemetryServer(computer, _core.Platform(), address=f"127.0.0.1:{srv.port}")
