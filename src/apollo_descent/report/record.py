"""A flight against the Apollo 11 record (package data ``records/apollo11.toml``): differences and a plot.

The record's altitude and altitude rate are the DSKY's, i.e. the **onboard** (navigated) values, so
the flight's onboard altitude (history ``nav_altitude_m``) and onboard altitude rate (true rate plus
``nav_alt_rate_err_mps``) are compared with them. The DSKY speed R1 in N63 is the inertial speed;
the flight's is approximated by the surface-relative horizontal speed plus the Moon's surface
rotation at the site (about 4.6 m/s, Apollo 11 flew eastward near the equator) combined with the
vertical rate. Event times are seconds from ignition in both.
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources

import numpy as np

OMEGA_R = 2.6617e-6 * 1735418.0  # m/s, lunar surface rotation speed at the Apollo 11 site
#: flight event name -> record event name
EVENTS = {"throttle_recovery": "throttle_recovery", "p64": "p64", "antenna_position_2": "antenna_position_2",
          "v57_lr_permit": "v57_lr_permit", "redesignation": "redesignation", "p66": "p66",
          "low_level": "low_level", "touchdown": "touchdown"}
#: the goals of issue 18: (quantity, target, tolerance, unit)
GOALS = [("throttle_recovery_t", 386.0, 5.0, "s"), ("p64_t", 507.0, 3.0, "s"),
         ("p64_altitude_m", 2173.0, 60.0, "m"), ("p64_altitude_rate_mps", -38.1, 2.0, "m/s"),
         ("first_radar_delta_h_m", -853.4, 150.0, "m")]


def load_record(name: str = "apollo11") -> dict:
    """The record table (events, DSKY rows, radar, masses) of the package data."""
    path = resources.files("apollo_descent") / "records" / f"{name}.toml"
    with path.open("rb") as f:
        rec = tomllib.load(f)
    cols = rec["dsky"]["columns"]
    rec["dsky"]["table"] = {c: np.array([float(r[i]) for r in rec["dsky"]["rows"]]) for i, c in enumerate(cols)}
    return rec


def _at(h, t, col):
    tt = np.asarray(h["t"])
    y = np.asarray(h[col], float)
    ok = np.isfinite(tt) & np.isfinite(y)
    if not ok.any() or t < tt[ok][0] or t > tt[ok][-1]:
        return math.nan
    return float(np.interp(t, tt[ok], y[ok]))


def onboard_series(result) -> dict:
    """Onboard altitude, onboard altitude rate, approximate inertial speed, radar Delta-H, against t."""
    h = result.history_arrays
    t = np.asarray(h["t"], float)
    vr = np.asarray(h["altitude_rate_mps"], float)
    return {"t": t, "altitude_m": np.asarray(h["nav_altitude_m"], float),
            "altitude_rate_mps": vr + np.nan_to_num(np.asarray(h["nav_alt_rate_err_mps"], float)),
            "speed_mps": np.hypot(np.asarray(h["horizontal_velocity_mps"], float) + OMEGA_R, vr),
            "forward_mps": np.asarray(h["forward_velocity_mps"], float),
            "lr_delta_h_m": np.asarray(h["lr_delta_h_m"], float),
            "true_altitude_m": np.asarray(h["altitude_m"], float)}


def first_radar_delta_h(result) -> tuple[float, float]:
    """(t, Delta-H) of the first landing-radar altitude reading (radar minus onboard) of the flight."""
    e = result.event("lr_altitude_update")
    if e is None:
        return math.nan, math.nan
    return float(e["t"]), float(e["detail"])


def compare(result, rec: dict | None = None) -> dict:
    """The flight's differences from the record: events, DSKY rows, first radar Delta-H, masses, goals."""
    rec = rec or load_record()
    s = onboard_series(result)
    out: dict = {"events": [], "dsky": [], "goals": []}
    for fname, rname in EVENTS.items():
        e = result.event(fname)
        t_rec = rec["events"].get(rname, [math.nan])[0]
        t_fl = float(e["t"]) if e else math.nan
        out["events"].append({"event": rname, "record_t": t_rec, "flight_t": t_fl, "diff_s": t_fl - t_rec})
    tab = rec["dsky"]["table"]
    for i, t in enumerate(tab["t_s"]):
        row = {"t": float(t), "noun": int(tab["noun"][i])}
        for col in ("altitude_m", "altitude_rate_mps", "speed_mps"):
            want = float(tab[col][i])
            col_fl = "forward_mps" if (col == "speed_mps" and row["noun"] == 60) else col
            got = _at(s, float(t), col_fl)
            row[col] = (want, got, got - want)
        out["dsky"].append(row)
    t_dh, dh = first_radar_delta_h(result)
    out["first_radar"] = {"flight_t": t_dh, "flight_m": dh, "record_t": rec["radar"]["first_delta_h_t_s"],
                          "record_m": rec["radar"]["first_delta_h_nominal_m"],
                          "diff_m": dh - rec["radar"]["first_delta_h_nominal_m"]}
    p64 = result.event("p64")
    rec_ = result.event("throttle_recovery")
    tp = float(p64["t"]) if p64 else math.nan
    vals = {"throttle_recovery_t": float(rec_["t"]) if rec_ else math.nan, "p64_t": tp,
            "p64_altitude_m": _at(s, tp, "altitude_m"), "p64_altitude_rate_mps": _at(s, tp, "altitude_rate_mps"),
            "first_radar_delta_h_m": dh}
    for q, target, tol, unit in GOALS:
        v = vals[q]
        out["goals"].append({"quantity": q, "target": target, "tolerance": tol, "unit": unit, "flight": v,
                             "diff": v - target, "met": bool(abs(v - target) <= tol)})
    m0 = result.history_arrays["mass_kg"][0]
    mtd = result.info.get("mass_final_kg", math.nan)
    out["masses"] = {"flight_expended_kg": float(m0 - mtd), "record_expended_kg": rec["masses"]["expended_kg"],
                     "flight_landing_kg": float(mtd), "record_landing_kg": rec["masses"]["landing_kg"],
                     "flight_propellant_left_kg": float(result.touchdown["propellant_remaining_kg"])}
    return out


def format_comparison(c: dict) -> str:
    """The printed table of :func:`compare`."""
    lines = ["event                 record s  flight s   diff s"]
    for e in c["events"]:
        lines.append(f"{e['event']:<20} {e['record_t']:>9.1f} {e['flight_t']:>9.1f} {e['diff_s']:>+8.1f}")
    lines.append("")
    lines.append("   t  N   onboard altitude m (rec/flt/diff)   altitude rate m/s (rec/flt/diff)   "
                 "speed m/s (rec/flt/diff)")
    for r in c["dsky"]:
        a, v, sp = r["altitude_m"], r["altitude_rate_mps"], r["speed_mps"]
        lines.append(f"{r['t']:>4.0f} {r['noun']:>2}   {a[0]:>7.0f} {a[1]:>7.0f} {a[2]:>+6.0f}"
                 f"          {v[0]:>6.1f} {v[1]:>6.1f} {v[2]:>+5.1f}          "
                 + ("   (N64: no speed)" if r["noun"] == 64 else f"{sp[0]:>6.1f} {sp[1]:>6.1f} {sp[2]:>+5.1f}"))
    fr = c["first_radar"]
    lines.append("")
    lines.append(f"first radar altitude difference: flight {fr['flight_m']:+.0f} m at {fr['flight_t']:.0f} s, record "
             f"{fr['record_m']:+.0f} m at {fr['record_t'][0]:.0f}-{fr['record_t'][1]:.0f} s "
                 f"(diff {fr['diff_m']:+.0f} m)")
    m = c["masses"]
    lines.append(f"mass expended ignition -> touchdown: flight {m['flight_expended_kg']:.0f} kg, record (DOI cutoff -> "
             f"landing) {m['record_expended_kg']:.0f} kg; landing mass {m['flight_landing_kg']:.0f} / "
             f"{m['record_landing_kg']:.0f} kg; flight propellant left {m['flight_propellant_left_kg']:.0f} kg")
    lines.append("")
    lines.append("goal (issue 18)             target      flight     diff   met")
    for g in c["goals"]:
        lines.append(f"{g['quantity']:<26} {g['target']:>8.1f} +/-{g['tolerance']:<5g} {g['flight']:>8.1f} "
                 f"{g['diff']:>+7.1f}   {'yes' if g['met'] else 'NO'}")
    return "\n".join(lines)


def plot_comparison(result, path, rec: dict | None = None):
    """PNG: onboard altitude, altitude rate, speed against time over the record's DSKY points, the
    record's and the flight's event times, and the radar altitude difference."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rec = rec or load_record()
    s = onboard_series(result)
    tab = rec["dsky"]["table"]
    fig = Figure(figsize=(9, 11))
    FigureCanvasAgg(fig)
    axs = fig.subplots(4, 1, sharex=True)
    rows = [("altitude_m", "onboard altitude (m)"), ("altitude_rate_mps", "onboard altitude rate (m/s)"),
            ("speed_mps", "speed (m/s): N63 inertial, N60 forward")]
    for ax, (col, label) in zip(axs[:3], rows, strict=False):
        y = s[col]
        if col == "speed_mps":
            ax.plot(s["t"], s["forward_mps"], color="0.6", lw=1, label="flight forward")
        ax.plot(s["t"], y, lw=1.5, label=f"flight ({result.scenario})")
        ax.plot(tab["t_s"], tab[col], "o", color="k", ms=5, label="record (DSKY)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axs[0].plot(s["t"], s["true_altitude_m"], "--", color="0.5", lw=1, label="flight true altitude")
    axs[0].legend(fontsize=8)
    axs[2].legend(fontsize=8)
    ax = axs[3]
    ax.plot(s["t"], s["lr_delta_h_m"], lw=1.2, label="flight radar - onboard")
    r = rec["radar"]
    ax.plot(r["first_delta_h_t_s"], r["first_delta_h_m"], "s", color="k", label="record first N68")
    ax.set_ylabel("radar altitude difference (m)")
    ax.set_xlabel("time from ignition (s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    for fname, rname in EVENTS.items():
        t_rec = rec["events"].get(rname, [math.nan])[0]
        e = result.event(fname)
        for a in axs:
            if math.isfinite(t_rec):
                a.axvline(t_rec, color="k", lw=0.6, ls=":")
            if e is not None:
                a.axvline(e["t"], color="tab:red", lw=0.6, ls="--")
        if math.isfinite(t_rec):
            axs[0].annotate(rname, (t_rec, axs[0].get_ylim()[1]), rotation=90, fontsize=6, va="top")
    fig.suptitle("flight (red dashed events) against the Apollo 11 record (black dotted events)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
