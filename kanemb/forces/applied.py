"""Applied loads: point force, point torque (constant or a piecewise-linear function of time) and
linear damping torque T = -c w.

A load given in 'body' axes turns with the body; in 'inertial' axes it keeps its direction.
The time history, if given, is a table of rows [t, sx, sy, sz] [s, N or N m] that replaces the constant
value (linear interpolation, held constant outside the table).

This module holds the family's kernels; its table, description class, `pack` and `Family` record
are in `kanemb.forces.descriptions.applied` (no numba) and re-exported here.
"""

from __future__ import annotations

from kanemb.forces.descriptions.applied import (  # noqa: F401  (re-exported: the family's table, description and record)
    _COMMON,
    DAMPING_CHANNELS,
    DAMPING_FAMILY,
    DAMPING_TABLE,
    FORCE_FAMILY,
    FORCE_TABLE,
    LOAD_CHANNELS,
    TORQUE_FAMILY,
    TORQUE_TABLE,
    DampingTorque,
    PointForce,
    PointTorque,
    _pack_loads,
    pack_damping,
    pack_forces,
    pack_torques,
)
from kanemb.forces.springs import add_point_force, point_state
from kanemb.kernels.jit import kernel


@kernel
def load_value(t, P, I, tab, i, R, out):
    """The load vector of row i at time t in inertial axes."""
    n = I[i, 3]
    if n > 0:
        o = I[i, 2]
        if t <= tab[o]:
            for j in range(3):
                out[j] = tab[o + 1 + j]
        elif t >= tab[o + 4 * (n - 1)]:
            for j in range(3):
                out[j] = tab[o + 4 * (n - 1) + 1 + j]
        else:
            k = 0
            while tab[o + 4 * (k + 1)] < t:
                k += 1
            t0 = tab[o + 4 * k]
            t1 = tab[o + 4 * (k + 1)]
            s = (t - t0) / (t1 - t0)
            for j in range(3):
                out[j] = (1.0 - s) * tab[o + 4 * k + 1 + j] + s * tab[o + 4 * (k + 1) + 1 + j]
    else:
        for j in range(3):
            out[j] = P[i, j]
    if I[i, 1] == 1:
        Rk = R[I[i, 0]]
        a, b, c = out[0], out[1], out[2]
        for j in range(3):
            out[j] = Rk[j, 0] * a + Rk[j, 1] * b + Rk[j, 2] * c


@kernel
def apply_forces(t, P, I, tab, R, r, v, w, F, T, out, t3):
    pos = t3[0]
    vel = t3[1]
    f = t3[2]
    for i in range(P.shape[0]):
        k = I[i, 0]
        load_value(t, P, I, tab, i, R, f)
        point_state(k, P[i, 3:6], R, r, v, w, pos, vel)
        add_point_force(k, pos, f, r, F, T)
        for j in range(3):
            out[i, j] = f[j]


@kernel
def apply_torques(t, P, I, tab, R, T, out, t3):
    f = t3[0]
    for i in range(P.shape[0]):
        k = I[i, 0]
        load_value(t, P, I, tab, i, R, f)
        for j in range(3):
            T[k, j] += f[j]
            out[i, j] = f[j]


@kernel
def apply_damping(P, I, w, T, out):
    for i in range(P.shape[0]):
        k = I[i, 0]
        for j in range(3):
            tq = -P[i, 0] * w[k, j]
            T[k, j] += tq
            out[i, j] = tq
