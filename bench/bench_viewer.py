"""What the viewer costs: CPU of `hexapilot view --live` with 0 and 3 browsers connected
(Chromium on SwiftShader, loopback), and, once `hexapilot serve` exists, the motion computer's
tick p99 with three viewers against none in the same run.

    python bench/bench_viewer.py [--seconds 20]          # the viewer's CPU, against the
                                                         # stand-in telemetry server
    python bench/bench_viewer.py --serve [--seconds 60]  # tick p99, 0 then 3 viewers

The first form runs the stand-in server of tests/python/fake_motion_computer.py (30 Hz) and
one viewer process, then measures the viewer's CPU (user + system, from /proc) over
``--seconds`` with no browser, then with three headless Chromium pages on it, and the
browsers' own CPU. Figures are printed with the load average; nothing is written.

The second form needs `hexapilot serve` (the motion computer, not there yet): it runs one
session with its telemetry on loopback, ``--seconds`` with no viewer then ``--seconds`` with
three (viewer processes, each with a browser page), and reads the loop's tick times from the
session's recording (session.json's tick_us, per phase from the recorded tick timing). Until
serve exists it says so and exits 2.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))

CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--no-sandbox",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-accelerated-2d-canvas",
    "--disable-gpu-rasterization",
]
VIEWPORT = {"width": 1000, "height": 640}


def cpu_seconds(pids) -> float:
    """User + system CPU seconds of the processes ``pids`` so far."""
    total = 0.0
    for pid in pids:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    return total


def chromium_pids() -> list[int]:
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                cmd = (p / "cmdline").read_bytes().replace(b"\0", b" ").split()
            except OSError:
                continue
            if cmd and b"chromium" in cmd[0]:
                out.append(int(p.name))
    return out


def start_view(*args: str) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "hexapilot.cli", "view", *args, "--no-browser", "--port", "0"],
        stdout=subprocess.PIPE,
        text=True,
    )
    line = proc.stdout.readline()
    m = re.search(r"serving (http://\S+)", line)
    if not m:
        proc.kill()
        raise SystemExit(f"hexapilot view did not start: {line!r}")
    return proc, m.group(1)


def open_pages(pw, url: str, n: int):
    browser = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
    pages = [browser.new_page(viewport=VIEWPORT) for _ in range(n)]
    for p in pages:
        p.goto(url)
    for p in pages:
        p.wait_for_function(
            "() => document.body.innerText.includes('State ')", timeout=120_000, polling=1000
        )
    return browser, pages


def measure(pids, seconds: float) -> float:
    c0, t0 = cpu_seconds(pids), time.monotonic()
    time.sleep(seconds)
    return (cpu_seconds(pids) - c0) / (time.monotonic() - t0)


def viewer_cpu(seconds: float) -> None:
    from fake_motion_computer import FakeMotionComputer
    from playwright.sync_api import sync_playwright

    load = os.getloadavg()
    with FakeMotionComputer(duration=10 * seconds + 300) as server:
        proc, url = start_view("--live", f"{server.address[0]}:{server.address[1]}")
        try:
            time.sleep(3.0)
            idle = measure([proc.pid], seconds)
            with sync_playwright() as pw:
                browser, _pages = open_pages(pw, url, 3)
                time.sleep(10.0)  # past the pages' first render
                before = set(chromium_pids())
                c_view, c_br = cpu_seconds([proc.pid]), cpu_seconds(before)
                t0 = time.monotonic()
                time.sleep(seconds)
                dt = time.monotonic() - t0
                three = (cpu_seconds([proc.pid]) - c_view) / dt
                browsers = (cpu_seconds(before) - c_br) / dt
                browser.close()
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    print(
        f"load average before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; after: {os.getloadavg()[0]:.2f}"
    )
    print(f"hexapilot view --live (telemetry at 30 Hz), CPU over {seconds:g} s:")
    print(f"  no browser:        {100 * idle:6.1f} % of a core")
    print(
        f"  three browsers:    {100 * three:6.1f} % of a core (ratio {three / max(idle, 1e-9):.1f})"
    )
    print(
        f"  the three browsers themselves (Chromium, SwiftShader): {100 * browsers:6.1f} % of a core"
    )


def serve_p99(seconds: float) -> int:
    if (
        shutil.which("hexapilot") is None
        or subprocess.run(["hexapilot", "serve", "--help"], capture_output=True).returncode != 0
    ):
        print(
            "hexapilot serve does not exist yet (the motion computer): this measurement "
            "runs once it does; see docs/online.md"
        )
        return 2
    raise SystemExit(
        "hexapilot serve exists: wire its telemetry option and session.json's per-phase tick "
        "times here (docs/online.md, 'For the sender')"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="each phase's length [s]")
    ap.add_argument("--serve", action="store_true", help="the motion computer's tick p99")
    a = ap.parse_args()
    if a.serve:
        return serve_p99(a.seconds)
    viewer_cpu(a.seconds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
