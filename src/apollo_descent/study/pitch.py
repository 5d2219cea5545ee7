"""The terminal-pitch study of the braking phase: target and fly each terminal pitch and compare
the propellant used until the braking terminus (R-695 chose about 60 deg for minimum propellant)."""

from __future__ import annotations

import math


def propellant_at_T(result, T_end) -> float:
    """Propellant used until the braking phase's target-referenced time reaches T_end: the last P63
    pass at (t, T) puts T = T_end at t + (T_end - T); the history is interpolated there. NaN when
    the flight has no P63 pass with a finite time."""
    import numpy as np

    last = result.info.get("last_p63_pass", {})
    t_last, T_last = last.get("t"), last.get("T")
    if t_last is None or T_last is None or not (math.isfinite(t_last) and math.isfinite(T_last)):
        return float("nan")
    h = result.history_arrays
    t_star = t_last + (T_end - T_last)
    prop = np.asarray(h["propellant_kg"], float)
    return float(prop[0] - np.interp(t_star, np.asarray(h["t"], float), prop))


def pitch_sweep(target, constraints: dict, constraints_arg, pitches, scenario=None, overrides=None,
                progress=None) -> dict:
    """Target (``target``: :func:`apollo_descent.api.target`, handed in) and fly each terminal pitch.

    Returns {"rows": [{"pitch_deg", "result", "to_tbrf_kg"}...], "best": the converged row of least
    propellant to the braking terminus or None, "at_edge": True when that row is the first or last
    pitch of the range (the minimum may lie outside it)}. ``progress(row)`` after each pitch.
    """
    rows = []
    for p in pitches:
        res = target(constraints_arg, scenario=scenario, overrides=overrides or None, fit_coefficients=False,
                     terminal_pitch_deg=p)
        row = {"pitch_deg": p, "result": res, "to_tbrf_kg": propellant_at_T(res.flight, constraints["braking"].TBRF)}
        rows.append(row)
        if progress is not None:
            progress(row)
    ok = [r for r in rows if r["result"].converged and math.isfinite(r["to_tbrf_kg"])]
    best = min(ok, key=lambda r: r["to_tbrf_kg"]) if ok else None
    at_edge = best is not None and len(rows) > 1 and best["pitch_deg"] in (rows[0]["pitch_deg"], rows[-1]["pitch_deg"])
    return {"rows": rows, "best": best, "at_edge": at_edge}
