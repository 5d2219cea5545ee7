"""The ``apollo-descent`` command line.

Most tests run ``cli.main`` against a stand-in for ``apollo_descent.api`` that returns the
hand-built flight of test_plots.py, so that parsing, error paths, printing and file output are
tested without flying. The tests marked ``slow`` fly the real closed loop through the installed
entry point; they are skipped while ``apollo_descent.api`` does not exist.
"""

from __future__ import annotations

import json
import subprocess
import sys
import types
from pathlib import Path

import pandas as pd
import pytest

import apollo_descent
from apollo_descent import cli, jit
from apollo_descent.errors import InputError
from apollo_descent.report.plots import PLOT_FILES
from apollo_descent.sim.result import EVENT_FIELDS, HISTORY_COLUMNS, TOUCHDOWN_FIELDS
from test_plots import PNG_SIGNATURE, fake_result

SUMMARY_KEYS = {"scenario", "outcome", "events", "touchdown", "propellant_used_kg", "alarms"}
ALL_FILES = {"history.parquet", "history.csv", "summary.json", "result.json", *PLOT_FILES}


class FakeScenario:
    name = "apollo11"
    constant_set = "luminary099"


@pytest.fixture
def fake_api(monkeypatch):
    """Replace apollo_descent.api by a stand-in; returns the list of calls it received."""
    calls = []
    result = fake_result()

    def load_scenario(name_or_path, overrides=None, targets=None):
        calls.append(("load_scenario", name_or_path, overrides, targets))
        if name_or_path.endswith(".toml"):
            if not Path(name_or_path).is_file():
                raise FileNotFoundError(2, "No such file or directory", name_or_path)
        elif name_or_path not in ("apollo11", "r695"):
            raise InputError(
                f"scenario: unknown scenario {name_or_path!r}; built-in scenarios: apollo11, r695,\n"
                f"or give the path of a .toml file"
            )
        for item in overrides or []:
            key, _, value = item.partition("=")
            if key != "vehicle.mass":
                raise InputError(f"--set: unknown field {key!r}; allowed: vehicle.mass")
        return FakeScenario()

    def fly(scenario, progress=None):
        calls.append(("fly", scenario))
        return result

    import apollo_descent.api as real_api

    module = types.ModuleType("apollo_descent.api")
    module.load_scenario, module.fly = load_scenario, fly
    module.__getattr__ = lambda name: getattr(real_api, name)  # the rest (file writing, ...) is the real api
    monkeypatch.setitem(sys.modules, "apollo_descent.api", module)
    monkeypatch.setattr(apollo_descent, "api", module, raising=False)
    monkeypatch.setattr("apollo_descent.jit.announce_compile", lambda stream: False)
    return types.SimpleNamespace(calls=calls, result=result)


def run(capsys, *argv):
    status = cli.main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def assert_one_line_error(status, out, err, *fragments):
    assert status == 2
    assert out == ""
    assert err.startswith("apollo-descent: error: ")
    assert err.endswith("\n") and err.count("\n") == 1, f"not one line: {err!r}"
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in err


# -- help and usage errors (no flight needed) ---------------------------------------------------------


def test_help_explains_the_command(capsys):
    status, out, _ = run(capsys, "--help")
    assert status == 0
    assert "fly" in out and "R-695" in out


def test_fly_help_lists_options_and_examples(capsys):
    status, out, _ = run(capsys, "fly", "--help")
    assert status == 0
    for option in ("--set", "--targets", "--out", "--json", "--force", "SCENARIO|FILE", "apollo11"):
        assert option in out
    assert "examples:" in out and "apollo-descent fly --json" in out


def test_version(capsys):
    status, out, _ = run(capsys, "--version")
    assert status == 0 and out.strip() == f"apollo-descent {apollo_descent.__version__}"


def test_no_command_is_a_one_line_error(capsys):
    assert_one_line_error(*run(capsys), "choose a command")


def test_unknown_option_is_a_one_line_error(capsys):
    assert_one_line_error(*run(capsys, "fly", "--warp", "3"), "--warp")


@pytest.mark.parametrize("bad", ["vehicle.mass", "=15100", "vehicle.mass=", "a b=1", "x..y=2", ".x=1"])
def test_bad_set_syntax_is_a_one_line_error(capsys, fake_api, bad):
    assert_one_line_error(*run(capsys, "fly", "--set", bad), "--set", "KEY=VALUE")
    assert fake_api.calls == []  # refused before the scenario is even loaded


def test_set_values_are_passed_to_the_api(capsys, fake_api):
    status, _, _ = run(capsys, "fly", "r695", "--set", " vehicle.mass = 15300 kg", "--json")
    assert status == 0
    assert fake_api.calls[0] == ("load_scenario", "r695", ["vehicle.mass=15300 kg"], None)


# -- --out protection -----------------------------------------------------------------------------


def test_out_into_non_empty_dir_is_refused_and_nothing_touched(capsys, fake_api, tmp_path):
    (tmp_path / "history.csv").write_text("my own data\n")
    status, out, err = run(capsys, "fly", "--out", str(tmp_path))
    assert_one_line_error(status, out, err, "not empty", "--force")
    assert (tmp_path / "history.csv").read_text() == "my own data\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["history.csv"]
    assert fake_api.calls == []  # checked before flying


def test_out_naming_a_file_is_refused(capsys, fake_api, tmp_path):
    target = tmp_path / "results.txt"
    target.write_text("keep")
    assert_one_line_error(*run(capsys, "fly", "--out", str(target)), "not a directory")
    assert target.read_text() == "keep"


def test_force_writes_into_non_empty_dir_and_keeps_other_files(capsys, fake_api, tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "summary.json").write_text("{}")
    status, _, _ = run(capsys, "fly", "--out", str(tmp_path), "--force")
    assert status == 0
    assert (tmp_path / "notes.txt").read_text() == "mine"
    assert json.loads((tmp_path / "summary.json").read_text()) == fake_api.result.summary


# -- errors from the api ----------------------------------------------------------------------------


def test_unknown_scenario_is_a_one_line_error(capsys, fake_api):
    assert_one_line_error(*run(capsys, "fly", "apollo99"), "apollo99", "apollo11")


def test_input_error_of_an_override_is_a_one_line_error(capsys, fake_api):
    assert_one_line_error(*run(capsys, "fly", "--set", "vehicle.colour=red"), "vehicle.colour")


def test_missing_scenario_file_is_a_one_line_error(capsys, fake_api, tmp_path):
    missing = tmp_path / "nowhere.toml"
    assert_one_line_error(*run(capsys, "fly", str(missing)), "nowhere.toml", "No such file")


def test_value_error_from_fly_is_a_one_line_error(capsys, fake_api, monkeypatch):
    def fly(scenario, progress=None):
        raise ValueError("targets: RBRTG_X = nan is not a number")

    monkeypatch.setattr(sys.modules["apollo_descent.api"], "fly", fly)
    assert_one_line_error(*run(capsys, "fly"), "RBRTG_X")


# -- output -------------------------------------------------------------------------------------------


def test_json_prints_exactly_the_summary(capsys, fake_api):
    status, out, _ = run(capsys, "fly", "--json")
    assert status == 0
    assert out == json.dumps(fake_api.result.summary) + "\n"
    summary = json.loads(out)
    assert set(summary) == SUMMARY_KEYS
    assert set(summary["touchdown"]) == set(TOUCHDOWN_FIELDS)
    assert all(set(e) == set(EVENT_FIELDS) for e in summary["events"])


def test_json_with_out_keeps_stdout_clean(capsys, fake_api, tmp_path):
    status, out, err = run(capsys, "fly", "--json", "--out", str(tmp_path / "run"))
    assert status == 0
    assert json.loads(out) == fake_api.result.summary
    assert f"wrote {len(ALL_FILES)} files" in err


def test_human_report(capsys, fake_api):
    status, out, err = run(capsys, "fly")
    assert status == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].startswith("apollo-descent") and "scenario apollo11" in lines[0]
    assert "constant set r695 (the values R-695 states)" in lines[0]  # Result.info wins over the scenario
    for name in ("ignition", "throttle_recovery", "P64", "P66", "touchdown"):
        assert any(line.strip().startswith(name) for line in lines), name
    assert "altitude" in out and "m [ft]" in out and "m/s [ft/s]" in out
    assert "no program alarms" in out
    assert "Touchdown (truth): landed" in out
    assert "-1.27  m/s  [-4.17 ft/s]" in out
    assert "5.6  m    [18 ft]" in out
    assert "propellant used" in out and "propellant remaining" in out
    assert "files: none written" in out
    # the event table is aligned: the last column is right-aligned, so all its rows end together
    start = lines.index(next(line for line in lines if line.strip().startswith("event")))
    table = lines[start:start + 2 + len(fake_api.result.events)]
    assert len({len(line) for line in table}) == 1, "\n".join(table)


def test_human_report_shows_nan_as_n_a_and_lists_alarms(capsys, fake_api):
    fake_api.result.touchdown["tilt_deg"] = float("nan")
    fake_api.result.events[2]["range_to_site_m"] = float("nan")
    fake_api.result.alarms.append({"code": "1406", "t": 120.0})
    status, out, _ = run(capsys, "fly")
    assert status == 0
    assert "nan" not in out.lower()
    assert "tilt from vertical      n/a" in out
    assert "Program alarms" in out and "no program alarms" not in out
    assert any(line.split() == ["1406", "120.0"] for line in out.splitlines())
    json_status, json_out, _ = run(capsys, "fly", "--json")
    assert json.loads(json_out)["touchdown"]["tilt_deg"] is None


def test_constant_set_name_from_result_info_or_scenario():
    result = fake_result()
    assert cli._constant_set_name(FakeScenario(), result) == "r695"
    result.info = {}
    assert cli._constant_set_name(FakeScenario(), result) == "luminary099"
    assert cli._constant_set_name(object(), result) == "n/a"


def test_out_writes_all_files(capsys, fake_api, tmp_path):
    outdir = tmp_path / "runs" / "a11"
    status, out, _ = run(capsys, "fly", "--out", str(outdir))
    assert status == 0
    assert {p.name for p in outdir.iterdir()} == ALL_FILES
    assert f"files: {len(ALL_FILES)} written to {outdir}" in out
    history = pd.read_parquet(outdir / "history.parquet")
    assert list(history.columns) == list(HISTORY_COLUMNS)
    assert len(history) == len(fake_api.result.history_arrays["t"])
    csv = pd.read_csv(outdir / "history.csv")
    assert list(csv.columns) == list(HISTORY_COLUMNS) and len(csv) == len(history)
    assert json.loads((outdir / "summary.json").read_text()) == fake_api.result.summary
    for name in PLOT_FILES:
        assert (outdir / name).read_bytes()[:8] == PNG_SIGNATURE


# -- compile notice -------------------------------------------------------------------------------


def test_compile_notice_when_cache_is_cold(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr("apollo_descent.jit._cache_dir", tmp_path / "cache")
    monkeypatch.setattr("apollo_descent.jit.NOJIT", False)
    assert jit.announce_compile(sys.stderr) is True  # no cache directory at all
    cache = tmp_path / "cache" / "apollo_descent" / "sim"
    cache.mkdir(parents=True)
    (cache / "vec.unit-45.py311.nbi").write_bytes(b"")
    assert jit.announce_compile(sys.stderr) is True  # index files, but not of the loop: still cold
    assert capsys.readouterr().err == 2 * (jit.COMPILE_MESSAGE + "\n")
    (cache / "loop.fly-120.py311.nbi").write_bytes(b"")
    assert jit.announce_compile(sys.stderr) is False
    assert capsys.readouterr().err == ""


def test_no_compile_notice_without_jit(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr("apollo_descent.jit._cache_dir", tmp_path)
    monkeypatch.setattr("apollo_descent.jit.NOJIT", True)
    assert jit.announce_compile(sys.stderr) is False
    assert capsys.readouterr().err == ""


# -- the real thing (needs apollo_descent.api; compiles and flies) -------------------------------------


def _cli(*argv, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "apollo_descent.cli", *argv], capture_output=True, text=True, cwd=cwd,
        timeout=600,
    )


def test_real_unknown_scenario_is_a_one_line_error():
    pytest.importorskip("apollo_descent.api")
    proc = _cli("fly", "no_such_scenario")
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith("apollo-descent: error: ") and proc.stderr.count("\n") == 1
    assert "no_such_scenario" in proc.stderr


@pytest.mark.slow
def test_real_fly_apollo11_json():
    pytest.importorskip("apollo_descent.api")
    proc = _cli("fly", "apollo11", "--json")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("\n") == 1
    summary = json.loads(proc.stdout)
    assert set(summary) == SUMMARY_KEYS
    assert set(summary["touchdown"]) == set(TOUCHDOWN_FIELDS)
    assert all(set(e) == set(EVENT_FIELDS) for e in summary["events"])
    assert summary["scenario"] == "apollo11"
    assert summary["outcome"] == "landed"


@pytest.mark.slow
def test_real_fly_out_writes_all_files(tmp_path):
    pytest.importorskip("apollo_descent.api")
    outdir = tmp_path / "a11"
    proc = _cli("fly", "apollo11", "--out", str(outdir))
    assert proc.returncode == 0, proc.stderr
    assert {p.name for p in outdir.iterdir()} == ALL_FILES
    for name in PLOT_FILES:
        assert (outdir / name).stat().st_size > 20_000
    assert set(pd.read_parquet(outdir / "history.parquet").columns) == set(HISTORY_COLUMNS)
    assert "Touchdown (truth): landed" in proc.stdout


def test_compile_notice_waits_for_the_first_flight(monkeypatch, tmp_path, capsys):
    """The notice is given once, when a flight is about to start; a bad input checked before any
    flight stays a one-line error even with a cold cache."""
    monkeypatch.setattr("apollo_descent.jit._cache_dir", tmp_path / "cold")
    monkeypatch.setattr("apollo_descent.jit.NOJIT", False)
    jit.announce_compile_before_first_flight(sys.stderr)
    assert capsys.readouterr().err == ""
    jit.before_flight()
    jit.before_flight()
    assert capsys.readouterr().err == jit.COMPILE_MESSAGE + "\n"
    for argv in (["montecarlo", "--runs", "0", "--out", str(tmp_path / "mc")],
                 ["target", "r695", "--set", "nosuch.key=1"],
                 ["study", "gains", "--period-ratio", "0.3"]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("apollo-descent: error: ") and err.count("\n") == 1, (argv, err)
    jit.before_flight()  # main() leaves no notice pending behind it
    assert capsys.readouterr().err == ""
