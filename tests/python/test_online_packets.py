"""The packets across the language boundary: bytes built with Python's struct (the whole
FGNetFDM v24 layout, hexapilot's input packet) parsed by the C++ core; JSBSim's own packets
against its properties; the Python and C++ command decoders on the same bytes; the Euler-rate
conversion written in Python (forward) undone by the C++ parser (inverse)."""

from __future__ import annotations

import socket
import struct
import tempfile
from pathlib import Path

import numpy as np
import pytest

from hexapilot import _core
from hexapilot.online import packets as pk

G = 9.80665


def test_layout_sizes_match_the_core():
    assert pk.FGNETFDM_SIZE == _core.FGNETFDM_SIZE == 408
    assert pk.HOST_PACKET_SIZE == _core.HOST_PACKET_SIZE == 120
    assert pk.COMMAND_SIZE == _core.COMMAND_PACKET_SIZE == 608


def test_fgnetfdm_built_by_struct_parses_in_the_core():
    # Field offsets written out by hand from net_fdm.hxx (docs/online.md's table), independent
    # of the encoder's field list.
    buf = bytearray(408)
    struct.pack_into(">I", buf, 0, 24)
    struct.pack_into(">3f", buf, 36, 0.0, 0.0, 0.0)  # level: Euler rates are the body rates
    struct.pack_into(">3f", buf, 56, 0.1, -0.05, 0.02)
    struct.pack_into(">3f", buf, 100, 1.5, -2.0, -32.0)
    reason, s = _core.parse_fgnetfdm(bytes(buf))
    assert reason == "ok"
    np.testing.assert_allclose(s["force"], np.array([1.5, 2.0, 32.0]) * 0.3048, rtol=1e-7)
    np.testing.assert_allclose(s["rate"], [0.1, 0.05, -0.02], rtol=1e-6)
    assert s["mode"] == "mda"
    # The encoder's whole-struct layout gives the same bytes at those offsets.
    enc = pk.encode_fgnetfdm(
        phidot=0.1, thetadot=-0.05, psidot=0.02, A_X_pilot=1.5, A_Y_pilot=-2.0, A_Z_pilot=-32.0
    )
    assert enc == bytes(buf)


@pytest.mark.parametrize(
    ("mutate", "reason"),
    [
        (lambda b: b[:407], "size"),
        (lambda b: struct.pack(">I", 25) + b[4:], "version"),
        (lambda b: b[:100] + struct.pack(">f", float("nan")) + b[104:], "nonfinite"),
        (lambda b: b[:56] + struct.pack(">f", float("inf")) + b[60:], "nonfinite"),
        (lambda b: b[:108] + struct.pack(">f", 1e5) + b[112:], "range"),
    ],
)
def test_fgnetfdm_refusals_name_the_reason(mutate, reason):
    good = pk.encode_fgnetfdm(A_Z_pilot=-32.2)
    assert _core.parse_fgnetfdm(good)[0] == "ok"
    got, sample = _core.parse_fgnetfdm(mutate(good))
    assert got == reason
    assert sample is None


def test_euler_rates_from_python_are_undone_by_the_core():
    rng = np.random.default_rng(1)
    for _ in range(20):
        f = rng.normal(0.0, 3.0, 3) + [0, 0, G]
        w = rng.normal(0.0, 0.3, 3)
        att = rng.uniform([-1.0, -0.6, -3.0], [1.0, 0.6, 3.0])
        reason, s = _core.parse_fgnetfdm(pk.fgnetfdm_from_motion(f, w, att))
        assert reason == "ok"
        np.testing.assert_allclose(s["force"], f, rtol=2e-7, atol=1e-6)  # float32 on the wire
        np.testing.assert_allclose(s["rate"], w, rtol=1e-5, atol=1e-6)


def test_host_packet_built_by_struct_parses_in_the_core():
    data = struct.pack(
        "<4sHBBIId12d",
        b"HXPI",
        1,
        1,
        1,
        4242,
        0,
        3.25,
        0.5,
        -0.25,
        9.5,
        0.01,
        0.02,
        0.03,
        *[0.0] * 6,
    )
    assert data == pk.encode_host_packet(
        4242, 3.25, "mda", "engage", force=[0.5, -0.25, 9.5], rate=[0.01, 0.02, 0.03]
    )
    reason, s = _core.parse_host_packet(data)
    assert reason == "ok"
    assert (s["mode"], s["command"], s["seq"], s["time"]) == ("mda", "engage", 4242, 3.25)
    np.testing.assert_array_equal(s["force"], [0.5, -0.25, 9.5])
    dof = pk.encode_host_packet(
        7, 0.0, "dof", pose=[0.01, 0, -0.02, 0.1, 0, 0], pose_rate=np.arange(6) * 0.1
    )
    reason, s = _core.parse_host_packet(dof)
    assert reason == "ok"
    np.testing.assert_array_equal(s["pose"], [0.01, 0, -0.02, 0.1, 0, 0])
    np.testing.assert_array_equal(s["pose_rate"], np.arange(6) * 0.1)
    assert _core.parse_host_packet(b"XXXX" + data[4:])[0] == "magic"
    assert _core.parse_host_packet(data[:6] + bytes([7]) + data[7:])[0] == "mode"
    nan = data[:24] + struct.pack("<d", float("nan")) + data[32:]
    assert _core.parse_host_packet(nan)[0] == "nonfinite"


def test_encoders_refuse_bad_values_by_name():
    with pytest.raises(ValueError, match="force must have 3 values"):
        pk.encode_host_packet(0, 0.0, "mda", force=[1, 2])
    with pytest.raises(ValueError, match="mode must be one of"):
        pk.encode_host_packet(0, 0.0, "pose")
    with pytest.raises(ValueError, match="unknown FGNetFDM field"):
        pk.encode_fgnetfdm(A_W_pilot=1.0)


def test_jsbsim_packets_carry_its_pilot_accelerations_and_body_rates():
    import jsbsim  # the test extra installs it

    with (
        socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock,
        tempfile.TemporaryDirectory() as tmp,
    ):
        sock.bind(("127.0.0.1", 0))
        sock.settimeout(2.0)
        directive = Path(tmp) / "out.xml"
        directive.write_text(
            f'<?xml version="1.0"?><output name="127.0.0.1" type="FLIGHTGEAR" '
            f'port="{sock.getsockname()[1]}" protocol="UDP" rate="120"/>'
        )
        fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
        fdm.set_debug_level(0)
        fdm.load_model("f16")
        fdm.disable_output()
        fdm.set_output_directive(str(directive))
        fdm.set_dt(1.0 / 120.0)
        fdm["ic/h-sl-ft"] = 10000.0
        fdm["ic/vc-kts"] = 300.0
        fdm["ic/phi-deg"] = 20.0
        fdm.run_ic()
        fdm.enable_output()
        fdm["fcs/aileron-cmd-norm"] = 0.2
        for _ in range(30):
            fdm.run()
        want_f = np.array([fdm[f"accelerations/a-pilot-{a}-ft_sec2"] for a in "xyz"]) * 0.3048
        want_w = np.array([fdm[f"velocities/{a}-rad_sec"] for a in "pqr"])
        last = None
        try:
            while True:
                last = sock.recv(2048)
        except TimeoutError:
            pass
    assert last is not None and len(last) == 408
    reason, s = _core.parse_fgnetfdm(last)
    assert reason == "ok"
    # The last packet is the last step's; pilot's frame = body axes with y and z negated.
    np.testing.assert_allclose(s["force"], want_f * [1, -1, -1], rtol=1e-5, atol=1e-4)
    np.testing.assert_allclose(s["rate"], want_w * [1, -1, -1], rtol=1e-4, atol=1e-5)


def test_command_decoders_agree_on_the_cores_bytes():
    replay = _replay_engaging()
    for _ in range(50):
        data = replay.tick(False)
        py = pk.decode_command(data)
        cpp = _core.decode_command_packet(data)
        for key in ("seq", "time", "state", "fault", "limit", "input_seq"):
            assert py[key] == cpp[key], key
        for key in (
            "crank_angle",
            "pose",
            "pose_command",
            "torque",
            "platform_force",
            "perceived_platform_rate",
        ):
            np.testing.assert_array_equal(py[key], cpp[key])
    with pytest.raises(ValueError, match="608 bytes"):
        pk.decode_command(data[:-1])
    with pytest.raises(ValueError, match="state code"):
        pk.decode_command(data[:6] + bytes([9]) + data[7:])


def _replay_engaging():
    from hexapilot.online.computer import make_replay

    p = _core.Platform()
    replay = make_replay(p, format="hexapilot")
    replay.receive(pk.encode_host_packet(0, 0.0, "mda", "engage", force=[0, 0, p.gravity]))
    return replay
