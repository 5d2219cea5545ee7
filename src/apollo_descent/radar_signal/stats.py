"""Landing-radar measurement noise derived from the signal-level model (for radar.noise_from_signal_model).

The simulator's radar (``world/radar.py``) adds white noise to the slant range (a fraction of it,
1 sigma) and to each beam's velocity (m/s, 1 sigma) before quantising to LGC counts. This module
derives those two numbers by running the signal model on noisy returns from an extended surface:

* velocity: each beam's return is the Gaussian-process spectrum its two-way pattern cuts out of the
  moving surface (spread sigma_f, :func:`doppler.doppler_spread`) plus receiver noise; the tracker
  searches, locks and tracks it, and the data converter's 80 ms reading is the mean VCO offset over
  its gate (its 12.5 Hz count quantisation is left to the simulator, which applies its own).
  Noise = (lambda_v/2) x the scatter of those readings about the true beam Doppler.
* range: the altimeter beam's footprint is a set of Rayleigh-amplitude scatterers drawn over the
  two-way pattern on a plane tilted ``incidence_deg`` from the beam, each at its own slant range and
  closing speed; f_a is the power-weighted mean frequency of their quadrature beat over the
  downsweeps of one 80 ms reading (what a tracker following the band centre reads, robust to the
  speckle's deep fades), and Eq (2) with K(D1 + D2) from the beam-1 and -2 readings gives the range.
  Noise = scatter of (R - R_boresight)/R_boresight over footprint realisations, bias its mean.

The condition (slant range, antenna-axis velocity, incidence, SNR) is a mid-descent one (P64-like
speeds, mode 2), chosen away from near-zero beam Doppler; it is returned with the numbers. Speckle
noise grows with the Doppler and range spread, so other conditions give other numbers.
"""

from __future__ import annotations

import math

import numpy as np

from ..world.radar import LAMBDA_V
from . import doppler
from .altimeter import Reflectors, beat_frequency_by_pulse_pair, quadrature_beat, range_equation, range_gates
from .modulator import C_LIGHT, Modulator, mode_for_range
from .tracker import FrequencyTracker, TrackerConfig, sample_rate_for

READING_GATE = 0.080  # s, one converter reading (the LGC's 80 ms cycle)


def _record_length(fs: float, block: int, readings: int) -> float:
    """Seconds of signal for the tracker to search, settle (~120 blocks) and give ``readings`` readings."""
    return 120.0 * block / fs + 0.02 + READING_GATE * (readings + 0.5)


def velocity_readings(V_A, rng: np.random.Generator, n_records: int = 4, per_record: int = 4,
                      snr_db: float = 0.0) -> np.ndarray:
    """Converter readings (Hz) minus the true Doppler: array (beam, reading)."""
    D = doppler.beam_dopplers(V_A)
    out = []
    for i in range(3):
        sig = doppler.doppler_spread(V_A, i)
        fs = sample_rate_for(D[i], sig)
        cfg = TrackerConfig(search_low=-0.4 * fs, search_high=0.4 * fs)
        errs = []
        for _ in range(n_records):
            n = int(_record_length(fs, cfg.block, per_record) * fs)
            x = doppler.spread_return(D[i], sig, fs, n, snr_db, rng) + doppler.noise(n, rng)
            # the search starts 8 IF bandwidths below the Doppler (the lock, not the search, is measured)
            res = FrequencyTracker(cfg).run(x, fs, f_start=max(cfg.search_low, D[i] - 8.0 * fs / cfg.block))
            if res.lock_time is None:
                raise ValueError(f"beam {i + 1} tracker does not lock at this condition (Doppler {D[i]:.0f} Hz, "
                                 f"spread {sig:.0f} Hz); choose a velocity with larger beam Dopplers")
            t0 = res.lock_time + 0.02
            while t0 + READING_GATE <= res.t[-1]:
                sel = (res.t > t0) & (res.t <= t0 + READING_GATE)
                if res.data_good[sel].all():
                    errs.append(float(np.mean(res.f_vco[sel])) - D[i])
                t0 += READING_GATE
        out.append(errs)
    m = min(len(e) for e in out)
    return np.array([e[:m] for e in out])


def surface_reflectors(slant_range: float, V_A, incidence: float, rng: np.random.Generator,
                       n: int = 64) -> Reflectors:
    """Scatterers of the altimeter footprint on a plane whose normal is ``incidence`` rad from the beam."""
    b4 = doppler.beams()[3]
    across = np.cross(b4, [0.0, 1.0, 0.0])
    across /= np.linalg.norm(across)
    normal = -(b4 * math.cos(incidence) + across * math.sin(incidence))  # outward (toward the radar)
    height = slant_range * math.cos(incidence)  # distance from the radar to the plane
    u = doppler.beam_offsets(3, n, rng, doppler.ALTIMETER_BEAMWIDTH)
    R = height / (-(u @ normal))
    v = u @ np.asarray(V_A, dtype=float)
    amp = np.abs(rng.standard_normal(n) + 1j * rng.standard_normal(n)) / math.sqrt(2.0 * n)
    return Reflectors(R, v, amp, rng.uniform(0.0, 2.0 * math.pi, n))


def range_readings(slant_range: float, V_A, D_err: np.ndarray, incidence: float, rng: np.random.Generator,
                   snr_db: float = 10.0, n_scatterers: int = 48) -> np.ndarray:
    """Relative range errors (R - R_boresight)/R_boresight, one reading per column of D_err (the
    beam-1 and -2 converter errors paired with it), each from a new footprint realisation."""
    mod = Modulator(mode=mode_for_range(slant_range))
    D = doppler.beam_dopplers(V_A)
    n_sweeps = int(READING_GATE // mod.sweep_cycle)
    f_beat = mod.x_band_slope * 2.0 * slant_range / C_LIGHT + doppler.altimeter_doppler(V_A)
    fs = 3.0 * f_beat  # complex samples: the beat well inside +-fs/2
    noise_rms = 10.0 ** (-snr_db / 20.0)  # signal power 1 (sum of amp^2 = 1 on average)
    gates = range_gates(mod, n_sweeps)
    errs = []
    for j in range(D_err.shape[1]):
        refl = surface_reflectors(slant_range, V_A, incidence, rng, n_scatterers)
        t, x = quadrature_beat(mod, refl, fs, n_sweeps * mod.sweep_cycle, noise_rms, rng)
        f_a = beat_frequency_by_pulse_pair(t, x, gates)
        R = float(range_equation(f_a, mod.x_band_slope, D[0] + D_err[0, j], D[1] + D_err[1, j]))
        errs.append(R / slant_range - 1.0)
    return np.array(errs)


def measurement_noise_from_signal_model(seed: int = 0, *, slant_range: float = 2000.0,
                                        velocity=(-60.0, 5.0, 40.0), incidence_deg: float = 10.0,
                                        snr_db: float = 0.0) -> dict:
    """Range-noise fraction (1 sigma) and per-beam velocity noise (m/s, 1 sigma) from the signal model.

    ``velocity``: surface-relative velocity in antenna axes (m/s); ``snr_db``: velocity-beam SNR in the
    sampled band (the altimeter beat is taken 10 dB above its noise). Deterministic for a seed.
    """
    rng = np.random.default_rng(seed)
    V_A = np.asarray(velocity, dtype=float)
    if not doppler.in_capability(V_A):
        raise ValueError(f"velocity {tuple(velocity)} m/s is outside the radar's velocity capability")
    D_err = velocity_readings(V_A, rng, snr_db=snr_db)
    v_err = 0.5 * LAMBDA_V * D_err  # m/s along each beam
    r_err = range_readings(slant_range, V_A, D_err, math.radians(incidence_deg), rng)
    per_beam = np.sqrt(np.mean(v_err ** 2, axis=1))
    return {
        "range_noise_fraction": float(np.std(r_err)),
        "velocity_noise_mps": float(np.sqrt(np.mean(v_err ** 2))),
        "range_bias_fraction": float(np.mean(r_err)),
        "velocity_noise_per_beam_mps": [float(v) for v in per_beam],
        "n_range_readings": int(r_err.size),
        "n_velocity_readings": int(v_err.size),
        "conditions": {
            "slant_range_m": float(slant_range),
            "velocity_antenna_mps": [float(v) for v in V_A],
            "incidence_deg": float(incidence_deg),
            "velocity_snr_db": float(snr_db),
            "altimeter_mode": mode_for_range(slant_range),
            "beam_dopplers_hz": [float(d) for d in doppler.beam_dopplers(V_A)],
            "reading_gate_s": READING_GATE,
            "seed": int(seed),
        },
    }
