"""Onboard navigation, inertial part (the LGC's SERVICER, every 2 s; spec control_and_radar.md §1).

The state vector is advanced by the average-G method from the PIPA velocity increment measured
over the pass, with gravity averaged between the old and new positions, and the mass estimate is
decremented by the rocket equation from the measured velocity change. Landing-radar
incorporation comes with the navigation issue.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel
from ..lr_geometry import antenna_to_body, beams_antenna
from ..vec import axpy, dot, mtxv, norm, unit
from .ignition import gravity


@kernel
def average_g(RP, VP, GP, DV, dt, MU):
    """Average-G update over ``dt`` with PIPA increment ``DV`` (platform, m/s).

    R1 = R0 + dt (V0 + DV/2 + G0 dt/2);  G1 = g(R1);  V1 = V0 + DV + dt (G0 + G1)/2.
    Returns (RP, VP, GP) at the new PIPA time.
    """
    R1 = (RP[0] + dt * (VP[0] + 0.5 * DV[0] + 0.5 * dt * GP[0]),
          RP[1] + dt * (VP[1] + 0.5 * DV[1] + 0.5 * dt * GP[1]),
          RP[2] + dt * (VP[2] + 0.5 * DV[2] + 0.5 * dt * GP[2]))
    G1 = gravity(R1, MU)
    V1 = (VP[0] + DV[0] + 0.5 * dt * (GP[0] + G1[0]),
          VP[1] + DV[1] + 0.5 * dt * (GP[1] + G1[1]),
          VP[2] + DV[2] + 0.5 * dt * (GP[2] + G1[2]))
    return R1, V1, G1


@kernel
def mass_update(MASS, DV, DPSVEX):
    """[L099 SERVICER MASSMON] m <- m - m |DV| / VEX (first order of the rocket equation per pass)."""
    return MASS - MASS * norm(DV) / DPSVEX


# ---------------------------------------------------------------------------------------------
# Landing-radar incorporation (SERVICER R12; spec control_and_radar.md §7)
# ---------------------------------------------------------------------------------------------

XI = math.radians(20.38)  # altimeter beam 20.38 deg from -XA toward -ZA [L099 HBEAMANT]

# slots of the LR memory array carried between passes
LR_READLR = 0  # 1.0 once HCALC < 50 000 ft
LR_PERMIT = 1  # crew permission (V57 sets, V58 clears)
LR_STIL_H = 2  # good altitude readings still to discard (STILBAD)
LR_STIL_V = 3  # good velocity readings still to discard
LR_VSELECT = 4  # next velocity axis: 0 = X, 1 = Y, 2 = Z (cycling X -> Y -> Z)
LR_POSTHG = 5  # past high gate (reasonableness test armed)
LR_NOREAD = 6  # repositioning in progress: no LR reading
LR_TREPOS = 7  # time repositioning started
LR_POS2 = 8  # onboard beam set of position 2 in use
LR_LASTLOW = 9  # low-scale discrete of the previous altitude reading (-1 none)
LR_ALARM523 = 10
LR_NREJ_H = 11  # rejected altitude readings
LR_NREJ_V = 12
LR_DH = 13  # last displayed Delta-H (LR minus computed altitude), m
LR_DV = 14  # last velocity innovation, m/s
LR_WH = 15
LR_WV = 16
LR_NUSED_H = 17
LR_NUSED_V = 18
LR_HGOOD = 19  # 1.0 once the first altitude reading was used
LR_VGOOD = 20
LR_HMEAS = 21  # last measured altitude along the vertical, m
LR_N = 24

# bits of the flags returned by lr_pass
LRF_HIGH_GATE = 1
LRF_POS2 = 2
LRF_ALARM523 = 4
LRF_FIRST_H = 8
LRF_FIRST_V = 16


@kernel
def lr_init(permit, K):
    """LR memory at P63 (SETPOS1: both STILBAD counters at 2, VSELECT at X)."""
    LRS = np.zeros(LR_N)
    LRS[LR_PERMIT] = 1.0 if permit else 0.0
    LRS[LR_STIL_H] = K.STILBAD
    LRS[LR_STIL_V] = K.STILBAD
    LRS[LR_LASTLOW] = -1.0
    LRS[LR_DH] = np.nan
    LRS[LR_DV] = np.nan
    LRS[LR_HMEAS] = np.nan
    return LRS


@kernel
def lr_beams_nb(position2, K):
    """Onboard beam vectors in NB axes from the pad-loaded antenna angles ([L099 SETPOS]):
    rows HBEAM, VX, VY, VZ (the altimeter beam and the antenna axes)."""
    if position2:
        M = antenna_to_body(K.LRALPHA2, K.LRBETA2)
    else:
        M = antenna_to_body(K.LRALPHA, K.LRBETA1)
    b4 = beams_antenna(0.0, XI)[3]  # the altimeter beam (its row does not depend on LAMBDA)
    OUT = np.empty((4, 3))
    for i in range(3):
        OUT[0, i] = M[i, 0] * b4[0] + M[i, 1] * b4[1] + M[i, 2] * b4[2]
        OUT[1, i] = M[i, 0]
        OUT[2, i] = M[i, 1]
        OUT[3, i] = M[i, 2]
    return OUT


@kernel
def lr_altitude_update(RP, counts_low, HBEAM_NB, CBP, LAND_R, post_hg, use, terrain_dh, K):
    """POSUPDAT (spec §7.3). counts_low: altimeter counts in low-scale units. Returns
    (RP, dH, accepted, W_H, h_meas). ``use``: incorporation permitted (V57 and above HLROFF)."""
    # (1) slant range
    S = K.HSCAL * counts_low
    # (2) measured altitude along the local vertical; HBEAM points down
    HB = mtxv(CBP, HBEAM_NB)
    u = unit(RP)
    h_meas = S * (-dot(HB, u))
    # (3) Delta-H = LR minus computed altitude (displayed, N63)
    HCALC = norm(RP) - LAND_R
    dH = h_meas - HCALC + terrain_dh
    # (5) reasonableness test, armed at high gate
    accepted = True
    if post_hg and abs(dH) >= K.DELQFIX + HCALC / K.ALT_TEST_DIV:
        accepted = False
    # (6) weight by altitude and update along the local vertical
    W = K.LRWH * (1.0 - HCALC / K.LRHMAX) if HCALC < K.LRHMAX else 0.0
    if W < 0.0:
        W = 0.0
    if accepted and use:
        return axpy(W * dH, u, RP), dH, accepted, W, h_meas
    return (RP[0], RP[1], RP[2]), dH, accepted, W, h_meas


@kernel
def lr_velocity_weight(axis, speed, terminal, K):
    """Velocity-update weight (spec §7.4 step 6); the same per-axis values in every load known."""
    if terminal:
        return K.LRWVFF
    if speed > K.LRVMAX:
        return 0.0
    if speed > K.LRVF:
        return K.LRWV * (1.0 - speed / K.LRVMAX)
    return K.LRWVF


@kernel
def lr_velocity_update(VP, VREL_U, VMEAS, axis, VBEAM_P, terminal, use, K):
    """VELUPDAT (spec §7.4), one antenna axis. VMEAS: sum over five samples of (count - 12288);
    VREL_U: the surface-relative velocity at the mid-sampling time. Returns (VP, dV, accepted, W)."""
    if axis == 0:
        scal = K.VXSCAL
    elif axis == 1:
        scal = K.VYSCAL
    else:
        scal = K.VZSCAL
    # (2) measured velocity along the (signed) antenna axis
    Vm = VMEAS * scal / 5.0
    # (4) innovation
    dV = Vm - dot(VREL_U, VBEAM_P)
    # (5) reasonableness test
    speed = norm(VREL_U)
    accepted = abs(dV) < K.VELTEST_BASE + speed / 8.0
    # (6) weight, (7) update
    W = lr_velocity_weight(axis, speed, terminal, K)
    if accepted and use:
        return axpy(W * dV, VBEAM_P, VP), dV, accepted, W
    return (VP[0], VP[1], VP[2]), dV, accepted, W


@kernel
def terrain_model_dh(x, ABSC, SLOPE):
    """L210 terrain model (spec §7.6): terrain elevation under the altimeter footprint relative to
    the site, added to Delta-H. x: footprint downrange (negative before the site); ABSC (ascending,
    negative, the last one nearest the site) and SLOPE (dh/dx) of the pad-loaded segments."""
    n = ABSC.shape[0]
    dh = 0.0
    upper = 0.0  # ABSC_{k+1}, with ABSC_n = 0 at the site
    for kk in range(n - 1, -1, -1):
        lo = ABSC[kk]
        xe = x if x > lo else lo
        if xe < upper:
            dh += SLOPE[kk] * (xe - upper)
        if x >= lo:
            break
        upper = lo
    return dh
