"""TRUTH: the Moon. Point-mass gravity, rotation, the landing-site radius and an optional
along-track terrain profile (piecewise linear, heights relative to the site radius).

Constants: [L099 CONTROLLED_CONSTANTS] MUM = 4.902778e12 m^3/s^2, OMEGMOON = 2.66169947e-6 rad/s.
"""

from __future__ import annotations

import numpy as np

from ..jit import kernel
from ..vec import norm, scale

MU_MOON = 4.902778e12  # m^3/s^2
OMEGA_MOON = 2.66169947e-6  # rad/s, sidereal rotation
R_MOON = 1738090.0  # m, LGC default lunar radius (/LAND/); missions use the site radius


@kernel
def gravity(R, MU):
    """Point-mass gravitational acceleration at R (m/s^2)."""
    r = norm(R)
    return scale(-MU / (r * r * r), R)


@kernel
def terrain_height(x, XS, HS):
    """Terrain height (m, relative to the site radius) at along-track coordinate x (m, negative
    before the site), linear between the profile points (XS ascending), constant outside them;
    0 when the profile is empty."""
    n = XS.shape[0]
    if n == 0:
        return 0.0
    if x <= XS[0]:
        return HS[0]
    if x >= XS[n - 1]:
        return HS[n - 1]
    i = np.searchsorted(XS, x) - 1
    f = (x - XS[i]) / (XS[i + 1] - XS[i])
    return HS[i] + f * (HS[i + 1] - HS[i])
