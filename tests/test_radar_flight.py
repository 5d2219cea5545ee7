"""Closed-loop navigation with the landing radar (issue: the LM measures the Moon).

Case b of docs/equations.md#check-radar: navigated minus true state at ignition of +/-1500 m
altitude, +2 km downrange, +/-1 m/s altitude rate, +/-100 ug PIPA bias on each axis, +100 ppm scale
factor. Case c: the same with radar incorporation inhibited (V58).
"""

from __future__ import annotations

import pytest

from apollo_descent import api

pytestmark = pytest.mark.slow


def case_b(sign: int) -> list[str]:
    s = "" if sign > 0 else "-"
    return [f"navigation.initial_altitude_error={s}1500", "navigation.initial_downrange_error=2000",
            f"navigation.initial_altitude_rate_error={s}1",
            f"navigation.pipa_bias=['{s}100 ug', '{s}100 ug', '{s}100 ug']",
            "navigation.pipa_scale_factor='100 ppm'"]


@pytest.mark.parametrize("scenario", ["r695", "apollo11"])
@pytest.mark.parametrize("sign", [+1, -1])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_radar_brings_navigation_to_the_metre_level(scenario, sign, seed):
    r = api.fly(scenario, case_b(sign) + [f"sim.seed={seed}"])
    assert r.outcome == "landed"
    td = r.touchdown
    assert abs(td["vertical_velocity_mps"]) < 1.5 and td["horizontal_velocity_mps"] < 0.5
    # navigated altitude error: under 30 m at P64 start, under 3 m at 100 m altitude
    assert abs(r.info["nav_alt_err_at_p64_m"]) < 30.0
    assert abs(r.info["nav_alt_err_at_100m_m"]) < 3.0
    # the radar does not observe horizontal position: the 2 km along-track error stays a miss
    # (docs/equations.md#check-radar: 1.6-2.3 km, short of the site)
    assert 1000.0 < td["miss_distance_m"] < 3500.0
    names = [e["name"] for e in r.events]
    for n in ("lr_altitude_data_good", "lr_altitude_update", "lr_velocity_update", "high_gate",
              "antenna_position_2"):
        assert n in names
    # no valid reading is rejected after high gate with 1 % range noise (docs/equations.md#check-radar)
    assert r.info["lr_altitude_rejected"] == 0


@pytest.mark.parametrize("sign", [+1, -1])
def test_without_radar_the_descent_fails(sign):
    r = api.fly("r695", case_b(sign) + ["navigation.lr_permitted=false"])
    assert r.outcome != "landed"
    # the navigated altitude is still kilometres off at P64 (spec: +1991 / -2858 m)
    assert abs(r.info["nav_alt_err_at_p64_m"] if r.info["nav_alt_err_at_p64_m"] is not None else 1e9) > 1000.0


def test_v57_later_in_the_descent_recovers():
    """Incorporation permitted late (V57 at 7 km): the updates still converge before high gate."""
    r = api.fly("r695", case_b(+1) + ["navigation.lr_permitted=false", "crew.v57={altitude = 7000}"])
    assert "v57_lr_permit" in [e["name"] for e in r.events]
    assert r.outcome == "landed"
    assert abs(r.info["nav_alt_err_at_100m_m"]) < 3.0


@pytest.mark.parametrize("scenario", ["r695", "apollo11"])
def test_radar_dropout_in_p66_does_not_upset_the_descent(scenario):
    base = api.fly(scenario, ["crew.p66_takeover={altitude = 60}"])
    t66 = base.event("p66")["t"]
    r = api.fly(scenario, ["crew.p66_takeover={altitude = 60}", f"radar.dropouts=[[{t66 + 2}, {t66 + 12}]]"])
    assert r.outcome == "landed"
    assert abs(r.touchdown["vertical_velocity_mps"] - base.touchdown["vertical_velocity_mps"]) < 0.2
    assert r.touchdown["horizontal_velocity_mps"] < 0.5
    assert r.touchdown["miss_distance_m"] < base.touchdown["miss_distance_m"] + 5.0


def test_antenna_failure_raises_alarm_523_and_still_lands():
    r = api.fly("r695", ["radar.antenna_fails=true"])
    assert [a["code"] for a in r.alarms] == ["523"]
    hg = r.event("high_gate")["t"]
    assert 20.0 < r.alarms[0]["t"] - hg < 25.0  # about 22 s after high gate
    assert "antenna_position_2" not in [e["name"] for e in r.events]
    assert r.outcome == "landed"


def test_terrain_model_removes_the_terrain_bias():
    terrain = "site.terrain=[['-12 km', '-156 m'], ['-8 km', '-120 m'], ['-4 km', '-60 m'], ['-1 km', '-20 m'], [0, 0]]"
    without = api.fly("r695", [terrain])
    withm = api.fly("r695", [terrain, "navigation.terrain_model=true"])
    # docs/equations.md#terrain: +75 m at P64 start without the model, +2 m with it (their profile)
    assert without.info["nav_alt_err_at_p64_m"] > 50.0
    assert abs(withm.info["nav_alt_err_at_p64_m"]) < 30.0
    assert withm.outcome == "landed" and without.outcome == "landed"


def test_radar_comparison_plot(tmp_path):
    from apollo_descent.report.plots import comparison_plot

    runs = [("radar (V57)", api.fly("r695", case_b(+1))),
            ("radar inhibited (V58)", api.fly("r695", case_b(+1) + ["navigation.lr_permitted=false"]))]
    path = comparison_plot(runs, tmp_path / "v57_v58.png")
    assert path.exists() and path.stat().st_size > 20_000


def test_platform_misalignment_is_corrected_by_the_radar():
    """A 0.05 deg platform misalignment on each axis tilts every measured velocity change: 1.4 m/s of
    velocity error after the braking burn. With the radar the LM still lands; without it, it does not."""
    mis = ["navigation.platform_misalignment=['0.05 deg', '0.05 deg', '0.05 deg']",
           "navigation.platform_drift=['0.1 deg/h', '-0.1 deg/h', '0.1 deg/h']"]
    r = api.fly("r695", mis)
    assert r.outcome == "landed" and abs(r.info["nav_alt_err_at_100m_m"]) < 3.0
    bad = api.fly("r695", mis + ["navigation.lr_permitted=false"])
    assert bad.outcome != "landed"


def test_high_gate_in_p64_when_rpcrtime_is_shorter_than_the_braking_phase():
    """HIGATCHK (L099 SERVICER) is not tied to P63: with RPCRTIME = 60 s < TENDBRAK = 62 s the braking
    phase ends first and the antenna still goes to position 2, early in P64, when the approach
    phase's T passes -60 s."""
    r = api.fly("apollo11", ["constants_override.RPCRTIME=60"])
    names = [e["name"] for e in r.events]
    assert "high_gate" in names and "antenna_position_2" in names
    p64, hg = r.event("p64")["t"], r.event("high_gate")["t"]
    assert hg > p64
    assert r.outcome == "landed" and not r.alarms
