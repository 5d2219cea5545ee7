"""The compiled closed loop: world (truth) <-> sensors <-> LGC (navigation, guidance, ATT, THROT).

Schedule (R-695 "Navigation, Guidance, and Control Configuration"): SERVICER every 2 s (PIPA read,
average-G navigation, guidance, ATT, THROT, outputs after the computation delay), the P66 ROD pass
every 1 s (THROT with dt = 1 s), the DAP every 0.1 s, truth integrated in substeps of
``sim.substep`` (default 0.05 s).
Sequence: P63 keyed (ignition algorithm), coast, RCS ullage 7.5 s, DPS ignition at minimum thrust,
26 s hold, throttle-up and P63 braking guidance, P64 approach guidance (redesignation permitted),
P65 (Luminary 099) or P66 (R-695) terminal descent, contact light, engine off, touchdown.

Everything here runs inside one numba function; :func:`apollo_descent.sim.run.fly_scenario` packs
the scenario into the arrays and NamedTuples it takes and turns its outputs into a Result.

Speed rules (a descent is ~14 000 loop iterations; see README "Tests, CI and benchmarks"): an array
that lives across iterations is created before the loop and only updated in place inside it
(``a[:] = v``): rebinding it, even in a branch taken once, makes numba count references to it on
every iteration. Temporaries are tuples (the :mod:`apollo_descent.vec` helpers return tuples), not
small arrays, which would each be a heap allocation.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..crew.pilot import manual_horizontal
from ..crew.script import triggered
from ..jit import kernel
from ..lgc.attitude import att, gimbal_angles, gimbal_matrix_into
from ..lgc.guidance import (
    P63,
    P64,
    guidance_pass,
    guidance_state,
    landing_site_update,
    reference_trajectory,
    target_jerk_snap,
    thrust_acceleration_command,
)
from ..lgc.ignition import gravity as lgc_gravity
from ..lgc.ignition import ignition_algorithm, kepler
from ..lgc.navigation import (
    LR_ALARM523,
    LR_DH,
    LR_DV,
    LR_HGOOD,
    LR_HMEAS,
    LR_LASTLOW,
    LR_NOREAD,
    LR_NREJ_H,
    LR_NREJ_V,
    LR_NUSED_H,
    LR_NUSED_V,
    LR_PERMIT,
    LR_POS2,
    LR_POSTHG,
    LR_READLR,
    LR_STIL_H,
    LR_STIL_V,
    LR_TREPOS,
    LR_VGOOD,
    LR_VSELECT,
    LR_WH,
    LR_WV,
    average_g,
    lr_altitude_update,
    lr_beams_nb,
    lr_init,
    lr_velocity_update,
    mass_update,
    terrain_model_dh,
)
from ..lgc.terminal import p65_velocity_nulling, p66_horizontal, rod_pass
from ..lgc.throttle import throt
from ..lr_geometry import antenna_to_body, beams_antenna
from ..vec import arr, axpy, cross, dot, mtxv, mxm, mxm_into, norm, rotate_about, rows, scale, sub, unit
from ..world.attitude import follow_reference
from ..world.engine import deca_step, engine_step
from ..world.imu import pipa_read
from ..world.moon import terrain_height
from ..world.radar import LAMBDA_BEAM, XI, sample_altimeter, sample_velocity


class RadarParams(NamedTuple):
    """Truth landing radar and the onboard LR switches (SI). Built from the scenario by run.py."""

    ENABLED: float
    SIG_V: float  # m/s per beam, 1 sigma
    BIAS_V: float
    SF_V: float
    SIG_R: float  # fraction of slant range, 1 sigma
    BIAS_R: float
    SF_R: float
    ACQ: float  # s, acquisition delay after entering the data window
    NEARZERO: float  # m/s along a beam below which its tracker has no signal
    DUST_ALT: float
    DUST_P: float
    ANT_FAIL: float  # 1.0: the antenna never reaches position 2
    ALPHA1: float  # rad, true antenna angles
    BETA1: float
    ALPHA2: float
    BETA2: float
    SLEW: float  # rad/s
    SETTLE: float  # s after a slew before data are good again
    LR_PERMIT0: float  # 1.0: V57 in effect from the start
    TERRAIN_MODEL: float  # 1.0: onboard terrain model in the altitude update
    SEED: float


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
EV_HIGH_GATE = 17
EV_ANT_POS2 = 18
EV_LR_ALT_USED = 19
EV_LR_VEL_USED = 20
EV_LR_ALT_GOOD = 21
EV_LR_VEL_GOOD = 22
EV_V57 = 23
EV_V58 = 24

# history columns (names in sim/run.py, order matters)
H_T, H_PHASE, H_ALT, H_ALTRATE, H_DOWN, H_CROSS, H_RANGE, H_VH, H_VFWD = 0, 1, 2, 3, 4, 5, 6, 7, 8
H_THRUST, H_FC, H_PITCH, H_LPD, H_TT, H_MASS, H_MEST, H_PROP, H_NAVERR, H_POLICY = (
    9, 10, 11, 12, 13, 14, 15, 16, 17, 18)
H_DH, H_LRALT, H_NAVRATEERR, H_NAVVHERR, H_NAVALT, H_ALTSITE = 19, 20, 21, 22, 23, 24
H_NCOL = 25

# guidance-pass log columns (one row per P63/P64 pass; sim/run.py GUIDANCE_LOG_NAMES): t from
# ignition, phase, T, RG, VG (guidance frame, onboard) and their deviation from the reference quartic
# of the phase's targets at T (Eq 1; relative to the current, possibly redesignated, site), and 1.0 on
# the pass that applied a redesignation
G_T, G_PHASE, G_TT, G_RG, G_VG, G_DR, G_DV, G_REDES = 0, 1, 2, 3, 6, 9, 12, 15
G_NCOL = 16

# info slots
I_GUIDTIME, I_TIG, I_IGN_ITERS, I_IGN_ALARM, I_TLAND, I_OUTCOME, I_VV, I_VH, I_TILT, I_MISS = range(10)
I_PROP_LEFT, I_PROP_USED, I_MEST, I_MASS, I_T_END, I_SLANT_TIG, I_IGN_UNFCP_PITCH, I_FIRST_PASS_DTH = range(10, 18)
I_MAX_FORBIDDEN, I_RBRIG_X, I_RBRIG_Z, I_VBRIG, I_T_LAST_P63, I_P63_RG_X, I_P63_RG_Z, I_P63_VG_X = range(18, 26)
I_P63_VG_Z, I_P63_MASS, I_P63_T, I_TTHROTA, I_TTHROTA_INTERP, I_SITE_DOWN, I_SITE_CROSS = range(26, 33)
I_LR_NREJ_H, I_LR_NREJ_V, I_LR_NUSED_H, I_LR_NUSED_V, I_NAV_ALT_P64, I_NAV_ALT_100 = range(33, 39)
I_P63_RG_Y, I_P63_VG_Y, I_IGN_RG_Y, I_IGN_VG_X, I_IGN_VG_Y, I_IGN_VG_Z = range(39, 45)
# truth state snapshots, site-centred local axes (up, downrange, right), surface-relative velocity, mass, t
I_SNAP_UP, I_SNAP_P64, I_SNAP_TD = 48, 56, 64  # 8 slots each
I_N = 72


@kernel
def snapshot(INFO, i0, R, V, S, NORB, OMEGA, mass, t):
    """Truth state relative to the site S in its local axes (up, downrange, right): position,
    surface-relative velocity, mass and time, into INFO[i0:i0 + 8]."""
    up = unit(S)
    along = unit(cross(NORB, up))
    right = cross(along, up)
    d = sub(R, S)
    v = sub(V, cross((0.0, OMEGA, 0.0), R))
    INFO[i0] = dot(d, up)
    INFO[i0 + 1] = dot(d, along)
    INFO[i0 + 2] = dot(d, right)
    INFO[i0 + 3] = dot(v, up)
    INFO[i0 + 4] = dot(v, along)
    INFO[i0 + 5] = dot(v, right)
    INFO[i0 + 6] = mass
    INFO[i0 + 7] = t

OUT_LANDED = 0.0
OUT_PROP = 1.0
OUT_ABORT = 2.0
OUT_IGN_FAIL = 3.0


@kernel
def site_now(S_TLAND, t, TLAND, OMEGA):
    """Truth site (inertial) at t from its position at TLAND (the Moon spins about +YP)."""
    return rotate_about(S_TLAND, (0.0, 1.0, 0.0), OMEGA * (t - TLAND))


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
    vrel = sub(V, cross((0.0, P.OMEGA, 0.0), R))
    vr = dot(vrel, u)
    vh_vec = axpy(-vr, u, vrel)
    vh = norm(vh_vec)
    fwd = dot(vh_vec, unit(axpy(-dot(ALONG, u), u, ALONG)))
    return alt, vr, down, crossr, rng, vh, fwd


@kernel
def thrust_dir_body(P):
    """Unit thrust vector in body axes: XB tilted by the trim offsets (truth)."""
    return unit((1.0, math.tan(P.TRIM_Y), math.tan(P.TRIM_Z)))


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
def _acquired(inwin, t_in, t, ACQ):
    """A radar tracker's acquisition: (time the signal came into the window, -1 outside it; data
    good, i.e. in the window for at least ACQ s)."""
    if not inwin:
        return -1.0, False
    if t_in < 0.0:
        t_in = t
    return t_in, t - t_in >= ACQ


@kernel
def _record_alarm(AL, nal, code, t):
    if nal < AL.shape[0]:
        AL[nal, 0] = code
        AL[nal, 1] = t
        nal += 1
    return nal


@kernel
def _record_history(HIST, i, t, phase, alt, vr, down, crossr, rng, vh, fwd, thrust_frac, GTC, R, CBPI, lpd_deg,
                    T, mass, mest, prop, nav_alt_err, policy, dH, hmeas, nav_rate_err, nav_vh_err, nav_alt, R_SITE):
    """One row of the time histories (columns H_*; see sim/run.py HISTORY_NAMES)."""
    HIST[i, H_T] = t
    HIST[i, H_PHASE] = phase
    HIST[i, H_ALT] = alt
    HIST[i, H_ALTRATE] = vr
    HIST[i, H_DOWN] = down
    HIST[i, H_CROSS] = crossr
    HIST[i, H_RANGE] = rng
    HIST[i, H_VH] = vh
    HIST[i, H_VFWD] = fwd
    HIST[i, H_THRUST] = 100.0 * thrust_frac
    HIST[i, H_FC] = GTC
    HIST[i, H_PITCH] = math.degrees(math.acos(min(1.0, max(-1.0, dot(CBPI[0], unit(R))))))
    HIST[i, H_LPD] = lpd_deg
    HIST[i, H_TT] = T
    HIST[i, H_MASS] = mass
    HIST[i, H_MEST] = mest
    HIST[i, H_PROP] = prop
    HIST[i, H_NAVERR] = nav_alt_err
    HIST[i, H_POLICY] = policy
    HIST[i, H_DH] = dH
    HIST[i, H_LRALT] = hmeas
    HIST[i, H_NAVRATEERR] = nav_rate_err
    HIST[i, H_NAVVHERR] = nav_vh_err
    HIST[i, H_NAVALT] = nav_alt
    HIST[i, H_ALTSITE] = norm(R) - R_SITE


@kernel
def small_rotation(phi):
    """Matrix M with v_platform = M v_inertial for a platform rotated by the vector phi (rad)."""
    a = norm(phi)
    M = np.eye(3)
    if a == 0.0:
        return M
    k = scale(1.0 / a, phi)
    c, s_ = math.cos(a), math.sin(a)
    # passive rotation by angle a about k: M = c I + (1 - c) k k^T - s [k x]
    for i in range(3):
        for j in range(3):
            M[i, j] = (1.0 - c) * k[i] * k[j] + (c if i == j else 0.0)
    M[0, 1] += s_ * k[2]
    M[0, 2] -= s_ * k[1]
    M[1, 0] -= s_ * k[2]
    M[1, 2] += s_ * k[0]
    M[2, 0] += s_ * k[1]
    M[2, 1] -= s_ * k[0]
    return M


@kernel
def attitude_from_thrust(XB, up, windows_up):
    """Body matrix with XB along the given thrust direction and ZB windows up (toward ``up``) or
    down."""
    z = axpy(-dot(up, XB), XB, up)
    z = unit(z)
    if windows_up < 0.5:
        z = scale(-1.0, z)
    return rows(XB, cross(z, XB), z)


@kernel
def fly_kernel(K, P, RDR, TGB, TGA, IGN, TLAND, S_TLAND, R0, V0, DR0, DV0, XS, HS,
               REDES, RODC, TAKEOVER, LRCMD, IMUERR, DROP, ABSC, SLOPE, HIST, EV, AL, INFO, GL):
    """Fly one descent. Fills HIST (history rows), EV (events), AL (alarms), INFO, GL (guidance-pass
    log, G_* columns; a (0, G_NCOL) array records nothing); returns (rows, n_events, n_alarms,
    n_passes_logged).

    K: LGC constants; P: PlantParams; TGB/TGA: braking/approach targets (5, 3), rows RTG, VTG, ATG,
    JTG, STG;
    IGN = (RBRIG_X, RBRIG_Z, VBRIG, K_X, K_Y, K_V); TLAND: nominal landing time (clock);
    S_TLAND: truth site at TLAND (platform); R0, V0: truth state at the nominal ignition time
    TLAND - P.T_COAST... (see run.py: the state at clock 0, P63 keyed); DR0/DV0: onboard state
    errors; XS/HS: terrain profile; REDES (n, 4) [kind, value, az, el]; RODC (n, 3)
    [kind, value, clicks]; TAKEOVER (2,) [kind, value] (kind < 0: none); LRCMD (n, 3)
    [kind, value, permit] crew V57 (1) / V58 (0); IMUERR = (PIPA bias xyz, scale factor,
    misalignment xyz, drift xyz); DROP (n, 2) radar dropout windows (s after ignition);
    ABSC/SLOPE: the onboard terrain-model pad load; RDR: RadarParams.
    """
    np.random.seed(int(RDR.SEED))
    MU = P.MU
    FR = K.FRATED
    WM = np.array([0.0, P.OMEGA, 0.0])
    nev = 0
    nal = 0
    nh = 0
    ngl = 0
    for i in range(INFO.shape[0]):
        INFO[i] = np.nan
    INFO[I_TLAND] = TLAND
    NORB = unit(cross(R0, V0))
    ALONG = unit(cross(NORB, unit(S_TLAND)))
    S0_TLAND = S_TLAND.copy()
    S_TLAND = S_TLAND.copy()  # moved in place by redesignations: the caller's array stays as it was
    t = 0.0
    # ---------------- P63 keyed: the onboard state and the ignition algorithm ----------------
    Rn = R0 + DR0
    Vn = V0 + DV0
    mass = P.MASS0
    mest = P.MASS0 + P.MASS_EST_ERR
    LP0 = S_TLAND.copy()  # RECONSTRUCTED: the onboard site at TLAND is the true site (no map error)
    (GUIDTIME, UNFCP, LP_ign, tOLD, TT, CGP, RPg, VPg, RGg, VGg, n_ign, ign_alarm) = ignition_algorithm(
        t, Rn, Vn, TLAND, LP0, TGB, IGN[0], IGN[1], IGN[2], IGN[3], IGN[4], IGN[5], mest, WM, MU, K)
    LP = arr(LP_ign)
    INFO[I_IGN_ITERS] = n_ign
    INFO[I_IGN_ALARM] = ign_alarm
    INFO[I_RBRIG_X] = RGg[0]
    INFO[I_RBRIG_Z] = RGg[2]
    INFO[I_VBRIG] = norm(VGg)
    INFO[I_IGN_RG_Y] = RGg[1]
    INFO[I_IGN_VG_X] = VGg[0]
    INFO[I_IGN_VG_Y] = VGg[1]
    INFO[I_IGN_VG_Z] = VGg[2]
    if ign_alarm != 0:
        nal = _record_alarm(AL, nal, ign_alarm, 0.0)
        INFO[I_OUTCOME] = OUT_IGN_FAIL
        return nh, nev, nal, 0
    TIG = GUIDTIME - K.ZOOMTIME
    INFO[I_GUIDTIME] = GUIDTIME
    INFO[I_TIG] = TIG
    S = arr(site_now(S_TLAND, 0.0, TLAND, P.OMEGA))
    alt, vr, down, crossr, rng, vh, fwd = truth_obs(R0, V0, S, NORB, P, XS, HS)
    nev = _record_event(EV, nev, EV_P63_KEYED, -TIG, alt, vr, vh, rng, mass, 0.0, 0.0, FR)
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
    # platform misalignment: CBP above is what the CDUs read (platform axes); truth is CBP M
    phi0 = IMUERR[4:7].copy()
    drift = IMUERR[7:10].copy()
    Mpl = small_rotation(phi0)
    aligned = norm(phi0) == 0.0 and norm(drift) == 0.0
    CBPI = mxm(CBP, Mpl) if not aligned else CBP.copy()
    aI = np.zeros(3)
    pipa_bias = IMUERR[0:3].copy()
    pipa_sf = IMUERR[3]
    # ---------------- landing radar (truth) and its use on board ----------------
    beta_t = RDR.BETA1
    alpha_t = RDR.ALPHA1
    beta_goal = beta_t
    slewing = False
    pos2_disc = False
    t_slew_end = -1e9
    t_alt_in = -1.0
    t_vel_in = -1.0
    M_NB_A = antenna_to_body(alpha_t, beta_t)
    B_ANT = beams_antenna(LAMBDA_BEAM, XI)
    LRS = lr_init(RDR.LR_PERMIT0 > 0.5, K)
    LRB = lr_beams_nb(False, K)
    lrcmd_done = np.zeros(LRCMD.shape[0], dtype=np.bool_)
    a_valid = False
    alt_good_seen = False
    vel_good_seen = False
    a_counts = 0.0
    a_low = False
    a_slant = -1.0
    vsum = np.zeros(3)
    v_n = 0
    v_allgood = True
    dvU = np.zeros(3)
    CBP_U = CBP.copy()
    t_U = 0.0
    s80 = max(1, int(round(0.08 / P.DT_SUB)))
    s_alt = int(round(0.04 / P.DT_SUB))
    Vprev = np.zeros(3)
    Gprev = np.zeros(3)
    t_prev = -1.0
    nav_alt_err = np.nan
    nav_rate_err = np.nan
    nav_vh_err = np.nan
    nav_alt = np.nan
    alt_site = np.nan
    hmeas_disp = np.nan
    dH_disp = np.nan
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
    GPn = arr(lgc_gravity(Rn, MU))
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
    S[:] = site_now(S_TLAND, t, TLAND, P.OMEGA)
    forbidden_time = 0.0
    first_pass = True
    dth_first = np.nan
    phase_logged = 0
    T_last = -1e9
    gtc_prev = np.nan
    T_prev_pass = np.nan
    # integer clock: substeps of DT_SUB; DAP every 0.1 s; SERVICER every 2 s
    h = P.DT_SUB
    n_dap = int(round(0.1 / h))
    eng_decay = math.exp(-h / P.ENG_TAU)
    rateRB = np.zeros(3)
    n_hist = max(1, int(round(P.DT_HIST / h)))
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
    uT = arr(mtxv(CBPI, u_thr_B))
    # |R| and the gravity factor -mu/|R|^3 of the current truth position (R changes only in the
    # leapfrog below, which keeps them up to date)
    r2 = R[0] * R[0] + R[1] * R[1] + R[2] * R[2]
    r_now = math.sqrt(r2)
    gk_now = -MU / (r2 * r_now)
    k = 0
    while k <= k_end:
        t = t_start + k * h
        ks = k % n_serv  # substeps since the last SERVICER time (integer divisions are not free)
        kd = k % n_dap
        hist_due = nh < HIST.shape[0] and k % n_hist == 0
        if hist_due or ks == 0 or near_surface or k == k_ign or k == k_ullage:
            # truth observables for the history, the SERVICER events and close to the surface
            S[:] = site_now(S_TLAND, t, TLAND, P.OMEGA)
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
        if kd == 0:
            # between full observations, the altitude from the radius and the last terrain height
            alt = r_now - P.R_SITE - h_terr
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
            for j in range(LRCMD.shape[0]):
                if not lrcmd_done[j] and triggered(int(LRCMD[j, 0]), LRCMD[j, 1], t_ign, tp64, tterm, alt):
                    lrcmd_done[j] = True
                    LRS[LR_PERMIT] = LRCMD[j, 2]
                    nev = _record_event(EV, nev, EV_V57 if LRCMD[j, 2] > 0.5 else EV_V58, t - TIG, alt, vr, vh,
                                        rng, mass, F, 0.0, FR)
            if not takeover_done and triggered(int(TAKEOVER[0]), TAKEOVER[1], t_ign, tp64, tterm, alt):
                takeover_done = True
                if phase == 64 or phase == 65:
                    to_p66 = True
        # ---------------- landing radar: antenna drive and samples (truth sensor) ----------------
        if RDR.ENABLED > 0.5:
            if slewing:
                step = RDR.SLEW * h
                if abs(beta_goal - beta_t) <= step:
                    beta_t = beta_goal
                    alpha_t = RDR.ALPHA2
                    slewing = False
                    pos2_disc = True
                    t_slew_end = t
                else:
                    beta_t += step if beta_goal > beta_t else -step
                M_NB_A[:] = antenna_to_body(alpha_t, beta_t)
            dk = n_serv - ks if ks > 0 else 0  # substeps to the next SERVICER time
            if (dk == s_alt or (dk <= 4 * s80 and dk % s80 == 0)) and phase >= 0:
                t_ign_now = t - TIG
                usable = not slewing and t - t_slew_end >= RDR.SETTLE
                for j in range(DROP.shape[0]):
                    if DROP[j, 0] <= t_ign_now <= DROP[j, 1]:
                        usable = False
                if dk == s_alt:
                    S[:] = site_now(S_TLAND, t, TLAND, P.OMEGA)
                    cnt, low, inwin, a_slant = sample_altimeter(R, CBPI, M_NB_A, B_ANT, S, NORB, XS, HS, P.R_SITE,
                                                                usable, RDR)
                    t_alt_in, a_valid = _acquired(inwin, t_alt_in, t, RDR.ACQ)
                    if a_valid and not alt_good_seen:
                        alt_good_seen = True
                        nev = _record_event(EV, nev, EV_LR_ALT_GOOD, t - TIG, alt, vr, vh, rng, mass, F, a_slant, FR)
                    a_counts = cnt
                    a_low = low
                if dk <= 4 * s80 and dk % s80 == 0:
                    vrel_t = sub(V, cross(WM, R))
                    cnts, inwin = sample_velocity(vrel_t, CBPI, M_NB_A, B_ANT, alt, usable, RDR)
                    t_vel_in, good = _acquired(inwin, t_vel_in, t, RDR.ACQ)
                    if dk == 4 * s80:
                        vsum[:] = 0.0
                        v_n = 0
                        v_allgood = True
                    for i in range(3):
                        vsum[i] += cnts[i] - 12288.0
                    v_n += 1
                    v_allgood = v_allgood and good
                    if good and not vel_good_seen:
                        vel_good_seen = True
                        nev = _record_event(EV, nev, EV_LR_VEL_GOOD, t - TIG, alt, vr, vh, rng, mass, F, 0.0, FR)
                    if dk == 2 * s80:
                        # mid-sampling: time, CDUs and PIPA counts for the velocity comparison
                        t_U = t
                        CBP_U[:] = CBP
                        dvU[:] = pipa_acc
        # ---------------- SERVICER: PIPA read, navigation, guidance ----------------
        if ks == 0 and not landed:
            dv = pipa_read(pipa_acc, pipa_carry, P.PIPA_QUANT)
            pipa_acc[:] = 0.0
            dts = t - t_pip_last
            # average-G state update and mass update from the measured velocity change
            Rn1, Vn1, GPn1 = average_g(Rn, Vn, GPn, dv, dts, MU)
            Rn[:] = Rn1
            Vn[:] = Vn1
            GPn[:] = GPn1
            mest = mass_update(mest, dv, K.DPSVEX)
            AFP_vec[:] = scale(1.0 / dts, dv)
            t_pip_last = t
            CBP_pip[:] = CBP
            # ---------------- landing-radar incorporation (R12) ----------------
            HCALC = norm(Rn) - norm(LP)
            if RDR.ENABLED > 0.5 and phase > 0:
                if HCALC < K.LR_READ_ALT:
                    LRS[LR_READLR] = 1.0
                # high gate (HIGATCHK, before guidance: it sees T of the previous pass)
                if phase_logged == P63 and LRS[LR_POSTHG] < 0.5 and T_last > -K.RPCRTIME and LRS[LR_READLR] > 0.5:
                    LRS[LR_POSTHG] = 1.0
                    LRS[LR_NOREAD] = 1.0
                    LRS[LR_TREPOS] = t
                    nev = _record_event(EV, nev, EV_HIGH_GATE, t - TIG, alt, vr, vh, rng, mass, F, 0.0, FR)
                    if RDR.ANT_FAIL < 0.5:
                        beta_goal = RDR.BETA2
                        slewing = True
                        pos2_disc = False
                if LRS[LR_NOREAD] > 0.5:
                    if pos2_disc:
                        LRB[:] = lr_beams_nb(True, K)
                        LRS[LR_NOREAD] = 0.0
                        LRS[LR_POS2] = 1.0
                        nev = _record_event(EV, nev, EV_ANT_POS2, t - TIG, alt, vr, vh, rng, mass, F, 0.0, FR)
                    elif t - LRS[LR_TREPOS] > K.POS2_TIMEOUT and LRS[LR_ALARM523] < 0.5:
                        LRS[LR_ALARM523] = 1.0
                        nal = _record_alarm(AL, nal, 523, t - TIG)
                elif LRS[LR_READLR] > 0.5:
                    use = LRS[LR_PERMIT] > 0.5 and HCALC > K.HLROFF
                    # altitude (one sample, read just before the PIPAs)
                    if a_valid:
                        lowf = 1.0 if a_low else 0.0
                        if LRS[LR_LASTLOW] >= 0.0 and lowf != LRS[LR_LASTLOW]:
                            LRS[LR_LASTLOW] = lowf  # scale change: this reading is discarded
                        elif LRS[LR_STIL_H] > 0.5:
                            LRS[LR_STIL_H] -= 1.0
                            LRS[LR_LASTLOW] = lowf
                        else:
                            LRS[LR_LASTLOW] = lowf
                            cl = a_counts if a_low else a_counts * 5.0
                            tdh = 0.0
                            if RDR.TERRAIN_MODEL > 0.5 and phase != 66 and ABSC.shape[0] > 0:
                                HBp = mtxv(CBP_pip, LRB[0])
                                fp = axpy(K.HSCAL * cl, HBp, Rn)
                                tdh = terrain_model_dh(dot(sub(fp, LP), CGP[2]), ABSC, SLOPE)
                            Rn1, dH, acc, WH, hm = lr_altitude_update(Rn, cl, LRB[0], CBP_pip, norm(LP),
                                                                     LRS[LR_POSTHG] > 0.5, use, tdh, K)
                            LRS[LR_DH] = dH
                            LRS[LR_HMEAS] = hm
                            LRS[LR_WH] = WH
                            dH_disp = dH
                            hmeas_disp = hm
                            if acc:
                                LRS[LR_NUSED_H] += 1.0
                                if LRS[LR_HGOOD] < 0.5:
                                    LRS[LR_HGOOD] = 1.0
                                    nev = _record_event(EV, nev, EV_LR_ALT_USED, t - TIG, alt, vr, vh, rng, mass,
                                                        F, dH, FR)
                            else:
                                LRS[LR_NREJ_H] += 1.0
                            Rn[:] = Rn1
                            GPn[:] = lgc_gravity(Rn, MU)
                    else:
                        LRS[LR_STIL_H] = K.STILBAD
                    # velocity (five samples; one antenna axis per pass, X -> Y -> Z)
                    vrel_n = sub(Vn, cross(WM, Rn))
                    if norm(vrel_n) < K.LR_VEL_SPEED and v_n == 5 and t_prev > 0.0:
                        if v_allgood:
                            if LRS[LR_STIL_V] > 0.5:
                                LRS[LR_STIL_V] -= 1.0
                            else:
                                axis = int(LRS[LR_VSELECT])
                                VBp = mtxv(CBP_U, LRB[1 + axis])
                                VU = np.empty(3)
                                for i in range(3):
                                    VU[i] = Vprev[i] + dvU[i] + Gprev[i] * (t_U - t_prev)
                                VREL_U = sub(VU, cross(WM, Rn))
                                Vn1, dVv, accv, WV = lr_velocity_update(Vn, VREL_U, vsum[axis], axis, VBp,
                                                                       phase == 65 or phase == 66, use, K)
                                Vn[:] = Vn1
                                LRS[LR_DV] = dVv
                                LRS[LR_WV] = WV
                                if accv:
                                    LRS[LR_NUSED_V] += 1.0
                                    if LRS[LR_VGOOD] < 0.5:
                                        LRS[LR_VGOOD] = 1.0
                                        nev = _record_event(EV, nev, EV_LR_VEL_USED, t - TIG, alt, vr, vh, rng,
                                                            mass, F, dVv, FR)
                                else:
                                    LRS[LR_NREJ_V] += 1.0
                                LRS[LR_VSELECT] = float((axis + 1) % 3)
                        else:
                            LRS[LR_STIL_V] = K.STILBAD
            v_n = 0
            Vprev[:] = Vn
            Gprev[:] = GPn
            t_prev = t
            # navigation errors at this PIPA time (nav minus truth)
            upt = unit(R)
            alt_site = norm(R) - P.R_SITE
            nav_alt = norm(Rn) - norm(LP)
            nav_alt_err = nav_alt - alt_site
            vrel_truth = sub(V, cross(WM, R))
            vrel_nav = sub(Vn, cross(WM, Rn))
            nav_rate_err = dot(vrel_nav, unit(Rn)) - dot(vrel_truth, upt)
            dvh = sub(vrel_nav, vrel_truth)
            nav_vh_err = norm(axpy(-dot(dvh, upt), upt, dvh))
            if phase == 64 and phase_logged == 63:
                INFO[I_NAV_ALT_P64] = nav_alt_err
            if alt_site < 100.0 and np.isnan(INFO[I_NAV_ALT_100]) and phase > 0:
                INFO[I_NAV_ALT_100] = nav_alt_err
            if k == k_zoom:
                phase = P63
                # throttle-up: FEXT pulses, FCOLD = 0, dFA = 0 (LGC FLATOUT)
                pending = K.FEXT * FR / 100.0 / K.PULSE
                FCOLD = 0.0
                dFApct = 0.0
                t_last_cmd = t
                nev = _record_event(EV, nev, EV_THROTTLE_UP, t - TIG, alt, vr, vh, rng, mass, F, 0.0, FR)
                snapshot(INFO, I_SNAP_UP, R, V, site_now(S_TLAND, t, TLAND, P.OMEGA), NORB, P.OMEGA, mass, t - TIG)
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
                    snapshot(INFO, I_SNAP_P64, R, V, site_now(S_TLAND, t, TLAND, P.OMEGA), NORB, P.OMEGA, mass,
                             t - TIG)
                if phase == 65 or phase == 66:
                    if t_term0 < 0.0:
                        t_term0 = t
                if phase == 66:
                    # P66 entry (L099 STARTP66): VDG_X <- altitude rate, THROT memory reset,
                    # surface velocity computed once
                    VMOONP[:] = cross(WM, Rn)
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
                LP_in = landing_site_update(LP, t - tOLD, WM)
                AF, UNF, UNW, LPn, tOLD, TT, CGPn, RG, VG, thetaLPD, galarm = guidance_pass(
                    t, Rn, Vn, GPn, CBP_pip, mest, dAZ, dEL, phase, TG, LP, tOLD, TT, CGP, WM, K)
                LP[:] = LPn
                CGP[:] = CGPn
                if dAZ != 0.0 or dEL != 0.0:
                    # the crew designated a new point: the truth site moves by the displacement the
                    # LGC applied to its site vector (a navigation error stays an error)
                    S_now = axpy(1.0, sub(LP, LP_in), site_now(S_TLAND, t, TLAND, P.OMEGA))
                    S_now = scale(P.R_SITE / norm(S_now), S_now)
                    S_TLAND[:] = rotate_about(S_now, (0.0, 1.0, 0.0), -P.OMEGA * (t - TLAND))
                if ngl < GL.shape[0]:
                    # deviation from the reference quartic at the onboard T (Eq 1 with the full targets)
                    JTGr, STGr = target_jerk_snap(TG)
                    RRG, VRG, _ARG = reference_trajectory(TT, TG[0], TG[1], TG[2], JTGr, STGr)
                    GL[ngl, G_T] = t - TIG
                    GL[ngl, G_PHASE] = phase
                    GL[ngl, G_TT] = TT
                    for i in range(3):
                        GL[ngl, G_RG + i] = RG[i]
                        GL[ngl, G_VG + i] = VG[i]
                        GL[ngl, G_DR + i] = RG[i] - RRG[i]
                        GL[ngl, G_DV + i] = VG[i] - VRG[i]
                    GL[ngl, G_REDES] = 1.0 if (dAZ != 0.0 or dEL != 0.0) else 0.0
                    ngl += 1
                if galarm != 0:
                    nal = _record_alarm(AL, nal, galarm, t - TIG)
                    out_att = False
                    out_thr = False
                else:
                    if first_pass:
                        first_pass = False
                        dth_first = math.acos(min(1.0, max(-1.0, dot(UNF, CBP_pip[0]))))
                    AFCP[:] = AF
                    out_UNFCP[:] = UNF
                    # window pointing only below 30 000 ft in P63 (X-axis override inhibited)
                    if phase == P63 and norm(Rn) - norm(LP) > K.XOVERRIDE_ALT:
                        out_FLAG = 0
                        out_UNWCP[:] = CBP_pip[2]
                    else:
                        out_FLAG = 1
                        out_UNWCP[:] = UNW
                    out_att = True
                    out_thr = True
                T_last = TT
                if phase == P63:
                    INFO[I_T_LAST_P63] = t - TIG
                    INFO[I_P63_RG_X] = RG[0]
                    INFO[I_P63_RG_Z] = RG[2]
                    INFO[I_P63_VG_X] = VG[0]
                    INFO[I_P63_VG_Z] = VG[2]
                    INFO[I_P63_RG_Y] = RG[1]
                    INFO[I_P63_VG_Y] = VG[1]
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
                AFCP[:] = AF
                out_UNFCP[:] = UNF
                out_UNWCP[:] = CBP_pip[2]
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
                AFCP[:] = AF
                out_UNFCP[:] = UNF
                out_UNWCP[:] = CBP_pip[2]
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
                    INFO[I_TTHROTA] = T_last
                    # where the guidance thrust command crossed LOWCRIT, linear between the last
                    # maximum-thrust pass and this one (removes the 2-s pass quantisation)
                    if gtc_prev == gtc_prev and GTC != gtc_prev:
                        INFO[I_TTHROTA_INTERP] = T_prev_pass + (K.LOWCRIT - gtc_prev) / (GTC - gtc_prev) * (
                            T_last - T_prev_pass)
                if phase_logged == P63:
                    gtc_prev = GTC
                    T_prev_pass = T_last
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
                dGramp[:] = scale(0.05, dG)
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
        if kd == 0:
            rateRB[:] = 0.0
            if ramp_left > 0:
                for i in range(3):
                    thRB[i] += dGramp[i]
                    rateRB[i] = dGramp[i] / 0.1
                ramp_left -= 1
            if phase == 0 or landed:
                # before throttle-up the attitude is held
                rateRB[:] = 0.0
            follow_reference(thB, rateB, thRB, rateRB, 0.1, P)
            gimbal_matrix_into(CBP, thB[0], thB[1], thB[2])
            if ks == 0 and (drift[0] != 0.0 or drift[1] != 0.0 or drift[2] != 0.0):
                # the platform drifts by micro-radians per pass: updated every 2 s
                Mpl[:] = small_rotation(axpy(t - t_start, drift, phi0))
            if aligned:
                CBPI[:] = CBP
            else:
                mxm_into(CBPI, CBP, Mpl)
            uT[:] = mtxv(CBPI, u_thr_B)
        # ---------------- history ----------------
        if hist_due:
            lpd_now = math.degrees(thetaLPD) if phase_logged == 64 else np.nan
            T_now = T_last if (phase_logged == 63 or phase_logged == 64) else np.nan
            _record_history(HIST, nh, t - TIG, phase_logged, alt, vr, down, crossr, rng, vh, fwd, F / FR, GTC,
                            R, CBPI, lpd_now, T_now, mass, mest, prop, nav_alt_err, policy, dH_disp, hmeas_disp,
                            nav_rate_err, nav_vh_err, nav_alt, P.R_SITE)
            nh += 1
        # ---------------- truth: engine, DECA, forces, integration ----------------
        burning = engine_on and prop > 0.0
        Ndeca, pending = deca_step(Ndeca, pending, h, P.FRATE, P.NSAT)
        F_old = F
        F = engine_step(F, Ndeca, burning, eng_decay, P)
        if F > 0.65 * FR and F < 0.93 * FR:
            forbidden_time += h
        Fm = 0.5 * (F_old + F)  # mean thrust over the substep (the lag is integrated exactly)
        fa = Fm / mass
        fu = P.ULLAGE_F / mass if ullage_on else 0.0
        # leapfrog (kick-drift-kick) with the thrust held over the substep; written out in
        # scalars (no temporaries: this is the innermost loop)
        gk = gk_now
        for i in range(3):
            aI[i] = fa * uT[i] + fu * CBPI[0, i]
            V[i] += 0.5 * h * (gk * R[i] + aI[i])
            R[i] += h * V[i]
        # |R| and gravity at the new position: the second kick now, the first of the next substep
        r2 = R[0] * R[0] + R[1] * R[1] + R[2] * R[2]
        r_now = math.sqrt(r2)
        gk_now = -MU / (r2 * r_now)
        for i in range(3):
            V[i] += 0.5 * h * (gk_now * R[i] + aI[i])
        # PIPAs measure the non-gravitational acceleration in (misaligned) platform axes
        for i in range(3):
            if aligned:
                am = (1.0 + pipa_sf) * aI[i] + pipa_bias[i]
            else:
                am = (1.0 + pipa_sf) * (Mpl[i, 0] * aI[0] + Mpl[i, 1] * aI[1] + Mpl[i, 2] * aI[2]) + pipa_bias[i]
            pipa_acc[i] += h * am
            pipa_rod_acc[i] += h * am
        if burning:
            dm = Fm / P.VEX * h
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
        altc = r_now - P.R_SITE - h_terr
        if k > k_zoom and (altc < P.PROBE + 1.0 or k == k_off):
            S[:] = site_now(S_TLAND, t + h, TLAND, P.OMEGA)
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
                INFO[I_TILT] = math.degrees(math.acos(min(1.0, max(-1.0, dot(CBPI[0], upv)))))
                INFO[I_MISS] = rng2
                snapshot(INFO, I_SNAP_TD, R, V, S, NORB, P.OMEGA, mass, t + h - TIG)
                landed = True
                outcome = OUT_LANDED if prop > 0.0 else OUT_PROP
                break
        k += 1
    # final record
    if nh < HIST.shape[0]:
        alt, vr, down, crossr, rng, vh, fwd = truth_obs(R, V, S, NORB, P, XS, HS)
        _record_history(HIST, nh, t + h - TIG, phase_logged, alt, vr, down, crossr, rng, vh, fwd, F / FR, GTC,
                        R, CBPI, np.nan, np.nan, mass, mest, prop, nav_alt_err, policy, dH_disp, hmeas_disp,
                        nav_rate_err, nav_vh_err, nav_alt, P.R_SITE)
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
    INFO[I_LR_NREJ_H] = LRS[LR_NREJ_H]
    INFO[I_LR_NREJ_V] = LRS[LR_NREJ_V]
    INFO[I_LR_NUSED_H] = LRS[LR_NUSED_H]
    INFO[I_LR_NUSED_V] = LRS[LR_NUSED_V]
    INFO[I_PROP_USED] = P.PROP0 - prop
    INFO[I_MEST] = mest
    INFO[I_MASS] = mass
    INFO[I_T_END] = t - TIG
    INFO[I_FIRST_PASS_DTH] = dth_first
    INFO[I_MAX_FORBIDDEN] = forbidden_time
    return nh, nev, nal, ngl


@kernel
def _p65(RP, VP, GP, LP, CGP, WMOONP, MASS, K):
    """Luminary 099 P65: Fig 6's thrust computation with the velocity-nulling ACG."""
    RG, VG = guidance_state(RP, VP, LP, CGP, WMOONP)
    ACG = p65_velocity_nulling(VG, K)
    AFCP, UNFCP = thrust_acceleration_command(ACG, CGP, GP, MASS, K)
    return AFCP, UNFCP, RG, VG
