"""The joint types: one row per type, the single source of codes, counts, coordinate names and units.

The kernels dispatch on `code`, the description and the loaders read counts and names, the recorder
writes the names and units as HDF5 attributes, and the model-file checker takes the allowed `initial`
keys from here. A new joint type is one row here plus its relative kinematics in
`kanemb.kernels.kinematics` (see docs/architecture.md).

>>> [(t.name, t.nq, t.nu) for t in JOINT_TYPE_TABLE][:2]
[('free', 7, 6), ('ball', 4, 3)]
>>> BY_NAME["prismatic"].q_units
('m',)

Compiled into kernels: this file is in the kernel-source digest (kanemb.kernels.jit), since
numba freezes module-level constants (the joint-type codes) into the compiled code.
"""

from __future__ import annotations

from typing import NamedTuple


class JointType(NamedTuple):
    """One joint type: `code` is what the kernels dispatch on; units are SI strings."""

    name: str
    code: int
    nq: int
    nu: int
    q_names: tuple[str, ...]
    u_names: tuple[str, ...]
    q_units: tuple[str, ...]
    u_units: tuple[str, ...]
    initial_keys: tuple[str, ...]  # keys allowed under a joint's `initial:` in model files


JOINT_TYPE_TABLE: tuple[JointType, ...] = (
    JointType(
        "free",
        0,
        7,
        6,
        ("x", "y", "z", "qw", "qx", "qy", "qz"),
        ("vx", "vy", "vz", "wx", "wy", "wz"),
        ("m",) * 3 + ("-",) * 4,
        ("m/s",) * 3 + ("rad/s",) * 3,
        ("position", "attitude", "velocity", "angular_velocity"),
    ),
    JointType(
        "ball",
        1,
        4,
        3,
        ("qw", "qx", "qy", "qz"),
        ("wx", "wy", "wz"),
        ("-",) * 4,
        ("rad/s",) * 3,
        ("attitude", "angular_velocity"),
    ),
    JointType(
        "universal",
        2,
        2,
        2,
        ("angle1", "angle2"),
        ("rate1", "rate2"),
        ("rad",) * 2,
        ("rad/s",) * 2,
        ("q", "u"),
    ),
    JointType("revolute", 3, 1, 1, ("angle",), ("rate",), ("rad",), ("rad/s",), ("q", "u")),
    JointType("prismatic", 4, 1, 1, ("displacement",), ("rate",), ("m",), ("m/s",), ("q", "u")),
    JointType("fixed", 5, 0, 0, (), (), (), (), ()),
)
BY_NAME = {t.name: t for t in JOINT_TYPE_TABLE}
