"""One landing-radar measurement end to end, at signal level (what ``apollo-descent radar-sim`` shows).

Given the slant range along the altimeter beam and the surface-relative velocity in antenna axes:

1. each velocity beam's quadrature return (spread by its beam width, 0 dB SNR in the sampled band) is
   searched, acquired and tracked by its frequency tracker, from the bottom of the search band;
2. the data converters count each tracker's VCO for 80 ms (12.5 Hz per count) and form Vxa (Eq 1),
   Vya, Vza and the display components V'xa, V'ya, V'za;
3. the altimeter, in the mode for that range, returns a point echo; its beat is counted over the
   downsweeps of one 80 ms reading and Eq (2) with K(D1 + D2) from the converter gives the range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import altimeter, doppler
from .modulator import Modulator, mode_for_range
from .tracker import FrequencyTracker, TrackerConfig, TrackResult, sample_rate_for

SNR_DB = 0.0  # velocity-beam SNR in the sampled band
ALTIMETER_NOISE_RMS = 0.1  # beat noise rms (signal amplitude 1): 17 dB
GATE = altimeter.CONVERTER_GATE


@dataclass
class BeamRun:
    beam: int  # 1..3
    doppler_true: float  # Hz
    spread: float  # Hz rms
    fs: float  # Hz
    samples: np.ndarray  # the quadrature signal
    track: TrackResult
    converter_count: int | None  # VCO cycles in the first whole 80 ms gate after data good
    doppler_read: float | None  # Hz, count/gate - f_c


@dataclass
class RadarScene:
    slant_range: float
    V_A: np.ndarray
    beams: list
    V_read: np.ndarray | None  # converter outputs Vxa, Vya, Vza (m/s), None without data good
    V_display: np.ndarray | None  # V'xa, V'ya, V'za
    modulator: Modulator
    altimeter_doppler: float  # Hz, truth
    correction: float | None  # K (D1 + D2) from the converter (Hz)
    altimeter: dict  # altimeter.measure_range output
    beat: tuple  # (t, x) of the beat signal for plotting

    @property
    def range_read(self) -> float | None:
        return self.altimeter["range"] if self.correction is not None else None


def record_length(fs: float, cfg: TrackerConfig) -> float:
    """Seconds for a full search of the band, settling, and two converter gates."""
    bw = fs / cfg.block
    search_blocks = (cfg.search_high - cfg.search_low) / (cfg.search_step * bw)
    return (search_blocks + 120.0) * cfg.block / fs + 2.5 * GATE


def track_beam(i: int, V_A, rng: np.random.Generator) -> BeamRun:
    """Search, lock and read beam i (0..2)."""
    D = float(doppler.beam_dopplers(V_A)[i])
    sig = doppler.doppler_spread(V_A, i)
    fs = sample_rate_for(D, sig)
    cfg = TrackerConfig(search_low=-0.4 * fs, search_high=0.4 * fs)
    n = int(record_length(fs, cfg) * fs)
    x = doppler.spread_return(D, sig, fs, n, SNR_DB, rng) + doppler.noise(n, rng)
    res = FrequencyTracker(cfg).run(x, fs)
    count = read = None
    if res.lock_time is not None:
        t0 = res.lock_time
        sel = (res.t > t0) & (res.t <= t0 + GATE)
        if t0 + GATE <= res.t[-1] and res.data_good[sel].all():
            count = res.converter_count(t0, GATE)
            read = count / GATE - cfg.f_carrier
    return BeamRun(i + 1, D, sig, fs, x, res, count, read)


def run_scene(slant_range: float, V_A, seed: int = 0) -> RadarScene:
    rng = np.random.default_rng(seed)
    V_A = np.asarray(V_A, dtype=float)
    beams = [track_beam(i, V_A, rng) for i in range(3)]
    V_read = V_disp = corr = None
    if all(b.doppler_read is not None for b in beams):
        D = np.array([b.doppler_read for b in beams])
        V_read = doppler.antenna_velocity(D)
        V_disp = doppler.display_velocity(V_read)
        corr = float(doppler.doppler_correction(D[0], D[1]))
    mod = Modulator(mode=mode_for_range(slant_range))
    fd4 = doppler.altimeter_doppler(V_A)
    v4 = float(np.dot(V_A, doppler.beams()[3]))
    refl = altimeter.Reflectors.point(slant_range, v4)
    f_beat = altimeter.beat_frequency(mod, slant_range, fd4)
    fs = max(1.0e6, 10.0 * f_beat)
    n_sweeps = int(GATE // mod.sweep_cycle)
    D1, D2 = (beams[0].doppler_read, beams[1].doppler_read) if corr is not None else (0.0, 0.0)
    alt = altimeter.measure_range(mod, refl, D1, D2, fs=fs, n_sweeps=n_sweeps, noise_rms=ALTIMETER_NOISE_RMS,
                                  rng=rng)
    t, x = altimeter.beat_signal(mod, refl, fs, 2, ALTIMETER_NOISE_RMS, rng)
    return RadarScene(slant_range, V_A, beams, V_read, V_disp, mod, fd4, corr, alt, (t, x))


def lgc_range_count(scene: RadarScene) -> int | None:
    """The range as the LGC's altitude count (low scale in mode 1, high scale in mode 2)."""
    if scene.range_read is None:
        return None
    return int(math.floor(scene.range_read / altimeter.lgc_count_scale(scene.modulator.mode) + 0.5))
