"""Golden regression flights: pinned reference results in tests/golden/, compared with physical tolerances.

    python tools/golden.py --check          fly every case, print a difference table, exit 1 on a change
    python tools/golden.py --regen          fly, print the same table against the old files, rewrite them
    python tools/golden.py --check apollo11 only some cases

Cases: the built-in ``apollo11`` and ``r695`` flights and three dispersed runs of the built-in
Apollo 11 campaign (scenario apollo11, dispersions apollo11, master seed 19, runs 0-2), each with its
full history. A reference file holds the events (every field of the summary), the touchdown summary,
the propellant used, the alarms and the history sampled every 10 s (the key columns in COLUMNS).

Tolerances, two tiers, physical units:

* strict (the platform that wrote the files: same CPU model, Python, numpy, numba, libc; stored as
  ``platform``): the closed loop is deterministic and compiled and plain-Python
  (APOLLO_DESCENT_NOJIT=1) flights were measured bit-identical, so any difference is a change:
  1e-6 m, 1e-6 m/s, 1e-6 kg, 1e-6 % of rated thrust, 1e-6 deg, 1e-9 s (TOL_STRICT).
* noise (any other platform): a different libm or compiler may change the last bit somewhere, and
  the quantisation of the loop (DECA pulses of 12.5 N, PIPA pulses of 1 cm/s, 0.1 s DAP steps)
  turns one ulp into a different trajectory within the closed loop's noise. --regen measures that
  noise for each case: the same flight with the initial mass moved by +/-1..6e-9 kg (1e-13
  relative, a few ulp) and keeps the largest difference per quantity (``envelope``); the
  tolerance is 3 x envelope + the strict value. Measured envelopes over the five cases: altitude
  up to 1.1 m, ranges 6 m, event times 1.25 s, masses 5 kg, thrust 1 % (the dispersed runs, whose
  radar noise decorrelates, are the widest).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden"

#: strict tolerance per quantity, by the suffix of its name (first match wins), physical units
TOL_BY_SUFFIX = (
    ("_m", 1e-6),  # m
    ("_mps", 1e-6),  # m/s
    ("_kg", 1e-6),  # kg
    ("_pct", 1e-6),  # % of rated thrust
    ("_deg", 1e-6),  # deg
    ("_s", 1e-9),  # s
)
TOL_EXACT = {"t": 1e-9, "phase": 0.0, "throttle_policy": 0.0, "name": None, "code": None}
NOISE_FACTOR = 3.0
PERTURBATIONS_KG = (1e-9, -2e-9, 3e-9, -4e-9, 5e-9, -6e-9)

COLUMNS = ("t", "phase", "altitude_m", "altitude_rate_mps", "downrange_m", "crossrange_m", "range_to_site_m",
           "horizontal_velocity_mps", "thrust_pct", "thrust_cmd_pct", "pitch_deg", "T_s", "mass_kg",
           "mass_est_kg", "nav_alt_err_m", "throttle_policy", "nav_altitude_m")
SAMPLE_EVERY = 10.0  # s

CAMPAIGN = {"scenario": "apollo11", "spec": "apollo11", "seed": 19}
CASES = ("apollo11", "r695", "dispersed-0", "dispersed-1", "dispersed-2")


def strict_tolerance(name: str) -> float | None:
    if name in TOL_EXACT:
        return TOL_EXACT[name]
    for suffix, tol in TOL_BY_SUFFIX:
        if name.endswith(suffix):
            return tol
    raise KeyError(f"no tolerance for {name!r}")


def platform_fingerprint() -> dict:
    """What decides bit-identity: CPU model, Python, numpy, numba, libc."""
    import platform

    import numba
    import numpy as np

    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"machine": platform.machine(), "cpu": cpu, "python": platform.python_version(),
            "numpy": np.__version__, "numba": numba.__version__, "libc": " ".join(platform.libc_ver())}


def scenario_of(case: str, dmass: float = 0.0):
    from apollo_descent import api
    from apollo_descent.sim.scenario import build_scenario

    if case.startswith("dispersed-"):
        from apollo_descent.campaign.dispersions import load_spec
        from apollo_descent.campaign.runner import scenario_for_run
        from apollo_descent.sim.scenario import read_scenario_file

        raw, src = read_scenario_file(CAMPAIGN["scenario"])
        spec = load_spec(CAMPAIGN["spec"])
        sc, _drawn, _noise = scenario_for_run(raw, src, spec.raw, CAMPAIGN["seed"], int(case.split("-")[1]))
    else:
        sc = api.load_scenario(case)
    if dmass:
        import copy

        raw = copy.deepcopy(sc.raw)
        raw.setdefault("vehicle", {})["mass"] = sc.values["vehicle"]["mass"] + dmass
        sc = build_scenario(raw, f"{case} (initial mass {dmass:+.0e} kg)")
    return sc


def fly_case(case: str, dmass: float = 0.0):
    from apollo_descent import api

    return api.fly(scenario_of(case, dmass))


def _f(x):
    if x is None:
        return None
    x = float(x)
    return None if math.isnan(x) or math.isinf(x) else x


def record(case: str, dmass: float = 0.0) -> dict:
    """The reference content of one case (plain JSON types)."""
    import numpy as np

    r = fly_case(case, dmass)
    s = r.summary
    h = r.history_arrays
    t = np.asarray(h["t"])
    picks = []
    for tk in np.arange(0.0, t[-1] + 1e-9, SAMPLE_EVERY):
        i = int(np.argmin(np.abs(t - tk)))
        if not picks or picks[-1] != i:
            picks.append(i)
    if picks[-1] != len(t) - 1:
        picks.append(len(t) - 1)
    hist = {c: [_f(np.asarray(h[c])[i]) for i in picks] for c in COLUMNS}
    return {"case": case, "outcome": s["outcome"], "events": s["events"], "touchdown": s["touchdown"],
            "propellant_used_kg": s["propellant_used_kg"], "alarms": s["alarms"], "history": hist}


def envelope(case: str, base: dict) -> dict:
    """Largest difference per quantity between ``base`` and the same flight with the initial mass
    moved by a few 1e-9 kg: the closed loop's numerical noise."""
    env: dict[str, float] = {}

    def upd(k, a, b):
        if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
            env[k] = max(env.get(k, 0.0), abs(a - b))

    for dm in PERTURBATIONS_KG:
        new = record(case, dm)
        for eo, en in zip(base["events"], new["events"], strict=False):
            for f in eo:
                upd(f, eo[f], en.get(f))
        for f, a in base["touchdown"].items():
            upd(f, a, new["touchdown"].get(f))
        upd("propellant_used_kg", base["propellant_used_kg"], new["propellant_used_kg"])
        for c in COLUMNS:
            for a, b in zip(base["history"][c], new["history"][c], strict=False):
                upd(c, a, b)
    return env


def compare(old: dict, new: dict, strict: bool = True) -> list[tuple[str, object, object, float | None]]:
    """Differences beyond tolerance: (where, old, new, tolerance). ``strict``: the platform that
    wrote ``old``; otherwise 3 x the noise envelope stored in ``old`` is allowed as well."""
    out = []
    env = old.get("envelope", {})

    def tolerance(name):
        tol = strict_tolerance(name)
        if strict or tol is None:
            return tol
        return tol + NOISE_FACTOR * env.get(name, 0.0)

    def scalar(where, name, a, b):
        tol = tolerance(name)
        if tol is None or isinstance(a, str) or isinstance(b, str):
            if a != b:
                out.append((where, a, b, None))
            return
        if a is None or b is None:
            if a is not b:
                out.append((where, a, b, tol))
            return
        if abs(a - b) > tol:
            out.append((where, a, b, tol))

    if old["outcome"] != new["outcome"]:
        out.append(("outcome", old["outcome"], new["outcome"], None))
    names_o = [e["name"] for e in old["events"]]
    names_n = [e["name"] for e in new["events"]]
    if names_o != names_n:
        out.append(("event sequence", " ".join(names_o), " ".join(names_n), None))
    for k, (eo, en) in enumerate(zip(old["events"], new["events"], strict=False)):
        for f in eo:
            if f != "name" and eo.get("name") == en.get("name"):
                scalar(f"event {k} {eo['name']}.{f}", f, eo[f], en.get(f))
    for f, a in old["touchdown"].items():
        scalar(f"touchdown.{f}", f, a, new["touchdown"].get(f))
    scalar("propellant_used_kg", "propellant_used_kg", old["propellant_used_kg"], new["propellant_used_kg"])
    if [(a["code"]) for a in old["alarms"]] != [(a["code"]) for a in new["alarms"]]:
        out.append(("alarms", old["alarms"], new["alarms"], None))
    ho, hn = old["history"], new["history"]
    if abs(len(ho["t"]) - len(hn["t"])) > (0 if strict else 1):
        out.append(("history samples", len(ho["t"]), len(hn["t"]), None))
    for c in COLUMNS:
        if not strict and c in ("phase", "throttle_policy"):
            continue  # off-platform a phase change may move across a sample; the event sequence is checked
        worst = None
        for i, (a, b) in enumerate(zip(ho.get(c, []), hn.get(c, []), strict=False)):
            tol = tolerance(c)
            if a is None or b is None:
                if a is not b:
                    worst = (i, a, b, math.inf)
                continue
            d = abs(a - b)
            if d > tol and (worst is None or d > worst[3]):
                worst = (i, a, b, d)
        if worst is not None:
            i, a, b, _d = worst
            out.append((f"history.{c} at t={ho['t'][i]:.1f} s (worst)", a, b, tolerance(c)))
    return out


def table(case: str, diffs) -> str:
    if not diffs:
        return f"{case}: no difference beyond tolerance"
    lines = [f"{case}: {len(diffs)} difference(s) beyond tolerance",
             f"  {'where':<52} {'golden':>18} {'now':>18} {'diff':>12} {'tol':>8}"]
    for where, a, b, tol in diffs:
        if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
            lines.append(f"  {where:<52} {a:>18.9g} {b:>18.9g} {b - a:>12.3g} {tol if tol is not None else '-':>8.3g}")
        else:
            lines.append(f"  {where:<52} {str(a)[:40]:>18} {str(b)[:40]:>18}")
    return "\n".join(lines)


def path_of(case: str) -> Path:
    return GOLDEN / f"{case}.json"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--check", action="store_true", help="fly the cases and show the difference from the golden files")
    g.add_argument("--regen", action="store_true", help="fly, show the difference, and rewrite the golden files")
    ap.add_argument("cases", nargs="*", help=f"cases (default all: {', '.join(CASES)})")
    a = ap.parse_args(argv)
    cases = a.cases or list(CASES)
    bad = [c for c in cases if c not in CASES]
    if bad:
        print(f"golden: unknown case {bad[0]!r}; allowed: {', '.join(CASES)}", file=sys.stderr)
        return 2
    changed = 0
    here = platform_fingerprint()
    for case in cases:
        new = record(case)
        p = path_of(case)
        if p.exists():
            old = json.loads(p.read_text())
            strict = old.get("platform") == here
            if not strict:
                print(f"{case}: written on another platform ({old.get('platform')}): noise tolerances")
            diffs = compare(old, new, strict)
            print(table(case, diffs))
        else:
            diffs = [("file", "missing", str(p.relative_to(ROOT)), None)]
            print(f"{case}: no golden file yet ({p.relative_to(ROOT)})")
        changed += bool(diffs)
        if a.regen:
            new["platform"] = here
            new["envelope"] = envelope(case, new)
            GOLDEN.mkdir(parents=True, exist_ok=True)
            p.write_text(json.dumps(new, indent=1, allow_nan=False) + "\n")
            print(f"  wrote {p.relative_to(ROOT)}")
    if a.check and changed:
        return 1
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "src"))
    sys.exit(main())
