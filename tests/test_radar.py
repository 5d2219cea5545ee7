"""Landing radar (Electronics 1967) and its use by the LGC navigation (docs/equations.md#landing-radar, #r12)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apollo_descent.lgc.constants import LUMINARY099, R695
from apollo_descent.lgc.navigation import (
    lr_altitude_update,
    lr_beams_nb,
    lr_velocity_update,
    lr_velocity_weight,
    terrain_model_dh,
)
from apollo_descent.lr_geometry import antenna_to_body, beams_antenna
from apollo_descent.world.radar import (
    LAMBDA_BEAM,
    LAMBDA_V,
    XI,
    converter,
    dopplers,
    slant_range,
    velocity_counts,
)

# the table of docs/equations.md#landing-radar (L210 CONTROLLED_CONSTANTS), NB axes
POS1 = {"HBEAM": (-0.7147169, -0.0731087, -0.6955824), "VX": (0.9135455, 0.0425156, 0.4045085),
        "VY": (0.0, 0.9945219, -0.1045285), "VZ": (-0.4067366, 0.0954915, 0.9085410)}
POS2 = {"HBEAM": (-0.9374036, -0.0364015, -0.3463371), "VX": (1.0, 0.0, 0.0),
        "VY": (0.0, 0.9945219, -0.1045285), "VZ": (0.0, 0.1045285, 0.9945219)}


@pytest.mark.parametrize("pos2, table", [(False, POS1), (True, POS2)])
def test_beam_vectors_match_spec_table(pos2, table):
    B = lr_beams_nb(pos2, R695)
    for row, key in enumerate(("HBEAM", "VX", "VY", "VZ")):
        assert np.allclose(B[row], table[key], atol=1e-6), key


def test_altimeter_beam_bisects_beams_1_and_2():
    """xi = 20.38 deg puts the bisector of beams 1, 2 along the altimeter beam (equations.md#landing-radar), which
    is what lets K(D1 + D2) cancel the altimeter Doppler."""
    B = beams_antenna(LAMBDA_BEAM, XI)
    bis = (B[0] + B[1]) / np.linalg.norm(B[0] + B[1])
    assert np.allclose(bis, B[3], atol=1e-12)
    # LSB_X / LSB_Z = 2 tan(xi) (the evidence of docs/equations.md#landing-radar)
    assert 0.643966 / 0.866807 == pytest.approx(2 * math.tan(XI), rel=2e-4)


def test_converter_recovers_antenna_velocity():
    V_A = np.array([-362.0, 16.0, 311.0])  # equations.md#landing-radar: (-1190, -55, 1020) ft/s
    D = dopplers(V_A, LAMBDA_BEAM, XI, LAMBDA_V)
    assert np.allclose(converter(D, LAMBDA_BEAM, XI, LAMBDA_V), V_A, atol=1e-9)
    # Eq (1) of the article, written out
    vxa = -LAMBDA_V / (2 * math.cos(LAMBDA_BEAM) * math.cos(XI)) * (D[0] + D[2]) / 2
    assert vxa == pytest.approx(V_A[0], abs=1e-9)


def test_counts_and_signed_scales():
    """The X count is reversed; the LGC's negative VXSCAL undoes it (docs/equations.md#r12-velocity)."""
    V_A = np.array([-50.0, 10.0, 120.0])
    c = np.asarray(velocity_counts(V_A)) - 12288.0
    assert c[0] > 0 and c[1] > 0 and c[2] > 0
    back = c * np.array([LUMINARY099.VXSCAL, LUMINARY099.VYSCAL, LUMINARY099.VZSCAL])
    assert np.allclose(back, V_A, atol=0.2)  # within one count


def test_altitude_weights_spec_typical_values():
    R = np.array([1735418.0, 0.0, 0.0])
    HB = np.array([-1.0, 0.0, 0.0])  # beam straight down (body = platform)
    expect = {12000.0: 0.074, 3048.0: 0.280, 1000.0: 0.327, 100.0: 0.348}
    for h, w in expect.items():
        RP = R + np.array([h, 0.0, 0.0])
        counts = h / LUMINARY099.HSCAL
        _, dH, acc, W, hm = lr_altitude_update(RP, counts, HB, np.eye(3), R[0], False, True, 0.0, LUMINARY099)
        assert W == pytest.approx(w, abs=6e-4)
        assert abs(dH) < 1e-6 and acc


def test_velocity_weights_spec_typical_values():
    K = LUMINARY099
    assert lr_velocity_weight(0, 400.0, False, K) == pytest.approx(0.103, abs=6e-4)
    assert lr_velocity_weight(1, 100.0, False, K) == pytest.approx(0.251, abs=6e-4)
    assert lr_velocity_weight(2, 50.0, False, K) == pytest.approx(0.2)
    assert lr_velocity_weight(2, 50.0, True, K) == pytest.approx(0.1)
    assert lr_velocity_weight(0, 700.0, False, K) == 0.0


def test_altitude_update_moves_state_toward_radar():
    R = np.array([1735418.0 + 2000.0, 0.0, 0.0])
    HB = np.array([-1.0, 0.0, 0.0])
    counts = 2100.0 / LUMINARY099.HSCAL  # radar says 100 m higher
    RP, dH, acc, W, _ = lr_altitude_update(R, counts, HB, np.eye(3), 1735418.0, True, True, 0.0, LUMINARY099)
    assert acc and dH == pytest.approx(100.0, abs=0.01)
    assert RP[0] - R[0] == pytest.approx(W * 100.0, rel=1e-9)
    # not permitted (V58): displayed, but no update
    RP2, dH2, acc2, _, _ = lr_altitude_update(R, counts, HB, np.eye(3), 1735418.0, True, False, 0.0, LUMINARY099)
    assert np.array_equal(RP2, R) and dH2 == pytest.approx(100.0, abs=0.01)


@pytest.mark.parametrize("K", [LUMINARY099, R695])
def test_reasonableness_rejects_500m_spike_after_high_gate(K):
    """At 1500 m the test allows DELQFIX + H/8 = 248 m (L099) or DELQFIX + H/4 = 436 m (L210)."""
    R = np.array([1735418.0 + 1500.0, 0.0, 0.0])
    HB = np.array([-1.0, 0.0, 0.0])
    spike = (1500.0 + 500.0) / K.HSCAL
    RP, dH, acc, _, _ = lr_altitude_update(R, spike, HB, np.eye(3), 1735418.0, True, True, 0.0, K)
    assert not acc and np.array_equal(RP, R)
    # before high gate the test is not armed
    RP, dH, acc, _, _ = lr_altitude_update(R, spike, HB, np.eye(3), 1735418.0, False, True, 0.0, K)
    assert acc and RP[0] > R[0]


def test_velocity_update_and_test():
    K = LUMINARY099
    V = np.array([-40.0, 0.0, 150.0])
    beam = np.array([0.0, 0.0, 1.0])
    # the radar reads 1 m/s more along +Z: five samples summed, in counts of VZSCAL
    meas = 5 * (151.0 / K.VZSCAL)
    Vn, dV, acc, W = lr_velocity_update(V, V, meas, 2, beam, False, True, K)
    assert acc and dV == pytest.approx(1.0, abs=1e-9)
    assert Vn[2] - V[2] == pytest.approx(W * 1.0)
    wild = 5 * (180.0 / K.VZSCAL)  # 30 m/s off: beyond 2.286 + |V|/8 = 21.7 m/s
    Vn, dV, acc, W = lr_velocity_update(V, V, wild, 2, beam, False, True, K)
    assert not acc and np.array_equal(Vn, V)


def test_slant_range_flat_and_terrain():
    R_SITE = 1735418.0
    S = np.array([R_SITE, 0.0, 0.0])
    NORB = np.array([0.0, -1.0, 0.0])
    R = np.array([R_SITE + 1000.0, 0.0, -500.0])
    u = np.array([-math.cos(0.3), 0.0, math.sin(0.3)])
    s0 = slant_range(R, u, R_SITE, S, NORB, np.zeros(0), np.zeros(0))
    # sphere: |R + s u| = R_SITE
    assert np.linalg.norm(R + s0 * u) == pytest.approx(R_SITE, abs=1e-6)
    assert s0 == pytest.approx(1000.0 / math.cos(0.3), rel=1e-3)
    XS, HS = np.array([-2000.0, 0.0]), np.array([-100.0, -100.0])  # 100 m lower terrain
    s1 = slant_range(R, u, R_SITE, S, NORB, XS, HS)
    assert s1 - s0 == pytest.approx(100.0 / math.cos(0.3), rel=1e-2)
    assert slant_range(R, -u, R_SITE, S, NORB, XS, HS) < 0  # pointing at the sky


def test_terrain_model_matches_profile():
    XS = np.array([-8000.0, -5000.0, -2000.0, -1000.0, 0.0])
    HS = np.array([-156.0, -100.0, -40.0, -10.0, 0.0])
    ABSC, SLOPE = XS[:-1], np.diff(HS) / np.diff(XS)
    for x in (-9000.0, -6000.0, -1500.0, -10.0, 50.0):
        assert terrain_model_dh(x, ABSC, SLOPE) == pytest.approx(float(np.interp(x, XS, HS)), abs=1e-9)


def test_antenna_to_body_orthonormal():
    M = antenna_to_body(math.radians(6.0), math.radians(24.0))
    assert np.allclose(M @ M.T, np.eye(3), atol=1e-12)
