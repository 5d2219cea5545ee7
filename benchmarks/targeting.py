"""Warm wall time of a full ground targeting run (Fig 21 sweep + Fig 22 iterated with the descent
simulation + the K_X, K_Y, K_V fit + the final flight). Usage: python benchmarks/targeting.py [SET] [N]"""

from __future__ import annotations

import sys
import time

import numpy as np


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "r695"
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    from apollo_descent import api

    t0 = time.perf_counter()
    res = api.target(name)
    first = time.perf_counter() - t0
    times = []
    for _ in range(n):
        t = time.perf_counter()
        api.target(name)
        times.append(time.perf_counter() - t)
    times = np.array(times)
    sims = len(res.iterations) + res.coefficients.get("runs", 0) + 1
    print(f"constraint set {name}: converged {res.converged} in {len(res.iterations)} braking simulations, "
          f"{sims} descents flown in all")
    print(f"first run (incl. compile or cache load): {first:.2f} s")
    print(f"warm full targeting run: median {np.median(times):.2f} s, min {times.min():.2f} s over {n} runs")
    t = time.perf_counter()
    api.target(name, fit_coefficients=False)
    print(f"without the K_X/K_Y/K_V fit: {time.perf_counter() - t:.2f} s")


if __name__ == "__main__":
    main()
