"""The sympy.physics.mechanics oracles (tests/test_kane_vs_sympy.py, tests/oracles) run against each
solver path, forced: Model.udot is replaced by the udot of the same model compiled with
`solver.dynamics: dense` or `recursive` (its compiled right-hand side), so the comparisons check
both solvers at the oracles' own tolerance (1e-10 relative) on the pendulum, the double pendulum
and the 12-DoF payload-riser-canopy chain (free, universal, prismatic and ball joints in series,
drag, joint spring)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from kanemb.kernels.dynamics import PATHS
from kanemb.model import Model

_PATH = Path(__file__).resolve().parents[1] / "test_kane_vs_sympy.py"
_spec = importlib.util.spec_from_file_location("kanemb_sympy_oracle_tests", _PATH)
tks = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(tks)

CASES = [
    "test_pendulum_vs_sympy",
    "test_double_pendulum_vs_sympy",
    "test_chain_vs_sympy",
    "test_chain_no_drag_vs_sympy",
]


@pytest.fixture(scope="module")
def sympy_oracles():
    return {
        "pendulum": tks.pendulum_oracle(tks.PEND_AXIS),
        "double_pendulum": tks.double_pendulum_oracle(*tks.DPEND_AXES),
        "chain": tks.chain_oracle(),
    }


@pytest.fixture(params=["dense", "recursive"])
def forced_udot(request, monkeypatch):
    """Model.udot on one path whatever the model's size; records the paths that ran."""
    path = request.param
    original = Model.udot
    compiled = {}
    calls = []

    def udot(self, t, x, data=None):
        if id(self) not in compiled:
            s = self.system.copy()
            s.set_solver(dynamics=path)
            compiled[id(self)] = (self, s.compile())  # the model kept alive: ids stay unique
        m = compiled[id(self)][1]
        calls.append(int(m.arrays.dyn_path))
        return original(m, t, x)

    monkeypatch.setattr(Model, "udot", udot)
    return PATHS[path], calls


@pytest.mark.parametrize("case", CASES)
def test_sympy_oracle_on_each_path(case, sympy_oracles, forced_udot):
    path, calls = forced_udot
    getattr(tks, case)(sympy_oracles)
    assert len(calls) >= 5 and set(calls) == {path}  # the comparisons went through that path
