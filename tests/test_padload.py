"""The pad-load importer (ground/padload.py) and the [pad] scenario words (issue 18).

Decoded values are checked against the documents' own statements: the Apollo 11 load as tabulated
in docs/equations.md#apollo11-load and the Apollo 12-17 table of docs/equations.md#missions,
plus R-695 Eq 12's own relations between the starred terms. The loads are read from
../shared/rope/padloads/ (or $APOLLO_DESCENT_ROPE/padloads): when that folder exists these tests
run (and fail if the loads do not decode); only without it are they skipped.
"""

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from apollo_descent.errors import InputError
from apollo_descent.ground import padload as pl
from apollo_descent.sim.scenario import build_scenario, load_scenario

ROOT = Path(__file__).resolve().parent.parent
ROPE = Path(os.environ.get("APOLLO_DESCENT_ROPE", ROOT.parent / "shared" / "rope"))
PADS = ROPE / "padloads"
FT = 0.3048


def _load(mission):
    if not PADS.is_dir():
        pytest.skip(f"no pad loads at {PADS}")
    return pl.decode(pl.read_padload(PADS / f"{mission}-lgc-padload.txt"), pl.MISSION_PROGRAMS[mission])


def test_ones_complement_words():
    assert pl.ones(0o00000) == 0 and pl.ones(0o77777) == 0  # +0 and -0
    assert pl.ones(0o37777) == 16383 and pl.ones(0o40000) == -16383
    assert pl.ones(0o77743) == -28  # Apollo 11 LEADTIME word: -28 x 8 cs = -2.24 s
    with pytest.raises(ValueError):
        pl.ones(0o100000)


def test_apollo11_load_against_reference_values():
    d = _load("apollo11")
    si = {k: v.si for k, v in d.items()}
    assert pl.gethms(si["TLAND"]) == "102:47:11.05"
    assert si["RBRFGX"] == pytest.approx(52.375, abs=0.01) and si["RBRFGZ"] == pytest.approx(-3254.8, abs=0.1)
    assert si["VBRFGX"] == pytest.approx(-32.271, abs=1e-3) and si["VBRFGZ"] == pytest.approx(-0.3170, abs=1e-4)
    assert si["ABRFGX"] == pytest.approx(0.19022, abs=1e-5) and si["ABRFGZ"] == pytest.approx(-2.77502, abs=1e-5)
    assert si["JBRFG*"] == pytest.approx(-0.0057384, abs=1e-7)
    assert si["RAPFGX"] == pytest.approx(33.875, abs=1e-3) and si["RAPFGZ"] == pytest.approx(-8.1875, abs=1e-3)
    assert si["VAPFGX"] == pytest.approx(-1.5217, abs=1e-4) and si["AAPFGZ"] == pytest.approx(-0.15606, abs=1e-5)
    assert si["JAPFG*"] == pytest.approx(0.00055099, abs=1e-8)
    assert si["TCGFBRAK"] == 30.0 and si["TCGIBRAK"] == 900.0 and si["TCGIAPPR"] == 200.0
    assert si["VIGN"] == pytest.approx(1690.256, abs=1e-3)
    assert si["RIGNX"] == pytest.approx(-39782, abs=1) and si["RIGNZ"] == pytest.approx(-436656, abs=1)
    assert si["KIGNX"] == pytest.approx(-0.617631, abs=1e-6) and si["KIGNV"] == pytest.approx(-410.0, abs=1e-6)
    assert si["KIGNY"] == pytest.approx(-2.47703e-6, rel=1e-4)  # scenario.py APOLLO11_IGNITION
    assert round(d["LOWCRIT"].value) == 2124 and round(d["HIGHCRIT"].value) == 2348
    assert si["V2FGX"] == pytest.approx(-3.0 * FT, abs=1e-4) and si["TAUVERT"] == 10.0
    assert si["DELQFIX"] == pytest.approx(200 * FT, abs=0.05)
    assert math.degrees(si["LRALPHA"]) == pytest.approx(5.88, abs=0.01)
    assert math.degrees(si["LRBETA1"]) == pytest.approx(23.95, abs=0.01)
    assert si["LRVMAX"] == pytest.approx(2000 * FT, abs=0.3) and si["LRVF"] == pytest.approx(200 * FT, abs=0.05)
    assert si["LRWVX"] == pytest.approx(0.30, abs=1e-4) and si["LRWVFF"] == pytest.approx(0.10, abs=1e-4)
    assert si["RODSCALE"] == pytest.approx(FT, abs=1e-5) and si["TAUROD"] == 1.5
    assert d["LAG/TAU"].value == pytest.approx(0.41333, abs=1e-5)
    assert si["HIASCENT"] == 5024.0 and si["MASS"] == pytest.approx(15269.7, abs=0.05)
    assert si["LRHMAX"] == 15240.0 and si["LRWH"] == pytest.approx(0.35, abs=1e-4)
    assert (si["ZOOMTIME"], si["TENDBRAK"], si["TENDAPPR"]) == (26.0, 62.0, 12.0)
    assert si["DELTTFAP"] == -110.0 and si["LEADTIME"] == -2.24 and si["RPCRTIME"] == 62.0
    assert si["RPCRTQSW"] == -1.0
    lat, lon, r = pl.site_lat_long(d)
    assert (lat, lon) == pytest.approx((0.691395, 23.71689), abs=2e-6) and r == pytest.approx(1735418, abs=1)


# docs/equations.md#missions, column by column: (value, tolerance of its printed digits)
MISSIONS = {
    "apollo12": dict(RBRFGX=-1085.69, RBRFGZ=-4177.50, VBRFGX=-56.968, VBRFGZ=-30.095, ABRFGX=-0.13724,
                     ABRFGZ=-2.90020, JBRFG=-0.004494, RAPFGX=25.25, RAPFGZ=-6.125, VAPFGX=-0.0973,
                     VAPFGZ=0.0954, AAPFGX=0.09139, AAPFGZ=-0.12242, JAPFG=0.01149, VIGN=1691.98,
                     RIGNX=-40559, RIGNZ=-438268, KIGNX=-0.331, KIGNV=-438, DELQFIX=60.9, LRVMAX=609.4,
                     TAUROD=1.5, LAG=0.41333, DELTTFAP=-90, MASS=15388, RLS=1735719, lat=-2.9833, lon=-23.4000),
    "apollo14": dict(RBRFGX=-540.63, RBRFGZ=-4415.94, VBRFGX=-51.239, VBRFGZ=-23.657, ABRFGX=-0.19728,
                     ABRFGZ=-2.56470, JBRFG=0.002517, RAPFGX=28.94, RAPFGZ=-4.81, VAPFGX=0.6351, VAPFGZ=0.2529,
                     AAPFGX=0.16468, AAPFGZ=-0.07176, JAPFG=0.01374, VIGN=1690.56, RIGNX=-42777, RIGNZ=-446526,
                     KIGNX=-0.419, KIGNV=-470, DELQFIX=152.4, LRVMAX=761.7, TAUROD=1.5, LAG=0.23333,
                     TAUHZ=5, DELTTFAP=-90, MASS=15492, RLS=1736685, lat=-3.6719, lon=-17.4627),
}
A15 = dict(RBRFGX=-950.50, RBRFGZ=-3578.81, VBRFGX=-59.884, VBRFGZ=-50.829, ABRFGX=-0.21892, ABRFGZ=-2.53059,
           JBRFG=-0.004610, RAPFGX=48.31, RAPFGZ=-8.31, VAPFGX=-1.0773, VAPFGZ=0.0076, AAPFGX=0.02352,
           AAPFGZ=-0.17972, JAPFG=0.01316, KIGNX=-0.334, KIGNV=-498, DELQFIX=30.5, LRVMAX=761.7,
           TAUROD=1.5, LAG=0.23333, TAUHZ=5)
MISSIONS["apollo15"] = dict(A15, VIGN=1691.07, RIGNX=-49542, RIGNZ=-471563, DELTTFAP=-90, MASS=16644,
                            RLS=1734540, lat=26.0816, lon=3.6583)
MISSIONS["apollo16"] = dict(A15, VIGN=1689.65, RIGNX=-48630, RIGNZ=-471716, DELTTFAP=-70, MASS=16640,
                            RLS=1737830, lat=-9.0002, lon=15.5164)
MISSIONS["apollo17"] = dict(A15, VIGN=1689.48, RIGNX=-47593, RIGNZ=-469984, DELTTFAP=-70, MASS=16672,
                            RLS=1734484, lat=20.1639, lon=30.7495)
NAME = {"JBRFG": "JBRFG*", "JAPFG": "JAPFG*", "LAG": "LAG/TAU"}


def _digits_tol(x: float) -> float:
    """Half a unit of the last printed digit of x (as written in equations.md#missions), at least 1e-9."""
    s = repr(float(x)).rstrip("0").rstrip(".")
    dec = len(s.split(".")[1]) if "." in s else 0
    return 0.5 * 10.0 ** -dec + 1e-9


@pytest.mark.parametrize("mission", sorted(MISSIONS))
def test_mission_loads_against_missions_md(mission):
    d = _load(mission)
    lat, lon, r = pl.site_lat_long(d)
    for key, want in MISSIONS[mission].items():
        if key == "RLS":
            assert r == pytest.approx(want, abs=1.0), key
        elif key in ("lat", "lon"):
            # the pad RLS vs SP-4029's targeted site: same place to within 0.02 deg (600 m)
            assert (lat if key == "lat" else lon) == pytest.approx(want, abs=0.02), key
        else:
            got = d[NAME.get(key, key)]
            val = got.value if key == "LAG" else got.si
            assert val == pytest.approx(want, abs=_digits_tol(want)), (key, val, want)


TERRAIN = {  # docs/equations.md#missions: ABSC0..4 (ft), SLOPE0..4
    "apollo14": ([-238000, -57000, -49000, -11200, -5000], [-0.01105, -0.1088, 0.03704, -0.07903, -0.012]),
    "apollo15": ([-593000, -196000, -106000, -89400, -29200], [0.020968, 0, 0.186747, -0.214784, 0.0113014]),
    "apollo16": ([-692000, -524000, -234000, -164000, -100000], [0.09821, -0.00517, -0.06429, 0.015625, 0]),
    "apollo17": ([-205500, -57500, -44000, -29000, -16300], [0.003378, -0.340741, 0.133333, -0.207086, 0.01411]),
}


@pytest.mark.parametrize("mission", sorted(TERRAIN))
def test_terrain_model_words(mission):
    """ABSC at B18 m (16 m per bit), SLOPE at B6 (2^-8 per bit): within half a bit of equations.md#missions."""
    d = _load(mission)
    absc, slope = TERRAIN[mission]
    for i in range(5):
        assert d[f"ABSC{i}"].si == pytest.approx(absc[i] * FT, abs=8.0 + 0.5 * FT)
        assert d[f"SLOPE{i}"].si == pytest.approx(slope[i], abs=2.0 ** -9 + 1e-9)


@pytest.mark.parametrize("mission", ["apollo11", *sorted(MISSIONS)])
def test_starred_terms_are_eq12_coefficients(mission):
    """R-695 Eq 12 (independent of the missions table): VBRFG* = 18 VBRFG_Z, ABRFG* = 6 ABRFG_Z (and for P64)."""
    d = _load(mission)
    for ph in ("BR", "AP"):
        # VBRFG* is stored at B13 m/cs: 2^-15 m/cs = 0.003 m/s per bit
        assert d[f"V{ph}FG*"].si == pytest.approx(18 * d[f"V{ph}FGZ"].si, abs=4e-3)
        assert d[f"A{ph}FG*"].si == pytest.approx(6 * d[f"A{ph}FGZ"].si, abs=2e-4)


def test_bad_files(tmp_path):
    f = tmp_path / "bad.txt"
    f.write_text("LMPAD 2400 04322\nLMPAD 2401 9\n")
    with pytest.raises(InputError, match=r"line 2: .*not 'LMPAD"):
        pl.read_padload(f)
    with pytest.raises(InputError, match="cannot read"):
        pl.read_padload(tmp_path / "missing.txt")
    with pytest.raises(InputError, match="luminary116"):
        pl.decode({0o2400: 1}, "luminary999")


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "apollo_descent.cli", *args], capture_output=True, text=True)


def test_padload_command_writes_a_scenario_that_loads(tmp_path):
    if not PADS.is_dir():
        pytest.skip(f"no pad loads at {PADS}")
    out = tmp_path / "a15.toml"
    p = _cli("padload", str(PADS / "apollo15-lgc-padload.txt"), "--program", "luminary210", "--out", str(out))
    assert p.returncode == 0, p.stderr
    sc = load_scenario(str(out))
    assert sc.constants_name == "luminary210"
    assert sc["targets.braking_RTG"][2] == pytest.approx(-3578.81, abs=0.01)
    assert sc.K.DELQFIX == pytest.approx(30.5) and sc.K.LEADTIME == pytest.approx(2.24)
    assert sc["vehicle.mass_estimate_error"] == pytest.approx(16644.0 - sc["vehicle.mass"])
    assert sc["navigation.terrain_model"] is True and len(sc["navigation.terrain_absc"]) == 5
    assert sc["site.latitude"] == pytest.approx(math.radians(26.074), abs=1e-4)
    # nothing the user saved is overwritten without --force; a bad program is a one-line error
    again = _cli("padload", str(PADS / "apollo15-lgc-padload.txt"), "--program", "luminary210", "--out", str(out))
    assert again.returncode == 2 and "--force" in again.stderr and again.stderr.count("\n") == 1
    bad = _cli("padload", str(PADS / "apollo15-lgc-padload.txt"), "--program", "luminary999")
    assert bad.returncode == 2 and "luminary210" in bad.stderr and "Traceback" not in bad.stderr


# ---- [pad] words in their pad form: never silently with another meaning ----------------------------


def _sc(pad=None, **sections):
    raw = {"constants": "luminary210", **sections}
    if pad is not None:
        raw["pad"] = pad
    return build_scenario(raw)


def test_leadtime_forms():
    assert _sc({"LEADTIME": "-2.24 s"}).K.LEADTIME == pytest.approx(2.24)
    with pytest.raises(InputError, match="pad.LEADTIME.*stores LEADTIME negative"):
        _sc({"LEADTIME": "2.24 s"})
    with pytest.raises(InputError, match="constants_override.LEADTIME.*negative"):
        _sc(constants_override={"LEADTIME": -2.24})


def test_delttfap_must_start_p64_before_its_end():
    assert _sc({"DELTTFAP": "-70 s"}).K.DELTTFAP == -70.0
    with pytest.raises(InputError, match="DELTTFAP"):  # +90 s: P64's first guess past the target
        _sc({"DELTTFAP": "90 s"})
    with pytest.raises(InputError, match="DELTTFAP"):
        _sc(constants_override={"DELTTFAP": 90.0})


def test_lag_tau_mass_and_weights():
    sc = _sc({"LAG_TAU": 0.41333, "TAUROD": "1.5 s", "MASS": "16000 kg"}, vehicle={"mass": "15900 kg"})
    assert sc.K.LAGROD == pytest.approx(0.62, abs=1e-4)
    assert sc["vehicle.mass_estimate_error"] == pytest.approx(100.0)
    with pytest.raises(InputError, match="LAG/TAU as the pad stores it"):
        _sc({"LAG_TAU": 0.62 / 0.41333 * 1.0 + 0.5})
    assert _sc({"LRWVX": 0.25, "LRWVY": 0.25, "LRWVZ": 0.25}).K.LRWV == 0.25
    with pytest.raises(InputError, match="one weight for the X, Y and Z beams"):
        _sc({"LRWVX": 0.3, "LRWVY": 0.2})
    with pytest.raises(InputError, match="pad.NOSUCH: unknown pad word"):
        _sc({"NOSUCH": 1})
    with pytest.raises(InputError, match="pulses"):
        _sc({"LOWCRIT": 57.0})
    assert _sc({"LOWCRIT": 2124}).K.LOWCRIT == pytest.approx(57.0, abs=0.05)


def test_inactive_words_are_listed_and_site_angles_checked():
    sc = _sc({"HIASCENT": "4944 kg", "TLAND": "104:40:56.95"}, site={"latitude": "26.07 deg"})
    assert sc.values["pad"]["inactive"] == ["HIASCENT", "TLAND"]
    assert sc.values["pad"]["TLAND"] == pytest.approx(104 * 3600 + 40 * 60 + 56.95)
    with pytest.raises(InputError, match="site.latitude"):
        _sc(site={"latitude": "95 deg"})
    with pytest.raises(InputError, match="GET"):
        _sc({"TLAND": "104:70:00"})
