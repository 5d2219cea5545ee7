"""Pilot models: what the commander does where the Luminary 099 program leaves him the controls.

In Apollo 11's P66 the attitude was flown by hand (the automatic horizontal channel of R-695
Fig 12 came with Luminary 131 for Apollo 13). The commander nulled the horizontal velocity seen on
the cross-pointers by tilting the LM; modelled here as a first-order nulling law with his own time
constant and the same 20 deg tilt limit per axis, without the LGC's previous-command feedback.
"""

from __future__ import annotations

from ..jit import kernel
from ..vec import limit, unit


@kernel
def manual_horizontal(VP, VMOONP, tau, K):
    """Thrust-acceleration direction the commander flies in a manual P66 (platform axes)."""
    AF = (K.GHZ, limit(-(VP[1] - VMOONP[1]) / tau, K.AHZLIM), limit(-(VP[2] - VMOONP[2]) / tau, K.AHZLIM))
    return AF, unit(AF)
