"""The truth step (world/dynamics.py) and the antenna drive (world/radar.py), called directly:
free fall against the closed-form conic, mass flow and PIPA accumulation against hand
calculations, the propellant and low-level events, the slew to position 2."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apollo_descent import api
from apollo_descent.sim.run import plant_params, radar_params
from apollo_descent.units import F_RATED, MU_MOON
from apollo_descent.world import dynamics as wd
from apollo_descent.world import radar as wr

SC = api.load_scenario("apollo11")
P0 = plant_params(SC)
H = P0.DT_SUB


def _world(mass=15000.0, prop=8000.0, F=0.0, engine=False):
    W = wd.new_world(mass, prop)
    W[wd.W_F] = F
    W[wd.W_ENGINE_ON] = 1.0 if engine else 0.0
    return W


def _step(W, R, V, P=P0, uT=(1.0, 0.0, 0.0), sf=0.0, bias=(0.0, 0.0, 0.0), n=1):
    PIPA = np.zeros((3, 3))
    wd.gravity_factor(W, R, P.MU)
    evts = 0
    for _ in range(n):
        evts |= wd.truth_substep(W, R, V, np.zeros(3), np.array(uT), np.eye(3), np.eye(3), True, PIPA, 1, 2,
                                 np.array(bias), sf, P, H, math.exp(-H / P.ENG_TAU))
    return PIPA, evts


def test_free_fall_follows_the_conic():
    """Engine off: 2000 leapfrog substeps of 0.05 s (100 s) stay within 0.5 m of the Kepler orbit."""
    from apollo_descent.lgc.ignition import kepler

    R0 = np.array([1738e3 + 15000.0, 0.0, 0.0])
    V0 = np.array([0.0, 0.0, 1690.0])
    R, V = R0.copy(), V0.copy()
    W = _world()
    PIPA, evts = _step(W, R, V, n=2000)
    Rk, Vk, ok = kepler(R0, V0, 2000 * H, MU_MOON)
    assert ok and np.linalg.norm(R - Rk) < 0.5 and np.linalg.norm(V - Vk) < 0.01
    assert np.all(PIPA == 0.0) and evts == 0  # gravity is not sensed
    assert W[wd.W_MASS] == 15000.0


def test_steady_thrust_mass_flow_and_pipas():
    """At the DECA floor thrust F (steady: no lag), one substep burns F h / VEX and the PIPAs sense
    h F / m along the thrust axis, scaled by (1 + scale factor) plus the bias."""
    F = (P0.FLOOR_N + 0.0) * (1.0 + P0.THRUST_SCALE)
    W = _world(F=F, engine=True)
    R = np.array([1738e3 + 15000.0, 0.0, 0.0])
    V = np.zeros(3)
    PIPA, evts = _step(W, R, V, uT=(0.0, 0.6, 0.8), sf=1e-3, bias=(1e-4, 0.0, 0.0))
    assert W[wd.W_F] == pytest.approx(F, rel=1e-15)
    assert W[wd.W_MASS] == pytest.approx(15000.0 - F / P0.VEX * H, rel=1e-14)
    assert W[wd.W_PROP] == pytest.approx(8000.0 - F / P0.VEX * H, rel=1e-14)
    a = F / 15000.0
    expect = np.array([1e-4, 0.6 * a * 1.001, 0.8 * a * 1.001]) * H
    assert PIPA[1] == pytest.approx(expect, rel=1e-12)
    assert np.array_equal(PIPA[1], PIPA[2])  # both counters see the same increments
    assert evts == 0


def test_propellant_depletion_and_low_level_events():
    F = P0.FLOOR_N * (1.0 + P0.THRUST_SCALE)
    W = _world(prop=P0.LOW_LEVEL + 1e-3, F=F, engine=True)
    R = np.array([1738e3 + 1000.0, 0.0, 0.0])
    V = np.zeros(3)
    _, evts = _step(W, R, V)
    assert evts == wd.EVT_LOW_LEVEL and W[wd.W_LOW_LEVEL] == 1.0
    _, evts = _step(W, R, V)
    assert evts == 0  # the low-level sensor trips once
    W[wd.W_PROP] = 1e-6
    _, evts = _step(W, R, V)
    assert evts == wd.EVT_PROP_OUT and W[wd.W_PROP] == 0.0 and W[wd.W_ENGINE_ON] == 0.0


def test_time_in_the_forbidden_band_is_counted():
    W = _world(F=0.8 * F_RATED, engine=True)
    W[wd.W_NDECA] = (0.8 * F_RATED / (1.0 + P0.THRUST_SCALE) / (1.0 + P0.DECA_SCALE) - P0.FLOOR_N) / P0.PULSE_N
    _step(W, np.array([1738e3 + 1000.0, 0.0, 0.0]), np.zeros(3), n=10)
    assert W[wd.W_FORBIDDEN] == pytest.approx(10 * H)


def test_small_rotation_is_a_rotation_by_the_angle():
    phi = np.array([1e-3, -2e-3, 0.5e-3])
    M = wd.small_rotation(phi)
    assert M @ M.T == pytest.approx(np.eye(3), abs=1e-15)
    assert math.acos((np.trace(M) - 1.0) / 2.0) == pytest.approx(np.linalg.norm(phi), rel=1e-6)
    assert M @ phi == pytest.approx(phi, abs=1e-18)  # the axis is fixed


def test_antenna_slews_to_position_2_at_the_slew_rate():
    RDR = radar_params(SC)
    ANT = np.zeros(wr.N_ANT)
    M = np.eye(3)
    wr.antenna_init(ANT, RDR)
    wr.antenna_drive(ANT, M, RDR, H, 0.0)
    assert ANT[wr.ANT_BETA] == RDR.BETA1  # no command, no motion
    wr.antenna_command_position2(ANT, RDR)
    n = math.ceil(abs(RDR.BETA2 - RDR.BETA1) / (RDR.SLEW * H))
    t = 0.0
    for i in range(n + 2):
        t = i * H
        wr.antenna_drive(ANT, M, RDR, H, t)
        if ANT[wr.ANT_POS2] > 0.5:
            break
    assert i in (n - 1, n)
    assert ANT[wr.ANT_BETA] == RDR.BETA2 and ANT[wr.ANT_ALPHA] == RDR.ALPHA2 and ANT[wr.ANT_T_SLEW_END] == t
    assert M == pytest.approx(wr.antenna_to_body(RDR.ALPHA2, RDR.BETA2))
    assert not wr.antenna_usable(ANT, RDR, t + 0.5 * RDR.SETTLE, 0.0, np.zeros((0, 2)))
    assert wr.antenna_usable(ANT, RDR, t + RDR.SETTLE, 0.0, np.zeros((0, 2)))
    assert not wr.antenna_usable(ANT, RDR, t + RDR.SETTLE, 5.0, np.array([[4.0, 6.0]]))  # a dropout


def test_a_failed_antenna_never_leaves_position_1():
    RDR = radar_params(api.load_scenario("apollo11", ["radar.antenna_fails=true"]))
    ANT = np.zeros(wr.N_ANT)
    wr.antenna_init(ANT, RDR)
    wr.antenna_command_position2(ANT, RDR)
    assert ANT[wr.ANT_SLEWING] == 0.0
