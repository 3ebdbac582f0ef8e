"""Applied loads: point force, point torque (constant or a piecewise-linear function of time) and
linear damping torque T = -c w.

A load given in 'body' axes turns with the body; in 'inertial' axes it keeps its direction.
The time history, if given, is a table of rows [t, sx, sy, sz] [s, N or N m] that replaces the constant
value (linear interpolation, held constant outside the table).

Description layer (no numba): the table, channels, description class, `pack` and `Family` record;
the kernels the record calls are in `kanemb.forces.applied`.
"""

from __future__ import annotations

import numpy as np

from kanemb.description.errors import ModelError
from kanemb.description.params import REQUIRED, Param, ParamTable
from kanemb.forces.base import Channel, Force
from kanemb.forces.family import Call, Family, Output

_COMMON = [
    Param("body", "str", REQUIRED, "", "Body the load acts on."),
    Param("axes", "str", "inertial", "", "Axes of the load vector.", check=("inertial", "body")),
    Param(
        "history", "table", None, "s, N or N m", "Optional time table [[t, x, y, z], ...] replacing `value`."
    ),
]


FORCE_TABLE = ParamTable(
    "point_force",
    [
        Param("value", "vec3", np.zeros(3), "N", "Constant force vector."),
        Param("point", "any", "cm", "m", "Point of application: name or [x, y, z] from the reference point."),
    ]
    + _COMMON,
    doc="A force at a body point, constant or tabulated in time.",
)


TORQUE_TABLE = ParamTable(
    "point_torque",
    [Param("value", "vec3", np.zeros(3), "N m", "Constant torque vector.")] + _COMMON,
    doc="A pure torque on a body, constant or tabulated in time.",
)


DAMPING_TABLE = ParamTable(
    "damping_torque",
    [
        Param("body", "str", REQUIRED, "", "Body the torque acts on."),
        Param(
            "coefficient",
            "float",
            REQUIRED,
            "N m s/rad",
            "c in T = -c w (inertial angular velocity).",
            check="nonnegative",
        ),
    ],
    doc="Linear angular damping torque.",
)


LOAD_CHANNELS = [Channel("value", 3, "N or N m", "Applied load, inertial axes.")]


DAMPING_CHANNELS = [Channel("torque", 3, "N m", "Damping torque, inertial axes.")]


class PointForce(Force):
    """A force [N] at a point; `history` rows are [t, fx, fy, fz].

    >>> PointForce("push", body="box", value=[1.0, 0, 0]).params["axes"]
    'inertial'
    """

    family = "point_force"
    TABLE = FORCE_TABLE


class PointTorque(Force):
    """A pure torque [N m] on a body.

    >>> PointTorque("spin", body="box", value=[0, 0, 1.0], axes="body").params["axes"]
    'body'
    """

    family = "point_torque"
    TABLE = TORQUE_TABLE


class DampingTorque(Force):
    """Linear damping torque T = -c w [N m], c in N m s/rad.

    >>> DampingTorque("damp", body="box", coefficient=0.1).params["coefficient"]
    0.1
    """

    family = "damping_torque"
    TABLE = DAMPING_TABLE


def _pack_loads(forces, ctx, with_point: bool):
    n = len(forces)
    P = np.zeros((n, 7))
    I = np.zeros((n, 4), dtype=np.int64)  # link, axes(0 inertial, 1 body), tab offset, tab rows
    tabs = []
    off = 0
    for i, f in enumerate(forces):
        p = f.params
        item = f"{f.family} '{f.name}'"
        I[i, 0] = ctx.link(p["body"], item)
        if I[i, 0] < 0:
            raise ModelError(f"{item}: a load cannot act on 'world'")
        I[i, 1] = 1 if p["axes"] == "body" else 0
        P[i, 0:3] = p["value"]
        if with_point:
            P[i, 3:6] = ctx.point_cm(p["body"], p["point"], item)
        h = p["history"]
        if h is not None:
            h = np.asarray(h, dtype=float)
            if h.shape[1] != 4 or np.any(np.diff(h[:, 0]) <= 0):
                raise ModelError(f"{item}: history must be rows [t, x, y, z] with strictly increasing t [s]")
            I[i, 2] = off
            I[i, 3] = h.shape[0]
            tabs.append(h.ravel())
            off += h.size
    tab = np.concatenate(tabs) if tabs else np.zeros(1)
    return P, I, tab


def pack_forces(forces, ctx):
    P, I, tab = _pack_loads(forces, ctx, True)
    return {"pf_P": P, "pf_I": I, "pf_tab": tab}


def pack_torques(forces, ctx):
    P, I, tab = _pack_loads(forces, ctx, False)
    return {"pt_P": P, "pt_I": I, "pt_tab": tab}


def pack_damping(forces, ctx):
    P = np.zeros((len(forces), 1))
    I = np.zeros((len(forces), 1), dtype=np.int64)
    for i, f in enumerate(forces):
        I[i, 0] = ctx.link(f.params["body"], f"damping_torque '{f.name}'")
        P[i, 0] = f.params["coefficient"]
    return {"dt_P": P, "dt_I": I}


FORCE_FAMILY = Family(
    "point_force",
    (PointForce,),
    ("pf_P", "pf_I", "pf_tab"),
    pack_forces,
    rows="pf_P",
    outputs=(Output("out_point_force", tuple(LOAD_CHANNELS)),),
    calls=(
        Call(
            "kanemb.forces.applied:apply_forces",
            (
                "t",
                "M.pf_P",
                "M.pf_I",
                "M.pf_tab",
                "D.R",
                "D.r",
                "D.v",
                "D.w",
                "D.F",
                "D.T",
                "D.out_point_force",
                "D.t3",
            ),
        ),
    ),
)


TORQUE_FAMILY = Family(
    "point_torque",
    (PointTorque,),
    ("pt_P", "pt_I", "pt_tab"),
    pack_torques,
    rows="pt_P",
    outputs=(Output("out_point_torque", tuple(LOAD_CHANNELS)),),
    calls=(
        Call(
            "kanemb.forces.applied:apply_torques",
            ("t", "M.pt_P", "M.pt_I", "M.pt_tab", "D.R", "D.T", "D.out_point_torque", "D.t3"),
        ),
    ),
)


DAMPING_FAMILY = Family(
    "damping_torque",
    (DampingTorque,),
    ("dt_P", "dt_I"),
    pack_damping,
    rows="dt_P",
    outputs=(Output("out_damping_torque", tuple(DAMPING_CHANNELS)),),
    calls=(
        Call(
            "kanemb.forces.applied:apply_damping", ("M.dt_P", "M.dt_I", "D.w", "D.T", "D.out_damping_torque")
        ),
    ),
)
