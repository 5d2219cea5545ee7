"""The studies' names and default grids: plain constants (no numpy, numba or pandas), so that the
CLI can build its parser without importing the flight software."""

from __future__ import annotations

import math

#: The explicit point of the implicit parameter plane (R-695 Eqs 5-7): K_R = 12, K_V = -6.
EXPLICIT_PERIOD_RATIO = -math.pi / math.sqrt(3.0)
EXPLICIT_DAMPING = math.sqrt(3.0) / 2.0

#: Default implicit gains of the redesignation study: critically damped, period = |T|
#: (K_R = 4 pi^2 = 39.5, K_V = -12.6), about three times the explicit position gain (12).
DEFAULT_PERIOD_RATIO = -1.0
DEFAULT_DAMPING = 1.0

#: name -> (guidance equation, T criterion, label); P64 only, P63 as flown
VARIANTS = {
    "explicit": ("Eq 11", "Eq 12", "explicit Eq 11, T from Eq 12 (as flown)"),
    "implicit": ("Eq 3", "Eq 12", "implicit Eq 3, T from Eq 12"),
    "alternate": ("Eq 11", "position", "explicit Eq 11, T from zero downrange position error"),
    "implicit_alternate": ("Eq 3", "position", "implicit Eq 3, T from zero downrange position error"),
}

# redesignation study: times after P64 start (s), EL and AZ click counts
DEFAULT_TIMES = (30.0, 60.0, 90.0)
DEFAULT_EL = (-3, -1, 0, 1, 3)
DEFAULT_AZ = (-2, 0, 2)
QUICK_TIMES = (30.0,)
QUICK_EL = (-3, 0, 3)
QUICK_AZ = (0, 2)

# gains study: the (zeta, P/T) grid, the T criteria, the redesignation flown at each point
DEFAULT_DAMPINGS = (0.5, 0.7, EXPLICIT_DAMPING, 1.0, 1.5, 2.0)
DEFAULT_PERIOD_RATIOS = (-0.6, -0.8, -1.0, -1.25, EXPLICIT_PERIOD_RATIO, -2.5, -3.5, -5.0)
QUICK_DAMPINGS = (EXPLICIT_DAMPING, 1.0)
QUICK_PERIOD_RATIOS = (-1.0, EXPLICIT_PERIOD_RATIO)
CRITERIA = {"eq12": 0.0, "position": 1.0}
DEFAULT_REDESIGNATION = {"after_p64": 30.0, "az": 0, "el": 3}
