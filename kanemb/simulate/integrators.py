"""Compiled integrators: Dormand-Prince 5(4) with dense output and a fixed-step RK4, both with event
location on the dense output and sampling at fixed output times, running a whole segment inside numba.

A segment ends when t_end is reached, an event fires (state and time at the located root), the sample
buffer is full (the caller drains it and continues), or the integration fails. All work arrays come
from the caller, so a segment allocates nothing.

Dense output (both methods share Hairer's form):
    x(t0 + th h) = r1 + th (r2 + (1 - th) (r3 + th (r4 + (1 - th) r5)))
DOPRI5 uses its 4th-order continuous extension; RK4 uses r5 = 0, which is the cubic Hermite interpolant
through (x0, f0) and (x1, f1).
"""

from __future__ import annotations

import math
from collections import namedtuple

from kanemb.description.recording import EXT_ROW
from kanemb.kernels.jit import kernel
from kanemb.kernels.kinematics import normalize_quaternions
from kanemb.kernels.rhs import evaluate_state, evaluate_state_body, rhs, rhs_body
from kanemb.simulate.jacobian import fd_jacobian, lu_factor, lu_solve
from kanemb.simulate.sampling import signal_value, track_extrema, track_state, write_row, write_row_body

#: solver.method names of the compiled integrators and their SolverSettings.method codes
METHOD_CODES = {"dopri5": 0, "rk4": 1, "ros34pw2": 2}

DONE, EVENT, BUFFER_FULL, STEP_TOO_SMALL, SINGULAR, MAX_STEPS, NONFINITE = 0, 1, 2, 3, 4, 5, 6

SolverSettings = namedtuple(
    "SolverSettings", "method rtol atol hmax hmin dt_sample reserve max_steps tol_event"
)
SolverSettings.__doc__ = """What a segment integrator is told, in one record (`solver_settings` builds it with
stable types, so numba compiles the integrators once): method 0 = DOPRI5, 1 = RK4, 2 = ROS34PW2
(integrate_segment_rosw); rtol [-] and atol [state units] (adaptive methods); hmax, hmin [s] the step bounds (RK4 steps hmax); dt_sample [s] the output
interval; reserve [rows] kept free in the sample buffer (the most samples one step can write);
max_steps the step budget of the call; tol_event [s] the event-location tolerance."""


def solver_settings(
    method: int = 0,
    rtol: float = 1e-6,
    atol: float = 1e-6,
    hmax: float = math.inf,
    hmin: float = 1e-12,
    dt_sample: float = math.inf,
    reserve: int = 0,
    max_steps: int = 2**62,
    tol_event: float = 1e-10,
) -> SolverSettings:
    """A SolverSettings record with the types the compiled integrators expect (units: SolverSettings).

    >>> solver_settings(method=1, hmax=0.01).hmax
    0.01
    """
    return SolverSettings(
        int(method),
        float(rtol),
        float(atol),
        float(hmax),
        float(hmin),
        float(dt_sample),
        int(reserve),
        int(max_steps),
        float(tol_event),
    )


# Dormand-Prince 5(4) tableau
C2, C3, C4, C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
A21 = 1.0 / 5.0
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63, A64, A65 = 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0
A71, A73, A74, A75, A76 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
E1, E3, E4, E5, E6, E7 = (
    71.0 / 57600.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
)

#: DOPRI5's step-size controller (Hairer, Norsett and Wanner, Solving Ordinary Differential Equations I,
#: 2nd ed., 1993, sec. II.4, "stabilized step size control", as in their code DOPRI5): the proportional-
#: integral rule h_new = h / q, q = err^(1/5 - 0.75 beta) / err_old^beta / safety, q clamped to
#: [1/10, 1/0.2], with their default beta = 0.04 and safety 0.9; after a rejection the next accepted
#: step does not grow. Its memory (err_old, the rejection flag) lives in rows 14 and 15 of W, so a
#: run cut into calls still gives the results of one uninterrupted call.
PI_BETA = 0.04
PI_EXPO = 0.2 - 0.75 * PI_BETA
DP_WORK_ROWS = 16  # k1..k7, xs, xn, the dense output (5), the controller's memory (2)

D1, D3, D4 = -12715105075.0 / 11282082432.0, 87487479700.0 / 32700410799.0, -10690763975.0 / 1880347072.0
D5, D6, D7 = 701980252875.0 / 199316789632.0, -1453857185.0 / 822651844.0, 69997945.0 / 29380423.0


@kernel
def dense(rc, th, out):
    """Interpolated state at fraction th of the last step (rc: 5 x n dense-output coefficients)."""
    th1 = 1.0 - th
    for i in range(out.shape[0]):
        out[i] = rc[0, i] + th * (rc[1, i] + th1 * (rc[2, i] + th * (rc[3, i] + th1 * rc[4, i])))


@kernel
def _event_g(M, D, i, t, x):
    v = signal_value(M, D, M.ev_kind[i], M.ev_a[i], M.ev_b[i], M.ev_c[i], t, x)
    return M.ev_dir[i] * (v - M.ev_thr[i])


@kernel
def event_values(M, D, t, x, g):
    """g_i = dir_i (signal_i - threshold_i): an event's condition holds when g_i >= 0."""
    evaluate_state(t, x, M, D)
    for i in range(g.shape[0]):
        g[i] = _event_g(M, D, i, t, x)


@kernel
def _locate(M, D, rc, t0, h, ev_active, g0, g1, xs, tol):
    """Earliest event root in (t0, t0 + h] by the Illinois method on the dense output.

    Returns (event index or -1, theta of the root). The returned theta lies on the side where the
    condition holds, so the event is not re-detected at the restart.
    """
    best = -1
    best_th = 2.0
    for i in range(g0.shape[0]):
        if ev_active[i] == 0 or not (g0[i] < 0.0 and g1[i] >= 0.0):
            continue
        a, b = 0.0, 1.0
        fa, fb = g0[i], g1[i]
        side = 0
        for _ in range(200):
            if (b - a) * abs(h) <= tol:
                break
            c = (a * fb - b * fa) / (fb - fa)
            if not (a < c < b):
                c = 0.5 * (a + b)
            dense(rc, c, xs)
            evaluate_state(t0 + c * h, xs, M, D)
            fc = _event_g(M, D, i, t0 + c * h, xs)
            if fc >= 0.0:
                b, fb = c, fc
                if side == 1:
                    fa *= 0.5
                side = 1
            else:
                a, fa = c, fc
                if side == -1:
                    fb *= 0.5
                side = -1
        if b < best_th:
            best_th = b
            best = i
    return best, best_th


@kernel
def write_samples(M, D, rc, t, hh, t_stop, xs, buf, nrow, t_sample, dt_sample):
    """The samples of one step [t, t + hh] up to t_stop [s], from its dense output rc: every
    dt_sample [s] from t_sample, into buf from row nrow while it has room (xs: scratch state).
    Returns (next sample time [s], rows). One call per step, with the state evaluation and the row
    inlined: each call passes the Model and Data tuples flattened, and two calls per sample cost
    about half as much as the evaluation itself."""
    while t_sample <= t_stop and nrow < buf.shape[0]:
        dense(rc, (t_sample - t) / hh, xs)
        evaluate_state_body(t_sample, xs, M, D)
        write_row_body(M, D, t_sample, xs, buf[nrow])
        nrow += 1
        t_sample += dt_sample
    return t_sample, nrow


@kernel(inline="always")
def _segment_start(M, D, t, x, k1, g0, ext, stats):
    """At the start of a call, for every adaptive method: clear the rows and event slots of stats;
    unless the call resumes the previous one (stats[5] == 1), evaluate f at (t, x) into k1 and the
    event values into g0, and fold the row there into the extrema ext. Returns (False if the mass matrix is singular there, True when this was
    a fresh start)."""
    stats[3] = 0
    stats[4] = -1
    if stats.shape[0] >= 6 and stats[5] != 0:
        return True, False
    if not rhs(t, x, M, D, k1):
        return False, True
    stats[2] += 1
    if g0.shape[0] > 0:
        event_values(M, D, t, x, g0)
    track_state(M, D, t, x, ext)  # a start (after an event: the state its actions made)
    return True, True


@kernel(inline="always")
def _segment_end(M, D, t, t_end, x, t_sample, dt_sample, buf, nrow, reserve, max_steps, stats):
    """Before a step, for every method: at t_end, write the samples due exactly there and end the
    call (DONE); end it too when the step budget is spent (MAX_STEPS) or the buffer has only its
    reserve left (BUFFER_FULL). Returns (status, or -1 to take the step; next sample time [s]); on an
    end, stats[3] holds the rows written."""
    if t >= t_end - 1e-12 * max(1.0, abs(t_end)):
        while t_sample <= t + 1e-12 * max(1.0, abs(t)) and nrow < buf.shape[0]:
            evaluate_state(t, x, M, D)
            write_row(M, D, t, x, buf[nrow])
            nrow += 1
            t_sample += dt_sample
        stats[3] = nrow
        return DONE, t_sample
    if stats[0] >= max_steps:
        stats[3] = nrow
        return MAX_STEPS, t_sample
    if nrow >= buf.shape[0] - reserve:
        stats[3] = nrow
        return BUFFER_FULL, t_sample
    return -1, t_sample


@kernel(inline="always")
def _end_step(
    M, D, rc, t, hh, x, xn, xs, k1, k7, ev_active, g0, g1, buf, ext, nrow, t_sample, dt_sample, tol_event
):
    """After an accepted step [t, t + hh] to xn (k7 = f there, rc its dense output; D holds the
    evaluation at the new state): locate the earliest event, write the samples up to it or to the step
    end, and move x to the event state or to xn (then k1 = k7 and g0 = g1 for the next step). The same
    for every adaptive method. Returns (event index or -1, stop time [s], next sample time [s], rows)."""
    n = x.shape[0]
    ne = g0.shape[0]
    t_new = t + hh
    th_end = 1.0
    fired = -1
    # The step end's row, while D holds the evaluation at (t_new, xn): folded into the extrema below
    # unless an event cuts the step (the state past an event, before its actions, was never reached).
    track = ext.shape[1] > 0
    if track:
        write_row(M, D, t_new, xn, ext[EXT_ROW])
    if ne > 0:
        for i in range(ne):
            g1[i] = _event_g(M, D, i, t_new, xn)  # D holds the evaluation at (t_new, xn)
        fired, th_end = _locate(M, D, rc, t, hh, ev_active, g0, g1, xs, tol_event)
        if fired < 0:
            th_end = 1.0
    t_stop = t + th_end * hh
    if t_sample <= t_stop and nrow < buf.shape[0]:  # samples inside the step, up to the stop time
        t_sample, nrow = write_samples(M, D, rc, t, hh, t_stop, xs, buf, nrow, t_sample, dt_sample)
    if track and fired < 0:
        track_extrema(ext, ext[EXT_ROW], t_new)
    if fired >= 0:
        dense(rc, th_end, x)
        normalize_quaternions(M, x)
        return fired, t_stop, t_sample, nrow
    for i in range(n):
        x[i] = xn[i]
    normalize_quaternions(M, x)
    for i in range(n):
        k1[i] = k7[i]  # FSAL: both methods evaluated f at the new state already
    for i in range(ne):
        g0[i] = g1[i]
    return fired, t_stop, t_sample, nrow


@kernel
def _error_norm(x, xn, k1, k3, k4, k5, k6, k7, h, rtol, atol):
    s = 0.0
    n = x.shape[0]
    for i in range(n):
        e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
        sc = atol + rtol * max(abs(x[i]), abs(xn[i]))
        s += (e / sc) ** 2
    return math.sqrt(s / n)


@kernel
def integrate_segment(M, D, S, x, t, t_end, h, t_sample, buf, ext, ev_active, g0, g1, W, stats):
    """Advance x (in place) from t [s] towards t_end [s]; S: the SolverSettings record.

    S.method 0 = DOPRI5 (adaptive; h is the first trial step), 1 = RK4 (fixed step h). Samples every
    S.dt_sample from t_sample into buf (rows of `write_row`); ext: the running extrema of the rows
    (kanemb.description.recording.new_extrema), folded at every (re)start and accepted step end, so
    a peak between two samples is kept (an ext of no columns: nothing tracked; the samples' own
    extremes are taken from the rows by the reader); ev_active, g0, g1: the events.
    W: work array (work_rows(S.method, n), n). stats: int64 [steps, rejected, evaluations, rows written, event index] and
    optionally a sixth entry, the resume flag: when it is 1, the call continues the previous one
    (BUFFER_FULL or MAX_STEPS) with the same W, g0 and g1, so the first derivative and the event
    values are taken from there instead of being evaluated again. A run cut into calls (by the
    buffer size or by the caller's step budget per call, which bounds the wall time spent in here)
    then gives results identical to one uninterrupted call.
    Returns (status, t, h, t_sample).
    """
    method, rtol, atol, hmax, hmin = S.method, S.rtol, S.atol, S.hmax, S.hmin
    dt_sample, reserve, max_steps, tol_ev = S.dt_sample, S.reserve, S.max_steps, S.tol_event
    n = x.shape[0]
    k1, k2, k3, k4, k5, k6, k7 = W[0], W[1], W[2], W[3], W[4], W[5], W[6]
    xs, xn = W[7], W[8]
    rc = W[9:14]
    nrow = 0
    ok, fresh = _segment_start(M, D, t, x, k1, g0, ext, stats)
    if not ok:
        return SINGULAR, t, h, t_sample
    if method == 0 and fresh:  # DOPRI5's controller memory: no previous error, no rejection
        W[14, 0] = 1e-4
        W[15, 0] = 0.0
    while True:
        status, t_sample = _segment_end(
            M, D, t, t_end, x, t_sample, dt_sample, buf, nrow, reserve, max_steps, stats
        )
        if status >= 0:
            return status, t, h, t_sample
        hh = min(h, t_end - t)
        # All stages go through ONE rhs call site: rhs is inlined, and every extra call site would
        # add a full copy of the right-hand side to this function (instruction-cache pressure).
        nst = 4 if method == 1 else 6
        ok = True
        for st in range(nst):
            src = xs
            if method == 1:
                # classical RK4 with stages in k2..k4 and end derivative in k7
                if st == 0:
                    for i in range(n):
                        xs[i] = x[i] + 0.5 * hh * k1[i]
                    tt = t + 0.5 * hh
                    dst = k2
                elif st == 1:
                    for i in range(n):
                        xs[i] = x[i] + 0.5 * hh * k2[i]
                    tt = t + 0.5 * hh
                    dst = k3
                elif st == 2:
                    for i in range(n):
                        xs[i] = x[i] + hh * k3[i]
                    tt = t + hh
                    dst = k4
                else:
                    for i in range(n):
                        xn[i] = x[i] + hh / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                    normalize_quaternions(M, xn)
                    tt = t + hh
                    dst = k7
                    src = xn
            else:
                if st == 0:
                    for i in range(n):
                        xs[i] = x[i] + hh * A21 * k1[i]
                    tt = t + C2 * hh
                    dst = k2
                elif st == 1:
                    for i in range(n):
                        xs[i] = x[i] + hh * (A31 * k1[i] + A32 * k2[i])
                    tt = t + C3 * hh
                    dst = k3
                elif st == 2:
                    for i in range(n):
                        xs[i] = x[i] + hh * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
                    tt = t + C4 * hh
                    dst = k4
                elif st == 3:
                    for i in range(n):
                        xs[i] = x[i] + hh * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
                    tt = t + C5 * hh
                    dst = k5
                elif st == 4:
                    for i in range(n):
                        xs[i] = x[i] + hh * (
                            A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]
                        )
                    tt = t + hh
                    dst = k6
                else:
                    for i in range(n):
                        xn[i] = x[i] + hh * (
                            A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]
                        )
                    tt = t + hh
                    dst = k7
                    src = xn
            if ok:  # as `ok = ok and rhs(...)`: stages after a singular one are not evaluated
                ok = rhs_body(tt, src, M, D, dst)
        if method == 1:
            stats[2] += 4
            if not ok:
                stats[3] = nrow
                return SINGULAR, t, h, t_sample
            finite = True
            for i in range(n):
                if not math.isfinite(xn[i]):
                    finite = False
            if not finite:
                stats[3] = nrow
                return NONFINITE, t, h, t_sample
            for i in range(n):
                rc[0, i] = x[i]
                rc[1, i] = xn[i] - x[i]
                rc[2, i] = hh * k1[i] - rc[1, i]
                rc[3, i] = rc[1, i] - hh * k7[i] - rc[2, i]
                rc[4, i] = 0.0
            h_new = h
        else:
            stats[2] += 6
            finite = ok
            for i in range(n):
                if not math.isfinite(xn[i]) or not math.isfinite(k7[i]):
                    finite = False
            if not finite:
                err = 1e10  # reject and shrink: a too-large step can make the state non-finite
            else:
                err = _error_norm(x, xn, k1, k3, k4, k5, k6, k7, hh, rtol, atol)
            if err <= 1.0:
                q = 0.1  # the largest growth, 10x (also for err = 0)
                if err > 0.0:
                    q = min(5.0, max(0.1, err**PI_EXPO / W[14, 0] ** PI_BETA / 0.9))
                h_new = hh / q
                if W[15, 0] != 0.0:  # the step after a rejection does not grow
                    h_new = min(h_new, hh)
                h_new = min(hmax, h_new)
                W[14, 0] = max(err, 1e-4)
                W[15, 0] = 0.0
                for i in range(n):
                    rc[0, i] = x[i]
                    rc[1, i] = xn[i] - x[i]
                    rc[2, i] = hh * k1[i] - rc[1, i]
                    rc[3, i] = rc[1, i] - hh * k7[i] - rc[2, i]
                    rc[4, i] = hh * (
                        D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]
                    )
            else:
                stats[1] += 1
                W[15, 0] = 1.0
                h = hh / min(5.0, err**PI_EXPO / 0.9) if err < 1e9 else hh * 0.1
                if h < hmin:
                    stats[3] = nrow
                    return STEP_TOO_SMALL if finite else NONFINITE, t, h, t_sample
                continue
        # accepted step [t, t + hh]
        stats[0] += 1
        t_new = t + hh
        fired, t_stop, t_sample, nrow = _end_step(
            M, D, rc, t, hh, x, xn, xs, k1, k7, ev_active, g0, g1, buf, ext, nrow, t_sample, dt_sample, tol_ev
        )
        if fired >= 0:
            stats[3] = nrow
            stats[4] = fired
            return EVENT, t_stop, h_new, t_sample
        t = t_new
        h = h_new


# ------------------------------------------------------------------ Rosenbrock W-method ROS34PW2
# Rang & Angermann, "New Rosenbrock W-methods of order 3 for partial differential algebraic equations
# of index 1", BIT Numerical Mathematics 45 (2005) 761-787, method ROS34PW2: 4 stages, order 3 with an
# embedded method of order 2, L-stable, stiffly accurate, and a W-method: it keeps its order with any
# approximation of the Jacobian, so one Jacobian serves many steps (and the time derivative of f is
# not needed). Tableau in the form k_i = h f(x + sum_j a_ij k_j) + h J sum_j g_ij k_j,
# x1 = x + sum_i b_i k_i, embedded x1^ = x + sum_i bh_i k_i.
RW_GAMMA = 4.3586652150845900e-01
_RW_A = (
    (0.0, 0.0, 0.0, 0.0),
    (8.7173304301691801e-01, 0.0, 0.0, 0.0),
    (8.4457060015369423e-01, -1.1299064236484185e-01, 0.0, 0.0),
    (0.0, 0.0, 1.0, 0.0),
)
_RW_G = (
    (RW_GAMMA, 0.0, 0.0, 0.0),
    (-8.7173304301691801e-01, RW_GAMMA, 0.0, 0.0),
    (-9.0338057013044082e-01, 5.4180672388095326e-02, RW_GAMMA, 0.0),
    (2.4212380706095346e-01, -1.2232505839045147e00, 5.4526025533510214e-01, RW_GAMMA),
)
_RW_B = (2.4212380706095346e-01, -1.2232505839045147e00, 1.5452602553351020e00, RW_GAMMA)
_RW_BH = (3.7810903145819369e-01, -9.6042292212423178e-02, 0.5, 2.1793326075422950e-01)


def _rw_transformed():
    """Coefficients in the variables u_i = sum_j g_ij k_j (Hairer & Wanner, Solving ODEs II, IV.7):
    (I/(h gamma) - J) u_i = f(t + c_i h, x + sum_j a_ij u_j) + sum_j (c_ij / h) u_j,
    x1 = x + sum_i m_i u_i; returns (a, c, m, mh, stage abscissae) as tuples."""
    s = 4
    gi = [[0.0] * s for _ in range(s)]  # inverse of the lower triangular G, by forward substitution
    for j in range(s):
        gi[j][j] = 1.0 / _RW_G[j][j]
        for i in range(j + 1, s):
            gi[i][j] = -sum(_RW_G[i][k] * gi[k][j] for k in range(j, i)) / _RW_G[i][i]
    a = tuple(tuple(sum(_RW_A[i][k] * gi[k][j] for k in range(s)) for j in range(s)) for i in range(s))
    c = tuple(tuple(-gi[i][j] if j < i else 0.0 for j in range(s)) for i in range(s))
    m = tuple(sum(_RW_B[k] * gi[k][j] for k in range(s)) for j in range(s))
    mh = tuple(sum(_RW_BH[k] * gi[k][j] for k in range(s)) for j in range(s))
    al = tuple(sum(_RW_A[i]) for i in range(s))
    return a, c, m, mh, al


(
    (_, (RA21, _, _, _), (RA31, RA32, _, _), (RA41, RA42, RA43, _)),
    (_, (RC21, _, _, _), (RC31, RC32, _, _), (RC41, RC42, RC43, _)),
    (RM1, RM2, RM3, RM4),
    (RMH1, RMH2, RMH3, RMH4),
    (_, RAL2, RAL3, RAL4),
) = _rw_transformed()
RE1, RE2, RE3, RE4 = RM1 - RMH1, RM2 - RMH2, RM3 - RMH3, RM4 - RMH4
#: Accepted steps one finite-difference Jacobian serves at most (it is also renewed when a step is
#: rejected twice in a row with an older Jacobian, and at the start of every segment: after an event).
JAC_MAX_AGE = 50
RW_WORK_ROWS = 19  # rows of W before the Jacobian and its factorisation (see integrate_segment_rosw)


def work_rows(method: int, n: int) -> int:
    """Rows of the float work array W (columns: the state size n) that a segment integrator needs."""
    if method == 2:
        return RW_WORK_ROWS + 2 * n + 1
    return DP_WORK_ROWS if method == 0 else 14


@kernel
def integrate_segment_rosw(M, D, S, x, t, t_end, h, t_sample, buf, ext, ev_active, g0, g1, W, stats):
    """integrate_segment's contract for the Rosenbrock W-method ROS34PW2 (S.method 2).

    W: work array (RW_WORK_ROWS + 2 n + 1, n): stage vectors, dense output, the bookkeeping in the
    first column of rows 14-18 (Jacobian valid, its age in steps, the step size of the factored matrix,
    factored matrix valid, rejections in a row), then the Jacobian (n rows), the factored iteration matrix I/(h gamma) - J
    (n rows) and its pivots; a resumed call continues with all of them.
    The Jacobian is by forward differences of the compiled RHS (kanemb.simulate.jacobian), counted in
    the evaluations. Dense output: the cubic Hermite interpolant through (x0, f0) and (x1, f1), third
    order like the method. Events and samples as in integrate_segment. Returns (status, t, h, t_sample).
    """
    rtol, atol, hmax, hmin = S.rtol, S.atol, S.hmax, S.hmin
    dt_sample, reserve, max_steps, tol_ev = S.dt_sample, S.reserve, S.max_steps, S.tol_event
    n = x.shape[0]
    k1, u1, u2, u3, u4 = W[0], W[1], W[2], W[3], W[4]
    xs, xn, fs, k7 = W[5], W[6], W[7], W[8]
    rc = W[9:14]
    J = W[RW_WORK_ROWS : RW_WORK_ROWS + n]
    E = W[RW_WORK_ROWS + n : RW_WORK_ROWS + 2 * n]
    piv = W[RW_WORK_ROWS + 2 * n]
    book = W[14:19, 0]  # [Jacobian valid, age, h of E, E valid, rejections in a row]
    nrow = 0
    ok, fresh = _segment_start(M, D, t, x, k1, g0, ext, stats)
    if not ok:
        return SINGULAR, t, h, t_sample
    if fresh:
        book[0] = 0.0
        book[3] = 0.0
        book[4] = 0.0
    while True:
        status, t_sample = _segment_end(
            M, D, t, t_end, x, t_sample, dt_sample, buf, nrow, reserve, max_steps, stats
        )
        if status >= 0:
            return status, t, h, t_sample
        hh = min(h, t_end - t)
        if book[0] == 0.0 or book[1] >= JAC_MAX_AGE:
            nj = fd_jacobian(M, D, t, x, k1, J, xs, fs)
            if nj < 0:
                stats[3] = nrow
                return SINGULAR, t, h, t_sample
            stats[2] += nj
            book[0] = 1.0
            book[1] = 0.0
            book[3] = 0.0
        if book[3] == 0.0 or book[2] != hh:
            # iteration matrix I/(h gamma) - J, factored
            d = 1.0 / (hh * RW_GAMMA)
            for i in range(n):
                for j in range(n):
                    E[i, j] = -J[i, j]
                E[i, i] += d
            book[2] = hh
            book[3] = 1.0
            if not lu_factor(E, piv):
                book[3] = 0.0
                stats[1] += 1
                h = 0.5 * hh
                if h < hmin:
                    stats[3] = nrow
                    return STEP_TOO_SMALL, t, h, t_sample
                continue
        ih = 1.0 / hh
        # stages: one rhs call site (stages 2..4 and the end derivative)
        ok = True
        for i in range(n):
            u1[i] = k1[i]
        lu_solve(E, piv, u1)
        for st in range(4):
            if st == 0:
                for i in range(n):
                    xs[i] = x[i] + RA21 * u1[i]
                tt = t + RAL2 * hh
                src = xs
            elif st == 1:
                for i in range(n):
                    xs[i] = x[i] + RA31 * u1[i] + RA32 * u2[i]
                tt = t + RAL3 * hh
                src = xs
            elif st == 2:
                for i in range(n):
                    xs[i] = x[i] + RA41 * u1[i] + RA42 * u2[i] + RA43 * u3[i]
                tt = t + RAL4 * hh
                src = xs
            else:
                for i in range(n):
                    xn[i] = x[i] + RM1 * u1[i] + RM2 * u2[i] + RM3 * u3[i] + RM4 * u4[i]
                normalize_quaternions(M, xn)
                tt = t + hh
                src = xn
            if ok:
                ok = rhs_body(tt, src, M, D, fs)
            if not ok:
                break
            if st == 0:
                for i in range(n):
                    u2[i] = fs[i] + ih * RC21 * u1[i]
                lu_solve(E, piv, u2)
            elif st == 1:
                for i in range(n):
                    u3[i] = fs[i] + ih * (RC31 * u1[i] + RC32 * u2[i])
                lu_solve(E, piv, u3)
            elif st == 2:
                for i in range(n):
                    u4[i] = fs[i] + ih * (RC41 * u1[i] + RC42 * u2[i] + RC43 * u3[i])
                lu_solve(E, piv, u4)
            else:
                for i in range(n):
                    k7[i] = fs[i]
        stats[2] += 4
        finite = ok
        if finite:
            for i in range(n):
                if not math.isfinite(xn[i]) or not math.isfinite(k7[i]):
                    finite = False
        if finite:
            s = 0.0
            for i in range(n):
                e = RE1 * u1[i] + RE2 * u2[i] + RE3 * u3[i] + RE4 * u4[i]
                sc = atol + rtol * max(abs(x[i]), abs(xn[i]))
                s += (e / sc) ** 2
            err = math.sqrt(s / n)
        else:
            err = 1e10
        if not (err <= 1.0):
            stats[1] += 1
            h = hh * max(0.1, 0.9 * err ** (-1.0 / 3.0)) if err < 1e9 else hh * 0.1
            book[4] += 1.0
            if book[1] > 0.0 and (book[4] >= 2.0 or not finite):
                book[0] = 0.0  # rejected twice with a Jacobian from an earlier state: renew it
            if h < hmin:
                stats[3] = nrow
                return STEP_TOO_SMALL if finite else NONFINITE, t, h, t_sample
            continue
        book[4] = 0.0
        fac = 6.0 if err == 0.0 else min(6.0, max(0.2, 0.9 * err ** (-1.0 / 3.0)))
        h_new = min(hmax, hh * fac)
        if 0.9 <= h_new / hh <= 1.2:
            h_new = hh  # keep the factored matrix (a W-method needs no exact Jacobian)
        for i in range(n):
            rc[0, i] = x[i]
            rc[1, i] = xn[i] - x[i]
            rc[2, i] = hh * k1[i] - rc[1, i]
            rc[3, i] = rc[1, i] - hh * k7[i] - rc[2, i]
            rc[4, i] = 0.0
        book[1] += 1.0
        stats[0] += 1
        t_new = t + hh
        fired, t_stop, t_sample, nrow = _end_step(
            M, D, rc, t, hh, x, xn, xs, k1, k7, ev_active, g0, g1, buf, ext, nrow, t_sample, dt_sample, tol_ev
        )
        if fired >= 0:
            stats[3] = nrow
            stats[4] = fired
            return EVENT, t_stop, h_new, t_sample
        t = t_new
        h = h_new


def segment_kernel(method: int):
    """The compiled integrator of a method code (METHOD_CODES): dopri5 and rk4 share
    `integrate_segment`, ros34pw2 has `integrate_segment_rosw`.

    >>> segment_kernel(METHOD_CODES["rk4"]) is segment_kernel(METHOD_CODES["dopri5"])
    True
    """
    return integrate_segment_rosw if method == METHOD_CODES["ros34pw2"] else integrate_segment
