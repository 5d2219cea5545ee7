"""Warm wall time of one full nominal descent (P63 keyed to touchdown, all rates), and the
first-compile (or cache-load) time.

Usage: python benchmarks/fly.py [SCENARIO] [N] [--against CHECKOUT] [--rounds R]

With ``--against /path/to/other/checkout`` the same scenario is flown by this checkout and the
other one (its ``src/`` first on PYTHONPATH, with this interpreter), each in its own process,
alternately for R rounds of N descents; the medians of the rounds and their ratio (this / other)
are printed, so both are measured under the same machine load.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]

_WORKER = r"""
import json, sys, time
import numpy as np
from apollo_descent import api
from apollo_descent.sim import run
sc = api.load_scenario(sys.argv[1])
t0 = time.perf_counter(); run.fly_scenario(sc); first = time.perf_counter() - t0
print(json.dumps({"ready": first, "file": api.__file__}), flush=True)
for line in sys.stdin:
    n = int(line)
    ts = []
    for _ in range(n):
        t = time.perf_counter(); run.fly_scenario(sc); ts.append(time.perf_counter() - t)
    print(json.dumps({"median_ms": float(np.median(ts)) * 1e3, "min_ms": float(np.min(ts)) * 1e3}), flush=True)
"""


def warm_ms(fly, sc, n) -> np.ndarray:
    """Wall times (ms) of n calls of fly(sc)."""
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fly(sc)
        times.append(time.perf_counter() - t)
    return np.array(times) * 1e3


def _worker(checkout: Path, scenario: str) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(checkout / "src"))
    return subprocess.Popen([sys.executable, "-c", _WORKER, scenario], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, env=env, cwd=str(checkout))


def against(name: str, n: int, other: Path, rounds: int) -> None:
    """This checkout and ``other`` alternately, the same scenario, medians of rounds of n flights."""
    procs = {"this": _worker(HERE, name), "other": _worker(other, name)}
    for label, p in procs.items():
        info = json.loads(p.stdout.readline())
        print(f"{label:5s}: {info['file']} (first call {info['ready']:.2f} s)")
    med: dict[str, list[float]] = {"this": [], "other": []}
    for r in range(rounds):
        order = ("this", "other") if r % 2 == 0 else ("other", "this")
        for label in order:
            p = procs[label]
            p.stdin.write(f"{n}\n")
            p.stdin.flush()
            med[label].append(json.loads(p.stdout.readline())["median_ms"])
    for p in procs.values():
        p.stdin.close()
        p.wait()
    a, b = float(np.median(med["this"])), float(np.median(med["other"]))
    print(f"scenario {name}: {rounds} alternating rounds of {n} warm descents")
    for label, v in (("this ", a), ("other", b)):
        rounds_s = ", ".join(f"{x:.2f}" for x in med[label.strip()])
        print(f"{label} checkout: median of round medians {v:.3f} ms  (rounds: {rounds_s})")
    print(f"ratio this/other: {a / b:.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default="apollo11")
    ap.add_argument("n", nargs="?", type=int, default=20)
    ap.add_argument("--against", type=Path, help="another checkout to fly alternately in the same run")
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args()
    name, n = args.scenario, args.n
    if args.against is not None:
        against(name, n, args.against.resolve(), args.rounds)
        return
    t0 = time.perf_counter()
    from apollo_descent import api
    from apollo_descent.sim import run

    sc = api.load_scenario(name)
    r = run.fly_scenario(sc)
    first = time.perf_counter() - t0
    times = warm_ms(run.fly_scenario, sc, n)
    print(f"scenario {name}: outcome {r.outcome}, flight {r.info['flight_time_s']:.1f} s")
    print(f"first call (compile or cache load, incl. imports): {first:.2f} s")
    print(f"warm full descent: median {np.median(times):.2f} ms, min {times.min():.2f} ms over {n} runs")
    # the landing radar and its incorporation: the same flight with the radar off
    sc_off = api.load_scenario(name, ["radar.enabled=false"])
    run.fly_scenario(sc_off)
    off = warm_ms(run.fly_scenario, sc_off, n)
    print(f"warm full descent with the radar off: median {np.median(off):.2f} ms "
          f"(radar and navigation add {100 * (np.median(times) / np.median(off) - 1):.0f} %)")


if __name__ == "__main__":
    main()
