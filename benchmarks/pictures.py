"""How long the pictures take: ``fly --out`` (seven PNGs), ``report DIR`` and ``montecarlo summary``
on a 10 000-run campaign, each as a user runs it (a fresh process, numba's cache warm).

    python benchmarks/pictures.py                      # this checkout only
    python benchmarks/pictures.py --base /work/main    # and a baseline checkout, in the same run

The baseline runs with its own sources (``PYTHONPATH=BASE/src``) and, when it has one, its own
virtual environment (``BASE/.venv``). Each command is timed ``--repeat`` times, the checkouts
taking turns (base, this, base, this, ...) so that a machine loaded by other work slows both
alike. Two figures are printed for each: the wall time of the fresh process (what a user waits
for; best and median) and its CPU time, user + system of the process and of the drawing workers
it forks (median). On a machine shared with other work the wall time follows the load, the CPU
time much less: compare the checkouts by the ratios printed last. The 10 000-run campaign is made
once from a real 200-run campaign whose part files are copied with shifted run ids (a summary
reads rows; their being repeats does not change its cost), and both checkouts summarise the same
directory. ``--cache DIR`` keeps numba's cache of each checkout in DIR/base and DIR/this (else in
the temporary directory), so that a second run of the benchmark does not compile again.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent


def _python(tree: Path) -> str:
    venv = tree / ".venv" / "bin" / "python"
    return str(venv) if venv.exists() else sys.executable


CACHE: list = [None]  # --cache DIR


def _env(tree: Path, name: str) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree / "src")
    root = Path(CACHE[0]) if CACHE[0] else Path(tempfile.gettempdir()) / "apollo-descent-bench-pictures"
    env["NUMBA_CACHE_DIR"] = str(root / name)
    env["MPLBACKEND"] = "Agg"
    return env


def _cpu_children() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _run(tree: Path, name: str, args: list[str], check: bool = True) -> tuple[float, float]:
    """(wall seconds, CPU seconds) of one fresh process (its forked workers included)."""
    c0 = _cpu_children()
    t0 = time.perf_counter()
    p = subprocess.run([_python(tree), "-m", "apollo_descent.cli", *args], env=_env(tree, name),
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    dt = time.perf_counter() - t0
    if check and p.returncode != 0:
        raise SystemExit(f"{name}: apollo-descent {' '.join(args)} failed ({p.returncode}): {p.stderr[-800:]}")
    return dt, _cpu_children() - c0


def _campaign(tree: Path, name: str, work: Path, runs: int) -> Path:
    """A ``runs``-row campaign directory made from a real 200-run campaign."""
    small = work / "mc200"
    _run(tree, name, ["montecarlo", "apollo11", "--runs", "200", "--out", str(small), "--workers", "1"])
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    big = work / f"mc{runs}"
    (big / "runs").mkdir(parents=True)
    m = json.loads((small / "manifest.json").read_text())
    m["runs"] = runs
    (big / "manifest.json").write_text(json.dumps(m))
    parts = [pq.read_table(f) for f in sorted((small / "runs").glob("part-*.parquet"))]
    import pyarrow as pa

    table = pa.concat_tables(parts, promote_options="permissive")
    done = 0
    while done < runs:
        k = min(len(table), runs - done)
        t = table.slice(0, k)
        t = t.set_column(t.schema.get_field_index("run_id"), "run_id", pc.add(t.column("run_id"), done))
        pq.write_table(t, big / "runs" / f"part-{done:06d}-{done + k - 1:06d}.parquet")
        done += k
    return big


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", type=Path, help="a baseline checkout to time in the same run")
    ap.add_argument("--this", type=Path, default=HERE, help="the checkout to time (default: this one)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--runs", type=int, default=10_000, help="rows of the campaign summarised")
    ap.add_argument("--cache", type=Path, help="keep numba's cache of each checkout here (DIR/base, DIR/this)")
    a = ap.parse_args(argv)
    CACHE[0] = a.cache
    trees = ([("base", a.base.resolve())] if a.base else []) + [("this", a.this.resolve())]
    work = Path(tempfile.mkdtemp(prefix="bench-pictures-"))
    try:
        for name, tree in trees:  # warm numba's cache of each checkout (not timed)
            _run(tree, name, ["fly", "apollo11", "--json"])
        mc = _campaign(trees[-1][1], trees[-1][0], work, a.runs)
        for name, tree in trees:  # the flight directories that 'report' reads
            _run(tree, name, ["fly", "apollo11", "--out", str(work / f"fly-{name}"), "--force"])
        print(f"machine: {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}; {a.repeat} runs each, the checkouts "
              "taking turns; wall seconds of a fresh process (best, median) and its CPU seconds (median)")
        commands = (("fly --json (no files, for reference)", lambda d: ["fly", "apollo11", "--json"]),
                    ("fly --out (7 PNGs + data files)", lambda d: ["fly", "apollo11", "--out", d, "--force"]),
                    ("fly --out --report", lambda d: ["fly", "apollo11", "--out", d, "--force", "--report"]),
                    ("report DIR (flight)", lambda d: ["report", d, "--force"]),
                    (f"montecarlo summary ({a.runs} runs)", lambda d: ["montecarlo", "summary", str(mc)]))
        results = {}
        for label, args in commands:
            for _ in range(a.repeat):
                for name, tree in trees:
                    results.setdefault((label, name), []).append(_run(tree, name, args(str(work / f"fly-{name}"))))
            for name, _tree in trees:
                ts = results[(label, name)]
                wall = [w for w, _ in ts]
                cpu = statistics.median(c for _, c in ts)
                print(f"{name:5s} {label:42s} wall best {min(wall):6.2f} s  median {statistics.median(wall):6.2f} s"
                      f"   CPU {cpu:6.2f} s", flush=True)
        if a.base:
            print("this / base (median wall, median CPU; below 1 = faster):")
            for label, _ in commands:
                b, t = results[(label, "base")], results[(label, "this")]
                rw = statistics.median(w for w, _ in t) / statistics.median(w for w, _ in b)
                rc = statistics.median(c for _, c in t) / statistics.median(c for _, c in b)
                print(f"      {label:42s} wall x{rw:5.2f}   CPU x{rc:5.2f}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
