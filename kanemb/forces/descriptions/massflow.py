"""Variable mass by mass flow: a body ejects (mdot < 0) or absorbs (mdot > 0) mass at a constant rate.

Mass  m(t) = m0 + mdot * tau,  tau = clamp(t - start, 0, duration)  [kg]
Inertia about the CM scales with mass (`inertia: scaled`, I = I0 m/m0, e.g. uniform burning) or stays.
The engine adds -[Idot]{w} and -mdot {v} to equation (1); this family adds the generalized reactive
thrust mdot * v_exch of the exchanged mass, where v_exch is its absolute velocity:
  exchange 'jet':     v_exch = v_exit_point + R u_rel (u_rel = exit_velocity, body axes), so the net
                      force is mdot (w x p + R u_rel) at the exit point p (Tsiolkovsky for a rocket);
  exchange 'body':    v_exch = v_cm (mass joins/leaves with the body's own velocity: no thrust);
  exchange 'ambient': v_exch = wind (mass taken from / left in the air, as a canopy's included air).
With exchange 'body' at the CM and no external torque, the body's angular momentum I w is conserved.

Description layer (no numba): the table, channels, description class, `pack` and `Family` record;
the kernels the record calls are in `kanemb.forces.massflow`.
"""

from __future__ import annotations

import numpy as np

from kanemb.description.errors import ModelError
from kanemb.description.params import REQUIRED, Param, ParamTable
from kanemb.forces.base import Channel, Force
from kanemb.forces.family import Call, Family, Output

TABLE = ParamTable(
    "mass_flow",
    [
        Param("body", "str", REQUIRED, "", "Body whose mass changes."),
        Param("mdot", "float", REQUIRED, "kg/s", "Mass rate: negative ejects, positive absorbs."),
        Param("start", "float", 0.0, "s", "Time the flow starts."),
        Param("duration", "float", None, "s", "Flow duration (or give final_mass)."),
        Param("final_mass", "float", None, "kg", "Body mass at which the flow stops.", check="positive"),
        Param(
            "exchange",
            "str",
            "jet",
            "",
            "Absolute velocity of the exchanged mass.",
            check=("jet", "body", "ambient"),
        ),
        Param(
            "exit_point",
            "any",
            "cm",
            "m",
            "Where mass leaves or enters: name or [x, y, z] from the reference point.",
        ),
        Param(
            "exit_velocity",
            "vec3",
            np.zeros(3),
            "m/s",
            "Velocity of the exchanged mass relative to the body, body axes (jet).",
        ),
        Param("inertia", "str", "scaled", "", "Inertia model.", check=("scaled", "constant")),
    ],
    doc="Constant-rate mass ejection or absorption with the generalized reactive thrust.",
)


CHANNELS = [
    Channel("mass", 1, "kg", "Current body mass from this flow's body."),
    Channel("thrust", 3, "N", "Reactive thrust mdot (v_exch - v_cm), inertial."),
]


class MassFlow(Force):
    """Constant-rate variable mass (mdot kg/s; exit_velocity m/s in body axes).

    >>> MassFlow("burn", body="rocket", mdot=-2.0, duration=10.0, exit_velocity=[-2000.0, 0, 0]).params["exchange"]
    'jet'
    """

    family = "mass_flow"
    TABLE = TABLE


def pack(forces, ctx):
    n = len(forces)
    P = np.zeros((n, 10))
    I = np.zeros((n, 3), dtype=np.int64)  # link, exchange code, inertia code
    for i, f in enumerate(forces):
        p = f.params
        item = f"mass_flow '{f.name}'"
        b = p["body"]
        I[i, 0] = ctx.link(b, item)
        if I[i, 0] < 0:
            raise ModelError(f"{item}: 'world' has no mass to change")
        m0 = ctx.bodies[b].mass
        if p["mdot"] == 0.0:
            raise ModelError(f"{item}: mdot must be non-zero [kg/s]")
        if p["duration"] is not None and p["final_mass"] is not None:
            raise ModelError(f"{item}: give duration or final_mass, not both")
        if p["final_mass"] is not None:
            dur = (p["final_mass"] - m0) / p["mdot"]
            if dur <= 0:
                raise ModelError(
                    f"{item}: final_mass {p['final_mass']} kg is not reached from {m0} kg with mdot {p['mdot']} kg/s"
                )
        elif p["duration"] is not None:
            dur = p["duration"]
            if dur < 0 or m0 + p["mdot"] * dur <= 0:
                raise ModelError(
                    f"{item}: the body's mass would reach {m0 + p['mdot'] * dur} kg; it must stay > 0"
                )
        else:
            raise ModelError(f"{item}: give duration [s] or final_mass [kg]")
        P[i, 0] = p["mdot"]
        P[i, 1] = p["start"]
        P[i, 2] = dur
        P[i, 3] = m0
        P[i, 4:7] = ctx.point_cm(b, p["exit_point"], item)
        P[i, 7:10] = p["exit_velocity"]
        I[i, 1] = ("jet", "body", "ambient").index(p["exchange"])
        I[i, 2] = 0 if p["inertia"] == "scaled" else 1
    return {"mf_P": P, "mf_I": I}


FAMILY = Family(
    "mass_flow",
    (MassFlow,),
    ("mf_P", "mf_I"),
    pack,
    rows="mf_P",
    outputs=(Output("out_mass_flow", tuple(CHANNELS)),),
    calls=(
        Call(
            "kanemb.forces.massflow:apply_mass",
            (
                "t",
                "M.mf_P",
                "M.mf_I",
                "M.env",
                "M.link_inertia",
                "D.R",
                "D.r",
                "D.v",
                "D.w",
                "D.m",
                "D.Ib",
                "D.mdot",
                "D.Idot",
                "D.F",
                "D.T",
                "D.out_mass_flow",
                "D.t3",
            ),
        ),
    ),
)
