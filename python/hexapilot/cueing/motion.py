"""The aircraft's motion at the pilot's head: a data object, and its CSV form.

The CSV form (docs/cueing.md, "Recorded flight data"): optional comment lines starting with
``#``, then a header naming the columns with their units, then one row per sample::

    t_s,fx_m_s2,fy_m_s2,fz_m_s2,p_rad_s,q_rad_s,r_rad_s[,roll_rad,pitch_rad,yaw_rad]

in the pilot's frame (x forward, y left, z up; trim gives fz about +9.8). Column order is free;
extra columns are ignored, whatever they hold. Times must be strictly increasing and evenly spaced within
:data:`GAP_FACTOR` of the median step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: CSV column names (with units) of each field, in order.
TIME_COLUMN = "t_s"
FORCE_COLUMNS = ("fx_m_s2", "fy_m_s2", "fz_m_s2")
RATE_COLUMNS = ("p_rad_s", "q_rad_s", "r_rad_s")
ATTITUDE_COLUMNS = ("roll_rad", "pitch_rad", "yaw_rad")
#: A step longer than this many median steps is a gap (an error).
GAP_FACTOR = 2.0
#: The most rows a motion CSV may hold: an hour at about 550 Hz, 160 MB of samples once read;
#: the count is taken before any row is parsed. (The cueing chain bounds its own sample count
#: too: :data:`hexapilot.cueing.chain.MAX_CHAIN_SAMPLES`.)
MAX_SAMPLES = 2_000_000


def _series(name: str, a, n: int | None, cols: int) -> np.ndarray:
    a = np.array(a, dtype=float)
    want = (n, cols) if cols else (n,)
    if a.ndim != len(want) or (cols and a.shape[1] != cols) or (n is not None and a.shape[0] != n):
        shape = f"({'N' if n is None else n}{', ' + str(cols) if cols else ','})"
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"{name} has a non-finite value at sample {bad[0][0]}")
    return a


def check_times(t: np.ndarray, where: str = "t") -> None:
    """Strictly increasing, evenly spaced times, else ValueError naming the first bad sample.

    Parameters
    ----------
    t : ndarray (N,)
        The times [s].
    where : str
        What the times belong to, for the message.
    """
    if t.size < 2:
        raise ValueError(f"{where}: at least two samples are needed, got {t.size}")
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0.0)
    if bad.size:
        k = bad[0] + 1
        what = "duplicate" if dt[bad[0]] == 0.0 else "unsorted"
        raise ValueError(
            f"{where}: {what} time at sample {k} (t = {t[k]:g} s after {t[k - 1]:g} s)"
        )
    step = float(np.median(dt))
    gap = np.flatnonzero(dt > GAP_FACTOR * step)
    if gap.size:
        k = gap[0]
        raise ValueError(
            f"{where}: gap of {dt[k]:g} s after t = {t[k]:g} s (sample {k}); the median step is {step:g} s"
        )


@dataclass
class AircraftMotion:
    """An aircraft's motion at the pilot's head, in the pilot's frame (x fwd, y left, z up).

    Attributes
    ----------
    t : ndarray (N,)
        Sample times [s], strictly increasing, evenly spaced (gaps are refused).
    specific_force : ndarray (N, 3)
        Acceleration minus gravity at the pilot's head [m/s^2]; trim gives about (0, 0, +g).
    angular_velocity : ndarray (N, 3)
        Body rates about the pilot's frame's axes (roll, pitch, yaw) [rad/s].
    attitude : ndarray (N, 3) or None
        The aircraft's Euler angles (roll phi, pitch theta, yaw psi) [rad] in its own
        convention (north-east-down, psi unwrapped), for plots and records only.
    source : dict
        Where it came from (aircraft, manoeuvre, JSBSim version, properties, file).
    """

    t: np.ndarray
    specific_force: np.ndarray
    angular_velocity: np.ndarray
    attitude: np.ndarray | None = None
    source: dict = field(default_factory=dict)

    def __post_init__(self):
        self.t = _series("t", self.t, None, 0)
        n = self.t.size
        self.specific_force = _series("specific_force", self.specific_force, n, 3)
        self.angular_velocity = _series("angular_velocity", self.angular_velocity, n, 3)
        if self.attitude is not None:
            self.attitude = _series("attitude", self.attitude, n, 3)
        check_times(self.t)

    @property
    def duration(self) -> float:
        """t[-1] - t[0] [s]."""
        return float(self.t[-1] - self.t[0])

    def resample(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Linear interpolation at t[0] + k dt, k = 0..floor(duration / dt).

        Returns
        -------
        t : ndarray (n,) from 0 [s]; specific_force, angular_velocity : ndarray (n, 3)
        """
        n = int(np.floor(self.duration / dt + 1e-9)) + 1
        tk = np.arange(n) * dt
        ts = self.t - self.t[0]
        f = np.column_stack([np.interp(tk, ts, self.specific_force[:, i]) for i in range(3)])
        w = np.column_stack([np.interp(tk, ts, self.angular_velocity[:, i]) for i in range(3)])
        return tk, f, w

    def to_csv(self, path) -> Path:
        """Write the CSV form (header with units; attitude columns when present), atomically.

        Every value is written with 17 significant digits, so the file reads back to the same
        samples (a time of 1.7e9 s, an epoch, keeps its 1 ms steps). The file is written beside
        its name and renamed over it (:func:`hexapilot.io.write_atomic`): killed mid-write, the
        old file stays whole.

        Parameters
        ----------
        path : path
            The CSV file to write.
        """
        import io as _io

        from hexapilot.io import write_atomic

        cols = [TIME_COLUMN, *FORCE_COLUMNS, *RATE_COLUMNS]
        data = [self.t[:, None], self.specific_force, self.angular_velocity]
        if self.attitude is not None:
            cols += ATTITUDE_COLUMNS
            data.append(self.attitude)
        buf = _io.StringIO()
        buf.write("# hexapilot aircraft motion, pilot's frame (x forward, y left, z up)\n")
        buf.write("".join(f"# {k}: {v}\n" for k, v in self.source.items()))
        np.savetxt(
            buf, np.hstack(data), delimiter=",", header=",".join(cols), comments="", fmt="%.17g"
        )
        return write_atomic(path, buf.getvalue())

    @classmethod
    def from_csv(cls, path) -> AircraftMotion:
        """Read the CSV form; ValueError naming the file and the column, row or byte at fault.

        UTF-8 (a byte-order mark is allowed); ``#`` lines are comments; the columns of
        :data:`TIME_COLUMN`, :data:`FORCE_COLUMNS` and :data:`RATE_COLUMNS` are needed, the three
        :data:`ATTITUDE_COLUMNS` are read when all three are there (some but not all is an
        error), any other column is ignored whatever it holds. A column named twice, a value
        that is not a number, NaN or inf, duplicate, unsorted or gapped times and more than
        :data:`MAX_SAMPLES` rows are refused; the rows are counted before any is parsed.

        Parameters
        ----------
        path : path
            The CSV file to read (docs/cueing.md gives its columns).
        """
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no such motion file: {path}")
        try:
            header, rows = _scan(path)
            cols = _columns(path, header)
            table = _parse(path, header, cols, rows)
        except UnicodeDecodeError as e:
            raise ValueError(
                f"{path}: not UTF-8 text (byte {e.object[e.start]:#04x} at offset {e.start})"
            ) from None
        col = dict(zip(cols, table.T))
        try:
            check_times(col[TIME_COLUMN], where=str(path))
        except ValueError as e:
            raise ValueError(str(e)) from None
        att = None
        if ATTITUDE_COLUMNS[0] in col:
            att = np.column_stack([col[c] for c in ATTITUDE_COLUMNS])
        return cls(
            col[TIME_COLUMN],
            np.column_stack([col[c] for c in FORCE_COLUMNS]),
            np.column_stack([col[c] for c in RATE_COLUMNS]),
            att,
            source={"file": str(path)},
        )


def _lines(path: Path):
    """The file's data lines (not blank, not comments), streamed."""
    with open(path, encoding="utf-8-sig", newline="") as fh:
        for ln in fh:
            if ln.strip() and not ln.lstrip().startswith("#"):
                yield ln.rstrip("\r\n")


def _scan(path: Path) -> tuple[list[str], int]:
    """(header cells, number of data rows): one streaming pass, nothing kept."""
    header, rows = None, 0
    for ln in _lines(path):
        if header is None:
            header = [h.strip() for h in ln.split(",")]
        else:
            rows += 1
            if rows > MAX_SAMPLES:
                raise ValueError(
                    f"{path}: more than {MAX_SAMPLES:,} samples; at most {MAX_SAMPLES:,} are read "
                    "(split the recording, or resample it to a coarser step)"
                )
    if header is None:
        raise ValueError(f"{path}: no header line")
    return header, rows


def _columns(path: Path, header: list[str]) -> list[str]:
    """The columns read, in the order time, forces, rates[, attitude]; refusals name them."""
    twice = sorted({h for h in header if header.count(h) > 1})
    if twice:
        raise ValueError(f"{path}: column {', '.join(twice)} is named more than once")
    need = [TIME_COLUMN, *FORCE_COLUMNS, *RATE_COLUMNS]
    missing = [c for c in need if c not in header]
    if missing:
        raise ValueError(
            f"{path}: missing column(s) {', '.join(missing)}; the header must name {', '.join(need)}"
        )
    att = [c for c in ATTITUDE_COLUMNS if c in header]
    if att and len(att) != len(ATTITUDE_COLUMNS):
        lack = [c for c in ATTITUDE_COLUMNS if c not in header]
        raise ValueError(
            f"{path}: attitude column(s) {', '.join(att)} without {', '.join(lack)}: give all "
            f"three of {', '.join(ATTITUDE_COLUMNS)} or none"
        )
    return need + att


def _parse(path: Path, header: list[str], cols: list[str], rows: int) -> np.ndarray:
    """The read columns as an (rows, len(cols)) array, row by row into one allocation."""
    if rows < 2:
        raise ValueError(f"{path}: at least two samples are needed, got {rows}")
    index = [header.index(c) for c in cols]
    out = np.empty((rows, len(cols)))
    lines = _lines(path)
    next(lines)  # the header
    for i, ln in enumerate(lines):
        cells = ln.split(",")
        if len(cells) != len(header):
            raise ValueError(
                f"{path}: data row {i + 1} has {len(cells)} values, the header {len(header)}"
            )
        for j, k in enumerate(index):
            try:
                out[i, j] = float(cells[k])
            except ValueError:
                raise ValueError(
                    f"{path}: data row {i + 1}, column {cols[j]}: {cells[k].strip()!r} is not a number"
                ) from None
    bad = np.argwhere(~np.isfinite(out))
    if bad.size:
        r, c = bad[0]
        raise ValueError(f"{path}: column {cols[c]} is not finite (NaN or inf) at data row {r + 1}")
    return out
