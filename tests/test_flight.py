"""Closed-loop flights of the built-in scenarios against R-695's typical values.

Tolerances are stated in physical units with their reasons. `apollo11` flies the flown Apollo 11
targets; the independent model of spec guidance.md §9.4 reached 2.27-2.33 km, 7.8-8.0 km, -43 m/s,
153-157 m/s at P64 start with them, against R-695's typical 2.2 km, 7.5 km, -44 m/s, 129 m/s.
`r695` flies the targets the ground targeting program computes from the report's typical
constraint set; their designed P64 initial state is RAPIG = (2150.6, 0, -7500) m, VAPIG =
(-36.7, 0, 145.6) m/s (spec §6: the report's -44/129 m/s "does not come from this constraint set"),
and that is what its P64 start is checked against.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from apollo_descent import api

pytestmark = pytest.mark.slow

F_RATED = 46706.0
#: P64 initial altitude, ground range, altitude rate, forward speed: R-695 typical (apollo11);
#: the design state of the computed targets (r695, spec guidance.md §6)
P64_START = {"apollo11": (2200.0, 7500.0, -44.0, 129.0), "r695": (2150.6, 7500.0, -36.7, 145.6)}


@pytest.fixture(scope="module")
def flights():
    return {name: api.fly(name) for name in ("apollo11", "r695")}


def ev(r, name):
    e = r.event(name)
    assert e is not None, f"no {name} event in {[x['name'] for x in r.events]}"
    return e


@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_lands_gently(flights, name):
    r = flights[name]
    assert r.outcome == "landed"
    td = r.touchdown
    # P66/P65 hold about -1 m/s; the engine is still on when the footpads touch (shutdown ~3 s
    # after contact light, as on Apollo 11)
    assert -1.5 < td["vertical_velocity_mps"] < -0.5
    assert td["horizontal_velocity_mps"] < 0.5
    assert td["tilt_deg"] < 3.0
    # r695 nulls position in P64 and velocity in P66: 30 m; apollo11's P65 nulls velocity only: 60 m
    assert td["miss_distance_m"] < (30.0 if name == "r695" else 60.0)
    assert r.alarms == []


@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_braking_phase_typical_values(flights, name):
    r = flights[name]
    h = r.history()
    rec, p64 = ev(r, "throttle_recovery"), ev(r, "p64")
    # P63 typically 514 s
    assert abs(p64["t"] - 514.0) < 25.0
    # maximum thrust (93 %) from throttle-up until the guidance thrust command falls below 57 %
    up = ev(r, "throttle_up")["t"]
    at_max = h[(h.t > up + 4.0) & (h.t < rec["t"] - 1.0)]
    assert at_max.thrust_pct.min() > 92.5 and at_max.thrust_pct.max() < 93.6
    assert (at_max.thrust_cmd_pct.dropna() > 57.0).all()
    assert rec["detail"] <= 57.0  # the GTC on the recovery pass
    # "then about two minutes of throttling": the r695 targets are designed for 120 s; with the
    # Apollo 11 targets 100-104 s (spec §9.4: 100 s)
    assert 95.0 < p64["t"] - rec["t"] < 140.0
    if name == "r695":
        assert abs(p64["t"] - rec["t"] - 120.0) < 5.0
    # thrust near 57 % at P63 terminus
    p63 = h[h.phase == 63]
    assert abs(p63.thrust_pct.iloc[-1] - 57.0) < 3.0
    # the forbidden band 65-93 % is crossed only in transit (spec §9.4: 0.96 s / 1.63 s)
    assert r.info["time_in_forbidden_band_s"] < 3.0


@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_approach_phase_typical_values(flights, name):
    r = flights[name]
    h = r.history()
    p64 = ev(r, "p64")
    alt0, rng0, vx0, vz0 = P64_START[name]
    assert abs(p64["altitude_m"] - alt0) < 0.15 * alt0
    assert abs(p64["range_to_site_m"] - rng0) < 0.15 * rng0
    assert abs(p64["altitude_rate_mps"] - vx0) < 0.15 * abs(vx0)
    assert abs(p64["horizontal_velocity_mps"] - vz0) < 0.25 * vz0
    m = h.phase == 64
    # within the permitted region 11-65 % throughout P64
    assert h.thrust_pct[m].min() > 11.0 and h.thrust_pct[m].max() < 65.0
    # site visible (LPD < 65 deg) until a few seconds before P64 ends (R-695: ~5 s)
    lpd = h[m & h.lpd_deg.notna()]
    visible = lpd[lpd.lpd_deg < 65.0]
    t_end = h.t[m].iloc[-1]
    assert 2.0 < t_end - visible.t.iloc[-1] < 12.0
    # visible for practically all of P64 once ATT has pitched up from the P63 attitude
    assert visible.t.iloc[0] - p64["t"] < 6.0
    assert (visible.t.diff().dropna() < 0.5).all()  # no gap in visibility


@pytest.mark.parametrize("name,program", [("apollo11", "p65"), ("r695", "p66")])
def test_terminal_phase_entry(flights, name, program):
    r = flights[name]
    term = ev(r, program)
    # P66 at ~30 m and ~11 m range; the Apollo 11 targets end P64 higher (spec: 45 m, 16 m)
    assert 20.0 < term["altitude_m"] < 70.0
    assert term["range_to_site_m"] < 30.0
    assert abs(term["altitude_rate_mps"] - -1.0) < 0.5


@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_mass_bookkeeping_closes(flights, name):
    r = flights[name]
    h = r.history()
    m0 = h.mass_kg.iloc[0]
    # truth: mass lost = DPS propellant used + RCS ullage (2 jets, 7.5 s, about 2.3 kg)
    rcs = m0 - ev(r, "ignition")["mass_kg"]
    assert 1.5 < rcs < 3.5
    assert abs((m0 - r.info["mass_final_kg"]) - (r.propellant_used_kg + rcs)) < 1e-6
    assert abs(h.propellant_kg.iloc[0] - h.propellant_kg.iloc[-1] - r.propellant_used_kg) < 1e-6
    # more than 6600 kg consumed; propellant remaining positive
    assert r.propellant_used_kg > 6600.0
    assert r.touchdown["propellant_remaining_kg"] > 0.0
    # the LGC's mass estimate from measured velocity changes stays within 20 kg (spec: +2/-5 kg)
    assert abs(r.info["mass_estimate_final_kg"] - r.info["mass_final_kg"]) < 20.0


@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_ignition_algorithm(flights, name):
    r = flights[name]
    # converges in a few passes (spec: 3); first P63 pass commands only a small attitude change
    # typically 2 mrad)
    assert 2 <= r.info["ignition_iterations"] <= 5
    assert r.info["first_pass_attitude_change_rad"] < 5e-3
    # ignition about 480-492 km slant range from the site (R-695: 492 km typical; spec: 479 km)
    assert 460e3 < r.info["slant_range_at_ignition_m"] < 500e3


def test_events_in_order(flights):
    for r in flights.values():
        names = [e["name"] for e in r.events]
        order = ["ignition", "throttle_up", "throttle_recovery", "p64", "contact_light", "touchdown"]
        idx = [names.index(n) for n in order]
        assert idx == sorted(idx)
        ts = [ev(r, n)["t"] for n in order]
        assert ts == sorted(ts)
        assert ev(r, "throttle_up")["t"] == pytest.approx(26.0, abs=1e-6)  # ZOOMTIME


def test_summary_has_no_nan(flights):
    import json

    for r in flights.values():
        s = r.summary
        text = json.dumps(s, allow_nan=False)  # raises on NaN
        assert '"outcome"' in text
        assert set(s) == {"scenario", "outcome", "events", "touchdown", "propellant_used_kg", "alarms"}


def test_redesignation_moves_touchdown():
    """+1 EL and +2 AZ clicks (1 deg each, R-695) 60 s into P64 move the site downrange and to the
    right by the amounts the geometry of Eqs 6.3-6.7 gives, and the LM lands at the new site."""
    base = api.fly("r695")
    r = api.fly("r695", ["crew.redesignations=[{after_p64 = 60, az = 2, el = 1}]"])
    red = r.event("redesignation")
    assert red is not None and red["detail"] == 2 and red["detail2"] == 1
    # independent flat-Moon estimate from the LM state at the click: elevation: the LOS depression
    # changes by 1 deg; azimuth: the site moves sideways by slant range x angle
    h = base.history()
    row = h.iloc[(h.t - red["t"]).abs().argmin()]
    alt, d = row.altitude_m, row.range_to_site_m
    dep = math.atan2(alt, d)
    expect_down = alt / math.tan(dep - math.radians(1.0)) - d
    expect_right = 2 * math.radians(1.0) * math.hypot(alt, d)
    down, right = r.info["site_shift_downrange_m"], r.info["site_shift_crossrange_m"]
    assert down == pytest.approx(expect_down, rel=0.10)
    assert right == pytest.approx(expect_right, rel=0.10)
    assert r.outcome == "landed"
    assert r.touchdown["miss_distance_m"] < 30.0
    # the touchdown point moved with the site
    assert math.hypot(down, right) > 100.0 > 3 * r.touchdown["miss_distance_m"]
    assert r.touchdown["horizontal_velocity_mps"] < 0.5


def test_crew_takeover_and_rod_clicks_luminary099():
    """Apollo 11 as flown: the commander takes over in P66 at about 150 m (entering at the P64 sink
    rate, about -5 m/s) and steps the rate of descent back to about -1 m/s with the ROD switch."""
    r = api.fly("apollo11", ["crew.p66_takeover={altitude = 150}",
                             "crew.rod_clicks=[{after_p66 = 2, clicks = 12}, {after_p66 = 30, clicks = -1},"
                             " {after_p66 = 40, clicks = 1}]"])
    names = [e["name"] for e in r.events]
    assert "p66" in names and "p65" not in names
    p66 = r.event("p66")
    assert 100.0 < p66["altitude_m"] < 160.0
    clicks = [e for e in r.events if e["name"] == "rod_click"]
    assert [c["detail"] for c in clicks] == [12, -1, 1]
    assert r.outcome == "landed"
    assert abs(r.touchdown["vertical_velocity_mps"]) < 1.5
    assert r.touchdown["horizontal_velocity_mps"] < 0.6


def test_rod_click_changes_rate():
    r = api.fly("r695", ["crew.rod_clicks=[{after_p66 = 2, clicks = -3}]"])
    h = r.history()
    t66 = r.event("p66")["t"]
    before = h[(h.t > t66 - 1.0) & (h.t < t66 + 1.5)].altitude_rate_mps.mean()
    after = h[(h.t > t66 + 12.0) & (h.t < t66 + 15.0)].altitude_rate_mps.mean()
    # 3 clicks down = -0.914 m/s on the reference (0.3048 m/s per click)
    assert after - before == pytest.approx(-3 * 0.3048, abs=0.1)
    assert not np.isnan(after)


@pytest.mark.parametrize(
    "overrides",
    [
        ["site.crossrange=5 km"],
        ["site.crossrange='-10 km'"],
        ["vehicle.windows_up=false"],
        ["vehicle.trim_offset=['1 deg', '1 deg']"],
        ["vehicle.deca_scale_error=0.08"],
        ["vehicle.deca_scale_error=-0.08"],
        ["sim.computation_delay=0.6"],
        ["constants_override.HORIZ_LIMIT=0"],
    ],
)
def test_robust_landing_variants(overrides):
    """spec guidance.md §9.4: the same landing (within 0.1 m/s and ~1 m) with the site 5 km right or
    10 km left of the orbit plane, a windows-down ignition attitude, a 1 deg trim offset, +/-8 %
    DECA scale error, 0.6 s computation delay, or no horizontal limiting. Perfect navigation, as
    there (the radar off: its noise alone moves the touchdown point by metres)."""
    base = api.fly("r695", ["radar.enabled=false"])
    r = api.fly("r695", ["radar.enabled=false", *overrides])
    assert r.outcome == "landed"
    assert r.alarms == []
    assert abs(r.touchdown["vertical_velocity_mps"] - base.touchdown["vertical_velocity_mps"]) < 0.1
    assert r.touchdown["horizontal_velocity_mps"] < 0.1
    assert abs(r.touchdown["miss_distance_m"] - base.touchdown["miss_distance_m"]) < 2.0


def test_mass_estimate_and_exhaust_velocity_error_cost():
    """spec §9.4: +300 kg initial mass-estimate error with a 2 % low true exhaust velocity costs
    113 kg more propellant and moves throttle recovery 4 s earlier (independent model)."""
    base = api.fly("r695", ["radar.enabled=false"])
    r = api.fly("r695", ["radar.enabled=false", "vehicle.mass_estimate_error=300",
                         f"vehicle.exhaust_velocity={2955.9 * 0.98}"])
    assert r.outcome == "landed"
    assert r.propellant_used_kg - base.propellant_used_kg == pytest.approx(113.0, abs=25.0)
    early = base.event("throttle_recovery")["t"] - r.event("throttle_recovery")["t"]
    assert 2.0 <= early <= 6.0
