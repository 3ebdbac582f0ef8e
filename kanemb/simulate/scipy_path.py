"""A segment integrator on scipy's solve_ivp (RK45, DOP853, Radau, LSODA): the reference baseline.

It honours the same contract as kanemb.simulate.integrators.integrate_segment (samples into `buf`,
event location, status codes), so the segment loop and the event actions are shared. It is slower
(Python calls per evaluation) but independent of kanemb's own integrators: tests compare the two.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from kanemb.kernels.rhs import evaluate_state
from kanemb.simulate import integrators as I
from kanemb.simulate.sampling import track_state, write_row


def scipy_segment(model, D, S, method, x, t, t_end, h, t_sample, buf, ext, active, g0, g1, W, stats):
    """integrate_segment's contract on solve_ivp: S is the SolverSettings record (rtol, atol, hmax,
    dt_sample, reserve), method the solver name "scipy-<solve_ivp method>". The extrema ext are
    folded at the start and at solve_ivp's accepted steps up to the stop time."""
    rtol, atol, hmax, dt_sample, reserve = S.rtol, S.atol, S.hmax, S.dt_sample, S.reserve
    M = model.arrays
    ne = len(model.events)

    def f(tt, xx):
        stats[2] += 1
        return model.xdot(tt, xx, D)  # a fresh array each call (scipy keeps references)

    def make_event(i):
        def g(tt, xx):
            gg = np.zeros(ne)
            I.event_values(M, D, tt, np.ascontiguousarray(xx), gg)
            return gg[i] if gg[i] != 0.0 else 1e-300  # a condition exactly met counts as met

        g.terminal = True
        g.direction = 1
        return g

    events = [make_event(i) for i in range(ne) if active[i]]
    idx = [i for i in range(ne) if active[i]]
    t_stop_max = t_end
    # limit the segment so the buffer cannot overflow
    t_stop_max = min(t_end, t_sample + dt_sample * (buf.shape[0] - reserve - 1))
    sol = solve_ivp(
        f,
        (t, t_stop_max),
        x.copy(),
        method=method.split("-", 1)[1],
        rtol=rtol,
        atol=atol,
        max_step=hmax,
        dense_output=True,
        events=events or None,
    )
    stats[0] += len(sol.t) - 1
    if sol.status < 0:
        return I.STEP_TOO_SMALL, float(sol.t[-1]), h, t_sample
    fired = -1
    t1 = float(sol.t[-1])
    if sol.status == 1:
        for k, te in enumerate(sol.t_events):
            if len(te) and (fired < 0 or te[0] < t1):
                fired, t1 = idx[k], float(te[0])
    for tk, yk in zip(sol.t, sol.y.T):
        if tk <= t1 + 1e-12 * max(1.0, abs(t1)):  # past an event the state was never reached
            xk = np.ascontiguousarray(yk)
            evaluate_state(float(tk), xk, M, D)
            track_state(M, D, float(tk), xk, ext)
    nrow = 0
    while t_sample <= t1 + 1e-12 * max(1.0, abs(t1)) and nrow < buf.shape[0]:
        xs = np.ascontiguousarray(sol.sol(t_sample))
        evaluate_state(t_sample, xs, M, D)
        write_row(M, D, t_sample, xs, buf[nrow])
        nrow += 1
        t_sample += dt_sample
    stats[3] = nrow
    x[:] = sol.sol(t1) if fired >= 0 else sol.y[:, -1]
    if fired >= 0:
        stats[4] = fired
        return I.EVENT, t1, h, t_sample
    if t1 >= t_end - 1e-12 * max(1.0, abs(t_end)):
        return I.DONE, t1, h, t_sample
    return I.BUFFER_FULL, t1, h, t_sample
