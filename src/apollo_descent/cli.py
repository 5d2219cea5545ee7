"""The ``apollo-descent`` command: argument parsing and printing only; the work is done by api.

``apollo-descent fly [SCENARIO|FILE] [--set KEY=VALUE ...] [--targets FILE] [--out DIR] [--json] [--force]``

Bad input (unknown scenario, bad ``--set``, an unreadable file, an ``--out`` directory that
holds files) gives one line ``apollo-descent: error: ...`` on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import re
import sys
from pathlib import Path

from apollo_descent import __version__, cli_dsky, jit
from apollo_descent.errors import InputError
from apollo_descent.radar_signal import commands as radar_commands
from apollo_descent.study import commands as study_commands
from apollo_descent.units import FT, LBM

PROG = "apollo-descent"
DEFAULT_SCENARIO = "apollo11"
DATA_FILES = ("history.parquet", "history.csv", "summary.json")
NA = "n/a"

_CONSTANT_SET_TITLES = {
    "r695": "the values R-695 states",
    "luminary099": "Apollo 11 flight program Luminary 099 and its erasable load",
}
# a dotted scenario key: vehicle.mass, crew.rod_clicks, lgc.LEADTIME, dispersions.imu.bias_x ...
_KEY = re.compile(r"[A-Za-z_][\w\-\[\]]*(\.[\w\-\[\]]+)*")


class _UsageError(Exception):
    """A command-line mistake found by argparse (printed on one line, exit status 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse would print the usage block too; we want one line
        raise _UsageError(f"{message} (see '{PROG} --help' or '{PROG} fly --help')")


# -- parser ---------------------------------------------------------------------------------------


def _builtin_scenarios() -> list[str]:
    from apollo_descent.sim.scenario import builtin_names  # light: TOML reading, no numba

    try:
        return builtin_names()
    except OSError:
        return []


def _override(text: str) -> str:
    """argparse type of ``--set``: check the KEY=VALUE syntax (api validates key and value)."""
    key, sep, value = text.partition("=")
    key, value = key.strip(), value.strip()
    if not sep or not key or not _KEY.fullmatch(key) or not value:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not KEY=VALUE; KEY is a dotted scenario field such as vehicle.mass, "
            f"VALUE a number, a word or a quantity with units such as '15100 kg'"
        )
    return f"{key}={value}"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``apollo-descent`` (exposed for documentation and tests)."""
    parser = _Parser(
        prog=PROG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Fly Apollo lunar-module descents closed-loop, from DPS ignition to touchdown: the\n"
            "LGC's P63 braking, P64 approach and P66 rate-of-descent programs with the ignition\n"
            "algorithm, THROT and ATT as Draper report R-695 (Klumpp, 1971) describes them, fed\n"
            "by simulated IMU and landing-radar data and flying a simulated LM over the Moon."
        ),
        epilog=f"Run '{PROG} fly --help' for the options of a flight.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")

    scenarios = ", ".join(_builtin_scenarios()) or "see the package's scenarios/ folder"
    fly = commands.add_parser(
        "fly",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        help="fly one descent and print its timeline, alarms and touchdown conditions",
        description=(
            "Fly one descent from P63 ignition to touchdown and print the event timeline\n"
            "(ignition, throttle recovery, P64, landing-radar antenna to position 2, P66,\n"
            "contact light, touchdown), the LGC program alarms and the touchdown conditions.\n"
            "Times are seconds from DPS ignition; values are truth, in SI with feet in brackets;\n"
            "thrust is in percent of the 46 706 N (10 500 lbf) rated DPS thrust."
        ),
        epilog=(
            "examples:\n"
            f"  {PROG} fly                           Apollo 11 (flown targets, Luminary 099 constants)\n"
            f"  {PROG} fly r695                      the report's typical descent and constants\n"
            f"  {PROG} fly my_mission.toml           a scenario of your own\n"
            f"  {PROG} fly --set constants=r695      Apollo 11 flown with the R-695 constant set\n"
            f"  {PROG} fly --set 'vehicle.mass=15300 kg' --set 'site.crossrange=5 km'\n"
            f"  {PROG} fly --set constants_override.LEADTIME=0   one onboard constant changed\n"
            f"  {PROG} fly --targets targets.toml    targets from the ground targeting program\n"
            f"  {PROG} fly --json > summary.json     the summary only, as JSON\n"
            f"  {PROG} fly --out runs/a11            also save time histories, summary and plots\n"
            "\n"
            "Bad input gives a one-line error and exit status 2. The first flight compiles the\n"
            "flight software (up to a minute); later runs use the cache. APOLLO_DESCENT_NOJIT=1\n"
            "runs the same code as plain Python, for debugging (much slower)."
        ),
    )
    fly.add_argument(
        "scenario", nargs="?", default=DEFAULT_SCENARIO, metavar="SCENARIO|FILE",
        help=(
            f"built-in scenario ({scenarios}) or the path of a scenario TOML file "
            f"(default: {DEFAULT_SCENARIO})"
        ),
    )
    fly.add_argument(
        "--set", action="append", type=_override, default=[], metavar="KEY=VALUE",
        help=(
            "override one scenario field for this flight: KEY is the dotted TOML key, VALUE a "
            "number, word or quantity with units ('15300 kg', '30000 ft', '2 deg'); repeat for "
            "several. Unknown keys and out-of-range values are refused"
        ),
    )
    fly.add_argument(
        "--targets", metavar="FILE",
        help=(
            "TOML file of guidance targets (braking and approach phase RTG, VTG, ATG, JTG_Z, and "
            "the ignition-algorithm inputs RBRIG, VBRIG, K_X, K_Y, K_V) to fly instead of the "
            "scenario's own, e.g. the output of the ground targeting program"
        ),
    )
    fly.add_argument(
        "--out", metavar="DIR",
        help=(
            "also write history.parquet and history.csv (time histories, SI), summary.json (the "
            "--json object) and PNG plots (profile, thrust, altitude_rate, attitude, propellant) "
            "into DIR; DIR is created if needed and must be empty unless --force is given"
        ),
    )
    fly.add_argument(
        "--json", action="store_true",
        help=(
            "print only the summary, one JSON object on stdout (SI units; null where a value "
            "does not apply); messages go to stderr"
        ),
    )
    fly.add_argument("--live", action="store_true",
                     help="show the descent as the crew saw it (DSKY program, verb/noun, registers, alarms, "
                          "cross-pointers, thrust, propellant, a picture of the approach) at real time or faster")
    fly.add_argument("--speed", type=float, default=1.0, metavar="X", help="with --live: X times real time (default 1)")
    fly.add_argument("--pilot", action="store_true",
                     help="with --live: fly it yourself: arrows redesignate in P64, p takes over in P66, "
                          "up/down step the ROD switch in P66")
    fly.add_argument("--from", dest="t_from", type=float, default=-10.0, metavar="T",
                     help="with --live: start the view T seconds after ignition (default -10)")
    fly.add_argument("--report", action="store_true",
                     help="with --out: also write DIR/report.html, a self-contained page with tables and plots")
    fly.add_argument("--from-campaign", metavar="DIR",
                     help="fly one run of a Monte Carlo campaign again, alone, with its full history (with --run)")
    fly.add_argument("--run", type=int, metavar="ID", help="the run id for --from-campaign")
    fly.add_argument(
        "--force", action="store_true",
        help=(
            "let --out write into a directory that already holds files: files of the same names "
            "are replaced, all others are left alone"
        ),
    )
    mc = commands.add_parser(
        "montecarlo",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        help="run a dispersed Monte Carlo campaign, or summarise one ('montecarlo summary DIR')",
        description=(
            "Fly many dispersed descents: each run draws its inputs from the dispersion spec with its own\n"
            "seed (a child of the master seed), flies the closed loop, and adds one row (inputs, outcome,\n"
            "touchdown, events, alarms) to a Parquet dataset in DIR as each batch finishes. Interrupted\n"
            "campaigns continue with --resume. 'montecarlo summary DIR' prints the statistics and writes\n"
            "plots (landing scatter with ellipses, histograms, influential inputs)."
        ),
        epilog=(
            "examples:\n"
            f"  {PROG} montecarlo apollo11 --runs 1000 --out mc/a11\n"
            f"  {PROG} montecarlo apollo11 --runs 1000 --out mc/a11 --resume      continue after Ctrl-C\n"
            f"  {PROG} montecarlo --set navigation.lr_permitted=false --runs 200 --out mc/v58\n"
            f"  {PROG} montecarlo --scheduler tcp://10.0.0.5:8786 --runs 100000 --out mc/big\n"
            f"  {PROG} montecarlo summary mc/a11\n"
            f"  {PROG} fly --from-campaign mc/a11 --run 123 --out run123     one run again, with plots"
        ),
    )
    mc.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO, metavar="SCENARIO|FILE|summary",
                    help="built-in scenario or TOML file (default apollo11), or the word 'summary'")
    mc.add_argument("dir", nargs="?", metavar="DIR", help="with 'summary': the campaign directory")
    mc.add_argument("--spec", default="apollo11", metavar="SPEC|FILE",
                    help="dispersion spec: built-in (apollo11) or a TOML file (default apollo11)")
    mc.add_argument("--runs", type=int, default=100, metavar="N", help="number of runs (default 100)")
    mc.add_argument("--seed", type=int, default=0, help="master seed (default 0)")
    mc.add_argument("--out", metavar="DIR", help="campaign directory (required to run)")
    mc.add_argument("--set", action="append", type=_override, default=[], metavar="KEY=VALUE",
                    help="override a field of the scenario for every run (as for fly)")
    mc.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: all cores)")
    mc.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                    help="run the batches on a Dask distributed cluster (pip install 'apollo-descent[cluster]')")
    mc.add_argument("--batch", type=int, default=None, metavar="N",
                    help="runs per batch, stored together in one Parquet part (default: about 20 batches per "
                         "worker, 25 to 1000 runs each)")
    mc.add_argument("--resume", action="store_true", help="continue an interrupted campaign in DIR")
    mc.add_argument("--json", action="store_true", help="summary: print the statistics as JSON")
    mc.add_argument("--report", action="store_true", help="also write DIR/report.html (statistics and plots)")
    mc.add_argument("--plots", metavar="DIR", help="summary: write the plots here (default DIR/plots)")

    rep = commands.add_parser(
        "report", formatter_class=argparse.RawDescriptionHelpFormatter,
        help="write a self-contained HTML report of a flight (fly --out) or campaign (montecarlo --out) directory",
        description=("Write one self-contained HTML file (no network needed to open it) with the tables and\n"
                     "inline SVG plots of a flight directory written by 'fly --out', or the statistics and\n"
                     "plots of a campaign directory written by 'montecarlo --out'."),
        epilog=f"examples:\n  {PROG} fly r695 --out runs/r695 && {PROG} report runs/r695\n"
               f"  {PROG} report mc/a11 --out a11-campaign.html")
    rep.add_argument("dir", metavar="DIR", help="a flight or campaign directory")
    rep.add_argument("--out", metavar="FILE", help="the HTML file (default DIR/report.html)")
    rep.add_argument("--force", action="store_true", help="replace an existing report file")

    radar_commands.add_parsers(commands, _Parser)
    cli_dsky.add_parser(commands, _Parser)
    study_commands.add_parser(commands, _Parser)
    from apollo_descent.ground import optimal_commands

    optimal_commands.add_parser(commands, _Parser)

    rp = commands.add_parser("replay", help="fly a recorded flight (a result.json of fly --out) again, exactly",
                             description="Fly again the scenario recorded in a result.json written by "
                                         "'fly --out DIR' (a live, piloted flight included: its inputs are in "
                                         "the record) and check that the flight is the same.")
    rp.add_argument("file", metavar="FILE", help="DIR/result.json of a flight")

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
    target.add_argument("--set", action="append", type=_override, default=[], metavar="KEY=VALUE",
                        help="override a field of that scenario (as for fly)")
    target.add_argument("--out", metavar="FILE", help="write the targets as a TOML file that 'fly --targets' reads")
    target.add_argument("--force", action="store_true", help="let --out/--plot replace an existing file")
    target.add_argument("--sweep-pitch", metavar="FROM:TO:STEP",
                        help="target and fly each terminal pitch (deg) in the range and report the propellant")
    target.add_argument("--plot", metavar="FILE", help="with --sweep-pitch: write the propellant-vs-pitch plot (PNG)")
    target.add_argument("--no-coefficients", action="store_true",
                        help="keep the scenario's K_X, K_Y, K_V instead of fitting them (faster)")
    return parser


# -- entry point ----------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    """Run ``apollo-descent`` with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    parser = build_parser()
    jit.announce_compile_before_first_flight(sys.stderr)
    try:
        try:
            args = parser.parse_args(argv)
        except SystemExit as stop:  # --help, --version
            return stop.code if isinstance(stop.code, int) else 0
        if args.command is None:
            raise _UsageError("choose a command: fly, target, montecarlo, report, replay, optimal, study, dsky, "
                              f"radar-test, radar-sim (see '{PROG} --help')")
        if args.command == "target":
            return _target(args, sys.stdout, sys.stderr)
        if args.command == "montecarlo":
            return _montecarlo(args, sys.stdout, sys.stderr)
        if args.command == "report":
            return _report(args, sys.stdout, sys.stderr)
        if args.command == "replay":
            return _replay(args, sys.stdout, sys.stderr)
        if args.command == "study":
            return study_commands.run(args, sys.stdout, sys.stderr)
        if args.command == "optimal":
            from apollo_descent.ground import optimal_commands

            return optimal_commands.run(args, sys.stdout, sys.stderr)
        if args.command == "dsky":
            return cli_dsky.main(args, sys.stdout, sys.stderr)
        if args.command in radar_commands.COMMANDS:
            return radar_commands.run(args, sys.stdout, sys.stderr)
        return _fly(args, sys.stdout, sys.stderr)
    except (_UsageError, InputError, ValueError) as exc:
        return _fail(str(exc))
    except BrokenPipeError:  # stdout closed early (| head): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as exc:  # unreadable scenario or targets file, unwritable --out
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        return _fail(f"{where}{exc.strerror or exc}")
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    finally:
        jit.announce_compile_before_first_flight(None)


def _fail(message: str, status: int = 2) -> int:
    print(f"{PROG}: error: {' '.join(message.split())}", file=sys.stderr)
    return status


def _fly(args, out, err) -> int:
    outdir = _check_outdir(args.out, args.force) if args.out else None
    api = importlib.import_module("apollo_descent.api")
    if args.from_campaign is not None or args.run is not None:
        if args.from_campaign is None or args.run is None:
            raise InputError("--from-campaign and --run go together: --from-campaign DIR --run ID")
        if args.set or args.targets:
            raise InputError("--from-campaign: the run's scenario is fixed by the campaign; drop --set/--targets")
        scenario = api.campaign_run_scenario(args.from_campaign, args.run)
    else:
        scenario = api.load_scenario(args.scenario, overrides=args.set or None, targets=args.targets)
    if args.live or args.pilot:
        return _fly_live(args, scenario, outdir, out, err)
    if args.report and outdir is None:
        raise InputError("--report: give --out DIR too (the report is written to DIR/report.html)")
    result = api.fly(scenario)
    summary = result.summary
    meta = {"source": getattr(scenario, "source", ""), "description": getattr(scenario, "description", ""),
            "constants": getattr(scenario, "constants_name", ""), "scenario_raw": getattr(scenario, "raw", {})}
    files = write_outputs(result, outdir, meta) if outdir is not None else []
    if args.report and outdir is not None:
        from apollo_descent.report.html import write_report

        files.append(write_report(outdir))
    if args.json:
        print(json.dumps(summary), file=out)
        if files:
            print(f"{PROG}: wrote {len(files)} files to {outdir}", file=err)
    else:
        out.write(render_text(summary, _constant_set_name(scenario, result), outdir, files))
    out.flush()  # a closed pipe shows up here, inside main's handlers
    return 0


def _fly_live(args, scenario, outdir, out, err) -> int:
    from apollo_descent.crew.live import LiveFlight, run_live

    if not args.live:
        raise InputError("--pilot: only with --live")
    if not (0.05 <= args.speed <= 1000.0) or not math.isfinite(args.speed):
        raise InputError(f"--speed: {args.speed!r} is out of range; allowed: 0.05 to 1000 times real time")
    if not -700.0 <= args.t_from <= 1500.0:
        raise InputError(f"--from: {args.t_from!r} is out of range; allowed: -700 to 1500 s from ignition")
    tty = out.isatty() and sys.stdin.isatty()
    if args.pilot and not tty:
        raise InputError("--pilot needs a terminal (stdin and stdout a TTY); without one, --live prints lines")
    flight = LiveFlight(scenario.raw, scenario.source)
    run_live(flight, speed=args.speed, pilot=args.pilot, t_start=args.t_from, stream=out, tty=tty)
    result = flight.result
    meta = {"source": scenario.source, "description": scenario.description, "constants": scenario.constants_name,
            "scenario_raw": flight.scenario_raw()}
    files = write_outputs(result, outdir, meta) if outdir is not None else []
    out.write(render_text(result.summary, _constant_set_name(scenario, result), outdir, files))
    if result.info.get("crew_inputs"):
        out.write(f"crew inputs: {len(result.info['crew_inputs'])} recorded"
                  + (f"; replay with: {PROG} replay {Path(outdir) / 'result.json'}\n" if outdir else
                     " (add --out DIR to keep them for replay)\n"))
    out.flush()
    return 0


def _replay(args, out, err) -> int:
    api = importlib.import_module("apollo_descent.api")
    from apollo_descent.sim.scenario import build_scenario

    p = Path(args.file)
    if not p.is_file():
        raise InputError(f"replay: {args.file!r} is not a file (give the result.json written by 'fly --out DIR')")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
        raw = data["meta"]["scenario_raw"]
    except (ValueError, KeyError, TypeError):
        raise InputError(f"replay: {args.file} holds no recorded scenario (it must be a result.json of "
                         "'fly --out DIR', version 0.1 or later)") from None
    result = api.fly(build_scenario(raw, f"<replay of {p}>"))
    out.write(render_text(result.summary, result.info.get("constants", "n/a"), None, []))
    rec = {k: data.get(k) for k in ("outcome", "propellant_used_kg")}
    same = (result.outcome == rec["outcome"] and abs(result.propellant_used_kg - rec["propellant_used_kg"]) < 1e-6
            and [e["name"] for e in result.events] == [e["name"] for e in data.get("events", [])])
    out.write("replayed exactly: same events, outcome and propellant as recorded\n" if same else
              "WARNING: the replay differs from the record (different package version?)\n")
    return 0 if same else 1


def _report(args, out, err) -> int:
    from apollo_descent.report.html import write_report

    d = Path(args.dir)
    if not d.is_dir():
        raise InputError(f"report: {args.dir!r} is not a directory (give a 'fly --out' or 'montecarlo --out' DIR)")
    target = _check_outfile(args.out or str(d / "report.html"), args.force)
    path = write_report(d, target)
    print(f"report written to {path}", file=out)
    return 0


def _montecarlo(args, out, err) -> int:
    api = importlib.import_module("apollo_descent.api")
    if args.scenario == "summary":
        if not args.dir:
            raise InputError("montecarlo summary: give the campaign directory: montecarlo summary DIR")
        from apollo_descent.campaign.runner import load_runs, read_manifest
        from apollo_descent.campaign.summary import plots, render, summarize

        m = read_manifest(args.dir)
        df = load_runs(args.dir)
        s = summarize(df)
        if args.json:
            print(json.dumps(s, default=float), file=out)
        else:
            out.write(render(s, m))
        pdir = Path(args.plots) if args.plots else Path(args.dir) / "plots"
        files = plots(df, s, pdir)
        print(f"plots: {', '.join(str(f) for f in files)}", file=err if args.json else out)
        if args.report:
            from apollo_descent.report.html import write_report

            print(f"report written to {write_report(args.dir)}", file=err if args.json else out)
        return 0
    if args.dir:
        raise InputError(f"montecarlo: unexpected argument {args.dir!r} (campaigns go to --out DIR)")
    if not args.out:
        raise InputError("montecarlo: --out DIR is required (where the campaign's rows are stored)")
    res = api.monte_carlo(args.out, scenario=args.scenario, spec=args.spec, runs=args.runs, seed=args.seed,
                          overrides=args.set or None, workers=args.workers, scheduler=args.scheduler,
                          resume=args.resume, batch_size=args.batch, progress_stream=err)
    print(f"{res['done']} runs in {args.out} ({res['new']} new in {res['seconds']:.1f} s: "
          f"{res['startup_seconds']:.1f} s start-up, then {res['rate']:.1f} runs/s); "
          f"summary: {PROG} montecarlo summary {args.out}", file=out)
    if args.report:
        from apollo_descent.report.html import write_report

        print(f"report written to {write_report(args.out)}", file=out)
    return 0


def _check_outfile(path: str | None, force: bool) -> Path | None:
    if path is None:
        return None
    p = Path(path)
    if p.exists() and not force:
        raise InputError(f"--out/--plot: {path!r} exists; give a new file name or add --force to replace it")
    if p.exists() and p.is_dir():
        raise InputError(f"--out/--plot: {path!r} is a directory; give a file name")
    return p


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


def _target(args, out, err) -> int:
    outfile = _check_outfile(args.out, args.force)
    plotfile = _check_outfile(args.plot, args.force)
    if args.plot and not args.sweep_pitch:
        raise InputError("--plot: only with --sweep-pitch")
    pitches = _pitch_range(args.sweep_pitch) if args.sweep_pitch else None
    api = importlib.import_module("apollo_descent.api")
    c = api.load_constraints(args.constraints)  # validates before any compile
    fit = not args.no_coefficients
    if pitches is None:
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

        res = api.target(c["source"] if isinstance(args.constraints, str) else args.constraints,
                         scenario=args.scenario, overrides=args.set or None, progress=show, fit_coefficients=fit)
        out.write(_render_targets(res))
        if outfile is not None:
            from apollo_descent.ground.targeting import targets_toml

            header = (f"Targets computed by '{PROG} target {args.constraints}' ({PROG} {__version__}).\n"
                      f"Fly them with: {PROG} fly {args.scenario or c['scenario']} --targets {outfile}")
            outfile.write_text(targets_toml(res, header), encoding="utf-8")
            print(f"targets written to {outfile}", file=out)
        out.flush()
        return 0 if res.converged else 1
    rows = []
    print(f"{PROG}: terminal-pitch study, constraint set {c['source']}", file=out)
    print("  pitch  sims  converged  propellant to TBRF  to touchdown  RBRTG_X  JBRTG_Z     outcome", file=out)
    print("    deg                                  kg            kg        m    m/s^3", file=out)
    for p in pitches:
        res = api.target(args.constraints, scenario=args.scenario, overrides=args.set or None,
                         fit_coefficients=False, terminal_pitch_deg=p)
        f = res.flight
        to_tbrf = _propellant_at_T(f, c["braking"].TBRF)
        rows.append((p, res, to_tbrf))
        print(f"  {p:5.1f}  {len(res.iterations):4d}  {str(res.converged):>9}  {to_tbrf:18.1f}"
              f"  {f.propellant_used_kg:12.1f}  {res.XBRTG[0, 0]:7.0f}  {res.XBRTG[3, 2]:.5f}  {f.outcome:>10}",
              file=out, flush=True)
    ok = [(p, r, m) for p, r, m in rows if r.converged and math.isfinite(m)]
    if ok:
        best = min(ok, key=lambda x: x[2])
        print(f"minimum propellant to the braking terminus at {best[0]:.1f} deg ({best[2]:.1f} kg); "
              "R-695 chose about 60 deg", file=out)
    if plotfile is not None:
        from apollo_descent.report.plots import pitch_sweep_plot

        pitch_sweep_plot([(p, m, r.flight.propellant_used_kg, r.converged) for p, r, m in rows], plotfile)
        print(f"plot written to {plotfile}", file=out)
    return 0


def _propellant_at_T(result, T_end) -> float:
    """Propellant used until the braking phase's target-referenced time reaches T_end: the last P63
    pass at (t, T) puts T = T_end at t + (T_end - T); the history is interpolated there."""
    import numpy as np

    last = result.info.get("last_p63_pass", {})
    t_last, T_last = last.get("t"), last.get("T")
    if t_last is None or not (math.isfinite(t_last) and math.isfinite(T_last)):
        return float("nan")
    h = result.history_arrays
    t_star = t_last + (T_end - T_last)
    prop = np.asarray(h["propellant_kg"], float)
    return float(prop[0] - np.interp(t_star, np.asarray(h["t"], float), prop))


def _render_targets(res) -> str:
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
        lines += ["", f"flight with these targets: {f.outcome}; throttle recovery at TIG + {rec['t']:.0f} s, "
                      f"P64 at TIG + {p64['t']:.0f} s ({p64['t'] - rec['t']:.0f} s of throttling), "
                      f"{p64['altitude_m']:.0f} m altitude, {p64['range_to_site_m']:.0f} m range, "
                      f"{p64['thrust_pct']:.1f} % thrust",
                  f"  touchdown {td['vertical_velocity_mps']:.2f} m/s vertical, "
                  f"{td['horizontal_velocity_mps']:.2f} m/s horizontal, {td['miss_distance_m']:.1f} m from the site; "
                  f"propellant {f.propellant_used_kg:.0f} kg"]
    return "\n".join(lines) + "\n"


def _check_outdir(path: str, force: bool) -> Path:
    """The --out directory, refused (InputError) if it holds files and --force is not given."""
    outdir = Path(path)
    if outdir.exists():
        if not outdir.is_dir():
            raise InputError(f"--out: {path!r} exists and is not a directory; give a new or empty directory")
        if not force and any(outdir.iterdir()):
            raise InputError(
                f"--out: directory {path!r} is not empty; give a new or empty directory, or add --force "
                f"to write into it (files of the same names are replaced, others are kept)"
            )
    return outdir


def write_outputs(result, outdir, meta: dict | None = None) -> list[Path]:
    """Write the time histories, the summary, result.json (what 'report' needs) and the plots of
    ``result`` into ``outdir``."""
    from apollo_descent.report.html import save_flight
    from apollo_descent.report.plots import flight_plots

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    history = result.history()
    parquet, csv, summary = (outdir / name for name in DATA_FILES)
    history.to_parquet(parquet, index=False)
    history.to_csv(csv, index=False)
    summary.write_text(json.dumps(result.summary, indent=2) + "\n", encoding="utf-8")
    saved = save_flight(result, outdir, meta or {})
    return [parquet, csv, summary, saved, *flight_plots(result, outdir)]


def _constant_set_name(scenario, result) -> str:
    """Name of the onboard constant set flown (Result.info first, then the scenario), or n/a."""
    info = getattr(result, "info", None)
    info = info if isinstance(info, dict) else {}
    for value in (
        info.get("constant_set"), info.get("constants"),
        getattr(scenario, "constants_name", None), getattr(scenario, "constant_set", None),
    ):
        if isinstance(value, str) and value:
            return value
    return NA


# -- human-readable report --------------------------------------------------------------------------


def _fmt(x, decimals: int, scale: float = 1.0) -> str:
    """x / scale with fixed decimals; None, NaN and infinities show as n/a (never a silent NaN)."""
    if x is None or isinstance(x, bool):
        return NA
    try:
        xf = float(x) / scale
    except (TypeError, ValueError):
        return NA
    if not math.isfinite(xf):
        return NA
    text = f"{xf:.{decimals}f}"
    return text[1:] if text.startswith("-") and not text.strip("-0.") else text  # no "-0.0"


def _dual(x, factor: float, decimals: int, decimals_ft: int) -> str:
    """'SI [feet]' text of a length or speed given in SI; factor is the SI size of the foot unit."""
    si = _fmt(x, decimals)
    return si if si == NA else f"{si} [{_fmt(x, decimals_ft, factor)}]"


def _table(rows: list[list[str]], align: str) -> list[str]:
    """Aligned text rows; ``align`` has one character per column, '<' or '>'."""
    widths = [max(len(r[i]) for r in rows) for i in range(len(align))]
    lines = []
    for r in rows:
        cells = [c.ljust(w) if a == "<" else c.rjust(w) for c, w, a in zip(r, widths, align, strict=True)]
        lines.append("  ".join(cells).rstrip())
    return lines


def _align_brackets(column: list[str]) -> list[str]:
    """Right-align the SI part and the [feet] part of 'SI [feet]' cells separately."""
    parts = [c.split(" [", 1) if " [" in c else [c, ""] for c in column]
    w_si = max(len(p[0]) for p in parts)
    w_ft = max(len(p[1]) for p in parts)
    return [(si.rjust(w_si) + ("  [" + ft if ft else "   ").rjust(w_ft + 3)) for si, ft in parts]


def render_text(summary: dict, constant_set: str = NA, outdir=None, files=()) -> str:
    """The human-readable report of one flight from its ``Result.summary``."""
    title = _CONSTANT_SET_TITLES.get(constant_set)
    lines = [
        f"{PROG} {__version__}: scenario {summary.get('scenario', NA)}, "
        f"constant set {constant_set}" + (f" ({title})" if title else ""),
        "",
        "Event timeline (t from DPS ignition; truth; thrust in % of 46 706 N rated)",
    ]
    head = [
        ["event", "t", "altitude", "altitude rate", "horizontal velocity", "range to site", "mass", "thrust"],
        ["", "s", "m [ft]", "m/s [ft/s]", "m/s [ft/s]", "m [ft]", "kg", "%"],
    ]
    rows = [
        [
            str(e.get("name", "?")), _fmt(e.get("t"), 1),
            _dual(e.get("altitude_m"), FT, 1, 0),
            _dual(e.get("altitude_rate_mps"), FT, 2, 1),
            _dual(e.get("horizontal_velocity_mps"), FT, 2, 1),
            _dual(e.get("range_to_site_m"), FT, 1, 0),
            _fmt(e.get("mass_kg"), 0), _fmt(e.get("thrust_pct"), 1),
        ]
        for e in summary.get("events", [])
    ]
    if rows:
        columns = [list(c) for c in zip(*rows, strict=True)]
        for i in (2, 3, 4, 5):  # SI and [feet] parts aligned on their own
            columns[i] = _align_brackets(columns[i])
        rows = [list(r) for r in zip(*columns, strict=True)]
        lines += ["  " + s for s in _table(head + rows, "<>>>>>>>")]
    else:
        lines.append("  no events recorded")

    alarms = summary.get("alarms", [])
    lines.append("")
    if alarms:
        lines.append("Program alarms")
        lines += ["  " + s for s in _table(
            [["code", "t s"]] + [[str(a.get("code", "?")), _fmt(a.get("t"), 1)] for a in alarms], "<>"
        )]
    else:
        lines.append("no program alarms")

    td = summary.get("touchdown", {}) or {}
    outcome = str(summary.get("outcome", NA)).replace("_", " ")
    rows = [
        ["vertical velocity", *_with_unit(td.get("vertical_velocity_mps"), "m/s", 2, FT, "ft/s", 2)],
        ["horizontal velocity", *_with_unit(td.get("horizontal_velocity_mps"), "m/s", 2, FT, "ft/s", 2)],
        ["tilt from vertical", *_with_unit(td.get("tilt_deg"), "deg", 1)],
        ["miss distance", *_with_unit(td.get("miss_distance_m"), "m", 1, FT, "ft", 0)],
        ["propellant used", *_with_unit(summary.get("propellant_used_kg"), "kg", 0, LBM, "lb", 0)],
        ["propellant remaining", *_with_unit(td.get("propellant_remaining_kg"), "kg", 0, LBM, "lb", 0)],
    ]
    lines += ["", f"Touchdown (truth): {outcome}"] + ["  " + s for s in _table(rows, "<><<")]

    lines.append("")
    if outdir is None:
        lines.append("files: none written (add --out DIR to save time histories, summary and plots)")
    else:
        names = ", ".join(Path(f).name for f in files)
        lines.append(f"files: {len(files)} written to {outdir}{os.sep} ({names})")
    return "\n".join(lines) + "\n"


def _with_unit(x, unit: str, decimals: int, factor: float | None = None, unit_ft: str = "",
               decimals_ft: int = 0) -> list[str]:
    """[value, unit, '[value in feet-units]'] cells; n/a and empty cells when x does not apply."""
    si = _fmt(x, decimals)
    if si == NA:
        return [NA, "", ""]
    return [si, unit, f"[{_fmt(x, decimals_ft, factor)} {unit_ft}]" if factor else ""]


if __name__ == "__main__":  # python -m apollo_descent.cli
    sys.exit(main())
