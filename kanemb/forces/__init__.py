"""Force families. Each family has a description module (parameter table, channels, description
class, `pack()` and one `Family` record, kanemb.forces.family; no numba) and its compiled kernels
(`kanemb.kernels.jit.kernel`): `kanemb.forces.descriptions.<family>` beside `kanemb.forces.<family>`
for the general families, `kanemb.parachute.description` beside `kanemb.parachute.canopy` and
`kanemb.parachute.cluster` for the parachute family. `FAMILIES` (kanemb.forces.registry) lists the
records in the order the right-hand side applies them.

The names below are loaded on first use, so that a family module may import `kanemb.forces.base`
without importing every other family first.

>>> from kanemb.forces import FORCE_CLASSES
>>> [k for k in ("gravity", "drag", "parachute", "canopy_contact") if k in FORCE_CLASSES]
['gravity', 'drag', 'parachute', 'canopy_contact']
"""

from __future__ import annotations

import importlib

_WHERE = {
    "FAMILIES": "kanemb.forces.registry",
    "FORCE_CLASSES": "kanemb.forces.registry",
    "Family": "kanemb.forces.family",
    "Force": "kanemb.forces.base",
    "Channel": "kanemb.forces.base",
    "Gravity": "kanemb.forces.descriptions.gravity",
    "SpringDamper": "kanemb.forces.descriptions.springs",
    "JointSpringDamper": "kanemb.forces.descriptions.springs",
    "Drag": "kanemb.forces.descriptions.drag",
    "PointForce": "kanemb.forces.descriptions.applied",
    "PointTorque": "kanemb.forces.descriptions.applied",
    "DampingTorque": "kanemb.forces.descriptions.applied",
    "MassFlow": "kanemb.forces.descriptions.massflow",
    "Parachute": "kanemb.parachute.description",
    "ClusterInterference": "kanemb.parachute.description",
    "CanopyContact": "kanemb.parachute.description",
    "PythonForce": "kanemb.forces.python_force",
}

__all__ = list(_WHERE)


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module 'kanemb.forces' has no attribute '{name}'")
    value = getattr(importlib.import_module(_WHERE[name]), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_WHERE))
