"""Small rotation kernels: quaternions (w, x, y, z), axis-angle rotations, cross products.

Quaternions map body-axes components to inertial components: v_N = R(q) v_B.

>>> import numpy as np
>>> R = np.empty((3, 3)); quat_to_matrix(np.array([np.cos(0.5), 0.0, 0.0, np.sin(0.5)]), R)
>>> np.allclose(R @ [1.0, 0.0, 0.0], [np.cos(1.0), np.sin(1.0), 0.0])
True
"""

from __future__ import annotations

import math

import numpy as np

from kanemb.description.rotations import quat_from_euler, quat_mul  # noqa: F401  (re-exported: build-time helpers)
from kanemb.kernels.jit import kernel


@kernel
def quat_to_matrix(q, R):
    """Write the rotation matrix of unit quaternion q (w, x, y, z) into R (3x3); q is normalised here."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    n = w * w + x * x + y * y + z * z
    s = 2.0 / n
    R[0, 0] = 1.0 - s * (y * y + z * z)
    R[0, 1] = s * (x * y - w * z)
    R[0, 2] = s * (x * z + w * y)
    R[1, 0] = s * (x * y + w * z)
    R[1, 1] = 1.0 - s * (x * x + z * z)
    R[1, 2] = s * (y * z - w * x)
    R[2, 0] = s * (x * z - w * y)
    R[2, 1] = s * (y * z + w * x)
    R[2, 2] = 1.0 - s * (x * x + y * y)


@kernel
def matrix_to_quat(R, q):
    """Write the unit quaternion (w >= 0) of rotation matrix R into q (Shepperd's method)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        q[0] = 0.25 * s
        q[1] = (R[2, 1] - R[1, 2]) / s
        q[2] = (R[0, 2] - R[2, 0]) / s
        q[3] = (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2.0
        q[0] = (R[2, 1] - R[1, 2]) / s
        q[1] = 0.25 * s
        q[2] = (R[0, 1] + R[1, 0]) / s
        q[3] = (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2.0
        q[0] = (R[0, 2] - R[2, 0]) / s
        q[1] = (R[0, 1] + R[1, 0]) / s
        q[2] = 0.25 * s
        q[3] = (R[1, 2] + R[2, 1]) / s
    else:
        s = math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2.0
        q[0] = (R[1, 0] - R[0, 1]) / s
        q[1] = (R[0, 2] + R[2, 0]) / s
        q[2] = (R[1, 2] + R[2, 1]) / s
        q[3] = 0.25 * s
    if q[0] < 0.0:
        for i in range(4):
            q[i] = -q[i]
    n = math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
    for i in range(4):
        q[i] /= n


@kernel
def axis_angle_matrix(a, angle, R):
    """Rodrigues rotation by `angle` [rad] about unit axis a, written into R."""
    c = math.cos(angle)
    s = math.sin(angle)
    t = 1.0 - c
    x, y, z = a[0], a[1], a[2]
    R[0, 0] = c + x * x * t
    R[0, 1] = x * y * t - z * s
    R[0, 2] = x * z * t + y * s
    R[1, 0] = y * x * t + z * s
    R[1, 1] = c + y * y * t
    R[1, 2] = y * z * t - x * s
    R[2, 0] = z * x * t - y * s
    R[2, 1] = z * y * t + x * s
    R[2, 2] = c + z * z * t


@kernel
def cross(a, b, out):
    """out = a x b (out must not alias a or b)."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@kernel
def cross_add(a, b, out, scale):
    """out += scale * (a x b)."""
    out[0] += scale * (a[1] * b[2] - a[2] * b[1])
    out[1] += scale * (a[2] * b[0] - a[0] * b[2])
    out[2] += scale * (a[0] * b[1] - a[1] * b[0])


@kernel
def matvec(R, v, out):
    """out = R v for 3x3 R."""
    for i in range(3):
        out[i] = R[i, 0] * v[0] + R[i, 1] * v[1] + R[i, 2] * v[2]


@kernel
def matTvec(R, v, out):
    """out = R^T v for 3x3 R."""
    for i in range(3):
        out[i] = R[0, i] * v[0] + R[1, i] * v[1] + R[2, i] * v[2]


@kernel
def matmul3(A, B, out):
    """out = A B for 3x3 matrices (out must not alias)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@kernel
def matmul3T(A, B, out):
    """out = A B^T for 3x3 matrices."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[j, 0] + A[i, 1] * B[j, 1] + A[i, 2] * B[j, 2]


def rotation_matrix(q) -> np.ndarray:
    """3x3 rotation matrix of quaternion q through the compiled kernel (build-time code that imports no
    numba uses `kanemb.description.rotations.rotation_matrix`, the same arithmetic)."""
    R = np.empty((3, 3))
    quat_to_matrix(np.asarray(q, dtype=float), R)
    return R


@kernel
def load33(A, k):
    """The 3x3 matrix A[k] as 9 row-major scalars (A: (n, 3, 3))."""
    return (
        A[k, 0, 0],
        A[k, 0, 1],
        A[k, 0, 2],
        A[k, 1, 0],
        A[k, 1, 1],
        A[k, 1, 2],
        A[k, 2, 0],
        A[k, 2, 1],
        A[k, 2, 2],
    )


@kernel
def rotate_tensor33(r00, r01, r02, r10, r11, r12, r20, r21, r22, B):
    """(R B) R^T as 9 row-major scalars: a body-axes tensor B (3, 3) in the axes R maps to."""
    t00, t01, t02, t10, t11, t12, t20, t21, t22 = mul33(
        r00,
        r01,
        r02,
        r10,
        r11,
        r12,
        r20,
        r21,
        r22,
        B[0, 0],
        B[0, 1],
        B[0, 2],
        B[1, 0],
        B[1, 1],
        B[1, 2],
        B[2, 0],
        B[2, 1],
        B[2, 2],
    )
    return mul33(t00, t01, t02, t10, t11, t12, t20, t21, t22, r00, r10, r20, r01, r11, r21, r02, r12, r22)


@kernel
def mul33(a00, a01, a02, a10, a11, a12, a20, a21, a22, b00, b01, b02, b10, b11, b12, b20, b21, b22):
    """Product A B of two row-major 3x3 matrices given as scalars (a 9-tuple, no array traffic)."""
    return (
        a00 * b00 + a01 * b10 + a02 * b20,
        a00 * b01 + a01 * b11 + a02 * b21,
        a00 * b02 + a01 * b12 + a02 * b22,
        a10 * b00 + a11 * b10 + a12 * b20,
        a10 * b01 + a11 * b11 + a12 * b21,
        a10 * b02 + a11 * b12 + a12 * b22,
        a20 * b00 + a21 * b10 + a22 * b20,
        a20 * b01 + a21 * b11 + a22 * b21,
        a20 * b02 + a21 * b12 + a22 * b22,
    )
