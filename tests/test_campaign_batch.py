"""Compiled campaign batches (campaign/batch.py): the rows equal the per-run path's bit for bit."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from apollo_descent.campaign import batch, runner
from apollo_descent.campaign.dispersions import load_spec
from apollo_descent.sim import outputs as O  # noqa: N812
from apollo_descent.sim.scenario import read_scenario_file


def _same(x, y) -> bool:
    """Equal values, floats bit for bit (NaN included)."""
    if isinstance(x, float) and isinstance(y, float):
        return struct.pack("<d", x) == struct.pack("<d", y)
    return type(x) is type(y) and x == y


def assert_tables_identical(old, new):
    assert new.column_names == old.column_names
    assert new.schema == old.schema
    for name in old.column_names:
        a, b = old.column(name).to_pylist(), new.column(name).to_pylist()
        bad = [i for i, (x, y) in enumerate(zip(a, b, strict=True)) if not _same(x, y)]
        assert not bad, f"column {name}: rows {bad[:5]} differ: {[a[i] for i in bad[:3]]} vs {[b[i] for i in bad[:3]]}"


def _job(spec, runs, seed=7):
    raw, src = read_scenario_file("apollo11")
    return (raw, src, spec, seed, list(range(runs)))


@pytest.mark.slow
def test_batch_rows_bit_identical_to_per_run_path():
    """20 dispersed runs of the built-in spec: the compiled batch gives the per-run rows, bit for bit."""
    job = _job(load_spec("apollo11").raw, 20)
    old = runner.rows_table(runner.run_batch_per_run(job))
    new = runner.run_batch(job)
    assert new.num_rows == 20
    assert_tables_identical(old, new)
    # the runs really differ (dispersed) and flew to the surface
    assert len(set(new.column("miss_distance_m").to_pylist())) == 20
    assert set(new.column("outcome").to_pylist()) <= {"landed", "hard_landing", "crashed", "out_of_propellant",
                                                      "aborted"}


@pytest.mark.slow
def test_batch_error_rows_and_full_build_fallback_identical():
    """Runs whose drawn values leave the scenario's ranges are error rows, as in the per-run path; a choice
    of a flag takes the full scenario build per run; both give the per-run rows."""
    spec = {"disperse": [
        {"key": "vehicle.mass", "dist": "uniform", "low": "17000 kg", "high": "21000 kg"},  # > 20 t: error
        {"key": "radar.range_bias", "dist": "normal", "sigma": "2 m"},
    ]}
    job = _job(spec, 12, seed=3)
    old = runner.rows_table(runner.run_batch_per_run(job))
    new = runner.run_batch(job)
    outcomes = new.column("outcome").to_pylist()
    assert "error" in outcomes and any(o != "error" for o in outcomes)
    assert_tables_identical(old, new)
    flag = {"disperse": [{"key": "radar.enabled", "dist": "choice", "values": [True, False]},
                         {"key": "vehicle.mass", "dist": "normal", "sigma": "40 kg"}]}
    s = load_spec(flag)
    raw, src = read_scenario_file("apollo11")
    base = runner._Worker.get(raw, src, s.raw)[0]
    assert not batch._fast_keys_ok(s, base)
    job = _job(flag, 6, seed=5)
    assert_tables_identical(runner.rows_table(runner.run_batch_per_run(job)), runner.run_batch(job))


def test_rows_from_arrays_event_names_and_alarms():
    """The array tabulation on hand-made output arrays: first event by time, a crash's touchdown named
    impact, alarm codes distinct, sorted as text, 401 written 00621 (octal) as a Result does."""
    n = 2
    EV = np.full((n, 8, O.EV_NCOL), np.nan)
    AL = np.full((n, 4, 2), np.nan)
    INFO = np.full((n, O.I_N), np.nan)
    COUNTS = np.zeros((n, 4), np.int64)
    code = {name: i for i, name in enumerate(O.EVENTS)}
    for r, (vv, evs, als) in enumerate((
            (-1.0, [("p64", 50.0), ("throttle_recovery", 20.0), ("p64", 10.0), ("touchdown", 70.0)], [1202, 401]),
            (-9.0, [("touchdown", 80.0), ("throttle_recovery", 30.0), ("p64", 60.0)], [1202, 1202]))):
        INFO[r, O.I_OUTCOME] = O.OUT_LANDED
        INFO[r, O.I_VV], INFO[r, O.I_VH], INFO[r, O.I_TILT] = vv, 0.5, 2.0
        for j, (name, t) in enumerate(evs):
            EV[r, j, 0], EV[r, j, 1] = code[name], t
        for j, c in enumerate(als):
            AL[r, j] = c, 1.0
        COUNTS[r] = 0, len(evs), len(als), 0
    EV[0, 5, 0], EV[0, 5, 1] = code["impact"], 1.0  # beyond the count: not an event
    cols = batch.rows_from_arrays(EV, AL, INFO, COUNTS)
    assert cols["outcome"] == ["landed", "crashed"]
    assert cols["t.p64"][0] == 10.0 and cols["t.p64"][1] == 60.0
    assert cols["t.touchdown"][0] == 70.0 and math.isnan(cols["t.touchdown"][1])
    assert math.isnan(cols["t.impact"][0]) and cols["t.impact"][1] == 80.0
    assert list(cols["throttle_duration_s"]) == [-10.0, 30.0]
    assert cols["alarms"] == ["00621,1202", "1202"]
    assert list(cols["n_alarms"]) == [2, 2]


@pytest.mark.slow
def test_numba_threads_over_the_runs_give_the_same_rows():
    """fly_batch(parallel=True): the same source compiled with numba threads over the runs (each thread
    seeds its own generator per flight) gives the serial batch's rows."""
    raw, src, spec, seed, ids = _job(load_spec("apollo11").raw, 6, seed=11)
    serial = batch.fly_batch(raw, src, spec, seed, ids, runner.CAMPAIGN_HISTORY_INTERVAL)
    threads = batch.fly_batch(raw, src, spec, seed, ids, runner.CAMPAIGN_HISTORY_INTERVAL, parallel=True)
    assert_tables_identical(serial, threads)


@pytest.mark.slow
def test_pad_loaded_scenario_fast_and_full_build_paths_identical():
    """A scenario with a [pad] load (onboard constants, pad MASS, terrain model from the pad): dispersing
    radar and state-vector errors takes the fast path, dispersing the mass (which the pad MASS's estimate
    error derives from) the full build; both give the per-run rows."""
    raw, src = read_scenario_file("apollo12")
    fast = {"disperse": [{"key": "radar.range_bias", "dist": "normal", "sigma": "2 m"},
                         {"key": "navigation.initial_altitude_error", "dist": "normal", "sigma": "300 m"}]}
    full = {"disperse": [{"key": "vehicle.mass", "dist": "normal", "sigma": "40 kg"}]}
    for spec, fast_path in ((fast, True), (full, False)):
        s = load_spec(spec)
        assert batch._fast_keys_ok(s, runner._Worker.get(raw, src, s.raw)[0]) is fast_path
        job = (raw, src, s.raw, 9, [0, 1, 2])
        old = runner.rows_table(runner.run_batch_per_run(job))
        new = runner.run_batch(job)
        assert "error" not in new.column("outcome").to_pylist()
        assert_tables_identical(old, new)
