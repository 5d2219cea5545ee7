"""Notebook helpers: a campaign in memory with a progress bar, a campaign directory as a
DataFrame, and two flights compared.

>>> from apollo_descent import api
>>> df = api.campaign("apollo11", runs=20)            # doctest: +SKIP
>>> df.outcome.value_counts()                          # doctest: +SKIP
>>> api.compare(api.fly("apollo11"), api.fly("r695"))  # doctest: +SKIP

The rows of :func:`campaign` are those a ``montecarlo --out DIR`` campaign of the same scenario,
dispersions and seed stores (run i draws from the i-th child of the master seed), so a notebook
study and a stored campaign agree run for run.
"""

from __future__ import annotations

import math
import sys

from .errors import InputError


def _progress(total: int, enabled, desc: str):
    """A progress bar: tqdm's (the notebook widget where ipywidgets is there, text otherwise), or
    a one-line text bar on stderr when tqdm is not installed; a no-op when disabled."""

    class _Null:
        def update(self, k=1):
            pass

        def close(self):
            pass

    if not enabled:
        return _Null()
    try:
        from tqdm.auto import tqdm

        return tqdm(total=total, desc=desc, unit="run")
    except ImportError:
        pass

    class _Text(_Null):
        def __init__(self):
            self.done = 0

        def update(self, k=1):
            self.done += k
            w = 30
            f = int(w * self.done / max(total, 1))
            sys.stderr.write(f"\r{desc} [{'#' * f}{'.' * (w - f)}] {self.done}/{total}")
            sys.stderr.flush()

        def close(self):
            sys.stderr.write("\n")

    return _Text()


def campaign(scenario: str = "apollo11", runs: int = 100, dispersions: str | dict = "apollo11", seed: int = 0,
             overrides=None, progress: bool = True):
    """Fly a dispersed campaign in this process and return its rows as a pandas DataFrame (one row
    per run: ``run_id``, ``seed``, the drawn inputs ``in.*`` in SI, ``outcome``, touchdown values,
    event times ``t.*``), with a progress bar. ``dispersions``: a built-in spec name, a TOML path or
    a table (see :mod:`apollo_descent.campaign.dispersions`). For large campaigns use
    :func:`apollo_descent.api.monte_carlo` (several workers, rows stored as they finish)."""
    import pandas as pd

    from .campaign.dispersions import load_spec
    from .campaign.runner import fly_run
    from .sim.scenario import apply_overrides, build_scenario, read_scenario_file

    if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= 1_000_000:
        raise InputError(f"campaign: runs={runs!r} is not a run count; allowed: 1 to 1 000 000")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"campaign: seed={seed!r} is not a non-negative integer")
    raw, src = read_scenario_file(scenario)
    raw = apply_overrides(raw, overrides)
    build_scenario(raw, src)  # one-line errors before any flight
    spec = load_spec(dispersions)
    bar = _progress(runs, progress, f"campaign {src}")
    rows = []
    try:
        for i in range(runs):
            rows.append(fly_run(raw, src, spec.raw, seed, i))
            bar.update(1)
    finally:
        bar.close()
    df = pd.DataFrame(rows)
    df.attrs["campaign"] = {"scenario": src, "dispersions": spec.source, "seed": seed, "runs": runs}
    return df


def load_runs(outdir):
    """The finished rows of a campaign directory (``montecarlo --out DIR``) as a DataFrame."""
    from .campaign.runner import load_runs as _load

    return _load(outdir)


_EVENT_Q = (("t", "s"), ("altitude_m", "m"), ("altitude_rate_mps", "m/s"), ("horizontal_velocity_mps", "m/s"),
            ("range_to_site_m", "m"), ("mass_kg", "kg"), ("thrust_pct", "% of rated"))
_TD_Q = (("vertical_velocity_mps", "m/s"), ("horizontal_velocity_mps", "m/s"), ("tilt_deg", "deg"),
         ("miss_distance_m", "m"), ("propellant_remaining_kg", "kg"))


def compare(a, b, labels=("a", "b")):
    """Two flights side by side: a DataFrame with one row per (item, quantity): each event of
    either flight (its time, altitude, rates, range, mass, thrust), the touchdown values, the
    propellant used and the outcome; columns ``item``, ``quantity``, ``unit``, the two labels and
    ``difference`` (second minus first; NaN where an event is missing in one flight)."""
    import pandas as pd

    from .sim.result import Result

    for name, r in zip(labels, (a, b), strict=True):
        if not isinstance(r, Result):
            raise InputError(f"compare: {name} is a {type(r).__name__}, not a Result (from api.fly)")
    la, lb = labels

    def num(x):
        try:
            v = float(x)
        except (TypeError, ValueError):
            return math.nan
        return v

    rows = []
    names = list(dict.fromkeys([e["name"] for e in a.events] + [e["name"] for e in b.events]))
    for n in names:
        ea, eb = a.event(n), b.event(n)
        for q, unit in _EVENT_Q:
            va = num(ea[q]) if ea else math.nan
            vb = num(eb[q]) if eb else math.nan
            rows.append({"item": n, "quantity": q, "unit": unit, la: va, lb: vb, "difference": vb - va})
    for q, unit in _TD_Q:
        va, vb = num(a.touchdown.get(q)), num(b.touchdown.get(q))
        rows.append({"item": "touchdown", "quantity": q, "unit": unit, la: va, lb: vb, "difference": vb - va})
    va, vb = num(a.propellant_used_kg), num(b.propellant_used_kg)
    rows.append({"item": "flight", "quantity": "propellant_used_kg", "unit": "kg", la: va, lb: vb,
                 "difference": vb - va})
    df = pd.DataFrame(rows)
    df.attrs["outcomes"] = {la: a.outcome, lb: b.outcome}
    return df
