"""Warm cost of one guidance pass (P63 and P64), one ATT pass and one THROT pass, and the
first-compile time of each.

Usage: python benchmarks/kernels.py [N] [--no-compile]

For each kernel:
  compile      first call in a fresh subprocess with an empty NUMBA_CACHE_DIR: a true compile of
               the kernel and everything it calls (nothing shared with the other kernels).
  cache load   first call in a second fresh subprocess reusing that cache directory: what a user
               pays once per process after the first compile (cache=True).
  Python call  warm cost of one call from Python (includes the dispatcher's argument unboxing,
               the LGCConstants NamedTuple among them).
  compiled     warm cost of one call from inside a compiled loop of N calls: what the closed loop
               pays. The inputs are perturbed by 1e-12 per call and the outputs accumulated, so
               the call cannot be hoisted out of the loop.

With APOLLO_DESCENT_NOJIT=1 only the Python-call column is measured (plain Python).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from apollo_descent.jit import NOJIT, kernel
from apollo_descent.lgc.attitude import att
from apollo_descent.lgc.constants import LUMINARY099
from apollo_descent.lgc.guidance import P63, P64, guidance_pass
from apollo_descent.lgc.throttle import throt

K = LUMINARY099
DEG = math.pi / 180.0
MU = 4.902778e12
R_SITE = 1735418.0
WMOONP = np.array([0.0, 2.66169947e-6, 0.0])
SITE = np.array([R_SITE, 0.0, 0.0])

TG_BRAKING = np.array([
    [52.375, 0.0, -3254.81],
    [-32.2712, 0.0, -0.31699],
    [0.190226, 0.0, -2.775021],
    [0.0, 0.0, -0.0057384],
])
TG_APPROACH = np.array([
    [33.875, 0.0, -8.1875],
    [-1.52187, 0.0, 0.075590],
    [-0.079980, 0.0, -0.156058],
    [0.0, 0.0, 0.00055099],
])


def _unit(v):
    return v / np.linalg.norm(v)


def _frame(LP, RP, VP, gain, T):
    """CGP of Eqs 6.22-6.24 in numpy (inputs only; the kernels are what is timed)."""
    XG = _unit(LP)
    YG = _unit(np.cross(XG, RP - LP - gain * T / 4.0 * (VP - np.cross(WMOONP, RP))))
    return np.ascontiguousarray(np.array([XG, YG, np.cross(XG, YG)]))


def _body(pitch):
    XB = np.array([math.cos(pitch), 0.0, -math.sin(pitch)])
    ZB = np.array([math.sin(pitch), 0.0, math.cos(pitch)])
    return np.ascontiguousarray(np.array([XB, np.cross(ZB, XB), ZB]))


def p63_args():
    """Mid braking phase (T = -314 s, at maximum thrust): 12 km up, 150 km uprange, 1100 m/s."""
    RP = (R_SITE + 12000.0) * _unit(np.array([1.0, 0.0, -150e3 / R_SITE]))
    VP = np.cross(WMOONP, RP) + np.array([-30.0, 0.0, 1100.0])
    GP = -MU * RP / np.linalg.norm(RP) ** 3
    T, t = -316.3, 5000.0
    return (t, RP, VP, GP, _body(85.0 * DEG), 12500.0, 0.0, 0.0, P63, TG_BRAKING, SITE.copy(), t - 2.0,
            T, _frame(SITE, RP, VP, 1.0, T), WMOONP, K)


def p64_args():
    """Start of the approach phase (docs/equations.md#check-apollo11): RG = (2333, 0, -8008) m,
    VG = (-43.4, 0, 156.8) m/s."""
    RP = SITE + np.array([2333.0, 0.0, -8008.0])
    VP = np.cross(WMOONP, RP) + np.array([-43.4, 0.0, 156.8])
    GP = -MU * RP / np.linalg.norm(RP) ** 3
    T, t = -173.6, 5500.0
    return (t, RP, VP, GP, _body(55.0 * DEG), 8800.0, 0.0, 0.0, P64, TG_APPROACH, SITE.copy(), t - 2.0,
            T, _frame(SITE, RP, VP, 0.0, T), WMOONP, K)


def att_args():
    """A P64-like ATT pass: thrust command 1 deg from XB, window command, small thrust offset."""
    CBP = _body(55.0 * DEG)
    UNFCP = _body(54.0 * DEG)[0]
    UNWCP = _unit(SITE - p64_args()[1])
    thetaRB = np.array([0.0, -55.0 * DEG, 0.0])
    AFP = 2.0 * CBP[0] + np.array([0.0, 0.004, -0.002])
    alpha = np.array([0.1, 0.05, 0.05])
    return (UNFCP, UNWCP, 1, CBP, thetaRB, 0.001, -0.002, AFP, alpha, K)


def throt_args():
    """A throttling THROT pass (P64, ~55 % of rated thrust)."""
    return (2.9, 2.85, 8800.0, 0.2, 55.0, 100.0, 100.2, 2.0, 98.2, K)


@kernel
def loop_guidance(n, t, RP, VP, GP, CBP, MASS, dAZ, dEL, phase, TG, LP, tOLD, T, CGP, WMOONP, K):
    s = 0.0
    for i in range(n):
        out = guidance_pass(t + 1e-12 * i, RP, VP, GP, CBP, MASS, dAZ, dEL, phase, TG, LP, tOLD, T, CGP,
                            WMOONP, K)
        s += out[0][2] + out[5]
    return s


@kernel
def loop_att(n, UNFCP, UNWCP, FLAG, CBP, thetaRB, UY, UZ, AFP, alpha, K):
    s = 0.0
    for i in range(n):
        out = att(UNFCP, UNWCP, FLAG, CBP, thetaRB, UY + 1e-12 * i, UZ, AFP, alpha, K)
        s += out[0][1] + out[6]
    return s


@kernel
def loop_throt(n, AFC, AFP, MASS, dF, FCOLD, tSI, t, DT, tlast, K):
    s = 0.0
    for i in range(n):
        out = throt(AFC + 1e-12 * i, AFP, MASS, dF, FCOLD, tSI, t, DT, tlast, K)
        s += out[0] + out[3]
    return s


CASES = {
    "P63 guidance": (guidance_pass, p63_args, loop_guidance),
    "P64 guidance": (guidance_pass, p64_args, loop_guidance),
    "ATT": (att, att_args, loop_att),
    "THROT": (throt, throt_args, loop_throt),
}


def first_call(name):
    """Child process: time the first call of one kernel (compile or cache load)."""
    fn, args, _ = CASES[name]
    a = args()
    t0 = time.perf_counter()
    fn(*a)
    print(f"{time.perf_counter() - t0:.6f}")


def first_call_in_subprocess(name, cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    r = subprocess.run([sys.executable, __file__, "--first-call", name], env=env, capture_output=True,
                       text=True, check=True)
    return float(r.stdout.strip().splitlines()[-1])


def warm_python(fn, a, n):
    fn(*a)
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            fn(*a)
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e6


def warm_compiled(loop, a, n):
    loop(10, *a)  # compile / load the loop
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        loop(n, *a)
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e6


def main():
    argv = [x for x in sys.argv[1:] if not x.startswith("--")]
    n = int(argv[0]) if argv else 100_000
    do_compile = "--no-compile" not in sys.argv and not NOJIT
    mode = "plain Python (APOLLO_DESCENT_NOJIT=1)" if NOJIT else "compiled (numba, cache=True)"
    print(f"benchmarks/kernels.py: {mode}; warm = best of 5 runs of N = {n} calls; constants luminary099")
    rows = []
    for name, (fn, args, loop) in CASES.items():
        a = args()
        comp = load = math.nan
        if do_compile:
            with tempfile.TemporaryDirectory(prefix="numba-cache-") as d:
                comp = first_call_in_subprocess(name, d)
                load = first_call_in_subprocess(name, d)
        py = warm_python(fn, a, max(1000, n // 20) if NOJIT else max(1000, n // 4))
        inner = math.nan if NOJIT else warm_compiled(loop, a, n)
        rows.append((name, comp, load, py, inner))
    print()
    print(f"{'kernel':14s} {'compile [s]':>12s} {'cache load [ms]':>16s} {'Python call [us]':>17s}"
          f" {'compiled [us]':>14s}")

    def cell(x, width, fmt):
        return f"{'-':>{width}s}" if math.isnan(x) else f"{x:{width}{fmt}}"

    for name, comp, load, py, inner in rows:
        print(f"{name:14s} {cell(comp, 12, '.2f')} {cell(load * 1e3, 16, '.1f')} {cell(py, 17, '.2f')}"
              f" {cell(inner, 14, '.3f')}")
    if do_compile:
        print("\ncompile: fresh process, empty NUMBA_CACHE_DIR (each kernel with all its callees);"
              " cache load: fresh process, same cache directory")


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--first-call":
        first_call(sys.argv[2])
    else:
        main()
