"""`--set key.path=value` overrides applied to the merged document before validation.

The value is parsed as YAML (``1200``, ``[0, 0, 3000]``, ``"83 ft"``, ``{model: constant}``); it is
evaluated in the top file's parameters. Paths under ``parameters`` change a parameter before any
expression is evaluated, so everything that depends on it follows. Unknown paths are errors with a
did-you-mean suggestion.

>>> parse_overrides(["bodies.payload.mass=1200", "solver.t_end = 30"])[0][:2]
(['bodies', 'payload', 'mass'], 1200)
"""

from __future__ import annotations

import re

import yaml

from kanemb.description.errors import ModelError, did_you_mean
from kanemb.modelfile.validate import SIMPLE_TABLES, TOP_KEYS, item_params
from kanemb.modelfile.yamlmarks import MAX_DEPTH, Mark, MDict, MList, Problems, check_tree, unshare

#: Longest --set value [characters].
MAX_VALUE_LENGTH = 100_000

EARLY = ("name", "parameters")
ITEM_SECTIONS = ("bodies", "joints", "forces", "events")
SETTING_SECTIONS = ("environment", "solver", "output")


class OverrideError(ValueError):
    pass


def _mark(i: int) -> Mark:
    return Mark("--set", i + 1, 1)


def _to_marked(v, mark, scope):
    """Plain YAML value -> MDict/MList tree with the override's mark."""
    if isinstance(v, dict):
        d = MDict(mark=mark, scope=scope)
        for k, x in v.items():
            d.put(str(k), _to_marked(x, mark, scope), mark, mark)
        return d
    if isinstance(v, list):
        lst = MList([_to_marked(x, mark, scope) for x in v], mark=mark, scope=scope)
        lst.marks = [mark] * len(v)
        return lst
    return v


def parse_overrides(overrides) -> list:
    """dict {path: value} or list of 'path=value' strings -> [(keys, value, mark, text)]."""
    out = []
    if overrides is None:
        return out
    if isinstance(overrides, dict):
        items = [(str(k), v, False) for k, v in overrides.items()]
    elif isinstance(overrides, (list, tuple)):
        items = []
        for s in overrides:
            if not isinstance(s, str) or "=" not in s:
                raise OverrideError(f"an override must be 'key.path=value' (got {s!r})")
            k, v = s.split("=", 1)
            items.append((k.strip(), v.strip(), True))
    else:
        raise OverrideError(
            f"overrides must be a mapping or a list of 'key.path=value' strings (got {type(overrides).__name__})"
        )
    for i, (k, v, parse) in enumerate(items):
        if parse:
            if len(v) > MAX_VALUE_LENGTH:
                raise OverrideError(
                    Problems.format(_mark(i), k, f"the value is longer than {MAX_VALUE_LENGTH} characters")
                )
            try:
                v = yaml.safe_load(v) if v != "" else None
            except yaml.YAMLError as e:
                raise OverrideError(
                    Problems.format(_mark(i), k, f"the value is not valid YAML ({str(e).splitlines()[0]})")
                ) from None
            except RecursionError:
                raise OverrideError(
                    Problems.format(_mark(i), k, f"the value is nested deeper than {MAX_DEPTH} levels")
                ) from None
        try:
            check_tree(v, _mark(i), what="the value")
        except ModelError as e:
            raise OverrideError(e.message.replace(": yaml: ", f": {k}: ", 1)) from None
        keys = [p for p in re.split(r"\.", k)]
        if not k or any(p == "" for p in keys):
            raise OverrideError(
                Problems.format(
                    _mark(i), k, "the key path must be dot-separated names, e.g. bodies.payload.mass"
                )
            )
        out.append((keys, v, _mark(i), f"{k}"))
    return out


def _descend(cont, key, mark, path, P: Problems, allowed=None, what=""):
    if isinstance(cont, MList):
        try:
            i = int(key)
        except ValueError:
            P.add(mark, path, f"'{key}' is not a list index (the list has {len(cont)} elements)")
            return None
        if not 0 <= i < len(cont):
            P.add(mark, path, f"index {i} out of range (the list has {len(cont)} elements)")
            return None
        return i
    if isinstance(cont, MDict):
        if key in cont:
            return key
        if allowed is not None:
            if key in allowed:
                return key
            P.add(
                mark,
                path,
                f"unknown {what or 'key'} '{key}'{did_you_mean(key, allowed)}; allowed: {', '.join(allowed) or '(none)'}",
            )
            return None
        known = list(cont)
        P.add(
            mark,
            path,
            f"unknown key '{key}'{did_you_mean(key, known)}; known: {', '.join(map(str, known)) or '(none)'}",
        )
        return None
    P.add(mark, path, f"cannot set inside a {type(cont).__name__} value")
    return None


def apply(doc: MDict, ovs: list, P: Problems, which: str, scope) -> None:
    """Apply the overrides of one kind ('early': name/parameters, 'late': the rest) to doc in place."""

    for keys, value, mark, text in ovs:
        early = keys[0] in EARLY
        if (which == "early") != early:
            continue
        top = keys[0]
        if top not in TOP_KEYS or top in ("templates", "include"):
            allowed = [k for k in TOP_KEYS if k not in ("templates", "include")]
            P.add(
                mark,
                text,
                f"unknown section '{top}'{did_you_mean(top, allowed)}; allowed: {', '.join(allowed)}",
            )
            continue
        val = _to_marked(value, mark, scope)
        if len(keys) == 1:
            if top != "name":
                P.add(mark, text, f"give a key inside '{top}', e.g. {top}.<name>.<parameter>=value")
                continue
            doc.put("name", val, mark, mark, scope)
            continue
        cont = doc.get(top)
        if cont is None:
            cont = MDict(mark=mark, scope=scope)
            if top in ITEM_SECTIONS or top == "parameters":
                P.add(mark, text, f"the model has no {top}")
                continue
            doc.put(top, cont, mark, mark)
        ok = True
        for depth, k in enumerate(keys[1:-1], start=1):
            path = ".".join(keys[: depth + 1])
            allowed = None
            what = ""
            if depth == 1 and top in ITEM_SECTIONS:
                allowed, what = list(cont), top[:-1] if top != "bodies" else "body"
            elif depth == 1 and top in SETTING_SECTIONS:
                allowed, what = SIMPLE_TABLES[top].names(), f"{top} parameter"
            elif depth == 2 and top in ITEM_SECTIONS:
                ps = item_params(top, cont)
                allowed = [p.name for p in ps] if ps is not None else None
                what = "parameter"
            kk = _descend(cont, k, mark, path, P, allowed, what)
            if kk is None:
                ok = False
                break
            if isinstance(cont, MDict) and kk not in cont:
                cont.put(kk, MDict(mark=mark, scope=scope), mark, mark)
            cont = cont[kk]
        if not ok:
            continue
        last = keys[-1]
        depth = len(keys) - 1
        allowed = None
        what = ""
        if top == "parameters" and depth == 1:
            allowed, what = list(cont), "parameter"
        elif depth == 1 and top in ITEM_SECTIONS:
            allowed, what = list(cont), "body" if top == "bodies" else top[:-1]
        elif depth == 1 and top in SETTING_SECTIONS:
            allowed, what = SIMPLE_TABLES[top].names(), f"{top} parameter"
        elif depth == 2 and top in ITEM_SECTIONS:
            ps = item_params(top, cont)
            allowed = [p.name for p in ps] if ps is not None else None
            what = "parameter"
            if ps is None:
                allowed = list(cont) + ["type"]
        if isinstance(cont, MList):
            i = _descend(cont, last, mark, text, P)
            if i is None:
                continue
            cont[i] = val
            cont.marks[i] = mark
            continue
        if not isinstance(cont, MDict):
            P.add(mark, text, f"cannot set inside a {type(cont).__name__} value")
            continue
        if allowed is not None and last not in allowed and last not in cont:
            P.add(
                mark,
                text,
                f"unknown {what or 'key'} '{last}'{did_you_mean(last, allowed)}; allowed: {', '.join(map(str, allowed)) or '(none)'}",
            )
            continue
        if depth == 1 and top in ITEM_SECTIONS and last not in cont:
            continue
        cont.put(last, unshare(val), mark, mark, scope)
