"""Uniform gravity: F_k += m_k g for every body (structural mass; included air is buoyant).

This module holds the family's kernels; its table, description class, `pack` and `Family` record
are in `kanemb.forces.descriptions.gravity` (no numba) and re-exported here.
"""

from __future__ import annotations

from kanemb.forces.descriptions.gravity import (  # noqa: F401  (re-exported: the family's table, description and record)
    CHANNELS,
    FAMILY,
    TABLE,
    Gravity,
    pack,
)
from kanemb.kernels.jit import kernel


@kernel
def apply(on, g, m, F):
    """F[k] += m[k] g for all links (m is zero for massless intermediate frames)."""
    if on == 0:
        return
    for k in range(m.shape[0]):
        F[k, 0] += m[k] * g[0]
        F[k, 1] += m[k] * g[1]
        F[k, 2] += m[k] * g[2]
