"""``apollo-descent dsky``: the emulated LGC running a flown rope, headless or as a terminal DSKY.

``apollo-descent dsky --rope FILE [--padload FILE] [--keys KEYS] [--for SECONDS] [--json]``
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

PROG = "apollo-descent"
DEFAULT_AFTER_KEYS_S = 5.0
MAX_SECONDS = 24 * 3600.0

_KEY_HELP = (
    "keys typed after the cold start, e.g. V35E or V16N65E: digits 0-9, V or VERB, N or NOUN, "
    "E or ENTR, + and -, C or CLR, P or PRO, K or KEYREL, R or RSET; long names may be written "
    "{VERB} or separated by spaces"
)


def _seconds(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(v) or v <= 0 or v > MAX_SECONDS:
        raise argparse.ArgumentTypeError(f"{text!r}: give AGC seconds > 0 and at most {MAX_SECONDS:.0f}")
    return v


def add_parser(subparsers, parser_class=argparse.ArgumentParser):
    p = subparsers.add_parser(
        "dsky",
        help="run a flown Luminary rope in the emulated AGC: type DSKY keys, read the display",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Cold-start the emulated Apollo Guidance Computer (GOJAM to 4000) on a flown rope\n"
            "(Luminary 099/116/210 .binsource listings, published by the Virtual AGC project),\n"
            "optionally with a pad load (LMPAD lines), type DSKY keys, run for some AGC time and\n"
            "print the DSKY (PROG, VERB, NOUN, R1-R3, lamps), program alarms and restarts.\n"
            "Without --keys and --for: an interactive DSKY in the terminal (keys as below,\n"
            "Enter = ENTR, q quits)."
        ),
        epilog=(
            "keys: digits 0-9, V=VERB, N=NOUN, E=ENTR, + -, C=CLR, P=PRO, K=KEY REL, R=RSET\n"
            "examples:\n"
            f"  {PROG} dsky --rope Luminary099.binsource --keys V35E --for 3      lamp test\n"
            f"  {PROG} dsky --rope luminary099 --keys V16N65E --for 5 --json     the AGC clock\n"
            "  (a name like luminary099 is looked up in $APOLLO_DESCENT_ROPE when that is a folder;\n"
            "   without --rope, $APOLLO_DESCENT_ROPE itself is the rope or its folder)"
        ),
    )
    p.add_argument("--rope", metavar="FILE", help="the rope (.binsource); default $APOLLO_DESCENT_ROPE")
    p.add_argument("--padload", metavar="FILE", help="an erasable pad load (LMPAD <octal address> <octal word>)")
    p.add_argument("--keys", metavar="KEYS", help=_KEY_HELP)
    p.add_argument("--for", dest="seconds", type=_seconds, metavar="SECONDS",
                   help=f"AGC seconds to run after the keys (default {DEFAULT_AFTER_KEYS_S:g} with --keys)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    return p


COMPILE_NOTICE = "compiling the AGC emulator (first run only, cached afterwards)..."


def _make_computer(args, err=None):
    from apollo_descent import jit
    from apollo_descent.agc.computer import Computer
    from apollo_descent.agc.rope import load_padload, load_rope, resolve_rope

    rope = resolve_rope(args.rope)
    fixed = load_rope(rope)                      # a damaged rope is refused before any compile
    pad = load_padload(args.padload) if args.padload else None
    if err is not None and not jit.NOJIT:
        try:
            warm = any(jit.cache_dir().rglob("cpu.run-*.nbi"))
        except OSError:
            warm = False
        if not warm:
            print(COMPILE_NOTICE, file=err, flush=True)
    c = Computer(fixed, padload=pad)
    c.rope_name = str(rope)
    return c, rope


def main(args, out=None, err=None) -> int:
    """Run the command (``args`` from the parser); returns the exit status. Errors propagate as
    InputError/ValueError for the CLI's one-line handler."""
    out = out or sys.stdout
    err = err or sys.stderr
    from apollo_descent.agc import cpu, dsky

    keys = dsky.parse_keys(args.keys) if args.keys else []
    if not keys and args.seconds is None:
        if args.json:
            raise ValueError("--json: give --keys and/or --for (the interactive DSKY prints no JSON)")
        return _interactive(args, out, err)
    comp, rope = _make_computer(args, err)
    t0 = time.perf_counter()
    if keys:
        comp.type(keys)
    comp.run_for(args.seconds if args.seconds is not None else DEFAULT_AFTER_KEYS_S)
    wall = time.perf_counter() - t0
    face = comp.dsky()
    result = {
        "rope": str(rope),
        "padload": args.padload,
        "keys": keys,
        "agc_time_s": round(comp.time, 4),
        "clock_s": comp.clock(),
        "dsky": face,
        "alarms": comp.alarms(),
        "restarts": comp.restarts(),
        "instructions": int(comp.S[cpu.NINSTR]),
        "wall_s": round(wall, 4),
    }
    if args.json:
        print(json.dumps(result), file=out)
    else:
        print(dsky.render(face), file=out)
        print(f"AGC time {comp.time:.2f} s (clock TIME2/TIME1 {comp.clock():.2f} s), "
              f"{result['instructions']} instructions in {wall:.2f} s wall", file=out)
        print(f"alarms: {', '.join(result['alarms']) or 'none'}", file=out)
        rs = result["restarts"]
        print("restarts: " + (", ".join(f"{r['cause']} at {r['time_s']:.2f} s" for r in rs) if rs else "none"),
              file=out)
    return 0


_CURSES_KEYS = {"v": "VERB", "n": "NOUN", "e": "ENTR", "\n": "ENTR", "\r": "ENTR", "+": "+", "-": "-",
                "c": "CLR", "p": "PRO", "k": "KEYREL", "r": "RSET"}


def _interactive(args, out, err) -> int:
    import curses

    comp, rope = _make_computer(args, err)

    def loop(scr):
        curses.curs_set(0)
        scr.nodelay(True)
        last = time.perf_counter()
        typed = ""
        while True:
            ch = scr.getch()
            while ch != -1:
                c = chr(ch).lower() if 0 <= ch < 256 else ""
                if c == "q":
                    return
                name = c if c.isdigit() else _CURSES_KEYS.get(c)
                if name:
                    comp.press(name)
                    typed = (typed + " " + name)[-60:]
                ch = scr.getch()
            now = time.perf_counter()
            comp.run_for(min(0.25, max(0.0, now - last)) or 0.01)
            last = now
            face = comp.dsky(flash_on=int(comp.time * 1.5 * 2) % 2 == 0)
            scr.erase()
            scr.addstr(0, 0, f"Apollo LGC emulator  {rope.name}   AGC time {comp.time:8.1f} s")
            for i, line in enumerate(_dsky_lines(face)):
                scr.addstr(2 + i, 0, line)
            al = ", ".join(comp.alarms()) or "none"
            scr.addstr(10, 0, f"alarms: {al}   restarts: {len(comp.restarts())}")
            scr.addstr(12, 0, "keys: 0-9 v(ERB) n(OUN) e/Enter(ENTR) + - c(LR) p(RO) k(EY REL) r(SET)  q quit")
            scr.addstr(13, 0, f"typed:{typed}")
            scr.refresh()
            time.sleep(0.05)

    curses.wrapper(loop)
    print(f"{PROG} dsky: stopped at AGC time {comp.time:.1f} s", file=out)
    return 0


def _dsky_lines(face):
    from apollo_descent.agc import dsky

    return dsky.render(face).splitlines()
