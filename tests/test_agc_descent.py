"""Luminary 099 at P63 keying, built from the apollo11 scenario (agc/descent.py, sim/agc_setup.py).

Checked against independent numbers: the flown pad load's own words (decoded TLAND and RLS as in
docs/equations.md#apollo11-load), the orbit of the uplinked state vector computed here by
Kepler's laws (V82), and the project's own ignition algorithm (lgc/ignition.py, R-695 Fig 11).
The ropes are test data in ../shared/rope/ (never in the repository); the rope tests fail, not
skip, whenever that folder exists.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from apollo_descent.agc import cpu
from apollo_descent.agc import descent as dsc

ROPES = (Path(__file__).resolve().parents[1] / ".." / "shared" / "rope").resolve()
ROPE = ROPES / "Luminary099.binsource"
PAD = ROPES / "padloads" / "apollo11-lgc-padload.txt"
NM = 1852.0
needs_rope = pytest.mark.skipif(not ROPES.is_dir(), reason=f"the flown ropes are not in {ROPES}")


# -- the emulator: MASK on an editing register ------------------------------------------------------

def test_mask_reads_cyr_without_editing_it():
    """TS CYR edits (cycles right); MASK CYR reads it without a further cycle (Luminary 099
    INTERPRETER, SHORTV: "MASK CYR # ... WITHOUT EDITING CYR"), CS CYR cycles it once more."""
    fixed = np.zeros(36 * 1024, dtype=np.int32)
    E, F, C, S, P, OUT, DL = cpu.new_state(fixed)
    cpu.power_on(E, C, S)
    S[cpu.INHINT] = 0
    prog = [0o30100,   # CA 0100      (0o32, the interpreter's CALLCODE)
            0o54020,   # TS CYR       -> CYR = 0o15
            0o30101,   # CA 0101      (0o77777)
            0o70020,   # MASK CYR     -> A = 0o15, CYR still 0o15
            0o54102,   # TS 0102
            0o40020,   # CS CYR       -> A = -0o15, CYR = 0o40006 (the read's rewrite edits)
            0o54103]   # TS 0103
    for i, w in enumerate(prog):
        F[2048 + 0o100 + i] = w
    E[0o100], E[0o101] = 0o32, 0o77777
    E[5] = 0o4100
    for _ in range(len(prog)):
        cpu.run(E, F, C, S, P, OUT, DL, 1)
    assert int(E[0o102]) == 0o15
    assert int(E[0o103]) == 0o77777 ^ 0o15
    assert int(E[0o20]) == 0o40006


# -- words and addresses --------------------------------------------------------------------------------

@pytest.mark.parametrize("x, scale", [(1735418.0, 27), (-1735418.0, 27), (16.9, 5), (-0.25, 0),
                                      (37003105.0, 28), (1e-6, 1)])
def test_double_precision_words_round_trip(x, scale):
    hi, lo = dsc.dp_words(x, scale)
    assert 0 <= hi <= 0o77777 and 0 <= lo <= 0o77777
    assert dsc.dp_value(hi, lo, scale) == pytest.approx(x, abs=2.0 ** (scale - 28))


def test_dp_words_reject_a_value_beyond_its_scale():
    with pytest.raises(ValueError):
        dsc.dp_words(2.0 ** 27, 27)


@needs_rope
def test_listing_addresses_agree_with_the_flown_pad_load_and_the_rope():
    from apollo_descent.agc.computer import find_failreg
    from apollo_descent.agc.rope import load_padload, load_rope

    pad = load_padload(PAD)
    # TLAND (2400) = 102:47:11.05 GET and |RLS| (2022) = 1 735 418 m: docs/equations.md#apollo11-load
    assert dsc.pad_tland(pad) == pytest.approx(102 * 3600 + 47 * 60 + 11.05, abs=0.005)
    assert np.linalg.norm(dsc.pad_rls(pad)) == pytest.approx(1735418.0, abs=1.0)
    addresses = {a for a, _ in pad}
    for a in (dsc.REFSMMAT, dsc.TETLEM, dsc.TLAND, dsc.RLS, dsc.FLAGWRD3, dsc.FLAGWRD8):
        assert a in addresses                      # the ground loaded these very words
    assert dict(pad)[dsc.TETLEM] == 0o37777          # "no LM state vector" until the uplink
    assert find_failreg(load_rope(ROPE)) == dsc.FAILREG   # found by pattern in the rope


# -- the uplink ------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def p63():
    """The apollo11 scenario's computer at keying, then V37E63E until the ignition algorithm's N61."""
    if not ROPES.is_dir():
        pytest.skip(f"the flown ropes are not in {ROPES}")
    from apollo_descent import api
    from apollo_descent.sim.agc_setup import p63_computer

    sc = api.load_scenario("apollo11")
    c, info = p63_computer(sc, ROPE, PAD)
    face, tig, took = dsc.p63_ignition(c, info["clock0"], max_s=90.0)
    return sc, c, info, face, tig, took


def _dry_mass(sc):
    """Ignition mass less the usable DPS propellant (the scenario's vehicle table)."""
    v = sc.values["vehicle"]
    return v["mass"] - v["propellant"]


def _kepler_apsides(R, V, mu=4.902778e12):
    r, v = np.linalg.norm(R), np.linalg.norm(V)
    a = 1.0 / (2.0 / r - v * v / mu)
    h = np.linalg.norm(np.cross(R, V))
    e = math.sqrt(max(0.0, 1.0 - h * h / (mu * a)))
    return a * (1 + e), a * (1 - e)


@needs_rope
@pytest.mark.slow
def test_v82_shows_the_orbit_of_the_uplinked_state_vector():
    """V82 (R30) on the uplinked LM state: apolune and perilune heights above the landing-site
    radius, as Kepler's laws give them for the scenario's onboard state (display LSB 0.1 NM)."""
    from apollo_descent import api
    from apollo_descent.sim.agc_setup import p63_computer

    sc = api.load_scenario("apollo11")
    c, info = p63_computer(sc, ROPE, PAD)
    c.type("V82E")
    c.run_for(1.0)
    c.type(["PRO"])              # V04N12 option 2: this vehicle
    for _ in range(100):         # R30's conic computation, then the monitor display
        c.run_for(0.1)
        face = c.dsky()
        if (face["verb"], face["noun"]) == ("16", "44") and " " not in face["r1"] + face["r2"]:
            break
    assert (face["verb"], face["noun"]) == ("16", "44")
    ra, rp = _kepler_apsides(info["Rn"], info["Vn"])
    hapo = int(face["r1"][1:]) / 10.0
    hper = int(face["r2"][1:]) / 10.0
    assert hapo == pytest.approx((ra - info["site_radius"]) / NM, abs=0.11)
    assert hper == pytest.approx((rp - info["site_radius"]) / NM, abs=0.11)
    assert c.alarms() == []


@needs_rope
@pytest.mark.slow
def test_site_frame_read_from_the_rope(p63):
    """The probe reads the rope's own lunar model: the flown site lies at 0.69 N (the scenario's
    note; RLS decoded), its radius is |RLS|."""
    _, _, info, _, _, _ = p63
    assert math.degrees(math.asin(info["pole_dot_site"])) == pytest.approx(0.69, abs=0.01)
    assert info["land_radius"] == pytest.approx(info["site_radius"], abs=5.0)
    M = info["REFSMMAT"]
    assert np.allclose(M @ M.T, np.eye(3), atol=1e-12)


@needs_rope
@pytest.mark.slow
def test_p63_ignition_agrees_with_the_project_ignition_algorithm(p63):
    """V37E63E: PROG 63, N61 after the ignition iteration, no alarm. TIG within 0.1 s of the
    project's Fig 11 (Luminary stops iterating when the TIG correction is below DDUMCRIT = 8 cs,
    THE_LUNAR_LANDING p. 808, plus the 1 cs clock), the guidance-axis state of the last pass
    within what 0.1 s of TIG moves it (0.1 s x 1.7 km/s = 170 m, 0.1 s x 1.6 m/s^2), the out-of-plane
    distance (N61 R3) zero as the scenario's site lies in the orbit plane."""
    from apollo_descent.lgc.ignition import ignition_algorithm
    from apollo_descent.sim.run import initial_state, plant_params, target_arrays
    from apollo_descent.units import MU_MOON
    from apollo_descent.world.moon import OMEGA_MOON

    sc, c, info, face, tig_agc, took = p63
    assert face["prog"] == "63" and face["noun"] == "61"
    assert c.alarms() == [] and c.restarts() == []
    assert 5.0 < took < 60.0                       # "after a long iteration"
    assert abs(int(face["r3"].replace(" ", "0"))) <= 1   # crossrange, 0.1 NM (a blank digit mid-update)
    _, _, S, TLAND = initial_state(sc)
    TGB, _, IGN = target_arrays(sc)
    P = plant_params(sc)
    out = ignition_algorithm(0.0, info["Rn"], info["Vn"], TLAND, S.copy(), TGB, *IGN,
                             P.MASS0 + P.MASS_EST_ERR, np.array([0.0, OMEGA_MOON, 0.0]), MU_MOON, sc.K)
    tig_ours = out[0] - sc.K.ZOOMTIME
    assert tig_agc == pytest.approx(tig_ours, abs=0.1)
    RGU, VGU = dsc.guidance_state(c)
    assert np.allclose(RGU, np.asarray(out[8]), atol=170.0)
    assert np.allclose(VGU, np.asarray(out[9]), atol=0.5)


@needs_rope
@pytest.mark.slow
def test_p63_counts_down_to_ignition_as_flown():
    """From N61 to ignition with the crew's answers and the landing radar answering its reads:
    V06N62 counting down, the DAP's ullage at TIG-7.5 s, V99 (engine enable) about 5 s before TIG
    (BURN_BABY_BURN: the V99 flash at TIG-5), PRO, the engine-on discrete (channel 11 bit 13) at
    TIG, within the 0.1 s the project's ignition time is matched (ours: ignition at TIG, t = 0), no program alarm."""
    from apollo_descent import api
    from apollo_descent.sim.agc_setup import p63_computer

    sc = api.load_scenario("apollo11")
    c, info = p63_computer(sc, ROPE, PAD)
    _, tig, _ = dsc.p63_ignition(c, info["clock0"], max_s=90.0)
    log = dsc.run_to_ignition(c, info["clock0"], tig + 2.0)
    events = {e: t for t, e in reversed(log)}
    assert "PRO at V06N61" in events and "ENTR at V50N18" in events
    assert events["V99"] == pytest.approx(tig - 5.0, abs=0.5)
    # ullage at TIG-7.5 (the project's lgc_sequence too): two +X jets on channel 5, bits 4 and 8
    ullage = [(t, e) for t, e in log if e.startswith("jets")]
    assert ullage and ullage[0][1] == "jets 210 0"
    # the DAP fires at its next 0.1 s cycle, the log samples every 0.1 s
    assert ullage[0][0] == pytest.approx(tig - 7.5 + 0.1, abs=0.2)
    assert events["engine on"] == pytest.approx(tig, abs=0.15)
    assert not [e for _, e in log if e.startswith("alarm")]
    assert c.alarms() == [] and c.restarts() == []


@needs_rope
@pytest.mark.slow
def test_luminary_lands_apollo11_in_the_closed_loop():
    """sim/agc_loop.py: Luminary 099 flies apollo11 from V37E63E through ignition, the braking
    phase, P64 and P65 (its automatic velocity nulling and descent) to touchdown with the PIPA,
    CDU, THRUST, engine-on, LR-antenna interfaces wired
    (interim attitude: DEVIATION, see the module). Ignition at the project's TIG (0.15 s: the 0.1 s
    match above and the loop's 0.1 s crew/record sampling); throttle-up ZOOMTIME = 26 s later (the
    pad load's ZOOMTIME 3422 = 05050 = 2600 cs) to the DPS's mechanical stop (FMAX 93 %, [L099
    FMAXPOS]); the antenna commanded to position 2 as P64 begins; no program alarm, no restart;
    the coast's truth on the Kepler orbit. P64 begins within 40 s of the project's (TIG + 500 s):
    the interim attitude starts the burn pointing up and no LR data are given (docs/agc.md).
    Touchdown within the LM landing gear's design limits (10 ft/s = 3.05 m/s vertical, 4 ft/s =
    1.22 m/s horizontal) and, with no landing-radar update, within 500 m of the site."""
    from apollo_descent import api
    from apollo_descent.lgc.ignition import kepler
    from apollo_descent.sim.agc_loop import fly_luminary
    from apollo_descent.sim.run import initial_state, plant_params
    from apollo_descent.units import MU_MOON

    sc = api.load_scenario("apollo11")
    out = fly_luminary(sc, ROPE, PAD, t_max=1400.0, hist_dt=1.0)
    ev = {}
    for t, e in out["events"]:
        ev.setdefault(e, t)
    assert ev["ignition"] == pytest.approx(585.92, abs=0.15)
    # the throttle-up command: the DECA count past 1000 pulses (the drain at 3200/s, sampled at 0.1 s)
    assert ev["throttle_up"] - ev["ignition"] == pytest.approx(26.0, abs=0.5)
    assert ev["P64"] - ev["ignition"] == pytest.approx(500.0, abs=40.0)
    assert abs(ev["antenna_command_position_2"] - ev["P64"]) < 1.0
    assert ev["P64"] < ev["P65"] < ev["touchdown"]
    assert out["alarms"] == [] and out["restarts"] == []
    td = out["surface"]
    assert -3.05 < td["vertical_speed"] < 0.0
    assert td["horizontal_speed"] < 1.22
    assert td["distance_to_site"] < 500.0
    assert out["mass"] > _dry_mass(sc)
    P = plant_params(sc)
    peak = max(h[9] for h in out["history"])
    assert peak == pytest.approx(P.FMAX_N, rel=0.01)
    R0, V0, S, _ = initial_state(sc)
    row = min(out["history"], key=lambda h: abs(h[0] - 300.0))
    Rk, _, _ = kepler(R0, V0, row[0], MU_MOON)
    assert np.linalg.norm(np.array(row[2:5]) - Rk) < 50.0     # coast truth: 50 m at 300 s


@needs_rope
@pytest.mark.slow
def test_rendezvous_radar_cdu_load_takes_its_share_of_the_computer():
    """Apollo 11's RR CDU increments (sim/agc_loop.RR_CDU_PPS_APOLLO11 = 6400/s per CDU, two CDUs,
    one memory cycle each: 2 x 6400 x 11.72 us = 15 % of the machine) slow the ignition
    algorithm's iteration by at least the stolen share: t_loaded >= t_free / (1 - 0.15) - 1 s."""
    from apollo_descent import api
    from apollo_descent.agc import cpu as acpu
    from apollo_descent.sim.agc_loop import CDUS, CDUT, RR_CDU_PPS_APOLLO11
    from apollo_descent.sim.agc_setup import p63_computer

    assert 2 * RR_CDU_PPS_APOLLO11 * acpu.MCT_SECONDS == pytest.approx(0.15, abs=0.005)
    sc = api.load_scenario("apollo11")
    took = []
    for load in (0.0, RR_CDU_PPS_APOLLO11):
        c, info = p63_computer(sc, ROPE, PAD)
        c.type("V37E63E")
        t0, sign = c.time, 1
        while c.time - t0 < 60.0:
            c.run_for(0.01)
            if load:
                sign = -sign
                c.count(CDUT, sign * int(load * 0.01))
                c.count(CDUS, sign * int(load * 0.01))
            face = c.dsky()
            if face["noun"] == "61" and dsc.ignition_solved(c):
                break
        took.append(c.time - t0)
    assert took[1] >= took[0] / (1.0 - 0.15) - 1.0
