"""Onboard navigation, inertial part (the LGC's SERVICER, every 2 s; docs/equations.md#navigation).

The state vector is advanced by the average-G method from the PIPA velocity increment measured
over the pass, with gravity averaged between the old and new positions, and the mass estimate is
decremented by the rocket equation from the measured velocity change. R12, the landing-radar
incorporation of the SERVICER pass (:func:`r12`), updates the state from the altimeter and the
velocity sensor once the LM is below 50 000 ft, and repositions the antenna at high gate.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel
from ..lr_geometry import altimeter_beam, antenna_to_body_rows
from ..vec import axpy, cross, dot, mtxv, norm, put_row, sub, unit
from .ignition import gravity
from .interface import (
    DL_DH,
    DL_HMEAS,
    DL_TT,
    E_ANT_POS2,
    E_HIGH_GATE,
    E_LR_ALT_USED,
    E_LR_VEL_USED,
    IN_LR_ALT_COUNTS,
    IN_LR_ALT_GOOD,
    IN_LR_ALT_LOW,
    IN_LR_POS2,
    OUT_ANT_POS2,
    PIPA_ACC,
    post_alarm,
    post_event,
)
from .memory import (
    LRR_ALLGOOD,
    LRR_T_PREV,
    LRR_T_U,
    LRR_VN,
    LRRV_CBP_U,
    LRRV_DVU,
    LRRV_GPREV,
    LRRV_VPREV,
    LRRV_VSUM,
    M_CBP_PIP,
    M_CGP,
    S_LRV_DT,
    S_LRV_KS,
    S_LRV_SAME,
    S_MU,
    S_N_SERV,
    S_PHASE,
    S_SALT,
    S_TERRAIN,
    V_GPN,
    V_LP,
    V_RN,
    V_VN,
    V_WM,
)


@kernel
def average_g(RP, VP, GP, DV, dt, MU):
    """Average-G update over ``dt`` with PIPA increment ``DV`` (platform, m/s).

    R1 = R0 + dt (V0 + DV/2 + G0 dt/2);  G1 = g(R1);  V1 = V0 + DV + dt (G0 + G1)/2.
    Returns (RP, VP, GP) at the new PIPA time.
    """
    R1 = (RP[0] + dt * (VP[0] + 0.5 * DV[0] + 0.5 * dt * GP[0]),
          RP[1] + dt * (VP[1] + 0.5 * DV[1] + 0.5 * dt * GP[1]),
          RP[2] + dt * (VP[2] + 0.5 * DV[2] + 0.5 * dt * GP[2]))
    G1 = gravity(R1, MU)
    V1 = (VP[0] + DV[0] + 0.5 * dt * (GP[0] + G1[0]),
          VP[1] + DV[1] + 0.5 * dt * (GP[1] + G1[1]),
          VP[2] + DV[2] + 0.5 * dt * (GP[2] + G1[2]))
    return R1, V1, G1


@kernel
def mass_update(MASS, DV, DPSVEX):
    """[L099 SERVICER MASSMON] m <- m - m |DV| / VEX (first order of the rocket equation per pass)."""
    return MASS - MASS * norm(DV) / DPSVEX


# ---------------------------------------------------------------------------------------------
# Landing-radar incorporation (SERVICER R12; docs/equations.md#r12)
# ---------------------------------------------------------------------------------------------

XI = math.radians(20.38)  # altimeter beam 20.38 deg from -XA toward -ZA [L099 HBEAMANT]

# slots of the LR memory array carried between passes
LR_READLR = 0  # 1.0 once HCALC < 50 000 ft
LR_PERMIT = 1  # crew permission (V57 sets, V58 clears)
LR_STIL_H = 2  # good altitude readings still to discard (STILBAD)
LR_STIL_V = 3  # good velocity readings still to discard
LR_VSELECT = 4  # next velocity axis: 0 = X, 1 = Y, 2 = Z (cycling X -> Y -> Z)
LR_POSTHG = 5  # past high gate (reasonableness test armed)
LR_NOREAD = 6  # repositioning in progress: no LR reading
LR_TREPOS = 7  # time repositioning started
LR_POS2 = 8  # onboard beam set of position 2 in use
LR_LASTLOW = 9  # low-scale discrete of the previous altitude reading (-1 none)
LR_ALARM523 = 10
LR_NREJ_H = 11  # rejected altitude readings
LR_NREJ_V = 12
LR_DH = 13  # last displayed Delta-H (LR minus computed altitude), m
LR_DV = 14  # last velocity innovation, m/s
LR_WH = 15
LR_WV = 16
LR_NUSED_H = 17
LR_NUSED_V = 18
LR_HGOOD = 19  # 1.0 once the first altitude reading was used
LR_VGOOD = 20
LR_HMEAS = 21  # last measured altitude along the vertical, m
LR_N = 24

@kernel
def lr_init_into(LRS, permit, K):
    """LR memory at P63 (SETPOS1: both STILBAD counters at 2, VSELECT at X), written into the computer's
    LR memory ``LRS`` (its first LR_N slots)."""
    for i in range(LR_N):
        LRS[i] = 0.0
    LRS[LR_PERMIT] = 1.0 if permit else 0.0
    LRS[LR_STIL_H] = K.STILBAD
    LRS[LR_STIL_V] = K.STILBAD
    LRS[LR_LASTLOW] = -1.0
    LRS[LR_DH] = np.nan
    LRS[LR_DV] = np.nan
    LRS[LR_HMEAS] = np.nan


@kernel
def lr_beams_nb(position2, K):
    """Onboard beam vectors in NB axes from the pad-loaded antenna angles ([L099 SETPOS]):
    rows HBEAM, VX, VY, VZ (the altimeter beam and the antenna axes)."""
    B = np.empty((4, 3))
    lr_beams_nb_into(B, position2, K)
    return B


@kernel
def lr_beams_nb_into(LRB, position2, K):
    """:func:`lr_beams_nb` written into the computer's (4, 3) beam memory ``LRB``."""
    if position2:
        M = antenna_to_body_rows(K.LRALPHA2, K.LRBETA2)
    else:
        M = antenna_to_body_rows(K.LRALPHA, K.LRBETA1)
    b4 = altimeter_beam(XI)
    for i in range(3):
        Mi = M[i]
        LRB[0, i] = Mi[0] * b4[0] + Mi[1] * b4[1] + Mi[2] * b4[2]
        LRB[1, i] = Mi[0]
        LRB[2, i] = Mi[1]
        LRB[3, i] = Mi[2]


@kernel
def lr_altitude_update(RP, counts_low, HBEAM_NB, CBP, LAND_R, post_hg, use, terrain_dh, K):
    """POSUPDAT (docs/equations.md#r12-altitude). counts_low: altimeter counts in low-scale units. Returns
    (RP, dH, accepted, W_H, h_meas). ``use``: incorporation permitted (V57 and above HLROFF)."""
    # (1) slant range
    S = K.HSCAL * counts_low
    # (2) measured altitude along the local vertical; HBEAM points down
    HB = mtxv(CBP, HBEAM_NB)
    u = unit(RP)
    h_meas = S * (-dot(HB, u))
    # (3) Delta-H = LR minus computed altitude (displayed, N63)
    HCALC = norm(RP) - LAND_R
    dH = h_meas - HCALC + terrain_dh
    # (5) reasonableness test, armed at high gate
    accepted = True
    if post_hg and abs(dH) >= K.DELQFIX + HCALC / K.ALT_TEST_DIV:
        accepted = False
    # (6) weight by altitude and update along the local vertical
    W = K.LRWH * (1.0 - HCALC / K.LRHMAX) if HCALC < K.LRHMAX else 0.0
    if W < 0.0:
        W = 0.0
    if accepted and use:
        return axpy(W * dH, u, RP), dH, accepted, W, h_meas
    return (RP[0], RP[1], RP[2]), dH, accepted, W, h_meas


@kernel
def lr_velocity_weight(axis, abvel, terminal, K):
    """Velocity-update weight (docs/equations.md#r12-velocity) of antenna axis ``axis`` (0 X, 1 Y, 2 Z) at the inertial
    speed ``abvel``: [L099/L210 VELUPDAT] compares ABVEL = ABVAL(V1S), the pass's inertial speed (MUNRVG), with
    LRVF and LRVMAX, and indexes LRWVZ/Y/X and LRWVFZ/Y/X by VSELECT; LRWVFF in P65/P66/P67."""
    if terminal:
        return K.LRWVFF
    if abvel > K.LRVMAX:
        return 0.0
    if abvel > K.LRVF:
        wv = K.LRWVX if axis == 0 else (K.LRWVY if axis == 1 else K.LRWVZ)
        return wv * (1.0 - abvel / K.LRVMAX)
    return K.LRWVFX if axis == 0 else (K.LRWVFY if axis == 1 else K.LRWVFZ)


@kernel
def lr_velocity_update(VP, VREL_U, VMEAS, axis, VBEAM_P, terminal, use, abvel, K):
    """VELUPDAT (docs/equations.md#r12-velocity), one antenna axis. VMEAS: sum over five samples of (count - 12288);
    VREL_U: the surface-relative velocity the reading is compared with (L099: carried to the mid-read
    time; L210: this pass's V1S - VSURFACE); abvel: the pass's inertial speed |V1S| (the weight's).
    Returns (VP, dV, accepted, W)."""
    if axis == 0:
        scal = K.VXSCAL
    elif axis == 1:
        scal = K.VYSCAL
    else:
        scal = K.VZSCAL
    # (2) measured velocity along the (signed) antenna axis
    Vm = VMEAS * scal / 5.0
    # (4) innovation
    dV = Vm - dot(VREL_U, VBEAM_P)
    # (5) reasonableness test on the surface-relative speed (ABS(VM)/8 of the listing)
    speed = norm(VREL_U)
    accepted = abs(dV) < K.VELTEST_BASE + speed / 8.0
    # (6) weight on the inertial speed, (7) update
    W = lr_velocity_weight(axis, abvel, terminal, K)
    if accepted and use:
        return axpy(W * dV, VBEAM_P, VP), dV, accepted, W
    return (VP[0], VP[1], VP[2]), dV, accepted, W


@kernel
def terrain_model_dh(x, ABSC, SLOPE):
    """L210 terrain model (docs/equations.md#terrain): terrain elevation under the altimeter footprint relative to
    the site, added to Delta-H. x: footprint downrange (negative before the site); ABSC (ascending,
    negative, the last one nearest the site) and SLOPE (dh/dx) of the pad-loaded segments."""
    n = ABSC.shape[0]
    dh = 0.0
    upper = 0.0  # ABSC_{k+1}, with ABSC_n = 0 at the site
    for kk in range(n - 1, -1, -1):
        lo = ABSC[kk]
        xe = x if x > lo else lo
        if xe < upper:
            dh += SLOPE[kk] * (xe - upper)
        if x >= lo:
            break
        upper = lo
    return dh


# ---------------------------------------------------------------------------------------------
# R12: the radar reads between passes and the incorporation in the SERVICER pass
# ---------------------------------------------------------------------------------------------
@kernel
def lr_read_time(K, j):
    """Nominal time of velocity read j (0-4) relative to the PIPA read, s: LRV_T0 + j LRV_DT, with LRV_GAP
    before the third read (L210: the altimeter read between the second and third)."""
    return K.LRV_T0 + j * K.LRV_DT + (K.LRV_GAP if j >= 2 else 0.0)


@kernel
def lr_read_setup(S, K, h):
    """The velocity reads in clock ticks of step ``h``, from the constant set's timing (not from the step):
    read j is taken at the last tick at or before its nominal time and the truth is carried the remainder
    (S_LRV_DT) to that time, so five reads are always five reads LRV_DT apart. L099 form: the reads follow
    the PIPA read (tick >= 1 of the new pass). L210 form: the reads before the PIPA read fall in the previous
    pass's last ticks; those after it are taken at the PIPA tick itself, carried forward by their time.
    DEVIATION: the simulated SERVICER pass runs at its PIPA tick, while the L210 SERVICER waits for its
    reading (R12THRU?) about 0.2 s; the three later reads are the truth carried from the PIPA tick at
    constant acceleration and attitude (an error of about V x body rate x 0.1 s)."""
    n_serv = int(round(2.0 / h))
    S[S_LRV_SAME] = K.LRV_SAME_PASS
    for j in range(5):
        tau = lr_read_time(K, j)
        if K.LRV_SAME_PASS > 0.5 and tau >= 0.0:
            m = 0
        else:
            m = int(math.floor(tau / h + 1e-9))
            if K.LRV_SAME_PASS < 0.5 and m < 1:
                m = 1  # after the PIPA read: never in the tick that closes the previous pass
        S[S_LRV_KS + j] = float(m % n_serv)
        S[S_LRV_DT + j] = tau - m * h


@kernel(forceinline=True)
def lr_read_schedule(S, ks):
    """The radar reads the computer makes at tick ``ks`` of the 2 s pass (0: the PIPA read; taken before
    that tick's SERVICER pass): the altimeter once, SALT ticks before the PIPA read, and the velocity reads
    j in [j_lo, j_hi) (consecutive; more than one only where two nominal times share a tick). Returns
    (altimeter read, j_lo, j_hi)."""
    n_serv = int(S[S_N_SERV])
    dk = n_serv - ks if ks > 0 else 0  # ticks to the next PIPA read
    j_lo = 5
    j_hi = 5
    for j in range(5):
        if S[S_LRV_KS + j] == ks:
            if j_lo == 5:
                j_lo = j
            j_hi = j + 1
    return dk == int(S[S_SALT]), j_lo, j_hi


@kernel(inline="always")
def lr_read_at(S, j):
    """Velocity read j: (its time after the current tick, s; first read of the pass; the mid read, at which
    the L099 form keeps the time, CDUs and PIPA counts for V_U)."""
    return S[S_LRV_DT + j], j == 0, j == 2 and S[S_LRV_SAME] < 0.5


@kernel(inline="always")
def lr_read_velocity(LRR, LRRV, PIPA, CBP, counts, good, first, mid, t):
    """One velocity read: sum (count - 12288) per antenna axis; at the mid-sampling read keep the
    time, the CDU attitude and the PIPA counts for the comparison (VELUPDAT)."""
    if first:
        for i in range(3):
            LRRV[LRRV_VSUM, i] = 0.0
        LRR[LRR_VN] = 0.0
        LRR[LRR_ALLGOOD] = 1.0
    for i in range(3):
        LRRV[LRRV_VSUM, i] += counts[i] - 12288.0
    LRR[LRR_VN] += 1.0
    LRR[LRR_ALLGOOD] = 1.0 if (LRR[LRR_ALLGOOD] > 0.5 and good) else 0.0
    if mid:
        LRR[LRR_T_U] = t
        for i in range(3):
            LRRV[LRRV_DVU, i] = PIPA[PIPA_ACC, i]
            for j in range(3):
                LRRV[LRRV_CBP_U + i, j] = CBP[i, j]


@kernel(inline="always")
def lr_read_reset(V, LRR, LRRV, t):
    """End of a pass's reads: the velocity reads start again; the state at this PIPA time is kept
    for the next pass's velocity comparison."""
    LRR[LRR_VN] = 0.0
    for i in range(3):
        LRRV[LRRV_VPREV, i] = V[V_VN, i]
        LRRV[LRRV_GPREV, i] = V[V_GPN, i]
    LRR[LRR_T_PREV] = t


@kernel(inline="always")
def r12_altitude(S, V, M, LRS, LRB, IN, OUT, DL, EVQ, K, ABSC, SLOPE, use):
    """POSUPDAT of R12 with the altimeter read of this pass (data good, low scale, counts)."""
    lowf = 1.0 if IN[IN_LR_ALT_LOW] > 0.5 else 0.0
    if LRS[LR_LASTLOW] >= 0.0 and lowf != LRS[LR_LASTLOW]:
        LRS[LR_LASTLOW] = lowf  # scale change: this reading is discarded
        return
    if LRS[LR_STIL_H] > 0.5:
        LRS[LR_STIL_H] -= 1.0
        LRS[LR_LASTLOW] = lowf
        return
    LRS[LR_LASTLOW] = lowf
    a_counts = IN[IN_LR_ALT_COUNTS]
    cl = a_counts if lowf > 0.5 else a_counts * 5.0
    Rn = V[V_RN]
    LP = V[V_LP]
    tdh = 0.0
    if S[S_TERRAIN] > 0.5 and S[S_PHASE] != 66 and ABSC.shape[0] > 0:
        HBp = mtxv(M[M_CBP_PIP], LRB[0])
        fp = axpy(K.HSCAL * cl, HBp, Rn)
        tdh = terrain_model_dh(dot(sub(fp, LP), M[M_CGP, 2]), ABSC, SLOPE)
    Rn1, dH, acc, WH, hm = lr_altitude_update(Rn, cl, LRB[0], M[M_CBP_PIP], norm(LP), LRS[LR_POSTHG] > 0.5, use,
                                             tdh, K)
    LRS[LR_DH] = dH
    LRS[LR_HMEAS] = hm
    LRS[LR_WH] = WH
    DL[DL_DH] = dH
    DL[DL_HMEAS] = hm
    if acc:
        LRS[LR_NUSED_H] += 1.0
        if LRS[LR_HGOOD] < 0.5:
            LRS[LR_HGOOD] = 1.0
            post_event(OUT, EVQ, E_LR_ALT_USED, dH, np.nan)
    else:
        LRS[LR_NREJ_H] += 1.0
    put_row(V, V_RN, Rn1)
    put_row(V, V_GPN, gravity(V[V_RN], S[S_MU]))


@kernel(inline="always")
def r12_velocity(S, V, M, LRS, LRB, LRR, LRRV, OUT, EVQ, K, use):
    """VELUPDAT of R12: one antenna axis per pass (X -> Y -> Z) from the five reads in LRR/LRRV. L099 form
    (the reads of the previous pass): compared with V_U = V(t_N-1) + DV_pipa(t_N-1 -> t_U) + g (t_U - t_N-1)
    and the beam at the CDUs of t_U. L210 form (the reads around this PIPA read): with this pass's V1S and
    the CDUs of the PIPA read (XNBPIP). The weight uses the inertial speed |V1S| (ABVEL) in both."""
    WM = V[V_WM]
    if LRR[LRR_ALLGOOD] < 0.5:
        LRS[LR_STIL_V] = K.STILBAD
        return
    if LRS[LR_STIL_V] > 0.5:
        LRS[LR_STIL_V] -= 1.0
        return
    axis = int(LRS[LR_VSELECT])
    if S[S_LRV_SAME] > 0.5:
        VBp = mtxv(M[M_CBP_PIP], LRB[1 + axis])
        VU = (V[V_VN, 0], V[V_VN, 1], V[V_VN, 2])
    else:
        CBP_U = LRRV[LRRV_CBP_U:LRRV_CBP_U + 3]
        VBp = mtxv(CBP_U, LRB[1 + axis])
        dtu = LRR[LRR_T_U] - LRR[LRR_T_PREV]
        VU = (LRRV[LRRV_VPREV, 0] + LRRV[LRRV_DVU, 0] + LRRV[LRRV_GPREV, 0] * dtu,
              LRRV[LRRV_VPREV, 1] + LRRV[LRRV_DVU, 1] + LRRV[LRRV_GPREV, 1] * dtu,
              LRRV[LRRV_VPREV, 2] + LRRV[LRRV_DVU, 2] + LRRV[LRRV_GPREV, 2] * dtu)
    VREL_U = sub(VU, cross(WM, V[V_RN]))
    phase = S[S_PHASE]
    Vn1, dVv, accv, WV = lr_velocity_update(V[V_VN], VREL_U, LRRV[LRRV_VSUM, axis], axis, VBp,
                                           phase == 65 or phase == 66, use, norm(V[V_VN]), K)
    put_row(V, V_VN, Vn1)
    LRS[LR_DV] = dVv
    LRS[LR_WV] = WV
    if accv:
        LRS[LR_NUSED_V] += 1.0
        if LRS[LR_VGOOD] < 0.5:
            LRS[LR_VGOOD] = 1.0
            post_event(OUT, EVQ, E_LR_VEL_USED, dVv, np.nan)
    else:
        LRS[LR_NREJ_V] += 1.0
    LRS[LR_VSELECT] = float((axis + 1) % 3)


@kernel
def r12(S, V, M, LRS, LRB, LRR, LRRV, IN, OUT, DL, EVQ, ALQ, K, ABSC, SLOPE, t):
    """R12 in the SERVICER pass at PIPA time t: read enable below LR_READ_ALT, the high-gate
    antenna repositioning (HIGATCHK, before guidance: it sees T of the previous pass) with its
    position-2 discrete or alarm 523, then the altitude and velocity updates (when V57 is in effect
    and above HLROFF). The radar reads of the pass are in LRR/LRRV, the altimeter's in IN."""
    HCALC = norm(V[V_RN]) - norm(V[V_LP])
    if HCALC < K.LR_READ_ALT:
        LRS[LR_READLR] = 1.0
    # HIGATCHK runs on every pass until past high gate, in P63 and P64 alike (L099 SERVICER:
    # CA TTF/8, AD RPCRTIME, BZMF; the RPCRTQSW angle test is off, -1, in every flown load), so
    # an RPCRTIME shorter than TENDBRAK repositions the antenna early in P64.
    if (LRS[LR_POSTHG] < 0.5 and DL[DL_TT] > -K.RPCRTIME
            and LRS[LR_READLR] > 0.5):
        LRS[LR_POSTHG] = 1.0
        LRS[LR_NOREAD] = 1.0
        LRS[LR_TREPOS] = t
        post_event(OUT, EVQ, E_HIGH_GATE, 0.0, np.nan)
        OUT[OUT_ANT_POS2] = 1.0  # command the antenna to position 2 (its discrete is still off)
    if LRS[LR_NOREAD] > 0.5:
        if IN[IN_LR_POS2] > 0.5:
            lr_beams_nb_into(LRB, True, K)
            LRS[LR_NOREAD] = 0.0
            LRS[LR_POS2] = 1.0
            post_event(OUT, EVQ, E_ANT_POS2, 0.0, np.nan)
        elif t - LRS[LR_TREPOS] > K.POS2_TIMEOUT and LRS[LR_ALARM523] < 0.5:
            LRS[LR_ALARM523] = 1.0
            post_alarm(OUT, ALQ, 523)
    elif LRS[LR_READLR] > 0.5:
        use = LRS[LR_PERMIT] > 0.5 and HCALC > K.HLROFF
        if IN[IN_LR_ALT_GOOD] > 0.5:
            r12_altitude(S, V, M, LRS, LRB, IN, OUT, DL, EVQ, K, ABSC, SLOPE, use)
        else:
            LRS[LR_STIL_H] = K.STILBAD
        # [L099 VALTCHK] the reads start once ABVEL = |V1S|, the inertial speed, is below 2000 ft/s
        if norm(V[V_VN]) < K.LR_VEL_SPEED and LRR[LRR_VN] == 5 and LRR[LRR_T_PREV] > 0.0:
            r12_velocity(S, V, M, LRS, LRB, LRR, LRRV, OUT, EVQ, K, use)
