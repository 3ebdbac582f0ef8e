"""Fit outputs: the fit file (HDF5) and the fitted model (the original YAML with the values written in).

fit.h5 layout (SI units, a ``units`` attribute on every dataset that has one):

| path | shape | meaning |
|---|---|---|
| root attrs | | ``kind = "kanemb fit"``, ``status``, ``message``, ``name``, ``fit_text``, ``model_file``, ``fitted_model_file``, ``fitted_model_text``, ``cost``, ``residual_variance``, ``samples``, ``evaluations``, ``jacobians``, ``wall_time``, ``evaluator``, ``optimizer`` (JSON), ``kanemb_version``, ``created`` |
| ``/parameters/{name,path,unit}`` | (n,) str | parameter names, model key paths, display unit |
| ``/parameters/{initial,estimate,sigma,lower,upper}`` | (n,) | SI values; sigma is the 1-sigma from the covariance (NaN where unresolved) |
| ``/parameters/{log,at_bound,unresolved}`` | (n,) int8 | flags |
| ``/parameters/covariance``, ``/parameters/correlation`` | (n,n) | covariance (SI) and correlation |
| ``/channels/<c>/{time,measured,fitted,initial,residual,in_window}`` | (N,) | file time + offset [s], values in SI, residual = fitted - measured; attrs ``spec``, ``units``, ``sigma``, ``sigma_estimated``, ``rms``, ``runs_z``, ``lag1``, ``event_time`` |
| ``/history`` | (k, 3 + n) | one row per residual evaluation: pass, evaluation, cost, parameter values; attr ``columns`` |
| ``/jacobian`` | (m, n) | weighted residual Jacobian in the fit variables at the solution |
| ``/singular_values`` | (n,) | of the column-normalised Jacobian |
"""

from __future__ import annotations

import datetime
import json
import math
import os

import numpy as np
import yaml

import kanemb
from kanemb import __version__
from kanemb.fit.problem import model_overrides
from kanemb.modelfile.loader import load_system
from kanemb.modelfile.yamlmarks import MDict, MList, load_text

FIT_KIND = "kanemb fit"


def _s(a):
    import h5py  # lazy: h5py only where a file is read or written

    return np.array([str(x) for x in a], dtype=h5py.string_dtype())


def write_fit(path, problem, result, fitted_model: tuple[str, str] | None = None) -> None:
    """Write `result` (kanemb.fit.run_fit) of `problem` to the HDF5 file `path`.

    fitted_model: (file written, its text), recorded in the root attributes."""
    import h5py  # lazy: h5py only where a file is read or written

    params = problem.params
    n = len(params)
    x = np.asarray(result.get("x", problem.x0), float)
    sig = np.asarray(result.get("sigma_x", np.full(n, np.nan)), float)
    tmp = f"{path}.tmp"
    with h5py.File(tmp, "w") as f:
        a = f.attrs
        a["kind"] = FIT_KIND
        a["kanemb_version"] = __version__
        a["created"] = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
        a["status"] = result["status"]
        a["message"] = result.get("message", "")
        a["name"] = problem.doc["name"]
        a["fit_file"] = os.path.abspath(problem.doc["path"])
        a["fit_text"] = problem.doc["text"]
        a["model_file"] = problem.plan["model"]
        a["fitted_model_file"] = fitted_model[0] if fitted_model else ""
        a["fitted_model_text"] = fitted_model[1] if fitted_model else ""
        a["cost"] = float(result.get("cost", math.nan))
        a["residual_variance"] = float(result.get("s2", math.nan))
        a["samples"] = int(result.get("m", 0))
        a["evaluations"] = int(result.get("nfev", 0))
        a["jacobians"] = int(result.get("njev", 0))
        a["wall_time"] = float(result.get("wall_time", math.nan))
        a["evaluator"] = result.get("evaluator", "")
        a["optimizer"] = json.dumps(result.get("optimizer", {}))
        g = f.create_group("parameters")
        g["name"] = _s(p["name"] for p in params)
        g["path"] = _s(p["path"] for p in params)
        g["unit"] = _s(p["unit"] for p in params)
        g["scale"] = np.array([p["scale"] for p in params], float)
        g["scale"].attrs["meaning"] = "SI value of one display unit"
        for k, v in (
            ("initial", problem.x0),
            ("estimate", x),
            ("sigma", sig),
            ("lower", [p["lower"] for p in params]),
            ("upper", [p["upper"] for p in params]),
        ):
            g[k] = np.asarray(v, float)
        g["log"] = np.array([p["log"] for p in params], np.int8)
        ab = set(result.get("at_bound", []))
        un = set(result.get("unresolved", []))
        g["at_bound"] = np.array([p["name"] in ab for p in params], np.int8)
        g["unresolved"] = np.array([p["name"] in un for p in params], np.int8)
        g["covariance"] = np.asarray(result.get("cov", np.full((n, n), np.nan)), float)
        g["correlation"] = np.asarray(result.get("corr", np.full((n, n), np.nan)), float)
        cg = f.create_group("channels")
        stats = result.get("channel_stats", {})
        fitted = result.get("fitted_values", {}) or {}
        initial = result.get("initial_values", {}) or {}
        events = result.get("events", {}) or {}
        for c in problem.channels:
            h = cg.create_group(c.name)
            h["time"] = c.t
            h["time"].attrs["units"] = "s"
            for k, v in (
                ("measured", c.y),
                ("fitted", fitted.get(c.name, np.full(c.t.size, np.nan))),
                ("initial", initial.get(c.name, np.full(c.t.size, np.nan))),
            ):
                h[k] = np.asarray(v, float)
                h[k].attrs["units"] = c.units
            h["residual"] = h["fitted"][()] - c.y
            h["residual"].attrs["units"] = c.units
            h["in_window"] = c.mask.astype(np.int8)
            st = stats.get(c.name, {})
            h.attrs["spec"] = c.spec
            h.attrs["channel"] = c.dotted
            h.attrs["units"] = c.units
            h.attrs["column"] = c.column
            h.attrs["unit"] = c.unit
            h.attrs["sigma"] = float(result["sigma"].get(c.name, math.nan))
            h.attrs["sigma_estimated"] = int(not result["sigma_given"].get(c.name, True))
            for k in ("rms", "mean", "runs_z", "lag1", "chi2_per_sample"):
                h.attrs[k] = float(st.get(k, math.nan))
            h.attrs["event_time"] = float(events.get(c.group, math.nan))
        hist = np.asarray(result.get("history", []), float).reshape(-1, 3 + n)
        f["history"] = hist
        f["history"].attrs["columns"] = _s(["pass", "evaluation", "cost"] + [p["name"] for p in params])
        if "jacobian" in result:
            f["jacobian"] = np.asarray(result["jacobian"], float)
            f["singular_values"] = np.asarray(result["singular_values"], float)
    os.replace(tmp, path)


def is_fit_file(path) -> bool:
    """True if `path` is an HDF5 file written by `kanemb fit`."""
    import h5py  # lazy: h5py only where a file is read or written

    try:
        with h5py.File(path, "r") as f:
            return f.attrs.get("kind") == FIT_KIND
    except OSError:
        return False


# ------------------------------------------------------------------------------------ fitted model YAML
def _scalar_end(line: str, col: int) -> int:
    """End (exclusive) of the YAML scalar starting at index col of line."""
    if col < len(line) and line[col] in "'\"":
        q = line[col]
        i = col + 1
        while i < len(line):
            if line[i] == q:
                if q == "'" and i + 1 < len(line) and line[i + 1] == "'":
                    i += 2
                    continue
                return i + 1
            if q == '"' and line[i] == "\\":
                i += 1
            i += 1
        return len(line)
    depth = 0
    i = col
    while i < len(line):
        ch = line[i]
        if ch in "([":
            depth += 1
        elif ch in ")]":
            if depth == 0:
                break
            depth -= 1
        elif ch in ",}" and depth == 0:
            break
        elif ch == "#" and i > 0 and line[i - 1] in " \t":
            break
        i += 1
    while i > col and line[i - 1] in " \t":
        i -= 1
    return i


def _fmt(v) -> str:
    if isinstance(v, float):
        return repr(float(v))

    return yaml.safe_dump(v, default_flow_style=True, width=10**6).strip().removesuffix("...").strip()


def edit_model_text(text: str, display: str, edits: list) -> tuple[str, list]:
    """Write values into a model file's text, keeping everything else (comments, layout).

    edits: [(key path list, value, note)]. Returns (new text, [key paths that could not be written in
    place]). A value present in the file is replaced where it stands; a key missing from an existing
    mapping is inserted (a new line in a block mapping, after '{' in a flow mapping).

    >>> t = "forces:\\n  riser: {type: spring, stiffness: k0}   # axial\\n  main:\\n    D0: 8 m\\n"
    >>> new, left = edit_model_text(t, "m.yaml", [(["forces", "riser", "stiffness"], 1.5e5, "fitted"),
    ...                                          (["forces", "main", "fill_constant"], 7.9, "fitted")])
    >>> print(new, end="")
    forces:
      # fitted
      riser: {type: spring, stiffness: 150000.0}   # axial
      main:
        fill_constant: 7.9  # fitted
        D0: 8 m
    >>> left
    []
    """

    lines = text.splitlines(keepends=True)
    failed = []
    # apply from the bottom of the file up so that earlier marks stay valid
    planned = []
    doc = load_text(text, display)
    for keys, value, note in edits:
        cont = doc
        ok = True
        for k in keys[:-1]:
            if isinstance(cont, MDict) and k in cont:
                cont = cont[k]
            elif isinstance(cont, MList) and str(k).isdigit() and int(k) < len(cont):
                cont = cont[int(k)]
            else:
                ok = False
                break
        last = keys[-1]
        if not ok:
            failed.append(keys)
            continue
        if isinstance(cont, MList) and str(last).isdigit() and int(last) < len(cont):
            mk = cont.vmark(int(last))
            planned.append(("replace", mk.line - 1, mk.col - 1, _fmt(value), note, keys))
        elif isinstance(cont, MDict) and last in cont and not isinstance(cont[last], (MDict, MList)):
            mk = cont.vmark(last)
            planned.append(("replace", mk.line - 1, mk.col - 1, _fmt(value), note, keys))
        elif isinstance(cont, MDict) and last not in cont and cont.mark is not None:
            mk = cont.mark
            line = lines[mk.line - 1]
            if line[mk.col - 1 : mk.col] == "{":
                planned.append(("flow", mk.line - 1, mk.col, f"{last}: {_fmt(value)}, ", note, keys))
            elif cont:
                first = next(iter(cont))
                km = cont.kmark(first)
                planned.append(("block", km.line - 1, km.col - 1, f"{last}: {_fmt(value)}", note, keys))
            else:
                failed.append(keys)
        else:
            failed.append(keys)
    notes: dict[int, list[str]] = {}
    for kind, li, col, txt, note, _keys in sorted(planned, key=lambda p: (p[1], p[2]), reverse=True):
        line = lines[li]
        if kind == "replace":
            end = _scalar_end(line.rstrip("\n"), col)
            lines[li] = line[:col] + txt + line[end:]
            notes.setdefault(li, []).insert(0, ("comment", note))
        elif kind == "flow":
            lines[li] = line[:col] + txt + line[col:]
            notes.setdefault(li, []).insert(0, ("comment", note))
        else:
            notes.setdefault(li, []).insert(0, ("key", " " * col + txt + f"  # {note}\n"))
    for li in sorted(notes, reverse=True):
        line = lines[li]
        indent = line[: len(line) - len(line.lstrip())]
        add = [f"{indent}# {t}\n" if k == "comment" else t for k, t in notes[li]]
        lines[li:li] = add
    return "".join(lines), failed


def fitted_model_text(problem, x, sigma=None, out_path=None) -> tuple[str, str]:
    """The fitted model: the original model file with the fit file's model.set overrides and the fitted
    values written in (comments kept). Returns (text, how): how is 'edited' or, when a value cannot be
    written in place (it lives in an included file, say), 'resolved' (the fully resolved model text).

    The text is checked: it must load into the same resolved model as the original file with the
    overrides; otherwise the resolved model is returned instead.
    """

    src = problem.plan["model"]
    with open(src, encoding="utf-8") as fh:
        text = fh.read()
    edits = []
    for k, v in problem.plan["overrides"]:
        edits.append((k.split("."), v, f"set by the fit file {os.path.basename(problem.doc['path'])}"))
    for i, (p, v) in enumerate(zip(problem.params, x)):
        s = "" if sigma is None or not np.isfinite(sigma[i]) else f" +- {sigma[i]:.4g}"
        edits.append(
            (p["key"].split("."), float(v), f"fitted by kanemb fit ({p['name']}): {float(v):.6g}{s} (SI)")
        )
    ov = model_overrides(problem.plan, x)
    ov.pop("output.interval", None)
    ref = load_system(src, overrides=ov).source_text
    new, failed = edit_model_text(text, src, edits)
    new = _rebase_includes(new, src, out_path)
    if not failed:
        tmpdir = os.path.dirname(os.path.abspath(out_path)) if out_path else os.path.dirname(src)
        tmp = os.path.join(tmpdir, f".{os.path.basename(out_path or 'fitted')}.check.yaml")
        try:
            with open(tmp, "w", encoding="utf-8") as fh:
                fh.write(new)
            got = load_system(tmp, allow_outside=True).source_text
        except kanemb.ModelError:
            got = None
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
        if got is not None and _strip_name(got) == _strip_name(ref):
            return new, "edited"
    header = (
        f"# Fitted model: the fully resolved model of {src} with the fitted values\n"
        "# (the values could not be written into the original text; SI units throughout).\n"
    )
    return header + ref, "resolved"


def _strip_name(t: str) -> str:
    return "\n".join(line for line in t.splitlines() if not line.startswith("name:"))


def _rebase_includes(text: str, src: str, out_path) -> str:
    """Rewrite include file paths (and an editor's relative ``$schema=`` comment) so that the text works
    from out_path's folder."""
    if not out_path:
        return text
    import re

    def schema(m):
        ref = m.group(2)
        if re.match(r"^[a-z]+://", ref) or os.path.isabs(ref):
            return m.group(0)
        absf = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(src)), ref))
        return m.group(1) + os.path.relpath(absf, os.path.dirname(os.path.abspath(out_path)))

    text = re.sub(r"^(#\s*yaml-language-server:\s*\$schema=)(\S+)", schema, text, count=1, flags=re.M)

    doc = load_text(text, src)
    inc = doc.get("include") if isinstance(doc, MDict) else None
    if not isinstance(inc, MList):
        return text
    edits = []
    for i, item in enumerate(inc):
        if isinstance(item, MDict) and isinstance(item.get("file"), str):
            absf = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(src)), item["file"]))
            rel = os.path.relpath(absf, os.path.dirname(os.path.abspath(out_path)))
            edits.append((["include", str(i), "file"], rel, "include path relative to this file"))
    new, _ = edit_model_text(text, src, edits)
    return new
