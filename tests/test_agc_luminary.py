"""The flown Luminary programs on the emulated AGC: cold start to the idle loop, the crew's lamp
test, the clock display, operator error; the rope and pad-load loaders; the ``dsky`` command.

The ropes are test data in ``../shared/rope/`` (never in the repository). These tests are
required: they fail, not skip, whenever that folder exists.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from apollo_descent.agc import cpu, dsky
from apollo_descent.agc.computer import Computer
from apollo_descent.agc.rope import RopeError, load_padload, parse_binsource
from apollo_descent.cli import main

ROPES = (Path(__file__).resolve().parents[1] / ".." / "shared" / "rope").resolve()
if not ROPES.is_dir():
    pytest.skip(f"the flown ropes are not in {ROPES}", allow_module_level=True)

pytestmark = pytest.mark.slow  # compiled emulator; the plain-Python pass skips these
NAMES = {"099": "Luminary099.binsource", "116": "Luminary116.binsource", "210": "Luminary210.binsource"}
_computers: dict[str, Computer] = {}


def computer(rev: str) -> Computer:
    """One cold-started computer per rope, shared by the tests of this module."""
    if rev not in _computers:
        _computers[rev] = Computer(ROPES / NAMES[rev])
    return _computers[rev]


def lit(face):
    return {k for k, v in face["lamps"].items() if v}


def shown_seconds(face) -> float:
    """Noun 65 (sampled AGC time): R1 hours, R2 minutes, R3 seconds x 100."""
    return int(face["r1"][1:]) * 3600 + int(face["r2"][1:]) * 60 + int(face["r3"][1:]) / 100.0


# -- cold start and idle -------------------------------------------------------------------------


@pytest.mark.parametrize("rev", ["099", "116", "210"])
def test_cold_start_reaches_idle_and_stays_60_s(rev):
    c = computer(rev)
    assert c.failreg > 0                       # the alarm registers were found in the rope
    busy = 0
    samples = 0
    for _ in range(600):                       # 60 s of AGC time in 0.1 s steps
        c.run_for(0.1)
        face = c.dsky()
        samples += 1
        busy += face["lamps"]["COMP ACTY"]
    assert c.time >= 60.0
    assert c.restarts() == [] and int(c.S[cpu.NRESTART]) == 0
    assert c.alarms() == []
    face = c.dsky()
    assert not face["lamps"]["PROG"] and not face["lamps"]["RESTART"] and not face["lamps"]["OPR ERR"]
    # idle: the executive runs its dummy job, COMP ACTY is off nearly all the time
    assert busy <= 0.05 * samples
    # the clock runs at 100 counts per second of machine time (TIME1 every 10 ms)
    assert abs(c.clock() - c.time) < 0.011


def test_gojam_without_the_fresh_start_buttons_finds_no_phase_table():
    """The listing's own behaviour: a GOJAM restart from an erasable memory of zeros finds the
    phase-table words and their complements disagreeing (GOPROG3) and alarms 1107 (PTBAD), then
    does a fresh start -- which is why the cold start holds MARK REJECT + ERROR RESET."""
    c = Computer(ROPES / NAMES["099"])
    c.S[:] = 0
    c.S[cpu.BREAKZ] = -1
    c.S[cpu.ALARMS] = 7
    c.cold_start(fresh_start_buttons=False)
    c.run_for(2.0)
    assert c.alarms() == ["01107"] and c.dsky()["lamps"]["PROG"]
    assert c.restarts() == []                 # a program alarm, not a hardware restart
    c.type("V05N09E")                         # the alarm codes display
    c.run_for(1.0)
    assert c.dsky()["r1"].strip() in ("01107", "+01107")


# -- the crew's verbs ----------------------------------------------------------------------------


@pytest.mark.parametrize("rev", ["099", "210"])
def test_lamp_test_v35_lights_everything_then_ends(rev):
    c = computer(rev)
    c.run_for(0.5)
    before = lit(c.dsky()) - {"COMP ACTY"}
    c.type("V35E")
    seen = set()
    digits_all_8 = False
    flashed = False
    for _ in range(20):
        c.run_for(0.1)
        f = c.dsky()
        seen |= lit(f)
        flashed |= f["flash"]
        if (f["prog"], f["verb"], f["noun"]) == ("88", "88", "88") and all(
                f[r] in ("+88888", "±88888") for r in ("r1", "r2", "r3")):
            digits_all_8 = True
    assert digits_all_8 and flashed
    expected = set(dsky.LAMPS) - {"COMP ACTY"}
    if rev == "099":   # Luminary 099's lamp test (TSTCON2 = 40674) does not drive PRIO DISP / NO DAP
        expected -= {"PRIO DISP", "NO DAP"}
    assert expected <= seen
    c.run_for(6.0)                                 # the test lasts about 5 s
    f = c.dsky()
    assert not f["flash"] and lit(f) - {"COMP ACTY"} == before   # the lamps as they were
    assert c.alarms() == [] and c.restarts() == []


@pytest.mark.parametrize("rev", ["099", "116", "210"])
def test_v16n65_shows_a_running_clock(rev):
    c = computer(rev)
    c.type("V16N65E")
    c.run_for(1.5)
    f1 = c.dsky()
    t1 = c.clock()
    assert (f1["verb"], f1["noun"]) == ("16", "65")
    s1 = shown_seconds(f1)
    # the display is refreshed once a second from the sampled TIME2/TIME1
    assert 0.0 <= t1 - s1 <= 1.05
    c.run_for(3.0)
    f2 = c.dsky()
    s2, t2 = shown_seconds(f2), c.clock()
    assert 0.0 <= t2 - s2 <= 1.05
    assert 2.0 <= s2 - s1 <= 4.0
    c.type("V34E")                                 # terminate the monitor
    assert c.alarms() == [] and c.restarts() == []


def test_illegal_verb_lights_opr_err_and_rset_clears_it():
    c = computer("099")
    c.type("V45E")               # VB45 is SPARE in Luminary 099's extended-verb table (ALM/END)
    c.run_for(0.5)
    assert c.dsky()["lamps"]["OPR ERR"]
    c.type("R")
    c.run_for(0.5)
    assert not c.dsky()["lamps"]["OPR ERR"]
    c.type("KEYREL")
    c.run_for(0.3)
    assert c.restarts() == []


def test_pro_key_reaches_the_program():
    """V37E00E selects P00 (PROG 00); V50-type requests are answered with PRO (channel 32 bit 14)."""
    c = computer("116")
    c.type("V37E00E")
    c.run_for(2.0)
    assert c.dsky()["prog"] == "00"
    c.type("P")
    c.run_for(1.0)
    assert c.restarts() == [] and not c.dsky()["lamps"]["OPR ERR"]


def test_downlink_and_injected_counts():
    """DOWNRUPT every 20 ms hands the program's channel 34/35 words to the downlink capture; PIPA
    increments injected from outside reach the counter cell (what a closed loop will do)."""
    c = computer("099")
    n0 = int(c.S[cpu.NDOWN])
    c.run_for(2.0)
    n = int(c.S[cpu.NDOWN]) - n0
    assert 99 <= n <= 101                              # 50 word pairs per second
    words = c.downlink()[-n:]
    assert (words != 0).any() and len({tuple(w) for w in words}) > 5
    before = int(c.E[cpu.PIPAZ]) & 0o77777
    c.count(cpu.PIPAZ, 7)
    c.step(5)
    after = int(c.E[cpu.PIPAZ]) & 0o77777
    assert after == before + 7                         # P00 does not read the PIPAs
    # the THRUST counter (055) drains at 3200 pulses/s while channel 14 bit 4 (thrust drive) is
    # set -- as a restart sets it; the fresh start leaves it off, so the test sets the bit here.
    # The pulses come out in take_pulses().
    c.take_pulses()
    c.C[0o14] |= 0o10
    c.E[cpu.THRUST] = 100
    c.run_for(0.02)
    assert 0 < int(c.E[cpu.THRUST]) < 100                # 3200/s: about 64 sent in 20 ms
    c.run_for(0.03)
    assert c.take_pulses() == {cpu.THRUST: 100} and int(c.E[cpu.THRUST]) == 0
    c.C[0o14] &= ~0o10
    assert c.restarts() == []


# -- loaders -------------------------------------------------------------------------------------


def test_damaged_rope_is_refused_naming_the_bank():
    text = (ROPES / NAMES["099"]).read_text(encoding="latin-1")
    fixed = parse_binsource(text, "ok")
    assert fixed.shape == (36 * 1024,) and fixed[2048] == 0o00004      # INHINT at 4000
    # change one word of bank 05 (lines after 'BANK=5')
    lines = text.splitlines()
    i = next(n for n, ln in enumerate(lines) if ln.strip().startswith("BANK=5"))
    j = next(n for n in range(i + 1, len(lines)) if lines[n].strip() and not lines[n].startswith(";"))
    words = lines[j].split()
    words[0] = f"{(int(words[0], 8) ^ 0o10):05o}"
    lines[j] = " ".join(words)
    with pytest.raises(RopeError, match="bank 05"):
        parse_binsource("\n".join(lines), "bad")
    # a parity digit wrong (Luminary 210 carries them)
    t210 = (ROPES / NAMES["210"]).read_text(encoding="latin-1").splitlines()
    k = next(n for n, ln in enumerate(t210) if ln.strip().startswith("BANK=2"))
    k = next(n for n in range(k + 1, len(t210)) if t210[n].strip() and not t210[n].startswith(";"))
    w = t210[k].split()
    w[1] = w[1][:5] + ("0" if w[1][5] == "1" else "1")
    t210[k] = " ".join(w)
    with pytest.raises(RopeError, match="bank 02 word 0001: parity"):
        parse_binsource("\n".join(t210), "bad210")


def test_padload_applied_at_cold_start():
    pad = load_padload(ROPES / "padloads" / "apollo11-lgc-padload.txt")
    assert len(pad) > 200 and all(0 <= a < 2048 and 0 <= w < 0o100000 for a, w in pad)
    c = Computer(ROPES / NAMES["099"], padload=ROPES / "padloads" / "apollo11-lgc-padload.txt")
    # the fresh start initialises some cells itself; the mission constants stay as loaded
    same = sum(int(c.E[a]) == w for a, w in pad)
    assert same >= 0.9 * len(pad)
    c.run_for(10.0)
    assert c.alarms() == [] and c.restarts() == []


# -- the command line ------------------------------------------------------------------------------


def test_dsky_command_json(capsys):
    rc = main(["dsky", "--rope", str(ROPES / NAMES["099"]), "--keys", "V16N65E", "--for", "3", "--json"])
    out = capsys.readouterr().out
    assert rc == 0
    data = json.loads(out)                 # exactly one JSON object
    assert data["dsky"]["verb"] == "16" and data["dsky"]["noun"] == "65"
    assert data["alarms"] == [] and data["restarts"] == []
    assert abs(data["clock_s"] - data["agc_time_s"]) < 0.011


def test_dsky_command_errors(capsys, tmp_path, monkeypatch):
    monkeypatch.delenv("APOLLO_DESCENT_ROPE", raising=False)
    assert main(["dsky", "--for", "1"]) == 2
    assert "APOLLO_DESCENT_ROPE" in capsys.readouterr().err
    bad = tmp_path / "bad.binsource"
    text = (ROPES / NAMES["116"]).read_text(encoding="latin-1").replace("BANK=7", "BANK=7\n00001", 1)
    bad.write_text(text)
    assert main(["dsky", "--rope", str(bad), "--for", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "bank 07" in err
    assert main(["dsky", "--rope", str(ROPES / NAMES["116"]), "--keys", "V1X"]) == 2
    assert "not a DSKY key" in capsys.readouterr().err
    assert main(["dsky", "--rope", str(ROPES / NAMES["116"]), "--for", "-3"]) == 2
    monkeypatch.setenv("APOLLO_DESCENT_ROPE", str(ROPES))
    assert main(["dsky", "--rope", "luminary210", "--keys", "V35E", "--for", "1"]) == 0
    assert "PROG 88" in capsys.readouterr().out


def test_interactive_dsky_in_a_terminal():
    if shutil.which("tmux") is None:
        pytest.skip("tmux not installed")
    session = f"agc{os.getpid()}"
    cmd = f"{sys.executable} -m apollo_descent.cli dsky --rope {ROPES / NAMES['099']}; sleep 30"
    subprocess.run(["tmux", "new-session", "-d", "-s", session, "-x", "100", "-y", "30", f"TERM=xterm {cmd}"],
                   check=True, timeout=30)

    def screen():
        return subprocess.run(["tmux", "capture-pane", "-t", session, "-p"], capture_output=True, text=True,
                              timeout=30).stdout

    def wait(text, timeout=90.0):
        t0 = time.time()
        while time.time() - t0 < timeout:
            if text in screen():
                return
            time.sleep(0.2)
        raise AssertionError(f"{text!r} never shown:\n{screen()}")

    try:
        wait("AGC time")
        for k in "v16n65e":
            subprocess.run(["tmux", "send-keys", "-t", session, k], timeout=30)
            time.sleep(0.3)
        wait("VERB 16   NOUN 65", 30)
        subprocess.run(["tmux", "send-keys", "-t", session, "q"], timeout=30)
        wait("stopped at AGC time", 30)
    finally:
        subprocess.run(["tmux", "kill-session", "-t", session], timeout=30)
