"""Event actions: they change the system between segments and map the state onto the new model.

The new model's description is a copy of the old one's with its own containers, sharing the items
(``model.copy_system(share_items=True)``); an action copies an item before it changes it (a force
whose parameter is set) or replaces it (the joints of a released body), so the old model's
description never changes. When the only changes are `set`s of force parameters, the new Model
re-packs those forces' families alone (`Model.with_forces`); a release or a removal compiles the new
description.
"""

from __future__ import annotations

import copy

import numpy as np

from kanemb.description.errors import ModelError, did_you_mean
from kanemb.description.joint import Joint
from kanemb.description.packing import parse_signal
from kanemb.kernels.rhs import evaluate
from kanemb.kernels.rotation import matrix_to_quat
from kanemb.simulate.sampling import signal_value


def apply_actions(model, ev, t, x, locked, active, sink):
    """Apply all actions of event `ev` at (t, x). Returns (model, x, locked, active, stop)."""
    stop = False
    system = None  # copied on the first action that changes the description
    structural = False  # a release or a removal: the tree changes, the new description is compiled
    set_forces: set[str] = set()
    x = x.copy()
    locked = locked.copy()
    released = {}
    for kind, val in ev.actions:
        if kind == "stop":
            stop = True
        elif kind in ("lock", "unlock"):
            us = model.u_slice(str(val))
            us0 = slice(us.start - model.nq, us.stop - model.nq)
            locked[us0] = 1 if kind == "lock" else 0
            if kind == "lock":
                x[us] = 0.0
        elif kind == "set":
            system = system or model.copy_system(share_items=True)
            for key, v in val.items():
                set_forces.add(_set_parameter(system, model, key, v, t, x, ev.name))
        elif kind == "release":
            system = system or model.copy_system(share_items=True)
            structural = True
            child = _child_of(model, str(val), ev.name)
            released[child] = _free_state(model, x, child)
            system.joints = [j for j in system.joints if j.child != child]
            p, q, v, w = released[child]
            system.add_joint(
                Joint(
                    f"{child}_free",
                    type="free",
                    parent="world",
                    child=child,
                    position=p,
                    orientation=q,
                    velocity=v,
                    angular_velocity=w,
                )
            )
        elif kind == "remove":
            system = system or model.copy_system(share_items=True)
            structural = True
            _remove_subtree(system, str(val), ev.name)
    if system is None:
        return model, x, locked, active, stop
    n_items = len(system.forces), len(system.events)
    _drop_dangling(system)
    if not structural and (len(system.forces), len(system.events)) == n_items:
        new = model.with_forces(system, sorted(set_forces))  # the same tree: re-pack those families
    else:
        new = system.compile()
    x_new = np.array(new.x0, dtype=float)
    locked_new = new.arrays.locked0.copy()
    for jn, j in new.joint_info.items():
        if jn in model.joint_info and model.joint_info[jn]["type"] == j["type"]:
            x_new[new.q_slice(jn)] = x[model.q_slice(jn)]
            x_new[new.u_slice(jn)] = x[model.u_slice(jn)]
            uo = model.joint_info[jn]["uadr"]
            locked_new[j["uadr"] : j["uadr"] + j["nu"]] = locked[uo : uo + j["nu"]]
    names_old = [e.name for e in model.events]
    active_new = np.array(
        [active[names_old.index(e.name)] if e.name in names_old else 1 for e in system.events], dtype=np.int64
    )
    return new, x_new, locked_new, active_new, stop


def _drop_dangling(system):
    """Forces on joints that no longer exist (e.g. the riser spring of a released canopy), and events
    whose signal names a body, joint or force that no longer exists, are dropped."""
    joints = {j.name for j in system.joints}
    system.forces = [f for f in system.forces if all(j in joints for j in f.joints())]
    known = {
        "bodies": set(system.bodies),
        "joints": {j.name for j in system.joints},
        "forces": {f.name for f in system.forces},
    }
    keep = []
    for e in system.events:
        parts = e.signal.split(".")
        if parts[0] in known and (len(parts) < 2 or parts[1] not in known[parts[0]]):
            continue
        keep.append(e)
    system.events = keep


def _child_of(model, name, evname):
    if name in model.body_link:
        return name
    if name in model.joint_info:
        return model.joint_info[name]["child"]
    raise ModelError(f"event '{evname}': release: unknown body or joint '{name}'")


def _free_state(model, x, body):
    """Inertial pose and velocity of a body's reference point, for a free joint that replaces its joints."""
    D = model.kinematics(x)
    k = model.body_link[body]
    R = D.R[k].copy()
    cm = model.bodies[body].cm
    arm = -R @ cm
    p = D.r[k] + arm
    v = D.v[k] + np.cross(D.w[k], arm)
    q = np.zeros(4)
    matrix_to_quat(R, q)
    w_body = R.T @ D.w[k]
    return p, q, v, w_body


def _remove_subtree(system, body, evname):
    if body not in system.bodies:
        raise ModelError(f"event '{evname}': remove: unknown body '{body}'")
    gone = {body}
    changed = True
    while changed:
        changed = False
        for j in system.joints:
            if j.parent in gone and j.child not in gone:
                gone.add(j.child)
                changed = True
    for b in gone:
        del system.bodies[b]
    system.joints = [j for j in system.joints if j.child not in gone]
    system.forces = [f for f in system.forces if not (set(f.bodies()) & gone)]


def _set_parameter(system, model, key, value, t, x, evname):
    parts = key.split(".")
    if len(parts) != 3 or parts[0] != "forces":
        raise ModelError(f"event '{evname}': set: keys must be forces.<force>.<parameter> (got {key!r})")
    _, fname, pname = parts
    forces = {f.name: f for f in system.forces}
    if fname not in forces:
        raise ModelError(f"event '{evname}': set: unknown force '{fname}'{did_you_mean(fname, forces)}")
    f = forces[fname]
    if pname not in f.TABLE.names():
        raise ModelError(
            f"event '{evname}': set: force '{fname}' has no parameter '{pname}'{did_you_mean(pname, f.TABLE.names())}"
        )
    v = _value(model, value, t, x, evname)
    new_params = dict(f.params)
    new_params[pname] = v
    g = copy.copy(f)  # the old model's force stays as it was
    g.params = f.TABLE.resolve(new_params, item=f.name)
    system.forces = [g if h is f else h for h in system.forces]
    return fname


def _value(model, value, t, x, evname):
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, bool):
        return value
    if value == "time":
        return float(t)
    if isinstance(value, str):
        try:
            kind, a, b, c = parse_signal(
                value, model.body_link, model.joint_info, model.force_index, model.nq
            )
        except ModelError as e:
            if value == "time" or value.strip().split(".", 1)[0] in ("bodies", "joints", "forces"):
                raise ModelError(f"event '{evname}': set: {e.message}") from None
            return value  # a plain string parameter (e.g. a name)
        D = model.make_data()
        evaluate(t, x, model.arrays, D)
        return float(signal_value(model.arrays, D, kind, a, b, c, t, x))
    return value
