"""The ``radar-test`` and ``radar-sim`` subcommands of ``apollo-descent`` (argument parsing and printing).

The main CLI calls :func:`add_parsers` with its argparse subparsers and its parser class, and
:func:`run` for either command. Bad option values raise ``InputError`` with one line naming the
option, the value and what is allowed (the main CLI prints it and exits with status 2). This module
stays light to import; the signal model is imported when a command runs.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..errors import InputError
from ..units import FT

PROG = "apollo-descent"
COMMANDS = ("radar-test", "radar-sim")
RANGE_LIMITS_FT = (10.0, 40000.0)  # altimeter altitude capability [ELEC table]
DEFAULT_RANGE = 1000.0  # m
DEFAULT_VELOCITY = (-20.0, 5.0, 30.0)  # m/s, antenna axes
DRIFT_LIMIT = 10000.0  # Hz/s


def add_parsers(subparsers, parser_class) -> None:
    """Add ``radar-test`` and ``radar-sim`` to the main CLI's subparsers.

    ``parser_class`` is the main CLI's parser class (its one-line usage errors); the subcommand
    parsers that ``subparsers`` makes must be of it.
    """
    test = subparsers.add_parser(
        "radar-test",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        help="run the altimeter modulator through the digital test set (Electronics, May 1967)",
        description=(
            "Simulate the Ryan digital test set on the landing-radar altimeter's frequency modulator\n"
            "(130 Hz sawtooth around 99.79 MHz), count by count: the downsweep average slope from the\n"
            "up/down count N1 - N10 of the first and last 700 us sub-intervals, the linearity of each\n"
            "10 % portion, the downsweep/upsweep ratio and sweep cycle from clock counts, and the\n"
            "centre frequency (mode 3) counted over 7000 us, with its drift. Modes 1 (high deviation,\n"
            "+-208 kHz) and 2 (low deviation, +-41.6 kHz) are both tested. Prints each specification\n"
            "line with the measured value, the limit, the measurement accuracy and PASS/FAIL."
        ),
        epilog=(
            "examples:\n"
            f"  {PROG} radar-test                          a nominal modulator, 1000-sweep averages\n"
            f"  {PROG} radar-test --nonlinearity 6         an inverted-S sweep beyond the +-5 % limit\n"
            f"  {PROG} radar-test --slope-error 0.8        a slope 0.8 % high (tolerance +-0.5 %)\n"
            f"  {PROG} radar-test --drift 200 --sweeps 1   a drifting centre, one-sweep readings only\n"
            "\n"
            "Exit status: 0 when every line passes, 1 when one fails, 2 for a bad option value.\n"
            "Limits marked (model) are not in the article; see the radar_signal.testset docstring."
        ),
    )
    if not isinstance(test, parser_class):
        raise TypeError(f"subparsers make {type(test).__name__} parsers, not {parser_class.__name__}")
    test.add_argument("--nonlinearity", type=float, default=0.0, metavar="PCT",
                      help=("inject an inverted-S nonlinearity into the downsweep: the peak deviation of the "
                            "local sweep slope from the average slope, in percent, 0 to 50 (default 0)"))
    test.add_argument("--slope-error", type=float, default=0.0, metavar="PCT",
                      help="inject a downsweep slope (deviation) error, in percent, -50 to 50 (default 0)")
    test.add_argument("--drift", type=float, default=0.0, metavar="HZ_PER_S",
                      help=f"inject a centre-frequency drift in Hz/s, -{DRIFT_LIMIT:.0f} to {DRIFT_LIMIT:.0f} "
                           "(default 0)")
    test.add_argument("--sweeps", type=int, default=1000, metavar="1|1000",
                      help=("sweeps averaged per reading (switch S1): 1 gives the most significant digits only, "
                            "1000 adds the least significant ones (default 1000)"))
    test.add_argument("--seed", type=int, default=0, metavar="N",
                      help="seed of the count phases and the modulator's sweep-to-sweep jitter (default 0)")
    test.set_defaults(radar_command="radar-test")

    sim = subparsers.add_parser(
        "radar-sim",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        help="show the landing radar at signal level: trackers locking, converters, altimeter range",
        description=(
            "Simulate one landing-radar measurement at signal level (Electronics, May 1967): each\n"
            "velocity beam's quadrature Doppler return, spread by its beam width, is searched,\n"
            "acquired and tracked by its frequency tracker (single-sideband modulator, VCO, error\n"
            "integration, sideband comparison, data-good discrete); the data converters count the\n"
            "VCOs for 80 ms and form Vxa (Eq 1), Vya, Vza and the display components V'xa, V'ya,\n"
            "V'za; the FM-CW altimeter's beat is counted over the downsweeps and Eq 2,\n"
            "R = c/(2S) [f_a - K (D1 + D2)], gives the range. Prints each step against the truth."
        ),
        epilog=(
            "examples:\n"
            f"  {PROG} radar-sim                                   1000 m, (-20, 5, 30) m/s\n"
            f"  {PROG} radar-sim --range 9000 --velocity -150 10 300   mode 2 (above 2500 ft)\n"
            f"  {PROG} radar-sim --plot radar_plots               also write spectrum.png, sawtooth.png,\n"
            "                                                      tracker_error.png\n"
            "\n"
            "Antenna axes: Xa along the centre line of the velocity beams, away from the surface (Vxa\n"
            "negative when descending), Ya lateral, Za forward. A beam whose Doppler is too close to\n"
            "zero for its tracker to tell the sidebands apart gets no data good; the command says so."
        ),
    )
    lo, hi = RANGE_LIMITS_FT
    sim.add_argument("--range", type=float, default=DEFAULT_RANGE, metavar="M",
                     help=(f"slant range along the altimeter beam in metres, {lo * FT:.2f} to {hi * FT:.0f} "
                           f"({lo:.0f} to {hi:.0f} ft, the altimeter's capability; default {DEFAULT_RANGE:.0f})"))
    sim.add_argument("--velocity", type=float, nargs=3, default=list(DEFAULT_VELOCITY), metavar=("VX", "VY", "VZ"),
                     help=("surface-relative velocity in antenna axes, m/s, within the radar's capability "
                           "(Vxa -2000..+500, Vya -500..+500, Vza -500..+3000 ft/s; default -20 5 30)"))
    sim.add_argument("--plot", metavar="DIR",
                     help=("write spectrum.png, sawtooth.png and tracker_error.png into DIR (created if "
                           "needed; must be empty unless --force)"))
    sim.add_argument("--force", action="store_true", help="let --plot write into a directory that holds files")
    sim.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the signals' noise (default 0)")
    sim.set_defaults(radar_command="radar-sim")


def run(args, out, err) -> int:
    """Run ``radar-test`` or ``radar-sim`` with parsed ``args``; returns the exit status."""
    command = getattr(args, "radar_command", None) or getattr(args, "command", None)
    if command == "radar-test":
        return _radar_test(args, out, err)
    if command == "radar-sim":
        return _radar_sim(args, out, err)
    raise InputError(f"command {command!r}: this module runs {', '.join(COMMANDS)}")


# -- radar-test --------------------------------------------------------------------------------------


def _check_number(option, value, lo, hi, unit, what):
    if not (math.isfinite(value) and lo <= value <= hi):
        raise InputError(f"{option}: {value:g}{unit} is outside {lo:g} to {hi:g}{unit} ({what})")


def _check_seed(seed):
    if seed < 0:
        raise InputError(f"--seed: {seed} is negative; give a whole number 0 or more")


def _radar_test(args, out, err) -> int:
    _check_number("--nonlinearity", args.nonlinearity, 0.0, 50.0, " %",
                  "peak deviation of the local sweep slope from the average slope")
    _check_number("--slope-error", args.slope_error, -50.0, 50.0, " %", "downsweep slope error")
    _check_number("--drift", args.drift, -DRIFT_LIMIT, DRIFT_LIMIT, " Hz/s", "centre-frequency drift")
    if args.sweeps not in (1, 1000):
        raise InputError(f"--sweeps: {args.sweeps} is not a setting of switch S1; allowed 1 or 1000")
    _check_seed(args.seed)

    from . import testset

    mod = testset.with_faults(args.nonlinearity / 100.0, args.slope_error / 100.0, args.drift)
    report = testset.run_test_set(mod, args.sweeps, args.seed)
    faults = [f"nonlinearity {args.nonlinearity:g} %" if args.nonlinearity else "",
              f"slope error {args.slope_error:+g} %" if args.slope_error else "",
              f"drift {args.drift:+g} Hz/s" if args.drift else ""]
    faults = ", ".join(f for f in faults if f) or "nominal"
    w = out.write
    w(f"{PROG} radar-test: altimeter modulator on the digital test set (Electronics, 15 May 1967)\n")
    w(f"modulator: {faults}; readings averaged over {args.sweeps} sweep{'s' if args.sweeps > 1 else ''} "
      f"(switch S1), seed {args.seed}\n\n")
    w(f"  {'specification line':<38} {'measured':<30} {'limit':<24} {'accuracy':<34} result\n")
    for ln in report.lines:
        verdict = "INFO" if ln.passed is None else ("PASS" if ln.passed else "FAIL")
        w(f"  {ln.name:<38} {_measured(ln):<30} {ln.limit:<24} {ln.accuracy:<34} {verdict}\n")
    failed = [ln.name for ln in report.lines if ln.passed is False]
    w("\n")
    if args.nonlinearity:
        p = testset.nonlinearity_slope_error(args.nonlinearity / 100.0 * testset.end_linearity_per_nonlinearity())
        w(f"note: a nonlinearity biases the N1 - N10 slope by about L/(T/dt - 1) = {p:.2%} (the article's p, "
          f"L the end intervals' linearity), so the slope lines see it too\n")
    if args.sweeps == 1:
        w("note: one-sweep readings carry only the most significant digits; the low-deviation slope is then "
          "good to about 3 % (use --sweeps 1000)\n")
    if failed:
        w(f"result: FAIL ({len(failed)} of {len(report.lines)} lines): {'; '.join(failed)}\n")
    else:
        w(f"result: PASS (every line of {len(report.lines)} within its limit or information only)\n")
    out.flush()
    return 0 if not failed else 1


def _measured(ln) -> str:
    if ln.unit == "Hz/s" and ln.nominal is not None:
        return f"{ln.measured / 1e6:.5f} MHz/s ({ln.measured / ln.nominal - 1.0:+.3%})"
    if ln.unit == "fraction":
        return f"{ln.measured:+.2%}"
    if ln.unit == "s":
        return f"{ln.measured * 1e6:.1f} us ({1.0 / ln.measured:.2f} Hz)"
    if ln.unit == "Hz":
        return f"{ln.measured / 1e6:.6f} MHz ({ln.measured / ln.nominal - 1.0:+.4%})"
    if ln.unit == "Hz/s":
        return f"{ln.measured:+.1f} Hz/s"
    return f"{ln.measured:.4f} (nominal {ln.nominal:.4f})"


# -- radar-sim ---------------------------------------------------------------------------------------


def _plot_dir(path: str, force: bool) -> Path:
    d = Path(path)
    if d.exists():
        if not d.is_dir():
            raise InputError(f"--plot: {path!r} exists and is not a directory; give a new or empty directory")
        if not force and any(d.iterdir()):
            raise InputError(f"--plot: directory {path!r} is not empty; give a new or empty directory, or add "
                             f"--force to write into it (files of the same names are replaced)")
    return d


def _radar_sim(args, out, err) -> int:
    lo, hi = (v * FT for v in RANGE_LIMITS_FT)
    if not (math.isfinite(args.range) and lo <= args.range <= hi):
        raise InputError(f"--range: {args.range:g} m is outside the altimeter's {lo:.2f} to {hi:.0f} m "
                         f"(10 to 40 000 ft)")
    V = [float(v) for v in args.velocity]
    if not all(math.isfinite(v) for v in V):
        raise InputError(f"--velocity: {' '.join(f'{v:g}' for v in V)} is not three finite numbers (m/s)")
    _check_seed(args.seed)
    outdir = _plot_dir(args.plot, args.force) if args.plot else None

    from . import doppler
    from . import scene as scn

    if not doppler.in_capability(V):
        raise InputError(f"--velocity: ({', '.join(f'{v:g}' for v in V)}) m/s is outside the radar's capability: "
                         f"Vxa {-2000 * FT:.1f}..{500 * FT:.1f}, Vya +-{500 * FT:.1f}, "
                         f"Vza {-500 * FT:.1f}..{3000 * FT:.1f} m/s")
    s = scn.run_scene(args.range, V, args.seed)
    w = out.write
    w(f"{PROG} radar-sim: the landing radar at signal level (Electronics, 15 May 1967)\n")
    w(f"slant range {s.slant_range:.1f} m ({s.slant_range / FT:.0f} ft) along the altimeter beam; velocity "
      f"({', '.join(f'{v:+.2f}' for v in s.V_A)}) m/s in antenna axes; seed {args.seed}\n\n")
    trk = s.beams[0].track.config
    w(f"velocity sensor: 10.51 GHz c-w, three beams; trackers with a {trk.f_carrier / 1e3:.1f} kHz carrier, "
      f"converters counting the VCOs for {scn.GATE * 1e3:.0f} ms (12.5 Hz per count)\n")
    w(f"  {'beam':<5} {'true Doppler':>13} {'spread':>8} {'fs':>10} {'data good':>11} {'converter reading':>19} "
      f"{'error':>9}\n")
    for b in s.beams:
        lock = f"{b.track.lock_time * 1e3:.0f} ms" if b.track.lock_time is not None else "never"
        if b.doppler_read is not None:
            reading = f"{b.doppler_read:+.1f} Hz"
            e = f"{(b.doppler_read - b.doppler_true) / abs(b.doppler_true):+.2%}"
        else:
            reading, e = "no data good", ""
        w(f"  {b.beam:<5} {b.doppler_true:>+10.1f} Hz {b.spread:>5.0f} Hz {b.fs / 1e3:>6.1f} kHz {lock:>11} "
          f"{reading:>19} {e:>9}\n")
    truth_disp = doppler.display_velocity(s.V_A)
    if s.V_read is not None:
        names = ("Vxa (Eq 1)", "Vya", "Vza")
        w("  converters: " + ", ".join(f"{n} {v:+.2f} m/s (true {t:+.2f})" for n, v, t in zip(names, s.V_read, s.V_A,
                                                                                               strict=True)) + "\n")
        w(f"  display axes (zeta = {math.degrees(doppler.ZETA):.2f} deg about Ya): "
          + ", ".join(f"{n} {v:+.2f} (true {t:+.2f})" for n, v, t in zip(("V'xa", "V'ya", "V'za"), s.V_display,
                                                                         truth_disp, strict=True)) + " m/s\n")
    else:
        lost = [str(b.beam) for b in s.beams if b.doppler_read is None]
        w(f"  velocity data not good: beam {', '.join(lost)} has no data good (Doppler too near zero for the "
          f"sideband comparison, or not found in the search)\n")
    mod = s.modulator
    alt = s.altimeter
    from .modulator import MODE_NAMES, MULTIPLIER

    w(f"\naltimeter: 9.58 GHz FM-CW, mode {mod.mode} ({MODE_NAMES[mod.mode]}, "
      f"{'below' if mod.mode == 1 else 'above'} 2500 ft): {mod.f_high / 1e6:.3f} -> {mod.f_low / 1e6:.3f} MHz in "
      f"{mod.downsweep_time * 1e3:.2f} ms, x{MULTIPLIER} = +-{mod.half_deviation * MULTIPLIER / 1e6:.2f} MHz, "
      f"S = {mod.x_band_slope / 1e9:.4f} GHz/s\n")
    w(f"  beat f_a {alt['f_a']:.1f} Hz counted over {alt['n_sweeps']} downsweeps ({alt['gate_s'] * 1e3:.2f} ms "
      f"each); beam Doppler {s.altimeter_doppler:+.1f} Hz (true)\n")
    if s.correction is not None:
        from .altimeter import K_DOPPLER

        rr = s.range_read
        w(f"  K (D1 + D2) = {K_DOPPLER:.4f} x ({s.beams[0].doppler_read:+.1f} {s.beams[1].doppler_read:+.1f}) Hz "
          f"= {s.correction:+.1f} Hz\n")
        w(f"  range (Eq 2) {rr:.2f} m (true {s.slant_range:.2f} m, {rr / s.slant_range - 1.0:+.3%}), LGC count "
          f"{scn.lgc_range_count(s)} ({'low' if mod.mode == 1 else 'high'} scale); without the Doppler correction "
          f"{alt['range_uncorrected']:.2f} m; counting resolution {alt['quantisation_m']:.2f} m per cycle per "
          f"downsweep\n")
    else:
        w(f"  range not good (no K (D1 + D2) without beams 1 and 2); uncorrected c f_a/(2S) = "
          f"{alt['range_uncorrected']:.2f} m\n")
    if outdir is not None:
        from .plots import write_plots

        paths = write_plots(s, outdir)
        w(f"\nwrote {len(paths)} plots to {outdir}: {', '.join(p.name for p in paths)}\n")
    out.flush()
    return 0
