"""The right-hand side called from Python at a fixed, cheap signature: a pointer table.

Calling the compiled `kanemb.kernels.rhs.rhs(t, x, M, D, xdot)` from Python makes numba type and
unbox the Model and Data namedtuples (about a hundred arrays) on every call: about 9 us, several
times the 12-DoF PRPS right-hand side itself. `RhsTable` binds one (Model arrays, Data) pair
instead: it packs the address, shape and strides of every array of both namedtuples (and the
value of every scalar field) into two int64 tables once, and a compiled entry, `rhs_table`,
rebuilds the two namedtuples from the tables inside compiled code (no copy: the rebuilt arrays
view the same memory) and calls the same compiled `rhs`. A call from Python then passes the time,
four small arrays (the two tables, x, xdot) and two type markers straight to the compiled overload's
entry point (no type dispatch).

The tables are built from the namedtuples' fields at run time, so arrays added to the Model or to
the Data are covered without a list kept here. The namedtuple types are `numba.typeof` of the pair
itself (cached by what typeof reads of each field, `type_of`), so the compiled `rhs` reached through
the table is the very specialization the integrators and the dispatcher use (not a second compile).

Lifetime rules (the table holds raw addresses):

* An `RhsTable` keeps references to its Model arrays and Data, so their arrays live as long as it.
* The arrays must not be reallocated or retyped under it: never `ndarray.resize(..., refcheck=False)`,
  assign `.shape`/`.dtype`, or otherwise change an array of a Data that has a table (a namedtuple's
  arrays cannot be replaced; make a new Data with `Model.make_data` instead: it gets its own table).
* The entry does not check its arguments: `RhsTable.__call__` takes x and xdot already checked
  (float64, C-contiguous, writable, length nq + nu), as `Model.xdot` does.

`rhs_table` (and, for models with Python loads, `loads_table` and `solve_table`) is compiled on
first use (numba's on-disk cache keeps it for later processes), never at import.

>>> import numpy as np
>>> import kanemb as kb
>>> s = kb.System("ball")
>>> s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.1, 0.1]))
>>> s.add_joint(kb.Joint("free", type="free", parent="world", child="ball", velocity=[0, 0, 10.0]))
>>> s.add_force(kb.forces.Gravity("g"))
>>> m = s.compile()
>>> D = m.make_data()
>>> call = RhsTable(m.arrays, D)
>>> x = m.initial_state(); out = np.zeros(m.nq + m.nu)
>>> bool(call(0.0, x, out)), out[m.nq + 2].round(5).item()
(True, -9.80665)
"""

from __future__ import annotations

import functools

import numba
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

from kanemb.kernels.jit import kernel
from kanemb.kernels.kinematics import quaternion_rates
from kanemb.kernels.rhs import evaluate_loads, rhs, solve_loaded


def table_of(nt) -> np.ndarray:
    """The int64 table of a namedtuple of arrays and scalars: per array field its address, shape and
    strides [bytes]; per scalar field its value (a float as its IEEE-754 bits). Raises TypeError for
    a field of another kind (the caller then takes numba's ordinary call)."""
    rows: list[int] = []
    for name, v in zip(nt._fields, nt, strict=True):
        if isinstance(v, np.ndarray):
            rows.append(v.ctypes.data)
            rows.extend(v.shape)
            rows.extend(v.strides)
        elif isinstance(v, (bool, np.bool_, int, np.integer)) and -(2**63) <= int(v) < 2**63:
            rows.append(int(v))
        elif isinstance(v, (float, np.floating)):
            rows.append(int(np.float64(v).view(np.int64)))
        else:
            raise TypeError(
                f"field '{name}' of {type(nt).__name__} is a {type(v).__name__}, not an array or scalar"
            )
    return np.array(rows, dtype=np.int64)


@intrinsic
def _rebuild(typingctx, table, tyref):
    """The namedtuple of type tyref with every array viewing the memory named by table (see table_of)."""
    nty = tyref.instance_type
    for fty in nty:
        if not isinstance(fty, (types.Array, types.Integer, types.Float, types.Boolean)):
            return None

    def codegen(context, builder, sig, args):
        base = make_array(sig.args[0])(context, builder, args[0]).data
        k = 0

        def word():
            nonlocal k
            v = builder.load(cgutils.gep(builder, base, k))
            k += 1
            return v

        values = []
        for fty in nty:
            if isinstance(fty, types.Array):
                ary = make_array(fty)(context, builder)
                dtype = context.get_data_type(fty.dtype)
                data = builder.inttoptr(word(), dtype.as_pointer())
                shape = [word() for _ in range(fty.ndim)]
                strides = [word() for _ in range(fty.ndim)]
                populate_array(
                    ary,
                    data=data,
                    shape=shape,
                    strides=strides,
                    itemsize=context.get_abi_sizeof(dtype),
                    meminfo=None,
                )
                values.append(ary._getvalue())
            elif isinstance(fty, types.Float):
                bits = builder.bitcast(word(), context.get_value_type(types.float64))
                values.append(context.cast(builder, bits, types.float64, fty))
            elif isinstance(fty, types.Boolean):
                values.append(context.cast(builder, word(), types.int64, fty))
            else:
                values.append(context.cast(builder, word(), types.int64, fty))
        return context.make_tuple(builder, nty, values)

    return nty(table, tyref), codegen


@kernel
def rhs_table(mtable, dtable, mtype, dtype, t, x, xdot):
    """`rhs(t, x, M, D, xdot)` with M and D rebuilt from their tables (see table_of); the tables come
    first so that `functools.partial` can bind them."""
    return rhs(t, x, _rebuild(mtable, mtype), _rebuild(dtable, dtype), xdot)


@kernel
def loads_table(mtable, dtable, mtype, dtype, t, x):
    """`evaluate_loads(t, x, M, D)` through the tables (models with Python loads: they come next)."""
    evaluate_loads(t, x, _rebuild(mtable, mtype), _rebuild(dtable, dtype))


@kernel
def solve_table(mtable, dtable, mtype, dtype, x, xdot):
    """`solve_loaded(M, D)` through the tables, then xdot = [qdot; udot] as `rhs` ends; False if
    the mass matrix is singular."""
    M = _rebuild(mtable, mtype)
    D = _rebuild(dtable, dtype)
    ok = solve_loaded(M, D)
    quaternion_rates(M, x, xdot, M.qgain)
    nq = M.nq
    for a in range(D.udot.shape[0]):
        xdot[nq + a] = D.udot[a]
    return ok


_F8_VECTOR = types.Array(types.float64, 1, "C")
_I8_VECTOR = types.Array(types.int64, 1, "C")
_TYPES: dict = {}  # field-kind key -> numba type of the namedtuple (see type_of)
_ENTRIES: dict = {}  # (kernel name, Model type, Data type) -> the compiled entry point


def _kind(v):
    """What numba.typeof reads of a field (None: not known here, ask numba.typeof)."""
    t = type(v)
    if t is np.ndarray:
        f = v.flags
        return (v.dtype, v.ndim, f.c_contiguous, f.f_contiguous, f.writeable)
    if t is int:  # typeof depends on the value's range
        return (t, -(2**63) <= v < 2**63)
    if t is float or t is bool or isinstance(v, np.generic):
        return t
    return None


def type_of(nt):
    """numba.typeof(nt) (its argument type) for a namedtuple of arrays and scalars, cached by what
    typeof reads of each field (dtype, ndim, contiguity, writability): numba.typeof itself takes
    several us per array."""
    key = (type(nt), *map(_kind, nt))
    ty = _TYPES.get(key)
    if ty is None:
        ty = numba.typeof(nt)
        if None not in key and len(_TYPES) < 256:
            _TYPES[key] = ty
    return ty


class RhsTable:
    """The compiled right-hand side bound to one (Model arrays M, Data D) pair:
    `call(t, x, xdot) -> bool` is `rhs(t, x, M, D, xdot)` without numba's per-call unboxing of M and D.
    x and xdot must be float64, C-contiguous, writable vectors of length nq + nu (not checked here).
    model_part: `other.model_part` of an RhsTable of the same M, to skip packing M again.
    Raises TypeError when a field is neither an array nor a scalar (use `rhs` then)."""

    __slots__ = ("M", "D", "_mtable", "_dtable", "_mtype", "_dtype", "_bound")

    def __init__(self, M, D, model_part=None):
        self.M = M
        self.D = D
        if model_part is not None and model_part[0] is M:
            _, self._mtable, self._mtype = model_part
        else:
            self._mtable, self._mtype = table_of(M), type_of(M)
        self._dtable = table_of(D)
        self._dtype = type_of(D)
        self._bound = {}

    @property
    def model_part(self):
        """(M, M's table, M's numba type), for another RhsTable of the same M."""
        return (self.M, self._mtable, self._mtype)

    def __call__(self, t, x, xdot) -> bool:
        return self.bound()(t, x, xdot)

    def bound(self):
        """call(t, x, xdot) -> bool, `rhs(t, x, M, D, xdot)`: the compiled entry with the tables bound
        (a C-level partial, no Python frame per call; it holds the tables, not M and D: keep this
        RhsTable alive with it). Compiles `rhs_table` for these types on first use (or loads it
        from numba's cache)."""
        return self._entry(rhs_table, (types.float64, _F8_VECTOR, _F8_VECTOR))

    def loads(self):
        """call(t, x): `evaluate_loads(t, x, M, D)` (kinematics and the compiled loads), bound."""
        return self._entry(loads_table, (types.float64, _F8_VECTOR))

    def solve(self):
        """call(x, xdot) -> bool: `solve_loaded(M, D)`, then xdot = [qdot; udot], bound."""
        return self._entry(solve_table, (_F8_VECTOR, _F8_VECTOR))

    def _entry(self, dispatcher, rest):
        f = self._bound.get(dispatcher)
        if f is None:
            key = (dispatcher.py_func.__name__, self._mtype, self._dtype)
            entry = _ENTRIES.get(key)
            if entry is None:
                sig = (_I8_VECTOR, _I8_VECTOR, types.TypeRef(self._mtype), types.TypeRef(self._dtype), *rest)
                entry = _ENTRIES[key] = dispatcher.compile(sig)  # the overload's entry point
            f = self._bound[dispatcher] = functools.partial(
                entry, self._mtable, self._dtable, self._mtype, self._dtype
            )
        return f
