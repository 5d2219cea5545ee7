"""3-vector and 3x3 helpers for compiled code.

Written out element by element on purpose: numpy's ``@`` on tiny arrays goes through BLAS, which
is slow in numba and needs scipy. ``CXY`` rows are X-frame axes in Y coordinates, so
``vX = mxv(CXY, vY)`` and ``vY = mtxv(CXY, vX)`` (R-695 convention).
"""

from __future__ import annotations

import math

import numpy as np

from .jit import kernel


@kernel
def vec3(x, y, z):
    v = np.empty(3)
    v[0] = x
    v[1] = y
    v[2] = z
    return v


@kernel
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel
def norm(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@kernel
def cross(a, b):
    c = np.empty(3)
    c[0] = a[1] * b[2] - a[2] * b[1]
    c[1] = a[2] * b[0] - a[0] * b[2]
    c[2] = a[0] * b[1] - a[1] * b[0]
    return c


@kernel
def unit(a):
    """a/|a|; the zero vector is returned unchanged (callers test for it where it matters)."""
    n = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    u = np.empty(3)
    if n > 0.0:
        u[0] = a[0] / n
        u[1] = a[1] / n
        u[2] = a[2] / n
    else:
        u[0] = 0.0
        u[1] = 0.0
        u[2] = 0.0
    return u


@kernel
def add(a, b):
    c = np.empty(3)
    c[0] = a[0] + b[0]
    c[1] = a[1] + b[1]
    c[2] = a[2] + b[2]
    return c


@kernel
def sub(a, b):
    c = np.empty(3)
    c[0] = a[0] - b[0]
    c[1] = a[1] - b[1]
    c[2] = a[2] - b[2]
    return c


@kernel
def scale(s, a):
    c = np.empty(3)
    c[0] = s * a[0]
    c[1] = s * a[1]
    c[2] = s * a[2]
    return c


@kernel
def axpy(s, a, b):
    """s*a + b."""
    c = np.empty(3)
    c[0] = s * a[0] + b[0]
    c[1] = s * a[1] + b[1]
    c[2] = s * a[2] + b[2]
    return c


@kernel
def mxv(M, v):
    """M v (M rows = axes of the new frame: frame change old -> new)."""
    c = np.empty(3)
    c[0] = M[0, 0] * v[0] + M[0, 1] * v[1] + M[0, 2] * v[2]
    c[1] = M[1, 0] * v[0] + M[1, 1] * v[1] + M[1, 2] * v[2]
    c[2] = M[2, 0] * v[0] + M[2, 1] * v[1] + M[2, 2] * v[2]
    return c


@kernel
def mtxv(M, v):
    """M^T v (back to the old frame)."""
    c = np.empty(3)
    c[0] = M[0, 0] * v[0] + M[1, 0] * v[1] + M[2, 0] * v[2]
    c[1] = M[0, 1] * v[0] + M[1, 1] * v[1] + M[2, 1] * v[2]
    c[2] = M[0, 2] * v[0] + M[1, 2] * v[1] + M[2, 2] * v[2]
    return c


@kernel
def mxm(A, B):
    C = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            C[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
    return C


@kernel
def transpose(A):
    C = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            C[i, j] = A[j, i]
    return C


@kernel
def rows(x, y, z):
    """3x3 matrix with rows x, y, z (CGP from its axes XG, YG, ZG)."""
    C = np.empty((3, 3))
    for j in range(3):
        C[0, j] = x[j]
        C[1, j] = y[j]
        C[2, j] = z[j]
    return C


@kernel
def limit(x, L):
    """LIMIT(x, L) = sign(x) * min(|x|, L) (R-695 helper)."""
    if x > L:
        return L
    if x < -L:
        return -L
    return x


@kernel
def rotate_about(v, axis, angle):
    """Rotate v by ``angle`` (right-handed) about the unit vector ``axis`` (Rodrigues)."""
    c = math.cos(angle)
    s = math.sin(angle)
    k = cross(axis, v)
    d = dot(axis, v)
    r = np.empty(3)
    for i in range(3):
        r[i] = v[i] * c + k[i] * s + axis[i] * d * (1.0 - c)
    return r
