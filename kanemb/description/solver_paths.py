"""Which solver of Kane's equations a model's right-hand side runs (no numba: the description layer
packs the choice into the Model arrays as `dyn_path`, and kanemb.kernels.dynamics reads it).

The model file's `solver.dynamics` is `dense` (the mass matrix by composite inertias, factored on
the tree's sparsity), `recursive` (the articulated-body recursion) or `auto`: the path a cost model
of both expects faster for the model's tree (`use_recursive`). Both solve the same equations.

Compiled into kernels: this file is in the kernel-source digest (kanemb.kernels.jit), since
numba freezes module-level constants (the solver path codes) into the compiled code.
"""

from __future__ import annotations

# Values of M.dyn_path (ModelArrays): which solver the compiled right-hand side runs.
PATH_DENSE = 0
PATH_RECURSIVE = 1
PATHS = {"dense": PATH_DENSE, "recursive": PATH_RECURSIVE}

# Cost model of the right-hand side on each path [ns]: a non-negative least-squares fit (relative
# residuals) to the minimum RHS times, each path forced, of revolute chains of 3-100 links, ball
# chains of 3-50, rigid clusters of 1-8 canopies and the rigid 12-DoF chain, on a shared 2-core
# machine (`python benchmarks/path_costs.py`, 2026-12-22, after the factorisation began to update
# two rows per walk and with repeats of at least 2 ms). dense = constant + per link + per
# multiply-add of the factorisation (sum over speeds of depth (depth - 1) / 2, nu^3 / 6 on a chain);
# recursive = constant + per link + per speed. Only which estimate is smaller matters: it decides
# the path. In that fit it picked the slower one four times, each near a crossover: revolute chains
# of 8 and 10 (by 8 and 4 %), the ball chain of 5 (12 %) and the cluster of 4 (4 %).
DENSE_CONST = 425.2
DENSE_PER_LINK = 223.9
DENSE_PER_FACTOR = 1.27
RECURSIVE_CONST = 432.3
RECURSIVE_PER_LINK = 159.8
RECURSIVE_PER_SPEED = 72.8


def choose_path(setting: str, sup_ptr, link_nu, nu: int) -> int:
    """M.dyn_path for the model file's `solver.dynamics` setting: "dense", "recursive", or "auto"
    (the cost model's choice, `use_recursive`).

    >>> import numpy as np
    >>> sup_ptr, link_nu = np.array([0, 1, 3, 6]), np.array([1, 1, 1])  # a chain of 3 pendulum links
    >>> choose_path("auto", sup_ptr, link_nu, 3) == PATH_DENSE
    True
    >>> choose_path("recursive", sup_ptr, link_nu, 3) == PATH_RECURSIVE
    True
    """
    if setting == "auto":
        return PATH_RECURSIVE if use_recursive(sup_ptr, link_nu, nu) else PATH_DENSE
    if setting not in PATHS:
        raise ValueError(f"dynamics must be one of auto, {', '.join(PATHS)}; got {setting!r}")
    return PATHS[setting]


def use_recursive(sup_ptr, link_nu, nu) -> bool:
    """True where the cost model above puts the recursive path below the dense one.

    >>> import numpy as np
    >>> def chain(n, nuj):  # link k of a chain is moved by the (k + 1) nuj speeds up to it
    ...     sup_ptr = np.cumsum(np.r_[0, np.arange(1, n + 1) * nuj]).astype(np.int64)
    ...     return sup_ptr, np.full(n, nuj, dtype=np.int64), n * nuj
    >>> [bool(use_recursive(*chain(n, 3))) for n in (3, 8, 100)]  # ball chains
    [False, True, True]
    """
    nl = len(link_nu)
    if nu < 2:
        return False
    factor = 0
    for k in range(nl):
        ns = int(sup_ptr[k + 1] - sup_ptr[k])
        nj = int(link_nu[k])
        for j in range(nj):  # speed j of link k has d speeds on its path to the root, itself included
            d = ns - nj + j + 1
            factor += d * (d - 1) // 2
    dense = DENSE_CONST + DENSE_PER_LINK * nl + DENSE_PER_FACTOR * factor
    return dense > RECURSIVE_CONST + RECURSIVE_PER_LINK * nl + RECURSIVE_PER_SPEED * nu
