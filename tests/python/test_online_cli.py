"""The motion computer's commands on loopback, each bounded in time: `hexapilot serve` records a
session that `hexapilot send` drives (engage, cue, park) with the fields issue 17 asks of
session.json; `hexapilot fly --live` makes JSBSim send FlightGear's packet (408 bytes, version
24, big-endian) at the stated rate; bad addresses are refused with exit code 2."""

from __future__ import annotations

import json
import socket
import struct
import threading
import time

import numpy as np
import pytest

from hexapilot.cli import main
from hexapilot.cueing.flight import fly
from hexapilot.online.session import read_session


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_serve_records_what_send_drives(tmp_path):
    csv = tmp_path / "doublet.csv"
    # The prototype rises 23.4 cm to neutral in about 4.4 s (docs/online.md): 9 s of motion engages
    # it even on a loaded machine, where a loop without SCHED_FIFO skips ticks.
    fly("f16", "doublet", duration=9.0, rate=60.0).to_csv(csv)
    port = _free_port()
    out = tmp_path / "session"
    code = {}
    server = threading.Thread(
        target=lambda: code.setdefault(
            "serve",
            main(
                [
                    "serve",
                    "--listen",
                    f"127.0.0.1:{port}",
                    "--format",
                    "hexapilot",
                    "--out",
                    str(out),
                    "--duration",
                    "16",
                    "--no-realtime",
                    "--quiet",
                ]
            ),
        )
    )
    server.start()
    try:
        time.sleep(0.5)  # the socket is open before the first packet
        assert (
            main(
                [
                    "send",
                    str(csv),
                    "--to",
                    f"127.0.0.1:{port}",
                    "--format",
                    "hexapilot",
                    "--rate",
                    "100",
                ]
            )
            == 0
        )
    finally:
        server.join(timeout=30)
    assert not server.is_alive()
    assert code["serve"] == 0  # parked and settled at the end
    summary = json.loads((out / "session.json").read_text())
    for key in ("tick_us", "latency_us"):
        assert {"p50", "p99", "max"} <= set(summary[key])
    assert (
        summary["ticks"] > 1000 and summary["deadline_misses"] >= 0
    )  # misses: a loaded CI machine
    assert summary["packets"]["accepted"] == summary["packets"]["received"] > 500
    assert set(summary["packets"]["rejected"]) >= {
        "size",
        "version",
        "nonfinite",
        "range",
        "sequence",
    }
    states = [s["state"] for s in summary["states"]]
    assert states == ["settled", "engaging", "engaged", "parking", "settled"]
    assert summary["latency_us"]["count"] > 0 and summary["latency_us"]["p99"] > 0
    s = read_session(out)
    assert s.complete and len(s.commands) == summary["ticks"]
    # The recorded session is itself a source `send` takes.
    assert (
        main(
            ["send", str(out), "--to", f"127.0.0.1:{_free_port()}", "--rate", "200", "--no-engage"]
        )
        == 0
    )


def test_serve_takes_the_mpc_washout(tmp_path, capsys):
    """`serve --washout mpc`: the session records the washout and the MPC solver's section
    (no host: no cueing, so no solve), and the closing line names the solver."""
    out = tmp_path / "session"
    args = ["serve", "--listen", f"127.0.0.1:{_free_port()}", "--out", str(out)]
    assert main([*args, "--washout", "mpc", "--duration", "1", "--no-realtime"]) == 0
    summary = json.loads((out / "session.json").read_text())
    assert summary["settings"]["washout"] == "mpc"
    solver = summary["washout"]["solver"]
    assert solver["kind"] == "mpc" and solver["threaded"]
    assert solver["solves"] == solver["late"] == solver["failures"] == 0
    assert "MPC 0 solves" in capsys.readouterr().err
    with pytest.raises(SystemExit) as refused:  # argparse's choices
        main([*args, "--washout", "linear", "--duration", "1"])
    assert refused.value.code == 2
    assert "--washout" in capsys.readouterr().err


def test_fly_live_sends_flightgear_packets_at_its_rate(capsys):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(0.2)
        port = rx.getsockname()[1]
        got = []

        def receive():
            end = time.monotonic() + 20
            while time.monotonic() < end:
                try:
                    got.append((time.monotonic(), rx.recv(2048)))
                except TimeoutError:
                    if got:
                        return

        t = threading.Thread(target=receive)
        t.start()
        code = main(
            [
                "fly",
                "--aircraft",
                "f16",
                "--manoeuvre",
                "doublet",
                "--duration",
                "1.5",
                "--live",
                f"127.0.0.1:{port}",
                "--live-rate",
                "50",
            ]
        )
        t.join(timeout=30)
    assert code == 0
    sizes = {len(d) for _, d in got}
    assert sizes == {408}
    assert {struct.unpack(">I", d[:4])[0] for _, d in got} == {24}
    # In real time at 50 Hz of simulated time: about 75 packets over about 1.5 s of wall time.
    assert 60 <= len(got) <= 90
    span = got[-1][0] - got[0][0]
    assert 1.0 < span < 3.0
    # A level aircraft's A_Z_pilot reads about -32.2 ft/s^2 (body z down, gravity excluded).
    az = np.array([struct.unpack(">f", d[108:112])[0] for _, d in got])
    assert abs(np.median(az) + 32.2) < 3.0


def test_bad_addresses_are_refused(capsys):
    assert main(["serve", "--listen", "nowhere", "--duration", "1", "--quiet"]) == 2
    assert "--listen" in capsys.readouterr().err
    assert main(["send", "missing.csv", "--to", "127.0.0.1"]) == 2
    assert main(["fly", "--aircraft", "f16", "--live", "127.0.0.1:99999", "--duration", "0.1"]) == 2
