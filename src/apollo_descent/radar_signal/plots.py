"""PNG figures of ``apollo-descent radar-sim`` (matplotlib Agg canvas, imported inside the functions).

* ``spectrum.png``: each velocity beam's quadrature spectrum with the tracker's frequency and the
  mirror position its noise-sampling filter watches; the altimeter beat spectrum with f_a.
* ``sawtooth.png``: the modulator's sawtooth (modulator and X-band frequency) and the blanking signal.
* ``tracker_error.png``: each tracker's VCO offset minus the true Doppler, from search to track, with
  the data-good discrete.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .modulator import MODE_NAMES, MULTIPLIER
from .tracker import ACQUIRE, TRACK

PLOT_FILES = ("spectrum.png", "sawtooth.png", "tracker_error.png")


def _figure(w, h):
    """A figure in the package's one style (report/style.py: fonts, grid, colours, Agg canvas)."""
    from ..report.style import figure

    return figure(w, h, layout=None)  # each figure calls tight_layout itself


def _psd(x, fs, nseg=4096):
    nseg = min(nseg, x.size)
    k = x.size // nseg
    seg = x[: k * nseg].reshape(k, nseg) * np.hanning(nseg)[None, :]
    p = np.mean(np.abs(np.fft.fft(seg, axis=1)) ** 2, axis=0)
    f = np.fft.fftfreq(nseg, 1.0 / fs)
    order = np.argsort(f)
    return f[order], 10.0 * np.log10(p[order] / p.max() + 1e-12)


def spectrum_figure(scene):
    fig = _figure(11, 7.5)
    for i, b in enumerate(scene.beams):
        ax = fig.add_subplot(2, 2, i + 1)
        f, p = _psd(b.samples, b.fs)
        ax.plot(f / 1e3, p, lw=0.7, color="#1f77b4")
        if b.doppler_read is not None:
            ax.axvline(b.doppler_read / 1e3, color="#d62728", lw=1.2, label=f"tracker {b.doppler_read:.1f} Hz")
            ax.axvline(-b.doppler_read / 1e3, color="#d62728", lw=1.0, ls="--", label="noise-sampling filter")
        ax.axvline(b.doppler_true / 1e3, color="k", lw=0.6, ls=":", label=f"true {b.doppler_true:.1f} Hz")
        span = max(5.0 * b.spread, 6.0 * b.fs / b.track.config.block, 0.3 * abs(b.doppler_true))
        lo = min(-abs(b.doppler_true), b.doppler_true) - span
        ax.set_xlim(lo / 1e3, (abs(b.doppler_true) + span) / 1e3)
        ax.set_ylim(-60, 3)
        ax.set_title(f"velocity beam {b.beam}: quadrature return, spread {b.spread:.0f} Hz rms", fontsize=9)
        ax.set_xlabel("frequency (kHz)")
        ax.set_ylabel("power (dB)")
        ax.legend(fontsize=7, loc="upper left")
    ax = fig.add_subplot(2, 2, 4)
    t, x = scene.beat
    fs = 1.0 / (t[1] - t[0])
    mod = scene.modulator
    s = (t % mod.sweep_cycle)
    gate = (s >= 100e-6) & (s < mod.downsweep_time)
    n = int(np.sum(gate[: int(mod.sweep_cycle * fs)]))
    seg = x[gate][: n] * np.hanning(n)
    p = np.abs(np.fft.rfft(seg, 8 * n)) ** 2
    f = np.fft.rfftfreq(8 * n, 1.0 / fs)
    ax.plot(f / 1e3, 10 * np.log10(p / p.max() + 1e-12), lw=0.7, color="#1f77b4")
    ax.axvline(scene.altimeter["f_a"] / 1e3, color="#d62728", lw=1.2, label=f"f_a {scene.altimeter['f_a']:.0f} Hz")
    f_range = mod.x_band_slope * 2 * scene.slant_range / 299_792_458.0
    ax.axvline(f_range / 1e3, color="k", lw=0.6, ls=":", label=f"range term S 2R/c {f_range:.0f} Hz")
    fa = scene.altimeter["f_a"]
    ax.set_xlim(max(0.0, (fa - 0.5 * fa - 2e3) / 1e3), (fa + 0.5 * fa + 2e3) / 1e3)
    ax.set_ylim(-60, 3)
    ax.set_title(f"altimeter beat, one downsweep (mode {mod.mode}, {MODE_NAMES[mod.mode]})", fontsize=9)
    ax.set_xlabel("frequency (kHz)")
    ax.set_ylabel("power (dB)")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


def sawtooth_figure(scene):
    mod = scene.modulator
    fig = _figure(10, 6)
    t = np.linspace(0.0, 3 * mod.sweep_cycle, 6000)
    ax = fig.add_subplot(2, 1, 1)
    f = mod.frequency(t)
    ax.plot(t * 1e3, f / 1e6, color="#1f77b4", lw=1.0)
    ax.axhline(mod.f_center / 1e6, color="k", lw=0.5, ls=":")
    ax.set_ylabel("modulator (MHz)")
    ax.set_title(f"altimeter modulator, mode {mod.mode} ({MODE_NAMES[mod.mode]}): "
                 f"{mod.f_high / 1e6:.3f} -> {mod.f_low / 1e6:.3f} MHz in {mod.downsweep_time * 1e3:.2f} ms, "
                 f"m = {mod.slope / 1e6:.3f} MHz/s, S = {mod.x_band_slope / 1e9:.3f} GHz/s at X band", fontsize=9)
    ax2 = ax.twinx()
    lo, hi = ax.get_ylim()
    ax2.set_ylim(lo * MULTIPLIER / 1e3, hi * MULTIPLIER / 1e3)
    ax2.set_ylabel("X band (GHz), x96")
    ax = fig.add_subplot(2, 1, 2, sharex=ax)
    ax.step(t * 1e3, mod.blanking(t).astype(float), where="post", color="#ff7f0e")
    ax.set_ylim(-0.2, 1.2)
    ax.set_yticks([0, 1])
    ax.set_ylabel("blanking")
    ax.set_xlabel("time from a downsweep start (ms)")
    fig.tight_layout()
    return fig


def tracker_figure(scene):
    fig = _figure(10, 8)
    for i, b in enumerate(scene.beams):
        ax = fig.add_subplot(3, 1, i + 1)
        tr = b.track
        err = tr.f_vco - b.doppler_true
        ax.plot(tr.t * 1e3, err, lw=0.8, color="#1f77b4", label="VCO offset - true Doppler")
        ax.set_yscale("symlog", linthresh=max(10.0, 2 * b.spread))
        acq = tr.state == ACQUIRE
        good = tr.state == TRACK
        lo, hi = ax.get_ylim()
        ax.fill_between(tr.t * 1e3, lo, hi, where=acq, color="#ffbf00", alpha=0.25, step="pre", label="acquiring")
        ax.fill_between(tr.t * 1e3, lo, hi, where=good, color="#2ca02c", alpha=0.2, step="pre", label="data good")
        ax.set_ylim(lo, hi)
        ax.set_ylabel("Hz")
        lock = f"data good at {tr.lock_time * 1e3:.0f} ms" if tr.lock_time is not None else "no data good"
        ax.set_title(f"beam {b.beam} tracker: true Doppler {b.doppler_true:.1f} Hz, fs {b.fs / 1e3:.1f} kHz, {lock}",
                     fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
    ax.set_xlabel("time (ms)")
    fig.tight_layout()
    return fig


def write_plots(scene, outdir) -> list[Path]:
    """Write the three figures into ``outdir`` (created if needed); returns the paths."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, make in zip(PLOT_FILES, (spectrum_figure, sawtooth_figure, tracker_figure), strict=True):
        fig = make(scene)
        path = outdir / name
        from ..report.style import save_png

        save_png(fig, path)
        paths.append(path)
    return paths
