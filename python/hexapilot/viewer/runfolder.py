"""Run folders as motions to replay: what each command writes, read back for the viewer.

A run folder is one with ``manifest.json`` (:class:`hexapilot.io.RunFolder`); its metadata's
``command`` says what it holds:

- ``cue``: ``series.npz`` with the achieved and commanded poses, torques and the motion at
  the head (aircraft and platform, both perceived); the platform is the run's ``--platform``
  (a preset's name or a TOML file), the head its ``--head`` or the default.
- ``simulate``, ``animate``: ``config.toml`` (the scenario as run: its plant) and
  ``series.npz``; the motion at the head (default head point) is computed from the achieved
  pose, and the commanded pose's stands where a cue run has the aircraft's.
- ``reproduce``: one run per ``series/NAME.npz`` (``path1_ctc`` ... ``twist_ctc``), each on
  its scenario's plant, shown as the simulate runs are.
- ``serve``: the motion computer's recorded session (docs/online.md, "The recorded session",
  read by :func:`hexapilot.online.session.read_session`): every tick's command carries the
  achieved pose, its rate, the torques and the motion at the head (aircraft and platform, both
  perceived) as the computer computed them; the platform is the one session.json records (or
  the run's ``--platform``), the state and the events (state transitions, faults, envelope
  limiting, the watchdog) are its own.

Any other command's folder holds no motion; a folder whose files are missing or do not read
is broken. Both come back as a :class:`Replay` with a ``message`` that says which and why, so
that the page can show it; only a folder that is not a run folder at all raises.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hexapilot._core import FAULT_CAUSES, MOTION_STATES, Platform
from hexapilot.cueing.head import DEFAULT_HEAD, head_motion
from hexapilot.cueing.perception import THRESHOLDS, perceive
from hexapilot.online.computer import session_platform
from hexapilot.online.session import COMMANDS_FILE, read_session
from hexapilot.online.telemetry import HEAD_SERIES

__all__ = [
    "MOTION_COMMANDS",
    "Motion",
    "NotARunFolder",
    "Replay",
    "open_run_folder",
]

#: The commands whose run folders carry a motion (``serve``: a recorded session).
MOTION_COMMANDS = ("cue", "simulate", "animate", "reproduce", "serve")
#: A recorded session's ticks are kept at most this often [Hz] (a 1 kHz session: every 5th
#: tick and its last): finer than a page's frames (30 Hz) and a chart's points (100 in 8 s).
SESSION_HZ = 200.0
#: The events of a session marked on the time slider (the others are listed only).
MARKED_EVENTS = ("state", "fault")


class NotARunFolder(ValueError):
    """The path is not a hexapilot run folder (no such folder, or no manifest.json)."""


class BrokenRun(ValueError):
    """A run's files are missing or do not read (the message says which)."""


@dataclass
class Motion:
    """One run's motion, ready to draw.

    Attributes
    ----------
    title : str
        What the run is (command, scenario or manoeuvre, platform).
    platform : Platform
        The mechanism that moved (the plant).
    t : ndarray (N,)
        Sample times [s], increasing.
    u, u_dot : ndarray (N, 6)
        Achieved pose and its rate [m, rad, /s].
    u_d : ndarray (N, 6)
        Commanded pose.
    tau : ndarray (N, 6)
        Crank torques [N m].
    head : ndarray (3,)
        The head point in the platform's frame [m].
    cues : dict of str to ndarray (N, 3)
        The motion at the head by :data:`~hexapilot.online.telemetry.HEAD_SERIES` name.
    reference : str
        What the ``aircraft_*`` cues are: "aircraft", or "commanded" (the commanded pose's
        motion, for runs without an aircraft).
    thresholds : ndarray (6,)
        Perception thresholds (force x, y, z [m/s^2], roll, pitch, yaw [rad/s]).
    notes : list of str
        What the page should say beside the motion (a failed run's status, ...).
    states : ndarray of str (N,), optional
        The motion computer's state at each sample, with its fault (a recorded session).
    events : list of (float, str, bool)
        Time [s], what happened, and whether it is marked on the time slider (a recorded
        session's events.jsonl).
    """

    title: str
    platform: Platform
    t: np.ndarray
    u: np.ndarray
    u_dot: np.ndarray
    u_d: np.ndarray
    tau: np.ndarray
    head: np.ndarray
    cues: dict
    reference: str = "aircraft"
    thresholds: np.ndarray = field(default_factory=lambda: THRESHOLDS.copy())
    notes: list = field(default_factory=list)
    states: np.ndarray | None = None
    events: list = field(default_factory=list)

    @property
    def duration(self) -> float:
        """The run's end time [s]."""
        return float(self.t[-1])

    def index(self, time: float) -> int:
        """The sample at or just before ``time`` (clamped to the run).

        Parameters
        ----------
        time : float
            Time [s].
        """
        return int(np.clip(np.searchsorted(self.t, time, side="right") - 1, 0, self.t.size - 1))


@dataclass
class Replay:
    """A run folder opened for the viewer.

    Attributes
    ----------
    path : Path
        The folder.
    command : str or None
        The command that wrote it (its manifest's metadata).
    runs : dict of str to callable
        Each run's name and a function that loads its :class:`Motion` (raising
        :class:`BrokenRun`); one run for every kind but ``reproduce``.
    message : str or None
        Why nothing can be shown (no motion, broken), or None.
    status : str
        The manifest's status ("complete", "failed", ...).
    """

    path: Path
    command: str | None
    runs: dict
    message: str | None = None
    status: str = "complete"

    def load(self, name: str | None = None) -> Motion:
        """A run's motion (the first run by default).

        Parameters
        ----------
        name : str, optional
            One of :attr:`runs`.

        Raises
        ------
        BrokenRun
            Its files are missing or do not read.
        KeyError
            No run of that name.
        """
        if not self.runs:
            raise BrokenRun(self.message or f"{self.path} has no run to show")
        name = next(iter(self.runs)) if name is None else name
        motion = self.runs[name]()
        if self.status != "complete":
            motion.notes.insert(0, f"the run folder's manifest says '{self.status}'")
        return motion


# --- reading -----------------------------------------------------------------------------------


def _npz(path: Path, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The arrays ``keys`` of an npz file, checked: present, numeric, finite, one row per sample."""
    if not path.is_file():
        raise BrokenRun(f"{path.name} is missing")
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
            missing = [k for k in keys if k not in z.files]
            if missing:
                raise BrokenRun(f"{path.name} lacks {', '.join(missing)}")
            out = {k: np.asarray(z[k], dtype=float) for k in keys}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        if isinstance(exc, BrokenRun):
            raise
        raise BrokenRun(f"{path.name} does not read: {exc}") from None
    t = out["t"]
    if t.ndim != 1 or t.size < 2:
        raise BrokenRun(f"{path.name}: t has {t.size} samples; a motion needs two or more")
    if not np.all(np.diff(t) > 0):
        raise BrokenRun(f"{path.name}: t is not increasing")
    for k, a in out.items():
        if a.shape[0] != t.size:
            raise BrokenRun(f"{path.name}: {k} has {a.shape[0]} rows, t has {t.size}")
        if not np.all(np.isfinite(a)):
            raise BrokenRun(f"{path.name}: {k} has values that are not finite")
    return out


def _platform_of_cue(meta: dict, folder: Path) -> Platform:
    given = (meta.get("parameters") or {}).get("platform") or "prototype"
    if given in Platform.preset_names:
        return Platform.preset(given)
    for candidate in (Path(given), folder / given, folder.parent / given):
        if candidate.is_file():
            try:
                return Platform.from_toml(candidate)
            except (ValueError, TypeError, OSError) as exc:
                raise BrokenRun(
                    f"the run's platform file {candidate} does not read: {exc}"
                ) from None
    raise BrokenRun(
        f"the run's platform came from {given!r}, which is neither a preset "
        f"({', '.join(Platform.preset_names)}) nor a file found from here"
    )


def _cue_motion(folder: Path, meta: dict) -> Motion:
    arrays = _npz(folder / "series.npz", ("t", "u", "u_dot", "u_d", "tau", *HEAD_SERIES))
    platform = _platform_of_cue(meta, folder)
    params = meta.get("parameters") or {}
    head = np.asarray(params.get("head") or DEFAULT_HEAD, dtype=float)
    src = params.get("source") or {}
    what = (
        f"{src.get('aircraft')} {src.get('manoeuvre')}"
        if "aircraft" in src
        else f"recorded motion {Path(str(src.get('file', ''))).name}"
    )
    notes = _status_notes(folder)
    return Motion(
        title=f"cue: {what} on {params.get('platform') or 'prototype'}",
        platform=platform,
        t=arrays["t"],
        u=arrays["u"],
        u_dot=arrays["u_dot"],
        u_d=arrays["u_d"],
        tau=arrays["tau"],
        head=head,
        cues={k: arrays[k] for k in HEAD_SERIES},
        reference="aircraft",
        notes=notes,
    )


def _loop_motion(series: Path, platform: Platform, title: str, notes: list) -> Motion:
    """A closed-loop run's motion (simulate's series): the head's, computed."""
    a = _npz(series, ("t", "u", "u_dot", "u_ddot", "u_d", "u_d_dot", "u_d_ddot", "tau"))
    t = a["t"]
    d = np.diff(t)
    if np.max(np.abs(d - d.mean())) > 1e-6 * d.mean():
        raise BrokenRun(f"{series.name}: t is not evenly spaced")
    head = np.asarray(DEFAULT_HEAD, dtype=float)
    f_p, w_p = head_motion(platform, a["u"], a["u_dot"], a["u_ddot"], head)
    f_r, w_r = head_motion(platform, a["u_d"], a["u_d_dot"], a["u_d_ddot"], head)
    pf_p, pw_p = perceive(t, f_p, w_p)
    pf_r, pw_r = perceive(t, f_r, w_r)
    cues = dict(zip(HEAD_SERIES, (f_r, w_r, f_p, w_p, pf_r, pw_r, pf_p, pw_p), strict=True))
    return Motion(
        title=title,
        platform=platform,
        t=t,
        u=a["u"],
        u_dot=a["u_dot"],
        u_d=a["u_d"],
        tau=a["tau"],
        head=head,
        cues=cues,
        reference="commanded",
        notes=notes,
    )


def _plant_of(scenario: str) -> Platform:
    from hexapilot.scenario import ScenarioError, load_scenario

    try:
        return load_scenario(scenario).make_plant()
    except (ScenarioError, ValueError, OSError) as exc:
        raise BrokenRun(f"the run's scenario {scenario} does not load: {exc}") from None


def _status_notes(folder: Path) -> list:
    m = folder / "metrics.json"
    if not m.is_file():
        return []
    try:
        d = json.loads(m.read_text())
    except (OSError, ValueError):
        return ["metrics.json does not read"]
    if d.get("status", "ok") == "ok":
        return []
    return [f"the run ended with status {d.get('status')}: {d.get('message', '')}".rstrip(": ")]


def _event_text(e: dict) -> str:
    """One events.jsonl record in words."""
    kind = e.get("event", "?")
    if kind == "state":
        return f"state {e.get('state')}" + (f" (fault: {e['fault']})" if e.get("fault") else "")
    if kind == "fault":
        where = f", {e['limit']} of leg {e.get('leg', '?'):g}" if "limit" in e else ""
        return f"fault: {e.get('cause')}{where}"
    if kind == "limit_begin":
        return f"envelope limiting: {e.get('limit')} of leg {e.get('leg')}"
    if kind == "limit_end":
        return f"envelope limiting ends (after {e.get('ticks', 0):g} ticks)"
    if kind == "host_lost":
        return f"host lost (newest sample {e.get('age_s', 0):.2f} s old): fading to neutral"
    if kind == "host_back":
        return "host back"
    if kind == "request":
        return f"host asks: {e.get('command')}"
    if kind == "realtime":
        yes = {True: "yes", False: "no"}
        return (
            f"real time: SCHED_FIFO {yes.get(e.get('sched_fifo'), '?')}, "
            f"mlockall {yes.get(e.get('mlockall'), '?')}"
        )
    if kind == "adapter_error":
        return "hardware adapter error"
    if kind == "washout_failure":
        return f"washout failure ({e.get('reason')}): back to neutral, then cueing again"
    return str(kind)


def _session_platform(summary: dict, meta: dict, folder: Path) -> Platform:
    """The platform session.json records; else the run's ``--platform`` (the manifest's)."""
    try:
        platform = session_platform(summary)
    except (ValueError, TypeError, KeyError) as exc:
        raise BrokenRun(f"session.json's platform does not read: {exc}") from None
    if platform is not None:
        return platform
    if (meta.get("parameters") or {}).get("platform"):
        return _platform_of_cue(meta, folder)
    raise BrokenRun(
        "session.json is missing or names no platform, and the manifest gives no --platform: "
        "the session's mechanism is unknown"
    )


def _session_motion(folder: Path, meta: dict) -> Motion:
    """A recorded session's motion, every tick's command kept at most :data:`SESSION_HZ`."""
    if not (folder / COMMANDS_FILE).is_file():
        raise BrokenRun(f"{COMMANDS_FILE} (the session's commands, one a tick) is missing")
    try:
        s = read_session(folder)
    except (OSError, ValueError) as exc:
        raise BrokenRun(f"{COMMANDS_FILE} does not read: {exc}") from None
    n = len(s.commands)
    if n < 2:
        raise BrokenRun(f"{COMMANDS_FILE} holds {n} tick(s); a motion needs two or more")
    stride = max(1, round(s.rate_hz / SESSION_HZ))
    rows = s.commands[np.unique(np.append(np.arange(0, n, stride), n - 1))]
    t = np.asarray(rows["time"], dtype=float)
    if not np.all(np.diff(t) > 0):
        raise BrokenRun(f"{COMMANDS_FILE}: the ticks' times are not increasing")
    keys = ("pose", "pose_rate", "pose_command", "torque", *HEAD_SERIES)
    arrays = {k: np.array(rows[k], dtype=float) for k in keys}
    for k, a in arrays.items():
        bad = np.flatnonzero(~np.all(np.isfinite(a), axis=1))
        if bad.size:
            raise BrokenRun(f"{COMMANDS_FILE}: {k} is not finite at {t[bad[0]]:.3f} s")
    platform = _session_platform(s.summary, meta, folder)
    settings = s.summary.get("settings") or {}
    names = np.array(MOTION_STATES, dtype=object)[rows["state"]]
    faults = rows["fault"]
    states = np.array(
        [f"{x} ({FAULT_CAUSES[f]})" if f else x for x, f in zip(names, faults)], dtype=object
    )
    events = [
        (float(e.get("time", 0.0)), _event_text(e), e.get("event") in MARKED_EVENTS)
        for e in s.events
    ]
    notes = []
    if not s.complete:
        notes.append(
            f"the session did not end cleanly (session.json does not say complete: killed, or "
            f"still recording); shown up to its last tick, {t[-1]:.2f} s"
        )
    return Motion(
        title=f"serve: recorded session, {settings.get('mode', 'mda')} mode, "
        f"{settings.get('platform_name') or (meta.get('parameters') or {}).get('platform') or 'platform'}"
        f", {n} ticks at {s.rate_hz:g} Hz",
        platform=platform,
        t=t,
        u=arrays["pose"],
        u_dot=arrays["pose_rate"],
        u_d=arrays["pose_command"],
        tau=arrays["torque"],
        head=np.asarray(settings.get("head") or DEFAULT_HEAD, dtype=float),
        cues={k: arrays[k] for k in HEAD_SERIES},
        reference="aircraft",
        notes=notes,
        states=states,
        events=events,
    )


def _simulate_runs(folder: Path, meta: dict) -> dict[str, Callable[[], Motion]]:
    params = meta.get("parameters") or {}
    title = f"{meta.get('command')}: scenario {params.get('scenario', '?')}, {params.get('controller', '?')}"

    def load() -> Motion:
        config = folder / "config.toml"
        if not config.is_file():
            raise BrokenRun("config.toml (the scenario as run) is missing")
        return _loop_motion(
            folder / "series.npz", _plant_of(str(config)), title, _status_notes(folder)
        )

    return {"run": load}


def _reproduce_runs(folder: Path) -> dict[str, Callable[[], Motion]]:
    runs = {}
    for f in sorted((folder / "series").glob("*.npz")):
        scenario = f.stem.rsplit("_", 1)[0]  # path1_ctc -> path1, twist_ctc -> twist

        def load(f=f, scenario=scenario) -> Motion:
            return _loop_motion(f, _plant_of(scenario), f"reproduce: {f.stem}", [])

        runs[f.stem] = load
    return runs


def open_run_folder(path: str | Path) -> Replay:
    """Open a run folder for replay.

    Parameters
    ----------
    path : path
        The run folder (or a hidden ``.NAME.partial`` one).

    Returns
    -------
    Replay
        Its runs, or a ``message`` saying why it has none to show (a command that writes no
        motion, a manifest or series that do not read).

    Raises
    ------
    NotARunFolder
        No such folder, or one without ``manifest.json``.
    """
    folder = Path(path)
    if not folder.exists():
        raise NotARunFolder(f"{folder} does not exist")
    if not folder.is_dir():
        raise NotARunFolder(f"{folder} is a file, not a run folder")
    manifest = folder / "manifest.json"
    if not manifest.is_file():
        raise NotARunFolder(
            f"{folder} is not a hexapilot run folder (no manifest.json); give a folder that "
            f"{', '.join(MOTION_COMMANDS)} wrote"
        )
    try:
        m = json.loads(manifest.read_text(encoding="utf-8"))
        if not isinstance(m, dict):
            raise ValueError("not a JSON object")
    except (OSError, ValueError) as exc:
        return Replay(folder, None, {}, f"manifest.json does not read ({exc}): a broken run folder")
    meta = m.get("meta") if isinstance(m.get("meta"), dict) else {}
    command = meta.get("command")
    status = str(m.get("status", "unknown"))
    if command not in MOTION_COMMANDS:
        return Replay(
            folder,
            command,
            {},
            f"this run folder was written by `hexapilot {command}`, which records no motion of "
            f"the platform; the viewer replays the run folders of {', '.join(MOTION_COMMANDS)}",
            status,
        )
    if command == "cue":
        runs = {"run": lambda: _cue_motion(folder, meta)}
    elif command == "serve":
        runs = {"session": lambda: _session_motion(folder, meta)}
    elif command == "reproduce":
        runs = _reproduce_runs(folder)
        if not runs:
            return Replay(folder, command, {}, "series/ holds no run (no series/*.npz)", status)
    else:
        runs = _simulate_runs(folder, meta)
    return Replay(folder, command, runs, None, status)
