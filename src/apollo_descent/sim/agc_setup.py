"""The emulated LGC of a scenario at P63 keying: the scenario's truth and navigation error handed
to :mod:`apollo_descent.agc.descent`, which writes the ground's uplink into erasable (``agc/``
never sees ``world/`` or ``sim/``; the values cross here)."""

from __future__ import annotations

import numpy as np


def p63_computer(sc, rope, padload):
    """A cold-started, uplinked Luminary computer for scenario ``sc`` at P63 keying (scenario time 0),
    not yet keyed. Returns (computer, info) with info from ``agc.descent.build_p63_state`` plus the
    onboard state handed over (``Rn``, ``Vn``: platform frame, m, m/s) and ``TLAND`` (s)."""
    from ..agc.computer import Computer
    from ..agc.descent import P63_DISCRETES, build_p63_state, imu_operating
    from ..agc.erasable import PROGRAMS
    from .run import initial_nav_errors, initial_state

    R0, V0, S, TLAND = initial_state(sc)
    dr, dv = initial_nav_errors(sc, R0, V0, S)
    Rn, Vn = np.asarray(R0 + dr, float), np.asarray(V0 + dv, float)
    # the flown program's own erasable addresses (agc/erasable.py): the scenario's computer, else the rope's name
    program = sc.computer if sc.computer in PROGRAMS else None
    c, info = build_p63_state(lambda: Computer(rope, padload=padload, discretes=P63_DISCRETES, program=program),
                              Rn, Vn, float(TLAND))
    imu_operating(c)
    info.update(Rn=Rn, Vn=Vn, TLAND=float(TLAND))
    return c, info
