"""Closed-loop flights of the built-in scenarios against R-695's typical values.

Tolerances are stated in physical units with their reasons. `apollo11` flies the flown Apollo 11
targets; the independent check model (docs/equations.md#check-apollo11) reached 2.27-2.33 km, 7.8-8.0 km, -43 m/s,
153-157 m/s at P64 start with them, against R-695's typical 2.2 km, 7.5 km, -44 m/s, 129 m/s.
`r695` flies the targets the ground targeting program computes from the report's typical
constraint set; their designed P64 initial state is RAPIG = (2150.6, 0, -7500) m, VAPIG =
(-36.7, 0, 145.6) m/s (docs/equations.md#fig-21: the report's -44/129 m/s do not follow from this constraint set),
and that is what its P64 start is checked against.

The reference values are the independent model's closed-loop flights (docs/equations.md#check-targeting for
the r695 targets, #check-apollo11 Luminary 099 column for the Apollo 11 targets), never the code's own
numbers; R-695's typical values (514 s of P63, 129 m/s) belong to another trajectory and stay as
comments. Event times are compared within one or two guidance passes (2 s each).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from apollo_descent import api

pytestmark = pytest.mark.slow

F_RATED = 46706.0
#: P64 initial altitude, ground range, altitude rate, forward speed at the first P64 pass: the
#: independent model (apollo11: equations.md#check-apollo11 L099 column, RG = (2333, 0, -8008) m, VG = (-43.4, 0, 156.8)
#: m/s at T = -171.6 s; r695: #check-targeting, RG = (2133, 0, -7410) m, VG = (-36.98, 0, 143.90) m/s at
#: T = -179.7 s, 0.6 % from the design RAPIG = (2150.6, 0, -7500) m)
P64_START = {"apollo11": (2333.0, 8008.0, -43.4, 156.8), "r695": (2133.0, 7410.0, -36.98, 143.90)}
#: time after ignition of throttle recovery and of P64 start (#check-apollo11 L099 column: TIG + 398 s,
#: TIG + 498 s; #check-targeting: TIG + 390 s, then 120 s of throttling)
TIMES = {"apollo11": (398.0, 498.0), "r695": (390.0, 510.0)}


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
    tig = ev(r, "ignition")["t"]
    t_rec, t_p64 = TIMES[name]
    # P63 typically 514 s; these targets: within 2 passes of the independent model
    assert abs(rec["t"] - tig - t_rec) <= 4.0
    assert abs(p64["t"] - tig - t_p64) <= 2.5
    # the r695 targets are designed for the 57 % crossing at T = -180 s (TTHROT, equations.md#check-targeting: the
    # recovery pass at T = -179.1 s); within one pass
    if name == "r695":
        T_rec = h.T_s.values[np.argmin(np.abs(h.t.values - rec["t"]))]
        assert abs(T_rec - -180.0) < 2.0
    # maximum thrust (93 % of rated: the mechanical stop, 43 437 N) from 2 s after throttle-up to
    # recovery; the DECA is driven into saturation, the engine sits on its stop within 0.1 %
    up = ev(r, "throttle_up")["t"]
    at_max = h[(h.t > up + 2.0) & (h.t < rec["t"] - 0.1)]
    assert abs(at_max.thrust_pct - 100.0 * 43437.0 / F_RATED).max() < 0.1
    # "then about two minutes of throttling": r695 120 s by design; apollo11 equations.md#check-apollo11: 100 s
    assert abs(p64["t"] - rec["t"] - (120.0 if name == "r695" else 100.0)) < 4.5  # 2 passes
    # thrust at P63 terminus: equations.md#check-targeting 57.4 % on the last pass (terminal thrust 57 %), within 1 %
    p63 = h[h.phase == 63]
    assert abs(p63.thrust_pct.iloc[-1] - 57.4) < 1.0
    # the forbidden band 65-93 % is crossed only in transit (equations.md#check-apollo11: 0.96 s / 1.63 s, one DAP
    # step either way per transit)
    assert r.info["time_in_forbidden_band_s"] < 2.5


@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_approach_phase_typical_values(flights, name):
    r = flights[name]
    h = r.history()
    p64 = ev(r, "p64")
    alt0, rng0, vx0, vz0 = P64_START[name]
    # altitude 30 m (the radar's 3-sigma altitude knowledge at 2.2 km, test_checklist), ground range
    # 150 m (1 s of flight: the models' computation delays and throttle-up ramps differ), altitude
    # rate 1.5 m/s, forward speed 2 m/s (the apollo11 speed is 155 m/s, not R-695's typical 129)
    assert abs(p64["altitude_m"] - alt0) < 30.0
    assert abs(p64["range_to_site_m"] - rng0) < 150.0
    assert abs(p64["altitude_rate_mps"] - vx0) < 1.5
    assert abs(p64["horizontal_velocity_mps"] - vz0) < 2.0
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
    # P66 at ~30 m and ~11 m range; the independent model: r695 31.0 m, 12.9 m (#check-targeting),
    # apollo11 45.0 m, 15.2 m (#check-apollo11). Within 4 m of altitude (the radar's 3-sigma knowledge at
    # 30-50 m is 1 m, plus the pass phase at -1 m/s) and 8 m of range (radar horizontal-velocity
    # noise carried through P64)
    alt, rng = {"r695": (31.0, 12.9), "apollo11": (45.0, 15.2)}[name]
    assert abs(term["altitude_m"] - alt) < 4.0
    assert abs(term["range_to_site_m"] - rng) < 8.0
    assert abs(term["altitude_rate_mps"] - -1.0) < 0.2  # the P64 target VAPFG_X = -1 m/s


@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_mass_bookkeeping_closes(flights, name):
    r = flights[name]
    h = r.history()
    m0 = h.mass_kg.iloc[0]
    # truth: mass lost = DPS propellant used + RCS ullage (2 jets, 7.5 s, about 2.3 kg)
    rcs = m0 - ev(r, "ignition")["mass_kg"]
    # 2 RCS jets of 444.8 N at Isp ~290 s for 7.5 s of ullage: 2 x 444.8 x 7.5 / (290 x 9.80665) = 2.3 kg
    assert abs(rcs - 2.0 * 444.8 * 7.5 / (290.0 * 9.80665)) < 0.3
    # the propellant used is the integral of the thrust history over the exhaust velocity (mass
    # flow F/VEX), independently of the plant's bookkeeping: within 2 kg (0.2 s sampling)
    vex = api.load_scenario(name).values["vehicle"]["exhaust_velocity"]
    ok = h.thrust_pct.notna()
    burned = np.trapezoid(h.thrust_pct[ok] * F_RATED / 100.0, h.t[ok]) / vex
    assert abs(burned - r.propellant_used_kg) < 2.0
    # more than 6600 kg consumed; the independent model 7520-7537 kg (equations.md#check-apollo11, #check-radar)
    assert r.propellant_used_kg > 6600.0
    assert abs(r.propellant_used_kg - 7530.0) < 50.0
    assert r.touchdown["propellant_remaining_kg"] > 0.0
    # the LGC's mass estimate from measured velocity changes: check model +2 / -5 kg, within 8 kg
    assert abs(r.info["mass_estimate_final_kg"] - r.info["mass_final_kg"]) < 8.0


@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_ignition_algorithm(flights, name):
    r = flights[name]
    # converges in 3 outer iterations (equations.md#check-apollo11); the first P63 pass commands only a small
    # attitude change (R-695: typically 2 mrad; equations.md#check-apollo11 0.8 mrad), below 3 mrad
    assert r.info["ignition_iterations"] == 3
    assert r.info["first_pass_attitude_change_rad"] < 3e-3
    # ignition slant range: equations.md#check-apollo11 479 km (R-695 typical 492 km), within 10 km (= 6 s of orbit)
    assert abs(r.info["slant_range_at_ignition_m"] - 479e3) < 10e3


def test_events_in_order(flights):
    for r in flights.values():
        names = [e["name"] for e in r.events]
        order = ["ignition", "throttle_up", "throttle_recovery", "p64", "contact_light", "touchdown"]
        idx = [names.index(n) for n in order]
        assert idx == sorted(idx)
        ts = [ev(r, n)["t"] for n in order]
        assert ts == sorted(ts)
        # 26 s at minimum thrust after ignition (the manual-throttle floor, ~11 %), then
        # maximum thrust within 2 s (DECA at 3200 pulses/s: 93 % - 11 % takes 1 s)
        h = r.history()
        tig = ev(r, "ignition")["t"]
        low = h[(h.t > tig + 1.0) & (h.t < tig + 25.8)].thrust_pct
        assert abs(low - 11.0).max() < 0.5
        assert h[(h.t > tig + 28.0) & (h.t < tig + 30.0)].thrust_pct.min() > 92.9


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
    """docs/equations.md#check-apollo11: the same landing (within 0.1 m/s and ~1 m) with the site 5 km right or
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
    """docs/equations.md#check-apollo11: +300 kg initial mass-estimate error with a 2 % low true exhaust velocity costs
    113 kg more propellant and moves throttle recovery 4 s earlier (independent model)."""
    base = api.fly("r695", ["radar.enabled=false"])
    r = api.fly("r695", ["radar.enabled=false", "vehicle.mass_estimate_error=300",
                         f"vehicle.exhaust_velocity={2955.9 * 0.98}"])
    assert r.outcome == "landed"
    assert r.propellant_used_kg - base.propellant_used_kg == pytest.approx(113.0, abs=25.0)
    early = base.event("throttle_recovery")["t"] - r.event("throttle_recovery")["t"]
    assert 2.0 <= early <= 6.0
