"""Every compiled function on the hot path is a `kanemb.kernels.jit.kernel`: no reference counting.

A plain `numba.njit` kernel would put an atomic increment/decrement pair on every Model/Data array it
reads (measured at 80 % of an RHS evaluation), so a regression here is a silent 3x slow-down.
"""

import importlib

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import kanemb as kb

HOT_PATH = [
    "kanemb.environment",
    "kanemb.kernels.rotation",
    "kanemb.kernels.kinematics",
    "kanemb.kernels.dynamics",
    "kanemb.kernels.rhs",
    "kanemb.forces.gravity",
    "kanemb.forces.springs",
    "kanemb.forces.drag",
    "kanemb.forces.applied",
    "kanemb.forces.massflow",
    "kanemb.parachute.canopy",
    "kanemb.parachute.cluster",
    "kanemb.simulate.integrators",
    "kanemb.simulate.jacobian",
    "kanemb.simulate.sampling",
]


def _dispatchers(modname):
    mod = importlib.import_module(modname)
    return [
        (name, obj)
        for name, obj in vars(mod).items()
        if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == modname
    ]


@pytest.mark.parametrize("modname", HOT_PATH)
def test_hot_path_kernels_compile_without_refcounting(modname):
    found = _dispatchers(modname)
    assert found, f"{modname} defines no compiled kernels: the list above is out of date"
    plain = [name for name, d in found if d.targetoptions.get("_nrt", True) is not False]
    assert not plain, (
        f"{modname}: {plain} compiled with numba's reference counting; use kanemb.kernels.jit.kernel"
    )


def test_kernel_rejects_allocation_at_compile_time():
    from numba.core.errors import NumbaError

    from kanemb.kernels.jit import kernel

    @kernel(cache=False)
    def allocates(n):
        return np.zeros(n)

    with pytest.raises(NumbaError):
        allocates(3)


def test_rhs_without_refcounting_matches_python_callable_path():
    """The same numbers reach the integrator (njit -> njit) and Python (model.xdot)."""
    from kanemb.kernels.rhs import rhs

    s = kb.System("pend")
    s.set_environment(gravity=[0, 0, -9.81], atmosphere={"model": "constant", "density": 1.2}, wind={})
    s.add_body(kb.Body("bob", mass=2.0, inertia=[0.1, 0.1, 0.05], cm=[0, 0, -1.0]))
    s.add_joint(
        kb.Joint(
            "hinge",
            type="revolute",
            parent="world",
            child="bob",
            parent_point=[0, 0, 0],
            axis=[1, 0, 0],
            q=0.3,
        )
    )
    s.add_force(kb.forces.Gravity("gravity"))
    m = s.compile()
    D = m.make_data()
    xd = np.zeros_like(m.x0)
    assert rhs(0.0, m.x0, m.arrays, D, xd)
    I_hinge = 0.1 + 2.0 * 1.0**2
    assert xd[1] == pytest.approx(-2.0 * 9.81 * 1.0 * np.sin(0.3) / I_hinge, rel=1e-12)
    assert np.allclose(m.xdot(0.0, m.x0, D), xd, rtol=0, atol=1e-15)


def test_cached_kernels_from_other_sources_are_dropped(tmp_path):
    """numba checks only the defining file's stamp; kanemb drops a cache directory compiled from other
    kernel sources (a caller's cache holds the code of kernels it inlined from other files)."""
    from kanemb.kernels.jit import _STAMP, drop_stale_cache, kernel_sources_digest

    cache = tmp_path / "__pycache__"
    assert drop_stale_cache(str(cache)) is False  # a new directory is stamped, nothing to drop
    assert (cache / _STAMP).read_text().strip() == kernel_sources_digest()
    (cache / "rhs.rhs-100.py311.nbi").write_bytes(b"index")
    (cache / "rhs.rhs-100.py311.1.nbc").write_bytes(b"code")
    assert drop_stale_cache(str(cache)) is False  # same sources: the cache is kept
    assert sorted(p.name for p in cache.iterdir() if p.suffix in (".nbi", ".nbc")) == [
        "rhs.rhs-100.py311.1.nbc",
        "rhs.rhs-100.py311.nbi",
    ]
    (cache / _STAMP).write_text("digest of an older checkout\n")
    assert drop_stale_cache(str(cache)) is True
    assert [p.name for p in cache.iterdir()] == [_STAMP]
    assert (cache / _STAMP).read_text().strip() == kernel_sources_digest()
