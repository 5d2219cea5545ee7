"""The command line as a new user meets it (issue 21's CLI items); no flights here."""

from __future__ import annotations

import math
import types

import numpy as np
import pandas as pd
import pytest

from apollo_descent import cli
from apollo_descent.cli.fly import render_text
from apollo_descent.study.common import number_text, text_table
from test_plots import fake_result


def test_the_flight_report_fits_100_columns():
    s = fake_result(p65=True, alarms=[{"code": "1202", "t": 300.0}]).summary
    s["events"].append(dict(s["events"][0], name="propellant_depleted"))  # the longest event name
    files = ["history.parquet", "history.csv", "summary.json", "result.json"] + [f"plot_{i}.png" for i in range(7)]
    for constant_set in ("luminary099", "r695"):
        text = render_text(s, constant_set, "/tmp/a/flight/directory", files)
        widths = [len(line) for line in text.splitlines()]
        assert max(widths) <= 100, text
    assert "ignition" in text and "propellant_depleted" in text and "m [ft]" in text
    assert "(Apollo 11 flight program Luminary 099" in render_text(s, "luminary099")  # the title kept, wrapped


def test_the_flight_report_never_prints_minus_zero():
    s = fake_result().summary
    s["touchdown"]["horizontal_velocity_mps"] = -0.001
    s["events"][0]["altitude_rate_mps"] = -0.0004
    text = render_text(s, "r695")
    assert "-0.00" not in text and "-0.0 " not in text


def test_study_tables_fit_100_columns_and_print_no_nan():
    df = pd.DataFrame({"criterion": ["eq12", "position"], "zeta": [0.866, 1.0], "P_over_T": [-1.814, -1.0],
                       **{f"column_{i}": [math.nan, -0.0001 * i] for i in range(14)}})
    text = text_table(df, 2, keys=3)
    assert "nan" not in text.lower().replace("n/a", "") and "NaN" not in text
    assert "-0.00" not in text
    assert max(len(line) for line in text.splitlines()) <= 100
    # every block repeats the key columns, and every column is shown once
    blocks = text.split("\n\n")
    assert len(blocks) >= 2 and all(b.splitlines()[0].split()[:3] == ["criterion", "zeta", "P_over_T"]
                                    for b in blocks)
    assert sorted(h for b in blocks for h in b.splitlines()[0].split()[3:]) == sorted(f"column_{i}" for i in range(14))
    assert number_text(float("nan"), 1) == "n/a" and number_text(-0.04, 1) == "0.0" and number_text(-0.06, 1) == "-0.1"


def test_gains_study_render_has_no_nan():
    from apollo_descent.study.gains import GainsStudy

    cols = ["criterion", "zeta", "P_over_T", "K_R", "K_V", "outcome", "propellant_kg", "miss_m", "p64_end_dev_m",
            "penalty_kg", "redes_outcome", "tau_pos_s", "tau_vel_s"]
    table = pd.DataFrame([["eq12", 0.866, -1.814, 12.0, -6.0, "landed", 900.0, 3.2, 1.0, 5.0, "landed", math.nan,
                           math.nan]], columns=cols)
    text = GainsStudy(table, "note", {"az": 1, "el": 2, "after_p64": 30.0}, "targets").render()
    assert "NaN" not in text and "nan" not in text and "n/a" in text
    assert max(len(line) for line in text.splitlines() if line != text.splitlines()[0]) <= 100


class _FakeTargeting:
    """Stands in for api.target: the propellant to the braking terminus is a parabola in pitch."""

    def __init__(self, best):
        self.best = best

    def __call__(self, constraints, scenario=None, overrides=None, fit_coefficients=True, terminal_pitch_deg=None):
        p = terminal_pitch_deg
        t = np.linspace(0.0, 100.0, 101)
        used = 5000.0 + (p - self.best) ** 2
        flight = types.SimpleNamespace(info={"last_p63_pass": {"t": 50.0, "T": -10.0}},
                                       history_arrays={"t": t, "propellant_kg": 8000.0 - used * t / 40.0})
        return types.SimpleNamespace(flight=flight, converged=True)


@pytest.mark.parametrize(("best", "edge"), [(60.0, False), (50.0, True), (75.0, True)])
def test_pitch_sweep_warns_when_the_minimum_is_at_the_edge(best, edge):
    from apollo_descent.study.pitch import pitch_sweep

    # the last P63 pass is at t = 50 s, T = -10 s: T reaches TBRF = 30 s at t* = 50 + (30 + 10) = 90 s
    braking = types.SimpleNamespace(TBRF=30.0)
    sw = pitch_sweep(_FakeTargeting(best), {"braking": braking}, "r695", [50.0, 55.0, 60.0, 65.0, 70.0])
    expected = min([50.0, 55.0, 60.0, 65.0, 70.0], key=lambda p: (p - best) ** 2)
    assert sw["best"]["pitch_deg"] == expected
    assert sw["best"]["to_tbrf_kg"] == pytest.approx((5000.0 + (expected - best) ** 2) * 90.0 / 40.0)
    assert sw["at_edge"] is edge


def test_the_sweep_prints_the_edge_warning(monkeypatch, capsys):
    import apollo_descent.api as real_api
    from apollo_descent.study.pitch import pitch_sweep

    module = types.ModuleType("apollo_descent.api")
    module.__getattr__ = lambda name: getattr(real_api, name)
    braking = types.SimpleNamespace(TBRF=30.0)
    module.load_constraints = lambda c: {"source": "r695", "braking": braking, "scenario": "r695"}
    module.load_scenario = lambda *a, **k: None

    def sweep(constraints, pitches, scenario=None, overrides=None, progress=None):
        fake = _FakeTargeting(40.0)

        def target(*a, **k):
            r = fake(*a, **k)
            r.iterations, r.XBRTG = [1, 2], np.zeros((5, 3))
            r.flight.propellant_used_kg, r.flight.outcome = 7000.0, "landed"
            return r

        return pitch_sweep(target, {"braking": braking}, constraints, pitches, progress=progress)

    module.pitch_sweep = sweep
    monkeypatch.setitem(__import__("sys").modules, "apollo_descent.api", module)
    assert cli.main(["target", "--sweep-pitch", "50:60:5"]) == 0
    out = capsys.readouterr().out
    assert "minimum propellant to the braking terminus at 50.0 deg" in out
    assert "warning: the minimum is at the edge of the range (50-60 deg)" in out


def test_live_view_fields_never_show_minus_zero_or_nan():
    from apollo_descent.cli.live import _f

    assert _f(-0.0001, 7.1) == "    0.0"
    assert _f(float("nan"), 6.2) == "   n/a"
    assert _f(None, 5.1) == "  n/a"
    assert _f(-1.26, 6.2) == " -1.26"


@pytest.mark.parametrize("argv", [["fly", "--speed", "5"], ["fly", "--pilot"], ["fly", "--from", "20"],
                                  ["fly", "--live", "--json"]])
def test_live_options_are_refused_alike_without_live(argv, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and argv[1] in err


def test_a_second_report_names_what_to_do(tmp_path, capsys):
    (tmp_path / "report.html").write_text("mine")
    assert cli.main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "report.html" in err and "--force" in err and "--plot" not in err and "--out/" not in err
    assert (tmp_path / "report.html").read_text() == "mine"
