"""Warm cost of one ATT pass and one THROT pass (compiled).

Usage: python benchmarks/kernels_control.py [N]

Prints, for each kernel: the first-call time (numba compile, or load from the on-disk cache when
an earlier run has compiled it: ``cache=True``), the warm cost of a call from Python (includes the
dispatcher's argument unboxing, the LGCConstants tuple among them), and the warm cost inside
compiled code (what the closed loop pays), from a compiled loop of N calls.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from apollo_descent.jit import NOJIT, kernel
from apollo_descent.lgc.attitude import att, gimbal_matrix
from apollo_descent.lgc.constants import R695
from apollo_descent.lgc.throttle import throt

N = int(sys.argv[1]) if len(sys.argv) > 1 else 200_000
K = R695
DEG = math.pi / 180.0

# a P64-like ATT pass: 1 deg pitch change, window command, small thrust offset
thetaRB = np.array([0.3, -0.9, 0.1])
C = gimbal_matrix(0.3, -0.9 + 1.0 * DEG, 0.1 + 0.5 * DEG)
UNFCP = C[0].copy()
UNWCP = C[2].copy()
CBP = gimbal_matrix(0.3, -0.9, 0.1)
AFP = 2.0 * CBP[0] + np.array([0.0, 0.004, -0.002])
alpha = np.array([0.1, 0.05, 0.05])
ATT_ARGS = (UNFCP, UNWCP, 1, CBP, thetaRB, 0.001, -0.002, AFP, alpha, K)
# a throttling THROT pass
THROT_ARGS = (1.9, 1.85, 10000.0, 0.2, 40.0, 100.0, 100.2, 2.0, 98.2, K)


@kernel
def _loop_att(n, UNFCP, UNWCP, FLAG, CBP, thetaRB, UY, UZ, AFP, alpha, K):
    s = 0.0
    for i in range(n):
        out = att(UNFCP, UNWCP, FLAG, CBP, thetaRB, UY + 1e-12 * i, UZ, AFP, alpha, K)
        s += out[0][1] + out[6]
    return s


@kernel
def _loop_throt(n, AFC, AFP, MASS, dF, FCOLD, tSI, t, DT, tlast, K):
    s = 0.0
    for i in range(n):
        out = throt(AFC + 1e-12 * i, AFP, MASS, dF, FCOLD, tSI, t, DT, tlast, K)
        s += out[0] + out[3]
    return s


@kernel
def _only_constants(K):
    return K.FMAX


def bench(name, fn, args, loop):
    t0 = time.perf_counter()
    fn(*args)
    first = time.perf_counter() - t0
    n_py = min(N, 20_000) if NOJIT else N // 4
    t0 = time.perf_counter()
    for _ in range(n_py):
        fn(*args)
    py = (time.perf_counter() - t0) / n_py * 1e6
    line = f"{name:6s} first call {first * 1e3:9.1f} ms   warm from Python {py:7.2f} us"
    if not NOJIT:
        t0 = time.perf_counter()
        loop(10, *args)
        first_loop = time.perf_counter() - t0
        t0 = time.perf_counter()
        loop(N, *args)
        inner = (time.perf_counter() - t0) / N * 1e6
        line += f"   warm in compiled loop {inner:6.3f} us   (loop first call {first_loop * 1e3:.1f} ms)"
    print(line)


if __name__ == "__main__":
    mode = "plain Python (APOLLO_DESCENT_NOJIT=1)" if NOJIT else "compiled (numba, cache=True)"
    print(f"kernels_control: {mode}, N = {N}")
    print("first call = compile, or load from the on-disk cache if an earlier run compiled it")
    bench("ATT", att, ATT_ARGS, _loop_att)
    bench("THROT", throt, THROT_ARGS, _loop_throt)
    if not NOJIT:
        _only_constants(K)
        n = N // 4
        t0 = time.perf_counter()
        for _ in range(n):
            _only_constants(K)
        us = (time.perf_counter() - t0) / n * 1e6
        print(f"of which passing the LGCConstants tuple alone from Python costs {us:.2f} us per call")
