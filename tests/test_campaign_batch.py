"""Compiled campaign batches (campaign/batch.py): the rows equal the per-run path's bit for bit."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from apollo_descent.campaign import batch, runner
from apollo_descent.campaign.dispersions import load_spec
from apollo_descent.jit import NOJIT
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
    if not NOJIT:  # two compiled kernels, each with its own disk-cache entry (batch._renamed)
        assert batch.fly_many_parallel.targetoptions.get("parallel")
        assert not batch.fly_many.targetoptions.get("parallel")
        assert batch.fly_many_parallel._cache._cache_file._index_path != batch.fly_many._cache._cache_file._index_path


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


# ---------------------------------------------------------------------------------------------
# the batch's draws (dispersions.draw_batch) and packing (batch.prepare_batch)
# ---------------------------------------------------------------------------------------------
def _bits(x) -> bytes:
    return np.float64(x).tobytes()


def test_seed_words_and_pcg64_states_are_numpys():
    """The batch's SeedSequence words and PCG64 states are numpy's own, for small and multi-word master
    seeds, the first and the last run ids, both children (inputs 0, noise 1)."""
    from apollo_descent.campaign import dispersions as D  # noqa: N812

    ids = [0, 1, 2, 3, 99, 12345, 2**31, 2**32 - 1]
    for master in (0, 7, 2**32 - 1, 2**32, 2**64 + 5, 2**127 + 99):
        for child in (0, 1):
            words = D.seed_words(master, ids, child, 8)
            for j, i in enumerate(ids):
                ref = np.random.SeedSequence(master, spawn_key=(i, child)).generate_state(8, np.uint32)
                assert words[j].tolist() == ref.tolist(), (master, i, child)
        states = D.pcg64_states(master, ids)
        for (state, inc), i in zip(states, ids, strict=True):
            ref = np.random.PCG64(np.random.SeedSequence(master, spawn_key=(i, 0))).state["state"]
            assert (state, inc) == (ref["state"], ref["inc"])
        assert D.noise_seeds(master, ids).tolist() == [runner.run_seeds(master, i)[1] for i in ids]
    with pytest.raises(Exception, match="run ids"):
        D.seed_words(0, [2**32], 0, 1)


def test_draw_batch_gives_each_runs_draws_bit_for_bit():
    """draw_batch equals draw() with each run's own generator: plain normals and uniforms (taken in one call
    per run of items), a truncnormal's rejection and choices (taken one by one) in between."""
    from apollo_descent.campaign import dispersions as D  # noqa: N812
    from apollo_descent.sim.scenario import build_scenario

    raw, src = read_scenario_file("apollo11")
    base = build_scenario(raw, src)
    mixed = load_spec({"disperse": [
        {"key": "radar.range_bias", "dist": "normal", "sigma": "2 m"},
        {"key": "vehicle.max_thrust_pct", "dist": "truncnormal", "sigma": 2.0, "low": 91.5, "high": 94.5},
        {"key": "radar.velocity_bias", "dist": "uniform", "half_width": "0.2 m/s"},
        {"key": "radar.acquisition_delay", "dist": "uniform", "low": 0.5, "high": 4.0},
        {"key": "radar.enabled", "dist": "choice", "values": [True, False]},
        {"key": "vehicle.mass", "dist": "choice", "values": ["15000 kg", "15100 kg"], "weights": [1, 3]},
        {"key": "vehicle.thrust_scale_error", "dist": "normal", "sigma": 0.01, "mean": 0.002}]})
    for spec in (load_spec("apollo11"), mixed):
        nominal = D.nominal_values(spec, base)
        ids = list(range(60)) + [10**6]
        cols = D.draw_batch(spec, 5, ids, nominal)
        assert list(cols) == spec.keys
        for j, i in enumerate(ids):
            ref = D.draw(spec, np.random.default_rng(np.random.SeedSequence(5, spawn_key=(i, 0))), nominal)
            for k, v in ref.items():
                w = cols[k][j]
                if isinstance(v, (str, bool)):
                    assert type(w) is type(v) and w == v
                else:
                    assert _bits(v) == _bits(w), (k, i, v, w)
    # the truncnormal is drawn by itself (its window is 1.5 sigma wide: about half the first draws are rejected)
    assert D._segments(mixed)[1] == ("s", 1, 2)


def _inputs_identical(old, noise, drawn, inputs):
    for j, (_, seed, d, inp) in enumerate(old):
        assert seed == noise[j]
        if isinstance(inp, str):
            assert inputs[j] == inp
            continue
        assert batch._digest(inp) == batch._digest(inputs[j]), f"run {j}: packed inputs differ"
        for k, v in d.items():
            assert _bits(v) == _bits(drawn[k][j])


@pytest.mark.parametrize("name,spec,seed", [
    ("apollo11", "builtin", 0),
    ("apollo11", {"disperse": [{"key": "vehicle.mass", "dist": "uniform", "low": "17000 kg", "high": "21000 kg"},
                               {"key": "radar.range_bias", "dist": "normal", "sigma": "2 m"}]}, 3),
    ("apollo12", {"disperse": [{"key": "radar.range_bias", "dist": "normal", "sigma": "2 m"},
                               {"key": "navigation.initial_altitude_error", "dist": "normal", "sigma": "300 m"}]}, 9),
    ("apollo11", {"disperse": [{"key": "vehicle.thrust_scale_error", "dist": "normal", "sigma": 0.01},
                               {"key": "ignition.K_V", "dist": "normal", "sigma": 0.01}]}, 4),
])
def test_prepare_batch_packs_what_prepare_runs_packs(name, spec, seed, monkeypatch):
    """The batch's draws, range checks and packing (shared parts once, per run only what the dispersed keys
    reach) give each run the inputs, noise seed, draws and error text of the run-by-run preparation; and
    the batch's own packing is what is used: flight_inputs packs only the first run and the guard's run."""
    from apollo_descent.sim import run as R  # noqa: N812

    raw, src = read_scenario_file(name)
    spec = load_spec("apollo11").raw if spec == "builtin" else spec
    ids = list(range(14))
    old = batch.prepare_runs(raw, src, spec, seed, ids, runner.CAMPAIGN_HISTORY_INTERVAL)
    calls = []
    real = R.flight_inputs
    monkeypatch.setattr(R, "flight_inputs", lambda sc, *a: calls.append(1) or real(sc, *a))
    noise, drawn, inputs = batch.prepare_batch(raw, src, spec, seed, ids, runner.CAMPAIGN_HISTORY_INTERVAL)
    _inputs_identical(old, noise, drawn, inputs)
    assert len(calls) == 2


def test_packer_falls_back_to_flight_inputs_when_they_differ(monkeypatch):
    """The guard: when sim.run.flight_inputs packs differently from the batch's own packing (as after a change
    to it), every run of the batch takes flight_inputs."""
    from apollo_descent.sim import run as R  # noqa: N812

    real = R.flight_inputs

    def changed(sc, *a):
        (K, P, RDR, PAD, FL, CREW, TERR), nh = real(sc, *a)
        return (K, P._replace(MASS0=P.MASS0 + 1.0), RDR, PAD, FL, CREW, TERR), nh

    calls = []
    monkeypatch.setattr(R, "flight_inputs", lambda sc, *a: calls.append(1) or changed(sc, *a))
    raw, src = read_scenario_file("apollo11")
    spec = load_spec("apollo11").raw
    old = batch.prepare_runs(raw, src, spec, 2, list(range(5)), runner.CAMPAIGN_HISTORY_INTERVAL)
    del calls[:]
    _inputs_identical(old, *batch.prepare_batch(raw, src, spec, 2, list(range(5)), runner.CAMPAIGN_HISTORY_INTERVAL))
    assert len(calls) == 5  # the first run, the guard's run (its own packing refused), then every other run
    monkeypatch.setattr(R, "flight_inputs", real)
    _, _, inputs = batch.prepare_batch(raw, src, spec, 2, list(range(5)), runner.CAMPAIGN_HISTORY_INTERVAL)
    assert inputs[3][0][1].MASS0 + 1.0 == old[3][3][0][1].MASS0  # the check above saw the changed packing
