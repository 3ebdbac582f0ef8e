"""Unit strings on quantities ("83.5 ft", "10 deg", "25 mph", "3 lbf") converted to SI.

A unit string is a product of unit names with optional integer powers, divided by further products:
``kg m^2``, ``N s/m``, ``m/s^2``, ``lbf/ft``, ``1/s``. Dimensions are tracked as powers of
(length, mass, time, temperature, angle); the angle is kept as its own dimension so that "10 deg"
cannot be given where a dimensionless number is expected.

>>> parse_unit("ft").scale
0.3048
>>> convert(10.0, "deg", "rad")
0.17453292519943295
>>> round(convert(25.0, "mph", "m/s"), 6)
11.176
>>> convert(3.0, "kg", "m")
Traceback (most recent call last):
...
kanemb.modelfile.units.UnitError: unit 'kg' (mass) does not fit a quantity in m (length); allowed: units of length, e.g. m, km, cm, mm, ft, in
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from kanemb.description.errors import did_you_mean

DIM_NAMES = ("length", "mass", "time", "temperature", "angle")


class UnitError(ValueError):
    """An unknown unit or a unit of the wrong dimension."""


@dataclass(frozen=True)
class Unit:
    scale: float  # SI value of one unit
    dims: tuple  # powers of (m, kg, s, K, rad)

    def __mul__(self, o: Unit) -> Unit:
        return Unit(self.scale * o.scale, tuple(a + b for a, b in zip(self.dims, o.dims)))

    def __pow__(self, n: int) -> Unit:
        return Unit(self.scale**n, tuple(a * n for a in self.dims))


def _u(scale, m=0, kg=0, s=0, K=0, rad=0) -> Unit:
    return Unit(float(scale), (m, kg, s, K, rad))


_G0 = 9.80665
_LB = 0.45359237
_FT = 0.3048
UNITS: dict[str, Unit] = {
    # length
    "m": _u(1, m=1),
    "km": _u(1000, m=1),
    "cm": _u(0.01, m=1),
    "mm": _u(0.001, m=1),
    "ft": _u(_FT, m=1),
    "in": _u(0.0254, m=1),
    "yd": _u(0.9144, m=1),
    "mi": _u(1609.344, m=1),
    "nmi": _u(1852, m=1),
    # mass
    "kg": _u(1, kg=1),
    "g": _u(0.001, kg=1),
    "t": _u(1000, kg=1),
    "lb": _u(_LB, kg=1),
    "lbm": _u(_LB, kg=1),
    "slug": _u(_LB * _G0 / _FT, kg=1),
    # time
    "s": _u(1, s=1),
    "ms": _u(0.001, s=1),
    "min": _u(60, s=1),
    "h": _u(3600, s=1),
    # temperature (differences and absolute kelvin only)
    "K": _u(1, K=1),
    # angle
    "rad": _u(1, rad=1),
    "deg": _u(math.pi / 180, rad=1),
    "rev": _u(2 * math.pi, rad=1),
    # derived
    "N": _u(1, m=1, kg=1, s=-2),
    "kN": _u(1000, m=1, kg=1, s=-2),
    "lbf": _u(_LB * _G0, m=1, kg=1, s=-2),
    "kgf": _u(_G0, m=1, kg=1, s=-2),
    "Pa": _u(1, m=-1, kg=1, s=-2),
    "kPa": _u(1000, m=-1, kg=1, s=-2),
    "psi": _u(_LB * _G0 / 0.0254**2, m=-1, kg=1, s=-2),
    "psf": _u(_LB * _G0 / _FT**2, m=-1, kg=1, s=-2),
    "J": _u(1, m=2, kg=1, s=-2),
    "W": _u(1, m=2, kg=1, s=-3),
    "Hz": _u(1, s=-1),
    "mph": _u(1609.344 / 3600, m=1, s=-1),
    "kn": _u(1852 / 3600, m=1, s=-1),
    "kt": _u(1852 / 3600, m=1, s=-1),
    "kph": _u(1 / 3.6, m=1, s=-1),
    "fps": _u(_FT, m=1, s=-1),
    "rpm": _u(2 * math.pi / 60, rad=1, s=-1),
    "gee": _u(_G0, m=1, s=-2),
}
DIMENSIONLESS = Unit(1.0, (0, 0, 0, 0, 0))
_TOKEN = re.compile(r"^([A-Za-z]+)(?:\^([-+]?\d))?$")


#: Units parsed by `parse_unit`, by text (a model's load asks for the same few each time).
_PARSED: dict[str, Unit] = {}


def parse_unit(text: str) -> Unit:
    """Unit string -> Unit (scale to SI and dimensions). '-' or '1' is dimensionless."""
    u = _PARSED.get(text) if isinstance(text, str) else None
    if u is None:
        u = _parse_unit(text)
        if isinstance(text, str) and len(_PARSED) < 4096:
            _PARSED[text] = u
    return u


def _parse_unit(text) -> Unit:
    s = str(text).strip()
    if s in ("-", "1", ""):
        return DIMENSIONLESS
    parts = s.split("/")
    total = DIMENSIONLESS
    for i, part in enumerate(parts):
        toks = [t for t in re.split(r"[\s\*·]+", part.replace("**", "^").strip()) if t]
        if not toks:
            raise UnitError(f"malformed unit '{text}'")
        prod = DIMENSIONLESS
        for tok in toks:
            if tok == "1":
                continue
            m = _TOKEN.match(tok)
            if not m or m.group(1) not in UNITS:
                name = m.group(1) if m else tok

                raise UnitError(
                    f"unknown unit '{name}'{did_you_mean(name, UNITS)}; known units: {', '.join(UNITS)}"
                )
            p = int(m.group(2)) if m.group(2) else 1
            prod = prod * UNITS[m.group(1)] ** p
        total = total * (prod if i == 0 else prod**-1)
    return total


def describe_dims(dims: tuple) -> str:
    if not any(dims):
        return "dimensionless"
    simple = {
        (1, 0, 0, 0, 0): "length",
        (0, 1, 0, 0, 0): "mass",
        (0, 0, 1, 0, 0): "time",
        (0, 0, 0, 1, 0): "temperature",
        (0, 0, 0, 0, 1): "angle",
        (1, 0, -1, 0, 0): "speed",
        (1, 1, -2, 0, 0): "force",
        (0, 0, -1, 0, 1): "angular rate",
        (2, 0, 0, 0, 0): "area",
        (1, 0, -2, 0, 0): "acceleration",
        (2, 1, -2, 0, 0): "force x length",
        (2, 1, 0, 0, 0): "mass x length^2",
        (-3, 1, 0, 0, 0): "density",
        (-1, 1, -2, 0, 0): "pressure",
    }
    if dims in simple:
        return simple[dims]
    sym = ("m", "kg", "s", "K", "rad")
    return " ".join(f"{u}^{p}" if p != 1 else u for u, p in zip(sym, dims) if p)


def _examples(dims: tuple) -> list[str]:
    return [n for n, u in UNITS.items() if u.dims == dims][:6]


def target_units(spec: str) -> list[str]:
    """The alternatives of a parameter-table unit spec ('rad or m' -> ['rad', 'm']); [] if not physical."""
    s = (spec or "").strip()
    if not s:
        return []
    return [a.strip() for a in s.split(" or ") if a.strip()]


def convert(value: float, unit: str, spec: str) -> float:
    """Convert value [unit] to the parameter unit `spec` (e.g. 'm', 'kg m^2', 'rad or m')."""
    src = parse_unit(unit)
    targets = target_units(spec)
    if not targets:
        raise UnitError(f"this value takes no unit (got '{unit}'); give a plain number")
    for t in targets:
        try:
            tu = parse_unit(t)
        except UnitError:
            continue
        if tu.dims == src.dims:
            return value * src.scale / tu.scale
        # plain numbers are fine where an angle is expected in radians and vice versa for '-'
    allowed = []
    for t in targets:
        try:
            tu = parse_unit(t)
        except UnitError:
            continue
        ex = [t] + [e for e in _examples(tu.dims) if e != t]
        if not any(tu.dims):
            allowed.append("a plain number (dimensionless)")
            continue
        allowed.append(
            f"units of {describe_dims(tu.dims)}" + (f", e.g. {', '.join(ex)}" if ex else f" ({t})")
        )
    raise UnitError(
        f"unit '{unit}' ({describe_dims(src.dims)}) does not fit a quantity in {spec} "
        f"({' or '.join(describe_dims(parse_unit(t).dims) for t in targets if _parses(t))}); allowed: {'; or '.join(allowed)}"
    )


def _parses(t: str) -> bool:
    try:
        parse_unit(t)
        return True
    except UnitError:
        return False


def is_unit(text: str) -> bool:
    """True if text parses as a unit string."""
    try:
        parse_unit(text)
        return text.strip() not in ("", "1")
    except UnitError:
        return False
