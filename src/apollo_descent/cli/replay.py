"""``apollo-descent replay FILE``: fly a recorded flight (a result.json of ``fly --out``) again."""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..errors import InputError
from .common import api, check_outdir
from .fly import render_text

NAMES = ("replay",)


def add_parser(commands, parser_class=None):
    rp = commands.add_parser("replay", help="fly a recorded flight (a result.json of fly --out) again, exactly",
                             description="Fly again the scenario recorded in a result.json written by "
                                         "'fly --out DIR' (a live, piloted flight included: its inputs are in "
                                         "the record) and check that the flight is the same.")
    rp.add_argument("file", metavar="FILE", help="DIR/result.json of a flight")
    rp.add_argument("--out", metavar="DIR", help="also write the replay's time histories, summary and plots "
                                                 "into DIR (as fly --out does)")
    rp.add_argument("--force", action="store_true", help="let --out write into a directory that holds files")
    return rp


def _record(path: Path, text: str) -> tuple[dict, dict]:
    """(the recorded scenario table, the recorded outcome, propellant and event names), checked."""
    bad = InputError(f"replay: {path} holds no recorded scenario (it must be a result.json of "
                     "'fly --out DIR', version 0.1 or later)")
    try:
        data = json.loads(text)
    except ValueError:
        raise bad from None
    meta = data.get("meta") if isinstance(data, dict) else None
    raw = meta.get("scenario_raw") if isinstance(meta, dict) else None
    if not isinstance(raw, dict) or not raw:
        raise bad
    outcome, prop, events = data.get("outcome"), data.get("propellant_used_kg"), data.get("events", [])
    if not isinstance(outcome, str):
        raise InputError(f"replay: {path}: outcome {outcome!r} is not a string")
    if isinstance(prop, bool) or not isinstance(prop, (int, float)) or not math.isfinite(prop):
        raise InputError(f"replay: {path}: propellant_used_kg {prop!r} is not a finite number")
    if not isinstance(events, list) or not all(isinstance(e, dict) and isinstance(e.get("name"), str)
                                               for e in events):
        raise InputError(f"replay: {path}: events is not a list of events with names")
    return raw, {"outcome": outcome, "propellant_used_kg": float(prop), "events": [e["name"] for e in events]}


def run(args, out, err) -> int:
    a = api()
    outdir = check_outdir(args.out, args.force) if args.out else None
    p = Path(args.file)
    if not p.is_file():
        raise InputError(f"replay: {args.file!r} is not a file (give the result.json written by 'fly --out DIR')")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(f"replay: {p} is not a text file (give the result.json written by 'fly --out DIR')") from None
    raw, rec = _record(p, text)
    try:
        scenario = a.build_scenario(raw, f"<replay of {p}>")
    except InputError as e:
        raise InputError(f"replay: {p}: {e}") from None
    result = a.fly(scenario)
    files = []
    if outdir is not None:
        files = a.save_flight(result, outdir, {"source": scenario.source, "description": scenario.description,
                                               "constants": scenario.constants_name, "scenario_raw": raw})
    out.write(render_text(result.summary, result.info.get("constants", "n/a"), outdir, files))
    same = (result.outcome == rec["outcome"] and abs(result.propellant_used_kg - rec["propellant_used_kg"]) < 1e-6
            and [e["name"] for e in result.events] == rec["events"])
    out.write("replayed exactly: same events, outcome and propellant as recorded\n" if same else
              "WARNING: the replay differs from the record (different package version?)\n")
    return 0 if same else 1
