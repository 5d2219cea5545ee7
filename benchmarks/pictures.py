"""How long the pictures take: ``fly --out`` (seven PNGs), ``report DIR`` and ``montecarlo summary``
on a 10 000-run campaign, each as a user runs it (a fresh process, numba's cache warm).

    python benchmarks/pictures.py                      # this checkout only
    python benchmarks/pictures.py --base /work/base    # and a baseline checkout, in the same run

The baseline runs with its own sources (``PYTHONPATH=BASE/src``) and, when it has one, its own
virtual environment (``BASE/.venv``). Each command is timed ``--repeat`` times (best and median
printed). The 10 000-run campaign is made once from a real 200-run campaign whose part files are
copied with shifted run ids (a summary reads rows; their being repeats does not change its cost),
and both checkouts summarise the same directory. Prints one line per command and checkout.
"""

from __future__ import annotations

import argparse
import json
import os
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


def _env(tree: Path, name: str) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree / "src")
    env["NUMBA_CACHE_DIR"] = str(Path(tempfile.gettempdir()) / f"apollo-descent-bench-pictures-{name}")
    env["MPLBACKEND"] = "Agg"
    return env


def _run(tree: Path, name: str, args: list[str], check: bool = True) -> float:
    t0 = time.perf_counter()
    p = subprocess.run([_python(tree), "-m", "apollo_descent.cli", *args], env=_env(tree, name),
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    dt = time.perf_counter() - t0
    if check and p.returncode != 0:
        raise SystemExit(f"{name}: apollo-descent {' '.join(args)} failed ({p.returncode}): {p.stderr[-800:]}")
    return dt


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


def _time(tree, name, args, repeat) -> tuple[float, float]:
    ts = [_run(tree, name, args) for _ in range(repeat)]
    return min(ts), statistics.median(ts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", type=Path, help="a baseline checkout to time in the same run")
    ap.add_argument("--this", type=Path, default=HERE, help="the checkout to time (default: this one)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--runs", type=int, default=10_000, help="rows of the campaign summarised")
    a = ap.parse_args(argv)
    trees = ([("base", a.base.resolve())] if a.base else []) + [("this", a.this.resolve())]
    work = Path(tempfile.mkdtemp(prefix="bench-pictures-"))
    try:
        for name, tree in trees:  # warm numba's cache of each checkout (not timed)
            _run(tree, name, ["fly", "apollo11", "--json"])
        mc = _campaign(trees[-1][1], trees[-1][0], work, a.runs)
        print(f"machine: {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}; best / median of {a.repeat}, "
              "wall seconds of a fresh process")
        for name, tree in trees:
            out = work / f"fly-{name}"
            fly = _time(tree, name, ["fly", "apollo11", "--out", str(out), "--force"], a.repeat)
            rep = _time(tree, name, ["report", str(out), "--force"], a.repeat)
            both = _time(tree, name, ["fly", "apollo11", "--out", str(out), "--force", "--report"], a.repeat)
            summ = _time(tree, name, ["montecarlo", "summary", str(mc)], a.repeat)
            bare = _time(tree, name, ["fly", "apollo11", "--json"], a.repeat)
            for label, (best, med) in (("fly --json (no files, for reference)", bare),
                                       ("fly --out (7 PNGs + data files)", fly),
                                       ("fly --out --report", both), ("report DIR (flight)", rep),
                                       (f"montecarlo summary ({a.runs} runs)", summ)):
                print(f"{name:5s} {label:42s} best {best:6.2f} s   median {med:6.2f} s")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
