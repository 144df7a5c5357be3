"""`hexapilot view` in a real browser: Debian's Chromium driven by Playwright, WebGL on
SwiftShader. The page loads without console errors and fetches nothing but from the viewer,
the platform is drawn (a screenshot is not blank; two ?t= times differ), a live session's
charts redraw at 20 Hz or more (counted in the page), and a run folder without motion or a
broken one shows what is wrong. Each viewer runs as its own process, stopped by --duration
if the test does not stop it first."""

from __future__ import annotations

import contextlib
import io
import json
import queue
import re
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from fake_motion_computer import FakeMotionComputer
from PIL import Image
from playwright.sync_api import sync_playwright

from hexapilot import cueing as cu
from hexapilot.cli import main
from hexapilot.io import RunFolder, make_meta, write_json

CHROMIUM = "/usr/bin/chromium"
# WebGL on SwiftShader (docs/viewer.md); 2-D canvases (the charts) rasterised in software,
# which costs far less than SwiftShader's emulated GPU.
FLAGS = [
    "--no-sandbox",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-accelerated-2d-canvas",
    "--disable-gpu-rasterization",
]
VIEWPORT = {"width": 1000, "height": 640}
PANEL_X = 560  # the 3-D view is left of the control panel at this viewport
LOAD_S = 90.0  # a page's first render on a loaded 2-core machine (seconds on a quiet one)

# Counts each uPlot canvas's redraws (uPlot clears its canvas once per redraw).
COUNT_CHART_DRAWS = """
window.__chartDraws = new Map();
const clear = CanvasRenderingContext2D.prototype.clearRect;
CanvasRenderingContext2D.prototype.clearRect = function (...args) {
  const c = this.canvas;
  if (c && c.closest && c.closest('.uplot')) {
    if (!window.__chartDraws.has(c)) window.__chartDraws.set(c, []);
    window.__chartDraws.get(c).push(performance.now());
  }
  return clear.apply(this, args);
};
"""
DRAW_RATES = """(seconds) => {
  const now = performance.now();
  return Array.from(window.__chartDraws.values(), (d) => d.filter((x) => x > now - 1000 * seconds).length / seconds);
}"""


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def cue_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cue")
    t = np.arange(0, 2, 0.01)
    f = np.column_stack([1.5 * np.sin(3 * t), 1.0 * np.sin(2 * t), 9.81 + 0.8 * np.sin(3 * t)])
    w = np.column_stack([0.15 * np.sin(2 * t), 0.1 * np.sin(3 * t), 0.1 * np.sin(t)])
    csv = cu.AircraftMotion(t, f, w).to_csv(tmp / "m.csv")
    out = tmp / "run"
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["cue", "--csv", str(csv), "--out", str(out), "--no-plots"]) == 0
    return out


class Served:
    """`hexapilot view ARGS` as a process: its page's address, its output once stopped."""

    def __init__(self, *args: str, duration: float = 150.0):
        cmd = [sys.executable, "-m", "hexapilot.cli", "view", *args, "--no-browser", "--port", "0"]
        self.proc = subprocess.Popen(
            [*cmd, "--duration", str(duration)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        lines: queue.Queue = queue.Queue()
        threading.Thread(
            target=lambda: [lines.put(x) for x in self.proc.stdout], daemon=True
        ).start()
        try:
            first = lines.get(timeout=60)
        except queue.Empty:
            self.stop()
            raise AssertionError(f"view printed nothing: {self.stderr}") from None
        m = re.search(r"serving (http://\S+)", first)
        assert m, first
        self.url = m.group(1)
        self.stderr = ""

    def stop(self) -> int:
        """Ctrl-C (the way a person stops it); returns the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        _, self.stderr = self.proc.communicate(timeout=30)
        return self.proc.returncode


class Page:
    """A browser page on a viewer, with its console errors and requests recorded."""

    def __init__(self, browser, url: str, count_draws: bool = False):
        self.page = browser.new_page(viewport=VIEWPORT)
        self.errors: list[str] = []
        self.requests: list[str] = []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", lambda r: self.requests.append(r.url))
        if count_draws:
            self.page.add_init_script(COUNT_CHART_DRAWS)
        self.page.goto(url)

    def wait_text(self, text: str, seconds: float = LOAD_S) -> None:
        self.page.wait_for_function(
            "(t) => document.body.innerText.includes(t)", arg=text, timeout=1000 * seconds
        )

    def wait_input(self, value: str, seconds: float = LOAD_S) -> None:
        """Until an input (the time slider's field) shows ``value``."""
        self.page.wait_for_function(
            "(v) => Array.from(document.querySelectorAll('input')).some((e) => e.value === v)",
            arg=value,
            timeout=1000 * seconds,
        )

    def settle(self, seconds: float = LOAD_S) -> None:
        """Until the page draws frames again (its first render compiles shaders for seconds)."""
        self.page.wait_for_function(
            """() => new Promise((done) => { let n = 0; const t0 = performance.now();
                 const f = () => { n++; if (performance.now() - t0 < 500) requestAnimationFrame(f);
                 else done(n >= 3); }; requestAnimationFrame(f); })""",
            timeout=1000 * seconds,
            polling=1000,
        )

    def view(self) -> np.ndarray:
        """The 3-D view's pixels (left of the control panel), RGB."""
        png = self.page.screenshot(
            clip={"x": 0, "y": 0, "width": PANEL_X, "height": VIEWPORT["height"]}
        )
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)

    def text(self) -> str:
        return self.page.evaluate("document.body.innerText")

    def foreign_requests(self, url: str) -> list[str]:
        origin = url.rstrip("/")
        return [r for r in self.requests if not r.startswith((origin, "blob:" + origin, "data:"))]


def test_a_run_folder_is_drawn_and_two_times_differ(browser, cue_run):
    served = Served(str(cue_run))
    try:
        pages = [Page(browser, served.url + f"?t={t}") for t in ("0.4", "1.6")]
        for p, t in zip(pages, ("0.4", "1.6")):
            p.wait_text("Legs, use of the nearest limit")
            p.wait_input(t)
            p.settle()
        time.sleep(1.0)
        a, b = (p.view() for p in pages)
        for img in (a, b):  # not blank: the legs' colours and the plate on the background
            assert img.std() > 10 and len(np.unique(img.reshape(-1, 3), axis=0)) > 50
        changed = np.mean(np.abs(a - b).sum(axis=2) > 30)
        assert changed > 0.002, changed  # the platform moved between the two times
        text = pages[0].text()
        assert "cue: recorded motion m.csv on prototype" in text
        assert "specific force at the head" in text and "perceived angular velocity" in text
        for p in pages:
            assert p.errors == [], p.errors
            assert p.foreign_requests(served.url) == [], p.foreign_requests(served.url)
            p.page.close()
    finally:
        served.stop()


def test_a_live_session_updates_the_charts_at_20_hz(browser):
    with FakeMotionComputer(duration=150.0, rate=30.0) as server:
        host, port = server.address
        served = Served("--live", f"{host}:{port}")
        try:
            p = Page(browser, served.url, count_draws=True)
            p.wait_text("State engaged")
            p.settle()
            time.sleep(3.0)
            rates = p.page.evaluate(DRAW_RATES, 3.0)
            assert len(rates) == 4 and min(rates) >= 20.0, rates
            text = p.text()
            for words in ("mode mda", "Watchdog: newest host sample 4 ms old", "Ticks", "Packets"):
                assert words in text, words
            assert p.errors == [] and p.foreign_requests(served.url) == []
            p.page.close()
        finally:
            served.stop()


def test_a_run_folder_without_motion_or_broken_says_so(browser, cue_run, tmp_path):
    tuned = tmp_path / "tuned"
    with RunFolder(tuned, make_meta("tune", 1, {})) as run:
        write_json(run.path("best.json"), {"genes": [1.0, 2.0]})
    broken = tmp_path / "broken"
    shutil.copytree(cue_run, broken)
    (broken / "series.npz").write_bytes(b"PK\x03\x04 cut short")
    cases = (
        (tuned, "written by `hexapilot tune`, which records no motion of the platform"),
        (broken, "this run cannot be shown: series.npz does not read"),
    )
    for folder, words in cases:
        served = Served(str(folder))
        try:
            p = Page(browser, served.url)
            p.wait_text(words)
            assert p.errors == [], p.errors
            p.page.close()
        finally:
            code = served.stop()
        assert code == 2 if folder == tuned else code == 0, (code, served.stderr)
        if folder == tuned:
            assert "records no motion" in served.stderr
    manifest = json.loads((broken / "manifest.json").read_text())
    assert manifest["meta"]["command"] == "cue"
