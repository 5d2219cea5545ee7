"""Warm wall time of one full nominal descent (P63 keyed to touchdown, all rates), and the
first-compile (or cache-load) time.

Usage: python benchmarks/fly.py [SCENARIO] [N] [--against CHECKOUT] [--rounds R]

It also counts the work of the descent (truth substeps, DAP cycles, SERVICER/guidance passes, a
floating-point operation estimate from the kernels' source) and prints the measured time over the
floor that work sets at this machine's measured scalar rate (issue 20).

With ``--against /path/to/other/checkout`` the same scenario is flown by this checkout and the
other one (its ``src/`` first on PYTHONPATH, with this interpreter), each in its own process,
alternately for R rounds of N descents; the medians of the rounds and their ratio (this / other)
are printed, so both are measured under the same machine load.
"""

from __future__ import annotations

import argparse
import ast
import inspect
import json
import math
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]

_WORKER = r"""
import json, sys, time
import numpy as np
from apollo_descent import api
from apollo_descent.sim import run
sc = api.load_scenario(sys.argv[1])
t0 = time.perf_counter(); run.fly_scenario(sc); first = time.perf_counter() - t0
print(json.dumps({"ready": first, "file": api.__file__}), flush=True)
for line in sys.stdin:
    n = int(line)
    ts = []
    for _ in range(n):
        t = time.perf_counter(); run.fly_scenario(sc); ts.append(time.perf_counter() - t)
    print(json.dumps({"median_ms": float(np.median(ts)) * 1e3, "min_ms": float(np.min(ts)) * 1e3}), flush=True)
"""


def warm_ms(fly, sc, n) -> np.ndarray:
    """Wall times (ms) of n calls of fly(sc)."""
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fly(sc)
        times.append(time.perf_counter() - t)
    return np.array(times) * 1e3


def _worker(checkout: Path, scenario: str) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(checkout / "src"))
    return subprocess.Popen([sys.executable, "-c", _WORKER, scenario], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, env=env, cwd=str(checkout))


def against(name: str, n: int, other: Path, rounds: int) -> float:
    """This checkout and ``other`` alternately, the same scenario, medians of rounds of n flights."""
    procs = {"this": _worker(HERE, name), "other": _worker(other, name)}
    for label, p in procs.items():
        info = json.loads(p.stdout.readline())
        print(f"{label:5s}: {info['file']} (first call {info['ready']:.2f} s)")
    med: dict[str, list[float]] = {"this": [], "other": []}
    mins: dict[str, list[float]] = {"this": [], "other": []}
    for r in range(rounds):
        order = ("this", "other") if r % 2 == 0 else ("other", "this")
        for label in order:
            p = procs[label]
            p.stdin.write(f"{n}\n")
            p.stdin.flush()
            m = json.loads(p.stdout.readline())
            med[label].append(m["median_ms"])
            mins[label].append(m["min_ms"])
    for p in procs.values():
        p.stdin.close()
        p.wait()
    a, b = float(np.median(med["this"])), float(np.median(med["other"]))
    print(f"scenario {name}: {rounds} alternating rounds of {n} warm descents")
    for label, v in (("this ", a), ("other", b)):
        rounds_s = ", ".join(f"{x:.2f}" for x in med[label.strip()])
        print(f"{label} checkout: median of round medians {v:.3f} ms  (rounds: {rounds_s})")
    print(f"ratio this/other: {a / b:.3f}")
    # under load (other processes on the core) the medians spread; the fastest descents of each are
    # the least disturbed
    amin, bmin = min(mins["this"]), min(mins["other"])
    print(f"fastest descent: this {amin:.3f} ms, other {bmin:.3f} ms, ratio {amin / bmin:.3f}")
    return a


# ---- the work of a descent and its compute floor (issue 20) ----
_ARITH = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.Mod, ast.FloorDiv)


def _callee(fn, node):
    """The package kernel a call node names (through fn's globals), or None."""
    if isinstance(node.func, ast.Name):
        g = fn.__globals__.get(node.func.id)
        g = getattr(g, "py_func", g)
        if callable(g) and getattr(g, "__module__", "").startswith("apollo_descent"):
            return g
    return None


def flops(fn, _stack=()) -> int:
    """Floating-point operations of one call of ``fn`` (a kernel's Python function), counted in its
    source: arithmetic operators and math-library calls (one each), loops over a constant range
    times their trip count, an if/else as its costlier branch, other loops once, and the kernels it
    calls counted the same way. An estimate of the work on the path the flight takes most often,
    not a measurement."""
    fn = getattr(fn, "py_func", fn)
    if fn in _stack:
        return 0
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))

    def count(node) -> int:
        if isinstance(node, ast.If):
            return count(node.test) + max(sum(count(n) for n in node.body), sum(count(n) for n in node.orelse))
        if isinstance(node, ast.IfExp):
            return count(node.test) + max(count(node.body), count(node.orelse))
        if isinstance(node, ast.For):
            it, trips = node.iter, 1
            if (isinstance(it, ast.Call) and isinstance(it.func, ast.Name) and it.func.id == "range"
                    and len(it.args) == 1 and isinstance(it.args[0], ast.Constant)):
                trips = int(it.args[0].value)
            return trips * sum(count(n) for n in node.body)
        n = 0
        if isinstance(node, ast.BinOp) and isinstance(node.op, _ARITH):
            n += 1
        elif isinstance(node, ast.AugAssign) and isinstance(node.op, _ARITH):
            n += 1
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            n += 1
        elif isinstance(node, ast.Call):
            f = node.func
            if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and f.value.id == "math":
                n += 1
            callee = _callee(fn, node)
            if callee is not None:
                n += flops(callee, _stack + (fn,))
        return n + sum(count(c) for c in ast.iter_child_nodes(node))

    return sum(count(n) for n in tree.body[0].body)


def scalar_rate_ns() -> float:
    """This machine's compiled scalar rate, ns per double-precision operation: eight independent
    multiply-add chains (throughput, not latency), best of five."""
    import numba

    @numba.njit(cache=False)
    def chains(n):
        a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = 1.0
        for _ in range(n):
            a0 = a0 * 0.999999 + 1e-7
            a1 = a1 * 0.999998 + 2e-7
            a2 = a2 * 0.999997 + 3e-7
            a3 = a3 * 0.999996 + 4e-7
            a4 = a4 * 0.999995 + 5e-7
            a5 = a5 * 0.999994 + 6e-7
            a6 = a6 * 0.999993 + 7e-7
            a7 = a7 * 0.999992 + 8e-7
        return a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7

    n = 2_000_000
    chains(10)
    best = math.inf
    for _ in range(5):
        t = time.perf_counter()
        chains(n)
        best = min(best, time.perf_counter() - t)
    return best * 1e9 / (16 * n)


def descent_work(sc, r) -> dict:
    """Counts of the work of one flown descent: truth substeps (ticks), DAP cycles, SERVICER passes
    (guidance passes) from the clock of the flight (SERVICER start to the end), and the FLOP
    estimate of each (:func:`flops`)."""
    from apollo_descent.lgc.attitude import gimbal_matrix_into
    from apollo_descent.lgc.servicer import dap_cycle, servicer_start_time
    from apollo_descent.sim import loop
    from apollo_descent.sim.run import plant_params
    from apollo_descent.vec import mtxv, mxm_into
    from apollo_descent.world.attitude import follow_reference
    from apollo_descent.world.dynamics import truth_substep

    h = plant_params(sc).DT_SUB
    t_start = servicer_start_time.py_func(r.info["GUIDTIME"], sc.K)
    ticks = int(round((r.info["TIG"] + r.info["flight_time_s"] - t_start) / h)) + 1
    n_dap = int(round(0.1 / h))
    n_serv = int(round(2.0 / h))
    units = {
        "truth substeps": (ticks, flops(truth_substep)),
        "DAP cycles": (ticks // n_dap + 1, sum(flops(f) for f in (dap_cycle, follow_reference, gimbal_matrix_into,
                                                                   mxm_into, mtxv))),
        "SERVICER passes": (ticks // n_serv + 1, flops(loop.servicer_pass)),
    }
    return units


# ---- the math-library calls of a descent, counted in a flight, priced at this machine's rate ----
_COUNT_LIBM = r"""
import json, math, sys
counts = {"sincos": 0, "sin": 0, "cos": 0, "atan2": 0, "acos": 0, "asin": 0, "log": 0, "exp": 0, "tan": 0}
last = [None, None]
pair = {"sin": "cos", "cos": "sin"}
def wrap(name, f):
    def g(*a):
        if last[0] is not None and last[0] == pair.get(name) and a[0] == last[1]:
            counts[last[0]] -= 1
            counts["sincos"] += 1  # sin(x) and cos(x) together: the compiled code makes one sincos call
            last[0] = None
        else:
            counts[name] += 1
            last[0], last[1] = name, a[0]
        return f(*a)
    return g
for name in ("sin", "cos", "atan2", "acos", "asin", "log", "exp", "tan"):
    setattr(math, name, wrap(name, getattr(math, name)))
from apollo_descent import api
from apollo_descent.sim import run
run.fly_scenario(api.load_scenario(sys.argv[1]))
print(json.dumps(counts))
"""


def libm_calls(name: str) -> dict:
    """The math-library calls one descent of scenario ``name`` makes, counted in a plain-Python flight
    (APOLLO_DESCENT_NOJIT=1: the same code, bit-identical, about a second) with counting wrappers on
    ``math``. A sin(x) followed by cos(x) counts as one ``sincos`` (the compiled code calls libm's
    sincos once for them). The radar's Gaussian draws (np.random's polar method, one log per pair)
    are not counted: they are a few thousand calls of log, about 2 % of the descent."""
    env = dict(os.environ, PYTHONPATH=str(HERE / "src"), APOLLO_DESCENT_NOJIT="1")
    p = subprocess.run([sys.executable, "-W", "ignore", "-c", _COUNT_LIBM, name], capture_output=True, text=True,
                       env=env, cwd=str(HERE), timeout=600)
    if p.returncode != 0:
        raise SystemExit(f"counting the math-library calls failed: {p.stderr.strip().splitlines()[-1:]}")
    return {k: v for k, v in json.loads(p.stdout.strip().splitlines()[-1]).items() if v}


def libm_rates_ns() -> dict:
    """This machine's compiled cost of one call of each math-library function, ns: the throughput
    of independent calls on arguments of the descent's ranges (angles up to half a radian; the
    cosines of acos half mid-range, half just below 1), best of five."""
    import numba

    @numba.njit(cache=False)
    def run(kind, n):
        acc = 0.0
        for i in range(n):
            x = 1e-6 * (i % 1000003) - 0.5
            if kind == 0:
                acc += math.sin(x) + math.cos(x)
            elif kind == 1:
                acc += math.atan2(x, 0.7)
            elif kind == 2:  # half near 1 (the range from the site), half mid-range (the pitch)
                acc += math.acos(x) if i % 2 == 0 else math.acos(1.0 - 1e-3 * (x + 0.5))
            elif kind == 3:
                acc += math.log(x + 1.5)
            elif kind == 4:
                acc += math.exp(x)
            elif kind == 5:
                acc += math.sin(x)
            elif kind == 6:
                acc += math.tan(x)
            elif kind == 7:
                acc += math.asin(x)
            else:
                acc += x
        return acc

    n = 1_000_000
    kinds = {"sincos": 0, "atan2": 1, "acos": 2, "log": 3, "exp": 4, "sin": 5, "cos": 5, "tan": 6, "asin": 7}
    best = {}
    for k in set(kinds.values()) | {8}:
        run(k, 10)
        best[k] = min(_timed(run, k, n) for _ in range(5))
    return {name: max(0.0, best[k] - best[8]) * 1e9 / n for name, k in kinds.items()}


def _timed(fn, *a) -> float:
    t = time.perf_counter()
    fn(*a)
    return time.perf_counter() - t


def print_work(sc, r, warm_median_ms: float, scenario: str) -> None:
    units = descent_work(sc, r)
    total = 0
    for name, (n, f) in units.items():
        total += n * f
        print(f"  {name:16s} {n:6d} x {f:5d} FLOP (estimate) = {n * f / 1e6:.2f} MFLOP")
    ns = scalar_rate_ns()
    floor_ms = total * ns * 1e-6
    print(f"descent work: {total / 1e6:.2f} MFLOP; at this machine's scalar rate ({ns:.3f} ns/FLOP) the floor is "
          f"{floor_ms:.3f} ms; measured / floor = {warm_median_ms / floor_ms:.1f}")
    calls, price = libm_calls(scenario), libm_rates_ns()
    libm_ms = sum(n * price[k] for k, n in calls.items()) * 1e-6
    listed = ", ".join(f"{k} {n} x {price[k]:.1f} ns" for k, n in sorted(calls.items(), key=lambda kv: -kv[1]))
    print(f"math-library calls counted in the flight: {listed} = {libm_ms:.3f} ms "
          f"({100 * libm_ms / warm_median_ms:.0f} % of the measured descent; the FLOP estimate counts each call as 1)")
    print(f"floor with the math-library calls at their own rate: {floor_ms + libm_ms:.3f} ms; "
          f"measured / floor = {warm_median_ms / (floor_ms + libm_ms):.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default="apollo11")
    ap.add_argument("n", nargs="?", type=int, default=20)
    ap.add_argument("--against", type=Path, help="another checkout to fly alternately in the same run")
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args()
    name, n = args.scenario, args.n
    if args.against is not None:
        this_ms = against(name, n, args.against.resolve(), args.rounds)
        from apollo_descent import api
        from apollo_descent.sim import run

        sc = api.load_scenario(name)
        print_work(sc, run.fly_scenario(sc), this_ms, name)
        return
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
    print_work(sc, r, float(np.median(times)), name)
    # the landing radar and its incorporation: the same flight with the radar off
    sc_off = api.load_scenario(name, ["radar.enabled=false"])
    run.fly_scenario(sc_off)
    off = warm_ms(run.fly_scenario, sc_off, n)
    print(f"warm full descent with the radar off: median {np.median(off):.2f} ms "
          f"(radar and navigation add {100 * (np.median(times) / np.median(off) - 1):.0f} %)")


if __name__ == "__main__":
    main()
