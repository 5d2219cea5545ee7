"""The fuel-optimal descent against flown descents (closed-loop flights: slow).

The claims of the issue: from the same state to the same terminal state under the same thrust
limits, the optimum never needs more propellant than the flight (for each constraint set the flight
itself satisfies); the closing gap with R-695's throttling constraint is of the size the report
quotes from Yang (16 kg); the standard case solves in seconds (printed, not asserted).
"""

from __future__ import annotations

import argparse
import io

import numpy as np
import pytest

pytest.importorskip("cvxpy")
pytest.importorskip("clarabel")

from apollo_descent import api  # noqa: E402
from apollo_descent.cli import optimal as optimal_commands  # noqa: E402
from apollo_descent.errors import InputError  # noqa: E402
from apollo_descent.study import optimal as opt_mod  # noqa: E402

pytestmark = pytest.mark.slow

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def flights():
    return {name: api.fly(name, ["radar.enabled=false"]) for name in ("r695", "apollo11")}


@pytest.fixture(scope="module")
def rows(flights):
    out = {}
    for name, r in flights.items():
        for term in ("p64", "touchdown"):
            out[name, term] = opt_mod.compare_with_flight(r, term)
    return out


def _table(rows):
    lines = []
    for r in rows:
        lines.append(f"  {r['terminal']:9s} {r['constraint_set']:13s} {r['gravity']:7s} flown {r['flown_kg']:7.1f} "
                     f"optimal {r['optimal_kg']:7.1f} diff {r['difference_kg']:+8.1f} kg  tf {r['tf_optimal_s']:6.1f} s"
                     f"  solve {r['solve_time_s']:.2f} s ({r['n_socp']} SOCPs)  miss {r['terminal_miss_m']:.1f} m")
    return "\n".join(lines)


def test_the_flown_path_is_reconstructed_exactly_from_the_history(flights):
    for r in flights.values():
        s = r.info["state_at_throttle_up"]
        p = opt_mod.flight_path(r, s["t"], s["t"] + 5.0)
        assert np.allclose(p["position_m"][0], s["position_m"], atol=1e-4)
        assert np.allclose(p["velocity_mps"][0], s["velocity_mps"], atol=1e-6)
        assert p["mass_kg"][0] == pytest.approx(s["mass_kg"], abs=1e-9)


@pytest.mark.parametrize("scenario", ["r695", "apollo11"])
@pytest.mark.parametrize("terminal", ["p64", "touchdown"])
def test_optimum_never_needs_more_propellant_than_the_flight(rows, scenario, terminal):
    rs = rows[scenario, terminal]
    print(f"\n{scenario}:\n{_table(rs)}")
    central = [r for r in rs if r["gravity"] == "central"]
    assert {r["constraint_set"] for r in central} == set(opt_mod.CONSTRAINT_SETS)
    for r in central:
        assert r["flown_violations"] == [], (r["constraint_set"], r["flown_violations"])
        assert r["optimal_kg"] <= r["flown_kg"], r["constraint_set"]
        # the optimum really ends at the flown terminal state: its thrust, propagated through the
        # exact nonlinear dynamics, misses it by metres and centimetres per second
        assert r["terminal_miss_m"] < 10.0 and r["terminal_miss_mps"] < 0.05
        # and the convexification was lossless
        assert r["relaxation_gap"] < 1e-3
    (band,) = [r for r in central if r["constraint_set"] == "band"]
    assert band["optimal_kg"] - band["lower_bound_kg"] < 0.5  # the sequential answer is certified
    by = {r["constraint_set"]: r["optimal_kg"] for r in central}
    # more constraints never cost less propellant (sequential band >= its relaxation)
    assert by["bounds"] <= by["band"] + 0.05 <= by["apollo"] + 0.1 <= by["apollo+cones"] + 0.15


@pytest.mark.parametrize("scenario", ["r695", "apollo11"])
def test_braking_phase_gap_with_the_apollo_throttling_constraint_is_of_the_report_size(rows, scenario):
    """R-695: 'the Apollo guidance and targeting are within 16 kg of an optimal trajectory satisfying
    the same throttling constraint' (Yang). Found: 17.0 kg (r695), 21.7 kg (apollo11); the bound
    here (3 x 16 kg) only guards against a broken comparison."""
    (ap,) = [r for r in rows[scenario, "p64"] if r["constraint_set"] == "apollo"]
    print(f"\n{scenario}: flown - optimal with R-695's throttling constraint {ap['difference_kg']:.1f} kg "
          f"(R-695: within {opt_mod.YANG_GAP_KG:g} kg); solve {ap['solve_time_s']:.2f} s")
    assert 0.0 <= ap["difference_kg"] <= 3 * opt_mod.YANG_GAP_KG
    # the throttling window is the flight's own (R-695's two minutes for r695; Apollo 11's
    # targets give 104 s), and the optimum honours it
    sol, seg = ap["solution"], ap["segment"]
    W = seg["throttle_window_s"]
    assert W == pytest.approx(seg["terminal"]["t"] - seg["t_throttle_recovery"])
    if scenario == "r695":
        assert W == pytest.approx(120.0, abs=0.5)
    pre = sol.t <= sol.tf - W + 1e-9
    assert np.allclose(sol.thrust_pct[pre], sol.vehicle.max_thrust_pct, rtol=1e-4)
    assert np.all(sol.thrust_pct[~pre][1:] <= sol.vehicle.permitted_max_pct + 1e-3)


def test_flat_moon_model_is_not_comparable_over_the_braking_phase(rows):
    """Without the centrifugal relief (v^2/r ~ 1.5 m/s^2 at orbital speed) the uniform-gravity optimum
    needs far more than the flight does: the reason the central field is the comparison model."""
    (flat,) = [r for r in rows["r695", "p64"] if r["gravity"] == "uniform"]
    assert flat["optimal_kg"] > flat["flown_kg"] + 500.0
    assert flat["flown_violations"] == ["flat-Moon model"]


def test_standard_case_solve_time_is_printed(flights):
    r = flights["r695"]
    (row,) = opt_mod.compare_with_flight(r, "p64", ["apollo"], include_uniform=False)
    print(f"\nstandard case (r695, P64 terminus, apollo throttling, central gravity, 150 intervals): "
          f"{row['solve_time_s']:.2f} s, {row['n_socp']} SOCPs, {row['solution'].iterations} linearisations")


def _parser():
    p = argparse.ArgumentParser(prog="apollo-descent")
    sub = p.add_subparsers(dest="command")
    optimal_commands.add_parser(sub, argparse.ArgumentParser)
    return p


def test_command_prints_the_comparison_and_writes_the_plots(tmp_path):
    args = _parser().parse_args(["optimal", "r695", "--sets", "apollo", "--no-uniform", "--plot", str(tmp_path / "p")])
    out, err = io.StringIO(), io.StringIO()
    assert optimal_commands.run(args, out, err) == 0
    text = out.getvalue()
    assert "P64 terminus" in text and "apollo" in text and "16 kg" in text
    assert "flown-opt kg" in text
    files = sorted((tmp_path / "p").iterdir())
    assert [f.name for f in files] == ["optimal_p64_all.png", "optimal_p64_apollo.png"]
    assert all(f.read_bytes()[:8] == PNG_SIGNATURE for f in files)


def test_command_refuses_bad_input(tmp_path):
    p = _parser()
    with pytest.raises(InputError, match="--sets"):
        optimal_commands.run(p.parse_args(["optimal", "--sets", "nonsense"]), io.StringIO(), io.StringIO())
    with pytest.raises(InputError, match="--nodes"):
        optimal_commands.run(p.parse_args(["optimal", "--nodes", "5"]), io.StringIO(), io.StringIO())
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("x")
    with pytest.raises(InputError, match="--plot"):
        optimal_commands.run(p.parse_args(["optimal", "--plot", str(tmp_path / "full")]), io.StringIO(), io.StringIO())
    with pytest.raises(InputError, match="scenario"):
        optimal_commands.run(p.parse_args(["optimal", "no_such_scenario"]), io.StringIO(), io.StringIO())
    with pytest.raises(SystemExit):
        p.parse_args(["optimal", "--terminal", "p63"])


def test_command_through_the_cli_once_it_is_wired(capsys):
    from apollo_descent import cli

    if "optimal" not in cli.build_parser().format_help():
        pytest.skip("the optimal command is not wired into cli.py yet")
    assert cli.main(["optimal", "--sets", "nonsense"]) == 2
    assert "--sets" in capsys.readouterr().err
