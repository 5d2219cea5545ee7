"""Estimate Apollo 11's PDI navigation error (and the two orbit/engine quantities it trades against)
from the record: a small grid fit of the apollo11-flown scenario.

    .venv/bin/python tools/fit_apollo11_flown.py [--fine | --local]

``--local``: a finer grid around the scenario's values (81 flights), the re-fit after the radar velocity
read timing became the program's own (issue 18): best at 450 m, -5200 m, perilune 14 800 m, 94.4 %.

Free: the onboard-minus-true altitude and downrange errors at PDI, the true perilune altitude (the
record's DSKY shows the ONBOARD altitude, 15 231 m at ignition, so true altitude + error is pinned),
and the DPS thrust at the throttle stop (the world's 93.0 % of 46 706 N is an assumption: the
throttle-recovery time moves about 14 s per 1 % of thrust). Fitted to: the throttle recovery (386 s,
weight 1/2 s), P64 time (507 s, 1/1.5 s), P64 onboard altitude and rate (2173 m, 1/30 m; -38.1 m/s,
1/1 m/s), the first radar altitude difference (-853 m, 1/75 m) and the onboard altitude at 0, 294, 340
and 386 s (1/100 m). Prints each grid point's cost and the best one.
"""

from __future__ import annotations

import itertools
import math
import sys

from apollo_descent import api
from apollo_descent.report.record import compare, load_record
from apollo_descent.sim.scenario import load_scenario

REC = load_record()


def cost(h0, d0, peri, fmax):
    sc = load_scenario(
        "apollo11-flown",
        overrides=[
            f"navigation.initial_altitude_error='{h0} m'",
            f"navigation.initial_downrange_error='{d0} m'",
            f"orbit.perilune_altitude='{peri} m'",
            f"vehicle.max_thrust_pct={fmax}",
        ],
    )
    r = api.fly(sc)
    c = compare(r, REC)
    g = {x["quantity"]: x["diff"] for x in c["goals"]}
    res = [
        g["throttle_recovery_t"] / 2.0,
        g["p64_t"] / 1.5,
        g["p64_altitude_m"] / 30.0,
        g["p64_altitude_rate_mps"] / 1.0,
        g["first_radar_delta_h_m"] / 75.0,
    ]
    res += [row["altitude_m"][2] / 100.0 for row in c["dsky"] if row["t"] in (0.0, 294.0, 340.0, 386.0)]
    res = [x if math.isfinite(x) else 30.0 for x in res]
    return sum(x * x for x in res), g, r.outcome


def main(argv) -> int:
    fine = "--fine" in argv
    if "--local" in argv:
        grid = itertools.product([450, 500, 550], [-5200, -4600, -4000], [14500, 14650, 14800], [94.2, 94.4, 94.6])
    elif fine:  # around the coarse optimum
        grid = itertools.product([350, 500, 650], [-4000, -3000, -2000], [14500, 14650, 14800], [94.0, 94.4, 94.8])
    else:
        grid = itertools.product([600, 850, 1100], [-6500, -4800, -3000], [14200, 14600, 15000], [93.0, 93.5, 94.0])
    best = None
    for h0, d0, peri, f in grid:
        j, g, out = cost(h0, d0, peri, f)
        print(
            f"h0 {h0:5.0f} d0 {d0:6.0f} peri {peri:6.0f} fmax {f:5.2f}  cost {j:8.1f}  "
            + "  ".join(f"{k} {v:+.1f}" for k, v in g.items())
            + f"  {out}",
            flush=True,
        )
        if best is None or j < best[0]:
            best = (j, h0, d0, peri, f)
    print(
        f"best: cost {best[0]:.1f} at altitude error {best[1]} m, downrange error {best[2]} m, "
        f"perilune {best[3]} m, max thrust {best[4]} %"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
