"""The digital test set for the altimeter modulator and its error analysis (Electronics, 15 May 1967,
"Digital tester okays Apollo's altimeter"), and the noise figures derived from the signal model."""

from __future__ import annotations

import numpy as np
import pytest

from apollo_descent.radar_signal import testset as ts
from apollo_descent.radar_signal.modulator import Modulator
from apollo_descent.radar_signal.stats import measurement_noise_from_signal_model


def test_counting_constants():
    assert ts.DIVIDER == 7000 and ts.N_STAGES * ts.SUBINTERVAL == pytest.approx(7000e-6)
    assert ts.nominal_delta_n(Modulator(mode=2)) == pytest.approx(52.416, abs=1e-3)  # counts per sweep
    assert ts.nominal_delta_n(Modulator(mode=1)) == pytest.approx(262.08, abs=1e-2)
    # the 5-digit accumulator and the one-sweep / 1000-sweep digits
    assert ts.accumulate(262_083) == 62_083
    assert ts.combine_digits(262, 62_083, 1000) == 262_083
    assert ts.combine_digits(53, 52_401, 1000) == 52_401


def test_centre_frequency_count_over_7000_us():
    rng = np.random.default_rng(0)
    fc, n = ts.measure_center_frequency(Modulator(), rng)
    assert n in (68_530, 68_531)  # 9.79 MHz x 7000 us, fits the five digits
    assert abs(fc - 99.79e6) <= 1.0 / ts.CENTER_GATE  # one count = 142.9 Hz
    drift, acc = ts.measure_drift(Modulator(drift=250.0), rng)
    assert abs(drift - 250.0) <= acc and acc == pytest.approx(4.1, abs=0.1)


def test_sweep_times():
    t = ts.measure_sweep_times(Modulator(), np.random.default_rng(1))
    assert t.downsweep == pytest.approx(7000e-6, abs=0.1e-6) and t.upsweep == pytest.approx(692.31e-6, abs=0.1e-6)
    assert t.ratio == pytest.approx(10.111, abs=0.003) and t.cycle == pytest.approx(1 / 130.0, abs=0.2e-6)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_measures_a_known_slope_within_0p05_percent(seed):
    rng = np.random.default_rng(seed)
    for e in (0.0, 0.003):
        mod = Modulator(mode=1, slope_error=e)  # mode 1, 1000 sweeps: 3 sigma 0.021 %
        rate, _ = ts.measure_sweep_rate(mod, 1000, rng)
        assert abs(rate.slope / mod.slope - 1.0) < 5e-4
        assert rate.accuracy == pytest.approx(2.09e-4, rel=0.01)
    # low deviation: a single 1000-sweep run is only good to 0.10 %; 18 of them (4 x 4500 sweeps) to 0.025 %
    mod = Modulator(mode=2)
    slopes = [ts.measure_sweep_rate(mod, 1000, rng)[0].slope for _ in range(18)]
    assert abs(np.mean(slopes) / mod.slope - 1.0) < 5e-4


def test_flags_a_6_percent_nonlinearity_and_passes_4():
    bad = ts.run_test_set(ts.with_faults(nonlinearity=0.06), 1000, seed=0)
    lines = {ln.name: ln for ln in bad.lines}
    lin1 = lines["mode 1 linearity, worst 10 % portion"]
    assert lin1.passed is False and abs(lin1.measured) == pytest.approx(0.054, abs=0.004)
    assert not bad.passed
    ok = ts.run_test_set(ts.with_faults(nonlinearity=0.04), 1000, seed=0)
    lines = {ln.name: ln for ln in ok.lines}
    assert lines["mode 1 linearity, worst 10 % portion"].passed
    assert abs(lines["mode 1 linearity, worst 10 % portion"].measured) == pytest.approx(0.036, abs=0.004)


def test_nominal_modulator_passes_and_faults_fail_their_lines():
    assert ts.run_test_set(None, 1000, seed=3).passed
    rep = ts.run_test_set(ts.with_faults(slope_error=0.008), 1000, seed=3)
    failed = {ln.name for ln in rep.lines if ln.passed is False}
    assert failed == {"mode 1 downsweep average slope", "mode 2 downsweep average slope"}
    # a drifting centre: slope and (with the 1..9, RATE, 9..1 order) linearity unaffected; drift measured
    rep = ts.run_test_set(ts.with_faults(drift=100.0), 1000, seed=3)
    lines = {ln.name: ln for ln in rep.lines}
    assert lines["mode 1 downsweep average slope"].passed and lines["mode 2 linearity, worst 10 % portion"].passed
    assert lines["centre-frequency drift (mode 3)"].measured == pytest.approx(100.0, abs=4.2)


def test_nonlinearity_slope_error_formula_and_simulation():
    assert ts.nonlinearity_slope_error(0.05) == pytest.approx(0.05 / 9)  # p = L/(T/dt - 1) = 0.56 %
    sim = ts.simulate_nonlinearity_error(0.05)
    # the S-curve's end intervals steeper by L: the slope reads low by about L/9
    assert sim["simulated"] == pytest.approx(-sim["formula"], rel=0.05)
    assert ts.end_linearity_per_nonlinearity() == pytest.approx(0.9355, abs=1e-4)


def test_averaging_analysis_reproduces_0p025_percent():
    a = ts.averaging_accuracy(n_sets=4, sweeps_per_set=4500, mode=2, trials=48, seed=0)
    assert a["delta_n_per_sweep"] == pytest.approx(52.416, abs=1e-3)
    assert a["per_sweep"] == pytest.approx(3 * ts.COUNT_SIGMA / 52.416, rel=0.01)  # 3.30 % for one sweep
    assert a["per_set_pooled"] == pytest.approx(0.00049, abs=0.00001)  # one set of 4500: 0.05 %
    assert a["combined_pooled"] == pytest.approx(0.00025, abs=0.000006)  # four sets: the article's 0.025 %
    assert a["combined_trials"] == pytest.approx(a["combined_pooled"], rel=0.2)  # the sets really are independent
    assert a["per_set_trials"] == pytest.approx(a["per_set_pooled"], rel=0.15)
    assert abs(a["mean_error"]) < 1e-4
    assert 100_000 < a["sweeps_for_0.01pct"] < 120_000  # "accuracies within 0.01 % can be achieved"


def test_bad_sweep_setting_is_refused():
    with pytest.raises(ValueError, match="1 or 1000"):
        ts.run_test_set(None, 10)


@pytest.fixture(scope="module")
def noise():
    return measurement_noise_from_signal_model(seed=0)


def test_measurement_noise_from_signal_model(noise):
    assert 0.001 < noise["range_noise_fraction"] < 0.03  # equations.md#landing-radar: about 1 %
    assert 0.05 < noise["velocity_noise_mps"] < 1.0  # equations.md#landing-radar: 0.1-0.3 m/s
    assert abs(noise["range_bias_fraction"]) < 0.02
    assert len(noise["velocity_noise_per_beam_mps"]) == 3 and noise["n_range_readings"] >= 10
    assert noise["conditions"]["altimeter_mode"] == 2
    assert measurement_noise_from_signal_model(seed=0) == noise  # deterministic for a seed
