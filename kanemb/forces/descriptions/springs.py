"""Linear spring-dampers: between two body points, and on a joint coordinate.

Two-point law (L = |p_b - p_a|, e = (p_b - p_a)/L, Ldot = e . (v_b - v_a)):

    T = preload + k (L - L0) + c Ldot,  and if tension_only: T = 0 when preload + k (L - L0) <= 0,
    T = max(T, 0) otherwise  (a slack riser carries no compression),
    f_a = +T e on body a, f_b = -T e on body b.

Joint law on coordinate s = q[index] with rate u[index]: the same T with (s - rest) for (L - L0);
the generalized force on that speed is -T (a prismatic riser-stretch joint is pulled back to its rest length).

Description layer (no numba): the table, channels, description class, `pack` and `Family` record;
the kernels the record calls are in `kanemb.forces.springs`.
"""

from __future__ import annotations

import numpy as np

from kanemb.description.errors import ModelError
from kanemb.description.params import REQUIRED, Param, ParamTable
from kanemb.forces.base import Channel, Force, empty_pack
from kanemb.forces.family import Call, Family, Output

SPRING_TABLE = ParamTable(
    "spring_damper",
    [
        Param("body_a", "str", REQUIRED, "", "First body, or 'world'."),
        Param(
            "point_a",
            "any",
            "origin",
            "m",
            "Point on body_a: name or [x, y, z] from its reference point (inertial for world).",
        ),
        Param("body_b", "str", REQUIRED, "", "Second body, or 'world'."),
        Param(
            "point_b", "any", "origin", "m", "Point on body_b: name or [x, y, z] from its reference point."
        ),
        Param("stiffness", "float", REQUIRED, "N/m", "Spring rate k.", check="nonnegative"),
        Param("damping", "float", 0.0, "N s/m", "Damping coefficient c.", check="nonnegative"),
        Param("natural_length", "float", 0.0, "m", "Natural (unstretched) length L0.", check="nonnegative"),
        Param("preload", "float", 0.0, "N", "Tension at the natural length."),
        Param(
            "tension_only",
            "bool",
            False,
            "",
            "Carry no compression (a line or riser that goes slack). When the line comes taut at a "
            "closing rate the damper's part makes the tension jump to c times that rate (the snatch "
            "peak of a linear spring-damper line).",
        ),
    ],
    doc="Linear spring-damper between two points of two bodies.",
)


JOINT_SPRING_TABLE = ParamTable(
    "joint_spring_damper",
    [
        Param(
            "joint",
            "str",
            REQUIRED,
            "",
            "Joint whose coordinate the spring acts on (revolute, prismatic or universal).",
        ),
        Param("index", "int", 0, "", "Coordinate index within the joint (0 or 1 for a universal joint)."),
        Param("stiffness", "float", REQUIRED, "N/m or N m/rad", "Spring rate k.", check="nonnegative"),
        Param("damping", "float", 0.0, "N s/m or N m s/rad", "Damping coefficient c.", check="nonnegative"),
        Param("rest", "float", 0.0, "m or rad", "Coordinate value at which the spring force is the preload."),
        Param("preload", "float", 0.0, "N or N m", "Force at the rest coordinate."),
        Param(
            "tension_only",
            "bool",
            False,
            "",
            "Act only when stretched beyond rest (slack otherwise). When it comes taut at a closing "
            "rate the damper's part makes the force jump to c times that rate (the snatch peak of a "
            "linear spring-damper riser).",
        ),
    ],
    doc="Spring-damper on a joint coordinate (e.g. the riser stretch of a prismatic joint).",
)


SPRING_CHANNELS = [
    Channel("tension", 1, "N", "Spring force along the line (positive in tension)."),
    Channel("length", 1, "m", "Distance between the points."),
    Channel("rate", 1, "m/s", "Rate of change of length."),
    Channel("point_a", 3, "m", "Inertial position of point a."),
    Channel("point_b", 3, "m", "Inertial position of point b."),
]


JOINT_SPRING_CHANNELS = [
    Channel("tension", 1, "N or N m", "Spring force (positive resists extension)."),
    Channel("deflection", 1, "m or rad", "Coordinate minus rest value."),
    Channel("point_a", 3, "m", "Inertial position of the joint's parent frame origin."),
    Channel("point_b", 3, "m", "Inertial position of the joint's child frame origin."),
]


class SpringDamper(Force):
    """Two-point linear spring-damper (stiffness N/m, damping N s/m, lengths m).

    >>> SpringDamper("line", body_a="world", point_a=[0, 0, 0], body_b="ball", stiffness=100.0).params["tension_only"]
    False
    """

    family = "spring_damper"
    TABLE = SPRING_TABLE


class JointSpringDamper(Force):
    """Spring-damper on one coordinate of a 1- or 2-DoF joint.

    >>> JointSpringDamper("riser", joint="stretch", stiffness=1e4, tension_only=True).params["index"]
    0
    """

    family = "joint_spring_damper"
    TABLE = JOINT_SPRING_TABLE


def pack_springs(forces, ctx):
    if not forces:
        P, I = empty_pack(11, 2)
        return {"sd_P": P, "sd_I": I}
    P = np.zeros((len(forces), 11))
    I = np.zeros((len(forces), 2), dtype=np.int64)
    for i, f in enumerate(forces):
        p = f.params
        item = f"spring_damper '{f.name}'"
        I[i, 0] = ctx.link(p["body_a"], item)
        I[i, 1] = ctx.link(p["body_b"], item)
        if I[i, 0] == I[i, 1]:
            raise ModelError(f"{item}: body_a and body_b are the same body '{p['body_a']}'")
        P[i, 0:3] = ctx.point_cm(p["body_a"], p["point_a"], item)
        P[i, 3:6] = ctx.point_cm(p["body_b"], p["point_b"], item)
        P[i, 6] = p["stiffness"]
        P[i, 7] = p["damping"]
        P[i, 8] = p["natural_length"]
        P[i, 9] = p["preload"]
        P[i, 10] = 1.0 if p["tension_only"] else 0.0
    return {"sd_P": P, "sd_I": I}


def pack_joint_springs(forces, ctx):
    if not forces:
        P, I = empty_pack(6, 4)
        return {"js_P": P, "js_I": I}
    P = np.zeros((len(forces), 6))
    I = np.zeros((len(forces), 4), dtype=np.int64)
    for i, f in enumerate(forces):
        p = f.params
        item = f"joint_spring_damper '{f.name}'"
        j = ctx.joint(p["joint"], item)
        if j["type"] not in ("revolute", "prismatic", "universal"):
            raise ModelError(
                f"{item}: joint '{p['joint']}' is {j['type']}; a joint spring needs a revolute, prismatic or universal joint"
            )
        if not 0 <= p["index"] < j["nu"]:
            raise ModelError(
                f"{item}: index must be in 0..{j['nu'] - 1} for joint '{p['joint']}' (got {p['index']})"
            )
        I[i, 0] = j["qadr"] + p["index"]
        I[i, 1] = j["uadr"] + p["index"]
        I[i, 2] = j["link"]
        I[i, 3] = 0
        P[i, 0] = p["stiffness"]
        P[i, 1] = p["damping"]
        P[i, 2] = p["rest"]
        P[i, 3] = p["preload"]
        P[i, 4] = 1.0 if p["tension_only"] else 0.0
    return {"js_P": P, "js_I": I}


FAMILY = Family(
    "spring_damper",
    (SpringDamper,),
    ("sd_P", "sd_I"),
    pack_springs,
    rows="sd_P",
    outputs=(Output("out_spring_damper", tuple(SPRING_CHANNELS)),),
    calls=(
        Call(
            "kanemb.forces.springs:apply_springs",
            ("M.sd_P", "M.sd_I", "D.R", "D.r", "D.v", "D.w", "D.F", "D.T", "D.out_spring_damper", "D.t3"),
        ),
    ),
)


JOINT_FAMILY = Family(
    "joint_spring_damper",
    (JointSpringDamper,),
    ("js_P", "js_I"),
    pack_joint_springs,
    rows="js_P",
    outputs=(Output("out_joint_spring_damper", tuple(JOINT_SPRING_CHANNELS)),),
    calls=(
        Call(
            "kanemb.forces.springs:apply_joint_springs",
            (
                "M.js_P",
                "M.js_I",
                "x",
                "M.nq",
                "M.link_parent",
                "M.link_sp",
                "M.link_sc",
                "D.R",
                "D.r",
                "D.Q",
                "D.out_joint_spring_damper",
            ),
        ),
    ),
)
