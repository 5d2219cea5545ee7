"""Warm wall time of one full nominal descent (P63 keyed to touchdown, all rates), and the
first-compile (or cache-load) time. Usage: python benchmarks/fly.py [SCENARIO] [N]"""

from __future__ import annotations

import sys
import time

import numpy as np


def warm_ms(fly, sc, n) -> np.ndarray:
    """Wall times (ms) of n calls of fly(sc)."""
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fly(sc)
        times.append(time.perf_counter() - t)
    return np.array(times) * 1e3


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "apollo11"
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 20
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
