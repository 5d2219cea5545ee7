"""Interactive reports: one self-contained HTML file (Plotly's JavaScript inline, works offline).

A flight page (:func:`flight_interactive_html`) has pan, zoom and values on hover in every plot,
and a time slider (with play/pause) that moves the LM along the descent profile, drawn with its
attitude (the marker turns with the pitch of the thrust axis) and its thrust vector (an arrow whose
length is the thrust in % of rated), a cursor over the time histories, the DSKY (program,
verb/noun, the three registers in the units the DSKY showed: ft/s and ft) and the phase.

A campaign page (:func:`campaign_interactive_html`) has the landing points coloured by outcome
(hover: run id, outcome, miss, propellant, the replay command), the sensitivity ranking and the
touchdown histograms.

Plotly is imported here only (the ``report`` extra). Text from the user's files is escaped.
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path

import numpy as np

from .plots import PHASE_COLORS, PHASE_LABELS, _History

INTERACTIVE_FILE = "interactive.html"
FT = 0.3048
#: Frames of the time slider (the history is decimated to about this many samples).
FRAMES = 600


def _script(name: str) -> str:
    """The page script ``interactive_NAME.js`` shipped beside this module."""
    from importlib import resources

    return (resources.files("apollo_descent.report") / f"interactive_{name}.js").read_text(encoding="utf-8")


def _plotly_js() -> str:
    try:
        from plotly.offline import get_plotlyjs
    except ImportError as e:  # pragma: no cover - plotly is in the report and test extras
        from ..errors import InputError

        raise InputError("interactive report: needs plotly (pip install 'apollo-descent[report]')") from e
    return get_plotlyjs()


def _clean(a) -> list:
    """A JSON-safe list: NaN and inf -> null, rounded to 6 significant digits."""
    out = []
    for v in np.asarray(a, dtype=float).ravel():
        out.append(float(f"{v:.6g}") if math.isfinite(v) else None)
    return out


def _json(data) -> str:
    """JSON safe inside a <script> element: '<', '>' and '&' as \\u escapes (a scenario named
    '</script>...' cannot end the script)."""
    return (json.dumps(data, allow_nan=False).replace("<", "\\u003c").replace(">", "\\u003e")
            .replace("&", "\\u0026"))


def _page(title: str, body: str, script: str) -> str:
    css = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:16px auto;max-width:1200px;color:#222}
h1{font-size:1.45em;margin:.2em 0}.meta{color:#555;font-size:.92em}.row{display:flex;gap:16px;align-items:flex-start}
.plot{width:100%;height:440px}.controls{display:flex;gap:12px;align-items:center;margin:8px 0}
#slider{flex:1}#dsky{background:#2b2b2b;color:#9f9;font-family:"DejaVu Sans Mono",monospace;padding:10px 14px;
border-radius:6px;flex:0 0 250px}#dsky .lab{color:#bbb;font-size:.75em}#dsky .reg{font-size:1.5em;text-align:right;
letter-spacing:.05em}#dsky .top{display:flex;justify-content:space-between;gap:10px}
#phase{font-weight:600;margin:.4em 0}
button{font-size:1em;padding:3px 12px}"""
    return ("<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{css}</style>"
            f"<script>{_plotly_js()}</script></head><body>{body}<script>{script}</script></body></html>\n")


def flight_interactive_html(result, meta: dict | None = None) -> str:
    """The HTML text of a flight's interactive report."""
    from .style import decimate_indices

    meta = meta or {}
    h = _History(result, decimate=False)
    n = h.n
    keep = [np.flatnonzero(np.diff(np.nan_to_num(h["phase"], nan=-1)) != 0) + 1] if n else []
    idx = decimate_indices(n, keep, FRAMES) if n else np.arange(0)
    col = {k: _clean(h[k][idx]) for k in ("t", "phase", "altitude_m", "altitude_rate_mps", "downrange_m",
                                           "horizontal_velocity_mps", "forward_velocity_mps", "thrust_pct",
                                           "thrust_cmd_pct", "pitch_deg", "propellant_kg", "range_to_site_m")}
    events = [{"name": str(e["name"]), "t": float(e["t"])} for e in h.events]
    data = {"cols": col, "events": events, "phase_colors": {str(k): v for k, v in PHASE_COLORS.items()},
            "phase_labels": {str(k): v for k, v in PHASE_LABELS.items()}, "scenario": str(result.scenario),
            "outcome": str(result.outcome)}
    title = f"apollo-descent flight (interactive): {result.scenario}"
    body = (f"<h1>{html.escape(title)}</h1>"
            f"<p class=\"meta\">outcome <b>{html.escape(str(result.outcome))}</b>; scenario from "
            f"{html.escape(str(meta.get('source', 'n/a')))}. Drag to zoom, double-click to reset, hover for values; "
            "the slider (or Play) flies the descent: the LM turns with its pitch and the arrow is its thrust.</p>"
            "<div class=\"controls\"><button id=\"play\" type=\"button\">Play</button>"
            "<input id=\"slider\" type=\"range\" min=\"0\" value=\"0\" step=\"1\" aria-label=\"time\">"
            "<span id=\"tlabel\">t = 0 s</span></div>"
            "<div id=\"phase\"></div>"
            "<div class=\"row\"><div id=\"profile\" class=\"plot\" style=\"flex:1 1 auto;min-width:0\"></div>"
            "<div id=\"dsky\"><div class=\"top\"><div><div class=\"lab\">PROG</div><div class=\"reg\" id=\"prog\">--"
            "</div></div><div><div class=\"lab\">VERB</div><div class=\"reg\">16</div></div><div><div class=\"lab\">"
            "NOUN</div><div class=\"reg\" id=\"noun\">60</div></div></div>"
            "<div class=\"lab\">R1 forward velocity [ft/s]</div><div class=\"reg\" id=\"r1\"></div>"
            "<div class=\"lab\">R2 altitude rate [ft/s]</div><div class=\"reg\" id=\"r2\"></div>"
            "<div class=\"lab\">R3 altitude [ft]</div><div class=\"reg\" id=\"r3\"></div>"
            "<div class=\"lab\" id=\"dskysi\" style=\"margin-top:.6em\"></div></div></div>"
            "<div id=\"series\" class=\"plot\" style=\"height:620px\"></div>")
    return _page(title, body, "const D = " + _json(data) + ";\n" + _script("flight"))


def campaign_interactive_html(outdir) -> str:
    """The HTML text of a campaign's interactive report (landing points, sensitivity, histograms)."""
    from ..campaign.runner import load_runs, read_manifest
    from ..campaign.sensitivity import replay_command, sensitivity, with_unit
    from ..campaign.summary import complete_rows

    m = read_manifest(outdir)
    df = complete_rows(load_runs(outdir))
    colors = {"landed": "#2ca02c", "hard_landing": "#ff7f0e", "crashed": "#d62728", "out_of_propellant": "#9467bd",
              "aborted": "#7f7f7f", "error": "#000000"}
    groups = []
    for outcome, g in df.groupby("outcome"):
        groups.append({"name": f"{outcome} ({len(g)})", "color": colors.get(str(outcome), "#17becf"),
                       "x": _clean(g["landing_downrange_m"]), "y": _clean(g["landing_crossrange_m"]),
                       "text": [f"run {int(r)}: {outcome}<br>miss {mi:.1f} m, propellant left {p:.0f} kg<br>"
                                f"{html.escape(replay_command(outdir, r))}"
                                for r, mi, p in zip(g["run_id"], g["miss_distance_m"].fillna(np.nan),
                                                    g["propellant_remaining_kg"].fillna(np.nan), strict=True)]})
    sens = sensitivity(df, top=12)
    down = df[df["outcome"].isin(("landed", "hard_landing"))]
    data = {"groups": groups, "sens": {"names": [with_unit(r["input"]) for r in sens][::-1],
                                       "outcome": [r["mi_outcome_bits"] for r in sens][::-1],
                                       "miss": [r["mi_miss_bits"] for r in sens][::-1]},
            "hist": {"propellant remaining at touchdown [kg]": _clean(down["propellant_remaining_kg"]),
                     "|vertical velocity| at touchdown [m/s]": _clean(down["vertical_velocity_mps"].abs()),
                     "miss distance [m]": _clean(down["miss_distance_m"])}}
    title = "apollo-descent campaign (interactive)"
    body = (f"<h1>{html.escape(title)}</h1><p class=\"meta\">scenario {html.escape(str(m.get('scenario_source')))}, "
            f"dispersions {html.escape(str(m.get('spec_source')))}, master seed {html.escape(str(m.get('seed')))}, "
            f"{len(df)} runs. Hover a landing point for its run and the command that flies it again.</p>"
            "<div id=\"landing\" class=\"plot\" style=\"height:560px\"></div>"
            "<div id=\"sens\" class=\"plot\"></div><div id=\"hist\" class=\"plot\"></div>")
    return _page(title, body, "const D = " + _json(data) + ";\n" + _script("campaign"))


def write_interactive(outdir, path=None, result=None, meta=None) -> Path:
    """Write the interactive report of a flight (``fly --out``) or campaign directory; returns its path
    (default DIR/interactive.html)."""
    d = Path(outdir)
    path = Path(path) if path else d / INTERACTIVE_FILE
    if (d / "manifest.json").is_file():
        text = campaign_interactive_html(d)
    else:
        if result is None:
            from .html import load_flight

            result, meta = load_flight(d)
        text = flight_interactive_html(result, meta)
    path.write_text(text, encoding="utf-8")
    return path
