"""The few names users need.

>>> from apollo_descent import api
>>> sc = api.load_scenario("apollo11", ["vehicle.mass=15200 kg"])
>>> r = api.fly(sc)
>>> r.outcome, r.summary["touchdown"], r.history().tail()
"""

from __future__ import annotations

from .errors import InputError
from .sim.result import Result
from .sim.scenario import Scenario, builtin_names, load_scenario

__all__ = ["InputError", "Result", "Scenario", "builtin_names", "fly", "load_scenario"]


def fly(scenario: Scenario | str = "apollo11", overrides=None) -> Result:
    """Fly one closed-loop descent from P63 keying to touchdown and return its :class:`Result`.

    ``scenario`` is a :class:`Scenario` or a built-in name / TOML path (then ``overrides`` apply).
    """
    if isinstance(scenario, str):
        scenario = load_scenario(scenario, overrides)
    elif overrides:
        raise InputError("fly: overrides apply only when the scenario is given by name or path")
    if not isinstance(scenario, Scenario):
        raise InputError(f"fly: {type(scenario).__name__} is not a Scenario or a scenario name")
    from .sim.run import fly_scenario

    return fly_scenario(scenario)
