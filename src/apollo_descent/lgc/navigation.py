"""Onboard navigation, inertial part (the LGC's SERVICER, every 2 s; spec control_and_radar.md §1).

The state vector is advanced by the average-G method from the PIPA velocity increment measured
over the pass, with gravity averaged between the old and new positions, and the mass estimate is
decremented by the rocket equation from the measured velocity change. Landing-radar
incorporation comes with the navigation issue.
"""

from __future__ import annotations

import numpy as np

from ..jit import kernel
from ..vec import norm
from .ignition import gravity


@kernel
def average_g(RP, VP, GP, DV, dt, MU):
    """Average-G update over ``dt`` with PIPA increment ``DV`` (platform, m/s).

    R1 = R0 + dt (V0 + DV/2 + G0 dt/2);  G1 = g(R1);  V1 = V0 + DV + dt (G0 + G1)/2.
    Returns (RP, VP, GP) at the new PIPA time.
    """
    R1 = np.empty(3)
    for i in range(3):
        R1[i] = RP[i] + dt * (VP[i] + 0.5 * DV[i] + 0.5 * dt * GP[i])
    G1 = gravity(R1, MU)
    V1 = np.empty(3)
    for i in range(3):
        V1[i] = VP[i] + DV[i] + 0.5 * dt * (GP[i] + G1[i])
    return R1, V1, G1


@kernel
def mass_update(MASS, DV, DPSVEX):
    """[L099 SERVICER MASSMON] m <- m - m |DV| / VEX (first order of the rocket equation per pass)."""
    return MASS - MASS * norm(DV) / DPSVEX
