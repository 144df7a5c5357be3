"""A real recorded session of the motion computer for the viewer's tests: the computer runs on
127.0.0.1 for a few seconds (quick sequencing, no SCHED_FIFO), a hexapilot host sends it an
F-16 doublet (engage with the first packet, park with the last), and the session is recorded
into a run folder written as `hexapilot serve --out` writes it (its manifest, in place)."""

from __future__ import annotations

import time
from pathlib import Path

from hexapilot import _core
from hexapilot.cueing.flight import fly
from hexapilot.io import RunFolder, make_meta
from hexapilot.online.computer import make_computer, park_and_stop
from hexapilot.online.host import send_motion

#: Quick sequencing (as tests/python/test_online.py's): the rise takes about half a second.
FAST = {
    "translation_bounds": (0.5, 2.0, 20.0),
    "rotation_bounds": (1.0, 4.0, 40.0),
    "fade_time": 0.3,
    "watchdog_time": 0.2,
}


def record_session(out: Path, seconds: float = 2.5, platform: str = "prototype") -> Path:
    """Run the motion computer on loopback with a doublet of ``seconds`` sent to it, recording
    into the run folder ``out``; returns ``out`` once the platform has parked."""
    p = _core.Platform.preset(platform)
    listen = "127.0.0.1:0"
    meta = make_meta(
        "serve",
        None,
        {"listen": listen, "send": "", "platform": platform, "mode": "mda", **FAST},
    )
    motion = fly("f16", "doublet", duration=seconds, rate=60.0)
    with RunFolder(out, meta, in_place=True) as folder:
        folder.start()
        mc = make_computer(
            p,
            listen,
            format="hexapilot",
            out=str(folder.tmp),
            realtime=False,
            platform_name=platform,
            **FAST,
        )
        mc.start()
        try:
            send_motion(motion, f"127.0.0.1:{mc.port}", "hexapilot", rate=100.0)
            t = time.monotonic()
            while mc.state != "settled" and time.monotonic() - t < 3.0:
                time.sleep(0.01)
        finally:
            assert park_and_stop(mc)
    return out
