"""The erasable addresses the descent loop reads and writes, one table per flown program.

Each program assigns its erasable memory in its own ERASABLE_ASSIGNMENTS log section (``SETLOC`` /
``ERASE`` / ``EQUALS`` / ``=`` cards; the Virtual AGC transcriptions ``Luminary099/``,
``Luminary116/`` and ``Luminary210/ERASABLE_ASSIGNMENTS.agc``, Luminary 116 pp. 90-153, Luminary
210 pp. 92-160). The addresses below were computed from those cards by counting the ERASE sizes from
each ``SETLOC`` (61, 1400, 2000, 2400, 3000, 3400) and following the EQUALS chains; each bank's count
was checked where the listing fixes an address itself (NEWJOB = 67, SELFERAS = 1357, PBIASX after
the 42 words of E3's lists, REFSMMAT and TEPHEM against the pad loads) and against the flown pad
loads (Luminary 116: MASS 1243, TLAND 2400, RLS 2022; Luminary 210: MASS 1243, RLS 2020, TLAND
2026, VELBIAS 2400). tests/test_agc_loop.py checks them in flight against the truth (RN, VN, MASS,
the history's navigated altitude, MODREG showing the program).

What moved between the programs, in words of the descent loop:

* Luminary 116 and 210 dropped one word before MODREG in the unswitched bank (MODREG 1010, not
  1011), and two more before the mode-switching words (RN 1217 ... MASS 1243, IMODES30/33 1277/1300).
* Luminary 116 has eight words fewer than 099 before E5's second-DPS block (OUTOFPLN 2616, RGU 2626).
* Luminary 210 moved TLAND next to RLS in E4 (RLS 2020, TLAND 2026, WM 2315), dropped AZO from E3
  (REFSMMAT 1731), dropped FLPAUTNO from FINDCDUW (UNFC/2 3251) and a word of 1JACC (CDUXD 3234), and
  rearranged E5's landing pad loads (OUTOFPLN 2613, RGU 2623).

Everything else the loop touches sits at the same address in the three programs.
RECONSTRUCTED(flag bits): REFSMFLG, LMOONFLG, CMOONFLG and SURFFLAG are taken at Luminary 099's bits
in all three (the later FLAGWORD_ASSIGNMENTS were not read; the flights find the REFSMMAT and
integrate in the Moon's sphere). This module imports nothing of the project;
:class:`~apollo_descent.agc.computer.Computer` attaches the table of its program as ``computer.ea``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

#: the onboard quantities the history records: name -> words (the order is the recorded row's)
ONBOARD_WORDS = {"RN": 6, "VN": 6, "PIPTIME": 2, "MASS": 2, "UNFC/2": 6, "/AFC/": 2, "FC": 2, "TTF/8": 2,
                 "DELTAH": 2, "LOOKANGL": 1, "HCALC": 2, "HMEAS": 2, "RGU": 6, "VGU": 6, "MODREG": 1}


@dataclass(frozen=True)
class Erasable:
    """One program's erasable addresses (octal) that the descent loop reads or writes."""

    program: str
    # unswitched (E0-E2)
    FLAGWRD3: int = 0o77          # STATE +3 (REFSMFLG = bit 13)
    FLAGWRD8: int = 0o104         # STATE +8D (CMOONFLG bit 12, LMOONFLG bit 11, SURFFLAG bit 10)
    RADMODES: int = 0o110         # FLGWRD12 (STATE +12D)
    REDOCTR: int = 0o320          # the count of restarts since the fresh start
    THETAD: int = 0o321           # CPHI, CTHETA, CPSI: R60's desired gimbal angles
    FAILREG: int = 0o375          # the three alarm codes
    MODREG: int = 0o1011          # the major mode
    RN: int = 0o1220              # B(6) SERVICER's navigated position (scalings: sim/agc_loop.onboard_values)
    VN: int = 0o1226
    PIPTIME: int = 0o1234
    MASS: int = 0o1244
    IMODES30: int = 0o1302        # T4RUPT's image of channel 30
    IMODES33: int = 0o1303
    # E3
    PBIASX: int = 0o1452          # first of the IMU compensation words ...
    IMU_COMP_END: int = 0o1471    # ... ADSRAZ + 1
    RRECTCSM: int = 0o1554        # the CSM's permanent state block (42 words)
    RRECTLEM: int = 0o1626        # the LM's permanent state block (42 words)
    REFSMMAT: int = 0o1733
    # E4
    RLS: int = 0o2022
    TLAND: int = 0o2400
    WM: int = 0o2324
    # E5
    OUTOFPLN: int = 0o2626
    RGU: int = 0o2636
    # E6
    CDUXD: int = 0o3235
    UNFC2: int = 0o3253
    # E7
    TIG: int = 0o3441
    TTOGO: int = 0o3453
    AFC: int = 0o3463             # /AFC/
    HCALC: int = 0o3534
    FC: int = 0o3615
    VGU: int = 0o3626
    LAND: int = 0o3634
    TTF8: int = 0o3642            # TTF/8
    HMEAS: int = 0o3654
    DELTAH: int = 0o3664
    LOOKANGL: int = 0o3667

    def onboard(self) -> dict[str, tuple[int, int]]:
        """The history's onboard words: name -> (address, words), in ONBOARD_WORDS' order."""
        where = {"RN": self.RN, "VN": self.VN, "PIPTIME": self.PIPTIME, "MASS": self.MASS, "UNFC/2": self.UNFC2,
                 "/AFC/": self.AFC, "FC": self.FC, "TTF/8": self.TTF8, "DELTAH": self.DELTAH,
                 "LOOKANGL": self.LOOKANGL, "HCALC": self.HCALC, "HMEAS": self.HMEAS, "RGU": self.RGU,
                 "VGU": self.VGU, "MODREG": self.MODREG}
        return {name: (where[name], n) for name, n in ONBOARD_WORDS.items()}


#: Luminary 099 (Apollo 11): the addresses agc/descent.py and sim/agc_loop.py were built on
LUMINARY099 = Erasable("luminary099")

#: Luminary 116 (Apollo 12), ERASABLE_ASSIGNMENTS pp. 90-153
LUMINARY116 = replace(LUMINARY099, program="luminary116", MODREG=0o1010, RN=0o1217, VN=0o1225, PIPTIME=0o1233,
                      MASS=0o1243, IMODES30=0o1277, IMODES33=0o1300, OUTOFPLN=0o2616, RGU=0o2626)

#: Luminary 210 (Apollo 15-17), ERASABLE_ASSIGNMENTS pp. 92-160
LUMINARY210 = replace(LUMINARY116, program="luminary210", REFSMMAT=0o1731, RLS=0o2020, TLAND=0o2026, WM=0o2315,
                      OUTOFPLN=0o2613, RGU=0o2623, CDUXD=0o3234, UNFC2=0o3251)

PROGRAMS = {e.program: e for e in (LUMINARY099, LUMINARY116, LUMINARY210)}


def program_of(rope_name: str, default: str = "luminary099") -> str:
    """The program a rope file holds, from its name (``Luminary116.binsource`` -> ``luminary116``);
    ``default`` when the name names none of :data:`PROGRAMS`."""
    low = str(rope_name).lower()
    for name in PROGRAMS:
        if name in low:
            return name
    return default


def for_program(program: str) -> Erasable:
    """The table of ``program`` (one of :data:`PROGRAMS`); ValueError naming the allowed ones."""
    try:
        return PROGRAMS[program]
    except KeyError:
        raise ValueError(f"program {program!r} has no erasable table; allowed: {', '.join(PROGRAMS)}") from None
