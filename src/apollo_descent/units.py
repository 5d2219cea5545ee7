"""Exact conversion factors to SI, and nothing else (plus the tiny parser for "30000 ft").

Inside the package everything is SI (m, s, kg, N, rad). Feet, degrees and percent of rated thrust
appear only at the edges: scenario files and displays.
"""

from __future__ import annotations

import functools
import math

FT = 0.3048  # m, exact (international foot)
LBM = 0.45359237  # kg, exact
LBF = 4.4482216152605  # N, exact (lbm * g0)
G0 = 9.80665  # m/s^2, exact (standard gravity)
DEG = math.pi / 180.0  # rad
NMI = 1852.0  # m, exact
KM = 1000.0

#: F_RATED of the descent engine, R-695 "rated thrust of 46 706 newtons" (= 10 500 lbf).
F_RATED = 46706.0
#: Lunar gravitational parameter, m^3/s^2 [L099 CONTROLLED_CONSTANTS MUM].
MU_MOON = 4.902778e12

# unit word -> (factor to SI, dimension)
_UNITS = {
    "m": (1.0, "length"), "km": (KM, "length"), "ft": (FT, "length"), "nmi": (NMI, "length"),
    "s": (1.0, "time"), "min": (60.0, "time"), "ms": (1e-3, "time"),
    "kg": (1.0, "mass"), "lb": (LBM, "mass"), "lbm": (LBM, "mass"),
    "n": (1.0, "force"), "lbf": (LBF, "force"),
    "m/s": (1.0, "speed"), "ft/s": (FT, "speed"), "fps": (FT, "speed"),
    "m/s2": (1.0, "acceleration"), "m/s^2": (1.0, "acceleration"), "ft/s2": (FT, "acceleration"),
    "ft/s^2": (FT, "acceleration"),
    "rad": (1.0, "angle"), "deg": (DEG, "angle"), "mrad": (1e-3, "angle"),
    "rad/s": (1.0, "rate"), "deg/s": (DEG, "rate"), "deg/h": (DEG / 3600.0, "rate"),
    "deg/hr": (DEG / 3600.0, "rate"), "rad/h": (1.0 / 3600.0, "rate"),
    "rad/s2": (1.0, "angular_accel"), "rad/s^2": (1.0, "angular_accel"),
    "deg/s2": (DEG, "angular_accel"), "deg/s^2": (DEG, "angular_accel"),
    "%": (0.01, "fraction"), "pct": (0.01, "fraction"), "ppm": (1e-6, "fraction"),
    "ug": (1e-6 * G0, "acceleration"), "µg": (1e-6 * G0, "acceleration"),
}


def parse_quantity(value, dimension: str | None = None) -> float:
    """Return ``value`` in SI. Numbers pass through; strings like ``"30000 ft"`` are converted.

    ``dimension`` (e.g. ``"length"``) restricts the allowed units. Raises ``ValueError`` with a
    message naming the value and the allowed units.
    """
    if isinstance(value, bool):
        raise ValueError(f"{value!r} is not a number")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise ValueError(f"{value!r} is not a number or a quantity string such as '30000 ft'")
    return _parse_text(value, dimension)


@functools.lru_cache(maxsize=4096)
def _parse_text(value: str, dimension: str | None) -> float:
    """:func:`parse_quantity` of a string (cached: campaigns validate the same scenario text for
    every run)."""
    text = value.strip()
    allowed = sorted(u for u, (_, d) in _UNITS.items() if dimension is None or d == dimension)
    for i in range(len(text), 0, -1):
        head, tail = text[:i].strip(), text[i:].strip().lower()
        try:
            number = float(head)
        except ValueError:
            continue
        if tail == "":
            return number
        if tail in _UNITS:
            factor, dim = _UNITS[tail]
            if dimension is not None and dim != dimension:
                break
            return number * factor
        break
    raise ValueError(f"{value!r} is not a {dimension or 'quantity'}; allowed units: {', '.join(allowed)}")
