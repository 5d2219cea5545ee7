"""The flight computer's own schedule and sequencing (R-695 Fig 3 and "Navigation, Guidance, and
Control Configuration"): the R-695 implementation of the boundary in :mod:`apollo_descent.lgc.interface`.

Schedule, in clock ticks of the scheduler (:func:`lgc_start` converts the periods):
  SERVICER every 2 s  -- :func:`servicer_navigate` (PIPA read, average-G, mass update, R12
                         landing-radar incorporation) then :func:`servicer_sequence` (throttle-up,
                         program changes) and :func:`servicer_guide` (guidance of the program in
                         force, THROT), outputs after the computation delay (:func:`lgc_timers`, at the tick
                         the computer publishes in OUT_WAKE);
  ROD pass every 1 s  -- in P66 (:func:`rod_step`), THROT with dt = 1 s, output after its delay;
  DAP every 0.1 s     -- the reference gimbal angles move by a twentieth of the ATT increment
                         (:func:`dap_cycle`, R-695 15.29).
Sequence: P63 keyed (ignition algorithm, :func:`lgc_start`), ullage 7.5 s before ignition,
DPS ignition at minimum thrust, throttle-up at GUIDTIME (FEXT pulses), P63 braking guidance, P64
approach guidance (LPD redesignation), P65 (Luminary 099 automatic velocity nulling) or P66
(rate of descent), the crew's takeover to P66.

The computer's memory is a :class:`LGCState` (float arrays with named slots); it talks to the rest
only through a :class:`~apollo_descent.lgc.interface.ComputerIO`.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel
from ..vec import cross, dot, norm, put_identity, put_matrix, put_row, put_rows, scale, sub, unit
from .attitude import att, dap_increments
from .guidance import P63, P64, guidance_pass, guidance_state, landing_site_update, thrust_acceleration_command
from .ignition import gravity, ignition_algorithm_into, kepler_rv
from .interface import (
    DL_FIRST_PASS_DTH,
    DL_GTC,
    DL_GUIDTIME,
    DL_IGN_ALARM,
    DL_IGN_ITERS,
    DL_IGN_RG_Y,
    DL_IGN_VG_X,
    DL_IGN_VG_Y,
    DL_IGN_VG_Z,
    DL_LPD,
    DL_LR_NREJ_H,
    DL_LR_NREJ_V,
    DL_LR_NUSED_H,
    DL_LR_NUSED_V,
    DL_MEST,
    DL_NAV_PHASE,
    DL_NAV_PROGRAM,
    DL_P63_MASS,
    DL_P63_RG_X,
    DL_P63_RG_Y,
    DL_P63_RG_Z,
    DL_P63_T,
    DL_P63_VG_X,
    DL_P63_VG_Y,
    DL_P63_VG_Z,
    DL_PASS_NEW,
    DL_PASS_PHASE,
    DL_PASS_REDES,
    DL_PASS_TT,
    DL_POLICY,
    DL_RBRIG_X,
    DL_RBRIG_Z,
    DL_T_LAST_P63,
    DL_TIG,
    DL_TT,
    DL_TTHROTA,
    DL_TTHROTA_INTERP,
    DL_VBRIG,
    DV_LP,
    DV_RG,
    DV_RN,
    DV_SITE_SHIFT,
    DV_UNFCP,
    DV_UNFCP_IGN,
    DV_VG,
    DV_VMOONP,
    DV_VN,
    E_P64,
    E_P65,
    E_P66,
    E_REDESIGNATION,
    E_ROD_CLICK,
    E_THROTTLE_RECOVERY,
    E_THROTTLE_UP,
    IN_LPD_AZ,
    IN_LPD_EL,
    IN_T,
    OUT_ENGINE_ON,
    OUT_PROGRAM,
    OUT_SEQ,
    OUT_THR_NEW,
    OUT_THR_PULSES,
    OUT_ULLAGE,
    OUT_WAKE,
    PIPA_ACC,
    PIPA_READ,
    PIPA_ROD,
    REF_ANGLES,
    REF_RATES,
    post_alarm,
    post_event,
)
from .memory import (
    LRRV_CBP_U,
    M_CBP_PIP,
    M_CGP,
    S_DAP_ALPHA,
    S_DELAY,
    S_DFA_N,
    S_DFAPCT,
    S_FCOLD,
    S_FIRST_PASS,
    S_GTC_PREV,
    S_K_IGN,
    S_K_OUT,
    S_K_ROD,
    S_K_ROD_OUT,
    S_K_ULLAGE,
    S_K_ZOOM,
    S_LR_ON,
    S_MU,
    S_N_DAP,
    S_N_DELAY,
    S_N_ROD,
    S_N_ROD_DELAY,
    S_N_SERV,
    S_NROD,
    S_OUT_ATT,
    S_OUT_FLAG,
    S_OUT_PENDING,
    S_OUT_PULSES,
    S_OUT_THR,
    S_PHASE,
    S_RAMP_LEFT,
    S_RECOVERED,
    S_ROD_DELAY,
    S_ROD_PULSES,
    S_SALT,
    S_T_LAST_CMD,
    S_T_PIP_LAST,
    S_T_PREV_PASS,
    S_T_ROD_PREV,
    S_T_START,
    S_TERRAIN,
    S_TO_P66,
    S_TOLD,
    S_TT,
    S_UNFRB_Y,
    S_UNFRB_Z,
    S_VDG_X,
    V_AFCP,
    V_AFP,
    V_DGRAMP,
    V_GPN,
    V_LP,
    V_OUT_UNFCP,
    V_OUT_UNWCP,
    V_RN,
    V_THRB,
    V_VMOONP,
    V_VN,
    V_WM,
)
from .navigation import (
    LR_NREJ_H,
    LR_NREJ_V,
    LR_NUSED_H,
    LR_NUSED_V,
    LR_PERMIT,
    average_g,
    lr_beams_nb_into,
    lr_init_into,
    lr_read_reset,
    lr_read_setup,
    mass_update,
    r12,
)
from .terminal import p65_velocity_nulling, p66_horizontal, rod_pass
from .throttle import throt, throttle_up_init


@kernel(inline="always")
def throttle_command(S, OUT, npulses, t):
    """The hand-over of a throttle command to the DECA (the one place it is written): the signed
    pulse count replaces what the DECA has not yet issued; the command time feeds THROT (18.3)."""
    OUT[OUT_THR_PULSES] = npulses
    OUT[OUT_THR_NEW] = 1.0
    S[S_T_LAST_CMD] = t


@kernel
def lgc_start(st, io, K, Rn, Vn, TLAND, LP0, TGB, IGN, mest0, h, MU, OMEGA, opts):
    """P63 keyed at clock 0: run the ignition algorithm (Fig 11) from the onboard state (Rn, Vn)
    and set up the schedule in clock ticks of h. ``opts`` = (LR installed, V57 in effect, terrain
    model, computation delay s, ROD delay s, DAP angular acceleration rad/s^2).

    Returns (ignition alarm (0: none), SERVICER start time). The ignition results are in DL, the
    thrust direction of the ignition attitude in DLV[DV_UNFCP_IGN]. Call :func:`lgc_coast` next."""
    S, V, M, DL = st.S, st.V, st.M, io.DL
    V[V_WM, 0] = 0.0
    V[V_WM, 1] = OMEGA
    V[V_WM, 2] = 0.0
    S[S_MU] = MU
    # no CDU reading yet: the ignition algorithm's guidance passes take the identity attitude (its memory
    # is filled at the SERVICER start, lgc_coast); the guidance frame is found in its own memory M_CGP
    put_identity(M[M_CBP_PIP])
    (GUIDTIME, UNFCP, LP_ign, tOLD, TT, RPg, VPg, RGg, VGg, n_ign, ign_alarm) = ignition_algorithm_into(
        M[M_CGP], M[M_CBP_PIP], 0.0, Rn, Vn, TLAND, LP0, TGB, IGN[0], IGN[1], IGN[2], IGN[3], IGN[4], IGN[5], mest0,
        V[V_WM], MU, K)
    for i in range(3):
        V[V_LP, i] = LP_ign[i]
        io.DLV[DV_UNFCP_IGN, i] = UNFCP[i]
    S[S_TOLD] = tOLD
    S[S_TT] = TT
    DL[DL_IGN_ITERS] = n_ign
    DL[DL_IGN_ALARM] = ign_alarm
    DL[DL_RBRIG_X] = RGg[0]
    DL[DL_RBRIG_Z] = RGg[2]
    DL[DL_VBRIG] = norm(VGg)
    DL[DL_IGN_RG_Y] = RGg[1]
    DL[DL_IGN_VG_X] = VGg[0]
    DL[DL_IGN_VG_Y] = VGg[1]
    DL[DL_IGN_VG_Z] = VGg[2]
    DL[DL_MEST] = mest0
    if ign_alarm != 0:
        return ign_alarm, 0.0
    TIG = GUIDTIME - K.ZOOMTIME
    DL[DL_GUIDTIME] = GUIDTIME
    DL[DL_TIG] = TIG
    t_start = servicer_start_time(GUIDTIME, K)
    S[S_LR_ON] = opts[0]
    S[S_TERRAIN] = opts[2]
    S[S_DELAY] = opts[3]
    S[S_ROD_DELAY] = opts[4]
    S[S_DAP_ALPHA] = opts[5]
    lr_init_into(st.LRS, opts[1] > 0.5, K)
    lr_beams_nb_into(st.LRB, False, K)
    # the schedule in clock ticks
    S[S_T_START] = t_start
    S[S_N_DAP] = int(round(0.1 / h))
    S[S_N_SERV] = int(round(2.0 / h))
    S[S_N_ROD] = int(round(1.0 / h))
    S[S_N_DELAY] = int(round(opts[3] / h))
    S[S_N_ROD_DELAY] = int(round(opts[4] / h))
    lr_read_setup(S, K, h)
    S[S_SALT] = int(round(0.04 / h))
    S[S_K_ULLAGE] = int(round((TIG - K.ULLAGE - t_start) / h))
    S[S_K_IGN] = int(round((TIG - t_start) / h))
    S[S_K_ZOOM] = int(round((GUIDTIME - t_start) / h))
    S[S_K_OUT] = -1
    S[S_K_ROD] = -1
    S[S_K_ROD_OUT] = -1
    S[S_T_LAST_CMD] = -1e9
    S[S_FIRST_PASS] = 1.0
    S[S_GTC_PREV] = np.nan
    S[S_T_PREV_PASS] = np.nan
    S[S_T_PIP_LAST] = t_start
    DL[DL_LPD] = np.nan
    DL[DL_GTC] = np.nan
    DL[DL_POLICY] = 0.0
    DL[DL_TT] = -1e9
    DL[DL_FIRST_PASS_DTH] = np.nan
    io.OUT[OUT_PROGRAM] = 0.0
    io.OUT[OUT_WAKE] = -1.0
    io.OUT[OUT_SEQ] = S[S_K_ULLAGE] if S[S_K_ULLAGE] >= 0 else S[S_K_IGN]
    return 0, t_start


@kernel
def servicer_start_time(GUIDTIME, K):
    """SERVICER (average-G) starts 30 s before ignition, on the 2 s grid of GUIDTIME (clock s)."""
    t_start = GUIDTIME - 2.0 * math.ceil((K.ZOOMTIME + 30.0) / 2.0)
    if t_start < 0.0:
        t_start = GUIDTIME - 2.0 * math.floor(GUIDTIME / 2.0)
    return t_start


@kernel
def lgc_coast(st, io, Rn, Vn, t_start, thB):
    """Coast the onboard state from P63 keying to the SERVICER start (conic) and read the CDUs
    there: the DAP reference takes the gimbal angles ``thB``, the attitude memory io.CBP."""
    MU = st.S[S_MU]
    Rc, Vc, _ = kepler_rv(Rn, Vn, t_start, MU)
    V = st.V
    put_row(V, V_RN, Rc)
    put_row(V, V_VN, Vc)
    put_row(V, V_GPN, gravity(Rc, MU))
    put_row(V, V_THRB, thB)
    put_matrix(st.M[M_CBP_PIP], io.CBP)
    for i in range(3):
        for j in range(3):
            st.LRRV[LRRV_CBP_U + i, j] = io.CBP[i, j]


@kernel(inline="always")
def lgc_sequence(S, OUT, k):
    """Engine sequencing at clock tick k: ullage on at k_ullage, DPS ignition at k_ign. Returns 1 on
    the ullage tick, 2 on the ignition tick, 0 otherwise (the OUT discretes say the same)."""
    if k == S[S_K_ULLAGE]:
        OUT[OUT_ULLAGE] = 1.0
        OUT[OUT_SEQ] = S[S_K_IGN]
        return 1
    if k == S[S_K_IGN]:
        OUT[OUT_ULLAGE] = 0.0
        OUT[OUT_ENGINE_ON] = 1.0
        OUT[OUT_SEQ] = -1.0
        return 2
    return 0


# ---------------------------------------------------------------------------------------------
# crew keys and switches
# ---------------------------------------------------------------------------------------------
@kernel(inline="always")
def key_rod(S, OUT, EVQ, clicks):
    """ROD switch: in P66 the clicks change the desired altitude rate (and are reported); in P64 or
    P65 the switch starts P66 (the crew's takeover)."""
    phase = S[S_PHASE]
    if phase == 66:
        S[S_NROD] += int(clicks)
        post_event(OUT, EVQ, E_ROD_CLICK, clicks, np.nan)
    elif phase == 64 or phase == 65:
        S[S_TO_P66] = 1.0


@kernel(inline="always")
def key_lr_permit(LRS, permit):
    """V57 (permit = 1) / V58 (0): landing-radar updates permitted or inhibited."""
    LRS[LR_PERMIT] = permit


@kernel(inline="always")
def switch_attitude_hold(S):
    """The attitude-hold / PGNS mode switch with the ROD switch: in P64 or P65 the computer goes to P66."""
    phase = S[S_PHASE]
    if phase == 64 or phase == 65:
        S[S_TO_P66] = 1.0


# ---------------------------------------------------------------------------------------------
# SERVICER
# ---------------------------------------------------------------------------------------------
@kernel(forceinline=True)
def servicer_navigate(S, V, M, LRS, LRB, LRR, LRRV, IN, PIPA, CBP, OUT, DL, DLV, EVQ, ALQ, K, ABSC, SLOPE):
    """The SERVICER's navigation at a PIPA read (clock IN_T, PIPA row PIPA_READ): average-G and
    mass update, R12 landing-radar incorporation; the state goes to the downlink (DV_RN, DV_VN,
    DV_LP) with the program in force (DL_NAV_PHASE, DL_NAV_PROGRAM)."""
    t = IN[IN_T]
    dv = (PIPA[PIPA_READ, 0], PIPA[PIPA_READ, 1], PIPA[PIPA_READ, 2])
    dts = t - S[S_T_PIP_LAST]
    Rn1, Vn1, GPn1 = average_g(V[V_RN], V[V_VN], V[V_GPN], dv, dts, S[S_MU])
    put_row(V, V_RN, Rn1)
    put_row(V, V_VN, Vn1)
    put_row(V, V_GPN, GPn1)
    DL[DL_MEST] = mass_update(DL[DL_MEST], dv, K.DPSVEX)
    put_row(V, V_AFP, scale(1.0 / dts, dv))
    S[S_T_PIP_LAST] = t
    for i in range(3):
        for j in range(3):
            M[M_CBP_PIP, i, j] = CBP[i, j]
    if S[S_LR_ON] > 0.5 and S[S_PHASE] > 0:
        r12(S, V, M, LRS, LRB, LRR, LRRV, IN, OUT, DL, EVQ, ALQ, K, ABSC, SLOPE, t)
    lr_read_reset(V, LRR, LRRV, t)
    for i in range(3):
        DLV[DV_RN, i] = V[V_RN, i]
        DLV[DV_VN, i] = V[V_VN, i]
        DLV[DV_LP, i] = V[V_LP, i]
    DL[DL_NAV_PHASE] = S[S_PHASE]
    DL[DL_NAV_PROGRAM] = OUT[OUT_PROGRAM]


@kernel
def throttle_up(S, OUT, EVQ, K, t):
    """GUIDTIME: P63 guidance starts; throttle-up with FEXT pulses, FCOLD = 0, dFA = 0 ([L099 FLATOUT])."""
    npulses, FCOLD, dFApct = throttle_up_init(K)
    S[S_PHASE] = P63
    S[S_FCOLD] = FCOLD
    S[S_DFAPCT] = dFApct
    throttle_command(S, OUT, npulses, t)
    post_event(OUT, EVQ, E_THROTTLE_UP, 0.0, np.nan)


@kernel
def servicer_sequence(S, V, IN, PIPA, OUT, DLV, EVQ, K, k):
    """Program sequencing at the start of a pass: throttle-up at k_zoom, the crew's P66, and the
    first pass of a new program (its event; P66 entry resets THROT and takes VDG_X, VMOONP)."""
    t = IN[IN_T]
    if k == S[S_K_ZOOM]:
        throttle_up(S, OUT, EVQ, K, t)
    phase = S[S_PHASE]
    if S[S_TO_P66] > 0.5 and (phase == 64 or phase == 65):
        phase = 66
        S[S_PHASE] = 66
    if phase != OUT[OUT_PROGRAM]:
        OUT[OUT_PROGRAM] = phase
        if phase == 64:
            post_event(OUT, EVQ, E_P64, 0.0, np.nan)
        elif phase == 65:
            post_event(OUT, EVQ, E_P65, 0.0, np.nan)
        elif phase == 66:
            post_event(OUT, EVQ, E_P66, 0.0, np.nan)
            # P66 entry (L099 STARTP66): VDG_X <- altitude rate, THROT memory reset, surface
            # velocity computed once
            put_row(V, V_VMOONP, cross(V[V_WM], V[V_RN]))
            put_row(DLV, DV_VMOONP, V[V_VMOONP])
            S[S_VDG_X] = dot(V[V_VN], unit(V[V_RN]))
            S[S_FCOLD] = 0.0
            S[S_DFAPCT] = 0.0
            S[S_DFA_N] = 0.0
            S[S_T_ROD_PREV] = t
            PIPA[PIPA_ROD, :] = 0.0


@kernel
def p65(RP, VP, GP, LP, CGP, WMOONP, MASS, K):
    """Luminary 099 P65: Fig 6's thrust computation with the velocity-nulling ACG."""
    RG, VG = guidance_state(RP, VP, LP, CGP, WMOONP)
    ACG = p65_velocity_nulling(VG, K)
    AFCP, UNFCP = thrust_acceleration_command(ACG, CGP, GP, MASS, K)
    return AFCP, UNFCP, RG, VG


@kernel(inline="always")
def _steer(S, V, AF, UNF, UNW, flag):
    """Keep a pass's thrust command and its attitude command for the output after the delay."""
    put_row(V, V_AFCP, AF)
    put_row(V, V_OUT_UNFCP, UNF)
    put_row(V, V_OUT_UNWCP, UNW)
    S[S_OUT_FLAG] = flag
    S[S_OUT_ATT] = 1.0


@kernel
def guide_p63_p64(S, V, M, IN, OUT, DL, DLV, EVQ, ALQ, K, TGB, TGA, t):
    """One P63/P64 pass: redesignation (P64), Fig 6 guidance, downlink, program switching."""
    phase = int(S[S_PHASE])
    TG = TGB if phase == P63 else TGA
    WM = V[V_WM]
    TIG = DL[DL_TIG]
    NCAZ = IN[IN_LPD_AZ]
    NCEL = IN[IN_LPD_EL]
    dAZ = 0.0
    dEL = 0.0
    if phase == P64 and (NCAZ != 0 or NCEL != 0):
        permitted = K.REDES_UNTIL_P66 > 0.5 or abs(S[S_TT]) > K.TCGFAPPR + K.TREDES_MARGIN
        if permitted:
            dAZ = NCAZ * K.DAZ
            dEL = NCEL * K.DEL
            post_event(OUT, EVQ, E_REDESIGNATION, NCAZ, NCEL)
    # (6.2) fetch and reset the accumulators (counts outside the window are lost)
    IN[IN_LPD_AZ] = 0.0
    IN[IN_LPD_EL] = 0.0
    LP_in = landing_site_update(V[V_LP], t - S[S_TOLD], WM)
    AF, UNF, UNW, LPn, tOLD, TT, CGPn, RG, VG, thetaLPD, galarm = guidance_pass(
        t, V[V_RN], V[V_VN], V[V_GPN], M[M_CBP_PIP], DL[DL_MEST], dAZ, dEL, phase, TG, V[V_LP], S[S_TOLD],
        S[S_TT], M[M_CGP], WM, K)
    put_row(V, V_LP, LPn)
    put_rows(M[M_CGP], CGPn)
    S[S_TOLD] = tOLD
    S[S_TT] = TT
    DL[DL_LPD] = thetaLPD
    redes = dAZ != 0.0 or dEL != 0.0
    if redes:
        put_row(DLV, DV_SITE_SHIFT, sub(V[V_LP], LP_in))
    DL[DL_PASS_NEW] = 1.0
    DL[DL_PASS_PHASE] = phase
    DL[DL_PASS_TT] = TT
    DL[DL_PASS_REDES] = 1.0 if redes else 0.0
    put_row(DLV, DV_RG, RG)
    put_row(DLV, DV_VG, VG)
    put_row(DLV, DV_UNFCP, UNF)
    if galarm != 0:
        post_alarm(OUT, ALQ, galarm)
        S[S_OUT_ATT] = 0.0
        S[S_OUT_THR] = 0.0
    else:
        if S[S_FIRST_PASS] > 0.5:
            S[S_FIRST_PASS] = 0.0
            DL[DL_FIRST_PASS_DTH] = math.acos(min(1.0, max(-1.0, dot(UNF, M[M_CBP_PIP, 0]))))
        # window pointing only below 30 000 ft in P63 (X-axis override inhibited)
        if phase == P63 and norm(V[V_RN]) - norm(V[V_LP]) > K.XOVERRIDE_ALT:
            _steer(S, V, AF, UNF, M[M_CBP_PIP, 2], 0)
        else:
            _steer(S, V, AF, UNF, UNW, 1)
        S[S_OUT_THR] = 1.0
    DL[DL_TT] = TT
    if phase == P63:
        DL[DL_T_LAST_P63] = t - TIG
        DL[DL_P63_RG_X] = RG[0]
        DL[DL_P63_RG_Z] = RG[2]
        DL[DL_P63_VG_X] = VG[0]
        DL[DL_P63_VG_Z] = VG[2]
        DL[DL_P63_RG_Y] = RG[1]
        DL[DL_P63_VG_Y] = VG[1]
        DL[DL_P63_MASS] = DL[DL_MEST]
        DL[DL_P63_T] = TT
    # phase switching: the next pass runs the next program
    if phase == P63 and TT > -K.TENDBRAK:
        S[S_PHASE] = P64
        S[S_TT] = TT + K.DELTTFAP
    elif phase == P64 and TT > -K.TENDAPPR:
        S[S_PHASE] = 65 if (K.P65_AUTO > 0.5 and S[S_TO_P66] < 0.5) else 66


@kernel
def servicer_throttle(S, V, OUT, DL, EVQ, K, t):
    """THROT for the 2 s programs (Fig 18), and the throttle-recovery event (policy 3)."""
    mest = DL[DL_MEST]
    AFCmag = norm(V[V_AFCP])
    GTC = 100.0 * mest * AFCmag / K.FRATED
    DL[DL_GTC] = GTC
    npulses, FCr, FCOLD, dFApct, dFA_N, FA, policy = throt(
        AFCmag, norm(V[V_AFP]), mest, S[S_DFAPCT], S[S_FCOLD], t, t + S[S_DELAY], 2.0, S[S_T_LAST_CMD], K)
    S[S_FCOLD] = FCOLD
    S[S_DFAPCT] = dFApct
    S[S_DFA_N] = dFA_N
    DL[DL_POLICY] = policy
    S[S_OUT_PULSES] = npulses
    T_last = DL[DL_TT]
    if policy == 3 and S[S_RECOVERED] < 0.5:
        S[S_RECOVERED] = 1.0
        post_event(OUT, EVQ, E_THROTTLE_RECOVERY, GTC, np.nan)
        DL[DL_TTHROTA] = T_last
        # where the guidance thrust command crossed LOWCRIT, linear between the last maximum-thrust
        # pass and this one (removes the 2-s pass quantisation)
        gtc_prev = S[S_GTC_PREV]
        if gtc_prev == gtc_prev and GTC != gtc_prev:
            DL[DL_TTHROTA_INTERP] = S[S_T_PREV_PASS] + (K.LOWCRIT - gtc_prev) / (GTC - gtc_prev) * (
                T_last - S[S_T_PREV_PASS])
    if OUT[OUT_PROGRAM] == P63:
        S[S_GTC_PREV] = GTC
        S[S_T_PREV_PASS] = T_last


@kernel(forceinline=True)
def servicer_guide(S, V, M, IN, ACA, OUT, DL, DLV, EVQ, ALQ, K, TGB, TGA, k):
    """Guidance of the program in force (P63/P64 Fig 6, P65, P66 horizontal Fig 12 or the
    commander's hand controller), THROT, and the output time after the computation delay."""
    t = IN[IN_T]
    phase = S[S_PHASE]
    if phase == P63 or phase == P64:
        guide_p63_p64(S, V, M, IN, OUT, DL, DLV, EVQ, ALQ, K, TGB, TGA, t)
    elif phase == 65:
        AF, UNF, RG, VG = p65(V[V_RN], V[V_VN], V[V_GPN], V[V_LP], M[M_CGP], V[V_WM], DL[DL_MEST], K)
        _steer(S, V, AF, UNF, M[M_CBP_PIP, 2], 0)
        S[S_OUT_THR] = 1.0
        DL[DL_LPD] = np.nan
    elif phase == 66:
        # horizontal channel (Fig 12, or the commander's manual nulling in Luminary 099)
        if K.P66_AUTO_HORIZONTAL > 0.5:
            AF, UNF = p66_horizontal(V[V_VN], V[V_VMOONP], V[V_AFCP], K)
        else:
            AF = (ACA[0], ACA[1], ACA[2])
            UNF = unit(AF)
        _steer(S, V, AF, UNF, M[M_CBP_PIP, 2], 0)
        S[S_OUT_THR] = 0.0  # THROT is driven by the ROD passes in P66
        DL[DL_LPD] = np.nan
        # ROD passes: right after this pass, then every 1 s
        S[S_K_ROD] = k + S[S_N_DELAY]
    if S[S_OUT_THR] > 0.5:
        servicer_throttle(S, V, OUT, DL, EVQ, K, t)
    if S[S_OUT_ATT] > 0.5 or S[S_OUT_THR] > 0.5:
        S[S_OUT_PENDING] = 1.0
        S[S_K_OUT] = k + S[S_N_DELAY]
    next_wake(S, OUT)


@kernel
def servicer_output(S, V, M, OUT, ALQ, K, t):
    """The SERVICER pass's outputs after the computation delay: the throttle command, and ATT
    (Fig 15) whose gimbal increment the DAP applies in twenty steps."""
    S[S_OUT_PENDING] = 0.0
    if S[S_OUT_THR] > 0.5:
        throttle_command(S, OUT, S[S_OUT_PULSES], t)
        S[S_OUT_THR] = 0.0
    if S[S_OUT_ATT] > 0.5:
        a = S[S_DAP_ALPHA]
        alpha = (a, a, a)
        dG, omega, lagang, thCG, a401, FLAGo, UNFRB_Y, UNFRB_Z = att(
            V[V_OUT_UNFCP], V[V_OUT_UNWCP], int(S[S_OUT_FLAG]), M[M_CBP_PIP], V[V_THRB], S[S_UNFRB_Y],
            S[S_UNFRB_Z], V[V_AFP], alpha, K)
        S[S_UNFRB_Y] = UNFRB_Y
        S[S_UNFRB_Z] = UNFRB_Z
        if a401:
            post_alarm(OUT, ALQ, 401)
        put_row(V, V_DGRAMP, dap_increments(dG))
        S[S_RAMP_LEFT] = 20
        S[S_OUT_ATT] = 0.0


@kernel
def rod_step(S, V, PIPA, CBP, DL, K, k, t):
    """One P66 ROD pass (Fig 13 then THROT with dt = 1 s), at the sample instant t."""
    S[S_K_ROD] = k + S[S_N_ROD]
    # sample-instant velocity: last SERVICER state + PIPA since then + gravity
    dts = t - S[S_T_PIP_LAST]
    VS = (V[V_VN, 0] + PIPA[PIPA_ACC, 0] + V[V_GPN, 0] * dts, V[V_VN, 1] + PIPA[PIPA_ACC, 1] + V[V_GPN, 1] * dts,
          V[V_VN, 2] + PIPA[PIPA_ACC, 2] + V[V_GPN, 2] * dts)
    up = unit(V[V_RN])
    dtr = t - S[S_T_ROD_PREV]
    if dtr <= 0.0:
        dtr = 1.0
    AFv = scale(1.0 / dtr, PIPA[PIPA_ROD])
    PIPA[PIPA_ROD, :] = 0.0
    S[S_T_ROD_PREV] = t
    # NOTE: PIPA_ROD accumulates PIPA increments unquantised (ROD reads the counters asynchronously;
    # the quantum is 1 cm/s, immaterial at 1 s)
    mest = DL[DL_MEST]
    CBXX = dot(CBP[0], up)
    AFC, VDG_X = rod_pass(dot(AFv, up), dot(V[V_GPN], up), S[S_DFA_N], mest, CBXX, dot(VS, up), S[S_VDG_X],
                          S[S_NROD], K)
    S[S_VDG_X] = VDG_X
    S[S_NROD] = 0.0
    DL[DL_GTC] = 100.0 * mest * AFC / K.FRATED
    npulses, FCr, FCOLD, dFApct, dFA_N, FA, policy = throt(
        AFC, norm(AFv), mest, S[S_DFAPCT], S[S_FCOLD], t, t + S[S_ROD_DELAY], 1.0, S[S_T_LAST_CMD], K)
    S[S_FCOLD] = FCOLD
    S[S_DFAPCT] = dFApct
    S[S_DFA_N] = dFA_N
    DL[DL_POLICY] = policy
    S[S_ROD_PULSES] = npulses
    S[S_K_ROD_OUT] = k + S[S_N_ROD_DELAY]


@kernel(forceinline=True)
def dap_cycle(S, V, DAPREF):
    """DAP (every 0.1 s): the reference gimbal angles take one twentieth of the ATT increment
    (15.29); the attitude command goes to DAPREF (angles, rates). Before throttle-up the attitude
    is held."""
    for i in range(3):
        DAPREF[REF_RATES, i] = 0.0
    if S[S_RAMP_LEFT] > 0:
        for i in range(3):
            V[V_THRB, i] += V[V_DGRAMP, i]
            DAPREF[REF_RATES, i] = V[V_DGRAMP, i] / 0.1
        S[S_RAMP_LEFT] -= 1
    if S[S_PHASE] == 0:
        for i in range(3):
            DAPREF[REF_RATES, i] = 0.0
    for i in range(3):
        DAPREF[REF_ANGLES, i] = V[V_THRB, i]


@kernel
def next_wake(S, OUT):
    """Publish the tick of the next timed task (OUT_WAKE): the SERVICER's delayed output, the next
    P66 ROD pass, the ROD pass's output; -1 when none is pending."""
    w = -1.0
    if S[S_OUT_PENDING] > 0.5:
        w = S[S_K_OUT]
    if S[S_PHASE] == 66 and S[S_K_ROD] >= 0.0 and (w < 0.0 or S[S_K_ROD] < w):
        w = S[S_K_ROD]
    if S[S_K_ROD_OUT] >= 0.0 and (w < 0.0 or S[S_K_ROD_OUT] < w):
        w = S[S_K_ROD_OUT]
    OUT[OUT_WAKE] = w


@kernel(forceinline=True)
def lgc_timers(S, V, M, IN, PIPA, CBP, OUT, DL, ALQ, K, k):
    """The computer's timed tasks at clock tick k (the scheduler calls it at OUT_WAKE): the
    SERVICER's delayed outputs, the P66 ROD pass and its output."""
    t = IN[IN_T]
    if S[S_OUT_PENDING] > 0.5 and k == S[S_K_OUT]:
        servicer_output(S, V, M, OUT, ALQ, K, t)
    if S[S_PHASE] == 66 and k == S[S_K_ROD]:
        rod_step(S, V, PIPA, CBP, DL, K, k, t)
    if k == S[S_K_ROD_OUT]:
        throttle_command(S, OUT, S[S_ROD_PULSES], t)
        S[S_K_ROD_OUT] = -1
    next_wake(S, OUT)


@kernel
def downlink_final(LRS, DL):
    """The landing-radar counters into the downlink (read at the end of a flight)."""
    DL[DL_LR_NREJ_H] = LRS[LR_NREJ_H]
    DL[DL_LR_NREJ_V] = LRS[LR_NREJ_V]
    DL[DL_LR_NUSED_H] = LRS[LR_NUSED_H]
    DL[DL_LR_NUSED_V] = LRS[LR_NUSED_V]
