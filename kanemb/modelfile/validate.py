"""Layer 1 of validation: structure, types, units and expressions of a merged model document.

The document is checked against the parameter tables (BODY_TABLE, JOINT_TABLE, each force family's
TABLE looked up in FORCE_CLASSES, EVENT_TABLE, ENVIRONMENT_TABLE with ATMOSPHERE_TABLE and WIND_TABLE,
SOLVER_TABLE, OUTPUT_TABLE). Every value is converted to SI (expressions evaluated in the scope of the
file that wrote them, units converted and checked against the table's unit). The result is a
normalized document (file format, SI numbers) and the keyword arguments of the description objects.
"""

from __future__ import annotations

import math
import re

from kanemb import forces
from kanemb.description.body import BODY_TABLE
from kanemb.description.environment_tables import ATMOSPHERE_TABLE, GUST_TABLE, WIND_TABLE
from kanemb.description.errors import did_you_mean
from kanemb.description.events import ACTIONS, EVENT_TABLE
from kanemb.description.joint import INITIAL_BY_TYPE, JOINT_DOF, JOINT_TABLE, JOINT_TYPES
from kanemb.description.params import INVALID, REQUIRED, Param, _unit_text, check_failure
from kanemb.description.rotations import quat_from_euler
from kanemb.description.system import ENVIRONMENT_TABLE, OUTPUT_TABLE, SOLVER_TABLE
from kanemb.modelfile.expressions import ExprError, quantity
from kanemb.modelfile.units import UnitError, convert, parse_unit, target_units
from kanemb.modelfile.yamlmarks import MDict, MList, Problems, plain

TOP_KEYS = (
    "name",
    "doc",
    "parameters",
    "templates",
    "include",
    "bodies",
    "joints",
    "forces",
    "environment",
    "events",
    "solver",
    "output",
)
INCLUDED_KEYS = ("name", "doc", "parameters", "templates", "include", "bodies", "joints", "forces", "events")
SECTION_KIND = {"bodies": "body", "joints": "joint", "forces": "force", "events": "event"}
NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")
INITIAL_KEYS = ("position", "orientation", "velocity", "angular_velocity", "angular_velocity_axes", "q", "u")
JOINT_KEYS = [p for p in JOINT_TABLE.params if p.name not in INITIAL_KEYS]
EVENT_COND = re.compile(r"^\s*([A-Za-z_][\w\.\[\]\-]*)\s*(<=|>=|<|>)\s*(\S.*?)\s*$", re.S)
BAD = INVALID  # a value the checker rejected (the problem is reported)


def force_classes() -> dict:
    """FORCE_CLASSES looked up now (families registered later are found too)."""

    return dict(forces.FORCE_CLASSES)


def force_params(cls) -> list[Param]:
    """The parameters a force of class cls accepts in a model file (table + extra keys but 'type')."""
    t = cls.TABLE
    ps = list(t.params)
    for k in t.extra:
        if k not in ("type", "name", "family") and k not in t.names():
            ps.append(Param(k, "any", None, "", f"{k} (handled by the {cls.family} family)."))
    return ps


def item_params(section: str, item) -> list[Param] | None:
    """Parameters allowed for an item of a section; None when unknown (a force of unknown type)."""
    if section == "bodies":
        return list(BODY_TABLE.params)
    if section == "joints":
        return JOINT_KEYS + [Param("initial", "dict", {}, "", "Initial conditions (see the format).")]
    if section == "events":
        return list(EVENT_TABLE.params)
    if section == "forces":
        t = item.get("type") if isinstance(item, dict) else None
        cls = force_classes().get(t) if isinstance(t, str) else None
        if cls is None:
            return None
        return [Param("type", "str", REQUIRED, "", "Force family.")] + force_params(cls)
    return None


#: Most items (bodies, joints, forces or events) a model may have in one section.
MAX_ITEMS = 2000

SIMPLE_TABLES = {"solver": SOLVER_TABLE, "output": OUTPUT_TABLE, "environment": ENVIRONMENT_TABLE}


def _tname(v) -> str:
    if v is None:
        return "null"
    return {bool: "a boolean", int: "a number", float: "a number", str: "a string"}.get(type(v)) or (
        "a mapping" if isinstance(v, dict) else "a list" if isinstance(v, list) else type(v).__name__
    )


def _short(v) -> str:
    r = repr(plain(v))
    return r if len(r) <= 60 else r[:57] + "..."


class Normalizer:
    """Walks a merged document, collecting problems and producing SI values."""

    def __init__(self, P: Problems):
        self.P = P
        #: where the item being normalized is (for values that carry no mark of their own: 5, 'x')
        self.mark_hint = None

    # -- scalars ----------------------------------------------------------------------------------
    def number(self, v, spec: str, cont, key, path: str, what: str):
        mark = cont.vmark(key) if hasattr(cont, "vmark") else None
        unit_txt = f" [{spec}]" if spec and spec != "-" else ""
        if isinstance(v, bool) or not isinstance(v, (int, float, str)):
            self.P.add(
                mark,
                path,
                f"{what} must be a number{unit_txt} or an expression (got {_tname(v)}: {_short(v)})",
            )
            return BAD
        if isinstance(v, (int, float)):
            try:
                x = float(v)
            except OverflowError:
                self.P.add(mark, path, f"{what}: number too large")
                return BAD
        else:
            scope = cont.scope_of(key) if hasattr(cont, "scope_of") else None
            try:
                x, unit = quantity(v, scope)
                if unit is not None:
                    if spec is None:
                        x = x * parse_unit(unit).scale
                    else:
                        x = convert(x, unit, spec)
            except (ExprError, UnitError) as e:
                self.P.add(mark, path, f"{what}: {e}")
                return BAD
        if math.isnan(x):
            self.P.add(mark, path, f"{what} must be a number{unit_txt} (got NaN)")
            return BAD
        return x

    def vector(self, v, n, spec, cont, key, path, what):
        mark = cont.vmark(key)
        if not isinstance(v, list) or (n is not None and len(v) != n):
            need = f"a list of {n} numbers" if n else "a list of numbers"
            self.P.add(
                mark,
                path,
                f"{what} must be {need}{' [' + spec + ']' if spec and spec != '-' else ''} (got {_tname(v)}: {_short(v)})",
            )
            return BAD
        specs = _columns(spec, len(v))
        out = [self.number(x, specs[i], v, i, f"{path}.{i}", f"{what}[{i}]") for i, x in enumerate(v)]
        if any(x is BAD for x in out):
            return BAD
        if not all(math.isfinite(x) for x in out):
            self.P.add(mark, path, f"{what} must hold finite numbers (got {out})")
            return BAD
        return out

    def param(self, p: Param, v, cont, key, path, what):
        """Check and convert one table parameter through its type (`p.kind.read`, the one
        interpretation of each type, kanemb.description.params.PARAM_TYPES) and its check; returns
        BAD on error."""
        site = _Site(self, p, cont, key, path, f"{what}: {p.name}")
        x = p.kind.read(p, v, site)
        if x is BAD:
            return BAD
        c = p.check
        mark, w = site.mark, site.what
        if isinstance(c, tuple) and x not in c:
            self.P.add(
                mark,
                path,
                f"{w} must be one of {', '.join(map(str, c))} (got {_short(v)}){did_you_mean(str(x), c)}",
            )
            return BAD
        said = check_failure(p, x)
        if said is not None:
            self.P.add(mark, path, f"{w} must be {said} (got {x:g}){_unit_text(p.unit)}")
            return BAD
        return x

    def soft(self, v, path: str = ""):
        """Free-form values (visual, atmosphere, wind): strings that evaluate as quantities become SI
        numbers; infinite numbers are errors."""
        if isinstance(v, MDict):
            return {k: self._soft1(x, v, k, f"{path}.{k}") for k, x in v.items()}
        if isinstance(v, MList):
            return [self._soft1(x, v, i, f"{path}.{i}") for i, x in enumerate(v)]
        return plain(v)

    def _soft1(self, x, cont, key, path):
        if isinstance(x, (MDict, MList)):
            return self.soft(x, path)
        val = x
        if isinstance(x, str):
            try:
                val, unit = quantity(x, cont.scope_of(key))
                val = val * parse_unit(unit).scale if unit else val
            except (ExprError, UnitError):
                return x
        if isinstance(val, float) and not math.isfinite(val) and not path.startswith("environment"):
            # (environment dicts are checked by their own tables)
            self.P.add(
                cont.vmark(key), path.lstrip("."), f"'{key}' must be a finite number (got {_short(x)})"
            )
        return val

    # -- mappings ---------------------------------------------------------------------------------
    def table(self, params: list[Param], d, path: str, what: str, extra_ok=(), kind_text=None):
        """Check a mapping against params: unknown keys (did-you-mean), missing required, values."""
        if not isinstance(d, dict):
            self.P.add(
                getattr(d, "mark", None) or self.mark_hint,
                path,
                f"{what} must be a mapping of parameters (got {_tname(d)}: {_short(d)})",
            )
            return None
        names = [p.name for p in params]
        out = {}
        for k in d:
            if k not in names and k not in extra_ok:
                self.P.add(
                    d.kmark(k),
                    f"{path}.{k}",
                    f"{what}: unknown parameter '{k}'{did_you_mean(str(k), names)}; allowed: {', '.join(names)}",
                )
        for p in params:
            if p.name in d and d[p.name] is not None:
                x = self.param(p, d[p.name], d, p.name, f"{path}.{p.name}", what)
                if x is not BAD:
                    out[p.name] = x
            elif p.required:
                self.P.add(
                    d.mark,
                    path,
                    f"{what}: missing required parameter '{p.name}' ({p.doc}{' [' + p.unit + ']' if p.unit else ''})",
                )
        return out

    def section(self, doc, sec, top: bool):
        v = doc.get(sec)
        if v is None:
            return MDict()
        if not isinstance(v, MDict):
            self.P.add(
                doc.vmark(sec),
                sec,
                f"{sec} must be a mapping name -> {{parameters}} (got {_tname(v)}: {_short(v)})",
            )
            return MDict()
        if len(v) > MAX_ITEMS:
            self.P.add(
                doc.vmark(sec),
                sec,
                f"{sec} has {len(v)} items, more than the {MAX_ITEMS} a model may have "
                "(a limit that bounds the time and memory of checking and running)",
            )
            return MDict()
        for n in v:
            if not isinstance(n, str) or not NAME_RE.match(n):
                self.P.add(
                    v.kmark(n),
                    f"{sec}.{n}",
                    f"{SECTION_KIND[sec]} name '{n}' must start with a letter or _ and "
                    "hold only letters, digits, _ and -",
                )
            elif sec == "bodies" and n == "world":
                self.P.add(
                    v.kmark(n), f"{sec}.{n}", "'world' is the inertial frame and cannot be a body name"
                )
        return v

    # -- items ------------------------------------------------------------------------------------
    def body(self, name, d, path):
        if isinstance(d, dict) and "mass_model" in d:
            self.P.add(
                d.kmark("mass_model"),
                f"{path}.mass_model",
                f"body '{name}': 'mass_model' is not a body parameter: a body's mass changes through a "
                "force of type mass_flow (rate, duration or final mass, exchanged-mass velocity), and a "
                f"canopy's through its parachute force; allowed: {', '.join(BODY_TABLE.names())}",
            )
            return None, None
        vals = self.table(BODY_TABLE.params, d, path, f"body '{name}'")
        if vals is None:
            return None, None
        pts = d.get("points")
        if isinstance(pts, MDict):
            newpts = {}
            for pn, pv in pts.items():
                x = self.vector(pv, 3, "m", pts, pn, f"{path}.points.{pn}", f"body '{name}': point '{pn}'")
                if x is not BAD:
                    newpts[str(pn)] = x
            vals["points"] = newpts
        return vals, dict(vals)

    def joint(self, name, d, path):
        what = f"joint '{name}'"
        vals = self.table(item_params("joints", d), d, path, what)
        if vals is None:
            return None, None
        init = vals.pop("initial", None)
        norm = dict(vals)
        jt = vals.get("type")
        raw_init = d.get("initial")
        if raw_init is None or jt not in JOINT_TYPES:
            return vals, norm
        if not isinstance(raw_init, MDict):
            return vals, norm  # reported by the table check (dict type)
        del init
        allowed = INITIAL_BY_TYPE[jt]
        ipath = f"{path}.initial"
        for k in raw_init:
            if k not in allowed:
                self.P.add(
                    raw_init.kmark(k),
                    f"{ipath}.{k}",
                    f"{what}: unknown initial condition '{k}' for a {jt} joint{did_you_mean(str(k), allowed)}; "
                    f"allowed: {', '.join(allowed) or '(none: a fixed joint has no coordinates)'}",
                )
        ninit = {}
        if jt in ("free", "ball"):
            if jt == "free":
                for k, spec in (("position", "m"), ("velocity", "m/s")):
                    if k in raw_init:
                        x = self.vector(
                            raw_init[k], 3, spec, raw_init, k, f"{ipath}.{k}", f"{what}: initial {k}"
                        )
                        if x is not BAD:
                            vals[k] = x
                            ninit[k] = x
            if "attitude" in raw_init:
                q = self.attitude(raw_init["attitude"], raw_init, f"{ipath}.attitude", what)
                if q is not BAD:
                    vals["orientation"] = q
                    ninit["attitude"] = {"quaternion": q}
            if "angular_velocity" in raw_init:
                w = raw_init["angular_velocity"]
                wp = f"{ipath}.angular_velocity"
                if not isinstance(w, MDict):
                    self.P.add(
                        raw_init.vmark("angular_velocity"),
                        wp,
                        f"{what}: initial angular_velocity must be {{value: [wx, wy, wz] (rad/s, or e.g. '10 deg/s'), "
                        f"axes: body|parent}} (got {_short(w)})",
                    )
                else:
                    iv = self.table(
                        [
                            Param(
                                "value",
                                "vec3",
                                REQUIRED,
                                "rad/s",
                                "Angular velocity of the child relative to the parent.",
                            ),
                            Param("axes", "str", "body", "", "Axes of value.", check=("body", "parent")),
                        ],
                        w,
                        wp,
                        f"{what}: initial angular_velocity",
                    )
                    if iv is not None and "value" in iv:
                        vals["angular_velocity"] = iv["value"]
                        vals["angular_velocity_axes"] = (
                            "child" if iv.get("axes", "body") == "body" else "parent"
                        )
                        ninit["angular_velocity"] = {"value": iv["value"], "axes": iv.get("axes", "body")}
        elif jt != "fixed":
            nu = JOINT_DOF[jt][1]
            ang = jt != "prismatic"
            for k, spec in (("q", "rad" if ang else "m"), ("u", "rad/s" if ang else "m/s")):
                if k not in raw_init:
                    continue
                v = raw_init[k]
                if not isinstance(v, list):
                    v = MList([v], mark=raw_init.vmark(k), scope=raw_init.scope_of(k))
                    v.marks = [raw_init.vmark(k)]
                if len(v) != nu:
                    self.P.add(
                        raw_init.vmark(k),
                        f"{ipath}.{k}",
                        f"{what}: initial {k} must have {nu} value(s) for a {jt} joint [{spec}] (got {_short(v)})",
                    )
                    continue
                x = self.vector(v, nu, spec, raw_init, k, f"{ipath}.{k}", f"{what}: initial {k}")
                if x is not BAD:
                    vals[k] = x
                    ninit[k] = x
        if ninit:
            norm["initial"] = ninit
        return vals, norm

    def attitude(self, a, cont, path, what):
        if not isinstance(a, MDict):
            self.P.add(
                cont.vmark("attitude"),
                path,
                f"{what}: attitude must be {{quaternion: [w, x, y, z]}} or "
                f"{{euler: [a, b, c], sequence: ZYX, unit: deg|rad}} (got {_short(a)})",
            )
            return BAD
        keys = set(a)
        if "quaternion" in keys:
            for k in keys - {"quaternion"}:
                self.P.add(
                    a.kmark(k),
                    f"{path}.{k}",
                    f"{what}: attitude takes either quaternion or euler (with sequence and unit); "
                    f"'{k}' is not allowed next to quaternion",
                )
            q = self.vector(
                a["quaternion"], 4, "-", a, "quaternion", f"{path}.quaternion", f"{what}: attitude quaternion"
            )
            if q is BAD:
                return BAD
            n = math.sqrt(sum(x * x for x in q))
            if not n > 1e-12:
                self.P.add(
                    a.vmark("quaternion"),
                    f"{path}.quaternion",
                    f"{what}: attitude quaternion must be non-zero (w, x, y, z)",
                )
                return BAD
            return [x / n for x in q]
        if "euler" in keys:
            for k in keys - {"euler", "sequence", "unit"}:
                self.P.add(
                    a.kmark(k),
                    f"{path}.{k}",
                    f"{what}: unknown attitude key '{k}'{did_you_mean(str(k), ['euler', 'sequence', 'unit'])}; "
                    "allowed with euler: sequence, unit",
                )
            unit = a.get("unit")
            if unit not in ("deg", "rad"):
                msg = (
                    "Euler angles need an explicit unit: add 'unit: deg' or 'unit: rad' (there is no default)"
                    if unit is None
                    else f"attitude unit must be deg or rad (got {_short(unit)}){did_you_mean(str(unit), ['deg', 'rad'])}"
                )
                self.P.add(a.vmark("unit") if unit is not None else a.mark, f"{path}.unit", f"{what}: {msg}")
                return BAD
            seq = a.get("sequence", "ZYX")
            if (
                not isinstance(seq, str)
                or len(seq) != 3
                or any(c not in "XYZxyz" for c in seq)
                or seq[0].upper() == seq[1].upper()
                or seq[1].upper() == seq[2].upper()
            ):
                self.P.add(
                    a.vmark("sequence"),
                    f"{path}.sequence",
                    f"{what}: Euler sequence must be 3 letters of X, Y, Z without repeats in a row, e.g. ZYX or ZXZ (got {_short(seq)})",
                )
                return BAD
            e = a["euler"]
            if isinstance(e, list) and any(isinstance(x, str) and _has_unit(x, a.scope) for x in e):
                self.P.add(
                    a.vmark("euler"),
                    f"{path}.euler",
                    f"{what}: give the Euler angles as plain numbers in 'unit: {unit}' (no unit on each angle)",
                )
                return BAD
            ang = self.vector(e, 3, None, a, "euler", f"{path}.euler", f"{what}: attitude euler")
            if ang is BAD:
                return BAD

            return [float(x) for x in quat_from_euler(ang, seq.upper(), unit)]
        self.P.add(
            a.mark,
            path,
            f"{what}: attitude must hold 'quaternion: [w, x, y, z]' or 'euler: [a, b, c]' with sequence and unit "
            f"(got keys {', '.join(map(str, keys)) or 'none'})",
        )
        return BAD

    def force(self, name, d, path):
        what = f"force '{name}'"
        if not isinstance(d, dict):
            self.P.add(
                getattr(d, "mark", None) or self.mark_hint,
                path,
                f"{what} must be a mapping {{type: <family>, ...}} (got {_tname(d)}: {_short(d)})",
            )
            return None, None
        classes = force_classes()
        t = d.get("type")
        if t is None:
            self.P.add(
                d.mark,
                path,
                f"{what}: missing 'type' (the force family); allowed: {', '.join(sorted(classes))}",
            )
            return None, None
        if not isinstance(t, str) or t not in classes:
            self.P.add(
                d.vmark("type"),
                f"{path}.type",
                f"{what}: unknown force type {_short(t)}{did_you_mean(str(t), classes)}; allowed: {', '.join(sorted(classes))}",
            )
            return None, None
        vals = self.table(item_params("forces", d), d, path, f"{t} '{name}'")
        if vals is None:
            return None, None
        return vals, dict(vals)

    def event(self, name, d, path, doc_forces):
        what = f"event '{name}'"
        vals = self.table(EVENT_TABLE.params, d, path, what)
        if vals is None:
            return None, None
        cond = vals.get("condition")
        if isinstance(cond, str):
            m = EVENT_COND.match(cond)
            if m:
                sig, op, rhs = m.groups()
                x = self.number(
                    rhs,
                    _signal_unit(sig),
                    d,
                    "condition",
                    f"{path}.condition",
                    f"{what}: condition threshold",
                )
                if x is not BAD:
                    vals["condition"] = f"{sig} {op} {x!r}"
        acts = d.get("actions")
        if isinstance(acts, list):
            out = []
            for i, a in enumerate(acts):
                ap = f"{path}.actions.{i}"
                if not isinstance(a, MDict) or len(a) != 1:
                    self.P.add(
                        acts.vmark(i),
                        ap,
                        f"{what}: each action must be a one-key mapping such as {{lock: riser_swing}}; "
                        f"allowed: {', '.join(ACTIONS)} (got {_short(a)})",
                    )
                    continue
                ((k, v),) = a.items()
                if k not in ACTIONS:
                    self.P.add(
                        a.kmark(k),
                        f"{ap}.{k}",
                        f"{what}: unknown action '{k}'{did_you_mean(str(k), ACTIONS)}; allowed: {', '.join(ACTIONS)}",
                    )
                    continue
                if k == "set":
                    if not isinstance(v, MDict):
                        self.P.add(
                            a.vmark(k),
                            f"{ap}.set",
                            f"{what}: 'set' takes a mapping {{forces.<name>.<param>: value}} (got {_short(v)})",
                        )
                        continue
                    newset = {}
                    for sk, sv in v.items():
                        spec = _set_unit(sk, doc_forces)
                        if isinstance(sv, str) and (
                            sv == "time" or re.match(r"^\s*(bodies|joints|forces)\.", sv)
                        ):
                            newset[sk] = sv
                        elif isinstance(sv, bool):
                            newset[sk] = sv
                        else:
                            x = self.number(sv, spec, v, sk, f"{ap}.set.{sk}", f"{what}: set {sk}")
                            if x is not BAD:
                                newset[sk] = x
                    out.append({"set": newset})
                elif k == "stop":
                    out.append({"stop": plain(v)})
                else:
                    if not isinstance(v, str):
                        self.P.add(
                            a.vmark(k),
                            f"{ap}.{k}",
                            f"{what}: '{k}' takes a {'body' if k == 'remove' else 'joint'} name (got {_short(v)})",
                        )
                        continue
                    out.append({k: v})
            vals["actions"] = out
        return vals, dict(vals)

    def environment(self, d):
        if d is None:
            return {}
        vals = self.table(ENVIRONMENT_TABLE.params, d, "environment", "environment")
        if vals is None:
            return {}
        atm = d.get("atmosphere")
        if isinstance(atm, MDict):
            a = self.table(ATMOSPHERE_TABLE.params, atm, "environment.atmosphere", "atmosphere")
            if a is not None:
                vals["atmosphere"] = a
        wind = d.get("wind")
        if isinstance(wind, MDict):
            w = self.table(WIND_TABLE.params, wind, "environment.wind", "wind")
            if w is not None:
                g = wind.get("gust")
                if isinstance(g, MDict):
                    gv = self.table(GUST_TABLE.params, g, "environment.wind.gust", "wind gust")
                    if gv is not None:
                        w["gust"] = gv
                vals["wind"] = w
        return vals


def _has_unit(s: str, scope) -> bool:
    try:
        _, unit = quantity(s, scope)
        return unit is not None
    except (ExprError, UnitError):
        return False


def _columns(spec, n):
    if spec is None:
        return [None] * n
    cols = [c.strip() for c in spec.split(",")] if "," in spec else [spec]
    return [cols[min(i, len(cols) - 1)] for i in range(n)]


def _signal_unit(sig: str):
    if sig == "time":
        return "s"
    m = re.match(r"^(bodies|joints|forces)\.[\w\-]+\.(\w+)", sig)
    if not m:
        return None
    g, what = m.groups()
    if g == "bodies":
        return {
            "altitude": "m",
            "position": "m",
            "velocity": "m/s",
            "speed": "m/s",
            "angular_velocity": "rad/s",
        }.get(what)
    if g == "joints":
        return {"q": "rad or m", "u": "rad/s or m/s"}.get(what)
    return None


def _set_unit(key, doc_forces):
    m = re.match(r"^forces\.([\w\-]+)\.(\w+)$", str(key))
    if not m or not isinstance(doc_forces, dict):
        return None
    f = doc_forces.get(m.group(1))
    params = item_params("forces", f) if isinstance(f, dict) else None
    for p in params or []:
        if p.name == m.group(2) and p.type == "float" and p.unit and p.unit != "-":
            return p.unit
    return None


class _Site:
    """Where a parameter value is in the file, for its type's `read` (kanemb.description.params.ParamType):
    numbers and vectors with units and expressions against the parameter's unit, problems reported
    at the value's file:line:col and key path."""

    def __init__(self, N: Normalizer, p: Param, cont, key, path: str, what: str):
        self.N, self.p, self.cont, self.key, self.path, self.what = N, p, cont, key, path, what
        self.mark = cont.vmark(key)

    def fail(self, msg: str):
        self.N.P.add(self.mark, self.path, msg)
        return BAD

    def number(self, v):
        return self.N.number(v, self.p.unit, self.cont, self.key, self.path, self.what)

    def vector(self, v, n):
        return self.N.vector(v, n, self.p.unit, self.cont, self.key, self.path, self.what)

    def rows(self, v, n):
        """Rows of numbers: n values each (None: as many as row 0)."""
        ncol = len(v[0]) if n is None else n
        rows = []
        for i, r in enumerate(v):
            if n is None and len(r) != ncol:
                self.N.P.add(
                    v.vmark(i),
                    f"{self.path}.{i}",
                    f"{self.what}: row {i} has {len(r)} values, row 0 has {ncol}",
                )
                return BAD
            rows.append(self.N.vector(r, ncol, self.p.unit, v, i, f"{self.path}.{i}", f"{self.what}[{i}]"))
        return BAD if any(r is BAD for r in rows) else rows

    def soft(self, v):
        return self.N.soft(v, self.path)

    plain = staticmethod(plain)
    tname = staticmethod(_tname)
    short = staticmethod(_short)
    has_units = staticmethod(target_units)
