"""A recorded session of the motion computer (``hexapilot serve --out DIR``), read back.

The folder holds (docs/online.md, "The recorded session"): ``commands.bin`` (one command
packet per tick), ``inputs.bin`` (every datagram read, as received, with its tick, its verdict
and its arrival time), ``ticks.bin`` (each tick's timing), ``events.jsonl`` (state transitions,
faults, envelope limiting, the watchdog) and ``session.json`` (the summary; rewritten every
second, ``"complete": true`` once the session ended). The recorder writes as it goes, so a
session killed with SIGKILL reads back up to its last second: a trailing partial record is
dropped, and a missing or stale session.json is rebuilt from the streams where it can be.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hexapilot import _core
from hexapilot.online.packets import COMMAND_DTYPE, decode_commands

__all__ = ["INPUT_DTYPE", "TICK_DTYPE", "Session", "read_session"]

COMMANDS_FILE = "commands.bin"
INPUTS_FILE = "inputs.bin"
TICKS_FILE = "ticks.bin"
EVENTS_FILE = "events.jsonl"
SUMMARY_FILE = "session.json"

#: ticks.bin's record (24 bytes): the tick, datagrams read, missed (0/1), state, how late the
#: thread woke [ns], the tick's compute time [ns], the latency from the newest sample's arrival
#: to this command [ns] (-1: no new sample used), deadlines skipped after a miss.
TICK_DTYPE = np.dtype(
    [
        ("seq", "<u4"),
        ("reads", "<u2"),
        ("missed", "u1"),
        ("state", "u1"),
        ("wake_late_ns", "<i4"),
        ("compute_ns", "<i4"),
        ("latency_ns", "<i4"),
        ("skipped", "<u4"),
    ]
)
#: inputs.bin's record (424 bytes): the tick that read it, the verdict (a packet reason code),
#: the format (0 FlightGear, 1 hexapilot), the datagram's length, its arrival time
#: (SO_TIMESTAMPNS, CLOCK_REALTIME [ns]) and its first 408 bytes.
INPUT_DTYPE = np.dtype(
    [
        ("tick", "<u4"),
        ("reason", "u1"),
        ("format", "u1"),
        ("size", "<u2"),
        ("arrival_ns", "<i8"),
        ("data", "V408"),
    ]
)


def _records(path: Path, dtype: np.dtype) -> np.ndarray:
    if not path.is_file():
        return np.zeros(0, dtype=dtype)
    raw = path.read_bytes()
    n = len(raw) // dtype.itemsize  # a killed writer may leave a partial record: dropped
    return np.frombuffer(raw[: n * dtype.itemsize], dtype=dtype)


def _events(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:  # a line cut by a kill
            break
    return out


@dataclass
class Session:
    """A recorded session.

    Attributes
    ----------
    folder : Path
    commands : ndarray of COMMAND_DTYPE (ticks,)
        Every command, one per tick (hexapilot.online.packets: ``state``, ``time``,
        ``crank_angle``, ``pose``, ``pose_command``, ...).
    ticks : ndarray of TICK_DTYPE (ticks,)
    inputs : ndarray of INPUT_DTYPE (datagrams,)
    events : list of dict
        events.jsonl, in order.
    summary : dict
        session.json (``complete`` False when the session did not end cleanly).
    """

    folder: Path
    commands: np.ndarray
    ticks: np.ndarray
    inputs: np.ndarray
    events: list = field(default_factory=list)
    summary: dict = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        """The session ended cleanly (session.json says so)."""
        return bool(self.summary.get("complete", False))

    @property
    def rate_hz(self) -> float:
        """The loop's rate [Hz]."""
        return float(self.summary.get("rate_hz", 1000.0))

    @property
    def t(self) -> np.ndarray:
        """The ticks' times (N,) [s]."""
        return np.asarray(self.commands["time"], dtype=float)

    def states(self) -> list[str]:
        """Each tick's state name (N,)."""
        names = _core.MOTION_STATES
        return [names[s] for s in self.commands["state"]]

    def datagram(self, i: int) -> bytes:
        """Datagram i's bytes as received (its first 408 bytes for a longer one).

        Parameters
        ----------
        i : int
            The row of :attr:`inputs`.
        """
        r = self.inputs[i]
        return bytes(r["data"])[: min(int(r["size"]), 408)]


def read_session(folder) -> Session:
    """Read a recorded session folder.

    Parameters
    ----------
    folder : path
        What ``hexapilot serve --out`` wrote.

    Returns
    -------
    Session

    Raises
    ------
    FileNotFoundError
        The folder has no commands.bin (not a session).
    """
    folder = Path(folder)
    if not (folder / COMMANDS_FILE).is_file():
        raise FileNotFoundError(f"{folder} is not a recorded session: no {COMMANDS_FILE}")
    raw = (folder / COMMANDS_FILE).read_bytes()
    commands = decode_commands(raw) if raw else np.zeros(0, dtype=COMMAND_DTYPE)
    summary = {}
    if (folder / SUMMARY_FILE).is_file():
        try:
            summary = json.loads((folder / SUMMARY_FILE).read_text(encoding="utf-8"))
        except json.JSONDecodeError:
            summary = {}
    summary.setdefault("complete", False)
    return Session(
        folder=folder,
        commands=commands,
        ticks=_records(folder / TICKS_FILE, TICK_DTYPE),
        inputs=_records(folder / INPUTS_FILE, INPUT_DTYPE),
        events=_events(folder / EVENTS_FILE),
        summary=summary,
    )
