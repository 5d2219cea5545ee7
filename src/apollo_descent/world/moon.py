"""TRUTH: the Moon. Point-mass gravity (MU_MOON), rotation, the landing-site radius and an optional
along-track terrain profile (piecewise linear, heights relative to the site radius), and the
truth observables of the LM relative to the (moving) site.

Constants: [L099 CONTROLLED_CONSTANTS] MUM = 4.902778e12 m^3/s^2, OMEGMOON = 2.66169947e-6 rad/s.
"""

from __future__ import annotations

import math

from ..jit import kernel
from ..units import MU_MOON, OMEGA_MOON  # noqa: F401  (m^3/s^2, rad/s: their one home; re-exported)
from ..vec import axpy, cross, dot, norm, rotate_about, sub, unit

R_MOON = 1738090.0  # m, LGC default lunar radius (/LAND/); missions use the site radius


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
    # the last profile point before x (np.searchsorted(XS, x) - 1, as a bisection: 0 <= i < n - 1)
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) // 2
        if XS[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    i = lo - 1
    f = (x - XS[i]) / (XS[i + 1] - XS[i])
    return HS[i] + f * (HS[i + 1] - HS[i])


@kernel
def site_now(S_TLAND, t, TLAND, OMEGA):
    """Truth site (inertial) at t from its position at TLAND (the Moon spins about +YP)."""
    return rotate_about(S_TLAND, (0.0, 1.0, 0.0), OMEGA * (t - TLAND))


@kernel
def truth_obs(R, V, S, NORB, P, XS, HS):
    """Truth quantities relative to the current site S: altitude above the terrain under the LM
    (state point at the footpads), altitude rate, downrange (negative before the site),
    crossrange (+ = LM right of the site), ground range, horizontal and forward speed over the
    surface."""
    up_s = unit(S)
    ALONG = unit(cross(NORB, up_s))  # along-track at the site (the orbit normal is inertial)
    right = cross(ALONG, up_s)
    u = unit(R)
    ang_down = math.atan2(dot(u, ALONG), dot(u, up_s))
    ang_cross = math.atan2(dot(u, right), dot(u, up_s))
    down = P.R_SITE * ang_down
    crossr = P.R_SITE * ang_cross
    c = dot(u, up_s)
    c = 1.0 if c > 1.0 else (-1.0 if c < -1.0 else c)
    rng = P.R_SITE * math.acos(c)
    alt = norm(R) - P.R_SITE - terrain_height(down, XS, HS)
    vrel = sub(V, cross((0.0, P.OMEGA, 0.0), R))
    vr = dot(vrel, u)
    vh_vec = axpy(-vr, u, vrel)
    vh = norm(vh_vec)
    fwd = dot(vh_vec, unit(axpy(-dot(ALONG, u), u, ALONG)))
    return alt, vr, down, crossr, rng, vh, fwd
