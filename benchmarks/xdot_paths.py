"""What the callers of model.xdot / model.udot gain from the pointer-table entry (kanemb/kernels/entry.py).

Each figure is measured twice in the same run, interleaved: with the Model's methods as they are, and
with `Model.xdot` / `Model.udot` replaced by their form before the table (numba's ordinary dispatch of
the compiled kernels with the model and data namedtuples, a fresh Data when none is given):

* the scipy path: the PRPS, 20 s on `scipy-RK45` (rtol = atol = 1e-6, max_step 0.05), wall time per
  right-hand-side evaluation all-in (scipy's own work included);
* linearization: `kanemb.analysis.linearize` of the PRPS about its trim state;
* a model with a Python load (a free ball with a `PythonForce`): `model.xdot(t, x, D)` per call.

Minimum over `rounds` rounds.
"""

from __future__ import annotations

import time

import numpy as np

import kanemb as kb
from kanemb.analysis.linearize import linearize, trim
from kanemb.forces.python_force import add_python_loads
from kanemb.kernels.kinematics import quaternion_rates
from kanemb.kernels.rhs import evaluate, evaluate_loads, rhs, solve_loaded
from kanemb.model.model import Model, raise_singular
from kanemb.parachute.prps import prps_system


def _dispatch_evaluate(model, t, x, D):
    if not model.python_loads:
        return evaluate(t, x, model.arrays, D)
    evaluate_loads(t, x, model.arrays, D)
    add_python_loads(model.python_loads, t, D)
    return solve_loaded(model.arrays, D)


def dispatch_xdot(self, t, x, data=None):
    """Model.xdot before the pointer table: numba's ordinary dispatch."""
    D = data if data is not None else self.make_data()
    out = np.empty(self.nq + self.nu)
    x = np.ascontiguousarray(x, dtype=float)
    if not self.python_loads:
        if not rhs(float(t), x, self.arrays, D, out):
            raise_singular(self, D)
        return out
    if not _dispatch_evaluate(self, float(t), x, D):
        raise_singular(self, D)
    quaternion_rates(self.arrays, x, out, self.arrays.qgain)
    out[self.nq :] = D.udot
    return out


def dispatch_udot(self, t, x, data=None):
    """Model.udot before the pointer table."""
    D = data if data is not None else self.make_data()
    x = np.ascontiguousarray(x, dtype=float)
    if not _dispatch_evaluate(self, float(t), x, D):
        raise_singular(self, D)
    return D.udot.copy()


def _pushed_ball():
    s = kb.System("pushed")
    s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.2, 0.3], points={"tip": [0.0, 0.0, 0.5]}))
    s.add_joint(kb.Joint("free", type="free", parent="world", child="ball", velocity=[1.0, 0, 3.0]))
    s.add_force(kb.forces.Gravity("g"))
    s.add_force(kb.forces.PythonForce("push", body="ball", point="tip", function=_push))
    return s.compile()


def _push(t, p, v, R, w):
    return [3.0, -2.0 * t, 1.0], [0.0, 0.5, t]


def xdot_paths(rounds=5, linearize_reps=10, calls=300):
    s = prps_system()
    s.set_solver(method="scipy-RK45", rtol=1e-6, atol=1e-6, max_step=0.05)
    m = s.compile()
    ball = _pushed_ball()
    xb = ball.initial_state()
    Db = ball.make_data()
    xt, tt = trim(m, t=0.0)
    table = (Model.xdot, Model.udot)
    variants = {"table": table, "dispatch": (dispatch_xdot, dispatch_udot)}
    best = {
        v: {"scipy_us_per_eval": np.inf, "linearize_ms": np.inf, "python_loads_xdot_us": np.inf}
        for v in variants
    }
    evals = 0
    try:
        for xd, ud in variants.values():  # warm-up (compilation, the first table)
            Model.xdot, Model.udot = xd, ud
            m.simulate(t_end=1.0)
            linearize(m, xt, tt)
            ball.xdot(0.1, xb, Db)
        for _ in range(rounds):
            for v, (xd, ud) in variants.items():
                Model.xdot, Model.udot = xd, ud
                t0 = time.perf_counter()
                r = m.simulate(t_end=20.0)
                t1 = time.perf_counter()
                evals = r.solver_stats["evaluations"]
                for _ in range(linearize_reps):
                    linearize(m, xt, tt)
                t2 = time.perf_counter()
                for _ in range(calls):
                    ball.xdot(0.1, xb, Db)
                t3 = time.perf_counter()
                b = best[v]
                b["scipy_us_per_eval"] = min(b["scipy_us_per_eval"], (t1 - t0) / evals * 1e6)
                b["linearize_ms"] = min(b["linearize_ms"], (t2 - t1) / linearize_reps * 1e3)
                b["python_loads_xdot_us"] = min(b["python_loads_xdot_us"], (t3 - t2) / calls * 1e6)
    finally:
        Model.xdot, Model.udot = table
    return {"scipy_evaluations": evals, "rounds": rounds, **best}
