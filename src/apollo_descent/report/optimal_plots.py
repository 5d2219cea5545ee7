"""PNG plots of the flown descent against the fuel-optimal one (matplotlib, Agg canvas; imported
inside the functions).

:func:`comparison_plots` takes the rows of :func:`apollo_descent.study.optimal.compare_with_flight`
and writes, for each terminal (P64 terminus, touchdown):

* ``optimal_<terminal>_<set>.png`` for each constraint set: the trajectory (altitude above the site
  radius against downrange, flown and optimal) and the thrust profile (percent of the 46 706 N rated
  thrust against time from ignition, flown and optimal, with R-695's forbidden band 65-93 % shaded);
* ``optimal_<terminal>_all.png``: every central-gravity optimum of that terminal over the flight.

The flat-Moon (uniform gravity) rows are drawn in the overview only if nothing else is there; their
altitude and downrange are the flat model's own coordinates.
"""

from __future__ import annotations

from pathlib import Path

FORBIDDEN_BAND_PCT = (65.0, 93.0)
FLOWN_STYLE = {"color": "black", "lw": 1.6, "label": "flown"}
SET_COLORS = {"bounds": "#1f77b4", "band": "#17becf", "apollo": "#d62728", "apollo+cones": "#ff7f0e"}
# different dashes, so that identical optima (band = bounds when the relaxed optimum is bang-bang)
# stay visible on top of one another
SET_STYLES = {"bounds": "--", "band": (0, (1, 2)), "apollo": "--", "apollo+cones": (0, (1, 2))}
_DEFAULT_COLOR = "#2ca02c"


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)


def _figure():
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.6), layout="constrained")
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    return fig, fig.subplots(1, 2)


def _flown(ax_traj, ax_thr, seg):
    p = seg["path"]
    ax_traj.plot(p["downrange_m"] / 1e3, p["altitude_m"] / 1e3, **FLOWN_STYLE)
    ax_thr.plot(p["t"], p["thrust_pct"], **FLOWN_STYLE)


def _optimal(ax_traj, ax_thr, row, color, label=None):
    sol = row["solution"]
    label = label or f"optimal ({row['constraint_set']}, {row['gravity']}): {sol.propellant_kg:.0f} kg"
    ls = SET_STYLES.get(row["constraint_set"], "--")
    lw = 1.2 if ls == "--" else 1.8
    ax_traj.plot(sol.downrange_m / 1e3, sol.altitude_m / 1e3, color=color, lw=lw, ls=ls, label=label)
    ax_thr.plot(sol.t + sol.t0, sol.thrust_pct, color=color, lw=lw, ls=ls, label=label)


def _decorate(ax_traj, ax_thr, seg, title):
    ax_traj.set_xlabel("downrange (km, negative before the site)")
    ax_traj.set_ylabel("altitude above the site radius (km)")
    ax_traj.grid(True, alpha=0.3)
    ax_traj.legend(fontsize=8, loc="best")
    ax_thr.axhspan(*FORBIDDEN_BAND_PCT, color="grey", alpha=0.15, lw=0, label="forbidden 65-93 %")
    ax_thr.set_xlabel("time from ignition (s)")
    ax_thr.set_ylabel("thrust (% of 46 706 N)")
    ax_thr.set_ylim(0, 100)
    ax_thr.grid(True, alpha=0.3)
    ax_thr.legend(fontsize=8, loc="lower left")
    ax_traj.set_title(title, fontsize=10, loc="left")
    ax_thr.set_title(f"flown {seg['propellant_kg']:.0f} kg, {seg['tf']:.0f} s", fontsize=10, loc="left")


def comparison_figures(rows) -> list:
    """(file name, matplotlib Figure) of each comparison plot for ``rows``."""
    figs = []
    terminals = list(dict.fromkeys(r["terminal"] for r in rows))
    for term in terminals:
        trows = [r for r in rows if r["terminal"] == term]
        seg = trows[0]["segment"]
        end = "P64 terminus" if term == "p64" else "touchdown"
        for r in trows:
            if r["gravity"] != "central":
                continue
            fig, (a, b) = _figure()
            _flown(a, b, seg)
            _optimal(a, b, r, SET_COLORS.get(r["constraint_set"], _DEFAULT_COLOR))
            _decorate(a, b, seg, f"{r['constraint_set']} to the {end}: flown - optimal = {r['difference_kg']:.1f} kg")
            figs.append((f"optimal_{term}_{_safe(r['constraint_set'])}.png", fig))
        fig, (a, b) = _figure()
        _flown(a, b, seg)
        central = [r for r in trows if r["gravity"] == "central"] or trows
        for r in central:
            _optimal(a, b, r, SET_COLORS.get(r["constraint_set"], _DEFAULT_COLOR))
        _decorate(a, b, seg, f"all constraint sets to the {end}")
        figs.append((f"optimal_{term}_all.png", fig))
    return figs


def comparison_plots(rows, outdir) -> list[Path]:
    """Write the comparison plots of ``rows`` into ``outdir`` (created if needed; files of the same
    names are replaced). Returns the paths written."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in comparison_figures(rows):
        path = outdir / name
        fig.savefig(path, dpi=110)
        paths.append(path)
    return paths


__all__ = ["comparison_figures", "comparison_plots"]
