"""Cold compile of the closed loop: the first flight with an empty compile cache.

Usage: python benchmarks/cold.py [--against CHECKOUT] [--repeat R] [--scenario NAME] [--lanes 1,2]
                                 [--first-fly]

Each measurement is a fresh process with ``APOLLO_DESCENT_CACHE`` set to a new empty directory:
it times the package import, the first ``fly_scenario`` (numba compiles every kernel of the
loop and writes the cache) and a second one (warm), and prints the compile time (first minus
warm). With ``--against`` the other checkout (its ``src/`` first on PYTHONPATH, this interpreter)
is measured alternately with this one, so both see the same machine load. ``--lanes 1,2`` measures
this checkout once per lane count (``APOLLO_DESCENT_COMPILE_LANES``, jit_lanes.py: 1 is numba's own
serial compile, the default is one lane per core) and prints what the parallel compile reported.

``--first-fly`` measures what a new user waits for instead (issue 20, "first start"): the wall time
of the command ``apollo-descent fly SCENARIO`` on an empty cache, as the README runs it (this
version flies it as plain Python and builds the compiled code in the background, jit.py), then
how long the background build takes to fill the cache, and the next ``fly`` (compiled, warm).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]

_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from apollo_descent import api
from apollo_descent.sim import run
sc = api.load_scenario(sys.argv[1])
t1 = time.perf_counter(); run.fly_scenario(sc); t2 = time.perf_counter(); run.fly_scenario(sc); t3 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "first": t2 - t1, "warm": t3 - t2}))
"""


def measure(checkout: Path, scenario: str, lanes: str | None = None) -> dict:
    with tempfile.TemporaryDirectory(prefix="apollo-cold-") as d:
        env = dict(os.environ, PYTHONPATH=str(checkout / "src"), APOLLO_DESCENT_CACHE=d)
        env.pop("NUMBA_CACHE_DIR", None)
        env.pop("APOLLO_DESCENT_COMPILE_LANES", None)
        if lanes is not None:
            env["APOLLO_DESCENT_COMPILE_LANES"] = lanes
        out = subprocess.run([sys.executable, "-c", _CHILD, scenario], env=env, cwd=str(checkout),
                             capture_output=True, text=True, check=True)
        m = json.loads(out.stdout.strip().splitlines()[-1])
        reports = list(Path(d).rglob("compile-lanes.json"))
        m["lanes"] = json.loads(reports[0].read_text()) if reports else None
    return m


def first_fly(checkout: Path, scenario: str) -> dict:
    """Wall times of the first and second ``fly`` commands on an empty cache and of the background
    build between them (None for a checkout that builds none)."""
    import time

    with tempfile.TemporaryDirectory(prefix="apollo-first-") as d:
        env = dict(os.environ, PYTHONPATH=str(checkout / "src"), APOLLO_DESCENT_CACHE=d)
        for k in ("NUMBA_CACHE_DIR", "APOLLO_DESCENT_JIT", "APOLLO_DESCENT_NOJIT"):
            env.pop(k, None)
        cmd = [sys.executable, "-c", "import sys; from apollo_descent.cli import main; sys.exit(main())", "fly",
               scenario]
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, cwd=str(checkout), capture_output=True, text=True, check=True)
        first = time.perf_counter() - t0
        locks = list(Path(d).rglob("building.pid"))
        build = None
        if locks:
            while any(p.exists() for p in locks):
                time.sleep(0.2)
            build = time.perf_counter() - t0
        t1 = time.perf_counter()
        subprocess.run(cmd, env=env, cwd=str(checkout), capture_output=True, text=True, check=True)
        second = time.perf_counter() - t1
    return {"first": first, "build": build, "second": second}


def main_first_fly(args, which) -> None:
    for label, path in which:
        m = first_fly(path, args.scenario)
        build = f"background build done {m['build']:.1f} s after the start" if m["build"] else "no background build"
        print(f"{label:5s} ({path}): first 'fly {args.scenario}' {m['first']:.2f} s wall; {build}; "
              f"next fly {m['second']:.2f} s", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", type=Path)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--scenario", default="apollo11")
    ap.add_argument("--first-fly", action="store_true", help="time the first fly command instead (see above)")
    ap.add_argument("--lanes", help="comma-separated lane counts to measure this checkout with (e.g. 1,2)")
    args = ap.parse_args()
    which = [("this", HERE, None)]
    if args.lanes:
        which = [(f"lanes={n}", HERE, n.strip()) for n in args.lanes.split(",")]
    which += [("other", args.against.resolve(), None)] if args.against else []
    if args.first_fly:
        main_first_fly(args, [(label, path) for label, path, _ in which])
        return
    res: dict[str, list[float]] = {label: [] for label, _, _ in which}
    for r in range(args.repeat):
        for label, path, lanes in (which if r % 2 == 0 else which[::-1]):
            m = measure(path, args.scenario, lanes)
            res[label].append(m["first"] - m["warm"])
            rep = m["lanes"]
            how = (f"; {rep['lanes']} lanes ({rep['units']} units) {rep['lanes_s']:.1f} s, then fly_kernel "
                   f"{rep['total_s'] - rep['lanes_s']:.1f} s, stale {len(rep['stale'])}" if rep else "; one process")
            print(f"{label:5s} ({path}): import {m['import']:.2f} s, first flight {m['first']:.2f} s, "
                  f"warm {m['warm'] * 1e3:.1f} ms -> compile {m['first'] - m['warm']:.1f} s{how}", flush=True)
    for label, v in res.items():
        print(f"{label}: cold compile median {np.median(v):.1f} s over {len(v)}")
    labels = list(res)
    if len(labels) > 1:
        a, b = labels[0], labels[-1]
        print(f"ratio {a}/{b}: {np.median(res[a]) / np.median(res[b]):.2f}")


if __name__ == "__main__":
    main()
