"""``apollo-descent target``: the ground targeting program (R-695 Figs 21, 22) and the
terminal-pitch sweep."""

from __future__ import annotations

import argparse
import math

from .. import __version__
from ..errors import InputError
from ..units import FT
from .common import PROG, api, check_outfile, fmt, override

NAMES = ("target",)


def add_parser(commands, parser_class=None):
    target = commands.add_parser(
        "target",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        help="run the ground targeting program (R-695 Figs 21, 22): P63/P64 targets and ignition inputs",
        description=(
            "Compute P64 approach targets in closed form from a constraint set (R-695 Fig 21,\n"
            "sweeping TAPM and TAPI for site visibility and thrust), then P63 braking targets by\n"
            "iterating with the descent simulation in the loop (Fig 22), the ignition inputs\n"
            "RBRIG, VBRIG and the correction coefficients K_X, K_Y, K_V (by finite differences\n"
            "over simulated descents). Prints each iteration and the converged targets."
        ),
        epilog=(
            "examples:\n"
            f"  {PROG} target                                 R-695's typical constraint set\n"
            f"  {PROG} target apollo11                        an Apollo 11-like set (55 deg terminal pitch)\n"
            f"  {PROG} target my_constraints.toml --out targets.toml\n"
            f"  {PROG} fly r695 --targets targets.toml       fly what it computed\n"
            f"  {PROG} target --sweep-pitch 50:70:2 --plot pitch.png   propellant vs terminal pitch\n"
            "\n"
            "A constraint file has a top-level 'scenario' (the descent flown in the loop) and the\n"
            "tables [approach] (RAPFG_X, VAPFG_X, TAU, RAPMG_X, VAPMG_X, path_angle, approach_length,\n"
            "TAPF, mass_P64, ...), [braking] (TBRF, terminal_pitch, terminal_thrust_pct,\n"
            "initial_mass_estimate, KJ, throttle_duration) and optionally [sweep] (TAPM, TAPI fixed)."
        ),
    )
    target.add_argument("constraints", nargs="?", default="r695", metavar="CONSTRAINTS",
                        help="built-in constraint set (r695, apollo11) or a TOML file (default: r695)")
    target.add_argument("--scenario", metavar="SCENARIO|FILE",
                        help="the descent simulated in the loop (default: the constraint set's 'scenario')")
    target.add_argument("--set", action="append", type=override, default=[], metavar="KEY=VALUE",
                        help="override a field of that scenario (as for fly)")
    target.add_argument("--out", metavar="FILE", help="write the targets as a TOML file that 'fly --targets' reads")
    target.add_argument("--force", action="store_true", help="let --out/--plot replace an existing file")
    target.add_argument("--sweep-pitch", metavar="FROM:TO:STEP",
                        help="target and fly each terminal pitch (deg) in the range and report the propellant")
    target.add_argument("--plot", metavar="FILE", help="with --sweep-pitch: write the propellant-vs-pitch plot (PNG)")
    target.add_argument("--no-coefficients", action="store_true",
                        help="keep the scenario's K_X, K_Y, K_V instead of fitting them (faster)")
    return target


def _pitch_range(text: str) -> list[float]:
    try:
        a, b, st = (float(x) for x in text.split(":"))
    except ValueError:
        raise InputError(f"--sweep-pitch: {text!r} is not FROM:TO:STEP in degrees, e.g. 50:70:2") from None
    if not (st > 0 and 20 <= a <= b <= 85):
        raise InputError(f"--sweep-pitch: {text!r}: need 20 <= FROM <= TO <= 85 deg and STEP > 0")
    n = int(math.floor((b - a) / st + 1e-9)) + 1
    if n > 60:
        raise InputError(f"--sweep-pitch: {text!r} gives {n} cases; at most 60")
    return [a + i * st for i in range(n)]


def run(args, out, err) -> int:
    outfile = check_outfile(args.out, args.force, "--out")
    if args.plot and not args.sweep_pitch:
        raise InputError("--plot: only with --sweep-pitch")
    if args.sweep_pitch and args.out:
        raise InputError("--out: not with --sweep-pitch (the sweep writes no targets; --plot writes its plot)")
    plotfile = check_outfile(args.plot, args.force, "--plot")
    pitches = _pitch_range(args.sweep_pitch) if args.sweep_pitch else None
    a = api()
    c = a.load_constraints(args.constraints)  # validates before any compile
    a.load_scenario(args.scenario or c["scenario"], args.set or None)  # and the descent flown in the loop
    if pitches is not None:
        return _sweep(a, args, c, pitches, plotfile, out)
    fit = not args.no_coefficients
    print(f"{PROG} {__version__}: targeting for constraint set {c['source']}, descent "
          f"{args.scenario or c['scenario']} in the loop", file=out)
    print("  sim  TTHROTA-TTHROT   RBRIG_Z      e1      e2      e3    dR_X    dV_X     MBRF  jerk |JA/J-1|",
          file=out)
    print("             s            km     1e-3    1e-3    1e-3       m     m/s       kg", file=out)
    tth = c["braking"].TTHROT

    def show(it):
        e1, e2, e3 = (1e3 * x for x in it.e)
        print(f"  {it.sim:3d}  {it.TTHROTA - tth:+13.2f}  {it.RBRIG_Z / 1e3:8.2f}  {e1:6.2f}  {e2:6.2f}  {e3:6.2f}"
              f"  {it.dR_X:+6.1f}  {it.dV_X:+6.2f}  {it.MBRF:7.1f}  {it.jerk_ratio:.1e}", file=out, flush=True)

    res = a.target(c["source"] if isinstance(args.constraints, str) else args.constraints,
                   scenario=args.scenario, overrides=args.set or None, progress=show, fit_coefficients=fit)
    out.write(render_targets(res))
    if outfile is not None:
        header = (f"Targets computed by '{PROG} target {args.constraints}' ({PROG} {__version__}).\n"
                  f"Fly them with: {PROG} fly {args.scenario or c['scenario']} --targets {outfile}")
        a.write_targets(res, outfile, header)
        print(f"targets written to {outfile}", file=out)
    out.flush()
    return 0 if res.converged else 1


def _sweep(a, args, c, pitches, plotfile, out) -> int:
    print(f"{PROG}: terminal-pitch study, constraint set {c['source']}", file=out)
    print("  pitch  sims  converged  propellant to TBRF  to touchdown  RBRTG_X  JBRTG_Z     outcome", file=out)
    print("    deg                                  kg            kg        m    m/s^3", file=out)

    def show(row):
        res, f = row["result"], row["result"].flight
        print(f"  {row['pitch_deg']:5.1f}  {len(res.iterations):4d}  {str(res.converged):>9}  "
              f"{fmt(row['to_tbrf_kg'], 1):>18}  {fmt(f.propellant_used_kg, 1):>12}  {fmt(res.XBRTG[0, 0], 0):>7}  "
              f"{fmt(res.XBRTG[3, 2], 5)}  {f.outcome:>10}", file=out, flush=True)

    sw = a.pitch_sweep(args.constraints, pitches, scenario=args.scenario, overrides=args.set or None, progress=show)
    best = sw["best"]
    if best is not None:
        print(f"minimum propellant to the braking terminus at {best['pitch_deg']:.1f} deg "
              f"({best['to_tbrf_kg']:.1f} kg); R-695 chose about 60 deg", file=out)
        if sw["at_edge"]:
            print(f"warning: the minimum is at the edge of the range ({pitches[0]:g}-{pitches[-1]:g} deg); "
                  "the true minimum may lie outside it: widen --sweep-pitch", file=out)
    else:
        print("no pitch of the range converged: no minimum to report", file=out)
    if plotfile is not None:
        a.pitch_sweep_plot(sw, plotfile)
        print(f"plot written to {plotfile}", file=out)
    return 0


def render_targets(res) -> str:
    import numpy as np

    A = res.approach
    lines = [f"converged: {res.converged} after {len(res.iterations)} simulations "
             f"(TAPM = {res.TAPM:g} s, TAPI = {res.TAPI:g} s, MBRF = {res.MBRF:.1f} kg)", ""]

    def vec(name, v, unit, ftunit):
        v = np.asarray(v, float)
        return (f"  {name:9s} ({v[0]:12.5f}, {v[1]:9.5f}, {v[2]:12.5f}) {unit:6s}  "
                f"[({v[0] / FT:12.4f}, {v[1] / FT:8.4f}, {v[2] / FT:12.4f}) {ftunit}]")

    X = res.XBRTG
    lines += ["braking phase (P63) targets, guidance frame (X up, Z downrange):",
              vec("RBRTG", X[0], "m", "ft"), vec("VBRTG", X[1], "m/s", "ft/s"), vec("ABRTG", X[2], "m/s^2", "ft/s^2"),
              f"  JBRTG_Z   {X[3, 2]:.7f} m/s^3  [{X[3, 2] / FT:.7f} ft/s^3]",
              "approach phase (P64) targets:",
              vec("RAPTG", A.XAPTG[0], "m", "ft"), vec("VAPTG", A.XAPTG[1], "m/s", "ft/s"),
              vec("AAPTG", A.XAPTG[2], "m/s^2", "ft/s^2"),
              f"  JAPTG_Z   {A.XAPTG[3, 2]:.7f} m/s^3  [{A.XAPTG[3, 2] / FT:.7f} ft/s^3]",
              vec("RAPIG", A.XAPIG[0], "m", "ft") + "  (P64 initial position)",
              vec("VAPIG", A.XAPIG[1], "m/s", "ft/s") + "  (P64 initial velocity)"]
    ig = res.ignition
    lines += ["ignition inputs (Fig 11):",
              f"  RBRIG_X {ig['RBRIG_X']:.1f} m [{ig['RBRIG_X'] / FT:.1f} ft]   RBRIG_Z {ig['RBRIG_Z']:.1f} m "
              f"[{ig['RBRIG_Z'] / FT:.1f} ft]   VBRIG {ig['VBRIG']:.3f} m/s [{ig['VBRIG'] / FT:.2f} ft/s]",
              f"  K_X {ig['K_X']:.6f}   K_Y {ig['K_Y']:.6e} 1/m   K_V {ig['K_V']:.2f} s"]
    if res.coefficients:
        c = res.coefficients
        lines.append(f"  (fitted over {c['runs']} dispersed descents; fit residual {c['fit_residual_m']:.1f} m of "
                     f"ignition range; dTTHROTA/dRBRIG_Z = 1 s per {1 / c['dT_dRBRIG_Z_s_per_m']:.0f} m)")
    co = res.constants_override
    lines.append(f"LGC phase constants: TENDBRAK {co['TENDBRAK']:g} s, DELTTFAP {co['DELTTFAP']:g} s, "
                 f"TENDAPPR {co['TENDAPPR']:g} s")
    f = res.flight
    if f is not None:
        rec, p64 = f.event("throttle_recovery"), f.event("p64")
        td = f.touchdown
        if rec is not None and p64 is not None:
            lines += ["", f"flight with these targets: {f.outcome}; throttle recovery at TIG + {rec['t']:.0f} s, "
                          f"P64 at TIG + {p64['t']:.0f} s ({p64['t'] - rec['t']:.0f} s of throttling), "
                          f"{p64['altitude_m']:.0f} m altitude, {p64['range_to_site_m']:.0f} m range, "
                          f"{p64['thrust_pct']:.1f} % thrust"]
        else:
            lines += ["", f"flight with these targets: {f.outcome} (no throttle recovery or P64 event)"]
        lines += [f"  touchdown {fmt(td['vertical_velocity_mps'], 2)} m/s vertical, "
                  f"{fmt(td['horizontal_velocity_mps'], 2)} m/s horizontal, {fmt(td['miss_distance_m'], 1)} m from "
                  f"the site; propellant {fmt(f.propellant_used_kg, 0)} kg"]
    return "\n".join(lines) + "\n"
