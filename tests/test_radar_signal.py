"""Signal-level landing radar (Electronics, 15 May 1967): modulator, FM-CW altimeter, Doppler sensor,
frequency tracker (radar_signal/). The digital test set is in test_radar_signal_testset.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apollo_descent.radar_signal import altimeter, doppler, scene
from apollo_descent.radar_signal.altimeter import K_DOPPLER, Reflectors, measure_range, range_equation
from apollo_descent.radar_signal.modulator import (
    C_LIGHT,
    MODE_SWITCH_RANGE,
    MULTIPLIER,
    Modulator,
    mode_for_range,
)
from apollo_descent.radar_signal.tracker import ACQUIRE, F_CARRIER, FrequencyTracker, TrackerConfig
from apollo_descent.units import FT
from apollo_descent.world.radar import LAMBDA_A, LAMBDA_BEAM, LAMBDA_V, XI

FS = 400e3  # tracker test sample rate


# -- modulator ---------------------------------------------------------------------------------------


def test_modulator_matches_the_article_numbers():
    m1, m2, m3 = Modulator(mode=1), Modulator(mode=2), Modulator(mode=3)
    assert m1.f_high == pytest.approx(99.998e6) and m1.f_low == pytest.approx(99.582e6)  # "99.998 to 99.582 MHz"
    assert m1.f_high - m1.f_center == pytest.approx(208e3)  # "+-208 kHz"
    assert m2.half_deviation == pytest.approx(41.6e3)
    assert m2.slope == pytest.approx(11.8857e6, rel=1e-4)  # "a slope of approximately 12 MHz/s"
    assert 500e-6 * m2.slope * m2.downsweep_time == pytest.approx(41.6, abs=0.1)  # "42 Hz" over one sweep
    assert m1.slope / m2.slope == pytest.approx(5.0)  # the LGC's range scales differ by 5
    assert m1.sweep_cycle == pytest.approx(1 / 130.0)  # 130 Hz sawtooth
    assert m1.downsweep_time / m1.upsweep_time == pytest.approx(10.111, abs=1e-3)
    # x96: 9579.84 MHz, the 9.58 GHz altimeter (lambda_a of world/radar.py)
    assert C_LIGHT / (MULTIPLIER * m1.f_center) == pytest.approx(LAMBDA_A, rel=2e-5)
    assert MULTIPLIER * m1.half_deviation == pytest.approx(19.968e6)
    assert MULTIPLIER * m2.half_deviation == pytest.approx(3.9936e6)
    assert m1.x_band_slope == pytest.approx(5.70514e9, rel=1e-5)
    # mode 3: deviation inhibited, unmodulated 99.79 MHz, no blanking
    t = np.linspace(0, 0.05, 999)
    assert np.all(m3.frequency(t) == 99.79e6) and not m3.blanking(t).any()


def test_modulator_phase_is_the_integral_of_its_frequency_and_blanking_marks_the_downsweep():
    mod = Modulator(mode=1, nonlinearity=0.04, drift=300.0)
    t = np.linspace(0.0, 3 * mod.sweep_cycle, 40001)
    ph = mod.phase(t, f_ref=mod.f_center)
    f_num = np.gradient(ph, t) + mod.f_center
    inner = np.abs((t % mod.sweep_cycle) - mod.downsweep_time) > 2e-6
    inner &= ((t % mod.sweep_cycle) > 2e-6) & ((t % mod.sweep_cycle) < mod.sweep_cycle - 2e-6)
    assert np.max(np.abs(f_num - mod.frequency(t))[inner]) < 0.5  # Hz
    s = t % mod.sweep_cycle
    assert np.array_equal(mod.blanking(t), s < mod.downsweep_time)
    # average downsweep slope (f_H - f_L)/T is kept by the S-curve; the local slope bends by +-4 %
    assert mod.local_slope(np.array([0.0]))[0] == pytest.approx(mod.slope * 1.04 - 300.0)
    assert mod.local_slope(np.array([mod.downsweep_time / 2]))[0] == pytest.approx(mod.slope * 0.96 - 300.0)


def test_mode_switch_and_the_lgc_range_count():
    assert mode_for_range(700.0) == 1 and mode_for_range(800.0) == 2
    assert MODE_SWITCH_RANGE / FT == pytest.approx(2481.7, abs=0.1)  # HISCALIM, "2500 ft"
    # 12.5 Hz of beat (an 80 ms count) is the LGC's low-scale 1.079 ft count within 0.14 %; high scale 5x
    assert altimeter.lgc_count_scale(1) == pytest.approx(0.32888, rel=1.5e-3)
    assert altimeter.lgc_count_scale(2) == pytest.approx(5 * 0.32888, rel=1.5e-3)


# -- altimeter ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("R, mode", [(50.0, 1), (300.0, 1), (700.0, 1), (2000.0, 2), (12000.0, 2)])
def test_range_from_a_synthetic_beat_within_the_quantisation(R, mode):
    mod = Modulator(mode=mode)
    rng = np.random.default_rng(7)
    count = measure_range(mod, Reflectors.point(R), fs=1.0e6, n_sweeps=4, noise_rms=0.05, rng=rng)
    # one cycle per downsweep gate: c/(2S)/gate = 3.81 m (mode 1), 19.04 m (mode 2)
    assert count["quantisation_m"] == pytest.approx(3.808 if mode == 1 else 19.04, rel=1e-3)
    assert abs(count["range"] - R) <= count["quantisation_m"]
    assert count["f_a"] == pytest.approx(mod.x_band_slope * 2 * R / C_LIGHT, abs=1.0 / count["gate_s"])
    fft = measure_range(mod, Reflectors.point(R), fs=1.0e6, n_sweeps=4, method="fft")
    assert abs(fft["range"] - R) <= 0.5 * count["quantisation_m"]  # half an FFT bin


def test_beat_frequency_is_m_2R_over_c_plus_doppler():
    mod = Modulator(mode=1)
    R0, v = 600.0, 20.0  # closing 20 m/s along the altimeter beam
    fd = 2 * v / LAMBDA_A
    t, x = altimeter.beat_signal(mod, Reflectors.point(R0, v), 250e3, 3)
    f = altimeter.beat_frequency_by_fft(t, x, altimeter.range_gates(mod, 3), pad=32)
    R_mid = R0 - v * 1.5 * mod.sweep_cycle  # range at the middle of the three sweeps
    assert f == pytest.approx(altimeter.beat_frequency(mod, R_mid, fd), abs=2.0)  # 22827.6 + 1278.2 Hz
    assert altimeter.beat_frequency(mod, R0, fd) == pytest.approx(22836.4 + 1278.2, abs=0.5)
    assert altimeter.beat_frequency(mod, R0, fd) - altimeter.beat_frequency(mod, R0, 0.0) == pytest.approx(fd)


def test_k_correction_removes_the_doppler_term():
    assert K_DOPPLER == pytest.approx(LAMBDA_V / (2 * LAMBDA_A * math.cos(LAMBDA_BEAM)))
    assert K_DOPPLER == pytest.approx(0.46965, abs=1e-5)  # docs/equations.md#landing-radar: about 0.470
    V_A = np.array([-40.0, 8.0, 90.0])
    D = doppler.beam_dopplers(V_A)
    fd = doppler.altimeter_doppler(V_A)
    assert float(doppler.doppler_correction(D[0], D[1])) == pytest.approx(fd, rel=1e-12)
    R = 1500.0
    mod = Modulator(mode=mode_for_range(R))
    v4 = float(np.dot(V_A, doppler.beams()[3]))  # 6.15 m/s closing along the altimeter beam
    r = measure_range(mod, Reflectors.point(R, v4), D[0], D[1], fs=100e3, n_sweeps=10, method="fft")
    R_mid = R - v4 * 5 * mod.sweep_cycle  # range at the middle of the reading
    # uncorrected, the beam Doppler (393 Hz) reads as c f_d/(2S) = 52 m of range; corrected, it is gone
    assert r["range_uncorrected"] - R_mid == pytest.approx(C_LIGHT * fd / (2 * mod.x_band_slope), rel=2e-3)
    assert r["range_uncorrected"] - R_mid == pytest.approx(51.67, abs=0.1)
    assert abs(r["range"] - R_mid) < 0.05  # m
    assert float(range_equation(mod.x_band_slope * 2 * R / C_LIGHT + fd, mod.x_band_slope, D[0], D[1])) == \
        pytest.approx(R, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.floats(-600, 150), st.floats(-150, 150), st.floats(-150, 900))
def test_k_correction_is_exact_for_any_velocity(vx, vy, vz):
    V_A = np.array([vx, vy, vz])
    D = doppler.beam_dopplers(V_A)
    assert float(doppler.doppler_correction(D[0], D[1])) == pytest.approx(doppler.altimeter_doppler(V_A), abs=1e-9)


def test_one_percent_slope_error_gives_two_percent_range_error_differentially():
    s = altimeter.slope_sensitivity(600.0, 0.01)
    assert s["range_nominal"] == pytest.approx(600.0, abs=0.01)
    assert s["one_sided"] == pytest.approx(1.0, abs=1e-3)  # literal reading: R = c f/(2S), 1 % -> 1 %
    assert s["differential"] == pytest.approx(2.0, abs=2e-3)  # +-1 % units read ranges 2 % apart
    assert (s["range_plus"] - s["range_minus"]) / s["range_nominal"] == pytest.approx(0.02, abs=2e-5)


# -- velocity sensor ---------------------------------------------------------------------------------


def test_eq1_and_converters_match_the_geometric_truth():
    V_A = np.array([-362.0, 16.0, 311.0])
    D = doppler.beam_dopplers(V_A)
    vxa = -LAMBDA_V / (2 * math.cos(LAMBDA_BEAM) * math.cos(XI)) * (D[0] + D[2]) / 2  # Eq (1)
    assert vxa == pytest.approx(V_A[0], abs=1e-9)
    assert np.allclose(doppler.antenna_velocity(D), V_A, atol=1e-9)


def test_display_axes_put_vxa_prime_in_the_plane_of_beams_1_and_2():
    B = doppler.beams()
    X = doppler.display_axes()
    assert np.allclose(X @ X.T, np.eye(3), atol=1e-15) and np.linalg.det(X) == pytest.approx(1.0)
    assert abs(np.linalg.det(np.vstack([X[0], B[0], B[1]]))) < 1e-12  # X'a in the plane of b1, b2
    assert np.allclose(X[0], -B[3], atol=1e-12)  # zeta = xi: along the altimeter beam, away from the surface
    assert math.degrees(doppler.ZETA) == pytest.approx(20.38)
    V = np.array([-30.0, 4.0, 50.0])
    Vp = doppler.display_velocity(V)
    assert np.allclose(Vp, X @ V) and Vp[1] == V[1]
    assert Vp[0] == pytest.approx(-30 * math.cos(XI) + 50 * math.sin(XI))


def test_beam_spread_from_the_beamwidth():
    V = np.array([0.0, 0.0, 100.0])  # forward only
    s = doppler.doppler_spread(V, 0)
    # the two-way rms spread of a 3.7 x 7.3 deg beam is 1.11 x 2.19 deg; 100 m/s across -> 150 Hz order
    assert 100.0 < s < 300.0
    assert doppler.doppler_spread(100.0 * doppler.beams()[0], 0) == pytest.approx(0.0, abs=1e-9)  # along the beam
    assert doppler.TWO_WAY_RMS_PER_HPBW == pytest.approx(0.3003, abs=1e-4)


# -- frequency tracker -------------------------------------------------------------------------------


@pytest.mark.parametrize("fd", [5000.0, 23456.0, -15000.0, 61000.0])
def test_tracker_locks_to_a_true_return_within_0p1_percent(fd):
    rng = np.random.default_rng(11)
    n = int(0.25 * FS)
    x = doppler.tone(fd, FS, n, -5.0, rng) + doppler.noise(n, rng)
    res = FrequencyTracker().run(x, FS)
    assert res.lock_time is not None and res.lock_time < 0.15  # searched from -80 kHz and locked
    f = res.frequency(res.lock_time + 0.02, res.lock_time + 0.12)  # 0.1 s, the response time
    assert abs(f - fd) < 1e-3 * abs(fd)
    assert abs(f - fd) < 2e-4 * abs(fd)  # the model does better than the article's 0.1 %
    # the data converter's 80 ms count of the VCO (f_c + f_d), 12.5 Hz per count
    c = res.converter_count(res.lock_time + 0.02)
    assert abs(c - (F_CARRIER + fd) * 0.08) <= 1.5


def test_tracker_tracks_the_centre_of_a_spread_return():
    rng = np.random.default_rng(5)
    fd, spread = 12000.0, 150.0
    n = int(0.6 * FS)
    x = doppler.spread_return(fd, spread, FS, n, 0.0, rng) + doppler.noise(n, rng)
    res = FrequencyTracker().run(x, FS)
    f = res.frequency(res.lock_time + 0.02)
    assert abs(f - fd) < 1e-3 * fd  # the band centre, within 0.1 %


def test_tracker_rejects_a_double_sideband_return():
    rng = np.random.default_rng(3)
    n = int(0.3 * FS)
    for fv in (4000.0, 20000.0):
        x = doppler.double_sideband(fv, FS, n, 0.0, rng) + doppler.noise(n, rng)
        res = FrequencyTracker().run(x, FS)
        assert not res.data_good.any()  # the data-good discrete stays off
        # the tracking filter passed the vibration line (+f) and saw the same level in the other sideband
        near = np.abs(res.f_vco - fv) < 500.0
        assert near.any() and np.median(res.ratio_fast[near]) < 2.0


def test_tracker_skips_a_vibrating_object_and_locks_the_surface_return():
    rng = np.random.default_rng(4)
    n = int(0.3 * FS)
    x = (doppler.double_sideband(-30000.0, FS, n, 5.0, rng) + doppler.tone(20000.0, FS, n, -5.0, rng)
         + doppler.noise(n, rng))
    res = FrequencyTracker().run(x, FS)
    assert res.frequency(res.lock_time + 0.02) == pytest.approx(20000.0, abs=5.0)


def test_no_lock_at_near_zero_doppler_and_on_noise():
    rng = np.random.default_rng(6)
    n = int(0.3 * FS)
    for x in (doppler.tone(300.0, FS, n, 0.0, rng) + doppler.noise(n, rng), doppler.noise(n, rng)):
        assert FrequencyTracker().run(x, FS).lock_time is None


def test_data_good_hysteresis():
    rng = np.random.default_rng(8)
    n = int(0.3 * FS)
    x = doppler.tone(8000.0, FS, n, -5.0, rng)
    t_off = 0.15
    x[int(t_off * FS):] = 0.0  # the return disappears
    x = x + doppler.noise(n, rng)
    cfg = TrackerConfig()
    res = FrequencyTracker(cfg).run(x, FS)
    assert res.lock_time is not None and res.lock_time < t_off
    good = res.data_good
    assert good[(res.t > res.lock_time) & (res.t < t_off + cfg.off_time)].all()  # held through off_time
    assert not good[res.t > t_off + 0.06].any()  # and dropped
    assert np.count_nonzero(np.diff(good.astype(int))) == 2  # on once, off once: no chatter
    assert (res.state[res.t < res.lock_time] == ACQUIRE).any()


# -- end to end --------------------------------------------------------------------------------------


def test_scene_velocity_and_range_end_to_end():
    s = scene.run_scene(2000.0, (-60.0, 5.0, 40.0), seed=1)
    assert all(b.doppler_read is not None for b in s.beams)
    # 80 ms readings of a speckled return, 12.5 Hz counts: Vya = lambda/(4 sin LAMBDA)(D1 - D2) is the most
    # sensitive (0.030 m/s per Hz)
    assert np.all(np.abs(s.V_read - s.V_A) < [1.0, 3.0, 1.5])
    assert np.allclose(s.V_display, doppler.display_velocity(s.V_read))
    assert s.modulator.mode == 2
    # counting resolution plus the range that the converters' Doppler error K(dD1 + dD2) stands for
    assert abs(s.range_read - 2000.0) < 19.04 + abs(s.correction - s.altimeter_doppler) / 7.612
    assert abs(s.altimeter["range_uncorrected"] - 2000.0) > 300.0
    assert scene.lgc_range_count(s) == pytest.approx(2000.0 / 1.6421, abs=15)


@pytest.mark.slow
def test_descent_can_take_its_radar_noise_from_the_signal_model():
    from apollo_descent import api
    from apollo_descent.radar_signal.stats import measurement_noise_from_signal_model
    from apollo_descent.sim.run import radar_params

    sc = api.load_scenario("r695", ["radar.noise_from_signal_model=true"])
    rp = radar_params(sc)
    s = measurement_noise_from_signal_model(seed=0)
    assert rp.SIG_R == pytest.approx(s["range_noise_fraction"]) and rp.SIG_V == pytest.approx(s["velocity_noise_mps"])
    assert radar_params(api.load_scenario("r695")).SIG_R == 0.01  # off by default
    assert api.fly(sc).outcome == "landed"
