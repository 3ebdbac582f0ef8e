"""The right-hand side: kinematics -> loads (force families in order) -> Kane assembly -> solve.

`evaluate(t, x, M, D)` leaves every intermediate (poses, loads, channels, udot) in the Data arrays D,
so the recorder and the event functions read the same numbers the integrator used.
The loads of the force families are generated from their records (kanemb.forces.family) in registry
order (kanemb.forces.registry; gravity acts on the structural mass before included air is added).
"""

from __future__ import annotations

import importlib
from collections import namedtuple

import numpy as np

from kanemb.forces.registry import FAMILIES, OUTPUTS
from kanemb.kernels.dynamics import solve, speed_parents
from kanemb.kernels.jit import kernel
from kanemb.kernels.kinematics import forward_kinematics, quaternion_rates
from kanemb.kernels.recursive import workspace_size

_ENGINE_FIELDS = (
    "R r v w Om Vp ar alr F T A m Ib mdot Idot vexch Q Mm L rhs udot locked Zs GZ tR tH t3 t6 g W dofpar"
)
DataArrays = namedtuple(
    "DataArrays",
    _ENGINE_FIELDS.split()
    + [o.field for o in OUTPUTS]
    + [w.field for fam in FAMILIES for w in fam.work]
    + ["xd"],
)


def make_data(M, locked=None, nchan=None) -> DataArrays:
    """Preallocate every work array for model arrays M (no allocation happens in the kernels).
    The families' arrays come from their records (`nchan` is accepted for older callers and unused)."""
    nl = M.link_parent.shape[0]
    nu = int(M.nu)
    fam_arrays = {}
    for fam in FAMILIES:
        n = getattr(M, fam.rows).shape[0] if fam.rows else 0
        for o in fam.outputs:
            fam_arrays[o.field] = np.zeros((n, o.width))
        for w in fam.work:
            fam_arrays[w.field] = np.full((n,) if w.cols is None else (n, w.cols), w.fill)
    dofpar = speed_parents(M.link_parent, M.link_uadr, M.link_nu, M.sup_ptr, M.sup_idx)
    return DataArrays(
        R=np.zeros((nl, 3, 3)),
        r=np.zeros((nl, 3)),
        v=np.zeros((nl, 3)),
        w=np.zeros((nl, 3)),
        Om=np.zeros((nl, 3, nu)),
        Vp=np.zeros((nl, 3, nu)),
        ar=np.zeros((nl, 3)),
        alr=np.zeros((nl, 3)),
        F=np.zeros((nl, 3)),
        T=np.zeros((nl, 3)),
        A=np.zeros((nl, 6, 6)),
        m=np.zeros(nl),
        Ib=np.zeros((nl, 3, 3)),
        mdot=np.zeros(nl),
        Idot=np.zeros((nl, 3, 3)),
        vexch=np.zeros((nl, 3)),
        Q=np.zeros(nu),
        Mm=np.zeros((nu, nu)),
        L=np.zeros((nu, nu)),
        rhs=np.zeros(nu),
        udot=np.zeros(nu),
        locked=(M.locked0.copy() if locked is None else np.asarray(locked, dtype=np.int64).copy()),
        Zs=np.zeros((nu, 6)),
        GZ=np.zeros((nu, 6)),
        tR=np.zeros((4, 3, 3)),
        tH=np.zeros((2, 3, 6)),
        t3=np.zeros((12, 3)),
        t6=np.zeros(6),
        g=np.zeros(3),
        W=np.zeros(workspace_size(nl)),
        dofpar=dofpar,
        xd=np.zeros(int(M.nq) + nu),
        **fam_arrays,
    )


def family_source(families=FAMILIES) -> tuple[str, dict]:
    """Python source of the families' part of the right-hand side, generated from their records, and
    the globals it needs (the kernels). Each family's calls run in registry order, skipped when the
    family's guard is false (an empty family would still pass a dozen arrays per call).

    >>> src, _ = family_source()
    >>> print(src.splitlines()[1].strip())
    if M.mf_P.shape[0] > 0:  # mass_flow
    """
    glb: dict = {}
    lines = ["def family_loads(t, x, M, D):"]
    k = 0
    for fam in families:
        if not fam.calls:
            continue
        guarded = fam.guard != "True"
        lines.append(f"    if {fam.guard}:  # {fam.name}" if guarded else f"    # {fam.name}")
        pad = "        " if guarded else "    "
        for call in fam.calls:
            mod, _, attr = call.kernel.partition(":")
            glb[f"_k{k}"] = getattr(importlib.import_module(mod), attr)
            lines.append(f"{pad}_k{k}({', '.join(call.args)})")
            k += 1
    lines.append("    return")
    outs = [f"D.{o.field}" for fam in families for o in fam.outputs]
    lines += ["", "", "def family_outputs(D):", f"    return ({', '.join(outs)},)"]
    return "\n".join(lines) + "\n", glb


def _compile_families():
    src, glb = family_source()
    glb["__name__"] = "kanemb.kernels.rhs.generated"
    exec(compile(src, "<kanemb.kernels.rhs: generated from kanemb.forces.FAMILIES>", "exec"), glb)
    # Inlined at the IR level into the cached entry points below (never cached on their own: the
    # digest that guards numba's cache covers the family records they are generated from).
    return (
        kernel(glb["family_loads"], inline="always", cache=False),
        kernel(glb["family_outputs"], inline="always", cache=False),
    )


family_loads, family_outputs = _compile_families()
FAMILY_SOURCE = family_source()[0]


@kernel(inline="always")
def _loads_body(t, x, M, D, full):
    forward_kinematics(M, D, x, full)
    nl = M.link_parent.shape[0]
    for k in range(nl):
        D.m[k] = M.link_mass[k]
        D.mdot[k] = 0.0
        for i in range(3):
            D.F[k, i] = 0.0
            D.T[k, i] = 0.0
            D.vexch[k, i] = D.v[k, i]
            for j in range(3):
                D.Ib[k, i, j] = M.link_inertia[k, i, j]
                D.Idot[k, i, j] = 0.0
        if M.link_has_added[k]:
            for i in range(6):
                for j in range(6):
                    D.A[k, i, j] = 0.0
    for a in range(D.Q.shape[0]):
        D.Q[a] = 0.0
    family_loads(t, x, M, D)


@kernel(inline="always")
def _evaluate_body(t, x, M, D):
    _loads_body(t, x, M, D, False)  # the solvers read the joint columns of Omega, V only
    return solve(M, D)


@kernel
def evaluate_loads(t, x, M, D):
    """Kinematics and all compiled loads at (t, x), stopping before assembly (Python loads go next).
    Omega and V are formed on every support column here (the right-hand side forms the joints' own)."""
    _loads_body(t, x, M, D, True)


@kernel
def solve_loaded(M, D):
    """Assemble Kane's equations from the loads in D and solve for D.udot. False if singular."""
    return solve(M, D)


@kernel(inline="always")
def rhs_body(t, x, M, D, xdot):
    """`rhs`, inlined where it is called: the integrators call it so at their one stage call site,
    because a call passes the Model and Data tuples flattened into several hundred machine words
    (about 0.25 us of a 12-DoF right-hand side of about 1.4 us)."""
    ok = _evaluate_body(t, x, M, D)
    quaternion_rates(M, x, xdot, M.qgain)
    nq = M.nq
    for a in range(D.udot.shape[0]):
        xdot[nq + a] = D.udot[a]
    return ok


@kernel
def rhs(t, x, M, D, xdot):
    """xdot = f(t, x) into xdot; returns False when the mass matrix is not positive definite.

    The whole evaluation is inlined here, once (numba IR inlining of `_evaluate_body`): a call would
    pass the model and data tuples flattened into a few hundred machine words.
    """
    return rhs_body(t, x, M, D, xdot)


@kernel(inline="always")
def evaluate_state_body(t, x, M, D):
    """`evaluate_state`, inlined where it is called (kanemb.simulate.integrators.write_samples)."""
    _loads_body(t, x, M, D, False)


@kernel
def evaluate_state(t, x, M, D):
    """Kinematics and compiled loads at (t, x) without the solve: all that a recorded sample row and
    an event signal read (poses, velocities, masses, the families' outputs; kanemb.simulate.sampling),
    at about half the cost of `evaluate` for the 12-DoF PRPS. D.udot and D.xd keep what they held;
    Omega and V hold only the joints' own columns, as after `rhs`."""
    evaluate_state_body(t, x, M, D)


@kernel
def evaluate(t, x, M, D):
    """Evaluate everything at (t, x); D.udot holds the generalized accelerations (and D.xd the state
    derivative). False if singular.

    It calls `rhs` rather than inlining the evaluation a second time: a compiled copy of the whole
    right-hand side costs about 20 s of numba compile time, and evaluate runs only at output samples.
    """
    return rhs(t, x, M, D, D.xd)
