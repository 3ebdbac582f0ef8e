"""Parameter tables: one row per parameter (name, type, default, unit, description).

A single table per item type drives validation of the Python API, the JSON Schema of model files,
the model-format documentation and the HDF5 attributes, so each fact is written once.

>>> t = ParamTable("demo", [Param("mass", "float", REQUIRED, "kg", "Mass.", check="positive")])
>>> t.resolve({"mass": 2.0}, item="box")
{'mass': 2.0}
>>> t.resolve({"mass": -1.0}, item="box")
Traceback (most recent call last):
...
kanemb.description.errors.ModelError: demo 'box': mass must be > 0 (got -1.0) [kg]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kanemb.description.errors import ModelError, did_you_mean

REQUIRED = object()

INVALID = object()
"""What `ParamType.read` returns for a value it rejected (the problem is already reported)."""

_NUMBER = {"type": "number"}


def _unit_text(unit: str) -> str:
    return f" [{unit}]" if unit and unit != "-" else ""


def _finite_vector(v, n):
    x = np.asarray(v, dtype=float)
    if x.shape != (n,) or not np.all(np.isfinite(x)):
        raise ValueError
    return x


class ParamType:
    """One parameter type: what a value must be (`allowed`, said in messages and docs), its JSON
    Schema fragment, how the Python API coerces a value (`coerce`), and how a model-file value,
    which may carry units and expressions, is read (`read`). Every table row names its type by
    the key of `PARAM_TYPES`, so the description (`ParamTable.resolve`), the model-file checker
    (kanemb.modelfile.validate), the schema and the docs interpret it through this one object.

    `read(p, v, site)` gets a `site` from the checker that knows where the value is in the file:
    `site.number(v)`, `site.vector(v, n)` (n None: any length), `site.rows(v)` and
    `site.point(v)` read numbers with units and expressions against `p.unit`, `site.fail(msg)`
    reports a problem at the value (file:line:col and key path) and returns INVALID,
    `site.what` names the item and key ("drag 'd': cds"), and `site.plain(v)`, `site.soft(v)`,
    `site.tname(v)`, `site.short(v)`, `site.has_units(unit)` are the checker's helpers.
    """

    name = ""
    allowed = ""
    schema: dict = {}

    def coerce(self, p: Param, v: Any) -> Any:
        """The value for the Python API; raise TypeError or ValueError if v is not one."""
        return v

    def read(self, p: Param, v: Any, site) -> Any:
        """The SI value of model-file value v, or INVALID after `site.fail`."""
        return site.plain(v)

    def json_schema(self, p: Param) -> dict:
        return dict(self.schema)


class _Float(ParamType):
    name, allowed = "float", "a number"
    schema = {"anyOf": [_NUMBER, {"type": "string"}]}  # expressions such as "pi * D0**2 / 4"

    def coerce(self, p, v):
        if isinstance(v, bool):
            raise TypeError
        x = float(v)
        if math.isnan(x):
            raise ValueError
        return x

    def read(self, p, v, site):
        x = site.number(v)
        if x is not INVALID and math.isinf(x) and not p.allows_inf:
            return site.fail(
                f"{site.what} must be a finite number{_unit_text(p.unit)} (got {site.short(v)}, which is {x})"
            )
        return x


class _Int(ParamType):
    name, allowed = "int", "an integer"
    schema = {"type": "integer"}

    def coerce(self, p, v):
        if isinstance(v, bool) or not math.isfinite(float(v)) or int(v) != v:
            raise TypeError
        return int(v)

    def read(self, p, v, site):
        x = site.number(v)
        if x is INVALID:
            return x
        if not math.isfinite(x) or x != int(x):
            return site.fail(f"{site.what} must be an integer (got {site.short(v)})")
        if abs(x) >= 2**62:
            return site.fail(f"{site.what} must be an integer below 2^62 in size (got {site.short(v)})")
        return int(x)


class _Bool(ParamType):
    name, allowed = "bool", "true or false"
    schema = {"type": "boolean"}

    def coerce(self, p, v):
        if not isinstance(v, bool):
            raise TypeError
        return v

    def read(self, p, v, site):
        if not isinstance(v, bool):
            return site.fail(f"{site.what} must be true or false (got {site.tname(v)}: {site.short(v)})")
        return v


class _Str(ParamType):
    name, allowed = "str", "a string"
    schema = {"type": "string"}

    def coerce(self, p, v):
        if not isinstance(v, str):
            raise TypeError
        return v

    def read(self, p, v, site):
        if not isinstance(v, str):
            return site.fail(f"{site.what} must be a string (got {site.tname(v)}: {site.short(v)})")
        return v


class _Vector(ParamType):
    def __init__(self, n: int):
        self.n = n
        self.name = f"vec{n}"
        self.allowed = f"a list of {n} finite numbers"
        self.schema = {"type": "array", "items": _NUMBER, "minItems": n, "maxItems": n}

    def coerce(self, p, v):
        return _finite_vector(v, self.n)

    def read(self, p, v, site):
        return site.vector(v, self.n)


class _Mat3(ParamType):
    name, allowed = "mat3", "a 3x3 matrix (list of 3 rows) or 3 diagonal values"
    schema = {
        "type": "array",
        "items": {"type": "array", "items": _NUMBER, "minItems": 3, "maxItems": 3},
        "minItems": 3,
        "maxItems": 3,
    }

    def coerce(self, p, v):
        x = np.asarray(v, dtype=float)
        if x.shape == (3,):
            x = np.diag(x)
        if x.shape != (3, 3) or not np.all(np.isfinite(x)):
            raise ValueError
        return x

    def read(self, p, v, site):
        if isinstance(v, list) and len(v) == 3 and all(isinstance(r, list) for r in v):
            return site.rows(v, 3)
        if isinstance(v, list) and len(v) == 3:
            return site.vector(v, 3)
        return site.fail(
            f"{site.what} must be 3 principal values or a 3x3 matrix (list of 3 rows) [{p.unit}] (got {site.short(v)})"
        )


class _Table(ParamType):
    name, allowed = "table", "a table (list of rows of numbers, at least 2 rows)"
    schema = {"type": "array", "items": {"type": "array", "items": _NUMBER}}

    def coerce(self, p, v):
        x = np.asarray(v, dtype=float)
        if x.ndim != 2 or x.shape[0] < 2 or not np.all(np.isfinite(x)):
            raise ValueError
        return x

    def read(self, p, v, site):
        if not isinstance(v, list) or len(v) < 2 or not all(isinstance(r, list) for r in v):
            return site.fail(
                f"{site.what} must be a table: a list of at least 2 rows of numbers [{p.unit}] (got {site.short(v)})"
            )
        return site.rows(v, None)


class _List(ParamType):
    name, allowed = "list", "list"
    schema = {"type": "array"}

    def read(self, p, v, site):
        if not isinstance(v, list):
            return site.fail(f"{site.what} must be a list (got {site.tname(v)}: {site.short(v)})")
        spec = p.unit
        if (
            site.has_units(spec)
            and spec != "-"
            or (spec == "-" and all(not isinstance(e, (dict, list)) for e in v))
        ):
            return site.vector(v, None)
        return site.plain(v)


class _Dict(ParamType):
    name, allowed = "dict", "dict"
    schema = {"type": "object"}

    def read(self, p, v, site):
        if not isinstance(v, dict):
            return site.fail(f"{site.what} must be a mapping (got {site.tname(v)}: {site.short(v)})")
        return site.soft(v)


class _Any(ParamType):
    """Any value; with unit "m" a point: a name, or [x, y, z] from the reference point."""

    name, allowed = "any", "any"
    schema = {}

    def read(self, p, v, site):
        if p.unit != "m":
            return site.plain(v)
        if isinstance(v, str):
            return v
        if isinstance(v, list):
            return site.vector(v, 3)
        return site.fail(
            f"{site.what} must be a point name or [x, y, z] [m] (got {site.tname(v)}: {site.short(v)})"
        )


PARAM_TYPES: dict[str, ParamType] = {
    t.name: t
    for t in (
        _Float(),
        _Int(),
        _Bool(),
        _Str(),
        _Vector(3),
        _Vector(4),
        _Mat3(),
        _Table(),
        _List(),
        _Dict(),
        _Any(),
    )
}
"""The parameter types by name (the `type` of a `Param`)."""

CHECKS: dict[str, tuple] = {
    "positive": (lambda x: x > 0, "> 0"),
    "nonnegative": (lambda x: x >= 0, ">= 0"),
    "unit_interval": (lambda x: 0 <= x <= 1, "in [0, 1]"),
    "at_least_one": (lambda x: x >= 1, ">= 1"),
}
"""The named value checks of a `Param` (`check=`): predicate and what the message says it must be."""


def check_failure(p: Param, x: Any) -> str | None:
    """What x fails of p's named numeric check ("> 0"), or None (tuple checks: see `Param.check`)."""
    c = p.check
    if isinstance(c, str) and c in CHECKS and isinstance(x, (int, float)) and not isinstance(x, bool):
        ok, said = CHECKS[c]
        if not ok(x):
            return said
    return None


@dataclass(frozen=True)
class Param:
    """One parameter of an item type.

    name: key in the model file and keyword in the Python API.
    type: one of float, int, bool, str, vec3, vec4, mat3, table, list, dict, any.
    default: default value, or REQUIRED.
    unit: SI unit string ("kg", "m", "N/m", "-" for dimensionless, "" for non-physical).
    doc: one-line description.
    check: optional "positive", "nonnegative", "unit_interval", "at_least_one" or a tuple of allowed strings.

    Numbers must be finite, except a float whose default is infinite (the table then says that
    infinity means "never" or "none", e.g. a line-stretch time that an event sets later); integers
    must fit in 62 bits (the compiled kernels use int64).
    """

    name: str
    type: str
    default: Any
    unit: str
    doc: str
    check: Any = None

    def __post_init__(self):
        if self.type not in PARAM_TYPES:
            raise ValueError(
                f"parameter '{self.name}': unknown type '{self.type}'; known: {', '.join(PARAM_TYPES)}"
            )
        if self.check is not None and not isinstance(self.check, tuple) and self.check not in CHECKS:
            raise ValueError(
                f"parameter '{self.name}': unknown check '{self.check}'; known: {', '.join(CHECKS)}"
            )

    @property
    def kind(self) -> ParamType:
        """The parameter's type object (PARAM_TYPES[type])."""
        return PARAM_TYPES[self.type]

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    @property
    def allows_inf(self) -> bool:
        """True if this float parameter may be infinite (its table default is)."""
        return isinstance(self.default, float) and math.isinf(self.default)

    def json_schema(self) -> dict:
        s = self.kind.json_schema(self)
        if isinstance(self.check, tuple):
            s = {"enum": list(self.check)}
        desc = self.doc + (f" [{self.unit}]" if self.unit else "")
        s["description"] = desc
        if not self.required and self.default is not None and not callable(self.default):
            d = self.default
            if isinstance(d, np.ndarray):
                d = d.tolist()
            if isinstance(d, float) and not math.isfinite(d):
                d = str(d)
            s["default"] = d
        return s


@dataclass(frozen=True)
class ParamTable:
    """The parameters of one item type (a body, a joint type, a force family...)."""

    kind: str
    params: Sequence[Param]
    doc: str = ""
    extra: tuple = field(default_factory=tuple)  # keys handled by the item itself (e.g. 'type')

    def names(self) -> list[str]:
        return [p.name for p in self.params]

    def get(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    def resolve(self, values: dict, item: str = "?") -> dict:
        """Fill defaults, coerce types and check values; raise ModelError naming the item."""
        out = {}
        names = self.names()
        known = set(names)
        unknown = [k for k in values if k not in known and k not in self.extra]
        if unknown:
            k = unknown[0]
            raise ModelError(
                f"{self.kind} '{item}': unknown parameter '{k}'{did_you_mean(k, names)}; "
                f"allowed: {', '.join(names)}"
            )
        for p in self.params:
            if p.name in values and values[p.name] is not None and values[p.name] is not p.default:
                out[p.name] = coerce(p, values[p.name], self.kind, item)
            elif p.required:
                raise ModelError(
                    f"{self.kind} '{item}': missing required parameter '{p.name}' ({p.doc} [{p.unit}])"
                )
            else:
                out[p.name] = p.default
        return out

    def json_schema(self) -> dict:
        props = {p.name: p.json_schema() for p in self.params}
        return {
            "type": "object",
            "description": self.doc,
            "properties": props,
            "required": [p.name for p in self.params if p.required],
        }

    def markdown(self) -> str:
        rows = ["| name | type | default | unit | description |", "|---|---|---|---|---|"]
        for p in self.params:
            d = "required" if p.required else repr(p.default)
            rows.append(f"| `{p.name}` | {p.type} | {d} | {p.unit} | {p.doc} |")
        return "\n".join(rows)


def coerce(p: Param, v: Any, kind: str, item: str) -> Any:
    """Convert a user value to the parameter's type (`PARAM_TYPES[p.type].coerce`) and check it, with
    a message naming the item on failure."""
    where = f"{kind} '{item}': {p.name}"
    unit = f" [{p.unit}]" if p.unit else ""
    t = p.kind
    try:
        x = t.coerce(p, v)
    except (TypeError, ValueError):
        raise ModelError(f"{where} must be {t.allowed}{unit} (got {v!r})") from None
    if p.type == "float" and math.isinf(x) and not p.allows_inf:
        raise ModelError(f"{where} must be a finite number{unit} (got {v!r})")
    if p.type == "int" and abs(x) >= 2**62:
        raise ModelError(f"{where} must be an integer below 2^62 in size (got {v!r})")
    said = check_failure(p, x)
    if said is not None:
        raise ModelError(f"{where} must be {said} (got {v!r}){unit}")
    c = p.check
    if isinstance(c, tuple) and x not in c:
        raise ModelError(
            f"{where} must be one of {', '.join(map(str, c))} (got {v!r}){did_you_mean(str(x), c)}"
        )
    return x
