"""The interactive reports in headless Chromium: Plotly renders offline from the one file, the time
slider moves the LM, its thrust arrow, the cursor and the DSKY, hover reports values, and the
console stays free of errors. Skipped without chromium/chromedriver unless
APOLLO_DESCENT_REQUIRE_BROWSER=1 (CI), as in test_report_browser.py."""

from __future__ import annotations

import base64
import json

import numpy as np
import pandas as pd
import pytest

from apollo_descent.report.interactive import campaign_interactive_html, flight_interactive_html
from test_plots import fake_result
from test_report_browser import ARTIFACTS, Browser, _need_browser


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    _need_browser()
    b = Browser(tmp_path_factory.mktemp("browser-interactive"))
    yield b
    b.close()


STATE = """
const gd = document.getElementById(arguments[0]);
const lm = gd && gd.data ? gd.data[gd.data.length - 1] : null;
const ann = gd && gd.layout && gd.layout.annotations ? gd.layout.annotations[0] : null;
return {ready: !!window.__ready, plotly: typeof Plotly, frame: window.__frame, hovers: window.__hovers,
        lm: lm ? {x: lm.x[0], y: lm.y[0], angle: lm.marker.angle} : null,
        arrow: ann ? {ax: ann.ax, ay: ann.ay} : null,
        prog: (document.getElementById('prog') || {}).textContent,
        r3: (document.getElementById('r3') || {}).textContent,
        phase: (document.getElementById('phase') || {}).textContent,
        cursor: document.getElementById('series') ? document.getElementById('series').layout.shapes[0].x0 : null,
        scripts_with_src: document.querySelectorAll('script[src]').length,
        svgs: document.querySelectorAll('.main-svg').length};
"""

MOVE = """
const s = document.getElementById('slider'); s.value = String(arguments[0]);
s.dispatchEvent(new Event('input')); return +s.max;
"""


def _hover(browser, css, dx=0, dy=0):
    """Move the mouse to the centre (+dx, +dy px) of the element ``css``, as a user would."""
    el = browser.cmd("/element", {"using": "css selector", "value": css})
    key = next(iter(el))
    browser.cmd("/actions", {"actions": [{"type": "pointer", "id": "mouse", "parameters": {"pointerType": "mouse"},
                                          "actions": [{"type": "pointerMove", "duration": 0, "origin": {key: el[key]},
                                                       "x": dx, "y": dy},
                                                      {"type": "pointerMove", "duration": 100, "origin": {key: el[key]},
                                                       "x": dx + 3, "y": dy + 1},
                                                      {"type": "pause", "duration": 150}]}]})


def _errors(browser):
    return [x for x in browser.cmd("/se/log", {"type": "browser"}) if x.get("level") in ("SEVERE", "ERROR")]


def _shot(browser, name):
    ARTIFACTS.mkdir(exist_ok=True)
    (ARTIFACTS / name).write_bytes(base64.b64decode(browser.cmd("/screenshot", method="GET")))


def test_flight_interactive_slider_and_hover(browser, tmp_path):
    r = fake_result(p65=True)
    page = tmp_path / "interactive.html"
    page.write_text(flight_interactive_html(r, {"source": "<b>fake</b>"}))
    text = page.read_text()
    assert "<b>fake</b>" not in text and "&lt;b&gt;fake&lt;/b&gt;" in text
    browser.cmd("/url", {"url": page.resolve().as_uri()})
    s0 = browser.cmd("/execute/sync", {"script": STATE, "args": ["profile"]})
    assert s0["ready"] and s0["plotly"] == "object" and s0["scripts_with_src"] == 0  # nothing loaded from outside
    assert s0["svgs"] >= 2 and s0["frame"] == 0
    top = browser.cmd("/execute/sync", {"script": MOVE, "args": [10**6]})
    # the slider's frames cover the history; move to a frame in P64 and one at the end
    t = r.history_arrays["t"]
    i64 = None
    for i in range(top + 1):
        browser.cmd("/execute/sync", {"script": MOVE, "args": [i]})
        st = browser.cmd("/execute/sync", {"script": STATE, "args": ["profile"]})
        if st["prog"] == "64":
            i64 = i
            break
    assert i64 is not None, "no slider frame shows P64 on the DSKY"
    st64 = browser.cmd("/execute/sync", {"script": STATE, "args": ["profile"]})
    assert st64["frame"] == i64 and "P64" in st64["phase"]
    # the cursor and the LM are where the history says at that time
    tc = st64["cursor"]
    assert 500.0 - 1.0 <= tc <= 658.0
    j = int(np.argmin(np.abs(t - tc)))
    assert abs(st64["lm"]["y"] - r.history_arrays["altitude_m"][j]) < 5.0
    assert abs(st64["lm"]["angle"] + r.history_arrays["pitch_deg"][j]) < 0.5
    # R3 is the altitude in feet, as the DSKY showed it
    assert abs(int(st64["r3"]) - r.history_arrays["altitude_m"][j] / 0.3048) < 20.0
    # the thrust arrow: length 0.8 px per % of rated thrust, along the pitch
    f = r.history_arrays["thrust_pct"][j]
    assert abs(np.hypot(st64["arrow"]["ax"], st64["arrow"]["ay"]) - 0.8 * f) < 1.0
    browser.cmd("/execute/sync", {"script": MOVE, "args": [top]})
    end = browser.cmd("/execute/sync", {"script": STATE, "args": ["profile"]})
    assert end["prog"] in ("65", "66") and end["lm"]["y"] < 5.0
    # hover: the mouse moved over the time series and over the profile (WebDriver pointer actions)
    _hover(browser, "#series .nsewdrag")
    hover_text = browser.cmd("/execute/sync", {"script": "return document.querySelector('#series .hoverlayer')"
                                                         ".textContent;", "args": []})
    assert "altitude" in hover_text and " s" in hover_text, hover_text
    _hover(browser, "#profile .nsewdrag", dx=-40)
    st = browser.cmd("/execute/sync", {"script": STATE, "args": ["profile"]})
    assert st["hovers"] >= 1
    # play runs the frames forward
    browser.cmd("/execute/sync", {"script": MOVE, "args": [0]})
    browser.cmd("/execute/sync", {"script": "document.getElementById('play').click(); return 0;", "args": []})
    browser.cmd("/execute/async", {"script": "const done = arguments[arguments.length - 1]; setTimeout(done, 600);",
                                   "args": []})
    st = browser.cmd("/execute/sync", {"script": STATE, "args": ["profile"]})
    assert st["frame"] > 2
    _shot(browser, "interactive-flight.png")
    assert _errors(browser) == []


def test_campaign_interactive_renders_and_hovers(browser, tmp_path):
    from apollo_descent.campaign.runner import write_batch

    rng = np.random.default_rng(5)
    n = 300
    x = rng.normal(size=n)
    outcome = np.where(x > 2.0, "crashed", "landed")
    rows = pd.DataFrame({"run_id": np.arange(n), "seed": np.arange(n), "in.vehicle.mass": 15100 + 50 * x,
                         "in.site.crossrange": rng.normal(size=n), "outcome": outcome, "error": "",
                         "landing_downrange_m": 30 * x, "landing_crossrange_m": rng.normal(size=n) * 10,
                         "miss_distance_m": np.abs(30 * x), "propellant_remaining_kg": 600 + 20 * x,
                         "vertical_velocity_mps": -1.0 + 0.1 * x, "horizontal_velocity_mps": 0.2 + 0 * x,
                         "tilt_deg": 1.0 + 0 * x, "alarms": ""})
    d = tmp_path / "mc"
    write_batch(d, rows.to_dict("records"))
    (d / "manifest.json").write_text(json.dumps({"scenario": {}, "scenario_source": "<x>", "spec": {},
                                                 "spec_source": "<y>", "seed": 1, "runs": n}))
    page = d / "interactive.html"
    page.write_text(campaign_interactive_html(d))
    browser.cmd("/url", {"url": page.resolve().as_uri()})
    st = browser.cmd("/execute/sync", {"script": "return {ready: !!window.__ready, n: document.getElementById("
                                                 "'landing').data.length, svgs: document.querySelectorAll("
                                                 "'.main-svg').length};", "args": []})
    assert st["ready"] and st["n"] == 3 and st["svgs"] >= 3  # landed, crashed, the site
    _hover(browser, "#landing .nsewdrag")
    _hover(browser, "#sens .nsewdrag", dx=-100)
    _hover(browser, "#hist .nsewdrag")
    assert browser.cmd("/execute/sync", {"script": "return window.__hovers;", "args": []}) >= 1
    _shot(browser, "interactive-campaign.png")
    assert _errors(browser) == []
