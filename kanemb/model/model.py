"""The compiled Model: immutable arrays plus the names that map them back to the description.

A Model never changes; events that change the system (release or drop a body, set a force parameter)
produce a new Model (kanemb.simulate.actions: `with_forces` for a set, a compile of the changed System
otherwise); a locked joint is a mask of the run, not a new Model.

>>> import kanemb as kb
>>> s = kb.System("ball")
>>> s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.1, 0.1]))
>>> s.add_joint(kb.Joint("free", type="free", parent="world", child="ball", velocity=[0, 0, 10.0]))
>>> s.add_force(kb.forces.Gravity("g"))
>>> m = s.compile()
>>> m.udot(0.0, m.x0)[:3].round(5).tolist()
[0.0, 0.0, -9.80665]
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from kanemb.description.errors import ModelError, SimulationError, did_you_mean
from kanemb.description.packing import PackedSystem, repack_forces
from kanemb.forces.python_force import add_python_loads
from kanemb.kernels.dynamics import solve_dense
from kanemb.kernels.entry import RhsTable
from kanemb.kernels.kinematics import quaternion_rates
from kanemb.kernels.rhs import DataArrays, evaluate, evaluate_loads, make_data, rhs, solve_loaded
from kanemb.simulate.run import simulate as _simulate

if TYPE_CHECKING:
    from kanemb.results.reader import Results


class Model(PackedSystem):
    """Compiled model. Attributes: nq, nu, x0, body_names (topological order), joint names, arrays;
    events, event_names, forces, force_by_name, bodies, solver, t_end [s], output, gravity [m/s^2],
    source_text and source_hash (what the simulate and fit layers read, from the description it
    came from, `system`; actions that change the system take `copy_system(share_items=True)` and
    make the next Model with `with_forces` or a compile)."""

    def __init__(self, system, arrays, order, body_link, joint_info, force_index, links, x0, python_loads=()):
        super().__init__(
            system, arrays, order, dict(body_link), joint_info, force_index, links, x0, list(python_loads)
        )
        self.x0.setflags(write=False)
        self._init_evaluation_caches()

    def _init_evaluation_caches(self):
        # id(Data) -> (Data, table, call): the compiled RHS bound to that Data (kanemb.kernels.entry); the
        # Data is held, so its id is not reused while the entry exists. Own Data per thread for the
        # calls that pass none.
        self._rhs_calls: dict = {}
        self._rhs_model_part = None  # the Model arrays' table (kanemb.kernels.entry.RhsTable.model_part)
        self._data_layout = None  # (field, shape, dtype) of make_data's arrays, for check_data
        self._data_template = None  # a Data as kanemb.kernels.rhs.make_data makes it; make_data copies it
        self._own = threading.local()

    def __getstate__(self):
        state = self.__dict__.copy()
        for k in ("_rhs_calls", "_own", "_rhs_model_part", "_data_layout", "_data_template"):
            state.pop(k, None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._init_evaluation_caches()

    # -- what the run reads beyond PackedSystem's items and settings (read through the description) ---
    @property
    def gravity(self) -> np.ndarray:
        """Gravity vector [m/s^2], inertial."""
        return np.asarray(self.system.environment["gravity"], dtype=float)

    @property
    def t_end(self) -> float:
        """End time of a run [s] (solver.t_end)."""
        return float(self.system.solver["t_end"])

    @property
    def force_by_name(self) -> dict:
        """Force descriptions by name."""
        return {f.name: f for f in self.system.forces}

    @property
    def event_names(self) -> list[str]:
        """Event names, in the order of the compiled event arrays."""
        return [e.name for e in self.system.events]

    @property
    def source_text(self) -> str:
        """The model file's text the description was loaded from ("" for a System built in Python)."""
        return getattr(self.system, "source_text", "") or ""

    @property
    def source_hash(self) -> str:
        """Hash of the model file and its includes ("" for a System built in Python)."""
        return getattr(self.system, "source_hash", "") or ""

    def copy_system(self, share_items: bool = False):
        """A copy of the description this Model was compiled from, to change and compile anew (event
        actions do: the Model itself never changes). share_items=True: a copy with its own containers
        holding the same items (System.copy), for changes that replace items."""
        return self.system.copy(share_items)

    def with_forces(self, system, names) -> Model:
        """The Model of `system`: this Model's description with only the parameters of the forces
        `names` changed (what an event's `set` does). Only those forces' families are packed anew
        (kanemb.description.packing.repack_forces); the result is the Model ``system.compile()``
        gives, which is what is returned when the change is more than that.

        >>> import copy
        >>> import kanemb as kb
        >>> s = kb.System("ball")
        >>> s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.1, 0.1]))
        >>> s.add_joint(kb.Joint("free", type="free", parent="world", child="ball"))
        >>> s.add_force(kb.forces.Drag("drag", body="ball", cds=0.5))
        >>> m = s.compile()
        >>> s2 = copy.copy(s); s2.forces = [copy.copy(s.forces[0])]
        >>> s2.forces[0].params = dict(s.forces[0].params, cds=0.8)
        >>> float(m.with_forces(s2, ["drag"]).arrays.dr_P[0, 3]), float(m.arrays.dr_P[0, 3])
        (0.8, 0.5)
        """
        p = repack_forces(self, system, names)
        return system.compile() if p is None else Model.of_packed(p)

    @classmethod
    def of_packed(cls, p) -> Model:
        """The Model of a packed system (kanemb.description.packing.PackedSystem), without packing
        again."""
        return cls(
            p.system,
            p.arrays,
            p.body_names,
            p.body_link,
            p.joint_info,
            p.force_index,
            p.links,
            p.x0,
            p.python_loads,
        )

    # -- names and slices -------------------------------------------------------------------
    @property
    def joint_names(self) -> list[str]:
        return list(self.joint_info)

    def _joint(self, name):
        if name not in self.joint_info:
            raise ModelError(
                f"unknown joint '{name}'{did_you_mean(name, self.joint_info)}; known: {', '.join(self.joint_info)}"
            )
        return self.joint_info[name]

    def q_slice(self, joint: str) -> slice:
        """Slice of the joint's coordinates in the state vector x."""
        j = self._joint(joint)
        return slice(j["qadr"], j["qadr"] + j["nq"])

    def u_slice(self, joint: str) -> slice:
        """Slice of the joint's speeds in the state vector x (offset by nq)."""
        j = self._joint(joint)
        return slice(self.nq + j["uadr"], self.nq + j["uadr"] + j["nu"])

    def initial_state(self) -> np.ndarray:
        """A writable copy of the initial state x0 = [q; u]."""
        return np.array(self.x0, dtype=float)

    # -- evaluation ---------------------------------------------------------------------------
    def make_data(self, locked: ArrayLike | None = None) -> DataArrays:
        """Fresh work arrays (Data) for this model: copies of the arrays that
        ``kanemb.kernels.rhs.make_data`` makes, which a Model makes once (the run makes a Data per
        integrator call). locked: the locked flags of the speeds (default: the model's ``locked0``).

        >>> import kanemb as kb
        >>> s = kb.System("ball")
        >>> s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.1, 0.1]))
        >>> s.add_joint(kb.Joint("free", type="free", parent="world", child="ball"))
        >>> m = s.compile()
        >>> a, b = m.make_data(), m.make_data([1, 0, 0, 0, 0, 0])
        >>> a.Mm is b.Mm, a.locked.tolist(), b.locked.tolist()
        (False, [0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0])
        """
        t = self._data_template
        if t is None:
            t = make_data(self.arrays)
            if not all(isinstance(a, np.ndarray) for a in t):
                return make_data(self.arrays, locked)
            self._data_template = t
        arrays = [a.copy() for a in t]
        if locked is not None:
            arrays[t._fields.index("locked")] = np.asarray(locked, dtype=np.int64).copy()
        return DataArrays(*arrays)

    def udot(self, t: float, x: ArrayLike, data: DataArrays | None = None) -> np.ndarray:
        """Generalized accelerations at (t [s], x) [m/s^2 or rad/s^2], a new array. data: the work
        arrays the evaluation fills (default: the Model's own, one per thread)."""
        D = data if data is not None else self._own_data()
        x = _state_vector(x, self.nq + self.nu)
        if not self._evaluate(float(t), x, D, D.xd):
            raise_singular(self, D)
        return D.udot.copy()

    def _evaluate(self, t, x, D, xdot) -> bool:
        """Everything at (t, x) into D (as kanemb.kernels.rhs.evaluate) and [qdot; udot] into xdot;
        False if the mass matrix is singular. x and xdot as Model.xdot checks them."""
        table, call = self._bound(D)
        if not self.python_loads:
            return call(t, x, xdot)
        if table is not None:  # compiled loads, the Python loads, then the solve
            table.loads()(t, x)
            add_python_loads(self.python_loads, t, D)
            return table.solve()(x, xdot)
        evaluate_loads(t, x, self.arrays, D)
        add_python_loads(self.python_loads, t, D)
        ok = solve_loaded(self.arrays, D)
        quaternion_rates(self.arrays, x, xdot, self.arrays.qgain)
        xdot[self.nq :] = D.udot
        return ok

    def xdot(
        self, t: float, x: ArrayLike, data: DataArrays | None = None, out: np.ndarray | None = None
    ) -> np.ndarray:
        """State derivative [qdot; udot] at (t [s], x = [q; u]).

        data: the work arrays the evaluation fills (a Data from `make_data`; default: the Model's
        own, one per thread). out: a float64, C-contiguous, writable vector of length nq + nu to
        write into and return (default: a new array). Raises SimulationError when the mass matrix is
        not positive definite, ValueError for an x or out of the wrong length.

        The compiled kernels are called through a pointer table bound to the Data
        (`kanemb.kernels.entry.RhsTable`, made on the first call with that Data; the numbers are
        those of `kanemb.kernels.rhs.rhs`, bit for bit; a model with Python loads runs them between
        the compiled loads and the solve). The Data's arrays must then stay as made: never resize,
        reshape in place or retype them.

        >>> import kanemb as kb
        >>> s = kb.System("ball")
        >>> s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.1, 0.1]))
        >>> s.add_joint(kb.Joint("free", type="free", parent="world", child="ball", velocity=[0, 0, 3.0]))
        >>> s.add_force(kb.forces.Gravity("g"))
        >>> m = s.compile()
        >>> out = np.zeros(m.nq + m.nu)
        >>> m.xdot(0.0, m.x0, out=out) is out, out[:3].tolist(), out[m.nq + 2].round(5).item()
        (True, [0.0, 0.0, 3.0], -9.80665)
        """
        D = data if data is not None else self._own_data()
        n = self.nq + self.nu
        if not (type(x) is np.ndarray and x.dtype is _F8 and x.ndim == 1 and len(x) == n and x.flags.carray):
            x = _state_vector(x, n)
        if out is None:
            out = np.empty(n)
        elif not _is_vector(out, n):
            raise ValueError(f"out must be a writable, C-contiguous float64 array of shape ({n},) (nq + nu)")
        if not self.python_loads:
            hit = self._rhs_calls.get(id(D))
            call = hit[-1] if hit is not None and hit[0] is D else self._bound(D)[1]
            if not call(float(t), x, out):
                raise_singular(self, D)
            return out
        if not self._evaluate(float(t), x, D, out):
            raise_singular(self, D)
        return out

    def _own_data(self) -> DataArrays:
        D = getattr(self._own, "data", None)
        if D is None:
            D = self._own.data = self.make_data()
        return D

    def _bound(self, D):
        """(table, call) for Data D, made once per Data: the pointer table (None when one cannot be
        made) and call(t, x, xdot) -> bool, the compiled RHS (None for a model with Python loads)."""
        hit = self._rhs_calls.get(id(D))
        if hit is not None and hit[0] is D:
            return hit[1:]
        check_data(self, D)
        M = self.arrays
        call = None
        try:
            table = RhsTable(M, D, self._rhs_model_part)  # holds M and D alive while in use
            self._rhs_model_part = table.model_part
            if not self.python_loads:
                call = table.bound()
        except TypeError:  # a field the table cannot hold: numba's ordinary (slower) call
            table = None
            if not self.python_loads:

                def call(t, x, xdot):
                    return rhs(t, x, M, D, xdot)

        if len(self._rhs_calls) >= _RHS_CALLS_KEPT:
            self._rhs_calls.pop(next(iter(self._rhs_calls)), None)  # the oldest
        self._rhs_calls[id(D)] = (D, table, call)
        return table, call

    def kinematics(self, x: ArrayLike, data: DataArrays | None = None) -> DataArrays:
        """Data filled at state x (poses, velocities, loads) for inspection."""
        D = data if data is not None else self.make_data()
        evaluate(0.0, np.ascontiguousarray(x, dtype=float), self.arrays, D)
        return D

    def _link(self, body: str) -> int:
        if body not in self.body_link:
            raise ModelError(
                f"unknown body '{body}'{did_you_mean(body, self.body_link)}; known: {', '.join(self.body_link)}"
            )
        return self.body_link[body]

    def body_rotation(self, x: ArrayLike, body: str) -> np.ndarray:
        """Rotation matrix body -> inertial at state x."""
        return self.kinematics(x).R[self._link(body)].copy()

    def body_position(self, x: ArrayLike, body: str) -> np.ndarray:
        """CM position [m], inertial."""
        return self.kinematics(x).r[self._link(body)].copy()

    def body_velocity(self, x: ArrayLike, body: str) -> np.ndarray:
        """CM velocity [m/s], inertial."""
        return self.kinematics(x).v[self._link(body)].copy()

    def body_angular_velocity(self, x: ArrayLike, body: str) -> np.ndarray:
        """Angular velocity [rad/s], inertial axes."""
        return self.kinematics(x).w[self._link(body)].copy()

    def mass_matrix(self, x: ArrayLike, t: float = 0.0) -> np.ndarray:
        """The symmetric nu x nu generalized mass matrix at (t [s], x), apparent mass included
        (units per speed pair: kg, kg m or kg m^2)."""
        D = self.make_data()
        # the dense assembly whatever path the RHS takes (the recursive path never forms the matrix)
        evaluate_loads(float(t), np.ascontiguousarray(x, dtype=float), self.arrays, D)
        solve_dense(self.arrays, D)
        low = np.tril(D.Mm)  # the kernels form the lower triangle only
        return low + np.tril(low, -1).T

    def energy(self, x: ArrayLike, t: float = 0.0) -> dict[str, float]:
        """Kinetic and gravitational potential energy [J] (potential relative to z = 0)."""
        D = self.kinematics(x)
        ke = 0.0
        pe = 0.0
        g = self.gravity
        for k in range(len(self.links)):
            m = D.m[k]
            if m == 0:
                continue
            IN = D.R[k] @ D.Ib[k] @ D.R[k].T
            ke += 0.5 * m * D.v[k] @ D.v[k] + 0.5 * D.w[k] @ IN @ D.w[k]
            pe -= m * g @ D.r[k]
        return {"kinetic": float(ke), "potential": float(pe), "total": float(ke + pe)}

    def momentum(self, x: ArrayLike) -> dict[str, np.ndarray]:
        """Total linear momentum [kg m/s] and angular momentum about the origin [kg m^2/s], inertial."""
        D = self.kinematics(x)
        p = np.zeros(3)
        h = np.zeros(3)
        for k in range(len(self.links)):
            m = D.m[k]
            if m == 0:
                continue
            IN = D.R[k] @ D.Ib[k] @ D.R[k].T
            p += m * D.v[k]
            h += np.cross(D.r[k], m * D.v[k]) + IN @ D.w[k]
        return {"linear": p, "angular": h}

    # -- simulation ---------------------------------------------------------------------------
    def simulate(
        self,
        t_end: float | None = None,
        x0: ArrayLike | None = None,
        output: str | os.PathLike | None = None,
        progress: Callable[[float, float, float], object] | None = None,
        overwrite: bool = False,
        **solver,
    ) -> Results:
        """Integrate from x0 (default the model's initial state) to t_end [s] with events.

        output: optional HDF5 path written while running (samples are streamed there, not kept in
        memory; the returned Results reads the file). overwrite: replace an existing results file
        there (other files are never replaced). progress(t, t_end, wall seconds) is called after
        each integration call. Returns a kanemb.results Results object; see
        kanemb.simulate.run.simulate for the errors.
        """
        return _simulate(
            self, t_end=t_end, x0=x0, output=output, progress=progress, overwrite=overwrite, **solver
        )

    def __repr__(self) -> str:
        return f"Model({self.name!r}, bodies={len(self.body_names)}, nq={self.nq}, nu={self.nu})"


_RHS_CALLS_KEPT = 8  # Data bound per Model (each entry holds its Data alive)
_F8 = np.dtype(np.float64)


def _is_vector(a, n) -> bool:
    """a is a writable, aligned, C-contiguous float64 ndarray of shape (n,)."""
    return type(a) is np.ndarray and a.dtype is _F8 and a.ndim == 1 and len(a) == n and a.flags.carray


def _state_vector(x, n) -> np.ndarray:
    """x as a writable, C-contiguous float64 vector of length n: x itself when it is one, else a copy."""
    if _is_vector(x, n):
        return x
    x = np.array(x, dtype=float)
    if x.shape != (n,):
        raise ValueError(f"the state x has shape {x.shape}; expected ({n},) (nq + nu)")
    return x


def check_data(model, D) -> None:
    """Raise ValueError unless D has the fields, shapes and dtypes of `model.make_data()`."""
    layout = getattr(model, "_data_layout", None)
    if layout is None:
        ref = model.make_data()
        layout = model._data_layout = [
            (name, a.shape, a.dtype) for name, a in zip(ref._fields, ref, strict=True)
        ]
    if getattr(D, "_fields", None) != tuple(name for name, _, _ in layout):
        raise ValueError(f"data must be a Data made by model.make_data(), not a {type(D).__name__}")
    for (name, shape, dtype), a in zip(layout, D, strict=True):
        if not isinstance(a, np.ndarray) or a.shape != shape or a.dtype != dtype:
            got = f"{a.dtype}{list(a.shape)}" if isinstance(a, np.ndarray) else type(a).__name__
            raise ValueError(
                f"data field '{name}' is {got}; this model needs {dtype}{list(shape)} "
                "(make the data with model.make_data())"
            )


def raise_singular(model, D):
    """Name the joint whose speeds make the mass matrix singular (not positive definite)."""
    Mm = D.Mm
    bad = None
    for name, j in model.joint_info.items():
        for c in range(j["uadr"], j["uadr"] + j["nu"]):
            if not Mm[c, c] > 1e-300:
                bad = name
                break
        if bad:
            break
    hint = f" (joint '{bad}' moves no mass: give the body mass/inertia or remove the joint)" if bad else ""
    raise SimulationError(f"the mass matrix is not positive definite{hint}")
