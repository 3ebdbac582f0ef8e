"""Refit the cost model that picks the solver path (kanemb/description/solver_paths.py).

Times the right-hand side with each path forced (`solver.dynamics: dense` and `recursive`), called
from a compiled loop as in scaling.py, on revolute chains of 3-100 links, ball chains of 3-50, rigid
clusters of 1-8 canopies and the rigid 12-DoF chain; then fits each path's cost by non-negative
least squares with relative residuals:

    dense     = constant + per link + per multiply-add of the factorisation
    recursive = constant + per link + per speed

and reports, size by size, the path the fitted model picks against the one measured faster.

    python benchmarks/path_costs.py [--reps 30] [--rounds 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scaling import forced_model, repeat_count
from scaling import rhs_loop as _loop  # the compiled loop of the scaling rows
from scipy.optimize import nnls

import models

SIZES = (
    [("revolute", n) for n in (3, 5, 8, 10, 15, 20, 30, 50, 100)]
    + [("ball", n) for n in (3, 5, 8, 10, 15, 20, 30, 50)]
    + [("cluster", n) for n in (1, 2, 3, 4, 5, 6, 8)]
    + [("rigid12", 1)]
)


def _system(kind, n):
    if kind == "cluster":
        return models.rigid_cluster(n)
    if kind == "rigid12":
        return models.rigid12()
    return models.chain(n, kind)


def features(M, nu):
    """(nl, factor, nu) of a compiled model: links, the factorisation's multiply-adds
    (sum over speeds of depth (depth - 1) / 2), speeds."""
    nl = len(M.link_nu)
    factor = 0
    for k in range(nl):
        ns = int(M.sup_ptr[k + 1] - M.sup_ptr[k])
        nj = int(M.link_nu[k])
        for j in range(nj):
            d = ns - nj + j + 1
            factor += d * (d - 1) // 2
    return nl, factor, nu


def measure(reps, rounds):
    rows = []
    for kind, n in SIZES:
        t = {}
        for _ in range(rounds):
            for path in ("dense", "recursive"):
                m, M, D, x, xd, k = forced_model(_system(kind, n), path)
                k = repeat_count(lambda j: _loop(j, x, M, D, xd), k)  # noqa: B023 (called at once)
                best = float("inf")
                for _r in range(reps):
                    t0 = time.perf_counter()
                    _loop(k, x, M, D, xd)
                    best = min(best, time.perf_counter() - t0)
                t[path] = min(t.get(path, float("inf")), best / k * 1e9)
        nl, factor, nu = features(M, m.nu)
        rows.append(
            dict(kind=kind, n=n, nl=nl, factor=factor, nu=nu, dense_ns=t["dense"], rec_ns=t["recursive"])
        )
        print(f"{kind:9s} {n:4d}  dense {t['dense']:9.0f} ns  recursive {t['recursive']:9.0f} ns", flush=True)
    return rows


def fit(rows):
    t_d = np.array([r["dense_ns"] for r in rows])
    t_r = np.array([r["rec_ns"] for r in rows])
    A_d = np.array([[1.0, r["nl"], r["factor"]] for r in rows])
    A_r = np.array([[1.0, r["nl"], r["nu"]] for r in rows])
    cd, _ = nnls(A_d / t_d[:, None], np.ones(len(rows)))
    cr, _ = nnls(A_r / t_r[:, None], np.ones(len(rows)))
    return cd, cr


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=30)
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    rows = measure(a.reps, a.rounds)
    cd, cr = fit(rows)
    print(f"DENSE_CONST = {cd[0]:.1f}\nDENSE_PER_LINK = {cd[1]:.1f}\nDENSE_PER_FACTOR = {cd[2]:.2f}")
    print(
        f"RECURSIVE_CONST = {cr[0]:.1f}\nRECURSIVE_PER_LINK = {cr[1]:.1f}\nRECURSIVE_PER_SPEED = {cr[2]:.1f}"
    )
    for r in rows:
        pred_rec = cd @ [1, r["nl"], r["factor"]] > cr @ [1, r["nl"], r["nu"]]
        fast_rec = r["rec_ns"] < r["dense_ns"]
        gap = abs(r["rec_ns"] - r["dense_ns"]) / min(r["rec_ns"], r["dense_ns"])
        mark = "" if pred_rec == fast_rec else f"  <- picks the slower path (by {100 * gap:.0f} %)"
        print(f"{r['kind']:9s} {r['n']:4d}  fitted picks {'recursive' if pred_rec else 'dense':9s}{mark}")


if __name__ == "__main__":
    main()
