"""`hexapilot view` in a real browser: Debian's Chromium driven by Playwright, WebGL on
SwiftShader, one browser for the module. The page loads without console errors and fetches
nothing but from the viewer; the platform is drawn (a screenshot is not blank; two ?t= times
differ) and plays; a session the motion computer recorded (run here on loopback) is replayed
with its states and events; a live session's charts keep being redrawn with the values the motion
computer sent (checked against the stand-in's motion computed here), its counters agree with
each other, and the page says so when the stream stops; a run folder without motion, a broken
one, a broken or killed session and a live address with nothing behind it say what is wrong.

The live page's charts must be redrawn at 20 Hz or more, counted and timed in the page over
5 s (the best of three windows: the machine is shared), and again and again with newer data;
bench/bench_viewer.py measures the rates with the load beside them (docs/viewer.md). The
viewers run in this process (the command's exit codes are test_viewer.py's)."""

from __future__ import annotations

import contextlib
import io
import re
import shutil
import threading
import time
import urllib.parse

import numpy as np
import pytest
from fake_motion_computer import FakeMotionComputer, sway
from PIL import Image
from playwright.sync_api import sync_playwright
from recorded_session import record_session

import hexapilot as hp
from hexapilot import cueing as cu
from hexapilot.cli import main
from hexapilot.cueing.head import DEFAULT_HEAD, head_motion
from hexapilot.cueing.perception import OTOLITH, THRESHOLDS
from hexapilot.io import RunFolder, make_meta, write_json
from hexapilot.viewer.app import Viewer
from hexapilot.viewer.runfolder import open_run_folder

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
LOAD_S = 90.0  # the longest wait for anything of a page (its first render) on a loaded machine
#: A live page must redraw every chart this many times with newer data (within LOAD_S).
REDRAWS = 5
#: The issue's live chart rate [Hz], measured in the page over RATE_WINDOW_S, in the best of
#: RATE_WINDOWS consecutive windows (the machine is shared: a window in which other work takes
#: the CPU measures that work, not the viewer).
LIVE_HZ = 20.0
RATE_WINDOW_S = 5.0
RATE_WINDOWS = 3

# Counts each uPlot canvas's redraws (uPlot clears its canvas once per redraw).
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
"""
# The data each chart holds now, by title (viser's uPlot test point: its charts by id).
CHART_DATA = """() => Object.fromEntries(
  Object.values((window.__viserTestpoints || {}).uplots || {}).map(({ chart }) => [
    chart.root.querySelector('.u-title').textContent,
    chart.data.map((s) => Array.from(s)),
  ]))"""


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def cue_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cue")
    t = np.arange(0, 6, 0.01)
    f = np.column_stack([1.5 * np.sin(3 * t), 1.0 * np.sin(2 * t), 9.81 + 0.8 * np.sin(3 * t)])
    w = np.column_stack([0.15 * np.sin(2 * t), 0.1 * np.sin(3 * t), 0.1 * np.sin(t)])
    csv = cu.AircraftMotion(t, f, w).to_csv(tmp / "m.csv")
    out = tmp / "run"
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["cue", "--csv", str(csv), "--out", str(out), "--no-plots"]) == 0
    return out


@pytest.fixture(scope="module")
def session_run(tmp_path_factory):
    """A session the motion computer recorded (run here on loopback for a few seconds)."""
    return record_session(tmp_path_factory.mktemp("serve") / "session")


@contextlib.contextmanager
def serving(folder=None, live=None):
    """A viewer of ``folder`` (or of the telemetry at ``live``) drawing on a thread of this
    process; yields its page's address."""
    viewer = Viewer("127.0.0.1", 0)
    if folder is not None:
        viewer.replay(open_run_folder(folder))
    else:
        viewer.live(live)
    thread = threading.Thread(target=viewer.run, daemon=True)
    thread.start()
    try:
        yield viewer.url
    finally:
        viewer.stop()
        thread.join(timeout=10)


class Page:
    """A browser page on a viewer, with its console errors and requests recorded."""

    def __init__(self, browser, url: str, count_draws: bool = False):
        self.url = url
        self.page = browser.new_page(viewport=VIEWPORT)
        self.page.set_default_timeout(1000 * LOAD_S)  # loading, clicks, screenshots
        self.errors: list[str] = []
        self.requests: list[str] = []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", lambda r: self.requests.append(r.url))
        if count_draws:
            self.page.add_init_script(COUNT_CHART_DRAWS)
        self.page.goto(url)

    def wait(self, js: str, arg=None, seconds: float = LOAD_S) -> None:
        self.page.wait_for_function(js, arg=arg, timeout=1000 * seconds, polling=200)

    def wait_text(self, text: str, seconds: float = LOAD_S) -> None:
        self.wait("(t) => document.body.innerText.includes(t)", text, seconds)

    def wait_input(self, value: str, seconds: float = LOAD_S) -> None:
        """Until an input (the time slider's field) shows ``value``."""
        self.wait(
            "(v) => Array.from(document.querySelectorAll('input')).some((e) => e.value === v)",
            value,
            seconds,
        )

    def settle(self, seconds: float = LOAD_S) -> None:
        """Until the page draws frames again (its first render compiles shaders for seconds)."""
        self.wait(
            """() => new Promise((done) => { let n = 0; const t0 = performance.now();
                 const f = () => { n++; if (performance.now() - t0 < 500) requestAnimationFrame(f);
                 else done(n >= 3); }; requestAnimationFrame(f); })""",
            seconds=seconds,
        )

    def view(self) -> np.ndarray:
        """The 3-D view's pixels (left of the control panel), RGB."""
        png = self.page.screenshot(
            clip={"x": 0, "y": 0, "width": PANEL_X, "height": VIEWPORT["height"]}
        )
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)

    def text(self) -> str:
        return self.page.evaluate("document.body.innerText")

    def slider(self) -> float:
        """The time slider's value [s]."""
        return float(self.page.get_attribute("[role=slider]", "aria-valuenow"))

    def draws(self) -> list[int]:
        return self.page.evaluate("() => Array.from(window.__chartDraws.values())")

    def chart_rate(self, seconds: float) -> float:
        """The slowest chart's redraws per second over ``seconds``, counted and timed in the
        page (its own clock)."""
        js = "() => [Array.from(window.__chartDraws.values()), performance.now()]"
        d0, t0 = self.page.evaluate(js)
        time.sleep(seconds)
        d1, t1 = self.page.evaluate(js)
        return min(b - a for a, b in zip(d0, d1)) / ((t1 - t0) / 1000.0)

    def charts(self) -> dict[str, np.ndarray]:
        return {k: np.array(v) for k, v in self.page.evaluate(CHART_DATA).items()}

    def assert_clean(self) -> None:
        """No console error, no request but to the viewer."""
        assert self.errors == [], self.errors
        origin = "http://" + urllib.parse.urlsplit(self.url).netloc
        foreign = [
            r for r in self.requests if not r.startswith((origin, "blob:" + origin, "data:"))
        ]
        assert foreign == [], foreign


def test_a_run_folder_is_drawn_two_times_differ_and_it_plays(browser, cue_run):
    with serving(folder=cue_run) as url:
        pages = [Page(browser, url + f"?t={t}") for t in ("0.4", "1.6")]
        for p, t in zip(pages, ("0.4", "1.6")):
            p.wait_text("Legs, use of the nearest limit")
            p.wait_input(t)
            p.settle()
        a, b = (p.view() for p in pages)
        for img in (a, b):  # not blank: the legs' colours and the plate on the background
            assert img.std() > 10 and len(np.unique(img.reshape(-1, 3), axis=0)) > 50
        changed = np.mean(np.abs(a - b).sum(axis=2) > 30)
        assert changed > 0.002, changed  # the platform moved between the two times
        text = pages[0].text()
        assert "cue: recorded motion m.csv on prototype" in text
        assert "specific force at the head" in text and "perceived angular velocity" in text
        # Play from 0.4 s: the time moves on by itself; pause: it stays.
        p = pages[0]
        assert p.slider() == pytest.approx(0.4)
        p.page.get_by_role("button", name="play", exact=True).click()
        p.wait("() => Number(document.querySelector('[role=slider]').ariaValueNow) >= 0.8")
        p.page.get_by_role("button", name="pause", exact=True).click()
        p.page.get_by_role("button", name="play", exact=True).wait_for()
        paused = p.slider()
        time.sleep(0.5)
        assert p.slider() == paused and 0.8 <= paused < 5.0
        for p in pages:
            p.assert_clean()
            p.page.close()


def test_a_recorded_session_is_replayed_with_its_states_and_events(browser, session_run):
    times = ("0.2", "1.6")  # rising from the park pose; engaged, in the doublet
    with serving(folder=session_run) as url:
        pages = [Page(browser, url + f"?t={t}") for t in times]
        for p, t in zip(pages, times):
            p.wait_text("Legs, use of the nearest limit")
            p.wait_input(t)
            p.wait_text(f"at {float(t):.3f} s")  # the state's line, drawn at that time
            p.settle()
        a, b = (p.view() for p in pages)
        for img in (a, b):
            assert img.std() > 10 and len(np.unique(img.reshape(-1, 3), axis=0)) > 50
        assert np.mean(np.abs(a - b).sum(axis=2) > 30) > 0.002  # it rose and moved
        first, later = (p.text() for p in pages)
        assert "serve: recorded session, mda mode, prototype" in first
        assert "State engaging at 0.200 s" in first
        assert "State engaged at 1.600 s · last event at" in later
        for words in ("Events", "state engaging", "state engaged", "state parking"):
            assert words in first, words
        for title in ("specific force at the head", "perceived angular velocity"):
            assert title in first, title
        charts = pages[1].page.evaluate(CHART_DATA)
        assert len(charts) == 4 and all(
            max(c[0]) == pytest.approx(1.6, abs=0.01) for c in charts.values()
        )
        for p in pages:
            p.assert_clean()
            p.page.close()


def _expected(title: str, t: np.ndarray, platform) -> np.ndarray:
    """What a chart shows at times ``t``: the stand-in's sway at the head (its aircraft 1.2 times
    the platform, perceived through the otolith's gain K for the force and a gain of 1 for the
    rates, bands +-1 threshold about the aircraft's), in the chart's unit. Rows as uPlot's."""
    u, ud, udd = (np.array(a) for a in zip(*(sway(platform, x) for x in t)))
    f, w = head_motion(platform, u, ud, udd, DEFAULT_HEAD)
    deg = 180.0 / np.pi
    cue, gain, thr = {
        "specific force at the head": (f, 1.0, None),
        "angular velocity at the head": (deg * w, 1.0, None),
        "perceived specific force": (f, OTOLITH["K"], THRESHOLDS[:3]),
        "perceived angular velocity": (deg * w, 1.0, deg * THRESHOLDS[3:]),
    }[_chart_key(title)]
    aircraft, plat = 1.2 * gain * cue, gain * cue
    rows = [t, *aircraft.T, *plat.T]
    if thr is not None:
        for i in range(3):
            rows += [aircraft[:, i] - thr[i], aircraft[:, i] + thr[i]]
    return np.array(rows)


def _chart_key(title: str) -> str:
    for key in (
        "specific force at the head",
        "angular velocity at the head",
        "perceived specific force",
        "perceived angular velocity",
    ):
        if title.startswith(key):
            return key
    raise AssertionError(f"a chart no one expects: {title}")


def test_a_live_session_shows_what_the_motion_computer_sends_until_it_stops(browser):
    platform = hp.Platform.preset("prototype")
    with (
        FakeMotionComputer(duration=LOAD_S + 60.0, rate=30.0) as server,
        serving(live=server.address) as url,
    ):
        p = Page(browser, url, count_draws=True)
        p.wait_text("State engaged")
        p.wait("() => window.__chartDraws.size === 4")
        before, shown = p.draws(), p.charts()
        assert len(shown) == 4, list(shown)
        # Redrawn again and again with newer data (not at a rate: see the module's notes).
        p.wait(
            "([n, k]) => Array.from(window.__chartDraws.values()).every((d, i) => d >= n[i] + k)",
            [before, REDRAWS],
        )
        # At the rate: every chart redrawn LIVE_HZ times a second or more.
        rates = []
        while len(rates) < RATE_WINDOWS and (not rates or max(rates) < LIVE_HZ):
            rates.append(p.chart_rate(RATE_WINDOW_S))
        assert max(rates) >= LIVE_HZ, rates
        later = p.charts()
        for title, data in later.items():
            assert data[0][-1] > shown[title][0][-1], title  # newer samples
            assert data.shape[1] >= 20 and np.all(np.diff(data[0]) > 0), title
            # The values sent, in the chart's unit and order, against the stand-in's motion.
            want = _expected(title, data[0], platform)
            assert data.shape == want.shape, title
            np.testing.assert_allclose(data, want, rtol=1e-5, atol=1e-4, err_msg=title)
        # The text: state, watchdog, and counters that agree with each other and with the
        # session time shown beside them (the stand-in counts a tick a millisecond).
        text = p.text()
        for words in ("mode mda", "Watchdog: newest host sample 4 ms old, timeout 500 ms"):
            assert words in text, words
        session = float(re.search(r"session (\d+\.\d+) s", text).group(1))
        ticks, misses = map(int, re.search(r"Ticks (\d+) · deadline misses (\d+)", text).groups())
        m = re.search(r"received (\d+) · accepted (\d+) · rejected: (none|size (\d+))", text)
        received, accepted, size = int(m[1]), int(m[2]), int(m[4] or 0)
        assert abs(ticks / 1000 - session) <= 0.0051, (ticks, session)
        assert misses == ticks // 5000 and received == ticks // 10
        assert size == ticks // 2000 and accepted == received - size
        # The stream stops: the page says so, and the charts stay where they were.
        server.stop()
        p.wait_text("no telemetry for", seconds=30)
        frozen = p.charts()
        time.sleep(1.0)
        after = p.charts()
        for title in frozen:
            np.testing.assert_array_equal(after[title], frozen[title])
        p.assert_clean()
        p.page.close()


def test_what_cannot_be_shown_says_why(browser, cue_run, session_run, tmp_path):
    tuned = tmp_path / "tuned"
    with RunFolder(tuned, make_meta("tune", 1, {})) as run:
        write_json(run.path("best.json"), {"genes": [1.0, 2.0]})
    broken = tmp_path / "broken"
    shutil.copytree(cue_run, broken)
    (broken / "series.npz").write_bytes(b"PK\x03\x04 cut short")
    garbled = tmp_path / "garbled_session"
    shutil.copytree(session_run, garbled)
    (garbled / "commands.bin").write_bytes(b"HXPC" + bytes(700))  # a version of 0
    killed = tmp_path / "killed_session"  # cut mid-record, no session.json: shown with a note
    shutil.copytree(session_run, killed)
    raw = (killed / "commands.bin").read_bytes()
    (killed / "commands.bin").write_bytes(raw[: 608 * 1500 + 99])
    (killed / "session.json").unlink()
    with contextlib.ExitStack() as stack:
        nobody = FakeMotionComputer(answer=False)  # a bound port that never answers
        stack.callback(nobody.sock.close)
        cases = (
            (dict(folder=tuned), "written by `hexapilot tune`, which records no motion"),
            (dict(folder=broken), "this run cannot be shown: series.npz does not read"),
            (dict(folder=garbled), "this run cannot be shown: commands.bin does not read"),
            (dict(folder=killed), "the session did not end cleanly"),
            (dict(live=nobody.address), "waiting for the motion computer's telemetry at"),
        )
        pages = [
            (Page(browser, stack.enter_context(serving(**where))), words) for where, words in cases
        ]
        for p, words in pages:
            p.wait_text(words)
            p.assert_clean()
            p.page.close()
