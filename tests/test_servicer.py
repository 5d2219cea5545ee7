"""The flight computer's schedule and sequencing (lgc/servicer.py, lgc/navigation.py R12), each
function called directly with hand-made memory (lgc/memory.py) and inputs through the Fig 3
boundary (lgc/interface.py; the functions take its arrays), checked against what the docstrings
and the report state."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apollo_descent.lgc import interface as ci
from apollo_descent.lgc import memory as mm
from apollo_descent.lgc.constants import CONSTANT_SETS, LUMINARY099
from apollo_descent.lgc.navigation import (
    LR_ALARM523,
    LR_DV,
    LR_NOREAD,
    LR_PERMIT,
    LR_POS2,
    LR_POSTHG,
    LR_READLR,
    LR_STIL_V,
    LR_VSELECT,
    LR_WV,
    lr_beams_nb,
    lr_read_at,
    lr_read_schedule,
    lr_read_setup,
    lr_read_time,
    lr_read_velocity,
    r12,
)
from apollo_descent.lgc.servicer import (
    dap_cycle,
    key_lr_permit,
    key_rod,
    lgc_sequence,
    lgc_timers,
    next_wake,
    servicer_navigate,
    servicer_sequence,
    switch_attitude_hold,
    throttle_command,
    throttle_up,
)

K = LUMINARY099
H = 0.05  # s, the scheduler's tick


def _computer(phase=63.0, program=None):
    st, io = mm.new_state(), ci.new_io()
    st.S[mm.S_PHASE] = phase
    io.OUT[ci.OUT_PROGRAM] = phase if program is None else program
    st.S[mm.S_N_SERV] = round(2.0 / H)
    st.S[mm.S_N_DAP] = round(0.1 / H)
    st.S[mm.S_SALT] = round(0.04 / H)
    lr_read_setup(st.S, K, H)
    st.S[mm.S_MU] = 4.902778e12
    st.V[mm.V_WM] = (0.0, 2.66169947e-6, 0.0)
    st.S[mm.S_K_OUT] = st.S[mm.S_K_ROD] = st.S[mm.S_K_ROD_OUT] = -1.0  # no timed task (as lgc_start)
    return st, io


def _events(io):
    return [int(c) for c in io.EVQ[: int(io.OUT[ci.OUT_NEV]), 0]]


def test_throttle_command_is_the_one_hand_over():
    st, io = _computer()
    throttle_command(st.S, io.OUT, -123.0, 41.5)
    assert io.OUT[ci.OUT_THR_PULSES] == -123.0 and io.OUT[ci.OUT_THR_NEW] == 1.0
    assert st.S[mm.S_T_LAST_CMD] == 41.5  # the command time THROT's (18.3) looks at


def test_throttle_up_sends_fext_pulses_and_resets_throt():
    """[L099 FLATOUT]: 4096 pulses from minimum thrust, FCOLD = 0, dFA = 0; P63 guidance starts."""
    st, io = _computer(phase=0.0)
    st.S[mm.S_FCOLD] = 57.0
    st.S[mm.S_DFAPCT] = 3.0
    throttle_up(st.S, io.OUT, io.EVQ, K, 30.0)
    assert io.OUT[ci.OUT_THR_PULSES] == 4096.0
    assert st.S[mm.S_PHASE] == 63 and st.S[mm.S_FCOLD] == 0.0 and st.S[mm.S_DFAPCT] == 0.0
    assert _events(io) == [ci.E_THROTTLE_UP]


def test_engine_sequencing_ullage_then_ignition():
    st, io = _computer(phase=0.0)
    st.S[mm.S_K_ULLAGE], st.S[mm.S_K_IGN] = 10, 160  # 7.5 s apart at 0.05 s ticks
    assert lgc_sequence(st.S, io.OUT, 9) == 0
    assert lgc_sequence(st.S, io.OUT, 10) == 1 and io.OUT[ci.OUT_ULLAGE] == 1.0
    assert lgc_sequence(st.S, io.OUT, 160) == 2
    assert io.OUT[ci.OUT_ULLAGE] == 0.0 and io.OUT[ci.OUT_ENGINE_ON] == 1.0


@pytest.mark.parametrize(("phase", "counted", "to_p66"), [(66.0, 2, 0.0), (64.0, 0, 1.0), (65.0, 0, 1.0),
                                                        (63.0, 0, 0.0)])
def test_rod_switch_counts_in_p66_and_takes_over_in_p64_p65(phase, counted, to_p66):
    st, io = _computer(phase=phase)
    key_rod(st.S, io.OUT, io.EVQ, 2.0)
    assert st.S[mm.S_NROD] == counted and st.S[mm.S_TO_P66] == to_p66
    assert _events(io) == ([ci.E_ROD_CLICK] if phase == 66.0 else [])


def test_attitude_hold_switch_and_v57_v58():
    st, io = _computer(phase=63.0)
    switch_attitude_hold(st.S)
    assert st.S[mm.S_TO_P66] == 0.0  # ignored in P63
    st.S[mm.S_PHASE] = 64.0
    switch_attitude_hold(st.S)
    assert st.S[mm.S_TO_P66] == 1.0
    key_lr_permit(st.LRS, 0.0)
    assert st.LRS[1] == 0.0
    key_lr_permit(st.LRS, 1.0)
    assert st.LRS[1] == 1.0


def test_takeover_enters_p66_with_its_entry_values():
    """L099 STARTP66: VDG_X = the navigated altitude rate, THROT memory reset, VMOONP = WMOON x R once,
    the ROD PIPA counter zeroed; the program display and the P66 event follow."""
    st, io = _computer(phase=64.0)
    R = np.array([1738e3 + 150.0, 30.0, -400.0])
    Vv = np.array([-1.2, 0.3, 8.0])
    st.V[mm.V_RN], st.V[mm.V_VN] = R, Vv
    st.S[mm.S_TO_P66] = 1.0
    st.S[mm.S_FCOLD] = 40.0
    io.PIPA[ci.PIPA_ROD] = (0.1, 0.2, 0.3)
    io.IN[ci.IN_T] = 500.0
    servicer_sequence(st.S, st.V, io.IN, io.PIPA, io.OUT, io.DLV, io.EVQ, K, 9999)
    assert io.OUT[ci.OUT_PROGRAM] == 66 and _events(io) == [ci.E_P66]
    assert st.S[mm.S_VDG_X] == pytest.approx(Vv @ R / np.linalg.norm(R), abs=1e-12)
    assert st.S[mm.S_FCOLD] == 0.0 and st.S[mm.S_T_ROD_PREV] == 500.0
    assert np.all(io.PIPA[ci.PIPA_ROD] == 0.0)
    assert io.DLV[ci.DV_VMOONP] == pytest.approx(np.cross(st.V[mm.V_WM], R), abs=1e-12)


def test_p64_to_p65_without_takeover_and_no_event_on_the_same_program():
    st, io = _computer(phase=65.0, program=64.0)
    servicer_sequence(st.S, st.V, io.IN, io.PIPA, io.OUT, io.DLV, io.EVQ, K, 1)
    assert _events(io) == [ci.E_P65] and io.OUT[ci.OUT_PROGRAM] == 65
    servicer_sequence(st.S, st.V, io.IN, io.PIPA, io.OUT, io.DLV, io.EVQ, K, 2)
    assert _events(io) == [ci.E_P65]  # nothing new on the second pass of P65


def test_dap_applies_a_twentieth_of_the_att_increment_per_cycle():
    """(15.29) dG/20 every 0.1 s for 2 s; the reference rate is that increment over 0.1 s, then 0."""
    st, io = _computer(phase=63.0)
    st.V[mm.V_THRB] = (0.1, 0.2, 0.3)
    st.V[mm.V_DGRAMP] = (0.002, -0.004, 0.001)
    st.S[mm.S_RAMP_LEFT] = 20
    for _ in range(20):
        dap_cycle(st.S, st.V, io.DAPREF)
        assert io.DAPREF[ci.REF_RATES] == pytest.approx((0.02, -0.04, 0.01), rel=1e-12)
    assert io.DAPREF[ci.REF_ANGLES] == pytest.approx((0.14, 0.12, 0.32), abs=1e-12)
    dap_cycle(st.S, st.V, io.DAPREF)
    assert np.all(io.DAPREF[ci.REF_RATES] == 0.0)
    assert io.DAPREF[ci.REF_ANGLES] == pytest.approx((0.14, 0.12, 0.32), abs=1e-12)


def test_dap_holds_the_attitude_before_throttle_up():
    st, io = _computer(phase=0.0)
    st.V[mm.V_DGRAMP] = (0.01, 0.01, 0.01)
    st.S[mm.S_RAMP_LEFT] = 5
    dap_cycle(st.S, st.V, io.DAPREF)
    assert np.all(io.DAPREF[ci.REF_RATES] == 0.0)


def _read_times(K, h):
    """(tick of the pass, nominal time of each velocity read relative to its PIPA read) over one 2 s pass."""
    st, _ = _computer()
    st.S[mm.S_N_SERV] = round(2.0 / h)
    st.S[mm.S_SALT] = round(0.04 / h)
    lr_read_setup(st.S, K, h)
    n = int(st.S[mm.S_N_SERV])
    out, alt = [], []
    for ks in range(n):
        a, lo, hi = lr_read_schedule(st.S, ks)
        if a:
            alt.append(ks)
        for j in range(lo, hi):
            dt, first, mid = lr_read_at(st.S, j)
            tick = ks * h if (ks * h < 1.0 or K.LRV_SAME_PASS < 0.5) else ks * h - 2.0  # before the PIPA read
            out.append((j, tick + dt, first, mid))
    return sorted(out, key=lambda r: r[1]), alt, n


@pytest.mark.parametrize("h", [0.1, 0.05, 0.025, 0.02, 0.01])
def test_radar_read_times_are_the_programs_not_the_substeps(h):
    """Luminary 099 (LRVJOB after the pass): five reads 80 ms apart, 0.12-0.44 s after the PIPA read, the
    mid one keeping t_U; Luminary 210 (R12READ 0.25 s before READACCS): 2 reads, the altimeter, 3 reads,
    centred on the PIPA read. The same read times for every truth substep."""
    want = {"luminary099": [0.12, 0.20, 0.28, 0.36, 0.44], "luminary116": [0.12, 0.20, 0.28, 0.36, 0.44],
            "luminary210": [-0.20, -0.12, 0.04, 0.12, 0.20], "luminary178": [-0.20, -0.12, 0.04, 0.12, 0.20],
            "r695": [-0.20, -0.12, 0.04, 0.12, 0.20]}
    assert set(want) == set(CONSTANT_SETS)
    for name, times in want.items():
        Kc = CONSTANT_SETS[name]
        assert [lr_read_time(Kc, j) for j in range(5)] == pytest.approx(times, abs=1e-12)
        reads, alt, n = _read_times(Kc, h)
        assert [j for j, *_ in reads] == [0, 1, 2, 3, 4], name  # each read once per pass, in time order
        assert [t for _, t, _, _ in reads] == pytest.approx(times, abs=1e-9), (name, h)
        assert [f for _, _, f, _ in reads] == [True, False, False, False, False]
        assert [m for *_, m in reads] == [False, False, Kc.LRV_SAME_PASS < 0.5, False, False]
        assert alt == [(n - round(0.04 / h)) % n]  # 40 ms before the PIPA read (at it when h = 0.1 s)


def test_l099_reads_follow_the_pipa_read_and_l210_reads_surround_it():
    """The L099 reads are never taken at the tick that closes a pass (the PIPA tick, before the SERVICER
    pass): they belong to the next pass. The L210 reads after the PIPA read are taken at the PIPA tick."""
    st, _ = _computer()
    lr_read_setup(st.S, CONSTANT_SETS["luminary099"], 0.05)
    assert lr_read_schedule(st.S, 0)[1:] == (5, 5)
    assert [int(st.S[mm.S_LRV_KS + j]) for j in range(5)] == [2, 4, 5, 7, 8]
    lr_read_setup(st.S, CONSTANT_SETS["luminary210"], 0.05)
    assert lr_read_schedule(st.S, 0)[1:] == (2, 5)
    assert [int(st.S[mm.S_LRV_KS + j]) for j in range(2)] == [36, 37]


@pytest.mark.parametrize("name", ["luminary099", "luminary210"])
def test_velocity_update_compares_l099_with_v_u_and_l210_with_this_pass(name):
    """VELUPDAT: L099 compares the previous pass's reads with V_U = V(t_N-1) + DV_pipa(t_U) + g (t_U - t_N-1)
    at the CDUs of t_U; L210 compares this pass's reads with this pass's V1S at the PIPA-time CDUs. Both
    subtract the Moon's rotation and weight with the inertial |V1S|."""
    Kc = CONSTANT_SETS[name]
    st, io = _computer(phase=63.0)
    lr_read_setup(st.S, Kc, H)
    st.V[mm.V_RN] = (1738e3 + 3000.0, 0.0, 0.0)
    st.V[mm.V_LP] = (1738e3, 0.0, 0.0)
    st.V[mm.V_VN] = (-30.0, 0.0, 150.0)
    st.M[mm.M_CBP_PIP] = np.eye(3)
    st.LRB[:] = lr_beams_nb(False, Kc)
    for slot, x in ((LR_READLR, 1.0), (LR_POSTHG, 1.0), (LR_PERMIT, 1.0), (LR_STIL_V, 0.0), (LR_VSELECT, 0.0)):
        st.LRS[slot] = x
    st.LRR[mm.LRR_VN], st.LRR[mm.LRR_ALLGOOD] = 5.0, 1.0
    st.LRR[mm.LRR_T_PREV], st.LRR[mm.LRR_T_U] = 98.0, 98.25
    st.LRRV[mm.LRRV_VPREV] = (-31.0, 0.0, 155.0)
    st.LRRV[mm.LRRV_GPREV] = (-1.6, 0.0, 0.0)
    st.LRRV[mm.LRRV_DVU] = (0.5, 0.0, -1.0)
    st.LRRV[mm.LRRV_CBP_U:mm.LRRV_CBP_U + 3] = np.eye(3)
    V1S = st.V[mm.V_VN].copy()
    if Kc.LRV_SAME_PASS > 0.5:
        VU = V1S
    else:
        VU = st.LRRV[mm.LRRV_VPREV] + st.LRRV[mm.LRRV_DVU] + 0.25 * st.LRRV[mm.LRRV_GPREV]
    vrel = VU - np.cross(st.V[mm.V_WM], st.V[mm.V_RN])
    st.LRRV[mm.LRRV_VSUM, 0] = 5.0 * (vrel @ st.LRB[1] + 1.0) / Kc.VXSCAL  # the radar: 1 m/s more along X
    r12(*st, io.IN, io.OUT, io.DL, io.EVQ, io.ALQ, Kc, np.zeros(0), np.zeros(0), 100.0)
    assert st.LRS[LR_DV] == pytest.approx(1.0, abs=1e-9)
    assert st.LRS[LR_WV] == pytest.approx(Kc.LRWVX * (1.0 - np.linalg.norm(V1S) / Kc.LRVMAX), rel=1e-12)
    assert st.V[mm.V_VN] == pytest.approx(V1S + st.LRS[LR_WV] * st.LRS[LR_DV] * st.LRB[1], abs=1e-12)


def test_velocity_reads_sum_counts_and_keep_the_mid_sample():
    st, io = _computer()
    io.CBP[:] = np.diag([1.0, -1.0, -1.0])
    io.PIPA[ci.PIPA_ACC] = (0.5, 0.0, -0.5)
    for i, (first, mid) in enumerate([(True, False), (False, False), (False, True), (False, False), (False, False)]):
        counts = (12288.0 + i, 12288.0 - 1.0, 12300.0)
        lr_read_velocity(st.LRR, st.LRRV, io.PIPA, io.CBP, counts, i != 3, first, mid, 10.0 + 0.1 * i)
    assert st.LRRV[mm.LRRV_VSUM] == pytest.approx((10.0, -5.0, 60.0))
    assert st.LRR[mm.LRR_VN] == 5 and st.LRR[mm.LRR_ALLGOOD] == 0.0  # one read without data good
    assert st.LRR[mm.LRR_T_U] == pytest.approx(10.2)
    assert np.all(st.LRRV[mm.LRRV_CBP_U:mm.LRRV_CBP_U + 3] == io.CBP)
    assert np.all(st.LRRV[mm.LRRV_DVU] == io.PIPA[ci.PIPA_ACC])


def test_high_gate_repositions_the_antenna_then_position_2_or_alarm_523():
    def at_high_gate():
        st, io = _computer(phase=63.0)
        st.V[mm.V_RN] = (1738e3 + 2300.0, 0.0, 0.0)
        st.V[mm.V_LP] = (1738e3, 0.0, 0.0)
        st.LRS[LR_READLR] = 1.0
        io.DL[ci.DL_TT] = -K.RPCRTIME + 1.0  # the braking T of the previous pass just past RPCRTIME
        r12(*st, io.IN, io.OUT, io.DL, io.EVQ, io.ALQ, K, np.zeros(0), np.zeros(0), 100.0)
        return st, io

    st, io = at_high_gate()
    assert _events(io) == [ci.E_HIGH_GATE] and io.OUT[ci.OUT_ANT_POS2] == 1.0
    assert st.LRS[LR_POSTHG] == 1.0 and st.LRS[LR_NOREAD] == 1.0
    io.IN[ci.IN_LR_POS2] = 1.0  # the antenna reached position 2
    r12(*st, io.IN, io.OUT, io.DL, io.EVQ, io.ALQ, K, np.zeros(0), np.zeros(0), 110.0)
    assert _events(io) == [ci.E_HIGH_GATE, ci.E_ANT_POS2] and st.LRS[LR_POS2] == 1.0
    assert np.array_equal(st.LRB, lr_beams_nb(True, K))
    st, io = at_high_gate()  # again, the discrete never comes
    r12(*st, io.IN, io.OUT, io.DL, io.EVQ, io.ALQ, K, np.zeros(0), np.zeros(0), 100.0 + K.POS2_TIMEOUT - 0.5)
    assert int(io.OUT[ci.OUT_NAL]) == 0
    for t in (100.0 + K.POS2_TIMEOUT + 0.5, 100.0 + K.POS2_TIMEOUT + 2.5):
        r12(*st, io.IN, io.OUT, io.DL, io.EVQ, io.ALQ, K, np.zeros(0), np.zeros(0), t)
    assert int(io.OUT[ci.OUT_NAL]) == 1 and io.ALQ[0] == 523 and st.LRS[LR_ALARM523] == 1.0


def test_navigation_pass_average_g_and_mass_update():
    """With no PIPA counts the state coasts by average-G (Kepler-accurate over 2 s to centimetres);
    a 1 m/s PIPA increment lowers the mass estimate by m |dV| / VEX (L099 MASSMON)."""
    from apollo_descent.lgc.ignition import gravity, kepler

    st, io = _computer(phase=0.0)
    mu = st.S[mm.S_MU]
    R0 = np.array([1738e3 + 15000.0, 0.0, 0.0])
    V0 = np.array([0.0, 0.0, math.sqrt(mu / R0[0])])
    st.V[mm.V_RN], st.V[mm.V_VN], st.V[mm.V_GPN] = R0, V0, gravity(R0, mu)
    io.DL[ci.DL_MEST] = 15000.0
    st.S[mm.S_T_PIP_LAST] = 0.0
    io.IN[ci.IN_T] = 2.0
    servicer_navigate(*st, io.IN, io.PIPA, io.CBP, io.OUT, io.DL, io.DLV, io.EVQ, io.ALQ, K, np.zeros(0), np.zeros(0))
    R2, V2, _ = kepler(R0, V0, 2.0, mu)
    assert np.linalg.norm(st.V[mm.V_RN] - R2) < 0.01 and np.linalg.norm(st.V[mm.V_VN] - V2) < 0.01
    assert np.all(io.DLV[ci.DV_RN] == st.V[mm.V_RN])  # downlinked at the PIPA time
    io.PIPA[ci.PIPA_READ] = (1.0, 0.0, 0.0)
    io.IN[ci.IN_T] = 4.0
    servicer_navigate(*st, io.IN, io.PIPA, io.CBP, io.OUT, io.DL, io.DLV, io.EVQ, io.ALQ, K, np.zeros(0), np.zeros(0))
    assert io.DL[ci.DL_MEST] == pytest.approx(15000.0 * (1.0 - 1.0 / K.DPSVEX), rel=1e-15)
    assert st.V[mm.V_AFP] == pytest.approx((0.5, 0.0, 0.0))


def test_next_wake_is_the_earliest_pending_timed_task():
    """OUT_WAKE: the SERVICER's delayed output, the next P66 ROD pass, the ROD output, whichever
    comes first; none pending -> -1 (the scheduler then calls no timer)."""
    st, io = _computer(phase=64.0)
    next_wake(st.S, io.OUT)
    assert io.OUT[ci.OUT_WAKE] == -1.0
    st.S[mm.S_OUT_PENDING], st.S[mm.S_K_OUT] = 1.0, 406.0
    st.S[mm.S_K_ROD] = 402.0  # ignored outside P66
    next_wake(st.S, io.OUT)
    assert io.OUT[ci.OUT_WAKE] == 406.0
    st.S[mm.S_PHASE] = 66.0
    next_wake(st.S, io.OUT)
    assert io.OUT[ci.OUT_WAKE] == 402.0
    st.S[mm.S_K_ROD_OUT] = 401.0
    next_wake(st.S, io.OUT)
    assert io.OUT[ci.OUT_WAKE] == 401.0


def test_timers_hand_over_the_delayed_rod_command():
    """At the ROD output tick the pending ROD pulses become the throttle command, once."""
    st, io = _computer(phase=66.0)
    st.S[mm.S_K_ROD], st.S[mm.S_K_ROD_OUT], st.S[mm.S_ROD_PULSES] = 1000.0, 500.0, -37.0
    st.S[mm.S_K_OUT] = -1.0
    io.IN[ci.IN_T] = 25.0
    lgc_timers(*st[:3], io.IN, io.PIPA, io.CBP, io.OUT, io.DL, io.ALQ, K, 500)
    assert io.OUT[ci.OUT_THR_PULSES] == -37.0 and io.OUT[ci.OUT_THR_NEW] == 1.0
    assert st.S[mm.S_T_LAST_CMD] == 25.0 and st.S[mm.S_K_ROD_OUT] == -1.0
    assert io.OUT[ci.OUT_WAKE] == 1000.0  # the next ROD pass
