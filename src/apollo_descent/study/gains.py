"""The implicit guidance-parameter plane (R-695: "Implicit guidance-parameter space is one quadrant of
the zeta, P/T plane ... Explicit guidance-parameter space is a single point in either plane").

Each point (zeta, P/T) gives K_R, K_V by Eqs 5-6; the r695 descent (perfect navigation) is flown
with the implicit equation in P64 (P63 as flown), once for each criterion for T (Eq 12, or zero
downrange position error), without a redesignation and, optionally, with one (default EL +3 clicks
at P64 + 30 s). Reported per point: outcome, propellant to touchdown, touchdown miss distance,
the deviation from the reference path at the P64 terminus, and for the redesignated flight its
propellant penalty and the 1/e times of the deviation it added (as in :mod:`.redesignation`).
The explicit point (zeta = sqrt 3/2, P/T = -pi/sqrt 3: K_R = 12, K_V = -6) is always in the grid.
"""

# R-695 symbols keep the report's spelling (K_R, K_V, T), as in lgc/ and sim/
# ruff: noqa: N803, N806

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .common import (
    decay_time,
    deviation_series,
    excess_over,
    fly_case,
    implicit_gains,
    study_raw,
    study_targets,
    text_table,
)
from .defaults import (  # noqa: F401  (QUICK_* re-exported for callers)
    CRITERIA,
    DEFAULT_DAMPINGS,
    DEFAULT_PERIOD_RATIOS,
    DEFAULT_REDESIGNATION,
    EXPLICIT_DAMPING,
    EXPLICIT_PERIOD_RATIO,
    QUICK_DAMPINGS,
    QUICK_PERIOD_RATIOS,
)

CRITERION_LABELS = {"eq12": "T from Eq 12 (downrange jerk)", "position": "T from zero downrange position error"}
PLOT_FILES = ("gains_plane.png",)
TABLE_FILES = ("gains_plane.csv", "gains_note.txt")


def _with_explicit(values, explicit) -> list[float]:
    vals = [float(v) for v in values]
    if not any(math.isclose(v, explicit, rel_tol=1e-6) for v in vals):
        vals.append(explicit)
    return sorted(vals)


@dataclass
class GainsStudy:
    table: object  # DataFrame, one row per (criterion, zeta, P/T)
    note: str
    redesignation: dict | None
    targets_source: str

    def write(self, outdir) -> list[Path]:
        outdir = Path(outdir)
        outdir.mkdir(parents=True, exist_ok=True)
        p = outdir / TABLE_FILES[0]
        self.table.to_csv(p, index=False)
        q = outdir / TABLE_FILES[1]
        q.write_text(self.render() + "\n", encoding="utf-8")
        return [p, q, *plot_gains_study(self, outdir)]

    def render(self) -> str:
        cols = ["criterion", "zeta", "P_over_T", "K_R", "K_V", "outcome", "propellant_kg", "miss_m", "p64_end_dev_m"]
        if self.redesignation is not None:
            cols += ["penalty_kg", "redes_outcome", "tau_pos_s", "tau_vel_s"]
        body = text_table(self.table[cols], 2, keys=3)  # within 100 columns, n/a for what was not measured
        red = ("no redesignation" if self.redesignation is None else
               f"redesignation AZ {self.redesignation['az']:+d}, EL {self.redesignation['el']:+d} at P64 + "
               f"{self.redesignation['after_p64']:g} s")
        return "\n".join(["R-695 implicit guidance-parameter plane (zeta, P/T), P64 implicit, r695 descent, perfect "
                          f"navigation; {red}", f"targets: {self.targets_source}", "", body, "", self.note])


def run_gains_study(dampings=DEFAULT_DAMPINGS, period_ratios=DEFAULT_PERIOD_RATIOS, criteria=tuple(CRITERIA),
                    redesignation: dict | None = DEFAULT_REDESIGNATION, progress=None) -> GainsStudy:
    """Fly the grid. ``redesignation`` {after_p64, az, el} or None; ``progress(done, total)``."""
    import pandas as pd

    bad = [c for c in criteria if c not in CRITERIA]
    if bad or not criteria:
        raise InputError(f"--criterion: {bad[0] if bad else criteria!r} is unknown; allowed: {', '.join(CRITERIA)}")
    zs = _with_explicit(dampings, EXPLICIT_DAMPING)
    pts = _with_explicit(period_ratios, EXPLICIT_PERIOD_RATIO)
    for z in zs:
        if not (0.0 <= z <= 10.0):
            raise InputError(f"--zeta: {z!r} is not a damping ratio between 0 and 10")
    for pt in pts:
        if not (-20.0 <= pt < 0.0):
            raise InputError(f"--period-ratio: {pt!r} is not a period ratio P/T between -20 and 0 (T < 0)")
    targets = study_targets()
    raw = study_raw(targets)
    TGA = targets.approach
    per_point = 2 if redesignation is not None else 1
    total = len(criteria) * len(zs) * len(pts) * per_point
    done = 0
    rows = []
    for crit in criteria:
        for z in zs:
            for pt in pts:
                KR, KV = implicit_gains(pt, z)
                const = {"GUIDMODE_APPR": 1.0, "KR_APPR": KR, "KV_APPR": KV, "TCRIT_APPR": CRITERIA[crit]}
                base = fly_case(raw, const)
                done += 1
                if progress:
                    progress(done, total)
                bser = deviation_series(base, TGA)
                explicit = math.isclose(z, EXPLICIT_DAMPING, rel_tol=1e-6) and math.isclose(
                    pt, EXPLICIT_PERIOD_RATIO, rel_tol=1e-6)
                row = {"criterion": crit, "zeta": z, "P_over_T": pt, "K_R": KR, "K_V": KV, "explicit_point": explicit,
                       "outcome": base.outcome, "propellant_kg": base.propellant_used_kg,
                       "miss_m": float(base.touchdown["miss_distance_m"]), "alarms": len(base.alarms),
                       "p64_end_dev_m": float(np.linalg.norm(bser["eR"][-1])) if len(bser["t"]) else math.nan,
                       "p64_end_vel_dev_mps": float(np.linalg.norm(bser["eV"][-1])) if len(bser["t"]) else math.nan}
                if redesignation is not None:
                    r = fly_case(raw, const, [dict(redesignation)])
                    done += 1
                    if progress:
                        progress(done, total)
                    row.update(_redesignation_metrics(r, base, bser, TGA))
                rows.append(row)
    table = pd.DataFrame(rows)
    return GainsStudy(table=table, note=gains_note(table, redesignation), redesignation=redesignation,
                      targets_source=targets.source)


def _redesignation_metrics(r, base, bser, TGA) -> dict:
    out = {"penalty_kg": r.propellant_used_kg - base.propellant_used_kg, "redes_outcome": r.outcome,
           "redes_miss_m": float(r.touchdown["miss_distance_m"]), "tau_pos_s": math.nan, "tau_vel_s": math.nan}
    ser = deviation_series(r, TGA)
    red = np.flatnonzero(ser["redesignated"])
    if len(red):
        t0 = float(ser["t"][red[0]])
        for key, col, floor in (("eR", "tau_pos_s", 10.0), ("eV", "tau_vel_s", 0.1)):
            t, mag = excess_over(ser, bser, key)
            out[col] = decay_time(t, mag, t0 + 1.0, floor, peak_window=8.0)[0]
    return out


def gains_note(table, redesignation) -> str:
    """What the plane shows, in numbers."""
    lines = ["Closing note: the implicit guidance-parameter plane", ""]
    for crit in dict.fromkeys(table["criterion"]):
        d = table[table["criterion"] == crit]
        ex = d[d["explicit_point"]]
        landed = d[d["outcome"] == "landed"]
        lines.append(f"{CRITERION_LABELS[crit]}: {len(landed)} of {len(d)} points land.")
        if not ex.empty:
            e = ex.iloc[0]
            s = (f"  explicit point (K_R 12, K_V -6): {e['propellant_kg']:.1f} kg, miss {e['miss_m']:.1f} m, "
                 f"P64-terminus deviation {e['p64_end_dev_m']:.1f} m")
            if redesignation is not None:
                s += f"; redesignation penalty {e['penalty_kg']:.1f} kg, 1/e times {e['tau_pos_s']:.0f} s / " \
                     f"{e['tau_vel_s']:.0f} s (position / velocity)"
            lines.append(s + ".")
        if not landed.empty:
            b = landed.loc[landed["propellant_kg"].idxmin()]
            lines.append(f"  least propellant (landed): {b['propellant_kg']:.1f} kg at zeta {b['zeta']:.2f}, "
                         f"P/T {b['P_over_T']:.2f} (K_R {b['K_R']:.1f}, K_V {b['K_V']:.1f}).")
            if redesignation is not None:
                ok = landed[(landed["redes_outcome"] == "landed") & np.isfinite(landed["tau_pos_s"])]
                if not ok.empty:
                    f = ok.loc[ok["tau_pos_s"].idxmin()]
                    c = ok.loc[ok["penalty_kg"].idxmin()]
                    lines.append(f"  fastest position decay after the redesignation: {f['tau_pos_s']:.0f} s at zeta "
                                 f"{f['zeta']:.2f}, P/T {f['P_over_T']:.2f} (penalty {f['penalty_kg']:.1f} kg); "
                                 f"smallest penalty {c['penalty_kg']:.1f} kg at zeta {c['zeta']:.2f}, "
                                 f"P/T {c['P_over_T']:.2f}.")
        fails = d[d["outcome"] != "landed"]
        if not fails.empty:
            pairs = ", ".join(f"({r['zeta']:.2f}, {r['P_over_T']:.2f})" for _, r in fails.iterrows())
            lines.append(f"  not landed (zeta, P/T): {pairs}.")
        if redesignation is not None:
            rf = d[(d["outcome"] == "landed") & (d["redes_outcome"] != "landed")]
            lines.append(f"  with the redesignation {int((d['redes_outcome'] == 'landed').sum())} of {len(d)} land"
                         + ("" if rf.empty else "; of the nominally landing points these do not (zeta, P/T): "
                            + ", ".join(f"({r['zeta']:.2f}, {r['P_over_T']:.2f}) {r['redes_outcome']}"
                                        for _, r in rf.iterrows())) + ".")
    lines.append("")
    lines.append("Read with the plot: shorter periods (|P/T| small) are larger gains (K_R = (2 pi T/P)^2); the "
                 "failures above mark where gains, damping and T criterion do not work together.")
    return "\n".join(lines)


def plot_gains_study(study: GainsStudy, outdir) -> list[Path]:
    """Heat maps of the plane, one row per T criterion; the explicit point is starred."""

    t = study.table
    crits = list(dict.fromkeys(t["criterion"]))
    metrics = [("propellant_kg", "propellant to touchdown [kg]"), ("p64_end_dev_m", "P64-terminus deviation [m]"),
               ("miss_m", "touchdown miss [m]")]
    if study.redesignation is not None:
        metrics += [("penalty_kg", "redesignation penalty [kg]"), ("tau_pos_s", "1/e time, position [s]")]
    from ..report.style import figure as _style_figure

    fig = _style_figure(3.6 * len(metrics) + 0.5, 3.4 * len(crits) + 0.6)
    axes = fig.subplots(len(crits), len(metrics), squeeze=False)
    fig.suptitle("implicit guidance-parameter plane (Eqs 5-6), P64; * = explicit point K_R 12, K_V -6; "
                 "x = not landed")
    zs = sorted(dict.fromkeys(t["zeta"]))
    pts = sorted(dict.fromkeys(t["P_over_T"]))
    for i, crit in enumerate(crits):
        d = t[t["criterion"] == crit]
        for j, (col, title) in enumerate(metrics):
            ax = axes[i, j]
            Z = np.full((len(zs), len(pts)), np.nan)
            fail = np.zeros_like(Z, dtype=bool)
            for _, r in d.iterrows():
                a, b = zs.index(r["zeta"]), pts.index(r["P_over_T"])
                Z[a, b] = r[col]
                out = r["redes_outcome"] if col in ("penalty_kg", "tau_pos_s") else r["outcome"]
                fail[a, b] = out != "landed"
            shown = np.where(fail, np.nan, Z)
            finite = shown[np.isfinite(shown)]
            vmin, vmax = (np.percentile(finite, 2), np.percentile(finite, 98)) if finite.size else (0.0, 1.0)
            im = ax.imshow(shown, origin="lower", aspect="auto", cmap="viridis", vmin=vmin,
                           vmax=vmax if vmax > vmin else vmin + 1.0)
            fig.colorbar(im, ax=ax, shrink=0.85)
            ax.grid(False)  # no grid over the cells (the package style grids every axes)
            for a in range(len(zs)):
                for b in range(len(pts)):
                    if fail[a, b]:
                        ax.plot(b, a, "x", color="#d62728", ms=8, mew=2)
                    elif np.isfinite(Z[a, b]):
                        # dark text on the light (yellow) end of viridis, white on the dark end
                        r_, g_, b_, _ = im.cmap(im.norm(Z[a, b]))
                        ink = "k" if 0.299 * r_ + 0.587 * g_ + 0.114 * b_ > 0.5 else "w"
                        ax.text(b, a, f"{Z[a, b]:.0f}", ha="center", va="center", fontsize=6, color=ink)
            ex = d[d["explicit_point"]]
            if not ex.empty:
                ax.plot(pts.index(ex.iloc[0]["P_over_T"]), zs.index(ex.iloc[0]["zeta"]), "*", color="#ff7f0e",
                        ms=14, mec="k")
            ax.set_xticks(range(len(pts)), [f"{p:.2f}" for p in pts], fontsize=7, rotation=45)
            ax.set_yticks(range(len(zs)), [f"{z:.2f}" for z in zs], fontsize=7)
            ax.set_xlabel("P/T")
            ax.set_ylabel("zeta")
            ax.set_title(f"{title}\n{CRITERION_LABELS[crit]}", fontsize=8)
    p = Path(outdir) / PLOT_FILES[0]
    fig.savefig(p)
    return [p]
