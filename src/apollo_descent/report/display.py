"""How a :class:`~apollo_descent.sim.result.Result` shows itself: a readable ``repr`` (plain
numbers, units, the event timeline in one line each), an HTML table for notebooks, and ``plot()``."""

from __future__ import annotations

import html

from .style import finite

PLOT_KINDS = ("profile", "thrust", "altitude_rate", "attitude", "propellant", "radar", "navigation")


def _f(x, fmt="{:.1f}") -> str:
    v = finite(x)
    if v is None:
        return "n/a"
    v = 0.0 if abs(v) < 0.5 * 10 ** -_decimals(fmt) else v  # no "-0.0"
    return fmt.format(v)


def _decimals(fmt: str) -> int:
    i = fmt.find(".")
    return int(fmt[i + 1]) if i >= 0 and fmt[i + 1].isdigit() else 0


def _dist(x) -> str:
    """A distance: metres below 10 km, kilometres above ('1466.2 km', not '1466157.4 m')."""
    v = finite(x)
    if v is None:
        return "n/a"
    return f"{v / 1000.0:.1f} km" if abs(v) >= 10_000.0 else f"{_f(v)} m"


def _touchdown_line(r) -> str:
    td = r.touchdown
    return (f"vertical {_f(td.get('vertical_velocity_mps'), '{:.2f}')} m/s, horizontal "
            f"{_f(td.get('horizontal_velocity_mps'), '{:.2f}')} m/s, tilt {_f(td.get('tilt_deg'))} deg, miss "
            f"{_f(td.get('miss_distance_m'))} m, propellant remaining "
            f"{_f(td.get('propellant_remaining_kg'), '{:.0f}')} kg")


def result_repr(r) -> str:
    n = len(next(iter(r.history_arrays.values()), ())) if r.history_arrays else 0
    lines = [f"<Result {r.scenario!s}: {r.outcome}; propellant used {_f(r.propellant_used_kg, '{:.0f}')} kg; "
             f"{len(r.events)} events, {len(r.alarms)} alarms, {n} history samples>",
             f"  touchdown: {_touchdown_line(r)}"]
    for e in r.events:
        lines.append(f"  {str(e.get('name')):24s} t {_f(e.get('t')):>7s} s  altitude {_f(e.get('altitude_m')):>9s} m  "
                     f"rate {_f(e.get('altitude_rate_mps'), '{:.2f}'):>7s} m/s  "
                     f"range {_dist(e.get('range_to_site_m')):>10s}")
    if r.alarms:
        lines.append("  alarms: " + ", ".join(f"{a['code']} at t {_f(a['t'])} s" for a in r.alarms))
    return "\n".join(lines)


def result_html(r) -> str:
    esc = html.escape
    rows = "".join(
        f"<tr><td style='text-align:left'>{esc(str(e.get('name')))}</td><td>{_f(e.get('t'))}</td>"
        f"<td>{_f(e.get('altitude_m'))}</td><td>{_f(e.get('altitude_rate_mps'), '{:.2f}')}</td>"
        f"<td>{_f(e.get('horizontal_velocity_mps'), '{:.2f}')}</td><td>{_f(e.get('range_to_site_m'))}</td>"
        f"<td>{_f(e.get('thrust_pct'))}</td></tr>" for e in r.events)
    colour = "#2ca02c" if r.outcome == "landed" else "#d62728"
    alarms = ", ".join(f"{esc(str(a['code']))} at {_f(a['t'])} s" for a in r.alarms) or "none"
    return (f"<div><b>Result {esc(str(r.scenario))}</b>: <b style='color:{colour}'>{esc(r.outcome)}</b>; "
            f"propellant used {_f(r.propellant_used_kg, '{:.0f}')} kg; alarms: {alarms}<br>"
            f"touchdown: {esc(_touchdown_line(r))}"
            "<table><thead><tr><th>event</th><th>t [s]</th><th>altitude [m]</th><th>altitude rate [m/s]</th>"
            "<th>horizontal velocity [m/s]</th><th>range to site [m]</th><th>thrust [%]</th></tr></thead>"
            f"<tbody>{rows}</tbody></table></div>")


def result_plot(r, kind: str = "profile"):
    from ..errors import InputError
    from . import plots

    if kind not in PLOT_KINDS:
        raise InputError(f"plot: kind {kind!r} is not one of {', '.join(PLOT_KINDS)}")
    make = getattr(plots, f"_{kind}")
    fig = make(plots._History(r))
    # an Agg Figure made without pyplot has no notebook display of its own: give it one (PNG)
    fig._repr_png_ = lambda: _png(fig)
    return fig


def _png(fig) -> bytes:
    import io

    from .style import PNG_DPI

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=PNG_DPI)
    return buf.getvalue()
