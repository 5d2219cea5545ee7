"""The R-695 computer's DSKY: its display program and key handling ("pinball"), in pure Python.

The compiled flight (``lgc/servicer.py``) writes its display values into ``DL``/``DLV`` and the
recording keeps them (history columns, events, alarms). This module turns those values, the
program in force and the crew's keys into the face the DSKY showed: the same dictionary as the
emulated AGC's (:func:`apollo_descent.agc.dsky.decode`)::

    {"prog": "63", "verb": "06", "noun": "63", "r1": "+05123", "r2": "-01234", "r3": "+38750",
     "flash": False, "lamps": {"PROG": False, "ALT": True, ...}}

Nothing here runs inside the compiled loop and nothing imports the world: a caller hands in the
program's display requests (:class:`Post`), the crew's keys (:class:`Key`) and a function giving
the computer's display values at a time (:data:`VALUE_KEYS`).

What the flown program (Luminary 099) showed, phase by phase (THE_LUNAR_LANDING, BURN_BABY_BURN,
LUNAR_LANDING_GUIDANCE_EQUATIONS; the nouns from PINBALL_NOUN_TABLES):

- P63 before ignition: V06N62 (|V|, time from ignition, accumulated Delta-V), the DSKY blank from
  TIG-35 s to TIG-30 s, then the flashing V99N62 at TIG-5 s: the engine-enable request, answered
  with PRO;
- P63 after the 26-s trim (throttle-up): V06N63 (|V|, altitude rate, computed altitude);
- P64: flashing V06N64 (time left for redesignation and LPD angle, altitude rate, altitude),
  answered with PRO;
- P65 and P66: V06N60 (horizontal velocity, altitude rate, altitude);
- crew entries: V16N68E (slant range, time to go in the phase, Delta-H: the Apollo 11 crew's
  monitor in P63), V05N09E (the alarm codes), V06/V16 with a noun of :data:`NOUNS`, V35E (lamp
  test), V57E/V58E (landing-radar updates permitted/inhibited), PRO, KEY REL, RSET, CLR.

Units as displayed: ft/s to 0.1 ft/s (XXXX.X), ft (XXXXX.), nautical miles to 0.1 (XXXX.X),
minutes/seconds (XXBXX), FUNNYDSP (seconds and degrees, XXBXX), octal (alarm codes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

FT = 0.3048
NMI = 1852.0

#: every lamp of the face, in the order of the emulated AGC's (agc/dsky.py LAMPS; a test checks)
LAMPS = ("UPLINK ACTY", "NO ATT", "STBY", "KEY REL", "OPR ERR", "PRIO DISP", "NO DAP", "TEMP",
         "GIMBAL LOCK", "PROG", "RESTART", "TRACKER", "ALT", "VEL", "COMP ACTY", "ISS WARNING")

#: the keys, by the names of agc/dsky.py (KEYCODES and PRO)
KEYS = ("0", "1", "2", "3", "4", "5", "6", "7", "8", "9", "+", "-", "VERB", "NOUN", "ENTR", "CLR",
        "PRO", "KEYREL", "RSET")

#: the computer's display values a caller provides (``values(t)`` -> dict; None = not available)
VALUE_KEYS = (
    "abvel_mps",      # |V|, N62/N63 R1
    "hdot_mps",       # HDOTDISP, navigated altitude rate
    "hcalc_m",        # HCALC, navigated altitude above the landing-site radius
    "vhoriz_mps",     # VHORIZ, horizontal velocity (N60 R1)
    "tredes_s",       # TREDES, time left for redesignation (N64 R1 left)
    "lpd_deg",        # LOOKANGL, LPD angle (N64 R1 right)
    "ttf_s",          # TTFDISP, target-referenced time of the phase (N68 R2, N61 R1)
    "range_m",        # RANGEDSP, slant range to the landing site (N68 R1)
    "delta_h_m",      # DELTAH, LR altitude minus computed altitude (N68 R3)
    "dv_mps",         # DVTOTAL, accumulated Delta-V (N62 R3)
    "tfi_s",          # time from ignition (N62 R2)
    "clock_s",        # the computer's clock (N65)
    "comp_acty",      # True while a job runs (the SERVICER pass)
    "lr_expected",    # True once the landing radar's data are expected (ALT/VEL lamps)
    "lr_alt_good",    # altimeter data good at the last read
    "lr_vel_good",    # velocity data good at the last read
)

LAMP_TEST_S = 5.0  # V35: the lamps and digits stay lit 5 s (Luminary's lamp test)
# lamps Luminary 099's lamp test leaves as they are (its TSTCON2 does not drive PRIO DISP and NO DAP;
# tests/test_agc_luminary.py sees the same on the emulated AGC); COMP ACTY shows the computer's load
LAMP_TEST_DARK = ("PRIO DISP", "NO DAP", "COMP ACTY")


# ---- register formats ------------------------------------------------------------------------
BLANK = "      "


def signed(v, scale: float = 1.0) -> str:
    """A signed 5-digit decimal register (``+01234``); blank for None/NaN; clipped at 99999."""
    if v is None or not math.isfinite(v):
        return BLANK
    n = int(round(v * scale))
    return ("+" if n >= 0 else "-") + f"{min(abs(n), 99999):05d}"


def ft(v_m) -> str:
    """XXXXX. ft from metres."""
    return signed(None if v_m is None else v_m / FT)


def ftps(v_mps) -> str:
    """XXXX.X ft/s from m/s (the register holds tenths)."""
    return signed(None if v_mps is None else v_mps / FT, 10.0)


def nmi(v_m) -> str:
    """XXXX.X nautical miles from metres."""
    return signed(None if v_m is None else v_m / NMI, 10.0)


def minsec(v_s) -> str:
    """XXBXX minutes and seconds, signed (``-05 12``); clipped at 59 59."""
    if v_s is None or not math.isfinite(v_s):
        return BLANK
    n = int(round(abs(v_s)))
    m, s = min(n // 60, 59), n % 60 if n < 3600 else 59
    return ("+" if v_s >= 0 or n == 0 else "-") + f"{m:02d} {s:02d}"


def funny(tredes_s, lpd_deg) -> str:
    """N64 R1 (FUNNYDSP): time left for redesignation (s) in the left two digits, the LPD angle
    (deg) in the right two; the program shows 99 for an angle outside 0-75 deg (LPDFVSUB)."""
    if tredes_s is None and lpd_deg is None:
        return BLANK
    left = "  " if tredes_s is None or not math.isfinite(tredes_s) else f"{min(max(int(tredes_s), 0), 99):02d}"
    if lpd_deg is None or not math.isfinite(lpd_deg):
        right = "  "
    else:
        a = int(round(lpd_deg))
        right = f"{a:02d}" if 0 <= a <= 75 else "99"
    return "+" + left + " " + right


def octal(code) -> str:
    """An alarm code as the five octal digits of FAILREG (``01202``), no sign."""
    return " " + f"{int(str(code or 0), 8):05o}"


def _ttf(v):
    return v.get("ttf_s")


#: the nouns the display program shows: noun -> (what, (R1, R2, R3) formatters of the values)
NOUNS = {
    "60": ("horizontal velocity, altitude rate, computed altitude",
           (lambda v: ftps(v.get("vhoriz_mps")), lambda v: ftps(v.get("hdot_mps")), lambda v: ft(v.get("hcalc_m")))),
    "61": ("time to go in the braking phase, time from ignition, cross range",
           (lambda v: minsec(_ttf(v)), lambda v: minsec(v.get("tfi_s")), lambda v: BLANK)),
    "62": ("|V|, time from ignition, accumulated Delta-V",
           (lambda v: ftps(v.get("abvel_mps")), lambda v: minsec(v.get("tfi_s")), lambda v: ftps(v.get("dv_mps")))),
    "63": ("|V|, altitude rate, computed altitude",
           (lambda v: ftps(v.get("abvel_mps")), lambda v: ftps(v.get("hdot_mps")), lambda v: ft(v.get("hcalc_m")))),
    "64": ("time left for redesignation and LPD angle, altitude rate, computed altitude",
           (lambda v: funny(v.get("tredes_s"), v.get("lpd_deg")), lambda v: ftps(v.get("hdot_mps")),
            lambda v: ft(v.get("hcalc_m")))),
    "65": ("the computer's clock: hours, minutes, seconds",
           (lambda v: _clock(v, 0), lambda v: _clock(v, 1), lambda v: _clock(v, 2))),
    "68": ("slant range to the landing site, time to go in the phase, Delta-H",
           (lambda v: nmi(v.get("range_m")), lambda v: minsec(_ttf(v)), lambda v: ft(v.get("delta_h_m")))),
}
#: verbs the crew may key: verb -> what it does
VERBS = {"05": "display octal (noun 09: the alarm codes)", "06": "display decimal", "16": "monitor decimal",
         "33": "proceed", "35": "lamp test", "57": "landing-radar updates permitted",
         "58": "landing-radar updates inhibited"}


def _clock(v, i) -> str:
    c = v.get("clock_s")
    if c is None or not math.isfinite(c):
        return BLANK
    cs = int(round(c * 100.0))
    h, rem = divmod(cs, 360000)
    m, rem = divmod(rem, 6000)
    return "+" + f"{(h, m, rem)[i]:05d}" if i < 2 else "+" + f"{rem:05d}"  # R3 is XXX.XX s


# ---- the program's display requests and the crew's keys ---------------------------------------
@dataclass(frozen=True)
class Post:
    """The program shows verb/noun from time t (s from ignition); ``flash``: it waits for a
    response (PRO); ``tag`` names the request; verb "" blanks the display."""

    t: float
    verb: str
    noun: str
    flash: bool = False
    tag: str = ""
    period_s: float = 2.0  # the program refreshes its display every SERVICER pass


@dataclass(frozen=True)
class Key:
    t: float
    key: str


@dataclass
class Alarm:
    t: float
    code: str


@dataclass
class Pinball:
    """The state of the keyboard-and-display program. Feed it :meth:`post`, :meth:`alarm` and
    :meth:`press` in time order; :meth:`face` is the DSKY at a time."""

    program: str = "63"
    posted: Post | None = None         # the program's current display request
    answered: set = field(default_factory=set)  # tags of flashing requests answered with PRO
    crew: tuple | None = None          # (verb, noun, t keyed, monitor?) of a crew display
    entry: str | None = None           # "verb" / "noun" while the crew keys digits
    digits: str = ""
    verb: str = "  "                   # what the VERB / NOUN windows show while keying
    noun: str = "  "
    lamps: dict = field(default_factory=lambda: {k: False for k in LAMPS})
    failreg: list = field(default_factory=list)  # alarm codes: first, second, last (FAILREG +0..2)
    lamp_test_until: float = -math.inf
    commands: list = field(default_factory=list)  # (t, "v57" | "v58" | "pro:TAG")
    messages: list = field(default_factory=list)  # (t, text) for the crew

    # -- the program ------------------------------------------------------------------------
    def post(self, p: Post) -> None:
        self.posted = p
        if self.crew is not None and self.crew[3] and not self.entry:
            self.crew = None                      # a new program display ends a monitor (V16)
        if self.entry or self.crew is not None:   # the crew holds the DSKY (keying, or its display):
            self.lamps["KEY REL"] = True          # the program wants it back

    def alarm(self, a: Alarm) -> None:
        self.lamps["PROG"] = True
        if len(self.failreg) < 3:
            self.failreg.append(a.code)
        else:
            self.failreg[2] = a.code  # FAILREG, +1 keep the first two; +2 the last

    # -- the crew ---------------------------------------------------------------------------
    def _err(self, t, why: str) -> None:
        self.lamps["OPR ERR"] = True
        self.entry, self.digits = None, ""
        self.messages.append((t, f"OPR ERR: {why}"))

    def press(self, k: Key) -> None:
        key, t = k.key, k.t
        if key not in KEYS:
            raise ValueError(f"key {key!r} is not a DSKY key; allowed: {', '.join(KEYS)}")
        if key in ("VERB", "NOUN"):
            self.entry, self.digits = key.lower(), ""
            if key == "VERB":
                self.verb = "  "
            else:
                self.noun = "  "
            return
        if key.isdigit():
            if self.entry is None:
                return self._err(t, "a digit outside a verb or noun entry (press VERB or NOUN first)")
            if len(self.digits) >= 2:
                return self._err(t, "a verb or noun has two digits")
            self.digits += key
            if self.entry == "verb":
                self.verb = (self.digits + " ")[:2]
            else:
                self.noun = (self.digits + " ")[:2]
            return
        if key in ("+", "-"):
            return self._err(t, "+/- only in a data load (this display program loads no data)")
        if key == "CLR":
            if self.entry is not None:
                self.digits = ""
                if self.entry == "verb":
                    self.verb = "  "
                else:
                    self.noun = "  "
            return
        if key == "RSET":
            self.failreg = []  # RECONSTRUCTED: ERROR RESET zeroes FAILREG for the next alarms
            if self.lamps["OPR ERR"] or self.entry is not None:  # and drops a keying that went wrong
                self.entry, self.digits, self.verb, self.noun = None, "", "  ", "  "
            for name in ("PROG", "OPR ERR", "RESTART", "TRACKER"):
                self.lamps[name] = False
            return
        if key == "KEYREL":
            self.entry, self.digits, self.crew = None, "", None
            self.verb = self.noun = "  "
            self.lamps["KEY REL"] = False
            return
        if key == "PRO":
            return self._proceed(t)
        return self._enter(t)

    def _proceed(self, t) -> None:
        p = self.posted
        if p is not None and p.flash and p.tag not in self.answered:
            self.answered.add(p.tag)
            self.commands.append((t, f"pro:{p.tag}"))
            self.entry, self.digits, self.crew = None, "", None
            self.verb = self.noun = "  "
            self.lamps["KEY REL"] = False
            return
        self._err(t, "PRO: no display is waiting for a response")

    def _enter(self, t) -> None:
        if self.entry is not None and len(self.digits) != 2:
            return self._err(t, f"ENTR: the {self.entry} needs two digits")
        verb = self.verb if self.verb.strip() else self._shown_verb_noun()[0]
        noun = self.noun if self.noun.strip() else self._shown_verb_noun()[1]
        self.entry, self.digits = None, ""
        if verb not in VERBS:
            if verb == "37":
                return self._err(t, "V37: program selection is not in this display program; P66 is entered "
                                    "with the ROD switch (the takeover key)")
            return self._err(t, f"verb {verb.strip() or '--'} is not one of {', '.join(VERBS)}")
        if verb in ("57", "58"):
            self.commands.append((t, f"v{verb}"))
            return self._release()
        if verb == "35":
            self.lamp_test_until = t + LAMP_TEST_S
            return self._release()
        if verb == "33":
            self.verb = self.noun = "  "
            return self._proceed(t)
        if verb == "05":
            if noun != "09":
                return self._err(t, f"V05 with noun {noun}: this display program shows noun 09 in octal")
        elif noun not in NOUNS:
            return self._err(t, f"noun {noun.strip() or '--'} is not one of {', '.join(NOUNS)} (V{verb})")
        self.crew = (verb, noun, t, verb == "16")  # a monitor (V16) gives way to the program's next display
        self.verb = self.noun = "  "

    def _release(self) -> None:
        self.crew = None
        self.verb = self.noun = "  "

    def _shown_verb_noun(self) -> tuple[str, str]:
        if self.crew is not None:
            return self.crew[0], self.crew[1]
        if self.posted is not None:
            return self.posted.verb or "  ", self.posted.noun or "  "
        return "  ", "  "

    # -- the face ---------------------------------------------------------------------------
    def face(self, t: float, values, flash_on: bool = True) -> dict:
        """The DSKY at time t. ``values(t)``: the computer's display values at a time (a dict of
        :data:`VALUE_KEYS`)."""
        now = values(t)
        lamps = dict(self.lamps)
        lamps["COMP ACTY"] = bool(now.get("comp_acty"))
        expected = bool(now.get("lr_expected"))
        lamps["ALT"] = expected and not now.get("lr_alt_good")
        lamps["VEL"] = expected and not now.get("lr_vel_good")
        if t < self.lamp_test_until:  # V35: the lamps, every segment, the verb/noun flashing
            return {"prog": "88", "verb": "88" if flash_on else "  ", "noun": "88" if flash_on else "  ",
                    "r1": "+88888", "r2": "+88888", "r3": "+88888", "flash": True,
                    "lamps": {k: k not in LAMP_TEST_DARK or lamps[k] for k in LAMPS}}
        p = self.posted
        flash = False
        if self.crew is not None:
            verb, noun, t0, monitor = self.crew
            regs = self._registers(verb, noun, values, t, t0, 1.0 if monitor else 2.0)
        elif p is not None and p.verb:
            verb, noun = p.verb, p.noun
            flash = p.flash and p.tag not in self.answered
            if p.verb == "99" and not flash:   # the engine enabled: the countdown display again
                verb = "06"
            regs = self._registers(verb, noun, values, t, p.t, p.period_s)
        else:
            verb = noun = "  "
            regs = (BLANK, BLANK, BLANK)
        if self.entry is not None or self.verb.strip() or self.noun.strip():
            verb = self.verb if self.entry == "verb" or self.verb.strip() else verb
            noun = self.noun if self.entry == "noun" or self.noun.strip() else noun
        if flash and not flash_on:
            verb = noun = "  "
        return {"prog": self.program, "verb": verb, "noun": noun, "r1": regs[0], "r2": regs[1], "r3": regs[2],
                "flash": flash, "lamps": {k: bool(lamps.get(k, False)) for k in LAMPS}}

    def _registers(self, verb, noun, values, t, t0, period):
        if verb == "05" and noun == "09":
            codes = list(self.failreg) + [0, 0, 0]
            return octal(codes[0]), octal(codes[1]), octal(codes[2])
        if noun not in NOUNS:
            return BLANK, BLANK, BLANK
        # the values of the last refresh: every ``period`` s from the request
        t_ref = t0 + math.floor(max(0.0, t - t0) / period) * period if period > 0 else t
        v = values(t_ref)
        return tuple(f(v) for f in NOUNS[noun][1])


def program_posts(program_changes, t_first: float, t_throttle_up: float | None = None) -> list[Post]:
    """The flown program's display requests over a descent, from its program changes.

    ``program_changes``: [(t, program)] in time order (63, 64, 65, 66; t from ignition);
    ``t_first``: the first time shown; ``t_throttle_up``: the end of the 26-s trim (P63's V06N63
    starts there). Before ignition: V06N62, blank from TIG-35 to TIG-30 s, flashing V99N62 from
    TIG-5 s. DEVIATION: the R-695 flight ignites at TIG without waiting for the crew's PRO (the
    scripted crew proceeds), so the V99N62 request ends at ignition, answered or not.
    """
    posts = []
    if t_first < -30.0:
        posts += [Post(min(t_first, -35.0), "06", "62", tag="n62"), Post(-35.0, "", "", tag="blank")]
    posts.append(Post(-30.0, "06", "62", tag="n62"))
    posts.append(Post(-5.0, "99", "62", flash=True, tag="v99n62", period_s=1.0))
    posts.append(Post(0.0, "06", "62", tag="n62"))
    seen = set()
    t_p63 = t_throttle_up if t_throttle_up is not None else 26.0
    changes = [(t_p63, 63)] + [(t, int(p)) for t, p in program_changes if int(p) in (64, 65, 66)]
    for t, prog in sorted(changes):
        if prog in seen:
            continue
        seen.add(prog)
        if prog == 63:
            posts.append(Post(t, "06", "63", tag="p63"))
        elif prog == 64:
            posts.append(Post(t, "06", "64", flash=True, tag="p64"))
        else:
            posts.append(Post(t, "06", "60", tag=f"p{prog}"))
    return sorted(posts, key=lambda p: p.t)


@dataclass
class DisplayProgram:
    """The whole display over a descent: the program's requests (:func:`program_posts`), its
    program numbers [(t, "63")...], its alarms and the crew's keys, replayed up to the asked time
    (cheap: a descent has a few dozen of them)."""

    posts: list
    programs: list                   # [(t, program number string)]
    alarms: list = field(default_factory=list)   # [Alarm]
    keys: list = field(default_factory=list)     # [Key]

    def state(self, t: float) -> Pinball:
        pb = Pinball()
        evs = [(p[0], 0, i, "prog", p) for i, p in enumerate(self.programs)]
        evs += [(p.t, 1, i, "post", p) for i, p in enumerate(self.posts)]
        evs += [(a.t, 2, i, "alarm", a) for i, a in enumerate(self.alarms)]
        evs += [(k.t, 3, i, "key", k) for i, k in enumerate(self.keys)]
        for tt, _, _, kind, x in sorted(evs, key=lambda e: e[:3]):
            if tt > t:
                break
            if kind == "prog":
                pb.program = x[1]
            elif kind == "post":
                pb.post(x)
            elif kind == "alarm":
                pb.alarm(x)
            else:
                pb.press(x)
        return pb

    def face(self, t: float, values, flash_on: bool = True) -> dict:
        return self.state(t).face(t, values, flash_on)
