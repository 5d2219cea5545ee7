"""The HTML reports open in headless Chromium: every plot and table renders, no console error.

Needs Debian's chromium and chromium-driver (.ci/run installs them when missing). Without them the
test is skipped locally, and fails when APOLLO_DESCENT_REQUIRE_BROWSER=1 (set by .ci/run).
A screenshot of each report is kept in artifacts/ as a CI artefact.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest

from apollo_descent import api
from apollo_descent.cli import main

pytestmark = pytest.mark.slow

ARTIFACTS = Path(__file__).resolve().parent.parent / "artifacts"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
DRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"


def _need_browser():
    if not (Path(CHROMIUM).exists() and Path(DRIVER).exists()):
        if os.environ.get("APOLLO_DESCENT_REQUIRE_BROWSER") == "1":
            pytest.fail("chromium / chromedriver are not installed (Debian packages chromium chromium-driver)")
        pytest.skip("chromium / chromedriver not installed")


def _post(url, body=None, method="POST"):
    req = urllib.request.Request(url, data=None if body is None else json.dumps(body).encode(), method=method,
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read().decode())


class Browser:
    """A minimal WebDriver client (HTTP to chromedriver on loopback)."""

    def __init__(self, tmp):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        self.port = s.getsockname()[1]
        s.close()
        self.proc = subprocess.Popen([DRIVER, f"--port={self.port}", "--allowed-ips=127.0.0.1"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.base = f"http://127.0.0.1:{self.port}"
        for _ in range(100):
            try:
                _post(self.base + "/status", method="GET")
                break
            except OSError:
                time.sleep(0.1)
        args = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                f"--user-data-dir={tmp / 'chrome-profile'}", "--window-size=1280,2000"]
        caps = {"capabilities": {"alwaysMatch": {"browserName": "chrome", "goog:loggingPrefs": {"browser": "ALL"},
                                                 "goog:chromeOptions": {"binary": CHROMIUM, "args": args}}}}
        self.sid = _post(self.base + "/session", caps)["value"]["sessionId"]

    def cmd(self, path, body=None, method="POST"):
        return _post(f"{self.base}/session/{self.sid}{path}", body, method)["value"]

    def close(self):
        try:
            _post(f"{self.base}/session/{self.sid}", method="DELETE")
        finally:
            self.proc.terminate()
            self.proc.wait(timeout=10)


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    _need_browser()
    b = Browser(tmp_path_factory.mktemp("browser"))
    yield b
    b.close()


CHECK = """
const figs = [...document.querySelectorAll('figure')];
const svgs = figs.map(f => { const s = f.querySelector('svg'); if (!s) return 0;
  const r = s.getBoundingClientRect(); return r.width * r.height; });
const tables = [...document.querySelectorAll('table')].map(t => t.querySelectorAll('tbody tr').length);
return {figures: figs.length, svg_areas: svgs, tables: tables, title: document.title,
        text: document.body.innerText.length};
"""


def _open(browser, path, shot):
    browser.cmd("/url", {"url": path.resolve().as_uri()})
    info = browser.cmd("/execute/sync", {"script": CHECK, "args": []})
    logs = browser.cmd("/se/log", {"type": "browser"})
    ARTIFACTS.mkdir(exist_ok=True)
    (ARTIFACTS / shot).write_bytes(base64.b64decode(browser.cmd("/screenshot", method="GET")))
    return info, [x for x in logs if x.get("level") in ("SEVERE", "ERROR")]


def test_flight_report_renders(browser, tmp_path, capsys):
    out = tmp_path / "flight"
    evil = tmp_path / "evil.toml"
    # text from a scenario file is escaped: a description with markup must show as text
    evil.write_text('name = "x<script>alert(1)</script>"\nconstants = "r695"\n'
                    'description = "<img src=x onerror=alert(2)> & <b>bold</b>"\n')
    assert main(["fly", str(evil), "--out", str(out), "--report"]) == 0
    html = (out / "report.html").read_text()
    assert "<script>" not in html and "&lt;script&gt;" in html and "&lt;img" in html
    # the interactive report beside it, with the same escaping
    inter = (out / "interactive.html").read_text()
    assert "<script>alert" not in inter and "x&lt;script&gt;alert(1)&lt;/script&gt;" in inter
    info, errors = _open(browser, out / "report.html", "report-flight.png")
    assert errors == []
    assert info["figures"] == 7 and all(a > 50_000 for a in info["svg_areas"]), info
    # event timeline, touchdown, comparison with R-695 (alarms: a sentence when there are none)
    assert len(info["tables"]) >= 3 and all(n > 0 for n in info["tables"]), info
    assert info["title"].startswith("apollo-descent flight")


def test_campaign_report_renders(browser, tmp_path):
    api.monte_carlo(tmp_path / "mc", runs=20, workers=2, batch_size=10)
    assert main(["report", str(tmp_path / "mc")]) == 0
    assert (tmp_path / "mc" / "interactive.html").is_file()
    info, errors = _open(browser, tmp_path / "mc" / "report.html", "report-campaign.png")
    assert errors == []
    assert info["figures"] == 3 and all(a > 50_000 for a in info["svg_areas"]), info
    assert len(info["tables"]) >= 3 and all(n > 0 for n in info["tables"])
    # refuses to replace the report without --force
    assert main(["report", str(tmp_path / "mc")]) == 2
    assert main(["report", str(tmp_path / "mc"), "--force"]) == 0
