"""Read a kanemb results file: :func:`open_results` returns a :class:`Results`.

Works on complete, interrupted and failed files, on files still being written (SWMR) and on files
whose writer was killed (data up to the writer's last flush). The same :class:`Results` type can be
built in memory with :meth:`Results.from_arrays`, so code that consumes results does not care whether
they came from a file.

Channel specs name one time series: ``'bodies/payload/position'``, one column of it
``'bodies/payload/position[2]'`` (an index, a column name from the ``names`` attribute, ``x``/``y``/``z``
for 3-vectors, ``w``/``x``/``y``/``z`` for quaternions, or ``norm`` for the row-wise magnitude), or an
alias: ``<body>/altitude`` (position z, m), ``<body>/speed`` (|velocity|, m/s), ``<body>/descent_rate``
(-velocity z, m/s).
"""

from __future__ import annotations

import difflib
import json
import math
import os
import re
import shutil
import socket
import struct
import tempfile
from collections.abc import Iterator, Mapping
from typing import Any

import h5py
import numpy as np

from .recorder import from_attr

__all__ = [
    "open_results",
    "check_results",
    "Results",
    "BodyData",
    "JointData",
    "ForceData",
    "ChannelError",
    "ResultsFileError",
]

_BODY_SERIES = ("position", "velocity", "orientation", "angular_velocity", "angular_velocity_body", "mass")

# alias name -> (source series, how to compute, units or None for "units of the source")
_ALIASES = {
    "altitude": ("position", lambda a: a[:, 2], None),
    "speed": ("velocity", lambda a: np.sqrt(np.sum(a * a, axis=1)), None),
    "descent_rate": ("velocity", lambda a: -a[:, 2], None),
}
_SPEC = re.compile(
    r"^\s*/?(?P<path>[A-Za-z0-9_.\-+]+(?:/[A-Za-z0-9_.\-+]+)*)\s*(?:\[\s*(?P<comp>[^\[\]]*?)\s*\])?\s*$"
)


class ChannelError(LookupError):
    """A body, joint, force or channel spec that is not in the results; the message lists what is."""


class ResultsFileError(OSError):
    """A results file that cannot be read: missing, empty, not HDF5, truncated, corrupt, or (for
    :func:`check_results`) without samples. ``str()`` is one line naming the file and the cause."""


def _first_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text[:300] or type(exc).__name__


def check_results(path: str | os.PathLike, need_samples: bool = True) -> None:
    """Read a whole results file once and raise :class:`ResultsFileError` if any part is unreadable.

    Opens it as :func:`open_results` does, then reads every dataset and the events, so a truncated or
    corrupt file is found here, with a one-line message, rather than by the viewer or a plot. With
    ``need_samples``, a file with no sample (a run that failed at once) is an error too.

    >>> import os, tempfile
    >>> p = os.path.join(tempfile.mkdtemp(), "empty.h5")
    >>> _ = open(p, "wb")
    >>> check_results(p)
    Traceback (most recent call last):
    ...
    kanemb.results.reader.ResultsFileError: ...empty.h5: not a results file: the file is empty
    """
    res = open_results(path)
    try:
        src = res._src
        try:
            for p in src.series_paths:
                _ = src.f[p][...]
            _ = res.events
            n = len(res.time)
            status = res.status
        except Exception as exc:  # noqa: BLE001 - h5py raises OSError, RuntimeError, KeyError...
            raise ResultsFileError(f"{path}: damaged results file: {_first_line(exc)}") from None
        if need_samples and n == 0 and not (status == "running" and res.writer_alive()):
            # (a run that has only just started is fine: its samples are on the way)
            raise ResultsFileError(f"{path}: the results file has no samples (status: {status})")
    finally:
        res.close()


# ---------------------------------------------------------------------------------------------- opening
def open_results(path: str | os.PathLike) -> Results:
    """Open a results file for reading.

    Tries a plain read, then a SWMR read (a file being written, or whose writer was killed), then, for
    a file killed in the short non-SWMR window of a late declaration, a repaired temporary copy (the
    original is never modified). ``Results.opened_as`` tells which one worked.

    >>> import os, tempfile, numpy as np
    >>> from kanemb.results import Recorder
    >>> p = os.path.join(tempfile.mkdtemp(), "o.h5")
    >>> with Recorder(p, {}) as rec:
    ...     rec.declare("bodies/b/velocity", (3,), "m/s")
    ...     rec.append([0.0, 1.0], {"bodies/b/velocity": [[3.0, 0, -4.0], [0, 0, 0]]})
    >>> with open_results(p) as res:
    ...     res.channel("bodies/b/speed")
    (array([5., 0.]), 'm/s')
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        raise ResultsFileError(f"{path}: no such results file")
    if os.path.isdir(path):
        raise ResultsFileError(f"{path}: is a directory, not a results file")
    try:
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError as exc:
        raise ResultsFileError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not head:
        raise ResultsFileError(f"{path}: not a results file: the file is empty")
    if head != b"\x89HDF\r\n\x1a\n":
        raise ResultsFileError(f"{path}: not a results file (not HDF5)")
    errors = []
    # The SWMR read takes no file lock: a lock would stop the writer from reopening the file to add
    # late-declared series (see recorder.py), and SWMR readers do not need one.
    for kw, how in (({}, "plain"), ({"swmr": True, "locking": False}, "swmr")):
        try:
            f = h5py.File(path, "r", **kw)
        except OSError as exc:
            errors.append(f"{how}: {_first_line(exc)}")
            continue
        return _results(f, path, how)
    try:
        repaired = _repaired_copy(path)
    except OSError as exc:
        repaired = None
        errors.append(f"repair: {_first_line(exc)}")
    if repaired is not None:
        try:
            f = h5py.File(repaired, "r")
        except OSError as exc:
            errors.append(f"repaired copy: {_first_line(exc)}")
            os.unlink(repaired)
        else:
            return _results(f, path, "repaired", tmp_copy=repaired)
    raise ResultsFileError(f"{path}: damaged or truncated results file ({'; '.join(errors)})")


def _results(f, path, how, tmp_copy=None) -> Results:
    try:
        return Results(_H5Source(f, path, how, tmp_copy=tmp_copy))
    except Exception as exc:  # noqa: BLE001 - a damaged file fails anywhere inside h5py
        f.close()
        if tmp_copy:
            os.unlink(tmp_copy)
        raise ResultsFileError(f"{path}: damaged or truncated results file ({_first_line(exc)})") from None


def _lookup3(data: bytes, initval: int = 0) -> int:
    """Bob Jenkins' lookup3 ``hashlittle``: the checksum HDF5 puts on its metadata (superblock v2/3)."""
    m = 0xFFFFFFFF

    def rot(x: int, k: int) -> int:
        return ((x << k) | (x >> (32 - k))) & m

    n = len(data)
    a = b = c = (0xDEADBEEF + n + initval) & m
    i = 0
    while n > 12:
        x, y, z = struct.unpack_from("<3I", data, i)
        a, b, c = (a + x) & m, (b + y) & m, (c + z) & m
        a = ((a - c) & m) ^ rot(c, 4)
        c = (c + b) & m
        b = ((b - a) & m) ^ rot(a, 6)
        a = (a + c) & m
        c = ((c - b) & m) ^ rot(b, 8)
        b = (b + a) & m
        a = ((a - c) & m) ^ rot(c, 16)
        c = (c + b) & m
        b = ((b - a) & m) ^ rot(a, 19)
        a = (a + c) & m
        c = ((c - b) & m) ^ rot(b, 4)
        b = (b + a) & m
        n -= 12
        i += 12
    if n == 0:
        return c
    x, y, z = struct.unpack("<3I", data[i : i + n] + b"\0" * (12 - n))
    a, b, c = (a + x) & m, (b + y) & m, (c + z) & m
    c ^= b
    c = (c - rot(b, 14)) & m
    a ^= c
    a = (a - rot(c, 11)) & m
    b ^= a
    b = (b - rot(a, 25)) & m
    c ^= b
    c = (c - rot(b, 16)) & m
    a ^= c
    a = (a - rot(c, 4)) & m
    b ^= a
    b = (b - rot(a, 14)) & m
    c ^= b
    c = (c - rot(b, 24)) & m
    return c


def _repaired_copy(path: str) -> str | None:
    """Copy ``path`` to a temporary file with the superblock's "open for write" flags cleared.

    This is what ``h5clear -s`` does, done on a copy so that the reader never writes the original.
    Only superblock versions 2 and 3 (what the recorder writes) are handled; returns None otherwise.
    """
    with open(path, "rb") as fh:
        head = fh.read(64)
    if len(head) < 12 or head[:8] != b"\x89HDF\r\n\x1a\n" or head[8] not in (2, 3):
        return None
    size_of_offsets = head[9]
    end = 12 + 4 * size_of_offsets  # four addresses, then the 4-byte checksum
    if len(head) < end + 4 or head[11] == 0:
        return None
    fd, tmp = tempfile.mkstemp(suffix=".h5", prefix="kanemb-repaired-")
    os.close(fd)
    shutil.copyfile(path, tmp)
    sb = bytearray(head[:end])
    sb[11] = 0
    with open(tmp, "r+b") as fh:
        fh.write(bytes(sb) + struct.pack("<I", _lookup3(bytes(sb))))
    return tmp


# ---------------------------------------------------------------------------------------------- sources
class _H5Source:
    """Series, attributes and events from an open h5py file (read lazily, cached)."""

    def __init__(self, f: h5py.File, path: str, opened_as: str, tmp_copy: str | None = None):
        self.f = f
        self.path = path
        self.opened_as = opened_as
        self.tmp_copy = tmp_copy
        self._scan()

    def _scan(self) -> None:
        series: list[str] = []
        groups: list[str] = []

        def visit(name: str, obj: Any) -> None:
            if isinstance(obj, h5py.Dataset):
                if name != "events" and obj.ndim >= 1 and obj.dtype.kind == "f":
                    series.append(name)
            else:
                groups.append(name)

        self.f.visititems(visit)
        self.series_paths = sorted(series)
        self.group_paths = sorted(groups)
        # Rows every series has: after a crash in the middle of a flush, some datasets may have been
        # extended further than others; /time is extended last, so its length is the safe bound.
        lengths = [self.f[p].shape[0] for p in self.series_paths]
        self.n = min(lengths) if lengths else 0
        self._cache: dict[str, np.ndarray] = {}

    def root_attrs(self) -> dict:
        return {k: from_attr(v) for k, v in self.f.attrs.items()}

    def read(self, path: str) -> np.ndarray:
        a = self._cache.get(path)
        if a is None:
            a = self.f[path][: self.n]
            a.flags.writeable = False  # shared by every caller: keep it from being changed in place
            self._cache[path] = a
        return a

    def shape(self, path: str) -> tuple:
        return (self.n,) + self.f[path].shape[1:]

    def series_attrs(self, path: str) -> dict:
        return {k: from_attr(v) for k, v in self.f[path].attrs.items()}

    def group_attrs(self, path: str) -> dict:
        return {k: from_attr(v) for k, v in self.f[path].attrs.items()} if path in self.f else {}

    def events(self) -> list[tuple[float, str, str]]:
        if "events" not in self.f:
            return []
        out = []
        for t, name, detail in self.f["events"][()].tolist():
            out.append(
                (
                    float(t),
                    name.decode() if isinstance(name, bytes) else str(name),
                    detail.decode() if isinstance(detail, bytes) else str(detail),
                )
            )
        return out

    def refresh(self) -> None:
        # Reopening (rather than Dataset.refresh) also picks up datasets declared late.
        how = {"plain": {}, "swmr": {"swmr": True, "locking": False}}.get(self.opened_as)
        if how is None:
            return  # a repaired copy is a snapshot
        self.f.close()
        try:
            self.f = h5py.File(self.path, "r", **how)
        except OSError:
            # The writer may be inside its short non-SWMR window, or has just closed the file
            # (which a plain open then reads); try the other mode before giving up.
            other = {} if how else {"swmr": True, "locking": False}
            self.f = h5py.File(self.path, "r", **other)
            self.opened_as = "plain" if not other else "swmr"
        self._scan()

    def close(self) -> None:
        self.f.close()
        if self.tmp_copy:
            try:
                os.remove(self.tmp_copy)
            except OSError:
                pass
            self.tmp_copy = None


class _MemorySource:
    """The same interface over in-memory arrays (see :meth:`Results.from_arrays`)."""

    opened_as = "memory"
    path = "<memory>"

    def __init__(self, time, series, attrs, group_attrs, events):
        t = np.asarray(time, dtype=float)
        self.n = t.shape[0]
        self._data = {"time": t}
        self._attrs = {"time": {"units": "s"}}
        for p, (arr, units, *rest) in series.items():
            key = p.strip("/")
            a = np.asarray(arr, dtype=float)
            if a.shape[:1] != (self.n,):
                raise ValueError(f"{key}: expected {self.n} rows, got shape {a.shape}")
            self._data[key] = a
            self._attrs[key] = {"units": units, **(rest[0] if rest else {})}
        for a in self._data.values():
            a.flags.writeable = False
        self.series_paths = sorted(self._data)
        groups = set()
        for p in list(self.series_paths) + [g.strip("/") for g in (group_attrs or {})]:
            parts = p.split("/")
            for i in range(1, len(parts)):
                groups.add("/".join(parts[:i]))
        self.group_paths = sorted(groups)
        self._root = dict(attrs or {})
        self._root.setdefault("status", "complete")
        self._groups = {g.strip("/"): dict(v) for g, v in (group_attrs or {}).items()}
        self._events = [(float(t), str(n), str(d)) for t, n, d in (events or [])]

    def root_attrs(self):
        return dict(self._root)

    def read(self, path):
        return self._data[path]

    def shape(self, path):
        return self._data[path].shape

    def series_attrs(self, path):
        return dict(self._attrs[path])

    def group_attrs(self, path):
        return dict(self._groups.get(path, {}))

    def events(self):
        return list(self._events)

    def refresh(self):
        pass

    def close(self):
        pass


# ---------------------------------------------------------------------------------------------- views
class BodyData:
    """One body's time series (inertial frame, z up; SI) and its group attributes.

    Attributes: ``position`` (N,3) [m], ``velocity`` (N,3) [m/s], ``orientation`` (N,4) quaternion
    (w,x,y,z) body -> inertial, ``angular_velocity`` (N,3) [rad/s] inertial axes,
    ``angular_velocity_body`` (N,3) [rad/s] body axes, ``mass`` (N,) [kg] (the constant ``mass``
    attribute repeated when the file has no mass series). A series the file lacks is None.
    """

    def __init__(self, name: str, arrays: dict, attrs: dict):
        self.name = name
        self.attrs = attrs
        self.position = arrays.get("position")
        self.velocity = arrays.get("velocity")
        self.orientation = arrays.get("orientation")
        self.angular_velocity = arrays.get("angular_velocity")
        self.angular_velocity_body = arrays.get("angular_velocity_body")
        self.mass = arrays.get("mass")

    @property
    def visual(self) -> dict | None:
        """The ``visual`` attribute parsed from JSON (None when absent)."""
        v = self.attrs.get("visual")
        return json.loads(v) if isinstance(v, str) else v

    def __repr__(self) -> str:
        return f"<BodyData {self.name!r} role={self.attrs.get('role')!r}>"


class JointData:
    """One joint: ``q`` (N,nq) and ``u`` (N,nu) with per-column ``names``/``units`` (for q) and
    ``u_names``/``u_units`` (for u); ``attrs`` has ``type``, ``parent``, ``child``; ``dof`` = nu."""

    def __init__(self, name, q, u, q_attrs, u_attrs, group_attrs):
        self.name = name
        self.q = q
        self.u = u
        self.names = _as_list(q_attrs.get("names"))
        self.units = _as_list(q_attrs.get("units"))
        self.u_names = _as_list(u_attrs.get("names"))
        self.u_units = _as_list(u_attrs.get("units"))
        self.attrs = {
            **group_attrs,
            **{k: v for k, v in {**u_attrs, **q_attrs}.items() if k not in ("names", "units")},
        }

    @property
    def dof(self) -> int:
        """Degrees of freedom (columns of u; of q when u is missing)."""
        a = self.u if self.u is not None else self.q
        return 0 if a is None else (a.shape[1] if a.ndim == 2 else 1)

    def __repr__(self) -> str:
        return f"<JointData {self.name!r} type={self.attrs.get('type')!r} dof={self.dof}>"


class ForceData(Mapping):
    """A force model's output channels: ``force['tension']`` -> array; ``.units[channel]``, ``.attrs``."""

    def __init__(self, name: str, results: Results, channels: list[str], attrs: dict):
        self.name = name
        self.attrs = attrs
        self._res = results
        self._channels = channels
        self.units = {c: results._src.series_attrs(f"forces/{name}/{c}").get("units", "-") for c in channels}

    def __getitem__(self, channel: str) -> np.ndarray:
        if channel not in self._channels:
            raise ChannelError(
                f"force {self.name!r} has no channel {channel!r}"
                f"{_did_you_mean(channel, self._channels)}; channels: {self._channels}"
            )
        return self._res._src.read(f"forces/{self.name}/{channel}")

    def __iter__(self) -> Iterator[str]:
        return iter(self._channels)

    def __len__(self) -> int:
        return len(self._channels)

    def __repr__(self) -> str:
        return f"<ForceData {self.name!r} family={self.attrs.get('family')!r} channels={self._channels}>"


def _as_list(v):
    if v is None:
        return None
    return [v] if isinstance(v, str) else list(v)


def _did_you_mean(word: str, choices) -> str:
    m = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {m[0]!r}?)" if m else ""


class Results:
    """Simulation results: time, bodies, joints, forces, events, root attributes.

    Get one with :func:`open_results` (file) or :meth:`from_arrays` (memory). Arrays are read-only
    views shared by every caller; copy before changing them. Close file-backed results (or use
    ``with``) to release the file.
    """

    def __init__(self, source):
        self._src = source

    # -- construction ---------------------------------------------------------------------------
    @classmethod
    def from_arrays(
        cls,
        time,
        series: Mapping[str, tuple],
        attrs: Mapping | None = None,
        group_attrs: Mapping[str, Mapping] | None = None,
        events=None,
    ) -> Results:
        """Build results in memory: ``series = {path: (array, units[, attrs])}``, same paths as a file.

        >>> import numpy as np
        >>> r = Results.from_arrays([0.0, 1.0], {"bodies/p/position": (np.array([[0, 0, 9.], [0, 0, 4.]]), "m")},
        ...                         events=[(0.5, "deploy", "")])
        >>> r.channel("bodies/p/altitude")
        (array([9., 4.]), 'm')
        >>> r.body_names, r.events
        (['p'], [(0.5, 'deploy', '')])
        """
        return cls(_MemorySource(time, dict(series), attrs, group_attrs, events))

    # -- basic properties -----------------------------------------------------------------------
    @property
    def path(self) -> str:
        """File path ('<memory>' for in-memory results)."""
        return self._src.path

    @property
    def opened_as(self) -> str:
        """'plain', 'swmr' (being written or writer killed), 'repaired' (copy fixed) or 'memory'."""
        return self._src.opened_as

    @property
    def time(self) -> np.ndarray:
        """Sample times (N,) [s]."""
        return self._src.read("time")

    def __len__(self) -> int:
        return self._src.n

    @property
    def attrs(self) -> dict:
        """Root attributes (strings, numbers, lists; JSON-valued ones stay strings)."""
        return self._src.root_attrs()

    @property
    def status(self) -> str:
        """'running', 'complete', 'interrupted' or 'failed: <reason>' (as stored in the file)."""
        return str(self._src.root_attrs().get("status", "unknown"))

    @property
    def solver_stats(self) -> dict:
        """The ``solver_stats`` root attribute parsed from JSON ({} when absent)."""
        v = self._src.root_attrs().get("solver_stats")
        return json.loads(v) if isinstance(v, str) and v else {}

    def writer_alive(self) -> bool | None:
        """For a 'running' file: is the writing process still alive? None when it cannot be told
        (other host, no ``writer`` attribute). A 'running' file whose writer is gone was killed or
        crashed; it holds the data up to the last flush."""
        try:
            w = json.loads(self._src.root_attrs().get("writer", ""))
            pid, host = int(w["pid"]), w["host"]
        except (ValueError, KeyError, TypeError):
            return None
        if host != socket.gethostname():
            return None
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True

    # -- names ----------------------------------------------------------------------------------
    def _children(self, group: str) -> list[str]:
        pre = group + "/"
        return sorted({g[len(pre) :].split("/")[0] for g in self._src.group_paths if g.startswith(pre)})

    @property
    def body_names(self) -> list[str]:
        """Names of the bodies (groups under /bodies), sorted."""
        return self._children("bodies")

    @property
    def joint_names(self) -> list[str]:
        """Names of the joints (groups under /joints), sorted."""
        return self._children("joints")

    @property
    def force_names(self) -> list[str]:
        """Names of the force models (groups under /forces), sorted."""
        return self._children("forces")

    def _need(self, kind: str, name: str, names: list[str]) -> None:
        if name not in names:
            raise ChannelError(
                f"no {kind} {name!r} in {self.path}{_did_you_mean(name, names)}; {kind}s: {names}"
            )

    # -- views ----------------------------------------------------------------------------------
    def body(self, name: str) -> BodyData:
        """One body's series (see :class:`BodyData`)."""
        self._need("body", name, self.body_names)
        g = f"bodies/{name}"
        arrays = {s: self._src.read(f"{g}/{s}") for s in _BODY_SERIES if f"{g}/{s}" in self._src.series_paths}
        attrs = self._src.group_attrs(g)
        if "mass" not in arrays and isinstance(attrs.get("mass"), (int, float)):
            arrays["mass"] = np.full(len(self), float(attrs["mass"]))
        return BodyData(name, arrays, attrs)

    def joint(self, name: str) -> JointData:
        """One joint's q, u and column names/units (see :class:`JointData`)."""
        self._need("joint", name, self.joint_names)
        g = f"joints/{name}"
        sp = self._src.series_paths

        def get(s):
            p = f"{g}/{s}"
            return (self._src.read(p), self._src.series_attrs(p)) if p in sp else (None, {})

        (q, qa), (u, ua) = get("q"), get("u")
        return JointData(name, q, u, qa, ua, self._src.group_attrs(g))

    def force(self, name: str) -> ForceData:
        """One force model's channels, a read-only mapping channel -> array (see :class:`ForceData`)."""
        self._need("force", name, self.force_names)
        pre = f"forces/{name}/"
        chans = [p[len(pre) :] for p in self._src.series_paths if p.startswith(pre)]
        return ForceData(name, self, chans, self._src.group_attrs(f"forces/{name}"))

    @property
    def events(self) -> list[tuple[float, str, str]]:
        """Every event fired, in order: ``(time [s], name, detail)``."""
        return self._src.events()

    # -- channels -------------------------------------------------------------------------------
    def channels(self, aliases: bool = False) -> list[str]:
        """All time-series paths ('time', 'bodies/payload/position', ...); with ``aliases=True`` also
        the alias channels each body supports ('bodies/payload/altitude', ...)."""
        out = list(self._src.series_paths)
        if aliases:
            for b in self.body_names:
                for alias, (src, _, _) in _ALIASES.items():
                    if f"bodies/{b}/{src}" in self._src.series_paths:
                        out.append(f"bodies/{b}/{alias}")
            out.sort()
        return out

    def channel(self, spec: str) -> tuple[np.ndarray, Any]:
        """Values and units of a channel spec (see the module docstring for the syntax).

        Returns ``(values, units)``: values (N,) or (N,k); units a string, or a list per column for a
        whole multi-column series with per-column units.

        >>> import numpy as np
        >>> r = Results.from_arrays([0.0], {"bodies/p/position": (np.array([[1.0, 2.0, 3.0]]), "m")})
        >>> r.channel("bodies/p/position[z]")
        (array([3.]), 'm')
        >>> try:
        ...     r.channel("bodies/p/postion")
        ... except LookupError as exc:
        ...     print(exc)
        no channel 'bodies/p/postion' in <memory> (did you mean 'bodies/p/position'?); channels: ['bodies/p/altitude', 'bodies/p/position', 'time']
        """
        m = _SPEC.match(spec) if isinstance(spec, str) else None
        if m is None:
            raise ChannelError(
                f"bad channel spec {spec!r}: expected 'group/name' or 'group/name[component]',"
                " e.g. 'bodies/payload/position[2]'"
            )
        path, comp = m.group("path"), m.group("comp")
        sp = self._src.series_paths
        if path in sp:
            values = self._src.read(path)
            units = self._src.series_attrs(path).get("units", "-")
            if comp is None:
                return values, units
            return self._component(spec, path, values, units, comp)
        parent, _, leaf = path.rpartition("/")
        alias = _ALIASES.get(leaf)
        if alias is not None and f"{parent}/{alias[0]}" in sp:
            src = f"{parent}/{alias[0]}"
            a = self._src.read(src)
            if a.ndim != 2 or a.shape[1] < 3:
                raise ChannelError(f"alias {spec!r} needs {src} of shape (N,3), it has {a.shape}")
            units = alias[2] or self._src.series_attrs(src).get("units", "-")
            if comp is not None:
                raise ChannelError(
                    f"bad channel spec {spec!r}: alias {leaf!r} is a scalar, it has no components"
                )
            return alias[1](np.asarray(a, dtype=float)), units
        known = self.channels(aliases=True)
        raise ChannelError(
            f"no channel {path!r} in {self.path}{_did_you_mean(path, known)}; channels: {known}"
        )

    def extreme(self, spec: str, kind: str = "max") -> tuple[float, float]:
        """``(value, time [s])`` of the largest (``kind="max"``) or smallest (``"min"``) value of a
        scalar channel spec, over the samples and over every state the integration reached: the
        integrators fold each (re)start and accepted step's end into the series' extrema (dataset
        attributes ``max``, ``time_of_max``, ``min``, ``time_of_min``, ``norm_max``,
        ``time_of_norm_max``), so a peak shorter than ``output.interval`` (a snatch load) is not
        missed. A spec without tracked extrema (a file written before they were recorded, an
        environment series, the smallest norm) gives the samples' extreme. ``(nan, nan)`` when
        nothing is finite.

        >>> import numpy as np
        >>> r = Results.from_arrays([0.0, 1.0], {"forces/r/tension": (np.array([0.0, 5.0]), "N",
        ...     {"max": np.array([9.0]), "time_of_max": np.array([0.4]), "min": np.array([0.0]),
        ...      "time_of_min": np.array([0.0])})})
        >>> r.extreme("forces/r/tension"), r.extreme("forces/r/tension", "min")
        ((9.0, 0.4), (0.0, 0.0))
        """
        if kind not in ("max", "min"):
            raise ValueError(f"kind must be 'max' or 'min', not {kind!r}")
        values = np.asarray(self.channel(spec)[0], dtype=float)
        if values.ndim != 1:
            raise ChannelError(
                f"{spec!r} has {values.shape[1]} columns: name one, e.g. {spec}[0] or {spec}[norm]"
            )
        best, t_best = math.nan, math.nan
        ok = np.isfinite(values)
        if ok.any():
            i = int(np.nanargmax(values) if kind == "max" else np.nanargmin(values))
            best, t_best = float(values[i]), float(self.time[i])
        tracked = self._tracked(spec, kind)
        if tracked is not None and math.isfinite(tracked[0]):
            better = tracked[0] > best if kind == "max" else tracked[0] < best
            if not math.isfinite(best) or better:
                best, t_best = tracked
        return best, t_best

    def _tracked(self, spec, kind):
        """The integration's extreme of a scalar spec from the series attributes, or None."""
        m = _SPEC.match(spec)
        path, comp = m.group("path"), m.group("comp")
        sign = 1.0
        if path not in self._src.series_paths:
            parent, _, leaf = path.rpartition("/")
            if leaf not in _ALIASES:
                return None
            path = f"{parent}/{_ALIASES[leaf][0]}"
            comp = {"altitude": "2", "speed": "norm", "descent_rate": "2"}[leaf]
            sign = -1.0 if leaf == "descent_rate" else 1.0
        if path not in self._src.series_paths:
            return None
        a = self._src.series_attrs(path)
        if comp == "norm":
            if kind != "max" or "norm_max" not in a:
                return None
            return float(a["norm_max"]), float(a["time_of_norm_max"])
        want = kind if sign > 0 else ("min" if kind == "max" else "max")
        if want not in a:
            return None
        hi = np.atleast_1d(np.asarray(a[want], dtype=float))
        th = np.atleast_1d(np.asarray(a[f"time_of_{want}"], dtype=float))
        if comp is None:
            i = 0
        else:
            names = _as_list(a.get("names")) or (
                ["x", "y", "z"] if hi.size == 3 else ["w", "x", "y", "z"] if hi.size == 4 else []
            )
            i = int(comp) if re.fullmatch(r"\d+", comp) else (names.index(comp) if comp in names else -1)
        if not 0 <= i < hi.size:
            return None
        return sign * float(hi[i]), float(th[i])

    def _component(self, spec, path, values, units, comp):
        ncol = values.shape[1] if values.ndim == 2 else 0
        names = _as_list(self._src.series_attrs(path).get("names")) or []
        if ncol == 0:
            raise ChannelError(
                f"bad channel spec {spec!r}: {path} is a scalar series (N,), it has no components"
            )
        if comp == "norm":
            return np.sqrt(np.sum(np.asarray(values, dtype=float) ** 2, axis=1)), (
                units if isinstance(units, str) else units[0]
            )
        if ncol == 3 and not names:
            names = ["x", "y", "z"]
        elif ncol == 4 and not names:
            names = ["w", "x", "y", "z"]
        if re.fullmatch(r"\d+", comp):
            i = int(comp)
        elif comp in names:
            i = names.index(comp)
        else:
            i = -1
        if not 0 <= i < ncol:
            raise ChannelError(
                f"bad component in {spec!r}: {path} has {ncol} columns; use 0..{ncol - 1}"
                + (f", a name from {names}" if names else "")
                + " or 'norm'"
            )
        return values[:, i], (units if isinstance(units, str) else units[i])

    # -- lifetime -------------------------------------------------------------------------------
    def refresh(self) -> None:
        """Re-read a file that is still being written (new rows, late-declared series)."""
        self._src.refresh()

    def close(self) -> None:
        """Release the file (arrays already read stay valid)."""
        self._src.close()

    def __enter__(self) -> Results:
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False

    def __repr__(self) -> str:
        return (
            f"<Results {self.path!r} status={self.status!r} samples={len(self)} "
            f"bodies={self.body_names} joints={self.joint_names} forces={self.force_names}>"
        )
