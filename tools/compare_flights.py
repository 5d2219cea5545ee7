"""Fly reference flights with one checkout and save them; compare two saves bit for bit.

    python tools/compare_flights.py save OUT.npz [--runs 30] [--seed 11]
    python tools/compare_flights.py compare A.npz B.npz [--common]

``save`` flies the built-in scenarios ``apollo11`` and ``r695`` and the first ``--runs`` runs of
the ``apollo11`` campaign with the built-in ``apollo11`` dispersion spec (the campaign's own
inputs and noise seeds, the history at the scenario's interval, not the campaign's coarse one),
and stores, per flight, the history columns, the event table, the alarms and every finite or
NaN number of ``Result.info`` (flattened). The checkout flown is whatever ``apollo_descent`` the
interpreter imports: run it with ``PYTHONPATH=/path/to/checkout/src`` to fly another checkout
(its path is printed and saved). ``compare`` reports every key that differs (bit-level: NaN
equals NaN, -0.0 differs from 0.0 only if the bits do) and exits 1 if any does.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np


def _flatten(prefix, x, out):
    if isinstance(x, dict):
        for k, v in x.items():
            _flatten(f"{prefix}.{k}", v, out)
    elif isinstance(x, (list, tuple)):
        if all(isinstance(v, (int, float, np.floating, np.integer)) or v is None for v in x):
            out[prefix] = np.array([math.nan if v is None else float(v) for v in x])
        else:
            for i, v in enumerate(x):
                _flatten(f"{prefix}[{i}]", v, out)
    elif isinstance(x, str):
        out[prefix] = np.array([x])
    elif x is None:
        out[prefix] = np.array([math.nan])
    else:
        out[prefix] = np.array([float(x)])


def flight_arrays(tag, r) -> dict:
    out = {}
    for name, col in r.history_arrays.items():
        out[f"{tag}/hist/{name}"] = np.asarray(col)
    names = np.array([e["name"] for e in r.events])
    out[f"{tag}/events/name"] = names
    for f in ("t", "altitude_m", "altitude_rate_mps", "horizontal_velocity_mps", "range_to_site_m", "mass_kg",
              "thrust_pct", "detail", "detail2"):
        out[f"{tag}/events/{f}"] = np.array([float(e[f]) for e in r.events])
    out[f"{tag}/alarms/code"] = np.array([a["code"] for a in r.alarms])
    out[f"{tag}/alarms/t"] = np.array([float(a["t"]) for a in r.alarms])
    out[f"{tag}/outcome"] = np.array([r.outcome])
    info = {}
    _flatten("info", r.info, info)
    _flatten("touchdown", r.touchdown, info)
    info["propellant_used_kg"] = np.array([float(r.propellant_used_kg)])
    for k, v in info.items():
        out[f"{tag}/{k}"] = v
    return out


def save(path, runs, seed, scenarios=("apollo11", "r695")):
    import apollo_descent
    from apollo_descent import api
    from apollo_descent.campaign.dispersions import load_spec
    from apollo_descent.campaign.runner import scenario_for_run
    from apollo_descent.sim.run import fly_scenario
    from apollo_descent.sim.scenario import read_scenario_file

    print(f"flying with {apollo_descent.__file__}", file=sys.stderr)
    out = {"checkout": np.array([apollo_descent.__file__])}
    for name in scenarios:
        out.update(flight_arrays(name, fly_scenario(api.load_scenario(name))))
    raw, src = read_scenario_file("apollo11")
    sp = load_spec("apollo11")
    for i in range(runs):
        sc, _drawn, _noise = scenario_for_run(raw, src, sp.raw, seed, i)
        out.update(flight_arrays(f"run{i:03d}", fly_scenario(sc)))
    np.savez_compressed(path, **out)
    print(f"saved {len(out)} arrays ({len(scenarios) + runs} flights) to {path}", file=sys.stderr)


def _same(a, b) -> bool:
    if a.dtype.kind in "US" or b.dtype.kind in "US":
        return a.shape == b.shape and bool(np.all(a == b))
    if a.shape != b.shape:
        return False
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    return bool(np.array_equal(a.view(np.uint64), b.view(np.uint64)))


def compare(pa, pb, common=False) -> int:
    a_npz, b_npz = np.load(pa), np.load(pb)
    ka, kb = set(a_npz.files) - {"checkout"}, set(b_npz.files) - {"checkout"}
    if common:  # only the flights both saves have
        fa, fb = {k.split("/")[0] for k in ka}, {k.split("/")[0] for k in kb}
        ka = {k for k in ka if k.split("/")[0] in fb}
        kb = {k for k in kb if k.split("/")[0] in fa}
    bad = 0
    for k in sorted(ka ^ kb):
        print(f"only in {'A' if k in ka else 'B'}: {k}")
        bad += 1
    flights = sorted({k.split("/")[0] for k in ka & kb})
    for k in sorted(ka & kb):
        a, b = a_npz[k], b_npz[k]
        if not _same(a, b):
            bad += 1
            if a.shape == b.shape and a.dtype.kind == "f":
                d = np.nanmax(np.abs(a - b)) if a.size else 0.0
                print(f"differs: {k} (max |a-b| {d:.3g})")
            else:
                print(f"differs: {k} (shapes {a.shape} vs {b.shape})")
    print(f"{len(flights)} flights, {len(ka & kb)} arrays compared: "
          + ("BIT-IDENTICAL" if bad == 0 else f"{bad} differ"))
    return 1 if bad else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("save")
    s.add_argument("out")
    s.add_argument("--runs", type=int, default=30)
    s.add_argument("--seed", type=int, default=11)
    s.add_argument("--scenarios", default="apollo11,r695", help="comma-separated built-in scenarios")
    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    c.add_argument("--common", action="store_true", help="compare only the flights both saves hold")
    args = ap.parse_args(argv)
    if args.cmd == "save":
        save(args.out, args.runs, args.seed, tuple(x for x in args.scenarios.split(",") if x))
        return 0
    return compare(args.a, args.b, args.common)


if __name__ == "__main__":
    sys.exit(main())
