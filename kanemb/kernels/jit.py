"""The compile decorator of every hot-path kernel: `kernel` (cached, no reference counting).

Kernels never allocate: the Data arrays are made once per run (`kernels.rhs.make_data`). They are
therefore compiled without numba's runtime (NRT). With it, every array read out of the Model and Data
tuples takes an atomic increment and decrement of the array's reference count, and those two
instructions were measured at about 80 % of a 12-DoF PRPS right-hand side (6.8 us of a 1-body chain's
7 us). A kernel that allocates by mistake fails to compile ("NRT required but not enabled") instead
of slowing down silently.

>>> import numpy as np
>>> @kernel(cache=False)  # a doctest has no file for numba's on-disk cache
... def twice(a, out):
...     for i in range(a.shape[0]):
...         out[i] = 2.0 * a[i]
>>> out = np.zeros(2); twice(np.array([1.0, 2.5]), out); out.tolist()
[2.0, 5.0]
"""
from __future__ import annotations

from numba import njit


def kernel(fn=None, *, inline: str = "never", cache: bool = True):
    """Compile fn as a hot-path kernel: `@kernel`, or `@kernel(inline="always")` (numba IR inlining,
    for small helpers and for the bodies the entry points share). cache: numba's on-disk cache."""
    def compile_(f):
        return njit(inline=inline, cache=cache, _nrt=False)(f)

    return compile_ if fn is None else compile_(fn)
