"""Closed-loop flights with the never-flown guidance options (implicit Eq 3, alternate T criterion).

The descent is r695 with the full target quartics of the ground targeting program and perfect
navigation (apollo_descent.study.common), plus Apollo 11's flown load where the options reduce to
the flown guidance. Tolerances in physical units with their reasons.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from apollo_descent import api
from apollo_descent.lgc.guidance import gains_from_period_damping
from apollo_descent.study.common import deviation_series, fly_case, study_raw, study_targets

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def raw():
    return study_raw()


@pytest.fixture(scope="module")
def explicit(raw):
    return fly_case(raw, {})


def _same_flight(a, b, prop_kg=0.01, miss_m=0.01):
    assert a.outcome == b.outcome == "landed"
    assert a.propellant_used_kg == pytest.approx(b.propellant_used_kg, abs=prop_kg)
    assert a.touchdown["miss_distance_m"] == pytest.approx(b.touchdown["miss_distance_m"], abs=miss_m)
    assert a.event("touchdown")["t"] == pytest.approx(b.event("touchdown")["t"], abs=0.05)


def test_study_targets_are_the_scenarios_with_jerk_and_snap():
    t = study_targets()
    sc = api.load_scenario("r695")
    np.testing.assert_allclose(t.approach[0], sc["targets.approach_RTG"], rtol=1e-9, atol=1e-9)
    assert t.approach[3, 2] == pytest.approx(sc["targets.approach_JTG_Z"], rel=1e-9)
    assert t.braking[3, 2] == pytest.approx(sc["targets.braking_JTG_Z"], rel=1e-9)
    assert np.all(np.isfinite(t.braking)) and np.all(np.isfinite(t.approach))
    assert abs(t.approach[4, 2]) > 0.0 and abs(t.braking[4, 0]) > 0.0  # a real snap


def test_implicit_12_minus_6_flies_the_explicit_descent(raw, explicit):
    """K_R = 12, K_V = -6 with the flown LEADTIME (2.2 s): the implicit command is Eq 11 to round-off,
    so the flight is the same to round-off growth (0.01 kg, 0.01 m)."""
    both = fly_case(raw, {"GUIDMODE_BRAK": 1.0, "GUIDMODE_APPR": 1.0})
    _same_flight(both, explicit)
    # and without lead time, implicit vs explicit again
    e0 = fly_case(raw, {"LEADTIME": 0.0})
    i0 = fly_case(raw, {"LEADTIME": 0.0, "GUIDMODE_BRAK": 1.0, "GUIDMODE_APPR": 1.0})
    _same_flight(i0, e0)


def test_implicit_12_minus_6_on_apollo11_flown_targets():
    """Apollo 11's load has JTG_Z only (JTG = (0, 0, JTG_Z), STG = 0): with the explicit gains the
    reference's jerk and snap drop out of Eq 3, and the flight is the flown one."""
    a = api.fly("apollo11")
    b = api.fly("apollo11", ["constants_override.GUIDMODE_BRAK=1.0", "constants_override.GUIDMODE_APPR=1.0"])
    _same_flight(a, b)


def test_defaults_do_not_log_guidance_passes():
    r = api.fly("apollo11")
    assert "guidance_passes" not in r.info


def test_guidance_log_deviation_is_measured_against_the_reference(raw, explicit):
    g = explicit.info["guidance_passes"]
    ph = np.array(g["phase"])
    assert set(np.unique(ph)) == {63.0, 64.0}
    ser = deviation_series(explicit, study_targets().approach)
    # perfect navigation, targeted descent: P64 stays within 200 m of its reference and ends on it
    assert np.all(np.linalg.norm(ser["eR"], axis=1) < 200.0)
    assert np.linalg.norm(ser["dR"][-1]) < 5.0
    assert np.all(ser["T"] < 0.0) and np.all(np.diff(ser["T"]) > 0.0)


@pytest.mark.parametrize("zeta, pt, crit", [(1.0, -0.8, 1.0), (1.0, -1.0, 0.0), (1.0, -1.0, 1.0), (0.7, -2.5, 0.0)])
def test_implicit_with_other_gains_lands(raw, zeta, pt, crit):
    """Other points of the (zeta, P/T) plane land near the site with a propellant use within 60 kg of
    the explicit flight. (zeta 1, P/T -0.8 lands with the alternate T criterion; with Eq 12 it does
    not: see the gains study.)"""
    KR, KV = gains_from_period_damping(pt, zeta)
    r = fly_case(raw, {"GUIDMODE_APPR": 1.0, "KR_APPR": KR, "KV_APPR": KV, "TCRIT_APPR": crit})
    assert r.outcome == "landed"
    assert r.touchdown["miss_distance_m"] < 10.0
    assert abs(r.propellant_used_kg - 7541.0) < 60.0
    assert not r.alarms


def test_implicit_high_gain_with_eq12_is_the_documented_failure(raw):
    """zeta 1, P/T -0.8 with T from Eq 12: the jerk criterion (made for the explicit quartic) and stiff
    implicit gains fight each other and the descent runs out of propellant: recorded so that a change
    in this behaviour is noticed (the study reports it)."""
    KR, KV = gains_from_period_damping(-0.8, 1.0)
    r = fly_case(raw, {"GUIDMODE_APPR": 1.0, "KR_APPR": KR, "KV_APPR": KV})
    assert r.outcome != "landed"


@pytest.mark.parametrize("const", [{"TCRIT_APPR": 1.0}, {"TCRIT_BRAK": 1.0}, {"TCRIT_BRAK": 1.0, "TCRIT_APPR": 1.0}])
def test_alternate_criterion_lands(raw, explicit, const):
    r = fly_case(raw, const)
    assert r.outcome == "landed" and not r.alarms
    assert r.touchdown["miss_distance_m"] < 10.0
    assert abs(r.propellant_used_kg - explicit.propellant_used_kg) < 30.0
    if "TCRIT_APPR" in const:
        # T is where the reference has the LM's downrange position: zero downrange deviation on each pass
        ser = deviation_series(r, study_targets().approach)
        assert np.max(np.abs(ser["dR"][:, 2])) < 1e-3


def test_alternate_criterion_after_downrange_redesignation(raw):
    """A 3-click downrange redesignation: T re-solved on the quartic, no alarm, the new site reached."""
    r = fly_case(raw, {"TCRIT_APPR": 1.0}, [{"after_p64": 30.0, "el": 3}])
    assert r.outcome == "landed" and not r.alarms
    assert r.info["site_shift_downrange_m"] > 800.0
    assert r.touchdown["miss_distance_m"] < 10.0
    assert math.isfinite(r.propellant_used_kg)
