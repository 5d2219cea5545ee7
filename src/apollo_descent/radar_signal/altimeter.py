"""FM-CW altimeter at signal level: beat signal, range counting, range equation (Eq 2), sensitivity.

Sources: [ELEC] main article Eq (2), R = c/(2S) [f_a - K(D1 + D2)], and the tester article's
Eq (1), Delta f = f_T - f_R = m (2R/c) +- f_d; docs/equations.md#landing-radar.

The transmitted X-band phase is 96 times the modulator phase (the multiplier chain multiplies
phase). A reflector at range R(t) = R0 - v t (v closing along the beam) returns it delayed by
tau(t) = 2 R(t)/c, and the mixer output (the beat) has phase Phi_X(t) - Phi_X(t - tau(t)). During
the downsweep its frequency is S tau + f_d (closing): the range term plus the altimeter beam's
Doppler f_d = 2v/lambda_a, which the range data converter removes with K(D1 + D2) from velocity
beams 1 and 2 (their bisector is the altimeter beam, docs/equations.md#landing-radar):

    K = lambda_v / (2 lambda_a cos LAMBDA)                                  (equations.md#landing-radar, our derivation)

The range processing uses only the downsweep, as the blanking signal marks it, less a guard at its
start where the return still carries the previous flyback (RECONSTRUCTED: 100 us, more than the
81 us round trip at the 40 000 ft range limit).

On "a 1 % error in average slope is reflected as a 2 % error in range" [ELEC tester]: the model's
range is R = c f/(2S), so one modulator with its slope 1 % high reads 1 % long, exactly (1:1, see
:func:`slope_sensitivity`). The article's 2 % comes out on a differential (peak-to-peak) basis: the
slope tolerance is two-sided, and two modulators at -1 % and +1 % read ranges 2 % apart; the range
error band that a +-1 % slope uncertainty opens is 2 % wide. This is the reading under which the
statement holds in the model; it is RECONSTRUCTED.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..world.radar import LAMBDA_A, LAMBDA_BEAM, LAMBDA_V
from .modulator import C_LIGHT, MULTIPLIER, Modulator, mode_for_range

#: K of Eq (2): K (D1 + D2) is the altimeter-beam Doppler for the reconstructed beam geometry
#: (docs/equations.md#landing-radar).
K_DOPPLER = LAMBDA_V / (2.0 * LAMBDA_A * math.cos(LAMBDA_BEAM))
RANGE_GUARD = 100e-6  # s, start of each downsweep not counted (RECONSTRUCTED, > 2 x 40 000 ft / c)
CONVERTER_GATE = 0.080  # s, data-converter count time: 12.5 Hz per count, the LGC's 80 ms cycle [ELEC]


def beat_phase(mod: Modulator, t, R0: float, v: float = 0.0):
    """Beat (mixer output) phase in cycles for a reflector at R0 - v t (v > 0 closing).

    Phi_X(t) - Phi_X(t - tau), written out so that the large carrier phase cancels analytically:
    96 [f_c tau + drift (t^2 - (t - tau)^2)/2 + psi(t) - psi(t - tau)].
    """
    t = np.asarray(t, dtype=float)
    tau = 2.0 * (R0 - v * t) / C_LIGHT
    td = t - tau
    return MULTIPLIER * (mod.f_center * tau + 0.5 * mod.drift * (t * t - td * td)
                         + mod.modulation_phase(t) - mod.modulation_phase(td))


def beat_frequency(mod: Modulator, R: float, f_d: float = 0.0) -> float:
    """Delta f = m_X (2R/c) + f_d during the downsweep ([ELEC tester] Eq 1, closing Doppler adds)."""
    return mod.x_band_slope * 2.0 * R / C_LIGHT + f_d


def range_equation(f_a, S: float, D1, D2, K: float = K_DOPPLER):
    """[ELEC] Eq (2): R = c/(2S) [f_a - K (D1 + D2)] (m); f_a, D1, D2 in Hz, S in Hz/s."""
    return C_LIGHT / (2.0 * S) * (np.asarray(f_a) - K * (np.asarray(D1) + np.asarray(D2)))


def range_gates(mod: Modulator, n_sweeps: int, t0: float = 0.0, guard: float = RANGE_GUARD):
    """(start, end) times of the counted part of each downsweep: blanking signal less the guard."""
    k = np.arange(n_sweeps)
    start = t0 + k * mod.sweep_cycle + guard
    return start, start + (mod.downsweep_time - guard)


@dataclass(frozen=True)
class Reflectors:
    """Point reflectors: slant range at t = 0 (m), closing speed (m/s), amplitude, phase (rad)."""

    R: np.ndarray
    v: np.ndarray
    amp: np.ndarray
    phase: np.ndarray

    @staticmethod
    def point(R: float, v: float = 0.0) -> Reflectors:
        return Reflectors(np.array([R]), np.array([v]), np.array([1.0]), np.array([0.0]))


def beat_signal(mod: Modulator, refl: Reflectors, fs: float, n_sweeps: int, noise_rms: float = 0.0,
                rng: np.random.Generator | None = None, t0: float = 0.0):
    """Sampled beat signal (real) over ``n_sweeps`` sweep cycles from t0: (t, x).

    x = sum_i amp_i cos(2 pi Phi_b,i(t) + phase_i) + white Gaussian noise of rms ``noise_rms``.
    """
    n = int(round(n_sweeps * mod.sweep_cycle * fs))
    t = t0 + np.arange(n) / fs
    x = np.zeros(n)
    for i in range(refl.R.size):  # a few reflectors at most per call; each line is vectorised in time
        x += refl.amp[i] * np.cos(2.0 * math.pi * beat_phase(mod, t, refl.R[i], refl.v[i]) + refl.phase[i])
    if noise_rms > 0.0:
        rng = np.random.default_rng() if rng is None else rng
        x += noise_rms * rng.standard_normal(n)
    return t, x


def quadrature_beat(mod: Modulator, refl: Reflectors, fs: float, duration: float, noise_rms: float = 0.0,
                    rng: np.random.Generator | None = None, t0: float = 0.0, guard: float = RANGE_GUARD):
    """Gated quadrature beat for the altimeter's frequency tracker: (t, x) with x complex.

    x = sum_i amp_i exp(-j (2 pi Phi_b,i + phase_i)) + complex noise (rms ``noise_rms``), so that the
    downsweep beat S tau + f_d is a positive frequency; zero outside the range gates (the blanking
    signal less the guard), where the tracker coasts.
    """
    n = int(round(duration * fs))
    t = t0 + np.arange(n) / fs
    x = np.zeros(n, dtype=complex)
    for i in range(refl.R.size):
        x += refl.amp[i] * np.exp(-1j * (2.0 * math.pi * beat_phase(mod, t, refl.R[i], refl.v[i]) + refl.phase[i]))
    if noise_rms > 0.0:
        rng = np.random.default_rng() if rng is None else rng
        x += noise_rms * math.sqrt(0.5) * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    s = (t - t0) % mod.sweep_cycle
    x[(s < guard) | (s >= mod.downsweep_time)] = 0.0
    return t, x


def schmitt_state(x, hysteresis: float):
    """Output of a Schmitt trigger (+1/-1) with thresholds +-hysteresis, vectorised."""
    x = np.asarray(x, dtype=float)
    hi, lo = x > hysteresis, x < -hysteresis
    idx = np.where(hi | lo, np.arange(x.size), -1)
    last = np.maximum.accumulate(idx)
    state = np.where(last >= 0, np.where(hi[np.maximum(last, 0)], 1, -1), -1)
    return state


def count_cycles(t, x, gates, hysteresis: float = 0.0) -> np.ndarray:
    """Cycles counted in each gate: rising edges of the limited (Schmitt-triggered) beat signal."""
    state = schmitt_state(x, hysteresis)
    rising = np.flatnonzero((state[1:] > 0) & (state[:-1] < 0)) + 1
    tr = t[rising]
    start, end = gates
    return np.searchsorted(tr, end, side="left") - np.searchsorted(tr, start, side="left")


def beat_frequency_by_count(t, x, gates, hysteresis: float = 0.0) -> float:
    """Beat frequency from the cycle count over all gates: N_total / (total gate time) (Hz).

    Quantisation: each gate's count is within 1 cycle of the true phase advance, so the frequency is
    within 1/(gate length) Hz, and the mean of n gates with independent start phases within about
    0.4/(sqrt(n) x gate length) (1 sigma).
    """
    counts = count_cycles(t, x, gates, hysteresis)
    start, end = gates
    return float(counts.sum() / np.sum(end - start))


def beat_frequency_by_fft(t, x, gates, pad: int = 8) -> float:
    """Beat frequency from the peak of the mean power spectrum of the gated downsweeps (Hz).

    Each gate is Hann-windowed and zero-padded ``pad`` times; the peak is refined by a parabola
    through the three highest bins of the log spectrum. Resolution (unpadded bin) 1/(gate length).
    """
    fs = 1.0 / (t[1] - t[0])
    start, end = gates
    i0 = np.searchsorted(t, start)
    n = int(np.min(np.searchsorted(t, end) - i0))
    seg = x[i0[:, None] + np.arange(n)[None, :]]
    seg = (seg - seg.mean(axis=1, keepdims=True)) * np.hanning(n)[None, :]
    nfft = pad * n
    p = np.mean(np.abs(np.fft.rfft(seg, nfft, axis=1)) ** 2, axis=0)
    k = int(np.argmax(p[1:-1])) + 1
    a, b, c = np.log(p[k - 1:k + 2] + 1e-300)
    delta = 0.5 * (a - c) / (a - 2.0 * b + c) if (a - 2.0 * b + c) != 0 else 0.0
    return float((k + delta) * fs / nfft)


def beat_frequency_by_pulse_pair(t, x, gates) -> float:
    """Power-weighted mean frequency of a quadrature beat over the gates (Hz): the angle of
    sum x[n+1] x*[n] over sample pairs inside the gates. Robust to the deep fades of a speckled
    surface return (a fading sample pair carries little weight); needs |f| < fs/2."""
    fs = 1.0 / (t[1] - t[0])
    start, end = gates
    inside = np.zeros(t.size, dtype=bool)
    for a, b in zip(np.searchsorted(t, start), np.searchsorted(t, end), strict=True):
        inside[a:b] = True
    pair = inside[1:] & inside[:-1]
    c = np.sum((x[1:] * np.conj(x[:-1]))[pair])
    return float(np.angle(c) * fs / (2.0 * math.pi))


def measure_range(mod: Modulator, refl: Reflectors, D1: float = 0.0, D2: float = 0.0, *, fs: float = 1.0e6,
                  n_sweeps: int = 10, noise_rms: float = 0.0, method: str = "count",
                  rng: np.random.Generator | None = None, t0: float = 0.0) -> dict:
    """One altimeter reading: beat signal -> f_a (counting or FFT) -> Eq (2) with K(D1 + D2).

    Returns f_a (Hz), the range with the Doppler correction and without it (m), the sweep rate S and
    the counting quantisation (m per cycle per gate) for this mode.
    """
    if method not in ("count", "fft"):
        raise ValueError(f"method {method!r}: allowed 'count', 'fft'")
    t, x = beat_signal(mod, refl, fs, n_sweeps, noise_rms, rng, t0)
    gates = range_gates(mod, n_sweeps, t0)
    hyst = 3.0 * noise_rms if noise_rms > 0.0 else 0.0
    f_a = beat_frequency_by_count(t, x, gates, hyst) if method == "count" else beat_frequency_by_fft(t, x, gates)
    S = mod.x_band_slope
    gate_len = mod.downsweep_time - RANGE_GUARD
    return {
        "f_a": f_a,
        "range": float(range_equation(f_a, S, D1, D2)),
        "range_uncorrected": float(range_equation(f_a, S, 0.0, 0.0)),
        "S": S,
        "quantisation_m": C_LIGHT / (2.0 * S) / gate_len,
        "gate_s": gate_len,
        "n_sweeps": n_sweeps,
    }


def lgc_count_scale(mode: int) -> float:
    """Metres per converter count (12.5 Hz of f_a - K(D1+D2) in the 80 ms gate) for the nominal S.

    Mode 1 gives 0.3284 m, within 0.14 % of the LGC's low-scale 0.32888 m (1.079 ft) [L099 HSCAL];
    mode 2 is 5 times coarser, the LGC's high scale. An independent check of T = 7 ms and x96.
    """
    return C_LIGHT / (2.0 * Modulator(mode=mode).x_band_slope) / CONVERTER_GATE


def slope_sensitivity(slant_range: float = 600.0, slope_error: float = 0.01, fs: float = 250.0e3,
                      n_sweeps: int = 3) -> dict:
    """Range error caused by a modulator slope error, measured on the synthetic altimeter.

    The radar converts with the nominal S while the modulator sweeps at S (1 + e). Returns
    ``one_sided``: (R(+e) - R)/R / e (the literal reading, 1.0) and ``differential``:
    (R(+e) - R(-e))/R / e, the range spread between two units at -e and +e per unit slope error
    (2.0, the article's "1 % gives 2 %"). FFT estimation, no noise, so the numbers are the model's,
    not the counter's quantisation.
    """
    mode = mode_for_range(slant_range)
    refl = Reflectors.point(slant_range)
    S_nom = Modulator(mode=mode).x_band_slope

    def read(e):
        mod = Modulator(mode=mode, slope_error=e)
        t, x = beat_signal(mod, refl, fs, n_sweeps)
        f_a = beat_frequency_by_fft(t, x, range_gates(mod, n_sweeps), pad=32)
        return float(range_equation(f_a, S_nom, 0.0, 0.0))

    r0, rp, rm = read(0.0), read(slope_error), read(-slope_error)
    return {
        "range_nominal": r0,
        "range_plus": rp,
        "range_minus": rm,
        "one_sided": (rp - r0) / r0 / slope_error,
        "differential": (rp - rm) / r0 / slope_error,
    }
