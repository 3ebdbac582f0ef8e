"""Includes: attach a sub-model several times under a REQUIRED name prefix (as MJCF attach).

``include: [{file: canopy.yaml, prefix: main, parameters: {parent: payload, D0: "28 ft"}}]``

* Every body, joint, force and event name inside the included file becomes ``<prefix>_<name>``, and so
  does every reference to it (joint parent/child, force body/joint references, event signals and
  actions), except ``world`` and the names the includer passes in.
* ``parameters`` of an include: a key that is a parameter of the included file overrides it (the
  value is evaluated in the includer's parameters); any other key is a *name passed in*: the included
  file refers to it as a body/joint/force name and it is replaced verbatim by the includer's name.
* ``file`` is relative to the including file and must stay inside the top model's folder tree unless
  ``allow_outside=True``. Include cycles are errors.

Which keys of a force hold names is read from the key name (the force tables do not say it):
``body``, ``body_a``, ``body_b``, ``payload``, ``parent``, ``child``, ``*_body`` hold a body name,
``joint``/``*_joint`` a joint name, ``force``/``*_force`` a force name, and lists under ``bodies``,
``joints``, ``forces``, ``canopies``, ``parachutes`` hold names.

>>> ref_kind("body_a"), ref_kind("payload"), ref_kind("cds"), ref_kind("canopies")
('bodies', 'bodies', None, 'list:any')
"""

from __future__ import annotations

import os
import re

from kanemb.description.errors import did_you_mean
from kanemb.modelfile.expressions import CONSTANTS, FUNCTIONS, ExprError, Scope, split_unit, value_of
from kanemb.modelfile.units import UnitError, convert
from kanemb.modelfile.validate import BAD, Normalizer, _short, _tname, item_params
from kanemb.modelfile.yamlmarks import MDict, MList, Problems, deep_copy

SECTIONS = ("bodies", "joints", "forces", "events")
PREFIX_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_\-]*$")
SIGNAL_RE = re.compile(r"^(\s*)(bodies|joints|forces)\.([\w\-]+)(\..*)$", re.S)
_KIND_OF_GROUP = {"bodies": "bodies", "joints": "joints", "forces": "forces"}


def ref_kind(key: str):
    """What a force parameter named `key` refers to: 'bodies', 'joints', 'forces', 'list:<kind>' or None."""
    if key in ("body", "body_a", "body_b", "payload", "parent", "child") or key.endswith("_body"):
        return "bodies"
    if key == "joint" or key.endswith("_joint"):
        return "joints"
    if key == "force" or key.endswith("_force"):
        return "forces"
    if key in ("bodies", "payloads"):
        return "list:bodies"
    if key == "joints":
        return "list:joints"
    if key == "forces":
        return "list:forces"
    if key in ("canopies", "parachutes"):
        return "list:any"
    return None


def iter_refs(doc: MDict):
    """Yield (container, key, kind, key path) for every name reference slot holding a string in doc."""
    joints = doc.get("joints")
    if isinstance(joints, MDict):
        for jn, j in joints.items():
            if isinstance(j, MDict):
                for k in ("parent", "child"):
                    if isinstance(j.get(k), str):
                        yield j, k, "bodies", f"joints.{jn}.{k}"
    forces = doc.get("forces")
    if isinstance(forces, MDict):
        for fn, f in forces.items():
            if not isinstance(f, MDict):
                continue
            for k, v in f.items():
                kind = ref_kind(k) if k != "type" else None
                if kind is None:
                    continue
                if kind.startswith("list:") and isinstance(v, list):
                    for i, x in enumerate(v):
                        if isinstance(x, str):
                            yield v, i, kind[5:], f"forces.{fn}.{k}.{i}"
                elif not kind.startswith("list:") and isinstance(v, str):
                    yield f, k, kind, f"forces.{fn}.{k}"
    events = doc.get("events")
    if isinstance(events, MDict):
        for en, e in events.items():
            if not isinstance(e, MDict):
                continue
            if isinstance(e.get("condition"), str):
                yield e, "condition", "signal", f"events.{en}.condition"
            acts = e.get("actions")
            if isinstance(acts, list):
                for i, a in enumerate(acts):
                    if not isinstance(a, MDict) or len(a) != 1:
                        continue
                    ((k, v),) = a.items()
                    if k in ("lock", "unlock", "release") and isinstance(v, str):
                        yield a, k, "joints", f"events.{en}.actions.{i}.{k}"
                    elif k == "remove" and isinstance(v, str):
                        yield a, k, "bodies", f"events.{en}.actions.{i}.{k}"
                    elif k == "set" and isinstance(v, MDict):
                        yield a, k, "setmap", f"events.{en}.actions.{i}.{k}"


class Renamer:
    """Prefix the names of an included document and rewrite its references."""

    def __init__(self, prefix: str, passed: dict, defined: dict, label: str, P: Problems):
        self.prefix = prefix
        self.passed = passed
        self.defined = defined
        self.label = label
        self.P = P

    def name(self, n: str) -> str:
        return f"{self.prefix}_{n}"

    def ref(self, n: str, kind: str, mark, path: str) -> str:
        if n == "world":
            return n
        if n in self.passed:
            return self.passed[n]
        known = self.defined.get(kind, set()) if kind != "any" else set().union(*self.defined.values())
        if n not in known:
            allk = sorted(set().union(*self.defined.values()) | set(self.passed))
            self.P.add(
                mark,
                path,
                f"'{n}' is neither defined in {self.label} nor passed in by the include "
                f"(give it in the include's parameters: {{{n}: <name in the including model>}}){did_you_mean(n, allk)}",
            )
        return self.name(n)

    def signal(self, s: str, mark, path: str) -> str:
        m = SIGNAL_RE.match(s)
        if not m:
            return s
        return f"{m.group(1)}{m.group(2)}.{self.ref(m.group(3), _KIND_OF_GROUP[m.group(2)], mark, path)}{m.group(4)}"

    def apply(self, doc: MDict) -> None:
        for cont, key, kind, path in list(iter_refs(doc)):
            mark = cont.vmark(key)
            v = cont[key]
            if kind == "signal":
                cont[key] = self.signal(v, mark, path)
            elif kind == "setmap":
                new = MDict(mark=v.mark, scope=v.scope)
                for sk, sv in v.items():
                    nk = self.signal(sk, v.kmark(sk), path) if isinstance(sk, str) else sk
                    nv = self.signal(sv, v.vmark(sk), path) if isinstance(sv, str) else sv
                    new[nk] = nv
                    new.copy_marks_from(v, sk, nk)
                cont[key] = new
            else:
                cont[key] = self.ref(v, kind, mark, path)
        for sec in SECTIONS:
            items = doc.get(sec)
            if not isinstance(items, MDict):
                continue
            new = MDict(mark=items.mark, scope=items.scope)
            for n, item in items.items():
                nn = self.name(n)
                new[nn] = item
                new.copy_marks_from(items, n, nn)
            doc[sec] = new


def defined_names(doc: MDict) -> dict:
    return {sec: set(doc[sec]) if isinstance(doc.get(sec), MDict) else set() for sec in SECTIONS}


def resolve_path(base_file: str, rel: str, root: str, allow_outside: bool):
    """Absolute path of an include, or (None, message) if it leaves the model's folder tree."""
    p = os.path.realpath(os.path.join(os.path.dirname(os.path.realpath(base_file)), rel))
    if not allow_outside:
        r = os.path.realpath(root)
        if os.path.commonpath([p, r]) != r:
            return None, (
                f"include '{rel}' resolves to {p}, outside the model's folder {r}; includes must stay inside "
                "the top model's folder tree (pass allow_outside=True to allow it)"
            )
    return p, ""


def merge_into(doc: MDict, sub: MDict, P: Problems, label: str) -> None:
    """Add the (renamed) items of sub into doc; a name used twice is an error at the included item."""
    for sec in SECTIONS:
        items = sub.get(sec)
        if not isinstance(items, MDict) or not items:
            continue
        target = doc.get(sec)
        if not isinstance(target, MDict):
            if target is not None:
                continue  # the wrong type is reported by validation
            target = MDict(mark=items.mark, scope=doc.scope)
            doc[sec] = target
        for n, item in items.items():
            if n in target:
                where = target.kmark(n)
                P.add(
                    items.kmark(n),
                    f"{sec}.{n}",
                    f"{ {'bodies': 'body', 'joints': 'joint', 'forces': 'force', 'events': 'event'}[sec] } '{n}' from {label} is already defined at {where.file}:{where.line}; choose another prefix",
                )
                continue
            target[n] = item
            target.copy_marks_from(items, n)


def is_list(x) -> bool:
    return isinstance(x, (list, MList))


# ------------------------------------------------------------------------------------------------
# Typed parameters: text, lists, tables, mappings and booleans besides numbers.

REF_RE = re.compile(r"^\s*\$([A-Za-z_][A-Za-z0-9_]*)\s*$")
_IDENT_RE = re.compile(r"^\s*[A-Za-z_][A-Za-z0-9_]*\s*$")
_SKIP_SECTIONS = ("name", "doc", "parameters", "templates", "include")


class Typed:
    """The value of a non-numeric parameter with where it was written (mark) and its kind."""

    __slots__ = ("value", "mark", "kind")

    def __init__(self, value, mark, kind: str):
        self.value, self.mark, self.kind = value, mark, kind


def param_kind(raw, names) -> str:
    """Kind of a parameter value: 'number', 'text', 'list', 'mapping', 'bool', 'ref' or 'null'.

    A string is a number (an expression, optionally with a unit) unless it is a single word that
    names no parameter of the file and no constant: ``ringsail`` is text, ``D0`` (a parameter) and
    ``2 * D0`` are numbers; ``$name`` refers to another parameter.

    >>> [param_kind(v, {"D0"}) for v in (2, "28 ft", "D0", "ringsail", "$D0", [1, 2], {"a": 1}, True, None)]
    ['number', 'number', 'number', 'text', 'ref', 'list', 'mapping', 'bool', 'null']
    """
    if raw is None:
        return "null"
    if isinstance(raw, bool):
        return "bool"
    if isinstance(raw, (int, float)):
        return "number"
    if isinstance(raw, list):
        return "list"
    if isinstance(raw, dict):
        return "mapping"
    if isinstance(raw, str):
        if REF_RE.match(raw):
            return "ref"
        w = raw.strip()
        if _IDENT_RE.match(raw) and w not in names and w not in CONSTANTS and w not in FUNCTIONS:
            return "text"
        return "number"
    return "number"


_KIND_SHORT = {"text": "text", "list": "a list", "mapping": "a mapping", "bool": "a boolean"}
_KIND_TEXT = {
    "number": "a number or an expression, optionally with a unit",
    "text": "a word such as ringsail (a string)",
    "list": "a list",
    "mapping": "a mapping",
    "bool": "true or false",
}


class TypedScope(Scope):
    """Parameters of one file: numbers and expressions as in Scope, other kinds in ``typed``.

    A typed parameter used inside an arithmetic expression is an error that says how to use it.

    >>> s = TypedScope({"D0": "28 ft"}); s.typed["kind"] = Typed("ringsail", None, "text")
    >>> s.get("kind")
    Traceback (most recent call last):
    ...
    kanemb.modelfile.expressions.ExprError: parameter 'kind' is text ('ringsail'), not a number, so it cannot be used in an expression; use it as a whole value: $kind
    """

    def __init__(self, raw=None, label: str = "parameters"):
        super().__init__(raw, label)
        self.typed: dict[str, Typed] = {}

    def names(self) -> list[str]:
        return super().names() + list(self.typed)

    def get(self, name: str) -> float:
        if name in self.typed and name not in self.raw:
            t = self.typed[name]
            hint = ""
            if t.kind == "text":  # a mistyped name of a number parameter reads as text
                near = did_you_mean(str(t.value).strip(), list(self.raw) + list(CONSTANTS))
                if near:
                    hint = f"; if '{str(t.value).strip()}' was meant as a parameter name{near.replace(' (', ': ', 1)[:-1]}"
            raise ExprError(
                f"parameter '{name}' is {_KIND_SHORT.get(t.kind, t.kind)} ({_short(t.value)}), "
                f"not a number, so it cannot be used in an expression; use it as a whole value: ${name}{hint}"
            )
        return super().get(name)


def split_typed(scope, params: MDict, P: Problems) -> None:
    """Move the non-numeric parameters of scope.raw into scope.typed (after the file's parameters
    and any early overrides were put into scope.raw)."""
    names = set(scope.raw)
    kinds = {k: param_kind(v, names) for k, v in scope.raw.items()}
    # $aliases: a parameter that is another parameter
    for k, kind in list(kinds.items()):
        if kind != "ref":
            continue
        seen = [k]
        target = REF_RE.match(scope.raw[k]).group(1)
        while kinds.get(target) == "ref" and target not in seen:
            seen.append(target)
            target = REF_RE.match(scope.raw[target]).group(1)
        if target in seen or target not in kinds:
            why = (
                f"parameters refer to each other in a cycle: {' -> '.join(seen + [target])}"
                if target in seen
                else f"'${target}' is not a parameter of this file{did_you_mean(target, names)}; "
                f"known: {', '.join(sorted(names)) or '(none)'}"
            )
            P.add(params.vmark(k), f"parameters.{k}", f"parameter '{k}': {why}")
            del scope.raw[k]
            kinds[k] = "bad"
            continue
        if kinds[target] == "bad":  # reported at the target
            del scope.raw[k]
            kinds[k] = "bad"
        elif kinds[target] == "number":
            scope.raw[k] = target  # a bare name is an expression
            kinds[k] = "number"
        else:
            kinds[k] = kinds[target]
            scope.raw[k] = scope.raw[target]
    for k, kind in kinds.items():
        if kind in ("number", "bad"):
            continue
        v = scope.raw.pop(k)
        if kind == "null":
            P.add(
                params.vmark(k),
                f"parameters.{k}",
                f"parameter '{k}' has no value; give a number, an expression, a word, a list or a mapping",
            )
            continue
        scope.typed[k] = Typed(v, params.vmark(k) if k in params else None, kind)


def substitute(doc: MDict, scope, P: Problems) -> None:
    """Replace every whole value ``$name`` in the items of doc by the value of parameter `name`.

    Typed values are copied with their own marks (an include's value keeps the includer's line)
    and the scope they were written in; numeric parameters are substituted as SI numbers.
    """

    def drop(cont, key, optional) -> None:
        # a value already reported: an optional key falls back to its default (no second message)
        if optional is not None and key in optional and not optional[key].required:
            del cont[key]

    def visit(cont, path, optional=None):
        keys = list(cont.keys()) if isinstance(cont, MDict) else range(len(cont))
        for key in keys:
            v = cont[key]
            p = f"{path}.{key}" if path else str(key)
            if isinstance(v, (MDict, MList)):
                visit(v, p)
                continue
            if not isinstance(v, str):
                continue
            m = REF_RE.match(v)
            if m:
                name = m.group(1)
            elif optional is not None and _bare_use(v, optional.get(key), scope):
                name = v.strip()  # a bare name where no word of the file's own is allowed: the parameter
            else:
                continue
            mark = cont.vmark(key)
            if name in getattr(scope, "typed", {}):
                t = scope.typed[name]
                cont[key] = deep_copy(t.value)
                if isinstance(cont, MDict) and t.mark is not None:
                    cont.vmarks[key] = t.mark
                elif isinstance(cont, MList) and t.mark is not None and key < len(cont.marks):
                    cont.marks[key] = t.mark
            elif name in scope.raw or name in scope.values:
                try:
                    cont[key] = scope.get(name)
                except (ExprError, UnitError):
                    drop(cont, key, optional)  # reported at the parameter
            else:
                P.add(
                    mark,
                    p,
                    f"'${name}' is not a parameter of this file{did_you_mean(name, scope.names())}; "
                    f"known: {', '.join(n for n in scope.names() if n not in ('pi', 'e', 'tau', 'inf')) or '(none)'}",
                )
                drop(cont, key, optional)

    for sec, v in doc.items():
        if sec in _SKIP_SECTIONS or not isinstance(v, (MDict, MList)):
            continue
        if sec in SECTIONS and isinstance(v, MDict):
            for n, item in v.items():
                if isinstance(item, MDict):
                    ps = item_params(sec, item) or []
                    visit(item, f"{sec}.{n}", {q.name: q for q in ps})
        else:
            visit(v, sec)


_BARE_TYPES = ("list", "table", "vec3", "vec4", "mat3", "bool", "dict")


def _bare_use(v: str, p, scope) -> bool:
    """Is `v` (a whole value of an item key of table parameter p) the bare name of a typed parameter in
    a key where such a word cannot mean anything else: a list, table, vector, true/false or mapping, or a
    word out of a fixed set (canopy_type: canopy_type)? Names of bodies, points and free text are not."""
    if p is None or not _IDENT_RE.match(v) or v.strip() not in getattr(scope, "typed", {}):
        return False
    return p.type in _BARE_TYPES or (
        p.type == "str" and isinstance(p.check, tuple) and v.strip() not in p.check
    )


def parameter_uses(doc) -> dict:
    """{parameter name: [(Param, key path)]}: every item parameter of doc whose whole value is a
    parameter (``$name``, or a bare name where the table takes a number)."""

    uses: dict = {}
    if not isinstance(doc, dict):
        return uses
    for sec in SECTIONS:
        items = doc.get(sec)
        if not isinstance(items, dict):
            continue
        for n, item in items.items():
            if not isinstance(item, dict):
                continue
            ps = item_params(sec, item) or []
            by_name = {p.name: p for p in ps}
            for k, v in item.items():
                if not isinstance(v, str) or k not in by_name:
                    continue
                m = REF_RE.match(v)
                p = by_name[k]
                if m:
                    uses.setdefault(m.group(1), []).append((p, f"{sec}.{n}.{k}"))
                elif _IDENT_RE.match(v) and (
                    p.type in ("float", "int") + _BARE_TYPES
                    or (p.type == "str" and isinstance(p.check, tuple) and v.strip() not in p.check)
                ):
                    uses.setdefault(v.strip(), []).append((p, f"{sec}.{n}.{k}"))
    return uses


def include_values(ip: MDict, ipath: str, f: str, peek, scope, P: Problems):
    """Split an include's ``parameters`` into values of the included file's parameters (checked
    against their type) and names passed in.

    Returns (values, names): values maps a parameter to an SI float (numbers) or a Typed (any other
    kind); names maps a name of the included file to a name of the including model. Every problem
    is reported at the include's line in the including file.
    """

    sub_params = peek.get("parameters") if isinstance(peek, dict) else None
    if not isinstance(sub_params, dict):
        sub_params = {}
    sub_names = set(sub_params)
    uses = parameter_uses(peek)
    values, names = {}, {}
    for k, v in ip.items():
        kpath = f"{ipath}.parameters.{k}"
        mark = ip.vmark(k)
        if k not in sub_params:
            if isinstance(v, str) and re.match(r"^[A-Za-z_][A-Za-z0-9_\-]*$", v):
                names[k] = v
            else:
                P.add(
                    mark,
                    kpath,
                    f"'{k}' is not a parameter of {f}{did_you_mean(str(k), sub_params)}; a value passed to it must be one of its "
                    f"parameters ({', '.join(sub_params) or 'none'}) or a name (a body, joint or force of this model) (got {_short(v)})",
                )
            continue
        default = sub_params[k]
        kind = param_kind(default, sub_names)
        seen = {k}
        while kind == "ref":
            t = REF_RE.match(default).group(1)
            if t in seen or t not in sub_params:
                break
            seen.add(t)
            default = sub_params[t]
            kind = param_kind(default, sub_names)
        dmark = sub_params.vmark(k) if isinstance(sub_params, MDict) else None
        where = f" ({dmark.file}:{dmark.line})" if dmark else ""
        # the value as passed, with an includer's $parameter resolved
        vmark = mark
        val = v
        if isinstance(v, str) and REF_RE.match(v):
            rn = REF_RE.match(v).group(1)
            if rn in getattr(scope, "typed", {}):
                val, vmark = scope.typed[rn].value, scope.typed[rn].mark or mark
            elif rn in scope.raw or rn in scope.values:
                val = rn
            else:
                P.add(
                    mark,
                    kpath,
                    f"'${rn}' is not a parameter of this file{did_you_mean(rn, scope.names())}",
                )
                continue
        vkind = param_kind(val, set(scope.raw) | set(scope.values))
        if vkind == "text" and kind == "number":
            vkind = "number"  # an unknown word where a number is wanted: the expression error says it
        what = f"include of {f}: parameter '{k}'"
        if vkind != kind and not (kind == "text" and vkind == "number" and isinstance(val, str)):
            P.add(
                mark,
                kpath,
                f"{what} takes {_KIND_TEXT.get(kind, kind)} (its default{where} is {_short(default)}); "
                f"got {_tname(val)}: {_short(val)}",
            )
            continue
        box = MDict(mark=ip.mark, scope=ip.scope)
        box.put(k, val, kmark=ip.kmark(k), vmark=vmark, scope=ip.scope_of(k))
        before = len(P)
        N = Normalizer(P)
        for p, upath in uses.get(k, []):
            if N.param(p, val, box, k, kpath, f"{what} (used as {upath})") is BAD:
                break
        if len(P) > before:
            continue
        if kind == "number":
            try:
                x = value_of(val, ip.scope_of(k), what=what)
                if isinstance(default, str) and isinstance(val, str):
                    _, du = split_unit(default)
                    _, vu = split_unit(val)
                    if du is not None and vu is not None:
                        convert(1.0, vu, du)  # same dimension as the default
            except (ExprError, UnitError) as e:
                P.add(mark, kpath, f"{what}: {e}")
                continue
            values[k] = x
        else:
            values[k] = Typed(val, vmark, kind)
    return values, names


def pass_values(scope, passed: dict) -> None:
    """Put an include's checked values into the included file's scope (after split_typed)."""
    for k, v in passed.items():
        if isinstance(v, Typed):
            scope.raw.pop(k, None)
            scope.values.pop(k, None)
            scope.typed[k] = v
        else:
            scope.typed.pop(k, None)
            scope.set_value(k, v)
