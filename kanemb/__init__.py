"""kanemb: multibody dynamics by Kane's method in matrix form, for parachute-riser-payload systems.

>>> import kanemb as kb
>>> kb.Body("payload", mass=100.0, inertia=[10.0, 10.0, 5.0]).mass
100.0
"""

from __future__ import annotations

import importlib
import os
from typing import TYPE_CHECKING

__version__ = "0.1.0"

# The top level is a facade over the layers (docs/architecture.md, "Layers"): its names are imported
# on first use, so that importing one layer's module (kanemb.kernels.rhs, kanemb.modelfile.loader)
# loads that layer and the ones below it, never the whole package.
_WHERE = {
    "Body": "kanemb.description.body",
    "Joint": "kanemb.description.joint",
    "System": "kanemb.description.system",
    "Event": "kanemb.description.events",
    "ModelError": "kanemb.description.errors",
    "SimulationError": "kanemb.description.errors",
}

if TYPE_CHECKING:
    from kanemb import forces
    from kanemb.description.body import Body
    from kanemb.description.errors import ModelError, SimulationError
    from kanemb.description.events import Event
    from kanemb.description.joint import Joint
    from kanemb.description.system import System
    from kanemb.model import Model
    from kanemb.results.reader import Results


def __getattr__(name: str):
    if name == "forces":
        return importlib.import_module("kanemb.forces")
    if name not in _WHERE:
        raise AttributeError(f"module 'kanemb' has no attribute '{name}'")
    value = getattr(importlib.import_module(_WHERE[name]), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_WHERE) | {"forces"})


def Environment(**values) -> dict:
    """Environment settings (gravity [m/s^2], atmosphere, wind) validated against ENVIRONMENT_TABLE."""
    from kanemb.description.system import ENVIRONMENT_TABLE  # the facade's names load on use (above)

    return ENVIRONMENT_TABLE.resolve(values, "environment")


def load_model(
    path: str | os.PathLike,
    overrides: dict | list | None = None,
    allow_outside: bool = False,
    allow_python: bool = False,
) -> Model:
    """Load a YAML model file (with templates, includes and overrides) and compile it.

    allow_python: import the Python functions that python_force items name (importing runs their
    code); without it such a model loads but refuses to run.
    """
    from kanemb.model.compile import model_of  # the facade's names load on use (above)
    from kanemb.modelfile.loader import load_packed

    # the loader's check packs the model; the Model is made of that packing (no second packing)
    return model_of(
        load_packed(path, overrides=overrides, allow_outside=allow_outside, allow_python=allow_python)
    )


def open_results(path: str | os.PathLike) -> Results:
    """Open a results file written by `kanemb run` or Model.simulate(output=...)."""
    from kanemb.results.reader import open_results as _open  # the facade's names load on use (above)

    return _open(path)


__all__ = [
    "Body",
    "Joint",
    "System",
    "Event",
    "Environment",
    "ModelError",
    "SimulationError",
    "forces",
    "load_model",
    "open_results",
]
