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


def agc_computer(rope, padload=None):
    """An emulated LGC (:class:`apollo_descent.agc.computer.Computer`) cold-started on a flown rope:
    a ``.binsource`` path, or a name like ``luminary099`` found in ``$APOLLO_DESCENT_ROPE``."""
    from .agc.computer import Computer
    from .agc.rope import resolve_rope

    return Computer(resolve_rope(str(rope)), padload=padload)


def constraint_set_names() -> list[str]:
    """Built-in targeting constraint sets (``r695``, ``apollo11``)."""
    from importlib import resources

    d = resources.files("apollo_descent") / "scenarios" / "constraints"
    return sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".toml"))


def load_constraints(name_or_path: str | dict = "r695") -> dict:
    """A targeting constraint set: a built-in name, a TOML path or an already-read table.

    Returns {"scenario", "approach": ApproachConstraints, "braking": BrakingConstraints,
    "TAPM", "TAPI"} (TAPM/TAPI None: swept).
    """
    from importlib import resources

    from .ground.targeting import BrakingConstraints
    from .ground.targeting_approach import ApproachConstraints
    from .tomlfiles import read_toml

    d = resources.files("apollo_descent") / "scenarios" / "constraints"
    builtins = {n: d / f"{n}.toml" for n in constraint_set_names()}
    raw, src = read_toml(name_or_path, builtins, "constraints", "built-in constraint set", lambda n: n)
    bad = set(raw) - {"scenario", "approach", "braking", "sweep"}
    if bad:
        raise InputError(f"constraints: unknown key {sorted(bad)[0]!r} in {src}; allowed: scenario, approach, "
                         "braking, sweep")
    sweep = raw.get("sweep", {})
    if not isinstance(sweep, dict) or set(sweep) - {"TAPM", "TAPI"}:
        raise InputError("constraints.sweep: allowed keys are TAPM and TAPI (fixed times, s; omit both to sweep)")
    from .units import parse_quantity

    def t(key):
        if key not in sweep:
            return None
        try:
            return parse_quantity(sweep[key], "time")
        except ValueError as e:
            raise InputError(f"constraints.sweep.{key}: {e}") from None

    return {"scenario": raw.get("scenario", "r695"), "approach": ApproachConstraints.from_dict(raw.get("approach", {})),
            "braking": BrakingConstraints.from_dict(raw.get("braking", {})), "TAPM": t("TAPM"), "TAPI": t("TAPI"),
            "source": src}


def target(constraints: str | dict = "r695", scenario: str | None = None, overrides=None, progress=None,
           fit_coefficients: bool = True, terminal_pitch_deg: float | None = None):
    """Run the ground targeting program (R-695 Figs 21 and 22) for a constraint set.

    The descent simulated in the loop is ``scenario`` (default: the constraint set's) with perfect
    navigation. Returns a :class:`apollo_descent.ground.targeting.TargetingResult`; its
    ``scenario_tables()`` are what ``fly --targets`` reads.
    """
    import copy
    import dataclasses
    import math

    from .ground.targeting import run_targeting
    from .sim.run import fly_scenario
    from .sim.scenario import apply_overrides, build_scenario, read_scenario_file

    c = load_constraints(constraints)
    b = c["braking"]
    if terminal_pitch_deg is not None:
        b = dataclasses.replace(b, theta_PBRF=math.radians(terminal_pitch_deg))
        b.check()
    raw, src = read_scenario_file(scenario or c["scenario"])
    raw = apply_overrides(raw, overrides)
    base = build_scenario(raw, src)  # validates the base scenario once, with clear errors

    def simulate(tables, extra=None):
        r = copy.deepcopy(raw)
        r["targets"] = dict(tables["targets"])
        r["ignition"] = dict(tables["ignition"])
        r.setdefault("constants_override", {}).update(tables["constants_override"])
        r.setdefault("radar", {})["enabled"] = False  # perfect navigation in the targeting loop
        for sec, vals in (extra or {}).items():
            r.setdefault(sec, {}).update(vals)
        return fly_scenario(build_scenario(r, "<targeting>"))

    orbit = {"perilune_altitude": base["orbit.perilune_altitude"], "apolune_altitude": base["orbit.apolune_altitude"],
             "crossrange": base["site.crossrange"], "site_radius": base["site.radius"]}
    # cold start from Apollo 11's ignition inputs (spec guidance.md §7.1), whatever targets the base
    # scenario carries, so that the result depends on the constraints only
    from .sim.scenario import APOLLO11_IGNITION

    ignition0 = dict(APOLLO11_IGNITION)
    return run_targeting(simulate, orbit, c["approach"], b, c["TAPM"], c["TAPI"], ignition0, fit_coefficients,
                         progress)


def monte_carlo(outdir, scenario: str = "apollo11", spec: str = "apollo11", runs: int = 100, seed: int = 0,
                overrides=None, workers: int | None = None, scheduler=None, resume: bool = False,
                batch_size: int | None = None, progress_stream=None) -> dict:
    """Run (or resume) a dispersed campaign into ``outdir`` (see :mod:`apollo_descent.campaign`).

    ``scheduler``: a Dask scheduler address (tcp://HOST:PORT) or a distributed.Client. Returns
    {"done", "new", "seconds", "startup_seconds", "rate"}: runs finished in all and new, wall time,
    the part of it spent compiling or loading the flight software and starting workers, and new
    runs per second of flying after that. The rows are in ``outdir/runs/*.parquet``.
    """
    from .campaign.dispersions import load_spec
    from .campaign.runner import CampaignConfig, run_campaign
    from .sim.scenario import apply_overrides, build_scenario, read_scenario_file

    if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= 10_000_000:
        raise InputError(f"--runs: {runs!r} is not a run count; allowed: 1 to 10 000 000")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"--seed: {seed!r} is not a non-negative integer")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InputError(f"--workers: {workers!r} is not a positive integer")
    if batch_size is not None and (isinstance(batch_size, bool) or not isinstance(batch_size, int)
                                   or not 1 <= batch_size <= 10_000):
        raise InputError(f"--batch: {batch_size!r} is not a batch size; allowed: 1 to 10 000")
    raw, src = read_scenario_file(scenario)
    raw = apply_overrides(raw, overrides)
    build_scenario(raw, src)  # one-line errors before anything is written
    sp = load_spec(spec)
    cfg = CampaignConfig(raw, src, sp.raw, sp.source, seed, runs)
    return run_campaign(outdir, cfg, workers=workers, scheduler=scheduler, resume=resume, batch_size=batch_size,
                        progress_stream=progress_stream)


def campaign_summary(outdir) -> dict:
    """Statistics of a campaign directory (see :func:`apollo_descent.campaign.summary.summarize`)."""
    from .campaign.runner import load_runs
    from .campaign.summary import summarize

    return summarize(load_runs(outdir))


def campaign_run_scenario(outdir, run_id: int) -> Scenario:
    """The scenario of run ``run_id`` of a campaign, to fly it again alone with its full history."""
    from .campaign.runner import read_manifest, scenario_for_run

    m = read_manifest(outdir)
    if isinstance(run_id, bool) or not isinstance(run_id, int) or not 0 <= run_id < m["runs"]:
        raise InputError(f"--run: {run_id!r} is not a run of this campaign; allowed: 0 to {m['runs'] - 1}")
    sc, _drawn, _noise = scenario_for_run(m["scenario"], m["scenario_source"], m["spec"], m["seed"], run_id)
    return sc
