"""Base class of force descriptions, the compile context that force families pack against, and the
named column layouts of packed arrays.

A force family is a module with a ParamTable, a description class deriving from Force, a
`pack(forces, ctx)` returning the family's arrays, its channels, its kernels (`kanemb.kernels.jit.kernel`)
and one record, `kanemb.forces.family.Family`, that declares them to the engine (docs/architecture.md).
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from kanemb.description.errors import ModelError, did_you_mean
from kanemb.description.params import ParamTable


@dataclass(frozen=True)
class Channel:
    """One recorded output of a force family: name, number of components, SI unit."""

    name: str
    size: int
    unit: str
    doc: str = ""


class Force:
    """A force/torque model instance. Subclasses set `family` and `TABLE` (the parameter table)."""

    family: str = ""
    TABLE: ParamTable = ParamTable("force", [])

    def __init__(self, name: str, **values):
        if not isinstance(name, str) or not name:
            raise ModelError(f"{self.family} force name must be a non-empty string (got {name!r})")
        self.name = name
        self.params = self.TABLE.resolve(values, item=name)

    def bodies(self) -> list[str]:
        """Names of the bodies this force refers to (validated at compile time)."""
        return [
            self.params[k]
            for k in ("body", "body_a", "body_b")
            if k in self.params and self.params[k] is not None
        ]

    def joints(self) -> list[str]:
        return [self.params["joint"]] if "joint" in self.params else []

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"


class CompileContext:
    """What a family's pack() may ask about the tree being compiled (names -> indices, points)."""

    def __init__(self, bodies: dict, body_link: dict, joint_info: dict):
        self.bodies = bodies
        self.body_link = body_link
        self.joint_info = joint_info

    def link(self, body: str, item: str) -> int:
        """Link index of a body, or -1 for 'world'."""
        if body == "world":
            return -1
        if body not in self.body_link:
            raise ModelError(
                f"{item}: unknown body '{body}'{did_you_mean(body, self.body_link)}; known: world, {', '.join(self.body_link)}"
            )
        return self.body_link[body]

    def point_cm(self, body: str, point, item: str) -> np.ndarray:
        """A point on a body as a CM-relative vector in body axes [m] (inertial coordinates for world)."""
        if body == "world":
            a = np.asarray(point, dtype=float)
            if a.shape != (3,):
                raise ModelError(f"{item}: a point on 'world' must be [x, y, z] in m (got {point!r})")
            return a
        b = self.bodies[body]
        try:
            return b.point(point) - b.cm
        except ModelError as e:
            raise ModelError(f"{item}: {e.message}") from None

    def joint(self, name: str, item: str) -> dict:
        if name not in self.joint_info:
            raise ModelError(
                f"{item}: unknown joint '{name}'{did_you_mean(name, self.joint_info)}; known: {', '.join(self.joint_info)}"
            )
        return self.joint_info[name]


def empty_pack(np_cols: int, ni_cols: int):
    """Arrays of a family with no instances (kernels loop over zero rows)."""
    return np.zeros((0, np_cols)), np.zeros((0, ni_cols), dtype=np.int64)


def column_layout(typename: str, spec) -> tuple:
    """Name the columns of a packed array once: (layout, flat column names).

    spec: entries `"name"` (one column) or `("name", ["flat_1", "flat_2", ...])` (several columns).
    `layout` is a namedtuple instance mapping each name to its first column. Kernels index by it
    (`P[i, PC.D0]`, `P[i, PC.reef_cds + k]`): numba reads a global namedtuple of ints as compile-time
    constants, so the index costs nothing.

    >>> L, names = column_layout("Demo", ["mass", ("point", ["point_x", "point_y", "point_z"]), "cds"])
    >>> L.mass, L.point, L.cds, len(names), names[2]
    (0, 1, 4, 5, 'point_y')
    """
    fields, starts, flat = [], [], []
    for entry in spec:
        name, cols = (entry, [entry]) if isinstance(entry, str) else entry
        fields.append(name)
        starts.append(len(flat))
        flat.extend(cols)
    return namedtuple(typename, fields)(*starts), flat
