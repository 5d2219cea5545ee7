"""Warm wall time of one full nominal descent (P63 keyed to touchdown, all rates), and the
first-compile (or cache-load) time.

Usage: python benchmarks/fly.py [SCENARIO] [N] [--against CHECKOUT] [--rounds R]

It also counts the work of the descent (truth substeps, DAP cycles, SERVICER/guidance passes; the
arithmetic operations and math-library calls the flight executes, counted in a plain-Python flight
of the same code) and prints the measured time over the floor that work sets at this machine's
measured throughput (issue 20): a floor without latency, loads, stores or branches.

With ``--against /path/to/other/checkout`` the same scenario is flown by this checkout and the
other one (its ``src/`` first on PYTHONPATH, with this interpreter), each in its own process,
alternately for R rounds of N descents; the medians of the rounds and their ratio (this / other)
are printed, so both are measured under the same machine load.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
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
    best = min(_timed(chains, n) for _ in range(5))
    return best * 1e9 / (16 * n)


def descent_work(sc, r) -> dict:
    """Counts of the work units of one flown descent: truth substeps (ticks), DAP cycles and SERVICER
    (guidance) passes, from the clock of the flight (SERVICER start to the end)."""
    from apollo_descent.lgc.servicer import servicer_start_time
    from apollo_descent.sim.run import plant_params

    h = plant_params(sc).DT_SUB
    t_start = servicer_start_time.py_func(r.info["GUIDTIME"], sc.K)
    ticks = int(round((r.info["TIG"] + r.info["flight_time_s"] - t_start) / h)) + 1
    return {"truth substeps": ticks, "DAP cycles": ticks // int(round(0.1 / h)) + 1,
            "SERVICER passes": ticks // int(round(2.0 / h)) + 1}


#: one plain-Python flight (APOLLO_DESCENT_NOJIT=1: the same code, bit-identical) that counts what it executes
_COUNT_WORK = r"""
import dis, json, math, os, sys
libm = {"sincos": 0, "sin": 0, "cos": 0, "atan2": 0, "acos": 0, "asin": 0, "log": 0, "exp": 0, "tan": 0}
last = [None, None]
pair = {"sin": "cos", "cos": "sin"}
def wrap(name, f):
    def g(*a):
        if last[0] is not None and last[0] == pair.get(name) and a[0] == last[1]:
            libm[last[0]] -= 1
            libm["sincos"] += 1  # sin(x) and cos(x) together: the compiled code makes one sincos call
            last[0] = None
        else:
            libm[name] += 1
            last[0], last[1] = name, a[0]
        return f(*a)
    return g
for name in ("sin", "cos", "atan2", "acos", "asin", "log", "exp", "tan"):
    setattr(math, name, wrap(name, getattr(math, name)))
from apollo_descent import api
from apollo_descent.sim import run
sc = api.load_scenario(sys.argv[1])
run.fly_scenario(sc)  # imports and first-call work outside the count
root = os.path.dirname(api.__file__)
mine = tuple(os.path.join(root, d) + os.sep for d in ("sim", "world", "lgc", "crew")) + tuple(
    os.path.join(root, f) for f in ("vec.py", "lr_geometry.py"))
outside = tuple(os.path.join(root, "sim", f) for f in ("run.py", "scenario.py", "result.py"))
ARITH = {dis.opmap["BINARY_OP"], dis.opmap["UNARY_NEGATIVE"]}
ops = [0]
def per_opcode(frame, event, arg):
    if event == "opcode" and frame.f_code.co_code[frame.f_lasti] in ARITH:
        ops[0] += 1
    return per_opcode
def per_call(frame, event, arg):
    f = frame.f_code.co_filename
    if f.startswith(mine) and not f.startswith(outside):
        frame.f_trace_opcodes = True
        return per_opcode
    return None
for k in libm:
    libm[k] = 0
sys.settrace(per_call)
run.fly_scenario(sc)
sys.settrace(None)
print(json.dumps({"ops": ops[0], "libm": {k: v for k, v in libm.items() if v}}))
"""


def counted_work(name: str) -> dict:
    """What one descent of scenario ``name`` executes, counted in a plain-Python flight of the same
    code (about 10 s): ``ops``, the arithmetic operations (binary operators and negations, on floats
    and on the integers of indices and counters alike) executed in the flight software's files (sim/,
    world/, lgc/, crew/, vec.py, lr_geometry.py; not the Python set-up and tabulation of sim/run.py),
    and ``libm``, its math-library calls by function. A sin(x) with a cos(x) counts as one ``sincos``
    (the compiled code makes one call of them). The truth's noise generator (world/rng.py) runs in the
    same flight, so its draws are counted too (the polar normal's log among the calls)."""
    env = dict(os.environ, PYTHONPATH=str(HERE / "src"), APOLLO_DESCENT_NOJIT="1")
    p = subprocess.run([sys.executable, "-W", "ignore", "-c", _COUNT_WORK, name], capture_output=True, text=True,
                       env=env, cwd=str(HERE), timeout=1200)
    if p.returncode != 0:
        raise SystemExit(f"counting the descent's work failed: {p.stderr.strip().splitlines()[-1:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def libm_rates_ns() -> dict:
    """This machine's compiled cost of one call of each math-library function, ns: the throughput
    of independent calls on arguments of the descent's ranges (angles up to half a radian; the
    cosines of acos half mid-range, half just below 1), best of five."""
    import numba

    @numba.njit(cache=False)
    def calls(kind, n):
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
        calls(k, 10)
        best[k] = min(_timed(calls, k, n) for _ in range(5))
    return {name: max(0.0, best[k] - best[8]) * 1e9 / n for name, k in kinds.items()}


def _timed(fn, *a) -> float:
    t = time.perf_counter()
    fn(*a)
    return time.perf_counter() - t


def print_work(sc, r, warm_median_ms: float, scenario: str) -> None:
    units = descent_work(sc, r)
    print("descent work: " + ", ".join(f"{n} {name}" for name, n in units.items()))
    work, ns, price = counted_work(scenario), scalar_rate_ns(), libm_rates_ns()
    arith_ms = work["ops"] * ns * 1e-6
    libm_ms = sum(n * price[k] for k, n in work["libm"].items()) * 1e-6
    listed = ", ".join(f"{k} {n} x {price[k]:.1f} ns" for k, n in sorted(work["libm"].items(), key=lambda kv: -kv[1]))
    print(f"  arithmetic operations executed (counted in a plain-Python flight): {work['ops'] / 1e6:.2f} million "
          f"x {ns:.3f} ns (this machine's scalar throughput) = {arith_ms:.3f} ms")
    print(f"  math-library calls: {listed} = {libm_ms:.3f} ms")
    floor = arith_ms + libm_ms
    print(f"floor (that work at throughput, no latency, loads or branches): {floor:.3f} ms; "
          f"measured / floor = {warm_median_ms / floor:.2f}; the math library alone is "
          f"{100 * libm_ms / warm_median_ms:.0f} % of the measured descent")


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
