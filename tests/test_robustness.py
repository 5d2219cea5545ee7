"""Campaigns and files that used to break the summary, the report or the plots (no flights here:
the campaign rows are written by hand through the runner's own writer)."""

from __future__ import annotations

import io
import json
import sys
import types

import numpy as np
import pytest

from apollo_descent import api, cli
from apollo_descent.campaign.runner import CampaignConfig, write_batch
from test_plots import PNG_SIGNATURE, fake_result


def _campaign(d, rows, runs=None):
    raw, src = api.read_scenario_file("apollo11")
    m = CampaignConfig(raw, src, {"disperse": []}, "<spec>", 0, runs or len(rows)).manifest()
    d.mkdir()
    (d / "manifest.json").write_text(json.dumps(m), encoding="utf-8")
    write_batch(d, rows)
    return d


def _error_row(i, why="InputError: vehicle.mass: 1.0 is out of range"):
    return {"run_id": i, "seed": i, "in.vehicle.mass": 1.0, "in.radar.enabled": "True", "in.site.name": "x",
            "outcome": "error", "error": why}


def test_a_campaign_of_error_rows_has_a_summary_report_and_plots(tmp_path):
    d = _campaign(tmp_path / "mc", [_error_row(i) for i in range(6)])
    rep = api.campaign_report(d)
    s = rep["summary"]
    assert s["runs"] == 6 and s["success_rate"] == 0.0 and s["outcomes"] == {"error": 6}
    assert s["error_rows"] == {"runs": 6, "most_often": "InputError: vehicle.mass: 1.0 is out of range",
                               "most_often_runs": 6}
    assert "error rows: 6 of 6 runs could not be flown" in rep["text"]
    assert all(p.read_bytes()[:8] == PNG_SIGNATURE for p in rep["plots"])
    html = api.write_report(d).read_text(encoding="utf-8")
    assert "campaign" in html


def test_choice_dispersions_of_words_and_booleans_are_summarised(tmp_path):
    rows = []
    rng = np.random.default_rng(1)
    for i in range(40):
        on = bool(i % 2)
        rows.append({"run_id": i, "seed": i, "in.radar.enabled": str(on), "in.crew.mode": "auto" if i % 3 else "manual",
                     "in.vehicle.mass": 15100.0 + rng.normal(), "outcome": "landed" if on else "crashed", "error": "",
                     "landing_downrange_m": rng.normal(), "landing_crossrange_m": rng.normal(),
                     "propellant_remaining_kg": 300.0, "vertical_velocity_mps": -1.0, "horizontal_velocity_mps": 0.5,
                     "tilt_deg": 1.0, "miss_distance_m": 10.0})
    d = _campaign(tmp_path / "mc", rows)
    s = api.campaign_summary(d)
    # the boolean choice is the input that decides the outcome here: it ranks first, with about the
    # one bit of information a 50/50 outcome carries; the mass, drawn independently, carries none
    assert s["influence"][0]["input"] == "radar.enabled"
    assert s["influence"][0]["mi_outcome_bits"] > 0.8
    assert all(r["mi_outcome_bits"] < 0.2 for r in s["influence"][1:])
    assert "crew.mode" not in [r["input"] for r in s["influence"]]  # words are not ranked
    rep = api.campaign_report(d)
    assert all(p.read_bytes()[:8] == PNG_SIGNATURE for p in rep["plots"])
    api.write_report(d)


def test_error_rows_are_counted_on_one_line(tmp_path):
    rows = [_error_row(0), _error_row(1, "ValueError: x"), _error_row(2)]
    rows += [{"run_id": i, "seed": i, "outcome": "landed", "error": ""} for i in range(3, 10)]
    d = _campaign(tmp_path / "mc", rows)
    assert api.campaign_errors(d) == {"runs": 10, "errors": 3,
                                      "reason": "InputError: vehicle.mass: 1.0 is out of range (2 runs)"}


@pytest.mark.parametrize(("errors", "status"), [(0, 0), (3, 0), (5, 0), (6, 3), (10, 3)])
def test_montecarlo_exit_status_when_most_runs_fail(monkeypatch, capsys, tmp_path, errors, status):
    """Exit 3 (api.CAMPAIGN_MOSTLY_FAILED) when more than half of the runs are error rows; any error
    rows are one line on stderr with the most frequent reason."""
    module = types.ModuleType("apollo_descent.api")
    module.__getattr__ = lambda name: getattr(api, name)
    module.monte_carlo = lambda *a, **k: {"done": 10, "new": 10, "seconds": 1.0, "startup_seconds": 0.5, "rate": 20.0}
    module.campaign_errors = lambda d: {"runs": 10, "errors": errors, "reason": "InputError: bad (4 runs)"}
    monkeypatch.setitem(sys.modules, "apollo_descent.api", module)
    rc = cli.main(["montecarlo", "--runs", "10", "--out", str(tmp_path / "mc")])
    out, err = capsys.readouterr()
    assert rc == status
    assert out.startswith("10 runs in ")
    if errors:
        assert err.count("\n") == 1 and f"{errors} of 10 runs are error rows" in err and "InputError: bad" in err
    else:
        assert err == ""


def test_a_dollar_sign_in_the_scenario_name_is_plotted_as_text(tmp_path):
    """matplotlib would read '$...$' as mathtext (and fail on '$\\frac$'): the names are plain text."""
    r = fake_result()
    r.scenario = r"my $\frac$ mission $x^2"
    files = api.save_flight(r, tmp_path / "f", {"scenario_raw": {"name": r.scenario}})
    assert all(f.read_bytes()[:8] == PNG_SIGNATURE for f in files if f.suffix == ".png")
    html = api.write_report(tmp_path / "f").read_text(encoding="utf-8")
    assert "my $\\frac$ mission" in html


def test_new_scenario_writes_a_template_that_reads_back_as_the_defaults(tmp_path, capsys):
    from apollo_descent.sim.scenario import build_scenario

    f = tmp_path / "mine.toml"
    assert cli.main(["new-scenario", str(f)]) == 0
    assert "fly it with" in capsys.readouterr().out
    text = f.read_text(encoding="utf-8")
    sc = api.load_scenario(str(f))
    assert sc.name == "my-descent"
    assert sc.values == build_scenario({"name": "my-descent"}, "<x>").values  # every field at its default
    assert "# mass = 15100.0" in text and "[vehicle]" in text and "[sim]" in text
    # uncommenting a line changes that field
    f.write_text(text.replace("# mass = 15100.0", "mass = 15200.0"), encoding="utf-8")
    assert api.load_scenario(str(f)).values["vehicle"]["mass"] == 15200.0
    assert cli.main(["new-scenario", str(f)]) == 2  # never overwritten without --force
    capsys.readouterr()


def test_montecarlo_summary_has_its_own_help(capsys):
    assert cli.main(["montecarlo", "summary", "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: apollo-descent montecarlo summary")
    assert "--runs" not in out and "--scheduler" not in out and "--plots" in out


def test_replay_takes_the_out_it_suggests():
    help_text = io.StringIO()
    parser = cli.build_parser()
    sub = parser.command_modules["replay"]
    assert sub is not None
    from contextlib import redirect_stdout

    with redirect_stdout(help_text), pytest.raises(SystemExit):
        parser.parse_args(["replay", "--help"])
    assert "--out DIR" in help_text.getvalue()
    args = parser.parse_args(["replay", "x.json", "--out", "d"])
    assert args.out == "d"


@pytest.mark.parametrize(("low", "high", "refused"), [(14000.0, 26000.0, False), (14000.0, 40000.0, True),
                                                      (14000.0, 19000.0, False), (21000.0, 22000.0, True)])
def test_a_spec_is_refused_when_most_of_its_draws_leave_the_range(low, high, refused):
    """vehicle.mass must lie in 3000-20000 kg: uniform 14-26 t leaves it half the time (allowed: those
    runs are error rows), 14-40 t three times in four (refused: most runs would be error rows)."""
    from apollo_descent.campaign.dispersions import check_against_scenario, load_spec
    from apollo_descent.errors import InputError
    from apollo_descent.sim.scenario import build_scenario

    raw, src = api.read_scenario_file("apollo11")
    base = build_scenario(raw, src)
    sp = load_spec({"disperse": [{"key": "vehicle.mass", "dist": "uniform", "low": low, "high": high}]})
    if refused:
        with pytest.raises(InputError, match="vehicle.mass.*most runs would be error rows"):
            check_against_scenario(sp, raw, base, build_scenario)
    else:
        check_against_scenario(sp, raw, base, build_scenario)


def test_the_built_in_spec_passes_the_range_check():
    from apollo_descent.campaign.dispersions import check_against_scenario, load_spec
    from apollo_descent.sim.scenario import build_scenario

    for name in ("apollo11", "r695"):
        raw, src = api.read_scenario_file(name)
        check_against_scenario(load_spec("apollo11"), raw, build_scenario(raw, src), build_scenario)
