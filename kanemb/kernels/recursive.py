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
        # One unlocked speed (revolute, prismatic: the chains) written out whole in scalar locals, with
        # the same operations in the same order as the general code below: the articulated inertia
        # is read from W once, and U, D's factor, Y and z never go through memory.
        if nj == 1 and not locked[ua]:
            a00, a01, a02, a03, a04, a05 = W[o + 0], W[o + 1], W[o + 2], W[o + 3], W[o + 4], W[o + 5]
            a10, a11, a12, a13, a14, a15 = W[o + 6], W[o + 7], W[o + 8], W[o + 9], W[o + 10], W[o + 11]
            a20, a21, a22, a23, a24, a25 = W[o + 12], W[o + 13], W[o + 14], W[o + 15], W[o + 16], W[o + 17]
            a30, a31, a32, a33, a34, a35 = W[o + 18], W[o + 19], W[o + 20], W[o + 21], W[o + 22], W[o + 23]
            a40, a41, a42, a43, a44, a45 = W[o + 24], W[o + 25], W[o + 26], W[o + 27], W[o + 28], W[o + 29]
            a50, a51, a52, a53, a54, a55 = W[o + 30], W[o + 31], W[o + 32], W[o + 33], W[o + 34], W[o + 35]
            s0, s1, s2 = Vp[k, 0, ua], Vp[k, 1, ua], Vp[k, 2, ua]
            s3, s4, s5 = Om[k, 0, ua], Om[k, 1, ua], Om[k, 2, ua]
            u0 = (a00 * s0 + a01 * s1 + a02 * s2) + (a03 * s3 + a04 * s4 + a05 * s5)
            u1 = (a10 * s0 + a11 * s1 + a12 * s2) + (a13 * s3 + a14 * s4 + a15 * s5)
            u2 = (a20 * s0 + a21 * s1 + a22 * s2) + (a23 * s3 + a24 * s4 + a25 * s5)
            u3 = (a30 * s0 + a31 * s1 + a32 * s2) + (a33 * s3 + a34 * s4 + a35 * s5)
            u4 = (a40 * s0 + a41 * s1 + a42 * s2) + (a43 * s3 + a44 * s4 + a45 * s5)
            u5 = (a50 * s0 + a51 * s1 + a52 * s2) + (a53 * s3 + a54 * s4 + a55 * s5)
            U[ua, 0], U[ua, 1], U[ua, 2], U[ua, 3], U[ua, 4], U[ua, 5] = u0, u1, u2, u3, u4, u5
            uu = Q[ua] - (
                (s0 * W[o + 36] + s1 * W[o + 37] + s2 * W[o + 38])
                + (s3 * W[o + 39] + s4 * W[o + 40] + s5 * W[o + 41])
            )
            uj[ua] = uu
            dd = (s0 * u0 + s1 * u1) + ((s2 * u2 + s3 * u3) + (s4 * u4 + s5 * u5))
            Mdiag[ua, ua] = dd
            if not dd > 0.0:
                for c in range(udot.shape[0]):
                    Mdiag[c, c] = 1.0
                Mdiag[ua, ua] = 0.0
                return False
            laa = math.sqrt(dd)
            Lf[ua, 0] = laa
            if p < 0:
                continue
            y0 = u0 / laa
            y1 = u1 / laa
            y2 = u2 / laa
            y3 = u3 / laa
            y4 = u4 / laa
            y5 = u5 / laa
            z0 = uu / laa
            udot[ua] = z0
            p00 = a00 - y0 * y0
            p01 = a01 - y0 * y1
            p02 = a02 - y0 * y2
            p03 = a03 - y0 * y3
            p04 = a04 - y0 * y4
            p05 = a05 - y0 * y5
            p10 = a10 - y1 * y0
            p11 = a11 - y1 * y1
            p12 = a12 - y1 * y2
            p13 = a13 - y1 * y3
            p14 = a14 - y1 * y4
            p15 = a15 - y1 * y5
            p20 = a20 - y2 * y0
            p21 = a21 - y2 * y1
            p22 = a22 - y2 * y2
            p23 = a23 - y2 * y3
            p24 = a24 - y2 * y4
            p25 = a25 - y2 * y5
            p30 = a30 - y3 * y0
            p31 = a31 - y3 * y1
            p32 = a32 - y3 * y2
            p33 = a33 - y3 * y3
            p34 = a34 - y3 * y4
            p35 = a35 - y3 * y5
            p40 = a40 - y4 * y0
            p41 = a41 - y4 * y1
            p42 = a42 - y4 * y2
            p43 = a43 - y4 * y3
            p44 = a44 - y4 * y4
            p45 = a45 - y4 * y5
            p50 = a50 - y5 * y0
            p51 = a51 - y5 * y1
            p52 = a52 - y5 * y2
            p53 = a53 - y5 * y3
            p54 = a54 - y5 * y4
            p55 = a55 - y5 * y5
            q0 = ((p00 * c0 + p01 * c1 + p02 * c2) + (p03 * c3 + p04 * c4 + p05 * c5)) + y0 * z0
            q1 = ((p10 * c0 + p11 * c1 + p12 * c2) + (p13 * c3 + p14 * c4 + p15 * c5)) + y1 * z0
            q2 = ((p20 * c0 + p21 * c1 + p22 * c2) + (p23 * c3 + p24 * c4 + p25 * c5)) + y2 * z0
            q3 = ((p30 * c0 + p31 * c1 + p32 * c2) + (p33 * c3 + p34 * c4 + p35 * c5)) + y3 * z0
            q4 = ((p40 * c0 + p41 * c1 + p42 * c2) + (p43 * c3 + p44 * c4 + p45 * c5)) + y4 * z0
            q5 = ((p50 * c0 + p51 * c1 + p52 * c2) + (p53 * c3 + p54 * c4 + p55 * c5)) + y5 * z0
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
        # Projection, projected bias and the parent's update. For one to three speeds (revolute,
        # prismatic; universal; ball) written out in scalar locals, in the same order of operations
        # as the loop below: the projected inertia then never goes through W (its 36 stores and two
        # reloads were about a quarter of the recursion on a revolute chain).
        if nj >= 1 and nj <= 3:
            if nj == 1:
                y00, y01, y02, y03, y04, y05 = (
                    W[ys + 0],
                    W[ys + 1],
                    W[ys + 2],
                    W[ys + 3],
                    W[ys + 4],
                    W[ys + 5],
                )
                z0 = udot[ua]
                p00 = W[o + 0] - y00 * y00
                p01 = W[o + 1] - y00 * y01
                p02 = W[o + 2] - y00 * y02
                p03 = W[o + 3] - y00 * y03
                p04 = W[o + 4] - y00 * y04
                p05 = W[o + 5] - y00 * y05
                p10 = W[o + 6] - y01 * y00
                p11 = W[o + 7] - y01 * y01
                p12 = W[o + 8] - y01 * y02
                p13 = W[o + 9] - y01 * y03
                p14 = W[o + 10] - y01 * y04
                p15 = W[o + 11] - y01 * y05
                p20 = W[o + 12] - y02 * y00
                p21 = W[o + 13] - y02 * y01
                p22 = W[o + 14] - y02 * y02
                p23 = W[o + 15] - y02 * y03
                p24 = W[o + 16] - y02 * y04
                p25 = W[o + 17] - y02 * y05
                p30 = W[o + 18] - y03 * y00
                p31 = W[o + 19] - y03 * y01
                p32 = W[o + 20] - y03 * y02
                p33 = W[o + 21] - y03 * y03
                p34 = W[o + 22] - y03 * y04
                p35 = W[o + 23] - y03 * y05
                p40 = W[o + 24] - y04 * y00
                p41 = W[o + 25] - y04 * y01
                p42 = W[o + 26] - y04 * y02
                p43 = W[o + 27] - y04 * y03
                p44 = W[o + 28] - y04 * y04
                p45 = W[o + 29] - y04 * y05
                p50 = W[o + 30] - y05 * y00
                p51 = W[o + 31] - y05 * y01
                p52 = W[o + 32] - y05 * y02
                p53 = W[o + 33] - y05 * y03
                p54 = W[o + 34] - y05 * y04
                p55 = W[o + 35] - y05 * y05
                q0 = ((p00 * c0 + p01 * c1 + p02 * c2) + (p03 * c3 + p04 * c4 + p05 * c5)) + y00 * z0
                q1 = ((p10 * c0 + p11 * c1 + p12 * c2) + (p13 * c3 + p14 * c4 + p15 * c5)) + y01 * z0
                q2 = ((p20 * c0 + p21 * c1 + p22 * c2) + (p23 * c3 + p24 * c4 + p25 * c5)) + y02 * z0
                q3 = ((p30 * c0 + p31 * c1 + p32 * c2) + (p33 * c3 + p34 * c4 + p35 * c5)) + y03 * z0
                q4 = ((p40 * c0 + p41 * c1 + p42 * c2) + (p43 * c3 + p44 * c4 + p45 * c5)) + y04 * z0
                q5 = ((p50 * c0 + p51 * c1 + p52 * c2) + (p53 * c3 + p54 * c4 + p55 * c5)) + y05 * z0
            elif nj == 2:
                y00, y01, y02, y03, y04, y05 = (
                    W[ys + 0],
                    W[ys + 1],
                    W[ys + 2],
                    W[ys + 3],
                    W[ys + 4],
                    W[ys + 5],
                )
                y10, y11, y12, y13, y14, y15 = (
                    W[ys + 6],
                    W[ys + 7],
                    W[ys + 8],
                    W[ys + 9],
                    W[ys + 10],
                    W[ys + 11],
                )
                z0, z1 = udot[ua], udot[ua + 1]
                p00 = (W[o + 0] - y00 * y00) - y10 * y10
                p01 = (W[o + 1] - y00 * y01) - y10 * y11
                p02 = (W[o + 2] - y00 * y02) - y10 * y12
                p03 = (W[o + 3] - y00 * y03) - y10 * y13
                p04 = (W[o + 4] - y00 * y04) - y10 * y14
                p05 = (W[o + 5] - y00 * y05) - y10 * y15
                p10 = (W[o + 6] - y01 * y00) - y11 * y10
                p11 = (W[o + 7] - y01 * y01) - y11 * y11
                p12 = (W[o + 8] - y01 * y02) - y11 * y12
                p13 = (W[o + 9] - y01 * y03) - y11 * y13
                p14 = (W[o + 10] - y01 * y04) - y11 * y14
                p15 = (W[o + 11] - y01 * y05) - y11 * y15
                p20 = (W[o + 12] - y02 * y00) - y12 * y10
                p21 = (W[o + 13] - y02 * y01) - y12 * y11
                p22 = (W[o + 14] - y02 * y02) - y12 * y12
                p23 = (W[o + 15] - y02 * y03) - y12 * y13
                p24 = (W[o + 16] - y02 * y04) - y12 * y14
                p25 = (W[o + 17] - y02 * y05) - y12 * y15
                p30 = (W[o + 18] - y03 * y00) - y13 * y10
                p31 = (W[o + 19] - y03 * y01) - y13 * y11
                p32 = (W[o + 20] - y03 * y02) - y13 * y12
                p33 = (W[o + 21] - y03 * y03) - y13 * y13
                p34 = (W[o + 22] - y03 * y04) - y13 * y14
                p35 = (W[o + 23] - y03 * y05) - y13 * y15
                p40 = (W[o + 24] - y04 * y00) - y14 * y10
                p41 = (W[o + 25] - y04 * y01) - y14 * y11
                p42 = (W[o + 26] - y04 * y02) - y14 * y12
                p43 = (W[o + 27] - y04 * y03) - y14 * y13
                p44 = (W[o + 28] - y04 * y04) - y14 * y14
                p45 = (W[o + 29] - y04 * y05) - y14 * y15
                p50 = (W[o + 30] - y05 * y00) - y15 * y10
                p51 = (W[o + 31] - y05 * y01) - y15 * y11
                p52 = (W[o + 32] - y05 * y02) - y15 * y12
                p53 = (W[o + 33] - y05 * y03) - y15 * y13
                p54 = (W[o + 34] - y05 * y04) - y15 * y14
                p55 = (W[o + 35] - y05 * y05) - y15 * y15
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
                y00, y01, y02, y03, y04, y05 = (
                    W[ys + 0],
                    W[ys + 1],
                    W[ys + 2],
                    W[ys + 3],
                    W[ys + 4],
                    W[ys + 5],
                )
                y10, y11, y12, y13, y14, y15 = (
                    W[ys + 6],
                    W[ys + 7],
                    W[ys + 8],
                    W[ys + 9],
                    W[ys + 10],
                    W[ys + 11],
                )
                y20, y21, y22, y23, y24, y25 = (
                    W[ys + 12],
                    W[ys + 13],
                    W[ys + 14],
                    W[ys + 15],
                    W[ys + 16],
                    W[ys + 17],
                )
                z0, z1, z2 = udot[ua], udot[ua + 1], udot[ua + 2]
                p00 = ((W[o + 0] - y00 * y00) - y10 * y10) - y20 * y20
                p01 = ((W[o + 1] - y00 * y01) - y10 * y11) - y20 * y21
                p02 = ((W[o + 2] - y00 * y02) - y10 * y12) - y20 * y22
                p03 = ((W[o + 3] - y00 * y03) - y10 * y13) - y20 * y23
                p04 = ((W[o + 4] - y00 * y04) - y10 * y14) - y20 * y24
                p05 = ((W[o + 5] - y00 * y05) - y10 * y15) - y20 * y25
                p10 = ((W[o + 6] - y01 * y00) - y11 * y10) - y21 * y20
                p11 = ((W[o + 7] - y01 * y01) - y11 * y11) - y21 * y21
                p12 = ((W[o + 8] - y01 * y02) - y11 * y12) - y21 * y22
                p13 = ((W[o + 9] - y01 * y03) - y11 * y13) - y21 * y23
                p14 = ((W[o + 10] - y01 * y04) - y11 * y14) - y21 * y24
                p15 = ((W[o + 11] - y01 * y05) - y11 * y15) - y21 * y25
                p20 = ((W[o + 12] - y02 * y00) - y12 * y10) - y22 * y20
                p21 = ((W[o + 13] - y02 * y01) - y12 * y11) - y22 * y21
                p22 = ((W[o + 14] - y02 * y02) - y12 * y12) - y22 * y22
                p23 = ((W[o + 15] - y02 * y03) - y12 * y13) - y22 * y23
                p24 = ((W[o + 16] - y02 * y04) - y12 * y14) - y22 * y24
                p25 = ((W[o + 17] - y02 * y05) - y12 * y15) - y22 * y25
                p30 = ((W[o + 18] - y03 * y00) - y13 * y10) - y23 * y20
                p31 = ((W[o + 19] - y03 * y01) - y13 * y11) - y23 * y21
                p32 = ((W[o + 20] - y03 * y02) - y13 * y12) - y23 * y22
                p33 = ((W[o + 21] - y03 * y03) - y13 * y13) - y23 * y23
                p34 = ((W[o + 22] - y03 * y04) - y13 * y14) - y23 * y24
                p35 = ((W[o + 23] - y03 * y05) - y13 * y15) - y23 * y25
                p40 = ((W[o + 24] - y04 * y00) - y14 * y10) - y24 * y20
                p41 = ((W[o + 25] - y04 * y01) - y14 * y11) - y24 * y21
                p42 = ((W[o + 26] - y04 * y02) - y14 * y12) - y24 * y22
                p43 = ((W[o + 27] - y04 * y03) - y14 * y13) - y24 * y23
                p44 = ((W[o + 28] - y04 * y04) - y14 * y14) - y24 * y24
                p45 = ((W[o + 29] - y04 * y05) - y14 * y15) - y24 * y25
                p50 = ((W[o + 30] - y05 * y00) - y15 * y10) - y25 * y20
                p51 = ((W[o + 31] - y05 * y01) - y15 * y11) - y25 * y21
                p52 = ((W[o + 32] - y05 * y02) - y15 * y12) - y25 * y22
                p53 = ((W[o + 33] - y05 * y03) - y15 * y13) - y25 * y23
                p54 = ((W[o + 34] - y05 * y04) - y15 * y14) - y25 * y24
                p55 = ((W[o + 35] - y05 * y05) - y15 * y15) - y25 * y25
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
        # any other number of speeds: the projected inertia in W's scratch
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
