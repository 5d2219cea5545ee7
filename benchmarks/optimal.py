"""Solve times of the fuel-optimal descent (study/optimal.py): the standard case (r695, P64 terminus,
R-695's throttling constraint, central gravity, 150 intervals) repeated, then every constraint set at
both terminals, and the node count's effect on the standard case.

Usage: python benchmarks/optimal.py [SCENARIO] [REPEATS]

Times are wall seconds of optimal_descent (cvxpy problem building + Clarabel + the final-time search
and the linearisation iterations), cvxpy's one-off import excluded.
"""

from __future__ import annotations

import sys
import time

import numpy as np


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "r695"
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    from apollo_descent import api
    from apollo_descent.study import optimal as opt_mod

    t = time.perf_counter()
    import cvxpy  # noqa: F401

    print(f"import cvxpy: {time.perf_counter() - t:.2f} s (once per process, not in the times below)")
    r = api.fly(name, ["radar.enabled=false"])
    times = []
    for _ in range(n):
        (row,) = opt_mod.compare_with_flight(r, "p64", ["apollo"], include_uniform=False)
        times.append(row["solve_time_s"])
    times = np.array(times)
    print(f"standard case ({name}, P64 terminus, apollo, central, 150 intervals): median {np.median(times):.2f} s, "
          f"min {times.min():.2f} s over {n} runs; {row['n_socp']} SOCPs; flown - optimal "
          f"{row['difference_kg']:.1f} kg")
    for nodes in (75, 300):
        (row,) = opt_mod.compare_with_flight(r, "p64", ["apollo"], include_uniform=False, nodes=nodes)
        print(f"  {nodes:3d} intervals: {row['solve_time_s']:.2f} s, {row['n_socp']} SOCPs, flown - optimal "
              f"{row['difference_kg']:.2f} kg, propagated terminal miss {row['terminal_miss_m']:.1f} m")
    for term in ("p64", "touchdown"):
        for row in opt_mod.compare_with_flight(r, term):
            print(f"{term:9s} {row['constraint_set']:13s} {row['gravity']:7s} {row['solve_time_s']:6.2f} s "
                  f"{row['n_socp']:3d} SOCPs  optimal {row['optimal_kg']:7.1f} kg  flown - optimal "
                  f"{row['difference_kg']:+8.1f} kg")


if __name__ == "__main__":
    main()
