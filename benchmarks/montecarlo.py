"""Dispersed full closed-loop descents per second (built-in apollo11 scenario and dispersions, radar
on): the compiled batches (campaign/batch.py, the default) against the per-run path they replaced
(``engine="per_run"``: a scenario built, flown and made a Result for every run), with 1 worker and
with all cores, alternately in one run of this script; and a bare warm descent for the cost per
descent (the campaign's goal: within 10 % of it).

Each configuration runs REPEATS times, old and new alternating (a shared machine is noisy); medians
are reported with the range. Usage: python benchmarks/montecarlo.py [RUNS] [REPEATS] [--threads]
(defaults 2000 and 3). ``--threads`` also flies the batches of one process on numba threads
(``fly_batch(parallel=True)``, all cores) for comparison with worker processes.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path


def _campaign(root: Path, tag: str, runs: int, workers: int, engine: str) -> tuple[float, float]:
    """(descents/s of flying, this process's CPU ms per descent: with 1 worker all flights run here)."""
    from apollo_descent.campaign.dispersions import load_spec
    from apollo_descent.campaign.runner import CampaignConfig, run_campaign
    from apollo_descent.sim.scenario import read_scenario_file

    raw, src = read_scenario_file("apollo11")
    spec = load_spec("apollo11")
    cfg = CampaignConfig(raw, src, spec.raw, spec.source, 0, runs)
    c = time.process_time()
    res = run_campaign(root / tag, cfg, workers=workers, batch_size=25, engine=engine)
    return res["rate"], 1e3 * (time.process_time() - c) / runs


def _bare_ms(n: int) -> tuple[float, float, float]:
    """Median warm wall time (ms) of one descent: as benchmarks/fly.py flies it, and with the campaign's
    coarse history (sim.history_interval = 10 s); and the mean CPU time (ms) of the latter."""
    import numpy as np

    from apollo_descent import api
    from apollo_descent.sim.run import fly_scenario

    out = []
    for sets in ([], ["sim.history_interval=10"]):
        sc = api.load_scenario("apollo11", sets)
        fly_scenario(sc)
        ts = []
        c = time.process_time()
        for _ in range(n):
            t = time.perf_counter()
            fly_scenario(sc)
            ts.append(time.perf_counter() - t)
        cpu = 1e3 * (time.process_time() - c) / n
        out.append(float(np.median(ts)) * 1e3)
    return out[0], out[1], cpu


def _threads_rate(runs: int) -> float:
    from apollo_descent.campaign.batch import fly_batch
    from apollo_descent.campaign.dispersions import load_spec
    from apollo_descent.campaign.runner import CAMPAIGN_HISTORY_INTERVAL
    from apollo_descent.sim.scenario import read_scenario_file

    raw, src = read_scenario_file("apollo11")
    spec = load_spec("apollo11").raw
    fly_batch(raw, src, spec, 0, [0, 1], CAMPAIGN_HISTORY_INTERVAL, parallel=True)  # compile
    t = time.perf_counter()
    for k in range(0, runs, 250):
        fly_batch(raw, src, spec, 0, list(range(k, min(runs, k + 250))), CAMPAIGN_HISTORY_INTERVAL, parallel=True)
    return runs / (time.perf_counter() - t)


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    runs = int(args[0]) if args else 2000
    repeats = int(args[1]) if len(args) > 1 else 3
    cores = os.cpu_count() or 1
    rates: dict[tuple[str, int], list[float]] = {}
    cpu: dict[str, list[float]] = {}
    bare: list[tuple[float, float, float]] = []
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        for engine in ("per_run", "batch"):  # compile / load the cache once
            _campaign(root, f"warm-{engine}", 4, 1, engine)
        for r in range(repeats):
            bare.append(_bare_ms(50))
            for workers in (1, cores):
                order = ("per_run", "batch") if r % 2 == 0 else ("batch", "per_run")
                for engine in order:
                    rate, cpu_ms = _campaign(root, f"{engine}-{workers}-{r}", runs, workers, engine)
                    rates.setdefault((engine, workers), []).append(rate)
                    if workers == 1:
                        cpu.setdefault(engine, []).append(cpu_ms)
    med = {k: statistics.median(v) for k, v in rates.items()}
    print(f"{runs} dispersed descents per campaign (apollo11 scenario, apollo11 dispersions, radar on), batches "
          f"of 25, {repeats} campaigns per configuration, per-run path and compiled batches alternating; medians "
          "(range)")
    for workers in (1, cores):
        for engine, label in (("per_run", "per-run path (before)"), ("batch", "compiled batches     ")):
            v, m = rates[(engine, workers)], med[(engine, workers)]
            print(f"{workers} worker(s), {label}: {m:7.1f} descents/s ({min(v):.1f}-{max(v):.1f}), "
                  f"{1e3 * workers / m:.2f} ms per descent per worker")
        print(f"  speed-up with {workers} worker(s): {med[('batch', workers)] / med[('per_run', workers)]:.2f}x")
    for engine in ("per_run", "batch"):
        eff = med[(engine, cores)] / (cores * med[(engine, 1)])
        print(f"scaling 1 -> {cores} workers, {engine}: {100 * eff:.0f} %")
    b_default = statistics.median(b[0] for b in bare)
    b_coarse = statistics.median(b[1] for b in bare)
    b_cpu = statistics.median(b[2] for b in bare)
    per = 1e3 / med[("batch", 1)]
    c_new, c_old = statistics.median(cpu["batch"]), statistics.median(cpu["per_run"])
    print(f"bare warm descent (fly_scenario, measured between the campaigns): {b_default:.2f} ms as benchmarks/fly.py "
          f"flies it, {b_coarse:.2f} ms with the campaign's 10 s history")
    print(f"compiled-batch campaign, 1 worker: {per:.2f} ms per descent = {100 * (per / b_coarse - 1):+.1f} % over the "
          f"bare descent with the same history ({100 * (per / b_default - 1):+.1f} % over the fly.py descent)")
    print(f"CPU time per descent (1 worker, less sensitive to a loaded machine): bare {b_cpu:.2f} ms, compiled "
          f"batches {c_new:.2f} ms ({100 * (c_new / b_cpu - 1):+.1f} %), per-run path {c_old:.2f} ms "
          f"({100 * (c_old / b_cpu - 1):+.1f} %); batches/per-run {c_new / c_old:.2f}")
    if "--threads" in sys.argv:
        tr = _threads_rate(runs)
        print(f"one process, numba threads over the runs (fly_batch parallel=True, {cores} cores): {tr:.1f} "
              f"descents/s ({tr / med[('batch', cores)]:.2f}x the {cores} worker processes)")


if __name__ == "__main__":
    main()
