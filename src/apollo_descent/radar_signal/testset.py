"""The digital test set for the altimeter modulator, simulated count by count, and its error analysis.

Source: "Digital tester okays Apollo's altimeter" (V. M. Andreone, J. H. Poirier, Electronics,
15 May 1967, the side article of the landing-radar article [ELEC]).

What the test set does, as the article describes it:

* The modulator's r-f output (about 99.79 MHz) is buffered, mixed with a 90 MHz crystal oscillator,
  and the difference (about 9.79 MHz) filtered and limited; its cycles are counted.
* A 10 MHz clock divided by 7000 gives 700 us shift pulses for a 10-stage shift register (one
  stage set at a time); the rising edge of the blanking signal (start of the downsweep) starts the
  sequence, so lines N1 .. N10 are high in turn for 700 us and divide the 7000 us downsweep into ten
  sub-periods (T/dt = 10).
* Sweep rate (switch S2 at RATE): the reversible accumulator counts up during N1 and down during
  N10, over 1 or 1000 sweeps (switch S1). For a linear downsweep the result is

      Delta N = N1 - N10 = m dt (T - dt)                        per sweep, m = (f_H - f_L)/T

  independent of the centre frequency. The accumulator has five digits, so a 1000-sweep run reads
  Delta N modulo 100 000 (its least significant digits) and a one-sweep run supplies the most
  significant ones; :func:`combine_digits` puts them together.
* Linearity (S2 at positions 1..9): the up count only, the frequency within interval k. The slope of
  the 10 % portion between the centres of intervals k and k+1 is (N_k - N_k+1)/(n dt^2), and
  I = (that slope - m)/m [ELEC glossary]; N10 is N1 - Delta N. The runs are taken in the order
  1..9, RATE, 9..1 and each count is the mean of its two readings (RECONSTRUCTED: the article gives
  the switch positions, not the order), so that a steady centre-frequency drift cancels; a linearity
  value is good to 0.21 % (mode 1) and 1.0 % (mode 2), 3 sigma, with 1000-sweep readings.
* Centre frequency (mode 3, deviation inhibited, no blanking): the button resets the divide-by-7000,
  the shift register and the accumulator, 1 us later the gate opens, and it closes at the trailing
  edge of N10, 7000 us later: f_c = 90 MHz + N / 7000 us (one count is 142.9 Hz).
* Sweep times: the 10 MHz clock is gated into the accumulator by the downsweep or the upsweep part
  of the blanking signal for one cycle: T and t' to 0.1 us, ratio a = T/t' and cycle t_s = T + t'.

Error analysis (RECONSTRUCTED readings of the article's text, each checked by simulation here):

* "p = L/[T/dt] - 1" is p = L/(T/dt - 1): a nonlinearity that makes the end intervals' slope
  differ from m by L shifts the interval centres' frequencies by L m dt/2 each, on a baseline of
  m (T - dt). For L = 5 % and T/dt = 10, p = 0.56 % (:func:`nonlinearity_slope_error`).
* Count quantisation: each 700 us count is within one cycle of the true phase advance; with the
  count phase independent from sweep to sweep (the free-running modulator's sweep-to-sweep frequency
  jitter, model value ``JITTER_RMS``, 700 Hz) the error of one Delta N has sigma = sqrt(1/3) count, about
  1.10 % of the 52.4 counts of one low-deviation sweep. Read "accuracy" as 3 sigma: one set of
  4500 sweeps is good to 0.049 %, which is the 0.05 % the slope must be measured to (the printed
  "0.5 %" for one set is read as 0.05 %), and four sets of 4500 to 0.0246 %, the article's
  "0.025 %" (:func:`averaging_accuracy`). 0.01 % takes about 110 000 sweeps ("accuracies within
  0.01 % can be achieved" by averaging more).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .modulator import DOWNSWEEP_TIME, F_CENTER, SUBINTERVAL, SWEEP_CYCLE, UPSWEEP_TIME, Modulator

CLOCK_FREQUENCY = 10.0e6  # Hz [ELEC tester]
DIVIDER = int(round(SUBINTERVAL * CLOCK_FREQUENCY))  # 7000: the divide-by-7000 timing circuit
N_STAGES = 10  # shift register stages N1 .. N10
LO_FREQUENCY = 90.0e6  # Hz, crystal oscillator of the mixer [ELEC tester]
CENTER_DELAY = 1e-6  # s, from the test button to the gate [ELEC tester]
CENTER_GATE = N_STAGES * SUBINTERVAL  # s, 7000 us
ACCUMULATOR_DIGITS = 5
ACCUMULATOR_MODULUS = 10 ** ACCUMULATOR_DIGITS
SWEEP_CHOICES = (1, 1000)  # switch S1

#: RECONSTRUCTED: "measured within an accuracy of 0.05 %, 10 times better than the slope tolerance".
SLOPE_TOLERANCE = 0.005
SLOPE_ACCURACY = 0.0005  # required measurement accuracy [ELEC tester]
LINEARITY_LIMIT = 0.05  # worst-case nonlinearity +-5 % [ELEC tester]
#: Model limits for lines the article gives no tolerance for (marked "model" in the report).
CENTER_TOLERANCE = 0.0005  # fraction of 99.79 MHz ("measuring center frequency within 0.05 %")
SWEEP_TIME_TOLERANCE = 0.01  # fraction, downsweep/upsweep ratio and sweep cycle
#: Model: rms sweep-to-sweep frequency jitter of the free-running modulator (Hz). About 0.5 cycle per
#: 700 us interval (700 Hz) is enough to make the fractional counts uniform and independent from sweep
#: to sweep, the premise of the averaging analysis; it cancels in N1 - N10 of one sweep.
JITTER_RMS = 700.0
DRIFT_INTERVAL = 60.0  # s between the two centre-frequency counts of the drift measurement
COUNT_SIGMA = math.sqrt(1.0 / 3.0)  # counts, 1 sigma of N1 - N10 with independent count phases


def nominal_delta_n(mod: Modulator) -> float:
    """Delta N of one sweep for a linear downsweep: m dt (T - dt) (counts)."""
    return mod.slope * SUBINTERVAL * (N_STAGES - 1) * SUBINTERVAL


def slope_from_delta_n(delta_n: float, n_sweeps: int) -> float:
    """m = Delta N / (n dt (T - dt)) with the test set's T = 10 dt (Hz/s)."""
    return delta_n / (n_sweeps * SUBINTERVAL * (N_STAGES - 1) * SUBINTERVAL)


def accumulate(total: int) -> int:
    """What the 5-digit reversible accumulator shows for a net count (modulo 100 000)."""
    return int(total) % ACCUMULATOR_MODULUS


def combine_digits(one_sweep: int, reading: int, n_sweeps: int) -> int:
    """Net count over n sweeps from the n-sweep reading (least significant digits) and a one-sweep run
    (most significant digits): reading + 100000 k, with k making it nearest n x one_sweep."""
    k = round((n_sweeps * one_sweep - reading) / ACCUMULATOR_MODULUS)
    return int(reading + k * ACCUMULATOR_MODULUS)


# -- the counting itself ------------------------------------------------------------------------------


def _if_phase(mod: Modulator, times, sweep_index, t_sweep, jitter, phi0):
    """Cycles of the limited difference frequency (modulator - 90 MHz) at ``times``.

    ``jitter[k]`` (Hz) is sweep k's frequency offset; its phase accumulates over the earlier sweeps.
    """
    before = (np.cumsum(jitter) - jitter) * mod.sweep_cycle
    jit = before[sweep_index] + jitter[sweep_index] * (times - t_sweep)
    return mod.phase(times, f_ref=LO_FREQUENCY) + jit + phi0


def gated_counts(mod: Modulator, n_sweeps: int, edges, rng: np.random.Generator, t_start: float = 0.0,
                 jitter_rms: float = JITTER_RMS) -> np.ndarray:
    """Counts[k, j] of IF cycles between ``edges[j]`` and ``edges[j+1]`` (s after sweep k's blanking edge).

    The gate edges follow the blanking edge by a random fraction of a clock period (the shift register
    starts on the next clock pulse), and the IF phase at the first sweep is random.
    """
    k = np.arange(n_sweeps)
    k0 = math.ceil(t_start / mod.sweep_cycle)
    t_k = (k0 + k) * mod.sweep_cycle
    sync = rng.uniform(0.0, 1.0 / CLOCK_FREQUENCY, n_sweeps)
    times = t_k[:, None] + sync[:, None] + np.asarray(edges, dtype=float)[None, :]
    jitter = jitter_rms * rng.standard_normal(n_sweeps)
    ph = _if_phase(mod, times, k[:, None], t_k[:, None], jitter, rng.uniform())
    return np.diff(np.floor(ph), axis=1).astype(np.int64)


def _interval_edges():
    return np.arange(N_STAGES + 1) * SUBINTERVAL


def _run(mod, n, line_up, line_down, rng, t):
    """One accumulator run over n sweeps: up count during line_up, down count during line_down (1-based)."""
    c = gated_counts(mod, n, _interval_edges(), rng, t)
    total = int(c[:, line_up - 1].sum()) - (int(c[:, line_down - 1].sum()) if line_down else 0)
    return accumulate(total), t + (n + 1) * mod.sweep_cycle


def _measure(mod, n_sweeps, line_up, line_down, rng, t):
    """Net count over n_sweeps as the operator gets it: a 1-sweep run, and a 1000-sweep run if asked."""
    one, t = _run(mod, 1, line_up, line_down, rng, t)
    if n_sweeps == 1:
        return one, t
    reading, t = _run(mod, n_sweeps, line_up, line_down, rng, t)
    return combine_digits(one, reading, n_sweeps), t


@dataclass(frozen=True)
class SweepRate:
    delta_n: int  # net N1 - N10 over the run
    n_sweeps: int
    slope: float  # Hz/s
    accuracy: float  # fraction, 3 sigma of the count quantisation

    @property
    def per_sweep(self) -> float:
        return self.delta_n / self.n_sweeps


def measure_sweep_rate(mod: Modulator, n_sweeps: int, rng: np.random.Generator, t: float = 0.0):
    """S2 at RATE: (SweepRate, time after the runs)."""
    _check_sweeps(n_sweeps)
    dn, t = _measure(mod, n_sweeps, 1, N_STAGES, rng, t)
    acc = 3.0 * COUNT_SIGMA / (nominal_delta_n(mod) * math.sqrt(n_sweeps))
    return SweepRate(dn, n_sweeps, slope_from_delta_n(dn, n_sweeps), acc), t


def measure_linearity(mod: Modulator, n_sweeps: int, rng: np.random.Generator, t: float = 0.0):
    """S2 at positions 1..9, RATE, 9..1: linearity I of the nine 10 % portions between interval centres
    (fractions), the mean interval counts N1..N10 over n sweeps, the sweep rate, and the time after.

    Order of the runs (RECONSTRUCTED, the article gives the switch positions only): 1..9, RATE, 9..1,
    each interval count the mean of its two readings, so that all counts refer to the same mean time
    and a steady centre-frequency drift cancels (N10 is N1 - Delta N).
    """
    _check_sweeps(n_sweeps)
    forward = []
    for pos in range(1, N_STAGES):
        c, t = _measure(mod, n_sweeps, pos, 0, rng, t)
        forward.append(c)
    rate, t = measure_sweep_rate(mod, n_sweeps, rng, t)
    backward = []
    for pos in range(N_STAGES - 1, 0, -1):
        c, t = _measure(mod, n_sweeps, pos, 0, rng, t)
        backward.append(c)
    counts = 0.5 * (np.array(forward, dtype=float) + np.array(backward[::-1], dtype=float))
    counts = np.append(counts, counts[0] - rate.delta_n)  # N10 = N1 - Delta N
    portion_slope = (counts[:-1] - counts[1:]) / (n_sweeps * SUBINTERVAL ** 2)
    return (portion_slope - rate.slope) / rate.slope, counts, rate, t


def linearity_accuracy(mod: Modulator, n_sweeps: int, jitter_rms: float = JITTER_RMS) -> float:
    """3 sigma of a measured linearity value (fraction): quantisation (1/6 count^2 per count) and the
    sweep-to-sweep jitter (jitter x dt per count), which cancels in N1 - N10 but not between runs."""
    sig = math.sqrt(1.0 / 6.0 + (jitter_rms * SUBINTERVAL) ** 2)
    return 3.0 * sig / (mod.slope * SUBINTERVAL ** 2 * math.sqrt(n_sweeps))


@dataclass(frozen=True)
class SweepTimes:
    downsweep: float  # s, T
    upsweep: float  # s, t'

    @property
    def ratio(self) -> float:
        """a = T/t' (the glossary's "a = 1/t'" read with the T restored)."""
        return self.downsweep / self.upsweep

    @property
    def cycle(self) -> float:
        """t_s = T + t'."""
        return self.downsweep + self.upsweep


def measure_sweep_times(mod: Modulator, rng: np.random.Generator) -> SweepTimes:
    """Clock counts gated by the downsweep and the upsweep of the blanking signal, one cycle each."""
    if not mod.blanked:
        raise ValueError("sweep times need the blanking signal (modes 1 and 2)")
    ph = rng.uniform(size=2)
    n_down = math.floor(ph[0] + mod.downsweep_time * CLOCK_FREQUENCY) - math.floor(ph[0])
    n_up = math.floor(ph[1] + mod.upsweep_time * CLOCK_FREQUENCY) - math.floor(ph[1])
    return SweepTimes(n_down / CLOCK_FREQUENCY, n_up / CLOCK_FREQUENCY)


def measure_center_frequency(mod: Modulator, rng: np.random.Generator, t: float = 0.0) -> tuple[float, int]:
    """Mode 3 count over 7000 us from 1 us after the button at time t: (f_c in Hz, count)."""
    m3 = mod.with_mode(3)
    t0 = t + CENTER_DELAY + rng.uniform(0.0, 1.0 / CLOCK_FREQUENCY)
    ph = m3.phase(np.array([t0, t0 + CENTER_GATE]), f_ref=LO_FREQUENCY) + rng.uniform()
    n = int(math.floor(ph[1]) - math.floor(ph[0]))
    return LO_FREQUENCY + accumulate(n) / CENTER_GATE, n


def measure_drift(mod: Modulator, rng: np.random.Generator, t: float = 0.0,
                  interval: float = DRIFT_INTERVAL) -> tuple[float, float]:
    """Centre-frequency drift from two mode-3 counts ``interval`` apart: (Hz/s, 3-sigma accuracy Hz/s)."""
    f1, _ = measure_center_frequency(mod, rng, t)
    f2, _ = measure_center_frequency(mod, rng, t + interval)
    acc = 3.0 * COUNT_SIGMA / CENTER_GATE / interval
    return (f2 - f1) / interval, acc


def _check_sweeps(n):
    if n not in SWEEP_CHOICES:
        raise ValueError(f"sweeps {n!r}: the test set averages over 1 or 1000 sweeps")


# -- a whole test -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SpecLine:
    """One line of the test report. ``passed`` is None for a line with no limit (information)."""

    name: str
    measured: float
    unit: str
    nominal: float | None
    limit: str
    passed: bool | None
    accuracy: str = ""


@dataclass(frozen=True)
class ModulatorReport:
    lines: tuple
    n_sweeps: int
    modulator: Modulator

    @property
    def passed(self) -> bool:
        return all(ln.passed is not False for ln in self.lines)


def run_test_set(modulator: Modulator | None = None, n_sweeps: int = 1000, seed: int = 0) -> ModulatorReport:
    """Every measurement of the test set on a modulator (its faults apply in all modes).

    Modes 1 and 2: sweep rate and linearity; mode 1: sweep times; mode 3: centre frequency and drift.
    """
    _check_sweeps(n_sweeps)
    base = modulator or Modulator()
    rng = np.random.default_rng(seed)
    lines = []
    t = 0.0
    for mode in (1, 2):
        mod = base.with_mode(mode)
        lin, _, rate, t = measure_linearity(mod, n_sweeps, rng, t)
        m_nom = Modulator(mode=mode).slope
        dev = rate.slope / m_nom - 1.0
        lines.append(SpecLine(f"mode {mode} downsweep average slope", rate.slope, "Hz/s", m_nom,
                              f"+-{SLOPE_TOLERANCE:.1%}", abs(dev) <= SLOPE_TOLERANCE,
                              f"+-{rate.accuracy:.3%} (3 sigma)"))
        worst = float(lin[np.argmax(np.abs(lin))])
        lines.append(SpecLine(f"mode {mode} linearity, worst 10 % portion", worst, "fraction", 0.0,
                              f"+-{LINEARITY_LIMIT:.0%}", abs(worst) <= LINEARITY_LIMIT,
                              f"+-{linearity_accuracy(mod, n_sweeps):.2%} (3 sigma)"))
    times = measure_sweep_times(base.with_mode(1), rng)
    a_nom = DOWNSWEEP_TIME / UPSWEEP_TIME
    lines.append(SpecLine("downsweep/upsweep ratio", times.ratio, "", a_nom, f"+-{SWEEP_TIME_TOLERANCE:.0%} (model)",
                          abs(times.ratio / a_nom - 1.0) <= SWEEP_TIME_TOLERANCE, "+-0.1 us per time"))
    lines.append(SpecLine("sweep cycle", times.cycle, "s", SWEEP_CYCLE, f"+-{SWEEP_TIME_TOLERANCE:.0%} (model)",
                          abs(times.cycle / SWEEP_CYCLE - 1.0) <= SWEEP_TIME_TOLERANCE, "+-0.2 us"))
    fc, _ = measure_center_frequency(base, rng, t)
    lines.append(SpecLine(f"centre frequency (mode 3, at {t:.0f} s)", fc, "Hz", F_CENTER,
                          f"+-{CENTER_TOLERANCE:.2%} (model)",
                          abs(fc / F_CENTER - 1.0) <= CENTER_TOLERANCE,
                          f"+-{1.0 / CENTER_GATE:.1f} Hz (1 count)"))
    drift, dacc = measure_drift(base, rng, t)
    lines.append(SpecLine("centre-frequency drift (mode 3)", drift, "Hz/s", None, "none in the article", None,
                          f"+-{dacc:.1f} Hz/s (3 sigma, {DRIFT_INTERVAL:.0f} s apart)"))
    return ModulatorReport(tuple(lines), n_sweeps, base)


# -- error analysis -----------------------------------------------------------------------------------


def nonlinearity_slope_error(L: float, t_over_dt: float = N_STAGES) -> float:
    """The article's p = L/[T/dt - 1]: slope error from a nonlinearity L of the end intervals."""
    return L / (t_over_dt - 1.0)


def end_linearity_per_nonlinearity() -> float:
    """Linearity I of the first (and last) 10 % interval per unit peak nonlinearity of the S-curve."""
    return math.sin(0.2 * math.pi) / (0.2 * math.pi)


def simulate_nonlinearity_error(L: float, mode: int = 2) -> dict:
    """Slope error of the N1 - N10 method on an inverted-S modulator whose end intervals have linearity L.

    Uses the exact (unquantised) phase advance over each interval, so the number is the method's, not
    the counter's. Returns the simulated error, the article's formula and the peak nonlinearity used.
    """
    eps = L / end_linearity_per_nonlinearity()
    mod = Modulator(mode=mode, nonlinearity=eps)
    edges = _interval_edges()
    ph = mod.phase(edges, f_ref=LO_FREQUENCY)
    n = np.diff(ph)
    m_hat = slope_from_delta_n(n[0] - n[-1], 1)
    return {"L": L, "peak_nonlinearity": eps, "simulated": m_hat / mod.slope - 1.0,
            "formula": nonlinearity_slope_error(L)}


def averaging_accuracy(n_sets: int = 4, sweeps_per_set: int = 4500, mode: int = 2, trials: int = 48,
                       seed: int = 0, k_sigma: float = 3.0, jitter_rms: float = JITTER_RMS) -> dict:
    """Golden's averaging analysis by simulation: accuracy (k_sigma x sigma of the relative slope error)
    of one sweep, of one set of ``sweeps_per_set`` and of the mean of ``n_sets`` consecutive sets.

    ``trials`` independent experiments of n_sets x sweeps_per_set counted sweeps each (N1 and N10 only).
    Returns the accuracies from the pooled per-sweep sigma (``*_pooled``, precise) and from the scatter
    of the set means and grand means over the trials (``*_trials``, a check of independence).
    """
    rng = np.random.default_rng(seed)
    mod = Modulator(mode=mode)
    edges = np.array([0.0, SUBINTERVAL, (N_STAGES - 1) * SUBINTERVAL, N_STAGES * SUBINTERVAL])
    dn0 = nominal_delta_n(mod)
    n_total = n_sets * sweeps_per_set
    set_err, grand_err, sweep_err = [], [], []
    for _ in range(trials):
        c = gated_counts(mod, n_total, edges, rng, 0.0, jitter_rms)
        e = (c[:, 0] - c[:, 2]) / dn0 - 1.0
        sweep_err.append(e)
        s = e.reshape(n_sets, sweeps_per_set).mean(axis=1)
        set_err.append(s)
        grand_err.append(s.mean())
    sweep_err = np.concatenate(sweep_err)
    sig = float(np.std(sweep_err))
    return {
        "mode": mode,
        "n_sets": n_sets,
        "sweeps_per_set": sweeps_per_set,
        "delta_n_per_sweep": dn0,
        "per_sweep": k_sigma * sig,
        "per_set_pooled": k_sigma * sig / math.sqrt(sweeps_per_set),
        "combined_pooled": k_sigma * sig / math.sqrt(n_total),
        "per_set_trials": k_sigma * float(np.std(np.concatenate(set_err))),
        "combined_trials": k_sigma * float(np.std(grand_err)),
        "mean_error": float(np.mean(sweep_err)),
        "sweeps_for_0.01pct": int(math.ceil((k_sigma * sig / 1e-4) ** 2)),
        "k_sigma": k_sigma,
    }


def with_faults(nonlinearity: float = 0.0, slope_error: float = 0.0, drift: float = 0.0) -> Modulator:
    """A mode-1 modulator with injected faults (fractions, Hz/s)."""
    return replace(Modulator(), nonlinearity=nonlinearity, slope_error=slope_error, drift=drift)
