"""The implicit guidance equation (R-695 Eqs 1-6) and the alternate criterion for T (the quartic after
Eq 12), lgc/guidance.py, against independent calculations.

Independent references: the reference quartic by the state-transition matrix Phi (docs/equations.md#quartic),
Eq 2 written term by term from the report, the deviation dynamics integrated numerically
(scipy solve_ivp), quartic roots from ``np.roots``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from apollo_descent.errors import InputError
from apollo_descent.lgc.constants import LUMINARY099, R695
from apollo_descent.lgc.guidance import (
    ALARM_1406,
    P63,
    P64,
    gains_from_period_damping,
    guidance_equation,
    guidance_pass,
    implicit_guidance_equation,
    implicit_lead_gains,
    period_damping_from_gains,
    position_constraint,
    reference_trajectory,
    solve_T_position,
    target_jerk_snap,
)

SETTINGS = settings(max_examples=150, deadline=None)
R_SITE = 1735418.0
WMOONP = np.array([0.0, 2.66169947e-6, 0.0])
MU = 4.902778e12

# r695 approach targets from the ground targeting program (rows R, V, A, J, S; api.target('r695'))
XAPTG = np.array([
    [17.131750767803098, 0.0, -6.318951369722735],
    [-1.6363884204382235, 0.0, -0.4290369500906016],
    [-0.08256382451262903, 0.0, -0.19616509287392578],
    [-0.003826360601423, 0.0, -0.00242361797605121],
    [-1.240923229845e-05, 0.0, -1.542933211662e-04],
])


def fl(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False).map(lambda x: 0.0 if abs(x) < 1e-9 else x)


def vec(lo, hi):
    return st.tuples(fl(lo, hi), fl(lo, hi), fl(lo, hi)).map(np.array)


def phi(d):
    return np.array([
        [1.0, d, d * d / 2.0, d ** 3 / 6.0, d ** 4 / 24.0],
        [0.0, 1.0, d, d * d / 2.0, d ** 3 / 6.0],
        [0.0, 0.0, 1.0, d, d * d / 2.0],
        [0.0, 0.0, 0.0, 1.0, d],
        [0.0, 0.0, 0.0, 0.0, 1.0],
    ])


def eq2(T, X, RG, VG, KR, KV):
    """Eq 2 term by term, the reference state from Phi(T) X(0)."""
    XR = phi(T) @ X
    return XR[2] - (VG - XR[1]) * KV / T - (RG - XR[0]) * KR / T ** 2


def eq7_scale(T, RTG, VTG, ATG, RG, VG):
    return 12 * (abs(RTG) + abs(RG)) / T ** 2 + 6 * (abs(VTG) + abs(VG)) / abs(T) + abs(ATG)


def assert_le(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert np.all(a <= b), f"{a} > {b}"


# ---------------------------------------------------------------------------------------------
# Eqs 5-6 and the explicit special case
# ---------------------------------------------------------------------------------------------


def test_eqs_5_6_give_the_explicit_gains_at_the_reports_point():
    KR, KV = gains_from_period_damping(-math.pi / math.sqrt(3.0), math.sqrt(3.0) / 2.0)
    assert KR == pytest.approx(12.0, rel=1e-14)
    assert KV == pytest.approx(-6.0, rel=1e-14)
    pt, z = period_damping_from_gains(12.0, -6.0)
    assert pt == pytest.approx(-math.pi / math.sqrt(3.0), rel=1e-14)
    assert z == pytest.approx(math.sqrt(3.0) / 2.0, rel=1e-14)


@SETTINGS
@given(pt=fl(-20.0, -0.05), z=fl(0.0, 5.0))
def test_eqs_5_6_and_their_inverse(pt, z):
    KR, KV = gains_from_period_damping(pt, z)
    # Eq 4 associations: K_R/T^2 = omega_n^2, K_V/T = -2 zeta omega_n with omega_n = 2 pi/P
    assert KR == pytest.approx((2 * math.pi / pt) ** 2, rel=1e-13)
    assert KV == pytest.approx(-2 * z * 2 * math.pi / abs(pt), rel=1e-13, abs=1e-15)
    pt2, z2 = period_damping_from_gains(KR, KV)
    assert pt2 == pytest.approx(pt, rel=1e-12)
    assert z2 == pytest.approx(z, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("pt, z", [(0.5, 1.0), (0.0, 1.0), (-1.0, -0.1), (math.nan, 1.0)])
def test_eqs_5_6_outside_the_quadrant(pt, z):
    with pytest.raises(ValueError):
        gains_from_period_damping(pt, z)


@SETTINGS
@given(T=fl(-900.0, -2.0), RTG=vec(-5e3, 5e3), VTG=vec(-50, 50), ATG=vec(-4, 4), JTG=vec(-0.02, 0.02),
       STG=vec(-1e-3, 1e-3), RG=vec(-5e5, 5e5), VG=vec(-2000, 2000))
def test_implicit_with_12_and_minus_6_and_no_lead_is_the_explicit_command(T, RTG, VTG, ATG, JTG, STG, RG, VG):
    """The issue's proof: K_R = 12, K_V = -6, LEADTIME = 0 -> Eq 3 = Eq 7 = Eq 11 to round-off."""
    imp = implicit_guidance_equation(T, T, RTG, VTG, ATG, JTG, STG, RG, VG, 12.0, -6.0)
    exp = guidance_equation(T, T, RTG, VTG, ATG, RG, VG)
    assert_le(abs(np.subtract(imp, exp)), 1e-14 * eq7_scale(T, RTG, VTG, ATG, RG, VG))


@SETTINGS
@given(T=fl(-900.0, -3.0), lead=fl(0.0, 2.5), RTG=vec(-5e3, 5e3), VTG=vec(-50, 50), ATG=vec(-4, 4),
       JTG=vec(-0.02, 0.02), STG=vec(-1e-3, 1e-3), RG=vec(-5e5, 5e5), VG=vec(-2000, 2000))
def test_implicit_with_12_and_minus_6_and_a_lead_is_eq11(T, lead, RTG, VTG, ATG, JTG, STG, RG, VG):
    """With a lead time the implicit command (reference at TP, deviations propagated to TP by the
    dynamics of Eq 2) is Eq 11 for the explicit gains: the form that reduces to the flown equation."""
    TP = T + lead
    imp = implicit_guidance_equation(T, TP, RTG, VTG, ATG, JTG, STG, RG, VG, 12.0, -6.0)
    exp = guidance_equation(T, TP, RTG, VTG, ATG, RG, VG)
    # the J, S terms cancel only to round-off: include them in the scale
    sj = abs(JTG) * abs(T) + abs(STG) * T * T
    assert_le(abs(np.subtract(imp, exp)), 1e-13 * (eq7_scale(T, RTG, VTG, ATG, RG, VG) + sj))
    r = TP / T
    GR, GV = implicit_lead_gains(r, 12.0, -6.0)
    assert GR == pytest.approx(12.0 * (3 * r * r - 2 * r), rel=1e-12, abs=1e-12)
    assert GV == pytest.approx(-6.0 * (2 * r * r - r), rel=1e-12, abs=1e-12)


@SETTINGS
@given(T=fl(-900.0, -2.0), X=st.tuples(vec(-5e3, 5e3), vec(-50, 50), vec(-4, 4), vec(-0.02, 0.02),
                                       vec(-1e-3, 1e-3)).map(np.array),
       dR=vec(-3e3, 3e3), dV=vec(-50, 50), pt=fl(-5.0, -0.3), z=fl(0.0, 3.0))
def test_implicit_without_lead_is_eq2(T, X, dR, dV, pt, z):
    """Eq 3 (like terms combined) = Eq 2 (reference acceleration minus the two feedback terms)."""
    KR, KV = gains_from_period_damping(pt, z)
    XR = phi(T) @ X
    RG, VG = XR[0] + dR, XR[1] + dV
    ACG = implicit_guidance_equation(T, T, X[0], X[1], X[2], X[3], X[4], RG, VG, KR, KV)
    ref = eq2(T, X, RG, VG, KR, KV)
    scale = (abs(XR[2]) + (abs(VG) + abs(XR[1]) + abs(X[1]) + abs(X[2] * T) + abs(X[3] * T * T) + abs(X[4] * T ** 3))
             * abs(KV / T) + (abs(RG) + abs(XR[0]) + abs(X[0]) + abs(X[1] * T) + abs(X[2] * T * T)
                              + abs(X[3] * T ** 3) + abs(X[4] * T ** 4)) * KR / T ** 2 + abs(X[2]) + abs(X[3] * T)
             + abs(X[4] * T * T))
    assert_le(abs(ACG - ref), 1e-13 * scale)
    # on the reference (no deviation) the command is the reference acceleration, whatever the gains
    ACG0 = implicit_guidance_equation(T, T, X[0], X[1], X[2], X[3], X[4], XR[0], XR[1], KR, KV)
    assert_le(abs(ACG0 - XR[2]), 1e-13 * scale)


@pytest.mark.parametrize("KR, KV", [(12.0, -6.0), (39.48, -12.57), (39.48, -3.0), (30.25, -10.0), (4.0, -8.0)])
@pytest.mark.parametrize("r", [0.3, 0.8, 0.95, 0.999])
def test_lead_gains_propagate_the_deviation_dynamics_of_eq2(KR, KV, r):
    """G_R, G_V against a numerical integration of dR'' = -K_V dR'/T - K_R dR/T^2 from T to TP, with
    Eq 2 evaluated at TP: over-, under- and critically damped (30.25, -10: om2 = 0) cases."""
    T = -80.0
    TP = r * T
    for y0, v0 in ((1.0, 0.0), (0.0, 1.0), (3.0, -0.7)):
        sol = solve_ivp(lambda t, y: [y[1], -KV / t * y[1] - KR / t ** 2 * y[0]], (T, TP), [y0, v0], rtol=1e-12,
                        atol=1e-14)
        yT, vT = sol.y[0, -1], sol.y[1, -1]
        dA = -KR * yT / TP ** 2 - KV * vT / TP
        GR, GV = implicit_lead_gains(r, KR, KV)
        assert -GR * y0 / T ** 2 - GV * v0 / T == pytest.approx(dA, rel=1e-8, abs=1e-12)


def test_lead_gains_at_the_ends():
    assert implicit_lead_gains(1.0, 39.0, -12.0) == (39.0, -12.0)
    assert implicit_lead_gains(0.0, 39.0, -12.0) == (0.0, 0.0)  # TP clamped to 0: ATG
    RTG, VTG, ATG = XAPTG[0], XAPTG[1], XAPTG[2]
    ACG = implicit_guidance_equation(-2.0, 0.0, RTG, VTG, ATG, XAPTG[3], XAPTG[4], np.array([30.0, 1.0, -9.0]),
                                     np.array([-1.0, 0.2, 1.0]), 39.0, -12.0)
    np.testing.assert_allclose(ACG, ATG, rtol=0, atol=1e-15)


def test_reference_trajectory_is_eq1():
    for T in (-180.0, -73.0, -10.0, 0.0):
        R, V, A = reference_trajectory(T, *XAPTG)
        X = phi(T) @ XAPTG
        np.testing.assert_allclose(R, X[0], rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(V, X[1], rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(A, X[2], rtol=1e-13, atol=1e-12)


def test_target_arrays_of_four_rows_have_no_snap():
    TG4 = np.ascontiguousarray(XAPTG[:4])
    J, S = target_jerk_snap(TG4)
    np.testing.assert_array_equal(J, XAPTG[3])
    np.testing.assert_array_equal(S, np.zeros(3))
    J, S = target_jerk_snap(XAPTG)
    np.testing.assert_array_equal(S, XAPTG[4])


# ---------------------------------------------------------------------------------------------
# The alternate criterion for T
# ---------------------------------------------------------------------------------------------


def meaningful_roots(X, RGZ):
    """Real negative roots of the quartic with the reference moving downrange (f' > 0), np.roots."""
    S, J, A, V, R = X[4, 2], X[3, 2], X[2, 2], X[1, 2], X[0, 2]
    roots = np.roots([S / 24.0, J / 6.0, A / 2.0, V, R - RGZ])
    out = []
    for z in roots:
        if abs(z.imag) < 1e-7 * max(1.0, abs(z)) and z.real < 0.0:
            t = z.real
            if S * t ** 3 / 6 + J * t * t / 2 + A * t + V > 0.0:
                out.append(t)
    return out


def test_position_constraint_is_the_downrange_error_and_its_derivative():
    for T in (-170.0, -60.0, -11.0):
        f, fp = position_constraint(T, XAPTG[4, 2], XAPTG[3, 2], XAPTG[2, 2], XAPTG[1, 2], XAPTG[0, 2], -1234.0)
        X = phi(T) @ XAPTG
        assert f == pytest.approx(X[0, 2] + 1234.0, rel=1e-13)
        assert fp == pytest.approx(X[1, 2], rel=1e-13)


@SETTINGS
@given(T_true=fl(-180.0, -12.0), off=fl(-20.0, 20.0))
def test_alternate_T_zeros_the_downrange_error_at_the_meaningful_root(T_true, off):
    X = XAPTG
    RGZ = (phi(T_true) @ X)[0, 2]
    T0 = T_true + off
    T, ok, n = solve_T_position(T0, X[0, 2], X[1, 2], X[2, 2], X[3, 2], X[4, 2], RGZ, R695.PRECROOT, R695.MAXROOTITER)
    assert ok
    f, fp = position_constraint(T, X[4, 2], X[3, 2], X[2, 2], X[1, 2], X[0, 2], RGZ)
    # zero downrange position error (relative to the distance flown from the target point)
    assert abs(f) <= 1e-6 * (abs(RGZ) + 1.0)
    assert T < 0.0 and fp > 0.0
    roots = meaningful_roots(X, RGZ)
    best = min(roots, key=lambda r: abs(r - T0))
    assert T == pytest.approx(best, abs=1e-6 * max(1.0, abs(best)))
    assert T == pytest.approx(T_true, abs=1e-6 * abs(T_true))


def test_alternate_T_falls_back_when_newton_cannot_start():
    """Starting on the stationary point of the reference (f' = 0, Newton has no step) the bracketing
    fallback finds the meaningful root; with no root at all it fails (alarm 1406 in the pass)."""
    X = XAPTG
    S, J, A, V, R = X[4, 2], X[3, 2], X[2, 2], X[1, 2], X[0, 2]
    stat = [z.real for z in np.roots([S / 6, J / 2, A, V]) if abs(z.imag) < 1e-9 and -20 < z.real < 0][0]
    for T_true in (-15.0, -40.0):  # in the first scan window [2 T0 - 30, 0], and beyond it
        RGZ = (phi(T_true) @ X)[0, 2]
        T, ok, n = solve_T_position(stat, R, V, A, J, S, RGZ, R695.PRECROOT, R695.MAXROOTITER)
        assert ok and T == pytest.approx(T_true, abs=1e-6)
        assert n > R695.MAXROOTITER  # the fallback ran
    # beyond the reference's farthest downrange point there is no root
    fmax = (phi(stat) @ X)[0, 2]
    T, ok, _ = solve_T_position(-30.0, R, V, A, J, S, fmax + 50.0, R695.PRECROOT, R695.MAXROOTITER)
    assert not ok and T == -30.0


def test_alternate_T_skips_a_root_on_the_receding_branch():
    """Newton started just past the stationary point converges to the root where the reference
    recedes (f' < 0); the solver rejects it and returns the approaching root."""
    X = XAPTG
    S, J, A, V, R = X[4, 2], X[3, 2], X[2, 2], X[1, 2], X[0, 2]
    stat = [z.real for z in np.roots([S / 6, J / 2, A, V]) if abs(z.imag) < 1e-9 and -20 < z.real < 0][0]
    RGZ = (phi(stat) @ X)[0, 2] - 0.05  # just short of the farthest point: two roots around stat
    roots = meaningful_roots(X, RGZ)
    T, ok, _ = solve_T_position(stat + 0.5, R, V, A, J, S, RGZ, R695.PRECROOT, R695.MAXROOTITER)
    assert ok
    assert T < stat and T == pytest.approx(min(roots, key=lambda r: abs(r - stat)), abs=1e-6)


# ---------------------------------------------------------------------------------------------
# The guidance pass with the new switches
# ---------------------------------------------------------------------------------------------


def _pass_inputs(T_true=-120.0, dR=(40.0, 15.0, -300.0), dV=(-2.0, 0.5, 3.0)):
    X = phi(T_true) @ XAPTG
    RG = X[0] + np.array(dR)
    VG = X[1] + np.array(dV)
    LP = np.array([R_SITE, 0.0, 0.0])
    CGP = np.eye(3)
    RP = LP + RG  # CGP = I
    VP = VG + np.cross(WMOONP, RP)
    GP = -MU * RP / np.linalg.norm(RP) ** 3
    pitch = 0.5
    CBP = np.ascontiguousarray(np.array([[math.cos(pitch), 0.0, -math.sin(pitch)], [0.0, 1.0, 0.0],
                                         [math.sin(pitch), 0.0, math.cos(pitch)]]))
    return RP, VP, GP, CBP, LP, CGP


@pytest.mark.parametrize("K0", [R695, LUMINARY099])
@pytest.mark.parametrize("phase", [P63, P64])
def test_pass_with_implicit_12_minus_6_equals_the_flown_pass(K0, phase):
    RP, VP, GP, CBP, LP, CGP = _pass_inputs()
    TG = np.ascontiguousarray(XAPTG)
    flown = guidance_pass(100.0, RP, VP, GP, CBP, 9000.0, 0.0, 0.0, phase, TG, LP, 98.0, -125.0, CGP, WMOONP, K0)
    key = "BRAK" if phase == P63 else "APPR"
    K = K0._replace(**{f"GUIDMODE_{key}": 1.0})
    imp = guidance_pass(100.0, RP, VP, GP, CBP, 9000.0, 0.0, 0.0, phase, TG, LP, 98.0, -125.0, CGP, WMOONP, K)
    np.testing.assert_allclose(imp[0], flown[0], rtol=1e-12)  # AFCP
    assert imp[5] == flown[5]  # T: same criterion
    # a (4, 3) target array (no STG) still works for the flown pass
    four = guidance_pass(100.0, RP, VP, GP, CBP, 9000.0, 0.0, 0.0, phase, np.ascontiguousarray(TG[:4]), LP, 98.0,
                         -125.0, CGP, WMOONP, K0)
    np.testing.assert_array_equal(four[0], flown[0])


def test_pass_with_the_alternate_criterion_finds_the_reference_time():
    RP, VP, GP, CBP, LP, CGP = _pass_inputs(T_true=-120.0, dR=(40.0, 0.0, 0.0), dV=(0.0, 0.0, 0.0))
    K = R695._replace(TCRIT_APPR=1.0)
    # tOLD = t: no lunar-spin update of the site in this pass, T starts at -125 s
    out = guidance_pass(100.0, RP, VP, GP, CBP, 9000.0, 0.0, 0.0, P64, np.ascontiguousarray(XAPTG), LP, 100.0, -125.0,
                        CGP, WMOONP, K)
    # RG_Z is on the reference at -120 s
    assert out[5] == pytest.approx(-120.0, abs=1e-6)
    assert out[10] == 0


def test_pass_alarm_1406_when_no_root_exists():
    RP, VP, GP, CBP, LP, CGP = _pass_inputs(T_true=-60.0, dR=(0.0, 0.0, 5000.0))  # beyond the target point
    K = R695._replace(TCRIT_APPR=1.0)
    out = guidance_pass(100.0, RP, VP, GP, CBP, 9000.0, 0.0, 0.0, P64, np.ascontiguousarray(XAPTG), LP, 98.0, -62.0,
                        CGP, WMOONP, K)
    assert out[10] == ALARM_1406
    assert np.all(np.isnan(out[0]))
    assert out[5] == pytest.approx(-60.0)  # T stays at its starting estimate (-62 + 2 s)


def test_constants_default_to_the_flown_guidance():
    for K in (R695, LUMINARY099):
        assert (K.GUIDMODE_BRAK, K.GUIDMODE_APPR, K.TCRIT_BRAK, K.TCRIT_APPR) == (0.0, 0.0, 0.0, 0.0)
        assert (K.KR_BRAK, K.KV_BRAK, K.KR_APPR, K.KV_APPR) == (12.0, -6.0, 12.0, -6.0)


# ---------------------------------------------------------------------------------------------
# Scenario targets: the full quartic
# ---------------------------------------------------------------------------------------------


def test_scenario_targets_carry_the_full_quartic():
    from apollo_descent.sim.run import target_arrays
    from apollo_descent.sim.scenario import load_scenario

    a11 = load_scenario("apollo11")
    TGB, TGA, _ = target_arrays(a11)
    assert TGB.shape == (5, 3) and TGA.shape == (5, 3)
    # flown Apollo 11 load: JTG = (0, 0, JTG_Z), STG = 0
    np.testing.assert_array_equal(TGA[3], [0.0, 0.0, 0.00055099])
    np.testing.assert_array_equal(TGA[4], np.zeros(3))
    J = [float(x) for x in XAPTG[3]]
    S = [float(x) for x in XAPTG[4]]
    sc = load_scenario("r695", [f"targets.approach_JTG={J}", f"targets.approach_STG={S}"])
    TGB, TGA, _ = target_arrays(sc)
    np.testing.assert_array_equal(TGA[3], J)
    np.testing.assert_array_equal(TGA[4], S)
    np.testing.assert_array_equal(TGB[4], np.zeros(3))


def test_scenario_JTG_and_JTG_Z_must_agree(tmp_path):
    from apollo_descent.sim.scenario import load_scenario

    with pytest.raises(InputError, match="targets.approach_JTG: Z component"):
        load_scenario("r695", ["targets.approach_JTG=[0.0, 0.0, 0.5]"])
    # JTG alone gives JTG_Z
    f = tmp_path / "t.toml"
    f.write_text("constants = 'r695'\n[targets]\nset = 'custom'\nbraking_RTG = [0, 0, -3000]\n"
                 "braking_VTG = [-40, 0, -20]\nbraking_ATG = [0, 0, -3]\nbraking_JTG = [0.001, 0, -0.004]\n"
                 "approach_RTG = [17, 0, -6]\napproach_VTG = [-1.6, 0, -0.4]\napproach_ATG = [0, 0, -0.2]\n"
                 "approach_JTG_Z = -0.0024\n[ignition]\nRBRIG_X = -41574.9\nRBRIG_Z = -441547.8\nVBRIG = 1691.2\n"
                 "K_X = -0.33\nK_Y = -1.9e-6\nK_V = -440.0\n")
    sc = load_scenario(str(f))
    assert sc["targets.braking_JTG_Z"] == -0.004
    assert sc["targets.approach_STG"] is None
    with pytest.raises(InputError, match=r"targets.braking_STG\[1\]"):
        load_scenario(str(f), ["targets.braking_STG=[0, 'x', 0]"])


def test_targets_file_with_the_full_quartic(tmp_path):
    """What ``fly --targets`` reads once the ground program writes braking_/approach_JTG and _STG."""
    from apollo_descent.sim.run import target_arrays
    from apollo_descent.sim.scenario import load_scenario

    f = tmp_path / "targets.toml"
    J, S = [float(x) for x in XAPTG[3]], [float(x) for x in XAPTG[4]]
    f.write_text(f"[targets]\napproach_JTG = {J}\napproach_STG = {S}\napproach_JTG_Z = {J[2]!r}\n"
                 "braking_STG = [-9.0e-05, 0.0, -8.3e-06]\n")
    sc = load_scenario("r695", targets=str(f))
    TGB, TGA, _ = target_arrays(sc)
    np.testing.assert_array_equal(TGA, XAPTG)
    np.testing.assert_array_equal(TGB[4], [-9.0e-05, 0.0, -8.3e-06])
    np.testing.assert_array_equal(TGB[3], [0.0, 0.0, sc["targets.braking_JTG_Z"]])
