"""Studies of the real system: the 12-DoF PRPS drop of examples/prps_dispersion.yaml, 1,000 runs.

    python benchmarks/prps_study.py                        # breakdown of one run + 1000-run sweeps
    python benchmarks/prps_study.py --runs 100 --no-sweep  # quicker
    python benchmarks/run_all.py --only prps_study         # the same, as a section of run_all

Two parts:

* ``breakdown()``: where the time and the right-hand-side evaluations of one drop go (run 0 of the
  study, each solver method): per phase (deployment to line stretch, filling to full open, steady
  descent to separation, after separation) the accepted and rejected steps, evaluations and step
  sizes; the eigenvalues of the linearised system in steady descent and the step size at which
  dopri5 becomes unstable along the fastest one; the per-run pieces outside the integrator (YAML load
  + overrides + compile, the recorded samples, output reduction, the task/record pickling of the
  worker pool), and (``per_run_cpu``) the CPU time of a worker's run inside and outside the compiled
  integrator calls.
* ``sweep()``: the example with ``runs: 1000`` (same model, dispersions, outputs and solver settings),
  on the local pool of 2 workers, for each method; wall time of the whole sweep including the pool
  start, and the outputs' largest difference from the dopri5 sweep (the accuracy of the other method).

Timing rule as in run_all.py: minima over repeats for the one-run figures, the load average recorded.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pickle
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
EXAMPLE = os.path.join(ROOT, "examples", "prps_dispersion.yaml")


def _study(runs=None, method=None):
    import yaml

    from kanemb.study.spec import Study

    with open(EXAMPLE) as fh:
        d = yaml.safe_load(fh)
    if runs is not None:
        d["runs"] = int(runs)
    if method is not None:
        d["solver"] = dict(d.get("solver") or {}, method=method)
    return Study.from_dict(d, EXAMPLE)


def _tmin(fn, k):
    best, val = math.inf, None
    for _ in range(k):
        t0 = time.perf_counter()
        val = fn()
        best = min(best, time.perf_counter() - t0)
    return best, val


def _step_history(model, solver):
    """(t0, t1, accepted, rejected, evaluations) of every call, one accepted step per call."""
    from kanemb.simulate import integrators as I

    rows = []
    orig_ss, orig = I.solver_settings, (I.integrate_segment, I.integrate_segment_rosw)

    def ss(**kw):
        kw["max_steps"] = 1
        return orig_ss(**kw)

    def wrap(fn):
        def seg(M, D, S, x, t, *rest):
            st = rest[-1]
            out = fn(M, D, S, x, t, *rest)
            rows.append((t, out[1], int(st[0]), int(st[1]), int(st[2])))
            return out

        return seg

    I.solver_settings = ss
    I.integrate_segment, I.integrate_segment_rosw = wrap(orig[0]), wrap(orig[1])
    try:
        r = model.simulate(**solver)
    finally:
        I.solver_settings = orig_ss
        I.integrate_segment, I.integrate_segment_rosw = orig
    return np.array(rows), r


def _dopri5_stable_h(lam):
    """Largest h with |R(h lam)| <= 1 for DOPRI5's stability polynomial, scanning along lam's ray."""
    c = [1.0, 1.0, 1 / 2, 1 / 6, 1 / 24, 1 / 120, 1 / 600]
    d = lam / abs(lam)
    s_prev = 0.0
    for s in np.linspace(1e-3, 8.0, 8000):
        if abs(np.polynomial.polynomial.polyval(s * d, c)) > 1.0:
            return s_prev / abs(lam)
        s_prev = s
    return math.inf


def steady_descent_state(res, t_s=50.0):
    """(model, t [s], x): the drop model with the parachute's line-stretch values of the run `res`
    (so that it holds the filled canopy of that run) and the recorded state of `res` at t_s."""
    import kanemb

    ev = {name: t for t, name, _ in res.events}
    k_ls = int(np.searchsorted(res.time, ev["line_stretch"]))
    v_ls = float(np.linalg.norm(res.body("payload").velocity[k_ls]))
    m = kanemb.load_model(
        os.path.join(ROOT, "models", "prps", "flat_circular_drop.yaml"),
        [f"forces.main.t_line_stretch={ev['line_stretch']!r}", f"forces.main.v_line_stretch={v_ls!r}"],
    )
    k = int(np.searchsorted(res.time, t_s))
    x = np.zeros(m.nq + m.nu)
    for jn in m.joint_names:
        j = res.joint(jn)
        if j.q is not None and j.q.size:
            x[m.q_slice(jn)] = j.q[k]
        if j.u is not None and j.u.size:
            x[m.u_slice(jn)] = j.u[k]
    return m, float(res.time[k]), x


def steady_descent_modes(res):
    """Eigenvalues of the linearised drop model in steady descent (t = 50 s), with the parachute's
    line-stretch values of that run, and dopri5's stability limit along the fastest stable mode."""
    from kanemb.simulate.jacobian import fd_jacobian

    m, t, x = steady_descent_state(res, 50.0)
    M, D = m.arrays, m.make_data()
    n = x.shape[0]
    f0 = np.array(m.xdot(t, x, D))
    J = np.zeros((n, n))
    fd_jacobian(M, D, t, x, f0, J, np.zeros(n), np.zeros(n))
    lam = np.linalg.eigvals(J)
    lam = lam[np.argsort(-np.abs(lam))]
    fast = lam[0]
    return {
        "t_s": t,
        "largest_eigenvalues": [[float(z.real), float(z.imag)] for z in lam[:8]],
        "fastest_rad_s": float(abs(fast)),
        "fastest_damping_ratio": float(-fast.real / abs(fast)),
        "dopri5_stability_limit_h_s": float(_dopri5_stable_h(fast)),
    }


def breakdown(methods=("dopri5", "ros34pw2"), reps=5):
    """Per-run figures of run 0 of the example study (see the module docstring)."""
    from kanemb.study import runner

    out = {}
    study = _study()
    inputs = study.inputs(0)
    t_build, model = _tmin(lambda: runner.build_model(study, inputs), reps)
    out["build_model_s"] = t_build
    for method in methods:
        solver = dict(study.solver, method=method)
        kw = dict(t_end=study.t_end, **solver)
        model.simulate(**kw)  # warm-up: compiles or loads the integrator
        t_sim, res = _tmin(lambda kw=kw: model.simulate(**kw), reps)
        coarse = runner.build_model(study, inputs)
        coarse.output["interval"] = 1e3  # the same run without the 0.02 s samples
        t_nos, _ = _tmin(lambda kw=kw, c=coarse: c.simulate(**kw), reps)
        t_out, _ = _tmin(lambda r=res: [o.evaluate(r) for o in study.outputs], reps)
        rows, r1 = _step_history(model, kw)
        evn = {name: t for t, name, _ in r1.events}
        phases = {}
        bounds = (
            ("deployment", 0.0, evn["line_stretch"]),
            ("filling", evn["line_stretch"], evn["full_open"]),
            ("steady_descent", evn["full_open"], evn["separation"]),
            ("after_separation", evn["separation"], math.inf),
        )
        h = rows[:, 1] - rows[:, 0]
        for name, lo, hi in bounds:
            k = (rows[:, 0] >= lo) & (rows[:, 0] < hi)
            acc = k & (rows[:, 2] > 0)
            phases[name] = {
                "t0_s": lo,
                "t1_s": min(hi, float(rows[-1, 1])),
                "accepted": int(rows[k, 2].sum()),
                "rejected": int(rows[k, 3].sum()),
                "evaluations": int(rows[k, 4].sum()),
                "h_median_s": float(np.median(h[acc])) if acc.any() else math.nan,
                "h_p95_s": float(np.percentile(h[acc], 95)) if acc.any() else math.nan,
            }
        out[method] = {
            "simulate_s": t_sim,
            "simulate_without_samples_s": t_nos,
            "samples_s": t_sim - t_nos,
            "samples": len(res.time),
            "output_reduction_s": t_out,
            "solver_stats": dict(res.solver_stats),
            "phases": phases,
        }
        if method == "dopri5":
            out["steady_descent_modes"] = steady_descent_modes(res)
    task = runner.make_task(study, 0)
    rec = runner.run_one(task)
    t_pk, _ = _tmin(lambda: pickle.loads(pickle.dumps(task)) and pickle.loads(pickle.dumps(rec)), reps)
    out["task_and_record_pickle_s"] = t_pk
    out["run_one_s"] = _tmin(lambda: runner.run_one(task), reps)[0]
    out["per_run_cpu"] = per_run_cpu(3 * reps)
    return out


def per_run_cpu(reps=15):
    """CPU-time minima (time.process_time, robust to other jobs' load) of one worker's run_one of
    run 0: the whole run, the compiled integrator calls inside it, and what is left (model build,
    Python between the calls, events, recording, outputs); and how many integrator calls a run makes."""
    from kanemb.simulate import integrators as I
    from kanemb.study import runner

    study = _study()
    task = runner.make_task(study, 0)
    acc = {"t": 0.0, "n": 0}
    orig = I.integrate_segment

    def seg(*a):
        c0 = time.process_time()
        r = orig(*a)
        acc["t"] += time.process_time() - c0
        acc["n"] += 1
        return r

    runner.run_one(task)
    best = {"run_one_cpu_s": math.inf, "integrator_cpu_s": math.inf, "outside_integrator_cpu_s": math.inf}
    I.integrate_segment = seg
    try:
        for _ in range(reps):
            acc.update(t=0.0, n=0)
            c0 = time.process_time()
            runner.run_one(task)
            dt = time.process_time() - c0
            best["run_one_cpu_s"] = min(best["run_one_cpu_s"], dt)
            best["integrator_cpu_s"] = min(best["integrator_cpu_s"], acc["t"])
            best["outside_integrator_cpu_s"] = min(best["outside_integrator_cpu_s"], dt - acc["t"])
    finally:
        I.integrate_segment = orig
    best["integrator_calls"] = acc["n"]
    return best


def _drop_outputs(study, res):
    return {o.name: o.evaluate(res) for o in study.outputs}


def tolerances(methods=("dopri5", "ros34pw2"), tols=(1e-4, 1e-5, 1e-6, 1e-7), reps=3):
    """Run 0 of the example at several tolerances per method: time, evaluations, and the largest
    relative difference of each output from dopri5 at rtol = atol = 1e-10 (landing: in metres)."""
    from kanemb.study import runner

    study = _study()
    model = runner.build_model(study, study.inputs(0))
    ref = _drop_outputs(study, model.simulate(t_end=study.t_end, method="dopri5", rtol=1e-10, atol=1e-10))
    out = []
    for method in methods:
        for tol in tols:
            kw = dict(t_end=study.t_end, method=method, rtol=tol, atol=tol)
            t, res = _tmin(lambda kw=kw: model.simulate(**kw), reps)
            got = _drop_outputs(study, res)
            err = {}
            for name, cols in got.items():
                for c, v in cols.items():
                    a = ref[name][c]
                    err[c] = abs(v - a) if name == "landing" else abs(v - a) / max(abs(a), 1e-12)
            out.append(
                {
                    "method": method,
                    "tol": tol,
                    "simulate_s": t,
                    "steps": res.solver_stats["steps"],
                    "rejected": res.solver_stats["rejected"],
                    "evaluations": res.solver_stats["evaluations"],
                    "error": err,
                }
            )
    return out


def sweep(runs=1000, workers=2, methods=("dopri5", "ros34pw2")):
    """The example with `runs` runs on `workers` local workers, per method: wall time and outputs."""
    from kanemb.study.runner import Progress, run_study
    from kanemb.study.store import read_study

    out = {"runs": runs, "workers": workers}
    cols = {}
    with tempfile.TemporaryDirectory(prefix="kanemb-prps-study-") as tmp:
        for method in methods:
            study = _study(runs, method)
            path = os.path.join(tmp, f"{method}.h5")
            load0 = os.getloadavg()
            t0 = time.time()
            s = run_study(
                study,
                path,
                workers=workers,
                restart=True,
                progress=Progress(study.n_runs, stream=open(os.devnull, "w")),
            )
            T = read_study(path)
            fin = sorted(t for t in T.runs["finished_at"] if t > 0)
            cols[method] = {c: np.asarray(T.outputs[c], dtype=float) for c in study.columns}
            out[method] = {
                "wall_s": s["wall_time"],
                "startup_s": fin[0] - t0 if fin else math.nan,
                "runs_per_s": runs / s["wall_time"],
                "per_run_in_worker_s": float(np.mean(T.runs["wall_time"][T.ok])) if T.ok.any() else math.nan,
                "failed": s["failed"],
                "loadavg_before": load0,
                "loadavg_after": os.getloadavg(),
            }
    ref = cols.get("dopri5")
    for method in methods:
        if method == "dopri5" or ref is None:
            continue
        diff = {}
        for c, v in cols[method].items():
            a = ref[c]
            ok = np.isfinite(a) & np.isfinite(v)
            scale = np.maximum(np.abs(a[ok]), 1e-12)
            diff[c] = {
                "max_abs": float(np.max(np.abs(v[ok] - a[ok]))) if ok.any() else math.nan,
                "max_rel": float(np.max(np.abs(v[ok] - a[ok]) / scale)) if ok.any() else math.nan,
            }
        out[method]["difference_from_dopri5"] = diff
    return out


def prps_study(runs=1000, workers=2, do_sweep=True, reps=5):
    """Both parts, as one section of benchmarks/run_all.py."""
    res = {"breakdown": breakdown(reps=reps), "tolerances": tolerances()}
    if do_sweep:
        res["sweep"] = sweep(runs, workers)
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-sweep", action="store_true")
    ap.add_argument("-o", "--output", default=None, help="write the figures as JSON here")
    a = ap.parse_args(argv)
    res = prps_study(a.runs, a.workers, not a.no_sweep)
    text = json.dumps(res, indent=2, default=float)
    if a.output:
        with open(a.output, "w") as fh:
            fh.write(text)
    print(text)


if __name__ == "__main__":
    main()
