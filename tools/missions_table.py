"""Fly each built-in mission scenario and print the table for the README (issue 18).

    .venv/bin/python tools/missions_table.py [apollo11 apollo12 ...]

Per mission: P63 length (ignition to P64), the throttling time before P64 (throttle recovery to P64:
the loads were designed for about two minutes, Apollo 11 flew 121 s), the P64 entry state (true
altitude above the site, altitude rate, horizontal speed), the outcome and the propellant left at
touchdown; and the throttling time with the DPS stop thrust of the Apollo 11 press kit (9 870 lbf = 94.0 % of
46 706 N, docs/equations.md#deca-dps; the world's default is the LGC's FMAXPOS, 93.0 %), which explains the short
throttling (issue 18). apollo11-flown has its own fitted stop (94.4 %) and no such column.
"""

from __future__ import annotations

import sys

from apollo_descent import api

MISSIONS = ["apollo11", "apollo12", "apollo14", "apollo15", "apollo16", "apollo17"]
PRESS_KIT_STOP_PCT = 100.0 * 9870.0 * 4.4482216152605 / 46706.0  # 94.0 %: Apollo 11 press kit 9 870 lbf


def throttling_at_stop(name: str, stop_pct: float = PRESS_KIT_STOP_PCT) -> float:
    """Throttling time before P64 (s) with the DPS thrust at the stop set to ``stop_pct`` of rated."""
    r = api.fly(name, [f"vehicle.max_thrust_pct={stop_pct}"])
    rec, p64 = r.event("throttle_recovery"), r.event("p64")
    return p64["t"] - rec["t"] if (p64 and rec) else float("nan")


def row(name: str) -> dict:
    r = api.fly(name)
    ign, rec, p64 = r.event("ignition"), r.event("throttle_recovery"), r.event("p64")
    t_ign = ign["t"] if ign else 0.0
    out = {
        "mission": name,
        "outcome": r.outcome,
        "prop_left_kg": r.touchdown["propellant_remaining_kg"],
        "p63_s": p64["t"] - t_ign if p64 else float("nan"),
        "throttling_s": p64["t"] - rec["t"] if (p64 and rec) else float("nan"),
        "recovery_s": rec["t"] - t_ign if rec else float("nan"),
        "throttling_94_s": float("nan") if name == "apollo11-flown" else throttling_at_stop(name),
    }
    if p64:
        out.update(
            p64_alt_m=p64["altitude_m"], p64_vz_mps=p64["altitude_rate_mps"], p64_vh_mps=p64["horizontal_velocity_mps"]
        )
    return out


def main(argv) -> int:
    names = argv[1:] or MISSIONS
    print(
        "| mission | P63 length (s) | throttle recovery (s) | throttling before P64 (s) | P64 altitude (m) | "
        "P64 altitude rate (m/s) | P64 horizontal speed (m/s) | outcome | propellant at touchdown (kg) | "
        "throttling with a 94.0 % stop (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n in names:
        o = row(n)
        print(
            f"| {n} | {o['p63_s']:.0f} | {o['recovery_s']:.0f} | {o['throttling_s']:.0f} | "
            f"{o.get('p64_alt_m', float('nan')):.0f} | "
            f"{o.get('p64_vz_mps', float('nan')):.1f} | {o.get('p64_vh_mps', float('nan')):.1f} | {o['outcome']} | "
            f"{o['prop_left_kg']:.0f} | {o['throttling_94_s']:.0f} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
