"""Scaling rows: chains of N = 3..100 bodies (revolute and ball) and rigid clusters of 2..8 canopies,
kanemb's RHS on the path it chooses and on each path forced (`solver.dynamics`: dense = mass matrix by
composite inertias + LDL^T on the tree, recursive = articulated-body), and MuJoCo's mj_forward in a C
loop on the same topology written as MJCF.

Timing rule (the machine is shared): kanemb and MuJoCo measurements are interleaved size by size,
each figure is the minimum over many short repeats, in two rounds, and the minimum of the rounds is
kept. Growth exponents are least-squares slopes of log(time) against log(N).
"""

from __future__ import annotations

import time

import numpy as np

import models
from kanemb.kernels.dynamics import PATH_RECURSIVE
from kanemb.kernels.jit import kernel
from kanemb.kernels.rhs import rhs, rhs_body

CHAIN_N = (3, 5, 10, 20, 30, 50, 100)
CLUSTER_N = (2, 3, 4, 5, 6, 8)


@kernel(cache=False)  # as the integrators call it: compiled without numba's reference counting
def rhs_loop(n, x, M, D, xd):
    s = 0.0
    for _i in range(n):
        x[0] += 1e-12  # defeat hoisting; the value is irrelevant
        rhs(0.5, x, M, D, xd)
        s += xd[-1]
    return s


@kernel(cache=False)
def rhs_inlined_loop(n, x, M, D, xd):
    """As the integrators evaluate it: inlined at the call site (`rhs_body`)."""
    s = 0.0
    for _i in range(n):
        x[0] += 1e-12
        rhs_body(0.5, x, M, D, xd)
        s += xd[-1]
    return s


MIN_REPEAT_S = 2e-3  # a repeat of the compiled loop lasts at least this long [s]


def repeat_count(fn, n):
    """The evaluations per repeat for the loop fn(k): n, raised until one repeat lasts MIN_REPEAT_S.
    Each repeat enters the compiled loop from Python once (numba's dispatch of the Model and Data
    tuples, about 15 us): with a few evaluations per repeat that entry, not the right-hand side,
    would be timed (a 54-speed cluster read 11.6 us per evaluation at 6 per repeat, 9.5 us at 200)."""
    fn(2)
    t0 = time.perf_counter()
    fn(n)
    dt = time.perf_counter() - t0
    return n if dt >= MIN_REPEAT_S else int(n * MIN_REPEAT_S / max(dt, 1e-9)) + 1


def _best(fn, n, reps):
    n = repeat_count(fn, n)
    b = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        fn(n)
        b = min(b, time.perf_counter() - t0)
    return b / n * 1e6


def forced_model(system, path):
    """(model, M, D, x, xd, n) for timing `system` with `solver.dynamics` set to `path` ("auto",
    "dense" or "recursive"): the speeds perturbed from the initial state (seeded), and a loop count n
    that keeps one repeat near 20,000 mass-matrix entries."""
    s = system.copy()
    s.set_solver(dynamics=path)
    m = s.compile()
    M, D = m.arrays, m.make_data()
    x = m.initial_state()
    x[m.nq :] += np.random.default_rng(0).normal(0.0, 0.1, m.nu)
    return m, M, D, x, np.zeros_like(x), max(5, int(20000 / (m.nu * m.nu)))


def kanemb_costs(system, reps):
    """us per RHS (kernel loop) on the path the model chooses and on each path forced, called; and
    on the chosen path inlined at the call site as the integrators evaluate it (rhs_inlined_us)."""
    out = {}
    for key, setting in (("rhs_us", "auto"), ("rhs_dense_us", "dense"), ("rhs_recursive_us", "recursive")):
        m, M, D, x, xd, n = forced_model(system, setting)
        if setting == "auto":
            out.update(nu=m.nu, links=int(M.link_parent.shape[0]))
            out["recursive_chosen"] = bool(M.dyn_path == PATH_RECURSIVE)
        out[key] = _best(lambda k: rhs_loop(k, x, M, D, xd), n, reps)  # noqa: B023 (called at once)
        if setting == "auto":
            out["rhs_inlined_us"] = _best(lambda k: rhs_inlined_loop(k, x, M, D, xd), n, reps)  # noqa: B023
    return out


def mjcf_chain(n, joint, length=1.0, mass=1.0):
    """models.chain(n, joint) as MJCF: rods hanging from the world, hinge about x or ball joints."""
    jt = '<joint type="hinge" axis="1 0 0"/>' if joint == "revolute" else '<joint type="ball"/>'
    I = f"{mass * length**2 / 12} {mass * length**2 / 12} {1e-3 * mass}"
    body = ""
    for i in reversed(range(n)):
        pos = "0 0 0" if i == 0 else f"0 0 {-length}"
        body = (
            f'<body name="link{i}" pos="{pos}">{jt}'
            f'<inertial pos="0 0 {-length / 2}" mass="{mass}" diaginertia="{I}"/>{body}</body>'
        )
    return (
        f'<mujoco model="chain{n}_{joint}"><option timestep="0.001" integrator="RK4" gravity="0 0 -9.80665"/>'
        f"<worldbody>{body}</worldbody></mujoco>"
    )


def mjcf_cluster(n, D0=8.53, payload_mass=300.0, riser_length=10.0, k=2.0e5, c=2.0e3):
    """models.rigid_cluster(n) as MJCF: free payload; per canopy a riser on two hinges (its swing axis,
    then y), a slide with the riser spring and a ball joint for the canopy."""
    from kanemb.parachute.prps import CANOPY_MASS as MC
    from kanemb.parachute.prps import RISER_MASS as MR

    Ip = payload_mass * 0.15
    risers = ""
    for i in range(n):
        a = models.swing_axis(i, n)
        risers += (
            f'<body name="riser{i}" pos="0 0 0.5">'
            f'<joint type="hinge" axis="{a[0]} {a[1]} {a[2]}"/><joint type="hinge" axis="0 1 0"/>'
            f'<inertial pos="0 0 {riser_length / 2}" mass="{MR}" '
            f'diaginertia="{MR * riser_length**2 / 12} {MR * riser_length**2 / 12} 0.001"/>'
            f'<body name="canopy{i}" pos="0 0 {riser_length}">'
            f'<joint type="slide" axis="0 0 1" stiffness="{k}" damping="{c}"/><joint type="ball"/>'
            f'<inertial pos="0 0 {D0}" mass="{MC}" diaginertia="{MC * D0**2 / 16} {MC * D0**2 / 16} {MC * D0**2 / 8}"/>'
            "</body></body>"
        )
    return (
        f'<mujoco model="rigid_cluster{n}"><option timestep="0.001" integrator="RK4" gravity="0 0 -9.80665"/>'
        f'<worldbody><body name="payload" pos="0 0 3000"><freejoint/>'
        f'<inertial pos="0 0 0" mass="{payload_mass}" diaginertia="{Ip} {Ip} {Ip}"/>{risers}</body>'
        "</worldbody></mujoco>"
    )


def growth_exponent(ns, ts):
    """Least-squares slope of log t against log N."""
    return float(np.polyfit(np.log(np.asarray(ns, float)), np.log(np.asarray(ts, float)), 1)[0])


def scaling(reps, rounds=2, chain_n=CHAIN_N, cluster_n=CLUSTER_N):
    """The scaling section of results.json (see the module docstring)."""
    mj = None
    try:
        import mujoco as mj
        from mujoco_c import c_loop
    except Exception as exc:  # MuJoCo is a peer, not a dependency
        mj_error = f"{type(exc).__name__}: {exc}"
    cases = [(f"chain_{j}_{n}", "chain", j, n) for j in ("revolute", "ball") for n in chain_n]
    cases += [(f"cluster_{n}", "cluster", "rigid", n) for n in cluster_n]
    out = {}
    for key, kind, joint, n in cases:
        system = models.chain(n, joint) if kind == "chain" else models.rigid_cluster(n)
        xml = mjcf_chain(n, joint) if kind == "chain" else mjcf_cluster(n)
        row = {"kind": kind, "joint": joint, "n": n}
        for _ in range(rounds):  # interleaved: kanemb, MuJoCo, kanemb, MuJoCo
            k = kanemb_costs(system, reps)
            for name, v in k.items():
                row[name] = min(row.get(name, v), v) if name.endswith("_us") else v
            if mj is not None:
                nf = max(20, int(20000 / (k["nu"] * k["nu"])))
                c = c_loop(mj, xml, n_forward=nf, n_steps=2, reps=reps)
                if c["nv"] != k["nu"]:
                    raise RuntimeError(f"{key}: MJCF has nv = {c['nv']}, kanemb nu = {k['nu']}")
                row["mj_forward_us"] = min(row.get("mj_forward_us", np.inf), c["forward_us"])
        if "mj_forward_us" in row:
            row["ratio_rhs_over_mj_forward"] = row["rhs_us"] / row["mj_forward_us"]
            row["ratio_rhs_inlined_over_mj_forward"] = row["rhs_inlined_us"] / row["mj_forward_us"]
        out[key] = row
    if mj is None:
        out["mujoco_error"] = mj_error
    exps = {}
    for label, prefix, ns in (
        ("chain_revolute", "chain_revolute_", chain_n),
        ("chain_ball", "chain_ball_", chain_n),
        ("cluster", "cluster_", cluster_n),
    ):
        rows = [out[f"{prefix}{n}"] for n in ns]
        big = [r for r in rows if r["n"] >= (10 if label != "cluster" else 2)]
        e = {}
        for col in ("rhs_us", "rhs_inlined_us", "rhs_dense_us", "rhs_recursive_us", "mj_forward_us"):
            if all(col in r for r in big):
                e[col] = growth_exponent([r["n"] for r in big], [r[col] for r in big])
        e["fitted_n"] = [r["n"] for r in big]
        exps[label] = e
    out["growth_exponents"] = exps
    return out
