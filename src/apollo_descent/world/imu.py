"""TRUTH: the inertial measurement unit. PIPA (accelerometer) increments of the non-gravitational
velocity change in platform axes, quantised (the LM PIPA pulse is 1 cm/s) with the fraction carried
to the next read, and optional bias and scale-factor errors (used by the navigation issue).
The gimbal angles (CDUs) read the body attitude exactly.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel


@kernel
def pipa_read(acc, carry, quantum):
    """Quantise the accumulated velocity increment ``acc`` (3, m/s, platform axes) into whole PIPA
    pulses; the remainder stays in ``carry`` (returned). quantum <= 0 means no quantisation."""
    dv = np.empty(3)
    for i in range(3):
        x = acc[i] + carry[i]
        if quantum > 0.0:
            q = math.floor(x / quantum + 0.5) * quantum
        else:
            q = x
        dv[i] = q
        carry[i] = x - q
    return dv, carry
