"""Running a study: one run (`run_one`, what a worker executes), and the sweep over all runs on a local
process pool or a Dask distributed cluster (`run_study`).

The model source is pluggable (`build_model`): a YAML model (`base:`, loaded with
kanemb.modelfile.loader.load_packed and the run's parameters as overrides) or a factory
``module:function`` called with the parameter dict.

A run records in memory only the series its outputs read (``channels=`` of
kanemb.simulate.run.simulate), unless the study keeps trajectories.

Workers: the local pool is a ``concurrent.futures.ProcessPoolExecutor`` with the spawn start method
(safe with numba and threads); its processes live for the whole sweep, so each compiles or loads the
numba kernels once. The parent compiles them first (one short simulation), so that the on-disk cache
is warm before the workers start. With a scheduler address the runs are submitted to an existing
``dask.distributed`` cluster instead.

Failures: a run that raises (ModelError, SimulationError, anything else) is recorded as failed with
its reason; the sweep goes on. A worker process that dies (killed, segfault) breaks the local pool:
the runs that were in flight are restarted one at a time on a fresh pool, which tells which run kills
its worker; such a run is tried once more and then recorded as failed.
"""

from __future__ import annotations

import collections
import importlib
import json
import math
import os
import socket
import sys
import time
import traceback

from kanemb.description.errors import ModelError, SimulationError
from kanemb.modelfile.loader import load_packed
from kanemb.study.spec import Study, StudyError
from kanemb.study.store import StudyStore

_STUDIES: dict[str, Study] = {}
_FACTORIES: dict[str, object] = {}


# ---------------------------------------------------------------------------------------- one run
def resolve_factory(spec: str):
    """Import 'package.module:function' and return the function (cached per process)."""
    fn = _FACTORIES.get(spec)
    if fn is None:
        mod, _, name = spec.partition(":")
        try:
            m = importlib.import_module(mod)
        except ImportError as exc:
            raise StudyError(f"factory '{spec}': cannot import module '{mod}': {exc}") from None
        fn = getattr(m, name, None)
        if not callable(fn):
            raise StudyError(f"factory '{spec}': module '{mod}' has no function '{name}'")
        _FACTORIES[spec] = fn
    return fn


def build_model(study: Study, inputs: dict):
    """The compiled Model of one run: the study's fixed overrides, then the run's parameter values.

    A YAML model is loaded without its resolved-model text (``Model.source_text`` is empty): the
    runs of a study keep their Results in memory and never write it."""
    params = dict(study.overrides)
    params.update(inputs)
    kind, src = study.source
    if kind == "factory":
        model = resolve_factory(src)(params)
    else:
        # no resolved-model YAML per run: a run's Results stay in memory, no file stores model_text;
        # the loader's check packs the model once, and the Model is made of that packing
        from kanemb.model.compile import model_of  # the kernels load with the first run, not the import

        model = model_of(load_packed(src, overrides=params, resolved_text=False))
    if not hasattr(model, "simulate"):
        raise StudyError(f"model source {src!r} returned {type(model).__name__}, not a kanemb Model")
    return model


def _study_of(task) -> Study:
    key = task["study"]
    s = _STUDIES.get(key)
    if s is None:
        s = Study.from_dict(json.loads(key))
        _STUDIES.clear()
        _STUDIES[key] = s
    return s


def make_task(study: Study, i: int, trajectories: bool = False, attempt: int = 1) -> dict:
    return {
        "study": study.to_json(),
        "index": i,
        "inputs": study.inputs(i),
        "trajectories": bool(trajectories),
        "attempt": attempt,
    }


def _reason(exc: BaseException) -> str:
    msg = f"{type(exc).__name__}: {exc}"
    if not isinstance(exc, (ModelError, SimulationError)):
        tb = traceback.extract_tb(exc.__traceback__)
        if tb:
            fr = tb[-1]
            msg += f" (at {os.path.basename(fr.filename)}:{fr.lineno} in {fr.name})"
    return msg


def run_one(task: dict, strict_outputs: bool = False) -> dict:
    """Execute one run; never raises for a failing run (the record says why).

    Returns {index, status 'ok'|'failed', error, inputs, outputs {column: value}, units, wall_time,
    finished_at, worker, sim_status, t_final, attempts, trajectory (optional {path: (array, units)})}.
    strict_outputs=True re-raises errors in computing the outputs (a study error, e.g. a misspelt
    channel), which the parent uses to stop a sweep before it starts.
    """
    study = _study_of(task)
    i = int(task["index"])
    t0 = time.perf_counter()
    rec = {
        "index": i,
        "status": "failed",
        "error": "",
        "inputs": task["inputs"],
        "attempts": task.get("attempt", 1),
        "outputs": {c: math.nan for c in study.columns},
        "units": {},
        "sim_status": "",
        "t_final": math.nan,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
    res = None
    # only the series the outputs read, unless the study keeps the whole trajectories
    reads = None if task.get("trajectories") else [c for o in study.outputs for c in o.reads]
    try:
        model = build_model(study, task["inputs"])
        try:
            res = model.simulate(t_end=study.t_end, channels=reads, **study.solver)
        except SimulationError as exc:
            part = getattr(exc, "result", None)
            if part is not None and len(part.time):
                rec["t_final"] = float(part.time[-1])
                rec["sim_status"] = str(part.status)
            raise
    except Exception as exc:  # noqa: BLE001 - every failure of a run is recorded, the study goes on
        if isinstance(exc, StudyError) and strict_outputs:
            raise
        rec["error"] = _reason(exc)
    else:
        rec["sim_status"] = str(res.status)
        rec["t_final"] = float(res.time[-1]) if len(res.time) else math.nan
        try:
            try:
                _evaluate_outputs(study, res, rec)
            except LookupError:
                if reads is None:
                    raise
                # a channel the outputs name is not in this run's Results: run it again recording
                # everything, so the error lists what is there (or the outputs find what they read)
                res = build_model(study, task["inputs"]).simulate(t_end=study.t_end, **study.solver)
                _evaluate_outputs(study, res, rec)
            rec["status"] = "ok"
        except Exception as exc:  # noqa: BLE001
            if strict_outputs:
                raise StudyError(f"computing the outputs: {exc}") from exc
            rec["error"] = "output: " + _reason(exc)
            rec["outputs"] = {c: math.nan for c in study.columns}
        if task.get("trajectories") and rec["status"] == "ok":
            rec["trajectory"] = {p: res.channel(p) for p in res.channels()}
    rec["wall_time"] = time.perf_counter() - t0
    rec["finished_at"] = time.time()
    return rec


class _Channels:
    """A run's Results whose `channel` computes each spec once (an output and its units read the
    same channels, e.g. a norm over every sample); the values are read, never changed."""

    def __init__(self, res):
        self._res = res
        self._got: dict = {}

    def channel(self, spec):
        got = self._got.get(spec)
        if got is None:
            got = self._got[spec] = self._res.channel(spec)
        return got

    def __getattr__(self, name):
        return getattr(self._res, name)


def _evaluate_outputs(study: Study, res, rec: dict) -> None:
    res = _Channels(res)
    for o in study.outputs:
        rec["outputs"].update(o.evaluate(res))
        for c in o.columns:
            rec["units"][c] = o.units(res)


def warm_up(study: Study, candidates) -> str:
    """Compile the numba kernels in this process with a short run of the first buildable candidate and
    check that every output can be computed (raises StudyError for a misspelt channel or event).

    Returns a note (what was used, or why nothing could be warmed)."""
    notes = []
    for i in list(candidates)[:5]:
        try:
            model = build_model(study, study.inputs(i))
        except StudyError:
            raise
        except Exception as exc:  # noqa: BLE001 - a run whose model is invalid: try the next one
            notes.append(f"run {i}: {_reason(exc)}")
            continue
        t_short = min(0.05, float(study.t_end) if study.t_end is not None else 0.05)
        try:
            res = model.simulate(t_end=t_short, **study.solver)
        except Exception as exc:  # noqa: BLE001
            notes.append(f"run {i}: {_reason(exc)}")
            continue
        for o in study.outputs:
            try:
                if o.kind not in ("event_time",):
                    res.channel(o.channel if o.kind != "landing" else f"bodies/{o.target}/position")
                if o.kind == "at":
                    res.channel(o.when)
                o.evaluate(res)
            except LookupError as exc:
                raise StudyError(f"outputs.{o.name}: {exc}") from None
        return f"warmed with run {i}"
    return "not warmed: " + "; ".join(notes)


# ------------------------------------------------------------------------------------------ progress
class Progress:
    """Runs done / failed / running and an ETA, as one line on a stream (rewritten on a terminal)."""

    def __init__(self, total: int, skipped: int = 0, stream=None, interval: float = 2.0):
        self.total = total
        self.skipped = skipped
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval = interval if not self.tty else 0.2
        self.t0 = time.perf_counter()
        self.last = 0.0
        self.done = 0
        self.failed = 0

    def line(self, running: int = 0) -> str:
        el = time.perf_counter() - self.t0
        todo = self.total - self.skipped
        rate = self.done / el if el > 0 else 0.0
        eta = (todo - self.done) / rate if rate > 0 else math.nan
        eta_s = "--:--" if not math.isfinite(eta) else time.strftime("%H:%M:%S", time.gmtime(eta))
        return (
            f"[sweep] {self.skipped + self.done}/{self.total} runs done ({self.failed} failed, {running} running"
            f"{f', {self.skipped} from before' if self.skipped else ''}), {rate:.2f} runs/s, ETA {eta_s}"
        )

    def update(self, rec=None, running: int = 0, force: bool = False):
        if rec is not None:
            self.done += 1
            self.failed += rec["status"] == "failed"
        now = time.perf_counter()
        if force or now - self.last >= self.interval:
            self.last = now
            if self.tty:
                self.stream.write("\r" + self.line(running) + "\x1b[K")
            else:
                self.stream.write(self.line(running) + "\n")
            self.stream.flush()

    def finish(self):
        self.update(force=True)
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


# ---------------------------------------------------------------------------------------- the sweep
def run_study(
    study,
    output,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    trajectories: bool | None = None,
    max_runs: int | None = None,
    restart: bool = False,
    retry_failed: bool = False,
    progress=None,
    warm: bool = True,
) -> dict:
    """Run every unfinished run of `study` (a Study or a study-file path) and record it in `output`.

    workers: local pool size (default: the CPU count); scheduler: a dask.distributed scheduler address
    (or pass a dask `client`); trajectories: store full time histories (default: the study's
    `trajectories` flag); max_runs: compute at most this many new runs, then return (the file stays
    resumable); restart: discard an existing file; retry_failed: run failed runs again; progress: a
    Progress, True (print to stderr), or None/False (quiet).

    Returns a summary dict: total, done, failed, computed, skipped, wall_time, runs_per_s, note.
    """
    if not isinstance(study, Study):
        study = Study.load(study)
    traj = study.trajectories if trajectories is None else bool(trajectories)
    t0 = time.perf_counter()
    store = StudyStore(output, study, restart=restart)
    try:
        finished = store.done(traj)
        if retry_failed:
            finished = {i for i in finished if store.status(i) == "ok"}
        pending = [i for i in range(study.n_runs) if i not in finished]
        skipped = study.n_runs - len(pending)
        if max_runs is not None:
            pending = pending[: max(0, int(max_runs))]
        if progress is True:
            progress = Progress(study.n_runs, skipped)
        elif progress is not None and progress is not False and not isinstance(progress, Progress):
            progress = Progress(study.n_runs, skipped, stream=progress)
        elif not progress:
            progress = None
        elif progress is not None:
            progress.skipped = skipped
        note = warm_up(study, pending) if (pending and warm) else ""
        counts = {"computed": 0, "failed": 0}

        def record(rec, running):
            rec.pop("_task", None)
            store.write(rec)
            counts["computed"] += 1
            counts["failed"] += rec["status"] == "failed"
            if progress is not None:
                progress.update(rec, running)

        if pending:
            if scheduler is not None or client is not None:
                _sweep_dask(study, pending, traj, record, scheduler, client)
            else:
                n = workers if workers is not None else (os.cpu_count() or 1)
                _sweep_local(study, pending, traj, record, max(1, int(n)))
        if progress is not None:
            progress.finish()
        st = store.statuses()
        summary = {
            "total": study.n_runs,
            "done": sum(s != "pending" for s in st),
            "failed": st.count("failed"),
            "computed": counts["computed"],
            "skipped": skipped,
            "recovered": store.recovered,
            "note": note,
        }
    finally:
        store.close()
    summary["wall_time"] = time.perf_counter() - t0
    summary["runs_per_s"] = summary["computed"] / summary["wall_time"] if summary["wall_time"] > 0 else 0.0
    return summary


def _worker_init(parent_pid: int | None = None):
    """Pool worker start: die with the parent, then import the simulation stack now (numba kernels
    load from the warm cache)."""
    if parent_pid is not None:
        die_with_parent(parent_pid)
    import kanemb.simulate.run  # noqa: F401  (deliberate: warm the numba stack in the worker at start)


def die_with_parent(parent_pid: int, poll: float = 0.5) -> None:
    """Make this process exit when ``parent_pid`` dies, even by ``kill -9``.

    Two mechanisms: Linux's parent-death signal (``prctl(PR_SET_PDEATHSIG, SIGKILL)``, immediate),
    and a daemon thread that polls ``os.getppid()`` every ``poll`` seconds and exits when the process
    was re-parented (any POSIX system). The simulation returns to Python at least every
    ``kanemb.simulate.run.SLICE_SECONDS``, so the thread gets to run.
    """
    import signal
    import sys
    import threading

    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)

    def watch():
        while True:
            time.sleep(poll)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="kanemb-parent-watchdog", daemon=True).start()


def _died(task, how: str) -> dict:
    return {
        "index": task["index"],
        "status": "failed",
        "inputs": task["inputs"],
        "attempts": task["attempt"],
        "error": f"WorkerDied: the worker process died while computing this run ({how}); tried {task['attempt']} times",
        "outputs": {},
        "finished_at": time.time(),
        "wall_time": math.nan,
    }


def _sweep_local(study, pending, traj, record, nworkers):
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    ctx = multiprocessing.get_context("spawn")
    queue = collections.deque(make_task(study, i, traj) for i in pending)
    suspects = collections.deque()  # in flight when a worker died: rerun one at a time
    pool = None
    deaths = 0  # runs recorded as WorkerDied since a worker last returned a result
    try:
        while queue or suspects:
            if pool is None:
                pool = ProcessPoolExecutor(
                    max_workers=nworkers, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(),)
                )
            inflight = {}
            broken = False
            while (queue or suspects or inflight) and not broken:
                try:
                    if suspects:  # isolation: one suspect alone on the pool
                        if not inflight:
                            task = suspects[0]
                            inflight[pool.submit(run_one, task)] = task
                            suspects.popleft()
                    else:
                        while queue and len(inflight) < nworkers:
                            task = queue[0]
                            inflight[pool.submit(run_one, task)] = task
                            queue.popleft()
                except BrokenProcessPool:
                    # a worker died between two submissions: the task stays queued; the runs in
                    # flight are the suspects
                    broken = True
                    break
                done, _ = wait(list(inflight), return_when=FIRST_COMPLETED)
                for fut in done:
                    task = inflight.pop(fut)
                    try:
                        rec = fut.result()
                    except BrokenProcessPool:
                        broken = True
                        inflight[fut] = task
                        continue
                    except Exception as exc:  # noqa: BLE001 - e.g. a result that cannot be pickled
                        rec = {
                            "index": task["index"],
                            "status": "failed",
                            "inputs": task["inputs"],
                            "attempts": task["attempt"],
                            "error": _reason(exc),
                            "outputs": {},
                            "finished_at": time.time(),
                            "wall_time": math.nan,
                        }
                    deaths = 0
                    record(rec, len(inflight))
            if broken:
                lost = list(inflight.values())
                if len(lost) == 1:  # it ran alone: it is the one that kills its worker
                    task = lost[0]
                    if task["attempt"] >= 2:
                        record(_died(task, "killed or crashed"), 0)
                        deaths += 1
                        if deaths >= 3:
                            raise StudyError(
                                "worker processes keep dying (3 runs in a row killed their worker and none finished): "
                                "see the workers' messages above; the study file is kept, rerun to resume, "
                                "with --retry-failed to try those runs again"
                            )
                    else:
                        suspects.appendleft(dict(task, attempt=task["attempt"] + 1))
                else:
                    suspects.extend(lost)
                pool.shutdown(wait=False, cancel_futures=True)
                pool = None
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


def _sweep_dask(study, pending, traj, record, scheduler, client):
    from distributed import Client, as_completed
    from distributed.scheduler import KilledWorker

    own = client is None
    if own:
        client = Client(scheduler)
    try:
        nthreads = sum(client.nthreads().values()) or 1
        window = max(4, 2 * nthreads)
        queue = collections.deque(make_task(study, i, traj) for i in pending)
        tag = study.fingerprint()
        futures = {}
        ac = as_completed()

        def submit(task):
            fut = client.submit(
                run_one,
                task,
                key=f"kanemb-run-{tag}-{task['index']}-{task['attempt']}-{time.time_ns()}",
                pure=False,
                retries=0,
            )
            futures[fut.key] = task
            ac.add(fut)

        while queue and len(futures) < window:
            submit(queue.popleft())
        for fut in ac:
            task = futures.pop(fut.key)
            try:
                rec = fut.result()
            except KilledWorker:
                if task["attempt"] < 2:
                    submit(dict(task, attempt=task["attempt"] + 1))
                    continue
                rec = _died(task, "dask KilledWorker")
            except Exception as exc:  # noqa: BLE001
                rec = {
                    "index": task["index"],
                    "status": "failed",
                    "inputs": task["inputs"],
                    "attempts": task["attempt"],
                    "error": _reason(exc),
                    "outputs": {},
                    "finished_at": time.time(),
                    "wall_time": math.nan,
                }
            fut.release()
            record(rec, len(futures))
            while queue and len(futures) < window:
                submit(queue.popleft())
    finally:
        if own:
            client.close()
