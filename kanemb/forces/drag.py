"""Quadratic drag at a body point: f = -1/2 rho(z) CdS |v_rel| v_rel, v_rel = v_point - wind(z, t).

This module holds the family's kernels; its table, description class, `pack` and `Family` record
are in `kanemb.forces.descriptions.drag` (no numba) and re-exported here.
"""

from __future__ import annotations

import math

from kanemb.environment import env_density, env_wind
from kanemb.forces.descriptions.drag import (  # noqa: F401  (re-exported: the family's table, description and record)
    CHANNELS,
    FAMILY,
    TABLE,
    Drag,
    pack,
)
from kanemb.forces.springs import add_point_force, point_state
from kanemb.kernels.jit import kernel


@kernel
def apply(t, P, I, env, R, r, v, w, F, T, out, t3):
    pos = t3[0]
    vel = t3[1]
    wind = t3[2]
    f = t3[3]
    for i in range(P.shape[0]):
        k = I[i, 0]
        point_state(k, P[i, 0:3], R, r, v, w, pos, vel)
        env_wind(env, pos[2], t, wind)
        rho = env_density(env, pos[2])
        vx = vel[0] - wind[0]
        vy = vel[1] - wind[1]
        vz = vel[2] - wind[2]
        sp = math.sqrt(vx * vx + vy * vy + vz * vz)
        c = -0.5 * rho * P[i, 3] * sp
        f[0] = c * vx
        f[1] = c * vy
        f[2] = c * vz
        add_point_force(k, pos, f, r, F, T)
        out[i, 0] = f[0]
        out[i, 1] = f[1]
        out[i, 2] = f[2]
        out[i, 3] = 0.5 * rho * sp * sp
        out[i, 4] = sp
