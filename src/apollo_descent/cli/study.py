"""``apollo-descent study redesignation|gains``: argument parsing and printing only; the studies
run through :mod:`apollo_descent.api` (their grid defaults come from ``study.defaults``, a module of
constants).

Bad input gives one line ``apollo-descent: error: ...`` on ``err`` and status 2.
"""

from __future__ import annotations

import argparse
import json
import math

from ..errors import InputError
from ..study.defaults import (
    DEFAULT_AZ,
    DEFAULT_DAMPING,
    DEFAULT_DAMPINGS,
    DEFAULT_EL,
    DEFAULT_PERIOD_RATIO,
    DEFAULT_PERIOD_RATIOS,
    DEFAULT_REDESIGNATION,
    DEFAULT_TIMES,
    VARIANTS,
)
from .common import PROG, api, check_outdir, finite

NAMES = ("study",)


def add_parser(subparsers, parser_class=argparse.ArgumentParser):
    """Add ``study`` (with ``redesignation`` and ``gains``) to the CLI's subparsers; returns it."""
    study = subparsers.add_parser(
        "study",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        help="studies of what R-695 derived but Apollo never flew: implicit guidance, the alternate T criterion",
        description=(
            "Measure R-695's claims for the guidance it derived but Apollo never flew: the implicit\n"
            "guidance equation (Eq 3) and the alternate criterion for T (zero downrange position\n"
            "error). The r695 descent with perfect navigation; the variants change P64 only."
        ),
        epilog=(
            "examples:\n"
            f"  {PROG} study redesignation --out runs/redes     the full grid, tables and plots\n"
            f"  {PROG} study redesignation --quick             a small grid (a few seconds)\n"
            f"  {PROG} study redesignation --zeta 1 --period-ratio -0.8\n"
            f"  {PROG} study gains --out runs/gains             the (zeta, P/T) plane\n"
            f"  {PROG} study gains --criterion position --no-redesignation\n"
        ),
    )
    sub = study.add_subparsers(dest="study_command", metavar="STUDY", title="studies", parser_class=parser_class)

    red = sub.add_parser(
        "redesignation",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        help="propellant penalty and deviation decay after P64 redesignations, four guidance variants",
        description=(
            "Fly a grid of P64 landing-site redesignations (EL clicks x AZ clicks at several times\n"
            "after P64 starts) with four guidance variants in P64: the explicit Eq 11 with T from\n"
            "Eq 12 (as flown), the implicit Eq 3 with T from Eq 12, and both with T from zero\n"
            "downrange position error (the alternate criterion). Report the propellant penalty\n"
            "against the same variant's unredesignated flight and the 1/e time of the deviation\n"
            "from the (displaced) reference trajectory the redesignation added."
        ),
    )
    red.add_argument("--times", nargs="+", type=finite, default=list(DEFAULT_TIMES), metavar="S",
                     help="redesignation times, s after P64 starts (default: "
                          f"{' '.join(f'{t:g}' for t in DEFAULT_TIMES)})")
    red.add_argument("--el", nargs="+", type=int, default=list(DEFAULT_EL), metavar="N",
                     help=f"EL click counts, + = downrange (default: {' '.join(map(str, DEFAULT_EL))})")
    red.add_argument("--az", nargs="+", type=int, default=list(DEFAULT_AZ), metavar="N",
                     help=f"AZ click counts, + = right (default: {' '.join(map(str, DEFAULT_AZ))})")
    red.add_argument("--zeta", type=finite, default=DEFAULT_DAMPING,
                     help=f"implicit damping ratio zeta, Eq 6 (default {DEFAULT_DAMPING:g})")
    red.add_argument("--period-ratio", type=finite, default=DEFAULT_PERIOD_RATIO, metavar="P/T",
                     help=f"implicit period ratio P/T, Eq 5, negative (default {DEFAULT_PERIOD_RATIO:g})")
    red.add_argument("--kr", type=finite, metavar="K_R", help="implicit K_R directly (with --kv; overrides zeta, P/T)")
    red.add_argument("--kv", type=finite, metavar="K_V", help="implicit K_V directly (with --kr)")
    red.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS), metavar="NAME",
                     help=f"guidance variants ({', '.join(VARIANTS)}; default: all)")
    _common(red)

    gains = sub.add_parser(
        "gains",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        help="the implicit (zeta, P/T) plane: propellant and accuracy, the explicit point marked",
        description=(
            "Fly the implicit guidance equation in P64 over a grid of damping ratio zeta and period\n"
            "ratio P/T (K_R, K_V by R-695 Eqs 5-6), for each criterion for T, without and with a\n"
            "redesignation; the explicit point (zeta = sqrt 3/2, P/T = -pi/sqrt 3) is always included."
        ),
    )
    gains.add_argument("--zeta", nargs="+", type=finite, default=list(DEFAULT_DAMPINGS), metavar="Z",
                       help="damping ratios (default: 0.5 0.7 0.866 1 1.5 2)")
    gains.add_argument("--period-ratio", nargs="+", type=finite, default=list(DEFAULT_PERIOD_RATIOS), metavar="P/T",
                       help="period ratios, negative (default: -0.6 -0.8 -1 -1.25 -1.814 -2.5 -3.5 -5)")
    gains.add_argument("--criterion", choices=("eq12", "position", "both"), default="both",
                       help="criterion for T: Eq 12 (as flown), zero downrange position error, or both (default)")
    d = DEFAULT_REDESIGNATION
    gains.add_argument("--redesignation", nargs=3, type=finite, metavar=("AZ", "EL", "S"),
                       default=[d["az"], d["el"], d["after_p64"]],
                       help=f"the redesignation flown at each point: AZ and EL clicks, s after P64 (default: "
                            f"{d['az']} {d['el']} {d['after_p64']:g})")
    gains.add_argument("--no-redesignation", action="store_true", help="fly the nominal descent only")
    _common(gains)
    return study


def _common(p) -> None:
    p.add_argument("--quick", action="store_true", help="a small grid (for a first look and for tests)")
    p.add_argument("--out", metavar="DIR", help="write the tables (CSV), the note and the plots (PNG) here")
    p.add_argument("--force", action="store_true", help="let --out write into a directory that holds files")
    p.add_argument("--json", action="store_true", help="print the results as JSON instead of text")


def _jsonable(o):
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if hasattr(o, "item"):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def run(args, out, err) -> int:
    """Run ``apollo-descent study ...`` from parsed ``args``; returns the exit status."""
    if getattr(args, "study_command", None) is None:
        raise InputError(f"study: choose a study: redesignation, gains (see '{PROG} study --help')")
    outdir = check_outdir(args.out, args.force)
    if args.study_command == "redesignation":
        return _redesignation(args, outdir, out, err)
    return _gains(args, outdir, out, err)


def _redesignation(args, outdir, out, err) -> int:
    from ..study.defaults import QUICK_AZ, QUICK_EL, QUICK_TIMES

    if (args.kr is None) != (args.kv is None):
        raise InputError("--kr and --kv go together (or give --zeta and --period-ratio)")
    times, el, az = (QUICK_TIMES, QUICK_EL, QUICK_AZ) if args.quick else (args.times, args.el, args.az)
    s = api().redesignation_study(times, el, az, variants=tuple(args.variants), period_ratio=args.period_ratio,
                                damping=args.zeta, KR=args.kr, KV=args.kv)
    return _emit(s, args, outdir, out, lambda: {
        "implicit_gains": {"K_R": s.KR, "K_V": s.KV}, "targets": s.targets_source,
        "baselines": s.baselines.to_dict("records"), "summary": s.summary.to_dict("records"),
        "cases": s.cases.to_dict("records"), "claims": s.claims, "note": s.note})


def _gains(args, outdir, out, err) -> int:
    from ..study.defaults import CRITERIA, QUICK_DAMPINGS, QUICK_PERIOD_RATIOS

    zs, pts = (QUICK_DAMPINGS, QUICK_PERIOD_RATIOS) if args.quick else (args.zeta, args.period_ratio)
    crits = tuple(CRITERIA) if args.criterion == "both" else (args.criterion,)
    red = None
    if not args.no_redesignation:
        az, el, t = args.redesignation
        if az != int(az) or el != int(el):
            raise InputError(f"--redesignation: AZ {az:g} and EL {el:g} must be whole click counts")
        if not 0.0 <= t <= 160.0:
            raise InputError(f"--redesignation: {t:g} s is not a time between 0 and 160 s after P64 starts")
        red = {"after_p64": t, "az": int(az), "el": int(el)}
        if red["az"] == 0 and red["el"] == 0:
            raise InputError("--redesignation: AZ and EL are both 0 (use --no-redesignation)")
    s = api().gains_study(zs, pts, crits, red)
    return _emit(s, args, outdir, out, lambda: {
        "redesignation": red, "targets": s.targets_source, "points": s.table.to_dict("records"), "note": s.note})


def _emit(s, args, outdir, out, json_data) -> int:
    """Write a study's files (with --out), then its JSON object (json_data() plus the files) or its
    rendered text and the files written."""
    files = s.write(outdir) if outdir is not None else []
    if args.json:
        data = {**json_data(), "files": [str(f) for f in files]}
        out.write(json.dumps(_jsonable(data), indent=1) + "\n")
    else:
        out.write(s.render() + "\n")
        for f in files:
            print(f"wrote {f}", file=out)
    return 0
