"""Opening loads: Knacke's mass ratio, the Pflanz point-mass reduction, and the opening-load factor of a
library canopy computed by the full PRPS model.

Definitions (Knacke, *Parachute Recovery Systems Design Manual*, NWC TP 6575, ch. 7):

- mass ratio R_m = rho (CdS)^1.5 / m [-] (rho [kg/m^3], CdS [m^2] full-open drag area, m [kg] the
  suspended mass); R_m -> 0 is the infinite-mass case;
- opening-load factor X = F_max / (q_ls CdS) [-] with q_ls = rho v_ls^2 / 2 at line stretch; its
  infinite-mass value is Knacke's opening-force coefficient Cx;
- Pflanz's point-mass analysis: a point mass m decelerated in level flight by a canopy whose drag area
  grows as CdS (t / t_f)^j. With the ballistic parameter A = 2 m / (rho CdS v_ls t_f),
  v / v_ls = 1 / (1 + tau^(j+1) / ((j+1) A)) and F / (q_ls CdS) = tau^j (v / v_ls)^2 (tau = t / t_f),
  whose maximum is at tau*^(j+1) = j (j+1) A / (j+2) when that is below 1, else at tau = 1. Knacke's
  reduction factor X1 is this maximum (1 for infinite mass).

>>> round(pflanz_factor(2.0, 1.0), 4), round(pflanz_factor(2.0, 1e9), 6)   # peak at full open; infinite mass
(0.5625, 1.0)
>>> round(pflanz_factor(2.0, 0.05), 4)                                         # light payload: peak before full
0.079
>>> round(ballistic_parameter(100.0, 1.0, 44.6, 40.0, 1.7), 4)
0.0659
>>> round(mass_ratio(1.0, 44.6, 100.0), 4)
2.9785
"""

from __future__ import annotations

import math

import numpy as np

from kanemb.parachute.description import resolve_row
from kanemb.parachute.prps import prps_system

__all__ = [
    "mass_ratio",
    "ballistic_parameter",
    "pflanz_factor",
    "opening_system",
    "opening_load_factor",
]


def mass_ratio(rho: float, cds: float, mass: float) -> float:
    """Knacke's mass ratio R_m = rho (CdS)^1.5 / m [-] (rho [kg/m^3], cds [m^2], mass [kg])."""
    return rho * cds**1.5 / mass


def ballistic_parameter(mass: float, rho: float, cds: float, v_ls: float, t_fill: float) -> float:
    """Pflanz's ballistic parameter A = 2 m / (rho CdS v_ls t_f) [-] (SI inputs)."""
    return 2.0 * mass / (rho * cds * v_ls * t_fill)


def pflanz_factor(j: float, A: float) -> float:
    """Point-mass opening-load factor F_max / (q_ls CdS) [-] for the drag-area law CdS (t/t_f)^j and
    ballistic parameter A (Pflanz; Knacke's X1). See the module doc for the closed form."""
    tau = min(1.0, (j * (j + 1.0) * A / (j + 2.0)) ** (1.0 / (j + 1.0)))
    return tau**j / (1.0 + tau ** (j + 1.0) / ((j + 1.0) * A)) ** 2


def opening_system(
    canopy_type: str,
    payload_mass: float = 1.0e6,
    D0: float = 8.53,
    v_ls: float = 40.0,
    rho: float = 1.0,
    dt: float = 0.002,
    **canopy,
):
    """The opening-load case of docs/validation.md section 4 as a System: the 12-DoF PRPS of
    kanemb.parachute.prps with gravity off, constant density rho [kg/m^3], payload mass payload_mass [kg]
    moving at v_ls [m/s] with the riser at its natural length, the canopy (nominal diameter D0 [m]) at
    line stretch at t = 0 and starting its fill there; output every dt [s]. Extra keyword arguments go to
    the parachute force (e.g. overinflation, apparent_mass)."""

    kw = dict(canopy_type=canopy_type, t_line_stretch=0.0, v_line_stretch=v_ls)
    kw.update(canopy)
    s = prps_system(
        D0=D0,
        payload_mass=payload_mass,
        rho=rho,
        v0=-v_ls,
        open_at_start=False,
        gravity=(0.0, 0.0, 0.0),
        **kw,
    )
    s.set_solver(rtol=1e-8, atol=1e-8, max_step=dt)
    s.set_output(interval=dt)
    return s


def opening_load_factor(canopy_type: str, payload_mass: float = 1.0e6, t_end: float | None = None, **kw):
    """Riser-load opening factor X = T_max / (q_ls CdS_full) [-] of a library canopy in the case of
    opening_system (same keyword arguments), and Knacke's mass ratio R_m of the case.

    Returns (X, R_m). t_end [s] defaults to three filling times."""

    s = opening_system(canopy_type, payload_mass=payload_mass, **kw)
    main = next(f for f in s.forces if f.family == "parachute")
    skip = ("aero_point", "am_center", "body", "payload")
    row = resolve_row({k: v for k, v in main.params.items() if k not in skip}, main.name)
    v_ls = float(row["v_line_stretch"])
    rho = float(kw.get("rho", 1.0))
    t_f = row["fill_constant"] * row["D0"] * row["fill_time_factor"] / v_ls
    r = s.compile().simulate(t_end=t_end or 3.0 * t_f, output=None)
    cds = float(row["cds_full"])
    T = np.asarray(r.force("riser")["tension"], dtype=float)
    X = float(np.max(T)) / (0.5 * rho * v_ls**2 * cds)
    m = payload_mass + sum(b.mass for n, b in s.bodies.items() if n != "payload")
    return X, mass_ratio(rho, cds, m) if math.isfinite(m) else 0.0
