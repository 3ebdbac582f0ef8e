"""Results file -> scene data for the playback viewer.

Everything here is a pure function of the data read from a results file (see
``docs/results-format.md``); nothing imports viser, so the mapping is unit
tested without a browser and reused by both the live server and the HTML
export.

Conventions (same as the results contract):

* inertial frame z up, x/y horizontal, SI units (m, s, N, rad);
* quaternions scalar first ``(w, x, y, z)``, mapping body-axes components to
  inertial components: ``v_inertial = R(q) @ v_body``;
* NaN samples mean "body removed / force not existing yet": such items are
  hidden, never drawn at a bogus place.

Canopy geometry: the mesh is a gored dome whose skirt (hem) has the projected
diameter recorded in the parachute force's ``diameter`` channel.  Its symmetry
axis is the body axis given by the visual's ``axis`` (default ``z``), pointing
from the skirt to the apex.  The body origin (its CM, including the enclosed
air) sits :data:`CANOPY_CM_FRACTION` of the canopy height above the skirt,
which is the centroid height of a solid hemisphere.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

#: Fraction of canopy height between the skirt plane and the canopy body
#: origin (3/8 is the centroid of a solid hemisphere, a fair stand-in for the
#: CM of canopy fabric plus enclosed air).
CANOPY_CM_FRACTION = 0.375
#: Projected / nominal diameter of a fully open canopy, only used when a
#: canopy has a visual but no recorded ``diameter`` channel.
PROJECTED_TO_NOMINAL = 0.7
#: Smallest drawn skirt diameter as a fraction of the largest recorded one:
#: a packed canopy (diameter ~ 0) would otherwise collapse to a degenerate
#: line mesh with undefined normals.
MIN_DIAMETER_FRACTION = 0.02
#: Colour of slack (tension <= 0) two-point forces, RGB 0..1.
SLACK_COLOR = (0.62, 0.62, 0.62)
#: Colour of suspension lines drawn from the skirt to the confluence.
SUSPENSION_COLOR = (0.85, 0.85, 0.80)
#: Number of sub-segments a two-point force is split into; slack forces show
#: every other half sub-segment, which reads as a dashed line.
DASHES = 12
#: Anchors of the tension colour map, low -> high tension (RGB 0..1).  A
#: blue -> cyan -> yellow -> red ramp: monotone in lightness up to yellow and
#: distinct from the slack grey at every value.
TENSION_COLORMAP = np.array(
    [
        [0.15, 0.30, 0.95],
        [0.05, 0.75, 0.85],
        [0.95, 0.85, 0.10],
        [0.90, 0.15, 0.10],
    ]
)
#: Per-file colours (RGB 0..1) used for trails, plot series and, with several
#: files, body tints.  Chosen to be distinguishable on a white background.
FILE_PALETTE = (
    (0.12, 0.47, 0.71),
    (0.85, 0.33, 0.10),
    (0.17, 0.63, 0.17),
    (0.58, 0.40, 0.74),
    (0.55, 0.34, 0.29),
    (0.89, 0.47, 0.76),
    (0.50, 0.50, 0.50),
    (0.74, 0.74, 0.13),
    (0.09, 0.75, 0.81),
)
#: Default body colours by role when the visual has no ``color``.
ROLE_COLORS = {
    "payload": (0.80, 0.55, 0.20),
    "riser": (0.30, 0.30, 0.30),
    "canopy": (0.92, 0.30, 0.22),
    "other": (0.55, 0.60, 0.70),
}
#: Seconds of wind travel represented by the wind arrow: arrow length [m] =
#: wind speed [m/s] * this.
WIND_ARROW_SECONDS = 1.0


# --------------------------------------------------------------------------
# Data read from a results file
# --------------------------------------------------------------------------


@dataclasses.dataclass
class BodyTrack:
    """Time history of one body.

    Attributes:
        name: body name (group name under ``/bodies``).
        role: ``payload``, ``riser``, ``canopy`` or ``other``.
        visual: parsed ``visual`` attribute (dict; ``{}`` if absent).
        position: (N, 3) CM position, inertial [m].
        orientation: (N, 4) quaternion w, x, y, z body -> inertial [-].
        velocity: (N, 3) CM velocity, inertial [m/s], or None if not recorded.
        cm: (3,) CM in body axes from the body's reference point [m] (group
            attribute ``cm``), or None.
    """

    name: str
    role: str
    visual: dict
    position: np.ndarray
    orientation: np.ndarray
    velocity: np.ndarray | None
    cm: np.ndarray | None = None


@dataclasses.dataclass
class TwoPointTrack:
    """A two-point force (spring, riser): a line from ``point_a`` to ``point_b``.

    Attributes:
        name: force name.
        point_a, point_b: (N, 3) end points, inertial [m].
        tension: (N,) tension [N]; ``<= 0`` means slack, NaN means absent.
        bodies: the ``bodies`` group attribute (``[body_a, body_b]``), may be empty.
        from_body: for a riser *body* drawn as a line (:func:`riser_body_lines`),
            its name; such a line is present wherever its points are finite and
            reads slack where its tension is unknown (NaN).
        peak: ``(tension [N], time [s])`` of the largest tension the
            integration reached, between samples too
            (:meth:`kanemb.results.reader.Results.extreme`), or None.
    """

    name: str
    point_a: np.ndarray
    point_b: np.ndarray
    tension: np.ndarray
    bodies: list[str]
    from_body: str | None = None
    peak: tuple[float, float] | None = None


@dataclasses.dataclass
class ParachuteTrack:
    """A parachute force model attached to a canopy body.

    Attributes:
        name: force name.
        body: canopy body name (attribute ``body``).
        diameter: (N,) projected diameter [m].
        angle_of_attack: (N,) [rad] or None.
    """

    name: str
    body: str
    diameter: np.ndarray
    angle_of_attack: np.ndarray | None


@dataclasses.dataclass(frozen=True)
class Event:
    """One fired event.

    Attributes:
        time: event time [s].
        name: event name, e.g. ``line_stretch``.
        detail: free text from the file.
        file_index: index of the file in the viewer's file list.
        file_label: short label of that file.
    """

    time: float
    name: str
    detail: str
    file_index: int = 0
    file_label: str = ""

    @property
    def label(self) -> str:
        """Human-readable one-line label (unique enough for a dropdown)."""
        who = f" [{self.file_label}]" if self.file_label else ""
        det = f" ({self.detail})" if self.detail else ""
        return f"{self.time:.3f} s  {self.name}{det}{who}"


@dataclasses.dataclass
class Results:
    """Everything the viewer needs from one results file, held in memory.

    Attributes:
        path: file path.
        label: short label (file stem unless given).
        time: (N,) sample times [s].
        bodies: body tracks by name, in file order.
        two_point: two-point force tracks.
        parachutes: parachute force tracks.
        events: events in file order (``file_index`` 0; re-labelled by
            :func:`collect_events`).
        wind: (N, 3) wind at the first root body [m/s] or None.
        status: root attribute ``status`` (``complete``, ``running``, ...).
        attrs: other root attributes (strings).
        riser_lines: riser bodies without a shape, as lines
            (:func:`riser_body_lines`); drawn like two-point forces, not plotted.
        channels: every recorded series as scalar channels,
            ``{spec: (values (N,), units)}`` (:func:`scalar_channels`).
    """

    path: Path
    label: str
    time: np.ndarray
    bodies: dict[str, BodyTrack]
    two_point: list[TwoPointTrack]
    parachutes: list[ParachuteTrack]
    events: list[Event]
    wind: np.ndarray | None
    status: str
    attrs: dict
    riser_lines: list[TwoPointTrack] = dataclasses.field(default_factory=list)
    channels: dict[str, tuple[np.ndarray, str]] = dataclasses.field(default_factory=dict)

    @property
    def payload(self) -> BodyTrack | None:
        """The first body with role ``payload`` (else the first body, else None)."""
        for body in self.bodies.values():
            if body.role == "payload":
                return body
        return next(iter(self.bodies.values()), None)

    @property
    def canopies(self) -> list[BodyTrack]:
        """Bodies with role ``canopy`` or a canopy visual, in file order."""
        return [b for b in self.bodies.values() if b.role == "canopy" or b.visual.get("shape") == "canopy"]


def _str_list(value) -> list[str]:
    if value is None:
        return []
    if isinstance(value, str):
        # A JSON list stored as a string is accepted as well as an HDF5 array.
        try:
            parsed = json.loads(value)
            if isinstance(parsed, list):
                return [str(v) for v in parsed]
        except ValueError:
            pass
        return [value]
    return [str(v) for v in np.atleast_1d(value)]


#: Column names given to 3-column series in :attr:`Results.channels`
#: (besides the row-wise ``norm``).
_XYZ = ("x", "y", "z")


def scalar_channels(reader) -> dict[str, tuple[np.ndarray, str]]:
    """Every recorded time series of an open results file as scalar channels.

    Keys are channel specs of :meth:`kanemb.results.reader.Results.channel`:
    a scalar series by its path (``forces/riser/tension``), a 3-column series
    by component (``bodies/payload/position[z]``) and its magnitude
    (``...[norm]``), other multi-column series by column index, and the
    per-body aliases (``bodies/payload/altitude``, ``speed``,
    ``descent_rate``).  Quaternions (4 columns) are left out: they are drawn,
    not plotted.

    Returns:
        ``{spec: (values (N,), units)}``, in the reader's sorted order.
    """
    out: dict[str, tuple[np.ndarray, str]] = {}
    for path in reader.channels(aliases=True):
        if path == "time":
            continue
        values, units = reader.channel(path)
        values = np.asarray(values, dtype=float)
        if values.ndim == 1:
            out[path] = (values, str(units))
            continue
        ncol = values.shape[1]
        if ncol == 4:
            continue
        cols = _XYZ if ncol == 3 else tuple(str(c) for c in range(ncol))
        for c, name in enumerate(cols):
            u = units if isinstance(units, str) else units[c]
            out[f"{path}[{name}]"] = (values[:, c], str(u))
        if ncol == 3:
            u = units if isinstance(units, str) else units[0]
            out[f"{path}[norm]"] = (np.sqrt(np.sum(values * values, axis=1)), str(u))
    return out


def load_results(path: str | Path, label: str | None = None) -> Results:
    """Read one results file into memory through :func:`kanemb.results.reader.open_results`.

    The reader opens complete, interrupted and still-running (SWMR) files
    and cuts every series to the rows all of them have, so frame ``i``
    means the same time everywhere.  The file is closed on return (a
    writer may replace it while it is viewed).

    Args:
        path: results file (HDF5, ``docs/results-format.md`` layout).
        label: short label for legends; default the file stem.

    Returns:
        A :class:`Results`.
    """
    from kanemb.results.reader import open_results

    path = Path(path)
    with open_results(path) as reader:
        return from_reader(reader, path=path, label=label)


def _peak(reader, spec: str) -> tuple[float, float] | None:
    value, when = reader.extreme(spec, "max")
    return (float(value), float(when)) if np.isfinite(value) else None


def from_reader(reader, path: str | Path | None = None, label: str | None = None) -> Results:
    """Build viewer :class:`Results` from an open :class:`kanemb.results.reader.Results`.

    Also works on in-memory results (``Results.from_arrays``), which the
    tests use to build exact cases.  Arrays are copied, so the reader may be
    closed afterwards.
    """
    path = Path(path if path is not None else reader.path)
    time = np.array(reader.time, dtype=float)
    n = len(time)

    def arr(a, default=None):
        return default if a is None else np.array(a, dtype=float)

    bodies: dict[str, BodyTrack] = {}
    for name in reader.body_names:
        bd = reader.body(name)
        try:
            visual = bd.visual or {}
        except ValueError:  # a visual attribute that is not JSON: draw a default shape
            visual = {}
        cm = bd.attrs.get("cm")
        try:
            cm = np.asarray(cm, dtype=float).reshape(3) if cm is not None else None
        except (TypeError, ValueError):
            cm = None
        bodies[name] = BodyTrack(
            name=name,
            role=str(bd.attrs.get("role", "other")),
            visual=visual if isinstance(visual, dict) else {},
            position=arr(bd.position, np.full((n, 3), np.nan)),
            orientation=arr(bd.orientation, np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))),
            velocity=arr(bd.velocity),
            cm=cm,
        )

    two_point: list[TwoPointTrack] = []
    parachutes: list[ParachuteTrack] = []
    for name in reader.force_names:
        fd = reader.force(name)
        chans = set(fd)
        # Families are identified by their channels, not by the `family`
        # attribute, so new force models that record the same channels are
        # drawn without viewer changes.
        if {"point_a", "point_b", "tension"} <= chans:
            two_point.append(
                TwoPointTrack(
                    name=name,
                    point_a=arr(fd["point_a"]),
                    point_b=arr(fd["point_b"]),
                    tension=arr(fd["tension"]),
                    bodies=_str_list(fd.attrs.get("bodies")),
                    peak=_peak(reader, f"forces/{name}/tension"),
                )
            )
        if "diameter" in chans:
            body = fd.attrs.get("body")
            if body is None:
                bl = _str_list(fd.attrs.get("bodies"))
                body = bl[0] if bl else ""
            parachutes.append(
                ParachuteTrack(
                    name=name,
                    body=str(body),
                    diameter=arr(fd["diameter"]),
                    angle_of_attack=arr(fd["angle_of_attack"]) if "angle_of_attack" in chans else None,
                )
            )

    wind = None
    if "environment/wind" in reader.channels():
        wind = arr(reader.channel("environment/wind")[0])

    events = [Event(time=float(t), name=str(nm), detail=str(det)) for t, nm, det in reader.events]
    attrs = {k: v if isinstance(v, str) else str(v) for k, v in reader.attrs.items()}

    return Results(
        path=path,
        label=label or path.stem,
        time=time,
        bodies=bodies,
        two_point=two_point,
        parachutes=parachutes,
        events=events,
        wind=wind,
        status=str(attrs.get("status", "unknown")),
        attrs=attrs,
        riser_lines=riser_body_lines(bodies, two_point),
        channels=scalar_channels(reader),
    )


def riser_body_lines(bodies: dict[str, BodyTrack], two_point: Sequence[TwoPointTrack]) -> list[TwoPointTrack]:
    """Riser bodies without a shape, as lines for drawing.

    A PRPS riser is a rigid body (role ``riser``, empty visual) whose
    reference point is its attachment and whose CM is half way along it, so
    it spans from ``position - R cm`` to ``position + R cm``.  The tension
    drawn is that of the two-point force with an end at the riser's far end
    (within 5 % of the riser length, 0.25 m at least, as a median over the
    record): a riser spring between the riser end and the canopy records a
    segment of a few mm, which alone would show no riser at all.  Without
    such a force the tension is NaN and the line reads slack.
    """
    out = []
    for b in bodies.values():
        if b.role != "riser" or "shape" in b.visual or b.cm is None:
            continue
        half = float(np.linalg.norm(b.cm))
        if half <= 0:
            continue
        arm = np.einsum("nij,j->ni", rotation_matrices(_safe_quat(b.orientation)), b.cm)
        a, e = b.position - arm, b.position + arm
        tension = np.full(len(b.position), np.nan)
        best = max(0.05 * 2.0 * half, 0.25)
        for tp in two_point:
            for end in (tp.point_a, tp.point_b):
                d = np.linalg.norm(end - e, axis=1)
                d = d[np.isfinite(d)]
                if d.size and float(np.median(d)) < best:
                    best, tension = float(np.median(d)), tp.tension
        out.append(
            TwoPointTrack(name=b.name, point_a=a, point_b=e, tension=tension, bodies=[], from_body=b.name)
        )
    return out


def _safe_quat(q: np.ndarray) -> np.ndarray:
    """Quaternions with NaN / zero rows replaced by identity (their results
    are masked by the NaN positions anyway)."""
    q = np.array(q, dtype=float)
    bad = ~np.all(np.isfinite(q), axis=1) | (np.linalg.norm(np.nan_to_num(q), axis=1) == 0)
    q[bad] = [1.0, 0.0, 0.0, 0.0]
    return q


# --------------------------------------------------------------------------
# Kinematics
# --------------------------------------------------------------------------


def rotation_matrices(q) -> np.ndarray:
    """Rotation matrices (body -> inertial) of scalar-first quaternions.

    Each one is :func:`kanemb.kernels.rotation.quat_to_matrix` (which
    normalises the quaternion: recorded ones drift by integration error), so
    the viewer draws with the engine's own convention.

    Args:
        q: (..., 4) quaternions ``(w, x, y, z)`` [-], none zero or NaN
            (see :func:`_safe_quat`).

    Returns:
        (..., 3, 3) matrices.

    >>> import numpy as np
    >>> R = rotation_matrices([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
    >>> np.round(R @ [1.0, 0.0, 0.0], 12).tolist()  # 90 deg about z: x -> y
    [0.0, 1.0, 0.0]
    """
    from kanemb.kernels.rotation import quat_to_matrix

    q = np.asarray(q, dtype=float)
    flat = np.ascontiguousarray(q.reshape(-1, 4))
    out = np.empty((len(flat), 3, 3))
    for k in range(len(flat)):
        quat_to_matrix(flat[k], out[k])
    return out.reshape(q.shape[:-1] + (3, 3))


def axis_vector(spec) -> np.ndarray:
    """Unit vector of a visual ``axis`` entry.

    Args:
        spec: ``"x"``, ``"y"``, ``"z"`` optionally prefixed by ``+``/``-``, or a
            3-sequence; None means ``z``.

    Returns:
        (3,) unit vector in body axes.
    """
    if spec is None:
        return np.array([0.0, 0.0, 1.0])
    if isinstance(spec, str):
        s = spec.strip().lower()
        sign = -1.0 if s.startswith("-") else 1.0
        key = s.lstrip("+-")
        if key not in ("x", "y", "z"):
            raise ValueError(f"unknown axis {spec!r}; use x, y, z, -x, -y, -z or a 3-vector")
        v = np.zeros(3)
        v["xyz".index(key)] = sign
        return v
    v = np.asarray(spec, dtype=float).reshape(3)
    return v / np.linalg.norm(v)


def quat_z_to(axis) -> np.ndarray:
    """Quaternion (w, x, y, z) of the shortest rotation taking +z onto ``axis``.

    Used to orient meshes built along their local z (canopy, cylinder) to the
    visual's ``axis`` in body axes.  Built with
    :func:`kanemb.kernels.rotation.axis_angle_matrix` and
    :func:`~kanemb.kernels.rotation.matrix_to_quat`.
    """
    from kanemb.kernels.rotation import axis_angle_matrix, matrix_to_quat

    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, a)
    s = float(np.linalg.norm(v))
    # Antiparallel: any perpendicular axis works; pick x.
    e = v / s if s > 1e-12 else np.array([1.0, 0.0, 0.0])
    R = np.empty((3, 3))
    axis_angle_matrix(e, math.atan2(s, float(np.dot(z, a))), R)
    q = np.empty(4)
    matrix_to_quat(R, q)
    return q


def sample_index(time: np.ndarray, t: float) -> int:
    """Index of the last sample at or before ``t`` (clamped to the record).

    Args:
        time: (N,) increasing sample times [s].
        t: query time [s].
    """
    if len(time) == 0:
        raise ValueError("empty time series")
    # A tiny tolerance so a slider value rounded to its step still lands on
    # the sample it was meant for.
    i = int(np.searchsorted(time, t + 1e-9, side="right")) - 1
    return min(max(i, 0), len(time) - 1)


def body_pose(body: BodyTrack, i: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """Pose of a body at sample ``i``.

    Returns:
        ``(position [m], wxyz [-], visible)``; ``visible`` is False when the
        sample is NaN (body removed), and then position/wxyz are the identity
        placeholders ``(0,0,0)``/``(1,0,0,0)``.
    """
    p = body.position[i]
    q = body.orientation[i]
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))) or np.linalg.norm(q) == 0:
        return np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), False
    return p.copy(), q / np.linalg.norm(q), True


def follow_target(results: Results, i: int, mode: str) -> np.ndarray | None:
    """Point the camera follows at sample ``i`` [m], inertial.

    Args:
        mode: ``"system"`` (centre of the box holding the payload and the
            canopies, :func:`system_centre`), ``"payload"`` (payload CM) or
            ``"cluster"`` (mean of the canopy CMs present at that sample; the
            payload when no canopy is present).

    Returns:
        (3,) point, or None if nothing finite is available.
    """
    if mode == "system":
        c = system_centre(results, i)
        if c is not None:
            return c
    if mode == "cluster":
        pts = [c.position[i] for c in results.canopies if np.all(np.isfinite(c.position[i]))]
        if pts:
            return np.mean(pts, axis=0)
    payload = results.payload
    if payload is not None and np.all(np.isfinite(payload.position[i])):
        return payload.position[i].copy()
    return None


# --------------------------------------------------------------------------
# Camera framing
# --------------------------------------------------------------------------

#: Vertical field of view the framing assumes [rad] (viser's default, 75 deg).
CAMERA_FOV = math.radians(75.0)
#: Narrowest 3D view (width / height) the framing allows for [-]: a browser
#: window with the viewer's docked panel is rarely narrower, so the
#: horizontal extent fits too.
FRAMING_ASPECT = 1.0
#: The framed system fills at most 1 / FRAMING_MARGIN of the half view [-].
FRAMING_MARGIN = 1.3
#: Direction from the framed centre to the camera: from the side (-y),
#: a little ahead (+x) and above (about 12 deg down onto the system).
VIEW_DIRECTION = np.array([0.35, -1.0, 0.25]) / np.linalg.norm([0.35, -1.0, 0.25])
#: Samples checked when the framing distance is computed over a record.
FRAMING_SAMPLES = 300


def framed_bodies(results: Results) -> list[BodyTrack]:
    """The bodies the camera frames: the payload and the canopies (all
    bodies when there is neither), without duplicates, in file order."""
    out: list[BodyTrack] = []
    p = results.payload
    for b in ([p] if p is not None else []) + results.canopies:
        if all(b is not o for o in out):
            out.append(b)
    return out or list(results.bodies.values())


def body_extent(results: Results, body: BodyTrack, i: int | None = None) -> float:
    """Radius of a sphere about the body CM that holds its drawn shape [m].

    Canopies use the drawn diameter at sample ``i`` (the reference diameter
    when ``i`` is None) and their height; a body without a shape gives 0.
    """
    v = body.visual
    shape = v.get("shape")
    if shape == "canopy" or (shape is None and body.role == "canopy"):
        d = reference_diameter(results, body) if i is None else canopy_diameter(results, body, i)
        h = canopy_height(results, body)
        return math.hypot(0.5 * d, (1.0 - CANOPY_CM_FRACTION) * h)
    if shape == "box":
        return 0.5 * float(np.linalg.norm(np.asarray(v.get("size", (0.5, 0.5, 0.5)), dtype=float)))
    if shape == "cylinder":
        return math.hypot(float(v.get("radius", 0.1)), 0.5 * float(v.get("length", 1.0)))
    if shape == "sphere":
        return float(v.get("radius", 0.2))
    return 0.0


def system_box(results: Results, i: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Axis-aligned box ``(lo, hi)`` [m] holding the drawn payload and
    canopies at sample ``i`` (each as a sphere of :func:`body_extent`);
    None when none of them is present."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for b in framed_bodies(results):
        p = b.position[i]
        if not np.all(np.isfinite(p)):
            continue
        e = body_extent(results, b, i)
        lo, hi = np.minimum(lo, p - e), np.maximum(hi, p + e)
    if not np.all(np.isfinite(lo)):
        return None
    return lo, hi


def system_centre(results: Results, i: int) -> np.ndarray | None:
    """Centre of :func:`system_box` at sample ``i`` [m] (None if empty)."""
    box = system_box(results, i)
    return None if box is None else 0.5 * (box[0] + box[1])


def _view_basis(direction) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit (forward, right, up) of a camera looking along ``-direction`` with z up."""
    fwd = -np.asarray(direction, dtype=float)
    fwd = fwd / np.linalg.norm(fwd)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right = right / np.linalg.norm(right)
    return fwd, right, np.cross(right, fwd)


def fit_distance(
    points,
    centre,
    direction=VIEW_DIRECTION,
    fov: float = CAMERA_FOV,
    aspect: float = FRAMING_ASPECT,
    margin: float = FRAMING_MARGIN,
) -> float:
    """Smallest camera distance [m] from ``centre`` (camera at ``centre +
    direction * d`` looking at ``centre``) at which every point is inside the
    view, each within ``1 / margin`` of the half view."""
    pts = np.atleast_2d(np.asarray(points, dtype=float)) - np.asarray(centre, dtype=float)
    fwd, right, up = _view_basis(direction)
    tv = math.tan(0.5 * fov) / margin
    th = math.tan(0.5 * fov) * aspect / margin
    depth_off = pts @ fwd  # a point ahead of the centre is farther from the camera
    need_v = np.abs(pts @ up) / tv - depth_off
    need_h = np.abs(pts @ right) / th - depth_off
    return float(max(need_v.max(), need_h.max(), 0.0))


def _box_corners(lo, hi) -> np.ndarray:
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def framing_distance(
    results: Results, mode: str = "system", direction=VIEW_DIRECTION, samples: int = FRAMING_SAMPLES
) -> float:
    """Camera distance [m] that keeps the system (payload + canopies) in
    view at every sample when the camera looks at the :func:`follow_target`
    of ``mode`` (``system``, ``payload``, ``cluster``) from ``direction``.

    Taken over the whole record (about ``samples`` samples plus the last) so
    a following camera never needs to zoom; at least 3 m.
    """
    n = len(results.time)
    if n == 0:
        return 3.0
    idx = np.unique(np.append(np.linspace(0, n - 1, min(n, samples)).astype(int), n - 1))
    d = 3.0
    for i in idx:
        box = system_box(results, int(i))
        if box is None:
            continue
        target = follow_target(results, int(i), mode)
        centre = 0.5 * (box[0] + box[1]) if target is None else target
        d = max(d, fit_distance(_box_corners(*box), centre, direction))
    return d


def framing_camera(
    results: Results, i: int, distance: float, mode: str = "system", direction=VIEW_DIRECTION
) -> tuple[np.ndarray, np.ndarray] | None:
    """Camera ``(position, look_at)`` [m] at sample ``i``: looking at the
    :func:`follow_target` of ``mode`` from ``direction`` at ``distance``.
    None when nothing is present."""
    c = follow_target(results, i, mode)
    if c is None:
        return None
    d = np.asarray(direction, dtype=float)
    return c + d / np.linalg.norm(d) * distance, c


def in_view(points, position, look_at, fov: float = CAMERA_FOV, aspect: float = FRAMING_ASPECT) -> np.ndarray:
    """Whether each point [m] is inside the view of a camera at ``position``
    looking at ``look_at`` with z up, vertical ``fov`` [rad] and window
    ``aspect``.  Returns (M,) bool."""
    pts = np.atleast_2d(np.asarray(points, dtype=float)) - np.asarray(position, dtype=float)
    fwd, right, up = _view_basis(np.asarray(position, dtype=float) - np.asarray(look_at, dtype=float))
    depth = pts @ fwd
    t = math.tan(0.5 * fov)
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = (depth > 0) & (np.abs(pts @ up) <= t * depth) & (np.abs(pts @ right) <= t * aspect * depth)
    return ok


# --------------------------------------------------------------------------
# Canopy geometry
# --------------------------------------------------------------------------


def canopy_mesh(
    diameter: float = 1.0,
    height: float = 0.5,
    gores: int = 16,
    rings: int = 8,
    bulge: float = 0.06,
) -> tuple[np.ndarray, np.ndarray]:
    """Triangle mesh of a gored canopy in its local frame.

    Local z is the canopy axis (skirt -> apex).  The skirt is the circle of
    the given diameter in the plane ``z = -CANOPY_CM_FRACTION * height``, the
    apex is at ``z = (1 - CANOPY_CM_FRACTION) * height``; so the local origin
    is the canopy body origin.  The meridian is a quarter ellipse; between the
    radial seams each gore bulges outward by up to ``bulge`` of the radius
    (seams are the radius-defining lines), which gives the scalloped look of a
    real canopy.  Faces are listed once; draw them double sided (the canopy
    is seen from inside too).

    Args:
        diameter: skirt (projected) diameter [m].
        height: skirt-to-apex height [m].
        gores: number of gores (>= 3).
        rings: number of latitude rings between apex and skirt (>= 1).
        bulge: gore bulge as a fraction of the local seam radius [-].

    Returns:
        ``(vertices (V,3) [m], faces (F,3) int)``; vertex 0 is the apex and
        the last ``4 * gores`` vertices form the skirt ring starting at a seam.
    """
    if gores < 3 or rings < 1:
        raise ValueError("need gores >= 3 and rings >= 1")
    per_gore = 4
    m = gores * per_gore
    phi = np.arange(m) * (2.0 * np.pi / m)
    # 1 at the seams, 1 + bulge mid-gore; scaled so the seams sit on the
    # nominal radius (the seam circle is what the projected diameter sees
    # most of the time, the bulges are a visual detail).
    lobe = 1.0 + bulge * np.abs(np.sin(0.5 * gores * phi))
    z_skirt = -CANOPY_CM_FRACTION * height
    verts = [np.array([0.0, 0.0, z_skirt + height])]
    for k in range(1, rings + 1):
        psi = 0.5 * np.pi * k / rings  # polar angle from the apex
        r = 0.5 * diameter * math.sin(psi) * lobe
        z = z_skirt + height * math.cos(psi)
        ring = np.column_stack([r * np.cos(phi), r * np.sin(phi), np.full(m, z)])
        verts.append(ring)
    vertices = np.vstack(verts)
    faces = []
    # Apex fan.
    for j in range(m):
        faces.append((0, 1 + j, 1 + (j + 1) % m))
    for k in range(rings - 1):
        a0 = 1 + k * m
        b0 = 1 + (k + 1) * m
        for j in range(m):
            jn = (j + 1) % m
            faces.append((a0 + j, b0 + j, b0 + jn))
            faces.append((a0 + j, b0 + jn, a0 + jn))
    return vertices, np.asarray(faces, dtype=np.int64)


def skirt_seam_points(vertices: np.ndarray, gores: int) -> np.ndarray:
    """The ``gores`` seam points on the skirt of a :func:`canopy_mesh` (local frame) [m]."""
    m = gores * 4
    return vertices[-m::4].copy()


def reference_diameter(results: Results, canopy: BodyTrack) -> float:
    """Largest projected diameter drawn for a canopy over the record [m].

    The recorded ``diameter`` channel when there is one, else
    ``PROJECTED_TO_NOMINAL * visual["diameter"]``, else 1 m.
    """
    chute = parachute_for(results, canopy.name)
    if chute is not None:
        d = chute.diameter[np.isfinite(chute.diameter)]
        if d.size and d.max() > 0:
            return float(d.max())
    d0 = canopy.visual.get("diameter")
    if d0:
        return PROJECTED_TO_NOMINAL * float(d0)
    return 1.0


def parachute_for(results: Results, body_name: str) -> ParachuteTrack | None:
    """The parachute force attached to ``body_name`` (or None)."""
    for pc in results.parachutes:
        if pc.body == body_name:
            return pc
    return None


def canopy_diameter(results: Results, canopy: BodyTrack, i: int) -> float:
    """Drawn skirt diameter of a canopy at sample ``i`` [m].

    The recorded projected diameter, floored at
    ``MIN_DIAMETER_FRACTION * reference_diameter`` so a packed canopy is a
    slim visible sleeve instead of a degenerate mesh.  NaN (force absent)
    gives the floor too.
    """
    ref = reference_diameter(results, canopy)
    chute = parachute_for(results, canopy.name)
    if chute is None:
        return ref
    d = float(chute.diameter[i])
    if not np.isfinite(d):
        d = 0.0
    return max(d, MIN_DIAMETER_FRACTION * ref)


def canopy_height(results: Results, canopy: BodyTrack) -> float:
    """Skirt-to-apex height of the drawn canopy [m].

    The visual's ``height`` if given, else half the reference diameter (a
    hemisphere).  Kept constant during inflation: an inflating canopy is long
    and narrow, so only the radius follows the ``diameter`` channel.
    """
    h = canopy.visual.get("height")
    if h:
        return float(h)
    return 0.5 * reference_diameter(results, canopy)


def canopy_vertices(unit_vertices: np.ndarray, diameter: float) -> np.ndarray:
    """Scale a unit-skirt-diameter canopy mesh radially to ``diameter`` [m].

    The live viewer does the same thing with a node scale ``(d, d, 1)`` so
    only three numbers per frame travel to the browser.
    """
    return unit_vertices * np.array([diameter, diameter, 1.0])


def confluence_point(results: Results, canopy: BodyTrack, i: int) -> np.ndarray | None:
    """Where the suspension lines of ``canopy`` meet at sample ``i`` [m].

    That is the end of the two-point force attached to the canopy: the
    ``bodies`` attribute says which end (``[body_a, body_b]`` for
    ``point_a``/``point_b``); without it, the end nearer to the canopy CM.
    None when no finite attached force exists.
    """
    cpos = canopy.position[i]
    best = None
    best_d = np.inf
    for tp in results.two_point:
        a, b = tp.point_a[i], tp.point_b[i]
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            continue
        if len(tp.bodies) == 2 and canopy.name in tp.bodies:
            return (b if tp.bodies[1] == canopy.name else a).copy()
        for p in (a, b):
            d = float(np.linalg.norm(p - cpos))
            if d < best_d:
                best, best_d = p, d
    if best is None:
        return None
    # Only accept the nearest-end guess if the force plausibly attaches to
    # this canopy (within a few canopy heights); otherwise draw no lines.
    if best_d > 4.0 * max(canopy_height(results, canopy), 1.0) + 20.0:
        return None
    return best.copy()


def suspension_segments(skirt_points: np.ndarray, confluence: np.ndarray) -> np.ndarray:
    """Suspension line segments from skirt seam points to the confluence.

    Args:
        skirt_points: (n, 3) inertial [m].
        confluence: (3,) inertial [m].

    Returns:
        (n, 2, 3) segments [m].
    """
    skirt_points = np.asarray(skirt_points, dtype=float)
    conf = np.broadcast_to(np.asarray(confluence, dtype=float), skirt_points.shape)
    return np.stack([skirt_points, conf], axis=1)


# --------------------------------------------------------------------------
# Lines: two-point forces, tension colours, trails
# --------------------------------------------------------------------------


def tension_scale(results: Results) -> float:
    """Tension mapped to the top of the colour map [N]: the largest finite
    tension of any two-point force in the file (1 N if none is positive)."""
    tmax = 0.0
    for tp in results.two_point:
        t = tp.tension[np.isfinite(tp.tension)]
        if t.size:
            tmax = max(tmax, float(t.max()))
    return tmax if tmax > 0 else 1.0


def tension_color(tension, t_max: float) -> np.ndarray:
    """Colour of a line under ``tension`` [N], RGB 0..1.

    Positive tension runs along :data:`TENSION_COLORMAP` from 0 to ``t_max``
    (clipped); ``tension <= 0`` (slack) and NaN give :data:`SLACK_COLOR`.

    Args:
        tension: scalar or (...,) [N].
        t_max: tension at the top of the map [N] (> 0).

    Returns:
        (..., 3) colours.
    """
    t = np.asarray(tension, dtype=float)
    frac = np.clip(np.nan_to_num(t, nan=0.0) / float(t_max), 0.0, 1.0)
    x = frac * (len(TENSION_COLORMAP) - 1)
    k = np.minimum(np.floor(x).astype(int), len(TENSION_COLORMAP) - 2)
    w = (x - k)[..., None]
    rgb = TENSION_COLORMAP[k] * (1.0 - w) + TENSION_COLORMAP[k + 1] * w
    slack = ~(t > 0)  # catches NaN as well
    return np.where(slack[..., None], np.asarray(SLACK_COLOR), rgb)


def is_slack(tension) -> np.ndarray:
    """True where a two-point force is slack (``tension <= 0``); False for NaN (absent)."""
    t = np.asarray(tension, dtype=float)
    return np.isfinite(t) & (t <= 0)


def force_segments(a, b, slack: bool, dashes: int = DASHES) -> np.ndarray:
    """Sub-segments drawing the line from ``a`` to ``b`` [m].

    Always ``dashes`` segments so the per-frame array keeps its shape: a taut
    line tiles ``a -> b`` completely, a slack one covers only the first half
    of each sub-interval, which renders as a dashed line.

    Returns:
        (dashes, 2, 3) segments.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    s0 = np.arange(dashes) / dashes
    s1 = s0 + (0.5 if slack else 1.0) / dashes
    p0 = a + s0[:, None] * (b - a)
    p1 = a + s1[:, None] * (b - a)
    return np.stack([p0, p1], axis=1)


def frame_force_lines(results: Results, i: int, t_max: float | None = None):
    """All two-point force lines at sample ``i``.

    Absent forces (NaN points or tension) contribute nothing; riser bodies
    drawn as lines (``results.riser_lines``) are included and read slack
    where their tension is unknown.

    Returns:
        ``(points (M,2,3) [m], colors (M,2,3) RGB 0..1)``; M may be 0.
    """
    t_max = tension_scale(results) if t_max is None else t_max
    pts, cols = [], []
    for tp in list(results.two_point) + list(results.riser_lines):
        a, b, ten = tp.point_a[i], tp.point_b[i], tp.tension[i]
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            continue
        if not np.isfinite(ten):
            if tp.from_body is None:
                continue
            ten = 0.0  # a riser body with no known tension reads slack
        seg = force_segments(a, b, bool(ten <= 0))
        pts.append(seg)
        cols.append(np.broadcast_to(tension_color(ten, t_max), seg.shape))
    if not pts:
        return np.zeros((0, 2, 3)), np.zeros((0, 2, 3))
    return np.concatenate(pts), np.concatenate(cols)


def trail_points(positions: np.ndarray, i: int, max_points: int = 400) -> np.ndarray:
    """Polyline of a body's path from the start to sample ``i`` [m].

    Subsampled with a fixed stride (so already drawn vertices do not wobble
    as playback advances) and always ending exactly at sample ``i``; NaN
    samples are dropped.

    Returns:
        (K, 3) points, K >= 0.
    """
    n = len(positions)
    stride = max(1, int(math.ceil(n / max_points)))
    idx = np.arange(0, i + 1, stride)
    if idx.size == 0 or idx[-1] != i:
        idx = np.append(idx, i)
    pts = positions[idx]
    return pts[np.all(np.isfinite(pts), axis=1)]


def polyline_segments(points: np.ndarray) -> np.ndarray:
    """(K,3) polyline -> (K-1, 2, 3) segments (empty for K < 2)."""
    points = np.asarray(points, dtype=float)
    if len(points) < 2:
        return np.zeros((0, 2, 3))
    return np.stack([points[:-1], points[1:]], axis=1)


# --------------------------------------------------------------------------
# Environment, extents, colours
# --------------------------------------------------------------------------


def _nice_step(x: float) -> float:
    """Smallest 1-2-5 step (..., 1, 2, 5, 10, ...) at or above ``x`` > 0."""
    mag = 10.0 ** math.floor(math.log10(x))
    return next(m * mag for m in (1.0, 2.0, 5.0, 10.0) if m * mag >= x * (1.0 - 1e-12))


#: Ground grid margin beyond the horizontal footprint, in system sizes.
GRID_PAD_SIZES = 3.0
#: Most cells across the ground grid (a wide footprint takes coarser cells).
GRID_MAX_CELLS = 200


def ground_grid(results_list: Sequence[Results], size: float | None = None) -> dict:
    """Ground grid (plane z = 0) under all bodies of all files.

    Sized on the ground, not on the altitude: a square over the horizontal
    footprint of every finite body position plus :data:`GRID_PAD_SIZES`
    system sizes (at least 10 m) on each side, with cells of about a quarter
    of the system size.  So a descent of several km shows a ground the size
    of the landing area, with cells that read against the system when it
    lands, instead of a km-wide plane filling the view.

    Args:
        size: system size [m]; default :func:`system_size`.

    Returns:
        dict with ``center`` (3,) [m], ``width`` (x) and ``height`` (y) [m],
        ``cell`` [m] (a 1-2-5 step) and ``section`` [m] (5 cells).
    """
    pts = []
    for r in results_list:
        for b in r.bodies.values():
            p = b.position[np.all(np.isfinite(b.position), axis=1)]
            if p.size:
                pts.append(p[:, :2])
    if pts:
        allp = np.vstack(pts)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
    else:
        lo, hi = np.zeros(2), np.zeros(2)
    size = system_size(results_list) if size is None else float(size)
    pad = max(GRID_PAD_SIZES * size, 10.0)
    side = float((hi - lo).max()) + 2.0 * pad
    cell = _nice_step(max(size / 4.0, side / GRID_MAX_CELLS, 0.1))
    width = height = math.ceil(side / cell) * cell
    centre = 0.5 * (lo + hi)
    return {
        "center": np.array([centre[0], centre[1], 0.0]),
        "width": float(width),
        "height": float(height),
        "cell": float(cell),
        "section": float(5 * cell),
    }


def wind_arrow(results: Results, i: int, anchor) -> tuple[np.ndarray, np.ndarray, float] | None:
    """Wind arrow at sample ``i``.

    Args:
        anchor: arrow tail, inertial [m].

    Returns:
        ``(tail (3,), head (3,), speed [m/s])`` with length speed *
        :data:`WIND_ARROW_SECONDS`, or None without a finite, non-zero wind.
    """
    if results.wind is None:
        return None
    w = results.wind[i]
    if not np.all(np.isfinite(w)):
        return None
    speed = float(np.linalg.norm(w))
    if speed < 1e-9:
        return None
    tail = np.asarray(anchor, dtype=float)
    return tail, tail + w * WIND_ARROW_SECONDS, speed


def file_color(index: int) -> tuple[float, float, float]:
    """Colour of the ``index``-th file (RGB 0..1), cycling through :data:`FILE_PALETTE`."""
    return FILE_PALETTE[index % len(FILE_PALETTE)]


#: Canopy colours (RGB 0..1) when one file holds several canopies, so that
#: each canopy of a cluster reads apart (the first is the default canopy red).
CANOPY_PALETTE = (
    (0.92, 0.30, 0.22),
    (0.20, 0.50, 0.92),
    (0.96, 0.70, 0.10),
    (0.30, 0.72, 0.30),
    (0.62, 0.38, 0.80),
    (0.10, 0.75, 0.75),
)
#: Colour of a canopy while it is in contact with another one (RGB 0..1).
CONTACT_COLOR = (1.0, 0.0, 0.85)


def body_color(
    body: BodyTrack, file_index: int, n_files: int, canopy_index: int | None = None, n_canopies: int = 1
) -> tuple[float, float, float]:
    """Colour of a body (RGB 0..1).

    With several files every body takes its file's colour so runs can be
    told apart.  With one file a canopy of a cluster (``n_canopies > 1``)
    takes its own colour from :data:`CANOPY_PALETTE`; otherwise the
    visual's ``color`` or the role default.
    """
    if n_files > 1:
        return file_color(file_index)
    if canopy_index is not None and n_canopies > 1:
        return CANOPY_PALETTE[canopy_index % len(CANOPY_PALETTE)]
    c = body.visual.get("color")
    if c is not None and len(c) == 3:
        return tuple(float(v) for v in c)
    return ROLE_COLORS.get(body.role, ROLE_COLORS["other"])


def to_rgb255(rgb) -> tuple[int, int, int]:
    """RGB 0..1 -> integer RGB 0..255."""
    return tuple(int(round(255 * min(max(float(v), 0.0), 1.0))) for v in rgb)


def system_size(results_list: Sequence[Results]) -> float:
    """Typical size of the drawn system [m]: the largest distance from the
    payload to any other body at any sample (at least 2 m).  Sets camera
    distances, frame axis lengths and arrow radii."""
    size = 2.0
    for r in results_list:
        p = r.payload
        if p is None:
            continue
        for b in r.bodies.values():
            d = np.linalg.norm(b.position - p.position, axis=1)
            d = d[np.isfinite(d)]
            if d.size:
                size = max(size, float(d.max()))
    return size


#: Placement of several runs in the scene (GUI label -> mode key).
PLACEMENTS = {
    "As recorded": "recorded",
    "Overlay at start": "start",
    "Overlay at first event": "event",
    "Side by side": "side",
}


def anchor_point(results: Results, mode: str) -> np.ndarray | None:
    """Point of a run that :func:`placement_offsets` lines up [m]: the
    payload (else system) position at the first sample (``start``) or at the
    first event (``event``; the start when the run has no event)."""
    i = 0
    if mode == "event" and results.events:
        i = sample_index(results.time, results.events[0].time)
    for k in range(i, len(results.time)):
        c = follow_target(results, k, "payload")
        if c is not None:
            return c
    return None


def placement_offsets(
    results_list: Sequence[Results], mode: str, spacing: float | None = None, t: float | None = None
) -> list[np.ndarray]:
    """Translation [m] applied to each run's drawing.

    * ``recorded``: none, every run where it was simulated;
    * ``start`` / ``event``: each run moved once so that its
      :func:`anchor_point` coincides with the first run's (the trajectories
      then read against each other);
    * ``side``: at time ``t`` each run's system centre (:func:`follow_target`
      ``system``) put ``k * spacing`` along +x from the first run's (the
      camera looks from -y, so the runs stand side by side and stay so while
      they descend at different rates); ``spacing`` defaults to 2.5 system
      sizes.
    """
    n = len(results_list)
    zero = [np.zeros(3) for _ in range(n)]
    if mode == "recorded" or n == 0:
        return zero
    if mode == "side":
        step = 2.5 * system_size(results_list) if spacing is None else float(spacing)
        t = float(results_list[0].time[0]) if t is None else float(t)
        centres = [follow_target(r, sample_index(r.time, t), "system") for r in results_list]
        ref = centres[0]
        if ref is None:
            return zero
        return [
            np.zeros(3) if c is None else ref - c + np.array([k * step, 0.0, 0.0])
            for k, c in enumerate(centres)
        ]
    ref = anchor_point(results_list[0], mode)
    if ref is None:
        return zero
    out = []
    for r in results_list:
        a = anchor_point(r, mode)
        out.append(np.zeros(3) if a is None else ref - a)
    return out


def time_range(results_list: Sequence[Results]) -> tuple[float, float]:
    """Earliest start and latest end time over all files [s]."""
    t0 = min(float(r.time[0]) for r in results_list)
    t1 = max(float(r.time[-1]) for r in results_list)
    return t0, t1


def collect_events(results_list: Sequence[Results]) -> list[Event]:
    """Events of all files, each tagged with its file index/label, sorted by time."""
    out = []
    multi = len(results_list) > 1
    for k, r in enumerate(results_list):
        for e in r.events:
            out.append(dataclasses.replace(e, file_index=k, file_label=r.label if multi else ""))
    out.sort(key=lambda e: (e.time, e.file_index))
    return out


# --------------------------------------------------------------------------
# Time plots
# --------------------------------------------------------------------------


@dataclasses.dataclass
class PlotSeries:
    """One curve of a time plot.

    Attributes:
        label: legend label.
        time: (N,) [s].
        values: (N,) in ``units``.
        units: unit string.
        file_index: index of the file the curve comes from.
    """

    label: str
    time: np.ndarray
    values: np.ndarray
    units: str
    file_index: int = 0


#: Plot kinds offered, in display order, with their axis title.
PLOT_KINDS = {
    "altitude": "Altitude [m]",
    "speed": "Speed [m/s]",
    "tension": "Tension [N]",
    "angle_of_attack": "Angle of attack [deg]",
    "drag_area": "Drag area [m^2]",
    "contact_force": "Contact force [N]",
    "nearest_gap": "Nearest gap [m]",
}


def plot_series(results: Results, file_index: int = 0, multi: bool = False) -> dict[str, list[PlotSeries]]:
    """Time-plot curves available in a file, grouped by plot kind.

    * ``altitude``: payload CM z [m];
    * ``speed``: payload CM speed [m/s] (velocity channel);
    * ``tension``: each two-point force [N];
    * ``angle_of_attack``: each parachute force, converted to degrees;
    * ``drag_area``: each parachute's ``drag_area`` [m^2];
    * ``contact_force``, ``nearest_gap``: each parachute's channels of those
      names [N], [m], in a file with more than one canopy.

    Kinds without data are omitted.  With ``multi`` the file label prefixes
    each curve label.
    """
    pre = f"{results.label}: " if multi else ""
    out: dict[str, list[PlotSeries]] = {}
    t = results.time
    p = results.payload
    if p is not None:
        out["altitude"] = [PlotSeries(f"{pre}{p.name} z", t, p.position[:, 2], "m", file_index)]
        if p.velocity is not None:
            out["speed"] = [
                PlotSeries(f"{pre}{p.name} |v|", t, np.linalg.norm(p.velocity, axis=1), "m/s", file_index)
            ]
    if results.two_point:
        out["tension"] = [
            PlotSeries(f"{pre}{tp.name}", t, tp.tension, "N", file_index) for tp in results.two_point
        ]
    aoa = [pc for pc in results.parachutes if pc.angle_of_attack is not None]
    if aoa:
        out["angle_of_attack"] = [
            PlotSeries(f"{pre}{pc.name}", t, np.degrees(pc.angle_of_attack), "deg", file_index) for pc in aoa
        ]
    kinds = [("drag_area", "m^2")]
    if len(results.parachutes) > 1:
        kinds += [("contact_force", "N"), ("nearest_gap", "m")]
    for kind, units in kinds:
        curves = [
            PlotSeries(
                f"{pre}{pc.name}", t, results.channels[f"forces/{pc.name}/{kind}"][0], units, file_index
            )
            for pc in results.parachutes
            if f"forces/{pc.name}/{kind}" in results.channels
        ]
        if curves:
            out[kind] = curves
    return out


def canopy_in_contact(results: Results, canopy: BodyTrack, i: int) -> bool:
    """Whether ``canopy`` touches another canopy at sample ``i``: the
    ``contact_force`` (or ``penetration``) channel of its parachute is
    positive there."""
    chute = parachute_for(results, canopy.name)
    if chute is None:
        return False
    for key in ("contact_force", "penetration"):
        c = results.channels.get(f"forces/{chute.name}/{key}")
        if c is not None and np.isfinite(c[0][i]) and c[0][i] > 0:
            return True
    return False
