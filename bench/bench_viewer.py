"""What the viewer costs and how fast a page draws: `hexapilot view --live`'s CPU with 0 and 3
browsers connected, the live charts' redraw rate and the 3-D view's frame rate measured in the
page (headless Chromium on SwiftShader, loopback), and the motion computer's tick p99 with
three telemetry viewers against none in the same run.

    python bench/bench_viewer.py [--seconds 20] [--viewport 1000x640]  # the stand-in telemetry
    python bench/bench_viewer.py --serve [--seconds 60]  # tick p99, 0 then 3 viewers

The first form runs the stand-in server of tests/python/fake_motion_computer.py (30 Hz) and
one viewer process, then over ``--seconds`` each: the viewer's CPU (user + system, from /proc)
with no browser; one page, counting in the page each chart's redraws (uPlot clears its canvas
once per redraw), the 3-D view's renders (three.js's ``renderer.info.render.frame``) and the
page's animation frames (``requestAnimationFrame``: viser applies the server's messages once a
frame, so no chart is redrawn more often); three
pages, the viewer's and the browsers' CPU and each page's chart rate. Figures are printed with
the load average and the number of cores (a software renderer's rate is the CPU the load leaves
it); nothing is written.

The second form runs sessions of the motion computer (the F-16 doublet of ``--seconds`` sent by
a hexapilot host on loopback, the loop in its C++ thread), alternating no viewer and three
telemetry subscribers at 30 Hz (the viewers' own decoder; their browsers' load is the first
form's), three of each, and prints each session's tick p99 (session.json's tick_us) and the
medians' ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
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
VIEWPORT = {"width": 1000, "height": 640}  # the browser tests' (--viewport to change it)
# Counts each uPlot canvas's redraws in the page (as the browser tests do).
COUNT_CHART_DRAWS = """
window.__chartDraws = new Map();
const clear = CanvasRenderingContext2D.prototype.clearRect;
CanvasRenderingContext2D.prototype.clearRect = function (...args) {
  const c = this.canvas;
  if (c && c.closest && c.closest('.uplot')) {
    window.__chartDraws.set(c, (window.__chartDraws.get(c) || 0) + 1);
  }
  return clear.apply(this, args);
};
window.__frames = 0;
(function frame() { window.__frames++; requestAnimationFrame(frame); })();
"""
# The page's counts now: each chart's redraws, the 3-D renders, the page's clock [ms], its
# animation frames (viser applies the server's messages once per animation frame).
COUNTS = """() => [Array.from(window.__chartDraws.values()),
  ((window.__viserTestpoints || {}).rendererInfo || {render: {frame: 0}}).render.frame,
  performance.now(), window.__frames]"""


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
        p.add_init_script(COUNT_CHART_DRAWS)
        p.goto(url)
    for p in pages:
        p.wait_for_function(
            "() => document.body.innerText.includes('State ') && window.__chartDraws.size === 4",
            timeout=180_000,
            polling=1000,
        )
    return browser, pages


def page_rates(pages, seconds: float) -> list[tuple[float, float, float, float]]:
    """Each page's slowest and fastest chart's redraws per second, its 3-D renders and its
    animation frames per second over ``seconds``."""
    c0 = [p.evaluate(COUNTS) for p in pages]
    time.sleep(seconds)
    out = []
    for p, (d0, f0, t0, a0) in zip(pages, c0):
        d1, f1, t1, a1 = p.evaluate(COUNTS)
        dt = (t1 - t0) / 1000.0
        rates = [(b - a) / dt for a, b in zip(d0, d1)]
        out.append((min(rates), max(rates), (f1 - f0) / dt, (a1 - a0) / dt))
    return out


def measure(pids, seconds: float) -> float:
    c0, t0 = cpu_seconds(pids), time.monotonic()
    time.sleep(seconds)
    return (cpu_seconds(pids) - c0) / (time.monotonic() - t0)


def viewer_cpu(seconds: float) -> None:
    from fake_motion_computer import FakeMotionComputer
    from playwright.sync_api import sync_playwright

    loads = [os.getloadavg()[0]]
    with FakeMotionComputer(duration=20 * seconds + 600) as server:
        proc, url = start_view("--live", f"{server.address[0]}:{server.address[1]}")
        try:
            time.sleep(3.0)
            idle = measure([proc.pid], seconds)
            loads.append(os.getloadavg()[0])
            with sync_playwright() as pw:
                browser, pages = open_pages(pw, url, 1)
                time.sleep(5.0)  # past the page's first render
                one = page_rates(pages, seconds)[0]
                loads.append(os.getloadavg()[0])
                browser.close()
                browser, pages = open_pages(pw, url, 3)
                time.sleep(5.0)
                before = set(chromium_pids())
                c_view, c_br = cpu_seconds([proc.pid]), cpu_seconds(before)
                t0 = time.monotonic()
                three_pages = page_rates(pages, seconds)
                dt = time.monotonic() - t0
                three = (cpu_seconds([proc.pid]) - c_view) / dt
                browsers = (cpu_seconds(before) - c_br) / dt
                loads.append(os.getloadavg()[0])
                browser.close()
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    print(
        f"{os.cpu_count()} cores; load average (1 min) before and after each phase: "
        + ", ".join(f"{x:.2f}" for x in loads)
    )
    print(f"hexapilot view --live (telemetry at 30 Hz), over {seconds:g} s a phase:")
    print(f"  the viewer's CPU, no browser:     {100 * idle:6.1f} % of a core")
    print(
        f"  one page: charts redrawn {one[0]:.1f} to {one[1]:.1f} times a second, "
        f"3-D view rendered {one[2]:.1f} times a second, {one[3]:.1f} animation frames a second "
        f"(viewport {VIEWPORT['width']}x{VIEWPORT['height']})"
    )
    print(
        f"  the viewer's CPU, three pages:   {100 * three:6.1f} % of a core "
        f"(ratio {three / max(idle, 1e-9):.1f})"
    )
    print(
        f"  the three pages themselves (Chromium, SwiftShader): {100 * browsers:6.1f} % of a core"
    )
    for i, (lo, hi, fr, _) in enumerate(three_pages):
        print(f"  three pages, page {i + 1}: charts {lo:.1f} to {hi:.1f} /s, 3-D view {fr:.1f} /s")


def _session_p99(motion, viewers: int) -> dict:
    """One session of the motion computer fed ``motion`` by a hexapilot host on loopback, with
    ``viewers`` telemetry subscribers at 30 Hz: its tick statistics from session.json's."""
    from hexapilot import _core
    from hexapilot.online import telemetry as tm
    from hexapilot.online.computer import make_computer
    from hexapilot.online.host import send_motion
    from hexapilot.online.telemetry_server import TelemetryServer

    platform = _core.Platform()
    mc = make_computer(platform, "127.0.0.1:0", format="hexapilot")
    mc.start()
    subs = []
    try:
        with TelemetryServer(mc, platform) as srv:
            subs = [tm.TelemetrySubscriber(("127.0.0.1", srv.port)).start() for _ in range(viewers)]
            send_motion(motion, f"127.0.0.1:{mc.port}", "hexapilot", rate=100.0)
            s = json.loads(mc.summary())
            received = [sub.received for sub in subs]
    finally:
        for sub in subs:
            sub.close()
        mc.stop()
    return {
        "p99": s["tick_us"]["p99"],
        "max": s["tick_us"]["max"],
        "misses": s["deadline_misses"],
        "ticks": s["ticks"],
        "frames": received,
    }


def serve_p99(seconds: float, repeats: int = 3) -> int:
    """The loop's tick p99 with three telemetry viewers against none, alternating sessions of
    ``seconds`` each, ``repeats`` of each; prints every session and the medians' ratio."""
    from hexapilot.cueing.flight import fly

    motion = fly("f16", "doublet", duration=seconds, rate=60.0)
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the start")
    runs: dict[int, list[dict]] = {0: [], 3: []}
    for _ in range(repeats):
        for viewers in (0, 3):
            r = _session_p99(motion, viewers)
            runs[viewers].append(r)
            print(
                f"  {viewers} viewers: tick p99 {r['p99']:.1f} us, max {r['max']:.1f} us, "
                f"{r['misses']} misses in {r['ticks']} ticks, frames per viewer {r['frames']}"
            )
    med = {v: statistics.median(r["p99"] for r in rs) for v, rs in runs.items()}
    print(
        f"median tick p99: none {med[0]:.1f} us, three viewers {med[3]:.1f} us "
        f"(x{med[3] / med[0]:.2f}); load average {os.getloadavg()[0]:.1f} at the end"
    )
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="each phase's length [s]")
    ap.add_argument("--serve", action="store_true", help="the motion computer's tick p99")
    ap.add_argument(
        "--viewport", default="1000x640", metavar="WxH", help="the pages' size (default 1000x640)"
    )
    a = ap.parse_args()
    width, height = (int(x) for x in a.viewport.lower().split("x"))
    VIEWPORT.update(width=width, height=height)
    if a.serve:
        return serve_p99(a.seconds)
    viewer_cpu(a.seconds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
