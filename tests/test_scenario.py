"""Scenario files: validation with one-line errors naming field, value and what is allowed."""

from __future__ import annotations

import math

import pytest

from apollo_descent.errors import InputError
from apollo_descent.lgc.constants import LUMINARY099, R695
from apollo_descent.sim.scenario import builtin_names, load_scenario, parse_override
from apollo_descent.units import parse_quantity


def test_builtins_load():
    assert {"apollo11", "r695"} <= set(builtin_names())
    a11 = load_scenario("apollo11")
    assert a11.K == LUMINARY099 and a11.constants_name == "luminary099"
    assert a11["vehicle.mass"] == 15100.0
    assert a11["site.radius"] == 1735418.0
    assert a11["targets.braking_RTG"] == [52.375, 0.0, -3254.81]
    assert a11["ignition.K_V"] == -410.0
    r = load_scenario("r695")
    assert r.K.HIGHCRIT == R695.HIGHCRIT == 65.0
    assert r.K.DELTTFAP == -120.0  # TAPI - TBRF of the computed targets (the set default)
    assert r["targets.set"] == "custom"
    assert r["vehicle.engine_lag"] == pytest.approx(0.08)  # default = THROTLAG of the set


def test_units():
    assert parse_quantity("30000 ft", "length") == pytest.approx(9144.0)
    assert parse_quantity("0.5 deg", "angle") == pytest.approx(math.radians(0.5))
    assert parse_quantity(12, "length") == 12.0
    with pytest.raises(ValueError, match="allowed units"):
        parse_quantity("3 kg", "length")
    with pytest.raises(ValueError):
        parse_quantity("fast", "speed")


def test_overrides_with_units():
    sc = load_scenario("apollo11", ["vehicle.mass=15000 kg", "orbit.perilune_altitude='50000 ft'",
                                   "constants=r695", "crew.p66_takeover={altitude = 150}"])
    assert sc["vehicle.mass"] == 15000.0
    assert sc["orbit.perilune_altitude"] == pytest.approx(15240.0)
    assert sc.K.HIGHCRIT == 65.0
    assert sc["crew.p66_takeover"] == ("altitude", 150.0)
    assert parse_override("a.b=[1, 2]") == (["a", "b"], [1, 2])


@pytest.mark.parametrize(
    "override, fragment",
    [
        ("vehicle.mass=15 t", "vehicle.mass"),
        ("vehicle.mass=-5", "vehicle.mass"),
        ("vehicle.masss=15000", "vehicle.masss: unknown key; allowed:"),
        ("constants=luminary131", "constants: 'luminary131' is not a constant set; allowed: r695, luminary099"),
        ("orbit.perilune_altitude=2 km", "orbit.perilune_altitude"),
        ("vehicle.trim_offset=['7 deg', 0]", "trim_offset[0]"),
        ("crew.redesignations=[{after_p64 = 5, az = 1.5}]", "crew.redesignations[0].az"),
        ("crew.rod_clicks=[{clicks = 1}]", "needs exactly one trigger"),
        ("targets.set=apollo12", "targets.set"),
        ("constants_override.HIGHCRITT=60", "constants_override.HIGHCRITT: unknown constant"),
        ("sim.substep=0.03", "sim.substep"),
        ("bogus.key=1", "unknown section or key 'bogus'"),
    ],
)
def test_bad_input_is_one_clear_line(override, fragment):
    with pytest.raises(InputError) as e:
        load_scenario("apollo11", [override])
    msg = str(e.value)
    assert fragment in msg
    assert "\n" not in msg


def test_bad_files(tmp_path):
    with pytest.raises(InputError, match="neither a built-in scenario"):
        load_scenario(str(tmp_path / "missing.toml"))
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[vehicle\nmass = 1\n")
    with pytest.raises(InputError, match="not valid TOML"):
        load_scenario(str(bad))
    with pytest.raises(InputError, match="KEY=VALUE"):
        load_scenario("apollo11", ["vehicle.mass"])


def test_custom_targets_need_all_fields(tmp_path):
    f = tmp_path / "t.toml"
    f.write_text("constants = 'r695'\n[targets]\nset = 'custom'\nbraking_RTG = [0, 0, -3000]\n")
    with pytest.raises(InputError, match="targets.braking_VTG: missing"):
        load_scenario(str(f))


def test_scenario_file_roundtrip(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text(
        "name = 'mine'\nconstants = 'luminary099'\n"
        "[site]\nterrain = [['-10 km', '0 m'], ['-2 km', '-50 m'], ['0 m', '0 m']]\n"
        "[crew]\nredesignations = [{after_p64 = '30 s', az = -1, el = 2}]\n"
    )
    sc = load_scenario(str(f))
    assert sc.name == "mine"
    assert sc["site.terrain"] == [(-10000.0, 0.0), (-2000.0, -50.0), (0.0, 0.0)]
    assert sc["crew.redesignations"] == [(("after_p64", 30.0), -1, 2)]
    f.write_text("[site]\nterrain = [['0 m', '0 m'], ['-2 km', '-50 m']]\n")
    with pytest.raises(InputError, match="must increase"):
        load_scenario(str(f))
