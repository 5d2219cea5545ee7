"""Dispersed full closed-loop descents per second (built-in apollo11 scenario and dispersions, radar
on), and where a campaign descent's time goes beyond the bare warm descent.

Parts, all in one run of this script (a shared machine is noisy: compare figures of one run only):

1. **Breakdown** (this process, pinned to one core): the steps of a compiled batch per descent
   (draws and packing, the compiled flight, rows from the arrays, the pyarrow table, the Parquet
   write) against the bare warm descent: ``sim.loop.fly_kernel`` called directly on the same runs'
   packed inputs, the kernel of ``run.fly_scenario`` without its packing and Result.
2. **One worker** (pinned to one core): whole campaigns (``run_campaign``, part files written)
   with the compiled batches, the per-run path (``engine="per_run"``) and, with ``--base DIR``, the
   campaign code of another checkout (its own ``.venv``, e.g. /work/base = 0bceb54), alternating,
   REPEATS each; medians with the range.
3. **All cores**: worker processes (the default), numba threads in one process
   (``engine="threads"``) and, with ``--dask``, a ``dask.distributed.LocalCluster`` with one worker
   process per core and one batch per task; the scaling efficiency of each against one worker.

Usage: python benchmarks/montecarlo.py [RUNS] [REPEATS] [--batch N] [--base DIR] [--dask]
(defaults 1000 runs, 3 repeats, batches of 100). The checkout given by ``--base`` keeps its compiled code
in its own subdirectory of APOLLO_DESCENT_CACHE (named after the hash of its sources).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: what a --base checkout runs: one campaign, its flying rate printed as JSON (its own runner)
_BASE_SNIPPET = """
import json, sys, time
from apollo_descent import api
api.monte_carlo(sys.argv[1] + "-warm", runs=2, workers=1)  # load its compiled code
import resource
def cpu():
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + ch.ru_utime + ch.ru_stime
c = cpu()
res = api.monte_carlo(sys.argv[1], runs=int(sys.argv[2]), workers=int(sys.argv[3]), batch_size=int(sys.argv[4]))
print(json.dumps({"rate": res["rate"], "cpu": cpu() - c}))
"""


def _cpu(extra=()) -> float:
    """CPU seconds of this process, its finished children (a campaign's worker pool, once shut down) and the
    processes ``extra`` (psutil.Process: a Dask cluster's workers)."""
    import resource

    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = time.process_time() + ch.ru_utime + ch.ru_stime
    for p in extra:
        t = p.cpu_times()
        out += t.user + t.system
    return out


def _arg(name: str, default):
    if name in sys.argv:
        return type(default)(sys.argv[sys.argv.index(name) + 1])
    return default


def _config(runs: int):
    from apollo_descent.campaign.dispersions import load_spec
    from apollo_descent.campaign.runner import CampaignConfig
    from apollo_descent.sim.scenario import read_scenario_file

    raw, src = read_scenario_file("apollo11")
    spec = load_spec("apollo11")
    return CampaignConfig(raw, src, spec.raw, spec.source, 0, runs)


def _campaign(root: Path, tag: str, runs: int, workers: int, engine: str, batch: int, scheduler=None, extra=()):
    """(descents per second of flying (from the first flight: start-up and compiling excluded), CPU seconds per
    descent of this process, its worker pool and the processes ``extra``)."""
    from apollo_descent.campaign.runner import run_campaign

    c = _cpu(extra)
    res = run_campaign(root / tag, _config(runs), workers=workers, batch_size=batch, engine=engine,
                       scheduler=scheduler)
    return res["rate"], (_cpu(extra) - c) / runs


#: the machine's own ceiling (part 3): warm descents in one process, started at a given wall-clock time
_CEILING = r"""
import sys, time
from apollo_descent import api
from apollo_descent.sim import run
sc = api.load_scenario("apollo11")
for _ in range(20):
    run.fly_scenario(sc)
start, n = float(sys.argv[1]), int(sys.argv[2])
while time.time() < start:
    time.sleep(0.005)
t = time.perf_counter()
for _ in range(n):
    run.fly_scenario(sc)
print(n / (time.perf_counter() - t))
"""


def ceiling(procs: int, n: int = 400) -> float:
    """Descents/s of ``procs`` independent processes flying warm descents at the same time (no pool,
    no transfers, no files), summed: what the cores give the bare kernel together."""
    start = time.time() + 4.0
    ps = [subprocess.Popen([sys.executable, "-c", _CEILING, str(start), str(n)], stdout=subprocess.PIPE, text=True)
          for _ in range(procs)]
    return sum(float(p.communicate()[0].strip().splitlines()[-1]) for p in ps)


def _base_campaign(base: Path, root: Path, tag: str, runs: int, workers: int, batch: int):
    env = dict(os.environ)
    env.pop("NUMBA_CACHE_DIR", None)  # its compiled code: APOLLO_DESCENT_CACHE/<hash of its own sources>
    out = subprocess.run([str(base / ".venv" / "bin" / "python"), "-c", _BASE_SNIPPET, str(root / tag), str(runs),
                          str(workers), str(batch)], cwd=str(base), env=env, capture_output=True, text=True, check=True)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    return res["rate"], res["cpu"] / runs


def breakdown(runs: int, batch: int, every: int = 1) -> dict:
    """Seconds per descent of each step of compiled batches of ``batch`` runs (every ``every``-th of the runs
    0..runs-1: a sample of a campaign's runs), and of the bare kernel on the same runs (this process; pin it
    to one core)."""
    import numpy as np

    from apollo_descent.campaign import batch as B  # noqa: N812
    from apollo_descent.campaign.runner import CAMPAIGN_HISTORY_INTERVAL, write_batch
    from apollo_descent.lgc.interface import new_io
    from apollo_descent.lgc.memory import new_state
    from apollo_descent.sim import loop as L  # noqa: N812
    from apollo_descent.sim import outputs as O  # noqa: N812
    from apollo_descent.sim.run import ALARM_ROWS, EVENT_ROWS

    cfg = _config(runs)
    args = (cfg.scenario_raw, cfg.scenario_source, cfg.spec_raw, cfg.seed)
    B.fly_batch(*args, [0, 1], CAMPAIGN_HISTORY_INTERVAL)  # warm
    t: dict = {}
    write = 0.0
    bare = bare_cpu = 0.0
    n_bare = 0
    with tempfile.TemporaryDirectory() as d:
        sample = list(range(0, runs, every))
        for k in range(0, len(sample), batch):
            ids = sample[k:k + batch]
            table = B.fly_batch(*args, ids, CAMPAIGN_HISTORY_INTERVAL, timings=t)
            w = time.perf_counter()
            write_batch(Path(d), table)
            write += time.perf_counter() - w
            # the bare kernel on the same runs: packed inputs ready, output arrays allocated outside the clock
            _, _, inputs = B.prepare_batch(*args, ids, CAMPAIGN_HISTORY_INTERVAL)
            for inp in inputs:
                if isinstance(inp, str):
                    continue
                (K, P, RDR, PAD, FL, CREW, TERR), nh = inp
                rec = L.Recording(np.full((nh, O.H_NCOL), np.nan), np.full((EVENT_ROWS, O.EV_NCOL), np.nan),
                                  np.full((ALARM_ROWS, 2), np.nan), np.full(O.I_N, np.nan),
                                  np.full((0, O.G_NCOL), np.nan))
                io, st = new_io(), new_state()
                c, cc = time.perf_counter(), time.process_time()
                L.fly_kernel(K, P, RDR, PAD, FL, CREW, TERR, rec, io, st, L.new_work(CREW))
                bare += time.perf_counter() - c
                bare_cpu += time.process_time() - cc
                n_bare += 1
    t["write"] = write
    per = {k: v / len(sample) for k, v in t.items()}
    per["bare"] = bare / max(n_bare, 1)
    per["bare_cpu"] = bare_cpu / max(n_bare, 1)
    return per


def main() -> None:
    args = [a for i, a in enumerate(sys.argv[1:], 1) if not a.startswith("--") and not sys.argv[i - 1].startswith("--")]
    runs = int(args[0]) if args else 1000
    repeats = int(args[1]) if len(args) > 1 else 3
    batch = _arg("--batch", 100)
    base = Path(_arg("--base", "")) if "--base" in sys.argv else None
    cores = os.cpu_count() or 1
    everywhere = os.sched_getaffinity(0)
    one = {max(everywhere)}
    print(f"machine: {os.uname().machine}, {cores} cores, load average {os.getloadavg()[0]:.1f} at the start; {runs} "
          f"dispersed descents per campaign (apollo11 scenario and dispersions, radar on), batches of {batch}, "
          f"{repeats} campaigns per configuration, medians (range)")
    rates: dict[str, list[float]] = {}
    cpu: dict[str, list[float]] = {}
    parts: list[dict] = []
    # numba's thread pool (engine "threads") is started here, on all cores: started later, while parts
    # 1 and 2 pin this process to one core, its threads kept that one core in part 3 (measured: 470
    # descents/s on 2 cores, the one-worker rate; a process never pinned: 830/s)
    import numba

    numba.get_num_threads()
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        os.sched_setaffinity(0, one)
        engines = ["per_run", "batch"] + (["base"] if base else [])
        for e in ("per_run", "batch"):  # compile / load the caches once
            _campaign(root, f"warm-{e}", 4, 1, e, batch)
        if base:
            _base_campaign(base, root, "warm-base", 4, 1, batch)
        # 1 and 2: one worker, pinned; the breakdown (with the bare kernel) between the campaigns
        for r in range(repeats):
            parts.append(breakdown(runs, batch, max(1, runs // 300)))
            for e in (engines if r % 2 == 0 else engines[::-1]):
                tag = f"{e}-1-{r}"
                rate, c = (_base_campaign(base, root, tag, runs, 1, batch) if e == "base"
                           else _campaign(root, tag, runs, 1, e, batch))
                rates.setdefault(f"{e}@1", []).append(rate)
                cpu.setdefault(e, []).append(c)
        os.sched_setaffinity(0, everywhere)
        # 3. all cores: the machine's ceiling and the local engines, then Dask (its idle cluster, alive
        # during the others, slowed the bare descent by about a quarter)
        multi = ["batch", "threads"] + (["base"] if base else [])
        ceil: dict[int, list[float]] = {1: [], cores: []}
        for r in range(repeats):
            for k in ((1, cores) if r % 2 == 0 else (cores, 1)):
                ceil[k].append(ceiling(k))
            for e in (multi if r % 2 == 0 else multi[::-1]):
                tag = f"{e}-n-{r}"
                if e == "base":
                    rate, c = _base_campaign(base, root, tag, runs, cores, batch)
                elif e == "threads":
                    rate, c = _campaign(root, tag, runs, 1, "threads", batch)
                else:
                    rate, c = _campaign(root, tag, runs, cores, "batch", batch)
                cpu.setdefault(f"{e}@n", []).append(c)
                rates.setdefault(f"{e}@n", []).append(rate)
        if "--dask" in sys.argv:
            import psutil
            from distributed import Client, LocalCluster

            cluster = LocalCluster(n_workers=cores, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)
            try:
                _campaign(root, "warm-dask", 2 * cores, 1, "batch", 1, scheduler=client)  # each worker loads the cache
                dask_procs = psutil.Process().children(recursive=True)
                for r in range(repeats):
                    rate, c = _campaign(root, f"dask-n-{r}", runs, 1, "batch", batch, scheduler=client,
                                        extra=dask_procs)
                    cpu.setdefault("dask@n", []).append(c)
                    rates.setdefault("dask@n", []).append(rate)
            finally:
                client.close()
                cluster.close()
    med = {k: statistics.median(v) for k, v in rates.items()}
    per = {k: statistics.median(p[k] for p in parts) for k in parts[0]}
    steps = ("draw_pack", "fly", "rows", "table", "write")
    total = sum(per[k] for k in steps)
    print(f"\n1. the steps of a compiled batch, per descent (1 core, wall time; medians of {repeats} measurements "
          f"between the campaigns; the bare kernel on the same runs: {1e3 * per['bare']:.3f} ms):")
    for k in steps:
        print(f"   {k:10s} {1e3 * per[k]:7.3f} ms  ({100 * per[k] / per['bare']:5.1f} % of the bare kernel)")
    print(f"   {'sum':10s} {1e3 * total:7.3f} ms  = {100 * (total / per['bare'] - 1):+.1f} % against the bare kernel")

    def show(k, label):
        v = rates[k]
        print(f"   {label:44s} {med[k]:7.1f} descents/s ({min(v):.1f}-{max(v):.1f}), {1e3 / med[k]:.2f} ms each")

    print("\n2. one worker (pinned to one core), whole campaigns with their part files:")
    show("per_run@1", "per-run path (engine=per_run)")
    show("batch@1", "compiled batches (default)")
    if base:
        show("base@1", f"{base} (its own code and venv)")
    print(f"   compiled batches / per-run path: {med['batch@1'] / med['per_run@1']:.2f}x"
          + (f"; compiled batches / {base}: {med['batch@1'] / med['base@1']:.2f}x" if base else ""))
    mc = {e: statistics.median(v) for e, v in cpu.items()}
    print(f"   CPU time per descent (less sensitive to the load): bare kernel {1e3 * per['bare_cpu']:.3f} ms, "
          f"compiled-batch campaign {1e3 * mc['batch']:.3f} ms ({100 * (mc['batch'] / per['bare_cpu'] - 1):+.1f} %), "
          f"per-run campaign {1e3 * mc['per_run']:.3f} ms ({100 * (mc['per_run'] / per['bare_cpu'] - 1):+.1f} %)"
          + (f", {base} {1e3 * mc['base']:.3f} ms" if base else ""))
    print(f"   wall time per campaign descent {1e3 / med['batch@1']:.3f} ms = "
          f"{100 * (1 / med['batch@1'] / per['bare'] - 1):+.1f} % against the bare kernel of part 1")
    print(f"\n3. all {cores} cores. Efficiency by rate: rate / ({cores} x the one-worker rate of the same code), "
          "which a machine shared with other work holds down; by CPU: one worker's CPU time per descent / the CPU "
          "time per descent of all the processes (what the parallel run costs beyond the flights: pool, transfers, "
          "scheduler), independent of how much of the machine is free")

    def eff(k, one_rate, one_cpu):
        mcn = statistics.median(cpu[k])
        print(f"      efficiency by rate {100 * med[k] / (cores * one_rate):.0f} %, by CPU {100 * one_cpu / mcn:.0f} % "
              f"({1e3 * mcn:.3f} ms CPU per descent)")

    c1, cn = statistics.median(ceil[1]), statistics.median(ceil[cores])
    print(f"   the machine's ceiling: the bare warm descent in {cores} independent processes at once "
          f"{cn:.1f} descents/s against {c1:.1f}/s in one: {100 * cn / (cores * c1):.0f} % (no pool, files or "
          "transfers: shared caches, memory and SMT siblings)")
    show("batch@n", f"{cores} worker processes, compiled batches")
    eff("batch@n", med["batch@1"], mc["batch"])
    show("threads@n", "numba threads over the runs, 1 process")
    eff("threads@n", med["batch@1"], mc["batch"])
    if "dask@n" in med:
        show("dask@n", f"Dask LocalCluster, {cores} worker processes")
        eff("dask@n", med["batch@1"], mc["batch"])
    if base:
        show("base@n", f"{base}, {cores} workers")
        eff("base@n", med["base@1"], mc["base"])
        print(f"      compiled batches / base on {cores} cores: {med['batch@n'] / med['base@n']:.2f}x")
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
