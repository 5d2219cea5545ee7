"""R-695 Figure 6: the P63, P64 Guidance Algorithm (Eqs 6.1-6.24), and its polynomial blocks.

Platform frame P (inertial, moon-centred; XP through the nominal site at TLAND, ZP forward in
the orbit plane). Guidance frame G: origin at the current site, XG up, ZG forward, YG = ZG x XG.
``CGP`` rows are XG, YG, ZG in P (vG = CGP vP). ``CBP`` rows are XB, YB, ZB in P.
Target-referenced time ``T`` is negative before the target point. SI units.

Targets of a phase are one (4, 3) array ``TG`` whose rows are RTG, VTG, ATG, JTG (only JTG_Z is
used on board, to solve for T; STG is not used on board at all).

Sources: the R-695 text (exact Eqs 7, 9, 11, 12) and the Luminary listings for the figure's
boxes, as reconstructed in ../shared/spec/guidance.md §3-4.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel
from ..vec import axpy, cross, dot, mtxv, mxv, norm, rows, scale, sub, unit

P63 = 63
P64 = 64

ALARM_NONE = 0
ALARM_1406 = 1406  # Newton iteration for T did not converge


# ---------------------------------------------------------------------------------------------
# Polynomial building blocks (spec guidance.md §3, exact)
# ---------------------------------------------------------------------------------------------


@kernel
def achieved_jerk_snap(T, RTG, VTG, ATG, RG, VG):
    """Eq 9: jerk and snap at the target point of the quartic through (RTG, VTG, ATG) at T = 0
    and the current (RG, VG) at T."""
    JTGA = np.empty(3)
    STGA = np.empty(3)
    T2 = T * T
    T3 = T2 * T
    T4 = T3 * T
    for i in range(3):
        JTGA[i] = (-24.0 / T3 * RTG[i] - 18.0 / T2 * VTG[i] - 6.0 / T * ATG[i]
                   + 24.0 / T3 * RG[i] - 6.0 / T2 * VG[i])
        STGA[i] = (72.0 / T4 * RTG[i] + 48.0 / T3 * VTG[i] + 12.0 / T2 * ATG[i]
                   - 72.0 / T4 * RG[i] + 24.0 / T3 * VG[i])
    return JTGA, STGA


@kernel
def guidance_equation(T, TP, RTG, VTG, ATG, RG, VG):
    """Eq 11, the Apollo guidance equation: the acceleration command at predicted time TP.

    r = TP/T. With TP = T (no lead time) this is Eq 7: 12(RTG-RG)/T^2 + 6(VTG+VG)/T + ATG.
    """
    r = TP / T
    c_r = (3.0 * r * r - 2.0 * r) * 12.0 / (T * T)
    c_vt = (4.0 * r * r - 3.0 * r) * 6.0 / T
    c_v = (2.0 * r * r - r) * 6.0 / T
    c_a = 6.0 * r * r - 6.0 * r + 1.0
    ACG = np.empty(3)
    for i in range(3):
        ACG[i] = c_r * (RTG[i] - RG[i]) + c_vt * VTG[i] + c_v * VG[i] + c_a * ATG[i]
    return ACG


@kernel
def jerk_constraint(T, JTGZ, ATGZ, VTGZ, RTGZ, RGZ, VGZ):
    """Eq 12 (numerator of 6.12) and its derivative in T (the denominator of 6.12)."""
    f = JTGZ * T * T * T + 6.0 * ATGZ * T * T + (18.0 * VTGZ + 6.0 * VGZ) * T + 24.0 * (RTGZ - RGZ)
    fp = 3.0 * JTGZ * T * T + 12.0 * ATGZ * T + 18.0 * VTGZ + 6.0 * VGZ
    return f, fp


@kernel
def solve_T(T, TG, RGZ, VGZ, PRECROOT, MAXROOTITER):
    """Eqs 6.12-6.13: Newton's method on Eq 12 from the starting estimate T.

    Converged when |dT| <= PRECROOT*|T_start| (the LGC's relative tolerance, 2^-7); gives up
    after MAXROOTITER iterations. Returns (T, converged, iterations).
    """
    tol = PRECROOT * abs(T)
    n = 0
    while n < MAXROOTITER:
        n += 1
        # (6.12)
        f, fp = jerk_constraint(T, TG[3, 2], TG[2, 2], TG[1, 2], TG[0, 2], RGZ, VGZ)
        if fp == 0.0 or not math.isfinite(f / fp):
            return T, False, n
        dT = f / fp
        T = T - dT
        # (6.13)
        if abs(dT) <= tol:
            return T, True, n
    return T, False, n


# ---------------------------------------------------------------------------------------------
# The boxes of Figure 6
# ---------------------------------------------------------------------------------------------


@kernel
def landing_site_update(LP, dt, WMOONP):
    """(6.1) LP <- |LP| unit(LP + dt WMOONP x LP): trig-free, preserves the lunar radius."""
    r = norm(LP)
    return scale(r, unit(axpy(dt, cross(WMOONP, LP), LP)))


@kernel
def redesignate(LP, RP, CBP, dAZ, dEL, DEPRCRIT):
    """(6.2-6.7) Move the site by the angles dAZ (right +) and dEL (downrange +), in rad.

    The caller fetches and resets the NCAZ/NCEL accumulators (6.2) and passes the counts times
    the increment per count.
    """
    YB = CBP[1]
    # (6.3) rotate LOSP by small angles about two axes normal to it: elevation about YB,
    # azimuth about LOSP x YB (which lies in the ZB,XB plane). Not re-normalised (as the LGC).
    u = unit(sub(LP, RP))
    w = cross(YB, u)
    up = np.empty(3)
    for i in range(3):
        up[i] = u[i] + dAZ * YB[i] + dEL * w[i]
    # (6.5) no redesignation beyond the horizon
    if up[0] > DEPRCRIT:
        up[0] = DEPRCRIT
    # (6.6) scale so that the displaced point lies at the XP level of the old site
    k = (LP[0] - RP[0]) / up[0]
    # (6.7) the new site directly beneath the displaced point
    return scale(norm(LP), unit(axpy(k, up, RP)))


@kernel
def lpd_angle(LP, RP, CBP):
    """(6.8) theta_LPD = arccos(LOSP . ZB), rad."""
    LOSP = unit(sub(LP, RP))
    c = dot(LOSP, CBP[2])
    if c > 1.0:
        c = 1.0
    elif c < -1.0:
        c = -1.0
    return math.acos(c)


@kernel
def guidance_state(RP, VP, LP, CGP, WMOONP):
    """(6.9) RG = CGP(RP - LP), VG = CGP(VP - WMOONP x RP): site-centred, surface-relative."""
    RG = mxv(CGP, sub(RP, LP))
    VG = mxv(CGP, sub(VP, cross(WMOONP, RP)))
    return RG, VG


@kernel
def thrust_acceleration_command(ACG, CGP, GP, MASS, K):
    """(6.16-6.18) AFCP = CGP^T ACG - GP and UNFCP = unit(AFCP).

    With K.HORIZ_LIMIT = 1 the LGC's horizontal-priority limiting (AFCCALC2, not in the R-695
    figure) shortens the platform-Z part of the vector used for the direction, so that the X and
    Y parts are honoured first when the demand exceeds HIGHESTF/MASS; |AFCP| goes to THROT
    unchanged.
    """
    # (6.16)
    ACP = mtxv(CGP, ACG)
    # (6.17)
    AFCP = sub(ACP, GP)
    AFD = AFCP.copy()
    if K.HORIZ_LIMIT > 0.5:
        amax = K.HIGHESTF / MASS
        h2 = amax * amax - AFD[0] * AFD[0] - AFD[1] * AFD[1]
        h = math.sqrt(h2) if h2 > 0.0 else 0.0
        if AFD[2] < -h:
            AFD[2] = -h
        elif AFD[2] > h:
            # DEVIATION(L099 AFCCALC2): the LGC limits only the (normal, negative) braking sense;
            # the symmetric limit is the mathematically consistent form and never binds nominally.
            AFD[2] = h
    # (6.18)
    UNFCP = unit(AFD)
    return AFCP, UNFCP


@kernel
def window_command(phase, RP, LP, CGP, CBP, K):
    """(6.19-6.21) Unit window command.

    P64: mix the line of sight LOSP and the forward vector FORP = ZG by PROJ, so that the site is
    centred in the window while the LPD angle is below 65 deg, a forward-facing attitude is
    commanded above 75 deg, and the mixture is linear in cos(theta_LPD) between.
    P63: windows up, UNWCP = unit(RP) (LGC EXBRAK; RECONSTRUCTED for R-695's figure).
    """
    if phase == P63:
        return unit(RP)
    # (6.19)
    LOSP = unit(sub(LP, RP))
    FORP = CGP[2]
    # (6.20)
    PROJ = dot(cross(LOSP, CBP[0]), CGP[1])
    # (6.21)
    w = (PROJ - K.PROJMIN) / (K.PROJMAX - K.PROJMIN)
    if w < 0.0:
        w = 0.0
    elif w > 1.0:
        w = 1.0
    W = np.empty(3)
    for i in range(3):
        W[i] = w * LOSP[i] + (1.0 - w) * FORP[i]
    return unit(W)


@kernel
def erect_guidance_frame(LP, RP, VP, WMOONP, KGAIN, T):
    """(6.22-6.24) Guidance frame for the next pass.

    K = 1 (P63) orients it so that the crossrange jerk at the target point is zero; K = 0 (P64)
    puts ZG in the vertical plane containing the line of sight.
    """
    # (6.22)
    XG = unit(LP)
    VREL = sub(VP, cross(WMOONP, RP))
    D = axpy(-KGAIN * T / 4.0, VREL, sub(RP, LP))
    # (6.23)
    YG = unit(cross(XG, D))
    # (6.24)
    ZG = cross(XG, YG)
    return rows(XG, YG, ZG)


@kernel
def phase_gain_window(phase, K):
    """K, TCGF, TCGI of the phase (P63 braking or P64 approach)."""
    if phase == P63:
        return K.GAINBRAK, K.TCGFBRAK, K.TCGIBRAK
    return K.GAINAPPR, K.TCGFAPPR, K.TCGIAPPR


@kernel
def guidance_pass(t, RP, VP, GP, CBP, MASS, dAZ, dEL, phase, TG, LP, tOLD, T, CGP, WMOONP, K):
    """One pass of Figure 6 (P63 or P64), Eqs 6.1-6.24 in order.

    Inputs: clock time ``t`` of the state (PIPA time), navigated RP, VP, gravity GP, current
    attitude CBP, mass estimate, redesignation angles dAZ, dEL (counts times the increment; 0 when
    not permitted), ``phase`` (63/64), targets ``TG`` of the phase. Carried memory: LP, tOLD, T,
    CGP (returned updated). Outputs AFCP (thrust-acceleration command, its magnitude goes to THROT),
    UNFCP, UNWCP, and for display RG, VG, theta_LPD. ``alarm`` is 1406 when the T iteration
    failed: the LGC then skips steering for the cycle (AFCP, UNFCP, UNWCP are returned as NaN and
    the caller keeps its previous commands), T stays at its starting estimate.
    """
    alarm = ALARM_NONE
    dt = t - tOLD
    # (6.1) landing-site update for lunar rotation
    LP = landing_site_update(LP, dt, WMOONP)
    # (6.2)-(6.7) landing-site redesignation
    if dAZ != 0.0 or dEL != 0.0:
        LP = redesignate(LP, RP, CBP, dAZ, dEL, K.DEPRCRIT)
    # (6.8) LPD angle
    thetaLPD = lpd_angle(LP, RP, CBP)
    # (6.9) state in guidance coordinates
    RG, VG = guidance_state(RP, VP, LP, CGP, WMOONP)
    # (6.10) good starting estimate of T; (6.11)
    T = T + dt
    tOLD = t
    # (6.12)-(6.13) Newton solution of Eq 12
    Tn, ok, _ = solve_T(T, TG, RG[2], VG[2], K.PRECROOT, K.MAXROOTITER)
    KGAIN, TCGF, TCGI = phase_gain_window(phase, K)
    if not ok:
        alarm = ALARM_1406
        nan3 = np.full(3, np.nan)
        return nan3, nan3.copy(), nan3.copy(), LP, tOLD, T, CGP, RG, VG, thetaLPD, alarm
    T = Tn
    # (6.14) predicted time, lead for transport lag; the clamp is the LGC's overflow guard
    TP = T + K.LEADTIME
    if TP > 0.0:
        TP = 0.0
    # (6.15) guidance equation, Eq 11
    ACG = guidance_equation(T, TP, TG[0], TG[1], TG[2], RG, VG)
    # (6.16)-(6.18) thrust-acceleration command and unit thrust command
    AFCP, UNFCP = thrust_acceleration_command(ACG, CGP, GP, MASS, K)
    # (6.19)-(6.21) unit window command
    UNWCP = window_command(phase, RP, LP, CGP, CBP, K)
    # (6.22)-(6.24) guidance-frame erection for the next pass, inside the TCGF/TCGI window
    if abs(T) > TCGF and abs(T) < TCGI:
        CGP = erect_guidance_frame(LP, RP, VP, WMOONP, KGAIN, T)
    return AFCP, UNFCP, UNWCP, LP, tOLD, T, CGP, RG, VG, thetaLPD, alarm


@kernel
def p65_command(RP, VP, GP, LP, CGP, WMOONP, MASS, K):
    """Luminary 099 P65 (automatic velocity nulling): ACG = (V2FG - VG)/TAUVERT in guidance
    coordinates, then the same thrust-acceleration and unit-thrust computation as P63/P64.
    No window command (rotation about XB is left to the crew)."""
    RG, VG = guidance_state(RP, VP, LP, CGP, WMOONP)
    ACG = np.empty(3)
    ACG[0] = (K.V2FG_X - VG[0]) / K.TAUVERT
    ACG[1] = (0.0 - VG[1]) / K.TAUVERT
    ACG[2] = (0.0 - VG[2]) / K.TAUVERT
    AFCP, UNFCP = thrust_acceleration_command(ACG, CGP, GP, MASS, K)
    return AFCP, UNFCP, RG, VG
