"""The residual model: the fit file checked against its model and data, and one simulation of the model
at a parameter vector sampled at the measurement times.

`prepare(path)` returns a :class:`Problem`: the plan (everything a worker needs to simulate, plain
data that pickles) and the measured channels. `simulate_plan(plan, x)` builds the model with the
parameter values as overrides (``kanemb.load_model``, the same path as ``--set``), integrates it in
memory (no results file) with output samples every ``sample_interval`` seconds and interpolates each
channel linearly at the measurement times (model time = event time of ``align`` (or 0) + file time +
``offset``). `evaluate_task` is what a pool worker runs.
"""

from __future__ import annotations

import math
import re

import numpy as np

import kanemb
from kanemb.description.body import BODY_TABLE
from kanemb.description.errors import ModelError, SimulationError, did_you_mean
from kanemb.fit.measurements import DataError, hdf5_datasets, read_csv, read_hdf5
from kanemb.fit.spec import FitError, channel_spec, load_fit_document
from kanemb.modelfile.units import UnitError, convert, parse_unit
from kanemb.modelfile.yamlmarks import Problems

_SET_MARK = re.compile(r"^--set:(\d+):\d+: (.*)$", re.S)


class Channel:
    """One measured channel: name, results spec, SI times (file time + offset) and values, window
    mask, sigma (None: estimated), units of the model channel, the group (data file) it belongs to."""

    def __init__(self, name, spec, group, t, y, mask, sigma, units, column, unit, dotted):
        self.name = name
        self.spec = spec
        self.group = group
        self.t = t
        self.y = y
        self.mask = mask
        self.sigma = sigma
        self.units = units
        self.column = column
        self.unit = unit
        self.dotted = dotted

    @property
    def n_used(self) -> int:
        return int(self.mask.sum())


class Problem:
    """A checked fit: `plan` (plain data for simulate_plan), `channels`, `params`, `options`, `doc`."""

    def __init__(self, doc, plan, channels):
        self.doc = doc
        self.plan = plan
        self.channels = channels
        self.params = plan["params"]
        self.options = doc["options"]

    @property
    def names(self) -> list[str]:
        return [p["name"] for p in self.params]

    @property
    def x0(self) -> np.ndarray:
        return np.array([p["initial"] for p in self.params], dtype=float)


def model_overrides(plan, x) -> dict:
    """The `--set` overrides of one evaluation: the fit file's model.set, then the free parameters."""
    ov = {k: v for k, v in plan["overrides"]}
    ov["output.interval"] = float(plan["sample_interval"])
    for p, v in zip(plan["params"], x):
        ov[p["key"]] = float(v)
    return ov


def build_model(plan, x):

    return kanemb.load_model(plan["model"], overrides=model_overrides(plan, x))


def _first_event(res, name):
    for t, n, _ in res.events:
        if n == name:
            return float(t)
    return None


def simulate_plan(plan, x, t_hint=None) -> dict:
    """Simulate at parameter values x (SI) and sample every channel at its measurement times.

    Returns {'ok', 'error', 'values' {channel: array (NaN outside the run)}, 'events' {group: time},
    't_run' (last simulated time)}; never raises for a failing model or run (`error` says why).
    """
    out = {"ok": False, "error": "", "values": {}, "events": {}, "t_run": math.nan}
    try:
        model = build_model(plan, x)
    except ModelError as e:
        msgs = e.errors or [e.message]
        out["error"] = "the model is invalid at these values: " + "; ".join(str(m) for m in msgs)
        return out
    groups = plan["groups"]
    t_model_end = model.t_end
    margin = float(plan["t_margin"])
    aligned = any(g["align"] for g in groups)
    tmax = max(g["t_max"] for g in groups)
    if not aligned:
        T = tmax + margin
    elif t_hint is not None and math.isfinite(t_hint):
        T = t_hint + tmax + margin
    else:
        T = max(t_model_end, tmax + margin)
    for _attempt in range(3):
        try:
            res = model.simulate(t_end=T)
        except SimulationError as e:
            out["error"] = f"the simulation failed: {e}"
            return out
        t = np.asarray(res.time, dtype=float)
        out["t_run"] = float(t[-1]) if t.size else math.nan
        ran_to_T = t.size and t[-1] >= T - 1e-9
        need = 0.0
        missing = None
        for gi, g in enumerate(groups):
            if g["align"]:
                te = _first_event(res, g["align"])
                if te is None:
                    missing = g["align"]
                    continue
                out["events"][gi] = te
                need = max(need, te + g["t_max"])
            else:
                out["events"][gi] = 0.0
                need = max(need, g["t_max"])
        if missing is not None and ran_to_T and T < t_model_end:
            T = t_model_end
            continue
        if missing is not None:
            out["error"] = f"event '{missing}' (align) did not fire in the run (to t = {out['t_run']:.6g} s)"
            return out
        if ran_to_T and need > t[-1] + 1e-9:
            T = need + margin
            continue
        break
    keep = np.r_[t[1:] > t[:-1], True] if t.size else np.zeros(0, bool)
    tk = t[keep]
    for ch in plan["channels"]:
        v = np.asarray(res.channel(ch["spec"])[0], dtype=float)[keep]
        tq = out["events"][ch["group"]] + np.asarray(ch["t"], dtype=float)
        out["values"][ch["name"]] = np.interp(tq, tk, v, left=np.nan, right=np.nan)
    out["ok"] = True
    return out


def evaluate_task(task: dict) -> dict:
    """Pool worker entry: {'plan', 'x', 't_hint', 'index'} -> simulate_plan's dict plus 'index'."""
    r = simulate_plan(task["plan"], np.asarray(task["x"], dtype=float), task.get("t_hint"))
    r["index"] = task.get("index", 0)
    return r


# ------------------------------------------------------------------------------------------- prepare
def prepare(path) -> Problem:
    """Read a fit file and check it against its model and data files.

    Raises FitError (a ModelError) whose `errors` list every problem as 'file:line:col: key.path: message'.
    """
    doc = load_fit_document(path)
    P = Problems()
    ovs = [(k, v, m, f"model.set.{k}") for k, v, m in doc["overrides"]]
    params = []
    for p in doc["parameters"]:
        params.append(
            {
                "name": p["name"],
                "path": p["path"],
                "key": p["key"],
                "initial": p["initial"],
                "lower": p["lower"],
                "upper": p["upper"],
                "log": p["log"],
                "unit": p["unit"],
                "scale": p["scale"],
            }
        )
        ovs.append((p["key"], p["initial"], p["path_mark"], f"parameters.{p['name']}.path"))
    plan = {
        "model": doc["model"],
        "overrides": [(k, v) for k, v, _ in doc["overrides"]],
        "params": params,
        "sample_interval": float(doc["options"]["sample_interval"]),
        "t_margin": float(doc["options"]["t_margin"]),
        "groups": [],
        "channels": [],
    }

    try:
        over = {k: v for k, v, _, _ in ovs}
        model = kanemb.load_model(doc["model"], overrides=over)
    except ModelError as e:
        keys = list(over)
        where = {k: (m, path) for k, _, m, path in ovs}
        for msg in e.errors or [e.message]:
            mm = _SET_MARK.match(str(msg))
            if mm and int(mm.group(1)) - 1 < len(keys):
                mark, kp = where[keys[int(mm.group(1)) - 1]]
                rest = mm.group(2)
                P.add(mark, kp, rest)
            else:
                P.messages.append(str(msg))
        _raise(P)
    for p, dp in zip(params, doc["parameters"]):
        spec_unit = _table_unit(model, p["key"])
        if spec_unit is None:
            continue
        if p["unit"]:
            try:
                convert(1.0, p["unit"], spec_unit if spec_unit not in ("-", "") else "-")
            except UnitError:
                P.add(
                    dp["unit_mark"],
                    f"parameters.{p['name']}.unit",
                    f"unit mismatch: {p['path']} is in {spec_unit}, '{p['unit']}' is not a unit of that quantity",
                )
        elif spec_unit != "" and " or " not in spec_unit:
            p["unit"] = spec_unit  # display unit (SI, scale 1)
    _raise(P)
    try:
        short = model.simulate(t_end=min(1e-3, model.t_end))
    except SimulationError as e:
        short = getattr(e, "result", None)
        if short is None:
            P.add(doc["doc"].mark, "model", f"the model does not run: {e}")
            raise FitError("\n".join(P.messages), errors=list(P.messages)) from None
    events = model.event_names
    channels = []
    for m in doc["measurements"]:
        mp = f"measurements.{m['index']}"
        if m.get("align") and m["align"] not in events:
            P.add(
                m["align_mark"],
                f"{mp}.align",
                f"unknown event '{m['align']}'{did_you_mean(m['align'], events)}; the model's events: {', '.join(events) or '(none)'}",
            )
        if "time" not in m or "file" not in m:
            continue
        # -- the model channels, checked before the data
        chk = []
        for c in m["channels"]:
            node = c["node"]
            spec = channel_spec(c["channel"])
            try:
                vals, units = short.channel(spec)
            except LookupError as exc:
                known = [k.replace("/", ".") for k in short.channels(aliases=True) if k != "time"]
                text = str(exc)
                if text.startswith("bad component") or text.startswith("bad channel spec"):
                    P.add(node.vmark("channel"), f"{c['path']}.channel", text)
                else:
                    P.add(
                        node.vmark("channel"),
                        f"{c['path']}.channel",
                        f"unknown channel '{c['channel']}'{did_you_mean(c['channel'], known)}; the model's channels: {', '.join(known)}",
                    )
                continue
            if np.ndim(vals) != 1:
                P.add(
                    node.vmark("channel"),
                    f"{c['path']}.channel",
                    f"channel '{c['channel']}' has {np.shape(vals)[1]} columns: pick one, e.g. {c['channel']}[0]",
                )
                continue
            if isinstance(units, list):
                units = units[0]
            alts = [u.strip() for u in str(units).split(" or ")]
            if len(alts) > 1:  # e.g. 'N or N m' (a joint spring on a prismatic or revolute joint)
                units = next((u for u in alts if parse_dims(u) == parse_dims(c["unit"])), alts[0])
            try:
                convert(1.0, c["unit"], units if units not in ("-", "") else "-")
            except UnitError as exc:
                if units in ("-", ""):
                    if parse_dims(c["unit"]) != (0, 0, 0, 0, 0):
                        P.add(
                            node.vmark("unit"),
                            f"{c['path']}.unit",
                            f"unit mismatch: channel '{c['channel']}' is dimensionless; give unit: '-'",
                        )
                        continue
                else:
                    P.add(
                        node.vmark("unit"),
                        f"{c['path']}.unit",
                        f"unit mismatch for channel '{c['channel']}' (in {units}): {exc}",
                    )
                    continue
            chk.append((c, spec, units))
        # -- the data
        try:
            if m["kind"] == "csv":
                cols = read_csv(m["file"], m["file_display"])
                known_cols = list(cols)
            else:
                want = [m["time"]["column"]] + [c["column"] for c in m["channels"]]
                cols = read_hdf5(m["file"], m["file_display"], want)
                known_cols = hdf5_datasets(m["file"])
        except DataError as exc:
            P.messages.append(str(exc))
            continue
        except OSError:
            continue
        tcol = m["time"]["column"]
        if tcol not in cols:
            P.add(
                m["time"]["mark"],
                f"{mp}.time.column",
                f"time column '{tcol}' missing from {m['file_display']}{did_you_mean(tcol, known_cols)}; its columns: {', '.join(known_cols)}",
            )
            continue
        tfile = cols[tcol] * m["time"]["scale"] + m["offset"]
        ok_t = np.isfinite(tfile)
        if np.any(np.diff(tfile[ok_t]) <= 0):
            P.add(m["time"]["mark"], f"{mp}.time.column", f"time column '{tcol}' must increase strictly")
            continue
        group = {"align": m.get("align"), "t_max": 0.0}
        for c, spec, units in chk:
            node = c["node"]
            if c["column"] not in cols:
                P.add(
                    node.vmark("column"),
                    f"{c['path']}.column",
                    f"column '{c['column']}' missing from {m['file_display']}{did_you_mean(c['column'], known_cols)}; its columns: {', '.join(known_cols)}",
                )
                continue
            y = cols[c["column"]]
            good = ok_t & np.isfinite(y)
            t = tfile[good]
            ysi = y[good] * (1.0 if units in ("-", "") else convert(1.0, c["unit"], units))
            mask = np.ones(t.size, bool)
            if c["windows"]:
                mask = np.zeros(t.size, bool)
                for a, b in c["windows"]:
                    mask |= (t >= a) & (t <= b)
            if not mask.any():
                P.add(
                    node.vmark("window") if "window" in node else c["mark"],
                    f"{c['path']}.window" if "window" in node else c["path"],
                    f"no samples of '{c['column']}' in the window(s) (file time + offset from {t.min() if t.size else math.nan:.6g} to {t.max() if t.size else math.nan:.6g} s)",
                )
                continue
            if not group["align"] and t[mask].min() < 0:
                P.add(
                    m["time"]["mark"],
                    f"{mp}.time.column",
                    f"samples at negative model time ({t[mask].min():.6g} s): set offset or align",
                )
                continue
            group["t_max"] = max(group["t_max"], float(t[mask].max()))
            ch = Channel(
                c["name"],
                spec,
                len(plan["groups"]),
                t,
                ysi,
                mask,
                c["sigma"],
                units,
                c["column"],
                c["unit"],
                c["channel"],
            )
            channels.append(ch)
            plan["channels"].append({"name": ch.name, "spec": spec, "group": ch.group, "t": t})
        plan["groups"].append(group)
    if not P.messages:
        m_used = sum(c.n_used for c in channels)
        if m_used <= len(params):
            P.add(
                doc["doc"].mark,
                "measurements",
                f"{m_used} samples for {len(params)} free parameters: the fit needs more samples than parameters",
            )
    _raise(P)
    return Problem(doc, plan, channels)


def _table_unit(model, key: str):
    """The SI unit of a forces.<name>.<param> or bodies.<name>.<param> key from its parameter table."""

    k = key.split(".")
    if len(k) < 3:
        return None
    table = None
    if k[0] == "forces":
        f = model.force_by_name.get(k[1])
        table = getattr(f, "TABLE", None)
    elif k[0] == "bodies":
        table = BODY_TABLE
    if table is None or k[2] not in table.names():
        return None
    return table.get(k[2]).unit


def _raise(P: Problems) -> None:
    if P.messages:
        raise FitError("\n".join(P.messages), errors=list(P.messages))


def parse_dims(unit: str):

    try:
        return parse_unit(unit).dims
    except UnitError:
        return None


__all__ = [
    "Problem",
    "Channel",
    "prepare",
    "simulate_plan",
    "evaluate_task",
    "build_model",
    "model_overrides",
    "FitError",
]
