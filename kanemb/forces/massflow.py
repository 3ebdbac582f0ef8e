"""Variable mass by mass flow: a body ejects (mdot < 0) or absorbs (mdot > 0) mass at a constant rate.

Mass  m(t) = m0 + mdot * tau,  tau = clamp(t - start, 0, duration)  [kg]
Inertia about the CM scales with mass (`inertia: scaled`, I = I0 m/m0, e.g. uniform burning) or stays.
The engine adds -[Idot]{w} and -mdot {v} to equation (1); this family adds the generalized reactive
thrust mdot * v_exch of the exchanged mass, where v_exch is its absolute velocity:
  exchange 'jet':     v_exch = v_exit_point + R u_rel (u_rel = exit_velocity, body axes), so the net
                      force is mdot (w x p + R u_rel) at the exit point p (Tsiolkovsky for a rocket);
  exchange 'body':    v_exch = v_cm (mass joins/leaves with the body's own velocity: no thrust);
  exchange 'ambient': v_exch = wind (mass taken from / left in the air, as a canopy's included air).
With exchange 'body' at the CM and no external torque, the body's angular momentum I w is conserved.

This module holds the family's kernels; its table, description class, `pack` and `Family` record
are in `kanemb.forces.descriptions.massflow` (no numba) and re-exported here.
"""

from __future__ import annotations

from kanemb.environment import env_wind
from kanemb.forces.descriptions.massflow import (  # noqa: F401  (re-exported: the family's table, description and record)
    CHANNELS,
    FAMILY,
    TABLE,
    MassFlow,
    pack,
)
from kanemb.kernels.jit import kernel


@kernel
def apply_mass(t, P, I, env, base_inertia, R, r, v, w, m, Ib, mdot, Idot, F, T, out, t3):
    """Update m, Ib, mdot, Idot for flowing bodies and add the reactive thrust to F, T."""
    p = t3[0]
    f = t3[1]
    wind = t3[2]
    for i in range(P.shape[0]):
        k = I[i, 0]
        md = P[i, 0]
        tau = t - P[i, 1]
        active = tau > 0.0 and tau < P[i, 2]
        if tau < 0.0:
            tau = 0.0
        if tau > P[i, 2]:
            tau = P[i, 2]
        m0 = P[i, 3]
        dm = md * tau
        m[k] += dm
        if I[i, 2] == 0:
            for a in range(3):
                for b in range(3):
                    Ib[k, a, b] += base_inertia[k, a, b] * dm / m0
                    if active:
                        Idot[k, a, b] += base_inertia[k, a, b] * md / m0
        for j in range(3):
            f[j] = 0.0
        if active:
            mdot[k] += md
            Rk = R[k]
            for j in range(3):
                p[j] = Rk[j, 0] * P[i, 4] + Rk[j, 1] * P[i, 5] + Rk[j, 2] * P[i, 6]
            if I[i, 1] == 0:
                # mdot (w x p + R u_rel): exchanged mass velocity relative to the CM
                wk = w[k]
                for j in range(3):
                    f[j] = md * (Rk[j, 0] * P[i, 7] + Rk[j, 1] * P[i, 8] + Rk[j, 2] * P[i, 9])
                f[0] += md * (wk[1] * p[2] - wk[2] * p[1])
                f[1] += md * (wk[2] * p[0] - wk[0] * p[2])
                f[2] += md * (wk[0] * p[1] - wk[1] * p[0])
            elif I[i, 1] == 2:
                env_wind(env, r[k, 2] + p[2], t, wind)
                for j in range(3):
                    f[j] = md * (wind[j] - v[k, j])
            for j in range(3):
                F[k, j] += f[j]
            T[k, 0] += p[1] * f[2] - p[2] * f[1]
            T[k, 1] += p[2] * f[0] - p[0] * f[2]
            T[k, 2] += p[0] * f[1] - p[1] * f[0]
        out[i, 0] = m[k]
        for j in range(3):
            out[i, 1 + j] = f[j]
