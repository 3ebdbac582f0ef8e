"""Uniform gravity: F_k += m_k g for every body (structural mass; included air is buoyant).

Description layer (no numba): the table, channels, description class, `pack` and `Family` record;
the kernels the record calls are in `kanemb.forces.gravity`.
"""

from __future__ import annotations

import numpy as np

from kanemb.description.params import Param, ParamTable
from kanemb.forces.base import Channel, Force
from kanemb.forces.family import Call, Family

TABLE = ParamTable(
    "gravity",
    [Param("enabled", "bool", True, "", "Apply the environment's gravity vector to every body's mass.")],
    doc="Uniform gravity from environment.gravity [m/s^2], acting at each body's CM.",
)


CHANNELS: list[Channel] = []


class Gravity(Force):
    """Uniform gravity (the vector is environment.gravity, m/s^2).

    >>> Gravity("gravity").params["enabled"]
    True
    """

    family = "gravity"
    TABLE = TABLE


def pack(forces, ctx):
    on = any(f.params["enabled"] for f in forces)
    return {"grav_on": np.int64(1 if on else 0)}


FAMILY = Family(
    "gravity",
    (Gravity,),
    ("grav_on",),
    pack,
    calls=(
        Call("kanemb.environment:env_gravity", ("M.env", "D.g")),
        Call("kanemb.forces.gravity:apply", ("M.grav_on", "D.g", "D.m", "D.F")),
    ),
)
