"""3-vector and 3x3 helpers for compiled code.

Written out element by element on purpose: numpy's ``@`` on tiny arrays goes through BLAS, which
is slow in numba and needs scipy. ``CXY`` rows are X-frame axes in Y coordinates, so
``vX = mxv(CXY, vY)`` and ``vY = mtxv(CXY, vX)`` (R-695 convention).

3-vector results are plain tuples ``(x, y, z)``: in compiled code a tuple lives in registers, while
every small numpy array is a heap allocation (about 25 ns with its release, and ~100 000 of them
per descent were most of a flight's cost). Arguments may be arrays or tuples alike; copy a result
into an array with ``a[:] = v`` where an array is needed. Never use ``+`` or ``*`` on these
results: on tuples they concatenate and repeat (use add/sub/scale/axpy).
"""

from __future__ import annotations

import math

import numpy as np

from .jit import kernel


@kernel
def vec3(x, y, z):
    return (x, y, z)


@kernel
def arr(v):
    """A new float array holding the 3-vector ``v`` (array or tuple)."""
    a = np.empty(3)
    a[0] = v[0]
    a[1] = v[1]
    a[2] = v[2]
    return a


@kernel
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel
def norm(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@kernel
def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@kernel
def unit(a):
    """a/|a|; the zero vector is returned unchanged (callers test for it where it matters)."""
    n = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    if n > 0.0:
        return (a[0] / n, a[1] / n, a[2] / n)
    return (0.0, 0.0, 0.0)


@kernel
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@kernel
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@kernel
def scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


@kernel
def axpy(s, a, b):
    """s*a + b."""
    return (s * a[0] + b[0], s * a[1] + b[1], s * a[2] + b[2])


@kernel
def mxv(M, v):
    """M v (M rows = axes of the new frame: frame change old -> new)."""
    return (M[0, 0] * v[0] + M[0, 1] * v[1] + M[0, 2] * v[2],
            M[1, 0] * v[0] + M[1, 1] * v[1] + M[1, 2] * v[2],
            M[2, 0] * v[0] + M[2, 1] * v[1] + M[2, 2] * v[2])


@kernel
def mtxv(M, v):
    """M^T v (back to the old frame)."""
    return (M[0, 0] * v[0] + M[1, 0] * v[1] + M[2, 0] * v[2],
            M[0, 1] * v[0] + M[1, 1] * v[1] + M[2, 1] * v[2],
            M[0, 2] * v[0] + M[1, 2] * v[1] + M[2, 2] * v[2])


@kernel
def mxm(A, B):
    C = np.empty((3, 3))
    mxm_into(C, A, B)
    return C


@kernel(forceinline=True)
def mxm_into(C, A, B):
    """C = A B written into the 3x3 array C (which must not be A or B)."""
    for i in range(3):
        for j in range(3):
            C[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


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
def matrix_rows(M):
    """The rows of the 3x3 array M as a tuple of 3-tuples (what :func:`rows` makes an array of)."""
    return ((M[0, 0], M[0, 1], M[0, 2]), (M[1, 0], M[1, 1], M[1, 2]), (M[2, 0], M[2, 1], M[2, 2]))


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
    return (v[0] * c + k[0] * s + axis[0] * d * (1.0 - c),
            v[1] * c + k[1] * s + axis[1] * d * (1.0 - c),
            v[2] * c + k[2] * s + axis[2] * d * (1.0 - c))


@kernel(forceinline=True)
def put(a, v):
    """a[0:3] = v (a tuple or an array), element by element: for ``a[:] = v`` numba makes a view of
    ``a`` and counts references to it at every execution, which its pruning cannot remove inside a
    loop; element writes count nothing."""
    a[0] = v[0]
    a[1] = v[1]
    a[2] = v[2]


@kernel(forceinline=True)
def put_row(A, i, v):
    """A[i, 0:3] = v, element by element (see :func:`put`)."""
    A[i, 0] = v[0]
    A[i, 1] = v[1]
    A[i, 2] = v[2]


@kernel(forceinline=True)
def copy_items(a, b):
    """a[:n] = b[:n] for the n items of the 1-D array b, element by element: a slice assignment from an
    array also has numba compile its shape-mismatch error message (string formatting, about 2 s of the
    cold compile per distinct pair of shapes)."""
    for i in range(b.shape[0]):
        a[i] = b[i]


@kernel(forceinline=True)
def copy_rows(A, B):
    """A[:m, :n] = B for the m x n array B, element by element (see :func:`copy_items`)."""
    for i in range(B.shape[0]):
        for j in range(B.shape[1]):
            A[i, j] = B[i, j]


@kernel(forceinline=True)
def put_rows(A, RW):
    """A[0:3, 0:3] = the matrix of rows RW (three 3-tuples, as :func:`matrix_rows` gives), element by element."""
    put_row(A, 0, RW[0])
    put_row(A, 1, RW[1])
    put_row(A, 2, RW[2])


@kernel(forceinline=True)
def put_identity(A):
    """A[0:3, 0:3] = the 3x3 identity, element by element."""
    for i in range(3):
        for j in range(3):
            A[i, j] = 1.0 if i == j else 0.0


@kernel(forceinline=True)
def put_matrix(A, B):
    """A[0:3, 0:3] = B, element by element (see :func:`put`)."""
    for i in range(3):
        for j in range(3):
            A[i, j] = B[i, j]
