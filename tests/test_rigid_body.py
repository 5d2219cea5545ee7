"""The LM's rigid body for the flown DAP (world/rigid_body.py), the emulator's jet and trim-drive
on-times (agc/cpu.py) and Luminary 099 flying apollo11 on it (sim/agc_loop.py, attitude_model
"rigid").

Independent checks: conservation laws of the torque-free rigid body; the jet tables of Luminary 099
(Q_R-AXIS_RCS_AUTOPILOT ALLJETS/TYPEPOLY, P-AXIS_RCS_AUTOPILOT JETSALL/TYPEP and its failure
policies, RCS_FAILURE_MONITOR 5FAILTAB/6FAILTAB with channel 32's jet pairs) transcribed here as
they are printed, each mask's force and torque checked against its label; the 1/ACCS inertia fits
evaluated by hand.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from apollo_descent.agc import cpu
from apollo_descent.world import rigid_body as rb

ROPES = (Path(__file__).resolve().parents[1] / ".." / "shared" / "rope").resolve()
ROPE = ROPES / "Luminary099.binsource"
PAD = ROPES / "padloads" / "apollo11-lgc-padload.txt"
needs_rope = pytest.mark.skipif(not ROPES.is_dir(), reason=f"the flown ropes are not in {ROPES}")
S2 = math.sqrt(0.5)
U = np.array([0.0, S2, S2])       # ROT-TOUV: U = (Q + R)/sqrt 2, V = (R - Q)/sqrt 2
V = np.array([0.0, -S2, S2])


def _step(X, on, h=0.02, thrust=0.0, mass=12000.0, cg=(0.0, 0.0)):
    out = np.zeros(rb.NOUT)
    rb.rigid_step(X, on, h, thrust, mass, cg[0], cg[1], 2844.0, out)
    return out


def _mask_effect(ch, mask, mass=12000.0):
    """Net force (N) and torque (N m) in body axes of the jets of ``mask`` on channel 5 or 6, all
    on for a whole step, at rest, centre of mass on the axis."""
    on = np.zeros(rb.N_ON)
    h = 0.02
    for b in range(8):
        if mask & (1 << b):
            on[b + (0 if ch == 5 else 8)] = h
    X = rb.new_state()
    out = _step(X, on, h, mass=mass)
    return out[rb.O_FORCE:rb.O_FORCE + 3], out[rb.O_TORQUE:rb.O_TORQUE + 3]


def _jets(ch, mask):
    return sorted(int(rb.BIT_JET[b + (0 if ch == 5 else 8)]) for b in range(8) if mask & (1 << b))


# -- the bit -> jet map, as the listing prints it -----------------------------------------------------

@pytest.mark.parametrize("mask, jets, label", [
    (0o110, [6, 13], "-U"), (0o022, [2, 9], "-V"), (0o204, [5, 14], "+U"), (0o041, [1, 10], "+V"),
    (0o125, [1, 5, 9, 13], "-X"), (0o252, [2, 6, 10, 14], "+X"),
    (0o146, [2, 5, 10, 13], "A"), (0o231, [1, 6, 9, 14], "B")])
def test_channel5_tables_name_the_listing_jets(mask, jets, label):
    """Q_R-AXIS_RCS_AUTOPILOT ALLJETS/TYPEPOLY: each octal mask with the jet numbers its comment
    gives; the rotation masks give a pure couple about +-U/+-V, the translation masks a pure force."""
    assert _jets(5, mask) == jets
    f, m = _mask_effect(5, mask)
    if label in ("+U", "-U", "+V", "-V"):
        axis = (U if label[1] == "U" else V) * (1.0 if label[0] == "+" else -1.0)
        assert np.allclose(f, 0.0, atol=1e-9)
        assert m @ axis == pytest.approx(2.0 * rb.JET_TORQUE * math.sqrt(2.0), rel=1e-9)
        assert np.linalg.norm(m - (m @ axis) * axis) < 1e-6
    elif label in ("+X", "-X"):
        assert f == pytest.approx([4.0 * rb.JET_THRUST * (1 if label == "+X" else -1), 0.0, 0.0])
        assert np.allclose(m, 0.0, atol=1e-6)


@pytest.mark.parametrize("mask, label", [
    (0o252, "-P"), (0o125, "+P"), (0o140, "-Y"), (0o006, "-Z"), (0o220, "+Y"), (0o011, "+Z")])
def test_channel6_tables_give_the_listing_motions(mask, label):
    """P-AXIS_RCS_AUTOPILOT JETSALL: rotation masks a couple about +-X (P), translation masks a
    force along +-Y/+-Z with no roll."""
    f, m = _mask_effect(6, mask)
    sign = 1.0 if label[0] == "+" else -1.0
    if label[1] == "P":
        assert np.allclose(f, 0.0, atol=1e-9)
        assert m == pytest.approx([sign * 4.0 * rb.JET_TORQUE, 0.0, 0.0], abs=1e-6)
    else:
        k = "XYZ".index(label[1])
        want = np.zeros(3)
        want[k] = sign * 2.0 * rb.JET_THRUST
        assert f == pytest.approx(want, abs=1e-9)
        assert abs(m[0]) < 1e-6


def test_p_axis_policies_and_quads_match_the_listing():
    """The P-jet selection routine's failure policies (+P: 7,15 4,12 4,7 7,12 12,15 4,15; -P: 8,16
    3,11 8,11 11,16 3,16 3,8) are pairs of the +P and -P masks' jets; TYPEP 1-3 = 00132 and
    2-4 = 00245 are the side jets of quads 1 and 3, 2 and 4 (jets 4q-3 .. 4q on quad q)."""
    plus, minus = set(_jets(6, 0o125)), set(_jets(6, 0o252))
    assert plus == {4, 7, 12, 15} and minus == {3, 8, 11, 16}
    for pair in ((7, 15), (4, 12), (4, 7), (7, 12), (12, 15), (4, 15)):
        assert set(pair) <= plus
    for pair in ((8, 16), (3, 11), (8, 11), (11, 16), (3, 16), (3, 8)):
        assert set(pair) <= minus
    assert _jets(6, 0o132) == [3, 4, 11, 12]
    assert _jets(6, 0o245) == [7, 8, 15, 16]
    assert set(_jets(5, 0o377)) | set(_jets(6, 0o377)) == set(range(1, 17))


def test_failure_tables_pair_the_channel32_jets():
    """RCS_FAILURE_MONITOR 5FAILTAB/6FAILTAB (listed for channel 32 bits 8 down to 1) with the
    channel-32 descriptions "THRUSTERS 2 & 4 ... 10 & 11 DISABLED BY CREW": one jet on each channel."""
    ch32_pairs = {1: {2, 4}, 2: {5, 8}, 3: {1, 3}, 4: {6, 7}, 5: {14, 16}, 6: {13, 15}, 7: {9, 12}, 8: {10, 11}}
    tab5 = [0o040, 0o020, 0o100, 0o200, 0o010, 0o001, 0o004, 0o002]   # bits 8 .. 1
    tab6 = [0o010, 0o020, 0o004, 0o200, 0o001, 0o002, 0o040, 0o100]
    for i in range(8):
        bit = 8 - i
        assert set(_jets(5, tab5[i]) + _jets(6, tab6[i])) == ch32_pairs[bit]


def test_ullage_bits_fire_two_plus_x_jets_without_torque():
    """The DAP's ullage (channel 5 = 210): jets 6 and 14, a diagonal +X pair, 2 x 444.8 N."""
    f, m = _mask_effect(5, 0o210)
    assert _jets(5, 0o210) == [6, 14]
    assert f == pytest.approx([2.0 * 444.8, 0.0, 0.0], rel=1e-3)
    assert np.allclose(m, 0.0, atol=1e-6)


# -- mass properties ----------------------------------------------------------------------------------

def test_inertia_is_the_daps_fit_by_hand():
    """1JACCQ at 15 000 kg by hand: pi/4 (0.0014979264/(15000/65536 - 0.068163) + 0.018791) =
    0.022079 rad/s^2; I = 550 lbf ft / that = 33 775 kg m^2; and the whole-LM inertias of the one
    independent (low-confidence) simulation, 25 810-27 392 slug ft^2 = 35 000-37 140 kg m^2, lie
    within 15 %. L,PVT-CG by hand: 8 ft (0.0410511917/(15000/65536 - 0.025233) + 0.155044) = 0.870 m."""
    a = math.pi / 4 * (0.0014979264 / (15000 / 65536 - 0.068163) + 0.018791)
    assert float(rb.dap_fit(1, 15000.0)) == pytest.approx(a, rel=1e-12)
    assert a == pytest.approx(0.022079, rel=1e-4)
    assert float(rb.inertia(1, 15000.0)) == pytest.approx(550 * 4.4482216 * 0.3048 / a, rel=1e-6)
    for k in range(3):
        assert 0.85 * 35000 < float(rb.inertia(k, 15000.0)) < 1.15 * 37140
    assert float(rb.pivot_to_cg(15000.0)) == pytest.approx(0.870, abs=0.001)
    assert float(rb.pivot_to_cg(7000.0)) > float(rb.pivot_to_cg(15000.0))      # c.m. rises as propellant burns
    assert all(float(rb.inertia(k, 7000.0)) < float(rb.inertia(k, 15000.0)) for k in range(3))


@pytest.mark.parametrize("mask, slot, axis", [(0o005, 8, 0), (0o204, 0, 1)])
def test_one_jet_pair_gives_couple_over_inertia(mask, slot, axis):
    """+P pair 7, 15 (channel 6 bits 1, 3): d(omega_x)/dt = 2 x 550 lbf ft / Ixx(m) = twice the DAP's
    1JACC; +U pair 5, 14 (channel 5 bits 3, 8): the rate change along U = 2 x sqrt 2 x 550 lbf ft,
    resolved through Iyy, Izz."""
    m = 9000.0
    on = np.zeros(rb.N_ON)
    h = 0.05
    for b in range(8):
        if mask & (1 << b):
            on[slot + b] = h
    X = rb.new_state()
    _step(X, on, h, mass=m)
    w = X[rb.W0:rb.W0 + 3] / h
    if axis == 0:
        assert w[0] == pytest.approx(2.0 * rb.JET_TORQUE / float(rb.inertia(0, m)), rel=1e-6)
        assert w[0] == pytest.approx(2.0 * float(rb.dap_fit(0, m)), rel=1e-6)
        assert abs(w[1]) < 1e-12 and abs(w[2]) < 1e-12
    else:
        assert w[1] == pytest.approx(2.0 * rb.JET_TORQUE / float(rb.inertia(1, m)), rel=1e-6)
        assert w[2] == pytest.approx(2.0 * rb.JET_TORQUE / float(rb.inertia(2, m)), rel=1e-6)
        assert abs(w[0]) < 1e-4 * abs(w[1])       # only the gyroscopic coupling (Iy - Iz) wy wz
    assert X[rb.RCS_KG] == pytest.approx(2 * 444.8 * h / 2844.0, rel=1e-3)
    assert X[rb.JET_S] == pytest.approx(2 * h)


def test_partial_on_time_gives_its_share_of_impulse():
    """A 14 ms minimum impulse inside a 20 ms step gives 14/20 of the full step's rate change."""
    on = np.zeros(rb.N_ON)
    on[8] = on[10] = 0.014
    X = rb.new_state()
    _step(X, on, 0.02)
    assert X[rb.W0] == pytest.approx(2.0 * rb.JET_TORQUE * 0.014 / float(rb.inertia(0, 12000.0)), rel=1e-6)


# -- torque-free motion ---------------------------------------------------------------------------------

def test_torque_free_tumble_conserves_momentum_and_energy():
    """An asymmetric body spun off its principal axes: the angular momentum in stable-member axes
    and the kinetic energy stay constant (to 1e-7 over 100 s at 50 Hz) while the body rates change."""
    m = 8000.0
    X = rb.new_state(0.2, -0.4, 0.3)
    X[rb.W0:rb.W0 + 3] = (0.3, 0.05, -0.2)
    L0, E0 = rb.angular_momentum_sm(X, m), rb.kinetic_energy(X, m)
    on = np.zeros(rb.N_ON)
    w0 = X[rb.W0:rb.W0 + 3].copy()
    for _ in range(5000):
        _step(X, on, 0.02, mass=m)
    assert np.linalg.norm(rb.angular_momentum_sm(X, m) - L0) < 1e-7 * np.linalg.norm(L0)
    assert rb.kinetic_energy(X, m) == pytest.approx(E0, rel=1e-7)
    assert np.linalg.norm(X[rb.W0:rb.W0 + 3] - w0) > 0.01          # it does tumble
    assert np.sum(X[:4] ** 2) == pytest.approx(1.0, abs=1e-12)


# -- trim gimbal ------------------------------------------------------------------------------------------

def test_gimbal_slews_at_its_rate_and_stops_at_its_limit():
    """+pitch drive (channel 12 bit 10) for 10 s: 2 deg at 0.2 deg/s; for 40 s more: held at 6 deg.
    -roll (bit 11) likewise negative."""
    X = rb.new_state()
    on = np.zeros(rb.N_ON)
    on[17] = on[18] = 0.1
    for _ in range(100):
        _step(X, on, 0.1)
    assert math.degrees(X[rb.GP]) == pytest.approx(2.0, abs=1e-9)
    assert math.degrees(X[rb.GR]) == pytest.approx(-2.0, abs=1e-9)
    for _ in range(400):
        _step(X, on, 0.1)
    assert math.degrees(X[rb.GP]) == pytest.approx(6.0, abs=1e-12)
    assert math.degrees(X[rb.GR]) == pytest.approx(-6.0, abs=1e-12)


def test_gimbal_torque_signs_and_trim_point():
    """Positive pitch/roll bell rotation gives a negative Q/R torque (1/ACCS: "POSITIVE ROTATION,
    NEGATIVE Q(R)ACCDOT"), T x L x angle; with the c.m. offset from the scenario's trim offset the
    torque vanishes with the thrust pointing that offset from X."""
    F, m = 20000.0, 11000.0
    L = float(rb.pivot_to_cg(m))
    X = rb.new_state()
    X[rb.GP] = math.radians(1.0)
    out = _step(X, np.zeros(rb.N_ON), 1e-3, thrust=F, mass=m)
    assert out[rb.O_TORQUE + 1] == pytest.approx(-F * L * math.sin(math.radians(1.0)), rel=1e-9)
    X = rb.new_state()
    X[rb.GR] = math.radians(1.0)
    out = _step(X, np.zeros(rb.N_ON), 1e-3, thrust=F, mass=m)
    assert out[rb.O_TORQUE + 2] == pytest.approx(-F * L * math.sin(math.radians(1.0)), rel=1e-9)
    ty, tz = math.radians(0.3), math.radians(0.5)
    cg = rb.cg_offset(ty, tz, m)
    X = rb.new_state()
    X[rb.GP], X[rb.GR] = -math.atan(math.tan(tz) * math.cos(ty)), ty
    out = _step(X, np.zeros(rb.N_ON), 1e-3, thrust=F, mass=m, cg=cg)
    assert np.allclose(out[rb.O_TORQUE:rb.O_TORQUE + 3], 0.0, atol=1e-6 * F)
    d = out[rb.O_THRUST:rb.O_THRUST + 3]
    assert d[1] / d[0] == pytest.approx(math.tan(ty), rel=1e-6)
    assert d[2] / d[0] == pytest.approx(math.tan(tz), rel=1e-6)


# -- CDU angles ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("ang", [(0.3, -0.7, 0.4), (-2.5, 2.9, -1.2), (0.0, 0.0, 0.0), (3.0, -3.0, 1.3)])
def test_cdu_angles_round_trip_and_thrust_axis(ang):
    """Gimbal angles -> quaternion -> gimbal angles; body X in stable-member axes as the interim
    model's body_x_in_sm (Luminary's inner Y, middle Z, outer X)."""
    from apollo_descent.sim.agc_loop import body_x_in_sm

    q = rb.quat_from_cdus(*ang)
    assert rb.cdu_angles(*q) == pytest.approx(ang, abs=1e-12)
    assert rb.quat_rotate(*q, 1.0, 0.0, 0.0) == pytest.approx(tuple(body_x_in_sm(ang[0], ang[1], ang[2])), abs=1e-12)


# -- the emulator's on-time accounting ----------------------------------------------------------------------

def test_emulator_counts_jet_and_trim_on_times_to_the_tick():
    """Channel writes at known ticks: on-time per bit (ticks), turn-ons, GOJAM's clearing counted."""
    fixed = np.zeros(36 * 1024, dtype=np.int32)
    E, F, C, S, P, OUT, DL = cpu.new_state(fixed)
    cpu.power_on(E, C, S)
    S[cpu.TICKS] = 1000
    cpu.wrch(E, C, S, 5, 0o210)                 # ullage on
    cpu.wrch(E, C, S, 0o12, 0o1000 | 0o10000)   # +pitch trim, LR position 2 command
    S[cpu.TICKS] = 1000 + 14336                 # 14 ms later: jet 6 off, 14 on
    cpu.wrch(E, C, S, 5, 0o200)
    S[cpu.TICKS] = 1000 + 20480
    cpu.gojam(E, C, S, cpu.CAUSE_TCTRAP)        # 20 ms: everything cleared
    on = S[cpu.ONTIME:cpu.ONTIME + cpu.N_ONBITS]
    assert on[3] == 14336 and on[7] == 20480 and on[17] == 20480
    assert on.sum() == 14336 + 2 * 20480
    n = S[cpu.ONCOUNT:cpu.ONCOUNT + cpu.N_ONBITS]
    assert n[3] == 1 and n[7] == 1 and n[17] == 1 and n.sum() == 3
    S[cpu.TICKS] += 5000
    cpu.account_on_times(C, S)
    assert S[cpu.ONTIME:cpu.ONTIME + cpu.N_ONBITS].sum() == 14336 + 2 * 20480


# -- closed loop --------------------------------------------------------------------------------------------

@needs_rope
@pytest.mark.slow
def test_luminary_lands_apollo11_on_the_rigid_body():
    """Luminary 099 flies apollo11 from P63 keying to touchdown with the rigid body: the DAP's jets
    and trim gimbal hold the commanded attitude (95 % of the time within 1.5 deg of CDUXD/YD/ZD
    from 60 s after ignition: the powered-flight deadband is 1 deg, PFLITEDB; the P64 pitch-up's
    lag below 6 deg; no NO ATT, NO DAP or GIMBAL LOCK lamp), the crew's V50N18 PRO turns the LM to
    the braking attitude before ignition with the RCS, no alarm or restart, touchdown inside
    the landing gear's limits, P64/P65 in order; RCS firings and propellant counted, the gimbal
    within its travel and trimmed through the centre of mass."""
    from apollo_descent import api
    from apollo_descent.sim.agc_loop import fly_luminary
    from apollo_descent.sim.run import plant_params

    sc = api.load_scenario("apollo11")
    out = fly_luminary(sc, ROPE, PAD, t_max=1400.0, attitude_model="rigid")
    ev = {}
    for t, e in out["events"]:
        ev.setdefault(e, t)
    assert out["alarms"] == [] and out["restarts"] == []
    assert ev["ignition"] < ev["P64"] < ev["P65"] < ev["touchdown"]
    assert ev["PRO at V50N18"] < ev["ENTR at V50N18"] < ev["ignition"]     # R60 maneuvered first
    assert ev["P64"] - ev["ignition"] == pytest.approx(500.0, abs=20.0)   # R-695's TIG+500 s
    td = out["surface"]
    assert -3.05 < td["vertical_speed"] < 0.0 and td["horizontal_speed"] < 1.22
    assert td["distance_to_site"] < 500.0
    a = out["attitude"]
    assert a["model"] == "rigid" and a["lamps_lit"] == []          # no NO ATT, NO DAP, GIMBAL LOCK
    t_ign, axis, err = a["at_ignition"]
    assert t_ign == pytest.approx(ev["ignition"], abs=0.2)
    assert axis[2] < -0.8 and max(abs(e) for e in err) < math.radians(1.5)   # braking attitude, held
    late = sorted(max(abs(ex), abs(ey), abs(ez)) for t, ex, ey, ez, F in a["error_history"]
                  if F > 0.0 and t > ev["ignition"] + 60.0)
    assert len(late) > 500
    assert late[int(0.95 * len(late))] < math.radians(1.5) and late[-1] < math.radians(6.0)
    assert a["firings"] > 10 and 0.5 < a["rcs_propellant_kg"] < 100.0
    assert a["trim_drives"] > 10 and a["gimbal_max_deg"] <= 6.0
    # the DAP's trim loop keeps the thrust through the centre of mass: at touchdown the gimbal lies
    # within 0.15 deg of the angles that point it there (c.m. from the scenario's trim offset)
    P = plant_params(sc)
    cg_y, cg_z = rb.cg_offset(P.TRIM_Y, P.TRIM_Z, P.MASS0)
    L = float(rb.pivot_to_cg(out["mass"]))
    assert a["gimbal_deg"][0] == pytest.approx(-math.degrees(math.asin(cg_z / L)), abs=0.15)
    assert a["gimbal_deg"][1] == pytest.approx(math.degrees(math.asin(cg_y / L)), abs=0.15)
    assert all(np.isfinite(x) for x in a["rates_deg_s"])


def test_unknown_attitude_model_is_a_one_line_error():
    from apollo_descent.sim.agc_loop import _attitude_init

    with pytest.raises(ValueError, match=r"^attitude_model: 'rigidd' is not one of rigid, follow$"):
        _attitude_init(None, None, None, "rigidd")


def test_loop_kernel_counts_cdus_and_takes_the_on_times():
    """sim/agc_loop._rigid_kernel on bare AGC arrays: the CDU increments queued in P take the
    counters from zero to the body's gimbal angles (two's complement, 2^15 = 360 deg), the errors
    are against CDUXD/YD/ZD, and 20 ms of ullage bits (channel 5 = 210) become 0.02 s on jets 6, 14
    with their force along the body X axis in stable-member axes."""
    from apollo_descent.sim.agc_loop import CDU_LSB, CDUX, CDUXD, _rigid_kernel

    fixed = np.zeros(36 * 1024, dtype=np.int32)
    E, F, C, S, P, OUT, DL = cpu.new_state(fixed)
    ang = (0.1, -0.2, 0.3)
    want_d = (0.1, -0.19, 0.28)
    for i in range(3):
        E[CDUXD + i] = round(want_d[i] / CDU_LSB) & 0o77777
    X = rb.new_state(*ang)
    C[5] = 0o210
    S[cpu.ONT] = 0
    S[cpu.TICKS] = 20480
    on, out, errs = np.zeros(rb.N_ON), np.zeros(rb.NOUT), np.zeros(3)
    worst = _rigid_kernel(E, C, S, P, X, on, out, errs, 0.02, 0.0, 12000.0, 0.0, 0.0, 2844.0, CDUXD)
    assert on[3] == pytest.approx(0.02) and on[7] == pytest.approx(0.02) and on.sum() == pytest.approx(0.04)
    assert S[cpu.ONTIME:cpu.ONTIME + cpu.N_ONBITS].sum() == 0 and S[cpu.NPEND] == 1
    got = rb.cdu_angles(*X[:4])
    for i in range(3):
        n = int(P[CDUX + i])
        assert n == round(got[i] / CDU_LSB)
        assert errs[i] == pytest.approx(got[i] - want_d[i], abs=2 * CDU_LSB)
    assert worst == pytest.approx(max(abs(e) for e in errs))
    bx = rb.quat_rotate(*X[:4], 1.0, 0.0, 0.0)
    assert out[rb.O_FORCE:rb.O_FORCE + 3] == pytest.approx(2 * rb.JET_THRUST * np.array(bx), abs=1e-3)
