"""The telemetry format (docs/online.md): the decoder against datagrams written by hand, its
refusals naming the field, the encoder's round trip, and the subscriber against the stand-in
server on loopback."""

import json
import re
import socket
import time
from pathlib import Path

import numpy as np
import pytest
from fake_motion_computer import FakeMotionComputer

import hexapilot as hp
from hexapilot.online import telemetry as tm

DOC = Path(__file__).resolve().parents[2] / "docs" / "online.md"

# Written by hand from docs/online.md, not by the encoder.
HAND_BUILT = (
    b'{"type":"telemetry","version":1,"seq":7,"time":2.5,"state":"parking",'
    b'"fault":"envelope: leg 3 crank angle","mode":"dof",'
    b'"pose":[0.001,-0.002,0.35,0.01,-0.02,0.03],"pose_rate":[0,0,0,0,0,0],'
    b'"pose_command":[0,0,0.346,0,0,0],"crank_angle":[-0.9,-0.8,-0.7,-0.6,-0.5,-0.4],'
    b'"torque":[1,2,3,4,5,-6],'
    b'"head":{"aircraft_force":[1,2,3],"aircraft_rate":[4,5,6],"platform_force":[7,8,9],'
    b'"platform_rate":[10,11,12],"perceived_aircraft_force":[13,14,15],'
    b'"perceived_aircraft_rate":[16,17,18],"perceived_platform_force":[19,20,21],'
    b'"perceived_platform_rate":[22,23,24]},'
    b'"counters":{"ticks":2500,"deadline_misses":1,"telemetry_dropped":4,'
    b'"packets":{"received":150,"accepted":140,"rejected":{"nan":3,"sequence":7}}},'
    b'"watchdog":{"age":null,"timeout":0.5,"fading":true},"added_later":{"x":1}}'
)


def test_decode_reads_a_hand_built_datagram():
    m = tm.decode(HAND_BUILT)
    assert m["type"] == "telemetry" and m["version"] == 1 and m["seq"] == 7
    assert m["time"] == 2.5 and m["state"] == "parking" and m["mode"] == "dof"
    assert m["fault"] == "envelope: leg 3 crank angle"
    np.testing.assert_array_equal(m["pose"], [0.001, -0.002, 0.35, 0.01, -0.02, 0.03])
    np.testing.assert_array_equal(m["torque"], [1, 2, 3, 4, 5, -6])
    for i, name in enumerate(tm.HEAD_SERIES):
        np.testing.assert_array_equal(m["head"][name], [3 * i + 1, 3 * i + 2, 3 * i + 3])
    assert m["counters"] == {
        "ticks": 2500,
        "deadline_misses": 1,
        "telemetry_dropped": 4,
        "packets": {"received": 150, "accepted": 140, "rejected": {"nan": 3, "sequence": 7}},
    }
    assert m["watchdog"] == {"age": None, "timeout": 0.5, "fading": True}
    assert "added_later" not in m  # unknown fields are ignored


def test_the_docs_example_decodes():
    block = re.search(r"```json\n(.*?)```", DOC.read_text(), re.S).group(1)
    m = tm.decode("".join(line.strip() for line in block.splitlines()).encode())
    assert m["state"] == "engaged" and m["counters"]["packets"]["rejected"] == {"sequence": 2}


def _with(**changes) -> bytes:
    d = json.loads(HAND_BUILT)
    for path, value in changes.items():
        node = d
        *parents, last = path.split("__")
        for p in parents:
            node = node[p]
        if value is KeyError:
            del node[last]
        else:
            node[last] = value
    return json.dumps(d).encode()


@pytest.mark.parametrize(
    "data,words",
    [
        (b"\xff\xfe", "not UTF-8"),
        (b"{not json", "not JSON"),
        (b"[1, 2]", "JSON object"),
        (HAND_BUILT.replace(b'"time":2.5', b'"time":NaN'), "NaN is not a JSON number"),
        (HAND_BUILT.replace(b'"time":2.5', b'"time":Infinity'), "Infinity"),
        (_with(version=2), "version 2"),
        (_with(version=True), "version must be a whole number"),
        (_with(type="command"), "type must be one of"),
        (_with(pose=[1, 2, 3, 4, 5]), "telemetry.pose must be a list of 6 numbers, got 5"),
        (_with(torque=[1, 2, 3, 4, 5, "6"]), "telemetry.torque[5] must be a number"),
        (_with(pose_rate=[1, 2, 3, 4, 5, True]), "telemetry.pose_rate[5] must be a number"),
        (_with(state="flying"), "telemetry.state must be one of"),
        (_with(mode=None), "telemetry.mode must be a string"),
        (_with(seq=-1), "telemetry.seq must be >= 0"),
        (_with(seq=1.5), "telemetry.seq must be a whole number"),
        (_with(crank_angle=KeyError), "missing field 'crank_angle'"),
        (_with(head__platform_rate=KeyError), "telemetry.head: missing field 'platform_rate'"),
        (_with(counters__packets__rejected__nan=-3), "rejected.nan must be >= 0"),
        (_with(watchdog__fading="no"), "watchdog.fading must be true or false"),
        (_with(watchdog__age=-0.1), "telemetry.watchdog.age must be in"),
        (_with(fault=3), "telemetry.fault must be a string"),
        (b" " * (tm.MAX_DATAGRAM_BYTES + 1), "more than 65507"),
        (_with(fault="x" * tm.MAX_TELEMETRY_BYTES), "telemetry datagram of"),
    ],
)
def test_decode_refuses_and_names_the_field(data, words):
    with pytest.raises(tm.TelemetryError) as e:
        tm.decode(data)
    assert words in str(e.value)


def test_deeply_nested_json_is_refused_not_a_crash():
    with pytest.raises(tm.TelemetryError):
        tm.decode(b"[" * 100000 + b"]" * 100000)


def _platform_message():
    p = hp.Platform.preset("prototype")
    return {
        "type": "platform",
        "platform": p.to_dict(),
        "head": [0.0, 0.0, 0.25],
        "thresholds": [0.17, 0.17, 0.28, 0.05, 0.06, 0.045],
        "rate": 30.0,
    }


def test_encode_round_trips_every_type():
    t = tm.decode(HAND_BUILT)
    back = tm.decode(tm.encode(t))
    np.testing.assert_array_equal(back["crank_angle"], t["crank_angle"])
    assert back["counters"] == t["counters"] and back["watchdog"] == t["watchdog"]
    m = tm.decode(tm.encode(_platform_message()))
    assert (
        hp.Platform.from_dict(m["platform"]).to_dict() == hp.Platform.preset("prototype").to_dict()
    )
    assert tm.decode(tm.encode({"type": "subscribe", "rate": 20, "platform": True}))["rate"] == 20
    assert tm.decode(tm.encode({"type": "refused", "reason": "full"}))["reason"] == "full"


def test_encode_keeps_nine_significant_digits_and_refuses_nan():
    t = tm.decode(HAND_BUILT)
    t["time"] = 1.0 / 3.0
    assert tm.decode(tm.encode(t))["time"] == 0.333333333
    t["pose"] = np.array([np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(tm.TelemetryError, match="not finite"):
        tm.encode(t)


@pytest.mark.parametrize("text", ["localhost", "host:", ":80", "h:0", "h:65536", "h:x"])
def test_parse_address_refuses(text):
    with pytest.raises(ValueError, match="--live must be HOST:PORT"):
        tm.parse_address(text, "--live")


def test_parse_address():
    assert tm.parse_address("127.0.0.1:5502") == ("127.0.0.1", 5502)


def _until(predicate, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.02)
    return False


def test_subscriber_gets_the_platform_then_telemetry_at_the_rate():
    with FakeMotionComputer(duration=8.0, rate=30.0) as server:
        sub = tm.TelemetrySubscriber(server.address, rate=30.0).start()
        try:
            assert _until(lambda: sub.received >= 5, 5.0), (sub.received, sub.last_error)
            assert sub.platform is not None and sub.platform["rate"] == 30.0
            n0, t0 = sub.received, time.monotonic()
            time.sleep(1.5)
            rate = (sub.received - n0) / (time.monotonic() - t0)
            assert 20.0 <= rate <= 33.0, rate  # 30 Hz from a thread on a loaded machine
            assert sub.invalid == 0 and sub.latest["state"] in tm.STATES
        finally:
            sub.close()


def test_subscriber_asking_less_gets_less():
    with FakeMotionComputer(duration=6.0, rate=30.0) as server:
        sub = tm.TelemetrySubscriber(server.address, rate=5.0).start()
        try:
            assert _until(lambda: sub.received >= 2, 4.0)
            n0, t0 = sub.received, time.monotonic()
            time.sleep(1.5)
            assert (sub.received - n0) / (time.monotonic() - t0) <= 7.0
        finally:
            sub.close()


def test_subscriber_counts_what_does_not_decode():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(3.0)
    sub = tm.TelemetrySubscriber(s.getsockname()).start()
    try:
        _, addr = s.recvfrom(65535)  # its subscribe
        for bad in (b"garbage", _with(pose=[1]), HAND_BUILT):
            s.sendto(bad, addr)
        assert _until(lambda: sub.received == 1 and sub.invalid == 2, 3.0)
        assert "telemetry.pose" in sub.last_error
    finally:
        sub.close()
        s.close()


def test_subscriber_sees_that_nothing_listens():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    address = s.getsockname()
    s.close()  # the port is free again: nothing behind it
    sub = tm.TelemetrySubscriber(address).start()
    try:
        assert _until(lambda: sub.refused_by_host, 3.0)
        assert sub.platform is None and sub.received == 0
    finally:
        sub.close()


def test_a_full_server_refuses_a_subscriber():
    with FakeMotionComputer(duration=6.0) as server:
        subs = [
            tm.TelemetrySubscriber(server.address).start() for _ in range(tm.MAX_SUBSCRIBERS + 1)
        ]
        try:
            assert _until(lambda: sum(s.refused is not None for s in subs) == 1, 4.0)
            refused = next(s for s in subs if s.refused is not None)
            assert "8 viewers already" in refused.refused and refused.received == 0
        finally:
            for s in subs:
                s.close()
