"""Atmosphere, gravity and wind packed into one float64 array, read by compiled (`@kernel`) accessors.

`pack_environment()` runs once when a model is packed (it lives in the description layer,
`kanemb.description.environment_array`, with the array's layout, and is re-exported here); the
accessors below run inside the right-hand side and never allocate. Inertial frame z up: `z` is the geometric altitude [m] (architecture.md).

Atmosphere models
- ``{"model": "isa", "offset_temperature": dT}``: the ICAO 1993 standard atmosphere (Doc 7488's layer
  table and closed-form layer pressures, kanemb.description.environment_array) tabulated at build time every ``TABLE_DZ`` m from ``TABLE_ZMIN`` to ``TABLE_ZMAX``.
  ln(density), temperature, speed of sound and dynamic viscosity are interpolated linearly on the
  uniform grid (O(1) index, no search). Interpolating ln(rho) rather than rho makes the
  near-exponential density profile almost exactly representable, and the grid is uniform in
  geopotential altitude so the temperature kinks fall on nodes. Measured against the independent
  ``ambiance`` package at 20000 random altitudes in [-1 km, 80 km] (tests/parachute/test_environment.py):
  max relative error density 3.7e-6 (only next to the ~4e-6 pressure steps of the standard's rounded
  base pressures at the 47 km and 51 km layer joints; < 2e-6 below 40 km), temperature 2e-16, speed
  of sound 3e-9, viscosity 4e-9; the closed form itself agrees with ambiance to 1e-14.
  Outside the table ln(rho) is extrapolated linearly (isothermal-like), the others are held.
  ``offset_temperature`` gives the usual "ISA + dT" day: pressure versus altitude unchanged,
  T = T_ISA + dT, rho = p / (R T), a = sqrt(gamma R T), mu from Sutherland's law at T.
- ``{"model": "constant", "density", "temperature", "speed_of_sound", "viscosity"}``.

Wind (added up): a constant ``velocity``; an optional ``profile`` [[z, vx, vy, vz], ...] interpolated
linearly in z and held constant outside its range; an optional 1-cosine ``gust``
``{start, duration, amplitude}``: w_g = amplitude/2 (1 - cos(2 pi (t - start)/duration)) during the gust.

>>> env = pack_environment(atmosphere={"model": "isa"})
>>> round(env_density(env, 0.0), 4), round(env_temperature(env, 11000.0), 2)
(1.225, 216.77)
>>> round(env_sound_speed(env, 0.0), 2), round(env_viscosity(env, 0.0) * 1e5, 4)
(340.29, 1.7894)
>>> g = np.zeros(3); env_gravity(env, g); g.tolist()
[0.0, 0.0, -9.80665]
>>> env = pack_environment(atmosphere={"model": "constant", "density": 1.0, "temperature": 300.0,
...                        "speed_of_sound": 347.0, "viscosity": 1.8e-5},
...                        wind={"velocity": [5.0, 0.0, 0.0], "profile": [[0, 0, 0, 0], [100, 0, 10, 0]],
...                              "gust": {"start": 1.0, "duration": 2.0, "amplitude": [0, 0, 4.0]}})
>>> w = np.zeros(3); env_wind(env, 50.0, 2.0, w); w.tolist()
[5.0, 5.0, 4.0]
>>> env_wind_rate(env, 50.0, 1.5, 2.0, w); [round(float(x), 6) for x in w]
[0.0, 0.2, 6.283185]
>>> [float(x) for x in wind_components(env, 50.0, 2.0)]          # the same, as a tuple for kernels
[5.0, 5.0, 4.0]
>>> [round(float(x), 6) for x in wind_rate_components(env, 50.0, 1.5, 2.0)]
[0.0, 0.2, 6.283185]
"""

from __future__ import annotations

import math

import numpy as np  # noqa: F401  (the doctests use it)

from kanemb.description.environment_array import (  # noqa: F401  (re-exported: the array's layout and packing)
    _A_C,
    _ATM,
    _DTEMP,
    _DZ,
    _G,
    _GAMMA,
    _GUST_A,
    _GUST_DT,
    _GUST_T0,
    _MU_C,
    _NPROF,
    _NTAB,
    _PROFOFF,
    _R_AIR,
    _R_EARTH,
    _RHO_C,
    _SUTH_B,
    _SUTH_S,
    _T_C,
    _TABOFF,
    _VERSION,
    _WIND,
    _Z0,
    HEADER,
    TABLE_DH,
    TABLE_H0,
    TABLE_H1,
    TABLE_ZMAX,
    TABLE_ZMIN,
    _isa_rows,
    _isa_table,
    pack_environment,
)
from kanemb.description.environment_tables import ATMOSPHERE_TABLE, WIND_TABLE  # noqa: F401  (re-exported)
from kanemb.kernels.jit import kernel


@kernel
def env_gravity(env, out3):
    """Write the gravity vector [m/s^2] (inertial, z up) into out3 (3,). Example: module docstring."""
    out3[0] = env[_G]
    out3[1] = env[_G + 1]
    out3[2] = env[_G + 2]


@kernel
def _table_lookup(env, z, col):
    """Linear interpolation of table column col at geometric altitude z [m] on the uniform geopotential
    grid (index by division, no search)."""
    h = _R_EARTH * z / (_R_EARTH + z)
    n = int(env[_NTAB])
    off = int(env[_TABOFF])
    s = (h - env[_Z0]) / env[_DZ]
    if s <= 0.0:
        i = 0
    elif s >= n - 1:
        i = n - 2
    else:
        i = int(s)
    f = s - i
    if col != 0:  # hold T, a, mu constant outside the table; ln(rho) extrapolates linearly
        if f < 0.0:
            f = 0.0
        elif f > 1.0:
            f = 1.0
    y0 = env[off + 4 * i + col]
    y1 = env[off + 4 * (i + 1) + col]
    return y0 + f * (y1 - y0)


@kernel
def env_density(env, z):
    """Air density [kg/m^3] at altitude z [m]. Example: module docstring."""
    if env[_ATM] == 0.0:
        return env[_RHO_C]
    return math.exp(_table_lookup(env, z, 0))


@kernel
def env_temperature(env, z):
    """Air temperature [K] at altitude z [m]. Example: module docstring."""
    if env[_ATM] == 0.0:
        return env[_T_C]
    return _table_lookup(env, z, 1)


@kernel
def env_sound_speed(env, z):
    """Speed of sound [m/s] at altitude z [m]. Example: module docstring."""
    if env[_ATM] == 0.0:
        return env[_A_C]
    return _table_lookup(env, z, 2)


@kernel
def env_viscosity(env, z):
    """Dynamic viscosity [Pa s] at altitude z [m]. Example: module docstring."""
    if env[_ATM] == 0.0:
        return env[_MU_C]
    return _table_lookup(env, z, 3)


@kernel
def _profile_index(env, z):
    """Segment index i and fraction f of altitude z in the wind profile (f clamped to [0, 1])."""
    n = int(env[_NPROF])
    off = int(env[_PROFOFF])
    if z <= env[off]:
        return 0, 0.0, False
    if z >= env[off + 4 * (n - 1)]:
        return n - 2, 1.0, False
    lo = 0
    hi = n - 1
    while hi - lo > 1:  # bisection: profiles are short but may be irregular
        mid = (lo + hi) // 2
        if env[off + 4 * mid] <= z:
            lo = mid
        else:
            hi = mid
    za = env[off + 4 * lo]
    zb = env[off + 4 * hi]
    return lo, (z - za) / (zb - za), True


@kernel
def wind_components(env, z, t):
    """Wind velocity [m/s] (inertial) at altitude z [m], time t [s] as a tuple (wx, wy, wz); used by
    kernels that must not allocate. Example: module docstring (env_wind)."""
    wx = env[_WIND]
    wy = env[_WIND + 1]
    wz = env[_WIND + 2]
    n = int(env[_NPROF])
    if n > 0:
        off = int(env[_PROFOFF])
        if n == 1:
            wx += env[off + 1]
            wy += env[off + 2]
            wz += env[off + 3]
        else:
            i, f, _inside = _profile_index(env, z)
            a = off + 4 * i
            c = off + 4 * (i + 1)
            wx += env[a + 1] + f * (env[c + 1] - env[a + 1])
            wy += env[a + 2] + f * (env[c + 2] - env[a + 2])
            wz += env[a + 3] + f * (env[c + 3] - env[a + 3])
    dur = env[_GUST_DT]
    if dur > 0.0:
        s = (t - env[_GUST_T0]) / dur
        if 0.0 <= s <= 1.0:
            shape = 0.5 * (1.0 - math.cos(2.0 * math.pi * s))
            wx += env[_GUST_A] * shape
            wy += env[_GUST_A + 1] * shape
            wz += env[_GUST_A + 2] * shape
    return wx, wy, wz


@kernel
def wind_rate_components(env, z, t, vz):
    """Material rate of the wind [m/s^2] seen by a point at altitude z [m] moving up at vz [m/s]:
    dw/dt = dw/dt|_z + vz dw/dz, as a tuple (the profile is held constant outside its range, so its
    gradient is zero there). Example: module docstring (env_wind_rate)."""
    rx = 0.0
    ry = 0.0
    rz = 0.0
    n = int(env[_NPROF])
    if n > 1:
        off = int(env[_PROFOFF])
        i, f, inside = _profile_index(env, z)
        if inside:
            a = off + 4 * i
            c = off + 4 * (i + 1)
            k = vz / (env[c] - env[a])
            rx += k * (env[c + 1] - env[a + 1])
            ry += k * (env[c + 2] - env[a + 2])
            rz += k * (env[c + 3] - env[a + 3])
    dur = env[_GUST_DT]
    if dur > 0.0:
        s = (t - env[_GUST_T0]) / dur
        if 0.0 <= s <= 1.0:
            dshape = math.pi * math.sin(2.0 * math.pi * s) / dur
            rx += env[_GUST_A] * dshape
            ry += env[_GUST_A + 1] * dshape
            rz += env[_GUST_A + 2] * dshape
    return rx, ry, rz


@kernel
def env_wind(env, z, t, out3):
    """Write the wind velocity [m/s] (inertial) at altitude z [m], time t [s] into out3 (3,).
    Example: module docstring."""
    wx, wy, wz = wind_components(env, z, t)
    out3[0] = wx
    out3[1] = wy
    out3[2] = wz


@kernel
def env_wind_rate(env, z, t, vz, out3):
    """Write dw/dt [m/s^2] of the wind seen by a point at altitude z [m] moving up at vz [m/s] into
    out3: the material rate dw/dt|_z + vz dw/dz (apparent-mass forces in unsteady wind).
    Example: module docstring."""
    rx, ry, rz = wind_rate_components(env, z, t, vz)
    out3[0] = rx
    out3[1] = ry
    out3[2] = rz


@kernel
def env_along(env, z, t, wind, rho):
    """Wind [m/s] and density [kg/m^3] at altitudes z [m] and times t [s] (arrays), into wind (n, 3), rho (n,).

    >>> import numpy as np
    >>> env = pack_environment(atmosphere={"model": "constant", "density": 1.1}, wind={"velocity": [3.0, 0, 0]})
    >>> w, r = np.zeros((2, 3)), np.zeros(2)
    >>> env_along(env, np.array([0.0, 100.0]), np.array([0.0, 1.0]), w, r)
    >>> w[:, 0].tolist(), r.tolist()
    ([3.0, 3.0], [1.1, 1.1])
    """
    for i in range(z.shape[0]):
        env_wind(env, z[i], t[i], wind[i])
        rho[i] = env_density(env, z[i])
