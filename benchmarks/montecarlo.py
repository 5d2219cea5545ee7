"""Dispersed full closed-loop descents per second (built-in apollo11 scenario and dispersions),
with 1 worker and with all cores, and the scaling efficiency. Usage: python benchmarks/montecarlo.py [RUNS]"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 400
    from apollo_descent import api

    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as d:
        api.monte_carlo(Path(d) / "warm", runs=4, workers=1)  # compile / load the cache once
        one = api.monte_carlo(Path(d) / "w1", runs=runs, workers=1, batch_size=25)
        many = api.monte_carlo(Path(d) / "wn", runs=runs, workers=cores, batch_size=25)
    eff = many["rate"] / (cores * one["rate"])
    print(f"{runs} dispersed descents (apollo11 scenario, apollo11 dispersions, radar on)")
    print(f"1 worker: {one['rate']:.1f} descents/s")
    print(f"{cores} workers: {many['rate']:.1f} descents/s (scaling efficiency {100 * eff:.0f} %)")


if __name__ == "__main__":
    main()
