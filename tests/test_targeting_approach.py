"""Approach-phase targeting (R-695 Fig 21) and the (TAPM, TAPI) sweep: docs/equations.md#quartic, #fig-21."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from apollo_descent.errors import InputError
from apollo_descent.ground.targeting_approach import (
    GM_SURFACE,
    ApproachConstraints,
    approach_targets,
    evaluate_case,
    phi,
    sweep_approach,
)

DEG = math.pi / 180.0
T16 = math.tan(16.0 * DEG)
C = ApproachConstraints()


@pytest.fixture(scope="module")
def sweep():
    return sweep_approach(C)


def _check_constraints(c, t, rtol):
    """Φ(TAPM)·XAPTG = (RAPMG, VAPMG); Φ(TAPI)·XAPTG gives RAPIG; P66 compatibility at TAPF."""
    scale_r = np.abs(c.RAPIG).max()
    scale_v = np.abs(c.VAPMG).max()
    XM = phi(t.TAPM) @ t.XAPTG
    XI = phi(t.TAPI) @ t.XAPTG
    XF = phi(t.TAPF) @ t.XAPTG
    np.testing.assert_allclose(XM[0], c.RAPMG, rtol=0, atol=rtol * scale_r)
    np.testing.assert_allclose(XM[1], c.VAPMG, rtol=0, atol=rtol * scale_v)
    np.testing.assert_allclose(XI[0], c.RAPIG, rtol=0, atol=rtol * scale_r)
    assert np.all(np.abs(t.XAPIG - XI) <= rtol * np.abs(XI).max(axis=1, keepdims=True))
    assert abs(XF[0, 0] - c.RAPFG_X) <= rtol * scale_r
    assert abs(XF[1, 0] - c.VAPFG_X) <= rtol * scale_v
    assert abs(XF[0, 2] - XF[2, 2] * c.TAU**2) <= rtol * scale_r  # R_Z = A_Z τ²
    assert abs(XF[1, 2] + XF[2, 2] * c.TAU) <= rtol * scale_v  # V_Z = -A_Z τ
    assert np.all(np.abs(XF - t.XAPFG) <= rtol * np.abs(t.XAPFG).max(axis=1, keepdims=True))
    assert np.all(t.XAPTG[:, 1] == 0.0) and np.all(t.XAPIG[:, 1] == 0.0)  # (21.3) planar


# ---- Φ (docs/equations.md#quartic) --------------------------------------------------------------
def test_phi_is_exp_alpha_dt():
    alpha = np.diag(np.ones(4), 1)
    for d in (-170.0, -3.5, 0.0, 2.0, 60.0):
        np.testing.assert_allclose(phi(d), expm(alpha * d), rtol=1e-12, atol=1e-9)
    assert np.array_equal(phi(0.0), np.eye(5))


@given(st.floats(-300, 300), st.floats(-300, 300))
@settings(max_examples=200, deadline=None)
def test_phi_composition(a, b):
    np.testing.assert_allclose(phi(a) @ phi(b), phi(a + b), rtol=1e-12, atol=1e-12 * (1 + abs(a) + abs(b)) ** 4)


# ---- defaults ----------------------------------------------------------------------------------
def test_default_constraint_vectors():
    np.testing.assert_allclose(C.RAPMG, [150.0, 0.0, -150.0 / T16])
    np.testing.assert_allclose(C.RAPMG[2], -523.1, atol=0.05)
    np.testing.assert_allclose(C.VAPMG, [-5.0, 0.0, 5.0 / T16])
    np.testing.assert_allclose(C.VAPMG[2], 17.44, atol=0.005)
    np.testing.assert_allclose(C.RAPIG, [7500.0 * T16, 0.0, -7500.0])
    np.testing.assert_allclose(C.RAPIG[0], 2150.6, atol=0.05)
    assert C.GM == pytest.approx(4.902778e12 / 1735418.0**2) == GM_SURFACE
    assert GM_SURFACE == pytest.approx(1.62, abs=0.01)


def test_from_dict_units():
    c = ApproachConstraints.from_dict({"RAPMG_X": "492.126 ft", "path_angle": "16 deg", "TAU": "8 s",
                                       "thrust_start_pct": "57 %", "thrust_max_pct": 65, "mass_P64": "8700 kg",
                                       "approach_length": "7.5 km"})
    assert c.RAPMG_X == pytest.approx(150.0, abs=1e-3)
    assert c.path_angle == pytest.approx(16.0 * DEG)
    assert c.thrust_start_pct == pytest.approx(57.0)
    assert c.approach_length == pytest.approx(7500.0)
    assert ApproachConstraints.from_dict({}) == C


# ---- Figure 21: the formula example of docs/equations.md#check-targeting ---------------------------
def test_formula_example():
    t = approach_targets(C, -10.0, -60.0, -170.0)
    _check_constraints(C, t, 1e-12)
    np.testing.assert_allclose(t.RTG, [19.79, 0.0, -12.64], rtol=1e-3, atol=1e-12)
    np.testing.assert_allclose(t.VTG, [-1.093, 0.0, -1.017], rtol=1e-3, atol=1e-12)
    np.testing.assert_allclose(t.ATG, [-0.025, 0.0, -0.4115], rtol=2e-3, atol=1e-12)  # -0.02505 printed -0.025
    assert t.JTG_Z == pytest.approx(-0.00840, rel=1e-3)
    np.testing.assert_allclose(t.XAPIG[1], [-35.8, 0.0, 149.7], rtol=1e-3, atol=1e-12)
    np.testing.assert_allclose(t.XAPIG[0], C.RAPIG, rtol=1e-12)
    # fails the selection: 60.5 % at start for 8.7 t, LPD angle 67.7 deg at start
    e = evaluate_case(C, t, -170.0)
    assert e.thrust_start_pct == pytest.approx(60.5, abs=0.2)
    assert e.LPD_start_deg == pytest.approx(67.7, abs=0.3)
    assert not e.acceptable and "LPD" in e.reason
    assert abs(e.thrust_start_pct - C.thrust_start_pct) > C.thrust_start_tol_pct


# ---- the sweep result of docs/equations.md#check-targeting ----------------------------------------
def test_sweep_pick(sweep):
    (TAPM, TAPI, t, e), table = sweep
    assert (TAPM, TAPI) == (-73.0, -180.0)
    assert len(table) == sum(len(range(-260, m - 19)) for m in range(-120, -39))
    _check_constraints(C, t, 1e-12)
    np.testing.assert_allclose(t.RTG, [17.132, 0.0, -6.319], rtol=1e-3, atol=1e-12)
    np.testing.assert_allclose(t.VTG, [-1.6364, 0.0, -0.4290], rtol=1e-3, atol=1e-12)
    np.testing.assert_allclose(t.ATG, [-0.08256, 0.0, -0.19617], rtol=1e-3, atol=1e-12)
    assert t.JTG_Z == pytest.approx(-0.002424, rel=1e-3)
    np.testing.assert_allclose(t.XAPIG[1], [-36.70, 0.0, 145.59], rtol=1e-3, atol=1e-12)
    np.testing.assert_allclose(t.XAPIG[2], [0.405, 0.0, -2.259], rtol=1e-3, atol=1e-12)
    # start 56.6 %, pitch 48.0 deg, LPD 64.0 deg, minimum LPD 26.8 deg, visible until T = -15 s, 56.6 -> 26.3 %
    assert e.acceptable and e.reason == ""
    assert e.thrust_start_pct == pytest.approx(56.6, abs=0.2)
    assert e.thrust_max_pct == pytest.approx(56.6, abs=0.2)
    assert e.thrust_end_pct == pytest.approx(26.3, abs=0.2)
    assert e.thrust_min_pct == pytest.approx(26.3, abs=0.2)
    assert e.pitch_start_deg == pytest.approx(48.0, abs=0.3)
    assert e.LPD_start_deg == pytest.approx(64.0, abs=0.3)
    assert e.LPD_min_deg == pytest.approx(26.8, abs=0.3)
    assert round(e.T_visibility_end) == -15 and e.T_visibility_end == pytest.approx(-15.0, abs=0.1)
    assert e.T[0] == -180.0 and e.T[-1] == -10.0 and len(e.T) == 171
    # the table row of the pick agrees with evaluate_case
    row = next(r for r in table if (r["TAPM"], r["TAPI"]) == (TAPM, TAPI))
    assert row["acceptable"] and row["start_thrust_ok"]
    assert row["thrust_start_pct"] == pytest.approx(e.thrust_start_pct, rel=1e-12)
    assert row["T_visibility_end"] == pytest.approx(e.T_visibility_end, abs=1e-6)


def test_sweep_table_trends(sweep):
    """On the 57 % curve, earlier (TAPM, TAPI) pairs lose visibility earlier, later ones later (equations.md#fig-21)."""
    _, table = sweep
    on_curve = [r for r in table if r["acceptable"] and r["start_thrust_ok"]]
    by_tapm = {}
    for r in on_curve:
        by_tapm.setdefault(r["TAPM"], []).append(r["T_visibility_end"])
    assert np.mean(by_tapm[-90.0]) == pytest.approx(-22.5, abs=1.0)
    assert np.mean(by_tapm[-67.0]) == pytest.approx(-12.5, abs=1.0)
    # "along it the LPD angle at P64 start is 62-65 deg" (from TAPM = -92 s on; earlier pairs reach 60.4 deg)
    assert all(62.0 <= r["LPD_start_deg"] < 65.0 for r in on_curve if r["TAPM"] >= -92.0)
    assert all(60.0 <= r["LPD_start_deg"] < 65.0 for r in on_curve)
    # the formula example is in the table and is rejected
    ex = next(r for r in table if (r["TAPM"], r["TAPI"]) == (-60.0, -170.0))
    assert not ex["acceptable"] and not ex["start_thrust_ok"]


# ---- property: Eqs 21.1-21.7 meet the constraint set -------------------------------------------------
@st.composite
def constraint_sets(draw):
    path = draw(st.floats(2.0, 44.0)) * DEG
    length = draw(st.floats(1000.0, 15000.0))
    h_i = length * math.tan(path)
    RF = draw(st.floats(0.01, 0.3)) * min(h_i, 300.0)  # terminal altitude, below the initial point
    RM = RF + draw(st.floats(0.05, 0.95)) * (h_i - RF)
    c = ApproachConstraints(RAPFG_X=RF, VAPFG_X=-draw(st.floats(0.0, 5.0)), TAU=draw(st.floats(1.0, 20.0)),
                            RAPMG_X=RM, VAPMG_X=-draw(st.floats(0.5, 20.0)), path_angle=path,
                            approach_length=length)
    TAPF = -draw(st.floats(1.0, 30.0))
    TAPM = TAPF - draw(st.floats(10.0, 150.0))
    TAPI = TAPM - draw(st.floats(20.0, 300.0))
    return c, TAPF, TAPM, TAPI


@given(constraint_sets())
@settings(max_examples=150, deadline=None)
def test_constraints_met(case):
    c, TAPF, TAPM, TAPI = case
    _check_constraints(c, approach_targets(c, TAPF, TAPM, TAPI), 1e-9)


# ---- bad input: one line, field named ---------------------------------------------------------------
@pytest.mark.parametrize("d, field", [
    ({"RAPMG_X": 20.0}, "RAPMG_X"),  # midpoint not above the terminal point
    ({"RAPMG_X": "3000 m"}, "RAPMG_X"),  # midpoint above the initial point
    ({"TAU": 0.0}, "TAU"),
    ({"TAU": "-8 s"}, "TAU"),
    ({"TAPF": 0.0}, "TAPF"),
    ({"TAPF": "5 s"}, "TAPF"),
    ({"path_angle": "50 deg"}, "path_angle"),
    ({"path_angle": 16}, "path_angle"),  # plain numbers are radians
    ({"path_angle": "0 deg"}, "path_angle"),
    ({"RAPFG_X": "30 s"}, "RAPFG_X"),  # wrong dimension
    ({"RAPFG_X": "thirty"}, "RAPFG_X"),
    ({"mass_P64": -1.0}, "mass_P64"),
    ({"mass_P64": True}, "mass_P64"),
    ({"GM": float("nan")}, "GM"),
    ({"VAPMG_X": 5.0}, "VAPMG_X"),
    ({"thrust_start_pct": "70 %"}, "thrust_start_pct"),
    ({"thrust_min_pct": 70.0}, "thrust_min_pct"),
    ({"LPD_limit": "190 deg"}, "LPD_limit"),
    ({"RAPMG": 150.0}, "RAPMG"),  # unknown field
])
def test_bad_constraints(d, field):
    with pytest.raises(InputError) as info:
        ApproachConstraints.from_dict(d)
    msg = str(info.value)
    assert "\n" not in msg and f"approach.{field}" in msg and "allowed" in msg
    assert isinstance(info.value, ValueError)


def test_bad_constraints_keywords():
    with pytest.raises(InputError, match=r"approach\.RAPMG_X: 30\.0 is not above"):
        ApproachConstraints(RAPMG_X=30.0)
    with pytest.raises(InputError, match="approach.path_angle"):
        ApproachConstraints(path_angle=0.8)


@pytest.mark.parametrize("times", [(-10.0, -60.0, -60.0), (-10.0, -170.0, -60.0), (-10.0, -5.0, -170.0),
                                   (5.0, -60.0, -170.0), (-10.0, -60.0, float("nan"))])
def test_bad_times(times):
    with pytest.raises(InputError) as info:
        approach_targets(C, *times)
    msg = str(info.value)
    assert "\n" not in msg and "TAPI < TAPM < TAPF < 0" in msg


def test_singular_system():
    """Ordered but nearly coincident TAPM and TAPI make Eq 21.2 singular."""
    with pytest.raises(InputError, match="singular") as info:
        approach_targets(C, -10.0, -60.0, -60.0 - 1e-11)
    assert "\n" not in str(info.value)


def test_sweep_nothing_acceptable():
    heavy = dataclasses.replace(C, mass_P64=20000.0)
    with pytest.raises(InputError, match=r"no \(TAPM, TAPI\) in the grid keeps thrust within 11-65 % and the "
                                         r"site visible") as info:
        sweep_approach(heavy, TAPM_grid=[-73.0, -60.0])
    assert "\n" not in str(info.value)


def test_sweep_no_start_thrust_match():
    with pytest.raises(InputError, match=r"starts within 57 ± 1 % thrust") as info:
        sweep_approach(C, TAPM_grid=[-73.0], TAPI_grid=[-200.0, -210.0])
    assert "\n" not in str(info.value) and "mass_P64" in str(info.value)


def test_sweep_empty_grid():
    with pytest.raises(InputError, match="no pair"):
        sweep_approach(C, TAPM_grid=[-73.0], TAPI_grid=[-50.0])


def test_evaluate_case_edges():
    t = approach_targets(C, -10.0, -73.0, -180.0)
    wide = dataclasses.replace(C, LPD_limit=89.0 * DEG)  # site visible to the end
    e = evaluate_case(wide, t)
    assert e.acceptable and e.T_visibility_end == -10.0
    heavy = dataclasses.replace(C, mass_P64=12000.0)  # 78 % at start
    e = evaluate_case(heavy, t, dt=0.5)
    assert not e.acceptable and not e.thrust_ok and "thrust" in e.reason
    assert e.thrust_start_pct == pytest.approx(56.617 * 12000.0 / 8700.0, rel=1e-3)
    with pytest.raises(InputError, match="evaluate_case.dt"):
        evaluate_case(C, t, dt=0.0)
