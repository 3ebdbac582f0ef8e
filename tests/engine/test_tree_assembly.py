"""The dense path's assembly on the tree (composite inertias, kanemb.kernels.dynamics) against the
documented formulation written out in numpy, and its factorisation on the tree's sparsity against
numpy's solve.

Oracle: with Omega_k and V_k formed on every support column (evaluate_loads), Kane's mass matrix and
right-hand side are sum_k Z_k^T G_k Z_k and Q + sum_k Z_k^T h_k (docs/architecture.md), Z_k = [V_k;
Omega_k], G_k = blockdiag(m_k 1, I_k) + A_k, h_k = [F - m a_r + mdot (v_exch - v); T - I alpha_r -
Idot w - w x I w] - A_k [a_r; alpha_r]. The kernel forms the same sums from the joint columns alone.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import kanemb as kb
from kanemb.kernels.dynamics import ldl_solve, solve_dense, speed_parents
from kanemb.kernels.rhs import evaluate_loads
from kanemb.parachute.prps import prps_system

_spec = importlib.util.spec_from_file_location(
    "kanemb_test_recursive_models", Path(__file__).with_name("test_recursive.py")
)
_tr = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_tr)
chain, mixed_tree, randomize, tree_cluster = _tr.chain, _tr.mixed_tree, _tr.randomize, _tr.tree_cluster


def _formulation(model, D):
    """sum_k Z^T G Z and Q + sum_k Z^T h from the Data of evaluate_loads (numpy, all columns)."""
    nu = model.nu
    Mm = np.zeros((nu, nu))
    rhs = D.Q.copy()
    for k in range(D.m.shape[0]):
        R = D.R[k]
        I = R @ D.Ib[k] @ R.T
        Id = R @ D.Idot[k] @ R.T
        w = D.w[k]
        G = np.zeros((6, 6))
        G[:3, :3] = D.m[k] * np.eye(3)
        G[3:, 3:] = I
        G += D.A[k]
        Z = np.vstack([D.Vp[k], D.Om[k]])
        fe = D.F[k] - D.m[k] * D.ar[k] + D.mdot[k] * (D.vexch[k] - D.v[k])
        te = D.T[k] - I @ D.alr[k] - Id @ w - np.cross(w, I @ w)
        h = np.concatenate([fe, te]) - D.A[k] @ np.concatenate([D.ar[k], D.alr[k]])
        Mm += Z.T @ G @ Z
        rhs += Z.T @ h
    return Mm, rhs


def _burning_cluster():
    s = tree_cluster(3).system
    s.add_force(
        kb.forces.MassFlow(
            "burn", body="payload", mdot=-2.0, duration=10.0, exit_velocity=[0, 300.0, -1000.0]
        )
    )
    return s.compile()


def _rigid_branch_beside_apparent_mass():
    """The PRPS with a rigid two-link branch on the canopy and a sliding box on the payload: rigid
    subtrees summed into composites that carry apparent mass. The canopy's ball joint columns have
    a linear part (its CM is off the joint), so every block of the canopy's composite enters the
    mass matrix."""
    s = prps_system(open_at_start=False, t_line_stretch=0.0)
    s.add_body(kb.Body("arm", mass=3.0, inertia=[0.4, 0.3, 0.2], cm=[0.1, -0.2, -0.6]))
    s.add_body(kb.Body("tip", mass=1.5, inertia=[0.05, 0.08, 0.06], cm=[0.3, 0.1, -0.2]))
    s.add_joint(
        kb.Joint(
            "arm_pin",
            type="revolute",
            parent="canopy",
            child="arm",
            axis=[0.3, 1.0, 0.2],
            parent_point=[0.2, 0.1, -0.3],
            child_point=[0.0, 0.1, 0.4],
        )
    )
    s.add_joint(kb.Joint("tip_ball", type="ball", parent="arm", child="tip", parent_point=[0.0, 0.3, -1.0]))
    s.add_body(kb.Body("box", mass=2.0, inertia=[0.1, 0.2, 0.15], cm=[0.2, 0.0, 0.1]))
    s.add_joint(kb.Joint("box_slide", type="prismatic", parent="payload", child="box", axis=[0.0, 0.6, 0.8]))
    return s.compile()


CASES = {
    "revolute chain": lambda: chain(7, "revolute", seed=21),
    "ball chain": lambda: chain(5, "ball", seed=22),
    "mixed tree": lambda: mixed_tree(seed=23),
    "PRPS (apparent and included mass)": lambda: prps_system(
        open_at_start=False, t_line_stretch=0.0
    ).compile(),
    "cluster of 3 (tree)": lambda: tree_cluster(3),
    "rigid branch beside apparent mass": _rigid_branch_beside_apparent_mass,
    "cluster of 3 with a mass flow (Idot, mdot)": lambda: _burning_cluster(),
}


@pytest.mark.parametrize("name", list(CASES))
def test_assembly_on_the_tree_is_the_documented_sum(name):
    model = CASES[name]()
    rng = np.random.default_rng(31)
    seen_added = seen_idot = False
    for t in (0.3, 1.5, 4.0):
        x = randomize(model, rng, speed=0.5)
        D = model.make_data()
        evaluate_loads(t, x, model.arrays, D)
        seen_added |= bool(np.abs(D.A).max() > 0.0)
        seen_idot |= bool(np.abs(D.Idot).max() > 0.0 and np.abs(D.w).max() > 0.0)
        Mref, rref = _formulation(model, D)
        assert solve_dense(model.arrays, D)
        low = np.tril(D.Mm)
        Mk = low + np.tril(low, -1).T
        scale = np.abs(Mref).max()
        assert np.abs(Mk - Mref).max() <= 1e-12 * scale, name
        assert np.abs(D.rhs - rref).max() <= 1e-12 * max(np.abs(rref).max(), 1.0), name
        # and udot solves the full matrix: Mref udot = rref
        assert np.abs(Mref @ D.udot - rref).max() <= 1e-11 * max(np.abs(rref).max(), 1.0), name
    if name.startswith("PRPS") or "apparent" in name:
        assert seen_added
    if "mass flow" in name:
        assert seen_idot


def test_factorisation_on_a_random_tree_matches_numpy():
    """A random tree of speeds (each speed's parent an earlier speed): an SPD matrix with that
    sparsity (L^T D L of a random unit-lower L on the tree), solved by ldl_solve and numpy."""
    rng = np.random.default_rng(41)
    for n in (1, 2, 7, 30):
        par = np.array([-1] + [int(rng.integers(-1, a)) for a in range(1, n)], dtype=np.int64)
        L = np.eye(n)
        for a in range(n):
            i = par[a]
            while i >= 0:
                L[a, i] = rng.normal()
                i = par[i]
        M = L.T @ np.diag(rng.uniform(0.5, 2.0, size=n)) @ L
        # the matrix keeps the tree's sparsity: entries only between a speed and its ancestors
        anc = np.eye(n, dtype=bool)
        for a in range(n):
            i = par[a]
            while i >= 0:
                anc[a, i] = anc[i, a] = True
                i = par[i]
        assert np.all(M[~anc] == 0.0)
        b = rng.normal(size=n)
        out = np.zeros(n)
        junk = np.tril(M) + np.triu(np.full((n, n), np.nan), 1)  # the upper triangle is never read
        assert ldl_solve(junk, b, np.zeros((n, n)), par, out)
        assert np.allclose(out, np.linalg.solve(M, b), rtol=1e-10, atol=1e-12)
    bad = np.array([[1.0, 0.0], [2.0, 1.0]])  # not positive definite
    assert not ldl_solve(bad, np.ones(2), np.zeros((2, 2)), np.array([-1, 0]), np.zeros(2))


def test_speed_parents_follow_the_joints():
    model = mixed_tree(seed=23)
    M = model.arrays
    par = speed_parents(M.link_parent, M.link_uadr, M.link_nu, M.sup_ptr, M.sup_idx)
    # every speed's path to the root is its link's support, in reverse order
    for k in range(M.link_parent.shape[0]):
        sup = list(M.sup_idx[M.sup_ptr[k] : M.sup_ptr[k + 1]])
        for a in range(M.link_uadr[k], M.link_uadr[k] + M.link_nu[k]):
            path = [a]
            while par[path[-1]] >= 0:
                path.append(int(par[path[-1]]))
            assert sorted(path) == [c for c in sup if c <= a]
