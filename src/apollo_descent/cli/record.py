"""``apollo-descent compare-record [SCENARIO] [--set KEY=VALUE ...] [--out DIR] [--force] [--json]``.

Flies SCENARIO (default ``apollo11-flown``) and compares it with the Apollo 11 record (package data
``records/apollo11.toml``): event times, the DSKY's onboard altitude, altitude rate and speed, the
first landing-radar altitude difference, the masses, and the goals of issue 18. With ``--out DIR``
it also writes ``DIR/compare-record.png`` (the flight over the record) and ``DIR/compare-record.json``.
The analysis is :mod:`apollo_descent.report.record`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from .common import PROG, api

FILES = ("compare-record.png", "compare-record.json")


def add_parser(subparsers, parser_class=argparse.ArgumentParser):
    p = subparsers.add_parser(
        "compare-record", formatter_class=argparse.RawDescriptionHelpFormatter,
        help="fly a scenario (default apollo11-flown) and compare it with the Apollo 11 record",
        description=__doc__.split("\n", 2)[2].strip(),
        epilog=f"examples:\n  {PROG} compare-record\n  {PROG} compare-record apollo11 --out runs/a11-record")
    p.add_argument("scenario", nargs="?", default="apollo11-flown", metavar="SCENARIO",
                   help="built-in scenario name or TOML file (default apollo11-flown)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario value (repeatable)")
    p.add_argument("--out", metavar="DIR", help="write the plot and the differences (JSON) here")
    p.add_argument("--force", action="store_true", help="replace existing files in --out")
    p.add_argument("--json", action="store_true", help="print the differences as JSON instead of the table")
    return p


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, float) or hasattr(x, "dtype"):
        x = float(x)
        return None if not math.isfinite(x) else x
    return x


def run(args, out=None, err=None) -> int:
    from apollo_descent.errors import InputError

    a = api()
    out = out or sys.stdout
    outdir = Path(args.out) if args.out else None
    if outdir is not None:
        clash = [f for f in FILES if (outdir / f).exists()]
        if clash and not args.force:
            raise InputError(f"--out: {outdir / clash[0]} exists; use --force to replace it")
        if outdir.exists() and not outdir.is_dir():
            raise InputError(f"--out: {str(outdir)!r} is not a directory")
    sc = a.load_scenario(args.scenario, overrides=args.set or None)
    result = a.fly(sc)
    comp = a.compare_record(result)
    if args.json:
        print(json.dumps(_clean(comp), indent=1), file=out)
    else:
        print(f"{sc.name}: {result.outcome}, compared with the Apollo 11 record (records/apollo11.toml)", file=out)
        print(a.format_record_comparison(comp), file=out)
    if outdir is not None:
        outdir.mkdir(parents=True, exist_ok=True)
        a.plot_record_comparison(result, outdir / FILES[0])
        (outdir / FILES[1]).write_text(json.dumps(_clean(comp), indent=1))
        print(f"wrote {outdir / FILES[0]} and {outdir / FILES[1]}", file=out)
    return 0
