"""``hexapilot view``'s page, served by viser (docs/viewer.md).

One viser server (HTTP for the page, a WebSocket for the scene and the controls) on the bind
address. A run folder is replayed per page: each page has its own time, speed and run, and
its address may carry ``?t=SECONDS`` (and ``&run=NAME`` for reproduce's runs). A live session
is one view that every page shares, redrawn from the newest telemetry. One thread draws every
page at :data:`FRAME_HZ`; the telemetry arrives on the subscriber's own thread.

viser has no call that tells the server a page's address, so each page reads its own: a few
lines of script in an HTML element (viser's ``add_html``) write ``location.search`` into a
text field that starts with :data:`ADDRESS_MARKER`, which sends it to the server like any edit,
and the field is removed.
"""

from __future__ import annotations

import bisect
import collections
import contextlib
import io
import threading
import time
import urllib.parse
from collections.abc import Callable

import numpy as np
import viser

from hexapilot._core import Platform
from hexapilot.online.telemetry import HEAD_SERIES, TelemetrySubscriber
from hexapilot.viewer.charts import WINDOW_S, CueCharts, window
from hexapilot.viewer.legs import leg_colours, leg_use
from hexapilot.viewer.runfolder import BrokenRun, Motion, Replay
from hexapilot.viewer.scene import PlatformDrawing, camera_for

__all__ = ["FRAME_HZ", "LiveView", "PortInUse", "ReplayView", "Viewer"]

#: Pages are redrawn at most this often [Hz].
FRAME_HZ = 30.0
#: Playback speeds offered.
SPEEDS = ("0.25", "0.5", "1", "2", "4")
#: The value of the text field a page's script replaces with the page's query string.
ADDRESS_MARKER = "hexapilot: reading the page's address"
#: Seconds without telemetry after which a live page says the stream has stopped.
STALE_S = 2.0
#: A live page's 3-D scene is redrawn every SCENE_EVERY-th frame (FRAME_HZ / 3 = 10 Hz); its
#: charts and text every frame. A render of the scene costs a browser far more than the charts
#: (in a software renderer, tens of ms of CPU), and charts queued behind a scene update wait
#: for its frame.
SCENE_EVERY = 3
#: Text (state, counters, the legs' use) is rewritten every TEXT_EVERY-th frame (5 Hz): a
#: Markdown element costs the page a parse and a layout per change.
TEXT_EVERY = 6

# Finds the address field and types the page's query string into it, the way React sees an
# edit (the native value setter, then an input event). An image that cannot load runs it.
_ADDRESS_SCRIPT = (
    '<img src="data:," alt="" style="display:none" onerror="(function(){'
    "var tries=0;var find=function(){"
    "var el=Array.prototype.find.call(document.querySelectorAll('input'),"
    "function(e){return e.value===&quot;MARKER&quot;;});"
    "if(!el){if(tries++<200){setTimeout(find,50);}return;}"
    "var set=Object.getOwnPropertyDescriptor(HTMLInputElement.prototype,'value').set;"
    "set.call(el,location.search||'?');"
    "el.dispatchEvent(new Event('input',{bubbles:true}));};find();})()\">"
).replace("MARKER", ADDRESS_MARKER.replace("'", "&#39;"))


class PortInUse(OSError):
    """The port asked for is taken (viser would have moved to another one)."""


def _escape(text: str) -> str:
    """Text shown verbatim in viser's Markdown."""
    for ch in "\\`*_[]<>#|":
        text = text.replace(ch, "\\" + ch)
    return text


def _usage_text(usage: np.ndarray, nearest: list[str]) -> str:
    cells = " · ".join(
        f"{n + 1}: {100 * x:.0f} % ({what})" for n, (x, what) in enumerate(zip(usage, nearest))
    )
    return f"**Legs**, use of the nearest limit: {cells}"


class _Page:
    """What every page shows: a header, a message, the platform, the legs' use, the charts."""

    def __init__(self, gui, scene, header: str):
        self.gui, self.scene = gui, scene
        gui.configure_theme(control_width="large", show_logo=False, show_share_button=False)
        # The panel docked at the right, beside the 3-D view rather than over it: the view's
        # canvas is 0.6 times the pixels, and a software renderer's frame is bound by its
        # pixels (docs/viewer.md, "How fast a page draws").
        gui.main_panel.dock_right()
        gui.add_markdown(header)
        self.message = gui.add_markdown("", visible=False)
        self.drawing: PlatformDrawing | None = None
        self.charts: CueCharts | None = None
        self.legs = None
        self.platform: Platform | None = None

    def say(self, text: str | None) -> None:
        """Show ``text`` (None hides the message)."""
        if text is None:
            self.message.visible = False
            return
        self.message.content = f"**{_escape(text)}**"
        self.message.visible = True

    def build(self, platform, head, reference: str, thresholds) -> None:
        """The drawing and the charts for ``platform``."""
        self.platform = platform
        self.drawing = PlatformDrawing(self.scene, platform, head)
        if self.legs is None:
            self.legs = self.gui.add_markdown("")
        if self.charts is None or self.charts.reference != reference:
            if self.charts is not None:
                for h in self.charts.handles:
                    h.remove()
            self.charts = CueCharts(self.gui, reference, thresholds)

    def show(self, u, u_dot, tau, text: bool = True) -> np.ndarray:
        """Draw a state (and, if ``text``, write the legs' use); returns the legs' use."""
        assert self.drawing is not None and self.platform is not None
        usage, nearest = leg_use(self.platform, u, u_dot, tau)
        self.drawing.update(u, leg_colours(usage))
        if text:
            self.legs.content = _usage_text(usage, nearest)
        return usage


class ReplayView(_Page):
    """One page's replay of a run folder.

    Parameters
    ----------
    client : viser ClientHandle
        The page.
    replay : Replay
        The opened run folder.
    """

    def __init__(self, client, replay: Replay):
        super().__init__(client.gui, client.scene, f"**hexapilot view** · `{replay.path.name}`")
        self.client = client
        self.replay = replay
        self.motion: Motion | None = None
        self.time = 0.0
        self.playing = False
        self.speed = 1.0
        self._last = time.monotonic()
        self._dirty = True
        self._frame = -1
        if replay.message is not None:
            self.say(replay.message)
            return
        gui = self.gui
        self.title = gui.add_markdown("")
        self.run = None
        if len(replay.runs) > 1:
            self.run = gui.add_dropdown("run", tuple(replay.runs))
            self.run.on_update(self._on_run)
        self.play = gui.add_button("play", icon=viser.Icon.PLAYER_PLAY)
        self.play.on_click(lambda _: self._toggle())
        self.speed_in = gui.add_dropdown("speed", SPEEDS, initial_value="1")
        self.speed_in.on_update(lambda _: setattr(self, "speed", float(self.speed_in.value)))
        self.slider = gui.add_slider("time [s]", 0.0, 1.0, 0.001, 0.0)
        self.slider.on_update(self._on_slider)
        self.session = gui.add_markdown("", visible=False)  # a recorded session's state
        self.events = gui.add_markdown("", visible=False)  # and its events
        self._load(None)
        _read_address(gui, self._on_address)

    # --- controls ------------------------------------------------------------------------

    def _load(self, name: str | None) -> None:
        try:
            motion = self.replay.load(name)
        except BrokenRun as exc:
            self.motion = None
            self.say(f"this run cannot be shown: {exc}")
            for h in (self.play, self.speed_in, self.slider):
                h.visible = False
            return
        self.motion = motion
        self.say("; ".join(motion.notes) if motion.notes else None)
        self.title.content = f"{_escape(motion.title)}; {motion.duration:.2f} s"
        for h in (self.play, self.speed_in, self.slider):
            h.visible = True
        self.slider.max = motion.duration
        self.slider.marks = tuple((t, "") for t, _, marked in motion.events if marked) or None
        self.time = min(self.time, motion.duration)
        self.session.visible = self.events.visible = motion.states is not None
        if motion.states is not None:
            self.events.content = _events_text(motion.events)
        self.build(motion.platform, motion.head, motion.reference, motion.thresholds)
        self._dirty = True

    def _on_run(self, event) -> None:
        if event.client is not None:
            self._load(self.run.value)

    def _toggle(self) -> None:
        if self.motion is None:
            return
        if not self.playing and self.time >= self.motion.duration:
            self.time = 0.0
        self.playing = not self.playing
        self.play.label = "pause" if self.playing else "play"
        self.play.icon = viser.Icon.PLAYER_PAUSE if self.playing else viser.Icon.PLAYER_PLAY
        self._last = time.monotonic()

    def _on_slider(self, event) -> None:
        if event.client is not None:  # a person moved it (the playback moves it too)
            self.time = float(self.slider.value)
            self._dirty = True

    def _on_address(self, query: str) -> None:
        q = urllib.parse.parse_qs(query.lstrip("?"))
        if "run" in q and self.run is not None:
            name = q["run"][0]
            if name in self.replay.runs:
                self.run.value = name
                self._load(name)
            else:
                self.say(f"?run={name}: no such run here; runs: {', '.join(self.replay.runs)}")
        if "t" in q and self.motion is not None:
            try:
                t = float(q["t"][0])
                if not np.isfinite(t):
                    raise ValueError
            except ValueError:
                self.say(f"?t={q['t'][0]} is not a time in seconds")
                return
            self.time = float(np.clip(t, 0.0, self.motion.duration))
            self._dirty = True

    # --- drawing -------------------------------------------------------------------------

    def tick(self, now: float) -> None:
        """Advance the playback to wall time ``now`` and draw if anything moved.

        Parameters
        ----------
        now : float
            ``time.monotonic()`` [s].
        """
        m = self.motion
        if m is None:
            return
        if self.playing:
            self.time += (now - self._last) * self.speed
            if self.time >= m.duration:
                self.time = m.duration
                self._toggle()
            self._dirty = True
        self._last = now
        if not self._dirty:
            return
        self._dirty = False
        i = m.index(self.time)
        self._frame += 1
        with self.client.atomic():
            text = not self.playing or self._frame % TEXT_EVERY == 0
            self.show(m.u[i], m.u_dot[i], m.tau[i], text=text)
            if text and m.states is not None:
                self.session.content = _session_text(m, i)
            w = window(m.t, self.time)
            self.charts.update(m.t[w], {k: m.cues[k][w] for k in HEAD_SERIES})
            self.slider.value = round(self.time, 3)


#: The most events a recorded session's page lists.
MAX_EVENTS = 40


def _events_text(events: list) -> str:
    """A recorded session's events, listed with their times."""
    if not events:
        return "**Events**: none recorded"
    lines = [f"{t:.3f} s: {_escape(what)}" for t, what, _ in events[:MAX_EVENTS]]
    more = f"  \n... and {len(events) - MAX_EVENTS} more" if len(events) > MAX_EVENTS else ""
    return "**Events** (state and fault marked on the time slider)  \n" + "  \n".join(lines) + more


def _session_text(m: Motion, i: int) -> str:
    """The motion computer's state at sample ``i`` of a session, and the last event by then."""
    t = m.t[i]
    k = bisect.bisect_right([e[0] for e in m.events], t + 1e-9)
    last = (
        f" · last event at {m.events[k - 1][0]:.3f} s: {_escape(m.events[k - 1][1])}" if k else ""
    )
    return f"**State** {_escape(m.states[i])} at {t:.3f} s{last}"


def _read_address(gui, on_address: Callable[[str], None]) -> None:
    """Have the page send its query string (see the module's notes)."""
    field = gui.add_text("page address", initial_value=ADDRESS_MARKER)
    script = gui.add_html(_ADDRESS_SCRIPT)

    def done(event) -> None:
        if event.client is None:
            return
        value = field.value
        field.remove()
        script.remove()
        on_address(value)

    field.on_update(done)


class LiveView(_Page):
    """The view every page shares of a live session.

    Parameters
    ----------
    server : viser.ViserServer
        The viewer's server.
    address : (str, int)
        The motion computer's telemetry address.
    """

    def __init__(self, server, address: tuple[str, int]):
        host, port = address
        super().__init__(
            server.gui, server.scene, f"**hexapilot view** · live from `{host}:{port}`"
        )
        self.server = server
        self.address = address
        self._frames: collections.deque = collections.deque(maxlen=int(WINDOW_S * 60) + 1)
        self._lock = threading.Lock()
        self._arrivals: collections.deque = collections.deque(maxlen=128)
        self._shown_seq = -1
        self._frame = -1
        self.subscriber = TelemetrySubscriber(address, on_message=self._on_message)
        self.state = self.gui.add_markdown("")
        self.counters = self.gui.add_markdown("")
        self.say(self.waiting_text())

    def waiting_text(self) -> str:
        """What the page says while no telemetry comes."""
        host, port = self.address
        s = self.subscriber
        if s.refused:
            return f"the motion computer at {host}:{port} refused this viewer: {s.refused}"
        if s.refused_by_host:
            return (
                f"waiting for the motion computer's telemetry at {host}:{port}: nothing listens "
                "there yet (is hexapilot serve running, with its telemetry at that address?)"
            )
        return f"waiting for the motion computer's telemetry at {host}:{port} (subscribing every second)"

    def _on_message(self, msg: dict) -> None:
        if msg["type"] == "telemetry":
            with self._lock:
                self._frames.append(msg)
                self._arrivals.append(time.monotonic())

    def start(self) -> LiveView:
        """Start subscribing; returns self."""
        self.subscriber.start()
        return self

    def close(self) -> None:
        """Stop subscribing."""
        self.subscriber.close()

    @property
    def connected(self) -> bool:
        """Whether the platform message has come (the view can draw)."""
        return self.drawing is not None

    def _build_from(self, msg: dict) -> None:
        try:
            platform = Platform.from_dict(msg["platform"])
        except (ValueError, TypeError, KeyError) as exc:
            self.say(f"the motion computer's platform message holds no valid platform: {exc}")
            return
        self.build(platform, msg["head"], "aircraft", msg["thresholds"])
        position, look_at = camera_for(platform)
        self.server.initial_camera.position = position
        self.server.initial_camera.look_at = look_at
        for client in self.server.get_clients().values():
            client.camera.position = position
            client.camera.look_at = look_at
        self.say(None)

    def tick(self, now: float) -> None:
        """Draw the newest telemetry, if any came since the last frame.

        Parameters
        ----------
        now : float
            ``time.monotonic()`` [s].
        """
        s = self.subscriber
        if self.drawing is None:
            if s.platform is None:
                self.say(self.waiting_text())
                return
            self._build_from(s.platform)
            if self.drawing is None:
                return
        if not self.server.get_clients():
            return  # nobody looks: nothing to draw (the frames still arrive)
        with self._lock:
            frames = list(self._frames)
            arrivals = [a for a in self._arrivals if a > now - 2.0]
        if not frames:
            return
        last = frames[-1]
        stale = s.last_arrival is not None and now - s.last_arrival > STALE_S
        if stale:
            self.say(
                f"no telemetry for {now - s.last_arrival:.0f} s (the motion computer stopped "
                f"or the link is down); still subscribing to {self.address[0]}:{self.address[1]}"
            )
        if last["seq"] == self._shown_seq:
            return
        if not stale:
            self.say(None if s.refused is None else f"refused: {s.refused}")
        self._shown_seq = last["seq"]
        t = np.array([f["time"] for f in frames])
        keep = np.concatenate([np.diff(t) > 0, [True]])  # a restarted session: newest run only
        if not keep.all():
            first = int(np.nonzero(~keep)[0][-1]) + 1
            frames, t = frames[first:], t[first:]
        w = window(t, t[-1])
        rate = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0]) if len(arrivals) > 2 else 0.0
        # The charts and the text go alone (a batch of controls only is drawn at once); the
        # 3-D scene, which costs a render, every SCENE_EVERY-th frame.
        self._frame += 1
        with self.server.atomic():
            if w.size >= 2:
                cues = {k: np.array([frames[i]["head"][k] for i in w]) for k in HEAD_SERIES}
                self.charts.update(t[w], cues)
            if self._frame % TEXT_EVERY == 0:
                self.state.content = _state_text(last, rate)
                self.counters.content = _counters_text(last, s)
        if self._frame % SCENE_EVERY == 0:
            with self.server.atomic():
                self.show(
                    last["pose"],
                    last["pose_rate"],
                    last["torque"],
                    text=self._frame % TEXT_EVERY == 0,
                )


def _state_text(f: dict, rate: float) -> str:
    fault = f" · fault: {_escape(f['fault'])}" if f["fault"] else ""
    wd = f["watchdog"]
    age = "no host sample yet" if wd["age"] is None else f"{1e3 * wd['age']:.0f} ms"
    fading = " · **fading to neutral**" if wd["fading"] else ""
    return (
        f"**State** {f['state']}{fault} · mode {f['mode']} · session {f['time']:.2f} s · "
        f"telemetry {rate:.0f} Hz (seq {f['seq']})  \n"
        f"**Watchdog**: newest host sample {age} old, timeout {1e3 * wd['timeout']:.0f} ms{fading}"
    )


def _counters_text(f: dict, s: TelemetrySubscriber) -> str:
    c = f["counters"]
    p = c["packets"]
    rejected = ", ".join(f"{k} {n}" for k, n in p["rejected"].items() if n) or "none"
    return (
        f"**Ticks** {c['ticks']} · deadline misses {c['deadline_misses']}  \n"
        f"**Packets** received {p['received']} · accepted {p['accepted']} · rejected: "
        f"{_escape(rejected)}  \n"
        f"**Telemetry** dropped by the server {c['telemetry_dropped']} · received here "
        f"{s.received} · invalid here {s.invalid}"
    )


class Viewer:
    """The viewer's server and its drawing loop.

    Parameters
    ----------
    host : str
        The bind address.
    port : int
        The port (0: any free one).

    Raises
    ------
    PortInUse
        ``port`` is taken.
    """

    def __init__(self, host: str, port: int):
        with contextlib.redirect_stdout(io.StringIO()):  # viser's banner, whatever verbose says
            self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.port = int(self.server.get_port())
        if port != 0 and self.port != port:
            self._stop_server()
            raise PortInUse(f"port {port} on {host} is in use; choose another with --port")
        self.host = host
        self._views: list = []
        self._lock = threading.Lock()
        self._stop = threading.Event()

    @property
    def url(self) -> str:
        """The page's address."""
        host = "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host
        return f"http://{host}:{self.port}/"

    def replay(self, replay: Replay) -> None:
        """Serve ``replay``: each page that connects gets its own :class:`ReplayView`.

        Parameters
        ----------
        replay : Replay
            The opened run folder.
        """
        cameras: dict = {}

        def connect(client) -> None:
            view = ReplayView(client, replay)
            if view.platform is not None:
                position, look_at = cameras.setdefault(
                    view.platform.radius, camera_for(view.platform)
                )
                client.camera.position, client.camera.look_at = position, look_at
            with self._lock:
                self._views.append(view)

        def disconnect(client) -> None:
            with self._lock:
                self._views = [v for v in self._views if getattr(v, "client", None) is not client]

        self.server.on_client_connect(connect)
        self.server.on_client_disconnect(disconnect)

    def live(self, address: tuple[str, int]) -> LiveView:
        """Serve the live session at ``address``; returns its view.

        Parameters
        ----------
        address : (str, int)
            The motion computer's telemetry address.
        """
        view = LiveView(self.server, address).start()
        with self._lock:
            self._views.append(view)
        return view

    def run(self, duration: float | None = None, until: Callable[[], bool] | None = None) -> None:
        """Draw every page at :data:`FRAME_HZ` until :meth:`stop`, ``duration`` seconds, or
        ``until()`` is true.

        Parameters
        ----------
        duration : float, optional
            Seconds to serve.
        until : callable, optional
            Checked every frame; True ends the loop.
        """
        t0 = time.monotonic()
        period = 1.0 / FRAME_HZ
        next_frame = t0
        while not self._stop.is_set():
            now = time.monotonic()
            if duration is not None and now - t0 >= duration:
                return
            if until is not None and until():
                return
            with self._lock:
                views = list(self._views)
            for v in views:
                v.tick(now)
            next_frame = max(next_frame + period, now)
            self._stop.wait(max(0.0, next_frame - time.monotonic()))

    def stop(self) -> None:
        """Stop the loop, the subscribers and the server."""
        self._stop.set()
        with self._lock:
            views = list(self._views)
        for v in views:
            if isinstance(v, LiveView):
                v.close()
        self._stop_server()

    def _stop_server(self) -> None:
        with contextlib.redirect_stdout(io.StringIO()):  # "(viser) Server stopped"
            self.server.stop()
