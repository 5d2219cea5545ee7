"""The frequency tracker of one Doppler beam: a closed-loop servo on the beam's quadrature pair.

Source: [ELEC] main article, "frequency tracker" block diagram and "Spurious signal rejection". The
boxes, in the order the signal meets them (each one line or two of :meth:`FrequencyTracker.run`):

1. Single-sideband modulator: Doppler quadrature pair f_d times the VCO quadrature pair
   (about f_c + f_d); the output is the lower sideband, f_vco - f_d, very nearly f_c when tracking.
2. IF amplifier, a band-pass at f_c, and the second mixer with the carrier quadrature pair f_c,
   giving the loop's error frequency f_vco - f_c - f_d. Realised as the second mixer followed by
   its base-band equivalent, a Hann-weighted integrate-and-dump over ``block`` samples (IF
   bandwidth about fs/block, sidelobes -31 dB).
3. Error filter and integrator: the error frequency is low-pass filtered and integrated into the VCO
   frequency (a type-1 frequency-locked loop). While acquiring, the error comes from two filters
   split +-IF bandwidth/2 about the VCO (level above minus level below, pull-in over about +-2 IF
   bandwidths, blind to strong lines further out); once data good, from the phase advance of the
   tracking filter's output from one block to the next (unambiguous over +-IF bandwidth/2, precise).
4. VCO: its output, f_c + f_d, goes to the data converters and back to the SSB modulator.

Search, acquisition and the data-good discrete: with no signal the VCO sweeps the Doppler band.
The tracking filter (box 2) looks at one sideband and a noise-sampling filter, the same filter
on the other sideband output of the SSB modulator, at the mirror frequency. When the tracking filter's
level exceeds the noise filter's by ``acquire_ratio`` the sweep stops and the loop closes
(acquisition). The data-good discrete (the tracker's "d-c step voltage") comes on, no sooner than
``settle_time_constants`` loop time constants after acquisition, when the slowly averaged sideband
ratio has stayed above ``on_ratio`` for ``on_time``, and goes off when it has stayed
below ``off_ratio`` for ``off_time`` (hysteresis); the tracker then searches again. A vibrating
object returns both sidebands equally, so the ratio stays near 1 and it is never acquired; so is
near-zero Doppler, where the two filters overlap.

RECONSTRUCTED / model values (the article gives the architecture and the ~0.1 % accuracy only):

* ``F_CARRIER`` = 153.6 kHz: the LGC's velocity-count bias of 12288 counts at 12.5 Hz per count
  [L099 LVELBIAS comment] is what an 80 ms count of a VCO at f_c + D gives for D = 0.
* Block length, loop gain, thresholds and times below: chosen so that the loop pulls in from
  anywhere in the IF band in a few milliseconds and tracks the band centre to better than 0.1 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

F_CARRIER = 153.6e3  # Hz (RECONSTRUCTED, see above)
SEARCH, ACQUIRE, TRACK = 0, 1, 2
STATE_NAMES = {SEARCH: "search", ACQUIRE: "acquire", TRACK: "track"}


@dataclass(frozen=True)
class TrackerConfig:
    """Loop and logic constants (model values, see the module docstring)."""

    block: int = 128  # samples per integrate-and-dump (loop update)
    split: float = 0.5  # acquisition discriminator: filters offset +-split x IF bandwidth from the VCO
    f_carrier: float = F_CARRIER  # Hz
    search_low: float = -80.0e3  # Hz, Doppler band swept in search
    search_high: float = 80.0e3  # Hz
    search_step: float = 0.25  # sweep per block, in IF bandwidths (fs/block)
    loop_gain: float = 1.0 / 16.0  # fraction of the error frequency fed to the VCO per block, acquiring
    track_gain: float = 1.0 / 32.0  # the same once data good (narrow discriminator)
    error_filter: float = 0.25  # one-pole coefficient of the error filter
    fast_filter: float = 0.35  # one-pole coefficient of the filter levels used in search
    slow_filter: float = 0.05  # one-pole coefficient of the lock-indicator levels
    acquire_ratio: float = 6.0  # tracking / noise filter level that stops the search
    on_ratio: float = 4.0  # lock indicator: data good on above this ...
    on_time: float = 10e-3  # ... held this long (s)
    off_ratio: float = 2.0  # data good off below this ...
    off_time: float = 5e-3  # ... held this long (s)
    acquire_timeout: float = 15e-3  # s in acquisition without data good -> search again
    settle_time_constants: float = 3.0  # data good no sooner than this many loop time constants after acquiring


@dataclass
class TrackResult:
    """Histories of one run, one entry per loop update (block)."""

    fs: float
    config: TrackerConfig
    t: np.ndarray  # s, end of each block
    f_vco: np.ndarray  # Hz, VCO offset f_vco - f_c during the block (the tracker's Doppler output)
    error: np.ndarray  # Hz, filtered error frequency
    ratio_fast: np.ndarray  # tracking / noise-sampling filter level, search filter
    ratio_slow: np.ndarray  # the same, lock-indicator filter
    state: np.ndarray  # SEARCH, ACQUIRE, TRACK
    data_good: np.ndarray  # bool
    vco_phase: np.ndarray = field(repr=False)  # cycles of the VCO output (f_c + f_vco) at each block start

    @property
    def lock_time(self) -> float | None:
        """Time the data-good discrete first came on (s), or None."""
        i = np.flatnonzero(self.data_good)
        return float(self.t[i[0]]) if i.size else None

    def frequency(self, t0: float | None = None, t1: float | None = None) -> float:
        """Mean tracker output (VCO offset, Hz) over the data-good blocks in [t0, t1]."""
        sel = self.data_good.copy()
        if t0 is not None:
            sel &= self.t >= t0
        if t1 is not None:
            sel &= self.t <= t1
        if not sel.any():
            raise ValueError("no data-good tracker output in the interval")
        return float(np.mean(self.f_vco[sel]))

    def converter_count(self, t0: float, gate: float = 0.080) -> int:
        """Cycles of the VCO output counted by a data converter in [t0, t0 + gate] (12.5 Hz per count)."""
        tb = np.concatenate(([self.t[0] - self.config.block / self.fs], self.t))
        ph = np.concatenate((self.vco_phase, [self.vco_phase[-1] + (self.config.f_carrier + self.f_vco[-1])
                                              * self.config.block / self.fs]))
        if t0 < tb[0] or t0 + gate > tb[-1]:
            raise ValueError("converter gate outside the tracked record")
        p0, p1 = np.interp([t0, t0 + gate], tb, ph)
        return int(math.floor(p1) - math.floor(p0))

    def converter_doppler(self, t0: float, gate: float = 0.080) -> float:
        """Doppler the converter reads from its count: count/gate - f_c (Hz)."""
        return self.converter_count(t0, gate) / gate - self.config.f_carrier


def sample_rate_for(D: float, sigma_f: float, block: int = 128) -> float:
    """A sample rate for a beam of Doppler D and spread sigma_f (Hz): IF bandwidth fs/block of 4 sigma_f
    (at least 150 Hz) and the band D +- 4 sigma_f well inside the sampled +-fs/2 (at most 800 kHz)."""
    bw = max(4.0 * sigma_f, 150.0)
    return float(min(max(block * bw, 2.5 * (abs(D) + 4.0 * sigma_f)), 800.0e3))


def _split_gain(window, split: float, fs: float) -> float:
    """Slope at zero error (per Hz) of the split-filter discriminator (P_hi - P_lo)/(P_hi + P_lo)."""
    n = np.arange(window.size)
    h = 1e-3 * fs / window.size

    def d(phi):
        x = np.exp(2j * math.pi * phi * n / fs)
        p_hi = abs(np.dot(window * np.exp(-2j * math.pi * split * n / fs), x)) ** 2
        p_lo = abs(np.dot(window * np.exp(2j * math.pi * split * n / fs), x)) ** 2
        return (p_hi - p_lo) / (p_hi + p_lo)

    return (d(h) - d(-h)) / (2.0 * h)


class FrequencyTracker:
    """One beam's tracker. ``run(x, fs)`` processes complex quadrature samples x = I + jQ."""

    def __init__(self, config: TrackerConfig | None = None):
        self.config = config or TrackerConfig()

    def run(self, x, fs: float, f_start: float | None = None) -> TrackResult:
        cfg = self.config
        x = np.asarray(x, dtype=complex)
        N = cfg.block
        nblk = x.size // N
        if nblk < 2:
            raise ValueError(f"signal of {x.size} samples is shorter than two tracker blocks of {N}")
        Tb = N / fs
        bw = fs / N  # IF bandwidth (integrate-and-dump)
        if not (cfg.search_high - cfg.search_low) > bw:
            raise ValueError("tracker search band narrower than its IF bandwidth")
        n = np.arange(N)
        window = np.hanning(N + 2)[1:-1]
        window /= window.sum()  # IF filter shape (Hann-weighted integrate-and-dump)
        split = cfg.split * bw
        w_hi = window * np.exp(-2j * math.pi * split * n / fs)  # split filters of the acquisition discriminator
        w_lo = window * np.exp(2j * math.pi * split * n / fs)
        k_split = _split_gain(window, split, fs)
        t_all = np.arange(nblk * N) / fs
        carrier_conj = np.exp(-2j * math.pi * ((cfg.f_carrier * t_all) % 1.0))  # carrier quadrature pair f_c
        xb = x[: nblk * N].reshape(nblk, N)
        cb = carrier_conj.reshape(nblk, N)

        f_hat = cfg.search_low if f_start is None else float(f_start)
        phase = 0.0  # VCO phase, cycles, at the block start
        state, good = SEARCH, False
        z_prev = 0j
        cross = 0j  # filtered phase-advance product (tracking)
        d_filt = 0.0  # filtered split-filter discriminator (acquiring)
        pt_f = pi_f = pt_s = pi_s = 0.0
        t_on = t_off = t_acq = 0
        n_on = max(8, int(round(cfg.on_time / Tb)))
        n_off = max(4, int(round(cfg.off_time / Tb)))
        n_settle = int(math.ceil(cfg.settle_time_constants / cfg.loop_gain))
        n_acq = max(n_settle + 2 * n_on, int(round(cfg.acquire_timeout / Tb)))

        out_f, out_e = np.empty(nblk), np.empty(nblk)
        out_rf, out_rs = np.empty(nblk), np.empty(nblk)
        out_s, out_g = np.empty(nblk, dtype=np.int8), np.empty(nblk, dtype=bool)
        out_p = np.empty(nblk)
        e = 0.0
        for k in range(nblk):
            f_vco = cfg.f_carrier + f_hat
            vco = np.exp(2j * math.pi * ((phase % 1.0) + f_vco * n / fs))  # VCO quadrature pair
            ssb = vco * np.conj(xb[k])  # SSB modulator, lower sideband: f_vco - f_d
            ssb_other = vco * xb[k]  # the other sideband output
            err = ssb * cb[k]  # second mixer: error signal at f_vco - f_c - f_d
            z = np.dot(window, err)  # IF filter: tracking-filter output
            z_img = np.dot(window, ssb_other * cb[k])  # noise-sampling filter, mirror sideband
            out_f[k], out_p[k] = f_hat, phase
            phase += f_vco * Tb

            p_t, p_i = abs(z) ** 2, abs(z_img) ** 2
            pt_f += cfg.fast_filter * (p_t - pt_f)
            pi_f += cfg.fast_filter * (p_i - pi_f)
            pt_s += cfg.slow_filter * (p_t - pt_s)
            pi_s += cfg.slow_filter * (p_i - pi_s)
            r_fast = pt_f / pi_f if pi_f > 0.0 else 0.0
            r_slow = pt_s / pi_s if pi_s > 0.0 else 0.0

            if state == SEARCH:
                if k > 0 and r_fast > cfg.acquire_ratio:  # sideband comparison passed: close the loop
                    state, t_acq, d_filt = ACQUIRE, 0, 0.0
                else:
                    f_hat += cfg.search_step * bw  # sweep the VCO
                    if f_hat > cfg.search_high:
                        f_hat = cfg.search_low
            if state == ACQUIRE:  # split-filter discriminator: level above vs below the VCO, pull-in +-2 bw
                p_hi, p_lo = abs(np.dot(w_hi, err)) ** 2, abs(np.dot(w_lo, err)) ** 2
                d = (p_hi - p_lo) / (p_hi + p_lo) if p_hi + p_lo > 0.0 else 0.0
                d_filt += cfg.error_filter * (d - d_filt)  # error filter
                e = d_filt / k_split  # error frequency f_vco - f_c - f_d (Hz)
                f_hat -= cfg.loop_gain * e  # integrator driving the VCO
            elif state == TRACK:  # narrow discriminator: phase advance over one block, +-fs/(2 block)
                cross += cfg.error_filter * (z * np.conj(z_prev) - cross)
                e = math.atan2(cross.imag, cross.real) / (2.0 * math.pi * Tb)
                f_hat -= cfg.track_gain * e
            if state != SEARCH:
                settled = state == TRACK or t_acq >= n_settle  # the wide loop has pulled in
                t_on = t_on + 1 if (r_slow > cfg.on_ratio and settled) else 0
                t_off = t_off + 1 if r_slow < cfg.off_ratio else 0
                if not good and t_on >= n_on:
                    good, state, cross = True, TRACK, 0j
                elif good and t_off >= n_off:
                    good, state = False, SEARCH
                elif not good:
                    t_acq += 1
                    if t_acq > n_acq:
                        state = SEARCH
                if state == SEARCH:
                    t_on = t_off = 0
                    f_hat += 2.0 * bw  # resume the sweep past what was lost
                    if f_hat > cfg.search_high:
                        f_hat = cfg.search_low
            z_prev = z
            out_e[k] = e if state != SEARCH else 0.0
            out_rf[k], out_rs[k] = r_fast, r_slow
            out_s[k], out_g[k] = state, good
        t = (np.arange(nblk) + 1) * Tb
        return TrackResult(fs, cfg, t, out_f, out_e, out_rf, out_rs, out_s, out_g, out_p)
