"""TRUTH: the inertial measurement unit. PIPA (accelerometer) increments of the non-gravitational
velocity change in platform axes, quantised (the LM PIPA pulse is 1 cm/s) with the fraction carried
to the next read, and optional bias and scale-factor errors (used by the navigation issue).
The gimbal angles (CDUs) read the body attitude exactly.
"""

from __future__ import annotations

import math

from ..jit import kernel


@kernel
def _pulses(x, quantum):
    """x (m/s) rounded to whole PIPA pulses of ``quantum`` (none when quantum <= 0)."""
    if quantum > 0.0:
        return math.floor(x / quantum + 0.5) * quantum
    return x


@kernel
def pipa_read(acc, carry, quantum):
    """Quantise the accumulated velocity increment ``acc`` (3, m/s, platform axes) into whole PIPA
    pulses, returned as a tuple; the remainder stays in ``carry`` (updated in place). quantum <= 0
    means no quantisation."""
    dv0 = _pulses(acc[0] + carry[0], quantum)
    dv1 = _pulses(acc[1] + carry[1], quantum)
    dv2 = _pulses(acc[2] + carry[2], quantum)
    carry[0] = acc[0] + carry[0] - dv0
    carry[1] = acc[1] + carry[1] - dv1
    carry[2] = acc[2] + carry[2] - dv2
    dv = (dv0, dv1, dv2)
    return dv
