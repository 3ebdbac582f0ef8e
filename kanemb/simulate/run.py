"""The segment loop: integrate, drain samples to the recorder, fire events, change the model, go on.

A run is a sequence of segments between events. Each segment runs inside numba
(kanemb.simulate.integrators); between segments Python applies event actions, which may produce a new
Model (a joint locked, a body released or removed, a parameter switched), and maps the state across.
Everything computed is recorded as it goes, so a failure keeps what was done and says why.
"""

from __future__ import annotations

import json
import math
import time as _time

import numpy as np

from kanemb.description.errors import ModelError, SimulationError
from kanemb.description.recording import (  # noqa: F401  (re-exported)
    BODY_SERIES,
    BUFFER_BYTES,
    _precheck,
    check_settings,
    fold_extrema,
    new_extrema,
    row_layout,
)
from kanemb.description.system import SOLVER_TABLE
from kanemb.environment import env_along
from kanemb.forces.python_force import check_allowed
from kanemb.kernels.rhs import evaluate
from kanemb.parachute.fill import next_fill_record, record_fill_values
from kanemb.simulate import derived
from kanemb.simulate import integrators as I
from kanemb.simulate.actions import apply_actions
from kanemb.simulate.sampling import track_extrema, write_row

_STATUS_TEXT = {
    I.STEP_TOO_SMALL: "step size fell below min_step",
    I.SINGULAR: "mass matrix not positive definite",
    I.MAX_STEPS: "step limit (max_steps) reached",
    I.NONFINITE: "state became non-finite",
}


ENVIRONMENT_SERIES = (("/environment/wind", (3,), "m/s"), ("/environment/density", (), "kg/m^3"))
_ENVIRONMENT_PATHS = frozenset(p for p, _t, _u in ENVIRONMENT_SERIES)


def environment_series(model, time, data) -> dict:
    """Wind and density at the first body's CM for each sample (the viewer's wind arrow)."""

    pos = data[f"/bodies/{model.body_names[0]}/position"]
    n = len(time)
    wind = np.zeros((n, 3))
    rho = np.zeros(n)
    env_along(
        model.arrays.env, np.ascontiguousarray(pos[:, 2]), np.ascontiguousarray(time, dtype=float), wind, rho
    )
    return {"/environment/wind": wind, "/environment/density": rho}


def series_read_by(specs) -> set[str]:
    """The recorded series paths ('/bodies/payload/velocity', ...) that the channel specs read.

    A spec reads its series (a component such as ``[2]`` or ``[norm]`` reads the whole series) and,
    for an alias (``<body>/altitude``, ``speed``, ``descent_rate``), the series it is computed from.

    >>> sorted(series_read_by(["forces/main/force[norm]", "bodies/payload/descent_rate"]))
    ['/bodies/payload/descent_rate', '/bodies/payload/velocity', '/forces/main/force']
    """
    from kanemb.results.reader import _ALIASES  # the alias table the channels are read with

    out = set()
    for spec in specs:
        path = str(spec).strip().split("[", 1)[0].strip().strip("/")
        out.add("/" + path)
        parent, _, leaf = path.rpartition("/")
        if leaf in _ALIASES:
            out.add(f"/{parent}/{_ALIASES[leaf][0]}")
    return out


class _Sink:
    """Forwards rows to an optional Recorder; keeps them in memory only when asked (no output file).

    ``max_bytes`` bounds what a run records (``output.max_size``): past it the run fails with a message
    that says how to raise the limit, so neither memory nor disk grows without bound.

    ``wanted`` (a set of series paths, or None for all): without a Recorder, only these series are
    split out of the rows and kept (the derived and environment series are computed only when one of
    them is wanted); the size limit still counts every declared series, so a run fails or passes the
    limit as it does when everything is kept.
    """

    def __init__(self, recorder, keep: bool = True, max_bytes: float = math.inf, wanted=None):
        self.recorder = recorder
        self.keep = keep
        self.max_bytes = max_bytes
        self.wanted = None if (wanted is None or recorder is not None) else frozenset(wanted)
        self.bytes = 0
        self._row_bytes = None
        self.time = []
        self.series: dict[str, list] = {}
        self.units: dict[str, object] = {}
        self.shapes: dict[str, tuple] = {}
        self.nrows = 0
        self.last_time = -math.inf
        self.events = []
        self._derived = frozenset()
        # {series path: {key: value}} over every (re)start and accepted step's end of the run
        # (kanemb.description.recording.fold_extrema); written with the series at the end
        self.extrema: dict[str, dict] = {}

    def _declare(self, path, tail, unit, attrs=None):
        """A series that starts now: earlier rows read NaN."""
        if path in self.shapes:
            return
        self.shapes[path] = tail
        self.units[path] = unit
        self._row_bytes = None
        if self.keep and (self.wanted is None or path in self.wanted):
            self.series[path] = [np.full((self.nrows,) + tail, np.nan)] if self.nrows else []
        elif not self.keep:
            self.series[path] = []
        if self.recorder is not None:
            self.recorder.declare(path, tail, unit, attrs)

    def row_bytes(self) -> int:
        """Bytes one recorded row takes (float64 time and every declared series)."""
        if self._row_bytes is None:
            self._row_bytes = 8 * (1 + sum(math.prod(t) for t in self.shapes.values()))
        return self._row_bytes

    def declare(self, model, layout):

        derived_series = list(derived.declare(model))
        self._derived = frozenset(p for p, _t, _u in derived_series)
        for path, tail, unit in derived_series + list(ENVIRONMENT_SERIES):
            self._declare(path, tail, unit)
        for path, _c, w, unit in layout:
            if path in self.shapes:
                continue
            tail = () if w == 1 and path.rsplit("/", 1)[-1] not in ("q", "u") else (w,)
            attrs = None
            if path.startswith("/joints/"):
                j = model.joint_info[path.split("/")[2]]
                attrs = {"names": list(j["names"][0] if path.endswith("/q") else j["names"][1])}
            self._declare(path, tail, unit, attrs)

    def append(self, rows, layout, model):

        n = rows.shape[0]
        if n == 0:
            return
        self.bytes += n * self.row_bytes()
        if self.bytes > self.max_bytes:
            raise SimulationError(
                f"output size limit reached at t = {rows[0, 0]:.9g} s: the run recorded more than "
                f"output.max_size = {self.max_bytes / 1e6:g} MB; raise output.max_size (MB) or "
                "output.interval, or shorten the run"
            )
        wanted = self.wanted
        want_derived = wanted is None or not wanted.isdisjoint(self._derived)
        want_env = wanted is None or not wanted.isdisjoint(_ENVIRONMENT_PATHS)
        need = None
        if not want_derived:  # the derived series read any item's series: split all out if wanted
            need = set(wanted)
            if want_env:
                need.add(f"/bodies/{model.body_names[0]}/position")
        data = {}
        if need is None:
            for path, c, w, _unit in layout:
                data[path] = rows[:, c : c + w].reshape((n,) + self.shapes[path]).copy()
        else:
            # the columns of the series kept, copied out of the rows in one pass; each series is a
            # view of that block
            sel = [(path, c, w) for path, c, w, _unit in layout if path in need]
            if sel:
                block = rows[:, np.concatenate([np.arange(c, c + w) for _p, c, w in sel])]
                a = 0
                for path, _c, w in sel:
                    data[path] = block[:, a : a + w].reshape((n,) + self.shapes[path])
                    a += w
        if want_derived:
            data.update(derived.compute(model, data))
        if want_env:
            data.update(environment_series(model, rows[:, 0], data))
        if self.keep:
            for path, parts in self.series.items():
                got = data.get(path)
                parts.append(got if got is not None else np.full((n,) + self.shapes[path], np.nan))
            self.time.append(rows[:, 0].copy())
        self.nrows += n
        self.last_time = float(rows[-1, 0])
        if self.recorder is not None:
            self.recorder.append(rows[:, 0].copy(), data)

    def fold_extrema(self, ext, layout, model) -> None:
        """Merge an integrator call's running extrema (rows of `layout`) into the run's, and those
        of the derived series that follow from them."""
        fold_extrema(ext, layout, self.extrema)
        self.extrema.update(derived.extrema(model, self.extrema))

    def event(self, t, name, detail):
        self.events.append((float(t), name, detail))
        if self.recorder is not None:
            self.recorder.event(float(t), name, detail)

    def result(self, attrs, group_attrs):
        from kanemb.results.reader import Results  # lazy: h5py loads only when a run records or returns

        t = np.concatenate(self.time) if self.time else np.zeros(0)
        series = {}
        for path, parts in self.series.items():
            arr = np.concatenate(parts) if parts else np.zeros((0,) + self.shapes[path])
            series[path] = (arr, self.units[path], self.extrema.get(path, {}))
        return Results.from_arrays(t, series, attrs=attrs, group_attrs=group_attrs, events=self.events)


def group_attrs_of(model) -> dict:
    """Per-body and per-force attributes the viewer needs (visual, role, mass, family)."""
    ga = {}
    for b in model.body_names:
        body = model.bodies[b]
        vis = dict(body.visual)
        role = vis.pop("role", None) or ("payload" if b == model.body_names[0] else "other")
        ga[f"/bodies/{b}"] = {
            "mass": body.mass,
            "cm": body.cm.tolist(),
            "visual": json.dumps(vis),
            "role": role,
        }
    for f in model.forces:
        ga[f"/forces/{f.name}"] = {"family": f.family, "bodies": json.dumps(f.bodies())}
        if len(f.bodies()) == 1:
            ga[f"/forces/{f.name}"]["body"] = f.bodies()[0]
    for jn, j in model.joint_info.items():
        ga[f"/joints/{jn}"] = {"type": j["type"], "parent": j["parent"], "child": j["child"]}
    return ga


def sample_buffer(rows: int, ncol: int) -> np.ndarray:
    """The sample buffer of one integrator call, (rows, ncol) float64, not zeroed: every row a call
    reports (``buf[:st[3]]``) is written whole by ``kanemb.simulate.sampling.write_row`` and the rest
    is never read (zeroing a buffer of this size cost about 3 ms of a 0.14 s drop)."""
    return np.empty((rows, ncol))


#: Sample rows one integrator call's buffer holds at most unless a step needs more (the buffer is also
#: bounded by BUFFER_BYTES).
BUFFER_ROWS = 8192

#: Wall-clock seconds one call of the compiled integrator may take before it returns to Python, so
#: that flushing, progress and signals (Ctrl-C, SIGTERM) work whatever the step size.
SLICE_SECONDS = 0.25


def simulate(
    model, t_end=None, x0=None, output=None, progress=None, overwrite=False, channels=None, **overrides
):
    """Run `model` from x0 to t_end [s]; see Model.simulate. Returns a kanemb.results Results object.

    With ``output`` the samples are streamed to that HDF5 file and not kept in memory; the returned
    Results reads them from the file. An existing results file is replaced only with
    ``overwrite=True``; other files are never replaced. Settings whose result is known to be absurd
    (an output larger than ``output.max_size``, more samples per step than a buffer holds) raise
    ModelError before anything is simulated or written; an unusable output path raises
    ``kanemb.results.recorder.OutputPathError`` (a ValueError).

    ``channels`` (channel specs, e.g. ``["forces/riser/tension", "bodies/payload/altitude"]``):
    without ``output``, the returned Results holds only the series these read, plus the time and the
    events, with the same values as a full recording (what a study's outputs need, without the copies
    of everything else). None keeps every series. Ignored with ``output``: a file records everything.

    Raises SimulationError (with `.result` holding what was computed, or None) if the run fails for
    any reason, KeyboardInterrupt if it was interrupted; in both cases the file says so in its
    ``status`` attribute (``failed: <reason>``, ``interrupted``).
    """

    settings = dict(model.solver)
    settings.update({k: v for k, v in overrides.items() if v is not None})
    settings = SOLVER_TABLE.resolve(settings, "solver")
    if t_end is None:
        t_end = settings["t_end"]
    out_dt = float(model.output["interval"])
    method = I.METHOD_CODES.get(settings["method"], 0)
    use_scipy = settings["method"].startswith("scipy-")

    check_allowed(model.python_loads)
    if model.python_loads and not use_scipy:
        # Python loads cannot run inside the compiled integrators: integrate with scipy instead
        settings["method"] = "scipy-DOP853"
        use_scipy = True
    if len(model.body_names) == 0:
        raise ModelError(f"model '{model.name}' has no bodies: nothing to simulate")
    layout0 = row_layout(model)
    _layout0, ncol0 = layout0
    rows_max = _precheck(model, settings, t_end, out_dt, method, ncol0, BUFFER_BYTES)

    attrs = {
        "model_name": model.name,
        "model_text": model.source_text,
        "source_hash": model.source_hash,
    }
    recorder = None
    if output is not None:
        from kanemb.results.recorder import Recorder  # lazy: h5py loads only when a run records or returns

        recorder = Recorder(
            str(output),
            attrs,
            flush_interval=float(model.output["flush_interval"]),
            overwrite=overwrite,
        )
    max_bytes = float(model.output.get("max_size", math.inf)) * 1e6
    wanted = None if channels is None else series_read_by(channels)
    sink = _Sink(recorder, keep=output is None, max_bytes=max_bytes, wanted=wanted)
    gattrs = {}
    wall0 = _time.perf_counter()
    stats_total = {"steps": 0, "rejected": 0, "evaluations": 0, "segments": 0, "events": 0}
    status = "complete"
    error = None
    budget = 200  # steps per integrator call, adapted to SLICE_SECONDS of wall time
    tracking = None  # (extrema, layout, model) of the integrator calls since the rows last changed
    try:
        x = np.array(model.x0 if x0 is None else x0, dtype=float)
        t = 0.0
        h = settings["step"] if method == 1 else min(settings["max_step"], 1e-3)
        t_sample = 0.0
        locked = model.arrays.locked0.copy()
        active = np.ones(len(model.events), dtype=np.int64)
        first = True  # conditions already true at the start fire once, at t0 only
        pending = None  # after an event: names of the events that were armed when it fired
        flushed_once = False
        resume = False
        declared = None  # the model whose series and group attributes are declared
        while True:
            if model is not declared:
                layout, ncol = layout0 if declared is None else row_layout(model)
                sink.declare(model, layout)
                if tracking is None or layout != tracking[1]:
                    if tracking is not None:  # the rows change: keep what the last ones reached
                        sink.fold_extrema(*tracking)
                    ext = new_extrema(layout, ncol)
                tracking = (ext, layout, model)
                ga = group_attrs_of(model)
                for g, a in ga.items():
                    if g not in gattrs:
                        gattrs[g] = a
                        if recorder is not None:
                            recorder.set_group_attrs(g, a)
                declared = model
            if recorder is not None and not flushed_once:
                # SWMR from the start: a kill -9 at any time leaves a readable file
                recorder.flush()
                flushed_once = True
            M = model.arrays
            D = model.make_data(locked)
            ne = len(model.events)
            if not resume:
                g0 = np.zeros(ne)
                g1 = np.zeros(ne)
            # conditions already true at the segment start fire now: at the start of the run every
            # event, after an event only those that were armed before it (they crossed at the same
            # instant, and a restart would never see them cross again)
            if ne and (first or pending):
                I.event_values(M, D, t, x, g0)
                names = [
                    e.name
                    for i, e in enumerate(model.events)
                    if active[i] and g0[i] >= 0.0 and (first or e.name in pending)
                ]
                first = False
                pending = None
                stop = False
                for name in names:
                    idx = [e.name for e in model.events]
                    if name not in idx:
                        continue
                    model, x, locked, active, stop = _fire(model, idx.index(name), t, x, locked, active, sink)
                    stats_total["events"] += 1
                    if stop:
                        break
                if stop:
                    _final_row(model, x, t, sink, locked, (layout, ncol) if model is declared else None)
                    break
                if names:
                    continue
            first = False
            # values a fill takes from the state when it starts (parachute airspeed at a disreef)
            recorded, _what = record_fill_values(model, t, x)
            if recorded is not model:
                model = recorded
                resume = False  # a new model: the next call starts afresh
                continue
            t_stop = min(float(t_end), next_fill_record(model, t))
            rows_max = max(64, BUFFER_BYTES // (8 * ncol))
            hmax = settings["step"] if method == 1 else settings["max_step"]
            if method != 1:
                # at most rows_max / 4 samples per step, so the buffer is bounded
                hmax = min(hmax, out_dt * (rows_max // 4 - 3))
            reserve = int(hmax / out_dt) + 3
            if not resume:
                # room for the segment's samples (up to BUFFER_ROWS), so that a long segment is not
                # cut into many calls, each with its Python work between them
                expect = min(BUFFER_ROWS, int(min((t_stop - t) / out_dt, 1e9)) + reserve + 2)
                buf = sample_buffer(min(rows_max, max(512, 4 * reserve, expect)), ncol)
                W = np.zeros((I.work_rows(method, model.nq + model.nu), model.nq + model.nu))
            st = np.zeros(6, dtype=np.int64)
            st[5] = 1 if resume else 0
            resume = False
            left = settings["max_steps"] - stats_total["steps"]
            solver = I.solver_settings(
                method=method,
                rtol=settings["rtol"],
                atol=settings["atol"],
                hmax=hmax,
                hmin=settings["min_step"],
                dt_sample=out_dt,
                reserve=reserve,
                max_steps=min(left, budget),
                tol_event=1e-10,
            )
            common = (x, t, t_stop, h, t_sample, buf, ext, active, g0, g1, W, st)
            c0 = _time.perf_counter()
            if use_scipy:
                from kanemb.simulate.scipy_path import (
                    scipy_segment,  # lazy: scipy loads only for the scipy methods
                )

                code, t, h, t_sample = scipy_segment(model, D, solver, settings["method"], *common)
            else:
                code, t, h, t_sample = I.segment_kernel(method)(M, D, solver, *common)
            dt_call = _time.perf_counter() - c0
            if st[0] > 0 and not use_scipy:
                per = dt_call / float(st[0])
                budget = int(min(1_000_000, max(20, SLICE_SECONDS / max(per, 1e-9))))
            stats_total["steps"] += int(st[0])
            stats_total["rejected"] += int(st[1])
            stats_total["evaluations"] += int(st[2])
            stats_total["segments"] += 1
            sink.append(buf[: st[3]], layout, model)
            if recorder is not None:
                recorder.tick()
            if progress is not None:
                progress(t, float(t_end), _time.perf_counter() - wall0)
            if code == I.DONE:
                if t_stop < float(t_end):
                    continue
                break
            if code == I.BUFFER_FULL or (code == I.MAX_STEPS and left > st[0]):
                # the buffer is full, or the wall-time slice ended (not the run's step limit):
                # continue exactly where the call stopped
                resume = not use_scipy
                continue
            if code == I.EVENT:
                fired = int(st[4])
                # g0 holds the values at the start of the step the event fired in: the armed events
                pending = {
                    e.name for i, e in enumerate(model.events) if i != fired and active[i] and g0[i] < 0.0
                }
                model, x, locked, active, stop = _fire(model, fired, t, x, locked, active, sink)
                stats_total["events"] += 1
                if stop:
                    _final_row(model, x, t, sink, locked, (layout, ncol) if model is declared else None)
                    break
                continue
            raise SimulationError(f"integration failed at t = {t:.9g} s: {_STATUS_TEXT.get(code, code)}")
    except KeyboardInterrupt as e:
        status = "interrupted"
        error = e
    except (SimulationError, ModelError) as e:
        status = f"failed: {_one_line(e)}"
        error = e
    except OSError as e:  # kanemb.results.recorder.WriteError: disk full, I/O error
        status = f"failed: {_one_line(e)}"
        error = SimulationError(str(e))
    except MemoryError:
        status = "failed: out of memory"
        error = SimulationError("out of memory")
    except Exception as e:  # noqa: BLE001 - a user function, a bug: the file must say the run failed
        status = f"failed: {type(e).__name__}: {_one_line(e)}"
        error = SimulationError(f"{type(e).__name__}: {e}")
        error.__cause__ = e
    finally:
        stats_total["wall_time"] = _time.perf_counter() - wall0
        if tracking is not None:  # once per layout, not per call: a fold is Python work per series
            sink.fold_extrema(*tracking)
        if recorder is not None:
            try:
                with _signals_deferred():
                    recorder.close(status, stats_total, extrema=sink.extrema)
            except KeyboardInterrupt as e:  # a signal that came while closing: honoured now
                if error is None:
                    status, error = "interrupted", e
            except Exception as e:  # noqa: BLE001 - never hide the run's own error
                if error is None:
                    status = f"failed: {_one_line(e)}"
                    error = SimulationError(f"closing {output}: {e}")
            if recorder.error and error is None:  # the last flush failed (disk full)
                status = f"failed: {_one_line(recorder.error)}"
                error = SimulationError(recorder.error)
    attrs.update(status=status, solver_stats=json.dumps(stats_total))
    if output is not None:
        from kanemb.results.reader import open_results  # lazy: h5py loads only when a run records or returns

        try:
            result = open_results(str(output))
        except Exception:  # noqa: BLE001 - e.g. the disk failed; the error says why
            result = None
    else:
        result = sink.result(attrs, gattrs)
    if error is not None:
        if isinstance(error, KeyboardInterrupt):
            if result is not None and output is not None:
                result.close()
            raise error
        err = SimulationError(str(error)) if not isinstance(error, SimulationError) else error
        err.result = result
        raise err
    return result


class _signals_deferred:
    """Hold SIGINT and SIGTERM back while the results file is closed (main thread only), so the file
    gets its status; a signal that came meanwhile is raised by its own handler afterwards."""

    def __enter__(self):
        import signal
        import threading

        self.saved = {}
        self.pending = []
        if threading.current_thread() is not threading.main_thread():
            return self
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self.saved[sig] = signal.signal(sig, lambda s, f: self.pending.append(s))
            except (ValueError, OSError):  # pragma: no cover - not settable here
                pass
        return self

    def __exit__(self, *exc):
        import os
        import signal

        for sig, h in self.saved.items():
            signal.signal(sig, h)
        for sig in self.pending:  # delivered again, now to the restored handler
            os.kill(os.getpid(), sig)
        return False


def _one_line(e) -> str:
    text = " ".join(str(e).split()) or type(e).__name__
    return text[:500]


def _final_row(model, x, t, sink, locked, layout=None):
    """Record the state at a stop event so the last sample is the end state (`layout`: the model's
    row_layout, when known)."""

    layout, ncol = layout if layout is not None else row_layout(model)
    D = model.make_data(locked)
    evaluate(t, x, model.arrays, D)
    row = np.zeros((1, ncol))
    write_row(model.arrays, D, t, x, row[0])
    ext = new_extrema(layout, ncol)
    track_extrema(ext, row[0], t)
    sink.fold_extrema(ext, layout, model)
    if sink.nrows and sink.last_time >= t:
        return
    sink.append(row, layout, model)


def _fire(model, i, t, x, locked, active, sink):
    """Apply event i's actions at (t, x); returns (model, x, locked, active, stop)."""

    ev = model.events[i]
    if not ev.repeat:
        active = active.copy()
        active[i] = 0
    sink.event(t, ev.name, ev.detail or ev.condition)
    return apply_actions(model, ev, t, x, locked, active, sink)
