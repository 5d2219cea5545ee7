"""The outcome of one flight: event timeline, touchdown summary, alarms, time histories.

Times ``t`` are seconds from DPS ignition. Event values are truth (altitude above the landing-site
radius, its rate, speed over the surface, ground range to the current, possibly redesignated,
site, thrust in percent of the 46 706 N rated thrust).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# the output format (history columns, event and touchdown fields) is defined once, in sim/outputs.py
from .outputs import EVENT_FIELDS, HISTORY_COLUMNS, TOUCHDOWN_FIELDS  # noqa: F401  (re-exported)

OUTCOMES = ("landed", "hard_landing", "out_of_propellant", "crashed", "aborted")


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
