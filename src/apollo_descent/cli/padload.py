"""``apollo-descent padload FILE --program luminary116 [--out scenario.toml] [--force] [--words]``.

Decodes a flown LGC erasable load (``LMPAD <octal address> <octal word>`` lines) with the flight
program's erasable assignments and scalings (:mod:`apollo_descent.ground.padload`) and writes a
scenario table: targets, ignition inputs, site, and the pad words in their pad form ([pad]). What the
load cannot hold (the true LM mass at PDI, the orbit, the crew's actions) keeps the scenario defaults:
complete it by hand (the built-in apollo12 ... apollo17 scenarios were made this way).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import PROG, api


def add_parser(subparsers, parser_class=argparse.ArgumentParser):
    p = subparsers.add_parser(
        "padload", formatter_class=argparse.RawDescriptionHelpFormatter,
        help="decode a flown LGC erasable load into a scenario (targets, ignition inputs, pad words)",
        description=__doc__.split("\n", 2)[2].strip(),
        epilog=(f"examples:\n  {PROG} padload ../shared/rope/padloads/apollo12-lgc-padload.txt --program luminary116\n"
                f"  {PROG} padload apollo15-lgc-padload.txt --program luminary210 --out a15.toml --words\n"
                f"  {PROG} fly a15.toml"))
    p.add_argument("file", metavar="FILE", help="the erasable load, one 'LMPAD <octal address> <octal word>' per line")
    p.add_argument("--program", required=True, metavar="NAME",
                   help="the flight program whose assignments decode it: luminary099, luminary116, luminary178, "
                        "luminary210")
    p.add_argument("--out", metavar="FILE", help="write the scenario TOML here (default: print it)")
    p.add_argument("--force", action="store_true", help="replace an existing --out file")
    p.add_argument("--words", action="store_true",
                   help="also list every decoded word: address, octal, value in the program's unit, SI")
    p.add_argument("--name", metavar="NAME", help="scenario name (default: the file's stem)")
    return p


def run(args, out=None, err=None) -> int:
    from apollo_descent.errors import InputError

    out = out or sys.stdout
    dec = api().decode_padload(args.file, args.program)
    if args.out:
        dest = Path(args.out)
        if dest.exists() and not args.force:
            raise InputError(f"--out: {str(dest)!r} exists; use --force to replace it")
    name = args.name or Path(args.file).stem.replace("-lgc-padload", "")
    table = api().padload_scenario(dec, args.program, name)
    header = (f"# Decoded by '{PROG} padload {Path(args.file).name} --program {args.program}'.\n"
              "# Complete by hand: vehicle.mass (true mass at PDI), vehicle.propellant, the orbit, the crew.")
    text = api().scenario_toml(table, header)
    if args.words:
        print(f"{'word':<10} {'addr':>5} {'octal':<12} {'program unit':>22} {'SI':>18}", file=out)
        for d in dec.values():
            print(f"{d.name:<10} {d.addr:05o} {' '.join(d.octal):<12} {d.value:>14.7g} {d.unit:<8}"
                  f"{d.si:>14.7g} {d.si_unit}", file=out)
    if args.out:
        dest.write_text(text)
        print(f"wrote {dest} ({len(dec)} words decoded with {args.program})", file=out)
    else:
        out.write(text)
    return 0
