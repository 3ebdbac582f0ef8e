"""Generalized accelerations of a Model by a chosen solver path: `solve_udot`, for the tests and
benchmarks that compare the dense Kane path with the recursive one on the same loads (a run and
`Model.udot` choose the path from the model's `solver.dynamics` setting).

>>> import kanemb as kb
>>> from kanemb.model.paths import solve_udot
>>> s = kb.System("fall")
>>> s.add_body(kb.Body("b", mass=2.0, inertia=[0.1, 0.1, 0.1]))
>>> s.add_joint(kb.Joint("free", type="free", parent="world", child="b"))
>>> m = s.compile()
>>> ud, ur = (solve_udot(m, 0.0, m.x0, path=p) for p in ("dense", "recursive"))
>>> bool(abs(ud - ur).max() < 1e-12)
True
"""

from __future__ import annotations

import numpy as np

from kanemb.forces.python_force import add_python_loads
from kanemb.kernels.dynamics import solve_dense
from kanemb.kernels.recursive import solve_entry, workspace_size
from kanemb.kernels.rhs import evaluate_loads
from kanemb.model.model import raise_singular


def solve_udot(model, t, x, data=None, workspace=None, path="recursive") -> np.ndarray:
    """Generalized accelerations of `model` at (t [s], x) by one path, whatever size the model is
    (Model.udot chooses the path itself): path "recursive" (kanemb.kernels.recursive) or "dense" (the assembled
    mass matrix, kanemb.kernels.dynamics.solve_dense). The loads are those `Model.udot` applies."""
    if path not in ("recursive", "dense"):
        raise ValueError(f"path must be 'recursive' or 'dense', not {path!r}")

    D = data if data is not None else model.make_data()
    W = workspace if workspace is not None else np.zeros(workspace_size(D.m.shape[0]))
    x = np.ascontiguousarray(x, dtype=float)
    evaluate_loads(float(t), x, model.arrays, D)
    if model.python_loads:
        add_python_loads(model.python_loads, float(t), D)
    ok = solve_entry(model.arrays, D, W) if path == "recursive" else solve_dense(model.arrays, D)
    if not ok:
        raise_singular(model, D)
    return D.udot.copy()
