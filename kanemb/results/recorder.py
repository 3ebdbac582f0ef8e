"""Write a kanemb results file (HDF5) while the simulation runs: :class:`Recorder`.

The layout is the contract in ``docs/results-format.md``. Design choices, and why:

* Rows passed to :meth:`Recorder.append` are kept in memory and written in one block per dataset at
  :meth:`Recorder.flush` (automatic every ``flush_interval`` wall seconds). One HDF5 write per
  dataset per flush keeps the per-append cost to a copy, and a partly filled compressed chunk is
  rewritten once per flush instead of once per append (that rewriting is what bloats SWMR files).
* The file is written in SWMR mode (``libver=("v110","v110")``) from the first flush on: after a
  ``kill -9`` of the writer the file opens (``swmr=True``) with everything up to the last flush.
* SWMR does not allow creating datasets, groups or attributes. Declarations and attribute changes made
  after SWMR started are queued and applied at the next flush by closing the file, reopening it
  without SWMR, applying them and switching SWMR on again (about 1 ms). A kill inside that window
  leaves a file that only :func:`kanemb.results.open_results` (which repairs a copy) can read.
* Every time series is created with fill value NaN, so a series declared late, or missing from an
  append, reads NaN for those rows without any extra write.
"""

from __future__ import annotations

import json
import math
import os
import re
import socket
import time as _time
from collections.abc import Mapping
from datetime import datetime, timezone
from typing import Any

import h5py
import numpy as np

__all__ = [
    "Recorder",
    "STATUS_VALUES",
    "OutputPathError",
    "WriteError",
    "check_output_path",
    "is_results_file",
]

#: Allowed final status strings (besides ``'running'`` while writing, and ``'failed: <reason>'``).
STATUS_VALUES = ("complete", "interrupted")

#: ``libver`` of every file the recorder writes. v110 is the oldest format that supports SWMR and is
#: still readable by Debian's HDF5 1.10 command-line tools (``libver="latest"`` files are not).
LIBVER = ("v110", "v110")

#: Root attribute telling what the inertial frame is (the contract promises this exact text).
FRAME = "inertial, z up"

#: Compound dtype of ``/events``: time [s], event name, free-text detail (variable-length UTF-8).
EVENT_DTYPE = np.dtype(
    [("time", "f8"), ("name", h5py.string_dtype("utf-8")), ("detail", h5py.string_dtype("utf-8"))]
)

RESERVED = ("/time", "/events")

#: Free space [bytes] kept in reserve on the output file system: a flush that would leave less than
#: this is not started (the run fails with :class:`WriteError`), so the file can still be closed with
#: its status. HDF5 itself can crash the process when a write hits a full disk, so the recorder never
#: lets it get there.
RESERVE_BYTES = 256 * 1024

#: Rows buffered in memory are flushed early once they take this many bytes (bounded memory).
MAX_BUFFER_BYTES = 16 * 2**20

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


class OutputPathError(ValueError):
    """The output path cannot be used: nothing was simulated or written (the CLI exits 2)."""


class WriteError(OSError):
    """Writing the results file failed during the run (disk full, I/O error); see ``str()`` for the
    file and the cause. Everything flushed before the failure stays readable."""


def is_results_file(path: str | os.PathLike) -> bool:
    """True if ``path`` is an HDF5 file written by kanemb (or an HDF5 file too damaged to tell).

    >>> import os, tempfile
    >>> p = os.path.join(tempfile.mkdtemp(), "m.yaml")
    >>> _ = open(p, "w").write("bodies: {}")
    >>> is_results_file(p)
    False
    """
    try:
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError:
        return False
    if head != HDF5_SIGNATURE:
        return False
    try:
        with h5py.File(path, "r", swmr=True, locking=False) as f:
            return "kanemb_version" in f.attrs or "frame" in f.attrs
    except Exception:  # noqa: BLE001 - an HDF5 file we cannot open: a damaged results file
        return True


def lock_path(path: str) -> str:
    """The lock file that marks ``path`` as being written (``<path>.lock``, removed at close)."""
    return path + ".lock"


def _lock_holder(path: str) -> str:
    try:
        with open(lock_path(path)) as fh:
            w = json.loads(fh.read() or "{}")
        return f" (pid {w.get('pid')} on {w.get('host')})"
    except (OSError, ValueError):
        return ""


def check_output_path(path: str | os.PathLike, overwrite: bool = False) -> str:
    """Check that a results file can be written at ``path``; return the path as a string.

    Refuses (raising :class:`OutputPathError` with a one-line reason) a directory, a missing or
    read-only directory, anything that is not a regular file (``/dev/full``), an existing file that
    is not a kanemb results file (never overwritten), an existing results file unless ``overwrite``,
    a file another process is writing, and a file system with less than ``RESERVE_BYTES`` free.

    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> check_output_path(os.path.join(d, "missing", "o.h5"))
    Traceback (most recent call last):
    ...
    kanemb.results.recorder.OutputPathError: cannot write results to ...: directory ... does not exist
    """
    p = os.fspath(path)
    where = f"cannot write results to {p}"
    if not p:
        raise OutputPathError("cannot write results: empty output path")
    d = os.path.dirname(os.path.abspath(p))
    if os.path.isdir(p):
        raise OutputPathError(f"{where}: it is a directory")
    if not os.path.isdir(d):
        raise OutputPathError(f"{where}: directory {d} does not exist")
    if os.path.lexists(p) and not os.path.isfile(p):
        raise OutputPathError(f"{where}: not a regular file")
    try:
        st = os.statvfs(d)
    except OSError as e:
        raise OutputPathError(f"{where}: {e.strerror or e}") from None
    if st.f_flag & os.ST_RDONLY:
        raise OutputPathError(f"{where}: the file system is read-only")
    if not os.access(d, os.W_OK | os.X_OK) or (os.path.exists(p) and not os.access(p, os.W_OK)):
        raise OutputPathError(f"{where}: permission denied")
    if os.path.exists(p):
        if not is_results_file(p):
            raise OutputPathError(
                f"{where}: the file exists and is not a kanemb results file; it is never overwritten"
            )
        if _Lock.held(p):
            raise OutputPathError(f"{where}: another process is writing it{_lock_holder(p)}")
        if not overwrite:
            raise OutputPathError(
                f"{where}: the results file exists; give --overwrite (overwrite=True) to replace it"
            )
    free = st.f_bavail * st.f_frsize
    if free < 2 * RESERVE_BYTES:
        raise OutputPathError(f"{where}: only {free // 1024} KiB free on the file system")
    return p


class _Lock:
    """An exclusive ``flock`` on ``<path>.lock`` held while a recorder writes ``path``.

    The lock goes with the process: after a crash or ``kill -9`` the kernel releases it, so a stale
    lock file never blocks a later run. HDF5's own file lock cannot be used: SWMR writers drop it.
    """

    def __init__(self, path: str):
        import fcntl

        self.path = lock_path(path)
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                raise OutputPathError(
                    f"cannot write results to {path}: another process is writing it{_lock_holder(path)}"
                ) from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:  # not a lock file another writer unlinked while we were opening it
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps({"host": socket.gethostname(), "pid": os.getpid()}).encode())
        self.fd = fd

    @staticmethod
    def held(path: str) -> bool:
        import fcntl

        try:
            fd = os.open(lock_path(path), os.O_RDONLY)
        except OSError:
            return False
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            return True
        finally:
            os.close(fd)
        return False

    def release(self) -> None:
        if self.fd is None:
            return
        try:
            os.unlink(self.path)
        except OSError:
            pass
        os.close(self.fd)
        self.fd = None


_PART = re.compile(r"^[A-Za-z0-9_.\-+]+$")


def norm_path(path: str, what: str = "path") -> str:
    """Return ``path`` as an absolute HDF5 path ('/a/b') after checking every part is a plain name.

    >>> norm_path("bodies/payload/position")
    '/bodies/payload/position'
    >>> norm_path("/bodies//x")
    Traceback (most recent call last):
    ...
    ValueError: bad path '/bodies//x': empty part; parts must be non-empty names of letters, digits, _ . - +
    """
    if not isinstance(path, str) or not path.strip("/"):
        raise ValueError(f"bad {what} {path!r}: expected a non-empty string like 'bodies/payload/position'")
    body = path[1:] if path.startswith("/") else path
    for part in body.split("/"):
        if not part:
            raise ValueError(
                f"bad {what} {path!r}: empty part; parts must be non-empty names of letters, digits, _ . - +"
            )
        if not _PART.match(part):
            raise ValueError(
                f"bad {what} {path!r}: part {part!r} has characters other than letters, digits, _ . - +"
            )
    return "/" + body


def to_attr(value: Any) -> Any:
    """Convert a Python value to something HDF5 stores faithfully as an attribute.

    Strings, numbers and bools pass through; lists of strings become string arrays; numeric lists and
    arrays become float/int arrays; dicts and mixed lists become JSON strings (the reader leaves those
    as strings: it cannot know which strings were JSON, and the contract documents which ones are).

    >>> to_attr({"shape": "box", "size": [1, 2, 3]})
    '{"shape": "box", "size": [1, 2, 3]}'
    >>> to_attr(["x", "y"]).dtype.kind
    'O'
    """
    if value is None:
        return "null"
    if isinstance(value, (str, bool, int, float, np.number, np.bool_)):
        return value
    if isinstance(value, dict):
        return json.dumps(value, default=_json_default)
    if isinstance(value, (list, tuple)):
        if len(value) > 0 and all(isinstance(v, str) for v in value):
            return np.array(value, dtype=h5py.string_dtype("utf-8"))
        try:
            arr = np.asarray(value)
        except ValueError:  # ragged
            return json.dumps(value, default=_json_default)
        if arr.dtype.kind in "biuf":
            return arr
        return json.dumps(value, default=_json_default)
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "US":
            return value.astype(object).astype(h5py.string_dtype("utf-8"))
        return value
    raise TypeError(f"cannot store attribute value of type {type(value).__name__}: {value!r}")


def _json_default(obj: Any) -> Any:
    # numpy scalars/arrays inside dicts (e.g. solver stats) are common; store them as plain JSON.
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def from_attr(value: Any) -> Any:
    """Convert an attribute read by h5py back to plain Python (str, list[str], float, ndarray).

    >>> from_attr(b"m")
    'm'
    >>> from_attr(np.array([b"a", b"b"], dtype=object))
    ['a', 'b']
    """
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "OSU":
            return [v.decode("utf-8") if isinstance(v, bytes) else str(v) for v in value.tolist()]
        return value
    if isinstance(value, np.generic):
        return value.item()
    return value


def kanemb_version() -> str:
    """Version string of the installed kanemb ('unknown' when running from a bare source tree)."""
    try:
        from importlib.metadata import PackageNotFoundError, version

        try:
            return version("kanemb")
        except PackageNotFoundError:
            pass
    except ImportError:  # pragma: no cover - stdlib always has it on >= 3.8
        pass
    try:
        import kanemb

        return str(getattr(kanemb, "__version__", "unknown"))
    except ImportError:  # pragma: no cover
        return "unknown"


def _utc_now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds").replace("+00:00", "Z")


def _chunk_rows(tail: tuple[int, ...]) -> int:
    """Rows per chunk: about 16 KiB of float64 per chunk, between 256 and 4096 rows.

    Small enough that rewriting the partly filled last chunk at each flush stays cheap, large enough
    that gzip works and a reader pulls a whole series in a few hundred chunk reads at most.
    """
    width = int(np.prod(tail)) if tail else 1
    return int(min(4096, max(256, 2048 // max(width, 1))))


def check_status(status: str) -> str:
    """Validate a final status string.

    >>> check_status("failed: step size underflow")
    'failed: step size underflow'
    >>> check_status("done")
    Traceback (most recent call last):
    ...
    ValueError: bad status 'done': expected 'complete', 'interrupted' or 'failed: <reason>'
    """
    if status in STATUS_VALUES or (
        isinstance(status, str) and status.startswith("failed: ") and len(status) > 8
    ):
        return status
    raise ValueError(f"bad status {status!r}: expected 'complete', 'interrupted' or 'failed: <reason>'")


class _Series:
    """What the recorder knows about one declared time series (the dataset may not exist yet)."""

    __slots__ = ("path", "tail", "units", "attrs", "created")

    def __init__(self, path: str, tail: tuple[int, ...], units: Any, attrs: dict):
        self.path = path
        self.tail = tail
        self.units = units
        self.attrs = attrs
        self.created = False


class Recorder:
    """Write a results file while the simulation runs.

    Parameters
    ----------
    path : str or os.PathLike
        File to create. An existing kanemb results file is replaced if ``overwrite`` (the default
        here; ``kanemb run`` asks for ``--overwrite``); any other existing file is never replaced, and
        a file another recorder is writing is refused (:class:`OutputPathError`, see
        :func:`check_output_path`). The file ``<path>.lock`` is held locked while writing.
    attrs : dict
        Root attributes (e.g. ``model_text``, ``source_hash``, ``model_name``). ``created`` (ISO 8601
        UTC), ``kanemb_version``, ``frame`` and ``status='running'`` are added unless given. Dict
        values are stored as JSON strings.
    flush_interval : float
        Wall-clock seconds between automatic flushes (checked in :meth:`append` and :meth:`event`).
        ``0`` flushes on every append; ``math.inf`` only when :meth:`flush` is called.
    max_buffer_rows : int
        Flush early when this many rows are buffered, to bound memory.
    overwrite : bool
        Replace an existing kanemb results file at ``path``.

    A flush that would leave less than ``RESERVE_BYTES`` free on the file system, or a write that
    fails, raises :class:`WriteError`; the file then keeps everything flushed before, and
    :meth:`close` still records the status when it can.

    Example
    -------
    >>> import os, tempfile, numpy as np
    >>> from kanemb.results import Recorder, open_results
    >>> d = tempfile.mkdtemp()
    >>> with Recorder(os.path.join(d, "r.h5"), {"model_name": "drop"}) as rec:
    ...     rec.declare("bodies/payload/position", (3,), "m")
    ...     rec.declare("bodies/payload/mass", (), "kg")
    ...     t = np.linspace(0.0, 1.0, 11)
    ...     rec.append(t, {"bodies/payload/position": np.zeros((11, 3)),
    ...                    "bodies/payload/mass": np.full(11, 80.0)})
    ...     rec.event(0.5, "deploy", "main canopy line stretch")
    >>> res = open_results(os.path.join(d, "r.h5"))
    >>> res.status, res.time.shape, float(res.body("payload").mass[0])
    ('complete', (11,), 80.0)
    >>> res.close()
    """

    def __init__(
        self,
        path: str | os.PathLike,
        attrs: Mapping[str, Any] | None = None,
        flush_interval: float = 2.0,
        max_buffer_rows: int = 65536,
        overwrite: bool = True,
    ):
        if not (flush_interval >= 0):
            raise ValueError(f"flush_interval must be >= 0 seconds, got {flush_interval!r}")
        self.path = check_output_path(path, overwrite=overwrite)
        self._broken: str | None = None
        self.flush_interval = float(flush_interval)
        self.max_buffer_rows = int(max_buffer_rows)
        self._series: dict[str, _Series] = {}
        self._pending_group_attrs: list[tuple[str, dict]] = []
        self._buf_time: list[np.ndarray] = []
        self._buf_data: list[dict[str, np.ndarray]] = []
        self._buf_rows = 0
        self._buf_events: list[tuple[float, str, str]] = []
        self._rows_on_disk = 0  # rows written to the datasets
        self._rows_flushed = 0  # rows guaranteed on disk (HDF5 flush done)
        self._events_on_disk = 0
        self._last_time = -math.inf
        self._swmr = False
        self._closed = False
        #: Counters for tuning and benchmarks: flushes, seconds spent flushing, reopen cycles.
        self.stats = {"flushes": 0, "flush_seconds": 0.0, "reopens": 0, "unlocked_reopens": 0}

        root = {"frame": FRAME, "kanemb_version": kanemb_version(), "created": _utc_now()}
        root.update(dict(attrs or {}))
        root["status"] = "running"
        # Who writes: lets a reader tell a live writer from a killed one ('running' in both cases).
        root["writer"] = json.dumps({"host": socket.gethostname(), "pid": os.getpid()})
        converted = {k: to_attr(v) for k, v in root.items()}

        self._lock = _Lock(self.path)
        try:
            self._f = h5py.File(self.path, "w", libver=LIBVER)
        except OSError as e:
            self._lock.release()
            raise OutputPathError(f"cannot write results to {self.path}: {e}") from None
        try:
            for k, v in converted.items():
                self._f.attrs[k] = v
            self._f.create_dataset(
                "time",
                shape=(0,),
                maxshape=(None,),
                dtype="f8",
                chunks=(_chunk_rows(()),),
                compression="gzip",
                compression_opts=1,
                shuffle=True,
                fillvalue=np.nan,
            ).attrs["units"] = "s"
            ev = self._f.create_dataset(
                "events", shape=(0,), maxshape=(None,), dtype=EVENT_DTYPE, chunks=(64,)
            )
            ev.attrs["units"] = "s"
        except BaseException:
            self._f.close()
            self._lock.release()
            raise
        self._last_flush = _time.monotonic()

    # ------------------------------------------------------------------ declarations and attributes
    def declare(
        self,
        name: str,
        tail_shape: tuple = (),
        units: str | list[str] = "-",
        attrs: Mapping[str, Any] | None = None,
    ) -> None:
        """Declare a time series ``name`` of shape ``(N,) + tail_shape`` with ``units`` (SI).

        ``units`` is one string for the whole series or, for a 2-D series such as joint
        coordinates, one string per column. Rows already appended read NaN (backfill). Declaring the
        same name again with the same shape and units does nothing; with different ones it raises.
        Declarations after the first flush are queued and created at the next flush.

        >>> import tempfile, os
        >>> rec = Recorder(os.path.join(tempfile.mkdtemp(), "d.h5"), {})
        >>> rec.declare("joints/riser/q", (2,), ["rad", "m"], {"names": ["theta", "s"]})
        >>> rec.declare("time", ())
        Traceback (most recent call last):
        ...
        ValueError: '/time' is reserved; declare series under /bodies, /joints, /forces or /environment
        >>> rec.close()
        """
        self._check_open()
        path = norm_path(name, "series name")
        if path in RESERVED or any(path.startswith(r + "/") for r in RESERVED):
            raise ValueError(
                f"{path!r} is reserved; declare series under /bodies, /joints, /forces or /environment"
            )
        try:
            tail = tuple(int(n) for n in tail_shape)
        except TypeError:
            raise TypeError(f"tail_shape of {path!r} must be a tuple of ints, got {tail_shape!r}") from None
        if any(n < 1 for n in tail):
            raise ValueError(f"tail_shape of {path!r} must have positive sizes, got {tail}")
        if isinstance(units, (list, tuple)):
            if len(tail) != 1 or len(units) != tail[0] or not all(isinstance(u, str) for u in units):
                raise ValueError(
                    f"units of {path!r}: a list needs one string per column of a (N, k) "
                    f"series; got {list(units)!r} for tail shape {tail}"
                )
            units_v: Any = list(units)
        elif isinstance(units, str):
            units_v = units
        else:
            raise TypeError(f"units of {path!r} must be a string or a list of strings, got {units!r}")
        extra = {k: to_attr(v) for k, v in dict(attrs or {}).items()}
        old = self._series.get(path)
        if old is not None:
            if old.tail == tail and old.units == units_v:
                return
            raise ValueError(
                f"{path!r} already declared with tail shape {old.tail} and units "
                f"{old.units!r}; cannot redeclare as {tail} {units_v!r}"
            )
        for other in self._series:  # a series cannot also be a group of other series
            if other.startswith(path + "/") or path.startswith(other + "/"):
                raise ValueError(f"{path!r} clashes with declared series {other!r}")
        s = _Series(path, tail, units_v, extra)
        self._series[path] = s
        if not self._swmr:
            self._create(s)

    def set_group_attrs(self, group: str, attrs: Mapping[str, Any]) -> None:
        """Set attributes on a group (created if needed), e.g. ``'/bodies/payload'`` visual JSON.

        Dict values (like ``visual``) are stored as JSON strings. After the first flush the change is
        applied at the next flush.
        """
        self._check_open()
        path = "/" if group in ("", "/") else norm_path(group, "group")
        if path in self._series:
            raise ValueError(f"{path!r} is a time series, not a group")
        conv = {k: to_attr(v) for k, v in dict(attrs).items()}
        if self._swmr:
            self._pending_group_attrs.append((path, conv))
        else:
            self._apply_group_attrs(path, conv)

    # ------------------------------------------------------------------ data
    def append(self, time: np.ndarray, data: Mapping[str, np.ndarray]) -> None:
        """Append rows: ``time`` [s] shape (n,), ``data[name]`` shape ``(n,) + tail`` per series.

        Series not in ``data`` read NaN for these rows. Arrays are copied, so the caller may reuse
        its buffers. Times must not decrease (equal times at a segment boundary are fine).
        """
        self._check_open()
        t = np.array(time, dtype=np.float64, copy=True, ndmin=1)
        if t.ndim != 1:
            raise ValueError(f"time must have shape (n,), got {t.shape}")
        n = t.shape[0]
        if n == 0:
            return
        if not np.all(np.isfinite(t)):
            raise ValueError("time contains NaN or inf")
        if t[0] < self._last_time or (n > 1 and np.any(np.diff(t) < 0)):
            raise ValueError(
                f"time must not decrease: got {t[0]!r} after {self._last_time!r}"
                if t[0] < self._last_time
                else "time must not decrease within a block"
            )
        block: dict[str, np.ndarray] = {}
        series = self._series
        for key, value in data.items():
            s = series.get(key)
            if s is None:
                s = series.get(key if key.startswith("/") else "/" + key)
                if s is None:
                    raise KeyError(f"series {key!r} was not declared; declared: {sorted(series)}")
            a = np.array(value, dtype=np.float64, copy=True)
            if a.shape != (n,) + s.tail:
                raise ValueError(f"{s.path}: expected shape {(n,) + s.tail}, got {a.shape}")
            block[s.path] = a
        self._buf_time.append(t)
        self._buf_data.append(block)
        self._buf_rows += n
        self._last_time = float(t[-1])
        self._maybe_flush()

    def event(self, time: float, name: str, detail: str = "") -> None:
        """Record an event at ``time`` [s] (e.g. ``'deploy'``, ``'line_stretch'``), in firing order."""
        self._check_open()
        self._buf_events.append((float(time), str(name), str(detail)))
        self._maybe_flush()

    def flush(self) -> None:
        """Write buffered rows, events and queued declarations, then make them durable on disk.

        Raises :class:`WriteError` (and writes nothing) if the flush would leave less than
        ``RESERVE_BYTES`` free on the file system, or if HDF5 reports a write error.
        """
        self._check_open()
        if self._broken:
            raise WriteError(self._broken)
        while True:
            free = self._free_bytes()
            need = self._pending_bytes()
            rest = None
            if free - need < RESERVE_BYTES:
                # write the rows that fit (compressed data takes less than this bound), then look again
                fixed = self._pending_bytes(rows=0)
                k = int((free - RESERVE_BYTES - fixed) // max(1, self._row_bytes()))
                if k <= 0 or self._buf_rows == 0:
                    self._broken = (
                        f"cannot write {self.path}: no space left on the file system ({free // 1024} KiB free, "
                        f"{RESERVE_BYTES // 1024} KiB kept in reserve); the file holds the "
                        f"{self._rows_flushed} rows flushed before"
                    )
                    raise WriteError(self._broken)
                rest = self._split_buffer(min(k, self._buf_rows))
            try:
                self._flush()
            except OSError as e:
                self._broken = f"cannot write {self.path}: {e}"
                raise WriteError(self._broken) from None
            if rest is None:
                return
            self._buf_time, self._buf_data, self._buf_rows = rest

    def _free_bytes(self) -> int:
        try:
            st = os.statvfs(os.path.dirname(os.path.abspath(self.path)))
        except OSError:
            return 2**62
        return st.f_bavail * st.f_frsize

    def _row_bytes(self) -> int:
        return 8 * (1 + sum(int(np.prod(s.tail)) if s.tail else 1 for s in self._series.values()))

    def _split_buffer(self, k: int):
        """Keep the first k buffered rows; return (times, blocks, rows) of the rest."""
        times, blocks = self._buf_time, self._buf_data
        keep_t, keep_d, rest_t, rest_d = [], [], [], []
        n = 0
        for t, d in zip(times, blocks):
            m = len(t)
            if n >= k:
                rest_t.append(t)
                rest_d.append(d)
            elif n + m <= k:
                keep_t.append(t)
                keep_d.append(d)
            else:
                j = k - n
                keep_t.append(t[:j])
                keep_d.append({p: a[:j] for p, a in d.items()})
                rest_t.append(t[j:])
                rest_d.append({p: a[j:] for p, a in d.items()})
            n += m
        self._buf_time, self._buf_data = keep_t, keep_d
        rest_rows = self._buf_rows - k
        self._buf_rows = k
        return rest_t, rest_d, rest_rows

    def _pending_bytes(self, rows: int | None = None) -> int:
        """Upper bound of the bytes the next flush writes: raw rows plus one chunk per series."""
        rows = self._buf_rows if rows is None else rows
        chunks = sum(
            _chunk_rows(s.tail) * (int(np.prod(s.tail)) if s.tail else 1) for s in self._series.values()
        )
        return rows * self._row_bytes() + 8 * chunks + 64 * len(self._buf_events) + 65536

    def tick(self) -> None:
        """Flush if ``flush_interval`` wall seconds passed since the last flush (also with no new rows)."""
        self._check_open()
        if _time.monotonic() - self._last_flush >= self.flush_interval:
            self.flush()

    def _flush(self) -> None:
        t0 = _time.perf_counter()
        if self._swmr and (self._pending_group_attrs or any(not s.created for s in self._series.values())):
            self._reopen_without_swmr()
        if not self._swmr:
            for s in self._series.values():
                if not s.created:
                    self._create(s)
            for path, conv in self._pending_group_attrs:
                self._apply_group_attrs(path, conv)
            self._pending_group_attrs.clear()
        self._write_buffers()
        if not self._swmr:
            # Switching SWMR on also flushes; from here on the file survives a kill -9.
            self._f.swmr_mode = True
            self._swmr = True
        else:
            self._f.flush()
        self._rows_flushed = self._rows_on_disk
        self._last_flush = _time.monotonic()
        self.stats["flushes"] += 1
        self.stats["flush_seconds"] += _time.perf_counter() - t0

    def close(
        self,
        status: str = "complete",
        solver_stats: Mapping[str, Any] | None = None,
        extrema: Mapping[str, Mapping[str, Any]] | None = None,
    ) -> None:
        """Flush everything, set the root ``status`` (and ``solver_stats`` as JSON) and close.

        ``status`` is ``'complete'``, ``'interrupted'`` or ``'failed: <reason>'``. ``extrema``
        (``{series path: {key: value}}``, keys ``max``, ``time_of_max``, ``min``, ``time_of_min``
        per column and ``norm_max``, ``time_of_norm_max`` for a 3-vector) become attributes of the
        series' datasets: the extremes the integration reached, between samples too. Closing twice
        is allowed (the second call does nothing).
        """
        if self._closed:
            return
        status = check_status(status)
        try:
            if not self._broken:
                try:
                    self.flush()
                except WriteError:
                    pass
            if self._broken and status == "complete":
                status = f"failed: {self._broken}"
            if self._broken and self._broken.startswith(f"cannot write {self.path}: no space"):
                # Unwritten rows are dropped; the reserve left free is enough for the status.
                self._buf_time, self._buf_data, self._buf_rows, self._buf_events = [], [], 0, []
            if self._broken is None or "no space" in self._broken:
                # Status and stats are attribute writes, which SWMR forbids: reopen without SWMR.
                self._reopen_without_swmr()
                self._f.attrs["status"] = status
                self._f.attrs["closed"] = _utc_now()
                if solver_stats is not None:
                    self._f.attrs["solver_stats"] = json.dumps(dict(solver_stats), default=_json_default)
                for path, ex in (extrema or {}).items():
                    ds = self._f.get(path)
                    if isinstance(ds, h5py.Dataset):
                        for k, v in ex.items():
                            ds.attrs[k] = np.asarray(v, dtype=float)
        finally:
            self._closed = True
            try:
                self._f.close()
            finally:
                self._lock.release()

    # ------------------------------------------------------------------ context manager
    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None:
            self.close("complete")
            return False
        if issubclass(exc_type, KeyboardInterrupt):
            status = "interrupted"
        else:
            first = (str(exc).strip().splitlines() or [""])[0]
            status = f"failed: {exc_type.__name__}" + (f": {first[:300]}" if first else "")
        try:
            self.close(status)
        except Exception as close_exc:  # never hide the simulation's own exception
            if hasattr(exc, "add_note"):
                exc.add_note(f"(also: closing the results file failed: {close_exc!r})")
        return False

    # ------------------------------------------------------------------ read-only state
    @property
    def error(self) -> str | None:
        """Why writing failed (disk full, I/O error), or None."""
        return self._broken

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._closed

    @property
    def rows_written(self) -> int:
        """Rows appended so far (buffered or on disk)."""
        return self._rows_on_disk + self._buf_rows

    @property
    def rows_flushed(self) -> int:
        """Rows guaranteed readable after a crash (written and flushed)."""
        return self._rows_flushed

    @property
    def series(self) -> dict[str, tuple[tuple[int, ...], Any]]:
        """Declared series: ``{path: (tail_shape, units)}``."""
        return {p: (s.tail, s.units) for p, s in self._series.items()}

    def __repr__(self) -> str:
        state = "closed" if self._closed else ("swmr" if self._swmr else "open")
        return f"<Recorder {self.path!r} {state}, {len(self._series)} series, {self.rows_written} rows>"

    # ------------------------------------------------------------------ internals
    def _check_open(self) -> None:
        if self._closed:
            raise ValueError(f"recorder for {self.path!r} is closed")

    def _maybe_flush(self) -> None:
        if (
            self._buf_rows >= self.max_buffer_rows
            or self._buf_rows * self._row_bytes() >= MAX_BUFFER_BYTES
            or _time.monotonic() - self._last_flush >= self.flush_interval
        ):
            self.flush()

    def _create(self, s: _Series) -> None:
        shape = (self._rows_on_disk,) + s.tail
        ds = self._f.create_dataset(
            s.path,
            shape=shape,
            maxshape=(None,) + s.tail,
            dtype="f8",
            chunks=(_chunk_rows(s.tail),) + s.tail,
            compression="gzip",
            # level 1: half the CPU of the default 4, <1% larger on float data
            compression_opts=1,
            shuffle=True,
            fillvalue=np.nan,
        )
        ds.attrs["units"] = to_attr(s.units)
        for k, v in s.attrs.items():
            ds.attrs[k] = v
        s.created = True

    def _apply_group_attrs(self, path: str, conv: dict) -> None:
        g = self._f if path == "/" else self._f.require_group(path)
        for k, v in conv.items():
            g.attrs[k] = v

    def _reopen_without_swmr(self) -> None:
        if not self._swmr:
            return
        self._f.close()
        try:
            self._f = h5py.File(self.path, "r+", libver=LIBVER)
        except OSError:
            # A SWMR reader that took a file lock (plain h5py, h5dump; open_results does not) blocks
            # an exclusive open. Writing anyway is what SWMR intends: the reader must reopen to see
            # the new datasets, which it has to do for late declarations in any case.
            self._f = h5py.File(self.path, "r+", libver=LIBVER, locking=False)
            self.stats["unlocked_reopens"] += 1
        self._swmr = False
        self.stats["reopens"] += 1

    def _write_buffers(self) -> None:
        f = self._f
        m = self._buf_rows
        if m:
            n0 = self._rows_on_disk
            n1 = n0 + m
            blocks = self._buf_data
            lengths = [len(t) for t in self._buf_time]
            for path, s in self._series.items():
                have = [b.get(path) for b in blocks]
                ds = f[path]
                ds.resize(n1, axis=0)
                if all(a is None for a in have):
                    continue  # the fill value (NaN) already covers these rows
                if len(have) == 1:
                    arr = have[0]
                elif all(a is not None for a in have):
                    arr = np.concatenate(have, axis=0)
                else:
                    arr = np.full((m,) + s.tail, np.nan)
                    i = 0
                    for a, k in zip(have, lengths):
                        if a is not None:
                            arr[i : i + k] = a
                        i += k
                ds[n0:n1] = arr
            # /time last: a reader trusts len(/time) as the number of complete rows.
            tds = f["time"]
            tds.resize((n1,))
            tds[n0:n1] = self._buf_time[0] if len(self._buf_time) == 1 else np.concatenate(self._buf_time)
            self._rows_on_disk = n1
            self._buf_time = []
            self._buf_data = []
            self._buf_rows = 0
        if self._buf_events:
            ev = f["events"]
            k0 = self._events_on_disk
            k1 = k0 + len(self._buf_events)
            ev.resize((k1,))
            ev[k0:k1] = np.array(self._buf_events, dtype=EVENT_DTYPE)
            self._events_on_disk = k1
            self._buf_events = []
