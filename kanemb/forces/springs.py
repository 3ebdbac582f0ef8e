"""Linear spring-dampers: between two body points, and on a joint coordinate.

Two-point law (L = |p_b - p_a|, e = (p_b - p_a)/L, Ldot = e . (v_b - v_a)):

    T = preload + k (L - L0) + c Ldot,  and if tension_only: T = 0 when preload + k (L - L0) <= 0,
    T = max(T, 0) otherwise  (a slack riser carries no compression),
    f_a = +T e on body a, f_b = -T e on body b.

Joint law on coordinate s = q[index] with rate u[index]: the same T with (s - rest) for (L - L0);
the generalized force on that speed is -T (a prismatic riser-stretch joint is pulled back to its rest length).

This module holds the family's kernels; its table, description class, `pack` and `Family` record
are in `kanemb.forces.descriptions.springs` (no numba) and re-exported here.
"""

from __future__ import annotations

import math

from kanemb.forces.descriptions.springs import (  # noqa: F401  (re-exported: the family's table, description and record)
    FAMILY,
    JOINT_FAMILY,
    JOINT_SPRING_CHANNELS,
    JOINT_SPRING_TABLE,
    SPRING_CHANNELS,
    SPRING_TABLE,
    JointSpringDamper,
    SpringDamper,
    pack_joint_springs,
    pack_springs,
)
from kanemb.kernels.jit import kernel


@kernel
def spring_law(k, c, x, xdot, preload, tension_only):
    """Spring force for extension x [m or rad] and rate xdot: positive in tension."""
    ts = preload + k * x
    if tension_only and ts <= 0.0:
        return 0.0
    t = ts + c * xdot
    if tension_only and t < 0.0:
        return 0.0
    return t


@kernel
def point_state(link, p, R, r, v, w, pos, vel):
    """Inertial position and velocity of a CM-relative body point p (world: p is inertial)."""
    if link < 0:
        for i in range(3):
            pos[i] = p[i]
            vel[i] = 0.0
        return
    Rk = R[link]
    for i in range(3):
        pos[i] = Rk[i, 0] * p[0] + Rk[i, 1] * p[1] + Rk[i, 2] * p[2]
    wk = w[link]
    vel[0] = v[link, 0] + wk[1] * pos[2] - wk[2] * pos[1]
    vel[1] = v[link, 1] + wk[2] * pos[0] - wk[0] * pos[2]
    vel[2] = v[link, 2] + wk[0] * pos[1] - wk[1] * pos[0]
    for i in range(3):
        pos[i] += r[link, i]


@kernel
def add_point_force(link, pos, f, r, F, T):
    """Add force f [N] applied at inertial point pos to link's CM force and torque."""
    if link < 0:
        return
    dx = pos[0] - r[link, 0]
    dy = pos[1] - r[link, 1]
    dz = pos[2] - r[link, 2]
    F[link, 0] += f[0]
    F[link, 1] += f[1]
    F[link, 2] += f[2]
    T[link, 0] += dy * f[2] - dz * f[1]
    T[link, 1] += dz * f[0] - dx * f[2]
    T[link, 2] += dx * f[1] - dy * f[0]


@kernel
def apply_springs(P, I, R, r, v, w, F, T, out, t3):
    pa = t3[0]
    pb = t3[1]
    va = t3[2]
    vb = t3[3]
    f = t3[4]
    for i in range(P.shape[0]):
        la = I[i, 0]
        lb = I[i, 1]
        point_state(la, P[i, 0:3], R, r, v, w, pa, va)
        point_state(lb, P[i, 3:6], R, r, v, w, pb, vb)
        dx = pb[0] - pa[0]
        dy = pb[1] - pa[1]
        dz = pb[2] - pa[2]
        L = math.sqrt(dx * dx + dy * dy + dz * dz)
        if L > 1e-12:
            ex, ey, ez = dx / L, dy / L, dz / L
        else:
            ex, ey, ez = 0.0, 0.0, 0.0
        Ld = ex * (vb[0] - va[0]) + ey * (vb[1] - va[1]) + ez * (vb[2] - va[2])
        ten = spring_law(P[i, 6], P[i, 7], L - P[i, 8], Ld, P[i, 9], P[i, 10] > 0.5)
        f[0] = ten * ex
        f[1] = ten * ey
        f[2] = ten * ez
        add_point_force(la, pa, f, r, F, T)
        f[0] = -f[0]
        f[1] = -f[1]
        f[2] = -f[2]
        add_point_force(lb, pb, f, r, F, T)
        out[i, 0] = ten
        out[i, 1] = L
        out[i, 2] = Ld
        for j in range(3):
            out[i, 3 + j] = pa[j]
            out[i, 6 + j] = pb[j]


@kernel
def apply_joint_springs(P, I, x, nq, link_parent, link_sp, link_sc, R, r, Q, out):
    for i in range(P.shape[0]):
        s = x[I[i, 0]]
        sd = x[nq + I[i, 1]]
        ten = spring_law(P[i, 0], P[i, 1], s - P[i, 2], sd, P[i, 3], P[i, 4] > 0.5)
        Q[I[i, 1]] -= ten
        out[i, 0] = ten
        out[i, 1] = s - P[i, 2]
        k = I[i, 2]
        p = link_parent[k]
        for j in range(3):
            a = (
                link_sp[k, j]
                if p < 0
                else r[p, j]
                + R[p, j, 0] * link_sp[k, 0]
                + R[p, j, 1] * link_sp[k, 1]
                + R[p, j, 2] * link_sp[k, 2]
            )
            b = r[k, j] + R[k, j, 0] * link_sc[k, 0] + R[k, j, 1] * link_sc[k, 1] + R[k, j, 2] * link_sc[k, 2]
            out[i, 2 + j] = a
            out[i, 5 + j] = b
