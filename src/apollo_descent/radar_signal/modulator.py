"""The altimeter's frequency modulator: a 130 Hz sawtooth around 99.79 MHz, multiplied x96 to X band.

Source: the side article "Digital tester okays Apollo's altimeter" (Andreone and Poirier,
Electronics, 15 May 1967 [ELEC]) and docs/equations.md#landing-radar.

The modulator output falls linearly from f_H to f_L during the downsweep (duration T), flies back
during the upsweep (duration t'), and repeats 130 times a second. A blanking signal, high during
the downsweep, is produced with it in modes 1 and 2. Three modes:

=====  =========================  ===================================  ============================
mode   name                       output                               use
=====  =========================  ===================================  ============================
1      high deviation             99.998 -> 99.582 MHz (+-208 kHz)     below 2500 ft (low scale)
2      low deviation              +-41.6 kHz                           above 2500 ft (high scale)
3      deviation inhibited        constant 99.79 MHz, no blanking      built-in test only
=====  =========================  ===================================  ============================

RECONSTRUCTED (the article does not say these outright; each reading is the one consistent with all
of its numbers):

* ``DOWNSWEEP_TIME`` T = 7.000 ms: the test set's shift register divides the downsweep into ten
  700 us sub-periods (T/dt = 10), and the quoted low-deviation slope "approximately 12 MHz/s" with
  "42 Hz over one sweep for 500 ppm" gives 83.2 kHz / 7.0 ms = 11.886 MHz/s, 6 kHz/s x 7 ms = 42 Hz.
  The upsweep is the rest of the 1/130 s cycle: t' = 0.6923 ms (downsweep/upsweep ratio 10.11).
* Mode 2 deviates +-41.6 kHz (83.2 kHz peak to peak), not 41.6 kHz peak to peak: only this gives the
  12 MHz/s slope and the factor 5 between the two modes that the LGC's range scales have (low-scale
  count 1.079 ft, high scale x5; docs/equations.md#landing-radar).
* The characteristics table's "208 MHz and 42 MHz" are the modulator's +-208 kHz and +-41.6 kHz with
  the unit misprinted (docs/equations.md#landing-radar). At X band, after the x96 multiplication, they
  are +-19.97 MHz and +-3.99 MHz, and the sweep rates S are 5.705 GHz/s and 1.141 GHz/s.
* ``MULTIPLIER`` = 96: 96 x 99.79 MHz = 9579.84 MHz, the table's 9.58 GHz altimeter frequency.

A check that ties these together: with S = 96 x 416 kHz / 7 ms the beat is 2S/c = 38.06 Hz per metre,
so the LGC's low-scale range count of 0.32888 m is 12.52 Hz, the same 12.5 Hz count (an 80 ms gate,
the LGC's 80 ms sampling cycle) as the velocity channel (docs/equations.md#landing-radar); the high scale is 5x coarser
with a 5x lower S, the same 12.5 Hz again.

Injected faults for the test set: ``slope_error`` scales the deviation with T fixed (a 1 % slope
error); ``nonlinearity`` bends the downsweep into an inverted S (one sine period), its value being the
peak deviation of the local slope from the average slope (steeper at both ends, flatter in the middle);
``drift`` moves the centre frequency linearly in time (Hz/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..units import FT
from ..world.radar import H_LSB_LOW, HI_SCALE_FACTOR, HISCALIM_COUNTS

C_LIGHT = 299_792_458.0  # m/s

F_CENTER = 99.79e6  # Hz, modulator centre frequency [ELEC tester]
MULTIPLIER = 96  # RECONSTRUCTED: 96 x 99.79 MHz = 9.58 GHz, the altimeter transmitter [ELEC table]
HALF_DEVIATION = {1: 208.0e3, 2: 41.6e3, 3: 0.0}  # Hz about the centre [ELEC tester]; mode 2 RECONSTRUCTED +-
MODE_NAMES = {1: "high deviation", 2: "low deviation", 3: "deviation inhibited"}
SWEEP_FREQUENCY = 130.0  # Hz, sawtooth repetition [ELEC table]
SWEEP_CYCLE = 1.0 / SWEEP_FREQUENCY  # s, t_s = T + t'
SUBINTERVAL = 700e-6  # s, the test set's sampling interval dt [ELEC tester]
DOWNSWEEP_TIME = 10 * SUBINTERVAL  # s, T (RECONSTRUCTED: T/dt = 10)
UPSWEEP_TIME = SWEEP_CYCLE - DOWNSWEEP_TIME  # s, t'
#: Slant range below which the radar is in mode 1 (low range scale): the LGC's HISCALIM, 2481.7 ft,
#: where the article says "2,500 feet".
MODE_SWITCH_RANGE = HISCALIM_COUNTS * HI_SCALE_FACTOR * H_LSB_LOW
ARTICLE_MODE_SWITCH_ALTITUDE = 2500.0 * FT


def mode_for_range(slant_range: float) -> int:
    """Modulator mode the radar uses at this slant range: 1 (high deviation) below ~2500 ft, else 2."""
    return 1 if slant_range < MODE_SWITCH_RANGE else 2


@dataclass(frozen=True)
class Modulator:
    """One altimeter modulator: the frequency law of its sawtooth, as a function of time.

    Time 0 is the start of a downsweep (the rising edge of the blanking signal). All frequencies in
    Hz at the modulator output (multiply by ``MULTIPLIER`` for X band).
    """

    mode: int = 1
    f_center: float = F_CENTER
    downsweep_time: float = DOWNSWEEP_TIME
    upsweep_time: float = UPSWEEP_TIME
    slope_error: float = 0.0  # fraction: deviation (and so the downsweep slope) scaled by 1 + slope_error
    nonlinearity: float = 0.0  # fraction: peak local-slope deviation of the inverted-S downsweep
    drift: float = 0.0  # Hz/s, centre-frequency drift

    def __post_init__(self):
        if self.mode not in HALF_DEVIATION:
            raise ValueError(f"modulator mode {self.mode!r}: allowed 1, 2, 3")
        if not (self.downsweep_time > 0.0 and self.upsweep_time > 0.0):
            raise ValueError("modulator sweep times must be positive")
        if not -0.5 <= self.slope_error <= 0.5:
            raise ValueError(f"modulator slope error {self.slope_error!r}: allowed -0.5 .. 0.5")
        if not 0.0 <= self.nonlinearity <= 0.5:
            raise ValueError(f"modulator nonlinearity {self.nonlinearity!r}: allowed 0 .. 0.5")

    # -- the sawtooth's numbers ----------------------------------------------------------------

    @property
    def half_deviation(self) -> float:
        """A: the output swings from f_c + A to f_c - A (Hz)."""
        return HALF_DEVIATION[self.mode] * (1.0 + self.slope_error)

    @property
    def f_high(self) -> float:
        """f_H, upper band limit at t = 0 (Hz)."""
        return self.f_center + self.half_deviation

    @property
    def f_low(self) -> float:
        """f_L, lower band limit (Hz)."""
        return self.f_center - self.half_deviation

    @property
    def sweep_cycle(self) -> float:
        """t_s = T + t' (s)."""
        return self.downsweep_time + self.upsweep_time

    @property
    def slope(self) -> float:
        """m = (f_H - f_L)/T, the downsweep average slope at the modulator (Hz/s, positive) [ELEC glossary]."""
        return 2.0 * self.half_deviation / self.downsweep_time

    @property
    def x_band_slope(self) -> float:
        """S, the transmitter's frequency deviation rate at X band (Hz/s), Eq (2) of the main article."""
        return MULTIPLIER * self.slope

    @property
    def blanked(self) -> bool:
        """Whether a blanking signal is produced (modes 1 and 2 only)."""
        return self.mode != 3

    def with_mode(self, mode: int) -> Modulator:
        """The same unit switched to another mode (faults kept)."""
        return replace(self, mode=mode)

    # -- time functions (vectorised) -------------------------------------------------------------

    def _local(self, t):
        t = np.asarray(t, dtype=float)
        k = np.floor(t / self.sweep_cycle)
        return t, t - k * self.sweep_cycle

    def frequency(self, t):
        """Instantaneous output frequency f(t) (Hz)."""
        t, s = self._local(t)
        A, T, tu = self.half_deviation, self.downsweep_time, self.upsweep_time
        u = np.clip(s / T, 0.0, 1.0)
        down = A - 2.0 * A * (u + self.nonlinearity * np.sin(2.0 * math.pi * u) / (2.0 * math.pi))
        up = -A + 2.0 * A * (s - T) / tu
        dev = np.where(s < T, down, up) if A else np.zeros_like(s)
        return self.f_center + self.drift * t + dev

    def modulation_phase(self, t):
        """psi(t) = integral of (f - f_center - drift*t) from 0 (cycles); periodic with t_s."""
        t, s = self._local(t)
        A, T, tu = self.half_deviation, self.downsweep_time, self.upsweep_time
        if not A:
            return np.zeros_like(s)
        u = np.clip(s / T, 0.0, 1.0)
        down = A * s - 2.0 * A * T * (u * u / 2.0 + self.nonlinearity * (1.0 - np.cos(2.0 * math.pi * u))
                                      / (4.0 * math.pi ** 2))
        r = s - T
        up = -A * r + A * r * r / tu
        return np.where(s < T, down, up)

    def phase(self, t, f_ref: float = 0.0):
        """Output phase in cycles, less f_ref*t (a mixer's local oscillator): integral of f - f_ref."""
        t = np.asarray(t, dtype=float)
        return (self.f_center - f_ref) * t + 0.5 * self.drift * t * t + self.modulation_phase(t)

    def x_band_phase(self, t):
        """Transmitter phase at X band (cycles): the x96 multiplier multiplies the phase."""
        return MULTIPLIER * self.phase(t)

    def blanking(self, t):
        """The blanking signal: True during the downsweep (modes 1 and 2); always False in mode 3."""
        t, s = self._local(t)
        if not self.blanked:
            return np.zeros(s.shape, dtype=bool)
        return s < self.downsweep_time

    def local_slope(self, t):
        """-df/dt during the downsweep (Hz/s, positive), drift included."""
        t, s = self._local(t)
        u = np.clip(s / self.downsweep_time, 0.0, 1.0)
        return self.slope * (1.0 + self.nonlinearity * np.cos(2.0 * math.pi * u)) - self.drift


def nominal(mode: int) -> Modulator:
    """A modulator exactly to the article's numbers."""
    return Modulator(mode=mode)
