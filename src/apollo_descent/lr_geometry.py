"""Landing-radar geometry shared by the sensor model (world/radar.py) and the onboard code
(lgc/navigation.py): the beam directions in antenna axes and the antenna-to-body rotation.

The two sides use the same formulas with their own angles: the truth mounting of the antenna and
the pad-loaded LRALPHA/LRBETA the LGC believes (docs/equations.md#landing-radar).
"""

from __future__ import annotations

import math

import numpy as np

from .jit import kernel


@kernel
def _row_times(x, RY):
    """The row vector x times the 3x3 matrix RY (rows as tuples)."""
    return (x[0] * RY[0][0] + x[1] * RY[1][0] + x[2] * RY[2][0],
            x[0] * RY[0][1] + x[1] * RY[1][1] + x[2] * RY[2][1],
            x[0] * RY[0][2] + x[1] * RY[1][2] + x[2] * RY[2][2])


@kernel
def antenna_to_body_rows(alpha, beta):
    """:func:`antenna_to_body` as its three rows (tuples: no array, as a CUDA thread needs)."""
    cb, sb = math.cos(beta), math.sin(beta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    RY = ((cb, 0.0, -sb), (0.0, 1.0, 0.0), (sb, 0.0, cb))
    return (_row_times((1.0, 0.0, 0.0), RY), _row_times((0.0, ca, sa), RY), _row_times((0.0, -sa, ca), RY))


@kernel
def antenna_to_body(alpha, beta):
    """M with v_NB = M v_A: Rx'(alpha) Ry'(beta) of [L099 SETPOS] (docs/equations.md#landing-radar)."""
    M = np.empty((3, 3))
    antenna_to_body_into(M, alpha, beta)
    return M


@kernel
def antenna_to_body_into(M, alpha, beta):
    """:func:`antenna_to_body` written into the 3x3 array ``M``."""
    r0, r1, r2 = antenna_to_body_rows(alpha, beta)
    M[0, 0], M[0, 1], M[0, 2] = r0
    M[1, 0], M[1, 1], M[1, 2] = r1
    M[2, 0], M[2, 1], M[2, 2] = r2


@kernel
def altimeter_beam(XI_):
    """The altimeter beam b4 in antenna axes (a unit vector; it does not depend on LAMBDA)."""
    cx, sx = math.cos(XI_), math.sin(XI_)
    return (-cx, 0.0, -sx)


@kernel
def beams_antenna(LAM, XI_):
    """Rows b1, b2, b3 (velocity beams) and b4 (altimeter beam), unit vectors in antenna axes."""
    B = np.empty((4, 3))
    beams_antenna_into(B, LAM, XI_)
    return B


@kernel
def beams_antenna_into(B, LAM, XI_):
    """:func:`beams_antenna` written into the (4, 3) array ``B``."""
    cL, sL, cx, sx = math.cos(LAM), math.sin(LAM), math.cos(XI_), math.sin(XI_)
    B[0, 0], B[0, 1], B[0, 2] = -cL * cx, sL, -cL * sx
    B[1, 0], B[1, 1], B[1, 2] = -cL * cx, -sL, -cL * sx
    B[2, 0], B[2, 1], B[2, 2] = -cL * cx, -sL, cL * sx
    B[3, 0], B[3, 1], B[3, 2] = altimeter_beam(XI_)
