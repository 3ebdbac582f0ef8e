"""integrate_segment takes one SolverSettings record (method, tolerances, step bounds, sampling, step
budget, event tolerance) instead of a dozen positional scalars.

Oracle: under gravity alone a free body's CM moves as z = z0 + vz0 t - g t^2 / 2, a polynomial of
degree 2, which RK4 integrates exactly (to round-off) at any step.
"""

from __future__ import annotations

import numpy as np

import kanemb as kb
from kanemb.simulate import integrators as I


def test_rk4_segment_from_a_settings_record_is_exact_for_free_fall():
    s = kb.System("ball")
    s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.1, 0.1]))
    s.add_joint(
        kb.Joint(
            "free", type="free", parent="world", child="ball", position=[0, 0, 100.0], velocity=[3.0, 0, 10.0]
        )
    )
    s.add_force(kb.forces.Gravity("g"))
    m = s.compile()
    M, D = m.arrays, m.make_data()
    x = m.initial_state()
    n = x.shape[0]
    h, k = 0.01, 150
    S = I.solver_settings(method=1, hmax=h, max_steps=10 * k)
    none = (np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0))
    st = np.zeros(5, dtype=np.int64)
    code, t, _h, _ts = I.integrate_segment(
        M,
        D,
        S,
        x,
        0.0,
        k * h,
        h,
        np.inf,
        np.zeros((1, 1)),
        np.zeros((8, 0)),
        *none,
        np.zeros((I.work_rows(1, n), n)),
        st,
    )
    assert code == I.DONE and st[0] == k
    g = 9.80665
    assert abs(t - k * h) < 1e-12
    assert abs(x[2] - (100.0 + 10.0 * t - 0.5 * g * t * t)) < 1e-9
    assert abs(x[0] - 3.0 * t) < 1e-12
    assert abs(x[m.nq + 2] - (10.0 - g * t)) < 1e-10


def test_settings_record_types_are_stable():
    S = I.solver_settings(
        method=0, rtol=1e-8, atol=1e-9, hmax=0.05, hmin=1e-12, dt_sample=0.02, reserve=5, max_steps=100
    )
    assert [type(v) for v in S] == [int, float, float, float, float, float, int, int, float]
    assert S._fields == (
        "method",
        "rtol",
        "atol",
        "hmax",
        "hmin",
        "dt_sample",
        "reserve",
        "max_steps",
        "tol_event",
    )
