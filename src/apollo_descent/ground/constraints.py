"""Targeting constraint sets: the inputs of the ground targeting program (R-695 Figs 21, 22).

A constraint set is a TOML table with a top-level ``scenario`` (the descent flown in the loop) and
the tables ``[approach]`` (:class:`~apollo_descent.ground.targeting_approach.ApproachConstraints`),
``[braking]`` (:class:`~apollo_descent.ground.targeting.BrakingConstraints`) and optionally
``[sweep]`` (TAPM, TAPI fixed instead of swept). Every error is one line naming the field.
"""

from __future__ import annotations

from importlib import resources

from ..errors import InputError
from ..tomlfiles import parse_table, read_toml
from .targeting import BrakingConstraints
from .targeting_approach import ApproachConstraints

TOP_KEYS = ("scenario", "approach", "braking", "sweep")


def _folder():
    return resources.files("apollo_descent") / "scenarios" / "constraints"


def constraint_set_names() -> list[str]:
    """Built-in targeting constraint sets (``r695``, ``apollo11``)."""
    return sorted(p.name[:-5] for p in _folder().iterdir() if p.name.endswith(".toml"))


def load_constraints(name_or_path: str | dict = "r695") -> dict:
    """A targeting constraint set: a built-in name, a TOML path or an already-read table.

    Returns {"scenario", "approach": ApproachConstraints, "braking": BrakingConstraints,
    "TAPM", "TAPI", "source"} (TAPM/TAPI None: swept).
    """
    builtins = {n: _folder() / f"{n}.toml" for n in constraint_set_names()}
    raw, src = read_toml(name_or_path, builtins, "constraints", "built-in constraint set", lambda n: n)
    if not raw and not isinstance(name_or_path, dict):
        raise InputError(f"constraints: {src} is empty; give at least one of {', '.join(TOP_KEYS)} (or a built-in "
                         f"set: {', '.join(sorted(builtins))})")
    bad = set(raw) - set(TOP_KEYS)
    if bad:
        raise InputError(f"constraints: unknown key {sorted(bad)[0]!r} in {src}; allowed: {', '.join(TOP_KEYS)}")
    scenario = raw.get("scenario", "r695")
    if not isinstance(scenario, str) or not scenario:
        raise InputError(f"constraints.scenario: {scenario!r} in {src} is not a scenario name or file")
    sweep = parse_table(raw.get("sweep", {}), {"TAPM": "time", "TAPI": "time"}, "constraints.sweep")
    return {"scenario": scenario, "approach": ApproachConstraints.from_dict(raw.get("approach", {})),
            "braking": BrakingConstraints.from_dict(raw.get("braking", {})), "TAPM": sweep.get("TAPM"),
            "TAPI": sweep.get("TAPI"), "source": src}
