"""Property tests of ATT, THROT and the P66 channels (hypothesis).

Each property is a statement of R-695 (docs/equations.md#fig-12 to #fig-18): ATT never commands the
middle gimbal beyond 70 deg nor more than 20 deg per 2 s about any of its three orthogonal limiting
axes; the commanded body frame is orthogonal with near-unit rows; THROT never leaves the thrust
steady inside the forbidden band; the filter stays within its limits; the ROD code form equals the
R-695 form; the P66 tilt limit holds per axis.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from apollo_descent.lgc.attitude import att, commanded_body, gimbal_angles, gimbal_matrix, modsub
from apollo_descent.lgc.constants import LUMINARY099, R695
from apollo_descent.lgc.terminal import p66_horizontal, rod_code_form, rod_pass

sys.path.insert(0, str(Path(__file__).parent))
from test_throttle import FLOOR, DecaDps, fly_throt  # noqa: E402  (the test plant)

DEG = math.pi / 180.0
EPS = 1e-12
# compiled first calls take seconds: no deadline
SETTINGS = settings(max_examples=200, deadline=None)

angle = st.floats(-math.pi, math.pi)
middle = st.floats(-70.0 * DEG, 70.0 * DEG)
offset = st.floats(-0.129, 0.129)


@st.composite
def unit_vectors(draw):
    v = np.array([draw(st.floats(-1.0, 1.0)) for _ in range(3)])
    n = np.linalg.norm(v)
    if n < 1e-3:
        v, n = np.array([1.0, 0.0, 0.0]), 1.0
    return v / n


@SETTINGS
@given(
    UNFCP=unit_vectors(),
    UNWCP=unit_vectors(),
    FLAG=st.sampled_from([0, 1]),
    body=st.tuples(angle, angle, st.floats(-89.0 * DEG, 89.0 * DEG)),
    thetaRB=st.tuples(angle, angle, middle),
    UNFRB=st.tuples(offset, offset),
    AFP=unit_vectors(),
    alpha=st.tuples(*[st.floats(0.005, 0.5)] * 3),
)
def test_att_limits(UNFCP, UNWCP, FLAG, body, thetaRB, UNFRB, AFP, alpha):
    K = R695
    thetaRB = np.array(thetaRB)
    CBP = gimbal_matrix(*body)
    dG, omega, lag, thetaCG, alarm, FLAGo, Y, Z = att(
        UNFCP, UNWCP, FLAG, CBP, thetaRB, UNFRB[0], UNFRB[1], 1.6 * AFP, np.array(alpha), K
    )
    assert np.all(np.isfinite(dG)) and np.all(np.isfinite(omega)) and np.all(np.isfinite(lag))
    # middle gimbal: commanded within 70 deg, and the new reference stays within 70 deg
    assert abs(thetaCG[2]) <= K.GIMBAL_LIMIT + EPS
    assert abs(thetaRB[2] + dG[2]) <= K.GIMBAL_LIMIT + EPS
    # 20 deg per 2 s about XCB, Y' and Z' (15.24-15.28)
    s, c = math.sin(thetaRB[2]), math.cos(thetaRB[2])
    dATT = (dG[0] + s * dG[1], c * dG[1], dG[2])
    assert max(abs(x) for x in dATT) <= K.DAMAX + EPS
    assert np.linalg.norm(omega) <= math.sqrt(3.0) * K.DAMAX / 2.0 + EPS  # 17.3 deg/s
    assert np.all(np.abs(lag) <= K.DELERLIM + EPS)
    # FLAG only ever cleared; FLAG = 0 => no rotation about X
    assert FLAGo <= FLAG
    if FLAGo == 0:
        assert abs(dATT[0]) <= EPS and abs(omega[0]) <= EPS
    assert abs(Y) <= K.UNFVLIM and abs(Z) <= K.UNFVLIM
    assert abs(Y - UNFRB[0]) <= K.DUNFVLIM + EPS and abs(Z - UNFRB[1]) <= K.DUNFVLIM + EPS
    assert alarm in (0, 1)


@SETTINGS
@given(body=st.tuples(angle, angle, middle), UNFRB=st.tuples(offset, offset),
       wtilt=st.floats(16.0 * DEG, 164.0 * DEG), wroll=angle)
def test_commanded_body_orthonormal(body, UNFRB, wtilt, wroll):
    C = gimbal_matrix(*body)
    UNFCP = C[0].copy()
    # a window command anywhere outside the 15 deg cones about the thrust axis
    UNWCP = math.cos(wtilt) * C[0] + math.sin(wtilt) * (math.cos(wroll) * C[2] + math.sin(wroll) * C[1])
    fy, fz = UNFRB
    CCBP = commanded_body(UNFCP, UNWCP, fy, fz)
    # orthogonal to rounding
    assert abs(CCBP[0] @ CCBP[1]) < 1e-9 and abs(CCBP[0] @ CCBP[2]) < 1e-9
    assert abs(CCBP[1] @ CCBP[2]) < 1e-9
    assert np.linalg.det(CCBP) > 0.0
    # row X unit; rows Y, Z not unitised (15.14-15.15): length 1 - O(UNFRB_Z^2), >= cos 129 mr
    assert abs(np.linalg.norm(CCBP[0]) - 1.0) < 1e-9
    ny = math.sqrt(1.0 - fz * fz / (1.0 + fy * fy + fz * fz))
    for r in (1, 2):
        assert abs(np.linalg.norm(CCBP[r]) - ny) < 1e-9
        assert 1.0 - np.linalg.norm(CCBP[r]) <= 1.0 - math.sqrt(1.0 - 0.129**2) + 1e-9
    # the gimbal angles of the non-unit matrix equal those of its row-normalised version
    N = CCBP / np.linalg.norm(CCBP, axis=1)[:, None]
    for a, b in zip(gimbal_angles(CCBP), gimbal_angles(N), strict=True):
        assert abs(modsub(a, b)) < 1e-9


@SETTINGS
@given(X=angle, Y=angle, Z=st.floats(-89.9 * DEG, 89.9 * DEG))
def test_gimbal_round_trip_property(X, Y, Z):
    Xr, Yr, Zr = gimbal_angles(gimbal_matrix(X, Y, Z))
    assert abs(modsub(Xr, X)) < 1e-9 and abs(modsub(Yr, Y)) < 1e-9 and abs(Zr - Z) < 1e-12


@settings(max_examples=60, deadline=None)
@given(
    K=st.sampled_from([R695, LUMINARY099]),
    FCcmd=st.floats(65.0, 93.0),
    start=st.sampled_from(["throttle_up", "throttling", "at_max"]),
    F0=st.floats(FLOOR + 0.5, 65.0),
    tau=st.sampled_from([0.0, None]),
    MASS=st.floats(7000.0, 15000.0),
)
def test_throt_never_steady_in_forbidden_band(K, FCcmd, start, F0, tau, MASS):
    """A constant command in 65-93 %: the thrust ends at FMAX or at <= HIGHCRIT, never between.

    A transient through the band is possible in one case only: a command at or below HIGHCRIT
    straight after throttle-up. FCOLD = 0 then gives policy 2, which does not unwind the DECA count
    held above the mechanical stop (FSAT - FMAX), so the first step down lands that much high and
    the next passes correct it (65 % after throttle-up: 70.8, 66.8, 65.2, 65.06, 65.0 %). The LGC
    never meets it (the first guided command is at maximum thrust); it is not a steady state.
    """
    F0 = min(F0, K.HIGHCRIT)
    if start == "throttle_up":
        eng = DecaDps(K, FLOOR, tau=tau)
        FCOLD, pre = 0.0, 4096.0
    elif start == "throttling":
        eng = DecaDps(K, F0, tau=tau)
        FCOLD, pre = F0, None
    else:
        eng = DecaDps(K, K.FMAX, tau=tau)
        eng.C = eng.cmax
        FCOLD, pre = K.FMAX, None
    out = fly_throt(K, [FCcmd] * 10, eng, FCOLD, 0.0, pre_pulses=pre, MASS=MASS, dt=0.02)
    tol = 0.05
    # band edges with margins: the DPS lag tail of a policy-1 step may leave the thrust a few
    # tenths below the stop; with the lag-free engine (tau = 0, THROT still assumes THROTLAG) a
    # large step inside the permitted region overshoots its target by ~0.1 % for one pass
    in_band = [K.HIGHCRIT + 0.3 < o["F_next"] < K.FMAX - 0.5 for o in out]
    assert not any(in_band[-4:])  # never steady in the band
    if any(in_band):
        assert FCcmd <= K.HIGHCRIT + 1e-9 and start == "throttle_up"
    F = out[-1]["F_next"]
    if abs(FCcmd - K.HIGHCRIT) < 1e-9:  # at HIGHCRIT itself the m/s^2 round trip may tip it
        assert abs(F - K.FMAX) < tol or abs(F - FCcmd) < tol
    elif FCcmd > K.HIGHCRIT or start == "at_max":
        assert abs(F - K.FMAX) < tol
    else:
        assert abs(F - FCcmd) < tol
    assert all(o["policy"] in (1, 2, 4) for o in out)


@SETTINGS
@given(
    absAF=st.floats(0.3, 6.0), dF=st.floats(-5000.0, 5000.0), MASS=st.floats(6000.0, 9000.0),
    theta=st.floats(0.0, 30.0 * DEG), HDOT=st.floats(-6.0, 3.0), VDG=st.floats(-5.0, 1.0),
    NROD=st.integers(-4, 4), K=st.sampled_from([R695, LUMINARY099]),
)
def test_rod_code_form_identity(absAF, dF, MASS, theta, HDOT, VDG, NROD, K):
    g = 1.62292
    c = math.cos(theta)
    a1, v1 = rod_pass(absAF * c, -g, dF, MASS, c, HDOT, VDG, NROD, K)
    a2, v2 = rod_code_form(absAF, g, dF, MASS, c, HDOT, VDG, NROD, K)
    assert abs(a1 - a2) <= 1e-12 * max(1.0, abs(a2))
    assert v1 == v2
    assert K.FMIN66 / MASS - EPS <= a1 <= K.FMAX66 / MASS + EPS


@SETTINGS
@given(V=st.tuples(*[st.floats(-20.0, 20.0)] * 3), prev=st.tuples(*[st.floats(-1.0, 1.0)] * 3))
def test_p66_tilt_limit(V, prev):
    K = R695
    AFCP, UNFCP = p66_horizontal(np.array(V), np.zeros(3), np.array(prev), K)
    assert AFCP[0] == K.GHZ
    assert abs(AFCP[1]) <= K.AHZLIM and abs(AFCP[2]) <= K.AHZLIM
    tilt = math.acos(UNFCP[0])
    assert tilt <= math.atan(math.sqrt(2.0) * math.tan(20.0 * DEG)) + EPS
    assert abs(np.linalg.norm(UNFCP) - 1.0) < 1e-12
