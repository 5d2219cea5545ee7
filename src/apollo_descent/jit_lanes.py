"""The cold compile of the closed loop in parallel lanes (issue 15: cold compile <= 30 s).

numba compiles a kernel's callees depth-first, one after another, in one process: the first flight
with an empty cache spends about 50 s (on a 2-core machine) typing, lowering and optimizing some
170 kernels, nearly all of them independent of each other. Every kernel is cached on disk on its
own (``cache=True``), and a caller compiled later links a callee from the cache instead of compiling
it (numba keeps the callee's optimized LLVM module next to its machine code for exactly that). So:

1. ``jit_plan.json`` (in the package, written by ``python -m apollo_descent.jit_lanes --write-plan``)
   is the tree of compiles a serial cold compile of ``fly_scenario(apollo11)`` performs: each
   kernel, the argument types it was compiled for (pickled numba types) and the seconds it took.
2. :func:`compile_loop` splits that tree into independent subtrees (units) and deals them to one
   fresh interpreter per core (``python -m apollo_descent.jit_lanes --lane ...``, largest first onto
   the least-loaded lane), each compiling its units into the shared cache;
3. then compiles ``fly_kernel`` itself here, which finds every unit in the cache and only types,
   lowers and optimizes its own body (and that of the few kernels split into their children).

The compiled code is the same: a callee linked from the cache is the optimized module the same
compile would have linked in memory (tests/test_jit_lanes.py flies both and compares the flights).
A plan that no longer matches the code (a kernel's argument types changed) costs time only: a lane
compiles a version nobody calls, and the final compile compiles the real one itself. The final
compile's report (``compile-lanes.json`` in the cache directory) lists such kernels as ``stale``,
and a test keeps the plan current.
"""

from __future__ import annotations

import base64
import json
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PLAN = Path(__file__).resolve().parent / "jit_plan.json"
ROOT = "apollo_descent.sim.loop:fly_kernel"
#: ``APOLLO_DESCENT_COMPILE_LANES``: how many lanes a cold compile uses (default: the usable cores, at
#: most 8); 0 or 1 compiles in this process only, as numba does by itself
LANES_ENV = "APOLLO_DESCENT_COMPILE_LANES"
REPORT = "compile-lanes.json"
MAX_LANES = 8


def lane_count() -> int:
    """The lanes a cold compile uses here (:data:`LANES_ENV`, else the usable cores, at most 8)."""
    v = os.environ.get(LANES_ENV, "").strip()
    if v:
        try:
            return max(0, int(v))
        except ValueError:
            from .errors import InputError

            raise InputError(f"{LANES_ENV}: {v!r} is not a whole number of lanes; allowed: 0, 1, 2, ...") from None
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return min(MAX_LANES, cores)


def load_plan(path: Path = PLAN) -> list[dict] | None:
    """The plan's compile tree: the package's kernels as compiled (``id``, ``name`` as
    ``module:qualname``, ``parent``, ``kids``, ``seconds`` with its callees, ``own`` seconds without
    them, ``types``: the argument types, each pickled and base64-encoded). None when there is no
    plan or another numba wrote it (pickled numba types are read back by the numba that wrote them)."""
    import numba

    try:
        plan = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if plan.get("numba") != numba.__version__ or not plan.get("nodes") or not plan.get("types"):
        return None
    table = plan["types"]
    return [dict(n, types=[table[i] for i in n["types"]]) for n in plan["nodes"]]


def _types(node) -> tuple:
    return tuple(pickle.loads(base64.b64decode(t)) for t in node["types"])


def _dispatcher(name: str):
    import importlib

    module, qualname = name.split(":")
    obj = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def _name(dispatcher) -> str:
    """A compiled kernel's name in the plan: ``module:qualname``."""
    f = dispatcher.py_func
    return f"{f.__module__}:{f.__qualname__}"


def deal(nodes: list[dict], lanes: int) -> tuple[list[list[int]], list[int], float, float]:
    """Units for ``lanes`` lanes: the root's subtrees, the largest split into its own subtrees while
    that shortens the estimated compile (the split kernel's own part moves to the final compile).
    Returns the lanes' unit ids (largest first onto the least-loaded lane), the split kernels, the
    longest lane's seconds and the final compile's seconds, both as the plan measured them."""
    by_id = {n["id"]: n for n in nodes}
    root = next(n for n in nodes if n["name"] == ROOT)
    units = list(root["kids"]) + [n["id"] for n in nodes if n["parent"] is None and n is not root]
    final, split = root["own"], []

    def schedule(us):
        load, out = [0.0] * lanes, [[] for _ in range(lanes)]
        for u in sorted(us, key=lambda u: -by_id[u]["seconds"]):
            j = min(range(lanes), key=load.__getitem__)
            load[j] += by_id[u]["seconds"]
            out[j].append(u)
        return max(load), out

    span, dealt = schedule(units)
    while units:
        big = max(units, key=lambda u: by_id[u]["seconds"])
        kids = by_id[big]["kids"]
        if not kids:
            break
        trial = [u for u in units if u != big] + kids
        span2, dealt2 = schedule(trial)
        if span2 + by_id[big]["own"] >= span:
            break
        units, span, dealt = trial, span2, dealt2
        final += by_id[big]["own"]
        split.append(big)
    return dealt, split, span, final


def compile_loop(lanes: int | None = None, plan: list[dict] | None = None) -> dict | None:
    """Compile the closed loop into the (cold) cache in parallel lanes; the report, or None when
    this is not worth it or not possible here (one lane, no plan for this numba)."""
    from . import jit

    lanes = lane_count() if lanes is None else lanes
    if jit.NOJIT or lanes < 2:
        return None
    nodes = load_plan() if plan is None else plan
    from numba.core import caching

    if not nodes or not getattr(caching.IndexDataCacheFile, "_apollo_descent_locked", False):
        return None  # no plan for this numba, or numba's cache saves are not locked here (no fcntl)
    t0 = time.perf_counter()
    dealt, split, span, final = deal(nodes, lanes)
    by_id = {n["id"]: n for n in nodes}
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump({"nodes": nodes}, f)
        plan_file = f.name
    env = dict(os.environ, **{LANES_ENV: "1"})
    # the lanes import this very package, also where it was put on sys.path by hand
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(Path(__file__).resolve().parents[1]),
                                                    os.environ.get("PYTHONPATH", "")) if p)
    try:
        procs = [subprocess.Popen([sys.executable, "-m", "apollo_descent.jit_lanes", "--lane", plan_file,
                                   *map(str, ids)], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                  text=True) for ids in dealt if ids]
        outs = [p.communicate()[0] for p in procs]
    finally:
        os.unlink(plan_file)
    t_lanes = time.perf_counter() - t0
    from numba.core import event

    root = next(n for n in nodes if n["name"] == ROOT)
    with event.install_recorder("numba:compile") as rec:
        try:
            _dispatcher(ROOT).compile(_types(root))
        except Exception as exc:  # a stale root signature: the flight compiles what it needs itself
            compiled_error = f"{type(exc).__name__}: {exc}"
        else:
            compiled_error = None
    here = sorted({n for n in (_name(e.data["dispatcher"]) for _, e in rec.buffer if e.is_start)
                   if n.startswith("apollo_descent.")})
    expected = {ROOT} | {by_id[s]["name"] for s in split}
    unit_names = {by_id[u]["name"] for ids in dealt for u in ids}
    report = {
        "lanes": len(procs), "units": sum(map(len, dealt)), "split": [by_id[s]["name"] for s in split],
        "planned_lane_s": round(span, 2), "planned_final_s": round(final, 2),
        "lanes_s": round(t_lanes, 2), "total_s": round(time.perf_counter() - t0, 2),
        "compiled_here": here, "stale": [n for n in here if n not in expected and n in unit_names],
        "unplanned": [n for n in here if n not in expected and n not in unit_names],
        "lane_failures": [o[-2000:] for p, o in zip(procs, outs, strict=True) if p.returncode != 0],
        "root_error": compiled_error,
    }
    try:
        (jit.cache_dir() / REPORT).write_text(json.dumps(report, indent=1))
    except OSError:
        pass
    return report


def run_lane(plan_file: str, ids: list[int]) -> int:
    """One lane: compile the plan's units ``ids`` into the cache (a unit that fails is reported and
    skipped: the final compile then compiles it)."""
    nodes = {n["id"]: n for n in json.loads(Path(plan_file).read_text())["nodes"]}
    import apollo_descent.sim.loop  # noqa: F401  (every kernel module, as a flight imports them)

    failed = 0
    for i in ids:
        n = nodes[i]
        t = time.perf_counter()
        try:
            _dispatcher(n["name"]).compile(_types(n))
        except Exception as exc:  # noqa: BLE001 - reported, and compiled again by the final compile
            failed += 1
            print(f"lane: {n['name']} failed: {type(exc).__name__}: {str(exc)[:300]}", flush=True)
        else:
            print(f"lane: {n['name']} {time.perf_counter() - t:.2f} s", flush=True)
    return 1 if failed else 0


def _record(path: str) -> None:
    """Fly apollo11 once on a cold cache, one process, and write the compile tree to ``path``."""
    import numba
    from numba.core import event

    from .sim import run
    from .sim.scenario import load_scenario

    sc = load_scenario("apollo11")
    with event.install_recorder("numba:compile") as rec:
        t0 = time.perf_counter()
        run.fly_scenario(sc)
        total = time.perf_counter() - t0
    stack, nodes, table = [], [], {}
    for ts, e in rec.buffer:
        if e.is_start:
            name = _name(e.data["dispatcher"])
            ours = name.startswith("apollo_descent.") and "<locals>" not in name
            types = [table.setdefault(base64.b64encode(pickle.dumps(a)).decode(), len(table))
                     for a in e.data["args"]] if ours else None
            n = {"id": len(nodes), "name": name, "parent": stack[-1]["id"] if stack else None, "kids": [],
                 "t0": ts, "types": types}
            if stack:
                stack[-1]["kids"].append(n["id"])
            nodes.append(n)
            stack.append(n)
        else:
            n = stack.pop()
            n["seconds"] = round(ts - n.pop("t0"), 3)

    def ours_below(n):  # the package's kernels only: numba's own helpers are compiled inside them
        out = []
        for k in n["kids"]:
            out += [k] if nodes[k]["types"] is not None else ours_below(nodes[k])
        return out

    for n in nodes:
        n["kids"] = ours_below(n)
        n["own"] = round(n["seconds"] - sum(nodes[k]["seconds"] for k in n["kids"]), 3)
    keep = [n for n in nodes if n["types"] is not None]
    for n in keep:
        p = n["parent"]
        while p is not None and nodes[p]["types"] is None:
            p = nodes[p]["parent"]
        n["parent"] = p
    Path(path).write_text(json.dumps({"numba": numba.__version__, "python": sys.version.split()[0],
                                      "serial_compile_s": round(total, 1), "types": sorted(table, key=table.get),
                                      "nodes": keep}, indent=0))


def write_plan(path: Path = PLAN) -> dict:
    """Record the plan: a serial cold compile of ``fly_scenario(apollo11)`` in a fresh interpreter
    with an empty cache (about a minute), its compile tree written to ``path``."""
    with tempfile.TemporaryDirectory(prefix="apollo-plan-") as d:
        env = dict(os.environ, APOLLO_DESCENT_CACHE=d, **{LANES_ENV: "1"})
        for k in ("NUMBA_CACHE_DIR", "APOLLO_DESCENT_NOJIT", "APOLLO_DESCENT_JIT"):
            env.pop(k, None)
        subprocess.run([sys.executable, "-c", "import sys; from apollo_descent.jit_lanes import _record; "
                        "_record(sys.argv[1])", str(path)], env=env, check=True)
    plan = json.loads(path.read_text())
    return {"nodes": len(plan["nodes"]), "serial_compile_s": plan["serial_compile_s"]}


def main(argv: list[str]) -> int:
    if argv[:1] == ["--lane"] and len(argv) >= 2:
        return run_lane(argv[1], [int(a) for a in argv[2:]])
    if argv == ["--write-plan"]:
        r = write_plan()
        print(f"wrote {PLAN}: {r['nodes']} compiles, serial cold compile {r['serial_compile_s']} s")
        return 0
    print("usage: python -m apollo_descent.jit_lanes --write-plan   (record the compile plan)", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
