"""A System description packed into the flat arrays of a Model (the description layer: no numba).

`pack_system` turns the tree into a list of links in topological order, one per joint (a body with
several joints in series owns the last link of its chain; the others are massless intermediate
frames), packs every force family through its record's `pack`, the events' signals and the initial
state, and finds every error a compile finds. `kanemb.model.compile.compile_system` wraps the result
in a `Model`; `kanemb check` and the model-file loader check a file with `pack_system` alone, so
checking imports no kernel.

>>> import kanemb as kb
>>> s = kb.System("ball")
>>> s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.1, 0.1]))
>>> s.add_joint(kb.Joint("free", type="free", parent="world", child="ball", velocity=[0, 0, 10.0]))
>>> p = pack_system(s)
>>> p.nq, p.nu, p.x0[7:].tolist()
(7, 6, [0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
"""

from __future__ import annotations

import re
from collections import namedtuple

import numpy as np

from kanemb.description.environment_array import pack_environment
from kanemb.description.errors import ModelError, did_you_mean
from kanemb.description.joint import JOINT_TYPE_CODE
from kanemb.description.rotations import rotation_matrix
from kanemb.description.solver_paths import choose_path
from kanemb.forces.base import CompileContext
from kanemb.forces.registry import FAMILIES, OUTPUT_SLOT

_LINK_FIELDS = (
    "nq nu link_parent link_type link_qadr link_uadr link_nq link_nu link_sp link_Rpf link_sc link_Rcf "
    "link_frames_eye link_ax1 link_ax2 link_mass link_inertia link_body link_has_added sup_ptr "
    "sup_idx locked0 env qgain "
    "dyn_path"
)
_FORCE_FIELDS = " ".join(name for fam in FAMILIES for name in fam.arrays)
_EVENT_FIELDS = "ev_kind ev_a ev_b ev_c ev_thr ev_dir"
_OUTPUT_FIELDS = "out_links"
ModelArrays = namedtuple("ModelArrays", f"{_LINK_FIELDS} {_FORCE_FIELDS} {_EVENT_FIELDS} {_OUTPUT_FIELDS}")


class PackedSystem:
    """What `pack_system` returns: the description it came from (`system`), the `ModelArrays`, the
    body names in topological order, the link of each body, the address record of each joint, the
    (family, row, force) of each force, the link records, the initial state and the Python loads.
    The names read like a Model's (`body_names`, `joint_info`, `nq`, `nu`, `forces`, `solver`,
    `output`), so the settings checks and the recorded row layout (kanemb.description.recording)
    read either."""

    def __init__(self, system, arrays, order, body_link, joint_info, force_index, links, x0, python_loads):
        self.system = system
        self.arrays = arrays
        self.body_names = list(order)
        self.body_link = body_link
        self.joint_info = joint_info
        self.force_index = force_index
        self.links = links
        self.x0 = x0
        self.python_loads = python_loads
        self.nq = int(arrays.nq)
        self.nu = int(arrays.nu)

    # the description's items and settings, read through the packed system (and through a Model,
    # which is one: settings changed on the system after packing still apply)
    @property
    def name(self) -> str:
        """The system's name."""
        return self.system.name

    @property
    def forces(self) -> list:
        """The force descriptions (each family packs its own in this order)."""
        return self.system.forces

    @property
    def events(self) -> list:
        """The Event descriptions, in the order of the packed event arrays."""
        return self.system.events

    @property
    def bodies(self) -> dict:
        """Body descriptions by name."""
        return self.system.bodies

    @property
    def solver(self) -> dict:
        """Solver settings (SOLVER_TABLE)."""
        return self.system.solver

    @property
    def output(self) -> dict:
        """Output settings (OUTPUT_TABLE)."""
        return self.system.output


def pack_system(system, tabulate: bool = True) -> PackedSystem:
    """System -> the packed arrays and the names that map them back (no numba); raises ModelError
    naming the offending item. `kanemb.model.compile.compile_system` makes a Model of the result.
    tabulate=False, for a check that never evaluates the arrays: the standard atmosphere is not
    tabulated (see `pack_environment`); the errors are the same."""
    order = system.topology()
    bodies = system.bodies
    by_child: dict[str, list] = {}
    for j in system.joints:
        by_child.setdefault(j.child, []).append(j)

    links = []  # dicts
    body_link: dict[str, int] = {}
    joint_info: dict[str, dict] = {}
    qadr = uadr = 0
    for bname in order:
        body = bodies[bname]
        chain = by_child[bname]
        for pos, j in enumerate(chain):
            first, last = pos == 0, pos == len(chain) - 1
            if first:
                parent = -1 if j.parent == "world" else body_link[j.parent]
                if j.parent == "world":
                    sp = _world_point(j)
                else:
                    pb = bodies[j.parent]
                    sp = _joint_point(pb, j.parent_point, j, "parent_point") - pb.cm
                Rpf = rotation_matrix(j.parent_orientation)
            else:
                parent = len(links) - 1
                sp = np.zeros(3)
                Rpf = np.eye(3)
            if last:
                sc = _joint_point(body, j.child_point, j, "child_point") - body.cm
                Rcf = rotation_matrix(j.child_orientation)
                mass, inertia, bidx = body.mass, body.inertia, order.index(bname)
            else:
                sc, Rcf, mass, inertia, bidx = np.zeros(3), np.eye(3), 0.0, np.zeros((3, 3)), -1
            ax1 = j.axis
            ax2 = j.axis2
            if j.type == "universal":
                ax1, ax2 = j.axis, j.axis2
            links.append(
                dict(
                    parent=parent,
                    type=JOINT_TYPE_CODE[j.type],
                    qadr=qadr,
                    uadr=uadr,
                    nq=j.nq,
                    nu=j.nu,
                    sp=sp,
                    Rpf=Rpf,
                    sc=sc,
                    Rcf=Rcf,
                    ax1=ax1,
                    ax2=ax2,
                    mass=mass,
                    inertia=inertia,
                    body=bidx,
                    joint=j,
                )
            )
            joint_info[j.name] = dict(
                type=j.type,
                qadr=qadr,
                uadr=uadr,
                nq=j.nq,
                nu=j.nu,
                link=len(links) - 1,
                parent=j.parent,
                child=j.child,
                names=j.coordinate_names,
                joint=j,
            )
            qadr += j.nq
            uadr += j.nu
        body_link[bname] = len(links) - 1
    nq, nu = qadr, uadr
    nl = len(links)

    # support: the speeds each link's motion depends on (ancestors' joints and its own)
    sup = []
    for L in links:
        s = list(sup[L["parent"]]) if L["parent"] >= 0 else []
        s += list(range(L["uadr"], L["uadr"] + L["nu"]))
        sup.append(sorted(s))
    sup_ptr = np.zeros(nl + 1, dtype=np.int64)
    for k in range(nl):
        sup_ptr[k + 1] = sup_ptr[k] + len(sup[k])
    sup_idx = np.array([c for s in sup for c in s], dtype=np.int64) if nu else np.zeros(0, dtype=np.int64)

    locked0 = np.zeros(nu, dtype=np.int64)
    for L in links:
        if L["joint"].locked:
            locked0[L["uadr"] : L["uadr"] + L["nu"]] = 1

    arr = dict(
        nq=np.int64(nq),
        nu=np.int64(nu),
        link_parent=np.array([L["parent"] for L in links], dtype=np.int64),
        link_type=np.array([L["type"] for L in links], dtype=np.int64),
        link_qadr=np.array([L["qadr"] for L in links], dtype=np.int64),
        link_uadr=np.array([L["uadr"] for L in links], dtype=np.int64),
        link_nq=np.array([L["nq"] for L in links], dtype=np.int64),
        link_nu=np.array([L["nu"] for L in links], dtype=np.int64),
        link_sp=np.array([L["sp"] for L in links], dtype=float).reshape(nl, 3),
        link_Rpf=np.array([L["Rpf"] for L in links], dtype=float).reshape(nl, 3, 3),
        link_sc=np.array([L["sc"] for L in links], dtype=float).reshape(nl, 3),
        link_Rcf=np.array([L["Rcf"] for L in links], dtype=float).reshape(nl, 3, 3),
        # per link: the parent-side and the child-side joint frames are the identity (kinematics
        # then skips their products: most joints are not rotated against their bodies)
        link_frames_eye=np.array(
            [[np.array_equal(L["Rpf"], np.eye(3)), np.array_equal(L["Rcf"], np.eye(3))] for L in links],
            dtype=np.bool_,
        ).reshape(nl, 2),
        link_ax1=np.array([L["ax1"] for L in links], dtype=float).reshape(nl, 3),
        link_ax2=np.array([L["ax2"] for L in links], dtype=float).reshape(nl, 3),
        link_mass=np.array([L["mass"] for L in links], dtype=float),
        link_inertia=np.array([L["inertia"] for L in links], dtype=float).reshape(nl, 3, 3),
        link_body=np.array([L["body"] for L in links], dtype=np.int64),
        link_has_added=np.zeros(nl, dtype=np.bool_),
        sup_ptr=sup_ptr,
        sup_idx=sup_idx,
        locked0=locked0,
    )
    env = system.environment
    try:
        arr["env"] = pack_environment(env["gravity"], env["atmosphere"], env["wind"], tabulate)
    except ModelError:  # already names the item; ModelError is a ValueError, keep it from being re-wrapped
        raise
    except (KeyError, TypeError, ValueError) as e:
        raise ModelError(f"environment: {e}") from None
    arr["qgain"] = float(system.solver["quaternion_gain"])
    arr["dyn_path"] = choose_path(system.solver["dynamics"], sup_ptr, arr["link_nu"], nu)

    ctx = CompileContext(bodies, body_link, joint_info)
    force_index = {}
    for fam in FAMILIES:
        mine = [f for f in system.forces if f.family in fam.names]
        packed = fam.pack(mine, ctx)
        arr.update(packed)
        for row, f in enumerate(mine):
            force_index[f.name] = (fam, row, f)
        for k in fam.added_mass_links(packed):
            arr["link_has_added"][k] = True
    unknown = [f for f in system.forces if f.name not in force_index]
    if unknown:
        raise ModelError(f"force '{unknown[0].name}': unknown force family '{unknown[0].family}'")

    arr.update(_pack_events(system, body_link, joint_info, force_index, arr))
    arr["out_links"] = np.array([body_link[b] for b in order], dtype=np.int64)
    arrays = ModelArrays(**arr)
    x0 = initial_state(links, nq, nu)
    pyl = []
    for fam in FAMILIES:
        if fam.python_loads is not None:
            pyl += fam.python_loads([f for f in system.forces if f.family in fam.names], ctx)
    return PackedSystem(system, arrays, order, body_link, joint_info, force_index, links, x0, pyl)


def repack_forces(packed: PackedSystem, system, names) -> PackedSystem | None:
    """`packed` with the forces `names` taken from `system` and their families packed anew, for a
    `system` that is `packed.system` with only those forces' parameters changed (an event's `set`):
    the arrays of every other family, the links, the events and the initial state are kept. The
    result is the PackedSystem `pack_system(system)` returns (the same arrays, the same names);
    None when that cannot be told without a full packing (the forces differ in names, families or
    order, a family evaluates loads in Python, or its pack returns arrays that are not its own).

    >>> import copy
    >>> import kanemb as kb
    >>> s = kb.System("ball")
    >>> s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.1, 0.1]))
    >>> s.add_joint(kb.Joint("free", type="free", parent="world", child="ball"))
    >>> s.add_force(kb.forces.Drag("drag", body="ball", cds=0.5))
    >>> p = pack_system(s)
    >>> s2 = copy.copy(s); s2.forces = [copy.copy(s.forces[0])]
    >>> s2.forces[0].params = dict(s.forces[0].params, cds=0.8)
    >>> q = repack_forces(p, s2, ["drag"])
    >>> q.arrays.dr_P.tolist() == pack_system(s2).arrays.dr_P.tolist(), float(q.arrays.dr_P[0, 3])
    (True, 0.8)
    """
    old, new = packed.system.forces, system.forces
    if len(old) != len(new) or any(a.name != b.name or a.family != b.family for a, b in zip(old, new)):
        return None
    changed = {packed.force_index[n][0].name for n in names}
    ctx = CompileContext(system.bodies, packed.body_link, packed.joint_info)
    update: dict = {}
    force_index = dict(packed.force_index)
    has_added = np.zeros_like(packed.arrays.link_has_added)
    for fam in FAMILIES:
        if fam.name in changed:
            if fam.python_loads is not None:
                return None
            mine = [f for f in new if f.family in fam.names]
            fam_arrays = fam.pack(mine, ctx)
            if not set(fam_arrays) <= set(fam.arrays):
                return None
            update.update(fam_arrays)
            for row, f in enumerate(mine):
                force_index[f.name] = (fam, row, f)
        else:
            fam_arrays = {k: getattr(packed.arrays, k) for k in fam.arrays}
        for k in fam.added_mass_links(fam_arrays):
            has_added[k] = True
    update["link_has_added"] = has_added
    return PackedSystem(
        system,
        packed.arrays._replace(**update),
        packed.body_names,
        packed.body_link,
        packed.joint_info,
        force_index,
        packed.links,
        packed.x0,
        packed.python_loads,
    )


def _world_point(j):
    if isinstance(j.parent_point, str):
        if j.parent_point == "origin":
            return np.zeros(3)
        raise ModelError(
            f"joint '{j.name}': parent 'world' has no named points; give parent_point as [x, y, z] in m"
        )
    a = np.asarray(j.parent_point, dtype=float)
    if a.shape != (3,):
        raise ModelError(f"joint '{j.name}': parent_point must be [x, y, z] in m (got {j.parent_point!r})")
    return a


def _joint_point(body, ref, j, key):
    try:
        return body.point(ref)
    except ModelError as e:
        raise ModelError(f"joint '{j.name}': {key}: {e.message}") from None


def initial_state(links, nq, nu) -> np.ndarray:
    """x0 = [q; u] from each joint's initial values (joint conventions, docs/architecture.md)."""
    x = np.zeros(nq + nu)
    for L in links:
        j = L["joint"]
        qa, ua = L["qadr"], nq + L["uadr"]
        ini = j.initial
        if j.type in ("free", "ball"):
            quat = ini["orientation"]
            w = np.asarray(ini["angular_velocity"], dtype=float)
            if ini["angular_velocity_axes"] == "parent":
                w = rotation_matrix(quat).T @ w
            if j.type == "free":
                x[qa : qa + 3] = ini["position"]
                x[qa + 3 : qa + 7] = quat
                x[ua : ua + 3] = ini["velocity"]
                x[ua + 3 : ua + 6] = w
            else:
                x[qa : qa + 4] = quat
                x[ua : ua + 3] = w
        elif j.nq:
            if ini["q"] is not None:
                x[qa : qa + j.nq] = ini["q"]
            if ini["u"] is not None:
                x[ua : ua + j.nu] = ini["u"]
    return x


SIGNAL_KINDS = {
    "time": 0,
    "position": 1,
    "velocity": 2,
    "speed": 3,
    "state": 4,
    "force": 5,
    "angular_velocity": 6,
}


def parse_signal(sig: str, body_link, joint_info, force_index, nq):
    """Signal string -> (kind, a, b, c) for the event kernel; raises ModelError with what is allowed.
    A force channel is (5, output slot, instance row, column) with the slot from
    kanemb.forces.registry.OUTPUT_SLOT: addressed by the family's output, never by position."""
    if sig == "time":
        return 0, 0, 0, 0
    m = re.match(r"^(bodies|joints|forces)\.([\w\-]+)\.(\w+)(?:\[(\d+)\])?$", sig)
    if not m:
        raise ModelError(
            f"signal '{sig}': expected time, bodies.<body>.<position|velocity|angular_velocity>[i], bodies.<body>.altitude, "
            "bodies.<body>.speed, joints.<joint>.<q|u>[i] or forces.<force>.<channel>[i]"
        )
    group, name, what, idx = m.group(1), m.group(2), m.group(3), m.group(4)
    i = int(idx) if idx is not None else 0
    if group == "bodies":
        if name not in body_link:
            raise ModelError(f"signal '{sig}': unknown body '{name}'{did_you_mean(name, body_link)}")
        k = body_link[name]
        if what == "altitude":
            return 1, k, 2, 0
        if what == "speed":
            return 3, k, 0, 0
        if what in ("position", "velocity", "angular_velocity"):
            if idx is None or i > 2:
                raise ModelError(f"signal '{sig}': {what} needs a component [0], [1] or [2]")
            return {"position": 1, "velocity": 2, "angular_velocity": 6}[what], k, i, 0
        raise ModelError(
            f"signal '{sig}': bodies have position[i], velocity[i], angular_velocity[i], altitude, speed"
        )
    if group == "joints":
        if name not in joint_info:
            raise ModelError(f"signal '{sig}': unknown joint '{name}'{did_you_mean(name, joint_info)}")
        j = joint_info[name]
        if what == "q" and i < j["nq"]:
            return 4, j["qadr"] + i, 0, 0
        if what == "u" and i < j["nu"]:
            return 4, nq + j["uadr"] + i, 0, 0
        raise ModelError(f"signal '{sig}': joint '{name}' has q[0..{j['nq'] - 1}] and u[0..{j['nu'] - 1}]")
    if name not in force_index:
        raise ModelError(f"signal '{sig}': unknown force '{name}'{did_you_mean(name, force_index)}")
    fam, row, f = force_index[name]
    for ch in fam.channels:
        if ch.name == what:
            if i >= ch.size:
                raise ModelError(f"signal '{sig}': channel '{what}' has {ch.size} component(s)")
            out, col = fam.channel_slot(what)
            return 5, OUTPUT_SLOT[out.field], row, col + i
    names = [c.name for c in fam.channels]
    if not names:
        raise ModelError(f"signal '{sig}': force '{name}' ({fam.name}) records no channels")
    raise ModelError(
        f"signal '{sig}': force '{name}' has channels {', '.join(names)}{did_you_mean(what, names)}"
    )


def _pack_events(system, body_link, joint_info, force_index, arr):
    n = len(system.events)
    kind = np.zeros(n, dtype=np.int64)
    a = np.zeros(n, dtype=np.int64)
    b = np.zeros(n, dtype=np.int64)
    c = np.zeros(n, dtype=np.int64)
    thr = np.zeros(n)
    dr = np.zeros(n, dtype=np.int64)
    nq = int(arr["nq"])
    for i, e in enumerate(system.events):
        try:
            kind[i], a[i], b[i], c[i] = parse_signal(e.signal, body_link, joint_info, force_index, nq)
        except ModelError as err:
            raise ModelError(f"event '{e.name}': {err.message}") from None
        thr[i] = e.threshold
        dr[i] = e.direction
    return dict(ev_kind=kind, ev_a=a, ev_b=b, ev_c=c, ev_thr=thr, ev_dir=dr)
