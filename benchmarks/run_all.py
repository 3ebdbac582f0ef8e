"""Run every kanemb benchmark, write benchmarks/results.json and print a table.

    /work/venv/bin/python benchmarks/run_all.py            # everything (peers included)
    /work/venv/bin/python benchmarks/run_all.py --quick    # fewer repeats, 100-run study, no peers

Timing rule (the machine may be shared): every figure is the MINIMUM over many short repeats, and
the load average is recorded before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

from scaling import rhs_inlined_loop, rhs_loop  # noqa: E402  (the loops compiled like the integrators)

import models  # noqa: E402
from kanemb.kernels.rhs import rhs  # noqa: E402

TARGETS = {
    "prps_rhs_us": 5.0,
    "xdot_overhead_us": 3.0,
    "descent_s": 0.2,
    "first_run_s": 10.0,
    "cold_start_warm_cache_s": 2.0,
    "study_1000_s": 60.0,
}


def best_time(fn, n, reps):
    """Minimum over reps of (time of fn(n)) / n, in seconds."""
    fn(min(n, 10))
    b = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        fn(n)
        b = min(b, time.perf_counter() - t0)
    return b / n


def perturbed_state(m, seed=0):
    x = m.initial_state().copy()
    rng = np.random.default_rng(seed)
    x[m.nq :] += rng.normal(0.0, 0.1, m.nu)
    return x


def rhs_cost(system, reps, rounds=10):
    """us per RHS evaluation inside a compiled loop, called (`rhs`, njit_us) and inlined as the
    integrators evaluate it (`rhs_body`, inlined_us), and per call from Python: `model.xdot(t, x, D)`
    (the pointer-table entry, kanemb.kernels.entry), the same with `out=`, and numba's ordinary
    dispatch of `rhs(t, x, M, D, xdot)` with the model and data namedtuples (what model.xdot called
    before the table). Interleaved: `rounds` rounds of short repeats of each, minimum over all."""
    m = system.compile()
    M, D = m.arrays, m.make_data()
    x = perturbed_state(m)
    xd = np.zeros_like(x)
    out = np.zeros_like(x)
    fns = {
        "njit_us": (lambda n: rhs_loop(n, x, M, D, xd), 300, max(1, reps // rounds)),
        "inlined_us": (lambda n: rhs_inlined_loop(n, x, M, D, xd), 300, max(1, reps // rounds)),
        "python_xdot_us": (
            lambda n: [m.xdot(0.5, x, D) for _ in range(n)],
            200,
            max(2, reps // (10 * rounds)),
        ),
        "python_xdot_out_us": (
            lambda n: [m.xdot(0.5, x, D, out) for _ in range(n)],
            200,
            max(2, reps // (10 * rounds)),
        ),
        "python_rhs_dispatch_us": (
            lambda n: [rhs(0.5, x, M, D, out) for _ in range(n)],
            200,
            max(2, reps // (10 * rounds)),
        ),
    }
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(rounds):
        for key, (fn, n, r) in fns.items():
            best[key] = min(best[key], best_time(fn, n, r) * 1e6)
    res = {"nq": m.nq, "nu": m.nu, **best, "rounds": rounds}
    res["xdot_overhead_us"] = best["python_xdot_us"] - best["njit_us"]
    res["xdot_out_overhead_us"] = best["python_xdot_out_us"] - best["njit_us"]
    return res


def descent(reps):
    s = models.prps()
    s.set_solver(method="dopri5", rtol=1e-6, atol=1e-6, max_step=0.05)
    m = s.compile()
    m.simulate(t_end=2.0)  # warm-up (compilation, recorder)
    b, stats = float("inf"), None
    for _ in range(reps):
        t0 = time.perf_counter()
        r = m.simulate(t_end=150.0)
        b = min(b, time.perf_counter() - t0)
        stats = dict(r.solver_stats)
    # the same descent written to an HDF5 file while it runs, as `kanemb run` does
    bh = float("inf")
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(reps):
            t0 = time.perf_counter()
            m.simulate(t_end=150.0, output=os.path.join(tmp, f"descent{i}.h5"))
            bh = min(bh, time.perf_counter() - t0)
    return {
        "t_end_s": 150.0,
        "wall_s": b,
        "wall_with_hdf5_s": bh,
        "steps": stats["steps"],
        "evaluations": stats["evaluations"],
        "us_per_evaluation_all_in": b / stats["evaluations"] * 1e6,
        "status": r.status,
    }


def cold_start():
    """A new user's install and first run (benchmarks/coldstart.py): fresh clone and venv,
    `pip install -e .` (which warms numba's cache up), the first and later runs of the drop model."""
    from coldstart import first_run

    return first_run()


def study(runs, workers):
    from kanemb.study.bench import measure_throughput

    r = measure_throughput(runs=runs, workers=workers)
    steady = r["steady_runs_per_s"]
    r["projected_1000_s"] = r["startup_s"] + 999.0 / steady if steady and steady == steady else float("nan")
    return r


def rk4_step_cost(m, nsteps, reps, h=1e-3):
    """Microseconds per fixed RK4 step of kanemb's compiled integrator (no samples, no events)."""
    from kanemb.simulate import integrators as I

    M, D = m.arrays, m.make_data()
    x0 = perturbed_state(m)
    n = x0.shape[0]
    none = np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0)

    def run(k):
        x = x0.copy()
        st = np.zeros(5, dtype=np.int64)
        S = I.solver_settings(
            method=1, rtol=1e-6, atol=1e-6, hmax=h, hmin=1e-12, dt_sample=1.0, max_steps=10 * k
        )
        code = I.integrate_segment(
            M,
            D,
            S,
            x,
            0.0,
            k * h,
            h,
            np.inf,
            np.zeros((1, 1)),
            np.zeros((8, 0)),  # extrema of no columns: nothing recorded, as with no samples
            *none,
            np.zeros((I.work_rows(1, n), n)),
            st,
        )[0]
        if code != I.DONE or st[0] != k:
            raise RuntimeError(f"RK4 benchmark run ended with status {code} after {st[0]} of {k} steps")

    run(2)
    return best_time(run, nsteps, reps) * 1e6


def peers(reps, rk4_steps=2000):
    out = {}
    s = models.rigid12()
    out["kanemb"] = rhs_cost(s, reps)
    # kanemb RK4 step, measured like MuJoCo's mj_step(nstep=n) with integrator RK4: the compiled
    # integrator loop over n fixed steps of 1 ms (4 RHS evaluations, the update, quaternion
    # normalisation), no output samples
    out["kanemb"]["rk4_step_us"] = rk4_step_cost(s.compile(), rk4_steps, max(5, reps // 20))
    try:
        from mujoco_c import c_loop, clear_profiler_timer
        from peers import MJCF, mujoco_model

        mj, mm, dd = mujoco_model()
        nrep = max(5, reps // 20)

        def py_rows():
            step = best_time(lambda n: mj.mj_step(mm, dd, nstep=n), rk4_steps, nrep) * 1e6
            fwd = best_time(lambda n: [mj.mj_forward(mm, dd) for _ in range(n)], 500, nrep) * 1e6
            return step, fwd

        step_t, fwd_t = py_rows()  # as the bindings leave it after import: profiler timer installed
        timer_was_set = clear_profiler_timer(mj)
        step_py, fwd_py = py_rows()
        c = c_loop(mj, MJCF, n_forward=2000, n_steps=rk4_steps, reps=nrep, processes=5)
        out["mujoco"] = {
            "version": mj.__version__,
            "profiler_timer_installed_on_import": timer_was_set,
            "python_with_timer": {"rk4_step_us": step_t, "mj_forward_call_us": fwd_t},
            "python_without_timer": {"rk4_step_us": step_py, "mj_forward_call_us": fwd_py},
            "c_loop": c,
            # the fair rows: C loop, no timer, no Python call
            "rk4_step_us": c["step_us"],
            "mj_forward_us": c["forward_us"],
        }
    except Exception as exc:
        out["mujoco"] = {"error": f"{type(exc).__name__}: {exc}"}
    try:
        import pydy
        from peers import pydy_rhs

        f, x0, info = pydy_rhs("cython")
        xp = x0.copy()
        xp[12:] += 0.1
        cst = info.pop("constants")
        f(xp, 0.0, cst)
        us = best_time(lambda n: [f(xp, 0.0, cst) for _ in range(n)], 200, max(5, reps // 20)) * 1e6
        out["pydy"] = dict(info, version=pydy.__version__, python_call_us=us)
    except Exception as exc:
        out["pydy"] = {"error": f"{type(exc).__name__}: {exc}"}
    k = out["kanemb"]
    if "rk4_step_us" in out.get("mujoco", {}):
        out["ratio_kanemb_over_mujoco_rk4_step"] = k["rk4_step_us"] / out["mujoco"]["rk4_step_us"]
        out["ratio_kanemb_rhs_over_mj_forward"] = k["njit_us"] / out["mujoco"]["mj_forward_us"]
        out["ratio_kanemb_rhs_inlined_over_mj_forward"] = k["inlined_us"] / out["mujoco"]["mj_forward_us"]
    if "python_call_us" in out.get("pydy", {}):
        out["ratio_kanemb_xdot_over_pydy_call"] = k["python_xdot_us"] / out["pydy"]["python_call_us"]
        out["ratio_kanemb_njit_over_pydy_call"] = k["njit_us"] / out["pydy"]["python_call_us"]
    return out


def machine():
    cpu = "?"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    import kanemb

    return {
        "nproc": os.cpu_count(),
        "cpu": cpu,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "kanemb": getattr(kanemb, "__version__", "?"),
        "loadavg_start": os.getloadavg(),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer repeats, 100-run study, no peers")
    ap.add_argument(
        "--study-runs", type=int, default=None, help="runs of the dispersion study (default 1000; quick 100)"
    )
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-peers", action="store_true")
    ap.add_argument(
        "--only",
        default=None,
        help="comma list of sections: rhs,scaling,descent,cold,check,study,prps_study,run_overhead,peers",
    )
    ap.add_argument(
        "--rounds", type=int, default=2, help="interleaved rounds of the scaling section (minimum over them)"
    )
    ap.add_argument("-o", "--output", default=os.path.join(HERE, "results.json"))
    a = ap.parse_args(argv)
    reps = 60 if a.quick else 300
    only = (
        set(a.only.split(","))
        if a.only
        else {"rhs", "scaling", "descent", "cold", "check", "study", "prps_study", "run_overhead", "peers"}
    )
    if a.no_peers or (a.quick and not a.only):
        only.discard("peers")
    if a.quick and not a.only:
        only.discard("cold")  # a fresh venv and install: minutes, never quick
    res = {"machine": machine(), "targets": TARGETS}
    t_all = time.perf_counter()
    if "rhs" in only:
        res["prps_rhs"] = rhs_cost(models.prps(), reps)
        res["cluster3_rhs"] = rhs_cost(models.cluster3(), reps)
        from xdot_paths import xdot_paths

        res["xdot_paths"] = xdot_paths(rounds=3 if a.quick else 5)
    if "scaling" in only:
        from scaling import scaling

        res["scaling"] = scaling(max(10, reps // 10), rounds=a.rounds)
    if "descent" in only:
        res["descent"] = descent(3 if a.quick else 5)
    if "cold" in only:
        res["cold_start"] = cold_start()
    if "check" in only:
        from check_time import check_time

        res["check"] = check_time(5 if a.quick else 15)
    if "study" in only:
        runs = a.study_runs or (100 if a.quick else 1000)
        res["study"] = study(runs, a.workers)
    if "prps_study" in only:
        from prps_study import prps_study

        res["prps_study"] = prps_study(runs=a.study_runs or (100 if a.quick else 1000), workers=a.workers)
    if "run_overhead" in only:
        from run_overhead import run_overhead

        res["run_overhead"] = run_overhead(rounds=1 if a.quick else 3)
    if "peers" in only:
        res["peers"] = peers(reps)
    res["machine"]["loadavg_end"] = os.getloadavg()
    res["total_wall_s"] = time.perf_counter() - t_all
    if a.only and os.path.exists(a.output):
        # a partial run updates its sections and keeps the others (each section records its own figures)
        with open(a.output) as fh:
            merged = json.load(fh)
        merged.update({k: v for k, v in res.items() if k not in ("machine", "total_wall_s")})
        merged.setdefault("partial_runs", []).append({"sections": sorted(only), "machine": res["machine"]})
        res = merged
    with open(a.output, "w") as fh:
        json.dump(res, fh, indent=2, default=float)
    print_table(res)
    print(f"\nwritten {a.output}")


def xdot_rows(add, r):
    """The rows under a model.xdot figure: its overhead above the njit RHS, with out=, and numba's
    ordinary dispatch (older results lack them)."""
    if "xdot_overhead_us" not in r:
        return
    add("  overhead above the njit RHS", r["xdot_overhead_us"], "us", TARGETS["xdot_overhead_us"])
    add("  model.xdot(t, x, D, out) (no allocation)", r["python_xdot_out_us"], "us")
    add("  numba dispatch of rhs(t, x, M, D, xdot) from Python", r["python_rhs_dispatch_us"], "us")


def print_table(res):
    rows = []

    def add(name, value, unit, target=None):
        ratio = f"{value / target:5.2f}x target" if target and value == value else ""
        rows.append(f"{name:<52s} {value:12.3f} {unit:<6s} {ratio}")

    if "prps_rhs" in res:
        add("PRPS 12-DoF RHS, njit loop", res["prps_rhs"]["njit_us"], "us", TARGETS["prps_rhs_us"])
        add("PRPS 12-DoF RHS inlined (as the integrators)", res["prps_rhs"]["inlined_us"], "us")
        add("PRPS 12-DoF model.xdot from Python", res["prps_rhs"]["python_xdot_us"], "us")
        xdot_rows(add, res["prps_rhs"])
        add("3-canopy cluster (24 DoF) RHS, njit loop", res["cluster3_rhs"]["njit_us"], "us")
        add("3-canopy cluster RHS inlined (as the integrators)", res["cluster3_rhs"]["inlined_us"], "us")
        add("3-canopy cluster model.xdot from Python", res["cluster3_rhs"]["python_xdot_us"], "us")
        xdot_rows(add, res["cluster3_rhs"])
    if "xdot_paths" in res:
        xp = res["xdot_paths"]
        for key, what, unit in (
            ("scipy_us_per_eval", "PRPS scipy-RK45 per evaluation", "us"),
            ("linearize_ms", "PRPS linearize about trim", "ms"),
            ("python_loads_xdot_us", "Python-load ball model.xdot", "us"),
        ):
            add(f"{what}: table", xp["table"][key], unit)
            add("  the same through numba's dispatch", xp["dispatch"][key], unit)
    sc = res.get("scaling", {})
    for _k, v in sc.items():
        if not isinstance(v, dict) or "rhs_us" not in v:
            continue
        what = f"chain {v['joint']} N={v['n']}" if v["kind"] == "chain" else f"rigid cluster of {v['n']}"
        path = "recursive" if v["recursive_chosen"] else "dense"
        add(f"{what} (nu={v['nu']}) RHS, {path} path", v["rhs_us"], "us")
        add("  the same inlined (as the integrators)", v["rhs_inlined_us"], "us")
        add("  RHS with each path forced: dense / recursive", v["rhs_dense_us"], "us")
        add("  ", v["rhs_recursive_us"], "us")
        if "mj_forward_us" in v:
            add("  MuJoCo mj_forward (C loop); ratio RHS / mj_forward", v["mj_forward_us"], "us")
            add("  ", v["ratio_rhs_over_mj_forward"], "-")
            add("  ratio RHS inlined / mj_forward", v["ratio_rhs_inlined_over_mj_forward"], "-")
    for label, e in sc.get("growth_exponents", {}).items():
        for col in ("rhs_us", "rhs_inlined_us", "rhs_dense_us", "rhs_recursive_us", "mj_forward_us"):
            if col in e:
                add(
                    f"growth exponent {label} {col[:-3]} (N = {e['fitted_n'][0]}..{e['fitted_n'][-1]})",
                    e[col],
                    "-",
                )
    if "descent" in res:
        d = res["descent"]
        add(
            f"PRPS descent 150 s dopri5 rtol 1e-6 ({d['evaluations']} evals)",
            d["wall_s"],
            "s",
            TARGETS["descent_s"],
        )
        add("  of which per evaluation, all-in", d["us_per_evaluation_all_in"], "us")
        if "wall_with_hdf5_s" in d:
            add(
                "  the same, writing the HDF5 file while running",
                d["wall_with_hdf5_s"],
                "s",
                TARGETS["descent_s"],
            )
    if "cold_start" in res:
        c = res["cold_start"]
        if "error" in c:
            rows.append(f"cold start: ERROR {c['error']}")
        add("pip install -e . (fresh venv, numba cache warmed up)", c.get("install_s", float("nan")), "s")
        add(
            "first kanemb run after install (whole drop)",
            c.get("first_run_s", float("nan")),
            "s",
            TARGETS["first_run_s"],
        )
        add(
            "kanemb run, later runs",
            c.get("warm_run_s", float("nan")),
            "s",
            TARGETS["cold_start_warm_cache_s"],
        )
        add("  python -c 'import kanemb, numba'", c.get("import_only_s", float("nan")), "s")
        add("pip install -e . without the warm-up", c.get("install_no_warmup_s", float("nan")), "s")
        add(
            "  its first kanemb run (compiles the kernels)", c.get("first_run_no_warmup_s", float("nan")), "s"
        )
    if "check" in res:
        k = res["check"]
        add(f"kanemb check {os.path.basename(k['model'])}, fresh process", k["check_s"], "s")
        add("  python -c 'import numba' (not imported by the check)", k["import_numba_s"], "s")
    if "study" in res:
        s = res["study"]
        add(f"study {s['runs']} runs on {s['workers']} workers, wall", s["wall_s"], "s")
        add(
            "  projected 1000 runs (startup + 999 / steady rate)",
            s["projected_1000_s"],
            "s",
            TARGETS["study_1000_s"],
        )
    if "prps_study" in res:
        ps = res["prps_study"]
        for method, b in ps["breakdown"].items():
            if not isinstance(b, dict) or "simulate_s" not in b:
                continue
            add(f"PRPS drop (example run 0), {method}: one run", b["simulate_s"], "s")
            add(f"  of which the 0.02 s samples ({b['samples']})", b["samples_s"], "s")
            add(f"  evaluations ({b['solver_stats']['steps']} steps)", b["solver_stats"]["evaluations"], "-")
        sw = ps.get("sweep", {})
        for method in ("dopri5", "ros34pw2"):
            if method in sw:
                add(
                    f"PRPS example, {sw['runs']} runs on {sw['workers']} workers, {method}",
                    sw[method]["wall_s"],
                    "s",
                    TARGETS["study_1000_s"] if sw["runs"] == 1000 else None,
                )
    if "run_overhead" in res:
        ro = res["run_overhead"]["this"]
        add("PRPS example run 0, one worker: run_one CPU", ro["run_one_cpu_s"], "s")
        add("  of it outside the compiled integrator calls", ro["outside_integrator_cpu_s"] * 1e3, "ms")
    if "peers" in res:
        p = res["peers"]
        add("rigid 12-DoF: kanemb RHS, njit loop", p["kanemb"]["njit_us"], "us")
        add("rigid 12-DoF: kanemb RHS inlined (as the integrators)", p["kanemb"]["inlined_us"], "us")
        add("rigid 12-DoF: kanemb model.xdot from Python", p["kanemb"]["python_xdot_us"], "us")
        if "rk4_step_us" in p.get("mujoco", {}):
            mj = p["mujoco"]
            add("rigid 12-DoF: MuJoCo mj_forward, C loop (no timer)", mj["mj_forward_us"], "us")
            add("  ratio kanemb RHS / MuJoCo mj_forward", p["ratio_kanemb_rhs_over_mj_forward"], "-")
            add("  ratio kanemb RHS inlined / mj_forward", p["ratio_kanemb_rhs_inlined_over_mj_forward"], "-")
            add("rigid 12-DoF: MuJoCo RK4 step, C loop (no timer)", mj["rk4_step_us"], "us")
            add("rigid 12-DoF: kanemb RK4 step (compiled integrator loop)", p["kanemb"]["rk4_step_us"], "us")
            add("  ratio kanemb / MuJoCo per RK4 step", p["ratio_kanemb_over_mujoco_rk4_step"], "-")
            for label, key in (("with", "python_with_timer"), ("without", "python_without_timer")):
                add(f"  MuJoCo from Python {label} the profiler timer: mj_step", mj[key]["rk4_step_us"], "us")
                add(
                    f"  MuJoCo from Python {label} the profiler timer: mj_forward",
                    mj[key]["mj_forward_call_us"],
                    "us",
                )
        else:
            rows.append(f"MuJoCo: {p.get('mujoco')}")
        if "python_call_us" in p.get("pydy", {}):
            add(
                f"rigid 12-DoF: PyDy RHS call ({p['pydy']['generator'][:20]})",
                p["pydy"]["python_call_us"],
                "us",
            )
            add(
                "  ratio kanemb xdot / PyDy call (both from Python)",
                p["ratio_kanemb_xdot_over_pydy_call"],
                "-",
            )
            add("  ratio kanemb njit RHS / PyDy call", p["ratio_kanemb_njit_over_pydy_call"], "-")
        else:
            rows.append(f"PyDy: {p.get('pydy')}")
    m = res["machine"]
    print(
        f"machine: {m['nproc']} x {m['cpu']}, load {m['loadavg_start'][0]:.2f} -> {m['loadavg_end'][0]:.2f}, "
        f"numba {m['numba']}, numpy {m['numpy']}, python {m['python']}"
    )
    print("\n".join(rows))


if __name__ == "__main__":
    main()
