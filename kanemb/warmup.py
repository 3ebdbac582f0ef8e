"""Compile every kernel a run reaches into numba's on-disk cache, ahead of the first run.

A cold numba cache costs the first `kanemb run` minutes of compilation (about four on two cores). An
editable install (`pip install -e .`) runs this warm-up from the in-tree build backend
(`_build_backend/kanemb_build.py`), so that time is spent once, at install time, and the first run
loads the compiled kernels from the cache. `python -m kanemb.warmup` does the same by hand (after a
plain `pip install .`, or to fill the cache a `NUMBA_CACHE_DIR` points at).

What is run is derived, not listed: every starting model of `kanemb new` (drop, reefed, cluster)
with every solver method of the solver table (`kanemb.description.system.SOLVER_TABLE`), written to
an HDF5 file as `kanemb run` does, plus `Model.xdot`, and, in a source checkout, every model file
under `models/` with the default method (their events: a canopy released as a free body). The default method runs each model to its end
(its stop event); the other compiled methods run a short simulated time; the scipy methods share
their kernels, so one of them is run. A kernel whose signature is already cached is loaded, not
compiled again, so a second warm-up takes seconds. A run that fails does not stop the others.
With two or more cores the default method's run of the first starter (the integrator that inlines
the whole right-hand side, the largest compile) is compiled in a second process while this one
compiles the others (`Model.xdot`, the other methods), then loaded here from the cache: on two
cores the warm-up takes about two thirds of its time in one process.
Entry points of the analyses only (`Model.mass_matrix` for `kanemb linearize`, the Python-load path
of `python_force` models) are left to their first use: they would add about 25 s to every install.

>>> "dopri5" in solver_methods()
True
"""

from __future__ import annotations

import argparse
import glob
import importlib
import os
import subprocess
import sys
import tempfile
import time

#: Simulated time of each warm-up run [s]: long enough to pass the drop models' first events.
T_END = 2.0


def solver_methods() -> tuple[str, ...]:
    """The integrators a model file may choose (`solver.method`), from the solver table."""
    from kanemb.description.system import SOLVER_TABLE

    for p in SOLVER_TABLE.params:
        if p.name == "method":
            return tuple(p.check)
    raise LookupError("solver table has no 'method' parameter")


def starter_kinds() -> tuple[str, ...]:
    """The model kinds of `kanemb new` (each a runnable model file)."""
    from kanemb.modelfile.starter import DEFAULTS

    return tuple(DEFAULTS)


def shipped_models() -> list[str]:
    """The model files of the source checkout (`models/*/*.yaml` beside `pyproject.toml`; none in an
    installed wheel): their events reach entry points that the starters do not (a `release`)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if not os.path.isfile(os.path.join(root, "pyproject.toml")):
        return []
    return sorted(glob.glob(os.path.join(root, "models", "*", "*.yaml")))


def kernel_signatures() -> set[tuple[str, str]]:
    """(module.qualname, argument types) of every kanemb kernel compiled or loaded in this process."""
    from numba.core.registry import CPUDispatcher

    found = set()
    for modname, mod in list(sys.modules.items()):
        if not modname.startswith("kanemb") or mod is None:
            continue
        for obj in list(vars(mod).values()):
            if isinstance(obj, CPUDispatcher):
                name = f"{obj.py_func.__module__}.{obj.py_func.__qualname__}"
                for sig in obj.signatures:
                    found.add((name, str(sig)))
    return found


def import_kernel_modules() -> None:
    """Import every kanemb module that defines kernels: each stamps its cache directory with the
    kernel sources' digest (dropping stale files) as it is imported, so a second process started
    afterwards finds the stamps current and never drops what this one has cached since."""
    from kanemb.kernels import jit  # (as a module: this file defines no kernels, see jit._MARKERS)

    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    for path in jit.kernel_source_files():
        name = os.path.relpath(path, package)[: -len(".py")].replace(os.sep, ".")
        importlib.import_module(name.removesuffix(".__init__"))


def _plan(d: str, t_end: float) -> list:
    """[(label, what it compiles, callable, args)] of the warm-up, in order (see the module
    docstring); the starter model files are written under d. What a step compiles: "xdot", the
    integrator kernel's name of a compiled method (`kanemb.simulate.integrators.segment_kernel`), or
    "scipy"."""
    import numpy as np

    import kanemb
    from kanemb.description.errors import ModelError
    from kanemb.description.system import SOLVER_TABLE
    from kanemb.modelfile.starter import new
    from kanemb.simulate.integrators import METHOD_CODES, segment_kernel

    methods = solver_methods()
    default = SOLVER_TABLE.get("method").default
    compiled = [m for m in methods if not m.startswith("scipy-")]
    scipy_methods = [m for m in methods if m.startswith("scipy-")]

    def run(model, out, t, method):
        model.simulate(t_end=t, output=out, method=method).close()

    def compiles(method):
        if method not in METHOD_CODES:
            return "scipy"
        return segment_kernel(METHOD_CODES[method]).py_func.__qualname__

    steps = []
    for kind in starter_kinds():
        model = kanemb.load_model(new(kind, os.path.join(d, kind))[0])
        steps.append((f"{kind}: xdot", "xdot", model.xdot, (0.0, np.array(model.x0, dtype=float))))
        for method in compiled + scipy_methods[:1]:
            out = os.path.join(d, f"{kind}-{method}.h5")
            # the default method runs the whole model (its stop events, the last sample)
            t = None if method == default else t_end
            steps.append((f"{kind}: {method}", compiles(method), run, (model, out, t, method)))
    for i, path in enumerate(shipped_models()):
        try:
            model = kanemb.load_model(path)
        except ModelError:  # a sub-model (a canopy and riser to include) does not run alone
            continue
        label = os.path.relpath(path, os.path.dirname(os.path.dirname(os.path.dirname(path))))
        out = os.path.join(d, f"shipped-{i}.h5")
        steps.append((f"{label}: {default}", compiles(default), run, (model, out, None, default)))
    return steps


def _ahead(steps):
    """(label, what it compiles) of the step a second process runs ahead: the first starter's run
    with the default method, whose integrator inlines the whole right-hand side; or None."""
    from kanemb.description.system import SOLVER_TABLE

    first = f"{starter_kinds()[0]}: {SOLVER_TABLE.get('method').default}"
    return next(((label, what) for label, what, _fn, _args in steps if label == first), None)


def warm_up(t_end: float = T_END, log=None, jobs: int | None = None, only: str | None = None) -> dict:
    """Run the warm-up (see the module docstring); returns {run label: wall seconds}.
    log(text): called with one line per run (None: quiet). jobs: processes (None: 2 when the machine
    has two cores or more, else 1). only: run just the step of this label (the second process)."""
    if jobs is None:
        jobs = 2 if (os.cpu_count() or 1) >= 2 else 1
    times = {}
    failed = []

    def step(label, fn, args, note=""):
        t0 = time.perf_counter()
        try:
            fn(*args)
        except Exception as e:  # noqa: BLE001 - one failed run must not keep the others from warming up
            failed.append(f"{label}: {type(e).__name__}: {e}")
            if log is not None:
                log(f"{label:28s} failed: {type(e).__name__}: {e}")
            return
        times[label] = time.perf_counter() - t0
        if log is not None:
            log(f"{label:28s} {times[label]:6.1f} s{note}")

    with tempfile.TemporaryDirectory(prefix="kanemb-warmup-") as d:
        steps = _plan(d, t_end)
        if only is not None:
            steps = [s for s in steps if s[0] == only]
            if not steps:
                raise LookupError(f"no warm-up step {only!r}")
        ahead = _ahead(steps) if jobs > 1 and only is None else None
        second = None
        if ahead is not None:
            import_kernel_modules()  # before the second process starts (see import_kernel_modules)
            cmd = [
                sys.executable,
                "-m",
                "kanemb.warmup",
                "--quiet",
                "--only",
                ahead[0],
                "--t-end",
                repr(t_end),
            ]
            try:
                second = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            except OSError:  # no second process: this one compiles everything
                ahead = None
        if ahead is None:
            for label, _what, fn, args in steps:
                step(label, fn, args)
        else:
            # first what compiles other kernels than the second process's step; then, once that
            # process has cached its integrator, the steps that load it (its own step loads it here)
            try:
                for label, what, fn, args in steps:
                    if what != ahead[1]:
                        step(label, fn, args)
            finally:  # an interrupt here must not leave the second process compiling on its own
                if sys.exc_info()[0] is not None:
                    second.kill()
                second.wait()
            for label, what, fn, args in steps:
                if what == ahead[1]:
                    step(label, fn, args, " (compiled in a second process)" if label == ahead[0] else "")
    if failed:
        raise RuntimeError("; ".join(failed))
    return times


def main(argv=None) -> int:
    """`python -m kanemb.warmup [--quiet] [--jobs N]`: fill numba's cache; exit 0, or 1 with the reason."""
    ap = argparse.ArgumentParser(prog="python -m kanemb.warmup", description="Fill numba's cache.")
    ap.add_argument("--quiet", action="store_true", help="no line per run")
    ap.add_argument("--jobs", type=int, default=None, help="processes (default: 2 on two cores or more)")
    ap.add_argument("--only", default=None, help="run only the step of this label")
    ap.add_argument("--t-end", type=float, default=T_END, help="simulated time of the short runs [s]")
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    log = None if args.quiet else (lambda s: print(f"kanemb warm-up: {s}", file=sys.stderr, flush=True))
    t0 = time.perf_counter()
    try:
        warm_up(t_end=args.t_end, log=log, jobs=args.jobs, only=args.only)
    except Exception as e:  # noqa: BLE001 - a warm-up failure only means the first run compiles
        print(
            f"kanemb warm-up failed ({type(e).__name__}: {e}); the first run compiles instead",
            file=sys.stderr,
        )
        return 1
    if log is not None:
        log(f"done in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
