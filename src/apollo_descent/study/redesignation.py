"""Landing-site redesignations in P64: propellant penalty and decay of the deviation from the
reference trajectory, for the flown explicit guidance, the implicit equation and the alternate
criterion for T (R-695 "Guidance Equation Derivation").

R-695's two claims measured here:

1. the implicit guidance equation "has demonstrated in simulations significantly faster reduction
   of deviations from the reference trajectory", deviations that come, among others, "from
   displacing the reference trajectory to intersect a redesignated landing site";
2. the alternate criterion for T (zero downrange position error) "reduces the
   propellant-consumption penalty of downrange landing-site redesignations".

Method. The r695 descent with perfect navigation (:mod:`.common`) is flown once without and once
with each redesignation of a grid (EL clicks x AZ clicks, applied ``t`` s after P64 starts), for
each guidance variant (P64 only; P63 as flown): the 2 x 2 of {explicit Eq 11, implicit Eq 3} x
{Eq 12, zero downrange position error}. Per case:

* propellant penalty = propellant used to touchdown minus that of the unredesignated flight of the
  same variant (negative: the redesignation saved propellant, e.g. uprange);
* deviation decay: on each P64 pass the deviation of (RG, VG) from the reference quartic of the
  approach targets (Eq 1, relative to the current site, i.e. the reference displaced with the
  redesignated site) at the nearest point of the reference path (a measure independent of the T
  criterion); the deviation the redesignation added is the vector difference from the
  unredesignated flight at the same pass; its 1/e time is the time from its peak (within 8 s from
  the first pass whose guidance frame was erected after the redesignation: on the redesignation
  pass itself RG, VG are still resolved in the frame of the old site) until its magnitude first
  falls to 1/e of the peak (NaN when it does not before P64 ends, or when the peak is below 10 m /
  0.1 m/s: with the P64 frame erection, K = 0, a crossrange redesignation leaves almost no
  position deviation). The same is reported at the onboard T (the deviation the guidance equation
  feeds back).
"""

# R-695 symbols keep the report's spelling (RG, VG, TG, T, K_R, K_V), as in lgc/ and sim/
# ruff: noqa: N803, N806

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from .common import (
    VARIANT_COLORS,
    decay_time,
    deviation_series,
    excess_over,
    fly_case,
    gains_label,
    implicit_gains,
    study_raw,
    study_targets,
    text_table,
    variant_constants,
)
from .defaults import (  # noqa: F401  (QUICK_* re-exported for callers)
    DEFAULT_AZ,
    DEFAULT_DAMPING,
    DEFAULT_EL,
    DEFAULT_PERIOD_RATIO,
    DEFAULT_TIMES,
    QUICK_AZ,
    QUICK_EL,
    QUICK_TIMES,
    VARIANTS,
)

CLASSES = ("downrange", "uprange", "crossrange", "combined")
POS_FLOOR = 10.0  # m: a smaller added deviation has no decay time (NaN)
VEL_FLOOR = 0.1  # m/s
DEV_COLUMNS = {"path_pos": "dev_path_m", "path_vel": "dev_path_vel_mps", "onboard_pos": "dev_onboard_m",
               "onboard_vel": "dev_onboard_vel_mps"}

PLOT_FILES = ("redesignation_penalty.png", "redesignation_decay.png", "redesignation_decay_times.png")
TABLE_FILES = ("redesignation_cases.csv", "redesignation_summary.csv", "redesignation_baselines.csv",
               "redesignation_note.txt")


def case_class(az: int, el: int) -> str:
    """downrange (EL > 0 only), uprange (EL < 0 only), crossrange (AZ only) or combined."""
    if az == 0:
        return "downrange" if el > 0 else "uprange"
    return "crossrange" if el == 0 else "combined"


@dataclass
class RedesignationStudy:
    """Results of :func:`run_redesignation_study` (pandas DataFrames and the closing note)."""

    cases: object  # DataFrame, one row per variant x time x (az, el)
    baselines: object  # DataFrame, one row per variant (the unredesignated flight)
    summary: object  # DataFrame, per variant and class
    claims: dict  # the numbers behind the note
    note: str
    KR: float
    KV: float
    targets_source: str
    curves: dict = field(default_factory=dict, repr=False)  # (variant, t, az, el) -> arrays

    def write(self, outdir) -> list[Path]:
        """Tables (CSV), the note (text) and the plots (PNG) into ``outdir``; returns the paths."""
        outdir = Path(outdir)
        outdir.mkdir(parents=True, exist_ok=True)
        paths = []
        for df, name in ((self.cases, TABLE_FILES[0]), (self.summary, TABLE_FILES[1]),
                         (self.baselines, TABLE_FILES[2])):
            p = outdir / name
            df.to_csv(p, index=False)
            paths.append(p)
        p = outdir / TABLE_FILES[3]
        p.write_text(self.render() + "\n", encoding="utf-8")
        paths.append(p)
        paths += plot_redesignation_study(self, outdir)
        return paths

    def render(self) -> str:
        """The text report: baselines, the summary table and the closing note (tables within 100
        columns, n/a for what was not measured)."""
        lines = [
            "R-695 redesignation study: r695 descent, perfect navigation, variants change P64 only",
            f"implicit gains: {gains_label(self.KR, self.KV)}; explicit = K_R 12, K_V -6",
            f"targets: {self.targets_source}",
            "",
            "unredesignated flights (baseline of each variant):",
            text_table(self.baselines, 1, keys=1),
            "",
            "propellant penalty [kg] vs the variant's baseline, and 1/e times [s] of the added deviation",
            "(path = at the nearest point of the reference path; onboard = at the onboard T):",
            text_table(self.summary, 1, keys=2),
            "",
            self.note,
        ]
        return "\n".join(lines)


def run_redesignation_study(times=DEFAULT_TIMES, el_clicks=DEFAULT_EL, az_clicks=DEFAULT_AZ,
                            variants=tuple(VARIANTS), period_ratio: float = DEFAULT_PERIOD_RATIO,
                            damping: float = DEFAULT_DAMPING, KR: float | None = None, KV: float | None = None,
                            progress=None) -> RedesignationStudy:
    """Fly the grid and measure. Implicit gains from (P/T, zeta) by Eqs 5-6, or K_R/K_V directly.

    ``progress(done, total)`` is called after each flight when given.
    """
    import pandas as pd

    times = [float(t) for t in times]
    el_clicks = [int(e) for e in el_clicks]
    az_clicks = [int(a) for a in az_clicks]
    if not times or any(not (0.0 <= t <= 160.0) for t in times):
        raise InputError(f"--times: {times!r}: give times after P64 start between 0 and 160 s")
    grid = [(az, el) for el in el_clicks for az in az_clicks if (az, el) != (0, 0)]
    if not grid:
        raise InputError("redesignation grid: no case (give at least one non-zero AZ or EL click count)")
    if any(abs(v) > 50 for v in el_clicks + az_clicks):
        raise InputError("redesignation grid: click counts are limited to |n| <= 50")
    bad = [v for v in variants if v not in VARIANTS]
    if bad:
        raise InputError(f"variant: {bad[0]!r} is unknown; allowed: {', '.join(VARIANTS)}")
    if (KR is None) != (KV is None):
        raise InputError("implicit gains: give both K_R and K_V, or P/T and zeta")
    if KR is None:
        KR, KV = implicit_gains(period_ratio, damping)
    targets = study_targets()
    raw = study_raw(targets)
    TGA = targets.approach
    total = len(variants) * (1 + len(times) * len(grid))
    done = 0
    rows, base_rows, curves = [], [], {}
    for v in variants:
        const = variant_constants(v, KR, KV)
        base = fly_case(raw, const)
        done += 1
        if progress:
            progress(done, total)
        bser = deviation_series(base, TGA)
        base_rows.append({"variant": v, "guidance": VARIANTS[v][0], "T_criterion": VARIANTS[v][1],
                          "propellant_kg": base.propellant_used_kg, "outcome": base.outcome,
                          "miss_m": float(base.touchdown["miss_distance_m"]), "alarms": len(base.alarms),
                          "p64_dev_end_m": float(np.linalg.norm(bser["eR"][-1])) if len(bser["t"]) else math.nan})
        for t_r in times:
            for az, el in grid:
                r = fly_case(raw, const, [{"after_p64": t_r, "az": az, "el": el}])
                done += 1
                if progress:
                    progress(done, total)
                rows.append(_case_row(v, t_r, az, el, r, base, bser, TGA, curves))
    cases = pd.DataFrame(rows)
    baselines = pd.DataFrame(base_rows)
    summary = _summary(cases)
    claims = _claims(cases)
    note = closing_note(claims, KR, KV)
    return RedesignationStudy(cases=cases, baselines=baselines, summary=summary, claims=claims, note=note, KR=KR,
                              KV=KV, targets_source=targets.source, curves=curves)


def _case_row(v, t_r, az, el, r, base, bser, TGA, curves) -> dict:
    ser = deviation_series(r, TGA)
    red = np.flatnonzero(ser["redesignated"])
    row = {"variant": v, "after_p64_s": t_r, "az": az, "el": el, "class": case_class(az, el),
           "site_shift_down_m": float(r.info["site_shift_downrange_m"]),
           "site_shift_cross_m": float(r.info["site_shift_crossrange_m"]),
           "propellant_kg": r.propellant_used_kg, "penalty_kg": r.propellant_used_kg - base.propellant_used_kg,
           "outcome": r.outcome, "miss_m": float(r.touchdown["miss_distance_m"]), "alarms": len(r.alarms)}
    nan = math.nan
    row.update(t_redes_s=nan, T_jump_s=nan)
    for name, col in DEV_COLUMNS.items():
        row[col] = nan
        row[f"tau_{name}_s"] = nan
    if len(red) == 0:  # the redesignation was not applied (outside P64)
        return row
    j = int(red[0])
    t0 = float(ser["t"][j])
    row["t_redes_s"] = t0
    kb = np.flatnonzero(np.isclose(bser["t"], t0))
    if len(kb):
        row["T_jump_s"] = float(ser["T"][j] - bser["T"][kb[0]])
    for key, name, floor in (("eR", "path_pos", POS_FLOOR), ("eV", "path_vel", VEL_FLOOR),
                             ("dR", "onboard_pos", POS_FLOOR), ("dV", "onboard_vel", VEL_FLOOR)):
        t, mag = excess_over(ser, bser, key)
        # from the first pass whose guidance frame was erected after the redesignation (t0 + 2 s)
        tau, peak = decay_time(t, mag, t0 + 1.0, floor, peak_window=8.0)
        row[DEV_COLUMNS[name]] = peak
        row[f"tau_{name}_s"] = tau
        curves[(v, t_r, az, el, key)] = (t - t0, mag)
    return row


def _summary(cases):
    import pandas as pd

    out = []
    for v in dict.fromkeys(cases["variant"]):
        for cls in (*CLASSES, "all"):
            d = cases[(cases["variant"] == v) & ((cases["class"] == cls) | (cls == "all"))]
            if d.empty:
                continue
            out.append({"variant": v, "class": cls, "n": len(d), "penalty_mean_kg": d["penalty_kg"].mean(),
                        "penalty_min_kg": d["penalty_kg"].min(), "penalty_max_kg": d["penalty_kg"].max(),
                        "tau_path_pos_med_s": d["tau_path_pos_s"].median(),
                        "tau_path_vel_med_s": d["tau_path_vel_s"].median(),
                        "tau_onboard_pos_med_s": d["tau_onboard_pos_s"].median(),
                        "n_tau_pos": int(np.isfinite(d["tau_path_pos_s"]).sum()),
                        "n_tau_vel": int(np.isfinite(d["tau_path_vel_s"]).sum()),
                        "not_landed": int((d["outcome"] != "landed").sum())})
    return pd.DataFrame(out)


def _mean(cases, v, cls, col):
    d = cases[(cases["variant"] == v) & (cases["class"] == cls)][col] if cls else cases[cases["variant"] == v][col]
    d = d[np.isfinite(d)]
    return float(d.mean()) if len(d) else math.nan


def _median(cases, v, col, classes=None):
    d = cases[cases["variant"] == v]
    if classes is not None:
        d = d[d["class"].isin(classes)]
    x = d[col][np.isfinite(d[col])]
    return float(x.median()) if len(x) else math.nan


def _claims(cases) -> dict:
    """The numbers the closing note states."""
    vs = list(dict.fromkeys(cases["variant"]))
    c = {"penalty": {}, "tau_pos": {}, "tau_vel": {}, "tau_pos_downrange": {}, "tau_pos_crossrange": {},
         "tau_vel_crossrange": {}}
    for v in vs:
        c["penalty"][v] = {cls: _mean(cases, v, cls, "penalty_kg") for cls in CLASSES}
        c["tau_pos"][v] = _median(cases, v, "tau_path_pos_s")
        c["tau_vel"][v] = _median(cases, v, "tau_path_vel_s")
        c["tau_pos_downrange"][v] = _median(cases, v, "tau_path_pos_s", ("downrange", "uprange"))
        c["tau_pos_crossrange"][v] = _median(cases, v, "tau_path_pos_s", ("crossrange",))
        c["tau_vel_crossrange"][v] = _median(cases, v, "tau_path_vel_s", ("crossrange",))
    return c


def _verdict(ratio: float, better_when_small: bool = True) -> str:
    if not math.isfinite(ratio):
        return "not measurable"
    if better_when_small:
        return "supported" if ratio < 0.9 else ("contradicted" if ratio > 1.1 else "no clear difference")
    return "supported" if ratio > 1.1 else ("contradicted" if ratio < 0.9 else "no clear difference")


def _f(x, unit, nd=0):
    return "n/a" if not (isinstance(x, float) and math.isfinite(x)) else f"{x:.{nd}f} {unit}"


def closing_note(claims: dict, KR: float, KV: float) -> str:
    """R-695's two claims and what the numbers say (whichever way they fall)."""
    p, tp, tv = claims["penalty"], claims["tau_pos"], claims["tau_vel"]
    lines = ["Closing note: R-695's claims against these numbers", ""]
    lines.append("Claim 2 (alternate criterion for T): it 'reduces the propellant-consumption penalty of downrange "
                 "landing-site redesignations'.")
    for a, b in (("explicit", "alternate"), ("implicit", "implicit_alternate")):
        if a in p and b in p:
            pa, pb = p[a]["downrange"], p[b]["downrange"]
            ratio = pb / pa if math.isfinite(pa) and pa > 0 else math.nan
            lines.append(f"  downrange (+EL) penalty, {VARIANTS[a][0]}: T from Eq 12 {_f(pa, 'kg', 1)}, "
                         f"T from zero downrange error {_f(pb, 'kg', 1)} (ratio {_r(ratio)}) -> {_verdict(ratio)}; "
                         f"uprange (-EL) {_f(p[a]['uprange'], 'kg', 1)} vs {_f(p[b]['uprange'], 'kg', 1)}, "
                         f"crossrange {_f(p[a]['crossrange'], 'kg', 1)} vs {_f(p[b]['crossrange'], 'kg', 1)}.")
    lines.append("")
    lines.append("Claim 1 (implicit equation): 'significantly faster reduction of deviations from the reference "
                 "trajectory' after redesignations.")
    lines.append(f"  implicit gains {gains_label(KR, KV)}; median 1/e time of the added deviation "
                 "(position / velocity, nearest point of the reference path):")
    for a, b in (("explicit", "implicit"), ("alternate", "implicit_alternate")):
        if a in tp and b in tp:
            rp = tp[b] / tp[a] if math.isfinite(tp[a]) and tp[a] > 0 else math.nan
            rv = tv[b] / tv[a] if math.isfinite(tv[a]) and tv[a] > 0 else math.nan
            lines.append(f"  T from {VARIANTS[a][1]}: explicit {_f(tp[a], 's')} / {_f(tv[a], 's')}, implicit "
                         f"{_f(tp[b], 's')} / {_f(tv[b], 's')} (ratios {_r(rp)} / {_r(rv)}) -> position "
                         f"{_verdict(rp)}, velocity {_verdict(rv)}.")
            pa, pb = p[a]["downrange"], p[b]["downrange"]
            lines.append(f"    and its downrange penalty {_f(pa, 'kg', 1)} -> {_f(pb, 'kg', 1)}.")
    lines.append("")
    lines.append("With K_R = 12, K_V = -6 the implicit equation is the explicit one (tested to round-off), so any "
                 "difference above comes from the gains and from how T is chosen.")
    return "\n".join(_wrap(ln) for ln in lines)


def _r(x: float) -> str:
    """A ratio, n/a when it cannot be measured."""
    return f"{x:.2f}" if math.isfinite(x) else "n/a"


NOTE_WIDTH = 100  # columns of the closing note (a terminal's width, as the tables)


def _wrap(line: str) -> str:
    """One note line wrapped at NOTE_WIDTH, continuation lines indented two more columns."""
    import textwrap

    indent = line[: len(line) - len(line.lstrip())]
    return textwrap.fill(line, NOTE_WIDTH, subsequent_indent=indent + "  ", break_on_hyphens=False) or line


# ---------------------------------------------------------------------------------------------
# plots
# ---------------------------------------------------------------------------------------------


def _figure(nrows, ncols, w, h):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axes.flat:
        ax.grid(True, color="0.85", linewidth=0.6)
    return fig, axes


def plot_redesignation_study(study: RedesignationStudy, outdir) -> list[Path]:
    """The three PNG figures of the study (file names :data:`PLOT_FILES`)."""
    outdir = Path(outdir)
    cases = study.cases
    variants = list(dict.fromkeys(cases["variant"]))
    times = sorted(dict.fromkeys(cases["after_p64_s"]))
    paths = []
    # 1. penalty vs clicks
    fig, axes = _figure(2, len(times), 4.2 * len(times) + 1.0, 7.5)
    fig.suptitle("propellant penalty of a P64 redesignation (vs the same guidance without it)")
    for j, t_r in enumerate(times):
        for i, (axis, other) in enumerate((("el", "az"), ("az", "el"))):
            ax = axes[i, j]
            for v in variants:
                d = cases[(cases["variant"] == v) & (cases["after_p64_s"] == t_r) & (cases[other] == 0)]
                d = d.sort_values(axis)
                if not d.empty:
                    ax.plot(d[axis], d["penalty_kg"], "o-", color=VARIANT_COLORS.get(v), label=VARIANTS[v][2], ms=4)
            ax.axhline(0.0, color="0.4", lw=0.8)
            ax.set_title(f"{'downrange (EL)' if axis == 'el' else 'crossrange (AZ)'} at P64 + {t_r:g} s", fontsize=9)
            ax.set_xlabel(f"{axis.upper()} clicks ({'+ = downrange' if axis == 'el' else '+ = right'})")
            ax.set_ylabel("penalty [kg]")
    axes[0, 0].legend(fontsize=7, loc="upper left")
    p = outdir / PLOT_FILES[0]
    fig.savefig(p)
    paths.append(p)
    # 2. decay curves of representative cases
    t0 = times[0]
    sel = cases[cases["after_p64_s"] == t0]
    el_max = int(sel[sel["az"] == 0]["el"].max()) if (sel["az"] == 0).any() else None
    az_max = int(sel[sel["el"] == 0]["az"].max()) if (sel["el"] == 0).any() else None
    reps = [(0, el_max, f"EL {el_max:+d}")] if el_max is not None else []
    reps += [(az_max, 0, f"AZ {az_max:+d}")] if az_max is not None else []
    fig, axes = _figure(2, max(1, len(reps)), 6.0 * max(1, len(reps)), 7.5)
    fig.suptitle(f"deviation added by the redesignation at P64 + {t0:g} s (nearest point of the reference path)")
    for j, (az, el, lab) in enumerate(reps):
        for i, (key, unit) in enumerate((("eR", "m"), ("eV", "m/s"))):
            ax = axes[i, j]
            for v in variants:
                c = study.curves.get((v, t0, az, el, key))
                if c is None:
                    continue
                tt, mag = c
                ok = (tt >= 0.0) & (mag > 0.0)
                if ok.any():
                    ax.semilogy(tt[ok], mag[ok], "-", color=VARIANT_COLORS.get(v), label=VARIANTS[v][2])
            ax.set_title(f"{lab}: {'position' if key == 'eR' else 'velocity'} deviation", fontsize=9)
            ax.set_xlabel("time since the redesignation pass [s]")
            ax.set_ylabel(f"|added deviation| [{unit}]")
    if reps:
        axes[0, 0].legend(fontsize=7)
    p = outdir / PLOT_FILES[1]
    fig.savefig(p)
    paths.append(p)
    # 3. median decay times by class
    fig, axes = _figure(1, 2, 11.0, 4.2)
    fig.suptitle("median 1/e time of the deviation added by a redesignation")
    summ = study.summary
    classes = [c for c in (*CLASSES, "all") if (summ["class"] == c).any()]
    x = np.arange(len(classes))
    wbar = 0.8 / max(1, len(variants))
    for k, (col, title) in enumerate((("tau_path_pos_med_s", "position"), ("tau_path_vel_med_s", "velocity"))):
        ax = axes[0, k]
        for i, v in enumerate(variants):
            vals = [float(summ[(summ["variant"] == v) & (summ["class"] == c)][col].iloc[0])
                    if ((summ["variant"] == v) & (summ["class"] == c)).any() else np.nan for c in classes]
            ax.bar(x + (i - (len(variants) - 1) / 2) * wbar, np.nan_to_num(vals, nan=0.0), wbar,
                   color=VARIANT_COLORS.get(v), label=VARIANTS[v][2])
        ax.set_xticks(x, classes)
        ax.set_ylabel("s")
        ax.set_title(title, fontsize=9)
    axes[0, 0].legend(fontsize=7)
    p = outdir / PLOT_FILES[2]
    fig.savefig(p)
    paths.append(p)
    return paths
