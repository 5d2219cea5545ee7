"""Malformed input across every command: each case must give exactly one line on stderr, exit
status 2, no traceback, nothing on stdout, and name the option or the file at fault.

The commands run in-process (``cli.main`` with capsys) and every case is refused before any flight,
so the table runs in seconds. ``{tmp}`` in a case is the folder of the bad files built below.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from apollo_descent import cli

BINARY = b"\x89PNG\r\n\x1a\n\x00\xff\xfe\xfd garbage \x00\x01"

# -- bad files --------------------------------------------------------------------------------------

SCENARIOS = {  # file name -> TOML text (each one bad in one place)
    "syntax.toml": "[vehicle\nmass = 1\n",
    "empty.toml": "",
    "comment_only.toml": "# nothing but a comment\n",
    "unknown_section.toml": "[vehicel]\nmass = 15000.0\n",
    "unknown_key.toml": "[vehicle]\nmas = 15000.0\n",
    "mass_units.toml": '[vehicle]\nmass = "15 t"\n',
    "mass_range.toml": "[vehicle]\nmass = 50000.0\n",
    "mass_bool.toml": "[vehicle]\nmass = true\n",
    "mass_nan.toml": "[vehicle]\nmass = nan\n",
    "mass_inf.toml": "[vehicle]\nmass = inf\n",
    "attitude_gain.toml": "[vehicle]\nattitude_gain = -1.0\n",
    "seed_big.toml": "[sim]\nseed = 4294967296\n",
    "seed_huge.toml": "[sim]\nseed = 9223372036854775807\n",
    "seed_negative.toml": "[sim]\nseed = -1\n",
    "seed_float.toml": "[sim]\nseed = 1.5\n",
    "guidmode.toml": "[constants_override]\nGUIDMODE_APPR = 7.0\n",
    "tcrit.toml": "[constants_override]\nTCRIT_BRAK = 0.5\n",
    "constant_unknown.toml": "[constants_override]\nLEADTIM = 2.0\n",
    "constant_string.toml": '[constants_override]\nLEADTIME = "2 s"\n',
    "constants_set.toml": 'constants = "luminary100"\n',
    "section_not_table.toml": 'vehicle = "heavy"\n',
    "trim_len.toml": "[vehicle]\ntrim_offset = [0.0]\n",
    "terrain_order.toml": "[site]\nterrain = [[0.0, 1.0], [-10.0, 2.0]]\n",
    "redesignation_key.toml": "[crew]\nredesignations = [{time = 10.0, azz = 1}]\n",
    "rod_zero.toml": "[crew]\nrod_clicks = [{time = 10.0, clicks = 0}]\n",
    "substep.toml": "[sim]\nsubstep = 0.03\n",
    "perilune.toml": '[orbit]\nperilune_altitude = "1 km"\n',
    "radar_dust.toml": "[radar]\ndust_probability = 2.0\n",
    "targets_set.toml": '[targets]\nset = "apollo12"\n',
    "errors_at.toml": '[navigation]\nerrors_at = "p64"\n',
}
SPECS = {  # dispersion specs
    "spec_sigma_inf.toml": '[[disperse]]\nkey = "vehicle.mass"\ndist = "normal"\nsigma = inf\n',
    "spec_mean_nan.toml": '[[disperse]]\nkey = "vehicle.mass"\ndist = "normal"\nsigma = 10.0\nmean = nan\n',
    "spec_low_inf.toml": '[[disperse]]\nkey = "vehicle.mass"\ndist = "uniform"\nlow = -inf\nhigh = 15200.0\n',
    "spec_sigma_huge.toml": '[[disperse]]\nkey = "vehicle.mass"\ndist = "normal"\nsigma = 1e300\n',
    "spec_bounds_far.toml": '[[disperse]]\nkey = "vehicle.mass"\ndist = "uniform"\nlow = 1000.0\nhigh = 1e7\n',
    "spec_mean_out.toml": '[[disperse]]\nkey = "vehicle.mass"\ndist = "normal"\nsigma = 10.0\nmean = 40000.0\n',
    "spec_choice_nan.toml": '[[disperse]]\nkey = "vehicle.mass"\ndist = "choice"\nvalues = [nan, 15000.0]\n',
    "spec_choice_word.toml": '[[disperse]]\nkey = "radar.enabled"\ndist = "choice"\nvalues = [true, "maybe"]\n',
    "spec_weights.toml": '[[disperse]]\nkey = "vehicle.mass"\ndist = "choice"\nvalues = [15000.0, 15100.0]\n'
                         'weights = [1.0, nan]\n',
    "spec_dist.toml": '[[disperse]]\nkey = "vehicle.mass"\ndist = "gauss"\nsigma = 1.0\n',
    "spec_key.toml": '[[disperse]]\nkey = "vehicle.weight"\nsigma = 1.0\n',
    "spec_field.toml": '[[disperse]]\nkey = "vehicle.mass"\nsigma = 1.0\nspread = 2.0\n',
    "spec_sigma_neg.toml": '[[disperse]]\nkey = "vehicle.mass"\nsigma = -1.0\n',
    "spec_vector.toml": '[[disperse]]\nkey = "navigation.pipa_bias"\nsigma = 1e-5\n',
    "spec_group.toml": 'groups = ["imu", "weather"]\n',
    "spec_scale.toml": 'groups = ["imu"]\nscale = 11.0\n',
    "spec_nothing.toml": 'description = "nothing"\n',
    "spec_top.toml": 'disperse_these = 1\n',
    "spec_units.toml": '[[disperse]]\nkey = "vehicle.mass"\nsigma = "10 m"\n',
    "spec_syntax.toml": '[[disperse]\n',
}
CONSTRAINTS = {
    "c_unknown.toml": 'scenario = "r695"\n[landing]\nx = 1\n',
    "c_braking_key.toml": "[braking]\nTBRFF = -60.0\n",
    "c_braking_range.toml": "[braking]\nTBRF = 10.0\n",
    "c_braking_pitch.toml": '[braking]\nterminal_pitch = "95 deg"\n',
    "c_braking_units.toml": '[braking]\nTBRF = "60 m"\n',
    "c_braking_int.toml": "[braking]\nmax_simulations = 0\n",
    "c_approach_key.toml": "[approach]\nRAPMG = 150.0\n",
    "c_approach_range.toml": "[approach]\nTAPF = 5.0\n",
    "c_approach_nan.toml": "[approach]\nGM = nan\n",
    "c_sweep_key.toml": "[sweep]\nTAPX = -70.0\n",
    "c_sweep_units.toml": '[sweep]\nTAPM = "70 kg"\n',
    "c_scenario_type.toml": "scenario = 5\n",
    "c_empty.toml": "",
    "c_syntax.toml": "[braking\n",
}
TARGETS = {
    "t_unknown.toml": "[targetz]\nbraking_RTG = [0.0, 0.0, 0.0]\n",
    "t_none.toml": "[constants_override]\nLEADTIME = 2.0\n",
    "t_bad_value.toml": '[targets]\nbraking_RTG = "far"\n',
    "t_syntax.toml": "[targets\n",
    "t_not_table.toml": 'targets = "apollo11"\n',
}
RESULTS = {  # result.json variants for report and replay
    "res_empty_obj": {},
    "res_list": [1, 2, 3],
    "res_events_oops": {"scenario": "x", "outcome": "landed", "events": "oops", "touchdown": {}, "alarms": [],
                        "propellant_used_kg": 1.0, "meta": {"scenario_raw": {"name": "x"}}},
    "res_prop_string": {"scenario": "x", "outcome": "landed", "events": [], "touchdown": {}, "alarms": [],
                        "propellant_used_kg": "lots", "meta": {"scenario_raw": {"name": "x"}}},
    "res_outcome_int": {"scenario": "x", "outcome": 3, "events": [], "touchdown": {}, "alarms": [],
                        "propellant_used_kg": 1.0, "meta": {"scenario_raw": {"name": "x"}}},
    "res_event_no_name": {"scenario": "x", "outcome": "landed", "events": [{"t": 1.0}], "touchdown": {},
                          "alarms": [], "propellant_used_kg": 1.0, "meta": {"scenario_raw": {"name": "x"}}},
    "res_bad_scenario": {"scenario": "x", "outcome": "landed", "events": [], "touchdown": {}, "alarms": [],
                         "propellant_used_kg": 1.0, "meta": {"scenario_raw": {"vehicle": {"mass": -5.0}}}},
    "res_alarms_oops": {"scenario": "x", "outcome": "landed", "events": [], "touchdown": {}, "alarms": ["x"],
                        "propellant_used_kg": 1.0, "meta": {"scenario_raw": {"name": "x"}}},
}
MANIFEST_OK = {"package": "apollo-descent", "scenario": {"name": "x"}, "scenario_source": "x", "spec": {},
               "spec_source": "y", "seed": 0, "runs": 5}
CAMPAIGNS = {  # directory -> (manifest text or bytes, {part file name: bytes})
    "mc_list": (json.dumps([1, 2]), {}),
    "mc_empty_obj": ("{}", {}),
    "mc_binary": (BINARY, {}),
    "mc_runs_string": (json.dumps({**MANIFEST_OK, "runs": "five"}), {}),
    "mc_no_parts": (json.dumps(MANIFEST_OK), {}),
    "mc_garbage_part": (json.dumps(MANIFEST_OK), {"part-000000-000004.parquet": BINARY}),
}


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    for name, text in {**SCENARIOS, **SPECS, **CONSTRAINTS, **TARGETS}.items():
        (d / name).write_text(text, encoding="utf-8")
    (d / "binary.toml").write_bytes(BINARY)
    (d / "latin1.toml").write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    (d / "a_directory.toml").mkdir()
    (d / "full").mkdir()
    (d / "full" / "keep.txt").write_text("the user's file")
    (d / "a_file").write_text("not a directory")
    (d / "empty_dir").mkdir()
    for name, data in RESULTS.items():
        (d / name).mkdir()
        (d / name / "result.json").write_text(json.dumps(data), encoding="utf-8")
    (d / "res_binary").mkdir()
    (d / "res_binary" / "result.json").write_bytes(BINARY)
    (d / "res_syntax").mkdir()
    (d / "res_syntax" / "result.json").write_text("{not json", encoding="utf-8")
    ok = {"scenario": "x", "outcome": "landed", "events": [{"name": "ignition", "t": 0.0}], "touchdown": {},
          "alarms": [], "propellant_used_kg": 1.0, "meta": {"scenario_raw": {"name": "x"}}}
    (d / "res_no_history").mkdir()
    (d / "res_no_history" / "result.json").write_text(json.dumps(ok), encoding="utf-8")
    (d / "res_bad_history").mkdir()
    (d / "res_bad_history" / "result.json").write_text(json.dumps(ok), encoding="utf-8")
    (d / "res_bad_history" / "history.parquet").write_bytes(BINARY)
    (d / "has_report").mkdir()
    (d / "has_report" / "report.html").write_text("<p>mine</p>")
    for name, (manifest, parts) in CAMPAIGNS.items():
        (d / name).mkdir()
        m = d / name / "manifest.json"
        m.write_bytes(manifest) if isinstance(manifest, bytes) else m.write_text(manifest, encoding="utf-8")
        for part, data in parts.items():
            (d / name / "runs").mkdir(exist_ok=True)
            (d / name / "runs" / part).write_bytes(data)
    # a part file of another schema: a valid Parquet file without the campaign's columns
    import pandas as pd

    (d / "mc_other_schema").mkdir()
    (d / "mc_other_schema" / "manifest.json").write_text(json.dumps(MANIFEST_OK), encoding="utf-8")
    (d / "mc_other_schema" / "runs").mkdir()
    pd.DataFrame({"x": [1, 2]}).to_parquet(d / "mc_other_schema" / "runs" / "part-000000-000001.parquet")
    (d / "exists.toml").write_text("# the user's file\n")
    return d


# -- the table: (argv, what the message must name) ---------------------------------------------------

CASES: list[tuple[list[str], str]] = []


def case(fragment: str, *argv: str) -> None:
    CASES.append((list(argv), fragment))


# top level
case("choose a command")
case("nosuch", "nosuch")
case("--warp", "fly", "--warp", "3")
# fly: scenario files
case("nosuch_scenario", "fly", "nosuch_scenario")
case("missing.toml", "fly", "{tmp}/missing.toml")
case("binary.toml", "fly", "{tmp}/binary.toml")
case("latin1.toml", "fly", "{tmp}/latin1.toml")
case("a_directory.toml", "fly", "{tmp}/a_directory.toml")
for name, frag in (("syntax.toml", "syntax.toml"), ("empty.toml", "empty.toml"),
                   ("comment_only.toml", "comment_only.toml"), ("unknown_section.toml", "vehicel"),
                   ("unknown_key.toml", "vehicle.mas"), ("mass_units.toml", "vehicle.mass"),
                   ("mass_range.toml", "vehicle.mass"), ("mass_bool.toml", "vehicle.mass"),
                   ("mass_nan.toml", "vehicle.mass"), ("mass_inf.toml", "vehicle.mass"),
                   ("attitude_gain.toml", "vehicle.attitude_gain"), ("seed_big.toml", "sim.seed"),
                   ("seed_huge.toml", "sim.seed"), ("seed_negative.toml", "sim.seed"), ("seed_float.toml", "sim.seed"),
                   ("guidmode.toml", "GUIDMODE_APPR"), ("tcrit.toml", "TCRIT_BRAK"),
                   ("constant_unknown.toml", "LEADTIM"), ("constant_string.toml", "LEADTIME"),
                   ("constants_set.toml", "constants"), ("section_not_table.toml", "vehicle"),
                   ("trim_len.toml", "vehicle.trim_offset"), ("terrain_order.toml", "site.terrain"),
                   ("redesignation_key.toml", "crew.redesignations"), ("rod_zero.toml", "crew.rod_clicks"),
                   ("substep.toml", "sim.substep"), ("perilune.toml", "orbit.perilune_altitude"),
                   ("radar_dust.toml", "radar.dust_probability"), ("targets_set.toml", "targets.set"),
                   ("errors_at.toml", "navigation.errors_at")):
    case(frag, "fly", f"{{tmp}}/{name}")
# fly: --set
for bad in ("vehicle.mass", "=15100", "vehicle.mass=", "a b=1", "x..y=2"):
    case("--set", "fly", "--set", bad)
for kv, frag in (("vehicle.mass=1", "vehicle.mass"), ("vehicle.mass=15 t", "vehicle.mass"),
                 ("vehicle.nosuch=1", "vehicle.nosuch"), ("nosuch.key=1", "nosuch"),
                 ("sim.seed=4294967296", "sim.seed"),
                 ("vehicle.attitude_gain=-1", "vehicle.attitude_gain"),
                 ("constants_override.GUIDMODE_APPR=7", "GUIDMODE_APPR"), ("vehicle.mass.x=1", "vehicle.mass"),
                 ("sim.seed=-3", "sim.seed"), ("radar.enabled=maybe", "radar.enabled")):
    case(frag, "fly", "--set", kv)
# fly: --targets
case("--targets", "fly", "--targets", "{tmp}/missing.toml")
case("--targets", "fly", "--targets", "{tmp}/binary.toml")
for name in TARGETS:
    case("--targets", "fly", "--targets", f"{{tmp}}/{name}")
# fly: outputs and option combinations
case("--out", "fly", "--out", "{tmp}/a_file")
case("--out", "fly", "--out", "{tmp}/full")
case("--report", "fly", "--report")
case("--speed", "fly", "--speed", "5")
case("--pilot", "fly", "--pilot")
case("--from", "fly", "--from", "100")
case("--json", "fly", "--live", "--json")
case("--speed", "fly", "--live", "--speed", "0")
case("--speed", "fly", "--live", "--speed", "nan")
case("--speed", "fly", "--live", "--speed", "fast")
case("--from", "fly", "--live", "--from", "5000")
case("--run", "fly", "--run", "3")
case("--from-campaign", "fly", "--from-campaign", "{tmp}/mc_no_parts")
case("--from-campaign", "fly", "--from-campaign", "{tmp}/mc_no_parts", "--run", "1", "--set", "vehicle.mass=1")
case("--run", "fly", "--from-campaign", "{tmp}/mc_no_parts", "--run", "99")
case("--run", "fly", "--from-campaign", "{tmp}/mc_no_parts", "--run", "x")
case("manifest.json", "fly", "--from-campaign", "{tmp}/mc_empty_obj", "--run", "0")
case("manifest.json", "fly", "--from-campaign", "{tmp}/mc_list", "--run", "0")
case("manifest.json", "fly", "--from-campaign", "{tmp}/mc_binary", "--run", "0")
case("empty_dir", "fly", "--from-campaign", "{tmp}/empty_dir", "--run", "0")
# montecarlo: options
for argv, frag in ((["--runs", "0"], "--runs"), (["--runs", "-5"], "--runs"), (["--runs", "99999999999"], "--runs"),
                   (["--runs", "ten"], "--runs"), (["--seed", "-1"], "--seed"), (["--seed", "1.5"], "--seed"),
                   (["--workers", "0"], "--workers"), (["--batch", "0"], "--batch"), (["--batch", "20000"], "--batch"),
                   (["--scheduler", "localhost:8786"], "--scheduler"), (["--json"], "--json"),
                   (["--plots", "{tmp}/p"], "--plots"), (["--set", "vehicle.mass=1"], "vehicle.mass"),
                   (["--spec", "nosuch"], "--spec"), (["--spec", "{tmp}/binary.toml"], "binary.toml"),
                   (["--spec", "{tmp}/missing.toml"], "--spec")):
    case(frag, "montecarlo", *argv, "--out", "{tmp}/mc_new")
case("--out", "montecarlo", "--runs", "5")
case("--out", "montecarlo", "--out", "{tmp}/a_file")
case("--out", "montecarlo", "--out", "{tmp}/full")
case("--out", "montecarlo", "--out", "{tmp}/mc_no_parts")  # a campaign there, no --resume
case("--resume", "montecarlo", "--out", "{tmp}/mc_no_parts", "--resume")  # a different campaign
case("manifest.json", "montecarlo", "--out", "{tmp}/mc_list", "--resume")
case("extra", "montecarlo", "apollo11", "extra", "--out", "{tmp}/mc_new")
case("{tmp}/empty.toml", "montecarlo", "{tmp}/empty.toml", "--out", "{tmp}/mc_new")
for name, frag in (("spec_sigma_inf.toml", "sigma"), ("spec_mean_nan.toml", "mean"), ("spec_low_inf.toml", "low"),
                   ("spec_sigma_huge.toml", "vehicle.mass"), ("spec_bounds_far.toml", "vehicle.mass"),
                   ("spec_mean_out.toml", "vehicle.mass"), ("spec_choice_nan.toml", "values"),
                   ("spec_choice_word.toml", "radar.enabled"), ("spec_weights.toml", "weights"),
                   ("spec_dist.toml", "dist"), ("spec_key.toml", "vehicle.weight"), ("spec_field.toml", "spread"),
                   ("spec_sigma_neg.toml", "sigma"), ("spec_vector.toml", "pipa_bias"), ("spec_group.toml", "weather"),
                   ("spec_scale.toml", "scale"), ("spec_nothing.toml", "disperses nothing"),
                   ("spec_top.toml", "disperse_these"), ("spec_units.toml", "sigma"),
                   ("spec_syntax.toml", "spec_syntax.toml")):
    case(frag, "montecarlo", "--spec", f"{{tmp}}/{name}", "--out", "{tmp}/mc_new", "--runs", "5")
# montecarlo summary
case("DIR", "montecarlo", "summary")
case("mc_nowhere", "montecarlo", "summary", "{tmp}/mc_nowhere")
case("empty_dir", "montecarlo", "summary", "{tmp}/empty_dir")
case("--runs", "montecarlo", "summary", "{tmp}/mc_no_parts", "--runs", "5")
for name in ("mc_list", "mc_empty_obj", "mc_binary", "mc_runs_string"):
    case("manifest.json", "montecarlo", "summary", f"{{tmp}}/{name}")
case("mc_no_parts", "montecarlo", "summary", "{tmp}/mc_no_parts")
case("part-000000-000004.parquet", "montecarlo", "summary", "{tmp}/mc_garbage_part")
case("part-000000-000001.parquet", "montecarlo", "summary", "{tmp}/mc_other_schema")
case("part-000000-000001.parquet", "montecarlo", "summary", "{tmp}/mc_other_schema", "--json")
# report
case("nowhere", "report", "{tmp}/nowhere")
case("a_file", "report", "{tmp}/a_file")
case("empty_dir", "report", "{tmp}/empty_dir")
for name in ("res_empty_obj", "res_list", "res_events_oops", "res_prop_string", "res_outcome_int", "res_event_no_name",
             "res_alarms_oops", "res_binary", "res_syntax"):
    case(f"{name}/result.json", "report", f"{{tmp}}/{name}")
case("history.parquet", "report", "{tmp}/res_no_history")
case("history.parquet", "report", "{tmp}/res_bad_history")
case("report.html", "report", "{tmp}/has_report")
case("--out", "report", "{tmp}/res_no_history", "--out", "{tmp}/exists.toml")
case("--out", "report", "{tmp}/res_no_history", "--out", "{tmp}/full")
case("--out", "report", "{tmp}/res_no_history", "--out", "{tmp}/nowhere/r.html")
for name in ("mc_list", "mc_empty_obj", "mc_binary", "mc_no_parts", "mc_garbage_part", "mc_other_schema"):
    case(name, "report", f"{{tmp}}/{name}", "--out", f"{{tmp}}/{name}.html")
# replay
case("nowhere.json", "replay", "{tmp}/nowhere.json")
case("a_directory.toml", "replay", "{tmp}/a_directory.toml")
case("binary.toml", "replay", "{tmp}/binary.toml")
for name in ("res_empty_obj", "res_list", "res_events_oops", "res_prop_string", "res_outcome_int", "res_event_no_name",
             "res_binary", "res_syntax"):
    case(f"{name}/result.json", "replay", f"{{tmp}}/{name}/result.json")
case("vehicle.mass", "replay", "{tmp}/res_bad_scenario/result.json")
case("--out", "replay", "{tmp}/res_no_history/result.json", "--out", "{tmp}/full")
# target
case("nosuch", "target", "nosuch")
case("binary.toml", "target", "{tmp}/binary.toml")
case("a_directory.toml", "target", "{tmp}/a_directory.toml")
for name, frag in (("c_unknown.toml", "landing"), ("c_braking_key.toml", "braking.TBRFF"),
                   ("c_braking_range.toml", "braking.TBRF"), ("c_braking_pitch.toml", "braking.terminal_pitch"),
                   ("c_braking_units.toml", "braking.TBRF"), ("c_braking_int.toml", "braking.max_simulations"),
                   ("c_approach_key.toml", "approach.RAPMG"), ("c_approach_range.toml", "approach.TAPF"),
                   ("c_approach_nan.toml", "approach.GM"), ("c_sweep_key.toml", "constraints.sweep.TAPX"),
                   ("c_sweep_units.toml", "constraints.sweep.TAPM"), ("c_scenario_type.toml", "constraints.scenario"),
                   ("c_empty.toml", "c_empty.toml"), ("c_syntax.toml", "c_syntax.toml")):
    case(frag, "target", f"{{tmp}}/{name}")
case("nosuch_scenario", "target", "--scenario", "nosuch_scenario")
case("empty.toml", "target", "--scenario", "{tmp}/empty.toml")
case("'nosuch'", "target", "--set", "nosuch.key=1")
case("vehicle.mass", "target", "--set", "vehicle.mass=1")
for sweep in ("50:70", "a:b:c", "70:50:2", "10:30:2", "50:70:0", "20:85:0.5", "50:70:-1"):
    case("--sweep-pitch", "target", "--sweep-pitch", sweep)
case("--plot", "target", "--plot", "{tmp}/p.png")
case("--out", "target", "--out", "{tmp}/exists.toml")
case("--out", "target", "--out", "{tmp}/full")
case("--out", "target", "--sweep-pitch", "50:70:2", "--out", "{tmp}/new_targets.toml")
case("--plot", "target", "--sweep-pitch", "50:70:2", "--plot", "{tmp}/exists.toml")
# study
case("choose a study", "study")
case("--times", "study", "redesignation", "--times", "500")
case("--times", "study", "redesignation", "--times", "soon")
case("--times", "study", "redesignation", "--times", "nan")
case("--kr and --kv", "study", "redesignation", "--kr", "20")
case("P/T", "study", "redesignation", "--period-ratio", "0.5")
case("--zeta", "study", "redesignation", "--zeta", "inf")
case("--el", "study", "redesignation", "--el", "one")
case("--variants", "study", "redesignation", "--variants", "magic")
case("--out", "study", "redesignation", "--out", "{tmp}/full")
case("--out", "study", "gains", "--out", "{tmp}/a_file")
case("--no-redesignation", "study", "gains", "--redesignation", "0", "0", "30")
case("--redesignation", "study", "gains", "--redesignation", "0.5", "1", "30")
case("--redesignation", "study", "gains", "--redesignation", "1", "1", "500")
case("--period-ratio", "study", "gains", "--period-ratio", "0.3")
case("--criterion", "study", "gains", "--criterion", "best")
# optimal
case("--sets", "optimal", "--sets", "nonsense")
case("--sets", "optimal", "--sets", ",")
case("--nodes", "optimal", "--nodes", "5")
case("--nodes", "optimal", "--nodes", "many")
case("--plot", "optimal", "--plot", "{tmp}/full")
case("--plot", "optimal", "--plot", "{tmp}/a_file")
case("--terminal", "optimal", "--terminal", "p63")
case("nosuch_scenario", "optimal", "nosuch_scenario")
case("binary.toml", "optimal", "{tmp}/binary.toml")
case("vehicle.mass", "optimal", "{tmp}/mass_units.toml")
case("--set", "optimal", "--set", "novalue")
# radar-test, radar-sim
case("--nonlinearity", "radar-test", "--nonlinearity", "60")
case("--nonlinearity", "radar-test", "--nonlinearity", "nan")
case("--nonlinearity", "radar-test", "--nonlinearity", "lots")
case("--slope-error", "radar-test", "--slope-error", "-60")
case("--drift", "radar-test", "--drift", "1e12")
case("--sweeps", "radar-test", "--sweeps", "5")
case("--seed", "radar-test", "--seed", "-1")
case("--range", "radar-sim", "--range", "1")
case("--range", "radar-sim", "--range", "nan")
case("--velocity", "radar-sim", "--velocity", "nan", "0", "0")
case("--velocity", "radar-sim", "--velocity", "99999", "0", "0")
case("--velocity", "radar-sim", "--velocity", "1", "2")
case("--seed", "radar-sim", "--seed", "-2")
case("--plot", "radar-sim", "--plot", "{tmp}/a_file")
case("--plot", "radar-sim", "--plot", "{tmp}/full")
# new-scenario
case("new-scenario", "new-scenario", "{tmp}/exists.toml")
case("new-scenario", "new-scenario", "{tmp}/a_directory.toml")
case("new-scenario", "new-scenario", "{tmp}/nowhere/new.toml")
case("FILE", "new-scenario")


def test_the_table_is_large_and_covers_every_command():
    assert len(CASES) >= 150
    commands = {argv[0] for argv, _ in CASES if argv}
    assert commands >= {"fly", "montecarlo", "report", "replay", "target", "study", "optimal", "radar-test",
                        "radar-sim", "new-scenario"}
    assert sum(1 for argv, _ in CASES if argv[:2] == ["montecarlo", "summary"]) >= 8


@pytest.mark.parametrize(("argv", "fragment"), CASES, ids=[" ".join(a)[:60] for a, _ in CASES])
def test_bad_input_gives_one_line(argv, fragment, tmp, capsys, monkeypatch):
    monkeypatch.chdir(tmp)
    argv = [a.replace("{tmp}", str(tmp)) for a in argv]
    status = cli.main(argv)
    out, err = capsys.readouterr()
    assert status == 2, (status, out[-500:], err[-500:])
    assert "Traceback" not in err
    assert err.startswith("apollo-descent: error: "), err
    assert err.count("\n") == 1 and err.endswith("\n"), f"not one line: {err!r}"
    assert out == ""
    assert fragment.replace("{tmp}", str(tmp)) in err, err
    assert (tmp / "full" / "keep.txt").read_text() == "the user's file"  # nothing the user saved is touched


def test_bad_input_through_the_installed_command(tmp):
    """A few cases as the user meets them: the console script in a new process."""
    exe = [sys.executable, "-m", "apollo_descent.cli"]
    for argv, fragment in ((["fly", str(tmp / "binary.toml")], "binary.toml"),
                           (["montecarlo", "summary", str(tmp / "mc_list")], "manifest.json"),
                           (["montecarlo", "--scheduler", "nowhere", "--runs", "5", "--out", str(tmp / "mc_x")],
                            "--scheduler")):
        proc = subprocess.run([*exe, *argv], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2, proc.stderr
        assert proc.stdout == "" and proc.stderr.count("\n") == 1 and fragment in proc.stderr, proc.stderr
        assert "Traceback" not in proc.stderr


def test_a_locked_campaign_directory_is_refused(tmp_path, capsys):
    """While a campaign writes DIR (it holds DIR/.lock), a second one on DIR is one line, exit 2."""
    from apollo_descent import api
    from apollo_descent.campaign.dispersions import load_spec
    from apollo_descent.campaign.runner import MANIFEST, CampaignConfig, _campaign_lock

    raw, src = api.read_scenario_file("apollo11")
    sp = load_spec("apollo11")
    d = tmp_path / "mc"
    d.mkdir()
    (d / MANIFEST).write_text(json.dumps(CampaignConfig(raw, src, sp.raw, sp.source, 0, 5).manifest()))
    with _campaign_lock(d):
        status = cli.main(["montecarlo", "apollo11", "--runs", "5", "--out", str(d), "--resume"])
    out, err = capsys.readouterr()
    assert status == 2 and out == "" and err.count("\n") == 1
    assert "locked" in err and str(d) in err
    assert not (d / "runs").exists()  # nothing written by the refused campaign


def test_scheduler_without_dask_is_one_line_before_any_progress(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    status = cli.main(["montecarlo", "--scheduler", "tcp://10.0.0.5:8786", "--runs", "5", "--out",
                       str(tmp_path / "mc")])
    out, err = capsys.readouterr()
    assert status == 2 and out == "" and err.count("\n") == 1
    assert "--scheduler" in err and "pip install 'apollo-descent[cluster]'" in err
    assert not (tmp_path / "mc").exists()  # nothing written
