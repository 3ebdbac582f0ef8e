"""Compile every kernel a run reaches into numba's on-disk cache, ahead of the first run.

A cold numba cache costs the first `kanemb run` about a minute of compilation on two cores. An
editable install (`pip install -e .`) runs this warm-up from the in-tree build backend
(`_build_backend/kanemb_build.py`), so that minute is spent once, at install time, and the first run
loads the compiled kernels from the cache. `python -m kanemb.warmup` does the same by hand (after a
plain `pip install .`, or to fill the cache a `NUMBA_CACHE_DIR` points at).

What is run is derived, not listed: every starting model of `kanemb new` (drop, reefed, cluster)
with every solver method of the solver table (`kanemb.description.system.SOLVER_TABLE`), written to
an HDF5 file as `kanemb run` does, plus `Model.xdot`, and, in a source checkout, every model file
under `models/` with the default method (their events: a canopy released as a free body). The default method runs each model to its end
(its stop event); the other compiled methods run a short simulated time; the scipy methods share
their kernels, so one of them is run. A kernel whose signature is already cached is loaded, not
compiled again, so a second warm-up takes seconds. A run that fails does not stop the others.
Entry points of the analyses only (`Model.mass_matrix` for `kanemb linearize`, the Python-load path
of `python_force` models) are left to their first use: they would add about 25 s to every install.

>>> "dopri5" in solver_methods()
True
"""

from __future__ import annotations

import glob
import os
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


def warm_up(t_end: float = T_END, log=None) -> dict:
    """Run the warm-up (see the module docstring); returns {run label: wall seconds}.
    log(text): called with one line per run (None: quiet)."""
    import numpy as np

    import kanemb
    from kanemb.description.errors import ModelError
    from kanemb.description.system import SOLVER_TABLE
    from kanemb.modelfile.starter import new

    methods = solver_methods()
    default = SOLVER_TABLE.get("method").default
    compiled = [m for m in methods if not m.startswith("scipy-")]
    scipy_methods = [m for m in methods if m.startswith("scipy-")]
    times = {}
    failed = []

    def step(label, fn, *args):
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
            log(f"{label:28s} {times[label]:6.1f} s")

    def run(model, out, t, method):
        model.simulate(t_end=t, output=out, method=method).close()

    with tempfile.TemporaryDirectory(prefix="kanemb-warmup-") as d:
        for kind in starter_kinds():
            model = kanemb.load_model(new(kind, os.path.join(d, kind))[0])
            x = np.array(model.x0, dtype=float)
            step(f"{kind}: xdot", model.xdot, 0.0, x)
            for method in compiled + scipy_methods[:1]:
                out = os.path.join(d, f"{kind}-{method}.h5")
                # the default method runs the whole model (its stop events, the last sample)
                t = None if method == default else t_end
                step(f"{kind}: {method}", run, model, out, t, method)
        for i, path in enumerate(shipped_models()):
            try:
                model = kanemb.load_model(path)
            except ModelError:  # a sub-model (a canopy and riser to include) does not run alone
                continue
            label = os.path.relpath(path, os.path.dirname(os.path.dirname(os.path.dirname(path))))
            step(f"{label}: {default}", run, model, os.path.join(d, f"shipped-{i}.h5"), None, default)
    if failed:
        raise RuntimeError("; ".join(failed))
    return times


def main(argv=None) -> int:
    """`python -m kanemb.warmup [--quiet]`: fill numba's cache; exit 0, or 1 with the reason."""
    argv = sys.argv[1:] if argv is None else argv
    quiet = "--quiet" in argv
    log = None if quiet else (lambda s: print(f"kanemb warm-up: {s}", file=sys.stderr, flush=True))
    t0 = time.perf_counter()
    try:
        warm_up(log=log)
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
