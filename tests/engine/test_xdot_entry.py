"""Model.xdot and Model.udot from Python through the pointer-table entry (kanemb.kernels.entry).

Oracle: the compiled `kanemb.kernels.rhs.rhs(t, x, M, D, xdot)` called through numba's ordinary
dispatch with a fresh Data of its own. The table path must give the same numbers bit for bit (and
leave the same values in every Data array, which the recorder and the events read), on random states
of the 12-DoF PRPS, the three-canopy cluster and a model with Python loads; the own Data reused when
none is given must not carry anything from one call to the next; the singular-matrix error is the
one raised before; the lifetime rules of the tables hold.
"""

from __future__ import annotations

import copy
import gc
import pickle
import threading
from collections import namedtuple
from pathlib import Path

import numpy as np
import pytest

import kanemb as kb
from kanemb.kernels import entry
from kanemb.kernels.jit import kernel
from kanemb.kernels.rhs import rhs
from kanemb.model.model import Model
from kanemb.parachute.prps import prps_system

MODELS = Path(__file__).resolve().parents[2] / "models"


def random_state(model, rng, scale=1.0):
    """x0 with every speed and (non-quaternion) coordinate perturbed; quaternions renormalised."""
    x = model.initial_state()
    x[model.nq :] += scale * rng.normal(size=model.nu)
    for name, j in model.joint_info.items():
        qs = model.q_slice(name)
        if j["type"] in ("free", "ball"):
            q = x[qs][-4:] + 0.2 * rng.normal(size=4)
            x[qs.stop - 4 : qs.stop] = q / np.linalg.norm(q)
            if j["type"] == "free":
                x[qs.start : qs.start + 3] += rng.normal(size=3)
        else:
            x[qs] += 0.05 * rng.normal(size=j["nq"])
    return x


def reference(model, t, x):
    """(xdot, Data) from numba's ordinary call of the compiled rhs with a fresh Data."""
    D = model.make_data()
    out = np.zeros(model.nq + model.nu)
    ok = rhs(float(t), np.array(x, dtype=float), model.arrays, D, out)
    assert ok
    return out, D


@pytest.fixture(scope="module")
def prps():
    return prps_system().compile()


@pytest.fixture(scope="module")
def cluster():
    return kb.load_model(MODELS / "clusters" / "three_mains.yaml")


@pytest.mark.parametrize("which", ["prps", "cluster"])
def test_table_path_is_bit_identical_to_the_compiled_rhs(which, request):
    model = request.getfixturevalue(which)
    rng = np.random.default_rng(17)
    D = model.make_data()
    for k in range(12):
        t = float(rng.uniform(0.0, 20.0))
        x = random_state(model, rng)
        ref, Dref = reference(model, t, x)
        got = model.xdot(t, x, D)
        assert np.array_equal(got, ref), k
        # every Data array the evaluation fills holds the same values: the table views D's memory
        # (D.xd is where udot, below, and evaluate put the state derivative; xdot writes its output)
        for name, a, b in zip(D._fields, D, Dref, strict=True):
            if name == "xd":
                continue
            assert np.array_equal(a, b, equal_nan=True), (k, name)
        assert np.array_equal(model.udot(t, x, D), ref[model.nq :])
        out = np.full(model.nq + model.nu, np.nan)
        assert model.xdot(t, x, D, out=out) is out
        assert np.array_equal(out, ref)
        assert not np.array_equal(ref[model.nq :], np.zeros(model.nu))  # the evaluation did something


@pytest.mark.parametrize("which", ["prps", "cluster"])
def test_own_data_carries_nothing_between_calls(which, request):
    """Without a Data the Model reuses its own: each result still equals a fresh-Data evaluation,
    whatever was evaluated before (states far apart, in both orders)."""
    model = request.getfixturevalue(which)
    rng = np.random.default_rng(5)
    states = [(float(rng.uniform(0, 30)), random_state(model, rng, scale=3.0)) for _ in range(6)]
    refs = [reference(model, t, x)[0] for t, x in states]
    for order in (range(6), reversed(range(6))):
        for i in order:
            t, x = states[i]
            assert np.array_equal(model.xdot(t, x), refs[i]), i
            assert np.array_equal(model.udot(t, x), refs[i][model.nq :]), i


def test_the_table_reaches_the_compiled_rhs_the_dispatcher_uses(prps):
    """No second specialization of the RHS (a cold one costs tens of seconds): the namedtuple types
    come from the pair itself."""
    D = prps.make_data()
    out = np.zeros(prps.nq + prps.nu)
    rhs(0.0, prps.initial_state(), prps.arrays, D, out)
    n = len(rhs.overloads)
    prps.xdot(0.0, prps.initial_state(), prps.make_data())
    assert len(rhs.overloads) == n


def test_each_data_gets_its_own_table(prps):
    """Two Data with different locked speeds give their own results (the table is bound to the Data
    it was made for), and a Data's table outlives every other reference to it."""
    rng = np.random.default_rng(3)
    x = random_state(prps, rng)
    free = prps.make_data()
    locked = prps.make_data(locked=np.ones(prps.nu, dtype=np.int64))
    a = prps.xdot(1.0, x, free)
    b = prps.xdot(1.0, x, locked)
    assert np.array_equal(a, reference(prps, 1.0, x)[0])
    assert np.array_equal(b[prps.nq :], np.zeros(prps.nu))  # every speed locked: no acceleration
    assert not np.array_equal(a[prps.nq :], b[prps.nq :])
    # Data made and dropped one after the other: their ids recur, their tables must not be confused
    ref = reference(prps, 1.0, x)[0]
    for _ in range(3 * 8):
        assert np.array_equal(prps.xdot(1.0, x, prps.make_data()), ref)
        gc.collect()
    assert len(prps._rhs_calls) <= 8
    assert np.array_equal(prps.xdot(1.0, x, locked), b)
    # a Data with one array replaced is another Data: it gets its own table, which sees the new array
    relocked = locked._replace(locked=np.zeros(prps.nu, dtype=np.int64))
    assert np.array_equal(prps.xdot(1.0, x, relocked), a)
    assert np.array_equal(prps.xdot(1.0, x, locked), b)


def test_entry_is_a_kernel_compiled_lazily():
    """The entries run without numba's reference counting (kanemb.kernels.jit.kernel), and importing
    kanemb compiles nothing for them: they compile on their first call (a fresh process here)."""
    import subprocess
    import sys

    for d in (entry.rhs_table, entry.loads_table, entry.solve_table):
        assert d.targetoptions["_nrt"] is False, d
    code = (
        "import kanemb, kanemb.model.model; from kanemb.kernels import entry as e; "
        "print(len(e.rhs_table.overloads), len(e.loads_table.overloads), len(e.solve_table.overloads))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["0", "0", "0"]


def test_state_and_output_are_checked(prps):
    n = prps.nq + prps.nu
    x0 = prps.x0  # read-only: evaluated on a copy, left as it was
    before = x0.copy()
    assert np.array_equal(prps.xdot(0.0, x0), reference(prps, 0.0, x0)[0])
    assert np.array_equal(prps.xdot(0.0, list(x0)), reference(prps, 0.0, x0)[0])
    assert np.array_equal(prps.xdot(0, np.repeat(x0, 2)[::2]), prps.xdot(0.0, x0))  # strided: a copy
    assert np.array_equal(x0, before)
    with pytest.raises(ValueError, match=rf"expected \({n},\)"):
        prps.xdot(0.0, x0[:-1])
    with pytest.raises(ValueError, match=rf"expected \({n},\)"):
        prps.udot(0.0, np.zeros((1, n)))
    with pytest.raises(ValueError, match="out must be"):
        prps.xdot(0.0, x0, out=np.zeros(n, dtype=np.float32))
    with pytest.raises(ValueError, match="out must be"):
        prps.xdot(0.0, x0, out=np.zeros(2 * n)[::2])


def test_data_of_another_model_is_refused(prps, cluster):
    with pytest.raises(
        ValueError,
        match=rf"data field 'Om' is float64\[4, 3, {cluster.nu}\]; this model needs float64\[4, 3, {prps.nu}\]",
    ):
        prps.xdot(0.0, prps.x0, cluster.make_data())
    with pytest.raises(ValueError, match="make_data"):
        prps.xdot(0.0, prps.x0, tuple(prps.make_data()))


def test_singular_mass_matrix_still_names_the_joint():
    """The rigid chain's canopy (no apparent mass) stripped of mass and inertia in the Model arrays:
    the compiled rhs refuses, and Model.xdot / udot raise the error naming the canopy's joint."""
    rigid = prps_system(parachute=False, tension_only=False).compile()
    k = rigid.body_link["canopy"]
    mass = rigid.arrays.link_mass.copy()
    inertia = rigid.arrays.link_inertia.copy()
    mass[k] = 0.0
    inertia[k] = 0.0
    r = rigid
    arrays = r.arrays._replace(link_mass=mass, link_inertia=inertia)
    bare = Model(
        r.system, arrays, r.body_names, r.body_link, r.joint_info, r.force_index, r.links, r.initial_state()
    )
    bad = [jn for jn, j in rigid.joint_info.items() if j["child"] == "canopy"][0]
    x = rigid.initial_state()
    assert rigid.xdot(0.0, x) is not None
    assert not rhs(0.0, x, bare.arrays, bare.make_data(), np.zeros_like(x))
    with pytest.raises(kb.SimulationError, match=f"joint '{bad}' moves no mass"):
        bare.xdot(0.0, x)
    with pytest.raises(kb.SimulationError, match=f"joint '{bad}' moves no mass"):
        bare.udot(0.0, x, bare.make_data())


def _ball(push: bool):
    s = kb.System("pushed")
    s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.2, 0.3], points={"tip": [0.0, 0.0, 0.5]}))
    s.add_joint(kb.Joint("free", type="free", parent="world", child="ball", velocity=[1.0, 0, 3.0]))
    s.add_force(kb.forces.Gravity("g"))
    if push:
        s.add_force(
            kb.forces.PythonForce(
                "push",
                body="ball",
                point="tip",
                function=lambda t, p, v, R, w: ([3.0, -2.0 * t, 1.0], [0.0, 0.5, t]),
            )
        )
    return s.compile()


def python_loads_reference(model, t, x):
    """The Python-load evaluation through numba's ordinary calls with a fresh Data."""
    from kanemb.forces.python_force import add_python_loads
    from kanemb.kernels.kinematics import quaternion_rates
    from kanemb.kernels.rhs import evaluate_loads, solve_loaded

    D = model.make_data()
    M = model.arrays
    out = np.zeros(model.nq + model.nu)
    evaluate_loads(t, x, M, D)
    add_python_loads(model.python_loads, t, D)
    assert solve_loaded(M, D)
    quaternion_rates(M, x, out, M.qgain)
    out[model.nq :] = D.udot
    return out


def test_python_loads_model_reuses_its_data_exactly():
    """The Python-load path (compiled loads, Python loads, solve) with the Model's own Data equals a
    fresh Data; the load acts: the CM acceleration differs from the unpushed ball's by |F| / m."""
    model, plain = _ball(True), _ball(False)
    assert model.python_loads and not plain.python_loads
    model.xdot(0.0, model.x0)
    assert all(table is not None for _, table, _ in model._rhs_calls.values())  # the table path ran
    rng = np.random.default_rng(11)
    for _ in range(5):
        t = float(rng.uniform(0, 5))
        x = random_state(model, rng)
        fresh = model.xdot(t, x, model.make_data())
        assert np.array_equal(fresh, python_loads_reference(model, t, x))
        assert np.array_equal(model.xdot(t, x), fresh)
        assert np.array_equal(model.udot(t, x), fresh[model.nq :])
        extra = fresh[model.nq : model.nq + 3] - plain.xdot(t, x)[model.nq : model.nq + 3]
        assert abs(np.linalg.norm(extra) - np.sqrt(10.0 + 4.0 * t * t) / 2.0) <= 1e-12


def test_model_pickles_and_copies_after_evaluation(prps):
    x = prps.initial_state()
    a = prps.xdot(0.0, x)
    for other in (pickle.loads(pickle.dumps(prps)), copy.deepcopy(prps)):
        assert other._rhs_calls == {}
        assert np.array_equal(other.xdot(0.0, x), a)


def test_threads_each_use_their_own_data(prps):
    rng = np.random.default_rng(23)
    states = [random_state(prps, rng) for _ in range(4)]
    refs = [reference(prps, 0.5, x)[0][prps.nq :] for x in states]
    bad = []

    def work(i):
        for _ in range(300):
            if not np.array_equal(prps.udot(0.5, states[i]), refs[i]):
                bad.append(i)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not bad


Packed = namedtuple("Packed", "a b n g flag")


@kernel(cache=False)
def _sum_packed(table, tyref):
    P = entry._rebuild(table, tyref)
    s = 0.0
    for i in range(P.a.shape[0]):
        for j in range(P.a.shape[1]):
            s += P.a[i, j] * (i + 1) * (j + 2)
    for i in range(P.b.shape[0]):
        P.b[i] = 10.0 * P.b[i]  # written through the view
    return s + P.n * P.g + (100.0 if P.flag else 0.0)


def test_rebuilt_tuple_views_strided_arrays_and_carries_scalars():
    """_rebuild handles any layout (the strides are in the table) and int, float and bool fields."""
    import numba

    base = np.arange(30.0).reshape(5, 6)
    a = base[::2, 1::2]  # neither C- nor F-contiguous
    b = np.arange(8.0)[::3]
    p = Packed(a, b, np.int64(7), 0.1, True)
    ty = numba.typeof(p)
    assert ty[0].layout == "A"
    want = (
        sum(a[i, j] * (i + 1) * (j + 2) for i in range(a.shape[0]) for j in range(a.shape[1])) + 0.7 + 100.0
    )
    b_before = b.copy()
    assert _sum_packed(entry.table_of(p), ty) == want
    assert np.array_equal(b, 10.0 * b_before)
    assert np.array_equal(base[1], np.arange(6.0, 12.0))  # only the viewed elements were read


def test_table_refuses_fields_it_cannot_hold_and_the_model_falls_back(prps, monkeypatch):
    with pytest.raises(TypeError, match="field 'n'"):
        entry.table_of(Packed(np.zeros(2), np.zeros(2), "seven", 0.1, True))
    with pytest.raises(TypeError, match="field 'n'"):
        entry.table_of(Packed(np.zeros(2), np.zeros(2), 2**64, 0.1, True))

    def refuse(M, D):
        raise TypeError("no table")

    monkeypatch.setattr("kanemb.model.model.RhsTable", refuse)
    x = random_state(prps, np.random.default_rng(2))
    assert np.array_equal(prps.xdot(0.3, x, prps.make_data()), reference(prps, 0.3, x)[0])
    pushed = _ball(True)
    x = random_state(pushed, np.random.default_rng(4))
    assert np.array_equal(pushed.xdot(0.3, x), python_loads_reference(pushed, 0.3, x))
    assert np.array_equal(pushed.udot(0.3, x), python_loads_reference(pushed, 0.3, x)[pushed.nq :])


Kinds = namedtuple("Kinds", "c f a ro empty i big flag x s")


def test_cached_type_is_numbas_typeof():
    """type_of caches numba.typeof by what it reads of each field: every layout, a read-only array,
    an empty one, Python and numpy scalars (a Python int beyond int64 types differently)."""
    import numba

    ro = np.zeros(3)
    ro.setflags(write=False)
    base = np.zeros((4, 6))
    cases = [
        Kinds(base, base.T, base[:, ::2], ro, np.zeros((0, 3)), 3, 2**63 + 1, True, 0.5, np.int64(4)),
        Kinds(
            base, base, base, np.zeros(3), np.zeros((0, 3)), -(2**63), 5, np.bool_(False), 1.5, np.float64(4)
        ),
    ]
    for k in cases + cases:  # the second pass reads the cache
        assert entry.type_of(k) == numba.typeof(k)
    assert entry.type_of(cases[0]) != entry.type_of(cases[1])
