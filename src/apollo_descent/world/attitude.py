"""TRUTH: the LM body attitude. The DAP drives the body to its reference gimbal angles; R-695
notes the reference attitude is a good measure of the real one. Modelled per gimbal axis at the
10 Hz DAP rate: the body rate follows the reference rate plus a proportional correction, both
limited in rate and angular acceleration (RCS authority). Gimbal order: X outer, Y inner, Z middle.
"""

from __future__ import annotations

import math

from ..jit import kernel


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


@kernel
def follow_reference(thB, rateB, thRB, rateRB, dt, P):
    """One DAP cycle: body gimbal angles thB (3) and rates rateB (3) toward the reference thRB
    moving at rateRB, both modified in place (nothing returned: no array references to count)."""
    for i in range(3):
        err = wrap(thRB[i] - thB[i])
        want = rateRB[i] + P.ATT_GAIN * err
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
