"""Speed of the closed-loop descent flown by the emulated Luminary (sim/agc_loop.py).

    .venv/bin/python benchmarks/agc_descent.py [--rope FILE] [--padload FILE] [--runs 2] [--rr-load]

Flies apollo11 from P63 keying to the surface (or 1400 s) with Luminary 099 and prints, per run,
the simulated flight time, wall and process CPU time and the real-time factor (goal of issue 17:
at least 100x, 756 s of flight in under 7.6 s; the machine may be shared, so the CPU figure is the
one to compare). The first run includes the emulator's compile when the cache is cold.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _default(name: str) -> Path:
    env = os.environ.get("APOLLO_DESCENT_ROPE")
    if env and name.endswith(".binsource"):
        p = Path(env)
        return p / name if p.is_dir() else p
    return (ROOT / ".." / "shared" / "rope" / name).resolve()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rope", type=Path, default=_default("Luminary099.binsource"))
    ap.add_argument("--padload", type=Path, default=_default("padloads/apollo11-lgc-padload.txt"))
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--rr-load", action="store_true", help="with the RR CDU load of Apollo 11 ([agc] rr_cdu_load)")
    a = ap.parse_args()
    from apollo_descent import api
    from apollo_descent.sim.agc_loop import agc_result, fly_luminary

    sc = api.load_scenario("apollo11", ["computer=luminary099"])
    for k in range(a.runs):
        w0, p0 = time.perf_counter(), time.process_time()
        # the flight as api.fly flies it (landing radar, the recorder), without building the Result
        out = fly_luminary(sc, a.rope, a.padload, t_max=1400.0, record_dt=sc.values["sim"]["history_interval"],
                           landing_radar=True, v57_at_data_good=True, rr_cdu_pps=6400.0 if a.rr_load else 0.0)
        w, p = time.perf_counter() - w0, time.process_time() - p0
        t_end = out["history"][-1][0] if out["history"] else 0.0
        ign = next((t for t, e in out["events"] if e == "ignition"), float("nan"))
        powered = t_end - ign
        w1 = time.perf_counter()
        r = agc_result(sc, out)
        w_res = time.perf_counter() - w1
        print(f"run {k + 1}: {t_end:7.1f} s from keying ({powered:6.1f} s powered), wall {w:6.2f} s "
              f"({t_end / w:5.0f}x real time), CPU {p:6.2f} s ({t_end / p:5.0f}x); "
              f"powered flight {powered / w:5.0f}x wall; Result ({r.outcome}) built in {w_res:.2f} s")


if __name__ == "__main__":
    main()
