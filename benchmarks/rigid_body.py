"""Cost of the LM's rigid body (world/rigid_body.py) in the Luminary closed loop.

    .venv/bin/python benchmarks/rigid_body.py [--rope FILE] [--padload FILE] [--runs 1] [--steps 200000]

Prints the compiled step's cost per call (a DAP-like jet and trim pattern), then flies apollo11
with Luminary 099 from P63 keying to touchdown with attitude_model "follow" and "rigid" in turn
(interleaved, ``--runs`` each: the machine may be shared, compare the ratio within one run) and
prints wall and CPU time, events, touchdown and the RCS record.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from agc_descent import _default  # noqa: E402  (the rope files, as benchmarks/agc_descent.py finds them)


def step_cost(n: int) -> float:
    """Seconds per rigid_step call from Python (numba dispatch included)."""
    from apollo_descent.world import rigid_body as rb

    X = rb.new_state(0.1, -1.2, 0.05)
    on = np.zeros(rb.N_ON)
    out = np.zeros(rb.NOUT)
    rb.rigid_step(X, on, 0.02, 40000.0, 12000.0, 0.005, 0.008, 2844.0, out)
    t0 = time.perf_counter()
    for k in range(n):
        on[8] = on[10] = 0.014 if k % 5 == 0 else 0.0
        on[17] = 0.02 if k % 50 < 25 else 0.0
        on[16] = 0.02 - on[17]
        rb.rigid_step(X, on, 0.02, 40000.0, 12000.0, 0.005, 0.008, 2844.0, out)
    return (time.perf_counter() - t0) / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rope", type=Path, default=_default("Luminary099.binsource"))
    ap.add_argument("--padload", type=Path, default=_default("padloads/apollo11-lgc-padload.txt"))
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--steps", type=int, default=200000)
    a = ap.parse_args()
    from apollo_descent import api
    from apollo_descent.sim.agc_loop import fly_luminary

    print(f"rigid_step: {step_cost(a.steps) * 1e6:.2f} us per call from Python "
          f"(a 763 s powered descent at 50 Hz: {38150 * step_cost(a.steps):.2f} s)")
    sc = api.load_scenario("apollo11")
    for k in range(a.runs):
        for model in ("follow", "rigid"):
            w0, p0 = time.perf_counter(), time.process_time()
            out = fly_luminary(sc, a.rope, a.padload, t_max=1400.0, attitude_model=model)
            w, p = time.perf_counter() - w0, time.process_time() - p0
            ev = {}
            for t, e in out["events"]:
                ev.setdefault(e, t)
            td = out["surface"]
            print(f"run {k + 1} {model:6s}: wall {w:6.2f} s, CPU {p:6.2f} s; ignition "
                  f"{ev.get('ignition', math.nan):.1f} P64 {ev.get('P64', math.nan):.1f} P65 "
                  f"{ev.get('P65', math.nan):.1f} touchdown"
                  f" {ev.get('touchdown', math.nan):.1f} s, {out['mass']:.1f} kg, {td['vertical_speed']:.2f} m/s down,"
                  f" {td['horizontal_speed']:.2f} m/s across, {td['distance_to_site']:.0f} m from the site;"
                  f" alarms {out['alarms']}")
            att = out["attitude"]
            if att["model"] == "rigid":
                print(f"    RCS: {att['firings']} jet firings, {att['jet_seconds']:.1f} jet-s, "
                      f"{att['rcs_propellant_kg']:.1f} kg; trim drives {att['trim_drives']}, gimbal final "
                      f"({att['gimbal_deg'][0]:.2f}, {att['gimbal_deg'][1]:.2f}) deg, largest "
                      f"{att['gimbal_max_deg']:.2f} deg; largest attitude error in powered flight "
                      f"{att['attitude_error_max_deg']:.2f} deg at {att['attitude_error_max_at_s']:.1f} s")


if __name__ == "__main__":
    main()
