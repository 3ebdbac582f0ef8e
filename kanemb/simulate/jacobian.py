"""Jacobian of the compiled right-hand side by finite differences, and a dense LU solve, for the
linearly implicit integrators (kanemb.simulate.integrators, method ``ros34pw2``).

All kernels work in arrays the caller owns (no allocation). The Jacobian is J[i, j] = d xdot_i / d x_j
by forward differences, column j perturbed by ``sqrt(eps) max(1, |x_j|)`` (in the state's units).

>>> import numpy as np
>>> A = np.array([[0.0, 2.0], [1.0, 1.0]]); piv = np.zeros(2); b = np.array([2.0, 2.0])
>>> lu_factor(A, piv)
True
>>> lu_solve(A, piv, b); b.tolist()
[1.0, 1.0]
"""

from __future__ import annotations

import math

from kanemb.kernels.jit import kernel
from kanemb.kernels.rhs import rhs

#: Relative perturbation of the forward differences (square root of the float64 epsilon).
FD_STEP = 1.4901161193847656e-08


@kernel
def fd_jacobian(M, D, t, x, f0, J, xs, fs):
    """J[i, j] = (f(t, x + d_j e_j) - f0)[i] / d_j, f0 = f(t, x) given; xs, fs: scratch (n).

    Returns the number of right-hand-side evaluations it made (n), or -1 if one was singular."""
    n = x.shape[0]
    for i in range(n):
        xs[i] = x[i]
    for j in range(n):
        d = FD_STEP * max(1.0, abs(x[j]))
        xs[j] = x[j] + d
        d = xs[j] - x[j]  # the step actually represented in floating point
        if not rhs(t, xs, M, D, fs):
            return -1
        for i in range(n):
            J[i, j] = (fs[i] - f0[i]) / d
        xs[j] = x[j]
    return n


@kernel
def lu_factor(A, piv):
    """LU factorisation with partial pivoting of the square A, in place (L unit lower, U upper);
    piv[k] holds the row swapped with row k (as a float, so that it can live in a float work array).
    Returns False if A is singular to working precision."""
    n = A.shape[0]
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        piv[k] = p
        if big == 0.0 or not math.isfinite(big):
            return False
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            A[i, k] *= inv
            lik = A[i, k]
            if lik != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= lik * A[k, j]
    return True


@kernel
def lu_solve(A, piv, b):
    """Solve (the matrix factored by lu_factor) x = b in place in b."""
    n = A.shape[0]
    for k in range(n):
        p = int(piv[k])
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= A[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]
