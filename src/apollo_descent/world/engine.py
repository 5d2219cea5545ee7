"""TRUTH: the descent engine and its throttle, the DECA (R-695 "Throttle Routine";
docs/equations.md#deca-dps).

The DECA accumulates throttle pulses from the LGC (12.53 N each, issued at 3200 pulses/s; a new
command replaces the pulses not yet issued, as the LGC's THRUST counter does). The commanded thrust
is the manual-throttle floor (about 11 %) plus the accumulated count, clamped at the DECA
saturation; the engine cannot exceed its mechanical stop (about 93 %) and follows the command with a
first-order lag. The forbidden 65-93 % band is not enforced by the engine: only THROT avoids it.
"""

from __future__ import annotations

from ..jit import kernel


@kernel
def deca_step(N, pending, h, FRATE, NSAT):
    """Issue up to FRATE*h of the pending pulses into the DECA counter N (clamped to [0, NSAT]).
    Returns (N, pending)."""
    step = FRATE * h
    if pending > 0.0:
        d = pending if pending < step else step
    else:
        d = pending if pending > -step else -step
    pending -= d
    N += d
    if N < 0.0:
        N = 0.0
    elif N > NSAT:
        N = NSAT
    return N, pending


@kernel
def engine_step(F, N, on, decay, P):
    """Advance the actual thrust F (N) over one step toward what the DECA count N commands.

    ``on``: engine burning (False after engine stop or propellant depletion: thrust decays).
    ``decay`` = exp(-h / P.ENG_TAU) for the step h (the first-order lag integrated exactly).
    """
    if on:
        # scale errors act on the throttled thrust; the mechanical stop is its own setting (FMAX_N)
        Fcmd = (P.FLOOR_N + P.PULSE_N * N * (1.0 + P.DECA_SCALE)) * (1.0 + P.THRUST_SCALE)
        if Fcmd > P.FMAX_N:
            Fcmd = P.FMAX_N
    else:
        Fcmd = 0.0
    return Fcmd + (F - Fcmd) * decay
