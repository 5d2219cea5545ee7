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
from ..vec import arr, axpy, dot, norm, put_identity, put_rows, scale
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
    c = h / 6.0
    return ((R[0] + c * (V[0] + 2.0 * V2[0] + 2.0 * V3[0] + V4[0]),
             R[1] + c * (V[1] + 2.0 * V2[1] + 2.0 * V3[1] + V4[1]),
             R[2] + c * (V[2] + 2.0 * V2[2] + 2.0 * V3[2] + V4[2])),
            (V[0] + c * (a1[0] + 2.0 * a2[0] + 2.0 * a3[0] + a4[0]),
             V[1] + c * (a1[1] + 2.0 * a2[1] + 2.0 * a3[1] + a4[1]),
             V[2] + c * (a1[2] + 2.0 * a2[2] + 2.0 * a3[2] + a4[2])))


@kernel
def precision_integrate(R, V, dt, MU, hmax):
    """Coasting-flight numerical integration over dt (either sign), RK4 with steps <= hmax: new
    arrays (:func:`precision_integrate_rv`, the flight's form, gives tuples)."""
    Rn, Vn = precision_integrate_rv(R, V, dt, MU, hmax)
    return arr(Rn), arr(Vn)


@kernel
def precision_integrate_rv(R, V, dt, MU, hmax):
    """:func:`precision_integrate` with the state as tuples.

    RECONSTRUCTED: the LGC's precision integration (Encke, with perturbations) reduces to this
    for the point-mass Moon the flight program models.
    """
    Rk = (R[0], R[1], R[2])
    Vk = (V[0], V[1], V[2])
    if dt == 0.0:
        return Rk, Vk
    n = int(math.ceil(abs(dt) / hmax))
    h = dt / n
    for _ in range(n):
        Rk, Vk = _rk4_step(Rk, Vk, h, MU)
    return Rk, Vk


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
    """Conic (Kepler) extrapolation over dt by universal variables. Returns (R, V, converged), R and V
    new arrays (:func:`kepler_rv`, the flight's form, gives tuples)."""
    Rn, Vn, ok = kepler_rv(R, V, dt, MU)
    return arr(Rn), arr(Vn), ok


@kernel
def kepler_rv(R, V, dt, MU):
    """:func:`kepler` with the new state as tuples: (R, V, converged)."""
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
    Rn = (f * R[0] + g * V[0], f * R[1] + g * V[1], f * R[2] + g * V[2])
    r = norm(Rn)
    fdot = sqmu / (r * r0) * (alpha * chi * chi * chi * S - chi)
    gdot = 1.0 - chi * chi / r * C
    return Rn, (fdot * R[0] + gdot * V[0], fdot * R[1] + gdot * V[1], fdot * R[2] + gdot * V[2]), ok


@kernel
def ignition_algorithm(tSV, RSV, VSV, TLAND, LP_TLAND, TG, RBRIG_X, RBRIG_Z, VBRIG,
                       K_X, K_Y, K_V, MASS, WMOONP, MU, K):
    """Figure 11. State (RSV, VSV) valid at clock time tSV; braking targets TG.

    Returns (GUIDTIME, UNFCP, LP, tOLD, T, CGP, RP, VP, RG, VG, iterations, alarm) where LP, tOLD,
    T, CGP are the guidance memory handed to the first P63 pass, RP/VP the extrapolated state at
    GUIDTIME (VP not trim-corrected) and RG/VG those of the last inner pass (trim-corrected VP).
    ``alarm`` is 0, 1412 (no convergence) or 1406 (T iteration failed). CGP, RP and VP are new arrays
    (:func:`ignition_algorithm_into`, the flight's form, writes CGP into the computer's memory)."""
    CGP = np.empty((3, 3))
    CBP = np.empty((3, 3))
    put_identity(CBP)
    GUIDTIME, UNFCP, LP, tOLD, T, RP, VP, RG, VG, n_iter, alarm = ignition_algorithm_into(
        CGP, CBP, tSV, RSV, VSV, TLAND, LP_TLAND, TG, RBRIG_X, RBRIG_Z, VBRIG, K_X, K_Y, K_V, MASS, WMOONP, MU, K)
    return GUIDTIME, UNFCP, LP, tOLD, T, CGP, arr(RP), arr(VP), RG, VG, n_iter, alarm


@kernel
def ignition_algorithm_into(CGP, CBP, tSV, RSV, VSV, TLAND, LP_TLAND, TG, RBRIG_X, RBRIG_Z, VBRIG,
                            K_X, K_Y, K_V, MASS, WMOONP, MU, K):
    """:func:`ignition_algorithm` with the guidance frame CGP (3x3, written) in the caller's memory and
    CBP (3x3) the identity attitude its guidance passes take. Returns (GUIDTIME, UNFCP, LP, tOLD, T, RP,
    VP, RG, VG, iterations, alarm), RP and VP as tuples."""
    # (11.1) first estimate of the first guidance pass
    GUIDTIME = TLAND - K.GUIDDURN
    # (11.2) landing site at TLAND; tOLD
    LP = (LP_TLAND[0], LP_TLAND[1], LP_TLAND[2])
    tOLD = TLAND
    # (11.3)
    T = 0.0
    # (11.4)
    put_identity(CGP)
    # (11.5) no trim-velocity correction on the very first pass
    UNFCP = (0.0, 0.0, 0.0)
    RG = (0.0, 0.0, 0.0)
    VG = (0.0, 0.0, 0.0)
    # (11.6) first extrapolation: precision integration
    RP, VP = precision_integrate_rv(RSV, VSV, GUIDTIME - tSV, MU, 10.0)
    alarm = 0
    n_iter = 0
    converged = False
    tprev = GUIDTIME
    while n_iter < K.IGN_MAXITER:
        n_iter += 1
        if n_iter > 1:
            # (11.6) later extrapolations: Kepler conic from the last extrapolated state
            RP, VP, _ = kepler_rv(RP, VP, GUIDTIME - tprev, MU)
        tprev = GUIDTIME
        # (11.7)
        GP = gravity(RP, MU)
        # (11.8) three inner passes: the direction of the trim correction is unknown at first
        for _n in range(3):
            # (11.9) velocity imparted by the 26 s of minimum thrust before GUIDTIME
            VPc = axpy(K.ZOOMTIME * K.AFTRIM, UNFCP, VP)
            # (11.10) Figure 6 at t = GUIDTIME with the braking targets, K of P63; the site and T
            # updates (6.1, 6.10) act only on the first inner pass since t = tOLD afterwards
            AFCP, UNF, UNW, LP, tOLD, T, CGPn, RG, VG, theta, al = guidance_pass(
                GUIDTIME, RP, VPc, GP, CBP, MASS, 0.0, 0.0, P63, TG, LP, tOLD, T, CGP, WMOONP, K)
            put_rows(CGP, CGPn)
            if al != 0:
                alarm = ALARM_1406
                return GUIDTIME, UNFCP, LP, tOLD, T, RP, VP, RG, VG, n_iter, alarm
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
        RP, VP, _ = kepler_rv(RP, VP, GUIDTIME - tprev, MU)
    return GUIDTIME, UNFCP, LP, tOLD, T, RP, VP, RG, VG, n_iter, alarm


@kernel
def out_of_plane_distance(RP, VP, LP):
    """Displayed out-of-plane distance of the site at ignition: unit(VP x RP) . LP (+ = right)."""
    h = (VP[1] * RP[2] - VP[2] * RP[1], VP[2] * RP[0] - VP[0] * RP[2], VP[0] * RP[1] - VP[1] * RP[0])
    return dot(h, LP) / norm(h)
