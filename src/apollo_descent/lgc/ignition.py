"""R-695 Figure 11: the P63 Ignition Algorithm (Eqs 11.1-11.12), and the onboard state
extrapolation it needs (a precision numerical integration for the first pass, a Kepler conic
afterwards).

About ten minutes before ignition, P63 finds GUIDTIME (the clock time of the first guidance pass,
ZOOMTIME = 26 s after DPS ignition) and the ignition attitude (XB along UNFCP) by calling the
guidance pass of Figure 6 as a subroutine on the extrapolated state. See docs/equations.md#fig-11.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel
from ..vec import axpy, dot, norm, scale
from .guidance import P63, guidance_pass

ALARM_1412 = 1412  # ignition algorithm did not converge within IGN_MAXITER outer iterations
ALARM_1406 = 1406  # Newton solution for T failed inside the ignition algorithm (P63 aborts)


@kernel
def gravity(RP, MU):
    """Point-mass lunar gravity, the LGC's MUNGRAV: GP = -mu RP/|RP|^3."""
    r = norm(RP)
    return scale(-MU / (r * r * r), RP)


@kernel
def _rk4_step(R, V, h, MU):
    a1 = gravity(R, MU)
    R2 = axpy(0.5 * h, V, R)
    V2 = axpy(0.5 * h, a1, V)
    a2 = gravity(R2, MU)
    R3 = axpy(0.5 * h, V2, R)
    V3 = axpy(0.5 * h, a2, V)
    a3 = gravity(R3, MU)
    R4 = axpy(h, V3, R)
    V4 = axpy(h, a3, V)
    a4 = gravity(R4, MU)
    Rn = np.empty(3)
    Vn = np.empty(3)
    for i in range(3):
        Rn[i] = R[i] + h / 6.0 * (V[i] + 2.0 * V2[i] + 2.0 * V3[i] + V4[i])
        Vn[i] = V[i] + h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i])
    return Rn, Vn


@kernel
def precision_integrate(R, V, dt, MU, hmax):
    """Coasting-flight numerical integration over dt (either sign), RK4 with steps <= hmax.

    RECONSTRUCTED: the LGC's precision integration (Encke, with perturbations) reduces to this
    for the point-mass Moon the flight program models.
    """
    if dt == 0.0:
        return R.copy(), V.copy()
    n = int(math.ceil(abs(dt) / hmax))
    h = dt / n
    for _ in range(n):
        R, V = _rk4_step(R, V, h, MU)
    return R, V


@kernel
def _stumpff(z):
    if z > 1e-8:
        s = math.sqrt(z)
        return (1.0 - math.cos(s)) / z, (s - math.sin(s)) / (s * z)
    if z < -1e-8:
        s = math.sqrt(-z)
        return (math.cosh(s) - 1.0) / (-z), (math.sinh(s) - s) / (s * -z)
    return 0.5 - z / 24.0, 1.0 / 6.0 - z / 120.0


@kernel
def kepler(R, V, dt, MU):
    """Conic (Kepler) extrapolation over dt by universal variables. Returns (R, V, converged)."""
    r0 = norm(R)
    v0 = norm(V)
    vr0 = dot(R, V) / r0
    alpha = 2.0 / r0 - v0 * v0 / MU
    sqmu = math.sqrt(MU)
    # starting guess of the universal anomaly
    chi = sqmu * abs(alpha) * dt if abs(alpha) > 1e-12 else sqmu * dt / r0
    ok = False
    for _ in range(50):
        z = alpha * chi * chi
        C, S = _stumpff(z)
        F = (r0 * vr0 / sqmu * chi * chi * C + (1.0 - alpha * r0) * chi * chi * chi * S
             + r0 * chi - sqmu * dt)
        dF = r0 * vr0 / sqmu * chi * (1.0 - alpha * chi * chi * S) + (1.0 - alpha * r0) * chi * chi * C + r0
        d = F / dF
        chi -= d
        if abs(d) < 1e-9 * (1.0 + abs(chi)):
            ok = True
            break
    z = alpha * chi * chi
    C, S = _stumpff(z)
    f = 1.0 - chi * chi / r0 * C
    g = dt - chi * chi * chi / sqmu * S
    Rn = np.empty(3)
    for i in range(3):
        Rn[i] = f * R[i] + g * V[i]
    r = norm(Rn)
    fdot = sqmu / (r * r0) * (alpha * chi * chi * chi * S - chi)
    gdot = 1.0 - chi * chi / r * C
    Vn = np.empty(3)
    for i in range(3):
        Vn[i] = fdot * R[i] + gdot * V[i]
    return Rn, Vn, ok


@kernel
def ignition_algorithm(tSV, RSV, VSV, TLAND, LP_TLAND, TG, RBRIG_X, RBRIG_Z, VBRIG,
                       K_X, K_Y, K_V, MASS, WMOONP, MU, K):
    """Figure 11. State (RSV, VSV) valid at clock time tSV; braking targets TG.

    Returns (GUIDTIME, UNFCP, LP, tOLD, T, CGP, RP, VP, RG, VG, iterations, alarm) where LP, tOLD,
    T, CGP are the guidance memory handed to the first P63 pass, RP/VP the extrapolated state at
    GUIDTIME (VP not trim-corrected) and RG/VG those of the last inner pass (trim-corrected VP).
    ``alarm`` is 0, 1412 (no convergence) or 1406 (T iteration failed).
    """
    # (11.1) first estimate of the first guidance pass
    GUIDTIME = TLAND - K.GUIDDURN
    # (11.2) landing site at TLAND; tOLD
    LP = (LP_TLAND[0], LP_TLAND[1], LP_TLAND[2])
    tOLD = TLAND
    # (11.3)
    T = 0.0
    # (11.4)
    CGP = np.eye(3)
    # (11.5) no trim-velocity correction on the very first pass
    UNFCP = (0.0, 0.0, 0.0)
    RG = (0.0, 0.0, 0.0)
    VG = (0.0, 0.0, 0.0)
    # (11.6) first extrapolation: precision integration
    RP, VP = precision_integrate(RSV, VSV, GUIDTIME - tSV, MU, 10.0)
    alarm = 0
    n_iter = 0
    converged = False
    tprev = GUIDTIME
    while n_iter < K.IGN_MAXITER:
        n_iter += 1
        if n_iter > 1:
            # (11.6) later extrapolations: Kepler conic from the last extrapolated state
            RP, VP, _ = kepler(RP, VP, GUIDTIME - tprev, MU)
        tprev = GUIDTIME
        # (11.7)
        GP = gravity(RP, MU)
        # (11.8) three inner passes: the direction of the trim correction is unknown at first
        for _n in range(3):
            # (11.9) velocity imparted by the 26 s of minimum thrust before GUIDTIME
            VPc = axpy(K.ZOOMTIME * K.AFTRIM, UNFCP, VP)
            # (11.10) Figure 6 at t = GUIDTIME with the braking targets, K of P63; the site and T
            # updates (6.1, 6.10) act only on the first inner pass since t = tOLD afterwards
            AFCP, UNF, UNW, LP, tOLD, T, CGP, RG, VG, theta, al = guidance_pass(
                GUIDTIME, RP, VPc, GP, np.eye(3), MASS, 0.0, 0.0, P63, TG, LP, tOLD, T, CGP, WMOONP, K)
            if al != 0:
                alarm = ALARM_1406
                return GUIDTIME, UNFCP, LP, tOLD, T, CGP, RP, VP, RG, VG, n_iter, alarm
            UNFCP = UNF
        # (11.11) one Newton step on the desired downrange position at GUIDTIME
        num = ((RBRIG_Z - RG[2]) + K_X * (RG[0] - RBRIG_X) + K_Y * RG[1] * RG[1]
               + K_V * (norm(VG) - VBRIG))
        dGUIDTIME = num / (VG[2] - K_X * VG[0])
        # (11.12)
        GUIDTIME = GUIDTIME + dGUIDTIME
        if abs(dGUIDTIME) < K.DDUMCRIT:
            converged = True
            break
    if not converged:
        alarm = ALARM_1412
    else:
        # bring the state and guidance memory to the final GUIDTIME (the last step was < 0.08 s)
        RP, VP, _ = kepler(RP, VP, GUIDTIME - tprev, MU)
    return GUIDTIME, UNFCP, LP, tOLD, T, CGP, RP, VP, RG, VG, n_iter, alarm


@kernel
def out_of_plane_distance(RP, VP, LP):
    """Displayed out-of-plane distance of the site at ignition: unit(VP x RP) . LP (+ = right)."""
    h = (VP[1] * RP[2] - VP[2] * RP[1], VP[2] * RP[0] - VP[0] * RP[2], VP[0] * RP[1] - VP[1] * RP[0])
    return dot(h, LP) / norm(h)
