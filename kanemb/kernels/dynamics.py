"""Kane's equations in matrix form: assemble the mass matrix and right-hand side, solve for udot.

    (sum_k Omega_k^T I_k Omega_k + V_k^T m_k V_k + Z_k^T A_k Z_k) udot =
        sum_k Omega_k^T (T_k - I_k alpha_r,k - Idot_k w_k - w_k x I_k w_k)
            + V_k^T (F_k - m_k a_r,k - mdot_k v_k + mdot_k v_exch,k)  - Z_k^T A_k [a_r,k; alpha_r,k]  + Q

with Z_k = [V_k; Omega_k], A_k the added (apparent) mass about the CM from force models, Q generalized
forces applied directly to joint speeds (joint springs). The matrix is symmetric positive definite, so
it is factored by Cholesky. Loops run over each link's support (the speeds of its ancestors' joints).
"""
from __future__ import annotations

import math

from kanemb.kernels.jit import kernel

from kanemb.kernels.rotation import mul33


@kernel(inline="always")
def assemble(M, D):
    """Fill D.Mm (nu x nu) and D.rhs (nu) from the kinematics and loads already in D.

    Scalar locals for the 3x3 algebra; every link works on its support columns only. The added-mass
    block is formed on the lower triangle (a >= b, the half the Cholesky factorisation reads) and
    mirrored, so Mm is exactly symmetric.
    """
    nu = M.nu
    # array fields bound once: an attribute read inside the loops costs a refcount pair each time
    link_has_added = M.link_has_added
    link_parent = M.link_parent
    sup_idx = M.sup_idx
    sup_ptr = M.sup_ptr
    D_F = D.F
    D_Ib = D.Ib
    D_Idot = D.Idot
    D_Q = D.Q
    D_R = D.R
    D_T = D.T
    D_alr = D.alr
    D_ar = D.ar
    D_locked = D.locked
    D_m = D.m
    D_mdot = D.mdot
    D_v = D.v
    D_vexch = D.vexch
    D_w = D.w
    Mm = D.Mm
    rhs = D.rhs
    for a in range(nu):
        rhs[a] = D_Q[a]
        for b in range(nu):
            Mm[a, b] = 0.0
    IO = D.IO
    Om = D.Om
    Vp = D.Vp
    nl = link_parent.shape[0]
    for k in range(nl):
        m = D_m[k]
        if m == 0.0 and not link_has_added[k]:
            continue
        R00, R01, R02 = D_R[k, 0, 0], D_R[k, 0, 1], D_R[k, 0, 2]
        R10, R11, R12 = D_R[k, 1, 0], D_R[k, 1, 1], D_R[k, 1, 2]
        R20, R21, R22 = D_R[k, 2, 0], D_R[k, 2, 1], D_R[k, 2, 2]
        # I_N = (R Ib) R^T
        B00, B01, B02 = D_Ib[k, 0, 0], D_Ib[k, 0, 1], D_Ib[k, 0, 2]
        B10, B11, B12 = D_Ib[k, 1, 0], D_Ib[k, 1, 1], D_Ib[k, 1, 2]
        B20, B21, B22 = D_Ib[k, 2, 0], D_Ib[k, 2, 1], D_Ib[k, 2, 2]
        t00, t01, t02, t10, t11, t12, t20, t21, t22 = mul33(R00, R01, R02, R10, R11, R12, R20, R21, R22,
                                                            B00, B01, B02, B10, B11, B12, B20, B21, B22)
        I00, I01, I02, I10, I11, I12, I20, I21, I22 = mul33(t00, t01, t02, t10, t11, t12, t20, t21, t22,
                                                            R00, R10, R20, R01, R11, R21, R02, R12, R22)
        w0, w1, w2 = D_w[k, 0], D_w[k, 1], D_w[k, 2]
        Iw0 = I00 * w0 + I01 * w1 + I02 * w2
        Iw1 = I10 * w0 + I11 * w1 + I12 * w2
        Iw2 = I20 * w0 + I21 * w1 + I22 * w2
        # Idot w (Idot given in body axes: mass-change rate, not rotation): ((R Id) R^T) w
        B00, B01, B02 = D_Idot[k, 0, 0], D_Idot[k, 0, 1], D_Idot[k, 0, 2]
        B10, B11, B12 = D_Idot[k, 1, 0], D_Idot[k, 1, 1], D_Idot[k, 1, 2]
        B20, B21, B22 = D_Idot[k, 2, 0], D_Idot[k, 2, 1], D_Idot[k, 2, 2]
        t00, t01, t02, t10, t11, t12, t20, t21, t22 = mul33(R00, R01, R02, R10, R11, R12, R20, R21, R22,
                                                            B00, B01, B02, B10, B11, B12, B20, B21, B22)
        d00, d01, d02, d10, d11, d12, d20, d21, d22 = mul33(t00, t01, t02, t10, t11, t12, t20, t21, t22,
                                                            R00, R10, R20, R01, R11, R21, R02, R12, R22)
        idw0 = d00 * w0 + d01 * w1 + d02 * w2
        idw1 = d10 * w0 + d11 * w1 + d12 * w2
        idw2 = d20 * w0 + d21 * w1 + d22 * w2
        mdot = D_mdot[k]
        al0, al1, al2 = D_alr[k, 0], D_alr[k, 1], D_alr[k, 2]
        ar0, ar1, ar2 = D_ar[k, 0], D_ar[k, 1], D_ar[k, 2]
        Te0 = D_T[k, 0] - (I00 * al0 + I01 * al1 + I02 * al2) - idw0
        Te1 = D_T[k, 1] - (I10 * al0 + I11 * al1 + I12 * al2) - idw1
        Te2 = D_T[k, 2] - (I20 * al0 + I21 * al1 + I22 * al2) - idw2
        Fe0 = D_F[k, 0] - m * ar0 + mdot * (D_vexch[k, 0] - D_v[k, 0])
        Fe1 = D_F[k, 1] - m * ar1 + mdot * (D_vexch[k, 1] - D_v[k, 1])
        Fe2 = D_F[k, 2] - m * ar2 + mdot * (D_vexch[k, 2] - D_v[k, 2])
        Te0 -= w1 * Iw2 - w2 * Iw1
        Te1 -= w2 * Iw0 - w0 * Iw2
        Te2 -= w0 * Iw1 - w1 * Iw0
        s0 = sup_ptr[k]
        s1 = sup_ptr[k + 1]
        for jj in range(s0, s1):
            c = sup_idx[jj]
            o0, o1, o2 = Om[k, 0, c], Om[k, 1, c], Om[k, 2, c]
            IO[0, c] = I00 * o0 + I01 * o1 + I02 * o2
            IO[1, c] = I10 * o0 + I11 * o1 + I12 * o2
            IO[2, c] = I20 * o0 + I21 * o1 + I22 * o2
            r = rhs[c] + (o0 * Te0 + o1 * Te1 + o2 * Te2)
            rhs[c] = r + (Vp[k, 0, c] * Fe0 + Vp[k, 1, c] * Fe1 + Vp[k, 2, c] * Fe2)
        for ia in range(s0, s1):
            a = sup_idx[ia]
            oa0, oa1, oa2 = Om[k, 0, a], Om[k, 1, a], Om[k, 2, a]
            va0, va1, va2 = Vp[k, 0, a], Vp[k, 1, a], Vp[k, 2, a]
            for ib in range(ia, s1):
                b = sup_idx[ib]
                val = (
                    oa0 * IO[0, b] + oa1 * IO[1, b] + oa2 * IO[2, b]
                    + m * (va0 * Vp[k, 0, b] + va1 * Vp[k, 1, b] + va2 * Vp[k, 2, b])
                )
                Mm[a, b] += val
                if b != a:
                    Mm[b, a] += val
        if link_has_added[k]:
            _add_added_mass(M, D, k, s0, s1)
    # locked speeds: udot = 0, keeping the matrix SPD (42 removes these rows and columns)
    for a in range(nu):
        if D_locked[a]:
            for b in range(nu):
                Mm[a, b] = 0.0
                Mm[b, a] = 0.0
            Mm[a, a] = 1.0
            rhs[a] = 0.0


@kernel(inline="always")
def _add_added_mass(M, D, k, s0, s1):
    sup_idx = M.sup_idx
    D_alr = D.alr
    D_ar = D.ar
    A = D.A[k]
    ZA = D.ZA
    Om = D.Om
    Vp = D.Vp
    acc0, acc1, acc2 = D_ar[k, 0], D_ar[k, 1], D_ar[k, 2]
    acc3, acc4, acc5 = D_alr[k, 0], D_alr[k, 1], D_alr[k, 2]
    for jj in range(s0, s1):
        c = sup_idx[jj]
        z0, z1, z2 = Vp[k, 0, c], Vp[k, 1, c], Vp[k, 2, c]
        z3, z4, z5 = Om[k, 0, c], Om[k, 1, c], Om[k, 2, c]
        for i in range(6):
            s = 0.0
            s += A[i, 0] * z0 + A[i, 3] * z3
            s += A[i, 1] * z1 + A[i, 4] * z4
            s += A[i, 2] * z2 + A[i, 5] * z5
            ZA[i, c] = s  # (A Z)[:, c]
    # A [a_r; alpha_r] (the same for every column)
    Aa0 = Aa1 = Aa2 = Aa3 = Aa4 = Aa5 = 0.0
    for j in range(6):
        aj = acc0 if j == 0 else acc1 if j == 1 else acc2 if j == 2 else acc3 if j == 3 else acc4 if j == 4 else acc5
        Aa0 += A[0, j] * aj
        Aa1 += A[1, j] * aj
        Aa2 += A[2, j] * aj
        Aa3 += A[3, j] * aj
        Aa4 += A[4, j] * aj
        Aa5 += A[5, j] * aj
    Mm = D.Mm
    for ia in range(s0, s1):
        a = sup_idx[ia]
        z0, z1, z2 = Vp[k, 0, a], Vp[k, 1, a], Vp[k, 2, a]
        z3, z4, z5 = Om[k, 0, a], Om[k, 1, a], Om[k, 2, a]
        for ib in range(s0, ia + 1):  # lower triangle (support columns are sorted: a >= b)
            b = sup_idx[ib]
            s = 0.0
            s += z0 * ZA[0, b] + z3 * ZA[3, b]
            s += z1 * ZA[1, b] + z4 * ZA[4, b]
            s += z2 * ZA[2, b] + z5 * ZA[5, b]
            Mm[a, b] += s
            if b != a:
                Mm[b, a] += s
        # -Z^T A acc_r
        s = 0.0
        s += z0 * Aa0
        s += z1 * Aa1
        s += z2 * Aa2
        s += z3 * Aa3
        s += z4 * Aa4
        s += z5 * Aa5
        D.rhs[a] -= s


@kernel(inline="always")
def cholesky_solve(Mm, rhs, L, out):
    """Solve Mm out = rhs for SPD Mm by Cholesky into L (no allocation). Returns False if not SPD."""
    n = rhs.shape[0]
    for j in range(n):
        s = Mm[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        ljj = math.sqrt(s)
        L[j, j] = ljj
        for i in range(j + 1, n):
            s = Mm[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / ljj
    for i in range(n):
        s = rhs[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]
    return True
