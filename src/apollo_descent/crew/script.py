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


# ---- DSKY keys in the crew script ----------------------------------------------------------------
# A scenario's ``crew.keys`` is a list of {trigger, keys = "V57E"}: keys the crew types at the trigger
# (the live view records each completed key sequence this way, at the time of its last key). The
# R-695 display program (lgc/display.py) shows them; the ones that reach the flight are V57E/V58E
# (landing-radar updates permitted/inhibited, the crew script's crew.v57/crew.v58) -- display
# verbs, PRO, KEY REL and RSET change what the DSKY shows, not the flight.


def key_names(field_name: str, text) -> list[str]:
    """The key names of a key string (``"V16N68E"``, see ``apollo-descent dsky --help``); a
    one-line ValueError naming the field otherwise."""
    from ..agc.dsky import parse_keys

    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"{field_name}: {text!r} is not a key string such as 'V57E' or 'V16N68E'")
    try:
        return parse_keys(text)
    except ValueError as e:
        raise ValueError(f"{field_name}: {str(e).removeprefix('--keys: ')}") from None


def key_lr_commands(entries, field_name: str = "crew.keys") -> dict:
    """{"v57": trigger, "v58": trigger} of the V57E/V58E in ``entries`` [(trigger, [key names])],
    each the trigger of the entry whose ENTR completed it. The key sequence runs on across entries
    in their order. The crew script holds one V57 and one V58: a second is a ValueError."""
    from ..lgc.display import Key, Pinball

    pb = Pinball()
    out: dict = {}
    for i, (trig, keys) in enumerate(entries):
        n = len(pb.commands)
        for k in keys:
            pb.press(Key(float(i), k))
        for _, c in pb.commands[n:]:
            if c in ("v57", "v58"):
                if c in out:
                    raise ValueError(f"{field_name}[{i}].keys: {c.upper()}E is keyed a second time; the crew "
                                     f"script holds one V57 and one V58")
                out[c] = trig
    return out
