"""``apollo-descent compare-computers``: one scenario flown by the R-695 reconstruction and by the flown
Luminary rope in the emulated AGC, compared event by event and pass by pass (issue 17)."""

from __future__ import annotations

import argparse
import json

from ..errors import InputError
from .common import DEFAULT_SCENARIO, PROG, api, check_outdir, override

NAMES = ("compare-computers",)


def add_parser(commands, parser_class=None):
    p = commands.add_parser(
        "compare-computers",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        help="fly a scenario with the R-695 computer and with the flown Luminary rope and compare them",
        description=(
            "Fly one scenario twice, with the R-695 reconstruction and with a flown Luminary rope in the\n"
            "emulated AGC, and print the ignition time, every event time, the touchdown and per-pass\n"
            "statistics of the guidance outputs (time to go, thrust-acceleration command, thrust command,\n"
            "thrust axis, LPD angle, navigated altitude): flown minus R-695."
        ),
        epilog=(
            "examples:\n"
            f"  {PROG} compare-computers apollo11\n"
            f"  {PROG} compare-computers apollo11 --out runs/cmp      also compare_computers.png, comparison.json\n"
            f"  {PROG} compare-computers apollo11 --json\n"
            "The rope is ../shared/rope/Luminary099.binsource or $APOLLO_DESCENT_ROPES (or --rope FILE)."
        ),
    )
    p.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO, metavar="SCENARIO|FILE")
    p.add_argument("--computer", default=None, metavar="NAME",
                   help="the flown rope: luminary099 (default), luminary116, luminary210")
    p.add_argument("--rope", metavar="FILE", help="the .binsource rope file")
    p.add_argument("--padload", metavar="FILE", help="the LMPAD pad-load file")
    p.add_argument("--set", action="append", type=override, default=[], metavar="KEY=VALUE",
                   help="override one scenario field (as fly --set)")
    p.add_argument("--out", metavar="DIR", help="write compare_computers.png and comparison.json into DIR")
    p.add_argument("--json", action="store_true", help="print the comparison as one JSON object")
    p.add_argument("--force", action="store_true", help="let --out write into a directory that holds files")
    return p


def run(args, out, err) -> int:
    if args.computer == "r695":
        raise InputError("--computer: 'r695' is the reference side; choose luminary099, luminary116 or luminary210")
    outdir = check_outdir(args.out, args.force) if args.out else None
    a = api()
    over = list(args.set) + a.computer_overrides(args.computer or None, args.rope, args.padload)
    sc = a.load_scenario(args.scenario, overrides=over or None)
    cmp = a.compare_computers(sc, computer=args.computer)
    files = []
    if outdir is not None:
        files = a.compare_computers_plots(cmp, outdir)
        p = outdir / "comparison.json"
        p.write_text(json.dumps(cmp, indent=1) + "\n", encoding="utf-8")
        files.append(p)
    if args.json:
        print(json.dumps({k: v for k, v in cmp.items() if k != "per_pass"}), file=out)
    else:
        out.write(a.compare_computers_text(cmp))
    if files:
        print(f"{PROG}: wrote {len(files)} files to {outdir}", file=err)
    return 0
