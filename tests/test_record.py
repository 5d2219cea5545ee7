"""The Apollo 11 record as package data, the comparison with it, and the built-in mission flights."""

import json
import math
import subprocess
import sys

import pytest

from apollo_descent import api
from apollo_descent.report import record

FT = 0.3048


def test_record_package_data_matches_the_flight_record():
    """records/apollo11.toml against the DSKY values in feet of ../shared/records/apollo11.md."""
    rec = record.load_record()
    tab = rec["dsky"]["table"]
    feet = {0: (49971, -2.2), 294: (36599, -109.9), 340: (31307, -129.8), 386: (22984, -92.2),
            504: (7380, -125.7), 506: (7129, -124.9), 614: (430, -11.8), 616: (410, -10.0), 684: (155, -6.3),
            754: (13, -1.2)}
    assert sorted(feet) == [int(t) for t in tab["t_s"]]
    for i, t in enumerate(tab["t_s"]):
        alt_ft, rate_fps = feet[int(t)]
        assert tab["altitude_m"][i] == pytest.approx(alt_ft * FT, abs=1.0)
        assert tab["altitude_rate_mps"][i] == pytest.approx(rate_fps * FT, abs=0.051)  # m/s printed to 0.1
    assert rec["events"]["p64"][0] == 507.0 and rec["events"]["throttle_recovery"][0] == 386.0
    assert rec["radar"]["first_delta_h_m"] == pytest.approx([-2929 * FT, -2570 * FT], abs=0.5)
    assert rec["masses"]["pdi_kg"] - rec["masses"]["landing_kg"] == pytest.approx(rec["masses"]["expended_kg"],
                                                                                  abs=0.1)


@pytest.mark.slow
def test_apollo11_flown_meets_the_goals():
    """Issue 18's goals, from the record: throttle recovery 386 +/- 5 s, P64 507 +/- 3 s at 2173 +/- 60 m and
    -38.1 +/- 2 m/s (onboard, as the DSKY showed), first radar difference -853 +/- 150 m, and about the
    flight's propellant margin (landing mass 7327 kg: within 100 kg, ~25 s of hover)."""
    r = api.fly("apollo11-flown")
    assert r.outcome == "landed"
    c = record.compare(r)
    for g in c["goals"]:
        assert g["met"], g
    assert c["masses"]["flight_landing_kg"] == pytest.approx(c["masses"]["record_landing_kg"], abs=100.0)
    td = r.event("touchdown")["t"]
    assert td == pytest.approx(754.9, abs=15.0)
    # the built-in apollo11 (perfect navigation) does not: the PDI error is what moves these
    c0 = record.compare(api.fly("apollo11"))
    assert not all(g["met"] for g in c0["goals"])


@pytest.mark.slow
@pytest.mark.parametrize("mission", ["apollo12", "apollo14", "apollo15", "apollo16", "apollo17"])
def test_mission_scenarios_land(mission):
    r = api.fly(mission)
    assert r.outcome == "landed", (r.outcome, r.touchdown)
    p64, ign = r.event("p64"), r.event("ignition")
    assert 470.0 < p64["t"] - ign["t"] < 580.0  # P63 length (R-695 typical 514 s)
    assert r.event("throttle_recovery") is not None
    assert r.info["TLAND"] - r.info["TIG"] == pytest.approx(714.1, abs=0.01)  # orbit.tland_after_tig


def test_compare_record_command_errors(tmp_path):
    (tmp_path / "compare-record.png").write_text("mine")
    p = subprocess.run([sys.executable, "-m", "apollo_descent.cli", "compare-record", "--out", str(tmp_path)],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "--force" in p.stderr and "Traceback" not in p.stderr
    assert (tmp_path / "compare-record.png").read_text() == "mine"
    p = subprocess.run([sys.executable, "-m", "apollo_descent.cli", "compare-record", "nosuch"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "nosuch" in p.stderr


@pytest.mark.slow
def test_compare_record_command_json(tmp_path):
    p = subprocess.run([sys.executable, "-m", "apollo_descent.cli", "compare-record", "--json",
                        "--out", str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    d = json.loads((tmp_path / "compare-record.json").read_text())
    assert {g["quantity"] for g in d["goals"]} == {q for q, *_ in record.GOALS}
    assert (tmp_path / "compare-record.png").stat().st_size > 10000
    assert all(g["flight"] is None or math.isfinite(g["flight"]) for g in d["goals"])
