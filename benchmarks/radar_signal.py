"""Time of one digital-test-set run and of one frequency-tracker lock (radar_signal/).

Usage: python benchmarks/radar_signal.py [REPEATS]

test-set run   radar_signal.testset.run_test_set on a nominal modulator with 1000-sweep readings:
               modes 1 and 2 (sweep rate, linearity 1..9, RATE, 9..1), sweep times, centre frequency
               and drift; about 40 000 counted sweeps.
tracker lock   FrequencyTracker.run on 0.25 s of a 23.456 kHz quadrature return at -5 dB SNR sampled at
               400 kHz (100 000 samples, 781 loop updates): search from -80 kHz, acquisition, data good.
averaging      testset.averaging_accuracy (4 sets of 4500 low-deviation sweeps, 48 trials).
signal noise   stats.measurement_noise_from_signal_model(seed=0).

Each is run once to warm up (numba compiles world/radar.py's small kernels on first use), then
REPEATS times (default 5); the best and the median are printed.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

from apollo_descent.radar_signal import doppler, stats, testset
from apollo_descent.radar_signal.tracker import FrequencyTracker


def _time(fn, repeats):
    fn()
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return min(runs), statistics.median(runs)


def main(argv):
    repeats = int(argv[1]) if len(argv) > 1 else 5
    fs, fd = 400e3, 23456.0
    rng = np.random.default_rng(0)
    n = int(0.25 * fs)
    x = doppler.tone(fd, fs, n, -5.0, rng) + doppler.noise(n, rng)
    tracker = FrequencyTracker()
    res = tracker.run(x, fs)
    print(f"tracker: data good at {res.lock_time * 1e3:.1f} ms, output {res.frequency(res.lock_time + 0.02):.2f} Hz "
          f"for {fd:.0f} Hz")
    cases = [
        ("test-set run (1000 sweeps)", lambda: testset.run_test_set(None, 1000, 0)),
        ("tracker lock (0.25 s at 400 kHz)", lambda: tracker.run(x, fs)),
        ("averaging analysis (4 x 4500 x 48)", lambda: testset.averaging_accuracy()),
        ("noise from signal model", lambda: stats.measurement_noise_from_signal_model(0)),
    ]
    for name, fn in cases:
        best, med = _time(fn, repeats)
        print(f"{name:<38} best {best * 1e3:8.1f} ms   median {med * 1e3:8.1f} ms")


if __name__ == "__main__":
    main(sys.argv)
