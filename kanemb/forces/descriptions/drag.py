"""Quadratic drag at a body point: f = -1/2 rho(z) CdS |v_rel| v_rel, v_rel = v_point - wind(z, t).

Description layer (no numba): the table, channels, description class, `pack` and `Family` record;
the kernels the record calls are in `kanemb.forces.drag`.
"""

from __future__ import annotations

import numpy as np

from kanemb.description.params import REQUIRED, Param, ParamTable
from kanemb.forces.base import Channel, Force, empty_pack
from kanemb.forces.family import Call, Family, Output

TABLE = ParamTable(
    "drag",
    [
        Param("body", "str", REQUIRED, "", "Body the drag acts on."),
        Param("point", "any", "cm", "m", "Point of application: name or [x, y, z] from the reference point."),
        Param("cds", "float", REQUIRED, "m^2", "Drag area Cd * S.", check="nonnegative"),
    ],
    doc="Quadratic drag at a point, with the environment's density and wind.",
)


CHANNELS = [
    Channel("force", 3, "N", "Drag force, inertial."),
    Channel("dynamic_pressure", 1, "Pa", "1/2 rho |v_rel|^2."),
    Channel("airspeed", 1, "m/s", "|v_rel| at the point."),
]


class Drag(Force):
    """Quadratic point drag (cds in m^2).

    >>> Drag("payload_drag", body="payload", cds=1.2).params["point"]
    'cm'
    """

    family = "drag"
    TABLE = TABLE


def pack(forces, ctx):
    if not forces:
        P, I = empty_pack(4, 1)
        return {"dr_P": P, "dr_I": I}
    P = np.zeros((len(forces), 4))
    I = np.zeros((len(forces), 1), dtype=np.int64)
    for i, f in enumerate(forces):
        item = f"drag '{f.name}'"
        I[i, 0] = ctx.link(f.params["body"], item)
        P[i, 0:3] = ctx.point_cm(f.params["body"], f.params["point"], item)
        P[i, 3] = f.params["cds"]
    return {"dr_P": P, "dr_I": I}


FAMILY = Family(
    "drag",
    (Drag,),
    ("dr_P", "dr_I"),
    pack,
    rows="dr_P",
    outputs=(Output("out_drag", tuple(CHANNELS)),),
    calls=(
        Call(
            "kanemb.forces.drag:apply",
            (
                "t",
                "M.dr_P",
                "M.dr_I",
                "M.env",
                "D.R",
                "D.r",
                "D.v",
                "D.w",
                "D.F",
                "D.T",
                "D.out_drag",
                "D.t3",
            ),
        ),
    ),
)
