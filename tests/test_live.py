"""The live DSKY view and a piloted descent, driven in a pseudo-terminal (pexpect)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import time

import pytest

from apollo_descent.cli import main
from apollo_descent.cli.live import LiveFlight, dsky
from apollo_descent.sim.scenario import read_scenario_file

pytestmark = pytest.mark.slow


def test_live_flight_refly_is_exact():
    """An input changes the flight only after its time: the state before it is unchanged."""
    raw, src = read_scenario_file("r695")
    f = LiveFlight(raw, src)
    before = f.state(600.0)
    assert f.state(640.0)["program"] == 64
    assert f.act("redesignate", 640.0, az=1, el=1).startswith("site redesignated")
    assert f.state(600.0) == {**before, "info": f.state(600.0)["info"], "alarms": before["alarms"]}
    assert f.result.event("redesignation") is not None
    # not permitted outside P64
    assert "not permitted" in f.act("redesignate", 100.0, el=1)
    assert "P66" in f.act("rod", 650.0, clicks=1)
    prog, noun, regs = dsky(f.state(300.0))
    assert (prog, noun) == ("63", "63") and len(regs) == 3
    assert dsky(f.state(650.0))[:2] == ("64", "64")
    assert dsky(f.state(690.0))[:2] == ("66", "60")


def _tmux(*args):
    return subprocess.run(["tmux", *args], capture_output=True, text=True, timeout=30)


def _screen(session):
    return _tmux("capture-pane", "-t", session, "-p").stdout


def _wait(session, text, timeout=60.0):
    t0 = time.time()
    while time.time() - t0 < timeout:
        scr = _screen(session)
        if re.search(text, scr):
            return scr
        time.sleep(0.1)
    raise AssertionError(f"{text!r} never shown; screen:\n{_screen(session)}")


def test_piloted_descent_in_a_terminal(tmp_path):
    """Drive the live view in tmux (a real terminal): keys redesignate, take over and click the ROD
    switch; the screen shows the programs and nouns; the inputs are in the result and replay."""
    if shutil.which("tmux") is None:
        pytest.skip("tmux not installed")
    out = tmp_path / "flight"
    session = f"apollo{os.getpid()}"
    cmd = f"{sys.executable} -m apollo_descent.cli fly r695 --live --pilot --speed 3 --from 650 --out {out}; sleep 60"
    _tmux("new-session", "-d", "-s", session, "-x", "110", "-y", "45", f"TERM=xterm {cmd}")
    try:
        _wait(session, r"PROG 64\s+VERB 06\s+NOUN 64")
        _tmux("send-keys", "-t", session, "Up")  # +1 elevation click: site farther
        _wait(session, "site redesignated", 20)
        _wait(session, "last event: redesignation", 20)  # the LGC took it on its next pass
        _tmux("send-keys", "-t", session, "p")  # take over: P66
        _wait(session, r"PROG 66\s+VERB 06\s+NOUN 60", 20)
        _tmux("send-keys", "-t", session, "Up")  # ROD switch up
        _wait(session, "ROD click", 20)
        _wait(session, "LANDED|HARD_LANDING|CRASHED", 90)
        _tmux("send-keys", "-t", session, "q")
        scr = _wait(session, "crew inputs: 3 recorded", 60)
        assert "replay with" in scr
    finally:
        _tmux("kill-session", "-t", session)
    data = json.loads((out / "result.json").read_text())
    names = [e["name"] for e in data["events"]]
    assert "redesignation" in names and "rod_click" in names and "p66" in names
    assert [a["kind"] for a in data["info"]["crew_inputs"]] == ["redesignate", "takeover", "rod"]
    # the recorded flight replays exactly
    assert main(["replay", str(out / "result.json")]) == 0


def test_live_without_a_terminal_prints_lines(capsys):
    assert main(["fly", "r695", "--live", "--speed", "1000", "--from", "660"]) == 0
    text = capsys.readouterr().out
    assert "PROG 66 NOUN 60" in text and "event contact_light" in text and "Touchdown" in text
    assert main(["fly", "r695", "--pilot"]) == 2
