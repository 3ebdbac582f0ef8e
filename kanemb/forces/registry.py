"""The list of force families, in the order the right-hand side applies them.

Order matters in one place: gravity acts on the structural mass before the canopies add their included
air (included air is buoyant). Adding a family to kanemb is one module with a `Family` record and one
line here. The registry imports the families' description modules only (no numba): the records name
their kernels by "module:function" strings, which the right-hand side imports when it is generated.
A family kept outside the package is added by naming its record in the environment variable
KANEMB_FORCE_FAMILIES ("module:attribute", several separated by commas) before kanemb is imported; it
runs after the built-in ones (docs/architecture.md, "How to add a force family").

>>> [f.name for f in FAMILIES][:3]
['mass_flow', 'gravity', 'parachute']
>>> FORCE_CLASSES["drag"].__name__
'Drag'
"""

from __future__ import annotations

import importlib
import os

from kanemb.forces import python_force
from kanemb.forces.descriptions import applied, drag, gravity, massflow, springs
from kanemb.forces.family import Family
from kanemb.parachute import description as parachute

BUILTIN = (
    massflow.FAMILY,
    gravity.FAMILY,
    parachute.PARACHUTE_FAMILY,
    parachute.INTERFERENCE_FAMILY,
    parachute.CONTACT_FAMILY,
    springs.FAMILY,
    springs.JOINT_FAMILY,
    drag.FAMILY,
    applied.FORCE_FAMILY,
    applied.TORQUE_FAMILY,
    applied.DAMPING_FAMILY,
    python_force.FAMILY,
)

ENV_VAR = "KANEMB_FORCE_FAMILIES"


def extension_specs() -> list[str]:
    """The "module:attribute" names of the families added through KANEMB_FORCE_FAMILIES."""
    return [s.strip() for s in os.environ.get(ENV_VAR, "").split(",") if s.strip()]


def _load(spec: str) -> Family:
    mod, _, attr = spec.partition(":")
    try:
        fam = getattr(importlib.import_module(mod), attr)
    except (ImportError, AttributeError) as e:
        raise ImportError(f"{ENV_VAR}: cannot load force family '{spec}' ({e})") from None
    if not isinstance(fam, Family):
        raise TypeError(f"{ENV_VAR}: '{spec}' is a {type(fam).__name__}, not a kanemb.forces.family.Family")
    return fam


def _check(families) -> tuple:
    seen: dict[str, str] = {}
    for fam in families:
        for key in (
            fam.name,
            *fam.names,
            *fam.arrays,
            *(o.field for o in fam.outputs),
            *(w.field for w in fam.work),
        ):
            if key in seen and seen[key] != fam.name:
                raise ValueError(f"force family '{fam.name}': '{key}' is already declared by '{seen[key]}'")
            seen[key] = fam.name
    return tuple(families)


FAMILIES = _check(BUILTIN + tuple(_load(s) for s in extension_specs()))
FORCE_CLASSES = {c.family: c for fam in FAMILIES for c in fam.classes}
OUTPUTS = tuple(o for fam in FAMILIES for o in fam.outputs)
"""Every family's channel arrays, in registry order: the slots that the recorded rows and the event
signals address (`OUTPUT_SLOT[field]`)."""
OUTPUT_SLOT = {o.field: k for k, o in enumerate(OUTPUTS)}
