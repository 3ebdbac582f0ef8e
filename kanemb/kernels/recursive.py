"""The recursive solver of Kane's equations: articulated-body inertias on the tree, O(links) work.

It solves the same equations as the dense assembly in `kanemb.kernels.dynamics` (the documented
formulation, docs/architecture.md), written link by link. With the CM spatial acceleration
`a_k = [a; alpha]_k = Z_k udot + acc_r,k`, the link's 6x6 spatial inertia about its CM including its
apparent mass `G_k = blockdiag(m_k 1, I_k) + A_k`, and its applied and rate terms
`f_k = [F_k + mdot_k (v_exch,k - v_k); T_k - Idot_k w_k - w_k x I_k w_k]`, Kane's equations read

    sum_k Z_k^T (G_k a_k - f_k) = Q.

The tree relation of the partial velocities (kanemb.kernels.kinematics),
`Z_k = X_k Z_p + S_k E_k` with `X_k [v; w] = [v + w x l_k; w]`, `l_k = r_k - r_p` and `S_k` the
joint's own columns of `[V_k; Omega_k]`, gives `a_k = X_k a_p + S_k udot_k + c_k` with
`c_k = acc_r,k - X_k acc_r,p`, and the sum over k folds from the leaves to the root: Featherstone's
articulated-body algorithm (Rigid Body Dynamics Algorithms, 2008, ch. 7) in CM-based, inertial
components. Per link, backwards:

    U = IA S,  D = S^T U,  u = Q_j - S^T pA
    IA_p += X^T (IA - U D^-1 U^T) X,   pA_p += X^T (pA + (IA - U D^-1 U^T) c + U D^-1 u)

starting from IA = G_k, pA = -f_k; then forwards `a' = X a_p + c`, `udot_j = D^-1 (u - U^T a')`,
`a_k = a' + S udot_j`. A locked speed has its column of S removed (its row of D is the identity and
its udot is 0), as the dense path replaces its row and column by the identity. A link without mass
and without apparent mass contributes nothing, in both paths. The work is linear in the number of
links (6x6 algebra per link), and it reads only the joint columns S_k of Omega and V, which the
kinematics of the right-hand side form in O(links) (kanemb.kernels.kinematics, full=False).

`aba` takes plain arrays and a flat float workspace `W` of at least `workspace_size(nl)` entries
(no allocation in the kernel). Per speed it uses three rows of the Data arrays as scratch: `U` (nu, 6)
for IA S, `Lf` (nu, 6) for the Cholesky factor of each joint's D, `uj` (nu) for u.

>>> import kanemb as kb, numpy as np
>>> from kanemb.model.paths import solve_udot  # the recursive path forced, from the model layer
>>> s = kb.System("pendulum")
>>> s.add_body(kb.Body("bob", mass=1.0, inertia=[1e-3, 1e-3, 1e-3], cm=[0.0, 0.0, -1.0]))
>>> s.add_joint(kb.Joint("pin", type="revolute", parent="world", child="bob", axis=[0, 1, 0]))
>>> s.add_force(kb.forces.Gravity("g"))
>>> m = s.compile()
>>> x = m.initial_state(); x[0] = 0.3
>>> bool(np.allclose(solve_udot(m, 0.0, x), m.udot(0.0, x), rtol=1e-13, atol=0.0))
True
"""

from __future__ import annotations

import math

from kanemb.kernels.jit import kernel
from kanemb.kernels.rotation import load33, rotate_tensor33

_PER_LINK = 42  # IA (6x6, row-major) then pA (6), later the link's spatial acceleration a (6)
_SCRATCH = 72  # Y = Lc^-1 U^T (up to 6x6) and the projected inertia IA - U D^-1 U^T (6x6)


@kernel
def workspace_size(nl):
    """Number of floats `aba` needs in W for nl links."""
    return _PER_LINK * nl + _SCRATCH


@kernel
def idot_w(r00, r01, r02, r10, r11, r12, r20, r21, r22, Idot, w0, w1, w2):
    """Idot_N w = R (Idot (R^T w)) for a body-axes inertia rate Idot (3, 3) [kg m^2/s] and an
    inertial w: zero without work when Idot is zero (a body whose mass does not change)."""
    zero = True
    for i in range(3):
        for j in range(3):
            if Idot[i, j] != 0.0:
                zero = False
    if zero:
        return 0.0, 0.0, 0.0
    b0 = r00 * w0 + r10 * w1 + r20 * w2
    b1 = r01 * w0 + r11 * w1 + r21 * w2
    b2 = r02 * w0 + r12 * w1 + r22 * w2
    y0 = Idot[0, 0] * b0 + Idot[0, 1] * b1 + Idot[0, 2] * b2
    y1 = Idot[1, 0] * b0 + Idot[1, 1] * b1 + Idot[1, 2] * b2
    y2 = Idot[2, 0] * b0 + Idot[2, 1] * b1 + Idot[2, 2] * b2
    return (
        r00 * y0 + r01 * y1 + r02 * y2,
        r10 * y0 + r11 * y1 + r12 * y2,
        r20 * y0 + r21 * y1 + r22 * y2,
    )


@kernel
def _any_locked(locked, ua, nj):
    for a in range(nj):
        if locked[ua + a]:
            return True
    return False


@kernel
def add_shifted(W, src, dst, l0, l1, l2):
    """W[dst] (6x6, row-major) += X^T W[src] X with X [v; w] = [v + w x l; w]
    (X^T [f; t] = [f; t + l x f]): in scalar locals, all loads before the stores. W[src] is not
    changed."""
    s00, s01, s02, s03, s04, s05 = W[src + 0], W[src + 1], W[src + 2], W[src + 3], W[src + 4], W[src + 5]
    s10, s11, s12, s13, s14, s15 = W[src + 6], W[src + 7], W[src + 8], W[src + 9], W[src + 10], W[src + 11]
    s20, s21, s22, s23, s24, s25 = (
        W[src + 12],
        W[src + 13],
        W[src + 14],
        W[src + 15],
        W[src + 16],
        W[src + 17],
    )
    s30, s31, s32, s33, s34, s35 = (
        W[src + 18],
        W[src + 19],
        W[src + 20],
        W[src + 21],
        W[src + 22],
        W[src + 23],
    )
    s40, s41, s42, s43, s44, s45 = (
        W[src + 24],
        W[src + 25],
        W[src + 26],
        W[src + 27],
        W[src + 28],
        W[src + 29],
    )
    s50, s51, s52, s53, s54, s55 = (
        W[src + 30],
        W[src + 31],
        W[src + 32],
        W[src + 33],
        W[src + 34],
        W[src + 35],
    )
    add_shifted_values(
        W,
        dst,
        l0,
        l1,
        l2,
        s00,
        s01,
        s02,
        s03,
        s04,
        s05,
        s10,
        s11,
        s12,
        s13,
        s14,
        s15,
        s20,
        s21,
        s22,
        s23,
        s24,
        s25,
        s30,
        s31,
        s32,
        s33,
        s34,
        s35,
        s40,
        s41,
        s42,
        s43,
        s44,
        s45,
        s50,
        s51,
        s52,
        s53,
        s54,
        s55,
    )


@kernel
def add_shifted_values(
    W,
    dst,
    l0,
    l1,
    l2,
    s00,
    s01,
    s02,
    s03,
    s04,
    s05,
    s10,
    s11,
    s12,
    s13,
    s14,
    s15,
    s20,
    s21,
    s22,
    s23,
    s24,
    s25,
    s30,
    s31,
    s32,
    s33,
    s34,
    s35,
    s40,
    s41,
    s42,
    s43,
    s44,
    s45,
    s50,
    s51,
    s52,
    s53,
    s54,
    s55,
):
    """W[dst] (6x6, row-major) += X^T S X for S given entry by entry (row-major), X as in
    `add_shifted`."""
    m03 = s03 - (s01 * l2 - s02 * l1)
    m04 = s04 - (s02 * l0 - s00 * l2)
    m05 = s05 - (s00 * l1 - s01 * l0)
    m13 = s13 - (s11 * l2 - s12 * l1)
    m14 = s14 - (s12 * l0 - s10 * l2)
    m15 = s15 - (s10 * l1 - s11 * l0)
    m23 = s23 - (s21 * l2 - s22 * l1)
    m24 = s24 - (s22 * l0 - s20 * l2)
    m25 = s25 - (s20 * l1 - s21 * l0)
    m33 = s33 - (s31 * l2 - s32 * l1)
    m34 = s34 - (s32 * l0 - s30 * l2)
    m35 = s35 - (s30 * l1 - s31 * l0)
    m43 = s43 - (s41 * l2 - s42 * l1)
    m44 = s44 - (s42 * l0 - s40 * l2)
    m45 = s45 - (s40 * l1 - s41 * l0)
    m53 = s53 - (s51 * l2 - s52 * l1)
    m54 = s54 - (s52 * l0 - s50 * l2)
    m55 = s55 - (s50 * l1 - s51 * l0)
    W[dst + 0] += s00
    W[dst + 1] += s01
    W[dst + 2] += s02
    W[dst + 3] += m03
    W[dst + 4] += m04
    W[dst + 5] += m05
    W[dst + 6] += s10
    W[dst + 7] += s11
    W[dst + 8] += s12
    W[dst + 9] += m13
    W[dst + 10] += m14
    W[dst + 11] += m15
    W[dst + 12] += s20
    W[dst + 13] += s21
    W[dst + 14] += s22
    W[dst + 15] += m23
    W[dst + 16] += m24
    W[dst + 17] += m25
    W[dst + 18] += s30 + (l1 * s20 - l2 * s10)
    W[dst + 24] += s40 + (l2 * s00 - l0 * s20)
    W[dst + 30] += s50 + (l0 * s10 - l1 * s00)
    W[dst + 19] += s31 + (l1 * s21 - l2 * s11)
    W[dst + 25] += s41 + (l2 * s01 - l0 * s21)
    W[dst + 31] += s51 + (l0 * s11 - l1 * s01)
    W[dst + 20] += s32 + (l1 * s22 - l2 * s12)
    W[dst + 26] += s42 + (l2 * s02 - l0 * s22)
    W[dst + 32] += s52 + (l0 * s12 - l1 * s02)
    W[dst + 21] += m33 + (l1 * m23 - l2 * m13)
    W[dst + 27] += m43 + (l2 * m03 - l0 * m23)
    W[dst + 33] += m53 + (l0 * m13 - l1 * m03)
    W[dst + 22] += m34 + (l1 * m24 - l2 * m14)
    W[dst + 28] += m44 + (l2 * m04 - l0 * m24)
    W[dst + 34] += m54 + (l0 * m14 - l1 * m04)
    W[dst + 23] += m35 + (l1 * m25 - l2 * m15)
    W[dst + 29] += m45 + (l2 * m05 - l0 * m25)
    W[dst + 35] += m55 + (l0 * m15 - l1 * m05)


@kernel
def aba(
    link_parent,
    link_uadr,
    link_nu,
    link_has_added,
    R,
    r,
    v,
    w,
    m_,
    Ib,
    Idot,
    mdot_,
    F,
    T,
    vexch,
    A,
    ar,
    alr,
    Om,
    Vp,
    Q,
    locked,
    udot,
    uj,
    U,
    Lf,
    Mdiag,
    W,
):
    """udot from the loads and kinematics in the Data arrays by the articulated-body recursion.

    Returns False when a joint's articulated inertia D is not positive definite (the same systems the
    dense factorisation rejects); Mdiag[a, a] receives D's diagonal for every speed a (1 for locked
    speeds), and on failure 0 for the speed found singular and 1 for all others, so that a caller
    can name its joint (kanemb.model.raise_singular reads that diagonal).
    """
    nl = link_parent.shape[0]
    ys = _PER_LINK * nl  # scratch: Y (6 rows of 6)
    ps = ys + 36  # scratch: projected inertia
    # 1. IA = G_k, pA = -f_k
    for k in range(nl):
        o = _PER_LINK * k
        m = m_[k]
        if m == 0.0 and not link_has_added[k]:
            for i in range(_PER_LINK):
                W[o + i] = 0.0
            continue
        R00, R01, R02, R10, R11, R12, R20, R21, R22 = load33(R, k)
        I00, I01, I02, I10, I11, I12, I20, I21, I22 = rotate_tensor33(
            R00, R01, R02, R10, R11, R12, R20, R21, R22, Ib[k]
        )
        w0, w1, w2 = w[k, 0], w[k, 1], w[k, 2]
        Iw0 = I00 * w0 + I01 * w1 + I02 * w2
        Iw1 = I10 * w0 + I11 * w1 + I12 * w2
        Iw2 = I20 * w0 + I21 * w1 + I22 * w2
        idw0, idw1, idw2 = idot_w(R00, R01, R02, R10, R11, R12, R20, R21, R22, Idot[k], w0, w1, w2)
        md = mdot_[k]
        W[o + 36] = -(F[k, 0] + md * (vexch[k, 0] - v[k, 0]))
        W[o + 37] = -(F[k, 1] + md * (vexch[k, 1] - v[k, 1]))
        W[o + 38] = -(F[k, 2] + md * (vexch[k, 2] - v[k, 2]))
        W[o + 39] = -(T[k, 0] - idw0 - (w1 * Iw2 - w2 * Iw1))
        W[o + 40] = -(T[k, 1] - idw1 - (w2 * Iw0 - w0 * Iw2))
        W[o + 41] = -(T[k, 2] - idw2 - (w0 * Iw1 - w1 * Iw0))
        for i in range(36):
            W[o + i] = 0.0
        W[o], W[o + 7], W[o + 14] = m, m, m
        W[o + 21], W[o + 22], W[o + 23] = I00, I01, I02
        W[o + 27], W[o + 28], W[o + 29] = I10, I11, I12
        W[o + 33], W[o + 34], W[o + 35] = I20, I21, I22
        if link_has_added[k]:
            for i in range(6):
                for j in range(6):
                    W[o + 6 * i + j] += A[k, i, j]
    # 2. leaves to root: project each joint out of its link's articulated inertia, pass on the rest
    for k in range(nl - 1, -1, -1):
        o = _PER_LINK * k
        nj = link_nu[k]
        ua = link_uadr[k]
        p = link_parent[k]
        c0, c1, c2 = ar[k, 0], ar[k, 1], ar[k, 2]
        c3, c4, c5 = alr[k, 0], alr[k, 1], alr[k, 2]
        l0 = l1 = l2 = 0.0
        if p >= 0:
            l0, l1, l2 = r[k, 0] - r[p, 0], r[k, 1] - r[p, 1], r[k, 2] - r[p, 2]
            b3, b4, b5 = alr[p, 0], alr[p, 1], alr[p, 2]
            c0 -= ar[p, 0] + (b4 * l2 - b5 * l1)
            c1 -= ar[p, 1] + (b5 * l0 - b3 * l2)
            c2 -= ar[p, 2] + (b3 * l1 - b4 * l0)
            c3 -= b3
            c4 -= b4
            c5 -= b5
        # Links of one to three unlocked speeds (revolute, prismatic; universal; ball) written out
        # whole in scalar locals, with the same operations in the same order as the general code
        # below (so the results are bit-identical to it): the articulated inertia is read from W
        # once, and U, D's factor, Y, z and the projected inertia never go through memory.
        if nj >= 1 and nj <= 3 and not _any_locked(locked, ua, nj):
            if nj == 1:
                a00, a01, a02, a03, a04, a05 = W[o + 0], W[o + 1], W[o + 2], W[o + 3], W[o + 4], W[o + 5]
                a10, a11, a12, a13, a14, a15 = W[o + 6], W[o + 7], W[o + 8], W[o + 9], W[o + 10], W[o + 11]
                a20, a21, a22, a23, a24, a25 = (
                    W[o + 12],
                    W[o + 13],
                    W[o + 14],
                    W[o + 15],
                    W[o + 16],
                    W[o + 17],
                )
                a30, a31, a32, a33, a34, a35 = (
                    W[o + 18],
                    W[o + 19],
                    W[o + 20],
                    W[o + 21],
                    W[o + 22],
                    W[o + 23],
                )
                a40, a41, a42, a43, a44, a45 = (
                    W[o + 24],
                    W[o + 25],
                    W[o + 26],
                    W[o + 27],
                    W[o + 28],
                    W[o + 29],
                )
                a50, a51, a52, a53, a54, a55 = (
                    W[o + 30],
                    W[o + 31],
                    W[o + 32],
                    W[o + 33],
                    W[o + 34],
                    W[o + 35],
                )
                s00, s01, s02 = Vp[k, 0, ua], Vp[k, 1, ua], Vp[k, 2, ua]
                s03, s04, s05 = Om[k, 0, ua], Om[k, 1, ua], Om[k, 2, ua]
                u00 = (a00 * s00 + a01 * s01 + a02 * s02) + (a03 * s03 + a04 * s04 + a05 * s05)
                u01 = (a10 * s00 + a11 * s01 + a12 * s02) + (a13 * s03 + a14 * s04 + a15 * s05)
                u02 = (a20 * s00 + a21 * s01 + a22 * s02) + (a23 * s03 + a24 * s04 + a25 * s05)
                u03 = (a30 * s00 + a31 * s01 + a32 * s02) + (a33 * s03 + a34 * s04 + a35 * s05)
                u04 = (a40 * s00 + a41 * s01 + a42 * s02) + (a43 * s03 + a44 * s04 + a45 * s05)
                u05 = (a50 * s00 + a51 * s01 + a52 * s02) + (a53 * s03 + a54 * s04 + a55 * s05)
                U[ua, 0], U[ua, 1], U[ua, 2], U[ua, 3], U[ua, 4], U[ua, 5] = u00, u01, u02, u03, u04, u05
                v0 = Q[ua] - (
                    (s00 * W[o + 36] + s01 * W[o + 37] + s02 * W[o + 38])
                    + (s03 * W[o + 39] + s04 * W[o + 40] + s05 * W[o + 41])
                )
                uj[ua] = v0
                d00 = (s00 * u00 + s01 * u01) + ((s02 * u02 + s03 * u03) + (s04 * u04 + s05 * u05))
                Mdiag[ua, ua] = d00
                g = d00
                if not g > 0.0:
                    for c in range(udot.shape[0]):
                        Mdiag[c, c] = 1.0
                    Mdiag[ua, ua] = 0.0
                    return False
                e00 = math.sqrt(g)
                Lf[ua, 0] = e00
                if p < 0:
                    continue
                y00 = u00 / e00
                y01 = u01 / e00
                y02 = u02 / e00
                y03 = u03 / e00
                y04 = u04 / e00
                y05 = u05 / e00
                z0 = v0 / e00
                udot[ua] = z0
                p00 = a00 - y00 * y00
                p01 = a01 - y00 * y01
                p02 = a02 - y00 * y02
                p03 = a03 - y00 * y03
                p04 = a04 - y00 * y04
                p05 = a05 - y00 * y05
                p10 = a10 - y01 * y00
                p11 = a11 - y01 * y01
                p12 = a12 - y01 * y02
                p13 = a13 - y01 * y03
                p14 = a14 - y01 * y04
                p15 = a15 - y01 * y05
                p20 = a20 - y02 * y00
                p21 = a21 - y02 * y01
                p22 = a22 - y02 * y02
                p23 = a23 - y02 * y03
                p24 = a24 - y02 * y04
                p25 = a25 - y02 * y05
                p30 = a30 - y03 * y00
                p31 = a31 - y03 * y01
                p32 = a32 - y03 * y02
                p33 = a33 - y03 * y03
                p34 = a34 - y03 * y04
                p35 = a35 - y03 * y05
                p40 = a40 - y04 * y00
                p41 = a41 - y04 * y01
                p42 = a42 - y04 * y02
                p43 = a43 - y04 * y03
                p44 = a44 - y04 * y04
                p45 = a45 - y04 * y05
                p50 = a50 - y05 * y00
                p51 = a51 - y05 * y01
                p52 = a52 - y05 * y02
                p53 = a53 - y05 * y03
                p54 = a54 - y05 * y04
                p55 = a55 - y05 * y05
                q0 = ((p00 * c0 + p01 * c1 + p02 * c2) + (p03 * c3 + p04 * c4 + p05 * c5)) + y00 * z0
                q1 = ((p10 * c0 + p11 * c1 + p12 * c2) + (p13 * c3 + p14 * c4 + p15 * c5)) + y01 * z0
                q2 = ((p20 * c0 + p21 * c1 + p22 * c2) + (p23 * c3 + p24 * c4 + p25 * c5)) + y02 * z0
                q3 = ((p30 * c0 + p31 * c1 + p32 * c2) + (p33 * c3 + p34 * c4 + p35 * c5)) + y03 * z0
                q4 = ((p40 * c0 + p41 * c1 + p42 * c2) + (p43 * c3 + p44 * c4 + p45 * c5)) + y04 * z0
                q5 = ((p50 * c0 + p51 * c1 + p52 * c2) + (p53 * c3 + p54 * c4 + p55 * c5)) + y05 * z0
            elif nj == 2:
                a00, a01, a02, a03, a04, a05 = W[o + 0], W[o + 1], W[o + 2], W[o + 3], W[o + 4], W[o + 5]
                a10, a11, a12, a13, a14, a15 = W[o + 6], W[o + 7], W[o + 8], W[o + 9], W[o + 10], W[o + 11]
                a20, a21, a22, a23, a24, a25 = (
                    W[o + 12],
                    W[o + 13],
                    W[o + 14],
                    W[o + 15],
                    W[o + 16],
                    W[o + 17],
                )
                a30, a31, a32, a33, a34, a35 = (
                    W[o + 18],
                    W[o + 19],
                    W[o + 20],
                    W[o + 21],
                    W[o + 22],
                    W[o + 23],
                )
                a40, a41, a42, a43, a44, a45 = (
                    W[o + 24],
                    W[o + 25],
                    W[o + 26],
                    W[o + 27],
                    W[o + 28],
                    W[o + 29],
                )
                a50, a51, a52, a53, a54, a55 = (
                    W[o + 30],
                    W[o + 31],
                    W[o + 32],
                    W[o + 33],
                    W[o + 34],
                    W[o + 35],
                )
                s00, s01, s02 = Vp[k, 0, ua], Vp[k, 1, ua], Vp[k, 2, ua]
                s03, s04, s05 = Om[k, 0, ua], Om[k, 1, ua], Om[k, 2, ua]
                u00 = (a00 * s00 + a01 * s01 + a02 * s02) + (a03 * s03 + a04 * s04 + a05 * s05)
                u01 = (a10 * s00 + a11 * s01 + a12 * s02) + (a13 * s03 + a14 * s04 + a15 * s05)
                u02 = (a20 * s00 + a21 * s01 + a22 * s02) + (a23 * s03 + a24 * s04 + a25 * s05)
                u03 = (a30 * s00 + a31 * s01 + a32 * s02) + (a33 * s03 + a34 * s04 + a35 * s05)
                u04 = (a40 * s00 + a41 * s01 + a42 * s02) + (a43 * s03 + a44 * s04 + a45 * s05)
                u05 = (a50 * s00 + a51 * s01 + a52 * s02) + (a53 * s03 + a54 * s04 + a55 * s05)
                U[ua, 0], U[ua, 1], U[ua, 2], U[ua, 3], U[ua, 4], U[ua, 5] = u00, u01, u02, u03, u04, u05
                v0 = Q[ua] - (
                    (s00 * W[o + 36] + s01 * W[o + 37] + s02 * W[o + 38])
                    + (s03 * W[o + 39] + s04 * W[o + 40] + s05 * W[o + 41])
                )
                uj[ua] = v0
                s10, s11, s12 = Vp[k, 0, ua + 1], Vp[k, 1, ua + 1], Vp[k, 2, ua + 1]
                s13, s14, s15 = Om[k, 0, ua + 1], Om[k, 1, ua + 1], Om[k, 2, ua + 1]
                u10 = (a00 * s10 + a01 * s11 + a02 * s12) + (a03 * s13 + a04 * s14 + a05 * s15)
                u11 = (a10 * s10 + a11 * s11 + a12 * s12) + (a13 * s13 + a14 * s14 + a15 * s15)
                u12 = (a20 * s10 + a21 * s11 + a22 * s12) + (a23 * s13 + a24 * s14 + a25 * s15)
                u13 = (a30 * s10 + a31 * s11 + a32 * s12) + (a33 * s13 + a34 * s14 + a35 * s15)
                u14 = (a40 * s10 + a41 * s11 + a42 * s12) + (a43 * s13 + a44 * s14 + a45 * s15)
                u15 = (a50 * s10 + a51 * s11 + a52 * s12) + (a53 * s13 + a54 * s14 + a55 * s15)
                U[ua + 1, 0], U[ua + 1, 1], U[ua + 1, 2], U[ua + 1, 3], U[ua + 1, 4], U[ua + 1, 5] = (
                    u10,
                    u11,
                    u12,
                    u13,
                    u14,
                    u15,
                )
                v1 = Q[ua + 1] - (
                    (s10 * W[o + 36] + s11 * W[o + 37] + s12 * W[o + 38])
                    + (s13 * W[o + 39] + s14 * W[o + 40] + s15 * W[o + 41])
                )
                uj[ua + 1] = v1
                d00 = (s00 * u00 + s01 * u01) + ((s02 * u02 + s03 * u03) + (s04 * u04 + s05 * u05))
                Mdiag[ua, ua] = d00
                d10 = (s10 * u00 + s11 * u01) + ((s12 * u02 + s13 * u03) + (s14 * u04 + s15 * u05))
                d11 = (s10 * u10 + s11 * u11) + ((s12 * u12 + s13 * u13) + (s14 * u14 + s15 * u15))
                Mdiag[ua + 1, ua + 1] = d11
                g = d00
                if not g > 0.0:
                    for c in range(udot.shape[0]):
                        Mdiag[c, c] = 1.0
                    Mdiag[ua, ua] = 0.0
                    return False
                e00 = math.sqrt(g)
                e10 = (d10) / e00
                g = (d11) - e10 * e10
                if not g > 0.0:
                    for c in range(udot.shape[0]):
                        Mdiag[c, c] = 1.0
                    Mdiag[ua + 1, ua + 1] = 0.0
                    return False
                e11 = math.sqrt(g)
                Lf[ua, 0] = e00
                Lf[ua + 1, 0] = e10
                Lf[ua + 1, 1] = e11
                if p < 0:
                    continue
                y00 = u00 / e00
                y01 = u01 / e00
                y02 = u02 / e00
                y03 = u03 / e00
                y04 = u04 / e00
                y05 = u05 / e00
                z0 = v0 / e00
                udot[ua] = z0
                y10 = ((u10) - e10 * y00) / e11
                y11 = ((u11) - e10 * y01) / e11
                y12 = ((u12) - e10 * y02) / e11
                y13 = ((u13) - e10 * y03) / e11
                y14 = ((u14) - e10 * y04) / e11
                y15 = ((u15) - e10 * y05) / e11
                z1 = ((v1) - e10 * z0) / e11
                udot[ua + 1] = z1
                p00 = (a00 - y00 * y00) - y10 * y10
                p01 = (a01 - y00 * y01) - y10 * y11
                p02 = (a02 - y00 * y02) - y10 * y12
                p03 = (a03 - y00 * y03) - y10 * y13
                p04 = (a04 - y00 * y04) - y10 * y14
                p05 = (a05 - y00 * y05) - y10 * y15
                p10 = (a10 - y01 * y00) - y11 * y10
                p11 = (a11 - y01 * y01) - y11 * y11
                p12 = (a12 - y01 * y02) - y11 * y12
                p13 = (a13 - y01 * y03) - y11 * y13
                p14 = (a14 - y01 * y04) - y11 * y14
                p15 = (a15 - y01 * y05) - y11 * y15
                p20 = (a20 - y02 * y00) - y12 * y10
                p21 = (a21 - y02 * y01) - y12 * y11
                p22 = (a22 - y02 * y02) - y12 * y12
                p23 = (a23 - y02 * y03) - y12 * y13
                p24 = (a24 - y02 * y04) - y12 * y14
                p25 = (a25 - y02 * y05) - y12 * y15
                p30 = (a30 - y03 * y00) - y13 * y10
                p31 = (a31 - y03 * y01) - y13 * y11
                p32 = (a32 - y03 * y02) - y13 * y12
                p33 = (a33 - y03 * y03) - y13 * y13
                p34 = (a34 - y03 * y04) - y13 * y14
                p35 = (a35 - y03 * y05) - y13 * y15
                p40 = (a40 - y04 * y00) - y14 * y10
                p41 = (a41 - y04 * y01) - y14 * y11
                p42 = (a42 - y04 * y02) - y14 * y12
                p43 = (a43 - y04 * y03) - y14 * y13
                p44 = (a44 - y04 * y04) - y14 * y14
                p45 = (a45 - y04 * y05) - y14 * y15
                p50 = (a50 - y05 * y00) - y15 * y10
                p51 = (a51 - y05 * y01) - y15 * y11
                p52 = (a52 - y05 * y02) - y15 * y12
                p53 = (a53 - y05 * y03) - y15 * y13
                p54 = (a54 - y05 * y04) - y15 * y14
                p55 = (a55 - y05 * y05) - y15 * y15
                q0 = (
                    ((p00 * c0 + p01 * c1 + p02 * c2) + (p03 * c3 + p04 * c4 + p05 * c5)) + y00 * z0
                ) + y10 * z1
                q1 = (
                    ((p10 * c0 + p11 * c1 + p12 * c2) + (p13 * c3 + p14 * c4 + p15 * c5)) + y01 * z0
                ) + y11 * z1
                q2 = (
                    ((p20 * c0 + p21 * c1 + p22 * c2) + (p23 * c3 + p24 * c4 + p25 * c5)) + y02 * z0
                ) + y12 * z1
                q3 = (
                    ((p30 * c0 + p31 * c1 + p32 * c2) + (p33 * c3 + p34 * c4 + p35 * c5)) + y03 * z0
                ) + y13 * z1
                q4 = (
                    ((p40 * c0 + p41 * c1 + p42 * c2) + (p43 * c3 + p44 * c4 + p45 * c5)) + y04 * z0
                ) + y14 * z1
                q5 = (
                    ((p50 * c0 + p51 * c1 + p52 * c2) + (p53 * c3 + p54 * c4 + p55 * c5)) + y05 * z0
                ) + y15 * z1
            else:
                a00, a01, a02, a03, a04, a05 = W[o + 0], W[o + 1], W[o + 2], W[o + 3], W[o + 4], W[o + 5]
                a10, a11, a12, a13, a14, a15 = W[o + 6], W[o + 7], W[o + 8], W[o + 9], W[o + 10], W[o + 11]
                a20, a21, a22, a23, a24, a25 = (
                    W[o + 12],
                    W[o + 13],
                    W[o + 14],
                    W[o + 15],
                    W[o + 16],
                    W[o + 17],
                )
                a30, a31, a32, a33, a34, a35 = (
                    W[o + 18],
                    W[o + 19],
                    W[o + 20],
                    W[o + 21],
                    W[o + 22],
                    W[o + 23],
                )
                a40, a41, a42, a43, a44, a45 = (
                    W[o + 24],
                    W[o + 25],
                    W[o + 26],
                    W[o + 27],
                    W[o + 28],
                    W[o + 29],
                )
                a50, a51, a52, a53, a54, a55 = (
                    W[o + 30],
                    W[o + 31],
                    W[o + 32],
                    W[o + 33],
                    W[o + 34],
                    W[o + 35],
                )
                s00, s01, s02 = Vp[k, 0, ua], Vp[k, 1, ua], Vp[k, 2, ua]
                s03, s04, s05 = Om[k, 0, ua], Om[k, 1, ua], Om[k, 2, ua]
                u00 = (a00 * s00 + a01 * s01 + a02 * s02) + (a03 * s03 + a04 * s04 + a05 * s05)
                u01 = (a10 * s00 + a11 * s01 + a12 * s02) + (a13 * s03 + a14 * s04 + a15 * s05)
                u02 = (a20 * s00 + a21 * s01 + a22 * s02) + (a23 * s03 + a24 * s04 + a25 * s05)
                u03 = (a30 * s00 + a31 * s01 + a32 * s02) + (a33 * s03 + a34 * s04 + a35 * s05)
                u04 = (a40 * s00 + a41 * s01 + a42 * s02) + (a43 * s03 + a44 * s04 + a45 * s05)
                u05 = (a50 * s00 + a51 * s01 + a52 * s02) + (a53 * s03 + a54 * s04 + a55 * s05)
                U[ua, 0], U[ua, 1], U[ua, 2], U[ua, 3], U[ua, 4], U[ua, 5] = u00, u01, u02, u03, u04, u05
                v0 = Q[ua] - (
                    (s00 * W[o + 36] + s01 * W[o + 37] + s02 * W[o + 38])
                    + (s03 * W[o + 39] + s04 * W[o + 40] + s05 * W[o + 41])
                )
                uj[ua] = v0
                s10, s11, s12 = Vp[k, 0, ua + 1], Vp[k, 1, ua + 1], Vp[k, 2, ua + 1]
                s13, s14, s15 = Om[k, 0, ua + 1], Om[k, 1, ua + 1], Om[k, 2, ua + 1]
                u10 = (a00 * s10 + a01 * s11 + a02 * s12) + (a03 * s13 + a04 * s14 + a05 * s15)
                u11 = (a10 * s10 + a11 * s11 + a12 * s12) + (a13 * s13 + a14 * s14 + a15 * s15)
                u12 = (a20 * s10 + a21 * s11 + a22 * s12) + (a23 * s13 + a24 * s14 + a25 * s15)
                u13 = (a30 * s10 + a31 * s11 + a32 * s12) + (a33 * s13 + a34 * s14 + a35 * s15)
                u14 = (a40 * s10 + a41 * s11 + a42 * s12) + (a43 * s13 + a44 * s14 + a45 * s15)
                u15 = (a50 * s10 + a51 * s11 + a52 * s12) + (a53 * s13 + a54 * s14 + a55 * s15)
                U[ua + 1, 0], U[ua + 1, 1], U[ua + 1, 2], U[ua + 1, 3], U[ua + 1, 4], U[ua + 1, 5] = (
                    u10,
                    u11,
                    u12,
                    u13,
                    u14,
                    u15,
                )
                v1 = Q[ua + 1] - (
                    (s10 * W[o + 36] + s11 * W[o + 37] + s12 * W[o + 38])
                    + (s13 * W[o + 39] + s14 * W[o + 40] + s15 * W[o + 41])
                )
                uj[ua + 1] = v1
                s20, s21, s22 = Vp[k, 0, ua + 2], Vp[k, 1, ua + 2], Vp[k, 2, ua + 2]
                s23, s24, s25 = Om[k, 0, ua + 2], Om[k, 1, ua + 2], Om[k, 2, ua + 2]
                u20 = (a00 * s20 + a01 * s21 + a02 * s22) + (a03 * s23 + a04 * s24 + a05 * s25)
                u21 = (a10 * s20 + a11 * s21 + a12 * s22) + (a13 * s23 + a14 * s24 + a15 * s25)
                u22 = (a20 * s20 + a21 * s21 + a22 * s22) + (a23 * s23 + a24 * s24 + a25 * s25)
                u23 = (a30 * s20 + a31 * s21 + a32 * s22) + (a33 * s23 + a34 * s24 + a35 * s25)
                u24 = (a40 * s20 + a41 * s21 + a42 * s22) + (a43 * s23 + a44 * s24 + a45 * s25)
                u25 = (a50 * s20 + a51 * s21 + a52 * s22) + (a53 * s23 + a54 * s24 + a55 * s25)
                U[ua + 2, 0], U[ua + 2, 1], U[ua + 2, 2], U[ua + 2, 3], U[ua + 2, 4], U[ua + 2, 5] = (
                    u20,
                    u21,
                    u22,
                    u23,
                    u24,
                    u25,
                )
                v2 = Q[ua + 2] - (
                    (s20 * W[o + 36] + s21 * W[o + 37] + s22 * W[o + 38])
                    + (s23 * W[o + 39] + s24 * W[o + 40] + s25 * W[o + 41])
                )
                uj[ua + 2] = v2
                d00 = (s00 * u00 + s01 * u01) + ((s02 * u02 + s03 * u03) + (s04 * u04 + s05 * u05))
                Mdiag[ua, ua] = d00
                d10 = (s10 * u00 + s11 * u01) + ((s12 * u02 + s13 * u03) + (s14 * u04 + s15 * u05))
                d11 = (s10 * u10 + s11 * u11) + ((s12 * u12 + s13 * u13) + (s14 * u14 + s15 * u15))
                Mdiag[ua + 1, ua + 1] = d11
                d20 = (s20 * u00 + s21 * u01) + ((s22 * u02 + s23 * u03) + (s24 * u04 + s25 * u05))
                d21 = (s20 * u10 + s21 * u11) + ((s22 * u12 + s23 * u13) + (s24 * u14 + s25 * u15))
                d22 = (s20 * u20 + s21 * u21) + ((s22 * u22 + s23 * u23) + (s24 * u24 + s25 * u25))
                Mdiag[ua + 2, ua + 2] = d22
                g = d00
                if not g > 0.0:
                    for c in range(udot.shape[0]):
                        Mdiag[c, c] = 1.0
                    Mdiag[ua, ua] = 0.0
                    return False
                e00 = math.sqrt(g)
                e10 = (d10) / e00
                e20 = (d20) / e00
                g = (d11) - e10 * e10
                if not g > 0.0:
                    for c in range(udot.shape[0]):
                        Mdiag[c, c] = 1.0
                    Mdiag[ua + 1, ua + 1] = 0.0
                    return False
                e11 = math.sqrt(g)
                e21 = ((d21) - e20 * e10) / e11
                g = ((d22) - e20 * e20) - e21 * e21
                if not g > 0.0:
                    for c in range(udot.shape[0]):
                        Mdiag[c, c] = 1.0
                    Mdiag[ua + 2, ua + 2] = 0.0
                    return False
                e22 = math.sqrt(g)
                Lf[ua, 0] = e00
                Lf[ua + 1, 0] = e10
                Lf[ua + 1, 1] = e11
                Lf[ua + 2, 0] = e20
                Lf[ua + 2, 1] = e21
                Lf[ua + 2, 2] = e22
                if p < 0:
                    continue
                y00 = u00 / e00
                y01 = u01 / e00
                y02 = u02 / e00
                y03 = u03 / e00
                y04 = u04 / e00
                y05 = u05 / e00
                z0 = v0 / e00
                udot[ua] = z0
                y10 = ((u10) - e10 * y00) / e11
                y11 = ((u11) - e10 * y01) / e11
                y12 = ((u12) - e10 * y02) / e11
                y13 = ((u13) - e10 * y03) / e11
                y14 = ((u14) - e10 * y04) / e11
                y15 = ((u15) - e10 * y05) / e11
                z1 = ((v1) - e10 * z0) / e11
                udot[ua + 1] = z1
                y20 = (((u20) - e20 * y00) - e21 * y10) / e22
                y21 = (((u21) - e20 * y01) - e21 * y11) / e22
                y22 = (((u22) - e20 * y02) - e21 * y12) / e22
                y23 = (((u23) - e20 * y03) - e21 * y13) / e22
                y24 = (((u24) - e20 * y04) - e21 * y14) / e22
                y25 = (((u25) - e20 * y05) - e21 * y15) / e22
                z2 = (((v2) - e20 * z0) - e21 * z1) / e22
                udot[ua + 2] = z2
                p00 = ((a00 - y00 * y00) - y10 * y10) - y20 * y20
                p01 = ((a01 - y00 * y01) - y10 * y11) - y20 * y21
                p02 = ((a02 - y00 * y02) - y10 * y12) - y20 * y22
                p03 = ((a03 - y00 * y03) - y10 * y13) - y20 * y23
                p04 = ((a04 - y00 * y04) - y10 * y14) - y20 * y24
                p05 = ((a05 - y00 * y05) - y10 * y15) - y20 * y25
                p10 = ((a10 - y01 * y00) - y11 * y10) - y21 * y20
                p11 = ((a11 - y01 * y01) - y11 * y11) - y21 * y21
                p12 = ((a12 - y01 * y02) - y11 * y12) - y21 * y22
                p13 = ((a13 - y01 * y03) - y11 * y13) - y21 * y23
                p14 = ((a14 - y01 * y04) - y11 * y14) - y21 * y24
                p15 = ((a15 - y01 * y05) - y11 * y15) - y21 * y25
                p20 = ((a20 - y02 * y00) - y12 * y10) - y22 * y20
                p21 = ((a21 - y02 * y01) - y12 * y11) - y22 * y21
                p22 = ((a22 - y02 * y02) - y12 * y12) - y22 * y22
                p23 = ((a23 - y02 * y03) - y12 * y13) - y22 * y23
                p24 = ((a24 - y02 * y04) - y12 * y14) - y22 * y24
                p25 = ((a25 - y02 * y05) - y12 * y15) - y22 * y25
                p30 = ((a30 - y03 * y00) - y13 * y10) - y23 * y20
                p31 = ((a31 - y03 * y01) - y13 * y11) - y23 * y21
                p32 = ((a32 - y03 * y02) - y13 * y12) - y23 * y22
                p33 = ((a33 - y03 * y03) - y13 * y13) - y23 * y23
                p34 = ((a34 - y03 * y04) - y13 * y14) - y23 * y24
                p35 = ((a35 - y03 * y05) - y13 * y15) - y23 * y25
                p40 = ((a40 - y04 * y00) - y14 * y10) - y24 * y20
                p41 = ((a41 - y04 * y01) - y14 * y11) - y24 * y21
                p42 = ((a42 - y04 * y02) - y14 * y12) - y24 * y22
                p43 = ((a43 - y04 * y03) - y14 * y13) - y24 * y23
                p44 = ((a44 - y04 * y04) - y14 * y14) - y24 * y24
                p45 = ((a45 - y04 * y05) - y14 * y15) - y24 * y25
                p50 = ((a50 - y05 * y00) - y15 * y10) - y25 * y20
                p51 = ((a51 - y05 * y01) - y15 * y11) - y25 * y21
                p52 = ((a52 - y05 * y02) - y15 * y12) - y25 * y22
                p53 = ((a53 - y05 * y03) - y15 * y13) - y25 * y23
                p54 = ((a54 - y05 * y04) - y15 * y14) - y25 * y24
                p55 = ((a55 - y05 * y05) - y15 * y15) - y25 * y25
                q0 = (
                    (((p00 * c0 + p01 * c1 + p02 * c2) + (p03 * c3 + p04 * c4 + p05 * c5)) + y00 * z0)
                    + y10 * z1
                ) + y20 * z2
                q1 = (
                    (((p10 * c0 + p11 * c1 + p12 * c2) + (p13 * c3 + p14 * c4 + p15 * c5)) + y01 * z0)
                    + y11 * z1
                ) + y21 * z2
                q2 = (
                    (((p20 * c0 + p21 * c1 + p22 * c2) + (p23 * c3 + p24 * c4 + p25 * c5)) + y02 * z0)
                    + y12 * z1
                ) + y22 * z2
                q3 = (
                    (((p30 * c0 + p31 * c1 + p32 * c2) + (p33 * c3 + p34 * c4 + p35 * c5)) + y03 * z0)
                    + y13 * z1
                ) + y23 * z2
                q4 = (
                    (((p40 * c0 + p41 * c1 + p42 * c2) + (p43 * c3 + p44 * c4 + p45 * c5)) + y04 * z0)
                    + y14 * z1
                ) + y24 * z2
                q5 = (
                    (((p50 * c0 + p51 * c1 + p52 * c2) + (p53 * c3 + p54 * c4 + p55 * c5)) + y05 * z0)
                    + y15 * z1
                ) + y25 * z2
            po = _PER_LINK * p
            f0 = W[o + 36] + q0
            f1 = W[o + 37] + q1
            f2 = W[o + 38] + q2
            W[po + 36] += f0
            W[po + 37] += f1
            W[po + 38] += f2
            W[po + 39] += (W[o + 39] + q3) + (l1 * f2 - l2 * f1)
            W[po + 40] += (W[o + 40] + q4) + (l2 * f0 - l0 * f2)
            W[po + 41] += (W[o + 41] + q5) + (l0 * f1 - l1 * f0)
            add_shifted_values(
                W,
                po,
                l0,
                l1,
                l2,
                p00,
                p01,
                p02,
                p03,
                p04,
                p05,
                p10,
                p11,
                p12,
                p13,
                p14,
                p15,
                p20,
                p21,
                p22,
                p23,
                p24,
                p25,
                p30,
                p31,
                p32,
                p33,
                p34,
                p35,
                p40,
                p41,
                p42,
                p43,
                p44,
                p45,
                p50,
                p51,
                p52,
                p53,
                p54,
                p55,
            )
            continue

        # A free root (six unlocked speeds, no parent) written out in the same way: U, D and its
        # factor in scalar locals, stored for the forward pass (the general loops cost about a
        # fifth of the recursion of the rigid 12-DoF chain).
        if nj == 6 and p < 0 and not _any_locked(locked, ua, nj):
            a00, a01, a02, a03, a04, a05 = W[o + 0], W[o + 1], W[o + 2], W[o + 3], W[o + 4], W[o + 5]
            a10, a11, a12, a13, a14, a15 = W[o + 6], W[o + 7], W[o + 8], W[o + 9], W[o + 10], W[o + 11]
            a20, a21, a22, a23, a24, a25 = W[o + 12], W[o + 13], W[o + 14], W[o + 15], W[o + 16], W[o + 17]
            a30, a31, a32, a33, a34, a35 = W[o + 18], W[o + 19], W[o + 20], W[o + 21], W[o + 22], W[o + 23]
            a40, a41, a42, a43, a44, a45 = W[o + 24], W[o + 25], W[o + 26], W[o + 27], W[o + 28], W[o + 29]
            a50, a51, a52, a53, a54, a55 = W[o + 30], W[o + 31], W[o + 32], W[o + 33], W[o + 34], W[o + 35]
            s00, s01, s02 = Vp[k, 0, ua], Vp[k, 1, ua], Vp[k, 2, ua]
            s03, s04, s05 = Om[k, 0, ua], Om[k, 1, ua], Om[k, 2, ua]
            u00 = (a00 * s00 + a01 * s01 + a02 * s02) + (a03 * s03 + a04 * s04 + a05 * s05)
            u01 = (a10 * s00 + a11 * s01 + a12 * s02) + (a13 * s03 + a14 * s04 + a15 * s05)
            u02 = (a20 * s00 + a21 * s01 + a22 * s02) + (a23 * s03 + a24 * s04 + a25 * s05)
            u03 = (a30 * s00 + a31 * s01 + a32 * s02) + (a33 * s03 + a34 * s04 + a35 * s05)
            u04 = (a40 * s00 + a41 * s01 + a42 * s02) + (a43 * s03 + a44 * s04 + a45 * s05)
            u05 = (a50 * s00 + a51 * s01 + a52 * s02) + (a53 * s03 + a54 * s04 + a55 * s05)
            U[ua, 0], U[ua, 1], U[ua, 2], U[ua, 3], U[ua, 4], U[ua, 5] = u00, u01, u02, u03, u04, u05
            v0 = Q[ua] - (
                (s00 * W[o + 36] + s01 * W[o + 37] + s02 * W[o + 38])
                + (s03 * W[o + 39] + s04 * W[o + 40] + s05 * W[o + 41])
            )
            uj[ua] = v0
            s10, s11, s12 = Vp[k, 0, ua + 1], Vp[k, 1, ua + 1], Vp[k, 2, ua + 1]
            s13, s14, s15 = Om[k, 0, ua + 1], Om[k, 1, ua + 1], Om[k, 2, ua + 1]
            u10 = (a00 * s10 + a01 * s11 + a02 * s12) + (a03 * s13 + a04 * s14 + a05 * s15)
            u11 = (a10 * s10 + a11 * s11 + a12 * s12) + (a13 * s13 + a14 * s14 + a15 * s15)
            u12 = (a20 * s10 + a21 * s11 + a22 * s12) + (a23 * s13 + a24 * s14 + a25 * s15)
            u13 = (a30 * s10 + a31 * s11 + a32 * s12) + (a33 * s13 + a34 * s14 + a35 * s15)
            u14 = (a40 * s10 + a41 * s11 + a42 * s12) + (a43 * s13 + a44 * s14 + a45 * s15)
            u15 = (a50 * s10 + a51 * s11 + a52 * s12) + (a53 * s13 + a54 * s14 + a55 * s15)
            U[ua + 1, 0], U[ua + 1, 1], U[ua + 1, 2], U[ua + 1, 3], U[ua + 1, 4], U[ua + 1, 5] = (
                u10,
                u11,
                u12,
                u13,
                u14,
                u15,
            )
            v1 = Q[ua + 1] - (
                (s10 * W[o + 36] + s11 * W[o + 37] + s12 * W[o + 38])
                + (s13 * W[o + 39] + s14 * W[o + 40] + s15 * W[o + 41])
            )
            uj[ua + 1] = v1
            s20, s21, s22 = Vp[k, 0, ua + 2], Vp[k, 1, ua + 2], Vp[k, 2, ua + 2]
            s23, s24, s25 = Om[k, 0, ua + 2], Om[k, 1, ua + 2], Om[k, 2, ua + 2]
            u20 = (a00 * s20 + a01 * s21 + a02 * s22) + (a03 * s23 + a04 * s24 + a05 * s25)
            u21 = (a10 * s20 + a11 * s21 + a12 * s22) + (a13 * s23 + a14 * s24 + a15 * s25)
            u22 = (a20 * s20 + a21 * s21 + a22 * s22) + (a23 * s23 + a24 * s24 + a25 * s25)
            u23 = (a30 * s20 + a31 * s21 + a32 * s22) + (a33 * s23 + a34 * s24 + a35 * s25)
            u24 = (a40 * s20 + a41 * s21 + a42 * s22) + (a43 * s23 + a44 * s24 + a45 * s25)
            u25 = (a50 * s20 + a51 * s21 + a52 * s22) + (a53 * s23 + a54 * s24 + a55 * s25)
            U[ua + 2, 0], U[ua + 2, 1], U[ua + 2, 2], U[ua + 2, 3], U[ua + 2, 4], U[ua + 2, 5] = (
                u20,
                u21,
                u22,
                u23,
                u24,
                u25,
            )
            v2 = Q[ua + 2] - (
                (s20 * W[o + 36] + s21 * W[o + 37] + s22 * W[o + 38])
                + (s23 * W[o + 39] + s24 * W[o + 40] + s25 * W[o + 41])
            )
            uj[ua + 2] = v2
            s30, s31, s32 = Vp[k, 0, ua + 3], Vp[k, 1, ua + 3], Vp[k, 2, ua + 3]
            s33, s34, s35 = Om[k, 0, ua + 3], Om[k, 1, ua + 3], Om[k, 2, ua + 3]
            u30 = (a00 * s30 + a01 * s31 + a02 * s32) + (a03 * s33 + a04 * s34 + a05 * s35)
            u31 = (a10 * s30 + a11 * s31 + a12 * s32) + (a13 * s33 + a14 * s34 + a15 * s35)
            u32 = (a20 * s30 + a21 * s31 + a22 * s32) + (a23 * s33 + a24 * s34 + a25 * s35)
            u33 = (a30 * s30 + a31 * s31 + a32 * s32) + (a33 * s33 + a34 * s34 + a35 * s35)
            u34 = (a40 * s30 + a41 * s31 + a42 * s32) + (a43 * s33 + a44 * s34 + a45 * s35)
            u35 = (a50 * s30 + a51 * s31 + a52 * s32) + (a53 * s33 + a54 * s34 + a55 * s35)
            U[ua + 3, 0], U[ua + 3, 1], U[ua + 3, 2], U[ua + 3, 3], U[ua + 3, 4], U[ua + 3, 5] = (
                u30,
                u31,
                u32,
                u33,
                u34,
                u35,
            )
            v3 = Q[ua + 3] - (
                (s30 * W[o + 36] + s31 * W[o + 37] + s32 * W[o + 38])
                + (s33 * W[o + 39] + s34 * W[o + 40] + s35 * W[o + 41])
            )
            uj[ua + 3] = v3
            s40, s41, s42 = Vp[k, 0, ua + 4], Vp[k, 1, ua + 4], Vp[k, 2, ua + 4]
            s43, s44, s45 = Om[k, 0, ua + 4], Om[k, 1, ua + 4], Om[k, 2, ua + 4]
            u40 = (a00 * s40 + a01 * s41 + a02 * s42) + (a03 * s43 + a04 * s44 + a05 * s45)
            u41 = (a10 * s40 + a11 * s41 + a12 * s42) + (a13 * s43 + a14 * s44 + a15 * s45)
            u42 = (a20 * s40 + a21 * s41 + a22 * s42) + (a23 * s43 + a24 * s44 + a25 * s45)
            u43 = (a30 * s40 + a31 * s41 + a32 * s42) + (a33 * s43 + a34 * s44 + a35 * s45)
            u44 = (a40 * s40 + a41 * s41 + a42 * s42) + (a43 * s43 + a44 * s44 + a45 * s45)
            u45 = (a50 * s40 + a51 * s41 + a52 * s42) + (a53 * s43 + a54 * s44 + a55 * s45)
            U[ua + 4, 0], U[ua + 4, 1], U[ua + 4, 2], U[ua + 4, 3], U[ua + 4, 4], U[ua + 4, 5] = (
                u40,
                u41,
                u42,
                u43,
                u44,
                u45,
            )
            v4 = Q[ua + 4] - (
                (s40 * W[o + 36] + s41 * W[o + 37] + s42 * W[o + 38])
                + (s43 * W[o + 39] + s44 * W[o + 40] + s45 * W[o + 41])
            )
            uj[ua + 4] = v4
            s50, s51, s52 = Vp[k, 0, ua + 5], Vp[k, 1, ua + 5], Vp[k, 2, ua + 5]
            s53, s54, s55 = Om[k, 0, ua + 5], Om[k, 1, ua + 5], Om[k, 2, ua + 5]
            u50 = (a00 * s50 + a01 * s51 + a02 * s52) + (a03 * s53 + a04 * s54 + a05 * s55)
            u51 = (a10 * s50 + a11 * s51 + a12 * s52) + (a13 * s53 + a14 * s54 + a15 * s55)
            u52 = (a20 * s50 + a21 * s51 + a22 * s52) + (a23 * s53 + a24 * s54 + a25 * s55)
            u53 = (a30 * s50 + a31 * s51 + a32 * s52) + (a33 * s53 + a34 * s54 + a35 * s55)
            u54 = (a40 * s50 + a41 * s51 + a42 * s52) + (a43 * s53 + a44 * s54 + a45 * s55)
            u55 = (a50 * s50 + a51 * s51 + a52 * s52) + (a53 * s53 + a54 * s54 + a55 * s55)
            U[ua + 5, 0], U[ua + 5, 1], U[ua + 5, 2], U[ua + 5, 3], U[ua + 5, 4], U[ua + 5, 5] = (
                u50,
                u51,
                u52,
                u53,
                u54,
                u55,
            )
            v5 = Q[ua + 5] - (
                (s50 * W[o + 36] + s51 * W[o + 37] + s52 * W[o + 38])
                + (s53 * W[o + 39] + s54 * W[o + 40] + s55 * W[o + 41])
            )
            uj[ua + 5] = v5
            d00 = (s00 * u00 + s01 * u01) + ((s02 * u02 + s03 * u03) + (s04 * u04 + s05 * u05))
            Mdiag[ua, ua] = d00
            d10 = (s10 * u00 + s11 * u01) + ((s12 * u02 + s13 * u03) + (s14 * u04 + s15 * u05))
            d11 = (s10 * u10 + s11 * u11) + ((s12 * u12 + s13 * u13) + (s14 * u14 + s15 * u15))
            Mdiag[ua + 1, ua + 1] = d11
            d20 = (s20 * u00 + s21 * u01) + ((s22 * u02 + s23 * u03) + (s24 * u04 + s25 * u05))
            d21 = (s20 * u10 + s21 * u11) + ((s22 * u12 + s23 * u13) + (s24 * u14 + s25 * u15))
            d22 = (s20 * u20 + s21 * u21) + ((s22 * u22 + s23 * u23) + (s24 * u24 + s25 * u25))
            Mdiag[ua + 2, ua + 2] = d22
            d30 = (s30 * u00 + s31 * u01) + ((s32 * u02 + s33 * u03) + (s34 * u04 + s35 * u05))
            d31 = (s30 * u10 + s31 * u11) + ((s32 * u12 + s33 * u13) + (s34 * u14 + s35 * u15))
            d32 = (s30 * u20 + s31 * u21) + ((s32 * u22 + s33 * u23) + (s34 * u24 + s35 * u25))
            d33 = (s30 * u30 + s31 * u31) + ((s32 * u32 + s33 * u33) + (s34 * u34 + s35 * u35))
            Mdiag[ua + 3, ua + 3] = d33
            d40 = (s40 * u00 + s41 * u01) + ((s42 * u02 + s43 * u03) + (s44 * u04 + s45 * u05))
            d41 = (s40 * u10 + s41 * u11) + ((s42 * u12 + s43 * u13) + (s44 * u14 + s45 * u15))
            d42 = (s40 * u20 + s41 * u21) + ((s42 * u22 + s43 * u23) + (s44 * u24 + s45 * u25))
            d43 = (s40 * u30 + s41 * u31) + ((s42 * u32 + s43 * u33) + (s44 * u34 + s45 * u35))
            d44 = (s40 * u40 + s41 * u41) + ((s42 * u42 + s43 * u43) + (s44 * u44 + s45 * u45))
            Mdiag[ua + 4, ua + 4] = d44
            d50 = (s50 * u00 + s51 * u01) + ((s52 * u02 + s53 * u03) + (s54 * u04 + s55 * u05))
            d51 = (s50 * u10 + s51 * u11) + ((s52 * u12 + s53 * u13) + (s54 * u14 + s55 * u15))
            d52 = (s50 * u20 + s51 * u21) + ((s52 * u22 + s53 * u23) + (s54 * u24 + s55 * u25))
            d53 = (s50 * u30 + s51 * u31) + ((s52 * u32 + s53 * u33) + (s54 * u34 + s55 * u35))
            d54 = (s50 * u40 + s51 * u41) + ((s52 * u42 + s53 * u43) + (s54 * u44 + s55 * u45))
            d55 = (s50 * u50 + s51 * u51) + ((s52 * u52 + s53 * u53) + (s54 * u54 + s55 * u55))
            Mdiag[ua + 5, ua + 5] = d55
            g = d00
            if not g > 0.0:
                for c in range(udot.shape[0]):
                    Mdiag[c, c] = 1.0
                Mdiag[ua, ua] = 0.0
                return False
            e00 = math.sqrt(g)
            e10 = (d10) / e00
            e20 = (d20) / e00
            e30 = (d30) / e00
            e40 = (d40) / e00
            e50 = (d50) / e00
            g = (d11) - e10 * e10
            if not g > 0.0:
                for c in range(udot.shape[0]):
                    Mdiag[c, c] = 1.0
                Mdiag[ua + 1, ua + 1] = 0.0
                return False
            e11 = math.sqrt(g)
            e21 = ((d21) - e20 * e10) / e11
            e31 = ((d31) - e30 * e10) / e11
            e41 = ((d41) - e40 * e10) / e11
            e51 = ((d51) - e50 * e10) / e11
            g = ((d22) - e20 * e20) - e21 * e21
            if not g > 0.0:
                for c in range(udot.shape[0]):
                    Mdiag[c, c] = 1.0
                Mdiag[ua + 2, ua + 2] = 0.0
                return False
            e22 = math.sqrt(g)
            e32 = (((d32) - e30 * e20) - e31 * e21) / e22
            e42 = (((d42) - e40 * e20) - e41 * e21) / e22
            e52 = (((d52) - e50 * e20) - e51 * e21) / e22
            g = (((d33) - e30 * e30) - e31 * e31) - e32 * e32
            if not g > 0.0:
                for c in range(udot.shape[0]):
                    Mdiag[c, c] = 1.0
                Mdiag[ua + 3, ua + 3] = 0.0
                return False
            e33 = math.sqrt(g)
            e43 = ((((d43) - e40 * e30) - e41 * e31) - e42 * e32) / e33
            e53 = ((((d53) - e50 * e30) - e51 * e31) - e52 * e32) / e33
            g = ((((d44) - e40 * e40) - e41 * e41) - e42 * e42) - e43 * e43
            if not g > 0.0:
                for c in range(udot.shape[0]):
                    Mdiag[c, c] = 1.0
                Mdiag[ua + 4, ua + 4] = 0.0
                return False
            e44 = math.sqrt(g)
            e54 = (((((d54) - e50 * e40) - e51 * e41) - e52 * e42) - e53 * e43) / e44
            g = (((((d55) - e50 * e50) - e51 * e51) - e52 * e52) - e53 * e53) - e54 * e54
            if not g > 0.0:
                for c in range(udot.shape[0]):
                    Mdiag[c, c] = 1.0
                Mdiag[ua + 5, ua + 5] = 0.0
                return False
            e55 = math.sqrt(g)
            Lf[ua, 0] = e00
            Lf[ua + 1, 0] = e10
            Lf[ua + 1, 1] = e11
            Lf[ua + 2, 0] = e20
            Lf[ua + 2, 1] = e21
            Lf[ua + 2, 2] = e22
            Lf[ua + 3, 0] = e30
            Lf[ua + 3, 1] = e31
            Lf[ua + 3, 2] = e32
            Lf[ua + 3, 3] = e33
            Lf[ua + 4, 0] = e40
            Lf[ua + 4, 1] = e41
            Lf[ua + 4, 2] = e42
            Lf[ua + 4, 3] = e43
            Lf[ua + 4, 4] = e44
            Lf[ua + 5, 0] = e50
            Lf[ua + 5, 1] = e51
            Lf[ua + 5, 2] = e52
            Lf[ua + 5, 3] = e53
            Lf[ua + 5, 4] = e54
            Lf[ua + 5, 5] = e55
            continue
        # U = IA S, D = S^T U (lower triangle into Lf), u = Q - S^T pA; a locked column of S is zero
        for a in range(nj):
            col = ua + a
            if locked[col]:
                for i in range(6):
                    U[col, i] = 0.0
                uj[col] = 0.0
                continue
            s0, s1, s2 = Vp[k, 0, col], Vp[k, 1, col], Vp[k, 2, col]
            s3, s4, s5 = Om[k, 0, col], Om[k, 1, col], Om[k, 2, col]
            for i in range(6):
                U[col, i] = (W[o + 6 * i] * s0 + W[o + 6 * i + 1] * s1 + W[o + 6 * i + 2] * s2) + (
                    W[o + 6 * i + 3] * s3 + W[o + 6 * i + 4] * s4 + W[o + 6 * i + 5] * s5
                )
            uj[col] = Q[col] - (
                (s0 * W[o + 36] + s1 * W[o + 37] + s2 * W[o + 38])
                + (s3 * W[o + 39] + s4 * W[o + 40] + s5 * W[o + 41])
            )
        for a in range(nj):
            col = ua + a
            for b in range(a + 1):
                if locked[col] or locked[ua + b]:
                    Lf[col, b] = 1.0 if a == b else 0.0
                else:
                    Lf[col, b] = (Vp[k, 0, col] * U[ua + b, 0] + Vp[k, 1, col] * U[ua + b, 1]) + (
                        (Vp[k, 2, col] * U[ua + b, 2] + Om[k, 0, col] * U[ua + b, 3])
                        + (Om[k, 1, col] * U[ua + b, 4] + Om[k, 2, col] * U[ua + b, 5])
                    )
            Mdiag[col, col] = Lf[col, a]
        # Cholesky of D in place (nj <= 6)
        for a in range(nj):
            col = ua + a
            s = Lf[col, a]
            for b in range(a):
                s -= Lf[col, b] * Lf[col, b]
            if not s > 0.0:  # only this speed is marked: the others' diagonals are not all formed
                for c in range(udot.shape[0]):
                    Mdiag[c, c] = 1.0
                Mdiag[col, col] = 0.0
                return False
            laa = math.sqrt(s)
            Lf[col, a] = laa
            for i in range(a + 1, nj):
                t = Lf[ua + i, a]
                for b in range(a):
                    t -= Lf[ua + i, b] * Lf[col, b]
                Lf[ua + i, a] = t / laa
        if p < 0:
            continue
        # projected inertia P = IA - Y^T Y with Y = Lc^-1 U^T; projected bias pa = pA + P c + Y^T z,
        # z = Lc^-1 u (kept in udot, which the forward pass overwrites)
        for a in range(nj):
            col = ua + a
            laa = Lf[col, a]
            for i in range(6):
                t = U[col, i]
                for b in range(a):
                    t -= Lf[col, b] * W[ys + 6 * b + i]
                W[ys + 6 * a + i] = t / laa
            t = uj[col]
            for b in range(a):
                t -= Lf[col, b] * udot[ua + b]
            udot[col] = t / laa
        # the free root's six speeds, other counts and locked speeds: the projected inertia in W's scratch
        for i in range(6):
            for j in range(6):
                t = W[o + 6 * i + j]
                for a in range(nj):
                    t -= W[ys + 6 * a + i] * W[ys + 6 * a + j]
                W[ps + 6 * i + j] = t
        po = _PER_LINK * p
        f0 = W[o + 36]
        f1 = W[o + 37]
        f2 = W[o + 38]
        t0 = W[o + 39]
        t1 = W[o + 40]
        t2 = W[o + 41]
        pa0 = 0.0
        for i in range(6):
            t = (W[ps + 6 * i] * c0 + W[ps + 6 * i + 1] * c1 + W[ps + 6 * i + 2] * c2) + (
                W[ps + 6 * i + 3] * c3 + W[ps + 6 * i + 4] * c4 + W[ps + 6 * i + 5] * c5
            )
            for a in range(nj):
                t += W[ys + 6 * a + i] * udot[ua + a]
            if i == 0:
                pa0 = t
            elif i == 1:
                f1 += t
            elif i == 2:
                f2 += t
            elif i == 3:
                t0 += t
            elif i == 4:
                t1 += t
            else:
                t2 += t
        f0 += pa0
        W[po + 36] += f0
        W[po + 37] += f1
        W[po + 38] += f2
        W[po + 39] += t0 + (l1 * f2 - l2 * f1)
        W[po + 40] += t1 + (l2 * f0 - l0 * f2)
        W[po + 41] += t2 + (l0 * f1 - l1 * f0)
        add_shifted(W, ps, po, l0, l1, l2)
    # 3. root to leaves: accelerations
    for k in range(nl):
        o = _PER_LINK * k
        nj = link_nu[k]
        ua = link_uadr[k]
        p = link_parent[k]
        a0, a1, a2 = ar[k, 0], ar[k, 1], ar[k, 2]
        a3, a4, a5 = alr[k, 0], alr[k, 1], alr[k, 2]
        if p >= 0:  # a' = X a_p + c = X (a_p - acc_r,p) + acc_r,k
            l0, l1, l2 = r[k, 0] - r[p, 0], r[k, 1] - r[p, 1], r[k, 2] - r[p, 2]
            po = _PER_LINK * p
            e0 = W[po + 36] - ar[p, 0]
            e1 = W[po + 37] - ar[p, 1]
            e2 = W[po + 38] - ar[p, 2]
            e3 = W[po + 39] - alr[p, 0]
            e4 = W[po + 40] - alr[p, 1]
            e5 = W[po + 41] - alr[p, 2]
            a0 += e0 + (e4 * l2 - e5 * l1)
            a1 += e1 + (e5 * l0 - e3 * l2)
            a2 += e2 + (e3 * l1 - e4 * l0)
            a3 += e3
            a4 += e4
            a5 += e5
        for a in range(nj):  # Lc z = u - U^T a'
            col = ua + a
            t = uj[col] - (
                (U[col, 0] * a0 + U[col, 1] * a1 + U[col, 2] * a2)
                + (U[col, 3] * a3 + U[col, 4] * a4 + U[col, 5] * a5)
            )
            for b in range(a):
                t -= Lf[col, b] * udot[ua + b]
            udot[col] = t / Lf[col, a]
        for a in range(nj - 1, -1, -1):  # Lc^T udot = z
            col = ua + a
            t = udot[col]
            for i in range(a + 1, nj):
                t -= Lf[ua + i, a] * udot[ua + i]
            udot[col] = t / Lf[col, a]
        for a in range(nj):
            col = ua + a
            if locked[col]:
                udot[col] = 0.0
                continue
            ud = udot[col]
            a0 += Vp[k, 0, col] * ud
            a1 += Vp[k, 1, col] * ud
            a2 += Vp[k, 2, col] * ud
            a3 += Om[k, 0, col] * ud
            a4 += Om[k, 1, col] * ud
            a5 += Om[k, 2, col] * ud
        W[o + 36], W[o + 37], W[o + 38] = a0, a1, a2
        W[o + 39], W[o + 40], W[o + 41] = a3, a4, a5
    return True


@kernel(inline="always")
def solve(M, D, W):
    """D.udot by the recursive path from the loads and kinematics in D (see `aba`); W: workspace
    (the Data's own, D.W, in the right-hand side)."""
    return aba(
        M.link_parent,
        M.link_uadr,
        M.link_nu,
        M.link_has_added,
        D.R,
        D.r,
        D.v,
        D.w,
        D.m,
        D.Ib,
        D.Idot,
        D.mdot,
        D.F,
        D.T,
        D.vexch,
        D.A,
        D.ar,
        D.alr,
        D.Om,
        D.Vp,
        D.Q,
        D.locked,
        D.udot,
        D.rhs,
        D.Zs,
        D.GZ,
        D.Mm,
        W,
    )


@kernel
def solve_entry(M, D, W):
    """Compiled entry point of `solve` (tests and benchmarks force the recursive path through it)."""
    return solve(M, D, W)
