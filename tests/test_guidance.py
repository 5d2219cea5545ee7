"""R-695 Figure 6, the P63/P64 guidance pass (lgc/guidance.py), against independent calculations.

Every check here recomputes the quantity its own way, in plain numpy: the quartic through the
target state evaluated with the state-transition matrix Phi of docs/equations.md#quartic (not Eq 9's
closed form), cubic roots from ``np.roots``, frames from ``np.cross``/``@``, rotations by Rodrigues'
formula. The unit checks of docs/equations.md#check-apollo11 are marked ``unit check n`` below.

Geometry of the worked examples: platform frame with XP up through the site, the site at
(R, 0, 0), R = 1 735 418 m (Apollo 11), the LM approaching along +ZP, YP to the right.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apollo_descent.lgc.constants import LUMINARY099, R695
from apollo_descent.lgc.guidance import (
    ALARM_1406,
    P63,
    P64,
    achieved_jerk_snap,
    erect_guidance_frame,
    guidance_equation,
    guidance_pass,
    guidance_state,
    jerk_constraint,
    landing_site_update,
    lpd_angle,
    redesignate,
    solve_T,
    thrust_acceleration_command,
    window_command,
)

DEG = math.pi / 180.0
R_SITE = 1735418.0  # m, |RLS| of Apollo 11 (docs/equations.md#apollo11-load)
OMEGA = 2.66169947e-6  # rad/s, lunar sidereal rate (docs/equations.md#constants)
WMOONP = np.array([0.0, OMEGA, 0.0])  # docs/equations.md#conventions: LM flies westward, surface toward -Z
MU = 4.902778e12  # m^3/s^2
SITE = np.array([R_SITE, 0.0, 0.0])

# Apollo 11 targets, rows RTG, VTG, ATG, JTG (docs/equations.md#apollo11-load)
TG_BRAKING = np.array([
    [52.375, 0.0, -3254.81],
    [-32.2712, 0.0, -0.31699],
    [0.190226, 0.0, -2.775021],
    [0.0, 0.0, -0.0057384],
])
TG_APPROACH = np.array([
    [33.875, 0.0, -8.1875],
    [-1.52187, 0.0, 0.075590],
    [-0.079980, 0.0, -0.156058],
    [0.0, 0.0, 0.00055099],
])

SETTINGS = settings(max_examples=150, deadline=None)


# ---------------------------------------------------------------------------------------------
# Independent references (plain numpy)
# ---------------------------------------------------------------------------------------------


def phi(d):
    """State-transition matrix of a quartic, X(T1) = Phi(T1 - T0) X(T0) (docs/equations.md#quartic)."""
    return np.array([
        [1.0, d, d * d / 2.0, d ** 3 / 6.0, d ** 4 / 24.0],
        [0.0, 1.0, d, d * d / 2.0, d ** 3 / 6.0],
        [0.0, 0.0, 1.0, d, d * d / 2.0],
        [0.0, 0.0, 0.0, 1.0, d],
        [0.0, 0.0, 0.0, 0.0, 1.0],
    ])


def quartic_state_at_target(T, RTG, VTG, ATG, RG, VG):
    """X(0) = [R, V, A, J, S] (5 x 3) of the quartic through the target R, V, A at 0 and the
    current RG, VG at T, found by solving the first two rows of X(T) = Phi(T) X(0) for J, S."""
    P = phi(T)
    X0 = np.zeros((5, 3))
    X0[0], X0[1], X0[2] = RTG, VTG, ATG
    # unknowns scaled to J T^3, S T^4 so the 2 x 2 system is O(1)
    A = np.array([[P[0, 3] / T ** 3, P[0, 4] / T ** 4], [P[1, 3] / T ** 2, P[1, 4] / T ** 3]])
    for i in range(3):
        b = np.array([
            RG[i] - (P[0, 0] * RTG[i] + P[0, 1] * VTG[i] + P[0, 2] * ATG[i]),
            (VG[i] - (P[1, 1] * VTG[i] + P[1, 2] * ATG[i])) * T,
        ])
        js = np.linalg.solve(A, b)
        X0[3, i] = js[0] / T ** 3
        X0[4, i] = js[1] / T ** 4
    return X0


def eq11_scale(T, TP, RTG, VTG, ATG, RG, VG):
    """Sum of the magnitudes of the monomials of Eq 10/11 (per component): the size that the
    rounding error of either form is relative to."""
    aT, aP = abs(T), abs(TP)
    return ((24 / aT ** 3 * aP + 36 / aT ** 4 * aP ** 2 + 12 / aT ** 2 * 5) * (abs(RTG) + abs(RG))
            + (18 / aT ** 2 * aP + 24 / aT ** 3 * aP ** 2 + 6 / aT * 7) * abs(VTG)
            + (6 / aT ** 2 * aP + 12 / aT ** 3 * aP ** 2 + 6 / aT * 3) * abs(VG)
            + (1 + 6 / aT * aP + 6 / aT ** 2 * aP ** 2 + 13) * abs(ATG))


def assert_le(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert np.all(a <= b), f"{a} > {b}"


def unit(v):
    return np.asarray(v, float) / np.linalg.norm(v)


def rodrigues(v, axis, angle):
    k = unit(axis)
    return v * math.cos(angle) + np.cross(k, v) * math.sin(angle) + k * (k @ v) * (1 - math.cos(angle))


def rotation(a, b, c):
    """A proper rotation matrix from three angles (rows are an orthonormal right-handed triad)."""
    Rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    Ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    Rx = np.array([[1, 0, 0], [0, math.cos(c), -math.sin(c)], [0, math.sin(c), math.cos(c)]])
    return np.ascontiguousarray(Rz @ Ry @ Rx)


def body_pitched_back(pitch):
    """CBP for an LM flying toward +ZP in the XP-ZP plane with XB pitched ``pitch`` back from
    vertical (toward -ZP), ZB forward in the XB-ZP plane, YB = ZB x XB to the right (+YP)."""
    XB = np.array([math.cos(pitch), 0.0, -math.sin(pitch)])
    ZB = np.array([math.sin(pitch), 0.0, math.cos(pitch)])
    return np.ascontiguousarray(np.array([XB, np.cross(ZB, XB), ZB]))


def ref_newton(T, JZ, AZ, VZ, RZ, RGZ, VGZ, prec=1.0 / 128.0, maxit=8):
    """Newton on Eq 12 with the LGC's step criterion, written from docs/equations.md#fig-6 6.12-6.13."""
    tol = prec * abs(T)
    for n in range(1, maxit + 1):
        f = JZ * T ** 3 + 6 * AZ * T ** 2 + (18 * VZ + 6 * VGZ) * T + 24 * (RZ - RGZ)
        fp = 3 * JZ * T ** 2 + 12 * AZ * T + 18 * VZ + 6 * VGZ
        if fp == 0.0:
            return T, False, n
        dT = f / fp
        T = T - dT
        if abs(dT) <= tol:
            return T, True, n
    return T, False, maxit


def ref_redesignate(LP, RP, CBP, dAZ, dEL, deprcrit=-0.02):
    """6.2-6.7 as docs/equations.md#redesignation writes them (the LGC's additive small-angle form)."""
    u = unit(LP - RP)
    YB = CBP[1]
    up = u + dAZ * YB + dEL * np.cross(YB, u)
    up[0] = min(up[0], deprcrit)
    P = RP + (LP[0] - RP[0]) / up[0] * up
    return np.linalg.norm(LP) * unit(P)


def ref_redesignate_rotation(LP, RP, CBP, n_az, n_el, delta):
    """The same built from rotations, valid when YB is normal to the LOS (ZB-XB plane contains
    it): rotating u by atan(n delta) and stretching by sqrt(1 + (n delta)^2) is the additive
    form; elevation is about YB, azimuth about u x YB. One axis at a time."""
    u = unit(LP - RP)
    YB = CBP[1]
    if n_el:
        a = n_el * delta
        up = rodrigues(u, YB, math.atan(a)) * math.hypot(1.0, a)
    else:
        a = n_az * delta
        up = rodrigues(u, np.cross(u, YB), math.atan(a)) * math.hypot(1.0, a)
    up[0] = min(up[0], -0.02)
    # intersect the ray with the plane XP = LP_X, then drop radially to the sphere
    s = (LP[0] - RP[0]) / up[0]
    return np.linalg.norm(LP) * unit(RP + s * up)


#: the constants Figure 6 uses, written out from their sources (NOT read from lgc/constants.py, so that a
#: changed constant fails the comparison below): [R695] report text, [PAD11 addr] the flown Apollo 11 load,
#: [L099] the Luminary 099 listing (docs/equations.md#apollo11-load)
REF_CONSTANTS = {
    "r695": dict(LEADTIME=2.2,  # s [R695] "about 2.2 s"
                 PRECROOT=2.0 ** -7, MAXROOTITER=8,  # [L099 PRECROOT = BIT8, ROOTPSRS]
                 HORIZ_LIMIT=1.0, HIGHESTF=43454.7,  # [L099 AFCCALC2, HIGHESTF] N
                 GAINBRAK=1.0, GAINAPPR=0.0,  # [R695] K = 1 in P63, K = 0 in P64
                 TCGFBRAK=30.0, TCGIBRAK=900.0, TCGFAPPR=30.0, TCGIAPPR=200.0,  # s [PAD11 2434/5, 2470/1]
                 PROJMAX=math.cos(65.0 * DEG), PROJMIN=math.cos(75.0 * DEG),  # [R695] 65 / 75 deg
                 DEPRCRIT=-0.02),  # [R695] LOSP_X <= -0.02
}
REF_CONSTANTS["luminary099"] = dict(REF_CONSTANTS["r695"], LEADTIME=2.24)  # s [PAD11 3426] -2.24 s stored


def ref_pass(t, RP, VP, GP, CBP, MASS, dAZ, dEL, phase, TG, LP, tOLD, T, CGP, W, set_name):
    """Figure 6 rebuilt from docs/equations.md#fig-6 with numpy operations (no code of the package), with the
    literal constants REF_CONSTANTS[set_name]."""
    K = type("RefK", (), REF_CONSTANTS[set_name])
    dt = t - tOLD
    LP = np.linalg.norm(LP) * unit(LP + dt * np.cross(W, LP))
    if dAZ != 0.0 or dEL != 0.0:
        LP = ref_redesignate(LP, RP, CBP, dAZ, dEL, K.DEPRCRIT)
    LOSP = unit(LP - RP)
    theta = math.acos(np.clip(LOSP @ CBP[2], -1, 1))
    RG = CGP @ (RP - LP)
    VG = CGP @ (VP - np.cross(W, RP))
    T = T + dt
    T, ok, _ = ref_newton(T, TG[3, 2], TG[2, 2], TG[1, 2], TG[0, 2], RG[2], VG[2], K.PRECROOT,
                          int(K.MAXROOTITER))
    assert ok
    TP = min(T + K.LEADTIME, 0.0)
    X0 = quartic_state_at_target(T, TG[0], TG[1], TG[2], RG, VG)
    ACG = (phi(TP) @ X0)[2]
    AFCP = CGP.T @ ACG - GP
    AFD = AFCP.copy()
    if K.HORIZ_LIMIT:
        amax = K.HIGHESTF / MASS
        h = math.sqrt(max(amax ** 2 - AFD[0] ** 2 - AFD[1] ** 2, 0.0))
        AFD[2] = min(max(AFD[2], -h), h)
    UNFCP = unit(AFD)
    if phase == P63:
        UNWCP = unit(RP)
    else:
        PROJ = np.cross(LOSP, CBP[0]) @ CGP[1]
        w = np.clip((PROJ - K.PROJMIN) / (K.PROJMAX - K.PROJMIN), 0, 1)
        UNWCP = unit(w * LOSP + (1 - w) * CGP[2])
    gain, tcgf, tcgi = ((K.GAINBRAK, K.TCGFBRAK, K.TCGIBRAK) if phase == P63
                        else (K.GAINAPPR, K.TCGFAPPR, K.TCGIAPPR))
    if tcgf < abs(T) < tcgi:
        XG = unit(LP)
        YG = unit(np.cross(XG, RP - LP - gain * T / 4 * (VP - np.cross(W, RP))))
        CGP = np.array([XG, YG, np.cross(XG, YG)])
    return AFCP, UNFCP, UNWCP, LP, t, T, CGP, RG, VG, theta


# hypothesis building blocks ------------------------------------------------------------------

def fl(lo, hi):
    """Finite floats in [lo, hi]; magnitudes below 1e-9 become 0 (no subnormal-underflow noise)."""
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False).map(lambda x: 0.0 if abs(x) < 1e-9 else x)


def vec(lo, hi):
    return st.tuples(fl(lo, hi), fl(lo, hi), fl(lo, hi)).map(np.array)


angles = st.tuples(fl(-math.pi, math.pi), fl(-1.5, 1.5), fl(-math.pi, math.pi))


# ---------------------------------------------------------------------------------------------
# Eq 9, Eq 11 (guidance equation), Eq 12 — unit check 1
# ---------------------------------------------------------------------------------------------


@SETTINGS
@given(T=fl(-900.0, -2.0), RTG=vec(-5e3, 5e3), VTG=vec(-50, 50), ATG=vec(-4, 4),
       RG=vec(-5e5, 5e5), VG=vec(-2000, 2000))
def test_eq9_is_the_quartic_through_target_and_current_state(T, RTG, VTG, ATG, RG, VG):
    JTGA, STGA = achieved_jerk_snap(T, RTG, VTG, ATG, RG, VG)
    X0 = quartic_state_at_target(T, RTG, VTG, ATG, RG, VG)
    # size of the largest monomial of each component of J and S
    sj = 24 / abs(T) ** 3 * (abs(RTG) + abs(RG)) + 18 / T ** 2 * abs(VTG) + 6 / abs(T) * abs(ATG) \
        + 6 / T ** 2 * abs(VG)
    ss = sj * 4 / abs(T)
    assert_le(abs(JTGA - X0[3]), 1e-11 * sj + 1e-300)
    assert_le(abs(STGA - X0[4]), 1e-11 * ss + 1e-300)
    # and the quartic carried back to T by Phi passes through RG, VG
    X = np.vstack([RTG, VTG, ATG, JTGA, STGA])
    P = phi(T)
    XT = P @ X
    # magnitudes of the monomials (J and S by those of Eq 9): what rounding is relative to
    size = np.abs(P) @ np.vstack([abs(RTG), abs(VTG), abs(ATG), sj, ss])
    assert_le(abs(XT[0] - RG), 1e-13 * (size[0] + abs(RG)) + 1e-300)
    assert_le(abs(XT[1] - VG), 1e-13 * (size[1] + abs(VG)) + 1e-300)


@SETTINGS
@given(T=fl(-900.0, -2.0), RTG=vec(-5e3, 5e3), VTG=vec(-50, 50), ATG=vec(-4, 4),
       RG=vec(-5e5, 5e5), VG=vec(-2000, 2000))
def test_eq11_with_no_lead_is_eq7(T, RTG, VTG, ATG, RG, VG):
    ACG = guidance_equation(T, T, RTG, VTG, ATG, RG, VG)
    eq7 = 12.0 * (RTG - RG) / T ** 2 + 6.0 * (VTG + VG) / T + ATG
    scale = 12 * (abs(RTG) + abs(RG)) / T ** 2 + 6 * (abs(VTG) + abs(VG)) / abs(T) + abs(ATG)
    assert_le(abs(ACG - eq7), 1e-13 * scale)


@SETTINGS
@given(T=fl(-900.0, -2.0), lead=fl(0.0, 1.0), RTG=vec(-5e3, 5e3), VTG=vec(-50, 50), ATG=vec(-4, 4),
       RG=vec(-5e5, 5e5), VG=vec(-2000, 2000))
def test_eq11_is_the_quartic_acceleration_at_TP(T, lead, RTG, VTG, ATG, RG, VG):
    """Eq 11 = Eq 10 (ATG + JTGA TP + STGA TP^2/2) with Eq 9 substituted, for any TP in [T, 0]."""
    TP = T * (1.0 - lead)
    ACG = guidance_equation(T, TP, RTG, VTG, ATG, RG, VG)
    scale = eq11_scale(T, TP, RTG, VTG, ATG, RG, VG)
    # Eq 10 with the package's Eq 9
    JTGA, STGA = achieved_jerk_snap(T, RTG, VTG, ATG, RG, VG)
    eq10 = ATG + JTGA * TP + STGA * TP ** 2 / 2.0
    assert_le(abs(ACG - eq10), 1e-12 * scale)
    # and with the independent quartic, evaluated by Phi(TP)
    X0 = quartic_state_at_target(T, RTG, VTG, ATG, RG, VG)
    assert_le(abs(ACG - (phi(TP) @ X0)[2]), 1e-11 * scale)


def test_eq11_at_the_target_point_commands_ATG():
    RG = np.array([2300.0, 10.0, -8000.0])
    VG = np.array([-43.0, 1.0, 156.0])
    ACG = guidance_equation(-60.0, 0.0, TG_BRAKING[0], TG_BRAKING[1], TG_BRAKING[2], RG, VG)
    np.testing.assert_allclose(ACG, TG_BRAKING[2], rtol=0, atol=1e-15)


@SETTINGS
@given(T=fl(-900.0, -2.0), JZ=fl(-0.02, 0.02), AZ=fl(-4, 4), VZ=fl(-50, 50), RZ=fl(-5e3, 5e3),
       RGZ=fl(-5e5, 5e5), VGZ=fl(-2000, 2000))
def test_eq12_is_the_z_row_of_eq9_and_fp_its_derivative(T, JZ, AZ, VZ, RZ, RGZ, VGZ):
    f, fp = jerk_constraint(T, JZ, AZ, VZ, RZ, RGZ, VGZ)
    RTG, VTG, ATG = np.array([0, 0, RZ]), np.array([0, 0, VZ]), np.array([0, 0, AZ])
    JTGA, _ = achieved_jerk_snap(T, RTG, VTG, ATG, np.array([0, 0, RGZ]), np.array([0, 0, VGZ]))
    # f(T) = T^3 (JTG_Z - JTGA_Z(T)): zero exactly when the achieved jerk is the target jerk
    sf = abs(JZ * T ** 3) + 6 * abs(AZ) * T ** 2 + (18 * abs(VZ) + 6 * abs(VGZ)) * abs(T) \
        + 24 * (abs(RZ) + abs(RGZ))
    assert abs(f - T ** 3 * (JZ - JTGA[2])) <= 1e-12 * sf
    # the derivative: exact polynomial derivative, and a central difference
    c = np.array([JZ, 6 * AZ, 18 * VZ + 6 * VGZ, 24 * (RZ - RGZ)])
    assert abs(fp - np.polyval(np.polyder(c), T)) <= 1e-12 * sf / abs(T)
    h = 1e-3 * abs(T)
    fd = (jerk_constraint(T + h, JZ, AZ, VZ, RZ, RGZ, VGZ)[0]
          - jerk_constraint(T - h, JZ, AZ, VZ, RZ, RGZ, VGZ)[0]) / (2 * h)
    assert abs(fp - fd) <= abs(JZ) * h * h + 1e-9 * sf / abs(T)


# ---------------------------------------------------------------------------------------------
# 6.12-6.13 Newton solution for T — unit check 2
# ---------------------------------------------------------------------------------------------

RG_P64START = np.array([2300.0, 0.0, -8000.0])  # m, near the Apollo 11 P63/P64 switch (equations.md#check-apollo11)
VG_P64START = np.array([-43.0, 0.0, 156.0])  # m/s


def _cubic(TG, RGZ, VGZ):
    return np.array([TG[3, 2], 6 * TG[2, 2], 18 * TG[1, 2] + 6 * VGZ, 24 * (TG[0, 2] - RGZ)])


@pytest.mark.parametrize("TG, T0, T_root", [
    (TG_BRAKING, -40.0, -59.7785),  # end of P63 (T ~ -60 s)
    (TG_BRAKING, -50.0, -59.7785),
    (TG_BRAKING, -60.0, -59.7785),
    (TG_BRAKING, -70.0, -59.7785),
    (TG_BRAKING, -100.0, -59.7785),
    (TG_APPROACH, -150.0, -172.056),  # start of P64 (T ~ -170 s after DELTTFAP)
    (TG_APPROACH, -170.0, -172.056),
    (TG_APPROACH, -200.0, -172.056),
])
def test_solve_T_reaches_the_target_jerk(TG, T0, T_root):
    RG, VG = RG_P64START, VG_P64START
    c = _cubic(TG, RG[2], VG[2])
    roots = np.roots(c)
    real = roots[abs(roots.imag) < 1e-9].real
    root = real[np.argmin(abs(real - T0))]
    assert root == pytest.approx(T_root, abs=1e-3)
    T, ok, n = solve_T(T0, TG, RG[2], VG[2], 1.0 / 128.0, 8.0)
    assert ok and 1 <= n <= 8
    # the LGC stops when the *step* is below |T0|/128; Newton's quadratic convergence then
    # bounds the remaining error by |f''/(2 f')| tol^2 (with 1.5x margin)
    tol = abs(T0) / 128.0
    M = abs(np.polyval(np.polyder(c, 2), root) / (2 * np.polyval(np.polyder(c), root)))
    assert abs(T - root) <= 1.5 * M * tol ** 2
    # Eq 9's Z jerk at the solution, computed independently, equals JTG_Z up to -f(T)/T^3
    X0 = quartic_state_at_target(T, TG[0], TG[1], TG[2], RG, VG)
    f = np.polyval(c, T)
    assert X0[3, 2] - TG[3, 2] == pytest.approx(-f / T ** 3, rel=1e-6, abs=1e-15)
    rel = abs(X0[3, 2] / TG[3, 2] - 1.0)
    # relative jerk error allowed by the LGC tolerance (braking: up to ~3e-3 from a 10 s off guess)
    fpr = abs(np.polyval(np.polyder(c), root))
    assert rel <= 1.5 * M * tol ** 2 * fpr / abs(root) ** 3 / abs(TG[3, 2]) + 1e-9
    # one further Newton step brings the achieved jerk to JTG_Z within 1e-6 relative: the
    # residual is the LGC's tolerance, not a wrong equation
    T2 = T - f / np.polyval(np.polyder(c), T)
    X2 = quartic_state_at_target(T2, TG[0], TG[1], TG[2], RG, VG)
    assert abs(X2[3, 2] / TG[3, 2] - 1.0) < 1e-6


def test_solve_T_approach_from_minus170_is_within_1e_6():
    T, ok, n = solve_T(-170.0, TG_APPROACH, RG_P64START[2], VG_P64START[2], 1.0 / 128.0, 8.0)
    JTGA, _ = achieved_jerk_snap(T, TG_APPROACH[0], TG_APPROACH[1], TG_APPROACH[2], RG_P64START,
                                 VG_P64START)
    assert ok and n == 2
    assert T == pytest.approx(-172.0557, abs=1e-4)
    assert JTGA[2] == pytest.approx(TG_APPROACH[3, 2], rel=1e-6)


@settings(max_examples=150, deadline=None)
@given(T0=fl(-700.0, -5.0), dRZ=fl(-5e5, -100.0), VGZ=fl(0.0, 1700.0))
def test_solve_T_is_the_lgc_newton_iteration(T0, dRZ, VGZ):
    """Same iterates, same stop and same iteration count as 6.12-6.13 written out (docs/equations.md#fig-6)."""
    RGZ = TG_BRAKING[0, 2] + dRZ
    T, ok, n = solve_T(T0, TG_BRAKING, RGZ, VGZ, 1.0 / 128.0, 8.0)
    Tr, okr, nr = ref_newton(T0, TG_BRAKING[3, 2], TG_BRAKING[2, 2], TG_BRAKING[1, 2],
                             TG_BRAKING[0, 2], RGZ, VGZ)
    assert (ok, n) == (okr, nr)
    # a run that does not converge wanders (8 steps of a diverging Newton amplify the rounding of
    # T**3 against T*T*T): there the same iterate only to 1e-9
    assert T == pytest.approx(Tr, rel=1e-12 if ok else 1e-9, abs=1e-9)


def test_solve_T_flat_constraint_fails_at_once():
    """JTG = ATG = VTG = 0 and VG_Z = 0: f(T) = 24(RTG_Z - RG_Z) is constant, f' = 0 everywhere."""
    TG = np.zeros((4, 3))
    T, ok, n = solve_T(-100.0, TG, -5000.0, 0.0, 1.0 / 128.0, 8.0)
    assert not ok and n == 1 and T == -100.0


def test_solve_T_without_real_root_gives_up_after_8():
    """f(T) = T^2 + 100 (ATG_Z = 1/6, RTG_Z - RG_Z = 100/24) has no real root: Newton wanders."""
    TG = np.zeros((4, 3))
    TG[2, 2] = 1.0 / 6.0
    TG[0, 2] = 100.0 / 24.0
    T, ok, n = solve_T(-30.0, TG, 0.0, 0.0, 1.0 / 128.0, 8.0)
    assert not ok and n == 8
    assert T == pytest.approx(ref_newton(-30.0, 0, 1 / 6, 0, 100 / 24, 0, 0)[0], rel=1e-12)


def test_guidance_pass_raises_1406_and_skips_steering():
    """The pathological pass of test_solve_T_flat_constraint_fails_at_once through guidance_pass:
    alarm 1406, NaN commands (caller keeps the previous ones), T left at its 6.10 estimate."""
    K = R695
    TG = np.zeros((4, 3))
    RP = SITE + np.array([2000.0, 0.0, -6000.0])
    VP = np.cross(WMOONP, RP) + np.array([-40.0, 0.0, 0.0])  # VG_Z = 0
    out = guidance_pass(1002.0, RP, VP, -MU * RP / np.linalg.norm(RP) ** 3, body_pitched_back(0.5),
                        12000.0, 0.0, 0.0, P64, TG, SITE.copy(), 1000.0, -100.0, np.eye(3), WMOONP, K)
    AFCP, UNFCP, UNWCP, LP, tOLD, T, CGP, RG, VG, theta, alarm = out
    assert alarm == ALARM_1406
    assert np.isnan(AFCP).all() and np.isnan(UNFCP).all() and np.isnan(UNWCP).all()
    assert T == -98.0 and tOLD == 1002.0
    np.testing.assert_array_equal(CGP, np.eye(3))
    assert VG[2] == pytest.approx(0.0, abs=1e-12)


# ---------------------------------------------------------------------------------------------
# 6.22-6.24 guidance frame — unit check 3
# ---------------------------------------------------------------------------------------------

frame_inputs = dict(
    site_ang=st.tuples(fl(-0.01, 0.01), fl(-0.01, 0.01)),
    rel=st.tuples(fl(30.0, 20000.0), fl(-20000.0, 20000.0), fl(-5e5, -1000.0)).map(np.array),
    vel=st.tuples(fl(-100.0, 10.0), fl(-50.0, 50.0), fl(10.0, 1700.0)).map(np.array),
    T=fl(-900.0, -5.0),
)


def _site(site_ang):
    a, b = site_ang
    return R_SITE * unit(np.array([1.0, a, b]))


@SETTINGS
@given(**frame_inputs)
def test_frame_is_a_right_handed_triad_with_XG_up_through_the_site(site_ang, rel, vel, T):
    LP = _site(site_ang)
    RP = LP + rel
    VP = vel + np.cross(WMOONP, RP)
    for gain in (0.0, 1.0):
        CGP = erect_guidance_frame(LP, RP, VP, WMOONP, gain, T)
        np.testing.assert_allclose(CGP @ CGP.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(CGP) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(CGP[0], LP / R_SITE, atol=1e-15)


@SETTINGS
@given(**frame_inputs)
def test_frame_with_K1_nulls_the_crossrange_target_jerk(site_ang, rel, vel, T):
    """K = 1: the Y row of Eq 9 vanishes for zero Y targets (T. E. Moore's analytic frame)."""
    LP = _site(site_ang)
    RP = LP + rel
    VP = vel + np.cross(WMOONP, RP)
    CGP = erect_guidance_frame(LP, RP, VP, WMOONP, 1.0, T)
    RG = CGP @ (RP - LP)
    VG = CGP @ (VP - np.cross(WMOONP, RP))
    X0 = quartic_state_at_target(T, np.zeros(3), np.zeros(3), np.zeros(3), RG, VG)
    scale = 24 * np.linalg.norm(RG) / abs(T) ** 3 + 6 * np.linalg.norm(VG) / T ** 2
    assert abs(X0[3, 1]) <= 1e-12 * scale
    JTGA, _ = achieved_jerk_snap(T, np.zeros(3), np.zeros(3), np.zeros(3), RG, VG)
    assert abs(JTGA[1]) <= 1e-12 * scale
    # with K = 0 instead, RG_Y = 0 and the crossrange jerk is -6 VG_Y/T^2, not zero in general
    C0 = erect_guidance_frame(LP, RP, VP, WMOONP, 0.0, T)
    RG0, VG0 = C0 @ (RP - LP), C0 @ (VP - np.cross(WMOONP, RP))
    J0, _ = achieved_jerk_snap(T, np.zeros(3), np.zeros(3), np.zeros(3), RG0, VG0)
    assert J0[1] == pytest.approx(-6.0 * VG0[1] / T ** 2, rel=1e-9, abs=1e-12 * scale)


@SETTINGS
@given(**frame_inputs)
def test_frame_with_K0_puts_ZG_in_the_vertical_plane_of_the_line_of_sight(site_ang, rel, vel, T):
    LP = _site(site_ang)
    RP = LP + rel
    VP = vel + np.cross(WMOONP, RP)
    CGP = erect_guidance_frame(LP, RP, VP, WMOONP, 0.0, T)
    n = unit(np.cross(LP, LP - RP))  # normal of the vertical plane containing LP - RP
    assert abs(CGP[2] @ n) <= 1e-13
    assert abs(CGP[1] @ unit(LP - RP)) <= 1e-13
    assert CGP[2] @ (LP - RP) > 0.0  # forward: toward the site
    assert (CGP @ (RP - LP))[1] == pytest.approx(0.0, abs=1e-9 * np.linalg.norm(rel))


# ---------------------------------------------------------------------------------------------
# 6.1 landing-site update — unit check 4
# ---------------------------------------------------------------------------------------------


@SETTINGS
@given(site=vec(-1.0, 1.0).filter(lambda v: np.linalg.norm(v) > 1e-3), dt=fl(-700.0, 700.0),
       w=vec(-3e-6, 3e-6))
def test_site_update_keeps_the_radius(site, dt, w):
    LP = R_SITE * unit(site)
    LPn = landing_site_update(LP, dt, w)
    assert np.linalg.norm(LPn) == pytest.approx(R_SITE, rel=1e-12)
    # and equals the trig-free formula of 6.1
    np.testing.assert_allclose(LPn, R_SITE * unit(LP + dt * np.cross(w, LP)), rtol=0, atol=1e-8)


def test_site_moves_2_8_km_in_600_s_toward_minus_Z():
    LP = SITE.copy()
    for _ in range(300):  # 600 s of 2-s guidance passes
        LP = landing_site_update(LP, 2.0, WMOONP)
        assert abs(np.linalg.norm(LP) / R_SITE - 1.0) < 1e-9
    d = LP - SITE
    arc = OMEGA * 600.0 * R_SITE
    assert arc == pytest.approx(2771.5, abs=0.1)
    # each step rotates by atan(omega dt) about YP: the exact rotation, to well below a millimetre
    ang = 300 * math.atan(OMEGA * 2.0)
    exact = R_SITE * np.array([math.cos(ang), 0.0, -math.sin(ang)])
    np.testing.assert_allclose(LP, exact, rtol=0, atol=1e-5)
    assert np.linalg.norm(d) == pytest.approx(arc, rel=1e-6)
    assert d[2] == pytest.approx(-arc, rel=1e-5) and d[1] == 0.0
    # one 600 s step gives (nearly) the same site: the update only depends on elapsed time
    LP1 = landing_site_update(SITE.copy(), 600.0, WMOONP)
    assert np.linalg.norm(np.subtract(LP1, LP)) < 0.01


# ---------------------------------------------------------------------------------------------
# 6.2-6.7 redesignation and 6.8 LPD angle — unit check 5
# ---------------------------------------------------------------------------------------------

# worked example of docs/equations.md#check-apollo11: LM 1429 m above and 4797 m uprange, XB 32 deg back from vertical
RP_WORKED = np.array([R_SITE + 1429.0, 0.0, -4797.0])
CBP_WORKED = body_pitched_back(32.0 * DEG)


def test_lpd_angle_of_the_worked_example():
    theta = lpd_angle(SITE, RP_WORKED, CBP_WORKED)
    expected = 32.0 * DEG + math.atan2(1429.0, 4797.0)  # ZB 32 deg up, LOS 16.59 deg down
    assert theta == pytest.approx(expected, abs=1e-12)
    assert math.degrees(theta) == pytest.approx(48.5, abs=0.1)
    # the LGC's form arcsin(-LOSP . XB) is the same in this (planar) geometry
    LOSP = unit(SITE - RP_WORKED)
    assert math.asin(-LOSP @ CBP_WORKED[0]) == pytest.approx(theta, abs=1e-12)


@SETTINGS
@given(rel=vec(-5e4, 5e4), ang=angles)
def test_lpd_angle_is_the_angle_between_los_and_ZB(rel, ang):
    RP = SITE + rel + np.array([100.0, 0.0, 0.0])
    CBP = rotation(*ang)
    expected = math.degrees(math.acos(np.clip(unit(SITE - RP) @ CBP[2], -1.0, 1.0)))
    assert math.degrees(lpd_angle(SITE, RP, CBP)) == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("naz, nel, expected", [
    (+1, 0, np.array([0.0, 87.4, 0.0])),  # right, toward +YB = +YP
    (0, +1, np.array([0.0, 0.0, 325.0])),  # downrange
    (0, -1, np.array([0.0, 0.0, -289.0])),  # uprange
])
def test_redesignation_worked_example(naz, nel, expected):
    K = R695
    assert K.DAZ == pytest.approx(1.0 * DEG) and K.DEL == pytest.approx(1.0 * DEG)
    assert np.allclose(CBP_WORKED[1], [0.0, 1.0, 0.0])
    LP = redesignate(SITE, RP_WORKED, CBP_WORKED, naz * K.DAZ, nel * K.DEL, K.DEPRCRIT)
    np.testing.assert_allclose(LP - SITE, expected, rtol=0, atol=1.0)
    assert np.linalg.norm(LP) == pytest.approx(R_SITE, rel=1e-12)
    ref = ref_redesignate_rotation(SITE, RP_WORKED, CBP_WORKED, naz, nel, K.DAZ)
    np.testing.assert_allclose(LP, ref, rtol=0, atol=1e-6)
    # small-angle check of the azimuth step: slant range x 1 deg
    if naz:
        assert (LP - SITE)[1] == pytest.approx(np.linalg.norm(SITE - RP_WORKED) * DEG, rel=1e-3)


@SETTINGS
@given(rel=st.tuples(fl(30.0, 3000.0), fl(-3000.0, 3000.0), fl(-2e4, -200.0)).map(np.array),
       pitch=fl(0.0, 70.0 * DEG), yaw=fl(-0.3, 0.3), naz=st.integers(-10, 10), nel=st.integers(-10, 10))
def test_redesignation_matches_the_rotation_reference(rel, pitch, yaw, naz, nel):
    RP = SITE + rel
    C = body_pitched_back(pitch)
    Rz = np.array([[1, 0, 0], [0, math.cos(yaw), -math.sin(yaw)], [0, math.sin(yaw), math.cos(yaw)]])
    CBP = np.ascontiguousarray(C @ Rz.T)  # yawed about XP
    LP = redesignate(SITE, RP, CBP, naz * DEG, nel * DEG, -0.02)
    ref = ref_redesignate(SITE, RP, CBP, naz * DEG, nel * DEG)
    np.testing.assert_allclose(LP, ref, rtol=0, atol=1e-6 * (1.0 + np.linalg.norm(ref - SITE)))
    assert np.linalg.norm(LP) == pytest.approx(R_SITE, rel=1e-12)


def _visible(Q, RP):
    """Q on the sphere is on this side of the horizon seen from RP iff RP . Q > |Q|^2."""
    RP, Q = np.asarray(RP), np.asarray(Q)
    return RP @ Q > Q @ Q


def test_clamp_keeps_a_near_horizontal_los_on_this_side_of_the_horizon():
    """6.5: a LOS raised to 1 deg below the XP-horizontal is clamped to u'_X = -0.02; the new site
    is then at 50 h of XP-level distance, inside the horizon distance sqrt(2 R h)."""
    h = 500.0
    RP = SITE + np.array([h, 0.0, -2000.0])
    CBP = body_pitched_back(30.0 * DEG)
    u = unit(SITE - RP)
    # raise the LOS (14.0 deg below horizontal) to 0.5 deg below: u' = u + tan(13.5 deg) (YB x u)
    nel = math.tan(math.atan2(h, 2000.0) - 0.5 * DEG) / DEG
    up = u + nel * DEG * np.cross(CBP[1], u)
    assert up[0] > -0.02  # the clamp binds
    LP = redesignate(SITE, RP, CBP, 0.0, nel * DEG, -0.02)
    assert np.linalg.norm(LP) == pytest.approx(R_SITE, rel=1e-12)
    # the displaced point was put at the old site's XP level along (u'_Y, u'_Z) with u'_X = -0.02
    k = -h / -0.02
    P = RP + k * np.array([-0.02, up[1], up[2]])
    np.testing.assert_allclose(LP, R_SITE * unit(P), rtol=0, atol=1e-6)
    ground = np.linalg.norm((LP - RP)[1:])
    assert ground == pytest.approx(50.0 * h * math.hypot(up[1], up[2]), rel=1e-3)
    horizon = math.sqrt(2.0 * R_SITE * (np.linalg.norm(RP) - R_SITE))
    assert ground < horizon
    assert _visible(LP, RP)
    # unclamped, that LOS would have met the XP level at h/tan(0.5 deg) = 57 km; a LOS raised
    # above the horizontal is clamped the same way, and does not put the site behind the LM
    LP2 = redesignate(SITE, RP, CBP, 0.0, (nel + 20.0) * DEG, -0.02)
    assert (LP2 - SITE)[2] > 0.0 and _visible(LP2, RP)


@settings(max_examples=200, deadline=None)
@given(h=fl(20.0, 800.0), d=fl(-15000.0, 0.0), y=fl(-3000.0, 3000.0), pitch=fl(0.0, 80.0 * DEG),
       yaw=fl(-0.5, 0.5), naz=st.integers(-5, 5), nel=st.integers(-5, 40))
def test_redesignation_never_beyond_the_horizon_below_800_m(h, d, y, pitch, yaw, naz, nel):
    """Property of 6.5 where it holds: the XP-level distance of the new site is at most
    50 h |u'|, inside the horizon distance sqrt(2 R h) while h < 2 R (0.02)^2 / |u'|^2 (~1.0 km
    for |u'| <= 1.18, i.e. up to 5 azimuth counts). See the next test for higher altitudes."""
    RP = SITE + np.array([h, y, d])
    Rx = np.array([[1, 0, 0], [0, math.cos(yaw), -math.sin(yaw)], [0, math.sin(yaw), math.cos(yaw)]])
    CBP = np.ascontiguousarray(body_pitched_back(pitch) @ Rx.T)
    LP = redesignate(SITE, RP, CBP, naz * DEG, nel * DEG, -0.02)
    assert np.linalg.norm(LP) == pytest.approx(R_SITE, rel=1e-12)
    assert _visible(LP, RP)


def test_clamp_guarantee_holds_only_below_2R_times_0p02_squared():
    """FINDING (algorithm, not code): R-695 says the -0.02 limit "prevents redesignating the
    landing site beyond the horizon". The clamped site lies at >= h/0.02 = 50 h of XP-level
    distance, which is inside the horizon distance sqrt(2 R h) only for h < 2 R 0.02^2 = 1388 m.
    In the worked-example geometry (1429 m up) a 20-count elevation redesignation puts the site
    71 km downrange, just beyond the 70.6 km horizon. The code is faithful to the LGC rule."""
    assert 2.0 * R_SITE * 0.02 ** 2 == pytest.approx(1388.3, abs=0.1)
    LP = redesignate(SITE, RP_WORKED, CBP_WORKED, 0.0, 20.0 * DEG, -0.02)
    assert (LP - SITE)[2] == pytest.approx(70741.0, abs=5.0)
    assert not _visible(LP, RP_WORKED)
    # at 1000 m above, the same redesignation stays visible
    RP = SITE + np.array([1000.0, 0.0, -4797.0])
    assert _visible(redesignate(SITE, RP, CBP_WORKED, 0.0, 20.0 * DEG, -0.02), RP)


# ---------------------------------------------------------------------------------------------
# 6.9 state in guidance coordinates
# ---------------------------------------------------------------------------------------------


@SETTINGS
@given(rel=vec(-5e5, 5e5), vel=vec(-2000, 2000), ang=angles, w=vec(-3e-6, 3e-6))
def test_guidance_state_against_numpy(rel, vel, ang, w):
    CGP = rotation(*ang)
    RP = SITE + rel + np.array([20000.0, 0.0, 0.0])
    VP = vel
    RG, VG = guidance_state(RP, VP, SITE, CGP, w)
    np.testing.assert_allclose(RG, CGP @ (RP - SITE), rtol=0, atol=1e-9 * (1 + np.abs(rel).max()))
    np.testing.assert_allclose(VG, CGP @ (VP - np.cross(w, RP)), rtol=0, atol=1e-10 * 2000)


def test_guidance_state_velocity_is_relative_to_the_surface():
    """A point fixed on the Moon directly above the site has VG = 0 and RG = (h, 0, 0)."""
    RP = SITE * (1 + 1000.0 / R_SITE)
    VP = np.cross(WMOONP, RP)
    RG, VG = guidance_state(RP, VP, SITE, np.eye(3), WMOONP)
    np.testing.assert_allclose(RG, [1000.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(VG, 0.0, atol=1e-15)


# ---------------------------------------------------------------------------------------------
# 6.16-6.18 thrust-acceleration command and horizontal limiting
# ---------------------------------------------------------------------------------------------


def test_horizontal_limiting_honours_X_and_Y_first():
    K = LUMINARY099
    MASS = 15000.0
    amax = K.HIGHESTF / MASS  # 2.897 m/s^2
    GP = np.array([-1.6, 0.0, 0.0])
    ACG = np.array([-0.6, 0.3, -3.5])  # braking demand above what the engine can give
    AFCP, UNFCP = thrust_acceleration_command(ACG, np.eye(3), GP, MASS, K)
    np.testing.assert_allclose(AFCP, [1.0, 0.3, -3.5], atol=1e-15)  # |AFCP| to THROT unchanged
    h = math.sqrt(amax ** 2 - 1.0 - 0.09)
    AFD = np.array([1.0, 0.3, -h])
    assert np.linalg.norm(AFD) == pytest.approx(amax, rel=1e-14)
    np.testing.assert_allclose(UNFCP, AFD / amax, atol=1e-15)
    # pitch effect: the limited direction is steeper (more vertical) than unit(AFCP)
    assert UNFCP[0] > unit(AFCP)[0] + 0.05
    # no limiting when switched off
    _, U0 = thrust_acceleration_command(ACG, np.eye(3), GP, MASS, K._replace(HORIZ_LIMIT=0.0))
    np.testing.assert_allclose(U0, unit(AFCP), atol=1e-15)
    # no limiting below the engine's capability
    ACG2 = np.array([-0.6, 0.3, -2.0])
    A2, U2 = thrust_acceleration_command(ACG2, np.eye(3), GP, MASS, K)
    assert np.linalg.norm(A2) < amax
    np.testing.assert_allclose(U2, unit(A2), atol=1e-15)
    # X and Y alone beyond the engine: Z is dropped entirely
    A3, U3 = thrust_acceleration_command(np.array([1.5, 2.5, -1.0]), np.eye(3), GP, MASS, K)
    np.testing.assert_allclose(U3, unit([A3[0], A3[1], 0.0]), atol=1e-15)
    # DEVIATION(L099 AFCCALC2) in the code: the limit is applied symmetrically to +Z
    A4, U4 = thrust_acceleration_command(np.array([-0.6, 0.3, 3.5]), np.eye(3), GP, MASS, K)
    np.testing.assert_allclose(U4, np.array([1.0, 0.3, h]) / amax, atol=1e-15)


@SETTINGS
@given(ACG=vec(-6, 6), GP=vec(-1.7, 1.7), ang=angles, MASS=fl(6000.0, 16000.0),
       limit=st.sampled_from([0.0, 1.0]))
def test_thrust_command_properties(ACG, GP, ang, MASS, limit):
    K = LUMINARY099._replace(HORIZ_LIMIT=limit)
    CGP = rotation(*ang)
    AFCP, UNFCP = (np.asarray(v) for v in thrust_acceleration_command(ACG, CGP, GP, MASS, K))
    np.testing.assert_allclose(AFCP, CGP.T @ ACG - GP, rtol=0, atol=1e-14 * 20)
    if np.linalg.norm(AFCP) < 1e-6:
        return
    assert np.linalg.norm(UNFCP) == pytest.approx(1.0, abs=1e-14)
    amax = K.HIGHESTF / MASS
    if not limit or np.linalg.norm(AFCP) <= amax:
        np.testing.assert_allclose(UNFCP, unit(AFCP), atol=1e-14)
    else:
        # X and Y kept in proportion; the Z part shortened, never lengthened nor flipped
        lam = UNFCP[:2] @ AFCP[:2] / max(AFCP[:2] @ AFCP[:2], 1e-300)
        if AFCP[:2] @ AFCP[:2] > 1e-12:
            np.testing.assert_allclose(UNFCP[:2], lam * AFCP[:2], atol=1e-12)
        assert abs(UNFCP[2] / lam if lam > 0 else 0.0) <= abs(AFCP[2]) + 1e-9
        assert UNFCP[2] * AFCP[2] >= 0.0


# ---------------------------------------------------------------------------------------------
# 6.19-6.21 window command — unit check 6
# ---------------------------------------------------------------------------------------------


def _window_case(pitch_deg):
    RP = RP_WORKED
    CBP = body_pitched_back(pitch_deg * DEG)
    LOSP = unit(SITE - RP)
    cos_lpd = LOSP @ CBP[2]
    return RP, CBP, LOSP, cos_lpd


def test_window_30_deg_back_looks_at_the_site():
    RP, CBP, LOSP, cos_lpd = _window_case(30.0)
    PROJ = np.cross(LOSP, CBP[0]) @ np.eye(3)[1]
    assert PROJ == pytest.approx(cos_lpd, abs=1e-14)  # planar: PROJ = cos(theta_LPD)
    assert PROJ == pytest.approx(0.69, abs=0.01)
    W = window_command(P64, RP, SITE, np.eye(3), CBP, R695)
    np.testing.assert_allclose(W, LOSP, atol=1e-15)


def test_window_60_deg_back_looks_forward():
    RP, CBP, LOSP, cos_lpd = _window_case(60.0)
    assert cos_lpd == pytest.approx(0.23, abs=0.01)
    W = window_command(P64, RP, SITE, np.eye(3), CBP, R695)
    np.testing.assert_allclose(W, [0.0, 0.0, 1.0], atol=1e-15)  # FORP = ZG


@pytest.mark.parametrize("pitch_deg", np.linspace(30.0, 62.0, 17))
def test_window_mixture_is_linear_in_cos_lpd(pitch_deg):
    RP, CBP, LOSP, cos_lpd = _window_case(pitch_deg)
    cgp = erect_guidance_frame(SITE, RP, np.array([-40.0, 0.0, 150.0]), WMOONP, 0.0, -100.0)
    np.testing.assert_allclose(cgp, np.eye(3), atol=1e-15)  # planar: G = P
    W = window_command(P64, RP, SITE, cgp, CBP, R695)
    w = min(max((cos_lpd - math.cos(75 * DEG)) / (math.cos(65 * DEG) - math.cos(75 * DEG)), 0.0), 1.0)
    np.testing.assert_allclose(W, unit(w * LOSP + (1 - w) * cgp[2]), atol=1e-14)
    lpd = math.degrees(lpd_angle(SITE, RP, CBP))
    if lpd <= 65.0:
        np.testing.assert_allclose(W, LOSP, atol=1e-14)
    elif lpd >= 75.0:
        np.testing.assert_allclose(W, cgp[2], atol=1e-14)
    else:
        assert 0.0 < w < 1.0
    assert np.linalg.norm(W) == pytest.approx(1.0, abs=1e-14)


def test_window_pmix_constants():
    assert R695.PROJMAX == pytest.approx(math.cos(65 * DEG), abs=1e-12)
    assert R695.PROJMIN == pytest.approx(math.cos(75 * DEG), abs=1e-12)


def test_p63_window_is_up():
    RP = np.array([1.2e6, 3.0e4, -1.2e6])
    W = window_command(P63, RP, SITE, np.eye(3), body_pitched_back(1.5), LUMINARY099)
    np.testing.assert_allclose(W, unit(RP), atol=1e-15)


# ---------------------------------------------------------------------------------------------
# The whole of Figure 6
# ---------------------------------------------------------------------------------------------


def _p64_inputs(dAZ=0.0, dEL=0.0):
    t, tOLD = 1002.0, 1000.0
    CGP = np.eye(3)
    RP = SITE + np.array([2300.0, 0.0, -8000.0])
    VP = np.cross(WMOONP, RP) + np.array([-43.0, 0.0, 156.0])
    GP = -MU * RP / np.linalg.norm(RP) ** 3
    CBP = body_pitched_back(55.0 * DEG)
    return (t, RP, VP, GP, CBP, 13000.0, dAZ, dEL, P64, TG_APPROACH, SITE.copy(), tOLD, -174.0, CGP,
            WMOONP)


def _p63_inputs():
    t, tOLD = 5000.0, 4998.0
    RP = SITE + np.array([14000.0, 2000.0, -380000.0])
    RP = (R_SITE + 14000.0) * unit(RP)
    VP = np.array([-20.0, 0.0, 1650.0])
    GP = -MU * RP / np.linalg.norm(RP) ** 3
    CGP = erect_guidance_frame(SITE, RP, VP, WMOONP, 1.0, -560.0)
    return (t, RP, VP, GP, body_pitched_back(92 * DEG), 14800.0, 0.0, 0.0, P63, TG_BRAKING,
            SITE.copy(), tOLD, -562.0, CGP, WMOONP)


@pytest.mark.parametrize("name", ["r695", "luminary099"])
@pytest.mark.parametrize("case", ["p63", "p64", "p64-redesig"])
def test_guidance_pass_equals_the_numpy_reference(name, case):
    K = {"r695": R695, "luminary099": LUMINARY099}[name]
    args = {"p63": _p63_inputs(), "p64": _p64_inputs(), "p64-redesig": _p64_inputs(2 * DEG, -1 * DEG)}[case]
    out = guidance_pass(*args, K)
    ref = ref_pass(*args, name)
    assert out[10] == 0
    names = ["AFCP", "UNFCP", "UNWCP", "LP", "tOLD", "T", "CGP", "RG", "VG", "theta"]
    tol = {"AFCP": 1e-10, "UNFCP": 1e-12, "UNWCP": 1e-12, "LP": 1e-6, "tOLD": 0, "T": 1e-9,
           "CGP": 1e-12, "RG": 1e-6, "VG": 1e-9, "theta": 1e-12}
    for name, a, b in zip(names, out[:10], ref, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=tol[name], err_msg=name)
    if case == "p64-redesig":
        assert np.linalg.norm(np.subtract(out[3], landing_site_update(SITE, 2.0, WMOONP))) > 100.0


def test_guidance_pass_with_no_lead_commands_eq7():
    K = R695._replace(LEADTIME=0.0)
    args = _p64_inputs()
    AFCP, UNFCP, UNWCP, LP, tOLD, T, CGP, RG, VG, theta, alarm = guidance_pass(*args, K)
    RTG, VTG, ATG = TG_APPROACH[:3]
    eq7 = 12.0 * (RTG - RG) / T ** 2 + 6.0 * (VTG + VG) / T + ATG
    np.testing.assert_allclose(AFCP, args[13].T @ eq7 - args[3], atol=1e-12)


def test_guidance_pass_clamps_TP_at_the_target_point():
    """Within LEADTIME of the target point TP = 0 and the command is ATG (LGC overflow guard)."""
    K = R695._replace(HORIZ_LIMIT=0.0)
    TG = TG_APPROACH
    # a state exactly on the approach quartic (JTG_Z given, S = 0) at T = -1.5 s
    T1 = -1.5
    X0 = np.vstack([TG[0], TG[1], TG[2], TG[3], np.zeros(3)])
    X = phi(T1) @ X0
    RP = SITE + X[0]
    VP = np.cross(WMOONP, RP) + X[1]
    GP = -MU * RP / np.linalg.norm(RP) ** 3
    out = guidance_pass(100.0, RP, VP, GP, body_pitched_back(5 * DEG), 8000.0, 0.0, 0.0, P64, TG,
                        SITE.copy(), 100.0, T1, np.eye(3), WMOONP, K)
    AFCP, T, alarm = out[0], out[5], out[10]
    assert alarm == 0 and T == pytest.approx(T1, abs=1e-6)
    np.testing.assert_allclose(AFCP, TG[2] - GP, atol=1e-12)


def test_guidance_frame_is_frozen_outside_the_erection_window():
    K = LUMINARY099
    args = list(_p64_inputs())
    CGP0 = rotation(0.0, 0.01, 0.0)
    args[13] = CGP0
    # a state on the approach quartic at T = -20 s: |T| < TCGFAPPR = 30 s
    X = phi(-20.0) @ np.vstack([TG_APPROACH, np.zeros(3)])
    RP = SITE + CGP0.T @ X[0]
    args[1] = RP
    args[2] = np.cross(WMOONP, RP) + CGP0.T @ X[1]
    args[3] = -MU * RP / np.linalg.norm(RP) ** 3
    args[11] = args[0]  # tOLD = t: no site motion, T estimate unchanged
    args[12] = -20.0
    out = guidance_pass(*args, K)
    assert out[10] == 0 and out[5] == pytest.approx(-20.0, abs=1e-6)
    np.testing.assert_allclose(out[7], X[0], atol=1e-9)
    np.testing.assert_array_equal(out[6], CGP0)
    # inside the window the frame is re-erected
    out2 = guidance_pass(*_p64_inputs(), K)
    assert 30.0 < abs(out2[5]) < 200.0
    XG = unit(out2[3])
    np.testing.assert_allclose(out2[6][0], XG, atol=1e-15)
