"""FIT.yaml: the model, the measurements and the free parameters of a reconstruction.

A fit file is YAML, read with the model files' line-marking loader, so every error reads
``FIT.yaml:12:7: parameters.cds.bounds: ...`` (see docs/fit.md for the format)::

    model:
      file: ../models/prps/flat_circular_drop.yaml   # relative to this file
      set: {solver.rtol: 1.0e-8}                      # optional overrides (as `--set`)
    measurements:
      - file: drop.csv                                # .csv or .h5 / .hdf5
        time: {column: t, unit: s}
        align: line_stretch                           # optional: file time 0 = this model event
        offset: 0 s                                   # optional: added to the file time
        channels:
          altitude: {column: alt, channel: bodies.payload.altitude, unit: ft, sigma: 3 ft}
          tension:  {column: load, channel: forces.riser.tension, unit: lbf, sigma: estimate,
                     window: [0, 20]}
    parameters:
      cds: {path: forces.main.cds_full, initial: 40, bounds: [10, 120], log: true}
    options: {max_evaluations: 60}

>>> import os, tempfile
>>> d = tempfile.mkdtemp()
>>> _ = open(os.path.join(d, "f.yaml"), "w").write("model: {file: m.yaml}\\nparameters:\\n"
...     "  k: {path: forces.riser.stiffness, initial: 5, bounds: [9, 1]}\\n")
>>> try:
...     load_fit_document(os.path.join(d, "f.yaml"))
... except FitError as e:
...     print("\\n".join(m.replace(d + os.sep, "") for m in e.errors))
f.yaml:1:15: model.file: model file 'm.yaml' not found
f.yaml:3:57: parameters.k.bounds: bounds reversed: lower 9 must be below upper 1
f.yaml:1:1: measurements: no measurements: give a `measurements` list
"""

from __future__ import annotations

import math
import os
import re

import yaml

from kanemb.description.errors import ModelError, did_you_mean
from kanemb.modelfile.expressions import ExprError, Scope, value_of
from kanemb.modelfile.units import UnitError, parse_unit
from kanemb.modelfile.yamlmarks import Mark, MDict, MList, Problems, load_file, plain

TOP_KEYS = ("name", "doc", "model", "measurements", "parameters", "options")
MODEL_KEYS = ("file", "set")
MEAS_KEYS = ("file", "time", "align", "offset", "channels")
TIME_KEYS = ("column", "unit")
CHANNEL_KEYS = ("column", "channel", "unit", "sigma", "window")
PARAM_KEYS = ("path", "initial", "bounds", "log", "unit", "doc")

# option name -> (default, check, description with unit)
OPTIONS = {
    "max_evaluations": (
        100,
        "posint",
        "largest number of residual evaluations per pass (Jacobians excluded)",
    ),
    "fd_step": (
        1.0e-3,
        "positive",
        "finite-difference step, relative to max(|z|, 1e-2 (upper - lower)) of the fit variable z [-]",
    ),
    "sample_interval": (
        0.002,
        "positive",
        "model output spacing [s] the measurement times are interpolated from (linearly: error about dt^2 |y''| / 8)",
    ),
    "sigma_passes": (3, "posint", "fits with re-estimated sigmas, for channels with `sigma: estimate`"),
    "rank_tolerance": (
        1.0e-4,
        "positive",
        "smallest singular value of the column-normalised Jacobian, relative to the largest [-]",
    ),
    "xtol": (1.0e-6, "positive", "scipy least_squares xtol [-]"),
    "ftol": (1.0e-6, "positive", "scipy least_squares ftol [-]"),
    "gtol": (1.0e-8, "positive", "scipy least_squares gtol [-]"),
    "t_margin": (2.0, "nonnegative", "simulated time past the last measurement [s]"),
}


class FitError(ModelError):
    """An invalid fit file; `errors` lists every problem as 'file:line:col: key.path: message'."""


def override_key(path: str) -> str:
    """A parameter or channel path with list indices in brackets -> the `--set` key path.

    >>> override_key("forces.main.reef_cds[0]")
    'forces.main.reef_cds.0'
    """
    return re.sub(r"\[\s*(\d+)\s*\]", r".\1", path.strip())


def channel_spec(path: str) -> str:
    """A dotted channel name -> the results channel spec ('forces.main.tension' -> 'forces/main/tension').

    >>> channel_spec("bodies.payload.velocity[2]")
    'bodies/payload/velocity[2]'
    """
    s = path.strip()
    base, br, comp = s.partition("[")
    return base.replace(".", "/") + (br + comp if br else "")


def _quantity(raw, what: str) -> float:
    """A number or a 'number unit' string -> SI value (raises ValueError with a message)."""
    if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
        raise ValueError(f"{what} must be a number or a 'number unit' string (got {raw!r})")
    try:
        return float(value_of(raw, Scope({}), what=what))
    except (ExprError, UnitError) as e:
        raise ValueError(str(e)) from None


class Checker:
    """Collects FitErrors with marks (the model files' Problems)."""

    def __init__(self):
        self.P = Problems()

    def add(self, mark, path, msg):
        self.P.add(mark, path, msg)

    def keys(self, d: MDict, allowed, path: str) -> None:
        for k in d:
            if k not in allowed:
                self.add(
                    d.kmark(k),
                    f"{path}.{k}" if path else str(k),
                    f"unknown key '{k}'{did_you_mean(str(k), allowed)}; allowed: {', '.join(allowed)}",
                )

    def raise_if_any(self):
        if self.P.messages:
            raise FitError("\n".join(self.P.messages), errors=list(self.P.messages))


def _mapping(C: Checker, parent, key, path, required=True):
    v = parent.get(key) if isinstance(parent, dict) else None
    if v is None:
        if required:
            C.add(getattr(parent, "mark", None), path, f"missing required '{key}'")
        return None
    if not isinstance(v, MDict):
        C.add(parent.vmark(key), path, f"{key} must be a mapping (got {type(v).__name__})")
        return None
    return v


def load_fit_document(path) -> dict:
    """Read and check a fit file's structure (not yet against the model); returns a plain dict with
    marks kept for later checks: {'path', 'dir', 'doc' (MDict), 'model', 'overrides', 'measurements',
    'parameters', 'options'}. Raises FitError listing every problem."""
    path = os.fspath(path)
    display = path
    C = Checker()
    doc, raw = load_file(path, display)
    if doc is None:
        doc = MDict(mark=Mark(display, 1, 1))
    if not isinstance(doc, MDict):
        C.add(Mark(display, 1, 1), "(fit)", f"a fit file must be a mapping of {', '.join(TOP_KEYS)}")
        C.raise_if_any()
    C.keys(doc, TOP_KEYS, "")
    here = os.path.dirname(os.path.abspath(path))
    out = {
        "path": path,
        "dir": here,
        "text": raw.decode("utf-8", "replace"),
        "doc": doc,
        "name": str(doc.get("name") or os.path.splitext(os.path.basename(path))[0]),
    }

    # -- model
    model = _mapping(C, doc, "model", "model")
    out["model"] = None
    out["overrides"] = []  # [(key path, value, mark)]
    if model is not None:
        C.keys(model, MODEL_KEYS, "model")
        f = model.get("file")
        if not isinstance(f, str) or not f.strip():
            C.add(
                model.vmark("file") if "file" in model else model.mark,
                "model.file",
                "give the model file (a path relative to this file)",
            )
        else:
            mp = os.path.normpath(os.path.join(here, f))
            if not os.path.isfile(mp):
                C.add(model.vmark("file"), "model.file", f"model file '{f}' not found")
            else:
                out["model"] = mp
        sets = model.get("set")
        if sets is not None:
            if isinstance(sets, MDict):
                for k, v in sets.items():
                    out["overrides"].append((override_key(str(k)), plain(v), sets.kmark(k)))
            elif isinstance(sets, MList):
                for i, s in enumerate(sets):
                    if not isinstance(s, str) or "=" not in s:
                        C.add(
                            sets.vmark(i),
                            f"model.set.{i}",
                            f"an override must be 'key.path=value' (got {s!r})",
                        )
                        continue

                    k, v = s.split("=", 1)
                    try:
                        val = yaml.safe_load(v)
                    except yaml.YAMLError:
                        C.add(sets.vmark(i), f"model.set.{i}", "the value is not valid YAML")
                        continue
                    out["overrides"].append((override_key(k), val, sets.vmark(i)))
            else:
                C.add(
                    model.vmark("set"),
                    "model.set",
                    "set must be a mapping key.path: value (or a list of 'key.path=value')",
                )

    # -- parameters
    out["parameters"] = []
    params = _mapping(C, doc, "parameters", "parameters")
    if params is not None:
        if not params:
            C.add(params.mark, "parameters", "no free parameters: give at least one")
        for name, p in params.items():
            pp = f"parameters.{name}"
            if not isinstance(p, MDict):
                C.add(params.vmark(name), pp, "a parameter is a mapping {path, initial, bounds, log, unit}")
                continue
            C.keys(p, PARAM_KEYS, pp)
            item = {"name": str(name), "mark": params.kmark(name)}
            ok = True
            kp = p.get("path")
            if not isinstance(kp, str) or not re.match(
                r"^[A-Za-z_][\w\-]*(\.[\w\-]+|\[\s*\d+\s*\])+$", kp.strip()
            ):
                C.add(
                    p.vmark("path") if "path" in p else p.mark,
                    f"{pp}.path",
                    "give the model key path, e.g. forces.main.cds_full or forces.main.reef_cds[0]",
                )
                ok = False
            else:
                item["path"] = kp.strip()
                item["key"] = override_key(kp)
                item["path_mark"] = p.vmark("path")
            scale = 1.0
            unit = p.get("unit")
            item["unit"] = "" if unit is None else str(unit)
            item["unit_mark"] = p.vmark("unit") if unit is not None else None
            if unit is not None:
                try:
                    u = parse_unit(str(unit))
                    scale = u.scale
                except UnitError as e:
                    C.add(p.vmark("unit"), f"{pp}.unit", str(e))
                    ok = False
            item["scale"] = scale
            try:
                x0 = _quantity(p.get("initial"), "initial") * scale if "initial" in p else None
            except ValueError as e:
                C.add(p.vmark("initial"), f"{pp}.initial", str(e))
                x0, ok = None, False
            if "initial" not in p:
                C.add(p.mark, f"{pp}.initial", "missing required 'initial' (the starting value)")
                ok = False
            b = p.get("bounds")
            lo, hi = -math.inf, math.inf
            if b is not None:
                if not isinstance(b, MList) or len(b) != 2:
                    C.add(
                        p.vmark("bounds"), f"{pp}.bounds", "bounds must be [lower, upper] (use null for none)"
                    )
                    ok = False
                else:
                    try:
                        lo = -math.inf if b[0] is None else _quantity(b[0], "lower bound") * scale
                        hi = math.inf if b[1] is None else _quantity(b[1], "upper bound") * scale
                    except ValueError as e:
                        C.add(p.vmark("bounds"), f"{pp}.bounds", str(e))
                        ok = False
                    else:
                        if not lo < hi:
                            C.add(
                                p.vmark("bounds"),
                                f"{pp}.bounds",
                                f"bounds reversed: lower {plain(b[0])} must be below upper {plain(b[1])}",
                            )
                            ok = False
            log = p.get("log", False)
            if not isinstance(log, bool):
                C.add(p.vmark("log"), f"{pp}.log", f"log must be true or false (got {log!r})")
                ok = False
                log = False
            if ok and log and not lo > 0 and lo != -math.inf:
                C.add(p.vmark("bounds"), f"{pp}.bounds", "log: true needs a lower bound above 0")
                ok = False
            if ok and log and x0 is not None and not x0 > 0:
                C.add(p.vmark("initial"), f"{pp}.initial", "log: true needs an initial value above 0")
                ok = False
            if ok and x0 is not None and not lo <= x0 <= hi:
                C.add(
                    p.vmark("initial"),
                    f"{pp}.initial",
                    f"initial value {plain(p['initial'])} is outside the bounds {plain(b)}",
                )
                ok = False
            if log and lo == -math.inf:
                lo = 0.0
            item.update(initial=x0, lower=lo, upper=hi, log=bool(log), ok=ok)
            out["parameters"].append(item)
        keys = [p.get("key") for p in out["parameters"] if p.get("key")]
        for p in out["parameters"]:
            if p.get("key") and keys.count(p["key"]) > 1:
                C.add(p["path_mark"], f"parameters.{p['name']}.path", f"path {p['path']} is given twice")

    # -- measurements
    out["measurements"] = []
    meas = doc.get("measurements")
    if meas is None:
        C.add(doc.mark, "measurements", "no measurements: give a `measurements` list")
    elif not isinstance(meas, MList) or not meas:
        C.add(
            doc.vmark("measurements"), "measurements", "measurements must be a list of {file, time, channels}"
        )
    else:
        for i, m in enumerate(meas):
            mp = f"measurements.{i}"
            if not isinstance(m, MDict):
                C.add(meas.vmark(i), mp, "a measurement is a mapping {file, time, channels, align, offset}")
                continue
            C.keys(m, MEAS_KEYS, mp)
            item = {"index": i, "mark": meas.vmark(i), "node": m}
            f = m.get("file")
            if not isinstance(f, str) or not f.strip():
                C.add(
                    m.vmark("file") if "file" in m else m.mark,
                    f"{mp}.file",
                    "give the data file (.csv, .h5 or .hdf5), relative to this file",
                )
                continue
            fp = os.path.normpath(os.path.join(here, f))
            item["file"] = fp
            item["file_display"] = f
            if not os.path.isfile(fp):
                C.add(m.vmark("file"), f"{mp}.file", f"data file '{f}' not found")
            ext = os.path.splitext(fp)[1].lower()
            if ext not in (".csv", ".h5", ".hdf5"):
                C.add(
                    m.vmark("file"),
                    f"{mp}.file",
                    f"unknown data file kind '{ext}'; allowed: .csv, .h5, .hdf5",
                )
            item["kind"] = "csv" if ext == ".csv" else "hdf5"
            tm = m.get("time")
            if tm is None:
                C.add(m.mark, f"{mp}.time", "time column missing: give time: {column: <name>, unit: s}")
                continue
            if isinstance(tm, str):
                item["time"] = {"column": tm, "scale": 1.0, "mark": m.vmark("time")}
            elif isinstance(tm, MDict):
                C.keys(tm, TIME_KEYS, f"{mp}.time")
                col = tm.get("column")
                if not isinstance(col, str):
                    C.add(
                        tm.vmark("column") if "column" in tm else tm.mark,
                        f"{mp}.time.column",
                        "time column missing: give the column (CSV) or dataset (HDF5) of the time",
                    )
                    continue
                sc = 1.0
                if tm.get("unit") is not None:
                    try:
                        u = parse_unit(str(tm["unit"]))
                        if u.dims != (0, 0, 1, 0, 0):
                            raise UnitError(
                                f"unit '{tm['unit']}' is not a unit of time; allowed: s, ms, min, h"
                            )
                        sc = u.scale
                    except UnitError as e:
                        C.add(tm.vmark("unit"), f"{mp}.time.unit", str(e))
                item["time"] = {"column": col, "scale": sc, "mark": tm.vmark("column")}
            else:
                C.add(m.vmark("time"), f"{mp}.time", "time must be a column name or {column, unit}")
                continue
            al = m.get("align")
            if al is not None and not isinstance(al, str):
                C.add(
                    m.vmark("align"),
                    f"{mp}.align",
                    "align must be the name of a model event (file time 0 = that event)",
                )
                al = None
            item["align"] = al
            item["align_mark"] = m.vmark("align")
            try:
                item["offset"] = _quantity(m.get("offset", 0.0), "offset")
            except ValueError as e:
                C.add(m.vmark("offset"), f"{mp}.offset", str(e))
                item["offset"] = 0.0
            chans = m.get("channels")
            item["channels"] = []
            if not isinstance(chans, MDict) or not chans:
                C.add(
                    m.vmark("channels") if "channels" in m else m.mark,
                    f"{mp}.channels",
                    "give channels: {name: {column, channel, unit, sigma, window}}",
                )
            else:
                for cn, c in chans.items():
                    cp = f"{mp}.channels.{cn}"
                    if not isinstance(c, MDict):
                        C.add(
                            chans.vmark(cn),
                            cp,
                            "a channel is a mapping {column, channel, unit, sigma, window}",
                        )
                        continue
                    C.keys(c, CHANNEL_KEYS, cp)
                    ch = {"name": str(cn), "mark": chans.kmark(cn), "node": c, "path": cp}
                    bad = False
                    for req in ("column", "channel", "unit"):
                        if not isinstance(c.get(req), str):
                            C.add(
                                c.vmark(req) if req in c else c.mark,
                                f"{cp}.{req}",
                                f"missing required '{req}' (a string)",
                            )
                            bad = True
                    if bad:
                        continue
                    ch.update(column=c["column"], channel=c["channel"].strip(), unit=c["unit"].strip())
                    try:
                        ch["unit_scale"] = parse_unit(ch["unit"]).scale
                    except UnitError as e:
                        C.add(c.vmark("unit"), f"{cp}.unit", str(e))
                        continue
                    sg = c.get("sigma", "estimate")
                    if sg == "estimate":
                        ch["sigma"] = None
                    else:
                        try:
                            if isinstance(sg, (int, float)) and not isinstance(sg, bool):
                                s = float(sg) * ch["unit_scale"]
                            else:
                                s = _quantity(sg, "sigma")
                            if not s > 0 or not math.isfinite(s):
                                raise ValueError(f"sigma must be above 0 (got {plain(sg)})")
                            ch["sigma"] = s
                        except ValueError as e:
                            C.add(c.vmark("sigma"), f"{cp}.sigma", f"{e}; or give sigma: estimate")
                            continue
                    w = c.get("window")
                    wins = []
                    if w is not None:
                        lst = [w] if isinstance(w, MList) and w and not isinstance(w[0], MList) else w
                        if not isinstance(lst, list) or not lst:
                            C.add(
                                c.vmark("window"),
                                f"{cp}.window",
                                "window must be [from, to] or a list of them (s)",
                            )
                            continue
                        for wi in lst:
                            try:
                                if not isinstance(wi, list) or len(wi) != 2:
                                    raise ValueError("a window is [from, to] in seconds of measurement time")
                                a, b = _quantity(wi[0], "window start"), _quantity(wi[1], "window end")
                                if not a < b:
                                    raise ValueError(
                                        f"window reversed: start {plain(wi[0])} must be before end {plain(wi[1])}"
                                    )
                                wins.append((a, b))
                            except ValueError as e:
                                C.add(c.vmark("window"), f"{cp}.window", str(e))
                    ch["windows"] = wins
                    item["channels"].append(ch)
            out["measurements"].append(item)
        names = [c["name"] for m in out["measurements"] for c in m["channels"]]
        for m in out["measurements"]:
            for c in m["channels"]:
                if names.count(c["name"]) > 1:
                    C.add(
                        c["mark"],
                        c["path"],
                        f"channel name '{c['name']}' is used twice; names must be unique",
                    )

    # -- options
    opts = {k: v[0] for k, v in OPTIONS.items()}
    o = doc.get("options")
    if o is not None:
        if not isinstance(o, MDict):
            C.add(doc.vmark("options"), "options", "options must be a mapping")
        else:
            C.keys(o, tuple(OPTIONS), "options")
            for k, v in o.items():
                if k not in OPTIONS:
                    continue
                chk = OPTIONS[k][1]
                try:
                    x = float(v) if chk != "posint" else v
                    if chk == "posint" and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
                        raise ValueError
                    if chk == "positive" and not x > 0:
                        raise ValueError
                    if chk == "nonnegative" and not x >= 0:
                        raise ValueError
                except (TypeError, ValueError):
                    what = {
                        "posint": "a whole number >= 1",
                        "positive": "a number > 0",
                        "nonnegative": "a number >= 0",
                    }[chk]
                    C.add(
                        o.vmark(k), f"options.{k}", f"{k} must be {what} (got {plain(v)!r}); {OPTIONS[k][2]}"
                    )
                    continue
                opts[k] = x
    out["options"] = opts
    C.raise_if_any()
    return out
