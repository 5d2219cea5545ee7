"""R-695 Figure 11, the P63 ignition algorithm, and its state extrapolation (lgc/ignition.py).

Kepler extrapolation is checked against an independent solution of Kepler's equation in
classical elements, the precision integration against Kepler and against its own convergence
order; the ignition algorithm with the Apollo 11 data (docs/equations.md#fig-11, #apollo11-load) in the test
geometry of docs/equations.md#check-apollo11: orbit in the XP-ZP plane, 15 x 110 km, perilune 15 deg before the site,
the LM at perilune at TLAND - 714 s, its state given 600 s before that, WMOONP = (0, +omega, 0).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apollo_descent.lgc.constants import LUMINARY099
from apollo_descent.lgc.guidance import achieved_jerk_snap
from apollo_descent.lgc.ignition import (
    ALARM_1406,
    ALARM_1412,
    gravity,
    ignition_algorithm,
    kepler,
    out_of_plane_distance,
    precision_integrate,
)

MU = 4.902778e12  # m^3/s^2, lunar GM (docs/equations.md#constants)
R_SITE = 1735418.0  # m
OMEGA = 2.66169947e-6  # rad/s
WMOONP = np.array([0.0, OMEGA, 0.0])
DEG = math.pi / 180.0

R_PERI = R_SITE + 15000.0
R_APO = R_SITE + 110000.0
A_ORBIT = 0.5 * (R_PERI + R_APO)
V_PERI = math.sqrt(MU * (2.0 / R_PERI - 1.0 / A_ORBIT))
R0 = R_PERI * np.array([math.cos(15 * DEG), 0.0, -math.sin(15 * DEG)])  # perilune, 15 deg uprange
V0 = V_PERI * np.array([math.sin(15 * DEG), 0.0, math.cos(15 * DEG)])

TLAND = 370031.0  # s GET, Apollo 11 (docs/equations.md#apollo11-load)
T_PERI = TLAND - 714.0
T_SV = T_PERI - 600.0
LP_TLAND = np.array([R_SITE, 0.0, 0.0])
MASS = 15100.0

TG_BRAKING = np.array([
    [52.375, 0.0, -3254.81],
    [-32.2712, 0.0, -0.31699],
    [0.190226, 0.0, -2.775021],
    [0.0, 0.0, -0.0057384],
])
RBRIG_X, RBRIG_Z, VBRIG = -39782.4, -436655.7, 1690.256
K_X, K_Y, K_V = -0.617631, -2.47703e-6, -410.0


# ---------------------------------------------------------------------------------------------
# independent two-body reference: Kepler's equation in classical elements (elliptic orbits)
# ---------------------------------------------------------------------------------------------


def kepler_elements(R, V, dt, mu=MU):
    r = np.linalg.norm(R)
    h = np.cross(R, V)
    evec = np.cross(V, h) / mu - R / r
    e = np.linalg.norm(evec)
    a = 1.0 / (2.0 / r - V @ V / mu)
    n = math.sqrt(mu / a ** 3)
    P = evec / e
    Q = np.cross(h / np.linalg.norm(h), P)
    # eccentric anomaly now, from the perifocal coordinates of R
    x, y = R @ P, R @ Q
    E0 = math.atan2(y / (a * math.sqrt(1 - e * e)), x / a + e)
    M = E0 - e * math.sin(E0) + n * dt
    E = M
    for _ in range(100):
        dE = (E - e * math.sin(E) - M) / (1 - e * math.cos(E))
        E -= dE
        if abs(dE) < 1e-15:
            break
    b = a * math.sqrt(1 - e * e)
    Rn = a * (math.cos(E) - e) * P + b * math.sin(E) * Q
    rn = np.linalg.norm(Rn)
    Vn = math.sqrt(mu * a) / rn * (-math.sin(E) * P + math.sqrt(1 - e * e) * math.cos(E) * Q)
    return Rn, Vn


def energy(R, V):
    return 0.5 * V @ V - MU / np.linalg.norm(R)


def rotation(a, b, c):
    Rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    Ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    Rx = np.array([[1, 0, 0], [0, math.cos(c), -math.sin(c)], [0, math.sin(c), math.cos(c)]])
    return Rz @ Ry @ Rx


def fl(lo, hi):
    """Finite floats in [lo, hi]; magnitudes below 1e-9 become 0 (no subnormal-underflow noise)."""
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False).map(lambda x: 0.0 if abs(x) < 1e-9 else x)


# ---------------------------------------------------------------------------------------------
# gravity, Kepler, precision integration
# ---------------------------------------------------------------------------------------------


def test_gravity_is_point_mass():
    R = np.array([1.2e6, -3.0e5, 1.1e6])
    np.testing.assert_allclose(gravity(R, MU), -MU * R / np.linalg.norm(R) ** 3, rtol=1e-15)
    assert np.linalg.norm(gravity(LP_TLAND, MU)) == pytest.approx(1.628, abs=1e-3)


def test_the_test_orbit_is_15_by_110_km():
    assert np.linalg.norm(R0) - R_SITE == pytest.approx(15000.0, abs=1e-6)
    assert R0 @ V0 == pytest.approx(0.0, abs=1e-6)  # perilune
    Ra, Va = kepler_elements(R0, V0, math.pi * math.sqrt(A_ORBIT ** 3 / MU))  # half a period
    assert np.linalg.norm(Ra) - R_SITE == pytest.approx(110000.0, abs=1e-3)


@settings(max_examples=100, deadline=None)
@given(nu=fl(-math.pi, math.pi), dt=fl(-8000.0, 8000.0), ang=st.tuples(fl(-3, 3), fl(-1.5, 1.5), fl(-3, 3)))
def test_kepler_matches_kepler_equation_in_elements(nu, dt, ang):
    """Any point of the 15 x 110 km orbit, any orientation, up to about 1 period either way."""
    C = rotation(*ang)
    R, V = kepler_elements(R0, V0, nu / (2 * math.pi) * 2 * math.pi * math.sqrt(A_ORBIT ** 3 / MU))
    R, V = C @ R, C @ V
    Rk, Vk, ok = kepler(R, V, dt, MU)
    Re, Ve = kepler_elements(R, V, dt)
    assert ok
    np.testing.assert_allclose(Rk, Re, rtol=0, atol=1e-4)
    np.testing.assert_allclose(Vk, Ve, rtol=0, atol=1e-7)


def test_kepler_and_precision_integration_agree_over_600_s():
    for dt in (600.0, -600.0):
        Rk, Vk, ok = kepler(R0, V0, dt, MU)
        Rp, Vp = precision_integrate(R0, V0, dt, MU, 10.0)
        assert ok
        assert np.linalg.norm(Rk - Rp) < 1.0  # brief; observed 7e-5 m (RK4, 10 s steps)
        assert np.linalg.norm(Rk - Rp) < 1e-3
        assert np.linalg.norm(Vk - Vp) < 1e-6


def test_precision_integration_is_fourth_order():
    Rk, _, _ = kepler(R0, V0, 3000.0, MU)
    err = [np.linalg.norm(precision_integrate(R0, V0, 3000.0, MU, h)[0] - Rk) for h in (20.0, 10.0, 5.0)]
    for coarse, fine in zip(err, err[1:], strict=False):
        assert coarse / fine == pytest.approx(16.0, rel=0.1)


@settings(max_examples=100, deadline=None)
@given(dt=fl(-6000.0, 6000.0), nu=fl(-math.pi, math.pi))
def test_kepler_forward_then_back_returns_the_start(dt, nu):
    R, V = kepler_elements(R0, V0, nu * math.sqrt(A_ORBIT ** 3 / MU))
    R1, V1, ok1 = kepler(R, V, dt, MU)
    R2, V2, ok2 = kepler(R1, V1, -dt, MU)
    assert ok1 and ok2
    assert np.linalg.norm(R2 - R) < 1e-6
    assert np.linalg.norm(V2 - V) < 1e-9


def test_kepler_zero_time_is_identity():
    R, V, ok = kepler(R0, V0, 0.0, MU)
    assert ok
    np.testing.assert_allclose(R, R0, rtol=1e-15)
    np.testing.assert_allclose(V, V0, rtol=1e-15)


@pytest.mark.parametrize("dt", [600.0, -1314.0, 3000.0])
def test_energy_and_angular_momentum_are_conserved(dt):
    h0 = np.cross(R0, V0)
    E0 = energy(R0, V0)
    Rk, Vk, _ = kepler(R0, V0, dt, MU)
    assert energy(Rk, Vk) == pytest.approx(E0, rel=1e-12)
    np.testing.assert_allclose(np.cross(Rk, Vk), h0, rtol=0, atol=1e-12 * np.linalg.norm(h0))
    Rp, Vp = precision_integrate(R0, V0, dt, MU, 10.0)
    assert energy(Rp, Vp) == pytest.approx(E0, rel=1e-10)  # RK4 drift, observed 2e-11 at 3000 s
    np.testing.assert_allclose(np.cross(Rp, Vp), h0, rtol=0, atol=1e-10 * np.linalg.norm(h0))


# ---------------------------------------------------------------------------------------------
# Figure 11 with the Apollo 11 data
# ---------------------------------------------------------------------------------------------


def _state_vector():
    RSV, VSV, ok = kepler(R0, V0, T_SV - T_PERI, MU)
    assert ok
    return RSV, VSV


def _ignite(LP=LP_TLAND, K=LUMINARY099, rbrig=(RBRIG_X, RBRIG_Z, VBRIG)):
    RSV, VSV = _state_vector()
    return ignition_algorithm(T_SV, RSV, VSV, TLAND, LP, TG_BRAKING, rbrig[0], rbrig[1], rbrig[2],
                              K_X, K_Y, K_V, MASS, WMOONP, MU, K)


@pytest.fixture(scope="module")
def apollo11():
    return _ignite()


def test_apollo11_ignition_converges_in_three_iterations(apollo11):
    GUIDTIME, UNFCP, LP, tOLD, T, CGP, RP, VP, RG, VG, iterations, alarm = apollo11
    assert alarm == 0
    assert iterations == 3
    assert T == pytest.approx(-590.0, abs=5.0)  # docs/equations.md#check-apollo11
    assert np.linalg.norm(LP - RP) == pytest.approx(439e3, abs=3e3)  # slant range at GUIDTIME
    # GUIDTIME of each outer iteration from runs capped at 1, 2, 3 iterations
    K = LUMINARY099
    g = [TLAND - K.GUIDDURN] + [_ignite(K=K._replace(IGN_MAXITER=float(n)))[0] for n in (1, 2)]
    g.append(GUIDTIME)
    steps = np.diff(g)
    assert abs(steps[0]) > 1.0 and abs(steps[1]) > K.DDUMCRIT  # the first two do not converge
    assert abs(steps[2]) < K.DDUMCRIT
    # 11.11 recomputed from the RG, VG of the last inner pass gives that last step
    num = (RBRIG_Z - RG[2]) + K_X * (RG[0] - RBRIG_X) + K_Y * RG[1] ** 2 + K_V * (np.linalg.norm(VG) - VBRIG)
    # (GUIDTIME ~ 3.7e5 s: differences of it carry ~1e-10 s of rounding)
    assert num / (VG[2] - K_X * VG[0]) == pytest.approx(steps[2], abs=1e-9)
    # the achieved state at GUIDTIME is close to the nominal one of the targeting program
    assert RG[0] == pytest.approx(RBRIG_X, abs=1000.0)
    assert RG[2] == pytest.approx(RBRIG_Z, abs=1000.0)
    assert np.linalg.norm(VG) == pytest.approx(VBRIG, abs=5.0)
    # the T left for the first pass solves Eq 12 (Newton-tolerance accuracy) for that state
    JTGA, _ = achieved_jerk_snap(T, TG_BRAKING[0], TG_BRAKING[1], TG_BRAKING[2], RG, VG)
    assert JTGA[2] == pytest.approx(TG_BRAKING[3, 2], rel=0.02)


def test_apollo11_ignition_attitude_and_memory(apollo11):
    GUIDTIME, UNFCP, LP, tOLD, T, CGP, RP, VP, RG, VG, iterations, alarm = apollo11
    # thrust along -velocity, ~92 deg from the local vertical (docs/equations.md#check-apollo11: 92 deg at throttle-up)
    assert np.linalg.norm(UNFCP) == pytest.approx(1.0, abs=1e-14)
    assert UNFCP @ VP / np.linalg.norm(VP) < -0.99
    pitch = math.degrees(math.acos(UNFCP @ RP / np.linalg.norm(RP)))
    assert pitch == pytest.approx(92.0, abs=1.5)
    assert abs(UNFCP[1]) < 1e-12  # in-plane site: no crossrange thrust
    # guidance memory: tOLD is the last pass's time (< 0.08 s from GUIDTIME); the site rotated back
    # from TLAND to tOLD about YP (sum of the 6.1 steps; atan vs angle differ by ~4 mm here)
    assert abs(tOLD - GUIDTIME) < LUMINARY099.DDUMCRIT
    ang = OMEGA * (tOLD - TLAND)
    np.testing.assert_allclose(LP, R_SITE * np.array([math.cos(ang), 0.0, -math.sin(ang)]), atol=0.01)
    assert np.linalg.norm(LP) == pytest.approx(R_SITE, rel=1e-12)
    assert LP[2] == pytest.approx(OMEGA * 702.1 * R_SITE, abs=5.0)  # the site is 3.2 km "ahead"
    np.testing.assert_allclose(CGP @ CGP.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(CGP[0], np.asarray(LP) / R_SITE, atol=1e-15)
    # RP, VP are the state at the final GUIDTIME: compare with one precision integration
    RSV, VSV = _state_vector()
    Rp, Vp = precision_integrate(RSV, VSV, GUIDTIME - T_SV, MU, 10.0)
    assert np.linalg.norm(RP - Rp) < 1e-3
    assert np.linalg.norm(VP - Vp) < 1e-6
    # TIG: ZOOMTIME before GUIDTIME; this geometry ignites 14 s before perilune
    TIG = GUIDTIME - LUMINARY099.ZOOMTIME
    assert TIG - TLAND == pytest.approx(-728.1, abs=1.0)


def test_ignition_with_the_achieved_nominals_needs_no_correction(apollo11):
    """Replacing RBRIG_X, RBRIG_Z, VBRIG by the values the algorithm achieved (and starting at the
    time they were achieved) makes the first correction tiny: 11.11 is consistent with itself."""
    GUIDTIME, UNFCP, LP, tOLD, T, CGP, RP, VP, RG, VG, iterations, alarm = apollo11
    rbrig = (RG[0], RG[2], np.linalg.norm(VG))
    K = LUMINARY099._replace(GUIDDURN=TLAND - tOLD)
    one = _ignite(K=K._replace(IGN_MAXITER=1.0), rbrig=rbrig)
    assert abs(one[0] - tOLD) < 1e-3  # observed 2.5e-5 s
    assert one[11] == 0 and one[10] == 1
    # from the nominal first guess it converges to the same GUIDTIME
    again = _ignite(rbrig=rbrig)
    assert again[11] == 0
    assert again[0] == pytest.approx(GUIDTIME, abs=0.01)


@pytest.mark.parametrize("y", [5000.0, -10000.0])
def test_ignition_with_an_out_of_plane_site_converges(apollo11, y):
    LP = R_SITE * np.array([R_SITE, y, 0.0]) / math.hypot(R_SITE, y)
    GUIDTIME, UNFCP, LPo, tOLD, T, CGP, RP, VP, RG, VG, iterations, alarm = _ignite(LP=LP)
    assert alarm == 0 and iterations <= 4
    assert out_of_plane_distance(RP, VP, LPo) == pytest.approx(y, abs=1.0)  # + = right
    assert np.sign(UNFCP[1]) == np.sign(y)  # the first command already steers toward the site
    # K_Y < 0: an out-of-plane site moves ignition earlier, by ~K_Y RG_Y^2 / (VG_Z - K_X VG_X)
    shift = GUIDTIME - apollo11[0]
    assert shift < 0.0
    assert shift == pytest.approx(K_Y * RG[1] ** 2 / (VG[2] - K_X * VG[0]), rel=0.2)


def test_iteration_cap_gives_alarm_1412():
    K = LUMINARY099._replace(IGN_MAXITER=1.0, GUIDDURN=800.0)  # far-off first guess, one try
    out = _ignite(K=K)
    assert out[11] == ALARM_1412 and out[10] == 1
    # the nominal guess still needs 3 outer iterations: a cap of 2 is also too few
    out2 = _ignite(K=LUMINARY099._replace(IGN_MAXITER=2.0))
    assert out2[11] == ALARM_1412 and out2[10] == 2
    # a far-off first guess converges when given the iterations
    out3 = _ignite(K=LUMINARY099._replace(GUIDDURN=800.0))
    assert out3[11] == 0
    assert out3[0] == pytest.approx(TLAND - 702.08, abs=0.1)


def test_newton_failure_inside_the_ignition_algorithm_gives_1406():
    """One Newton iteration allowed: the first pass starts at T = GUIDTIME - TLAND = -664.4 s,
    ~140 s from the root, so the step is above |T|/128 and the solution fails: P63 aborts."""
    out = _ignite(K=LUMINARY099._replace(MAXROOTITER=1.0))
    assert out[11] == ALARM_1406 and out[10] == 1
    assert out[4] == pytest.approx(-664.4, abs=1e-6)
