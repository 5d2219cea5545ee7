"""Inertial navigation: average-G and the mass update, against independent integration."""

from __future__ import annotations

import numpy as np
import pytest

from apollo_descent.lgc.ignition import kepler
from apollo_descent.lgc.navigation import average_g, mass_update

MU = 4.902778e12


def test_average_g_coasting_matches_kepler():
    R = np.array([1750418.0, 0.0, 0.0])
    V = np.array([0.0, 0.0, 1690.0])
    G = -MU * R / np.linalg.norm(R) ** 3
    Rn, Vn = R.copy(), V.copy()
    for _ in range(300):  # 600 s in 2 s passes
        Rn, Vn, G = average_g(Rn, Vn, G, np.zeros(3), 2.0, MU)
    Rk, Vk, ok = kepler(R, V, 600.0, MU)
    assert ok
    # second-order method, 2 s steps: metres over 10 minutes of coasting
    assert np.linalg.norm(Rn - Rk) < 20.0
    assert np.linalg.norm(Vn - Vk) < 0.05


def test_average_g_constant_thrust():
    """Uniform field (far from the Moon, tiny gravity) plus a constant thrust: exact kinematics."""
    R = np.array([1.0e12, 0.0, 0.0])
    V = np.zeros(3)
    G = -MU * R / np.linalg.norm(R) ** 3
    a = np.array([0.0, 0.5, 1.0])
    Rn, Vn = R, V
    for _ in range(10):
        Rn, Vn, G = average_g(Rn, Vn, G, a * 2.0, 2.0, MU)
    assert np.allclose(Vn, a * 20.0, atol=1e-6)
    assert np.allclose(Rn - R, 0.5 * a * 400.0, atol=1e-4)


def test_mass_update_rocket_equation():
    m0, vex = 15100.0, 2955.89
    m = m0
    dv = np.array([0.0, 0.0, 5.0])
    for _ in range(100):  # 500 m/s in 5 m/s steps
        m = mass_update(m, dv, vex)
    exact = m0 * np.exp(-500.0 / vex)
    # first order per step: relative error about (dv/vex)/2 per step of the exponent
    assert m == pytest.approx(exact, rel=2e-3)
    assert m < exact  # first-order decrement always overestimates the mass used
