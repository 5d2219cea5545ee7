"""Wall time of the default studies (apollo-descent study redesignation|gains), warm, and the cost of
the guidance options per flight. Usage: python benchmarks/study.py [--write DIR]"""

from __future__ import annotations

import sys
import time

import numpy as np


def main() -> None:
    outdir = sys.argv[sys.argv.index("--write") + 1] if "--write" in sys.argv else None
    t0 = time.perf_counter()
    from apollo_descent.lgc.guidance import gains_from_period_damping
    from apollo_descent.study.common import fly_case, study_raw, study_targets
    from apollo_descent.study.gains import run_gains_study
    from apollo_descent.study.redesignation import run_redesignation_study

    targets = study_targets()
    raw = study_raw(targets)
    fly_case(raw, {})
    print(f"first flight incl. imports, targets ({targets.source}) and compile or cache load: "
          f"{time.perf_counter() - t0:.2f} s")
    KR, KV = gains_from_period_damping(-1.0, 1.0)
    variants = (("explicit (flown)", {}), ("implicit Eq 3", {"GUIDMODE_APPR": 1.0, "KR_APPR": KR, "KV_APPR": KV}),
                ("alternate T", {"TCRIT_APPR": 1.0}))
    for name, const in variants:
        ts = []
        for _ in range(10):
            t = time.perf_counter()
            fly_case(raw, const)
            ts.append(time.perf_counter() - t)
        print(f"  warm flight with the guidance log, {name}: median {1e3 * np.median(ts):.1f} ms")
    t = time.perf_counter()
    red = run_redesignation_study()
    t_red = time.perf_counter() - t
    print(f"study redesignation (default grid, {len(red.cases) + len(red.baselines)} flights): {t_red:.2f} s")
    t = time.perf_counter()
    gains = run_gains_study()
    t_gains = time.perf_counter() - t
    print(f"study gains (default grid, {len(gains.table)} points): {t_gains:.2f} s")
    if outdir:
        t = time.perf_counter()
        red.write(outdir)
        gains.write(outdir)
        print(f"tables and plots written to {outdir}: {time.perf_counter() - t:.2f} s")


if __name__ == "__main__":
    main()
