"""The screenshots of docs/viewer.md and the README: `hexapilot view` on a cue run (the F-16
doublet flown in JSBSim, at t = 3.5 s), on a live session (the tests' stand-in motion
computer) and on a session the motion computer recorded (run on loopback for a few seconds
with the doublet sent to it, as the tests record one; at t = 2.2 s), in headless Chromium on
SwiftShader.

    python tools/viewer_screenshots.py [--out docs] [--only replay,live,session]

Writes viewer_replay.png, viewer_live.png and viewer_session.png. Takes a minute or two
(JSBSim, the cue run, and each page's first render in the software renderer).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))

FLAGS = [
    "--no-sandbox",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-accelerated-2d-canvas",
    "--disable-gpu-rasterization",
]
VIEWPORT = {"width": 1280, "height": 860}


def view(*args: str) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "hexapilot.cli", "view", *args, "--no-browser", "--port", "0"],
        stdout=subprocess.PIPE,
        text=True,
    )
    m = re.search(r"serving (http://\S+)", proc.stdout.readline())
    if m is None:
        proc.kill()
        raise SystemExit("hexapilot view did not start")
    return proc, m.group(1)


def shoot(browser, url: str, wait_for: str, out: Path) -> None:
    page = browser.new_page(viewport=VIEWPORT)
    page.goto(url)
    page.wait_for_function(
        "(t) => document.body.innerText.includes(t)", arg=wait_for, timeout=180_000, polling=500
    )
    time.sleep(8.0)  # the first render's shaders, then a few frames
    close = page.locator("button.mantine-Notification-closeButton")
    if close.count():  # the renderer's "software WebGL" notice: not the viewer's
        close.first.click()
        time.sleep(1.0)
    page.screenshot(path=str(out))
    page.close()
    print(f"wrote {out}")


def main() -> int:
    from fake_motion_computer import FakeMotionComputer
    from playwright.sync_api import sync_playwright
    from recorded_session import record_session

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs"), help="the folder to write into")
    ap.add_argument(
        "--only", default="replay,live,session", help="the views to shoot, comma-separated"
    )
    args = ap.parse_args()
    out, only = Path(args.out), set(args.only.split(","))
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=FLAGS)
        if "replay" in only:
            run = Path(tmp) / "f16_doublet"
            subprocess.run(
                ["hexapilot", "cue", "--aircraft", "f16", "--no-plots", "--out", str(run)],
                check=True,
                stdout=subprocess.DEVNULL,
            )
            proc, url = view(str(run))
            try:
                shoot(browser, url + "?t=3.5", "Legs, use", out / "viewer_replay.png")
            finally:
                proc.terminate()
        if "live" in only:
            with FakeMotionComputer(duration=300.0) as server:
                proc, url = view("--live", f"{server.address[0]}:{server.address[1]}")
                try:
                    shoot(browser, url, "State engaged", out / "viewer_live.png")
                finally:
                    proc.terminate()
        if "session" in only:
            session = record_session(Path(tmp) / "session", seconds=4.0)
            proc, url = view(str(session))
            try:
                shoot(browser, url + "?t=2.2", "State engaged at", out / "viewer_session.png")
            finally:
                proc.terminate()
        browser.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
