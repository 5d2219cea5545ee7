"""The ground targeting program (R-695 Figs 21, 22) with the descent simulation in the loop."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from apollo_descent import api
from apollo_descent.cli import main
from apollo_descent.errors import InputError
from apollo_descent.sim.scenario import read_scenario_file

pytestmark = pytest.mark.slow

A11_BRAKING = np.array([[52.375, 0, -3254.81], [-32.2712, 0, -0.31699], [0.190226, 0, -2.775021],
                        [0, 0, -0.0057384]])


@pytest.fixture(scope="module")
def typical():
    iters = []
    res = api.target("r695", progress=iters.append)
    return res, iters


def test_converges_in_few_simulations(typical):
    res, iters = typical
    assert res.converged
    # 3-4 iterations; the spec's independent model needed 5 to reach 3e-3 (at most 6 here)
    assert len(iters) <= 6
    last = iters[-1]
    assert max(last.e) < 3e-3
    assert abs(last.TTHROTA - -180.0) < 1.0
    # e1-e3 fall geometrically (docs/equations.md#check-targeting: about x0.5 per simulation)
    assert max(iters[-1].e) < 0.25 * max(iters[0].e)


def test_achieved_jerk_agrees_to_seven_digits(typical):
    """R-695: the achieved and targeted downrange jerk agree to about seven significant digits."""
    res, iters = typical
    for it in iters:
        assert it.jerk_ratio < 1e-6


def test_targets_close_to_the_spec_check_model(typical):
    res, _ = typical
    X = res.XBRTG
    # docs/equations.md#check-targeting (theta_PBRF = 60 deg): RBRTG = (-244.1, 0, -3715.7) m, VBRTG = (-44.553, 0,
    # -21.956) m/s, ABRTG = (-0.2291, 0, -2.9210) m/s^2, JBRTG_Z = -0.004498 m/s^3
    assert X[0, 0] == pytest.approx(-244.1, abs=15.0)
    assert X[0, 2] == pytest.approx(-3715.7, abs=30.0)
    assert X[1, 0] == pytest.approx(-44.553, abs=0.5)
    assert X[1, 2] == pytest.approx(-21.956, abs=0.5)
    assert X[2, 0] == pytest.approx(-0.2291, abs=0.01)
    assert X[2, 2] == pytest.approx(-2.9210, abs=0.02)
    assert X[3, 2] == pytest.approx(-0.004498, rel=0.06)
    assert (res.TAPM, res.TAPI) == (-73.0, -180.0)
    assert res.MBRF == pytest.approx(8634.0, abs=15.0)
    ig = res.ignition
    assert ig["RBRIG_X"] == pytest.approx(-41753.0, abs=500.0)
    assert ig["RBRIG_Z"] == pytest.approx(-442226.0, abs=1500.0)
    assert ig["VBRIG"] == pytest.approx(1691.21, abs=0.5)
    # the correction coefficients have the signs the LGC comment requires and Apollo 11's order
    assert -1.0 < ig["K_X"] < 0.0 and -1e-5 < ig["K_Y"] < 0.0 and -800.0 < ig["K_V"] < -200.0


def test_flown_targets_reproduce_the_constraints(typical):
    res, _ = typical
    f = res.flight
    assert f.outcome == "landed"
    h = f.history()
    rec, p64, p66 = f.event("throttle_recovery"), f.event("p64"), f.event("p66")
    # two minutes of throttling at the end of P63, thrust near 57 % at P64 start
    assert abs(p64["t"] - rec["t"] - 120.0) < 5.0
    assert abs(p64["thrust_pct"] - 57.0) < 1.5
    # P64 initial position within 1 % of the design state at the first pass's T
    first = h[h.phase == 64].iloc[0]
    Xd = res.approach.state(first.T_s)
    R_design = np.array([Xd[0, 0], Xd[0, 2]])
    R_flown = np.array([first.altitude_m, first.downrange_m])
    assert np.linalg.norm(R_flown - R_design) < 0.01 * np.linalg.norm(R_design)
    # midpoint (T = TAPM): 150 m at -5 m/s on the 16 deg path
    p = h[(h.phase == 64) & h.T_s.notna()]
    mid = p.iloc[(p.T_s - res.TAPM).abs().argmin()]
    Xm = res.approach.state(mid.T_s)
    assert mid.altitude_m == pytest.approx(Xm[0, 0], abs=5.0)
    assert mid.altitude_rate_mps == pytest.approx(Xm[1, 0], abs=0.5)
    assert Xm[0, 0] == pytest.approx(150.0, abs=15.0)
    # terminal: P66 entered near 30 m at about -1 m/s (spec: 31.0 m, -0.99 m/s)
    assert p66["altitude_m"] == pytest.approx(30.0, abs=5.0)
    assert p66["altitude_rate_mps"] == pytest.approx(-1.0, abs=0.3)
    assert f.touchdown["miss_distance_m"] < 30.0


def test_builtin_r695_scenario_flies_these_targets(typical):
    res, _ = typical
    raw, _ = read_scenario_file("r695")
    stored = raw["targets"]
    computed = res.scenario_tables()["targets"]
    for key in ("braking_RTG", "braking_VTG", "braking_ATG", "approach_RTG", "approach_VTG", "approach_ATG"):
        assert np.allclose(stored[key], computed[key], rtol=1e-6, atol=1e-6), key
    assert stored["braking_JTG_Z"] == pytest.approx(computed["braking_JTG_Z"], rel=1e-6)
    for key, v in res.scenario_tables()["ignition"].items():
        assert raw["ignition"][key] == pytest.approx(v, rel=1e-6), key


def test_apollo11_like_targets_have_apollo11_character():
    """Terminal pitch 55 deg (where Apollo 11 ended P63): the braking targets have the flown ones'
    signs and, but for RBRTG_X, magnitudes within 30 %. RBRTG_X (the target point's altitude, 52 m
    flown) is a small difference of large terms that crosses zero near 58 deg (equations.md#check-targeting); it is
    checked in metres instead: within 10 % of |RBRTG|."""
    res = api.target("apollo11", fit_coefficients=False)
    assert res.converged
    X = res.XBRTG[:4]
    nz = A11_BRAKING != 0
    assert (np.sign(X[nz]) == np.sign(A11_BRAKING[nz])).all()
    for (i, j) in ((0, 2), (2, 0), (2, 2), (3, 2)):
        assert abs(X[i, j] / A11_BRAKING[i, j] - 1.0) < 0.30, (i, j)
    assert abs(X[0, 0] - A11_BRAKING[0, 0]) < 0.10 * np.linalg.norm(A11_BRAKING[0])
    assert res.flight.outcome == "landed"


@pytest.mark.parametrize("table, fragment", [
    ({"approach": {"RAPMG_X": "20 m"}}, "approach.RAPMG_X"),
    ({"braking": {"terminal_thrust_pct": 80}}, "braking.terminal_thrust_pct"),
    ({"approach": {"mass_P64": "40000 kg"}}, "no (TAPM, TAPI)"),
    ({"braking": {"terminal_pitch": "95 deg"}}, "braking.terminal_pitch"),
    ({"approach": {"TAPF": "5 s"}}, "approach.TAPF"),
    ({"brakes": {}}, "unknown key 'brakes'"),
])
def test_bad_constraint_sets_fail_clearly(table, fragment):
    with pytest.raises(InputError) as e:
        api.target({"scenario": "r695", **table})
    assert fragment in str(e.value) and "\n" not in str(e.value)


def test_cli_target_writes_a_file_fly_accepts(tmp_path, capsys):
    out = tmp_path / "targets.toml"
    assert main(["target", "--out", str(out), "--no-coefficients"]) == 0
    text = capsys.readouterr().out
    assert "converged: True" in text and "RBRTG" in text and "ft" in text
    data = tomllib.loads(out.read_text())
    assert data["targets"]["set"] == "custom" and data["constants_override"]["DELTTFAP"] == -120.0
    # refuses to overwrite without --force
    assert main(["target", "--out", str(out)]) == 2
    assert main(["fly", "r695", "--targets", str(out), "--json"]) == 0
    assert '"outcome": "landed"' in capsys.readouterr().out


def test_pitch_sweep_minimum_near_the_report_choice(tmp_path, capsys):
    plot = tmp_path / "pitch.png"
    assert main(["target", "--sweep-pitch", "52:64:4", "--plot", str(plot)]) == 0
    text = capsys.readouterr().out
    rows = [ln.split() for ln in text.splitlines() if ln.strip()[:2].isdigit()]
    pitch = [float(r[0]) for r in rows]
    prop = [float(r[3]) for r in rows]
    assert pitch == [52.0, 56.0, 60.0, 64.0]
    best = pitch[int(np.argmin(prop))]
    # about 60 deg, chosen by trial; the minimum is broad (spec: 56 deg, 58-60 within 3 kg)
    assert 54.0 <= best <= 62.0
    assert max(prop) - min(prop) < 30.0 and not any(math.isnan(p) for p in prop)
    assert plot.stat().st_size > 10_000
