"""A sample row and an event signal read the state evaluation only (`evaluate_state`: kinematics and
compiled loads, no solve), and the parachute family forms a canopy's state once when there is no
interference: both must give the very numbers of the full evaluation (the integrators rely on it)."""

from __future__ import annotations

import glob
import os

import numpy as np
import pytest

from kanemb.description.recording import row_layout
from kanemb.kernels.rhs import evaluate, evaluate_state
from kanemb.modelfile.loader import load_system
from kanemb.simulate.sampling import write_row

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODELS = sorted(p for d in ("prps", "clusters") for p in glob.glob(os.path.join(ROOT, "models", d, "*.yaml")))


def _states(model, n, seed):
    """n states along a short run of the model (time, x), each with its speeds perturbed."""
    rng = np.random.default_rng(seed)
    res = model.simulate(t_end=4.0)  # before any release: the joints stay those of the model
    x0 = np.asarray(model.initial_state(), dtype=float)
    out = []
    for k in np.linspace(0, len(res.time) - 1, n).astype(int):
        x = x0.copy()
        for jn, j in model.joint_info.items():
            if j["nq"]:
                x[model.q_slice(jn)] = res.joint(jn).q[k]
            if j["nu"]:
                x[model.u_slice(jn)] = res.joint(jn).u[k]
        x[model.nq :] *= 1.0 + 0.05 * rng.normal(size=model.nu)
        out.append((float(res.time[k]), x))
    assert all(np.isfinite(x).all() for _, x in out)
    return out


@pytest.mark.parametrize("path", MODELS, ids=[os.path.basename(p) for p in MODELS])
def test_a_row_from_the_state_evaluation_is_the_row_of_the_full_evaluation(path):
    model = load_system(path).compile()
    M = model.arrays
    _, ncol = row_layout(model)
    for t, x in _states(model, 6, seed=len(path)):
        full, state = model.make_data(), model.make_data()
        a, b = np.full(ncol, np.nan), np.full(ncol, np.nan)
        evaluate(t, x, M, full)
        write_row(M, full, t, x, a)
        evaluate_state(t, x, M, state)
        write_row(M, state, t, x, b)
        assert not np.isnan(a).any()
        assert np.array_equal(a, b), (path, t, np.flatnonzero(a != b)[:5])
        # the loads the solve would read are the same too
        for name in ("F", "T", "A", "m", "Ib", "mdot", "Idot", "vexch", "r", "v", "w", "R", "ar", "alr"):
            assert np.array_equal(getattr(full, name), getattr(state, name)), (path, name)


def test_an_isolated_canopy_state_formed_by_apply_alone_equals_the_state_formed_ahead():
    from kanemb.parachute.canopy import apply, canopy_state

    model = load_system(os.path.join(ROOT, "models", "prps", "flat_circular_drop.yaml")).compile()
    M = model.arrays
    assert M.ci_P[0] <= 0.5  # no interference: the right-hand side skips the state formed ahead
    for t, x in _states(model, 5, seed=3):
        D = model.make_data()
        evaluate(t, x, M, D)
        outs = []
        for ahead in (True, False):
            cst = np.full_like(D.cstate, np.nan)
            F, T, A = np.zeros_like(D.F), np.zeros_like(D.T), np.zeros_like(D.A)
            out = np.zeros_like(D.out_parachute)
            if ahead:
                canopy_state(t, M.pc_P, M.pc_I, M.pc_tab, M.env, D.R, D.r, D.v, D.w, cst)
            apply(t, M.pc_P, M.pc_I, M.pc_tab, M.env, D.R, D.r, D.v, D.w, cst, D.factor, F, T, A, out)
            outs.append((cst, F, T, A, out))
        for u, v in zip(*outs, strict=True):
            assert not np.isnan(u).any()
            assert np.array_equal(u, v)
        # and they are the numbers the right-hand side left in the Data
        assert np.array_equal(outs[1][0], D.cstate)
        assert np.array_equal(outs[1][4], D.out_parachute)
