"""``apollo-descent study redesignation|gains`` (apollo_descent.study) in quick mode: the tables,
plots and closing note exist, the numbers are finite, and the penalty is relative to the baseline."""

from __future__ import annotations

import argparse
import io
import json
import math

import numpy as np
import pytest

from apollo_descent.cli import study as commands
from apollo_descent.study.common import decay_time, excess_over
from apollo_descent.study.gains import QUICK_DAMPINGS, QUICK_PERIOD_RATIOS, run_gains_study
from apollo_descent.study.redesignation import (
    PLOT_FILES,
    QUICK_AZ,
    QUICK_EL,
    QUICK_TIMES,
    TABLE_FILES,
    case_class,
    run_redesignation_study,
)

PNG = b"\x89PNG\r\n\x1a\n"


def _parser():
    p = argparse.ArgumentParser(prog="apollo-descent")
    sub = p.add_subparsers(dest="command")
    commands.add_parser(sub, argparse.ArgumentParser)
    return p


def _run(argv):
    """The command through cli.main, as the user runs it (errors become one line there)."""
    import contextlib

    from apollo_descent import cli

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = cli.main(list(argv))
    return rc, out.getvalue(), err.getvalue()


# -- pure helpers (fast) ------------------------------------------------------------------------


def test_decay_time_of_an_exponential():
    t = np.arange(0.0, 100.0, 2.0)
    mag = 50.0 * np.exp(-(t - 10.0) / 20.0)
    tau, peak = decay_time(t, mag, 10.0)
    assert tau == pytest.approx(20.0, rel=1e-9)
    assert peak == pytest.approx(50.0)
    # a deviation that grows for a pass first: measured from its peak
    mag2 = mag.copy()
    mag2[t == 10.0] = 10.0
    tau2, peak2 = decay_time(t, mag2, 10.0)
    assert peak2 == pytest.approx(50.0 * math.exp(-2.0 / 20.0))
    assert tau2 == pytest.approx(20.0, rel=1e-9)
    # below the floor or never decaying: NaN
    assert math.isnan(decay_time(t, mag, 10.0, floor=100.0)[0])
    assert math.isnan(decay_time(t, np.full_like(t, 3.0), 10.0)[0])


def test_excess_over_matches_pass_times():
    a = {"t": np.array([0.0, 2.0, 4.0, 6.0]), "eR": np.array([[1.0, 0, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0]])}
    b = {"t": np.array([2.0, 4.0]), "eR": np.array([[0.5, 0, 0], [4.0, 0, 0]])}
    t, m = excess_over(a, b, "eR")
    np.testing.assert_array_equal(t, [2.0, 4.0])
    np.testing.assert_allclose(m, [1.5, 1.0])


def test_case_classes():
    assert [case_class(0, 3), case_class(0, -1), case_class(2, 0), case_class(-2, 1)] == [
        "downrange", "uprange", "crossrange", "combined"]


def test_cli_rejects_bad_input_in_one_line(tmp_path):
    (tmp_path / "x.txt").write_text("keep")
    for argv, frag in ((["study", "redesignation", "--times", "500"], "--times"),
                       (["study", "redesignation", "--kr", "20"], "--kr and --kv"),
                       (["study", "redesignation", "--period-ratio", "0.5"], "P/T"),
                       (["study", "gains", "--redesignation", "0", "0", "30"], "--no-redesignation"),
                       (["study", "gains", "--redesignation", "0.5", "1", "30"], "whole click"),
                       (["study", "gains", "--period-ratio", "0.3"], "--period-ratio"),
                       (["study", "redesignation", "--out", str(tmp_path)], "not empty"),
                       (["study"], "choose a study")):
        rc, out, err = _run(argv)
        assert rc == 2, argv
        assert err.startswith("apollo-descent: error: ") and err.count("\n") == 1 and frag in err, err


# -- flights (slow) ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def redes():
    return run_redesignation_study(QUICK_TIMES, QUICK_EL, QUICK_AZ)


@pytest.mark.slow
def test_redesignation_study_table(redes):
    c, b = redes.cases, redes.baselines
    n_grid = sum(1 for el in QUICK_EL for az in QUICK_AZ if (az, el) != (0, 0))
    assert len(b) == 4 and len(c) == 4 * len(QUICK_TIMES) * n_grid
    assert set(c["variant"]) == {"explicit", "implicit", "alternate", "implicit_alternate"}
    # the penalty is the propellant used minus that of the same variant's unredesignated flight
    for _, row in c.iterrows():
        base = b[b["variant"] == row["variant"]].iloc[0]
        assert row["penalty_kg"] == pytest.approx(row["propellant_kg"] - base["propellant_kg"], abs=1e-9)
    for col in ("propellant_kg", "penalty_kg", "miss_m", "site_shift_down_m", "site_shift_cross_m", "t_redes_s",
                "dev_path_m", "dev_path_vel_mps", "tau_path_vel_s"):
        assert np.all(np.isfinite(c[col])), col
    # position decay times wherever the redesignation moves the site downrange (crossrange leaves
    # almost no position deviation in the P64 frame: NaN there by definition)
    down = c[c["el"] != 0]
    assert np.all(np.isfinite(down["tau_path_pos_s"])) and np.all(down["tau_path_pos_s"] > 0)
    assert (c["outcome"] == "landed").all()
    # physics: +EL moves the site downrange and costs propellant, -EL saves it, AZ moves it to the side
    d3 = c[(c["el"] == 3) & (c["az"] == 0)]
    assert (d3["site_shift_down_m"] > 800).all() and (d3["penalty_kg"] > 0).all()
    assert (c[(c["el"] == -3) & (c["az"] == 0)]["penalty_kg"] < 0).all()
    cr = c[(c["el"] == 0)]
    assert (cr["site_shift_cross_m"].abs() > 100).all() and (cr["penalty_kg"].abs() < 20).all()
    # baselines: the explicit variant is the flown guidance
    assert b[b["variant"] == "explicit"]["propellant_kg"].iloc[0] == pytest.approx(7541.3, abs=2.0)


@pytest.mark.slow
def test_redesignation_study_note_states_both_claims(redes):
    note = redes.note
    assert "Claim 1" in note and "Claim 2" in note
    assert "downrange (+EL) penalty" in note and "1/e time" in note
    assert max(len(ln) for ln in note.splitlines()) <= 100 and "nan" not in note   # fits a terminal, no NaN
    for v in redes.claims["penalty"].values():
        assert math.isfinite(v["downrange"])
    for key in ("tau_pos", "tau_vel"):
        assert all(math.isfinite(x) for x in redes.claims[key].values())
    s = redes.summary
    assert {"penalty_mean_kg", "tau_path_pos_med_s", "tau_path_vel_med_s"} <= set(s.columns)
    assert np.all(np.isfinite(s["penalty_mean_kg"]))


@pytest.mark.slow
def test_redesignation_study_writes_tables_and_plots(redes, tmp_path):
    paths = redes.write(tmp_path)
    names = {p.name for p in paths}
    assert set(PLOT_FILES) | set(TABLE_FILES) <= names
    for p in paths:
        if p.suffix == ".png":
            assert p.read_bytes()[:8] == PNG and p.stat().st_size > 10_000
    text = (tmp_path / "redesignation_note.txt").read_text()
    assert "Closing note" in text


@pytest.mark.slow
def test_gains_study_quick(tmp_path):
    g = run_gains_study(QUICK_DAMPINGS, QUICK_PERIOD_RATIOS)
    t = g.table
    assert len(t) == 2 * len(QUICK_DAMPINGS) * len(QUICK_PERIOD_RATIOS)
    ex = t[t["explicit_point"]]
    assert len(ex) == 2 and np.allclose(ex["K_R"], 12.0) and np.allclose(ex["K_V"], -6.0)
    for col in ("K_R", "K_V", "propellant_kg", "miss_m", "p64_end_dev_m", "penalty_kg"):
        assert np.all(np.isfinite(t[col])), col
    # the explicit point with T from Eq 12 is the flown descent
    e = ex[ex["criterion"] == "eq12"].iloc[0]
    assert e["outcome"] == "landed" and e["propellant_kg"] == pytest.approx(7541.3, abs=2.0)
    assert "explicit point" in g.note
    paths = g.write(tmp_path)
    assert any(p.suffix == ".png" and p.read_bytes()[:8] == PNG for p in paths)


@pytest.mark.slow
def test_cli_quick_runs(tmp_path):
    rc, out, err = _run(["study", "redesignation", "--quick", "--out", str(tmp_path / "r")])
    assert rc == 0, err
    assert "Closing note" in out and "wrote" in out
    assert (tmp_path / "r" / "redesignation_cases.csv").is_file()
    rc, out, err = _run(["study", "gains", "--quick", "--json", "--criterion", "position", "--no-redesignation"])
    assert rc == 0, err
    data = json.loads(out)
    assert data["redesignation"] is None and len(data["points"]) == 4
    assert all(p["criterion"] == "position" for p in data["points"])
