"""P66 horizontal (Fig 12), P66 ROD (Fig 13) and P65 (docs/equations.md#fig-12, #fig-13,
#p65)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apollo_descent.lgc.constants import LUMINARY099, R695
from apollo_descent.lgc.terminal import p65_velocity_nulling, p66_horizontal, rod_code_form, rod_pass

DEG = math.pi / 180.0
G = 1.62292  # m/s^2, lunar gravity magnitude used by the plant
MASS = 7300.0  # kg, hover mass at P66 (docs/equations.md#fig-13)
CLICK = 0.3048  # m/s


def simulate_rod(K, clicks, L_plant, T=1.0, cos_theta=1.0, v0=0.0):
    """The discrete ROD loop of docs/equations.md#fig-13 with rod_pass as the controller and an ideal plant.

    Plant: the total vertical acceleration a_k commanded at sample k acts from t_k + L to
    t_{k+1} + L, so v_{k+1} = v_k + L a_{k-1} + (T - L) a_k. The controller sees the interval
    average of the measured thrust acceleration and THROT's δFA for the part of the last change
    the average missed (the value THROT gives when its LAG estimate equals L). ``clicks[k]`` is
    NROD at sample k. Returns the velocities v_0, v_1, ... and the references VDG_X.
    """
    v = v0
    a_prev = 0.0  # a_{k-1}: total vertical acceleration (hover)
    a_prev2 = 0.0  # a_{k-2}
    VDG = v0
    vs, vdgs = [v], []
    for NROD in clicks:
        avg_total = (L_plant * a_prev2 + (T - L_plant) * a_prev) / T
        AFP_X = avg_total + G  # vertical component of the interval-average thrust acceleration
        dFA = MASS * (a_prev - avg_total) / cos_theta  # N
        AFC, VDG = rod_pass(AFP_X, -G, dFA, MASS, cos_theta, v, VDG, NROD, K)
        a = AFC * cos_theta - G
        v = v + L_plant * a_prev + (T - L_plant) * a
        a_prev2, a_prev = a_prev, a
        vs.append(v)
        vdgs.append(VDG)
    return np.array(vs), np.array(vdgs)


# ---- ROD (item 1, 2) ------------------------------------------------------------------------------


@pytest.mark.parametrize("cos_theta", [1.0, math.cos(15.0 * DEG)])
def test_rod_step_response_r695(cos_theta):
    v, _ = simulate_rod(R695, [1] + [0] * 7, L_plant=0.35, cos_theta=cos_theta)
    resp = v / CLICK
    assert resp[:6] == pytest.approx([0.0, 0.433, 0.811, 0.937, 0.979, 0.993], abs=0.0007)
    assert np.all(np.diff(resp) > 0.0) and resp.max() < 1.0  # no overshoot
    # error shrinks by the pole 1/3 per sample after the first (the other pole is 0)
    err = 1.0 - resp
    assert err[3:] / err[2:-1] == pytest.approx(np.full(len(err) - 3, 1.0 / 3.0), rel=1e-9)


def test_rod_step_response_apollo11():
    v, _ = simulate_rod(LUMINARY099, [1] + [0] * 5, L_plant=0.62)
    assert (v / CLICK)[:4] == pytest.approx([0.0, 0.253, 0.751, 0.917], abs=0.0007)


def test_rod_without_lag_compensation_overshoots():
    v, _ = simulate_rod(R695._replace(LAGROD=0.0), [1] + [0] * 10, L_plant=0.35)
    assert (v / CLICK).max() == pytest.approx(1.08, abs=0.01)


def test_rod_poles_and_zero():
    """For any click sequence: τ v_{k+2} + (T - τ) v_{k+1} = (T - L) vd_{k+1} + L vd_k, i.e.
    H(z) = ((T - L) z + L) / (z (τ z + T - τ)): zero -L/(T - L) = -0.538, poles 0 and 1/3."""
    T, L, tau = 1.0, 0.35, 1.5
    clicks = [1, 0, -2, 3, 0, 0, 1, -1, 0, 0, 2, 0]
    v, vdg = simulate_rod(R695, clicks, L_plant=L)
    for k in range(len(clicks) - 1):
        lhs = tau * v[k + 2] + (T - tau) * v[k + 1]
        rhs = (T - L) * vdg[k + 1] + L * vdg[k]
        assert lhs == pytest.approx(rhs, abs=1e-12)
    assert -L / (T - L) == pytest.approx(-0.538, abs=5e-4)
    assert (tau - T) / tau == pytest.approx(1.0 / 3.0)


def test_rod_click_increment():
    _, VDG = rod_pass(G, -G, 0.0, MASS, 1.0, -1.0, -1.0, 1, R695)
    assert VDG == pytest.approx(-1.0 + 0.3048, abs=1e-15)
    _, VDG = rod_pass(G, -G, 0.0, MASS, 1.0, -1.0, -1.0, -3, LUMINARY099)
    assert VDG == pytest.approx(-1.0 - 0.9144, abs=1e-15)


def test_rod_hover_command():
    # at the reference, steady hover, tilted 10 deg: thrust acceleration g/cos, ~25 % rated
    c = math.cos(10.0 * DEG)
    AFC, VDG = rod_pass(G / c * c, -G, 0.0, MASS, c, -1.0, -1.0, 0, R695)
    assert AFC == pytest.approx(G / c, rel=1e-12)
    assert 100.0 * MASS * AFC / 46706.0 == pytest.approx(25.75, abs=0.01)


def test_rod_thrust_limits():
    K = R695
    AFC, _ = rod_pass(G, -G, 0.0, MASS, 1.0, -10.0, 0.0, 0, K)  # 10 m/s too fast down
    assert AFC == pytest.approx(0.65 * 46706.0 / MASS, rel=1e-12)
    AFC, _ = rod_pass(G, -G, 0.0, MASS, 1.0, 10.0, 0.0, 0, K)  # 10 m/s too fast up
    assert AFC == pytest.approx(0.11 * 46706.0 / MASS, rel=1e-12)
    AFC, _ = rod_pass(G, -G, 0.0, MASS, 1.0, -10.0, 0.0, 0, LUMINARY099)
    assert AFC == pytest.approx(28023.8 / MASS, rel=1e-12)


def test_rod_code_form_identity_worked_case():
    K = R695
    c = math.cos(12.0 * DEG)
    absAF, dF, HDOT, VDG = 2.1, 350.0, -0.9, -0.6
    AFC, VDGn = rod_pass(absAF * c, -G, dF, MASS, c, HDOT, VDG, 1, K)
    AFC2, VDG2 = rod_code_form(absAF, G, dF, MASS, c, HDOT, VDG, 1, K)
    # by hand, the flown-code expression with VDG after the click
    v = VDG + 0.3048
    hand = ((v - HDOT) / 1.5 + G) / c + (0.35 / 1.5) * (G / c - dF / MASS - absAF)
    assert AFC == pytest.approx(hand, rel=1e-14) and AFC2 == pytest.approx(hand, rel=1e-14)
    assert VDGn == VDG2 == pytest.approx(v)


# ---- P66 horizontal (items 3, 4) ------------------------------------------------------------------


def test_p66_first_pass_values():
    K = R695
    VP = np.array([-1.0, 0.5, -0.8])
    VMOONP = np.array([0.0, 0.1, 0.2])
    AFCP_prev = np.array([1.7, 0.2, -0.1])  # last P64 command
    AFCP, UNFCP = p66_horizontal(VP, VMOONP, AFCP_prev, K)
    assert AFCP[0] == 1.62292
    assert AFCP[1] == pytest.approx(-(0.5 - 0.1) / 5.0 - 0.4 * 0.2, abs=1e-15)  # -0.16
    assert AFCP[2] == pytest.approx(-(-0.8 - 0.2) / 5.0 - 0.4 * -0.1, abs=1e-15)  # +0.24
    assert UNFCP == pytest.approx(AFCP / np.linalg.norm(AFCP), abs=1e-15)


def test_p66_tilt_saturation_per_axis():
    K = R695
    assert K.AHZLIM == pytest.approx(0.5907, abs=1e-4)
    AFCP, UNFCP = p66_horizontal(np.array([0.0, 8.0, 0.0]), np.zeros(3), np.array([G, 0.0, 0.0]), K)
    assert AFCP[1] == pytest.approx(-K.AHZLIM) and AFCP[2] == 0.0
    assert math.degrees(math.acos(UNFCP[0])) == pytest.approx(20.0, abs=1e-9)
    AFCP, UNFCP = p66_horizontal(np.array([0.0, -8.0, 6.0]), np.zeros(3), np.array([G, 0.0, 0.0]), K)
    assert AFCP[1] == pytest.approx(K.AHZLIM) and AFCP[2] == pytest.approx(-K.AHZLIM)
    tilt = math.degrees(math.acos(UNFCP[0]))
    assert tilt == pytest.approx(math.degrees(math.atan(math.sqrt(2.0) * math.tan(20.0 * DEG))))
    assert tilt == pytest.approx(27.2, abs=0.05)
    # the pad-loaded value 0.5722 m/s^2 (19.4 deg), if a constant set chooses it
    AFCP, UNFCP = p66_horizontal(np.array([0.0, 8.0, 0.0]), np.zeros(3), np.zeros(3),
                                 K._replace(AHZLIM=0.5722))
    assert math.degrees(math.acos(UNFCP[0])) == pytest.approx(19.4, abs=0.05)


def test_p66_steady_gain():
    K = R695
    dv = np.array([0.0, 0.7, -0.35])  # constant velocity error (LM minus surface)
    AFCP = np.array([G, 0.0, 0.0])
    for _ in range(60):
        AFCP, _ = p66_horizontal(dv, np.zeros(3), AFCP, K)
    assert AFCP[1] == pytest.approx(-0.7 / 7.0, rel=1e-9)  # -Δv/(τ(1+Q)) = -Δv/7 s
    assert AFCP[2] == pytest.approx(0.35 / 7.0, rel=1e-9)


def test_p66_discrete_decay():
    """The model of docs/equations.md#fig-12: realised acceleration over a 2 s pass = mean of old and new commands."""
    K = R695
    V = np.array([-1.0, 1.0, 1.0])
    AFCP = np.array([G, 0.0, 0.0])
    hist = [V[1]]
    for _ in range(12):
        AFCP_new = np.asarray(p66_horizontal(V, np.zeros(3), AFCP, K)[0])
        V = V + 2.0 * 0.5 * (AFCP + AFCP_new) * np.array([0.0, 1.0, 1.0])
        AFCP = AFCP_new
        assert V[1] == pytest.approx(V[2], abs=1e-15)  # identical in Y and Z
        hist.append(V[1])
    hist = np.array(hist)
    assert hist[:5] == pytest.approx([1.0, 0.80, 0.52, 0.368, 0.2512], abs=1e-9)
    assert np.all(hist > 0.0)  # no sign reversal
    assert hist[-1] / hist[-2] == pytest.approx(0.2 + math.sqrt(0.24), abs=1e-3)  # 0.690
    assert 0.2 + math.sqrt(0.24) == pytest.approx(0.690, abs=5e-4)


# ---- P65 (docs/equations.md#p65) -------------------------------------------------------------------


def test_p65_velocity_nulling():
    ACG = p65_velocity_nulling(np.array([-2.0, 0.5, -1.5]), LUMINARY099)
    assert ACG == pytest.approx([(-0.9144 + 2.0) / 10.0, -0.05, 0.15], abs=1e-15)
