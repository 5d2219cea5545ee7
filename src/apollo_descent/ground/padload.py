"""Flown LGC erasable loads (pad loads): decode ``LMPAD <octal address> <octal word>`` lines into named
values, and build a scenario table from them.

The words are AGC ones'-complement 15-bit words. A single-precision word ``w`` at binary scale
``B n`` is ``w * 2^(n-14)`` in the program's unit; a double (high, low) is ``(hi + lo 2^-14) *
2^(n-14)``, the two halves carrying their own signs. Units are the program's (m, m/cs, m/cs^2,
cs, kg, 1e4 N ...); each name is converted to SI once, here. The erasable assignments and binary
scalings are those of each program's listing (virtualagc ``Luminary099/116/210/ERASABLE_ASSIGNMENTS.agc``):

- Luminary 099 and 116: E5 from 2400 holds TLAND, then per phase the vectors RBRFG, VBRFG, ABRFG
  (X, Y, Z doubles), the starred terms, GAINBRAK, TCGFBRAK ..., the P64 block, VIGN, RIGNX/Z, KIGN*,
  LOWCRIT/HIGHCRIT, V2FG, TAUVERT, DELQFIX, the LR antenna angles and weights, RODSCALE, TAUROD, LAG/TAU,
  MINFORCE/MAXFORCE; RLS (site vector, B27 m, Moon-fixed) at 2022; MASS at 1244 (099) / 1243 (116).
- Luminary 210 (1E) and 178 (1D): E5 from 2400 holds VELBIAS, then the targets interleaved X-brake,
  X-approach, Z-brake, Z-approach (no Y), the starred terms, gains, TCG*, VIGN ... LOWCRIT/HIGHCRIT,
  TAUHZ/QHZ/AHZLIM, 2LATE466, DELQFIX at 2503, LR weights from 2511, the terrain model ABSC0-4/SLOPE0-4
  at 2522-2533, RODSCALE 2534 ...; RLS at 2020, TLAND at 2026, MASS at 1243. RECONSTRUCTED for 178:
  no listing; its load decodes with the 1E assignments (every word checked against docs/equations.md#missions).
- All: HIASCENT 3000 (B16 kg), IGNAOSQ/IGNAOSR 3012/3013 (at pi/2 rad/s^2, the AOSQ scaling of the
  listing), LRHMAX 3420, LRWH 3421, ZOOMTIME 3422, TENDBRAK, TENDAPPR, DELTTFAP, LEADTIME, RPCRTIME
  (TTF/8 units: 8 cs per bit), RPCRTQSW 3430.

``ground/`` never imports ``sim/`` or ``world/``; the scenario is returned as a plain dict (TOML table).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError

FT = 0.3048
PULSE_N = 1.0 / 0.0797959872  # N per throttle pulse [L099 SCALEFAC]
F_RATED = 46706.0  # N [R695]

# unit of the program -> (factor to SI, SI unit)
UNITS = {
    "m": (1.0, "m"), "m/cs": (100.0, "m/s"), "m/cs2": (1.0e4, "m/s^2"), "m/cs3": (1.0e6, "m/s^3"),
    "cs": (0.01, "s"), "kg": (1.0, "kg"), "1e4N": (1.0e4, "N"), "1": (1.0, ""), "1/m": (1.0, "1/m"),
    "pi": (math.pi, "rad"), "pi/2 /s2": (math.pi / 2.0, "rad/s^2"), "pulse": (PULSE_N, "N"),
}


@dataclass(frozen=True)
class Word:
    """One named erasable: ``n`` words (1 or 2) at ``addr`` (octal), binary scale ``B``, unit."""

    addr: int
    n: int
    B: int
    unit: str
    what: str = ""


def _w(addr, n, B, unit, what=""):
    return Word(addr, n, B, unit, what)


_COMMON_E6_E7 = {
    "HIASCENT": _w(0o3000, 1, 16, "kg", "ascent-stage mass estimate"),
    "IGNAOSQ": _w(0o3012, 1, 0, "pi/2 /s2", "DAP offset-acceleration estimate at ignition, Q axis"),
    "IGNAOSR": _w(0o3013, 1, 0, "pi/2 /s2", "same, R axis"),
    "LRHMAX": _w(0o3420, 1, 14, "m", "LR altitude weight zero above this"),
    "LRWH": _w(0o3421, 1, 0, "1", "LR altitude-update weight"),
    "ZOOMTIME": _w(0o3422, 1, 14, "cs", "throttle-up after ignition"),
    "TENDBRAK": _w(0o3423, 1, 17, "cs", "P63 -> P64 when TTF > -TENDBRAK"),
    "TENDAPPR": _w(0o3424, 1, 17, "cs", "P64 ends when TTF > -TENDAPPR"),
    "DELTTFAP": _w(0o3425, 1, 17, "cs", "increment added to TTF/8 when switching from P63 to P64"),
    "LEADTIME": _w(0o3426, 1, 17, "cs", "guidance projected forward (stored negative)"),
    "RPCRTIME": _w(0o3427, 1, 17, "cs", "LR antenna repositioning criterion (time)"),
    "RPCRTQSW": _w(0o3430, 1, 1, "1", "LR repositioning criterion (angle switch)"),
}

_L099_E5 = {
    "TLAND": _w(0o2400, 2, 28, "cs", "planned landing time (GET)"),
    **{f"RBRFG{c}": _w(0o2402 + 2 * i, 2, 24, "m") for i, c in enumerate("XYZ")},
    **{f"VBRFG{c}": _w(0o2410 + 2 * i, 2, 10, "m/cs") for i, c in enumerate("XYZ")},
    **{f"ABRFG{c}": _w(0o2416 + 2 * i, 2, -4, "m/cs2") for i, c in enumerate("XYZ")},
    "VBRFG*": _w(0o2424, 2, 13, "m/cs"), "ABRFG*": _w(0o2426, 2, -4, "m/cs2"),
    "JBRFG*": _w(0o2430, 2, -21, "m/cs3", "P63 target Z jerk"),
    "GAINBRAK": _w(0o2432, 2, 0, "1"), "TCGFBRAK": _w(0o2434, 1, 17, "cs"), "TCGIBRAK": _w(0o2435, 1, 17, "cs"),
    **{f"RAPFG{c}": _w(0o2436 + 2 * i, 2, 24, "m") for i, c in enumerate("XYZ")},
    **{f"VAPFG{c}": _w(0o2444 + 2 * i, 2, 10, "m/cs") for i, c in enumerate("XYZ")},
    **{f"AAPFG{c}": _w(0o2452 + 2 * i, 2, -4, "m/cs2") for i, c in enumerate("XYZ")},
    "VAPFG*": _w(0o2460, 2, 13, "m/cs"), "AAPFG*": _w(0o2462, 2, -4, "m/cs2"),
    "JAPFG*": _w(0o2464, 2, -21, "m/cs3", "P64 target Z jerk"),
    "GAINAPPR": _w(0o2466, 2, 0, "1"), "TCGFAPPR": _w(0o2470, 1, 17, "cs"), "TCGIAPPR": _w(0o2471, 1, 17, "cs"),
    "VIGN": _w(0o2472, 2, 10, "m/cs"), "RIGNX": _w(0o2474, 2, 24, "m"), "RIGNZ": _w(0o2476, 2, 24, "m"),
    "KIGNX": _w(0o2500, 2, 4, "1", "KIGNX/B4 times 2^4"), "KIGNY": _w(0o2502, 2, -16, "1/m", "KIGNY/B8, B-16 per m"),
    "KIGNV": _w(0o2504, 2, 18, "cs", "KIGNV/B4 in cs"),
    "LOWCRIT": _w(0o2506, 1, 14, "pulse"), "HIGHCRIT": _w(0o2507, 1, 14, "pulse"),
    **{f"V2FG{c}": _w(0o2510 + 2 * i, 2, 10, "m/cs", "P65 velocity target") for i, c in enumerate("XYZ")},
    "TAUVERT": _w(0o2516, 2, 14, "cs", "P65 time constant"),
    "DELQFIX": _w(0o2520, 2, 24, "m"),
    "LRALPHA": _w(0o2522, 1, 0, "pi"), "LRBETA1": _w(0o2523, 1, 0, "pi"),
    "LRALPHA2": _w(0o2524, 1, 0, "pi"), "LRBETA2": _w(0o2525, 1, 0, "pi"),
    "LRVMAX": _w(0o2526, 1, 7, "m/cs"), "LRVF": _w(0o2527, 1, 7, "m/cs"),
    "LRWVZ": _w(0o2530, 1, 0, "1"), "LRWVY": _w(0o2531, 1, 0, "1"), "LRWVX": _w(0o2532, 1, 0, "1"),
    "LRWVFZ": _w(0o2533, 1, 0, "1"), "LRWVFY": _w(0o2534, 1, 0, "1"), "LRWVFX": _w(0o2535, 1, 0, "1"),
    "LRWVFF": _w(0o2536, 1, 0, "1"),
    "RODSCALE": _w(0o2537, 1, -7, "m/cs"), "TAUROD": _w(0o2540, 2, 9, "cs"), "LAG/TAU": _w(0o2542, 2, 0, "1"),
    "MINFORCE": _w(0o2544, 2, 12, "1e4N"), "MAXFORCE": _w(0o2546, 2, 12, "1e4N"),
    **{f"RLS{c}": _w(0o2022 + 2 * i, 2, 27, "m", "site vector, Moon-fixed") for i, c in enumerate("XYZ")},
    **_COMMON_E6_E7,
}

_L210_E5 = {
    "VELBIAS": _w(0o2400, 2, 6, "m/cs", "base of the LR velocity reasonableness test"),
    "RBRFGX": _w(0o2402, 2, 24, "m"), "RAPFGX": _w(0o2404, 2, 24, "m"),
    "RBRFGZ": _w(0o2406, 2, 24, "m"), "RAPFGZ": _w(0o2410, 2, 24, "m"),
    "VBRFGX": _w(0o2412, 2, 10, "m/cs"), "VAPFGX": _w(0o2414, 2, 10, "m/cs"),
    "VBRFGZ": _w(0o2416, 2, 10, "m/cs"), "VAPFGZ": _w(0o2420, 2, 10, "m/cs"),
    "ABRFGX": _w(0o2422, 2, -4, "m/cs2"), "AAPFGX": _w(0o2424, 2, -4, "m/cs2"),
    "ABRFGZ": _w(0o2426, 2, -4, "m/cs2"), "AAPFGZ": _w(0o2430, 2, -4, "m/cs2"),
    "VBRFG*": _w(0o2432, 2, 13, "m/cs"), "VAPFG*": _w(0o2434, 2, 13, "m/cs"),
    "ABRFG*": _w(0o2436, 2, -4, "m/cs2"), "AAPFG*": _w(0o2440, 2, -4, "m/cs2"),
    "JBRFG*": _w(0o2442, 2, -21, "m/cs3"), "JAPFG*": _w(0o2444, 2, -21, "m/cs3"),
    "GAINBRAK": _w(0o2446, 2, 0, "1"), "GAINAPPR": _w(0o2450, 2, 0, "1"),
    "TCGFBRAK": _w(0o2452, 1, 17, "cs"), "TCGIBRAK": _w(0o2453, 1, 17, "cs"),
    "TCGFAPPR": _w(0o2454, 1, 17, "cs"), "TCGIAPPR": _w(0o2455, 1, 17, "cs"),
    "VIGN": _w(0o2456, 2, 10, "m/cs"), "RIGNX": _w(0o2460, 2, 24, "m"), "RIGNZ": _w(0o2462, 2, 24, "m"),
    "KIGNX": _w(0o2464, 2, 4, "1"), "KIGNY": _w(0o2466, 2, -16, "1/m"), "KIGNV": _w(0o2470, 2, 18, "cs"),
    "LOWCRIT": _w(0o2472, 1, 14, "pulse"), "HIGHCRIT": _w(0o2473, 1, 14, "pulse"),
    "TAUHZ": _w(0o2474, 1, 11, "cs", "P66 horizontal time constant"), "QHZ": _w(0o2475, 1, 0, "1"),
    # RECONSTRUCTED(AHZLIM scaling): B-4 m/cs^2 gives 0.572 m/s^2 = GM tan 19.4 deg, the 20 deg tilt limit
    "AHZLIM": _w(0o2476, 1, -4, "m/cs2"),
    "2LATE466": _w(0o2477, 2, 28, "cs"),
    "DELQFIX": _w(0o2503, 2, 24, "m"),
    "LRVMAX": _w(0o2511, 1, 7, "m/cs"), "LRVF": _w(0o2512, 1, 7, "m/cs"),
    "LRWVZ": _w(0o2513, 1, 0, "1"), "LRWVY": _w(0o2514, 1, 0, "1"), "LRWVX": _w(0o2515, 1, 0, "1"),
    "LRWVFZ": _w(0o2516, 1, 0, "1"), "LRWVFY": _w(0o2517, 1, 0, "1"), "LRWVFX": _w(0o2520, 1, 0, "1"),
    "LRWVFF": _w(0o2521, 1, 0, "1"),
    **{f"ABSC{i}": _w(0o2522 + i, 1, 18, "m", "terrain model abscissa") for i in range(5)},
    **{f"SLOPE{i}": _w(0o2527 + i, 1, 6, "1", "terrain model slope") for i in range(5)},
    "RODSCALE": _w(0o2534, 1, -7, "m/cs"), "TAUROD": _w(0o2535, 2, 9, "cs"), "LAG/TAU": _w(0o2537, 2, 0, "1"),
    "MINFORCE": _w(0o2541, 2, 12, "1e4N"), "MAXFORCE": _w(0o2543, 2, 12, "1e4N"),
    **{f"RLS{c}": _w(0o2020 + 2 * i, 2, 27, "m", "site vector, Moon-fixed") for i, c in enumerate("XYZ")},
    "TLAND": _w(0o2026, 2, 28, "cs", "planned landing time (GET)"),
    "MASS": _w(0o1243, 2, 16, "kg", "onboard mass estimate"),
    **_COMMON_E6_E7,
}

PROGRAMS = {
    "luminary099": {**_L099_E5, "MASS": _w(0o1244, 2, 16, "kg", "onboard mass estimate")},
    "luminary116": {**_L099_E5, "MASS": _w(0o1243, 2, 16, "kg", "onboard mass estimate")},
    "luminary178": _L210_E5,
    "luminary210": _L210_E5,
}
#: the flight programs of the built-in missions (docs/equations.md#missions)
MISSION_PROGRAMS = {"apollo11": "luminary099", "apollo12": "luminary116", "apollo14": "luminary178",
                    "apollo15": "luminary210", "apollo16": "luminary210", "apollo17": "luminary210"}


def ones(w: int) -> int:
    """A 15-bit ones'-complement word as a signed integer (77777 is -0 = 0)."""
    if not 0 <= w <= 0o77777:
        raise ValueError(f"{w:o} is not a 15-bit word")
    return -(0o77777 - w) if w & 0o40000 else w


def read_padload(path) -> dict[int, int]:
    """``{address: word}`` of an ``LMPAD <octal address> <octal word>`` file (one-line errors; the
    reader is the emulator's, :func:`apollo_descent.agc.rope.load_padload`)."""
    from ..agc.rope import load_padload

    words = dict(load_padload(path))
    if not words:
        raise InputError(f"padload: {Path(path).name} has no LMPAD lines")
    return words


@dataclass(frozen=True)
class Decoded:
    name: str
    addr: int
    octal: tuple[str, ...]
    value: float  # in the program's unit
    unit: str
    si: float
    si_unit: str
    what: str


def decode(words: dict[int, int], program: str) -> dict[str, Decoded]:
    """Every named word of ``program``'s assignments present in ``words``."""
    try:
        amap = PROGRAMS[program]
    except KeyError:
        raise InputError(f"--program: {program!r} is not a known flight program; allowed: "
                         f"{', '.join(PROGRAMS)}") from None
    out = {}
    for name, wd in amap.items():
        addrs = [wd.addr + i for i in range(wd.n)]
        if any(a not in words for a in addrs):
            continue
        if wd.n == 1:
            x = ones(words[addrs[0]]) * 2.0 ** (wd.B - 14)
        else:
            x = (ones(words[addrs[0]]) + ones(words[addrs[1]]) * 2.0 ** -14) * 2.0 ** (wd.B - 14)
        f, su = UNITS[wd.unit]
        out[name] = Decoded(name, wd.addr, tuple(f"{words[a]:05o}" for a in addrs), x, wd.unit, x * f, su, wd.what)
    return out


def get(dec: dict[str, Decoded], name: str) -> float:
    try:
        return dec[name].si
    except KeyError:
        raise InputError(f"padload: the load has no {name} word for this program "
                         "(wrong --program, or not a descent load)") from None


def gethms(seconds: float) -> str:
    h = int(seconds // 3600)
    m = int((seconds - 3600 * h) // 60)
    return f"{h:03d}:{m:02d}:{seconds - 3600 * h - 60 * m:05.2f}"


def site_lat_long(dec) -> tuple[float, float, float]:
    """(latitude deg, longitude deg, radius m) of the pad RLS vector (Moon-fixed X, Y, Z)."""
    x, y, z = (get(dec, f"RLS{c}") for c in "XYZ")
    r = math.sqrt(x * x + y * y + z * z)
    return math.degrees(math.asin(z / r)), math.degrees(math.atan2(y, x)), r


def _vec(dec, pre, comp="XZ"):
    return [get(dec, f"{pre}X"), get(dec, f"{pre}Y") if f"{pre}Y" in dec else 0.0, get(dec, f"{pre}Z")]


def scenario_table(dec: dict[str, Decoded], program: str, name: str = "padload") -> dict:
    """A scenario table (TOML-ready dict) from the decoded load: targets in the flown form (RTG/VTG/ATG
    and the starred JTG_Z = JBRFG*/JAPFG* per phase), ignition inputs, site, the pad words in their pad
    form ([pad]: TLAND, MASS, HIASCENT, IGNAOSQ/R, LEADTIME stored negative, LAG_TAU, TCG*, radar
    weights, the terrain model ...). What the load does not hold (the LM's true mass at PDI, the orbit,
    the crew) keeps the scenario defaults and must be completed by hand."""
    lat, lon, rls = site_lat_long(dec)
    s = lambda k: round(get(dec, k), 6)  # noqa: E731
    targets = {"set": "custom"}
    for pre, ph in (("BR", "braking"), ("AP", "approach")):
        targets[f"{ph}_RTG"] = [f"{round(v, 4)} m" for v in _vec(dec, f"R{pre}FG")]
        targets[f"{ph}_VTG"] = [f"{round(v, 5)} m/s" for v in _vec(dec, f"V{pre}FG")]
        targets[f"{ph}_ATG"] = [f"{round(v, 6)} m/s^2" for v in _vec(dec, f"A{pre}FG")]
        targets[f"{ph}_JTG_Z"] = float(f"{get(dec, f'J{pre}FG*'):.6g}")
    ignition = {"RBRIG_X": f"{s('RIGNX'):.1f} m", "RBRIG_Z": f"{s('RIGNZ'):.1f} m",
                "VBRIG": f"{s('VIGN'):.3f} m/s", "K_X": s("KIGNX"), "K_Y": float(f"{get(dec, 'KIGNY'):.6g}"),
                "K_V": f"{s('KIGNV'):.2f} s"}
    pad: dict = {"TLAND": gethms(get(dec, "TLAND")), "MASS": f"{s('MASS'):.1f} kg",
                 "HIASCENT": f"{s('HIASCENT'):.0f} kg",
                 "IGNAOSQ": f"{get(dec, 'IGNAOSQ'):.6g} rad/s^2", "IGNAOSR": f"{get(dec, 'IGNAOSR'):.6g} rad/s^2",
                 "LEADTIME": f"{s('LEADTIME'):.2f} s", "DELTTFAP": f"{s('DELTTFAP'):.2f} s",
                 "TENDBRAK": f"{s('TENDBRAK'):.2f} s", "TENDAPPR": f"{s('TENDAPPR'):.2f} s",
                 "ZOOMTIME": f"{s('ZOOMTIME'):.2f} s", "RPCRTIME": f"{s('RPCRTIME'):.2f} s"}
    for k in ("TCGFBRAK", "TCGIBRAK", "TCGFAPPR", "TCGIAPPR"):
        pad[k] = f"{s(k):.2f} s"
    pad["LOWCRIT"] = round(dec["LOWCRIT"].value)
    pad["HIGHCRIT"] = round(dec["HIGHCRIT"].value)
    pad["TAUROD"] = f"{s('TAUROD'):.3f} s"
    pad["LAG_TAU"] = round(dec["LAG/TAU"].value, 5)
    pad["MINFORCE"] = f"{s('MINFORCE'):.1f} N"
    pad["MAXFORCE"] = f"{s('MAXFORCE'):.1f} N"
    pad["RODSCALE"] = f"{s('RODSCALE'):.4f} m/s"
    pad["DELQFIX"] = f"{s('DELQFIX'):.2f} m"
    pad["LRHMAX"] = f"{s('LRHMAX'):.0f} m"
    pad["LRWH"] = round(get(dec, "LRWH"), 4)
    pad["LRVMAX"] = f"{s('LRVMAX'):.2f} m/s"
    pad["LRVF"] = f"{s('LRVF'):.2f} m/s"
    for k in ("LRWVX", "LRWVY", "LRWVZ", "LRWVFX", "LRWVFY", "LRWVFZ", "LRWVFF"):
        pad[k] = round(get(dec, k), 4)
    if "VELBIAS" in dec:
        pad["VELBIAS"] = f"{s('VELBIAS'):.4f} m/s"
    if "TAUHZ" in dec:
        pad["TAUHZ"] = f"{s('TAUHZ'):.2f} s"
        pad["QHZ"] = round(get(dec, "QHZ"), 5)
    if "TAUVERT" in dec:
        pad["TAUVERT"] = f"{s('TAUVERT'):.2f} s"
        pad["V2FG_X"] = f"{s('V2FGX'):.4f} m/s"
    if "LRALPHA" in dec:
        for k in ("LRALPHA", "LRBETA1", "LRALPHA2", "LRBETA2"):
            pad[k] = f"{math.degrees(get(dec, k)):.3f} deg"
    navigation = {}
    if "ABSC0" in dec:
        pad["ABSC"] = [f"{get(dec, f'ABSC{i}') / FT:.0f} ft" for i in range(5)]
        pad["SLOPE"] = [round(get(dec, f"SLOPE{i}"), 6) for i in range(5)]
        navigation["terrain_model"] = True
    table = {
        "name": name,
        "description": f"decoded from a flown erasable load with {program}",
        "constants": program,
        "site": {"radius": f"{rls:.0f} m", "latitude": f"{lat:.4f} deg", "longitude": f"{lon:.4f} deg"},
        "targets": targets, "ignition": ignition, "pad": pad,
    }
    if navigation:
        table["navigation"] = navigation
    return table


def to_toml(table: dict, header: str = "") -> str:
    """A small TOML writer for scenario tables (strings, numbers, booleans, lists, one table level)."""

    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, float):
            return repr(v)
        if isinstance(v, int):
            return str(v)
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + "}"
        raise TypeError(type(v))

    lines = [header.rstrip()] if header else []
    for k, v in table.items():
        if not isinstance(v, dict):
            lines.append(f"{k} = {val(v)}")
    for k, v in table.items():
        if isinstance(v, dict):
            lines.append("")
            lines.append(f"[{k}]")
            for kk, vv in v.items():
                lines.append(f"{_key(kk)} = {val(vv)}")
    return "\n".join(lines) + "\n"


def _key(k: str) -> str:
    return k if all(c.isalnum() or c in "_-" for c in k) else f'"{k}"'
