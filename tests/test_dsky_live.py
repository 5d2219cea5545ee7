"""The live view's DSKY: the R-695 display program (lgc/display.py) and its keys, the crew-script
keys (crew/script.py, scenario crew.keys), the DSKY frame, and the emulated AGC's DSKY behind the
same face-provider interface. The display-program tests fly nothing: they feed the program's
display requests, alarms and keys by hand."""

from __future__ import annotations

from pathlib import Path

import pytest

from apollo_descent.agc import dsky as agc_dsky
from apollo_descent.cli.live import (
    FRAME_WIDTH,
    AGCFace,
    dsky_frame,
    dsky_key,
    dsky_line,
    flash_phase,
    key_groups,
    type_chars,
)
from apollo_descent.crew.script import key_lr_commands, key_names
from apollo_descent.errors import InputError
from apollo_descent.lgc import display as d
from apollo_descent.sim.scenario import build_scenario

FT, NMI = 0.3048, 1852.0


def values(t):
    """A descent's display values, simple functions of t."""
    return {"abvel_mps": 1500.0 * FT, "hdot_mps": -12.3 * FT, "hcalc_m": 30000.0 * FT, "vhoriz_mps": 55.5 * FT,
            "tredes_s": 47.0, "lpd_deg": 39.6, "ttf_s": -400.0 + t / 2.0, "range_m": 12.3 * NMI,
            "delta_h_m": -2884.0 * FT, "dv_mps": 100.0 * FT, "tfi_s": t, "clock_s": 3600.0 + t,
            "comp_acty": False, "lr_expected": t >= 0.0, "lr_alt_good": t >= 250.0, "lr_vel_good": t >= 260.0}


PROGRAMS = [(-40.0, "63"), (500.0, "64"), (600.0, "66")]


def program(keys=(), alarms=()):
    posts = d.program_posts([(500.0, 64), (600.0, 66)], -40.0, 26.0)
    ks = [d.Key(t, k) for t, text in keys for k in key_names("keys", text)]
    return d.DisplayProgram(posts, PROGRAMS, [d.Alarm(t, c) for t, c in alarms], ks)


def vn(face):
    return face["prog"], face["verb"], face["noun"]


def lit(face):
    return {k for k, v in face["lamps"].items() if v}


def test_lamps_and_keys_are_the_agcs():
    assert d.LAMPS == agc_dsky.LAMPS
    assert set(d.KEYS) == set(agc_dsky.KEYCODES) | {agc_dsky.PRO}


def test_register_formats_as_luminary_displayed_them():
    assert d.ftps(-12.34 * FT) == "-00123"          # XXXX.X ft/s
    assert d.ft(1000.0) == "+03281"                 # XXXXX. ft
    assert d.ft(-0.1) == "+00000" and d.ft(None) == d.BLANK and d.ft(float("nan")) == d.BLANK
    assert d.nmi(12.34 * NMI) == "+00123"           # XXXX.X nmi
    assert d.minsec(-312.0) == "-05 12" and d.minsec(75.0) == "+01 15"
    assert d.funny(47.2, 39.6) == "+47 40" and d.funny(3.0, 80.0) == "+03 99"   # LPD outside 0-75: 99
    assert d.octal("1202") == " 01202" and d.octal("523") == " 00523"
    assert d.signed(123456.0) == "+99999"


def test_the_flown_programs_displays_phase_by_phase():
    p = program()
    assert vn(p.face(-38.0, values)) == ("63", "06", "62")
    blank = p.face(-33.0, values)                   # TIG-35 to TIG-30: the DSKY blank
    assert blank["verb"].strip() == "" and blank["r1"].strip() == ""
    f = p.face(-3.0, values)                         # the engine-enable request
    assert vn(f) == ("63", "99", "62") and f["flash"]
    assert p.face(-3.0, values, flash_on=False)["verb"] == "  "
    assert f["r2"] == "-00 03"                       # time from ignition, min/sec
    f = p.face(10.0, values)
    assert vn(f) == ("63", "06", "62") and not f["flash"] and f["r2"] == "+00 10"
    assert vn(p.face(100.0, values)) == ("63", "06", "63")
    f = p.face(100.0, values)
    assert f["r1"] == "+15000" and f["r2"] == "-00123" and f["r3"] == "+30000"
    f = p.face(510.0, values)                        # P64: flashing, waits for PRO
    assert vn(f) == ("64", "06", "64") and f["flash"] and f["r1"] == "+47 40"
    assert vn(p.face(610.0, values)) == ("66", "06", "60")
    assert p.face(610.0, values)["r1"] == "+00555"


def test_pro_answers_the_p64_display_and_an_unasked_pro_is_an_operator_error():
    p = program(keys=[(505.0, "P")])
    assert not p.face(506.0, values)["flash"]
    assert p.state(506.0).commands == [(505.0, "pro:p64")]
    p = program(keys=[(100.0, "P")])
    assert "OPR ERR" in lit(p.face(101.0, values))
    p = program(keys=[(-2.0, "P")])                  # PRO on V99N62: the engine enabled, V06N62 again
    assert vn(p.face(-1.0, values)) == ("63", "06", "62") and not p.face(-1.0, values)["flash"]
    assert p.state(-1.0).commands == [(-2.0, "pro:v99n62")]


def test_lamps_alt_vel_from_the_radar_and_prog_on_an_alarm_until_rset():
    p = program(alarms=[(300.0, "1202")], keys=[(330.0, "V05N09E"), (340.0, "R")])
    assert not {"ALT", "VEL"} & lit(p.face(-10.0, values))       # radar not expected yet
    assert {"ALT", "VEL"} <= lit(p.face(10.0, values))
    assert lit(p.face(255.0, values)) & {"ALT", "VEL"} == {"VEL"}
    assert "PROG" not in lit(p.face(299.0, values))
    f = p.face(331.0, values)
    assert "PROG" in lit(f) and vn(f) == ("63", "05", "09") and f["r1"] == " 01202" and f["r2"] == " 00000"
    assert "PROG" not in lit(p.face(341.0, values))
    busy = dict(values(100.0), comp_acty=True)
    assert "COMP ACTY" in lit(program().face(100.0, lambda t: busy))


def test_v16n68_is_a_monitor_until_p64_takes_the_display():
    p = program(keys=[(304.0, "V16N68E")])
    f = p.face(305.5, values)
    assert vn(f) == ("63", "16", "68")
    assert f["r1"] == "+00123" and f["r3"] == "-02884"
    assert f["r2"] == d.minsec(-400.0 + 305.0 / 2.0)              # refreshed each second from the keying
    f = p.face(501.0, values)
    assert vn(f) == ("64", "06", "64") and f["flash"] and "KEY REL" not in lit(f)


def test_a_crew_display_holds_the_dsky_key_rel_gives_it_back():
    p = program(keys=[(490.0, "V06N68E"), (520.0, "K")])
    f = p.face(510.0, values)
    assert vn(f) == ("64", "06", "68") and "KEY REL" in lit(f)     # P64 wants the DSKY
    f = p.face(521.0, values)
    assert vn(f) == ("64", "06", "64") and "KEY REL" not in lit(f) and f["flash"]
    p = program(keys=[(499.5, "V1")])                                   # keying when P64 comes
    assert "KEY REL" in lit(p.face(501.0, values)) and p.face(501.0, values)["verb"] == "1 "


@pytest.mark.parametrize("keys", ["V37E", "V99E", "V06N77E", "V05N63E", "5", "V1E", "V16N6+"])
def test_an_illegal_key_sequence_lights_opr_err_and_rset_clears_it(keys):
    p = program(keys=[(100.0, keys), (110.0, "R")])
    f = p.face(101.0, values)
    assert "OPR ERR" in lit(f)
    assert "OPR ERR" not in lit(p.face(111.0, values))
    assert vn(p.face(111.0, values)) == ("63", "06", "63")
    assert "OPR ERR" not in lit(program(keys=[(100.0, "V16N63E")]).face(101.0, values))


def test_keying_shows_the_digits_and_clr_clears_them():
    p = program(keys=[(100.0, "V1"), (101.0, "C"), (102.0, "N6")])
    assert p.face(100.5, values)["verb"] == "1 "
    assert p.face(101.5, values)["verb"] == "  "
    assert p.face(102.5, values)["noun"] == "6 "


def test_v35_lamp_test_then_back():
    p = program(keys=[(100.0, "V35E")])
    f = p.face(101.0, values)
    assert (f["prog"], f["r1"], f["r3"]) == ("88", "+88888", "+88888") and f["flash"]
    assert lit(f) == set(d.LAMPS) - set(d.LAMP_TEST_DARK)
    f = p.face(100.0 + d.LAMP_TEST_S + 0.5, values)
    assert vn(f) == ("63", "06", "63") and not lit(f) - {"ALT", "VEL"}


def test_the_crew_script_gets_v57_and_v58_from_the_keys():
    assert key_lr_commands([(("time", 10.0), key_names("k", "V57E"))]) == {"v57": ("time", 10.0)}
    # a sequence runs on across entries: the entry whose ENTR completes it gives the trigger
    cmds = key_lr_commands([(("time", 5.0), key_names("k", "V5")), (("after_p64", 2.0), key_names("k", "8E"))])
    assert cmds == {"v58": ("after_p64", 2.0)}
    assert key_lr_commands([(("time", 5.0), key_names("k", "V16N68EV06N63E"))]) == {}
    with pytest.raises(ValueError, match=r"crew.keys\[1\].keys: V57E is keyed a second time"):
        key_lr_commands([(("time", 1.0), ["VERB", "5", "7", "ENTR"]), (("time", 2.0), key_names("k", "V57E"))])


def test_scenario_crew_keys_are_checked_and_reach_the_crew_script():
    sc = build_scenario({"crew": {"keys": [{"time": 304.0, "keys": "V16N68E"}, {"time": "400 s", "keys": "V58E"}]}})
    assert sc.values["crew"]["v58"] == ("time", 400.0) and sc.values["crew"]["v57"] is None
    assert sc.values["crew"]["keys"][0] == (("time", 304.0), ["VERB", "1", "6", "NOUN", "6", "8", "ENTR"])
    with pytest.raises(InputError, match=r"crew.keys\[0\].keys: 'X' is not a DSKY key"):
        build_scenario({"crew": {"keys": [{"time": 1.0, "keys": "VX"}]}})
    with pytest.raises(InputError, match=r"crew.keys\[0\]: unknown key 'key'"):
        build_scenario({"crew": {"keys": [{"time": 1.0, "key": "V57E"}]}})
    with pytest.raises(InputError, match="crew.keys: V57E is keyed and crew.v57 is also given"):
        build_scenario({"crew": {"v57": {"time": 1.0}, "keys": [{"time": 2.0, "keys": "V57E"}]}})
    with pytest.raises(InputError, match=r"crew.keys\[0\].keys: '' is not a key string"):
        build_scenario({"crew": {"keys": [{"time": 1.0, "keys": ""}]}})


def test_key_groups_record_sequences_that_parse_back():
    keys = [(1.0, "VERB"), (1.1, "1"), (1.2, "6"), (1.3, "NOUN"), (1.4, "6"), (1.5, "8"), (1.62, "ENTR"),
            (5.0, "PRO"), (7.0, "VERB"), (7.1, "3")]
    groups = key_groups(keys)
    assert groups == [{"time": 1.6, "keys": "V16N68E"}, {"time": 5.0, "keys": "P"}, {"time": 7.1, "keys": "V3"}]
    assert [k for g in groups for k in agc_dsky.parse_keys(g["keys"])] == [k for _, k in keys]


def test_terminal_keys_and_the_flash():
    assert [dsky_key(c) for c in "vN5e\n+pkrcq"] == ["VERB", "NOUN", "5", "ENTR", "ENTR", "+", "PRO", "KEYREL",
                                                     "RSET", "CLR", None]
    assert flash_phase(0.1) and not flash_phase(0.5) and flash_phase(0.7)   # 1.5 Hz: 1/3 s on, 1/3 s off


def test_the_frame_is_aligned_and_shows_the_lamps():
    f = program(alarms=[(300.0, "1202")]).face(310.0, values)
    lines = dsky_frame(f)
    assert len({len(x) for x in lines}) == 1 and len(lines[0]) == FRAME_WIDTH
    text = "\n".join(lines)
    assert "[PROG]" in text and " vel " in text and " alt " in text and "PROG 63" in text
    assert "VERB 06    NOUN 63" in text and "+30000" in text
    bars = {x.index("|", 2) for x in lines[1:-1]}          # the panel divider is one column
    assert len(bars) == 1
    assert "lamps: PROG  " in dsky_line(f) + "  "


ROPE = (Path(__file__).resolve().parents[1] / ".." / "shared" / "rope" / "Luminary099.binsource").resolve()


@pytest.mark.slow
def test_the_agc_dsky_behind_the_live_view_keys():
    """The emulated AGC as the live view's face provider: Luminary 099 cold-started, V35E typed
    through the live view's key handling lights the lamps; V16N65E shows the AGC clock; the same
    renderer draws it."""
    if not ROPE.is_file():
        pytest.skip(f"the flown rope is not at {ROPE}")
    from apollo_descent.agc.computer import Computer

    face = AGCFace(Computer(ROPE))
    face.advance(0.5)
    type_chars(face, "v35e", gap_s=0.05)
    seen = set()
    for _ in range(15):
        face.advance(0.1)
        f = face.face()
        seen |= lit(f)
    assert set(d.LAMPS) - set(d.LAMP_TEST_DARK) <= seen
    assert len({len(x) for x in dsky_frame(f)}) == 1
    face.advance(6.0)
    type_chars(face, "v16n65e", gap_s=0.05)
    face.advance(1.5)
    f = face.face()
    assert (f["verb"], f["noun"]) == ("16", "65")
    shown = int(f["r1"][1:]) * 3600 + int(f["r2"][1:]) * 60 + int(f["r3"][1:]) / 100.0
    assert 0.0 <= face.computer.clock() - shown <= 1.05
    assert "VERB 16    NOUN 65" in "\n".join(dsky_frame(f))
    assert face.computer.alarms() == []


@pytest.mark.slow
def test_the_agc_dsky_in_a_terminal():
    """The emulated AGC's DSKY in the live view's terminal loop (run_dsky, driven in tmux): keys
    typed at the terminal reach the flown program -- V35E lights the lamps, V16N65E shows the clock."""
    import os
    import re
    import shutil
    import subprocess
    import sys
    import time

    if shutil.which("tmux") is None or not ROPE.is_file():
        pytest.skip("tmux or the flown rope is missing")
    session = f"agcdsky{os.getpid()}"
    prog = ("from apollo_descent.agc.computer import Computer; from apollo_descent.cli.live import AGCFace, run_dsky; "
            f"run_dsky(AGCFace(Computer({str(ROPE)!r})), 'Luminary 099')")
    cmd = f"{sys.executable} -c \"{prog}\"; sleep 30"

    def tmux(*a):
        return subprocess.run(["tmux", *a], capture_output=True, text=True, timeout=30)

    def wait(pattern, timeout=120.0):
        t0 = time.time()
        while time.time() - t0 < timeout:
            scr = tmux("capture-pane", "-t", session, "-p").stdout
            if re.search(pattern, scr):
                return scr
            time.sleep(0.1)
        raise AssertionError(f"{pattern!r} never shown:\n{scr}")

    tmux("new-session", "-d", "-s", session, "-x", "100", "-y", "30", f"TERM=xterm {cmd}")
    try:
        wait(r"PROG")
        for ch in "v35e":
            tmux("send-keys", "-t", session, ch)
            time.sleep(0.2)
        wait(r"\[KEY REL\]", 30)
        seen = ""
        for _ in range(20):                    # the lamp test flashes: collect what the screen showed
            seen += tmux("capture-pane", "-t", session, "-p").stdout
            time.sleep(0.1)
        for text in ("[KEY REL]", "[OPR ERR]", "[RESTART]", "[PROG]", "[ALT]", "[VEL]", "[TRACKER]", "88888"):
            assert text in seen, text
        time.sleep(6.0)
        for ch in "v16n65e":
            tmux("send-keys", "-t", session, ch)
            time.sleep(0.2)
        wait(r"VERB 16\s+NOUN 65", 30)
        tmux("send-keys", "-t", session, "q")
    finally:
        tmux("kill-session", "-t", session)


@pytest.mark.slow
def test_the_live_view_flies_the_flown_program_and_its_keys_reach_it(capsys):
    """``fly --live --computer luminary099``: the emulated AGC flies the descent while the view
    runs (AGCLiveFlight); keys typed through the live view's key handling reach the running
    program (V16N68E puts up noun 68 in P63, as Aldrin keyed it), and the flight still lands with
    the same Result as ``fly``; the command line (lines mode) ends on the landed DSKY frame."""
    if not ROPE.is_file():
        pytest.skip(f"the flown rope is not at {ROPE}")
    from apollo_descent import api, cli
    from apollo_descent.cli.live import AGCLiveFlight, run_live_agc

    sc = api.load_scenario("apollo11", overrides=api.computer_overrides("luminary099"))
    flight = AGCLiveFlight(sc)
    flight.advance_to(30.0, wall_budget_s=120.0)
    assert 29.9 <= flight.t <= 30.2 and flight.face()["prog"] == "63"
    assert (flight.face()["verb"], flight.face()["noun"]) == ("06", "63")
    for ch in "v16n68e":
        flight.press(dsky_key(ch))
        flight.advance_to(flight.t + 0.3, wall_budget_s=30.0)
    flight.advance_to(flight.t + 2.0, wall_budget_s=30.0)
    f = flight.face()
    assert (f["prog"], f["verb"], f["noun"]) == ("63", "16", "68")
    assert len(flight.keys) == 7 and flight.keys[-1][1] == "ENTR"
    run_live_agc(flight, speed=1000.0, t_start=flight.t, stream=open("/dev/null", "w"), tty=False)
    assert flight.result.outcome == "landed" and flight.result.alarms == []
    assert [k["key"] for k in flight.result.info["crew_inputs"]] == ["VERB", "1", "6", "NOUN", "6", "8", "ENTR"]
    code = cli.main(["fly", "apollo11", "--computer", "luminary099", "--live", "--speed", "1000", "--from", "700"])
    out = capsys.readouterr().out
    assert code == 0
    assert "event touchdown" in out and "flight ended: landed" in out and "VERB 06    NOUN 60" in out
