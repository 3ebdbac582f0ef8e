"""Kernels of one parachute canopy: inflation (filling, reefing), quasi-steady aerodynamics with a
payload wake, apparent (added) mass and included (variable) air mass. Physics and sources: docs/prps.md;
tables, packed layouts (PC, PI, CS, CH) and packing: kanemb.parachute.description.

Kernels (all `@kernel`: no allocation, no reference counting, loops over canopies):
- ``canopy_state`` fills ``cstate (nc, 16)`` (columns CS) for the cluster-interference
  model and the contact proxies;
- ``apply`` adds aerodynamic forces/torques and the apparent-mass matrix plus every velocity- and
  rate-dependent apparent-mass term (Lamb/Kirchhoff) to the body arrays and writes the channels;
- ``apply_mass`` adds the included air mass (variable mass) and its rates.
Frames: inertial z up, body arrays at the CM (architecture.md). Canopy axis e: unit vector from the
skirt/riser attachment towards the apex; total angle of attack alpha between -e and the relative
velocity (alpha = 0: the canopy moves mouth first).

>>> import numpy as np
>>> from kanemb.environment import pack_environment
>>> env = pack_environment(atmosphere={"model": "isa"})
>>> P, I, tab = pack([{"canopy_type": "flat_circular", "D0": 10.0, "state": "open"}], [0], [-1])
>>> P.shape == (1, len(P_COLUMNS)) and I.shape == (1, len(I_COLUMNS))
True
>>> nb = 1; Rb = np.eye(3).reshape(1, 3, 3).copy(); rb = np.zeros((1, 3)); wb = np.zeros((1, 3))
>>> vb = np.array([[0.0, 0.0, -10.0]])             # descending at 10 m/s, canopy apex up
>>> cst = np.zeros((1, NCSTATE)); canopy_state(1.0, P, I, tab, env, Rb, rb, vb, wb, cst)
>>> round(float(cst[0, 1]), 3), round(float(cst[0, 14]), 2), float(cst[0, 15])   # CdS [m^2], q [Pa], alpha [rad]
(61.261, 61.25, 0.0)
>>> F = np.zeros((1, 3)); T = np.zeros((1, 3)); A = np.zeros((1, 6, 6)); out = np.zeros((1, NCHAN))
>>> apply(1.0, P, I, tab, env, Rb, rb, vb, wb, cst, np.ones(1), F, T, A, out)
>>> round(float(F[0, 2]), 1), round(float(out[0, CHANNEL_COLUMN["drag_area"]]), 3)   # drag up [N]
(3752.2, 61.261)
>>> round(float(A[0, 2, 2]), 1), round(float(A[0, 0, 0]), 1)     # axial and lateral apparent mass [kg]
(128.4, 50.4)
>>> m = np.zeros(1); Ib = np.zeros((1, 3, 3)); md = np.zeros(1); Id = np.zeros((1, 3, 3)); vx = np.zeros((1, 3))
>>> apply_mass(1.0, P, I, tab, env, rb, vb, cst, m, Ib, md, Id, vx)
>>> round(float(m[0]), 1), float(md[0])               # included air [kg], fully open: no rate
(89.0, 0.0)

Helpers (also `@kernel`): filling model, tables, wake deficit, added-mass coefficients.

>>> P, I, tab = pack([{"D0": 10.0, "t_line_stretch": 1.0, "v_line_stretch": 40.0, "overinflation": 1.0}], [0], [-1])
>>> [round(float(c), 3) for c in fill_cds(2.0, P, 0, 0, 0.0)]   # half of t_f = 2 s, exponent 2
[15.315, 30.631]
>>> float(table_interp(np.array([0.0, 1.0, 2.0, 4.0]), 0, 2, 0.25))
2.5
>>> round(float(wake_deficit(8.0, 0.0, 1.0, 2.0 / 3.0, 0.6, 0.35)), 3)
0.25
>>> [round(float(x), 1) for x in added_mass_coefficients(P, 0, 1.225, 1.0, 0.0)[:4]]
[128.4, 50.4, 0.0, 197.9]
"""

from __future__ import annotations

import math

import numpy as np  # noqa: F401  (the doctests use it)

from kanemb.environment import (
    env_density,
    env_sound_speed,
    env_viscosity,
    wind_components,
    wind_rate_components,
)
from kanemb.kernels.jit import kernel
from kanemb.parachute import cluster
from kanemb.parachute.description import (  # noqa: F401  (I_COLUMNS, P_COLUMNS, pack: the doctests use them)
    CH,
    CHANNEL_COLUMN,
    CS,
    I_COLUMNS,
    NCHAN,
    NCSTATE,
    P_COLUMNS,
    PC,
    PI,
    pack,
)

# ----------------------------------------------------------------------------------------------
# Pure helpers (scalars and 3-tuples only: no heap allocation inside the right-hand side)


@kernel
def table_interp(tab, off, n, x):
    """Linear interpolation, clamped at both ends, of the table stored as tab[off:off+n] (x, increasing)
    and tab[off+n:off+2n] (values). Example: tests/parachute/test_parachute.py."""
    if x <= tab[off]:
        return tab[off + n]
    if x >= tab[off + n - 1]:
        return tab[off + 2 * n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if tab[off + mid] <= x:
            lo = mid
        else:
            hi = mid
    x0 = tab[off + lo]
    x1 = tab[off + hi]
    f = (x - x0) / (x1 - x0)
    return tab[off + n + lo] + f * (tab[off + n + hi] - tab[off + n + lo])


@kernel
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@kernel
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel
def _rot(R, x, y, z):
    """R (3,3) times the body vector (x, y, z), as a tuple."""
    return (
        R[0, 0] * x + R[0, 1] * y + R[0, 2] * z,
        R[1, 0] * x + R[1, 1] * y + R[1, 2] * z,
        R[2, 0] * x + R[2, 1] * y + R[2, 2] * z,
    )


@kernel
def _axi(mn, ma, e, x):
    """Axisymmetric tensor applied to x: (mn 1 + (ma - mn) e e^T) x (e unit)."""
    s = (ma - mn) * _dot(e, x)
    return (mn * x[0] + s * e[0], mn * x[1] + s * e[1], mn * x[2] + s * e[2])


@kernel
def fill_shape(u, j, b):
    """Normalised fill shape g(u) and its slope dg/du on 0 <= u <= 1 (g(0) = 0, g(1) = 1).

    g = u^j (the Pflanz/Knacke law) up to u_a = 1 - b; on [u_a, 1] the cubic Hermite blend from
    (u_a^j, j u_a^(j-1)) to (1, 0), so the rate falls smoothly to zero at the end of the fill (C1 there);
    b = 0 gives the plain power law with its rate jump at u = 1. Example: tests/parachute/test_parachute.py."""
    if u <= 0.0:
        return 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0
    ua = 1.0 - b
    if b <= 0.0 or u <= ua:
        return u**j, j * u ** (j - 1.0)
    y0 = ua**j
    m0 = j * ua ** (j - 1.0) * b  # slope scaled to the blend interval
    x = (u - ua) / b
    x2 = x * x
    x3 = x2 * x
    g = (2.0 * x3 - 3.0 * x2 + 1.0) * y0 + (x3 - 2.0 * x2 + x) * m0 + (3.0 * x2 - 2.0 * x3)
    dg = ((6.0 * x2 - 6.0 * x) * y0 + (3.0 * x2 - 4.0 * x + 1.0) * m0 + (6.0 * x - 6.0 * x2)) / b
    return g, dg


@kernel
def _seg(x, s, tf, frm, to, j, b):
    """Value and rate of one filling segment from `frm` to `to` starting at s over tf (shape fill_shape)."""
    if tf <= 0.0 or x >= s + tf:
        return to, 0.0
    if x <= s:
        return frm, 0.0
    g, dg = fill_shape((x - s) / tf, j, b)
    return frm + (to - frm) * g, (to - frm) * dg / tf


@kernel
def fill_stage(t, P, i, nreef, v_fallback):
    """The fill of canopy i at time t [s]: (CdS [m^2], dCdS/dt [m^2/s], stage [-], stage airspeed
    [m/s], stage fill time [s]); stage -1 before line stretch, 0 for the first fill, k after the k-th
    disreef. See fill_cds."""
    cfull = P[i, PC.cds_full]
    cap = (
        P[i, PC.max_inflation] * cfull
        if P[i, PC.max_inflation] < 1.0
        else max(1.0, P[i, PC.overinflation]) * cfull
    )
    c0 = P[i, PC.cds_initial]
    is_open = P[i, PC.open_state] != 0.0
    tls = 0.0 if is_open else P[i, PC.t_line_stretch]
    if not (t >= tls):  # also catches t_line_stretch = inf
        return min(c0, cap), 0.0, -1.0, 0.0, 0.0
    tau = t - tls
    v = P[i, PC.v_line_stretch]
    if not (v > 0.0):
        v = v_fallback
    j = P[i, PC.fill_exponent]
    b = P[i, PC.fill_rounding]
    # n D0 per unit speed of a whole fill (t_f = law / V), or the explicit fill_time
    law = P[i, PC.fill_constant] * P[i, PC.D0] * P[i, PC.fill_time_factor]
    # cluster crowding slows the first fill by f from tc on: its clock runs at 1/f there
    f = P[i, PC.crowding_fill_factor]
    tc = P[i, PC.crowding_fill_start]
    tf_full = P[i, PC.fill_time] if P[i, PC.fill_time] > 0.0 else law / max(v, 1e-3)
    sq_full = math.sqrt(cfull)
    # Active segment (start, fill time, from, to), advanced stage by stage up to tau.
    target = P[i, PC.reef_cds] if nreef > 0 else cfull
    s = 0.0
    tf = 0.0 if is_open else tf_full * (math.sqrt(target) - math.sqrt(c0)) / sq_full
    frm = c0
    final = nreef == 0
    stage = 0
    v_stage = v
    for k in range(1, nreef + 1):
        start = P[i, PC.reef_time + k - 1]
        if tau < start:
            break
        final = k == nreef
        if k == 1 and f != 1.0 and start > tc:
            frm_k, _r = _seg(tc + (start - tc) / f, s, tf, frm, target, j, b)
        else:
            frm_k, _r = _seg(start, s, tf, frm, target, j, b)
        to_k = P[i, PC.reef_cds + k] if k < nreef else cfull
        vk = P[i, PC.reef_speed + k - 1]
        if not (vk > 0.0):
            vk = v_fallback
        v_stage = vk
        if P[i, PC.reef_fill_time + k - 1] > 0.0:
            tf = P[i, PC.reef_fill_time + k - 1]
        else:
            tf = law / max(vk, 1e-3) * (math.sqrt(to_k) - math.sqrt(frm_k)) / sq_full
        s = start
        frm = frm_k
        target = to_k
        stage = k
    x = tau
    slow = 1.0
    if stage == 0 and f != 1.0 and tau > tc:
        x = tc + (tau - tc) / f
        slow = 1.0 / f
    if final and P[i, PC.overinflation] > 1.0 and tf > 0.0:
        c, rate = _overinflated(
            x, s, tf, frm, cfull, P[i, PC.overinflation], P[i, PC.overinflation_time], j, b
        )
    else:
        c, rate = _seg(x, s, tf, frm, target, j, b)
    rate *= slow
    if c >= cap:
        return cap, 0.0, float(stage), v_stage, tf
    return c, rate, float(stage), v_stage, tf


@kernel
def fill_cds(t, P, i, nreef, v_fallback):
    """Drag area CdS [m^2] and its rate dCdS/dt [m^2/s] of canopy i at time t [s].

    Before line stretch CdS = cds_initial (state open: from t = 0 the first stage is filled). From line
    stretch, stage k (k = 0: the first fill, then one per disreef) grows from the value reached when it
    starts to its target (reef_cds[k], the last one cds_full) with the shape fill_shape over t_fk:
    t_f0 = n D0 / v_ls (sqrt(target0) - sqrt(cds_initial)) / sqrt(cds_full) (t_f = n D0/v_ls unreefed),
    disreef k fills in n D0 / V_k (sqrt(target) - sqrt(start value)) / sqrt(cds_full) with V_k the
    airspeed at that disreef (reef_speeds, recorded by the run), unless reef_fill_times gives it. Every
    law-based fill time is multiplied by fill_time_factor; from crowding_fill_start on, the first fill's
    clock runs crowding_fill_factor times slower (cluster crowding). With overinflation
    k > 1 the last fill aims at k cds_full, reached at its usual end, and the drag area then relaxes to
    cds_full as a half cosine over overinflation_time (0: the last fill time); an instantaneous fill
    does not overinflate. A canopy with max_inflation < 1 is capped at max_inflation cds_full and
    never overinflates. v_fallback [m/s] (the current airspeed) is used when v_line_stretch or a
    stage speed is unset. Example: tests/parachute/test_parachute.py.
    """
    c, rate, _k, _v, _tf = fill_stage(t, P, i, nreef, v_fallback)
    return c, rate


@kernel
def _overinflated(tau, s, tf, frm, cfull, over, t_relax, j, b):
    """Value and rate of the last fill with overinflation: to over cds_full at s + tf, then a half-cosine
    relaxation to cds_full over t_relax (0: tf)."""
    peak = over * cfull
    if tau <= s + tf:
        return _seg(tau, s, tf, frm, peak, j, b)
    tr = t_relax if t_relax > 0.0 else tf
    u = (tau - s - tf) / tr
    if u >= 1.0:
        return cfull, 0.0
    return (
        cfull + (peak - cfull) * 0.5 * (1.0 + math.cos(math.pi * u)),
        -(peak - cfull) * 0.5 * math.pi * math.sin(math.pi * u) / tr,
    )


@kernel
def wake_deficit(x_over_d, theta, amp, expo, dmax, half_angle):
    """Payload-wake velocity deficit [-] at x_over_d payload diameters downstream and angle theta [rad]
    off the wake axis: min(dmax, amp (x/d)^-expo) exp(-(theta/half_angle)^2); 0 upstream (x <= 0).
    Example: tests/parachute/test_parachute.py."""
    if x_over_d <= 0.0:
        return 0.0
    d0 = dmax
    if expo > 0.0:
        d0 = min(dmax, amp * x_over_d ** (-expo))
    else:
        d0 = min(dmax, amp)
    return d0 * math.exp(-((theta / half_angle) ** 2))


@kernel
def _kinematics(t, P, I, tab, env, Rb, rb, vb, wb, i, crow):
    """Fill one cstate row and return what apply() needs:
    (cds, dcds, vrel_eff (3-tuple), speed_eff, wake_factor, rho, e, aero offset a_N, b)."""
    b = I[i, PI.canopy_body]
    R = Rb[b]
    aN = _rot(R, P[i, PC.aero_point], P[i, PC.aero_point + 1], P[i, PC.aero_point + 2])
    e = _rot(R, P[i, PC.axis], P[i, PC.axis + 1], P[i, PC.axis + 2])
    w = (wb[b, 0], wb[b, 1], wb[b, 2])
    wxa = _cross(w, aN)
    pos = (rb[b, 0] + aN[0], rb[b, 1] + aN[1], rb[b, 2] + aN[2])
    va = (vb[b, 0] + wxa[0], vb[b, 1] + wxa[1], vb[b, 2] + wxa[2])
    wx, wy, wz = wind_components(env, pos[2], t)
    vr = (va[0] - wx, va[1] - wy, va[2] - wz)
    # Payload wake: the wake air moves with a fraction `delta` of the payload's relative velocity.
    wf = 1.0
    pb = I[i, PI.wake_body]
    if I[i, PI.wake_on] != 0 and pb >= 0:
        px, py, pz = wind_components(env, rb[pb, 2], t)
        vp = (vb[pb, 0] - px, vb[pb, 1] - py, vb[pb, 2] - pz)
        sp = math.sqrt(_dot(vp, vp))
        if sp > 1e-9:
            d = (pos[0] - rb[pb, 0], pos[1] - rb[pb, 1], pos[2] - rb[pb, 2])
            x = -_dot(d, vp) / sp  # distance along the wake axis (opposite the payload's motion)
            dd = _dot(d, d)
            rperp = math.sqrt(max(dd - x * x, 0.0))
            theta = math.atan2(rperp, x)
            delta = wake_deficit(
                x / P[i, PC.payload_diameter],
                theta,
                P[i, PC.wake_amplitude],
                P[i, PC.wake_exponent],
                P[i, PC.wake_max_deficit],
                P[i, PC.wake_half_angle],
            )
            wf = 1.0 - delta
            vr = (vr[0] - delta * vp[0], vr[1] - delta * vp[1], vr[2] - delta * vp[2])
    speed = math.sqrt(_dot(vr, vr))
    rho = env_density(env, pos[2])
    cds, dcds, stage, v_stage, tf_stage = fill_stage(t, P, i, I[i, PI.n_reef], speed)
    s = cds / P[i, PC.cds_full]
    dp = P[i, PC.dp_ratio] * P[i, PC.D0] * math.sqrt(s)
    ca = 0.0
    if speed > 1e-12:
        ca = -_dot(e, vr) / speed
        ca = min(1.0, max(-1.0, ca))
    alpha = math.acos(ca)
    crow[CS.Dp] = dp
    crow[CS.cds] = cds
    crow[CS.ref] = pos[0]
    crow[CS.ref + 1] = pos[1]
    crow[CS.ref + 2] = pos[2]
    crow[CS.axis] = e[0]
    crow[CS.axis + 1] = e[1]
    crow[CS.axis + 2] = e[2]
    crow[CS.inflation] = s
    crow[CS.contact_radius] = 0.5 * dp
    crow[CS.ref_v] = va[0]
    crow[CS.ref_v + 1] = va[1]
    crow[CS.ref_v + 2] = va[2]
    crow[CS.body] = b
    crow[CS.dynamic_pressure] = 0.5 * rho * speed * speed
    crow[CS.angle_of_attack] = alpha
    return cds, dcds, vr, speed, wf, rho, e, aN, b, stage, v_stage, tf_stage


@kernel
def _axi_el(mn, ma, e, r, c):
    """Element (r, c) of mn 1 + (ma - mn) e e^T."""
    v = (ma - mn) * e[r] * e[c]
    if r == c:
        v += mn
    return v


@kernel
def _axi33(mn, ma, e):
    """mn 1 + (ma - mn) e e^T as a row-major 9-tuple."""
    return (
        _axi_el(mn, ma, e, 0, 0),
        _axi_el(mn, ma, e, 0, 1),
        _axi_el(mn, ma, e, 0, 2),
        _axi_el(mn, ma, e, 1, 0),
        _axi_el(mn, ma, e, 1, 1),
        _axi_el(mn, ma, e, 1, 2),
        _axi_el(mn, ma, e, 2, 0),
        _axi_el(mn, ma, e, 2, 1),
        _axi_el(mn, ma, e, 2, 2),
    )


@kernel
def _skew33(p):
    """[p x] as a row-major 9-tuple."""
    return (0.0, -p[2], p[1], p[2], 0.0, -p[0], -p[1], p[0], 0.0)


@kernel
def _parallel_axis33(d, dd):
    """(d.d) 1 - d d^T as a row-major 9-tuple (dd = d.d): the parallel-axis term per unit mass."""
    return (
        -d[0] * d[0] + dd,
        -d[0] * d[1],
        -d[0] * d[2],
        -d[1] * d[0],
        -d[1] * d[1] + dd,
        -d[1] * d[2],
        -d[2] * d[0],
        -d[2] * d[1],
        -d[2] * d[2] + dd,
    )


@kernel
def _axpy33(a, k, b):
    """a + k b for two 9-tuples."""
    return (
        a[0] + k * b[0],
        a[1] + k * b[1],
        a[2] + k * b[2],
        a[3] + k * b[3],
        a[4] + k * b[4],
        a[5] + k * b[5],
        a[6] + k * b[6],
        a[7] + k * b[7],
        a[8] + k * b[8],
    )


@kernel
def _mul33(a, b):
    """Product of two row-major 3x3 matrices given as 9-tuples, as a 9-tuple."""
    return (
        a[0] * b[0] + a[1] * b[3] + a[2] * b[6],
        a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
        a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
        a[3] * b[0] + a[4] * b[3] + a[5] * b[6],
        a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
        a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
        a[6] * b[0] + a[7] * b[3] + a[8] * b[6],
        a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
        a[6] * b[2] + a[7] * b[5] + a[8] * b[8],
    )


@kernel
def _sub33(a, b):
    """a - b for two 9-tuples."""
    return (
        a[0] - b[0],
        a[1] - b[1],
        a[2] - b[2],
        a[3] - b[3],
        a[4] - b[4],
        a[5] - b[5],
        a[6] - b[6],
        a[7] - b[7],
        a[8] - b[8],
    )


@kernel
def _add33(A, b, r0, c0, sign, m):
    """A[b, r0:r0+3, c0:c0+3] += sign * m for a row-major 3x3 matrix m given as a 9-tuple."""
    A[b, r0, c0] += sign * m[0]
    A[b, r0, c0 + 1] += sign * m[1]
    A[b, r0, c0 + 2] += sign * m[2]
    A[b, r0 + 1, c0] += sign * m[3]
    A[b, r0 + 1, c0 + 1] += sign * m[4]
    A[b, r0 + 1, c0 + 2] += sign * m[5]
    A[b, r0 + 2, c0] += sign * m[6]
    A[b, r0 + 2, c0 + 1] += sign * m[7]
    A[b, r0 + 2, c0 + 2] += sign * m[8]


@kernel
def added_mass_coefficients(P, i, rho, s, sdot):
    """Apparent masses and inertias of canopy i and their rates, for density rho [kg/m^3], inflated
    fraction s = CdS/cds_full [-] and its rate sdot [1/s]:
    (m_axial, m_normal, I_roll, I_pitch) [kg, kg, kg m^2, kg m^2] and the four rates.
    m = k rho 4/3 pi R^3 with R = Dp/2 = R_full sqrt(s), so m ~ s^1.5 and I ~ s^2.5; the rates are
    written with sqrt(s) factors so they stay finite at s = 0. Example: tests/parachute."""
    rf = 0.5 * P[i, PC.dp_ratio] * P[i, PC.D0]
    v3 = 4.0 / 3.0 * math.pi * rf**3 * rho
    v5 = v3 * rf * rf
    rs = math.sqrt(s)
    s15 = s * rs
    g3 = 1.5 * rs * sdot
    g5 = 2.5 * s15 * sdot
    ma, mn = P[i, PC.am_axial] * v3, P[i, PC.am_normal] * v3
    ir, ip = P[i, PC.am_roll] * v5, P[i, PC.am_pitch] * v5
    return (ma * s15, mn * s15, ir * s15 * s, ip * s15 * s, ma * g3, mn * g3, ir * g5, ip * g5)


@kernel
def canopy_state(t, P, I, tab, env, Rb, rb, vb, wb, cstate):
    """Fill cstate (nc, NCSTATE) [columns CSTATE_COLUMNS]: projected diameter [m], CdS before
    interference [m^2], aero reference point position [m] and velocity [m/s] (inertial), canopy axis
    (inertial unit vector), inflation fraction [-], contact radius Dp/2 [m], canopy body index,
    dynamic pressure with the wake [Pa], total angle of attack [rad]. Example: module docstring."""
    for i in range(P.shape[0]):
        _kinematics(t, P, I, tab, env, Rb, rb, vb, wb, i, cstate[i])


@kernel
def apply(t, P, I, tab, env, Rb, rb, vb, wb, cstate, factor, F, T, Aadd, out):
    """ADD each canopy's aerodynamic force [N] and torque about the CM [N m] (inertial) to F[b], T[b],
    its apparent-mass matrix about the CM (6x6, inertial, [lin; ang]) to Aadd[b], and every other
    apparent-mass term (dA/dt, omega x, Munk moment, centripetal w x (w x p), wind rate) to F, T.
    factor (nc,) multiplies the drag area (cluster interference). Refreshes cstate; writes out
    (nc, NCHAN) [CHANNELS]. Example: module docstring."""
    for i in range(P.shape[0]):
        crow = cstate[i]
        cds, dcds, vr, speed, wf, rho, e, aN, b, stage, v_stage, tf_stage = _kinematics(
            t, P, I, tab, env, Rb, rb, vb, wb, i, crow
        )
        z = crow[CS.ref + 2]
        s = crow[CS.inflation]
        q = crow[CS.dynamic_pressure]
        alpha = crow[CS.angle_of_attack]
        w = (wb[b, 0], wb[b, 1], wb[b, 2])
        a_snd = env_sound_speed(env, z)
        mach = speed / a_snd
        reyn = rho * speed * P[i, PC.D0] / env_viscosity(env, z)
        cds_eff = cds * factor[i] * table_interp(tab, I[i, PI.mach_offset], I[i, PI.mach_length], mach)
        fx = fy = fz = 0.0
        mx = my = mz = 0.0
        if speed > 1e-12 and cds_eff > 0.0:
            ct0 = P[i, PC.ct0]
            ct = table_interp(tab, I[i, PI.ct_offset], I[i, PI.ct_length], alpha) / ct0
            cn = table_interp(tab, I[i, PI.cn_offset], I[i, PI.cn_length], alpha) / ct0
            cm = table_interp(tab, I[i, PI.cm_offset], I[i, PI.cm_length], alpha) / ct0
            u = (vr[0] / speed, vr[1] / speed, vr[2] / speed)
            ue = _dot(u, e)
            # n: direction in which the flow-aligned axis -u lies off the canopy axis.
            nx, ny, nz = -(u[0] - ue * e[0]), -(u[1] - ue * e[1]), -(u[2] - ue * e[2])
            nn = math.sqrt(nx * nx + ny * ny + nz * nz)
            if nn > 1e-12:
                nx, ny, nz = nx / nn, ny / nn, nz / nn
            else:
                nx = ny = nz = 0.0
            qs = q * cds_eff
            fx = qs * (ct * e[0] + cn * nx)
            fy = qs * (ct * e[1] + cn * ny)
            fz = qs * (ct * e[2] + cn * nz)
            k = _cross(e, (nx, ny, nz))  # rotating about +k turns e towards -u: decreases alpha
            dref = P[i, PC.D0] * math.sqrt(s)
            mq = qs * dref * (P[i, PC.cmq] / ct0) * dref / (2.0 * speed)
            we = _dot(w, e)
            mx = -qs * dref * cm * k[0] + mq * (w[0] - we * e[0])
            my = -qs * dref * cm * k[1] + mq * (w[1] - we * e[1])
            mz = -qs * dref * cm * k[2] + mq * (w[2] - we * e[2])
            af = _cross(aN, (fx, fy, fz))
            mx += af[0]
            my += af[1]
            mz += af[2]
            F[b, 0] += fx
            F[b, 1] += fy
            F[b, 2] += fz
            T[b, 0] += mx
            T[b, 1] += my
            T[b, 2] += mz
        # Apparent mass about the apparent-mass centre p, moved to the CM: A_cm = T^T A_p T.
        amf = (0.0, 0.0, 0.0)
        amm = (0.0, 0.0, 0.0)
        ma_now = 0.0
        if I[i, PI.apparent_mass_on] != 0 and s > 0.0:
            R = Rb[b]
            p = _rot(R, P[i, PC.am_center], P[i, PC.am_center + 1], P[i, PC.am_center + 2])
            wxp = _cross(w, p)
            vp = (vb[b, 0] + wxp[0], vb[b, 1] + wxp[1], vb[b, 2] + wxp[2])
            ax, ay, az = wind_components(env, rb[b, 2] + p[2], t)
            V = (vp[0] - ax, vp[1] - ay, vp[2] - az)
            wd = wind_rate_components(env, rb[b, 2] + p[2], t, vp[2])
            ma, mn, ir, ip, dma, dmn, dir_, dip = added_mass_coefficients(
                P, i, rho, s, dcds / P[i, PC.cds_full]
            )
            ma_now = ma
            # A11, A22 and [p x] as row-major 9-tuples with constant indices only: numba keeps them in
            # registers (a loop indexing them by r, c went through the stack, 0.23 us of the PRPS RHS)
            A11 = _axi33(mn, ma, e)
            A22 = _axi33(ip, ir, e)
            Sp = _skew33(p)
            A11S = _mul33(A11, Sp)
            SA11 = _mul33(Sp, A11)
            SAS = _mul33(SA11, Sp)
            _add33(Aadd, b, 0, 0, 1.0, A11)
            _add33(Aadd, b, 0, 3, -1.0, A11S)
            _add33(Aadd, b, 3, 0, 1.0, SA11)
            _add33(Aadd, b, 3, 3, 1.0, _sub33(A22, SAS))
            # Everything of -d/dt(impulse) that -A_cm [a_cm; alpha] does not contain (docs/prps.md):
            # Q_F = w x P - A (w x V) + Adot V + A (w x (w x p) - wdot),  Q_M = w x H + Adot_r w + V x P.
            Pl = _axi(mn, ma, e, V)
            H = _axi(ip, ir, e, w)
            wxV = _cross(w, V)
            wwp = _cross(w, wxp)
            cvec = (wwp[0] - wd[0], wwp[1] - wd[1], wwp[2] - wd[2])
            t1 = _cross(w, Pl)
            t2 = _axi(mn, ma, e, wxV)
            t3 = _axi(dmn, dma, e, V)
            t4 = _axi(mn, ma, e, cvec)
            qf = (t1[0] - t2[0] + t3[0] + t4[0], t1[1] - t2[1] + t3[1] + t4[1], t1[2] - t2[2] + t3[2] + t4[2])
            u1 = _cross(w, H)
            u2 = _axi(dip, dir_, e, w)
            # the steady Munk moment V x P: left to measured static tables unless asked for
            u3 = _cross(V, Pl) if I[i, PI.steady_moment_on] != 0 else (0.0, 0.0, 0.0)
            pq = _cross(p, qf)
            amf = (-qf[0], -qf[1], -qf[2])
            amm = (
                -(pq[0] + u1[0] + u2[0] + u3[0]),
                -(pq[1] + u1[1] + u2[1] + u3[1]),
                -(pq[2] + u1[2] + u2[2] + u3[2]),
            )
            for kk in range(3):
                F[b, kk] += amf[kk]
                T[b, kk] += amm[kk]
        # Included air of mass m_i whose centroid sits at d from the CM (docs/prps.md): its first moment
        # couples translation and rotation (A blocks -+ m_i [d x]) and adds the centripetal force
        # -m_i w x (w x d); air taken in (mdot > 0) from the wind u also gets the momentum of the relative
        # motion of the centroid: force -mdot w x d, moment mdot d x (u - v) (apply_mass sets v_exch = u).
        mi_now = 0.0
        mid_now = 0.0
        if P[i, PC.included_mass_factor] > 0.0 and s > 0.0:
            mi, dmi, _ia, _it, _dia, _dit = _included_mass(P, i, rho, s, dcds / P[i, PC.cds_full])
            mi_now = mi
            mid_now = dmi
            R = Rb[b]
            d = _rot(R, P[i, PC.am_center], P[i, PC.am_center + 1], P[i, PC.am_center + 2])
            if d[0] != 0.0 or d[1] != 0.0 or d[2] != 0.0:
                Sd = _skew33(d)
                _add33(Aadd, b, 0, 3, -mi, Sd)
                _add33(Aadd, b, 3, 0, mi, Sd)
                wd = _cross(w, d)
                wwd = _cross(w, wd)
                for kk in range(3):
                    F[b, kk] -= mi * wwd[kk]
                if dmi > 0.0:
                    ux, uy, uz = wind_components(env, z, t)  # as apply_mass: wind at the aero point
                    rel = (ux - vb[b, 0], uy - vb[b, 1], uz - vb[b, 2])
                    mrel = _cross(d, rel)
                    for kk in range(3):
                        F[b, kk] -= dmi * wd[kk]
                        T[b, kk] += dmi * mrel[kk]
        o = out[i]
        o[CH.drag_area] = cds_eff
        o[CH.diameter] = crow[CS.Dp]
        o[CH.force] = fx
        o[CH.force + 1] = fy
        o[CH.force + 2] = fz
        o[CH.moment] = mx
        o[CH.moment + 1] = my
        o[CH.moment + 2] = mz
        o[CH.angle_of_attack] = alpha
        o[CH.dynamic_pressure] = q
        o[CH.inflation] = s
        o[CH.mach] = mach
        o[CH.reynolds] = reyn
        o[CH.wake_factor] = wf
        o[CH.airspeed] = speed
        for kk in range(3):
            o[CH.am_force + kk] = amf[kk]
            o[CH.am_moment + kk] = amm[kk]
        o[CH.apparent_mass_axial] = ma_now
        o[CH.included_mass] = mi_now
        o[CH.stage] = stage
        o[CH.stage_airspeed] = v_stage
        o[CH.stage_fill_time] = tf_stage
        o[CH.included_mass_rate] = mid_now


@kernel
def _included_mass(P, i, rho, s, sdot):
    """Included air of canopy i: (mass [kg], its rate [kg/s], axial and transverse inertia about its
    centroid [kg m^2] and their rates). Volume of a half-ellipsoid (2/3) pi R^2 h, R = Dp/2 and h both
    scaling with sqrt(s): m ~ s^1.5, I ~ s^2.5."""
    rf = 0.5 * P[i, PC.dp_ratio] * P[i, PC.D0]
    hf = P[i, PC.height_ratio] * P[i, PC.D0]
    mf = P[i, PC.included_mass_factor] * rho * (2.0 / 3.0) * math.pi * rf * rf * hf
    iax = 0.4 * mf * rf * rf  # uniform half-ellipsoid about its axis
    itr = mf * (rf * rf / 5.0 + 19.0 * hf * hf / 320.0)  # about a transverse axis through its centroid
    rs = math.sqrt(s)
    s15 = s * rs
    return (
        mf * s15,
        mf * 1.5 * rs * sdot,
        iax * s15 * s,
        itr * s15 * s,
        iax * 2.5 * s15 * sdot,
        itr * 2.5 * s15 * sdot,
    )


@kernel
def apply_mass(t, P, I, tab, env, rb, vb, cstate, m, Ib, mdot, Idot, vexch):
    """ADD each canopy's included air (variable mass) to its body: m[b] [kg], Ib[b] (3x3 body axes about
    the CM, with the parallel-axis term of the centroid at am_center) [kg m^2], mdot[b] [kg/s],
    Idot[b] [kg m^2/s]; SET vexch[b] (3,) [m/s] to the local wind (absolute velocity of the air taken
    in; air leaving, mdot < 0, leaves with the canopy's own velocity: no thrust, so its rates are not
    added). Needs cstate from canopy_state/apply at the same state (position, dynamic pressure). The
    first-moment coupling of an offset centroid is added by apply(). Example: module docstring."""
    for i in range(P.shape[0]):
        b = I[i, PI.canopy_body]
        z = cstate[i, CS.ref + 2]
        wx, wy, wz = wind_components(env, z, t)
        vexch[b, 0] = wx
        vexch[b, 1] = wy
        vexch[b, 2] = wz
        rho = env_density(env, z)
        speed = math.sqrt(2.0 * cstate[i, CS.dynamic_pressure] / rho) if rho > 0.0 else 0.0
        cds, dcds = fill_cds(t, P, i, I[i, PI.n_reef], speed)
        s = cds / P[i, PC.cds_full]
        if P[i, PC.included_mass_factor] <= 0.0 or s <= 0.0:
            continue
        mi, dmi, iax, itr, diax, ditr = _included_mass(P, i, rho, s, dcds / P[i, PC.cds_full])
        e = (P[i, PC.axis], P[i, PC.axis + 1], P[i, PC.axis + 2])
        d = (P[i, PC.am_center], P[i, PC.am_center + 1], P[i, PC.am_center + 2])
        dd = _dot(d, d)
        m[b] += mi
        intake = dmi > 0.0
        if intake:
            mdot[b] += dmi
        par = _parallel_axis33(d, dd)
        _add33(Ib, b, 0, 0, 1.0, _axpy33(_axi33(itr, iax, e), mi, par))
        if intake:
            _add33(Idot, b, 0, 0, 1.0, _axpy33(_axi33(ditr, diax, e), dmi, par))


@kernel(inline="always")
def loads(
    t,
    P,
    I,
    tab,
    ci_P,
    cc_P,
    env,
    Rb,
    rb,
    vb,
    wb,
    cstate,
    factor,
    F,
    T,
    Aadd,
    m,
    Ib,
    mdot,
    Idot,
    vexch,
    out,
    out_i,
    out_c,
):
    """The parachute family's call in the right-hand side: canopy state, cluster interference (or factor
    1 recorded for isolated canopies), canopy loads and apparent mass, included air, canopy contact.
    Inlined into the right-hand side (numba IR), so it costs no call. Without interference the
    state is not formed ahead: `apply` forms each canopy's row before anything reads it (the same
    numbers, once instead of twice)."""
    if ci_P[0] > 0.5:  # interference on: it reads every canopy's state before any load is applied
        canopy_state(t, P, I, tab, env, Rb, rb, vb, wb, cstate)
        cluster.interference(ci_P, cstate, rb, factor, F, T, out_i)
    else:  # isolated canopies: factor 1 (factor is never written), recorded as such
        for i in range(out_i.shape[0]):
            out_i[i, 0] = 1.0
    apply(t, P, I, tab, env, Rb, rb, vb, wb, cstate, factor, F, T, Aadd, out)
    apply_mass(t, P, I, tab, env, rb, vb, cstate, m, Ib, mdot, Idot, vexch)
    if cc_P[0] > 0.5:  # contact on
        cluster.contact(cc_P, cstate, rb, F, T, out_c)
