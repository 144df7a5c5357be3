"""Files and run folders: one JSON rule, one atomic writer, one run-folder protocol.

- :func:`jsonable`: plain JSON data from numpy and Python values. The one NaN rule of every
  file hexapilot writes: NaN becomes ``null`` and +-inf the strings ``"inf"``/``"-inf"``
  (strict JSON, no bare ``NaN``); :func:`number` reads such a value back.
- :func:`write_atomic`: a temporary file in the same folder, fsync, ``os.replace``; every
  writer here goes through it, so a file is either the old one or the new one.
- Writers that stamp every file with the run's metadata (hexapilot version, seed,
  parameters): JSON (a ``meta`` key), CSV (``#`` comment lines), npz (a ``meta`` JSON string),
  Markdown (an HTML comment); PNG text chunks are in plots.save_figure.
- :class:`RunFolder`: the manifest protocol of every command. A run folder is locked while a
  command writes it (a second command on the same folder is refused), holds
  ``manifest.json`` with ``status`` ``running``, ``interrupted``, ``failed`` or ``complete``,
  and ``COMPLETE`` once complete. ``simulate``, ``animate`` and ``reproduce`` write into a
  hidden ``.NAME.partial`` sibling renamed to NAME at the end; ``tune`` writes in place
  (``in_place=True``) so that an interrupted run leaves its checkpoint.
"""

from __future__ import annotations

import contextlib
import csv
import datetime as _dt
import errno
import fcntl
import io as _io
import json
import math
import os
import platform as _platform
import shutil
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "RunFolder",
    "RunFolderError",
    "check_out_dir",
    "jsonable",
    "make_meta",
    "now_iso",
    "number",
    "read_json",
    "version",
    "write_atomic",
    "write_csv",
    "write_json",
    "write_markdown",
    "write_npz",
]

MANIFEST = "manifest.json"
COMPLETE = "COMPLETE"


class RunFolderError(ValueError):
    """A run folder that cannot be written as asked: it exists, is not a run folder, is a file,
    is being written by another command, or cannot be created.

    Parameters
    ----------
    message : str
        What is wrong, naming the folder.
    reason, path
        As the attributes.

    Attributes
    ----------
    reason : {"exists", "not_run_folder", "file", "parent", "inside_run", "locked", "unwritable"}
        What is wrong, for a caller that says how to fix it in its own terms.
    path : Path
        The run folder.
    """

    def __init__(self, message: str, reason: str, path: Path) -> None:
        super().__init__(message)
        self.reason = reason
        self.path = path


def version() -> str:
    """The installed hexapilot version (defined once, in the C++ core)."""
    from hexapilot._core import __version__

    return str(__version__)


def now_iso() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


def make_meta(command: str, seed: Any, parameters: Mapping | None = None, **extra: Any) -> dict:
    """The metadata stamped on every output file.

    Parameters
    ----------
    command : str
        The CLI command (``"simulate"``, ``"tune"``, ...).
    seed : int or None
        The run's random seed.
    parameters : mapping, optional
        The run's parameters, as given.
    **extra
        Further keys of the metadata.
    """
    meta = {
        "hexapilot_version": version(),
        "command": command,
        "seed": seed,
        "created": now_iso(),
        "python": _platform.python_version(),
        "parameters": dict(parameters or {}),
    }
    meta.update(extra)
    return meta


def jsonable(obj: Any) -> Any:
    """Plain JSON data: arrays -> lists, NaN -> None, +-inf -> "inf"/"-inf", paths -> str.

    Parameters
    ----------
    obj : any
        Nested mappings, sequences, numpy arrays and scalars.
    """
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        if math.isnan(f):
            return None
        return f if math.isfinite(f) else ("inf" if f > 0 else "-inf")
    if isinstance(obj, Path):
        return str(obj)
    return obj


def number(value: Any) -> float:
    """Inverse of :func:`jsonable` for one number: None -> nan, "inf" -> inf.

    Parameters
    ----------
    value : float, int, str or None
        A number as :func:`jsonable` wrote it.
    """
    return math.nan if value is None else float(value)


def write_atomic(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write text or bytes to ``path`` atomically: temp file beside it, fsync, os.replace.

    Parameters
    ----------
    path : path
        The file to write (its folder must exist).
    data : str or bytes
        The content (text is written as UTF-8).
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data.encode("utf-8") if isinstance(data, str) else data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    try:  # make the rename itself durable
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:
        pass
    return path


def write_json(path: str | os.PathLike, obj: Mapping, meta: Mapping | None = None) -> Path:
    """JSON (the :func:`jsonable` rule) with an optional ``meta`` key, written atomically.

    Parameters
    ----------
    path : path
        The file to write.
    obj : mapping
        The content.
    meta : mapping, optional
        Stored under the key ``"meta"``.
    """
    d = dict(obj)
    if meta is not None:
        d["meta"] = meta
    return write_atomic(path, json.dumps(jsonable(d), indent=2, allow_nan=False) + "\n")


def read_json(path: str | os.PathLike) -> Any:
    """Read a JSON file.

    Parameters
    ----------
    path : path
        The file to read.
    """
    return json.loads(Path(path).read_text(encoding="utf-8"))


def _meta_lines(meta: Mapping | None) -> str:
    if not meta:
        return ""
    return "".join(f"# {k}: {json.dumps(jsonable(v), sort_keys=True)}\n" for k, v in meta.items())


def write_csv(
    path: str | os.PathLike,
    header: Sequence[str],
    rows: Iterable[Sequence],
    meta: Mapping | None = None,
    fmt: str = "{:.10g}",
) -> Path:
    """CSV with the metadata as leading ``# key: value`` comment lines, written atomically.

    Parameters
    ----------
    path : path
        The file to write.
    header : sequence of str
        Column names (with units).
    rows : iterable of sequences
        The rows; floats are formatted with ``fmt``.
    meta : mapping, optional
        Metadata lines.
    fmt : str
        Format of float cells (``"{!r}"`` round-trips exactly).
    """
    buf = _io.StringIO()
    buf.write(_meta_lines(meta))
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([fmt.format(v) if isinstance(v, (float, np.floating)) else v for v in r])
    return write_atomic(path, buf.getvalue())


def write_markdown(path: str | os.PathLike, text: str, meta: Mapping | None = None) -> Path:
    """Markdown with the metadata as a leading HTML comment, written atomically.

    Parameters
    ----------
    path : path
        The file to write.
    text : str
        The Markdown.
    meta : mapping, optional
        Metadata for the comment.
    """
    head = ""
    if meta:
        head = "<!-- " + json.dumps(jsonable(meta), sort_keys=True).replace("--", "- -") + " -->\n"
    return write_atomic(path, head + text)


def write_npz(
    path: str | os.PathLike, arrays: Mapping[str, np.ndarray], meta: Mapping | None = None
) -> Path:
    """npz of arrays plus ``meta`` as a JSON string (load with allow_pickle=False), atomically.

    Parameters
    ----------
    path : path
        The file to write.
    arrays : mapping name -> array
        The arrays (SI units).
    meta : mapping, optional
        Stored as the array ``meta``.
    """
    data = {k: np.asarray(v) for k, v in arrays.items()}
    data["meta"] = np.array(json.dumps(jsonable(meta or {}), sort_keys=True))
    buf = _io.BytesIO()
    np.savez_compressed(buf, **data)
    return write_atomic(path, buf.getvalue())


def check_out_dir(out: Path, overwrite: bool) -> None:
    """Refuse an existing non-empty ``out`` unless ``overwrite``; even then, replace only a
    folder that a hexapilot command wrote (it has a manifest.json), never anything else. A
    folder inside another run folder (a parent has a manifest.json) is refused too.

    Parameters
    ----------
    out : Path
        The run folder.
    overwrite : bool
        Whether an existing run folder may be replaced.
    """
    if out.exists() and not out.is_dir():
        raise RunFolderError(f"output folder {out} is a file, not a folder", "file", out)
    if out.parent.exists() and not out.parent.is_dir():
        raise RunFolderError(
            f"output folder {out}: its parent {out.parent} is not a folder", "parent", out
        )
    for parent in out.parents:  # a run folder's files are its manifest's; none are added later
        if (parent / MANIFEST).is_file():
            raise RunFolderError(
                f"output folder {out} is inside the run folder {parent}", "inside_run", out
            )
    if not out.exists() or not any(out.iterdir()):
        return
    if not overwrite:
        raise RunFolderError(f"output folder {out} exists and is not empty", "exists", out)
    if not (out / MANIFEST).is_file():
        raise RunFolderError(
            f"{out} is not a hexapilot run folder (no manifest.json); refusing to replace it",
            "not_run_folder",
            out,
        )


def _lock(out: Path) -> int:
    """Take the lock of run folder ``out`` (a hidden ``.NAME.lock`` beside it); RunFolderError if
    another process holds it. Returns the file descriptor that holds the lock."""
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(out.parent / f".{out.name}.lock", os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise RunFolderError(
            f"cannot write the output folder {out}: {exc.strerror}", "unwritable", out
        ) from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise RunFolderError(
                f"output folder {out} is being written by another hexapilot command", "locked", out
            ) from None
        raise
    return fd


class RunFolder:
    """A run folder, locked while written, with its manifest written at every status change.

    Parameters
    ----------
    out : path
        The run folder NAME.
    meta : mapping
        The metadata stamped on the manifest.
    overwrite : bool
        Replace an existing run folder (a partial run replaces it only once complete).
    keep_partial : bool
        Reuse an existing ``.NAME.partial`` folder (``reproduce`` resumes its tuning runs).
    in_place : bool
        Write into NAME itself (``tune``); :meth:`start` then marks it ``running``.
    check : bool
        Check ``out`` with :func:`check_out_dir` (a resumed ``tune`` does not).

    Notes
    -----
    Use as a context manager: an exception marks the manifest ``failed`` (``interrupted``
    on Ctrl-C) and releases the lock; a normal exit publishes the run (:meth:`publish`).
    With ``in_place=False`` everything goes to ``.NAME.partial``, renamed to NAME only after
    ``manifest.json`` says ``complete``; a failed run leaves NAME untouched and the partial
    folder for inspection.
    """

    def __init__(
        self,
        out: str | Path,
        meta: Mapping,
        overwrite: bool = False,
        keep_partial: bool = False,
        in_place: bool = False,
        check: bool = True,
    ):
        self.out = Path(out).resolve()
        if check:
            check_out_dir(self.out, overwrite)
        self.meta = dict(meta)
        self.overwrite = overwrite
        self.in_place = in_place
        self.published = False
        self.started = False
        self._lock_path = self.out.parent / f".{self.out.name}.lock"
        self._lock_fd = _lock(self.out)
        try:
            if check:  # again under the lock: another command may have written meanwhile
                check_out_dir(self.out, overwrite)
            self.tmp = self.out if in_place else self.out.parent / f".{self.out.name}.partial"
            if not in_place:
                if self.tmp.exists() and not keep_partial:
                    shutil.rmtree(self.tmp)
                self.start()
        except BaseException:
            self.release()
            raise

    def start(self, status: Mapping | None = None) -> None:
        """Create the folder and (in place) mark the manifest ``running``.

        Parameters
        ----------
        status : mapping, optional
            Extra keys of the running manifest (e.g. how to resume).
        """
        if self.in_place and self.overwrite and self.out.exists():
            shutil.rmtree(self.out)
        self.tmp.mkdir(parents=True, exist_ok=True)
        if self.in_place:
            (self.tmp / COMPLETE).unlink(missing_ok=True)
            self.write_manifest("running", **dict(status or {}))
        self.started = True

    def path(self, *parts: str) -> Path:
        """A path inside the folder being written (its parent folders created).

        Parameters
        ----------
        *parts : str
            Path components below the run folder.
        """
        if not self.started:
            self.start()
        p = self.tmp.joinpath(*parts)
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def files(self) -> list[dict]:
        """The files written so far: [{"path", "bytes"}], manifest and COMPLETE excepted."""
        return [
            {"path": str(p.relative_to(self.tmp)), "bytes": p.stat().st_size}
            for p in sorted(self.tmp.rglob("*"))
            if p.is_file() and p.name not in (MANIFEST, COMPLETE) and not p.name.startswith(".")
        ]

    def write_manifest(self, status: str, **fields: Any) -> None:
        """Write ``manifest.json`` with ``status`` and ``fields`` (and the metadata).

        Parameters
        ----------
        status : {"running", "interrupted", "failed", "complete"}
            The run's status.
        **fields
            Further keys of the manifest.
        """
        write_json(self.tmp / MANIFEST, {"status": status, **fields}, self.meta)

    def __enter__(self) -> RunFolder:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc_type is None:
                if not self.published:
                    self.publish()
            elif self.started and not self.published:
                status = "interrupted" if issubclass(exc_type, KeyboardInterrupt) else "failed"
                with contextlib.suppress(OSError):  # the error itself may be a full disk
                    self.write_manifest(
                        status, error=f"{exc_type.__name__}: {exc}", files=self.files()
                    )
        finally:
            self.release()
        return False

    def release(self) -> None:
        """Release the folder's lock and remove its file (idempotent).

        The file goes first, while the lock is still held: a command that opens it after
        that creates a new one, and one that opened the old one cannot lock it before this
        command has finished writing.
        """
        if self._lock_fd is not None:
            with contextlib.suppress(OSError):
                os.unlink(self._lock_path)
            os.close(self._lock_fd)
            self._lock_fd = None

    def publish(self, **fields: Any) -> Path:
        """Write the complete manifest and ``COMPLETE``; rename a partial folder to NAME.

        Parameters
        ----------
        **fields
            Further keys of the manifest (e.g. evaluations per second).
        """
        if not self.started:
            self.start()
        self.meta["finished"] = now_iso()
        self.write_manifest("complete", files=self.files(), **fields)
        write_atomic(self.tmp / COMPLETE, self.meta["finished"] + "\n")
        if not self.in_place:
            if self.out.exists():
                trash = self.out.parent / f".{self.out.name}.old"
                if trash.exists():
                    shutil.rmtree(trash)
                os.replace(self.out, trash)
                os.replace(self.tmp, self.out)
                shutil.rmtree(trash, ignore_errors=True)
            else:
                os.replace(self.tmp, self.out)
        self.published = True
        return self.out
