"""Rotations for build-time code (no numba): Euler angles to quaternions, the Hamilton product, and the
rotation matrix of a quaternion, used when a description is checked and packed into Model arrays.

Quaternions are scalar-first (w, x, y, z) and map body-axes components to inertial components,
v_N = R(q) v_B. `rotation_matrix` performs the same floating-point operations, in the same order, as
the compiled `kanemb.kernels.rotation.quat_to_matrix`, so packed arrays are the same bit for bit
(tests/architecture/test_description_layer.py compares them).

>>> rotation_matrix([1.0, 0.0, 0.0, 0.0]).tolist()
[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
"""

from __future__ import annotations

import math

import numpy as np


def quat_from_euler(angles, sequence: str = "ZYX", unit: str = "rad") -> np.ndarray:
    """Quaternion (w, x, y, z) of intrinsic rotations about body axes in `sequence` order.

    `unit` must be 'deg' or 'rad' (never a silent default in model files).

    >>> quat_from_euler([90, 0, 0], "ZYX", "deg").round(6).tolist()
    [0.707107, 0.0, 0.0, 0.707107]
    """
    if unit not in ("deg", "rad"):
        raise ValueError(f"Euler angle unit must be 'deg' or 'rad' (got {unit!r})")
    seq = sequence.upper()
    if len(seq) != 3 or any(c not in "XYZ" for c in seq) or seq[0] == seq[1] or seq[1] == seq[2]:
        raise ValueError(
            f"Euler sequence must be 3 letters of X, Y, Z without repeats in a row (got {sequence!r})"
        )
    a = np.asarray(angles, dtype=float)
    if unit == "deg":
        a = np.radians(a)
    q = np.array([1.0, 0.0, 0.0, 0.0])
    for ax, ang in zip(seq, a):
        e = np.zeros(3)
        e["XYZ".index(ax)] = 1.0
        r = np.concatenate(([math.cos(ang / 2)], math.sin(ang / 2) * e))
        q = quat_mul(q, r)
    return q / np.linalg.norm(q)


def quat_mul(p, q) -> np.ndarray:
    """Hamilton product p (x) q of scalar-first quaternions.

    >>> quat_mul([0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]).tolist()  # i j = k
    [0.0, 0.0, 0.0, 1.0]
    """
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.array(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ]
    )


def rotation_matrix(q) -> np.ndarray:
    """3x3 rotation matrix of quaternion q (w, x, y, z); q is normalised here.

    >>> R = rotation_matrix([math.cos(0.5), 0.0, 0.0, math.sin(0.5)])  # 1 rad about z
    >>> np.allclose(R @ [1.0, 0.0, 0.0], [math.cos(1.0), math.sin(1.0), 0.0])
    True
    """
    qa = np.asarray(q, dtype=float)
    w, x, y, z = float(qa[0]), float(qa[1]), float(qa[2]), float(qa[3])
    n = w * w + x * x + y * y + z * z
    s = 2.0 / n
    R = np.empty((3, 3))
    R[0, 0] = 1.0 - s * (y * y + z * z)
    R[0, 1] = s * (x * y - w * z)
    R[0, 2] = s * (x * z + w * y)
    R[1, 0] = s * (x * y + w * z)
    R[1, 1] = 1.0 - s * (x * x + z * z)
    R[1, 2] = s * (y * z - w * x)
    R[2, 0] = s * (x * z - w * y)
    R[2, 1] = s * (y * z + w * x)
    R[2, 2] = 1.0 - s * (x * x + y * y)
    return R
