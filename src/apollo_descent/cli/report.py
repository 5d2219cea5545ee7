"""``apollo-descent report DIR``: the self-contained HTML report of a flight or campaign directory."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InputError
from .common import PROG, api, check_outfile

NAMES = ("report",)


def add_parser(commands, parser_class=None):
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
    return rep


def run(args, out, err) -> int:
    d = Path(args.dir)
    if not d.is_dir():
        raise InputError(f"report: {args.dir!r} is not a directory (give a 'fly --out' or 'montecarlo --out' DIR)")
    if args.out is not None:
        target = check_outfile(args.out, args.force, "--out")
    else:
        target = d / "report.html"
        if target.exists() and not args.force:
            raise InputError(f"report: {str(target)!r} exists; add --force to replace it, or give --out FILE")
    path = api().write_report(d, target)
    print(f"report written to {path} (interactive: {api().report_interactive_path(path)})", file=out)
    return 0
