"""The closed-loop checklist (docs/equations.md#check-model) as tests.

The reference numbers are what an independent model reached in closed loop (the equations page's "checked in closed
loop" tables), or the report's own statements; none is read from the code. Tolerances are in
physical units, each with its reason: one guidance pass is 2 s (event times), one ROD pass 1 s.
Where our flights and the independent model disagree by more than that, the test states the
disagreement and pins our value's side of it (see the report of issue 19).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from apollo_descent import api

CLICKS_94 = ("crew.rod_clicks=[{after_p66 = 4, clicks = -1}, {after_p66 = 12, clicks = 1},"
             " {after_p66 = 20, clicks = -1}]")


def ev(r, name):
    e = r.event(name)
    assert e is not None, f"no {name} event in {[x['name'] for x in r.events]}"
    return e


def policy_sequence(r):
    pol = np.asarray(r.history_arrays["throttle_policy"])
    return [int(k) for k, _ in itertools.groupby(pol[pol > 0])]


@pytest.fixture(scope="module")
def a11_auto():
    """docs/equations.md#check-apollo11: the Apollo 11 targets, perfect navigation, P66 (R-695 horizontal
    + ROD) from the end of P64, ROD clicks -1, +1, -1 at 4, 12, 20 s; the R-695 set, and the Luminary 099 set with
    its P65 replaced by the automatic P66."""
    base = ["radar.enabled=false", CLICKS_94]
    return {
        "r695": api.fly("apollo11", [*base, "constants='r695'"]),
        "luminary099": api.fly("apollo11", [*base, "constants_override.P65_AUTO=0",
                                            "constants_override.P66_AUTO_HORIZONTAL=1"]),
    }


#: docs/equations.md#check-apollo11, R-695 set / L099 set: times after TIG (s), P66 start altitude and uprange
#: distance (m), touchdown vertical velocity (m/s), miss (m), propellant (kg), mass-estimate error (kg)
SPEC_94 = {
    "r695": dict(recovery=398.0, p64=500.0, p66=658.0, p66_alt=45.5, p66_up=16.3, td=695.9, vv=-1.27,
                 miss=5.6, prop=7527.0, mest=2.0, p64_thrust=58.9, p64_end_thrust=26.4, forbidden=0.96),
    "luminary099": dict(recovery=398.0, p64=498.0, p66=658.0, p66_alt=45.0, p66_up=15.2, td=694.2, vv=-1.31,
                        miss=5.2, prop=7520.0, mest=-5.0, p64_thrust=59.4, p64_end_thrust=26.6, forbidden=1.63),
}


@pytest.mark.slow
@pytest.mark.parametrize("cset", ["r695", "luminary099"])
def test_apollo11_targets_automatic_p66_with_rod_clicks(a11_auto, cset):
    r, s = a11_auto[cset], SPEC_94[cset]
    tig = ev(r, "ignition")["t"]
    assert r.outcome == "landed" and r.alarms == []
    names = [e["name"] for e in r.events]
    assert "p65" not in names and "p66" in names
    assert [e["detail"] for e in r.events if e["name"] == "rod_click"] == [-1, 1, -1]
    # event times: within 2 passes (4 s) of the independent model (its 0.3 s computation delay and
    # throttle-up ramp differ from ours); LEADTIME = 0 moves P66 6 s later (equations.md#check-apollo11), so 3 s
    # catches it
    assert abs(ev(r, "throttle_recovery")["t"] - tig - s["recovery"]) <= 4.0
    assert abs(ev(r, "p64")["t"] - tig - s["p64"]) <= 2.5
    assert abs(ev(r, "p66")["t"] - tig - s["p66"]) <= 3.0
    assert abs(ev(r, "touchdown")["t"] - tig - s["td"]) <= 3.0
    # P64 thrust: starts near 57-59 %, ends near 26 % (within 1 % of rated)
    h = r.history()
    m64 = h.phase == 64
    th = h.thrust_pct[m64]
    assert abs(th.iloc[len(th) // 40] - s["p64_thrust"]) < 1.5
    assert abs(th.iloc[-1] - s["p64_end_thrust"]) < 1.0
    # the forbidden band crossed only in the two transits: < 1 s more than the model's
    assert r.info["time_in_forbidden_band_s"] < s["forbidden"] + 1.0
    # P66 entry: altitude within 3 m (1.5 s of the -1 m/s sink plus the pass phase), uprange 2 m
    p66 = ev(r, "p66")
    assert abs(p66["altitude_m"] - s["p66_alt"]) < 3.0
    assert abs(p66["range_to_site_m"] - s["p66_up"]) < 2.0
    # touchdown: vertical velocity within 0.1 m/s, horizontal nulled (< 0.05 m/s: P66 tau 5 s), miss
    # within 1.5 m, propellant within 10 kg (LEADTIME = 0 costs 25 kg), mass estimate within 5 kg
    td = r.touchdown
    assert abs(td["vertical_velocity_mps"] - s["vv"]) < 0.1
    assert td["horizontal_velocity_mps"] < 0.05
    assert abs(td["miss_distance_m"] - s["miss"]) < 1.5
    assert abs(r.propellant_used_kg - s["prop"]) < 10.0
    assert abs(r.info["mass_estimate_final_kg"] - r.info["mass_final_kg"] - s["mest"]) < 5.0


@pytest.mark.slow
@pytest.mark.parametrize("cset", ["r695", "luminary099"])
def test_throttle_policy_sequence(a11_auto, cset):
    """docs/equations.md#check-apollo11: policy 1 at throttle-up, 4 at maximum thrust, one policy-3 pass
    at recovery, then 2."""
    r = a11_auto[cset]
    assert policy_sequence(r) == [1, 4, 3, 2]
    h = r.history()
    t3 = h.t[h.throttle_policy == 3]
    assert t3.max() - t3.min() < 2.0  # a single pass
    assert abs(t3.min() - ev(r, "throttle_recovery")["t"]) < 1e-6
    # policy 1 on the first guided pass after throttle-up (TIG + 26 s, ZOOMTIME of R-695)
    t1 = h.t[h.throttle_policy == 1]
    assert 26.0 <= t1.min() - ev(r, "ignition")["t"] <= 28.0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_throttle_policy_sequence_builtin(name):
    assert policy_sequence(api.fly(name)) == [1, 4, 3, 2]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_phase_ends_at_the_pinned_T(name):
    """P63 ends on the pass after the one that finds T > -TENDBRAK (62 s, PAD11 3423), P64 likewise
    with TENDAPPR (12 s, PAD11 3424; docs/equations.md#sequencing): the last pass of a phase has
    -62 < T <= -60 s (P63) and -12 < T <= -10 s (P64)."""
    r = api.fly(name, ["radar.enabled=false"])
    h = r.history()
    T63 = h.T_s[h.phase == 63].dropna().iloc[-1]
    T64 = h.T_s[h.phase == 64].dropna().iloc[-1]
    assert -62.0 < T63 <= -60.0
    assert -12.0 < T64 <= -10.0


def _rod_step(overrides=()):
    """r695, perfect navigation: -3 ROD clicks 3 s into P66. Normalised response of the altitude rate
    at 1-s samples from the click, and the error ratios of successive samples."""
    r = api.fly("r695", ["radar.enabled=false", "crew.rod_clicks=[{after_p66 = 3, clicks = -3}]", *overrides])
    h = r.history()
    tc = ev(r, "rod_click")["t"]
    t, v = h.t.values, h.altitude_rate_mps.values
    v0 = v[np.argmin(np.abs(t - tc))]
    resp = np.array([(v[np.argmin(np.abs(t - (tc + k)))] - v0) / (-3 * 0.3048) for k in range(1, 9)])
    err = 1.0 - resp
    return resp, err[1:5] / err[0:4]


@pytest.mark.slow
def test_rod_click_step_response_in_flight():
    """R-695 Fig 13: with the lag compensation the ROD loop has poles 0 and 1/3 and no overshoot
    (docs/equations.md#fig-13). In flight (DECA, engine lag, 0.2 s sampling) the error
    shrinks by about 1/3 per second: 0.25-0.45 (a doubled time constant gives 2/3), and the
    response never exceeds the step by more than 2 % (no lag compensation: 8 % overshoot)."""
    resp, ratios = _rod_step()
    assert resp.max() < 1.02
    assert 0.25 < ratios.mean() < 0.45, ratios
    assert abs(resp[-1] - 1.0) < 0.02  # settles on the new reference


@pytest.mark.slow
def test_throttle_recovery_lands_on_the_command():
    """THROT policy 3 unwinds the DECA count above the mechanical stop (FCAUG = FA - FSAT, Eq 18.7):
    one pass after recovery the thrust is the recovery command within 0.3 % of rated (a 6 % error of
    FSAT leaves it 6 % off)."""
    r = api.fly("r695", ["radar.enabled=false"])
    h = r.history()
    rec = ev(r, "throttle_recovery")
    t = h.t.values
    i0 = np.argmin(np.abs(t - rec["t"]))
    i1 = np.argmin(np.abs(t - (rec["t"] + 1.8)))
    assert h.thrust_cmd_pct.values[i0] <= 57.0 + 1e-9
    assert abs(h.thrust_pct.values[i1] - h.thrust_cmd_pct.values[i0]) < 0.3


@pytest.mark.slow
def test_throttle_slew_rate_is_the_deca_rate():
    """R-695 Throttle Routine: 3200 pulses/s of about 12.5 N, 40 000 N/s = 85 % of rated thrust per
    second. At throttle recovery (93 % -> 57 %) the thrust falls at that rate: the steepest 0.2 s
    step of the history is 77-95 %/s (the 0.08 s engine lag rounds the corners only)."""
    r = api.fly("r695", ["radar.enabled=false"])
    h = r.history()
    rec = ev(r, "throttle_recovery")["t"]
    w = h[(h.t >= rec) & (h.t <= rec + 3.0)]
    rate = -np.diff(w.thrust_pct.values) / np.diff(w.t.values)
    assert 77.0 < rate.max() < 95.0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_navigation_error_bounds(name):
    """The built-in flights (radar on, 1 % range noise): docs/equations.md#check-radar case a reaches
    -3 m at P64 start and 0 m at 100 m. Bounds are 3 sigma of the altitude update as a filter: the
    estimate of a constant altitude error from readings of noise sigma with weight W has
    sigma sqrt(W/(2 - W)); at 2.2 km (W = 0.30, sigma 22 m) 9.2 m, so 30 m at P64 start; at 100 m
    (W = 0.35, sigma 1 m) 0.46 m, so 1.5 m. The altitude rate is good to 0.3 m/s below 2 km
    (equations.md#check-radar: 0.02-0.25 m/s), and the touchdown miss stays below 25 m (12 flights of 6 seeds:
    4-16 m; the radar does not observe horizontal position)."""
    r = api.fly(name)
    assert abs(r.info["nav_alt_err_at_p64_m"]) < 30.0
    assert abs(r.info["nav_alt_err_at_100m_m"]) < 1.5
    assert r.touchdown["miss_distance_m"] < 25.0
    h = r.history()
    low = h[(h.altitude_m < 2000.0) & h.nav_alt_rate_err_mps.notna()]
    assert low.nav_alt_rate_err_mps.abs().max() < 0.3


@pytest.mark.slow
@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_inertial_navigation_alone_does_not_drift(name):
    """Radar off, perfect initial state: the average-G navigation from PIPA increments (1 cm/s pulses,
    the remainder carried) follows the truth over the whole 700 s descent: measured 0.9 m, 6 mm/s,
    7 mm/s. Bounds 3 m, 0.02 m/s, 0.02 m/s; a 0.1 % gravity mismatch alone would give 0.5 m/s and
    hundreds of metres."""
    h = api.fly(name, ["radar.enabled=false"]).history()
    assert np.nanmax(np.abs(h.nav_alt_err_m)) < 3.0
    assert np.nanmax(np.abs(h.nav_alt_rate_err_mps)) < 0.02
    assert np.nanmax(np.abs(h.nav_hvel_err_mps)) < 0.02


@pytest.mark.slow
@pytest.mark.parametrize("name", ["apollo11", "r695"])
def test_radar_altitude_is_unbiased(name):
    """Below 2 km the navigated altitude follows the radar: the mean relative altitude error over
    200-2000 m is the radar's range bias (noise averages out: 6 seeds gave -0.03 to +0.37 %). Bound
    0.8 %: a 1 % range scale error (Electronics 1967: 1 % slope error gives 2 % range error) gives
    1.2-1.6 %. Over 20-200 m (P66, the LM upright, the altimeter beam 20.38 deg off the vertical in
    antenna position 2) 6 seeds gave 0.01-0.47 %; bound 0.75 %: the beam 2 deg off its believed
    direction is cos 22.38 / cos 20.38 - 1 = 1.0 %."""
    h = api.fly(name).history()
    m = (h.altitude_m > 200.0) & (h.altitude_m < 2000.0) & h.nav_alt_err_m.notna()
    assert abs((h.nav_alt_err_m[m] / h.altitude_m[m]).mean()) < 0.008
    m = (h.altitude_m > 20.0) & (h.altitude_m < 200.0) & h.nav_alt_err_m.notna()
    assert abs((h.nav_alt_err_m[m] / h.altitude_m[m]).mean()) < 0.0075


@pytest.mark.slow
def test_antenna_beta_error_gives_the_spec_rate_bias():
    """docs/equations.md#check-radar, last variant: the antenna 0.5 deg off its pad value (beta)
    biases the measured velocity by |V_rel| x 0.5 deg; the independent model's navigated altitude
    rate is +1.85 m/s off at P64 start. Within 0.3 m/s (the nominal bound of test_navigation_error_bounds)."""
    r = api.fly("apollo11", ["radar.beta_error=0.5 deg", "constants='r695'"])
    h = r.history()
    i = int(np.argmin(np.abs(h.t.values - ev(r, "p64")["t"])))
    assert abs(abs(h.nav_alt_rate_err_mps.values[i]) - 1.85) < 0.3


# ---- ground and campaign pieces that the flights do not see ------------------------------------------


def test_braking_design_terminal_state():
    """Fig 22, Eqs 22.1-22.3: the terminal acceleration is thrust along the terminal pitch plus
    gravity: A_X = F/M cos(theta) - g, A_Z = -F/M sin(theta). R-695 typical set: 57 % of 46 706 N,
    60 deg, 8500 kg, lunar g 1.62 m/s^2."""
    from apollo_descent.ground.targeting import BrakingConstraints, braking_design

    b = BrakingConstraints()
    XAPIG = np.array([[2150.6, 0.0, -7500.0], [-36.7, 0.0, 145.6]])
    g = 1.6229
    XBRFG, XBRTG = braking_design(XAPIG, b, 8500.0, 0.0, np.zeros(3), g)
    F = 0.57 * 46706.0
    assert XBRFG[2, 0] == pytest.approx(F / 8500.0 * math.cos(math.radians(60.0)) - g, abs=1e-9)
    assert XBRFG[2, 2] == pytest.approx(-F / 8500.0 * math.sin(math.radians(60.0)), abs=1e-9)
    np.testing.assert_allclose(XBRFG[:2], XAPIG, atol=0.0)


def test_runs_draw_distinct_reproducible_inputs():
    """Per-run seeds (reproducible whatever the number of workers): two runs of one
    campaign draw different inputs, the same run draws the same, and a run's flight-noise seed is
    not the first word of its input-drawing stream (the two streams are independent)."""
    from apollo_descent.campaign.dispersions import load_spec
    from apollo_descent.campaign.runner import run_seeds, scenario_for_run
    from apollo_descent.sim.scenario import read_scenario_file

    raw, src = read_scenario_file("apollo11")
    spec = load_spec("apollo11").raw
    draws = [scenario_for_run(raw, src, spec, 7, k)[1] for k in range(4)]
    again = scenario_for_run(raw, src, spec, 7, 2)[1]
    assert again == draws[2]
    for a, b in itertools.combinations(draws, 2):
        assert a != b
        assert sum(a[k] != b[k] for k in a) >= len(a) - 1  # practically every input differs
    noises = set()
    for k in range(4):
        draw_ss, noise = run_seeds(7, k)
        assert noise != int(draw_ss.generate_state(1, np.uint32)[0])
        noises.add(noise)
    assert len(noises) == 4
    assert run_seeds(8, 0)[1] != run_seeds(7, 0)[1]


def test_dispersion_draws_have_the_stated_statistics():
    """4000 draws: a normal(mean 3, sigma 2) has mean 3 +/- 0.13 (4 standard errors) and sigma 2 +/- 5 %;
    a uniform(-1, 5) has mean 2 +/- 0.11 and standard deviation 6/sqrt(12) +/- 5 %, within bounds."""
    from apollo_descent.campaign.dispersions import load_spec

    spec = load_spec({"disperse": [
        {"key": "vehicle.mass", "dist": "normal", "mean": 3.0, "sigma": 2.0},
        {"key": "vehicle.mass_estimate_error", "dist": "uniform", "low": -1.0, "high": 5.0},
    ]})
    rng = np.random.default_rng(12345)
    n = 4000
    x = np.array([spec.items[0].draw(rng, 0.0) for _ in range(n)])
    u = np.array([spec.items[1].draw(rng, 0.0) for _ in range(n)])
    assert abs(x.mean() - 3.0) < 4 * 2.0 / math.sqrt(n)
    assert abs(x.std() / 2.0 - 1.0) < 0.05
    assert abs(u.mean() - 2.0) < 4 * 6.0 / math.sqrt(12 * n)
    assert abs(u.std() / (6.0 / math.sqrt(12.0)) - 1.0) < 0.05
    assert u.min() >= -1.0 and u.max() <= 5.0
