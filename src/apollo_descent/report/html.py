"""Self-contained HTML reports of a flight or a campaign: tables and inline SVG plots, no network.

A flight report shows the scenario, the event timeline, the touchdown summary, the flight beside
R-695's typical values, the program alarms and the plots of :mod:`apollo_descent.report.plots`.
A campaign report shows the summary statistics and the campaign plots. Every text that comes from
a user's files (scenario names, descriptions, paths) is HTML-escaped.
"""

from __future__ import annotations

import html
import io
import json
import math
import time
from pathlib import Path

from .. import __version__

RESULT_FILE = "result.json"

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:24px auto;max-width:1120px;
color:#222;line-height:1.4}
h1{font-size:1.6em;margin-bottom:.2em}h2{font-size:1.25em;border-bottom:2px solid #ddd;padding-bottom:.2em;
margin-top:1.6em}
table{border-collapse:collapse;margin:.6em 0;font-size:.92em}th,td{border:1px solid #ccc;padding:3px 8px;
text-align:right}th{background:#f2f2f2}td.l,th.l{text-align:left}
.meta{color:#555}.ok{color:#2ca02c;font-weight:600}.bad{color:#d62728;font-weight:600}
figure{margin:1em 0;border:1px solid #eee;padding:6px}figcaption{font-size:.9em;color:#444}
figure svg{width:100%;height:auto}
"""

# R-695's typical values (reference_values.md §1), for the side-by-side table
TYPICAL = {
    "P63 (braking) duration": ("514 s", None),
    "throttling before P64 (throttle recovery to P64)": ("~2 min", None),
    "thrust at P63 terminus": ("~57 %", None),
    "P64 initial altitude": ("2.2 km", None),
    "P64 initial ground range": ("7.5 km", None),
    "P64 initial altitude rate": ("-44 m/s", None),
    "P64 initial forward velocity": ("129 m/s", None),
    "P64 duration": ("146 s", None),
    "P64 thrust": ("57 % at start, within 11-65 %", None),
    "time in the forbidden band 65-93 %": ("transits only", None),
    "terminal phase entry altitude": ("~30 m", None),
    "terminal phase entry ground range": ("~11 m", None),
    "propellant consumed": ("> 6 600 kg", None),
}


def esc(x) -> str:
    return html.escape(str(x), quote=True)


def _num(x, fmt="{:.1f}", unit="") -> str:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return "n/a"
    if not math.isfinite(v):
        return "n/a"
    text = fmt.format(v)
    text = text[1:] if text.startswith("-") and not text.strip("-0.") else text  # never "-0.0"
    return text + (f" {unit}" if unit else "")


def _svg(fig) -> str:
    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    text = buf.getvalue()
    i = text.find("<svg")
    return text[i:] if i >= 0 else text


def _table(headers, rows, left=(0,)) -> str:
    th = "".join(f'<th class="{"l" if i in left else ""}">{esc(h)}</th>' for i, h in enumerate(headers))
    body = "".join("<tr>" + "".join(f'<td class="{"l" if i in left else ""}">{esc(c)}</td>'
                                    for i, c in enumerate(r)) + "</tr>" for r in rows)
    return f"<table><thead><tr>{th}</tr></thead><tbody>{body}</tbody></table>"


def _page(title: str, body: str) -> str:
    when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    return ("<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{esc(title)}</title><style>{_CSS}</style></head><body>{body}"
            f"<p class=\"meta\">apollo-descent {esc(__version__)}, written {esc(when)}.</p></body></html>\n")


def flight_comparison(result) -> list[tuple[str, str, str]]:
    """(quantity, this flight, R-695 typical) rows."""
    h = result.history()
    e = {x["name"]: x for x in result.events}
    rows = []

    def add(name, value):
        rows.append((name, value, TYPICAL[name][0]))

    p64, rec = e.get("p64"), e.get("throttle_recovery")
    term = e.get("p66") or e.get("p65")
    add("P63 (braking) duration", _num(p64["t"] if p64 else None, "{:.0f}", "s"))
    add("throttling before P64 (throttle recovery to P64)",
        _num((p64["t"] - rec["t"]) if p64 and rec else None, "{:.0f}", "s"))
    p63 = h[h.phase == 63]
    add("thrust at P63 terminus", _num(p63.thrust_pct.iloc[-1] if len(p63) else None, "{:.1f}", "%"))
    add("P64 initial altitude", _num(p64["altitude_m"] / 1000 if p64 else None, "{:.2f}", "km"))
    add("P64 initial ground range", _num(p64["range_to_site_m"] / 1000 if p64 else None, "{:.2f}", "km"))
    add("P64 initial altitude rate", _num(p64["altitude_rate_mps"] if p64 else None, "{:.1f}", "m/s"))
    add("P64 initial forward velocity", _num(p64["horizontal_velocity_mps"] if p64 else None, "{:.1f}", "m/s"))
    add("P64 duration", _num((term["t"] - p64["t"]) if term and p64 else None, "{:.0f}", "s"))
    m64 = h[h.phase == 64]
    add("P64 thrust", (f"{m64.thrust_pct.iloc[0]:.1f} % at start, {m64.thrust_pct.min():.1f}-"
                       f"{m64.thrust_pct.max():.1f} %") if len(m64) else "n/a")
    add("time in the forbidden band 65-93 %", _num(result.info.get("time_in_forbidden_band_s"), "{:.2f}", "s"))
    add("terminal phase entry altitude", _num(term["altitude_m"] if term else None, "{:.1f}", "m"))
    add("terminal phase entry ground range", _num(term["range_to_site_m"] if term else None, "{:.1f}", "m"))
    add("propellant consumed", _num(result.propellant_used_kg, "{:.0f}", "kg"))
    return rows


def flight_html(result, meta: dict | None = None) -> str:
    """The HTML text of a flight report."""
    from .plots import flight_figures

    meta = meta or {}
    title = f"apollo-descent flight: {result.scenario}"
    ok = result.outcome == "landed"
    parts = [f"<h1>{esc(title)}</h1>",
             f"<p class=\"meta\">scenario <b>{esc(result.scenario)}</b> from {esc(meta.get('source', 'n/a'))}; "
             f"constant set <b>{esc(result.info.get('constants', meta.get('constants', 'n/a')))}</b>. "
             f"{esc(meta.get('description', ''))}</p>",
             f"<p>Outcome: <span class=\"{'ok' if ok else 'bad'}\">{esc(result.outcome)}</span>; propellant used "
             f"{esc(_num(result.propellant_used_kg, '{:.0f}', 'kg'))}.</p>",
             "<h2>Event timeline</h2>",
             _table(["event", "t [s]", "altitude [m]", "altitude rate [m/s]", "horizontal velocity [m/s]",
                     "range to site [m]", "mass [kg]", "thrust [%]"],
                    [(x["name"], _num(x["t"]), _num(x["altitude_m"]), _num(x["altitude_rate_mps"], "{:.2f}"),
                      _num(x["horizontal_velocity_mps"], "{:.2f}"), _num(x["range_to_site_m"]),
                      _num(x["mass_kg"], "{:.0f}"), _num(x["thrust_pct"])) for x in result.events]),
             "<h2>Touchdown</h2>",
             _table(["quantity", "value"], [
                 ("vertical velocity", _num(result.touchdown.get("vertical_velocity_mps"), "{:.2f}", "m/s")),
                 ("horizontal velocity", _num(result.touchdown.get("horizontal_velocity_mps"), "{:.2f}", "m/s")),
                 ("tilt from vertical", _num(result.touchdown.get("tilt_deg"), "{:.1f}", "deg")),
                 ("miss distance", _num(result.touchdown.get("miss_distance_m"), "{:.1f}", "m")),
                 ("propellant remaining", _num(result.touchdown.get("propellant_remaining_kg"), "{:.0f}", "kg"))]),
             "<h2>This flight and R-695's typical values</h2>",
             _table(["quantity", "this flight", "R-695 typical"], flight_comparison(result)),
             "<h2>Program alarms</h2>",
             (_table(["code", "t [s]"], [(a["code"], _num(a["t"])) for a in result.alarms]) if result.alarms
              else "<p>No program alarms.</p>"),
             "<h2>Plots</h2>"]
    for name, caption, fig in flight_figures(result):
        parts.append(f'<figure id="{esc(name[:-4])}">{_svg(fig)}<figcaption>{esc(caption)}</figcaption></figure>')
    return _page(title, "".join(parts))


def campaign_html(outdir) -> str:
    """The HTML text of a campaign report (statistics and plots of DIR)."""
    from ..campaign.runner import load_runs, read_manifest
    from ..campaign.summary import figures, summarize

    m = read_manifest(outdir)
    df = load_runs(outdir)
    s = summarize(df)
    title = "apollo-descent campaign"
    lo, hi = s["success_ci95"]
    parts = [f"<h1>{esc(title)}</h1>",
             f"<p class=\"meta\">scenario {esc(m.get('scenario_source'))}, dispersions {esc(m.get('spec_source'))}, "
             f"master seed {esc(m.get('seed'))}, {esc(s['runs'])} of {esc(m.get('runs'))} runs finished.</p>",
             "<h2>Summary</h2>",
             _table(["quantity", "value"], [
                 ("landed safely", f"{100 * s['success_rate']:.1f} % (95 % interval {100 * lo:.1f}-{100 * hi:.1f} %)"),
                 *((f"outcome: {k}", v) for k, v in sorted(s["outcomes"].items())),
                 ("program alarms (runs)", ", ".join(f"{k}: {v}" for k, v in sorted(s["alarms_runs"].items()))
                  or "none")])]
    if "landing" in s:
        L = s["landing"]  # noqa: N806
        parts += ["<h2>Landing dispersion</h2>", _table(["quantity", "value"], [
            ("landings", L["n"]), ("mean downrange / crossrange", f"{L['mean_downrange_m']:.1f} / "
                                                                  f"{L['mean_crossrange_m']:.1f} m"),
            ("1-sigma downrange / crossrange", f"{L['sigma_downrange_m']:.1f} / {L['sigma_crossrange_m']:.1f} m"),
            ("1-sigma ellipse semi-axes", f"{L['ellipse_1sigma_m'][0]:.1f} x {L['ellipse_1sigma_m'][1]:.1f} m"),
            ("3-sigma ellipse semi-axes", f"{L['ellipse_3sigma_m'][0]:.1f} x {L['ellipse_3sigma_m'][1]:.1f} m"),
            ("CEP", f"{L['CEP_m']:.1f} m"), ("largest miss", f"{L['max_miss_m']:.1f} m")]),
            "<h2>Propellant and touchdown</h2>",
            _table(["quantity", "value"], [("propellant remaining " + k, f"{v:.0f} kg")
                                           for k, v in s["propellant_remaining_kg"].items()]
                   + [(f"{c} {k}", f"{s[c][k]:.2f}") for c in ("vertical_velocity_mps", "horizontal_velocity_mps",
                                                               "tilt_deg") for k in ("mean", "std", "p99", "max")])]
    if s["influence"]:
        parts += ["<h2>Most influential dispersed inputs</h2>",
                  _table(["input", "rank corr. with failure", "rank corr. with landing point"],
                         [(r["input"], f"{r['corr_failure']:+.2f}", f"{r['corr_miss']:+.2f}") for r in s["influence"]])]
    parts.append("<h2>Plots</h2>")
    for name, cap, fig in figures(df, s):
        parts.append(f'<figure id="{esc(name)}">{_svg(fig)}<figcaption>{esc(cap)}</figcaption></figure>')
    return _page(title, "".join(parts))


def load_flight(outdir):
    """The Result saved by ``fly --out DIR`` (result.json + history.parquet)."""
    import pandas as pd

    from ..errors import InputError
    from ..sim.result import Result

    d = Path(outdir)
    f = d / RESULT_FILE
    if not f.is_file():
        raise InputError(f"report: {outdir} holds neither a flight ({RESULT_FILE}, from fly --out) nor a campaign "
                         "(manifest.json, from montecarlo --out)")
    data = json.loads(f.read_text(encoding="utf-8"))
    hist = pd.read_parquet(d / "history.parquet")
    r = Result(scenario=data["scenario"], outcome=data["outcome"], events=data["events"], touchdown=data["touchdown"],
               propellant_used_kg=data["propellant_used_kg"], alarms=data["alarms"],
               history_arrays={c: hist[c].to_numpy() for c in hist.columns}, info=data.get("info", {}))
    return r, data.get("meta", {})


def save_flight(result, outdir, meta: dict) -> Path:
    """Write result.json (everything but the history, which history.parquet holds)."""

    def clean(o):
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        if hasattr(o, "item"):
            o = o.item()
        if isinstance(o, float) and not math.isfinite(o):
            return None
        return o

    data = {"scenario": result.scenario, "outcome": result.outcome, "events": result.events,
            "touchdown": result.touchdown, "propellant_used_kg": result.propellant_used_kg, "alarms": result.alarms,
            "info": result.info, "meta": meta}
    p = Path(outdir) / RESULT_FILE
    p.write_text(json.dumps(clean(data), indent=1) + "\n", encoding="utf-8")
    return p


def write_report(outdir, path=None) -> Path:
    """The report of a flight (fly --out) or campaign (montecarlo --out) directory."""
    d = Path(outdir)
    path = Path(path) if path else d / "report.html"
    if (d / "manifest.json").is_file():
        text = campaign_html(d)
    else:
        r, meta = load_flight(d)
        text = flight_html(r, meta)
    path.write_text(text, encoding="utf-8")
    return path
