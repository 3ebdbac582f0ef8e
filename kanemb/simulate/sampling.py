"""What is recorded at a sample and what an event condition reads, both from the Data arrays.

Row layout (see `row_layout` in kanemb.description.recording): time; per body position (3), velocity (3),
quaternion (4), angular velocity inertial (3) and body axes (3), mass (1); the state x; then every
family output array (kanemb.forces.registry.OUTPUTS, in that order), row by row.
"""

from __future__ import annotations

import math

from kanemb.description.recording import (  # the rows of the extrema array
    BODY_COLS,  # noqa: F401  (columns per body, one definition)
    EXT_IS_VEC3,
    EXT_MAX,
    EXT_MIN,
    EXT_NORM_MAX,
    EXT_ROW,
    EXT_T_MAX,
    EXT_T_MIN,
    EXT_T_NORM_MAX,
)
from kanemb.kernels.jit import kernel
from kanemb.kernels.rhs import family_outputs
from kanemb.kernels.rotation import matrix_to_quat


@kernel
def _put_out(out, row, c):
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            row[c] = out[i, j]
            c += 1
    return c


@kernel
def write_row(M, D, t, x, row):
    """One recorded sample at (t, x); D must hold the evaluation at (t, x) (`evaluate_state` is
    enough: a row holds no accelerations)."""
    write_row_body(M, D, t, x, row)


@kernel(inline="always")
def write_row_body(M, D, t, x, row):
    """`write_row`, inlined where it is called (kanemb.simulate.integrators.write_samples)."""
    row[0] = t
    c = 1
    q = D.t6[0:4]
    for b in range(M.out_links.shape[0]):
        k = M.out_links[b]
        R = D.R[k]
        for i in range(3):
            row[c + i] = D.r[k, i]
            row[c + 3 + i] = D.v[k, i]
            row[c + 10 + i] = D.w[k, i]
            row[c + 13 + i] = R[0, i] * D.w[k, 0] + R[1, i] * D.w[k, 1] + R[2, i] * D.w[k, 2]
        matrix_to_quat(R, q)
        for i in range(4):
            row[c + 6 + i] = q[i]
        row[c + 16] = D.m[k]
        c += BODY_COLS
    for i in range(x.shape[0]):
        row[c] = x[i]
        c += 1
    for out in family_outputs(D):
        c = _put_out(out, row, c)


@kernel
def track_extrema(ext, row, t):
    """Fold one recorded row at time t [s] into the running extrema ext (its rows:
    kanemb.description.recording.new_extrema). NaN values never count (comparisons with NaN are
    false). An ext with no columns tracks nothing (a caller that records nothing)."""
    if ext.shape[1] == 0:
        return
    for c in range(1, row.shape[0]):
        v = row[c]
        if v > ext[EXT_MAX, c]:
            ext[EXT_MAX, c] = v
            ext[EXT_T_MAX, c] = t
        if v < ext[EXT_MIN, c]:
            ext[EXT_MIN, c] = v
            ext[EXT_T_MIN, c] = t
        if ext[EXT_IS_VEC3, c] != 0.0:
            s = math.sqrt(row[c] * row[c] + row[c + 1] * row[c + 1] + row[c + 2] * row[c + 2])
            if s > ext[EXT_NORM_MAX, c]:
                ext[EXT_NORM_MAX, c] = s
                ext[EXT_T_NORM_MAX, c] = t


@kernel
def track_state(M, D, t, x, ext):
    """Fold the row of (t, x) into the running extrema ext, D holding the evaluation at (t, x) (an
    accepted step's end, a (re)start); the row is formed in ext's scratch row."""
    if ext.shape[1] == 0:
        return
    row = ext[EXT_ROW]
    write_row_body(M, D, t, x, row)
    track_extrema(ext, row, t)


@kernel
def _family_value(D, slot, row, col):
    """Channel (row, col) of the family output array in slot `slot` (kanemb.forces.registry.OUTPUT_SLOT)."""
    return family_outputs(D)[slot][row, col]


@kernel
def signal_value(M, D, kind, a, b, c, t, x):
    """Value of an event signal (kinds from kanemb.model.compile.SIGNAL_KINDS); D holds the evaluation at (t, x)."""
    if kind == 0:
        return t
    if kind == 1:
        return D.r[a, b]
    if kind == 2:
        return D.v[a, b]
    if kind == 3:
        return math.sqrt(D.v[a, 0] ** 2 + D.v[a, 1] ** 2 + D.v[a, 2] ** 2)
    if kind == 4:
        return x[a]
    if kind == 6:
        return D.w[a, b]
    return _family_value(D, a, b, c)
