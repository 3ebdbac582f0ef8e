"""Tables of the environment items (atmosphere, wind, gust): the description layer.

The model-file checker, the schema and the docs read them here; kanemb.environment packs what they
describe into the array its kernels read (and re-exports ATMOSPHERE_TABLE and WIND_TABLE). Nothing
here imports numba.

>>> WIND_TABLE.names()[:2], GUST_TABLE.resolve({"duration": 2.0}, item="g")["start"]
(['velocity', 'profile'], 0.0)
"""

from __future__ import annotations

import numpy as np

from kanemb.description.params import REQUIRED, Param, ParamTable

ATMOSPHERE_TABLE = ParamTable(
    "atmosphere",
    [
        Param("model", "str", "isa", "", "Atmosphere model.", check=("isa", "constant")),
        Param(
            "offset_temperature",
            "float",
            0.0,
            "K",
            "isa only: temperature offset of an ISA + dT day (pressure unchanged).",
        ),
        Param("density", "float", 1.225, "kg/m^3", "constant only: air density.", check="positive"),
        Param("temperature", "float", 288.15, "K", "constant only: air temperature.", check="positive"),
        Param("speed_of_sound", "float", 340.294, "m/s", "constant only: speed of sound.", check="positive"),
        Param("viscosity", "float", 1.7894e-5, "Pa s", "constant only: dynamic viscosity.", check="positive"),
    ],
    doc="Atmosphere: ICAO 1993 standard atmosphere (closed form of ICAO Doc 7488, tabulated at model build) or constant properties.",
)

WIND_TABLE = ParamTable(
    "wind",
    [
        Param("velocity", "vec3", np.zeros(3), "m/s", "Constant wind velocity, inertial axes (z up)."),
        Param(
            "profile",
            "table",
            None,
            "m, m/s",
            "Rows [z, vx, vy, vz]: wind added to velocity, linear in z, held outside.",
        ),
        Param(
            "gust",
            "dict",
            None,
            "s, s, m/s",
            "1-cosine gust {start [s], duration [s], amplitude [vx, vy, vz] m/s}.",
        ),
    ],
    doc="Wind: constant + altitude profile + 1-cosine gust, uniform in x and y.",
)

GUST_TABLE = ParamTable(
    "gust",
    [
        Param("start", "float", 0.0, "s", "Start time of the gust."),
        Param("duration", "float", REQUIRED, "s", "Duration of the gust.", check="positive"),
        Param("amplitude", "vec3", np.zeros(3), "m/s", "Peak gust velocity, inertial axes."),
    ],
    doc="1-cosine gust.",
)
