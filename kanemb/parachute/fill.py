"""Values a run records when a canopy fill starts (between integration segments): the airspeed at each
disreef whose fill time follows the n D0 / V law, and the crowding slow-down of a cluster canopy that is
still filling when the first one is full. The segment loop (kanemb.simulate.run) asks
`next_fill_record` where to stop and `record_fill_values` what to record; both read the model only.
"""

from __future__ import annotations

import math

from kanemb.kernels.rhs import evaluate
from kanemb.parachute.cluster import lag_crowding
from kanemb.parachute.description import PC
from kanemb.parachute.library import canopy_defaults
from kanemb.simulate.actions import _value


def _canopies(model):
    return [f for f in model.forces if f.family == "parachute"]


def _fill_crowding(model) -> float:
    for f in model.forces:
        if f.family == "cluster_interference" and f.params.get("enabled", True):
            return float(f.params.get("fill_crowding", 0.0) or 0.0)
    return 0.0


def _first_fill_end(p: dict) -> float:
    """Time [s] at which a packed canopy's first fill ends (inf when unknown: no line stretch yet or no
    line-stretch speed), with its crowding slow-down if one was recorded."""
    tls = float(p["t_line_stretch"])
    v = float(p["v_line_stretch"])
    if p.get("state", "packed") == "open" or not math.isfinite(tls):
        return math.inf
    lib = canopy_defaults(p.get("canopy_type") or "flat_circular")
    d0 = float(p["D0"])
    cfull = p.get("cds_full")
    if cfull is None:
        cfull = float(p.get("Cd0") or lib["Cd0"]) * math.pi * d0**2 / 4.0
    rc = list(p.get("reef_cds") or [])
    target = float(rc[0]) if rc else float(cfull)
    if float(p.get("fill_time") or 0.0) > 0.0:
        tf = float(p["fill_time"])
    elif v > 0.0:
        n = float(p.get("fill_constant") or lib["fill_constant"])
        tf = n * d0 * float(p.get("fill_time_factor", 1.0)) / v
    else:
        return math.inf
    tf *= (math.sqrt(target) - math.sqrt(min(float(p.get("cds_initial") or 0.0), target))) / math.sqrt(cfull)
    f = p.get("crowding_fill_factor")
    if f is not None and f != 1.0:
        tc = float(p.get("crowding_fill_start", 0.0))
        if tf > tc:
            tf = tc + (tf - tc) * float(f)
    return tls + tf


def _due(model):
    """[(time [s], canopy force, what, stage)] of every value still to be recorded: the airspeed at
    each disreef whose fill time follows the n D0 / V law, and the crowding slow-down of a canopy still
    filling when the first canopy of the cluster is full (or at its own line stretch if that is later)."""
    out = []
    kf = _fill_crowding(model)
    cans = _canopies(model)
    lead = min((_first_fill_end(f.params) for f in cans), default=math.inf) if kf > 0.0 else math.inf
    for f in cans:
        p = f.params
        is_open = p.get("state", "packed") == "open"
        tls = 0.0 if is_open else float(p["t_line_stretch"])
        if not math.isfinite(tls):
            continue
        rv = list(p.get("reef_speeds") or [])
        rf = list(p.get("reef_fill_times") or [])
        for k, tr in enumerate(p.get("reef_times") or []):
            given = k < len(rv) and float(rv[k]) > 0.0
            explicit = k < len(rf) and float(rf[k]) > 0.0
            if not given and not explicit:
                out.append((tls + float(tr), f, "reef_speed", k))
        if len(cans) > 1 and math.isfinite(lead) and p.get("crowding_fill_factor") is None and not is_open:
            out.append((max(tls, lead), f, "crowding", 0))
    return out


def _lag_crowding(model, t, x, name):
    M = model.arrays
    D = model.make_data()
    evaluate(t, x, M, D)
    i = [f.name for f in _canopies(model)].index(name)
    return lag_crowding(M.ci_P, D.cstate, i, M.pc_P[i, PC.dp_ratio] * M.pc_P[i, PC.D0])


def next_fill_record(model, t: float) -> float:
    """Earliest time >= t [s] at which the run must stop to record a fill value (inf: none).

    >>> import kanemb as kb
    >>> from kanemb.parachute.prps import prps_system
    >>> s = prps_system(open_at_start=True, reef_cds=[5.0], reef_times=[2.0])
    >>> next_fill_record(s.compile(), 0.0)
    2.0
    """
    times = [tt for tt, *_ in _due(model) if tt >= t - 1e-9]
    return min(times) if times else math.inf


def record_fill_values(model, t: float, x):
    """Record every fill value due at t (airspeed at a disreef into reef_speeds; for a canopy still
    filling when the first one of the cluster is full, the crowding slow-down 1 + fill_crowding B_lag
    into crowding_fill_factor, from crowding_fill_start = now). Returns (model,
    [(canopy, parameter, value)]): the same model when nothing was due, else a recompiled one (the
    state layout is unchanged)."""
    due = [d for d in _due(model) if d[0] <= t + 1e-9]
    if not due:
        return model, []

    system = model.copy_system()
    forces = {f.name: f for f in system.forces}
    kf = _fill_crowding(model)
    done = []
    for _tt, f, what, k in due:
        g = forces[f.name]
        params = dict(g.params)
        if what == "reef_speed":
            v = float(_value(model, f"forces.{f.name}.airspeed", t, x, f.name))
            rv = [float(a) for a in (params.get("reef_speeds") or [])]
            rv += [0.0] * (k + 1 - len(rv))
            rv[k] = max(v, 1e-3)
            params["reef_speeds"] = rv
            done.append((f.name, f"reef_speeds[{k}]", rv[k]))
        elif t >= _first_fill_end(f.params) - 1e-9:  # already full (the leader itself): no slow-down
            params["crowding_fill_factor"] = 1.0
        else:
            crowd = _lag_crowding(model, t, x, f.name)
            params["crowding_fill_factor"] = 1.0 + kf * max(crowd, 0.0)
            params["crowding_fill_start"] = t - float(f.params["t_line_stretch"])
            done.append((f.name, "crowding_fill_factor", params["crowding_fill_factor"]))
        g.params = g.TABLE.resolve(params, item=g.name)
    return system.compile(), done
