"""A whole model as a user describes it: bodies, joints, forces, environment, events, solver, output.

>>> import kanemb as kb
>>> s = kb.System("pendulum")
>>> s.add_body(kb.Body("bob", mass=1.0, inertia=[1e-3, 1e-3, 1e-3], points={"pivot": [0, 0, 1.0]}))
>>> s.add_joint(kb.Joint("hinge", type="revolute", parent="world", child="bob", child_point="pivot", axis=[1, 0, 0], q=[0.1]))
>>> s.add_force(kb.forces.Gravity("gravity"))
>>> model = s.compile()
>>> (model.nq, model.nu)
(1, 1)
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING

import numpy as np

from kanemb.description.body import Body
from kanemb.description.errors import ModelError, did_you_mean
from kanemb.description.events import Event
from kanemb.description.joint import Joint
from kanemb.description.params import Param, ParamTable

if TYPE_CHECKING:
    from kanemb.forces.base import Force
    from kanemb.model.model import Model

ENVIRONMENT_TABLE = ParamTable(
    "environment",
    [
        Param(
            "gravity",
            "vec3",
            np.array([0.0, 0.0, -9.80665]),
            "m/s^2",
            "Uniform gravity, inertial axes (z up).",
        ),
        Param(
            "atmosphere",
            "dict",
            {"model": "isa"},
            "",
            "{model: isa} (ICAO Doc 7488, 1993) or {model: constant, density, ...}.",
        ),
        Param(
            "wind",
            "dict",
            {},
            "",
            "{velocity: [vx, vy, vz], profile: [[z, vx, vy, vz], ...], gust: {start, duration, amplitude}}.",
        ),
    ],
    doc="Gravity, atmosphere and wind.",
)

SOLVER_TABLE = ParamTable(
    "solver",
    [
        Param(
            "method",
            "str",
            "dopri5",
            "",
            "Integrator. dopri5: Dormand-Prince 5(4), adaptive, explicit. rk4: classical Runge-Kutta, "
            "fixed step. ros34pw2: Rosenbrock W-method of order 3(2), adaptive, linearly implicit and "
            "L-stable (Rang & Angermann, BIT Numer. Math. 45 (2005) 761-787), with a finite-difference "
            "Jacobian of the compiled right-hand side reused over up to 50 steps: for stiff models (a "
            "stiff riser spring) whose explicit steps are held small by stability, not accuracy. "
            "scipy-*: scipy's solve_ivp (reference, slower).",
            check=("dopri5", "rk4", "ros34pw2", "scipy-RK45", "scipy-DOP853", "scipy-Radau", "scipy-LSODA"),
        ),
        Param("rtol", "float", 1e-8, "-", "Relative tolerance (adaptive methods).", check="positive"),
        Param("atol", "float", 1e-8, "-", "Absolute tolerance (adaptive methods).", check="positive"),
        Param("max_step", "float", 0.1, "s", "Largest step (adaptive methods).", check="positive"),
        Param(
            "min_step",
            "float",
            1e-12,
            "s",
            "Smallest step before the run fails (adaptive methods).",
            check="positive",
        ),
        Param("step", "float", 1e-3, "s", "Fixed step of rk4.", check="positive"),
        Param("t_end", "float", 10.0, "s", "End time.", check="nonnegative"),
        Param("max_steps", "int", 50_000_000, "", "Step limit for the whole run.", check="positive"),
        Param(
            "quaternion_gain",
            "float",
            1.0,
            "1/s",
            "Norm-control gain k in qdot += k (1 - |q|^2) q.",
            check="nonnegative",
        ),
        Param(
            "dynamics",
            "str",
            "auto",
            "",
            "Solver of Kane's equations: dense (the mass matrix assembled by composite inertias and "
            "factored on the tree's sparsity), recursive (the articulated-body recursion, O(links)), "
            "or auto (the one a cost model of both expects faster for the model's tree). Both solve "
            "the same equations.",
            check=("auto", "dense", "recursive"),
        ),
    ],
    doc="Integration settings.",
)

OUTPUT_TABLE = ParamTable(
    "output",
    [
        Param(
            "interval",
            "float",
            0.01,
            "s",
            "Sample interval of the recorded time histories.",
            check="positive",
        ),
        Param(
            "flush_interval", "float", 2.0, "s", "Wall-clock interval between HDF5 flushes.", check="positive"
        ),
        Param(
            "max_size",
            "float",
            4000.0,
            "",
            "Largest amount of samples a run may record, in MB (10^6 bytes of float64 before "
            "compression): a run whose t_end / interval samples would exceed it is refused before it "
            "starts, and a run that reaches it fails with status 'failed: output size limit ...'.",
            check="positive",
        ),
    ],
    doc="What is recorded and how often.",
)


class System:
    """A model description. Add items, then `compile()` into an immutable Model."""

    def __init__(self, name: str = "model"):
        self.name = name
        self.bodies: dict[str, Body] = {}
        self.joints: list[Joint] = []
        self.forces: list = []
        self.events: list[Event] = []
        self.environment = ENVIRONMENT_TABLE.resolve({}, "environment")
        self.solver = SOLVER_TABLE.resolve({}, "solver")
        self.output = OUTPUT_TABLE.resolve({}, "output")
        self.source_text = ""
        self.source_hash = ""

    # -- building ---------------------------------------------------------------------------
    def add_body(self, body: Body) -> None:
        if body.name in self.bodies or body.name == "world":
            raise ModelError(f"body '{body.name}': the name is already used")
        self.bodies[body.name] = body

    def add_joint(self, joint: Joint) -> None:
        if any(j.name == joint.name for j in self.joints):
            raise ModelError(f"joint '{joint.name}': the name is already used")
        self.joints.append(joint)

    def add_force(self, force: Force) -> None:
        if any(f.name == force.name for f in self.forces):
            raise ModelError(f"force '{force.name}': the name is already used")
        self.forces.append(force)

    def add_event(self, event: Event) -> None:
        if any(e.name == event.name for e in self.events):
            raise ModelError(f"event '{event.name}': the name is already used")
        self.events.append(event)

    def set_environment(self, **values) -> None:
        """Set gravity [m/s^2], atmosphere and wind (see ENVIRONMENT_TABLE)."""
        merged = dict(self.environment)
        merged.update(values)
        self.environment = ENVIRONMENT_TABLE.resolve(merged, "environment")

    def set_solver(self, **values) -> None:
        merged = dict(self.solver)
        merged.update(values)
        self.solver = SOLVER_TABLE.resolve(merged, "solver")

    def set_output(self, **values) -> None:
        merged = dict(self.output)
        merged.update(values)
        self.output = OUTPUT_TABLE.resolve(merged, "output")

    def copy(self, share_items: bool = False) -> System:
        """A copy of the description. share_items=True: the copy has its own containers (bodies,
        joints, forces, events) and settings, holding the same Body, Joint, Force and Event objects,
        for a change that replaces items rather than changing them in place (event actions)."""
        if not share_items:
            return copy.deepcopy(self)
        s = copy.copy(self)
        s.bodies = dict(self.bodies)
        s.joints = list(self.joints)
        s.forces = list(self.forces)
        s.events = list(self.events)
        s.environment = copy.deepcopy(self.environment)
        s.solver = copy.deepcopy(self.solver)
        s.output = copy.deepcopy(self.output)
        return s

    # -- checks -----------------------------------------------------------------------------
    def topology(self) -> list[str]:
        """Bodies in topological order (parents first); raises ModelError for an invalid tree."""
        errors = []
        by_child: dict[str, list[Joint]] = {}
        for j in self.joints:
            for role, b in (("parent", j.parent), ("child", j.child)):
                if b != "world" and b not in self.bodies:
                    errors.append(
                        f"joint '{j.name}': unknown {role} body '{b}'{did_you_mean(b, ['world', *self.bodies])}; known: world, {', '.join(self.bodies)}"
                    )
            if j.child == "world":
                errors.append(f"joint '{j.name}': 'world' cannot be a child")
            by_child.setdefault(j.child, []).append(j)
        for child, js in by_child.items():
            parents = {j.parent for j in js}
            if len(parents) > 1:
                errors.append(
                    f"body '{child}' has joints from several parents ({', '.join(sorted(parents))}); joints in series between "
                    f"one parent and one child are allowed, a closed loop is not"
                )
        for b in self.bodies:
            if b not in by_child:
                errors.append(
                    f"body '{b}' has no joint: connect it to its parent or to 'world' (e.g. with a free joint)"
                )
        if errors:
            raise ModelError("; ".join(errors), errors=errors)
        order: list[str] = []
        state: dict[str, int] = {}

        def visit(b: str, path: list[str]):
            if b == "world" or state.get(b) == 2:
                return
            if state.get(b) == 1:
                loop = path[path.index(b) :] + [b]
                raise ModelError(f"the joint tree has a loop: {' -> '.join(loop)}")
            state[b] = 1
            visit(by_child[b][0].parent, path + [b])
            state[b] = 2
            order.append(b)

        for b in self.bodies:
            visit(b, [])
        return order

    def compile(self) -> Model:
        """Validate and compile into an immutable kanemb.model.Model."""
        from kanemb.model.compile import compile_system  # the description calls down, when asked

        return compile_system(self)
