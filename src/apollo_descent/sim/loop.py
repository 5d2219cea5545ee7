"""The compiled closed loop: world (truth) <-> sensors <-> LGC (navigation, guidance, ATT, THROT).

Schedule (R-695 "Navigation, Guidance, and Control Configuration"): SERVICER every 2 s (PIPA read,
average-G navigation, guidance, ATT, THROT, outputs after the computation delay), the P66 ROD pass
every 1 s (THROT with dt = 1 s), the DAP every 0.1 s, truth integrated in 0.02 s substeps.
Sequence: P63 keyed (ignition algorithm), coast, RCS ullage 7.5 s, DPS ignition at minimum thrust,
26 s hold, throttle-up and P63 braking guidance, P64 approach guidance (redesignation permitted),
P65 (Luminary 099) or P66 (R-695) terminal descent, contact light, engine off, touchdown.

Everything here runs inside one numba function; :func:`apollo_descent.sim.run.fly_scenario` packs
the scenario into the arrays and NamedTuples it takes and turns its outputs into a Result.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..crew.pilot import manual_horizontal
from ..crew.script import triggered
from ..jit import kernel
from ..lgc.attitude import att, gimbal_angles, gimbal_matrix
from ..lgc.guidance import P63, P64, guidance_pass, guidance_state, thrust_acceleration_command
from ..lgc.ignition import gravity as lgc_gravity
from ..lgc.ignition import ignition_algorithm, kepler
from ..lgc.navigation import average_g, mass_update
from ..lgc.terminal import p65_velocity_nulling, p66_horizontal, rod_pass
from ..lgc.throttle import throt
from ..vec import axpy, cross, dot, mtxv, norm, rotate_about, scale, sub, unit
from ..world.attitude import follow_reference
from ..world.engine import deca_step, engine_step
from ..world.imu import pipa_read
from ..world.moon import terrain_height


class PlantParams(NamedTuple):
    """Truth and simulation settings (SI). Built from the scenario by sim/run.py."""

    MU: float
    OMEGA: float
    R_SITE: float
    MASS0: float  # kg at ignition (truth)
    PROP0: float  # kg usable DPS propellant at ignition
    LOW_LEVEL: float  # kg remaining at which the low-level sensor trips
    VEX: float  # m/s true exhaust velocity
    ENG_TAU: float  # s engine lag
    FLOOR_N: float  # thrust at DECA count 0 (manual floor)
    FMAX_N: float  # mechanical stop
    NSAT: float  # DECA saturation count
    PULSE_N: float
    FRATE: float
    DECA_SCALE: float  # fractional scale error of the DECA
    THRUST_SCALE: float  # fractional scale error of the engine
    TRIM_Y: float  # rad, thrust offset from XB toward YB
    TRIM_Z: float  # rad, thrust offset from XB toward ZB
    ULLAGE_F: float  # N, RCS +X ullage thrust
    RCS_VEX: float  # m/s
    ATT_MAXRATE: float  # rad/s
    ATT_MAXACC: float  # rad/s^2
    ATT_GAIN: float  # 1/s
    DAP_ALPHA: float  # rad/s^2, DAP angular acceleration used for the lag angles (15.31)
    DT_SUB: float  # s, truth substep
    DT_HIST: float  # s, history sampling
    DELAY: float  # s, PIPA read -> guidance/ATT/THROT outputs
    ROD_DELAY: float  # s, ROD sample -> THROT output
    PROBE: float  # m, probe length below the footpads (contact light)
    ENGINE_OFF_DELAY: float  # s, crew reaction from contact light to engine stop
    MASS_EST_ERR: float  # kg, initial error of the LGC mass estimate
    T_COAST: float  # s, P63 keyed this long before nominal ignition
    T_MAX: float  # s after ignition: the flight is aborted if still airborne
    WINDOWS_UP: float  # 1.0: ignition attitude windows up (ZB away from the Moon)
    PIPA_QUANT: float  # m/s per PIPA pulse
    PILOT_TAU: float  # s, crew horizontal-nulling time constant in manual P66 (Luminary 099)


# event codes (names in sim/run.py)
EV_P63_KEYED = 0
EV_ULLAGE = 1
EV_IGNITION = 2
EV_THROTTLE_UP = 3
EV_THROTTLE_RECOVERY = 4
EV_P64 = 5
EV_P65 = 6
EV_P66 = 7
EV_LOW_LEVEL = 8
EV_CONTACT = 9
EV_ENGINE_OFF = 10
EV_TOUCHDOWN = 11
EV_PROP_OUT = 12
EV_REDESIGNATION = 13
EV_ROD_CLICK = 14
EV_ABORT = 15
EV_IMPACT = 16

# history columns (names in sim/run.py, order matters)
H_T, H_PHASE, H_ALT, H_ALTRATE, H_DOWN, H_CROSS, H_RANGE, H_VH, H_VFWD = 0, 1, 2, 3, 4, 5, 6, 7, 8
H_THRUST, H_FC, H_PITCH, H_LPD, H_TT, H_MASS, H_MEST, H_PROP, H_NAVERR, H_POLICY = (
    9, 10, 11, 12, 13, 14, 15, 16, 17, 18)
H_NCOL = 19

# info slots
I_GUIDTIME, I_TIG, I_IGN_ITERS, I_IGN_ALARM, I_TLAND, I_OUTCOME, I_VV, I_VH, I_TILT, I_MISS = range(10)
I_PROP_LEFT, I_PROP_USED, I_MEST, I_MASS, I_T_END, I_SLANT_TIG, I_IGN_UNFCP_PITCH, I_FIRST_PASS_DTH = range(10, 18)
I_MAX_FORBIDDEN, I_RBRIG_X, I_RBRIG_Z, I_VBRIG, I_T_LAST_P63, I_P63_RG_X, I_P63_RG_Z, I_P63_VG_X = range(18, 26)
I_P63_VG_Z, I_P63_MASS, I_P63_T, I_TTHROTA, I_TTHROTA_INTERP, I_SITE_DOWN, I_SITE_CROSS = range(26, 33)
I_N = 40

OUT_LANDED = 0.0
OUT_PROP = 1.0
OUT_ABORT = 2.0
OUT_IGN_FAIL = 3.0


@kernel
def site_now(S_TLAND, t, TLAND, OMEGA):
    """Truth site (inertial) at t from its position at TLAND (the Moon spins about +YP)."""
    return rotate_about(S_TLAND, np.array([0.0, 1.0, 0.0]), OMEGA * (t - TLAND))


@kernel
def truth_obs(R, V, S, NORB, P, XS, HS):
    """Truth quantities relative to the current site S: altitude above the terrain under the LM
    (state point at the footpads), altitude rate, downrange (negative before the site),
    crossrange (+ = LM right of the site), ground range, horizontal and forward speed over the
    surface."""
    up_s = unit(S)
    ALONG = unit(cross(NORB, up_s))  # along-track at the site (the orbit normal is inertial)
    right = cross(ALONG, up_s)
    u = unit(R)
    ang_down = math.atan2(dot(u, ALONG), dot(u, up_s))
    ang_cross = math.atan2(dot(u, right), dot(u, up_s))
    down = P.R_SITE * ang_down
    crossr = P.R_SITE * ang_cross
    c = dot(u, up_s)
    c = 1.0 if c > 1.0 else (-1.0 if c < -1.0 else c)
    rng = P.R_SITE * math.acos(c)
    alt = norm(R) - P.R_SITE - terrain_height(down, XS, HS)
    w = np.array([0.0, P.OMEGA, 0.0])
    vrel = sub(V, cross(w, R))
    vr = dot(vrel, u)
    vh_vec = axpy(-vr, u, vrel)
    vh = norm(vh_vec)
    fwd = dot(vh_vec, unit(axpy(-dot(ALONG, u), u, ALONG)))
    return alt, vr, down, crossr, rng, vh, fwd


@kernel
def thrust_dir_body(P):
    """Unit thrust vector in body axes: XB tilted by the trim offsets (truth)."""
    d = np.array([1.0, math.tan(P.TRIM_Y), math.tan(P.TRIM_Z)])
    return unit(d)


@kernel
def _record_event(EV, nev, code, t, alt, vr, vh, rng, m, F, extra, FRATED, extra2=np.nan):
    if nev < EV.shape[0]:
        EV[nev, 0] = code
        EV[nev, 1] = t
        EV[nev, 2] = alt
        EV[nev, 3] = vr
        EV[nev, 4] = vh
        EV[nev, 5] = rng
        EV[nev, 6] = m
        EV[nev, 7] = 100.0 * F / FRATED
        EV[nev, 8] = extra
        EV[nev, 9] = extra2
        nev += 1
    return nev


@kernel
def _record_alarm(AL, nal, code, t):
    if nal < AL.shape[0]:
        AL[nal, 0] = code
        AL[nal, 1] = t
        nal += 1
    return nal


@kernel
def attitude_from_thrust(XB, up, windows_up):
    """Body matrix with XB along the given thrust direction and ZB windows up (toward ``up``) or
    down."""
    z = axpy(-dot(up, XB), XB, up)
    z = unit(z)
    if windows_up < 0.5:
        z = scale(-1.0, z)
    y = cross(z, XB)
    C = np.empty((3, 3))
    for j in range(3):
        C[0, j] = XB[j]
        C[1, j] = y[j]
        C[2, j] = z[j]
    return C


@kernel
def fly_kernel(K, P, TGB, TGA, IGN, TLAND, S_TLAND, R0, V0, DR0, DV0, XS, HS,
               REDES, RODC, TAKEOVER, HIST, EV, AL, INFO):
    """Fly one descent. Fills HIST (history rows), EV (events), AL (alarms), INFO; returns
    (rows, n_events, n_alarms).

    K: LGC constants; P: PlantParams; TGB/TGA: braking/approach targets (4, 3);
    IGN = (RBRIG_X, RBRIG_Z, VBRIG, K_X, K_Y, K_V); TLAND: nominal landing time (clock);
    S_TLAND: truth site at TLAND (platform); R0, V0: truth state at the nominal ignition time
    TLAND - P.T_COAST... (see run.py: the state at clock 0, P63 keyed); DR0/DV0: onboard state
    errors; XS/HS: terrain profile; REDES (n, 4) [kind, value, az, el]; RODC (n, 3)
    [kind, value, clicks]; TAKEOVER (2,) [kind, value] (kind < 0: none).
    """
    MU = P.MU
    FR = K.FRATED
    WM = np.array([0.0, P.OMEGA, 0.0])
    nev = 0
    nal = 0
    nh = 0
    for i in range(INFO.shape[0]):
        INFO[i] = np.nan
    INFO[I_TLAND] = TLAND
    NORB = unit(cross(R0, V0))
    ALONG = unit(cross(NORB, unit(S_TLAND)))
    S0_TLAND = S_TLAND.copy()
    t = 0.0
    # ---------------- P63 keyed: the onboard state and the ignition algorithm ----------------
    Rn = R0 + DR0
    Vn = V0 + DV0
    mass = P.MASS0
    mest = P.MASS0 + P.MASS_EST_ERR
    nev = _record_event(EV, nev, EV_P63_KEYED, t, np.nan, np.nan, np.nan, np.nan, mass, 0.0, 0.0, FR)
    LP0 = S_TLAND.copy()  # RECONSTRUCTED: the onboard site at TLAND is the true site (no map error)
    (GUIDTIME, UNFCP, LP, tOLD, TT, CGP, RPg, VPg, RGg, VGg, n_ign, ign_alarm) = ignition_algorithm(
        t, Rn, Vn, TLAND, LP0, TGB, IGN[0], IGN[1], IGN[2], IGN[3], IGN[4], IGN[5], mest, WM, MU, K)
    INFO[I_IGN_ITERS] = n_ign
    INFO[I_IGN_ALARM] = ign_alarm
    INFO[I_RBRIG_X] = RGg[0]
    INFO[I_RBRIG_Z] = RGg[2]
    INFO[I_VBRIG] = norm(VGg)
    if ign_alarm != 0:
        nal = _record_alarm(AL, nal, ign_alarm, 0.0)
        INFO[I_OUTCOME] = OUT_IGN_FAIL
        return nh, nev, nal
    TIG = GUIDTIME - K.ZOOMTIME
    INFO[I_GUIDTIME] = GUIDTIME
    INFO[I_TIG] = TIG
    # SERVICER (average-G) starts 30 s before ignition, on the 2 s grid of GUIDTIME
    t_start = GUIDTIME - 2.0 * math.ceil((K.ZOOMTIME + 30.0) / 2.0)
    if t_start < 0.0:
        t_start = GUIDTIME - 2.0 * math.floor(GUIDTIME / 2.0)
    # coast truth and onboard state to t_start (conic: exact for the point-mass Moon)
    R, V, _ = kepler(R0, V0, t_start, MU)
    Rn, Vn, _ = kepler(Rn, Vn, t_start, MU)
    t = t_start
    # ignition attitude: XB along the last UNFCP of the ignition algorithm
    up0 = unit(R)
    CBP = attitude_from_thrust(UNFCP, up0, P.WINDOWS_UP)
    thB = np.empty(3)
    thB[0], thB[1], thB[2] = gimbal_angles(CBP)
    rateB = np.zeros(3)
    thRB = thB.copy()
    dGramp = np.zeros(3)
    ramp_left = 0
    u_thr_B = thrust_dir_body(P)
    # ---------------- state of the world ----------------
    prop = P.PROP0
    F = 0.0
    Ndeca = 0.0
    pending = 0.0
    engine_on = False
    ullage_on = False
    pipa_acc = np.zeros(3)
    pipa_carry = np.zeros(3)
    # ---------------- state of the LGC ----------------
    phase = 0  # 0 before throttle-up, then 63, 64, 65, 66
    GPn = lgc_gravity(Rn, MU)
    t_pip_last = t
    FCOLD = 0.0
    dFApct = 0.0
    dFA_N = 0.0
    t_last_cmd = -1e9
    UNFRB_Y = 0.0
    UNFRB_Z = 0.0
    AFCP = np.zeros(3)
    NCAZ = 0
    NCEL = 0
    NROD = 0
    VDG_X = 0.0
    VMOONP = np.zeros(3)
    recovered = False
    thetaLPD = np.nan
    GTC = np.nan
    policy = 0
    # pending output of the last SERVICER pass, applied at t_out
    out_pending = False
    out_UNFCP = np.zeros(3)
    out_UNWCP = np.zeros(3)
    out_FLAG = 0
    out_pulses = 0.0
    out_att = False
    out_thr = False
    AFP_vec = np.zeros(3)
    CBP_pip = CBP.copy()
    # ROD pass bookkeeping (P66)
    rod_out_pulses = 0.0
    t_rod_prev = 0.0
    pipa_rod_acc = np.zeros(3)
    # events and crew
    t_p64 = -1.0
    t_term0 = -1.0
    t_contact = -1.0
    low_level_done = False
    redes_done = np.zeros(REDES.shape[0], dtype=np.bool_)
    rod_done = np.zeros(RODC.shape[0], dtype=np.bool_)
    takeover_done = TAKEOVER[0] < 0.0
    to_p66 = False  # crew asked for P66 (takeover or ROD click)
    landed = False
    outcome = OUT_ABORT
    t_hist_next = t
    S = site_now(S_TLAND, t, TLAND, P.OMEGA)
    forbidden_time = 0.0
    first_pass = True
    dth_first = np.nan
    phase_logged = 0
    # integer clock: substeps of DT_SUB; DAP every 0.1 s; SERVICER every 2 s
    h = P.DT_SUB
    n_dap = int(round(0.1 / h))
    n_serv = int(round(2.0 / h))
    n_delay = int(round(P.DELAY / h))
    n_rod_delay = int(round(P.ROD_DELAY / h))
    k_ullage = int(round((TIG - K.ULLAGE - t_start) / h))
    k_ign = int(round((TIG - t_start) / h))
    k_zoom = int(round((GUIDTIME - t_start) / h))
    k_end = int(round((TIG + P.T_MAX - t_start) / h))
    k_out = -1
    k_rod = -1
    k_rod_out = -1
    k_off = -1
    alt = 0.0
    vr = 0.0
    vh = 0.0
    rng = 0.0
    down = 0.0
    crossr = 0.0
    fwd = 0.0
    near_surface = False
    h_terr = 0.0
    uT = mtxv(CBP, u_thr_B)
    k = 0
    while k <= k_end:
        t = t_start + k * h
        if k % n_dap == 0 or near_surface:
            # truth observables at the DAP rate (every substep close to the surface)
            S = site_now(S_TLAND, t, TLAND, P.OMEGA)
            alt, vr, down, crossr, rng, vh, fwd = truth_obs(R, V, S, NORB, P, XS, HS)
            h_terr = terrain_height(down, XS, HS)
            near_surface = alt < P.PROBE + 5.0
        # ---------------- sequence events ----------------
        if k == k_ullage:
            ullage_on = True
            nev = _record_event(EV, nev, EV_ULLAGE, t - TIG, alt, vr, vh, rng, mass, F, 0.0, FR)
        if k == k_ign:
            ullage_on = False
            engine_on = True
            nev = _record_event(EV, nev, EV_IGNITION, t - TIG, alt, vr, vh, rng, mass, F, 0.0, FR)
            INFO[I_SLANT_TIG] = norm(sub(R, S))
        # ---------------- crew inputs (checked every DAP cycle) ----------------
        if k % n_dap == 0:
            t_ign = t - TIG
            tp64 = t - t_p64 if t_p64 >= 0.0 else -1.0
            tterm = t - t_term0 if t_term0 >= 0.0 else -1.0
            for j in range(REDES.shape[0]):
                if not redes_done[j] and triggered(int(REDES[j, 0]), REDES[j, 1], t_ign, tp64, tterm, alt):
                    redes_done[j] = True
                    NCAZ += int(REDES[j, 2])
                    NCEL += int(REDES[j, 3])
            for j in range(RODC.shape[0]):
                if not rod_done[j] and triggered(int(RODC[j, 0]), RODC[j, 1], t_ign, tp64, tterm, alt):
                    rod_done[j] = True
                    if phase == 66:
                        NROD += int(RODC[j, 2])
                        nev = _record_event(EV, nev, EV_ROD_CLICK, t - TIG, alt, vr, vh, rng, mass, F,
                                            RODC[j, 2], FR)
                    elif phase == 64 or phase == 65:
                        # the ROD switch in P64/P65 starts P66 (crew takeover)
                        to_p66 = True
            if not takeover_done and triggered(int(TAKEOVER[0]), TAKEOVER[1], t_ign, tp64, tterm, alt):
                takeover_done = True
                if phase == 64 or phase == 65:
                    to_p66 = True
        # ---------------- SERVICER: PIPA read, navigation, guidance ----------------
        if k % n_serv == 0 and not landed:
            dv, pipa_carry = pipa_read(pipa_acc, pipa_carry, P.PIPA_QUANT)
            pipa_acc[:] = 0.0
            dts = t - t_pip_last
            # average-G state update and mass update from the measured velocity change
            Rn, Vn, GPn = average_g(Rn, Vn, GPn, dv, dts, MU)
            mest = mass_update(mest, dv, K.DPSVEX)
            AFP_vec = scale(1.0 / dts, dv)
            t_pip_last = t
            CBP_pip = CBP.copy()
            if k == k_zoom:
                phase = P63
                # throttle-up: FEXT pulses, FCOLD = 0, dFA = 0 (LGC FLATOUT)
                pending = K.FEXT * FR / 100.0 / K.PULSE
                FCOLD = 0.0
                dFApct = 0.0
                t_last_cmd = t
                nev = _record_event(EV, nev, EV_THROTTLE_UP, t - TIG, alt, vr, vh, rng, mass, F, 0.0, FR)
            if to_p66 and (phase == 64 or phase == 65):
                phase = 66
            if phase != phase_logged:
                # the first pass of a new program
                phase_logged = phase
                code = EV_P64 if phase == 64 else (EV_P65 if phase == 65 else (EV_P66 if phase == 66 else -1))
                if code >= 0:
                    nev = _record_event(EV, nev, code, t - TIG, alt, vr, vh, rng, mass, F, 0.0, FR)
                if phase == 64:
                    t_p64 = t
                if phase == 65 or phase == 66:
                    if t_term0 < 0.0:
                        t_term0 = t
                if phase == 66:
                    # P66 entry (L099 STARTP66): VDG_X <- altitude rate, THROT memory reset,
                    # surface velocity computed once
                    VMOONP = cross(WM, Rn)
                    VDG_X = dot(Vn, unit(Rn))
                    FCOLD = 0.0
                    dFApct = 0.0
                    dFA_N = 0.0
                    t_rod_prev = t
                    pipa_rod_acc[:] = 0.0
            if phase == P63 or phase == P64:
                TG = TGB if phase == P63 else TGA
                dAZ = 0.0
                dEL = 0.0
                if phase == P64 and (NCAZ != 0 or NCEL != 0):
                    permitted = K.REDES_UNTIL_P66 > 0.5 or abs(TT) > K.TCGFAPPR + K.TREDES_MARGIN
                    if permitted:
                        dAZ = NCAZ * K.DAZ
                        dEL = NCEL * K.DEL
                        nev = _record_event(EV, nev, EV_REDESIGNATION, t - TIG, alt, vr, vh, rng, mass, F,
                                            float(NCAZ), FR, float(NCEL))
                # (6.2) fetch and reset the accumulators (counts outside the window are lost)
                NCAZ = 0
                NCEL = 0
                AF, UNF, UNW, LP, tOLD, TT, CGP, RG, VG, thetaLPD, galarm = guidance_pass(
                    t, Rn, Vn, GPn, CBP_pip, mest, dAZ, dEL, phase, TG, LP, tOLD, TT, CGP, WM, K)
                if dAZ != 0.0 or dEL != 0.0:
                    # the site the LGC now steers to becomes the truth site (a point on the Moon)
                    S_TLAND = rotate_about(LP, np.array([0.0, 1.0, 0.0]), -P.OMEGA * (t - TLAND))
                    S_TLAND = scale(P.R_SITE / norm(S_TLAND), S_TLAND)
                if galarm != 0:
                    nal = _record_alarm(AL, nal, galarm, t - TIG)
                    out_att = False
                    out_thr = False
                else:
                    if first_pass:
                        first_pass = False
                        dth_first = math.acos(min(1.0, max(-1.0, dot(UNF, CBP_pip[0]))))
                    AFCP = AF
                    out_UNFCP = UNF
                    # window pointing only below 30 000 ft in P63 (X-axis override inhibited)
                    if phase == P63 and norm(Rn) - norm(LP) > K.XOVERRIDE_ALT:
                        out_FLAG = 0
                        out_UNWCP = CBP_pip[2].copy()
                    else:
                        out_FLAG = 1
                        out_UNWCP = UNW
                    out_att = True
                    out_thr = True
                if phase == P63:
                    INFO[I_T_LAST_P63] = t - TIG
                    INFO[I_P63_RG_X] = RG[0]
                    INFO[I_P63_RG_Z] = RG[2]
                    INFO[I_P63_VG_X] = VG[0]
                    INFO[I_P63_VG_Z] = VG[2]
                    INFO[I_P63_MASS] = mest
                    INFO[I_P63_T] = TT
                # phase switching: the next pass runs the next program
                if phase == P63 and TT > -K.TENDBRAK:
                    phase = P64
                    TT = TT + K.DELTTFAP
                elif phase == P64 and TT > -K.TENDAPPR:
                    phase = 65 if (K.P65_AUTO > 0.5 and not to_p66) else 66
            elif phase == 65:
                AF, UNF, RG, VG = _p65(Rn, Vn, GPn, LP, CGP, WM, mest, K)
                AFCP = AF
                out_UNFCP = UNF
                out_UNWCP = CBP_pip[2].copy()
                out_FLAG = 0
                out_att = True
                out_thr = True
                thetaLPD = np.nan
            elif phase == 66:
                # horizontal channel (Fig 12, or the crew's manual nulling in Luminary 099)
                if K.P66_AUTO_HORIZONTAL > 0.5:
                    AF, UNF = p66_horizontal(Vn, VMOONP, AFCP, K)
                else:
                    AF, UNF = manual_horizontal(Vn, VMOONP, P.PILOT_TAU, K)
                AFCP = AF
                out_UNFCP = UNF
                out_UNWCP = CBP_pip[2].copy()
                out_FLAG = 0
                out_att = True
                out_thr = False  # THROT is driven by the ROD passes in P66
                thetaLPD = np.nan
                # ROD passes: right after this pass, then every 1 s
                k_rod = k + n_delay
            # THROT for the 2 s programs
            if out_thr:
                AFCmag = norm(AFCP)
                GTC = 100.0 * mest * AFCmag / FR
                AFPmag = norm(AFP_vec)
                npulses, FCr, FCOLD, dFApct, dFA_N, FA, policy = throt(
                    AFCmag, AFPmag, mest, dFApct, FCOLD, t, t + P.DELAY, 2.0, t_last_cmd, K)
                out_pulses = npulses
                if policy == 3 and not recovered:
                    recovered = True
                    nev = _record_event(EV, nev, EV_THROTTLE_RECOVERY, t - TIG, alt, vr, vh, rng, mass, F,
                                        GTC, FR)
                    INFO[I_TTHROTA] = TT
            if out_att or out_thr:
                out_pending = True
                k_out = k + n_delay
        # ---------------- outputs of the SERVICER pass, after the computation delay ----------------
        if out_pending and k == k_out:
            out_pending = False
            if out_thr:
                pending = out_pulses
                t_last_cmd = t
                out_thr = False
            if out_att:
                AFPp = AFP_vec
                alpha = np.array([P.DAP_ALPHA, P.DAP_ALPHA, P.DAP_ALPHA])
                dG, omega, lagang, thCG, a401, FLAGo, UNFRB_Y, UNFRB_Z = att(
                    out_UNFCP, out_UNWCP, out_FLAG, CBP_pip, thRB, UNFRB_Y, UNFRB_Z, AFPp, alpha, K)
                if a401:
                    nal = _record_alarm(AL, nal, 401, t - TIG)
                dGramp = scale(0.05, dG)
                ramp_left = 20
                out_att = False
        # ---------------- P66 ROD pass (every 1 s) ----------------
        if phase == 66 and k == k_rod and not landed:
            k_rod = k + int(round(1.0 / h))
            # sample-instant velocity: last SERVICER state + PIPA since then + gravity
            dv_since = pipa_acc.copy()
            dts = t - t_pip_last
            VS = np.empty(3)
            for i in range(3):
                VS[i] = Vn[i] + dv_since[i] + GPn[i] * dts
            up = unit(Rn)
            dtr = t - t_rod_prev
            if dtr <= 0.0:
                dtr = 1.0
            AFv = scale(1.0 / dtr, pipa_rod_acc)
            pipa_rod_acc[:] = 0.0
            t_rod_prev = t
            # NOTE: pipa_rod_acc accumulates truth PIPA increments (unquantised: ROD reads the
            # counters asynchronously; the quantum is 1 cm/s, immaterial at 1 s)
            CBXX = dot(CBP[0], up)
            AFC, VDG_X = rod_pass(dot(AFv, up), dot(GPn, up), dFA_N, mest, CBXX, dot(VS, up), VDG_X,
                                  float(NROD), K)
            NROD = 0
            GTC = 100.0 * mest * AFC / FR
            npulses, FCr, FCOLD, dFApct, dFA_N, FA, policy = throt(
                AFC, norm(AFv), mest, dFApct, FCOLD, t, t + P.ROD_DELAY, 1.0, t_last_cmd, K)
            rod_out_pulses = npulses
            k_rod_out = k + n_rod_delay
        if k == k_rod_out:
            pending = rod_out_pulses
            t_last_cmd = t
            k_rod_out = -1
        # ---------------- DAP: reference increments, body follows (10 Hz) ----------------
        if k % n_dap == 0:
            rateRB = np.zeros(3)
            if ramp_left > 0:
                for i in range(3):
                    thRB[i] += dGramp[i]
                    rateRB[i] = dGramp[i] / 0.1
                ramp_left -= 1
            if phase == 0 or landed:
                # before throttle-up the attitude is held
                rateRB[:] = 0.0
            thB, rateB = follow_reference(thB, rateB, thRB, rateRB, 0.1, P)
            CBP = gimbal_matrix(thB[0], thB[1], thB[2])
            uT = mtxv(CBP, u_thr_B)
        # ---------------- history ----------------
        if t >= t_hist_next and nh < HIST.shape[0]:
            t_hist_next += P.DT_HIST
            HIST[nh, H_T] = t - TIG
            HIST[nh, H_PHASE] = phase
            HIST[nh, H_ALT] = alt
            HIST[nh, H_ALTRATE] = vr
            HIST[nh, H_DOWN] = down
            HIST[nh, H_CROSS] = crossr
            HIST[nh, H_RANGE] = rng
            HIST[nh, H_VH] = vh
            HIST[nh, H_VFWD] = fwd
            HIST[nh, H_THRUST] = 100.0 * F / FR
            HIST[nh, H_FC] = GTC
            upv = unit(R)
            HIST[nh, H_PITCH] = math.degrees(math.acos(min(1.0, max(-1.0, dot(CBP[0], upv)))))
            HIST[nh, H_LPD] = math.degrees(thetaLPD) if phase == 64 else np.nan
            HIST[nh, H_TT] = TT if (phase == 63 or phase == 64) else np.nan
            HIST[nh, H_MASS] = mass
            HIST[nh, H_MEST] = mest
            HIST[nh, H_PROP] = prop
            HIST[nh, H_NAVERR] = (norm(Rn) - norm(R)) if phase > 0 else np.nan
            HIST[nh, H_POLICY] = policy
            nh += 1
        # ---------------- truth: engine, DECA, forces, integration ----------------
        burning = engine_on and prop > 0.0
        Ndeca, pending = deca_step(Ndeca, pending, h, P.FRATE, P.NSAT)
        F = engine_step(F, Ndeca, burning, h, P)
        if F > 0.65 * FR and F < 0.93 * FR:
            forbidden_time += h
        fa = F / mass
        fu = P.ULLAGE_F / mass if ullage_on else 0.0
        # leapfrog (kick-drift-kick) with the thrust held over the substep; written out in
        # scalars (no temporaries: this is the innermost loop)
        r2 = R[0] * R[0] + R[1] * R[1] + R[2] * R[2]
        gk = -MU / (r2 * math.sqrt(r2))
        for i in range(3):
            a_i = fa * uT[i] + fu * CBP[0, i]
            V[i] += 0.5 * h * (gk * R[i] + a_i)
            R[i] += h * V[i]
        r2 = R[0] * R[0] + R[1] * R[1] + R[2] * R[2]
        gk = -MU / (r2 * math.sqrt(r2))
        for i in range(3):
            a_i = fa * uT[i] + fu * CBP[0, i]
            V[i] += 0.5 * h * (gk * R[i] + a_i)
            pipa_acc[i] += h * a_i
            pipa_rod_acc[i] += h * a_i
        if burning:
            dm = F / P.VEX * h
            if dm > prop:
                dm = prop
            prop -= dm
            mass -= dm
            if prop <= 0.0:
                nev = _record_event(EV, nev, EV_PROP_OUT, t - TIG, alt, vr, vh, rng, mass, F, 0.0, FR)
                engine_on = False
        if ullage_on:
            mass -= P.ULLAGE_F / P.RCS_VEX * h
        if not low_level_done and prop < P.LOW_LEVEL:
            low_level_done = True
            nev = _record_event(EV, nev, EV_LOW_LEVEL, t - TIG, alt, vr, vh, rng, mass, F, prop, FR)
        # ---------------- contact, engine off, touchdown ----------------
        altc = math.sqrt(R[0] * R[0] + R[1] * R[1] + R[2] * R[2]) - P.R_SITE - h_terr
        if k > k_zoom and (altc < P.PROBE + 1.0 or k == k_off):
            S = site_now(S_TLAND, t + h, TLAND, P.OMEGA)
            alt2, vr2, down2, cr2, rng2, vh2, fwd2 = truth_obs(R, V, S, NORB, P, XS, HS)
            if t_contact < 0.0 and alt2 <= P.PROBE and k > k_zoom:
                t_contact = t
                nev = _record_event(EV, nev, EV_CONTACT, t + h - TIG, alt2, vr2, vh2, rng2, mass, F, 0.0, FR)
                k_off = k + int(round(P.ENGINE_OFF_DELAY / h))
            if k == k_off:
                engine_on = False
                nev = _record_event(EV, nev, EV_ENGINE_OFF, t + h - TIG, alt2, vr2, vh2, rng2, mass, F, 0.0,
                                    FR)
            if alt2 <= 0.0 and k > k_zoom:
                # touchdown (or impact): the state at the surface
                nev = _record_event(EV, nev, EV_TOUCHDOWN, t + h - TIG, alt2, vr2, vh2, rng2, mass, F, 0.0, FR)
                upv = unit(R)
                INFO[I_VV] = vr2
                INFO[I_VH] = vh2
                INFO[I_TILT] = math.degrees(math.acos(min(1.0, max(-1.0, dot(CBP[0], upv)))))
                INFO[I_MISS] = rng2
                landed = True
                outcome = OUT_LANDED if prop > 0.0 else OUT_PROP
                break
        k += 1
    # final record
    if nh < HIST.shape[0]:
        alt, vr, down, crossr, rng, vh, fwd = truth_obs(R, V, S, NORB, P, XS, HS)
        HIST[nh, H_T] = t + h - TIG
        HIST[nh, H_PHASE] = phase
        HIST[nh, H_ALT] = alt
        HIST[nh, H_ALTRATE] = vr
        HIST[nh, H_DOWN] = down
        HIST[nh, H_CROSS] = crossr
        HIST[nh, H_RANGE] = rng
        HIST[nh, H_VH] = vh
        HIST[nh, H_VFWD] = fwd
        HIST[nh, H_THRUST] = 100.0 * F / FR
        HIST[nh, H_FC] = GTC
        HIST[nh, H_PITCH] = math.degrees(math.acos(min(1.0, max(-1.0, dot(CBP[0], unit(R))))))
        HIST[nh, H_LPD] = np.nan
        HIST[nh, H_TT] = np.nan
        HIST[nh, H_MASS] = mass
        HIST[nh, H_MEST] = mest
        HIST[nh, H_PROP] = prop
        HIST[nh, H_NAVERR] = norm(Rn) - norm(R)
        HIST[nh, H_POLICY] = policy
        nh += 1
    if not landed:
        outcome = OUT_PROP if prop <= 0.0 else OUT_ABORT
        if outcome == OUT_ABORT:
            nev = _record_event(EV, nev, EV_ABORT, t - TIG, alt, vr, vh, rng, mass, F, 0.0, FR)
    INFO[I_OUTCOME] = outcome
    # where the (possibly redesignated) site is relative to the original one, at TLAND
    up0s = unit(S0_TLAND)
    dS = sub(S_TLAND, S0_TLAND)
    INFO[I_SITE_DOWN] = dot(dS, ALONG)
    INFO[I_SITE_CROSS] = dot(dS, cross(ALONG, up0s))
    INFO[I_PROP_LEFT] = prop
    INFO[I_PROP_USED] = P.PROP0 - prop
    INFO[I_MEST] = mest
    INFO[I_MASS] = mass
    INFO[I_T_END] = t - TIG
    INFO[I_FIRST_PASS_DTH] = dth_first
    INFO[I_MAX_FORBIDDEN] = forbidden_time
    return nh, nev, nal


@kernel
def _p65(RP, VP, GP, LP, CGP, WMOONP, MASS, K):
    """Luminary 099 P65: Fig 6's thrust computation with the velocity-nulling ACG."""
    RG, VG = guidance_state(RP, VP, LP, CGP, WMOONP)
    ACG = p65_velocity_nulling(VG, K)
    AFCP, UNFCP = thrust_acceleration_command(ACG, CGP, GP, MASS, K)
    return AFCP, UNFCP, RG, VG
