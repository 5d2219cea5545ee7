"""Dispersed full closed-loop descents per second (built-in apollo11 scenario and dispersions, radar
on), with 1 worker and with all cores, and the scaling efficiency from 1 worker to all of them.

Each configuration runs REPEATS times (a shared machine is noisy); the median rate is reported with
the range. Usage: python benchmarks/montecarlo.py [RUNS] [REPEATS]   (defaults 2000 and 3)
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
from pathlib import Path


def _rates(api, root: Path, tag: str, runs: int, workers: int, repeats: int) -> list[float]:
    out = []
    for r in range(repeats):
        res = api.monte_carlo(root / f"{tag}{r}", runs=runs, workers=workers, batch_size=25)
        out.append((res["rate"], res["new"] / res["seconds"], res["startup_seconds"]))
    return out


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    from apollo_descent import api

    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        api.monte_carlo(root / "warm", runs=4, workers=1)  # compile / load the cache once
        one = _rates(api, root, "w1-", runs, 1, repeats)
        many = _rates(api, root, "wn-", runs, cores, repeats)
    m1, mn = (statistics.median(r for r, _, _ in x) for x in (one, many))
    w1, wn = (statistics.median(w for _, w, _ in x) for x in (one, many))
    s1, sn = (statistics.median(s for _, _, s in x) for x in (one, many))
    eff = mn / (cores * m1)
    print(f"{runs} dispersed descents per campaign (apollo11 scenario, apollo11 dispersions, radar on), "
          f"{repeats} campaigns each, batches of 25; medians (range)")
    print(f"1 worker:  {m1:6.1f} descents/s ({min(r for r, _, _ in one):.1f}-{max(r for r, _, _ in one):.1f}), "
          f"{1e3 / m1:.2f} ms per descent")
    print(f"{cores} workers: {mn:6.1f} descents/s ({min(r for r, _, _ in many):.1f}-{max(r for r, _, _ in many):.1f})")
    print(f"scaling efficiency 1 -> {cores} workers: {100 * eff:.0f} %")
    print(f"start-up (warm-up flight, pool start) not counted above: {1e3 * s1:.0f} ms with 1 worker, "
          f"{1e3 * sn:.0f} ms with {cores}; counting it, {w1:.1f} and {wn:.1f} descents/s")

if __name__ == "__main__":
    main()
