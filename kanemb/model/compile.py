"""Compile a System description into an immutable Model of flat arrays.

The packing (links in topological order, force families, events, initial state) is description-layer
code, `kanemb.description.packing` (no numba); `compile_system` wraps what it returns in a `Model`,
whose methods call the kernels. The names of the packing module are re-exported here.
"""

from __future__ import annotations

from kanemb.description.packing import (  # noqa: F401  (re-exported)
    SIGNAL_KINDS,
    ModelArrays,
    PackedSystem,
    _joint_point,
    _pack_events,
    _world_point,
    initial_state,
    pack_system,
    parse_signal,
)
from kanemb.model.model import Model


def compile_system(system) -> Model:
    """System -> Model. Raises ModelError naming the offending item.

    >>> import kanemb as kb
    >>> s = kb.System("ball")
    >>> s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.1, 0.1]))
    >>> s.add_joint(kb.Joint("free", type="free", parent="world", child="ball"))
    >>> compile_system(s).nu
    6
    """
    return model_of(pack_system(system))


def model_of(p: PackedSystem) -> Model:
    """The Model of a packed system (`pack_system`'s result, or `kanemb.modelfile.loader.load_packed`'s):
    what `compile_system` makes, without packing again."""
    return Model.of_packed(p)
