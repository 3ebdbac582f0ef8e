"""The study results file: one HDF5 file with the per-run table, written run by run, and resumable.

Layout (all tables have one row per run, index = run number)::

    /                    attrs: format "kanemb-study", version 1, study (JSON), fingerprint, n_runs,
                                 parameters (JSON list of keys), columns (JSON list), created
    /runs/status         str   "pending" | "ok" | "failed"
    /runs/error          str   why a run failed ("" when ok)
    /runs/attempts       int   times the run was started (a worker that died counts)
    /runs/wall_time      float seconds the run took in its worker
    /runs/finished_at    float Unix time the result was written (0 while pending)
    /runs/worker         str   host:pid of the process that computed it
    /runs/grid_index     int   grid point of the run
    /runs/sim_status     str   the simulation's own status ("complete", "failed: ...")
    /runs/t_final        float last simulated time [s]
    /inputs/<key>        float (or str) parameter value of each run   attrs: key, units none
    /outputs/<column>    float output value, NaN for failed runs       attrs: kind, channel, units
    /trajectories/run_NNNNNN/<series path>   optional full time histories of each run

Each finished run is written and the file flushed immediately. A JSON-lines journal next to the file
(``<file>.journal``) gets the same record first and is fsync'ed, so that a sweep killed at any moment
(even in the middle of an HDF5 write) loses nothing that had finished: on reopening, runs in the
journal but not in the file are written in again, and a file that cannot be opened any more is set
aside (``.corrupt``) and rebuilt from the journal; so is a file that opens but whose tables cannot all be
read back (a kill can break the string heap without touching the superblock). The journal is removed once every run is finished.
"""

from __future__ import annotations

import json
import math
import os
import time

import h5py
import numpy as np

from kanemb.study.spec import Study, StudyError

FORMAT = "kanemb-study"
VERSION = 1
_STR = h5py.string_dtype()
_RUN_FIELDS = {
    "status": (_STR, "pending"),
    "error": (_STR, ""),
    "attempts": (np.int64, 0),
    "wall_time": (np.float64, math.nan),
    "finished_at": (np.float64, 0.0),
    "worker": (_STR, ""),
    "grid_index": (np.int64, 0),
    "sim_status": (_STR, ""),
    "t_final": (np.float64, math.nan),
}


def dataset_name(key: str) -> str:
    """HDF5 name for a parameter key or column ('/' is not allowed in a name)."""
    return key.replace("/", "%2F")


def _is_numeric(values) -> bool:
    return all(
        isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) for v in values
    )


class StudyStore:
    """Open (create or resume) the results file of `study` at `path`.

    restart=True throws away an existing file; otherwise an existing file must come from the same
    study (same fingerprint), or StudyError is raised.
    """

    def __init__(self, path, study: Study, restart: bool = False):
        self.path = os.fspath(path)
        self.study = study
        self.journal_path = self.path + ".journal"
        self.recovered = 0
        self._handles = None  # (file, datasets...) of `_datasets`
        if restart:
            for p in (self.path, self.journal_path):
                if os.path.exists(p):
                    os.remove(p)
        journal = self._read_journal()
        self.f = None
        if os.path.exists(self.path):
            self.f = self._open_existing()
        if self.f is None:
            self._create()
        for rec in journal:
            i = rec["index"]
            if (
                0 <= i < study.n_runs
                and self.status(i) == "pending"
                and rec.get("status") in ("ok", "failed")
            ):
                self._write_row(rec)
                self.recovered += 1
        self.f.flush()
        self._jfh = open(self.journal_path, "a")

    def _open_existing(self):
        """The existing file, opened for appending; None (and the file set aside) when it cannot be
        read back whole. A kill in the middle of an HDF5 write can leave a file that opens but whose
        string heap is broken, so every table is read once here, not only the superblock."""
        study = self.study
        try:
            f = h5py.File(self.path, "a")
        except OSError:
            return self._set_aside(None)
        try:
            fmt, fp = f.attrs.get("format", ""), f.attrs.get("fingerprint", "")
            if fmt == FORMAT and fp == study.fingerprint():
                for group in ("runs", "inputs", "outputs"):
                    for ds in f[group].values():
                        ds[...]
                list(f["trajectories"].keys())
        except (OSError, KeyError, RuntimeError, ValueError):
            return self._set_aside(f)
        if fmt != FORMAT:
            f.close()
            raise StudyError(f"{self.path} exists and is not a kanemb study file; choose another -o")
        if fp != study.fingerprint():
            f.close()
            raise StudyError(
                f"{self.path} holds results of a different study (fingerprint {fp}, this study "
                f"{study.fingerprint()}): the parameters, outputs, seed, runs or model changed. "
                "Use another -o, or --restart to discard the old results"
            )
        return f

    def _set_aside(self, f):
        """Move an unreadable results file to <file>.corrupt-<time>; the journal rebuilds it."""
        if f is not None:
            try:
                f.close()
            except (OSError, RuntimeError):
                pass
        bad = f"{self.path}.corrupt-{int(time.time())}"
        os.replace(self.path, bad)
        self.set_aside = bad
        return None

    # -- creation ----------------------------------------------------------------------------------
    def _create(self):
        s = self.study
        n = s.n_runs
        tmp = self.path + ".creating"
        with h5py.File(tmp, "w") as f:  # default libver: no "open for write" flag left by a kill
            f.attrs["format"] = FORMAT
            f.attrs["version"] = VERSION
            f.attrs["study"] = s.to_json()
            f.attrs["fingerprint"] = s.fingerprint()
            f.attrs["n_runs"] = n
            f.attrs["parameters"] = json.dumps([p.key for p in s.parameters])
            f.attrs["columns"] = json.dumps(s.columns)
            f.attrs["created"] = time.time()
            g = f.create_group("runs")
            g.create_dataset("index", data=np.arange(n, dtype=np.int64))
            for name, (dt, fill) in _RUN_FIELDS.items():
                g.create_dataset(name, data=np.full(n, fill, dtype=object if dt is _STR else dt), dtype=dt)
            g["grid_index"][...] = np.arange(n) // s.runs
            gi = f.create_group("inputs")
            table = [s.inputs(i) for i in range(n)]
            for p in s.parameters:
                vals = [row[p.key] for row in table]
                if _is_numeric(vals):
                    ds = gi.create_dataset(dataset_name(p.key), data=np.asarray(vals, dtype=float))
                else:
                    ds = gi.create_dataset(
                        dataset_name(p.key),
                        data=np.asarray(
                            [json.dumps(v) if not isinstance(v, str) else v for v in vals], dtype=object
                        ),
                        dtype=_STR,
                    )
                ds.attrs["key"] = p.key
                ds.attrs["distribution"] = json.dumps(p.to_dict())
            go = f.create_group("outputs")
            for o in s.outputs:
                for c in o.columns:
                    ds = go.create_dataset(dataset_name(c), data=np.full(n, np.nan))
                    ds.attrs.update(
                        {
                            "output": o.name,
                            "kind": o.kind,
                            "channel": o.channel,
                            "units": "",
                            "spec": json.dumps(o.spec),
                        }
                    )
            f.create_group("trajectories")
        os.replace(tmp, self.path)
        self.f = h5py.File(self.path, "a")

    # -- journal -----------------------------------------------------------------------------------
    def _read_journal(self) -> list[dict]:
        out = []
        if not os.path.exists(self.journal_path):
            return out
        with open(self.journal_path) as fh:
            for line in fh:
                try:
                    out.append(json.loads(line))
                except ValueError:  # a line cut short by a kill
                    continue
        return out

    # -- rows --------------------------------------------------------------------------------------
    @property
    def n_runs(self) -> int:
        return int(self.f.attrs["n_runs"])

    def status(self, i: int) -> str:
        v = self.f["runs/status"][i]
        return v.decode() if isinstance(v, bytes) else str(v)

    def statuses(self) -> list[str]:
        return [v.decode() if isinstance(v, bytes) else str(v) for v in self.f["runs/status"][...]]

    def attempts(self, i: int) -> int:
        return int(self.f["runs/attempts"][i])

    def done(self, want_trajectories: bool = False) -> set[int]:
        """Runs already finished (ok or failed); with trajectories wanted, an ok run needs its group."""
        st = self.statuses()
        tr = self.f["trajectories"]
        return {
            i
            for i, s in enumerate(st)
            if s == "failed" or (s == "ok" and (not want_trajectories or f"run_{i:06d}" in tr))
        }

    def write(self, rec: dict) -> None:
        """Record one finished run (journal first, then the HDF5 row) and flush."""
        slim = {k: v for k, v in rec.items() if k != "trajectory"}
        self._jfh.write(json.dumps(slim, default=_json_default) + "\n")
        self._jfh.flush()
        os.fsync(self._jfh.fileno())
        self._write_row(rec)
        self.f.flush()

    def _datasets(self):
        """(runs group's datasets by name, output datasets by column, columns whose units are set):
        opened once per open file, since looking a dataset up by name costs about as much as
        writing one element (a study's parent process writes a row per finished run)."""
        if self._handles is None or self._handles[0] is not self.f:
            g, go = self.f["runs"], self.f["outputs"]
            runs = {name: g[name] for name in g}
            outs = {c: go[dataset_name(c)] for c in self.study.columns if dataset_name(c) in go}
            have_units = {c for c, ds in outs.items() if ds.attrs.get("units")}
            self._handles = (self.f, runs, outs, have_units)
        return self._handles[1:]

    def _write_row(self, rec: dict) -> None:
        i = int(rec["index"])
        g, go, have_units = self._datasets()
        g["status"][i] = rec["status"]
        g["error"][i] = rec.get("error", "") or ""
        g["attempts"][i] = int(rec.get("attempts", 1))
        g["wall_time"][i] = float(rec.get("wall_time", math.nan))
        g["finished_at"][i] = float(rec.get("finished_at", time.time()))
        g["worker"][i] = str(rec.get("worker", ""))
        g["sim_status"][i] = str(rec.get("sim_status", ""))
        g["t_final"][i] = float(rec.get("t_final", math.nan))
        for c in self.study.columns:
            v = (rec.get("outputs") or {}).get(c, math.nan)
            go[c][i] = math.nan if v is None else float(v)
        for c, u in (rec.get("units") or {}).items():
            ds = go.get(c)
            if ds is not None and u and c not in have_units:
                ds.attrs["units"] = u
                have_units.add(c)
        traj = rec.get("trajectory")
        if traj:
            name = f"run_{i:06d}"
            tg = self.f["trajectories"]
            if name in tg:
                del tg[name]
            rg = tg.create_group(name)
            for path, (arr, units) in traj.items():
                ds = rg.create_dataset(
                    path, data=np.asarray(arr), compression="gzip", compression_opts=4, shuffle=True
                )
                if isinstance(units, str):
                    ds.attrs["units"] = units
                elif units is not None:
                    ds.attrs["units"] = json.dumps(list(units))

    def close(self, complete: bool | None = None) -> None:
        """Close; remove the journal when every run is finished."""
        if self.f is None:
            return
        if complete is None:
            complete = "pending" not in self.statuses()
        self.f.attrs["complete"] = bool(complete)
        self.f.flush()
        self.f.close()
        self.f = None
        self._jfh.close()
        if complete and os.path.exists(self.journal_path):
            os.remove(self.journal_path)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


# ------------------------------------------------------------------------------------------- reading
class StudyTable:
    """The per-run table of a study file, read into memory.

    Attributes: study (dict), n_runs, status (list of str), error (list), inputs {key: array},
    outputs {column: array}, units {column: str}, kinds {column: kind}, channels {column: channel},
    runs {field: array} (every /runs dataset).
    """

    def __init__(self, path):
        self.path = os.fspath(path)
        with h5py.File(self.path, "r") as f:
            if f.attrs.get("format", "") != FORMAT:
                raise StudyError(f"{self.path} is not a kanemb study file (written by `kanemb sweep`)")
            self.study = json.loads(f.attrs["study"])
            self.n_runs = int(f.attrs["n_runs"])
            self.fingerprint = str(f.attrs["fingerprint"])
            self.runs = {}
            for k, ds in f["runs"].items():
                a = ds[...]
                if ds.dtype.kind == "O":
                    a = np.array([x.decode() if isinstance(x, bytes) else str(x) for x in a], dtype=object)
                self.runs[k] = a
            self.status = list(self.runs["status"])
            self.error = list(self.runs["error"])
            self.inputs = {}
            for k in json.loads(f.attrs["parameters"]):
                ds = f["inputs"][dataset_name(k)]
                a = ds[...]
                if ds.dtype.kind == "O":
                    a = np.array([x.decode() if isinstance(x, bytes) else str(x) for x in a], dtype=object)
                self.inputs[k] = a
            self.outputs, self.units, self.kinds, self.channels, self.output_of = {}, {}, {}, {}, {}
            for c in json.loads(f.attrs["columns"]):
                ds = f["outputs"][dataset_name(c)]
                self.outputs[c] = ds[...]
                self.units[c] = str(ds.attrs.get("units", ""))
                self.kinds[c] = str(ds.attrs.get("kind", ""))
                self.channels[c] = str(ds.attrs.get("channel", ""))
                self.output_of[c] = str(ds.attrs.get("output", c))
            self.trajectory_runs = sorted(int(k[4:]) for k in f["trajectories"])

    @property
    def ok(self) -> np.ndarray:
        return np.array([s == "ok" for s in self.status])

    @property
    def failed(self) -> np.ndarray:
        return np.array([s == "failed" for s in self.status])

    def trajectory(self, i: int, path: str):
        """(time, values, units) of series `path` (e.g. 'bodies/payload/position') of run i."""
        with h5py.File(self.path, "r") as f:
            g = f["trajectories"].get(f"run_{i:06d}")
            if g is None:
                raise LookupError(f"run {i} has no stored trajectory (sweep with --trajectories)")
            return g["time"][...], g[path][...], g[path].attrs.get("units", "")


def read_study(path) -> StudyTable:
    """Read a study results file written by `kanemb sweep`."""
    return StudyTable(path)
