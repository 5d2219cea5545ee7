"""ATT, the Powered-flight Attitude-maneuver Routine (R-695 Figure 15, Eqs 15.1-15.31; R-695 Eq 13
gimbal matrix; docs/equations.md#fig-15).

Every 2 s ATT turns the unit thrust command UNFCP and the unit window command UNWCP (both platform
coordinates) into gimbal-angle increments for the DAP, which applies 1/20 of them every 0.1 s:

  thrust-direction filter (15.1-15.6) -> window fallback (15.7-15.9) -> commanded body frame
  (15.10-15.15) -> commanded gimbal angles, 70 deg middle-gimbal limit (15.16-15.20) -> modular
  changes and the 45 deg rule (15.21-15.23) -> 20 deg per 2 s about three orthogonal axes
  (15.24-15.28) -> DAP increments, body rates and permitted lag angles (15.29-15.31).

Frames: P platform (nonrotating), B body (XB thrust axis, ZB out of the windows), RB the DAP
reference attitude given by the reference gimbal angles θRB = (X_RB, Y_RB, Z_RB) = (outer, inner,
middle) = (CDUXD, CDUYD, CDUZD), CB the commanded body. Matrices ``CBP`` have rows XB, YB, ZB in
platform coordinates (vB = CBP vP). Angles in radians, rates rad/s, accelerations m/s^2 (AFP) and
rad/s^2 (alpha). FLAG ("rotation about XCB allowed") is an int 0/1. Equation numbers inside the
lost figure are reconstructed to fit the report's prose (content high, numbering medium); the
content follows Klumpp's FINDCDUW of Luminary 099/210.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel
from ..vec import axpy, cross, dot, limit, matrix_rows, norm, rows, scale, unit, vec3

#: Δt_DAP/Δt_ATT: fraction of the 2-s gimbal increment the DAP applies every 0.1 s (15.29).
DAP_FRACTION = 0.05
#: s, ATT period Δt_ATT (15.30).
DT_ATT = 2.0
#: m/s^2. RECONSTRUCTED: "too small to form a unit vector" (docs/equations.md#fig-15) taken as below 1e-3 m/s^2,
#: a fifth of one 1 cm/s PIPA quantum in 2 s; the LGC's UNIT only needs a nonzero vector.
AFP_TINY = 1.0e-3

_TWOPI = 2.0 * math.pi


@kernel
def gimbal_matrix(X, Y, Z):
    """CBP(X, Y, Z), the R-695 Eq 13 matrix of the gimbal angles (docs/equations.md#fig-15).

    X outer, Y inner, Z middle gimbal angle (rad). Rows are the body axes XB, YB, ZB in platform
    coordinates; equals Rx(X) Rz(Z) Ry(Y) of passive rotations. Also gives CRBP from θRB.
    """
    C = np.empty((3, 3))
    gimbal_matrix_into(C, X, Y, Z)
    return C


@kernel(forceinline=True)
def gimbal_rows(X, Y, Z):
    """:func:`gimbal_matrix` as its three rows XB, YB, ZB (tuples: no array, as a CUDA thread needs)."""
    SX = math.sin(X)
    CX = math.cos(X)
    SY = math.sin(Y)
    CY = math.cos(Y)
    SZ = math.sin(Z)
    CZ = math.cos(Z)
    # (13) rows XB, YB, ZB
    return ((CZ * CY, SZ, -CZ * SY),
            (-CX * SZ * CY + SX * SY, CX * CZ, CX * SZ * SY + SX * CY),
            (SX * SZ * CY + CX * SY, -SX * CZ, -SX * SZ * SY + CX * CY))


@kernel(forceinline=True)
def gimbal_matrix_into(C, X, Y, Z):
    """:func:`gimbal_matrix` written into the 3x3 array ``C`` (no allocation: the DAP's 10 Hz use)."""
    XB, YB, ZB = gimbal_rows(X, Y, Z)
    C[0, 0], C[0, 1], C[0, 2] = XB
    C[1, 0], C[1, 1], C[1, 2] = YB
    C[2, 0], C[2, 1], C[2, 2] = ZB


@kernel
def gimbal_angles(C):
    """Gimbal angles (X, Y, Z) = (outer, inner, middle) of a body matrix (Eqs 15.16-15.18), rad.

    X and Y are full-circle angles, Z lies in [-90 deg, +90 deg]. Only the ratios of row-Y/row-Z
    elements are used, so the non-unitised rows of CCBP (15.14-15.15) are fine. Near |Z| = 90 deg
    the outer and inner angles are arbitrary (the LGC returns multiples of 90 deg there).
    """
    XB, YB, ZB = matrix_rows(C)
    return gimbal_angles_rows(XB, YB, ZB)


@kernel
def gimbal_angles_rows(XB, YB, ZB):
    """:func:`gimbal_angles` of the body matrix with rows XB, YB, ZB (tuples or arrays)."""
    # (15.16) X_CG = ARCTRIG(-CCBP_ZY, CCBP_YY), outer, full circle
    X = math.atan2(-ZB[1], YB[1])
    # (15.17) Y_CG = ARCTRIG(-CCBP_XZ, CCBP_XX), inner, full circle
    Y = math.atan2(-XB[2], XB[0])
    # (15.18) Z_CG = ARCTRIG(CCBP_XY, sqrt(1 - CCBP_XY^2)), middle
    SZ = XB[1]
    Z = math.atan2(SZ, math.sqrt(max(0.0, 1.0 - SZ * SZ)))
    return X, Y, Z


@kernel
def modsub(a, b):
    """Modular subtraction a ⊖ b: a - b wrapped into (-π, π] (R-695; -170° ⊖ 170° = +20°)."""
    d = a - b
    d -= _TWOPI * math.floor((d + math.pi) / _TWOPI)
    if d > math.pi:
        d -= _TWOPI
    elif d <= -math.pi:
        d += _TWOPI
    return d


@kernel
def thrust_direction_filter(AFP, thetaRB, UNFRB_Y, UNFRB_Z, K):
    """Thrust-direction filter (Eqs 15.1-15.6): estimate of the thrust offset in reference-body axes.

    AFP: measured thrust acceleration (or the 2-s PIPA ΔV; only its direction matters), platform
    coordinates. thetaRB: reference gimbal angles (X_RB, Y_RB, Z_RB), rad. UNFRB_Y, UNFRB_Z: Y and Z
    components of the unit thrust direction in reference-body axes (the X component is never
    formed). Returns the updated (UNFRB_Y, UNFRB_Z); unchanged when |AFP| is too small to give a
    direction.
    """
    if norm(AFP) < AFP_TINY:
        return UNFRB_Y, UNFRB_Z
    XB, YB, ZB = gimbal_rows(thetaRB[0], thetaRB[1], thetaRB[2])  # the rows of CRBP
    # (15.1) AFRB = CRBP AFP
    AFRB = (dot(XB, AFP), dot(YB, AFP), dot(ZB, AFP))
    # (15.2) UNAFRB = UNIT(AFRB)
    UNAFRB = unit(AFRB)
    # (15.3) ΔY = LIMIT(K_F (UNAFRB_Y - UNFRB_Y), 7 mr)
    dY = limit(K.GAINFLTR * (UNAFRB[1] - UNFRB_Y), K.DUNFVLIM)
    # (15.4) ΔZ = LIMIT(K_F (UNAFRB_Z - UNFRB_Z), 7 mr)
    dZ = limit(K.GAINFLTR * (UNAFRB[2] - UNFRB_Z), K.DUNFVLIM)
    # (15.5) UNFRB_Y = LIMIT(UNFRB_Y + ΔY, 129 mr)
    UNFRB_Y = limit(UNFRB_Y + dY, K.UNFVLIM)
    # (15.6) UNFRB_Z = LIMIT(UNFRB_Z + ΔZ, 129 mr)
    UNFRB_Z = limit(UNFRB_Z + dZ, K.UNFVLIM)
    return UNFRB_Y, UNFRB_Z


@kernel
def window_ok(W, UNFCP, K):
    """OK(W): W is not within 15 deg of collinear with UNFCP, (W·UNFCP)^2 <= cos^2 15 deg (15.7)."""
    d = dot(W, UNFCP)
    return d * d <= K.DOTSWFMX


@kernel
def window_fallback(UNWCP, UNFCP, CBP, FLAG, K):
    """Window-command fallback (Eqs 15.7-15.9).

    UNWCP, UNFCP: unit window and thrust commands, platform coordinates. CBP: current body
    attitude (rows XB, YB, ZB in platform). FLAG: 1 if rotation about XCB is allowed (window
    pointing wanted), 0 otherwise. Returns ``(UNWCP, FLAG)`` (a new array; FLAG int).
    """
    flag = 1 if FLAG != 0 else 0
    # (15.7) keep UNWCP if window pointing is wanted and it is not collinear with the thrust
    if flag == 1 and window_ok(UNWCP, UNFCP, K):
        return vec3(UNWCP[0], UNWCP[1], UNWCP[2]), flag
    flag = 0
    # (15.8) UNWCP = CBP_Z, the current body +Z, if it is not collinear with the thrust
    ZB = vec3(CBP[2, 0], CBP[2, 1], CBP[2, 2])
    if window_ok(ZB, UNFCP, K):
        return ZB, flag
    # (15.9) UNWCP = -CBP_X otherwise (Z and -X cannot both be collinear with UNFCP)
    return vec3(-CBP[0, 0], -CBP[0, 1], -CBP[0, 2]), flag


@kernel
def commanded_body(UNFCP, UNWCP, UNFRB_Y, UNFRB_Z):
    """Commanded-body frame CCBP, erected in two steps (Eqs 15.10-15.15): a new 3x3 array
    (:func:`commanded_body_rows`: its rows)."""
    CX, CY, CZ = commanded_body_rows(UNFCP, UNWCP, UNFRB_Y, UNFRB_Z)
    return rows(CX, CY, CZ)


@kernel
def commanded_body_rows(UNFCP, UNWCP, UNFRB_Y, UNFRB_Z):
    """Commanded-body frame CCBP, erected in two steps (Eqs 15.10-15.15), as its rows (tuples).

    Rows XCB, YCB, ZCB in platform coordinates. Row X is unit; rows Y and Z are orthogonal to it and
    to each other but, as in the LGC, not unitised (their length is 1 - O(UNFRB_Z^2), >= 0.9916).
    """
    # (15.10) X1 = UNFCP
    X1 = UNFCP
    # (15.11) Y1 = UNIT(UNWCP x UNFCP)
    Y1 = unit(cross(UNWCP, UNFCP))
    # (15.12) Z1 = X1 x Y1
    Z1 = cross(X1, Y1)
    # (15.13) CCBP_X = UNIT(UNFCP - UNFRB_Y Y1 - UNFRB_Z Z1)
    CCBP_X = unit(axpy(-UNFRB_Z, Z1, axpy(-UNFRB_Y, Y1, UNFCP)))
    # (15.14) CCBP_Y = Z1 x CCBP_X   (no UNIT: the corrections are small)
    CCBP_Y = cross(Z1, CCBP_X)
    # (15.15) CCBP_Z = CCBP_X x CCBP_Y
    CCBP_Z = cross(CCBP_X, CCBP_Y)
    return CCBP_X, CCBP_Y, CCBP_Z


@kernel
def dap_increments(dG):
    """(15.29) δG = ΔG Δt_DAP/Δt_ATT = 0.05 ΔG, the gimbal increment the DAP adds every 0.1 s."""
    # DEVIATION(L099 FINDCDUW CDUWXFR): the flown program's increment DELCDUX = -DELGMB x DT/DELT is a
    # whole number of CDU bits (360 deg / 2^15), the product's high word, truncated toward zero (2-3 bits
    # in P64); the shortfall is carried to the next pass's ΔG, a lag of the desired CDUs that the thrust-
    # direction filter (measuring against them) cannot see. R-695's continuous 0.05 ΔG is kept: with the
    # truncation the apollo11 flight's T on its last P64 pass is 0.8 s later (docs/agc.md, "The two
    # computers").
    return scale(DAP_FRACTION, dG)


@kernel
def lag_angle(w, alpha, DELERLIM):
    """(15.31) one axis's lag angle LIMIT(w |w| / (2 alpha), DELERLIM)."""
    if alpha > 0.0:
        return limit(w * abs(w) / (2.0 * alpha), DELERLIM)
    # RECONSTRUCTED: no authority about this axis -> the largest permitted lag
    return math.copysign(DELERLIM, w) if w != 0.0 else 0.0


@kernel
def att(UNFCP, UNWCP, FLAG, CBP, thetaRB, UNFRB_Y, UNFRB_Z, AFP, alpha, K):
    """One ATT pass (R-695 Fig 15, Eqs 15.1-15.31).

    Inputs (platform coordinates, SI): UNFCP unit thrust command; UNWCP unit window command
    (ignored when FLAG = 0); FLAG 1 if window pointing is wanted (X-axis override inhibited), 0
    otherwise (P66, above 30 000 ft); CBP current body attitude (rows XB, YB, ZB); thetaRB reference
    gimbal angles (X_RB, Y_RB, Z_RB), rad; UNFRB_Y, UNFRB_Z thrust-offset estimate (filter memory);
    AFP measured thrust acceleration, m/s^2; alpha DAP angular accelerations about p, q, r, rad/s^2.

    Returns ``(dG, omega, lag, thetaCG, alarm00401, FLAG, UNFRB_Y, UNFRB_Z)``: dG the gimbal
    increments (X, Y, Z) to be reached in 2 s (the DAP applies dG*0.05 every 0.1 s), rad; omega the
    commanded body rates (p, q, r), rad/s; lag the permitted lag angles, rad; thetaCG the commanded
    gimbal angles (X_CG, Y_CG, Z_CG) after the middle-gimbal limit, rad; alarm00401 1 if the
    commanded middle gimbal angle exceeded 70 deg; FLAG after the fallback and 45 deg rule; the
    updated filter memory.
    """
    flag = 1 if FLAG != 0 else 0
    # (15.1)-(15.6) thrust-direction filter
    UNFRB_Y, UNFRB_Z = thrust_direction_filter(AFP, thetaRB, UNFRB_Y, UNFRB_Z, K)
    # (15.7)-(15.9) window-command fallback
    UNWCP, flag = window_fallback(UNWCP, UNFCP, CBP, flag, K)
    # (15.10)-(15.15) commanded body frame
    CCBP_X, CCBP_Y, CCBP_Z = commanded_body_rows(UNFCP, UNWCP, UNFRB_Y, UNFRB_Z)
    # (15.16)-(15.18) commanded gimbal angles
    X_CG, Y_CG, Z_CG = gimbal_angles_rows(CCBP_X, CCBP_Y, CCBP_Z)
    # (15.19) Z_CG,unlim = Z_CG, kept for the alarm test
    Z_CG_unlim = Z_CG
    # (15.20) Z_CG = LIMIT(Z_CG, 70 deg); X_CG, Y_CG unchanged; alarm 00401 if limited
    Z_CG = limit(Z_CG, K.GIMBAL_LIMIT)
    alarm00401 = 1 if abs(Z_CG_unlim) > K.GIMBAL_LIMIT else 0
    # (15.21) ΔG_i = G_CG,i ⊖ G_RB,i, the smaller arc
    dGX = modsub(X_CG, thetaRB[0])
    dGY = modsub(Y_CG, thetaRB[1])
    dGZ = modsub(Z_CG, thetaRB[2])
    # (15.22) |ΔG_Y| > 45 deg: no rotation about X (stops false starts during large manoeuvres)
    if abs(dGY) > K.FLAGCRIT:
        flag = 0
    # (15.23) |ΔG_Z| > 45 deg: likewise
    if abs(dGZ) > K.FLAGCRIT:
        flag = 0
    SZRB = math.sin(thetaRB[2])
    CZRB = math.cos(thetaRB[2])
    # (15.24) ΔG_Z = LIMIT(ΔG_Z, 20 deg)  (about the middle-gimbal axis Z')
    dGZ = limit(dGZ, K.DAMAX)
    # (15.25) ΔG_Y = LIMIT(cos Z_RB ΔG_Y, 20 deg)/cos Z_RB  (about Y')
    dGY_lim = limit(CZRB * dGY, K.DAMAX) / CZRB
    # (15.26) ΔATT_X = LIMIT(ΔG_X + sin Z_RB ΔG_Y,unlimited, 20 deg)  (about XCB)
    dATTX = limit(dGX + SZRB * dGY, K.DAMAX)
    # (15.27) FLAG = 0: no rotation about X
    if flag == 0:
        dATTX = 0.0
    # (15.28) ΔG_X = ΔATT_X - sin Z_RB ΔG_Y,limited
    dGX = dATTX - SZRB * dGY_lim
    dG = vec3(dGX, dGY_lim, dGZ)
    # (15.29) δG = 0.05 ΔG is applied by the DAP every 0.1 s (dap_increments)
    # (15.30) ω_RB, body rates (p, q, r) from the gimbal rates; X, Z reference angles
    SXRB = math.sin(thetaRB[0])
    CXRB = math.cos(thetaRB[0])
    omega = vec3(
        (dGX + SZRB * dGY_lim) / DT_ATT,
        (CZRB * CXRB * dGY_lim + SXRB * dGZ) / DT_ATT,
        (-CZRB * SXRB * dGY_lim + CXRB * dGZ) / DT_ATT,
    )
    # (15.31) θLAG_i = LIMIT(ω_i |ω_i| / (2 α_RB,i), 10 deg)
    lag = (lag_angle(omega[0], alpha[0], K.DELERLIM), lag_angle(omega[1], alpha[1], K.DELERLIM),
           lag_angle(omega[2], alpha[2], K.DELERLIM))
    thetaCG = vec3(X_CG, Y_CG, Z_CG)
    return dG, omega, lag, thetaCG, alarm00401, flag, UNFRB_Y, UNFRB_Z
