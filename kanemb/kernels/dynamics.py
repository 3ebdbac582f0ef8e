"""Kane's equations in matrix form: assemble the mass matrix and right-hand side, solve for udot.

    (sum_k Omega_k^T I_k Omega_k + V_k^T m_k V_k + Z_k^T A_k Z_k) udot =
        sum_k Omega_k^T (T_k - I_k alpha_r,k - Idot_k w_k - w_k x I_k w_k)
            + V_k^T (F_k - m_k a_r,k - mdot_k v_k + mdot_k v_exch,k)  - Z_k^T A_k [a_r,k; alpha_r,k]  + Q

with Z_k = [V_k; Omega_k], A_k the added (apparent) mass about the CM from force models, Q generalized
forces applied directly to joint speeds (joint springs). Per link the three mass terms are one product
Z_k^T G_k Z_k, with G_k = blockdiag(m_k 1, I_k) + A_k the link's 6x6 spatial inertia including its
apparent mass, and the right-hand side terms one product Z_k^T h_k.

The sums are formed on the tree (`assemble_dense`). Column a of Z_l, for a speed of the joint of
link k (an ancestor of l or l itself), is the joint's own column S_a of link k carried rigidly to l's
CM: Z_l(a) = X_lk S_a, X_lk [v; w] = [v + w x (r_l - r_k); w]. So for b a speed of k or of an
ancestor j of k,

    M[a, b] = S_a^T Ic_k X_kj S_b,   rhs[a] = Q[a] + S_a^T hc_k,
    Ic_k = sum_{l in subtree(k)} X_lk^T G_l X_lk,   hc_k = sum_{l in subtree(k)} X_lk^T h_l,

the composite inertias and loads of each subtree (accumulated from the leaves,
Ic_p += X^T Ic_k X; the composite-rigid-body algorithm, Featherstone 2008 ch. 6). Only the joint
columns S_k of the kinematics are read (kanemb.kernels.kinematics with full=False), and only the
entries of M that couple a speed with itself and its ancestors are formed, which is all of M's lower
triangle that is not zero on a tree. The matrix is symmetric positive definite and factored as
L^T diag(d) L on the tree's sparsity (`ldl_solve`: row a of L has entries at a's ancestor speeds
only, so a branch never fills another, as MuJoCo factors its mass matrix).

Above the size where it is faster (`use_recursive`, a cost model fitted to measured times) the same
equations are solved by the articulated-body recursion of kanemb.kernels.recursive instead, in
O(links) work. The choice is made when the model is packed (kanemb.description.solver_paths:
the model file's `solver.dynamics`, and the cost model) and read from `M.dyn_path` by `solve`; `solve_dense` runs the matrix path
whatever the model chose.
"""

from __future__ import annotations

import numpy as np

from kanemb.description.solver_paths import (  # noqa: F401  (re-exported)
    PATH_DENSE,
    PATH_RECURSIVE,
    PATHS,
    choose_path,
    use_recursive,
)
from kanemb.kernels import recursive
from kanemb.kernels.jit import kernel
from kanemb.kernels.recursive import idot_w
from kanemb.kernels.rotation import load33, rotate_tensor33


@kernel(inline="always")
def solve(M, D):
    """D.udot from the kinematics (joint columns) and loads in D, on the path the model chose
    (M.dyn_path). False if the mass matrix is not positive definite (kanemb.model.raise_singular
    then names the joint of a speed that moves no mass, from the diagonal left in D.Mm)."""
    if M.dyn_path == PATH_RECURSIVE:
        return recursive.solve(M, D, D.W)
    assemble_dense(M, D)
    return ldl_solve(D.Mm, D.rhs, D.L, D.dofpar, D.udot)


@kernel
def solve_dense(M, D):
    """The matrix path whatever the model chose: assembly and factorisation into D.udot (False if
    the mass matrix is not positive definite). Model.mass_matrix, tests and benchmarks use it."""
    assemble_dense(M, D)
    return ldl_solve(D.Mm, D.rhs, D.L, D.dofpar, D.udot)


@kernel(inline="always")
def assemble_dense(M, D):
    """Fill D.Mm (the lower triangle's entries between each speed and its ancestor speeds) and D.rhs
    (nu) from the kinematics and loads in D, by composite inertias (module docstring)."""
    crba(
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
        D.Mm,
        D.rhs,
        D.Zs,
        D.W,
    )


# crba and ldl_solve are inlined (numba IR) into the right-hand side: a call passes their two dozen
# arrays flattened (about 250 machine words), 3 % of the rigid 12-DoF right-hand side and 12 % of
# a 3-link chain's.
@kernel(inline="always")
def crba(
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
    Mm,
    rhs,
    S,
    W,
):
    """Kane's mass matrix and right-hand side by composite inertias (see the module docstring).

    S (nu, 6): the joint columns packed (scratch). W: flat workspace of
    kanemb.kernels.recursive.workspace_size(nl) floats (per link Ic, 6x6 row-major, then hc). Entries of
    Mm between speeds of different branches are never written (they are zero: make_data allocates
    Mm with zeros). A locked speed gets the identity row and column and a zero right-hand side.
    """
    nl = link_parent.shape[0]
    PL = 42
    for k in range(nl):
        o = PL * k
        m = m_[k]
        for i in range(PL):
            W[o + i] = 0.0
        if m == 0.0 and not link_has_added[k]:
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
        al0, al1, al2 = alr[k, 0], alr[k, 1], alr[k, 2]
        ar0, ar1, ar2 = ar[k, 0], ar[k, 1], ar[k, 2]
        md = mdot_[k]
        W[o + 36] = F[k, 0] - m * ar0 + md * (vexch[k, 0] - v[k, 0])
        W[o + 37] = F[k, 1] - m * ar1 + md * (vexch[k, 1] - v[k, 1])
        W[o + 38] = F[k, 2] - m * ar2 + md * (vexch[k, 2] - v[k, 2])
        W[o + 39] = T[k, 0] - (I00 * al0 + I01 * al1 + I02 * al2) - idw0 - (w1 * Iw2 - w2 * Iw1)
        W[o + 40] = T[k, 1] - (I10 * al0 + I11 * al1 + I12 * al2) - idw1 - (w2 * Iw0 - w0 * Iw2)
        W[o + 41] = T[k, 2] - (I20 * al0 + I21 * al1 + I22 * al2) - idw2 - (w0 * Iw1 - w1 * Iw0)
        W[o], W[o + 7], W[o + 14] = m, m, m
        W[o + 21], W[o + 22], W[o + 23] = I00, I01, I02
        W[o + 27], W[o + 28], W[o + 29] = I10, I11, I12
        W[o + 33], W[o + 34], W[o + 35] = I20, I21, I22
        if link_has_added[k]:  # G += A;  h -= A [a_r; alpha_r]
            for i in range(6):
                t = 0.0
                for j in range(6):
                    a_ij = A[k, i, j]
                    W[o + 6 * i + j] += a_ij
                    t += a_ij * (ar[k, j] if j < 3 else alr[k, j - 3])
                W[o + 36 + i] -= t
    for k in range(nl):  # the joint columns S = [V; Omega], packed (a locked speed's column is zero)
        ua = link_uadr[k]
        for a in range(link_nu[k]):
            c = ua + a
            z = 0.0 if locked[c] else 1.0
            S[c, 0], S[c, 1], S[c, 2] = z * Vp[k, 0, c], z * Vp[k, 1, c], z * Vp[k, 2, c]
            S[c, 3], S[c, 4], S[c, 5] = z * Om[k, 0, c], z * Om[k, 1, c], z * Om[k, 2, c]
    for k in range(nl - 1, -1, -1):
        o = PL * k
        ua = link_uadr[k]
        nj = link_nu[k]
        for a in range(nj):
            col = ua + a
            s0, s1, s2, s3, s4, s5 = S[col, 0], S[col, 1], S[col, 2], S[col, 3], S[col, 4], S[col, 5]
            # f = Ic^T S_a, the 6-vector whose dot with the (carried) columns S_b gives M[a, b]
            f0 = (W[o] * s0 + W[o + 6] * s1 + W[o + 12] * s2) + (
                W[o + 18] * s3 + W[o + 24] * s4 + W[o + 30] * s5
            )
            f1 = (W[o + 1] * s0 + W[o + 7] * s1 + W[o + 13] * s2) + (
                W[o + 19] * s3 + W[o + 25] * s4 + W[o + 31] * s5
            )
            f2 = (W[o + 2] * s0 + W[o + 8] * s1 + W[o + 14] * s2) + (
                W[o + 20] * s3 + W[o + 26] * s4 + W[o + 32] * s5
            )
            f3 = (W[o + 3] * s0 + W[o + 9] * s1 + W[o + 15] * s2) + (
                W[o + 21] * s3 + W[o + 27] * s4 + W[o + 33] * s5
            )
            f4 = (W[o + 4] * s0 + W[o + 10] * s1 + W[o + 16] * s2) + (
                W[o + 22] * s3 + W[o + 28] * s4 + W[o + 34] * s5
            )
            f5 = (W[o + 5] * s0 + W[o + 11] * s1 + W[o + 17] * s2) + (
                W[o + 23] * s3 + W[o + 29] * s4 + W[o + 35] * s5
            )
            rhs[col] = Q[col] + (
                (s0 * W[o + 36] + s1 * W[o + 37] + s2 * W[o + 38])
                + (s3 * W[o + 39] + s4 * W[o + 40] + s5 * W[o + 41])
            )
            for b in range(a + 1):
                cb = ua + b
                Mm[col, cb] = (f0 * S[cb, 0] + f1 * S[cb, 1] + f2 * S[cb, 2]) + (
                    f3 * S[cb, 3] + f4 * S[cb, 4] + f5 * S[cb, 5]
                )
            if locked[col]:
                rhs[col] = 0.0
                Mm[col, col] = 1.0
            lk = k
            p = link_parent[k]
            while p >= 0:  # carry f to the parent's CM: [f; t] -> [f; t + (r_l - r_p) x f]
                l0, l1, l2 = r[lk, 0] - r[p, 0], r[lk, 1] - r[p, 1], r[lk, 2] - r[p, 2]
                f3 += l1 * f2 - l2 * f1
                f4 += l2 * f0 - l0 * f2
                f5 += l0 * f1 - l1 * f0
                up = link_uadr[p]
                for b in range(link_nu[p]):
                    cb = up + b
                    Mm[col, cb] = (f0 * S[cb, 0] + f1 * S[cb, 1] + f2 * S[cb, 2]) + (
                        f3 * S[cb, 3] + f4 * S[cb, 4] + f5 * S[cb, 5]
                    )
                lk = p
                p = link_parent[p]
        p = link_parent[k]
        if p >= 0:  # hc_p += X^T hc_k, Ic_p += X^T Ic_k X
            l0, l1, l2 = r[k, 0] - r[p, 0], r[k, 1] - r[p, 1], r[k, 2] - r[p, 2]
            po = PL * p
            h0, h1, h2 = W[o + 36], W[o + 37], W[o + 38]
            W[po + 36] += h0
            W[po + 37] += h1
            W[po + 38] += h2
            W[po + 39] += W[o + 39] + (l1 * h2 - l2 * h1)
            W[po + 40] += W[o + 40] + (l2 * h0 - l0 * h2)
            W[po + 41] += W[o + 41] + (l0 * h1 - l1 * h0)
            recursive.add_shifted(W, o, po, l0, l1, l2)


@kernel(inline="always")
def ldl_solve(Mm, rhs, L, dofpar, out):
    """Solve Mm out = rhs for SPD Mm on the tree's sparsity (no allocation): dofpar[a] is the speed
    that precedes speed a on its path to the root (-1 at a root), and row a of Mm has entries at
    dofpar[a], dofpar[dofpar[a]], ... only (lower triangle; the others are not read). Mm is
    factored as L^T diag(d) L, L unit lower triangular with the same sparsity (d on L's diagonal),
    eliminating from the leaves so that no branch fills another (as MuJoCo factors its mass
    matrix). False if Mm is not positive definite.

    >>> import numpy as np
    >>> Mm = np.array([[4.0, 0, 0], [1.0, 3.0, 0], [2.0, 0, 5.0]])  # lower triangle of a tree's matrix
    >>> out, par = np.zeros(3), np.array([-1, 0, 0])
    >>> bool(ldl_solve(Mm, np.array([1.0, 2.0, 3.0]), np.zeros((3, 3)), par, out))
    True
    >>> full = np.tril(Mm) + np.tril(Mm, -1).T
    >>> bool(np.allclose(full @ out, [1.0, 2.0, 3.0], rtol=1e-15, atol=1e-15))
    True
    """
    n = rhs.shape[0]
    for k in range(n):
        L[k, k] = Mm[k, k]
        i = dofpar[k]
        while i >= 0:
            L[k, i] = Mm[k, i]
            i = dofpar[i]
    for k in range(n - 1, -1, -1):
        dk = L[k, k]
        if not dk > 0.0:
            return False
        # Row k updates each ancestor row i on i and its ancestors. Two ancestors i, i2 = dofpar[i]
        # are updated together: one walk up the ancestors (each step a dependent load) and one load
        # of L[k, j] serve both rows; every entry gets the same update as one row at a time, so the
        # results are bit-identical (rigid 12-DoF chain 0.47 -> 0.41 us, cluster of 8 3.1 -> 2.6 us).
        i = dofpar[k]
        while i >= 0:
            t = L[k, i] / dk
            i2 = dofpar[i]
            if i2 < 0:
                L[i, i] -= t * L[k, i]
                L[k, i] = t
                break
            t2 = L[k, i2] / dk
            L[i, i] -= t * L[k, i]
            j = i2
            while j >= 0:
                lkj = L[k, j]
                L[i, j] -= t * lkj
                L[i2, j] -= t2 * lkj
                j = dofpar[j]
            L[k, i] = t
            L[k, i2] = t2
            i = dofpar[i2]
    for k in range(n):
        out[k] = rhs[k]
    for k in range(n - 1, -1, -1):  # L^T z = rhs
        zk = out[k]
        i = dofpar[k]
        while i >= 0:
            out[i] -= L[k, i] * zk
            i = dofpar[i]
    for k in range(n):
        out[k] /= L[k, k]
    for k in range(n):  # L out = z / d
        s = out[k]
        i = dofpar[k]
        while i >= 0:
            s -= L[k, i] * out[i]
            i = dofpar[i]
        out[k] = s
    return True


def speed_parents(link_parent, link_uadr, link_nu, sup_ptr, sup_idx):
    """The parent speed of every speed (`ldl_solve`'s dofpar): the speed before each speed on its path to the
    root (the previous speed of the same joint, else the last speed of the nearest ancestor joint
    that has speeds; -1 for none).

    >>> import numpy as np  # a free root (6 speeds) and two ball links on it
    >>> speed_parents(np.array([-1, 0, 0]), np.array([0, 6, 9]), np.array([6, 3, 3]),
    ...               np.array([0, 6, 15, 24]), np.r_[0:6, 0:9, 0:6, 9:12]).tolist()
    [-1, 0, 1, 2, 3, 4, 5, 6, 7, 5, 9, 10]
    """
    nu = int(sum(int(n) for n in link_nu))
    par = np.full(nu, -1, dtype=np.int64)
    for k in range(len(link_parent)):
        ua, nj = int(link_uadr[k]), int(link_nu[k])
        if nj == 0:
            continue
        p = int(link_parent[k])
        first = -1
        if p >= 0 and sup_ptr[p + 1] > sup_ptr[p]:
            first = int(sup_idx[sup_ptr[p + 1] - 1])
        par[ua] = first
        for j in range(1, nj):
            par[ua + j] = ua + j - 1
    return par
