"""TRUTH: one integration substep of the LM's translational motion, mass flow and the IMU's PIPA
accumulation (the "vehicle dynamics" box of R-695 Fig 3).

The engine (:mod:`apollo_descent.world.engine`: DECA pulses, thrust lag) gives the thrust over the
substep; its mean, along the trimmed thrust axis ``uT``, with the RCS ullage thrust along XB,
drives a leapfrog (kick-drift-kick) step in the point-mass lunar field; the accelerometers
(PIPAs) accumulate the non-gravitational velocity change in the (possibly misaligned) platform
axes with their bias and scale-factor errors; the DPS burns propellant at the true exhaust
velocity, the ullage jets at the RCS one.

The state is a float array with named slots (``W_*``) plus the position and velocity arrays, all
updated in place.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel
from ..units import F_RATED
from ..vec import norm, put_identity, scale
from .engine import deca_step, engine_step

# ---- W: the truth scalars ----
W_MASS = 0  # kg
W_PROP = 1  # kg usable DPS propellant left
W_F = 2  # N, actual thrust
W_NDECA = 3  # DECA counter
W_PENDING = 4  # DECA pulses not yet issued (a new throttle command replaces them)
W_ENGINE_ON = 5  # 1.0: DPS commanded on (and not stopped, not out of propellant)
W_ULLAGE_ON = 6  # 1.0: RCS +X ullage firing
W_FORBIDDEN = 7  # s spent with the thrust in the 65-93 % band
W_R_NOW = 8  # |R| at the current position
W_GK = 9  # -mu/|R|^3 at the current position
W_LOW_LEVEL = 10  # 1.0 once the low-level sensor tripped
N_W = 12

#: flags returned by :func:`truth_substep`
EVT_PROP_OUT = 1
EVT_LOW_LEVEL = 2


def new_world(mass, prop) -> np.ndarray:
    """Truth scalars at P63 keying: mass and propellant, engine off."""
    W = np.zeros(N_W)
    W[W_MASS] = mass
    W[W_PROP] = prop
    return W


@kernel
def gravity_factor(W, R, MU):
    """|R| and -mu/|R|^3 of the current position into W (after R changed outside a substep)."""
    r2 = R[0] * R[0] + R[1] * R[1] + R[2] * R[2]
    r_now = math.sqrt(r2)
    W[W_R_NOW] = r_now
    W[W_GK] = -MU / (r2 * r_now)


@kernel(forceinline=True)
def truth_substep(W, R, V, aI, uT, CBPI, Mpl, aligned, PIPA, ia, ir, pipa_bias, pipa_sf, P, h, eng_decay):
    """Advance the truth by h: engine and DECA, forces, leapfrog integration, PIPA accumulation
    (rows ``ia`` and ``ir`` of PIPA), mass flow. ``uT``: unit thrust vector and ``CBPI`` the body axes
    (rows, inertial); ``Mpl``: platform misalignment (``aligned``: none). Returns the events of
    the step (EVT_* bits)."""
    evt = 0
    mass = W[W_MASS]
    prop = W[W_PROP]
    burning = W[W_ENGINE_ON] > 0.5 and prop > 0.0
    ullage = W[W_ULLAGE_ON] > 0.5
    Ndeca, pending = deca_step(W[W_NDECA], W[W_PENDING], h, P.FRATE, P.NSAT)
    W[W_NDECA] = Ndeca
    W[W_PENDING] = pending
    F_old = W[W_F]
    F = engine_step(F_old, Ndeca, burning, eng_decay, P)
    W[W_F] = F
    if F > 0.65 * F_RATED and F < 0.93 * F_RATED:
        W[W_FORBIDDEN] += h
    Fm = 0.5 * (F_old + F)  # mean thrust over the substep (the lag is integrated exactly)
    fa = Fm / mass
    fu = P.ULLAGE_F / mass if ullage else 0.0
    # leapfrog (kick-drift-kick) with the thrust held over the substep; written out in scalars
    # (no temporaries: this is the innermost loop)
    gk = W[W_GK]
    for i in range(3):
        aI[i] = fa * uT[i] + fu * CBPI[0, i]
        V[i] += 0.5 * h * (gk * R[i] + aI[i])
        R[i] += h * V[i]
    # |R| and gravity at the new position: the second kick now, the first of the next substep
    r2 = R[0] * R[0] + R[1] * R[1] + R[2] * R[2]
    r_now = math.sqrt(r2)
    gk_now = -P.MU / (r2 * r_now)
    W[W_R_NOW] = r_now
    W[W_GK] = gk_now
    for i in range(3):
        V[i] += 0.5 * h * (gk_now * R[i] + aI[i])
    # PIPAs measure the non-gravitational acceleration in (misaligned) platform axes
    for i in range(3):
        if aligned:
            am = (1.0 + pipa_sf) * aI[i] + pipa_bias[i]
        else:
            am = (1.0 + pipa_sf) * (Mpl[i, 0] * aI[0] + Mpl[i, 1] * aI[1] + Mpl[i, 2] * aI[2]) + pipa_bias[i]
        PIPA[ia, i] += h * am
        PIPA[ir, i] += h * am
    if burning:
        dm = Fm / P.VEX * h
        if dm > prop:
            dm = prop
        prop -= dm
        mass -= dm
        if prop <= 0.0:
            evt |= EVT_PROP_OUT
            W[W_ENGINE_ON] = 0.0
    if ullage:
        mass -= P.ULLAGE_F / P.RCS_VEX * h
    if W[W_LOW_LEVEL] < 0.5 and prop < P.LOW_LEVEL:
        W[W_LOW_LEVEL] = 1.0
        evt |= EVT_LOW_LEVEL
    W[W_MASS] = mass
    W[W_PROP] = prop
    return evt


@kernel
def small_rotation(phi):
    """Matrix M with v_platform = M v_inertial for a platform rotated by the vector phi (rad): a new
    3x3 array (:func:`small_rotation_into` writes it into one)."""
    M = np.empty((3, 3))
    small_rotation_into(M, phi)
    return M


@kernel
def small_rotation_into(M, phi):
    """:func:`small_rotation` written into the 3x3 array ``M``."""
    a = norm(phi)
    put_identity(M)
    if a == 0.0:
        return
    k = scale(1.0 / a, phi)
    c, s_ = math.cos(a), math.sin(a)
    # passive rotation by angle a about k: M = c I + (1 - c) k k^T - s [k x]
    for i in range(3):
        for j in range(3):
            M[i, j] = (1.0 - c) * k[i] * k[j] + (c if i == j else 0.0)
    M[0, 1] += s_ * k[2]
    M[0, 2] -= s_ * k[1]
    M[1, 0] -= s_ * k[2]
    M[1, 2] += s_ * k[0]
    M[2, 0] += s_ * k[1]
    M[2, 1] -= s_ * k[0]
