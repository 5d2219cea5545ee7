"""The LM landing radar at signal level (Electronics, 15 May 1967; docs/equations.md#landing-radar).

Modules (imported on use; this package imports nothing at load):

* ``modulator``: the altimeter's 130 Hz sawtooth modulator around 99.79 MHz, modes 1-3, blanking, x96.
* ``altimeter``: FM-CW beat signal, range counting and FFT, Eq (2) with K(D1 + D2), slope sensitivity.
* ``doppler``: the three velocity beams, per-beam Doppler, data converters (Eq 1), display axes,
  quadrature return signals (surface, vibrating object, noise).
* ``tracker``: the frequency tracker (SSB modulator, IF filter, error integration, VCO, search,
  sideband comparison, data-good discrete) and its 80 ms converter count.
* ``testset``: the digital test set for the modulator and its error analysis.
* ``scene``: one radar measurement end to end; ``plots``: its figures.
* ``stats``: measurement noise derived from the signal model (radar.noise_from_signal_model).
* ``commands``: the ``radar-test`` and ``radar-sim`` subcommands.
"""
