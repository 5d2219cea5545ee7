"""The outcome of one flight: event timeline, touchdown summary, alarms, time histories.

Times ``t`` are seconds from DPS ignition. Event values are truth (altitude above the landing-site
radius, its rate, speed over the surface, ground range to the current, possibly redesignated,
site, thrust in percent of the 46 706 N rated thrust).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

OUTCOMES = ("landed", "hard_landing", "out_of_propellant", "crashed", "aborted")

EVENT_FIELDS = (
    "name", "t", "altitude_m", "altitude_rate_mps", "horizontal_velocity_mps", "range_to_site_m",
    "mass_kg", "thrust_pct",
)
TOUCHDOWN_FIELDS = (
    "vertical_velocity_mps", "horizontal_velocity_mps", "tilt_deg", "miss_distance_m",
    "propellant_remaining_kg",
)

#: History columns (all float arrays of one length), with units, for plots and the DataFrame.
HISTORY_COLUMNS = {
    "t": "s from DPS ignition",
    "phase": "program: 63, 64, 65, 66 (0 before throttle-up)",
    "altitude_m": "m above the landing-site radius (truth)",
    "altitude_rate_mps": "m/s (truth)",
    "downrange_m": "m, along-track surface distance to the current site, negative before it (truth)",
    "crossrange_m": "m, + = LM to the right of the site (along YG) (truth)",
    "range_to_site_m": "m, ground range to the current site (truth)",
    "horizontal_velocity_mps": "m/s over the surface (truth)",
    "forward_velocity_mps": "m/s over the surface toward the site (truth)",
    "thrust_pct": "% of rated thrust, actual",
    "thrust_cmd_pct": "% of rated thrust, guidance thrust command FC of THROT",
    "pitch_deg": "deg, thrust axis XB from the local vertical (truth)",
    "lpd_deg": "deg, LPD angle (onboard, P64)",
    "T_s": "s, target-referenced time of the current phase (onboard)",
    "mass_kg": "kg (truth)",
    "mass_est_kg": "kg (onboard estimate)",
    "propellant_kg": "kg remaining (truth)",
    "nav_alt_err_m": "m, navigated minus true altitude above the site radius (at PIPA times)",
    "throttle_policy": "THROT policy 1-4 of the last pass",
    "lr_delta_h_m": "m, displayed Delta-H: landing-radar minus computed altitude (last reading)",
    "lr_altitude_m": "m, altitude measured by the landing radar along the vertical (last reading)",
    "nav_alt_rate_err_mps": "m/s, navigated minus true altitude rate",
    "nav_hvel_err_mps": "m/s, magnitude of the navigated minus true horizontal velocity",
    "nav_altitude_m": "m, navigated altitude above the landing-site radius (HCALC)",
    "altitude_above_site_radius_m": "m, true altitude above the landing-site radius",
}


@dataclass
class Result:
    """One flown descent. Build with the closed loop (:func:`apollo_descent.api.fly`)."""

    scenario: str
    outcome: str
    events: list[dict]
    touchdown: dict
    propellant_used_kg: float
    alarms: list[dict]
    history_arrays: dict[str, np.ndarray] = field(repr=False)
    info: dict = field(default_factory=dict)  # anything else worth keeping (ignition iterations, TIG...)

    def __post_init__(self):
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome: {self.outcome!r} is not one of {', '.join(OUTCOMES)}")

    # -- access ------------------------------------------------------------------------------------
    def event(self, name: str) -> dict | None:
        """The first event called ``name``, or None."""
        for e in self.events:
            if e["name"] == name:
                return e
        return None

    @property
    def summary(self) -> dict:
        """The JSON object of ``apollo-descent fly --json``."""
        return {
            "scenario": self.scenario,
            "outcome": self.outcome,
            "events": [{k: _clean(e[k]) for k in EVENT_FIELDS} for e in self.events],
            "touchdown": {k: _clean(self.touchdown.get(k)) for k in TOUCHDOWN_FIELDS},
            "propellant_used_kg": _clean(self.propellant_used_kg),
            "alarms": [{"code": a["code"], "t": _clean(a["t"])} for a in self.alarms],
        }

    def history(self):
        """Time histories as a pandas DataFrame (pandas imported here, on demand)."""
        import pandas as pd

        return pd.DataFrame({k: np.asarray(v) for k, v in self.history_arrays.items()})

    # -- display (notebooks, the REPL): report/display.py --------------------------------------------
    def __repr__(self) -> str:
        from ..report.display import result_repr

        return result_repr(self)

    def _repr_html_(self) -> str:
        from ..report.display import result_html

        return result_html(self)

    def plot(self, kind: str = "profile"):
        """A matplotlib Figure of this descent: ``profile`` (default), ``thrust``, ``altitude_rate``,
        ``attitude``, ``propellant``, ``radar`` or ``navigation`` (the plots of ``fly --out``)."""
        from ..report.display import result_plot

        return result_plot(self, kind)


def _clean(x):
    """JSON-safe scalar: numpy -> Python, NaN -> None (never a silent NaN in output)."""
    if x is None or isinstance(x, str):
        return x
    if isinstance(x, (np.integer, int)) and not isinstance(x, bool):
        return int(x)
    xf = float(x)
    if math.isnan(xf) or math.isinf(xf):
        return None
    return xf
