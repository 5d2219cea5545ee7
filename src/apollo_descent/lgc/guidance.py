"""R-695 Figure 6: the P63, P64 Guidance Algorithm (Eqs 6.1-6.24), and its polynomial blocks.

Platform frame P (inertial, moon-centred; XP through the nominal site at TLAND, ZP forward in
the orbit plane). Guidance frame G: origin at the current site, XG up, ZG forward, YG = ZG x XG.
``CGP`` rows are XG, YG, ZG in P (vG = CGP vP). ``CBP`` rows are XB, YB, ZB in P.
Target-referenced time ``T`` is negative before the target point. SI units.

Targets of a phase are one (5, 3) array ``TG`` whose rows are RTG, VTG, ATG, JTG, STG (a (4, 3)
array without STG is accepted: STG = 0). The flown explicit equation (Eq 11) and jerk criterion
(Eq 12) use only RTG, VTG, ATG and JTG_Z. The never-flown options of R-695's derivation, selected
per phase by the constants GUIDMODE_*, KR_*, KV_*, TCRIT_*, use the whole reference quartic (Eq 1):
the implicit guidance equation (Eqs 2-3, :func:`implicit_guidance_equation`) and the alternate
criterion for T, zero downrange position error (:func:`solve_T_position`). The implicit reference
is meaningful only for targets from the ground program (full JTG and STG); the Apollo 11 flown
load has JTG_Z only (then JTG = (0, 0, JTG_Z), STG = 0 are used).

Sources: the R-695 text (exact Eqs 7, 9, 11, 12) and the Luminary listings for the figure's
boxes, as reconstructed in docs/equations.md#quartic and #fig-6.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel
from ..vec import axpy, cross, dot, matrix_rows, mtxv, mxv, norm, rows, scale, sub, unit

P63 = 63
P64 = 64

ALARM_NONE = 0
ALARM_1406 = 1406  # Newton iteration for T did not converge


# ---------------------------------------------------------------------------------------------
# Polynomial building blocks (exact; docs/equations.md#quartic)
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
    return (c_r * (RTG[0] - RG[0]) + c_vt * VTG[0] + c_v * VG[0] + c_a * ATG[0],
            c_r * (RTG[1] - RG[1]) + c_vt * VTG[1] + c_v * VG[1] + c_a * ATG[1],
            c_r * (RTG[2] - RG[2]) + c_vt * VTG[2] + c_v * VG[2] + c_a * ATG[2])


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
# The implicit guidance equation and the alternate criterion for T (R-695 Eqs 1-6 and the quartic
# after Eq 12). DEVIATION(R-695 Fig 6): derived in the report but never flown; selected per phase by
# GUIDMODE_BRAK/APPR, KR_*/KV_*, TCRIT_BRAK/APPR (defaults: the flown Eqs 11 and 12).
# ---------------------------------------------------------------------------------------------


def gains_from_period_damping(P_over_T, zeta):
    """Eqs 5-6: the implicit feedback gains from the period ratio P/T (negative: T < 0) and the
    damping ratio zeta (>= 0). K_R = (2 pi T/P)^2, K_V = -2 sqrt(K_R) zeta.

    P/T = -pi/sqrt(3), zeta = sqrt(3)/2 gives K_R = 12, K_V = -6: the explicit equation (Eq 7).
    Plain Python (not compiled); raises ValueError outside the permitted quadrant.
    """
    P_over_T = float(P_over_T)
    zeta = float(zeta)
    if not (math.isfinite(P_over_T) and P_over_T < 0.0):
        raise ValueError(f"P/T: {P_over_T!r} is not a negative period ratio (T is negative before the target)")
    if not (math.isfinite(zeta) and zeta >= 0.0):
        raise ValueError(f"zeta: {zeta!r} is not a damping ratio >= 0")
    # (5)
    KR = (2.0 * math.pi / P_over_T) ** 2
    # (6)
    KV = -2.0 * math.sqrt(KR) * zeta
    return KR, KV


def period_damping_from_gains(KR, KV):
    """Eqs 5-6 inverted: (P/T, zeta) of the gains K_R > 0, K_V <= 0."""
    if not (KR > 0.0):
        raise ValueError(f"K_R: {KR!r} is not positive")
    return -2.0 * math.pi / math.sqrt(KR), -KV / (2.0 * math.sqrt(KR))


@kernel
def reference_trajectory(T, RTG, VTG, ATG, JTG, STG):
    """Eq 1 and its derivatives: position, velocity and acceleration of the reference quartic at
    target-referenced time T (3-tuples)."""
    # (1) RRG = RTG + VTG T + ATG T^2/2 + JTG T^3/6 + STG T^4/24   (Horner form)
    RRG = (_quartic_r(T, RTG[0], VTG[0], ATG[0], JTG[0], STG[0]), _quartic_r(T, RTG[1], VTG[1], ATG[1], JTG[1], STG[1]),
           _quartic_r(T, RTG[2], VTG[2], ATG[2], JTG[2], STG[2]))
    VRG = (VTG[0] + T * (ATG[0] + T * (JTG[0] / 2.0 + T * STG[0] / 6.0)),
           VTG[1] + T * (ATG[1] + T * (JTG[1] / 2.0 + T * STG[1] / 6.0)),
           VTG[2] + T * (ATG[2] + T * (JTG[2] / 2.0 + T * STG[2] / 6.0)))
    ARG = (ATG[0] + T * (JTG[0] + T * STG[0] / 2.0), ATG[1] + T * (JTG[1] + T * STG[1] / 2.0),
           ATG[2] + T * (JTG[2] + T * STG[2] / 2.0))
    return RRG, VRG, ARG


@kernel
def _quartic_r(T, r, v, a, j, s):
    """Eq 1's position term r + v T + a T^2/2 + j T^3/6 + s T^4/24 in the Horner form."""
    return r + T * (v + T * (a / 2.0 + T * (j / 6.0 + T * s / 24.0)))


@kernel
def target_jerk_snap(TG):
    """JTG and STG rows of a target array: (5, 3) arrays carry both; a (4, 3) array has no STG (0)."""
    JTG = (TG[3, 0], TG[3, 1], TG[3, 2])
    if TG.shape[0] > 4:
        return JTG, (TG[4, 0], TG[4, 1], TG[4, 2])
    return JTG, (0.0, 0.0, 0.0)


@kernel
def implicit_lead_gains(r, KR, KV):
    """Effective gains (G_R, G_V) of the implicit equation for a command realised at TP = r T.

    RECONSTRUCTED (R-695 derives Eq 11 only for the explicit gains): the implicit analogue of Eq 10.
    Eq 2 makes the deviation dR = RG - RRG obey dR'' = -K_V dR'/T - K_R dR/T^2 (' = d/dT), an Euler
    equation: with s = ln(T'/T) it is y'' + (K_V - 1) y' + K_R y = 0 for y(s) = dR(T'), y' = T' dV.
    Propagating (dR, T dV) from T to TP along it and evaluating Eq 2 there gives
    dA(TP) = -(K_R y + K_V y')/TP^2 = -G_R dR/T^2 - G_V dV/T with the gains below. For r = 1 they are
    K_R, K_V (Eq 2 itself); for K_R = 12, K_V = -6 they are 12 (3r^2 - 2r) and -6 (2r^2 - r), which
    turns the implicit equation into Eq 11 exactly. r <= 0 (TP clamped to 0, |T| <= LEADTIME: never
    inside P63/P64) returns 0, 0: the command is the reference acceleration at the target point, as
    Eq 11 tends to ATG.
    """
    if r == 1.0:
        return KR, KV
    if r <= 0.0:
        return 0.0, 0.0
    s = math.log(r)
    a = 0.5 * (KV - 1.0)
    om2 = KR - a * a
    if om2 > 0.0:  # underdamped in s
        w = math.sqrt(om2)
        C = math.cos(w * s)
        S = math.sin(w * s) / w
    elif om2 < 0.0:  # overdamped (the explicit gains: om2 = -1/4)
        w = math.sqrt(-om2)
        C = math.cosh(w * s)
        S = math.sinh(w * s) / w
    else:
        C = 1.0
        S = s
    e = math.exp(-a * s) / (r * r)
    GR = e * KR * (C + (a - KV) * S)
    GV = e * (KV * (C - a * S) + KR * S)
    return GR, GV


@kernel
def implicit_guidance_equation(T, TP, RTG, VTG, ATG, JTG, STG, RG, VG, KR, KV):
    """Eq 3, the implicit guidance equation (R-695), commanded for the predicted time TP.

    With TP = T (no lead time) this is Eq 3 exactly:
      ACG = -RG K_R/T^2 - VG K_V/T + RTG K_R/T^2 + VTG (K_V + K_R)/T + ATG (1 + K_V + K_R/2)
            + JTG (1 + K_V/2 + K_R/6) T + STG (1/2 + K_V/6 + K_R/24) T^2
    i.e. Eq 2: the reference acceleration minus K_V/T times the velocity deviation and K_R/T^2 times
    the position deviation from the reference quartic (Eq 1). K_R = 12, K_V = -6 give Eq 7.
    With a lead (TP = T + LEADTIME) the reference acceleration is taken at TP and the deviations are
    propagated to TP by the dynamics Eq 2 imposes (:func:`implicit_lead_gains`), the analogue of
    Eq 10; with K_R = 12, K_V = -6 the result is Eq 11 for any TP.
    """
    r = TP / T
    GR, GV = implicit_lead_gains(r, KR, KV)
    # (3) the coefficients of Eq 3, with K_R, K_V -> G_R, G_V and the reference acceleration at TP
    cR = GR / (T * T)
    cV = GV / T
    cVT = (GV + GR) / T
    cA = 1.0 + GV + GR / 2.0
    cJ = (r + GV / 2.0 + GR / 6.0) * T
    cS = (r * r / 2.0 + GV / 6.0 + GR / 24.0) * T * T
    return (-RG[0] * cR - VG[0] * cV + RTG[0] * cR + VTG[0] * cVT + ATG[0] * cA + JTG[0] * cJ + STG[0] * cS,
            -RG[1] * cR - VG[1] * cV + RTG[1] * cR + VTG[1] * cVT + ATG[1] * cA + JTG[1] * cJ + STG[1] * cS,
            -RG[2] * cR - VG[2] * cV + RTG[2] * cR + VTG[2] * cVT + ATG[2] * cA + JTG[2] * cJ + STG[2] * cS)


@kernel
def position_constraint(T, STGZ, JTGZ, ATGZ, VTGZ, RTGZ, RGZ):
    """The alternate criterion for T and its derivative:
    f(T) = STG_Z T^4/24 + JTG_Z T^3/6 + ATG_Z T^2/2 + VTG_Z T + RTG_Z - RG_Z (downrange position
    error of the reference at T), f'(T) = the reference downrange velocity VRG_Z(T)."""
    f = RTGZ - RGZ + T * (VTGZ + T * (ATGZ / 2.0 + T * (JTGZ / 6.0 + T * STGZ / 24.0)))
    fp = VTGZ + T * (ATGZ + T * (JTGZ / 2.0 + T * STGZ / 6.0))
    return f, fp


@kernel
def _rising_root_nearest(lo, hi, T0, STGZ, JTGZ, ATGZ, VTGZ, RTGZ, RGZ):
    """Scan [lo, hi] on 128 intervals for sign changes of the position constraint from - to + (the
    reference approaching), bisect each to round-off; the root nearest T0. Returns (root, found)."""
    nscan = 128
    h = (hi - lo) / nscan
    best = 0.0
    found = False
    a = lo
    fa = position_constraint(a, STGZ, JTGZ, ATGZ, VTGZ, RTGZ, RGZ)[0]
    for k in range(1, nscan + 1):
        b = lo + k * h
        fb = position_constraint(b, STGZ, JTGZ, ATGZ, VTGZ, RTGZ, RGZ)[0]
        if fa < 0.0 and fb >= 0.0 and b < 0.0:
            x0 = a
            x1 = b
            for _it in range(200):
                xm = 0.5 * (x0 + x1)
                fm = position_constraint(xm, STGZ, JTGZ, ATGZ, VTGZ, RTGZ, RGZ)[0]
                if fm < 0.0:
                    x0 = xm
                else:
                    x1 = xm
                if x1 - x0 <= 1e-12 * (1.0 + abs(xm)):
                    break
            root = 0.5 * (x0 + x1)
            if not found or abs(root - T0) < abs(best - T0):
                best = root
                found = True
        a = b
        fa = fb
    return best, found


@kernel
def solve_T_position(T, RTGZ, VTGZ, ATGZ, JTGZ, STGZ, RGZ, PRECROOT, MAXROOTITER):
    """The alternate criterion for T (R-695, after Eq 12; never flown): the root of the quartic
    f(T) = 0 of :func:`position_constraint`, i.e. T such that the reference quartic's downrange
    position equals the current one.

    The physically meaningful root is negative (before the target point), on the approaching branch
    of the reference (f' = VRG_Z > 0: downrange position increasing with T) and closest to the
    running estimate. RECONSTRUCTED: Newton's method from the running estimate exactly as
    :func:`solve_T` (tolerance PRECROOT |T_start|, MAXROOTITER iterations, then one polishing
    step); when it fails or lands on a root that is not meaningful, a fallback scans
    [2 T_start - 30 s, 0] (then [8 T_start - 720 s, 2 T_start - 30 s]) on 128 intervals for rising
    sign changes, bisects each, and takes the one closest to T_start. Returns
    (T, converged, iterations); not converged (alarm 1406 in the caller) when no such root exists.
    """
    T0 = T
    tol = PRECROOT * abs(T0)
    n = 0
    ok = False
    while n < MAXROOTITER:
        n += 1
        f, fp = position_constraint(T, STGZ, JTGZ, ATGZ, VTGZ, RTGZ, RGZ)
        if fp == 0.0 or not math.isfinite(f / fp):
            break
        dT = f / fp
        T = T - dT
        if abs(dT) <= tol:
            ok = True
            break
    if ok and T < 0.0:
        f, fp = position_constraint(T, STGZ, JTGZ, ATGZ, VTGZ, RTGZ, RGZ)
        if fp > 0.0:
            # one more step past the LGC's step-size test: the error left is then round-off
            # rather than millimetres (quadratic convergence)
            return T - f / fp, True, n
    # fallback: bracket the rising roots on the negative axis, near the starting estimate first,
    # then farther back
    hi = 0.0
    lo = 2.0 * T0 - 30.0 if T0 < 0.0 else -30.0
    found = False
    best = 0.0
    for _window in range(2):
        best, found = _rising_root_nearest(lo, hi, T0, STGZ, JTGZ, ATGZ, VTGZ, RTGZ, RGZ)
        n += 128
        if found:
            break
        hi = lo
        lo = 4.0 * lo - 600.0
    if found:
        return best, True, n
    return T0, False, n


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
    up0 = u[0] + dAZ * YB[0] + dEL * w[0]
    # (6.5) no redesignation beyond the horizon
    if up0 > DEPRCRIT:
        up0 = DEPRCRIT
    up = (up0, u[1] + dAZ * YB[1] + dEL * w[1], u[2] + dAZ * YB[2] + dEL * w[2])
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
    AFD_Z = AFCP[2]
    if K.HORIZ_LIMIT > 0.5:
        amax = K.HIGHESTF / MASS
        h2 = amax * amax - AFCP[0] * AFCP[0] - AFCP[1] * AFCP[1]
        h = math.sqrt(h2) if h2 > 0.0 else 0.0
        if AFD_Z < -h:
            AFD_Z = -h
        elif AFD_Z > h:
            # DEVIATION(L099 AFCCALC2): the LGC limits only the (normal, negative) braking sense;
            # the symmetric limit is the mathematically consistent form and never binds nominally.
            AFD_Z = h
    # (6.18)
    UNFCP = unit((AFCP[0], AFCP[1], AFD_Z))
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
    return unit((w * LOSP[0] + (1.0 - w) * FORP[0], w * LOSP[1] + (1.0 - w) * FORP[1],
                 w * LOSP[2] + (1.0 - w) * FORP[2]))


@kernel
def erect_guidance_frame(LP, RP, VP, WMOONP, KGAIN, T):
    """(6.22-6.24) Guidance frame for the next pass, a new 3x3 array CGP (rows XG, YG, ZG)."""
    XG, YG, ZG = erect_guidance_frame_rows(LP, RP, VP, WMOONP, KGAIN, T)
    return rows(XG, YG, ZG)


@kernel
def erect_guidance_frame_rows(LP, RP, VP, WMOONP, KGAIN, T):
    """(6.22-6.24) Guidance frame for the next pass: its rows XG, YG, ZG (tuples).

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
    return XG, YG, ZG


@kernel
def phase_gain_window(phase, K):
    """K, TCGF, TCGI of the phase (P63 braking or P64 approach)."""
    if phase == P63:
        return K.GAINBRAK, K.TCGFBRAK, K.TCGIBRAK
    return K.GAINAPPR, K.TCGFAPPR, K.TCGIAPPR


@kernel
def phase_guidance_mode(phase, K):
    """GUIDMODE, K_R, K_V, TCRIT of the phase (P63 braking or P64 approach)."""
    if phase == P63:
        return K.GUIDMODE_BRAK, K.KR_BRAK, K.KV_BRAK, K.TCRIT_BRAK
    return K.GUIDMODE_APPR, K.KR_APPR, K.KV_APPR, K.TCRIT_APPR


@kernel
def guidance_pass(t, RP, VP, GP, CBP, MASS, dAZ, dEL, phase, TG, LP, tOLD, T, CGP, WMOONP, K):
    """One pass of Figure 6 (P63 or P64), Eqs 6.1-6.24 in order.

    Inputs: clock time ``t`` of the state (PIPA time), navigated RP, VP, gravity GP, current
    attitude CBP, mass estimate, redesignation angles dAZ, dEL (counts times the increment; 0 when
    not permitted), ``phase`` (63/64), targets ``TG`` of the phase ((5, 3) or (4, 3)). The
    constants select, per phase, the guidance equation (GUIDMODE: Eq 11 or the implicit Eq 3 with
    K_R, K_V) and the criterion for T (TCRIT: Eq 12 or zero downrange position error). Carried
    memory: LP, tOLD, T, CGP (returned updated, CGP as its three rows: tuples). Outputs AFCP
    (thrust-acceleration command, its magnitude goes to THROT), UNFCP, UNWCP, and for display RG, VG,
    theta_LPD. ``alarm`` is 1406 when the T iteration failed: the LGC then skips steering for the
    cycle (AFCP, UNFCP, UNWCP are returned as NaN and the caller keeps its previous commands), T
    stays at its starting estimate.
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
    GMODE, KR, KV, TCRIT = phase_guidance_mode(phase, K)
    JTG, STG = target_jerk_snap(TG)
    if TCRIT > 0.5:
        # DEVIATION(R-695 6.12-6.13): the alternate criterion, zero downrange position error (never flown)
        Tn, ok, _ = solve_T_position(T, TG[0, 2], TG[1, 2], TG[2, 2], JTG[2], STG[2], RG[2], K.PRECROOT,
                                     K.MAXROOTITER)
    else:
        # (6.12)-(6.13) Newton solution of Eq 12
        Tn, ok, _ = solve_T(T, TG, RG[2], VG[2], K.PRECROOT, K.MAXROOTITER)
    KGAIN, TCGF, TCGI = phase_gain_window(phase, K)
    if not ok:
        alarm = ALARM_1406
        nan3 = (np.nan, np.nan, np.nan)
        return nan3, nan3, nan3, LP, tOLD, T, matrix_rows(CGP), RG, VG, thetaLPD, alarm
    T = Tn
    # (6.14) predicted time, lead for transport lag; the clamp is the LGC's overflow guard
    TP = T + K.LEADTIME
    if TP > 0.0:
        TP = 0.0
    if GMODE > 0.5:
        # DEVIATION(R-695 6.15): the implicit guidance equation, Eq 3 (never flown)
        ACG = implicit_guidance_equation(T, TP, TG[0], TG[1], TG[2], JTG, STG, RG, VG, KR, KV)
    else:
        # (6.15) guidance equation, Eq 11
        ACG = guidance_equation(T, TP, TG[0], TG[1], TG[2], RG, VG)
    # (6.16)-(6.18) thrust-acceleration command and unit thrust command
    AFCP, UNFCP = thrust_acceleration_command(ACG, CGP, GP, MASS, K)
    # (6.19)-(6.21) unit window command
    UNWCP = window_command(phase, RP, LP, CGP, CBP, K)
    # (6.22)-(6.24) guidance-frame erection for the next pass, inside the TCGF/TCGI window
    if abs(T) > TCGF and abs(T) < TCGI:
        CGPn = erect_guidance_frame_rows(LP, RP, VP, WMOONP, KGAIN, T)
    else:
        CGPn = matrix_rows(CGP)
    return AFCP, UNFCP, UNWCP, LP, tOLD, T, CGPn, RG, VG, thetaLPD, alarm
