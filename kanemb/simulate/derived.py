"""Derived channels computed from each recorded block of samples (cluster-level outputs).

`declare(model)` lists the extra series a model gets; `compute(model, data)` returns their values for a
block of rows, from the per-item series already split out of the rows (no extra RHS evaluations);
`extrema(model, tracked)` the extremes between samples that follow from their sources' (the
integration's extremes, kanemb.description.recording.fold_extrema).
"""

from __future__ import annotations

import numpy as np


def declare(model) -> list[tuple[str, tuple, str]]:
    """[(path, tail shape, unit)] of derived series for this model."""
    canopies = [f.name for f in model.forces if f.family == "parachute"]
    if len(canopies) < 2:
        return []
    out = [("/cluster/drag_efficiency", (), "-")]
    for i, a in enumerate(canopies):
        for b in canopies[i + 1 :]:
            out.append((f"/cluster/distance/{a}__{b}", (), "m"))
    if _risers(model):
        out.append(("/cluster/riser_tension_max", (), "N"))  # highest single-riser tension
    return out


def _risers(model) -> list[str]:
    """Spring forces that carry a canopy: a spring_damper with a canopy body at one end, or a
    joint_spring_damper on a joint whose child is a canopy body."""
    bodies = {f.params["body"] for f in model.forces if f.family == "parachute"}
    out = []
    for f in model.forces:
        if f.family == "spring_damper" and {f.params.get("body_a"), f.params.get("body_b")} & bodies:
            out.append(f.name)
        elif f.family == "joint_spring_damper":
            j = model.joint_info.get(f.params.get("joint"))
            if j is not None and j["child"] in bodies:
                out.append(f.name)
    return out


def compute(model, data: dict) -> dict:
    """Values of the declared series for one block; data maps series path -> (n, ...) arrays."""
    canopies = [f for f in model.forces if f.family == "parachute"]
    if len(canopies) < 2:
        return {}
    res = {}
    eff_num = 0.0
    eff_den = 0.0
    for f in canopies:
        cds = data[f"/forces/{f.name}/drag_area"]
        fac = data[f"/forces/{f.name}/factor"]
        eff_num = eff_num + cds
        eff_den = eff_den + np.where(fac > 0, cds / np.where(fac > 0, fac, 1.0), 0.0)
    res["/cluster/drag_efficiency"] = np.where(
        eff_den > 0, eff_num / np.where(eff_den > 0, eff_den, 1.0), np.nan
    )
    risers = _risers(model)
    if risers:
        res["/cluster/riser_tension_max"] = np.max(
            np.stack([data[f"/forces/{n}/tension"] for n in risers]), axis=0
        )
    pos = {f.name: data[f"/bodies/{f.params['body']}/position"] for f in canopies}
    names = [f.name for f in canopies]
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            res[f"/cluster/distance/{a}__{b}"] = np.linalg.norm(pos[a] - pos[b], axis=1)
    return res


def extrema(model, tracked: dict) -> dict:
    """Extremes of the derived series that follow exactly from the tracked extremes of their sources:
    the largest single-riser tension over the run is the largest of the risers' largest tensions
    (its smallest value does not follow from theirs and is left to the samples)."""
    risers = _risers(model) if len([f for f in model.forces if f.family == "parachute"]) >= 2 else []
    got = [tracked.get(f"/forces/{n}/tension") for n in risers]
    if not risers or any(g is None for g in got):
        return {}
    best = max(got, key=lambda g: g["max"][0])
    return {
        "/cluster/riser_tension_max": {"max": list(best["max"]), "time_of_max": list(best["time_of_max"])}
    }
