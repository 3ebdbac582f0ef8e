"""The packed environment array: its layout and `pack_environment` (the description layer, no numba).

`pack_environment()` turns gravity [m/s^2], the atmosphere and the wind (ATMOSPHERE_TABLE, WIND_TABLE)
into one float64 array when a model is packed; the compiled accessors in `kanemb.environment` read it
inside the right-hand side (they import the slot constants below, and that module re-exports these
names). The models themselves are described in kanemb.environment's docstring.

>>> env = pack_environment(wind={"velocity": [5.0, 0.0, 0.0]})
>>> env[_WIND : _WIND + 3].tolist(), env[_G : _G + 3].tolist()
([5.0, 0.0, 0.0], [0.0, 0.0, -9.80665])

Compiled into kernels: this file is in the kernel-source digest (kanemb.kernels.jit), since
numba freezes module-level constants (the environment array's layout) into the compiled code.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from kanemb.description.environment_tables import ATMOSPHERE_TABLE, WIND_TABLE
from kanemb.description.errors import ModelError

# Layout of the packed array (header slots; tables follow the header).
_VERSION = 0
_G = 1  # 1..3 gravity [m/s^2]
_ATM = 4  # 0 constant, 1 table
_RHO_C, _T_C, _A_C, _MU_C = 5, 6, 7, 8
_Z0, _DZ, _NTAB, _TABOFF = 9, 10, 11, 12  # H0 [m], dH [m], rows, offset; rows: ln(rho), T, a, mu
_WIND = 13  # 13..15 constant wind
_NPROF, _PROFOFF = 16, 17  # profile rows: z, vx, vy, vz
_GUST_T0, _GUST_DT, _GUST_A = 18, 19, 20  # 20..22 gust amplitude
_DTEMP = 23
HEADER = 24

TABLE_ZMIN = -1000.0  # [m] geometric altitude range the table must cover
TABLE_ZMAX = 80000.0  # [m]
# The grid is uniform in GEOPOTENTIAL altitude H = r z / (r + z): the ISA temperature is piecewise
# linear in H with kinks at whole kilometres of H, so a 10 m H-grid puts every kink on a node and
# T is interpolated exactly; ln(rho), a and mu are smooth between nodes. 8021 rows x 4 = 257 kB.
TABLE_DH = 10.0  # [m]
TABLE_H0 = -1010.0  # [m] H(-1000 m) = -1000.16 m, rounded down to a node
TABLE_H1 = 79010.0  # [m] H(80 km) = 79006.2 m, rounded up

_R_EARTH = 6356766.0  # [m] ICAO effective Earth radius: H = r z / (r + z)

# ICAO constants (Doc 7488).
_R_AIR = 287.05287  # [J/(kg K)]
_GAMMA = 1.4
_SUTH_B = 1.458e-6  # [kg/(m s K^0.5)]
_SUTH_S = 110.4  # [K]


# ICAO standard atmosphere layers (ICAO Doc 7488, 3rd ed., 1993, Table A; the same values as the U.S.
# Standard Atmosphere 1976 below 80 km): base geopotential altitude H_b [m], base temperature T_b [K],
# lapse rate beta [K/m], base pressure p_b [Pa] as the standard tabulates it (rounded to 6 digits, so
# the pressure steps by up to ~4e-6 relative at some layer joints, as in the standard's own tables).
_ICAO_LAYERS = np.array(
    [
        [-5000.0, 320.65, -6.5e-3, 1.77687e5],
        [0.0, 288.15, -6.5e-3, 1.01325e5],
        [11000.0, 216.65, 0.0, 2.26320e4],
        [20000.0, 216.65, 1.0e-3, 5.47487e3],
        [32000.0, 228.65, 2.8e-3, 8.68014e2],
        [47000.0, 270.65, 0.0, 1.10906e2],
        [51000.0, 270.65, -2.8e-3, 6.69384e1],
        [71000.0, 214.65, -2.0e-3, 3.95639e0],
    ]
)
_G0 = 9.80665  # [m/s^2] standard gravity of the geopotential altitude


def _isa_rows(H: np.ndarray, dT: float) -> np.ndarray:
    """ln(rho), T, a, mu of the ICAO standard atmosphere (+dT: the same pressure, a temperature dT [K]
    warmer) at geopotential altitudes H [m] (-5 km .. 80 km).

    Closed form, layer by layer: T = T_b + beta (H - H_b); p = p_b (T_std / T_b)^(-g0 / (beta R)), or
    p_b exp(-g0 (H - H_b) / (R T_b)) in an isothermal layer; rho = p / (R T); a = sqrt(gamma R T);
    mu from Sutherland's law. The tests check it against the `ambiance` package.

    >>> rows = _isa_rows(np.array([0.0, 11000.0]), 0.0)
    >>> [round(float(v), 4) for v in np.exp(rows[:, 0])], rows[:, 1].tolist()
    ([1.225, 0.3639], [288.15, 216.65])
    """
    H = np.asarray(H, dtype=float)
    k = np.clip(np.searchsorted(_ICAO_LAYERS[:, 0], H, side="right") - 1, 0, len(_ICAO_LAYERS) - 1)
    Hb, Tb, beta, pb = (_ICAO_LAYERS[k, j] for j in range(4))
    T_std = Tb + beta * (H - Hb)
    flat = beta == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        p_grad = pb * (T_std / Tb) ** (-_G0 / (np.where(flat, 1.0, beta) * _R_AIR))
    p = np.where(flat, pb * np.exp(-_G0 * (H - Hb) / (_R_AIR * Tb)), p_grad)
    T = T_std + dT
    if np.any(T <= 0):
        raise ModelError(f"atmosphere: offset_temperature {dT} K gives a non-positive temperature")
    rho = p / (_R_AIR * T)
    a = np.sqrt(_GAMMA * _R_AIR * T)
    mu = _SUTH_B * T**1.5 / (T + _SUTH_S)
    return np.column_stack([np.log(rho), T, a, mu])


@functools.lru_cache(maxsize=8)
def _isa_table(dT: float) -> np.ndarray:
    """The (read-only) ISA rows on the uniform geopotential grid: a study builds thousands of models
    with the same atmosphere, and the table costs a few milliseconds."""
    n = int(round((TABLE_H1 - TABLE_H0) / TABLE_DH)) + 1
    H = TABLE_H0 + TABLE_DH * np.arange(n)
    rows = _isa_rows(H, dT)
    rows.setflags(write=False)
    return rows


def pack_environment(
    gravity=(0.0, 0.0, -9.80665),
    atmosphere: dict | None = None,
    wind: dict | None = None,
    tabulate: bool = True,
) -> np.ndarray:
    """Pack gravity [m/s^2], atmosphere and wind (see ATMOSPHERE_TABLE, WIND_TABLE) into one float64 array.

    tabulate=False (a model-file check, whose array is never evaluated) leaves out the table of the
    standard day (offset_temperature 0, which cannot fail); every error is still raised.

    >>> env = pack_environment(atmosphere={"model": "isa", "offset_temperature": 10.0})
    >>> round(float(env[_T_C]), 2)  # the sea-level slot; kanemb.environment.env_temperature reads the table
    298.15
    >>> pack_environment(wind={"gust": {"start": 0.0, "duration": -1.0, "amplitude": [1, 0, 0]}})
    Traceback (most recent call last):
    ...
    kanemb.description.errors.ModelError: wind: gust duration must be > 0 (got -1.0) [s]
    """
    atm = ATMOSPHERE_TABLE.resolve(dict(atmosphere or {"model": "isa"}), item="atmosphere")
    wnd = WIND_TABLE.resolve(dict(wind or {}), item="wind")
    g = np.asarray(gravity, dtype=float)
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise ModelError(f"environment: gravity must be 3 finite numbers [m/s^2] (got {gravity!r})")
    head = np.zeros(HEADER)
    head[_VERSION] = 1.0
    head[_G : _G + 3] = g
    parts = [head]
    off = HEADER
    if atm["model"] == "isa" and not tabulate and float(atm["offset_temperature"]) == 0.0:
        head[_ATM] = 1.0  # no rows: this array is for a check only
    elif atm["model"] == "isa":
        rows = _isa_table(float(atm["offset_temperature"]))
        n = rows.shape[0]
        head[_ATM] = 1.0
        head[_Z0], head[_DZ], head[_NTAB], head[_TABOFF] = TABLE_H0, TABLE_DH, n, off
        head[_DTEMP] = atm["offset_temperature"]
        # Constant slots keep the sea-level values so a reader always finds something sensible.
        i0 = int(round(-TABLE_H0 / TABLE_DH))
        head[_RHO_C], head[_T_C], head[_A_C], head[_MU_C] = math.exp(rows[i0, 0]), *rows[i0, 1:]
        parts.append(rows.ravel())
        off += rows.size
    else:
        head[_ATM] = 0.0
        head[_RHO_C], head[_T_C], head[_A_C], head[_MU_C] = (
            atm["density"],
            atm["temperature"],
            atm["speed_of_sound"],
            atm["viscosity"],
        )
    head[_WIND : _WIND + 3] = wnd["velocity"]
    prof = wnd["profile"]
    if prof is not None:
        prof = np.asarray(prof, dtype=float)
        if prof.ndim != 2 or prof.shape[1] != 4:
            raise ModelError(f"wind: profile rows must be [z, vx, vy, vz] (got shape {prof.shape})")
        if np.any(np.diff(prof[:, 0]) <= 0):
            raise ModelError("wind: profile altitudes must be strictly increasing [m]")
        head[_NPROF], head[_PROFOFF] = prof.shape[0], off
        parts.append(prof.ravel())
        off += prof.size
    gust = wnd["gust"]
    if gust is not None:
        unknown = set(gust) - {"start", "duration", "amplitude"}
        if unknown:
            raise ModelError(
                f"wind: unknown gust key '{sorted(unknown)[0]}'; allowed: start, duration, amplitude"
            )
        dur = float(gust.get("duration", 0.0))
        if not dur > 0:
            raise ModelError(f"wind: gust duration must be > 0 (got {dur}) [s]")
        amp = np.asarray(gust.get("amplitude", [0, 0, 0]), dtype=float)
        if amp.shape != (3,):
            raise ModelError(f"wind: gust amplitude must be [vx, vy, vz] m/s (got {gust.get('amplitude')!r})")
        head[_GUST_T0], head[_GUST_DT] = float(gust.get("start", 0.0)), dur
        head[_GUST_A : _GUST_A + 3] = amp
    return np.concatenate(parts)
