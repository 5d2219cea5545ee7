"""Scripted crew inputs: when does a scripted action fire?

Each action in a scenario's ``[crew]`` table carries one trigger: seconds after ignition
(``time``), after the start of P64 (``after_p64``), after the start of the terminal phase P65/P66
(``after_p66``), or a truth altitude at or below which it fires (``altitude``). The closed loop
checks every DAP cycle (0.1 s) and fires each action once.
"""

from __future__ import annotations

from ..jit import kernel

TRIG_T_IGN = 0  # seconds after ignition
TRIG_T_P64 = 1  # seconds after P64 start
TRIG_T_TERM = 2  # seconds after P65/P66 start
TRIG_ALT = 3  # truth altitude at or below (m)

#: scenario key -> trigger kind
TRIGGER_KINDS = {"time": TRIG_T_IGN, "after_p64": TRIG_T_P64, "after_p66": TRIG_T_TERM, "altitude": TRIG_ALT}


@kernel
def triggered(kind, value, t_ign, t_p64, t_term, alt):
    """True once the trigger (kind, value) holds. t_p64/t_term are the seconds since P64/terminal
    start, negative before it starts."""
    if kind == TRIG_T_IGN:
        return t_ign >= value
    if kind == TRIG_T_P64:
        return t_p64 >= 0.0 and t_p64 >= value
    if kind == TRIG_T_TERM:
        return t_term >= 0.0 and t_term >= value
    if kind == TRIG_ALT:
        return alt <= value
    return False
