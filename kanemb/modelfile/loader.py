"""YAML model files -> a validated kanemb System.

>>> import os, tempfile
>>> d = tempfile.mkdtemp(); p = os.path.join(d, "m.yaml")
>>> _ = open(p, "w").write("bodies:\\n  box: {mass: '2 lb', inertia: [1, 1, 1]}\\n"
...                        "joints:\\n  free: {type: free, parent: world, child: box}\\n")
>>> round(load_system(p).bodies["box"].mass, 6)
0.907185
>>> _ = open(p, "w").write("bodies:\\n  box: {mas: 2, inertia: [1, 1, 1]}\\n")
>>> [m.split(": ", 1)[1] for m in check_file(p)][0]
"bodies.box.mas: body 'box': unknown parameter 'mas' (did you mean 'mass'?); allowed: mass, inertia, cm, points, visual, doc"
"""

from __future__ import annotations

import hashlib
import os
import re

import yaml

from kanemb.description.body import Body
from kanemb.description.errors import ModelError, did_you_mean
from kanemb.description.events import Event
from kanemb.description.joint import Joint
from kanemb.description.packing import pack_system, parse_signal
from kanemb.description.recording import check_settings
from kanemb.description.system import System
from kanemb.forces.python_force import defer_function
from kanemb.modelfile import includes
from kanemb.modelfile import overrides as ovmod
from kanemb.modelfile.expressions import DependencyError, ExprError, Scope
from kanemb.modelfile.templates import apply_templates
from kanemb.modelfile.units import UnitError
from kanemb.modelfile.validate import (
    INCLUDED_KEYS,
    SIMPLE_TABLES,
    TOP_KEYS,
    Normalizer,
    _short,
    force_classes,
)
from kanemb.modelfile.yamlmarks import (
    Mark,
    MDict,
    MList,
    Problems,
    load_file_shared,
    plain,
    set_scope,
    unshare,
)

MAX_INCLUDE_DEPTH = 20


class _Ctx:
    def __init__(self, root: str, allow_outside: bool, P: Problems):
        self.root = root
        self.allow_outside = allow_outside
        self.P = P
        self.files: list[tuple[str, bytes]] = []


def _load_doc(
    path: str,
    display: str,
    ctx: _Ctx,
    stack: list[str],
    passed_values: dict,
    top: bool,
    early_ovs=None,
    top_scope_box=None,
):
    """Load one file (recursively its includes) into a merged MDict in its own namespace."""
    P = ctx.P
    data, raw = load_file_shared(path, display)  # shared between loads: unshared (copied) below
    ctx.files.append((display, raw))
    if data is None:
        data = MDict(mark=Mark(display, 1, 1))
    if not isinstance(data, MDict):
        P.add(
            Mark(display, 1, 1),
            "(model)",
            f"a model file must be a mapping of sections ({', '.join(TOP_KEYS)}); "
            f"got {'a list' if isinstance(data, list) else type(data).__name__}",
        )
        return MDict(mark=Mark(display, 1, 1))
    try:
        data = unshare(data)
    except ModelError as e:
        P.add(Mark(display, 1, 1), "(model)", e.message)
        return MDict(mark=Mark(display, 1, 1))
    allowed = TOP_KEYS if top else INCLUDED_KEYS
    for k in list(data):
        if k not in allowed:
            extra = (
                ""
                if top or k not in TOP_KEYS
                else " (an included file may not set it; the including model does)"
            )
            P.add(
                data.kmark(k),
                str(k),
                f"unknown section '{k}'{did_you_mean(str(k), allowed)}{extra}; allowed: {', '.join(allowed)}",
            )
            del data[k]
    params = data.get("parameters")
    if params is None:
        params = MDict(mark=data.mark)
    if not isinstance(params, MDict):
        P.add(
            data.vmark("parameters"),
            "parameters",
            f"parameters must be a mapping name -> number or expression (got {_short(params)})",
        )
        params = MDict(mark=data.mark)
    scope = includes.TypedScope({}, label=display)
    set_scope(data, scope)
    if top_scope_box is not None:
        top_scope_box.append(scope)
    if early_ovs:
        ovmod.apply(data, early_ovs, P, "early", scope)
        params = data.get("parameters") if isinstance(data.get("parameters"), MDict) else params
        set_scope(data, scope)
    for k, v in params.items():
        if not isinstance(k, str) or not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", k):
            P.add(
                params.kmark(k),
                f"parameters.{k}",
                f"parameter name '{k}' must be a name of letters, digits and _",
            )
            continue
        scope.raw[k] = v
    includes.split_typed(scope, params, P)
    includes.pass_values(scope, passed_values)
    for k in list(scope.raw):
        if k in passed_values:
            continue
        try:
            scope.get(k)
        except DependencyError:
            pass  # the parameter it depends on is reported
        except (ExprError, UnitError) as e:
            P.add(params.vmark(k), f"parameters.{k}", f"parameter '{k}': {e}")
    if "name" in data and not isinstance(data["name"], str):
        P.add(data.vmark("name"), "name", f"name must be a string (got {_short(data['name'])})")
        data["name"] = str(plain(data["name"]))
    apply_templates(data, P)
    includes.substitute(data, scope, P)
    inc = data.pop("include", None)
    if inc is None:
        return data
    if not isinstance(inc, MList):
        P.add(
            data.mark,
            "include",
            f"include must be a list of {{file, prefix, parameters}} (got {_short(inc)})",
        )
        return data
    for i, item in enumerate(inc):
        ipath = f"include.{i}"
        if not isinstance(item, MDict):
            P.add(
                inc.vmark(i),
                ipath,
                f"an include must be a mapping {{file: <path>, prefix: <name>, parameters: {{...}}}} (got {_short(item)})",
            )
            continue
        for k in item:
            if k not in ("file", "prefix", "parameters"):
                P.add(
                    item.kmark(k),
                    f"{ipath}.{k}",
                    f"unknown include key '{k}'{did_you_mean(str(k), ['file', 'prefix', 'parameters'])}; "
                    "allowed: file, prefix, parameters",
                )
        f = item.get("file")
        if not isinstance(f, str) or not f:
            P.add(
                item.vmark("file") if "file" in item else item.mark,
                f"{ipath}.file",
                "include: missing or bad 'file' (a path relative to this file)",
            )
            continue
        prefix = item.get("prefix")
        if prefix is None:
            P.add(
                item.mark,
                f"{ipath}.prefix",
                f"include of '{f}': missing required 'prefix' (every name inside gets '<prefix>_'; "
                "it lets one file be included several times)",
            )
            continue
        if not isinstance(prefix, str) or not includes.PREFIX_RE.match(prefix):
            P.add(
                item.vmark("prefix"),
                f"{ipath}.prefix",
                f"include of '{f}': prefix must be a name of letters, digits, _ and - "
                f"starting with a letter (got {_short(prefix)})",
            )
            continue
        sub_path, why = includes.resolve_path(path, f, ctx.root, ctx.allow_outside)
        if sub_path is None:
            P.add(item.vmark("file"), f"{ipath}.file", why)
            continue
        if sub_path in stack:
            chain = [os.path.basename(s) for s in stack[stack.index(sub_path) :]] + [
                os.path.basename(sub_path)
            ]
            P.add(item.vmark("file"), f"{ipath}.file", f"include cycle: {' -> '.join(chain)}")
            continue
        if len(stack) >= MAX_INCLUDE_DEPTH:
            P.add(item.vmark("file"), f"{ipath}.file", f"includes nested deeper than {MAX_INCLUDE_DEPTH}")
            continue
        if not os.path.isfile(sub_path):
            P.add(item.vmark("file"), f"{ipath}.file", f"include file '{f}' not found ({sub_path})")
            continue
        sub_display = os.path.normpath(os.path.join(os.path.dirname(display), f))
        # peek at the sub-file's parameters to split value parameters from names passed in
        try:
            peek, _ = load_file_shared(sub_path, sub_display)  # read only
        except ModelError as e:
            for m in e.errors or [e.message]:
                P.messages.append(m)
            continue
        sub_params = (
            peek.get("parameters")
            if isinstance(peek, dict) and isinstance(peek.get("parameters"), dict)
            else {}
        )
        ip = item.get("parameters")
        if ip is None:
            ip = MDict(mark=item.mark, scope=scope)
        if not isinstance(ip, MDict):
            P.add(
                item.vmark("parameters"),
                f"{ipath}.parameters",
                f"include parameters must be a mapping (got {_short(ip)})",
            )
            continue
        values, names = includes.include_values(ip, ipath, f, peek, scope, P)
        sub = _load_doc(sub_path, sub_display, ctx, stack + [sub_path], values, False)
        label = f"{f} (prefix '{prefix}')"
        defined = includes.defined_names(sub)
        for sec, ns in defined.items():
            for n in ns & set(names):
                P.add(
                    sub[sec].kmark(n),
                    f"{sec}.{n}",
                    f"'{n}' is passed in by the include at {display}:{ip.kmark(n).line}; "
                    "it cannot also be defined in the included file",
                )
        used = {v for c, k, kind, _ in includes.iter_refs(sub) for v in _ref_names(c[k], kind)}
        for n in names:
            if n not in used:
                P.add(
                    ip.kmark(n),
                    f"{ipath}.parameters.{n}",
                    f"'{n}' is neither a parameter of {f}{did_you_mean(n, list(sub_params) + sorted(used))} nor a name it refers to; "
                    f"its parameters: {', '.join(sub_params) or '(none)'}",
                )
        includes.Renamer(prefix, names, defined, f, P).apply(sub)
        includes.merge_into(data, sub, P, label)
    return data


def _ref_names(v, kind):
    if kind == "signal":
        m = includes.SIGNAL_RE.match(v)
        return [m.group(3)] if m else []
    if kind == "setmap":
        out = []
        for k, x in v.items():
            for s in (k, x):
                if isinstance(s, str):
                    m = includes.SIGNAL_RE.match(s)
                    if m:
                        out.append(m.group(3))
        return out
    return [v]


# ------------------------------------------------------------------------------------------------
# Layer 2: build the System, compile it, map ModelErrors back to the YAML.

_SEC_OF_KIND = {"body": "bodies", "joint": "joints", "event": "events", "force": "forces"}
_ALIASES = {"signal": "condition", "orientation": "attitude", "angular_velocity_axes": "angular_velocity"}


class _Info:
    def __init__(self, sec, name, items: MDict):
        self.sec, self.name = sec, name
        self.items = items
        self.item = items[name]

    def where(self, msg: str):
        """(mark, path) of the key the message talks about, else of the item."""
        item = self.item
        path = f"{self.sec}.{self.name}"
        if isinstance(item, MDict):
            body = msg.split(": ", 1)[1] if ": " in msg else msg
            keys = sorted(item.keys(), key=lambda k: -len(str(k)))
            cands = [(k, item, path) for k in keys]
            ini = item.get("initial")
            if isinstance(ini, MDict):
                cands = [(k, ini, path + ".initial") for k in sorted(ini, key=lambda k: -len(str(k)))] + cands
            for word in [body] + [body.replace(a, b) for a, b in _ALIASES.items() if a in body]:
                for k, cont, p in cands:
                    if isinstance(k, str) and re.search(rf"(?<![\w.]){re.escape(k)}(?![\w])", word):
                        return cont.vmark(k), f"{p}.{k}"
        return self.items.kmark(self.name), path


def _infos(doc: MDict) -> dict:
    out = {}
    for sec in ("bodies", "joints", "forces", "events"):
        items = doc.get(sec)
        if isinstance(items, MDict):
            for n in items:
                out[(sec, n)] = _Info(sec, n, items)
    return out


def _locate(msg: str, doc: MDict, infos: dict):
    m = re.match(r"^\s*(\w+) '([^']+)'", msg)
    if m:
        kind, name = m.groups()
        sec = _SEC_OF_KIND.get(kind, "forces")
        if (sec, name) in infos:
            return infos[(sec, name)].where(msg)
    m = re.search(r"the joint tree has a loop: ([\w\-]+)", msg)
    if m and isinstance(doc.get("joints"), MDict):
        for jn, j in doc["joints"].items():
            if isinstance(j, MDict) and j.get("child") == m.group(1):
                return infos[("joints", jn)].where("child")
    for name in re.findall(r"'([^']+)'", msg):
        for sec in ("bodies", "joints", "forces", "events"):
            if (sec, name) in infos:
                return infos[(sec, name)].where(msg)
    for sec in ("environment", "solver", "output"):
        if msg.startswith(sec) or (sec == "environment" and re.match(r"^(atmosphere|wind|gravity)", msg)):
            return (doc.vmark(sec) if sec in doc else doc.mark), sec
    return doc.mark, "(model)"


def _add_model_error(P: Problems, e: ModelError, doc, infos):
    msgs = e.errors if e.errors else [e.message]
    for msg in msgs:
        if isinstance(msg, str) and re.match(r"^.+:\d+:\d+: ", msg):
            P.messages.append(msg)
            continue
        mark, path = _locate(str(msg), doc, infos)
        P.add(mark, path, str(msg))


def _build(doc: MDict, P: Problems, name_default: str, allow_python: bool = False, tabulate: bool = False):
    """Normalize (layer 1), then build the System (layer 2) and pack it (`pack_system`, with the
    standard atmosphere tabulated if `tabulate`). Returns (system, normalized dict, number of
    layer-1 problems, the PackedSystem or None)."""

    N = Normalizer(P)
    norm: dict = {"name": doc.get("name", name_default) if isinstance(doc.get("name"), str) else name_default}
    kw: dict = {"bodies": {}, "joints": {}, "forces": {}, "events": {}}
    for sec in ("bodies", "joints", "forces", "events"):
        items = N.section(doc, sec, True)
        norm[sec] = {}
        for n, item in items.items():
            path = f"{sec}.{n}"
            before = len(P)
            N.mark_hint = items.vmark(n)
            if sec == "bodies":
                vals, nv = N.body(n, item, path)
            elif sec == "joints":
                vals, nv = N.joint(n, item, path)
            elif sec == "forces":
                vals, nv = N.force(n, item, path)
            else:
                vals, nv = N.event(n, item, path, doc.get("forces"))
            if vals is not None and len(P) == before:
                kw[sec][n] = vals
                norm[sec][n] = nv
    env = N.environment(doc.get("environment"))
    if env:
        norm["environment"] = env
    for sec in ("solver", "output"):
        if doc.get(sec) is not None:
            v = N.table(SIMPLE_TABLES[sec].params, doc[sec], sec, sec)
            if v:
                norm[sec] = v
                kw[sec] = v
    infos = _infos(doc)
    layer1 = len(P)
    system = System(norm["name"])
    classes = force_classes()

    def attempt(fn, *a, **k):
        try:
            return fn(*a, **k)
        except ModelError as e:
            _add_model_error(P, e, doc, infos)
        except (TypeError, ValueError, KeyError, IndexError, AttributeError, OverflowError) as e:
            _add_model_error(
                P,
                ModelError(f"{a[0] if a and isinstance(a[0], str) else 'model'}: invalid value ({e})"),
                doc,
                infos,
            )
        return None

    def add(adder, cls, name, kwargs):
        obj = attempt(cls, name, **kwargs)
        if obj is not None:
            attempt(adder, obj)

    for n, v in kw["bodies"].items():
        if n == "world":
            continue
        add(system.add_body, Body, n, v)
    for n, v in kw["joints"].items():
        add(system.add_joint, Joint, n, v)
    for n, v in kw["forces"].items():
        v = dict(v)
        cls = classes[v.pop("type")]
        if cls.family == "python_force" and isinstance(v.get("function"), str) and not allow_python:
            try:  # never imported here: importing a module runs its code
                v["function"] = defer_function(v["function"], f"python_force '{n}'")
            except ModelError as e:
                f_item = doc["forces"][n]
                P.add(f_item.vmark("function"), f"forces.{n}.function", e.message)
                continue
        add(system.add_force, cls, n, v)
    for n, v in kw["events"].items():
        add(system.add_event, Event, n, v)
    if env:
        attempt(system.set_environment, **env)
    if "solver" in kw:
        attempt(system.set_solver, **kw["solver"])
    if "output" in kw:
        attempt(system.set_output, **kw["output"])
    _check_event_actions(doc, norm, P, infos)
    if len(P) == 0 and not system.bodies:
        P.add(
            doc.vmark("bodies") if "bodies" in doc else doc.mark,
            "bodies",
            "the model has no bodies: give at least one under 'bodies' (and a joint connecting it to 'world')",
        )
    model = None
    if len(P) == 0:
        try:
            model = pack_system(system, tabulate=tabulate)  # every error a compile finds, without kernels
        except ModelError as e:
            _add_model_error(P, e, doc, infos)
        else:
            _check_event_sets(doc, system, model, P)
            try:
                check_settings(model)
            except ModelError as e:
                P.add(doc.vmark("output") if "output" in doc else doc.mark, "output", e.message)
    return system, norm, layer1, model


def _check_event_sets(doc, system, model, P):
    """`set` actions: the parameter exists in the force's table, the value is valid for it, and a value
    signal names bodies, joints and channels that exist (compile does not look at actions)."""
    events = doc.get("events")
    if not isinstance(events, MDict):
        return
    forces = {f.name: f for f in system.forces}
    for en, raw in events.items():
        acts = raw.get("actions") if isinstance(raw, MDict) else None
        if not isinstance(acts, MList):
            continue
        for i, a in enumerate(acts):
            if not isinstance(a, MDict) or set(a) != {"set"} or not isinstance(a["set"], MDict):
                continue
            v = a["set"]
            for sk, sv in v.items():
                m = re.match(r"^forces\.([\w\-]+)\.(\w+)$", str(sk))
                if not m or m.group(1) not in forces:
                    continue  # reported by _check_event_actions
                path = f"events.{en}.actions.{i}.set.{sk}"
                f = forces[m.group(1)]
                pname = m.group(2)
                if pname not in f.TABLE.names():
                    P.add(
                        v.kmark(sk),
                        path,
                        f"event '{en}': set: force '{f.name}' ({f.family}) has no parameter '{pname}'"
                        f"{did_you_mean(pname, f.TABLE.names())}; its parameters: {', '.join(f.TABLE.names())}",
                    )
                    continue
                value = sv
                if isinstance(sv, str) and (sv == "time" or re.match(r"^\s*(bodies|joints|forces)\.", sv)):
                    try:
                        parse_signal(
                            sv.strip(), model.body_link, model.joint_info, model.force_index, model.nq
                        )
                    except ModelError as e:
                        P.add(v.vmark(sk), path, f"event '{en}': set {sk}: {e.message}")
                        continue
                    value = 1.0  # a number at run time
                elif isinstance(sv, str):
                    continue  # a name or an expression: the normalizer checked it
                try:
                    f.TABLE.resolve(dict(f.params, **{pname: value}), item=f.name)
                except ModelError as e:
                    P.add(v.vmark(sk), path, f"event '{en}': set {sk}: {e.message}")


def _check_event_actions(doc, norm, P, infos):
    """Targets of lock/unlock/release/remove/set must exist (compile does not look at actions)."""
    events = doc.get("events")
    if not isinstance(events, MDict):
        return
    bodies, joints, forces = (
        set(doc[s]) if isinstance(doc.get(s), MDict) else set() for s in ("bodies", "joints", "forces")
    )
    for en, raw in events.items():
        acts = raw.get("actions") if isinstance(raw, MDict) else None
        if not isinstance(acts, MList):
            continue
        for i, a in enumerate(acts):
            if not isinstance(a, MDict) or len(a) != 1:
                continue
            ((k, v),) = a.items()
            path = f"events.{en}.actions.{i}.{k}"
            if k in ("lock", "unlock", "release") and isinstance(v, str) and v not in joints:
                P.add(
                    a.vmark(k),
                    path,
                    f"event '{en}': {k}: unknown joint '{v}'{did_you_mean(v, joints)}; known: {', '.join(joints)}",
                )
            elif k == "remove" and isinstance(v, str) and v not in bodies:
                P.add(
                    a.vmark(k),
                    path,
                    f"event '{en}': remove: unknown body '{v}'{did_you_mean(v, bodies)}; known: {', '.join(bodies)}",
                )
            elif k == "set" and isinstance(v, MDict):
                for sk in v:
                    m = re.match(r"^forces\.([\w\-]+)\.(\w+)$", str(sk))
                    if not m:
                        P.add(
                            v.kmark(sk),
                            f"{path}.{sk}",
                            f"event '{en}': set: key must be forces.<force>.<parameter> (got '{sk}')",
                        )
                    elif m.group(1) not in forces:
                        P.add(
                            v.kmark(sk),
                            f"{path}.{sk}",
                            f"event '{en}': set: unknown force '{m.group(1)}'"
                            f"{did_you_mean(m.group(1), forces)}; known: {', '.join(forces)}",
                        )


def _resolve(path, overrides, allow_outside, allow_python=False, resolved_text=True, tabulate=False):
    """(System, PackedSystem) of a model file; raises ModelError listing every problem."""
    P = Problems()
    path = os.fspath(path)
    root = os.path.dirname(os.path.realpath(path))
    ctx = _Ctx(root, allow_outside, P)
    try:
        ovs = ovmod.parse_overrides(overrides)
    except ovmod.OverrideError as e:
        msg = (
            str(e)
            if re.match(r"^.+:\d+:\d+: ", str(e))
            else Problems.format(Mark("--set", 1, 1), "(override)", str(e))
        )
        raise ModelError(msg, errors=[msg]) from None
    box: list = []
    doc = _load_doc(
        os.path.realpath(path),
        path,
        ctx,
        [os.path.realpath(path)],
        {},
        True,
        early_ovs=ovs,
        top_scope_box=box,
    )
    top_scope = box[0] if box else Scope({})
    ovmod.apply(doc, ovs, P, "late", top_scope)
    base = os.path.splitext(os.path.basename(path))[0]
    system, norm, _, packed = _build(doc, P, base, allow_python, tabulate)
    P.raise_if_any()
    params = {}
    for k in top_scope.raw:
        try:
            params[k] = top_scope.get(k)
        except (ExprError, UnitError):
            pass
    text = _dump(norm, params) if resolved_text else ""
    h = hashlib.sha256()
    for _name, raw in ctx.files:
        h.update(hashlib.sha256(raw).digest())
    if ovs:
        h.update(repr([(k, plain(v)) for k, v, _, _ in ovs]).encode())
    system.source_text = text
    system.source_hash = h.hexdigest()
    return system, packed


def _dump(norm: dict, params: dict) -> str:
    out = {"name": norm["name"]}
    if params:
        out["parameters"] = params
    for k in ("bodies", "joints", "forces", "environment", "events", "solver", "output"):
        if norm.get(k):
            out[k] = norm[k]
    header = "# Fully resolved model (templates, includes and overrides applied; SI units).\n"
    return header + yaml.safe_dump(plain(out), sort_keys=False, default_flow_style=None, width=120)


def load_system(
    path,
    overrides: dict | list[str] | None = None,
    allow_outside: bool = False,
    allow_python: bool = False,
    resolved_text: bool = True,
):
    """Load a YAML model file into a validated kanemb.System.

    overrides: {key.path: value} or ['key.path=value', ...] (values parsed as YAML).
    allow_outside: allow includes outside the top model's folder tree.
    allow_python: import the 'module:function' names of python_force items (importing runs code);
    without it they stay unimported and a run of the model fails before its first step.
    resolved_text: write the fully resolved model as YAML into ``system.source_text`` (what a
    results file stores as ``model_text``); False leaves it empty and saves that serialisation
    (about 60 % of loading and compiling the PRPS drop), for callers that never write a results
    file, such as the runs of a study. ``source_hash`` is set either way.
    Raises ModelError whose .errors lists every problem as '<file>:<line>:<col>: <key.path>: <message>'.
    """
    return _resolve(path, overrides, allow_outside, allow_python, resolved_text)[0]


def load_packed(
    path,
    overrides: dict | list[str] | None = None,
    allow_outside: bool = False,
    allow_python: bool = False,
    resolved_text: bool = True,
):
    """`load_system` that also returns its packing: the loader checks a model by packing it
    (`kanemb.description.packing.pack_system`), here with the standard atmosphere tabulated, so the
    result is the packing a compile of the system makes; ``kanemb.model.compile.model_of`` makes the
    Model of it without packing again (what a study's runs do). Returns a PackedSystem; its
    ``system`` is what `load_system` returns. Raises ModelError as `load_system` does.

    >>> import os, tempfile
    >>> p = os.path.join(tempfile.mkdtemp(), "m.yaml")
    >>> _ = open(p, "w").write("bodies:\\n  box: {mass: 2 kg, inertia: [1, 1, 1]}\\n"
    ...                        "joints:\\n  free: {type: free, parent: world, child: box}\\n")
    >>> packed = load_packed(p)
    >>> packed.nu, float(packed.arrays.link_mass[0]), packed.system.bodies["box"].mass
    (6, 2.0, 2.0)
    """
    return _resolve(path, overrides, allow_outside, allow_python, resolved_text, tabulate=True)[1]


def check_file(path, overrides=None, allow_outside: bool = False) -> list[str]:
    """Validate a model file without running it; returns the error messages ([] if valid).

    Never imports the Python functions a model names (checking a file runs no code from it)."""
    try:
        _resolve(path, overrides, allow_outside, allow_python=False)
    except ModelError as e:
        return list(e.errors) if e.errors else [e.message]
    return []
