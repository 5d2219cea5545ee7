"""TRUTH: the LM body attitude. The DAP drives the body to its reference gimbal angles; R-695
notes the reference attitude is a good measure of the real one. Modelled per gimbal axis at the
10 Hz DAP rate: the body rate follows the reference rate plus a proportional correction, both
limited in rate and angular acceleration (RCS authority). Gimbal order: X outer, Y inner, Z middle.
"""

from __future__ import annotations

import math

from ..jit import kernel
from ..vec import axpy, cross, dot, scale, unit


@kernel
def wrap(a):
    """Angle wrapped into (-pi, pi]."""
    if -3.0 < a < 3.0:
        return a  # well inside: the formula below would return a itself (floor(...) = 0)
    twopi = 2.0 * math.pi
    a = a - twopi * math.floor((a + math.pi) / twopi)  # now in [-pi, pi)
    if a <= -math.pi:
        a += twopi
    return a


@kernel(forceinline=True)
def follow_reference(thB, rateB, REF, dt, P):
    """One DAP cycle: body gimbal angles thB (3) and rates rateB (3) toward the reference angles
    REF[0] moving at the rates REF[1] (the computer's attitude command), both modified in place
    (nothing returned: no array references to count)."""
    for i in range(3):
        err = wrap(REF[0, i] - thB[i])
        want = REF[1, i] + P.ATT_GAIN * err
        if want > P.ATT_MAXRATE:
            want = P.ATT_MAXRATE
        elif want < -P.ATT_MAXRATE:
            want = -P.ATT_MAXRATE
        dr = want - rateB[i]
        lim = P.ATT_MAXACC * dt
        if dr > lim:
            dr = lim
        elif dr < -lim:
            dr = -lim
        rateB[i] += dr
        thB[i] = wrap(thB[i] + rateB[i] * dt)


@kernel
def attitude_from_thrust_rows(XB, up, windows_up):
    """The rows XB, YB, ZB (tuples) of the body matrix with XB along the given thrust direction and ZB
    windows up (toward ``up``) or down (the attitude the crew sets up for ignition)."""
    z = axpy(-dot(up, XB), XB, up)
    z = unit(z)
    if windows_up < 0.5:
        z = scale(-1.0, z)
    return (XB[0], XB[1], XB[2]), cross(z, XB), z


@kernel
def thrust_dir_body(TRIM_Y, TRIM_Z):
    """Unit thrust vector in body axes: XB tilted by the trim offsets (rad, toward YB and ZB)."""
    return unit((1.0, math.tan(TRIM_Y), math.tan(TRIM_Z)))
