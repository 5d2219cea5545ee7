"""The DSKY as the LGC drives it: channel 10 relay rows, channel 11 lamps, channel 15 key codes.

Channel 10 (OUT0) words are ``AAAA B CCCCC DDDDD``: bits 15-12 select a relay row (1-12),
bit 11 a special relay (a sign), bits 10-6 and 5-1 the 5-bit codes of the row's left and right
characters (PINBALL_GAME_BUTTONS_AND_LIGHTS, pages 396-397 of the Luminary 099 listing):

    row 11 MD1 MD2 (PROG)     row 10 VD1 VD2 (VERB)     row 9 ND1 ND2 (NOUN)
    row 8  -   R1D1           row 7 +R1 R1D2 R1D3       row 6 -R1 R1D4 R1D5
    row 5 +R2 R2D1 R2D2       row 4 -R2 R2D3 R2D4       row 3 -   R2D5 R3D1
    row 2 +R3 R3D2 R3D3       row 1 -R3 R3D4 R3D5
    row 12 the caution/status lamps (DSPTAB+11D): bit 1 PRIO DISP, 2 NO DAP, 3 VEL, 4 NO ATT,
           5 ALT, 6 GIMBAL LOCK, 8 TRACKER, 9 PROG

Channel 11 (DSALMOUT): bit 1 ISS WARNING, 2 COMP ACTY, 3 UPLINK ACTY, 4 TEMP, 5 KEY REL,
6 flash VERB/NOUN, 7 OPR ERR, 10 CAUTION RESET (resets the RESTART lamp).
Channel 13 bit 10 (TEST ALARMS / TEST DSKY LIGHTS) lights the lamps the DSKY drives itself,
STBY and RESTART (our reading of the channel description; the DSKY hardware is not in the listings).
"""

from __future__ import annotations

DIGITS = {0: " ", 0o25: "0", 0o03: "1", 0o31: "2", 0o33: "3", 0o17: "4", 0o36: "5", 0o34: "6",
          0o23: "7", 0o35: "8", 0o37: "9"}

# keyboard codes (channel 15, bits 5-1), Luminary 099 listing p. 396
KEYCODES = {"0": 0o20, "1": 0o1, "2": 0o2, "3": 0o3, "4": 0o4, "5": 0o5, "6": 0o6, "7": 0o7,
            "8": 0o10, "9": 0o11, "VERB": 0o21, "RSET": 0o22, "KEYREL": 0o31, "+": 0o32, "-": 0o33,
            "ENTR": 0o34, "CLR": 0o36, "NOUN": 0o37}
PRO = "PRO"  # no key code: channel 32 bit 14 (0 while pressed), polled by T4RUPT every 120 ms

KEY_ALIASES = {"V": "VERB", "N": "NOUN", "E": "ENTR", "C": "CLR", "P": PRO, "K": "KEYREL", "R": "RSET",
               "ENTER": "ENTR", "CLEAR": "CLR", "PROCEED": PRO, "KEY REL": "KEYREL", "KREL": "KEYREL",
               "RESET": "RSET", "NOUN": "NOUN", "VERB": "VERB", "ENTR": "ENTR", "CLR": "CLR",
               "RSET": "RSET", "KEYREL": "KEYREL", "PRO": PRO}

KEYS_HELP = ("digits 0-9, V (VERB), N (NOUN), E (ENTR), + and -, C (CLR), P (PRO), K (KEY REL), "
             "R (RSET); long names in braces or separated by spaces also work: {VERB}, {PRO}")

ROW12_LAMPS = {"PRIO DISP": 1, "NO DAP": 2, "VEL": 3, "NO ATT": 4, "ALT": 5, "GIMBAL LOCK": 6,
               "TRACKER": 8, "PROG": 9}
CH11_LAMPS = {"ISS WARNING": 1, "COMP ACTY": 2, "UPLINK ACTY": 3, "TEMP": 4, "KEY REL": 5, "OPR ERR": 7}
LAMPS = ("UPLINK ACTY", "NO ATT", "STBY", "KEY REL", "OPR ERR", "PRIO DISP", "NO DAP", "TEMP",
         "GIMBAL LOCK", "PROG", "RESTART", "TRACKER", "ALT", "VEL", "COMP ACTY", "ISS WARNING")


def parse_keys(text: str) -> list[str]:
    """``"V16N65E"`` or ``"VERB 1 6 NOUN 6 5 ENTR"`` or ``"{VERB}16{NOUN}65{ENTR}"`` -> key names.

    Raises ValueError naming the bad key and the allowed ones.
    """
    out: list[str] = []
    i = 0
    s = text.strip()
    while i < len(s):
        ch = s[i]
        if ch.isspace() or ch == ",":
            i += 1
            continue
        if ch == "{":
            j = s.find("}", i)
            if j < 0:
                raise ValueError(f"--keys: unclosed '{{' in {text!r}")
            name = s[i + 1:j].strip().upper()
            i = j + 1
        else:
            # a long name starting here?
            name = None
            for long in ("VERB", "NOUN", "ENTR", "ENTER", "CLEAR", "CLR", "PRO", "RSET", "RESET",
                         "KEYREL", "KREL", "PROCEED"):
                if s[i:i + len(long)].upper() == long and (i + len(long) == len(s) or not s[i + len(long)].isalpha()):
                    name = long
                    i += len(long)
                    break
            if name is None:
                name = ch.upper()
                i += 1
        if name.isdigit() and len(name) == 1 or name in ("+", "-"):
            out.append(name)
        elif name in KEY_ALIASES:
            out.append(KEY_ALIASES[name])
        else:
            raise ValueError(f"--keys: {name!r} is not a DSKY key; allowed: {KEYS_HELP}")
    return out


def _digit(code: int) -> str:
    return DIGITS.get(code & 0o37, "?")


def decode(rows, ch11: int, ch13: int, restart_light: bool, flash_on: bool = True) -> dict:
    """The DSKY's face from the 12 relay rows (``rows[r]`` = 11 bits last sent to row r) and the
    lamp channels. ``flash_on``: the phase of the 1.5 Hz VERB/NOUN flash (False blanks them when
    flashing)."""

    def pair(r):
        w = int(rows[r])
        return _digit(w >> 5), _digit(w), bool(w & 0o2000)

    md1, md2, _ = pair(11)
    vd1, vd2, _ = pair(10)
    nd1, nd2, _ = pair(9)
    _, r1d1, _ = pair(8)
    r1d2, r1d3, r1p = pair(7)
    r1d4, r1d5, r1m = pair(6)
    r2d1, r2d2, r2p = pair(5)
    r2d3, r2d4, r2m = pair(4)
    r2d5, r3d1, _ = pair(3)
    r3d2, r3d3, r3p = pair(2)
    r3d4, r3d5, r3m = pair(1)

    def sign(p, m):
        return "+" if p and not m else "-" if m and not p else ("±" if p and m else " ")

    flashing = bool(ch11 & 0o40)
    test = bool(ch13 & 0o1000)
    lamps = {}
    row12 = int(rows[12])
    for name, bit in ROW12_LAMPS.items():
        lamps[name] = bool(row12 & (1 << (bit - 1)))
    for name, bit in CH11_LAMPS.items():
        lamps[name] = bool(ch11 & (1 << (bit - 1)))
    lamps["RESTART"] = bool(restart_light) or test
    lamps["STBY"] = test
    verb = vd1 + vd2
    noun = nd1 + nd2
    if flashing and not flash_on:
        verb = noun = "  "
    return {
        "prog": md1 + md2, "verb": verb, "noun": noun,
        "r1": sign(r1p, r1m) + r1d1 + r1d2 + r1d3 + r1d4 + r1d5,
        "r2": sign(r2p, r2m) + r2d1 + r2d2 + r2d3 + r2d4 + r2d5,
        "r3": sign(r3p, r3m) + r3d1 + r3d2 + r3d3 + r3d4 + r3d5,
        "flash": flashing,
        "lamps": {k: lamps.get(k, False) for k in LAMPS},
    }


def render(face: dict) -> str:
    """A small text picture of the DSKY."""
    lit = [k for k, v in face["lamps"].items() if v]
    flash = " (flashing)" if face["flash"] else ""
    return (f"PROG {face['prog']:>2}   VERB {face['verb']:>2}   NOUN {face['noun']:>2}{flash}\n"
            f"  R1 {face['r1']}\n  R2 {face['r2']}\n  R3 {face['r3']}\n"
            f"lamps: {', '.join(lit) if lit else 'none'}")
