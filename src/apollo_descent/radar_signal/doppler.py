"""Doppler velocity sensor: three beams, per-beam Doppler, data converters, display axes, signals.

Sources: [ELEC] main article (Eq 1, the primed display axes, the quadrature pairs, spurious
returns) and docs/equations.md#landing-radar. The geometry and the converters are those of
``world/radar.py`` and ``lr_geometry.py`` (imported, not repeated):

    D_i = (2/lambda_v) V_A . b_i                                     (closing positive)
    Vxa = -lambda_v/(2 cos LAMBDA cos xi) (D1 + D3)/2                [ELEC] Eq (1)
    Vya =  lambda_v/(4 sin LAMBDA) (D1 - D2)                         RECONSTRUCTED (equations.md#landing-radar)
    Vza =  lambda_v/(4 cos LAMBDA sin xi) (D3 - D2)                  RECONSTRUCTED (equations.md#landing-radar)

Display axes [ELEC]: rotated about Ya through zeta so that V'xa lies in the plane of beams 1 and 2;
with the spec's layout zeta = xi = 20.38 deg and V'xa is along the altimeter beam (pointing away
from the surface):

    V'xa =  Vxa cos zeta + Vza sin zeta,   V'ya = Vya,   V'za = -Vxa sin zeta + Vza cos zeta

Signals, as the antenna assembly delivers them: complex samples x = I + jQ of each beam's
quadrature pair. A true lunar return has one sideband (+D for closing motion); a vibrating object
in the beam (a loose hold-down strap) returns both sidebands +-f, a real-valued signal. The lunar
return is spread in frequency by the beam width (:func:`doppler_spread`); it is synthesised as a
Gaussian random process of that spectrum. Noise is complex white Gaussian of unit power, so an
``snr_db`` is the signal-to-noise ratio in the whole sampled band fs.
"""

from __future__ import annotations

import math

import numpy as np

from ..lr_geometry import beams_antenna
from ..world.radar import LAMBDA_A, LAMBDA_BEAM, LAMBDA_V, XI, converter, dopplers, in_velocity_capability
from .altimeter import K_DOPPLER

ZETA = XI  # rad, display-axis rotation about Ya (docs/equations.md#landing-radar: zeta = xi)
#: Two-way rms angular spread of a beam whose one-way half-power width is theta: theta / (4 sqrt(ln 2)).
TWO_WAY_RMS_PER_HPBW = 1.0 / (4.0 * math.sqrt(math.log(2.0)))
VELOCITY_BEAMWIDTH = (math.radians(3.7), math.radians(7.3))  # E, H plane [ELEC table]
ALTIMETER_BEAMWIDTH = (math.radians(3.9), math.radians(7.5))  # E, H plane [ELEC table]


def beams() -> np.ndarray:
    """Rows b1, b2, b3, b4: unit beam directions in antenna axes (toward the surface)."""
    return beams_antenna(LAMBDA_BEAM, XI)


def beam_dopplers(V_A) -> np.ndarray:
    """D1, D2, D3 (Hz) for the surface-relative velocity V_A (m/s, antenna axes)."""
    return dopplers(np.asarray(V_A, dtype=float), LAMBDA_BEAM, XI, LAMBDA_V)


def altimeter_doppler(V_A) -> float:
    """f_d of the altimeter beam, (2/lambda_a) V_A . b4 (Hz, closing positive)."""
    return float(2.0 / LAMBDA_A * np.dot(np.asarray(V_A, dtype=float), beams()[3]))


def doppler_correction(D1, D2):
    """K (D1 + D2) of Eq (2): the altimeter-beam Doppler rebuilt from velocity beams 1 and 2 (Hz)."""
    return K_DOPPLER * (np.asarray(D1) + np.asarray(D2))


def antenna_velocity(D) -> np.ndarray:
    """The data converters: (Vxa, Vya, Vza) in m/s from D1, D2, D3 (Eq 1 and docs/equations.md#landing-radar)."""
    return np.asarray(converter(np.asarray(D, dtype=float), LAMBDA_BEAM, XI, LAMBDA_V))


def display_velocity(V_A, zeta: float = ZETA) -> np.ndarray:
    """(V'xa, V'ya, V'za): antenna-axis velocity in the display axes rotated by zeta about Ya."""
    vx, vy, vz = (float(c) for c in V_A)
    c, s = math.cos(zeta), math.sin(zeta)
    return np.array([vx * c + vz * s, vy, -vx * s + vz * c])


def display_axes(zeta: float = ZETA) -> np.ndarray:
    """Rows X'a, Y'a, Z'a in antenna axes."""
    c, s = math.cos(zeta), math.sin(zeta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def in_capability(V_A) -> bool:
    """The article's velocity capability (Vxa -2000..+500, Vya +-500, Vza -500..+3000 ft/s)."""
    return bool(in_velocity_capability(np.asarray(V_A, dtype=float)))


def _perpendiculars(b):
    """Two unit vectors across beam b: e_E (toward Ya) and e_H = b x e_E (model assumption)."""
    ya = np.array([0.0, 1.0, 0.0])
    e1 = ya - np.dot(ya, b) * b
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(b, e1)


def doppler_spread(V_A, beam: int, lam: float = LAMBDA_V, beamwidth=VELOCITY_BEAMWIDTH) -> float:
    """rms Doppler spread (Hz) of beam ``beam`` (0..3) over its two-way pattern.

    sigma_f = (2/lambda) sqrt((V.e_E)^2 s_E^2 + (V.e_H)^2 s_H^2), s = HPBW/(4 sqrt(ln 2)). Which array
    plane lies along Ya is not in the article; the narrower (E) plane is taken across Ya (model).
    """
    b = beams()[beam]
    e1, e2 = _perpendiculars(b)
    V = np.asarray(V_A, dtype=float)
    s1, s2 = (w * TWO_WAY_RMS_PER_HPBW for w in beamwidth)
    return 2.0 / lam * math.hypot(np.dot(V, e1) * s1, np.dot(V, e2) * s2)


def beam_offsets(beam: int, n: int, rng: np.random.Generator, beamwidth=VELOCITY_BEAMWIDTH) -> np.ndarray:
    """n directions drawn over the two-way pattern of ``beam`` (unit vectors, rows)."""
    b = beams()[beam]
    e1, e2 = _perpendiculars(b)
    s1, s2 = (w * TWO_WAY_RMS_PER_HPBW for w in beamwidth)
    d = b[None, :] + (s1 * rng.standard_normal(n))[:, None] * e1 + (s2 * rng.standard_normal(n))[:, None] * e2
    return d / np.linalg.norm(d, axis=1, keepdims=True)


# -- quadrature signals -----------------------------------------------------------------------------


def noise(n: int, rng: np.random.Generator) -> np.ndarray:
    """Complex white Gaussian noise, unit power."""
    return (rng.standard_normal(n) + 1j * rng.standard_normal(n)) * math.sqrt(0.5)


def tone(f: float, fs: float, n: int, snr_db: float, rng: np.random.Generator) -> np.ndarray:
    """Single-sideband point return exp(j 2 pi f t + phi) of power 10^(snr_db/10)."""
    a = 10.0 ** (snr_db / 20.0)
    return a * np.exp(1j * (2.0 * math.pi * f * np.arange(n) / fs + rng.uniform(0.0, 2.0 * math.pi)))


def spread_return(f: float, sigma_f: float, fs: float, n: int, snr_db: float, rng: np.random.Generator):
    """Single-sideband surface return: Gaussian process centred on f with rms spread sigma_f (Hz)."""
    if sigma_f <= 0.0:
        return tone(f, fs, n, snr_db, rng)
    freqs = np.fft.fftfreq(n, 1.0 / fs)
    df = (freqs - f + 0.5 * fs) % fs - 0.5 * fs  # distance from f on the circle of the sampled band
    shape = np.exp(-0.5 * (df / sigma_f) ** 2)
    power = 10.0 ** (snr_db / 10.0)
    amp = np.sqrt(power * n * n * shape / shape.sum())
    return np.fft.ifft(amp * noise(n, rng))


def double_sideband(f: float, fs: float, n: int, snr_db: float, rng: np.random.Generator) -> np.ndarray:
    """A vibrating reflector: a real signal sqrt(2 P) cos(2 pi f t + phi), both sidebands +-f, power P."""
    a = math.sqrt(2.0) * 10.0 ** (snr_db / 20.0)
    return a * np.cos(2.0 * math.pi * f * np.arange(n) / fs + rng.uniform(0.0, 2.0 * math.pi)) + 0j
