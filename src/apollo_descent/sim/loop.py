"""The scheduler of the closed loop: the flight computer, the world (truth) and the crew joined at
their rates (R-695 Fig 3).

Per clock tick (a truth substep of ``sim.substep``, default 0.05 s), in this order:
  computer's engine sequencing (ullage, ignition) -> truth observables -> crew (every 0.1 s: LPD
  clicks, ROD switch, attitude-hold switch, V57/V58) -> landing radar (antenna drive; the reads the
  computer makes before each PIPA read) -> SERVICER every 2 s (PIPA read, navigation and R12,
  sequencing, guidance, THROT) -> the computer's delayed outputs, P66 ROD pass, DAP every 0.1 s
  -> the world takes the computer's outputs (throttle pulses to the DECA, the DAP reference to
  the attitude) -> history -> truth substep (engine, integration, PIPAs, mass) -> contact light,
  engine stop, touchdown.
The computer is reached only through its :class:`~apollo_descent.lgc.interface.ComputerIO`; the
R-695 computer's functions are in :mod:`apollo_descent.lgc.servicer`, the truth step in
:mod:`apollo_descent.world.dynamics`, the output format in :mod:`apollo_descent.sim.outputs`.
:func:`apollo_descent.sim.run.fly_scenario` packs the scenario into the structures taken here.

Speed rules (a descent is ~14 000 ticks; see README "Tests, CI and benchmarks"): an array that
lives across ticks is created before the flight (by the caller: ``Work``, the computer's memory; the
flight allocates nothing, so that a CUDA thread can fly it) and only updated in place inside it:
rebinding it, even in a branch taken once, makes numba count references to it on every tick.
Temporaries are tuples (the :mod:`apollo_descent.vec` helpers return tuples), not small arrays,
which would each be a heap allocation. Arrays are written element by element (``vec.put``,
``put_row``, ``put_matrix``): a slice assignment ``a[:] = v`` makes a view and counts references to
it at each execution. The kernels called every tick or DAP cycle, and the once-per-pass and
per-radar-read ones called from one place, are ``@kernel(forceinline=True)`` (see
:func:`apollo_descent.jit.kernel`): inlined by LLVM, their arguments cost nothing. ``fly_kernel``
hands its arrays down as ``jit.borrowed`` views and its constants as ``jit.by_reference`` records
(docs/architecture.md, "Speed rules of the compiled loop").
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..crew.pilot import manual_horizontal
from ..crew.script import triggered
from ..jit import borrowed, by_reference, kernel
from ..lgc.attitude import gimbal_angles, gimbal_matrix_into
from ..lgc.guidance import reference_trajectory, target_jerk_snap
from ..lgc.ignition import kepler_rv
from ..lgc.interface import (
    DL_DH,
    DL_FIRST_PASS_DTH,
    DL_GTC,
    DL_GUIDTIME,
    DL_HMEAS,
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
    E_ANT_POS2,
    E_HIGH_GATE,
    E_LR_ALT_USED,
    E_LR_VEL_USED,
    E_P64,
    E_P65,
    E_P66,
    E_REDESIGNATION,
    E_ROD_CLICK,
    E_THROTTLE_RECOVERY,
    E_THROTTLE_UP,
    IN_LPD_AZ,
    IN_LPD_EL,
    IN_LR_ALT_COUNTS,
    IN_LR_ALT_GOOD,
    IN_LR_ALT_LOW,
    IN_LR_POS2,
    IN_T,
    IN_TICK,
    OUT_ANT_POS2,
    OUT_NAL,
    OUT_NEV,
    OUT_PROGRAM,
    OUT_SEQ,
    OUT_THR_NEW,
    OUT_THR_PULSES,
    OUT_WAKE,
    PIPA_ACC,
    PIPA_READ,
    PIPA_ROD,
)
from ..lgc.navigation import lr_read_at, lr_read_schedule, lr_read_velocity
from ..lgc.servicer import (
    dap_cycle,
    downlink_final,
    key_lr_permit,
    key_rod,
    lgc_coast,
    lgc_sequence,
    lgc_start,
    lgc_timers,
    servicer_guide,
    servicer_navigate,
    servicer_sequence,
    switch_attitude_hold,
)
from ..lr_geometry import antenna_to_body_into, beams_antenna_into
from ..units import F_RATED
from ..vec import (
    add,
    axpy,
    cross,
    dot,
    mtxv,
    mxm_into,
    norm,
    put,
    put_matrix,
    put_rows,
    rotate_about,
    scale,
    sub,
    unit,
)
from ..world.attitude import attitude_from_thrust_rows, follow_reference, thrust_dir_body
from ..world.dynamics import (
    EVT_LOW_LEVEL,
    EVT_PROP_OUT,
    N_W,
    W_ENGINE_ON,
    W_F,
    W_FORBIDDEN,
    W_MASS,
    W_PENDING,
    W_PROP,
    W_R_NOW,
    W_ULLAGE_ON,
    gravity_factor,
    small_rotation_into,
    truth_substep,
)
from ..world.imu import pipa_read
from ..world.moon import site_now, terrain_height, truth_obs
from ..world.radar import (
    ANT_POS2,
    ANT_SLEWING,
    ANT_T_ALT_IN,
    ANT_T_VEL_IN,
    LAMBDA_BEAM,
    N_ANT,
    XI,
    acquired,
    antenna_command_position2,
    antenna_drive,
    antenna_init,
    antenna_usable,
    sample_altimeter_rng,
    sample_velocity_rng,
)
from ..world.rng import N_RNG, rng_seed
from .outputs import (
    EV_ABORT,
    EV_ANT_POS2,
    EV_CONTACT,
    EV_ENGINE_OFF,
    EV_HIGH_GATE,
    EV_IGNITION,
    EV_LOW_LEVEL,
    EV_LR_ALT_GOOD,
    EV_LR_ALT_USED,
    EV_LR_VEL_GOOD,
    EV_LR_VEL_USED,
    EV_P63_KEYED,
    EV_P64,
    EV_P65,
    EV_P66,
    EV_PROP_OUT,
    EV_REDESIGNATION,
    EV_ROD_CLICK,
    EV_THROTTLE_RECOVERY,
    EV_THROTTLE_UP,
    EV_TOUCHDOWN,
    EV_ULLAGE,
    EV_V57,
    EV_V58,
    G_CMD_TILT,
    G_DR,
    G_DV,
    G_PHASE,
    G_REDES,
    G_RG,
    G_T,
    G_THR_TILT,
    G_TT,
    G_UNFC,
    G_UT,
    G_VG,
    I_FIRST_PASS_DTH,
    I_GUIDTIME,
    I_IGN_ALARM,
    I_IGN_ITERS,
    I_IGN_RG_Y,
    I_IGN_VG_X,
    I_IGN_VG_Y,
    I_IGN_VG_Z,
    I_LR_NREJ_H,
    I_LR_NREJ_V,
    I_LR_NUSED_H,
    I_LR_NUSED_V,
    I_MASS,
    I_MAX_FORBIDDEN,
    I_MEST,
    I_MISS,
    I_NAV_ALT_100,
    I_NAV_ALT_P64,
    I_OUTCOME,
    I_P63_MASS,
    I_P63_RG_X,
    I_P63_RG_Y,
    I_P63_RG_Z,
    I_P63_T,
    I_P63_VG_X,
    I_P63_VG_Y,
    I_P63_VG_Z,
    I_PROP_LEFT,
    I_PROP_USED,
    I_RBRIG_X,
    I_RBRIG_Z,
    I_SITE_CROSS,
    I_SITE_DOWN,
    I_SLANT_TIG,
    I_SNAP_P64,
    I_SNAP_TD,
    I_SNAP_UP,
    I_T_END,
    I_T_LAST_P63,
    I_TIG,
    I_TILT,
    I_TLAND,
    I_TTHROTA,
    I_TTHROTA_INTERP,
    I_VBRIG,
    I_VH,
    I_VV,
    OUT_ABORT,
    OUT_IGN_FAIL,
    OUT_LANDED,
    OUT_PROP,
    record_alarm,
    record_event,
    record_history,
    snapshot,
)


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



class PadLoad(NamedTuple):
    """What the ground loads into the computer's erasable: the braking and approach targets (5, 3)
    (rows RTG, VTG, ATG, JTG, STG), the ignition constants IGN = (RBRIG_X, RBRIG_Z, VBRIG, K_X, K_Y,
    K_V) and the onboard terrain model (ABSC, SLOPE)."""

    TGB: np.ndarray
    TGA: np.ndarray
    IGN: np.ndarray
    ABSC: np.ndarray
    SLOPE: np.ndarray


class Start(NamedTuple):
    """The flight at P63 keying (clock 0): TLAND (nominal landing time, clock s), the truth site at
    TLAND (platform), truth position and velocity, the onboard state errors (navigated minus true),
    the IMU errors (PIPA bias xyz, scale factor, misalignment xyz, drift xyz) and the scripted radar
    dropouts (n, 2) (s after ignition)."""

    TLAND: float
    S_TLAND: np.ndarray
    R0: np.ndarray
    V0: np.ndarray
    DR0: np.ndarray
    DV0: np.ndarray
    IMUERR: np.ndarray
    DROP: np.ndarray


class Crew(NamedTuple):
    """The crew script: REDES (n, 4) [trigger kind, value, az clicks, el clicks]; RODC (n, 3)
    [kind, value, clicks]; TAKEOVER (2,) [kind, value] (kind < 0: none); LRCMD (n, 3) [kind, value,
    permit]: V57 (1) / V58 (0)."""

    REDES: np.ndarray
    RODC: np.ndarray
    TAKEOVER: np.ndarray
    LRCMD: np.ndarray


class Terrain(NamedTuple):
    """The true along-track terrain profile: XS (ascending, m, negative before the site), HS (m)."""

    XS: np.ndarray
    HS: np.ndarray


class Recording(NamedTuple):
    """The outputs (sim/outputs.py): HIST (rows, H_NCOL), EV (n, EV_NCOL), AL (n, 2), INFO (I_N,),
    GL (rows, G_NCOL) (a (0, G_NCOL) array records no guidance-pass log)."""

    HIST: np.ndarray
    EV: np.ndarray
    AL: np.ndarray
    INFO: np.ndarray
    GL: np.ndarray


class Truth(NamedTuple):
    """The world's arrays (updated in place): W scalars (world.dynamics W_*), position R and
    velocity V (platform axes, inertial), body gimbal angles thB and rates rateB, the body matrix
    CBPI (rows XB, YB, ZB, inertial), the platform misalignment Mpl, the thrust unit vector uT,
    the last applied acceleration aI, the site now S and at TLAND S_TLAND, the PIPA carry, the
    radar antenna ANT (world.radar ANT_*) and its matrix M_NB_A, the flags (altitude good seen,
    velocity good seen) FLAGS."""

    W: np.ndarray
    R: np.ndarray
    V: np.ndarray
    thB: np.ndarray
    rateB: np.ndarray
    CBPI: np.ndarray
    Mpl: np.ndarray
    uT: np.ndarray
    aI: np.ndarray
    S: np.ndarray
    S_TLAND: np.ndarray
    CARRY: np.ndarray
    ANT: np.ndarray
    M_NB_A: np.ndarray
    FLAGS: np.ndarray


class Work(NamedTuple):
    """A flight's own arrays besides the computer's, filled by the flight itself before its loop
    (:func:`new_work` makes them for a CPU flight; on a GPU they are rows of arrays with a run axis,
    campaign/gpu.py): the world TR (Truth), the scheduler's scalars SIM (N_*), the crew script's
    flags DONE (4, n) and triggers CT (4, n, 2) (:func:`crew_triggers`), the radar beams in antenna
    axes B_ANT (4, 3) and the truth's noise generator RNG (world/rng.py, N_RNG)."""

    TR: Truth
    SIM: np.ndarray
    DONE: np.ndarray
    CT: np.ndarray
    B_ANT: np.ndarray
    RNG: np.ndarray


#: downlink slot -> info slot, copied when the flight ends
_DL_INFO = (
    (DL_GUIDTIME, I_GUIDTIME), (DL_TIG, I_TIG), (DL_IGN_ITERS, I_IGN_ITERS), (DL_IGN_ALARM, I_IGN_ALARM),
    (DL_RBRIG_X, I_RBRIG_X), (DL_RBRIG_Z, I_RBRIG_Z), (DL_VBRIG, I_VBRIG), (DL_IGN_RG_Y, I_IGN_RG_Y),
    (DL_IGN_VG_X, I_IGN_VG_X), (DL_IGN_VG_Y, I_IGN_VG_Y), (DL_IGN_VG_Z, I_IGN_VG_Z), (DL_T_LAST_P63, I_T_LAST_P63),
    (DL_P63_RG_X, I_P63_RG_X), (DL_P63_RG_Y, I_P63_RG_Y), (DL_P63_RG_Z, I_P63_RG_Z), (DL_P63_VG_X, I_P63_VG_X),
    (DL_P63_VG_Y, I_P63_VG_Y), (DL_P63_VG_Z, I_P63_VG_Z), (DL_P63_MASS, I_P63_MASS), (DL_P63_T, I_P63_T),
    (DL_TTHROTA, I_TTHROTA), (DL_TTHROTA_INTERP, I_TTHROTA_INTERP), (DL_FIRST_PASS_DTH, I_FIRST_PASS_DTH),
    (DL_LR_NREJ_H, I_LR_NREJ_H), (DL_LR_NREJ_V, I_LR_NREJ_V), (DL_LR_NUSED_H, I_LR_NUSED_H),
    (DL_LR_NUSED_V, I_LR_NUSED_V), (DL_MEST, I_MEST),
)
# the computer's event codes are the recording's
assert (E_THROTTLE_UP, E_THROTTLE_RECOVERY, E_P64, E_P65, E_P66, E_REDESIGNATION, E_ROD_CLICK, E_HIGH_GATE,
        E_ANT_POS2, E_LR_ALT_USED, E_LR_VEL_USED) == (
    EV_THROTTLE_UP, EV_THROTTLE_RECOVERY, EV_P64, EV_P65, EV_P66, EV_REDESIGNATION, EV_ROD_CLICK, EV_HIGH_GATE,
    EV_ANT_POS2, EV_LR_ALT_USED, EV_LR_VEL_USED)
#: bits of what drain_events saw
SEEN_THROTTLE_UP, SEEN_P64, SEEN_TERMINAL, SEEN_REDES = 1, 2, 4, 8


@kernel(inline="always")
def drain_events(OUT, EVQ, EV, nev, t_rel, obs, mass, F, FRATED):
    """Record the computer's queued events with the truth of this moment; returns (nev, SEEN_* bits)."""
    seen = 0
    for j in range(int(OUT[OUT_NEV])):
        code = int(EVQ[j, 0])
        nev = record_event(EV, nev, code, t_rel, obs, mass, F, EVQ[j, 1], FRATED, EVQ[j, 2])
        if code == EV_THROTTLE_UP:
            seen |= SEEN_THROTTLE_UP
        elif code == EV_P64:
            seen |= SEEN_P64
        elif code == EV_P65 or code == EV_P66:
            seen |= SEEN_TERMINAL
        elif code == EV_REDESIGNATION:
            seen |= SEEN_REDES
    OUT[OUT_NEV] = 0.0
    return nev, seen


@kernel(inline="always")
def drain_alarms(OUT, ALQ, AL, nal, t_rel):
    """Record the computer's queued program alarms."""
    for j in range(int(OUT[OUT_NAL])):
        nal = record_alarm(AL, nal, ALQ[j], t_rel)
    OUT[OUT_NAL] = 0.0
    return nal


@kernel
def crew_triggers(REDES, RODC, TAKEOVER, LRCMD, DONE, CT):
    """The crew script's DONE flags (4, n) and its triggers in one array CT (4, n, 2) of (kind,
    value), rows (redesignations, ROD clicks, V57/V58, takeover), written (n: see new_work); kind -1:
    no action."""
    for r in range(4):
        for j in range(CT.shape[1]):
            DONE[r, j] = False
            CT[r, j, 0] = -1.0
            CT[r, j, 1] = -1.0
    DONE[3, 0] = TAKEOVER[0] < 0.0
    for j in range(REDES.shape[0]):
        CT[0, j, 0], CT[0, j, 1] = REDES[j, 0], REDES[j, 1]
    for j in range(RODC.shape[0]):
        CT[1, j, 0], CT[1, j, 1] = RODC[j, 0], RODC[j, 1]
    for j in range(LRCMD.shape[0]):
        CT[2, j, 0], CT[2, j, 1] = LRCMD[j, 0], LRCMD[j, 1]
    CT[3, 0, 0], CT[3, 0, 1] = TAKEOVER[0], TAKEOVER[1]


@kernel(forceinline=True)
def count_mod(i, n):
    """(i + 1) modulo n for 0 <= i < n, without the integer division (which is not free every tick)."""
    return i + 1 if i + 1 < n else 0


@kernel(forceinline=True)
def crew_due(CT, DONE, tt):
    """True when one of the crew's scripted actions (crew_triggers) fires this DAP cycle: the
    cheap check every cycle, so that crew_step and its arrays are touched only then."""
    t_ign, tp64, tterm, alt = tt
    for r in range(4):
        for j in range(CT.shape[1]):
            if not DONE[r, j] and triggered(int(CT[r, j, 0]), CT[r, j, 1], t_ign, tp64, tterm, alt):
                return True
    return False


@kernel
def crew_step(REDES, RODC, TAKEOVER, LRCMD, DONE, LS, LRS, IN, OUT, EVQ, EV, nev, tt, obs, mass, F, FRATED):
    """The crew's scripted inputs (sim.loop.Crew), checked every DAP cycle, into the computer's
    counters, keys and switches. tt = (t from ignition, since P64 (-1 before), since the terminal
    phase started (-1 before), altitude); DONE (4, n) flags."""
    t_ign, tp64, tterm, alt = tt
    for j in range(REDES.shape[0]):
        if not DONE[0, j] and triggered(int(REDES[j, 0]), REDES[j, 1], t_ign, tp64, tterm, alt):
            DONE[0, j] = True
            IN[IN_LPD_AZ] += int(REDES[j, 2])
            IN[IN_LPD_EL] += int(REDES[j, 3])
    for j in range(RODC.shape[0]):
        if not DONE[1, j] and triggered(int(RODC[j, 0]), RODC[j, 1], t_ign, tp64, tterm, alt):
            DONE[1, j] = True
            key_rod(LS, OUT, EVQ, RODC[j, 2])
    if OUT[OUT_NEV] > 0.0:
        nev, _ = drain_events(OUT, EVQ, EV, nev, t_ign, obs, mass, F, FRATED)
    for j in range(LRCMD.shape[0]):
        if not DONE[2, j] and triggered(int(LRCMD[j, 0]), LRCMD[j, 1], t_ign, tp64, tterm, alt):
            DONE[2, j] = True
            key_lr_permit(LRS, LRCMD[j, 2])
            code = EV_V57 if LRCMD[j, 2] > 0.5 else EV_V58
            nev = record_event(EV, nev, code, t_ign, obs, mass, F, 0.0, FRATED, np.nan)
    if not DONE[3, 0] and triggered(int(TAKEOVER[0]), TAKEOVER[1], t_ign, tp64, tterm, alt):
        DONE[3, 0] = True
        switch_attitude_hold(LS)
    return nev


@kernel(forceinline=True)
def radar_altimeter(RDR, R, S, S_TLAND, CBPI, ANT, M_NB_A, FLAGS, B_ANT, IN, tk, NORB, geo, DROP, EV, nev, obs,
                    mass, F, FRATED, RNG):
    """The altimeter read the computer makes before its PIPA read: the counts and discretes into
    IN, with the data-good event. tk = (t, TIG); geo = (TLAND, OMEGA, R_SITE, XS, HS); RNG: the
    truth's noise generator (world/rng.py)."""
    t, TIG = tk
    TLAND, OMEGA, R_SITE, XS, HS = geo
    usable = antenna_usable(ANT, RDR, t, t - TIG, DROP)
    put(S, site_now(S_TLAND, t, TLAND, OMEGA))
    cnt, low, inwin, a_slant = sample_altimeter_rng(R, CBPI, M_NB_A, B_ANT, S, NORB, XS, HS, R_SITE, usable, RDR, RNG)
    t_in, a_valid = acquired(inwin, ANT[ANT_T_ALT_IN], t, RDR.ACQ)
    ANT[ANT_T_ALT_IN] = t_in
    if a_valid and FLAGS[0] < 0.5:
        FLAGS[0] = 1.0
        nev = record_event(EV, nev, EV_LR_ALT_GOOD, t - TIG, obs, mass, F, a_slant, FRATED, np.nan)
    IN[IN_LR_ALT_COUNTS] = cnt
    IN[IN_LR_ALT_LOW] = 1.0 if low else 0.0
    IN[IN_LR_ALT_GOOD] = 1.0 if a_valid else 0.0
    return nev


@kernel(forceinline=True)
def radar_velocity(RDR, R, V, aI, CBPI, ANT, M_NB_A, FLAGS, B_ANT, LRR, LRRV, PIPA, CBP, rd, tk, alt, DROP, EV, nev,
                   obs, mass, F, FRATED, RNG):
    """A velocity read (rd = (its time after this tick, first read of the pass, mid read)): the truth carried
    to the read's own time (constant acceleration, attitude of the tick), the counts into the computer's read
    routine, with the data-good event. tk = (t, TIG, OMEGA, MU); RNG: the truth's noise generator."""
    t, TIG, OMEGA, MU = tk
    dt, vel_first, vel_mid = rd
    usable = antenna_usable(ANT, RDR, t, t - TIG, DROP)
    r = norm(R)
    gk = -MU / (r * r * r)
    Vr = (V[0] + dt * (aI[0] + gk * R[0]), V[1] + dt * (aI[1] + gk * R[1]), V[2] + dt * (aI[2] + gk * R[2]))
    Rr = (R[0] + dt * V[0], R[1] + dt * V[1], R[2] + dt * V[2])
    vrel_t = sub(Vr, cross((0.0, OMEGA, 0.0), Rr))
    cnts, inwin = sample_velocity_rng(vrel_t, CBPI, M_NB_A, B_ANT, alt, usable, RDR, RNG)
    t_in, good = acquired(inwin, ANT[ANT_T_VEL_IN], t, RDR.ACQ)
    ANT[ANT_T_VEL_IN] = t_in
    lr_read_velocity(LRR, LRRV, PIPA, CBP, cnts, good, vel_first, vel_mid, t)
    if good and FLAGS[1] < 0.5:
        FLAGS[1] = 1.0
        nev = record_event(EV, nev, EV_LR_VEL_GOOD, t - TIG, obs, mass, F, 0.0, FRATED, np.nan)
    return nev


# the scheduler's own scalars (array SIM)
N_NAVERR, N_NAVRATE, N_NAVVH, N_NAVALT, N_T_P64, N_T_TERM0, N_T_CONTACT, N_K_OFF = range(8)
N_SIM = 8


@kernel
def init_sim(SIM):
    """The scheduler's scalars at the start: navigation errors unknown, no P64, terminal phase, contact yet."""
    for i in range(N_SIM):
        SIM[i] = np.nan
    SIM[N_T_P64] = -1.0
    SIM[N_T_TERM0] = -1.0
    SIM[N_T_CONTACT] = -1.0
    SIM[N_K_OFF] = -1.0


@kernel
def nav_errors(DL, DLV, R, V, SIM, INFO, P):
    """Navigated minus true state at the PIPA time (the computer's downlinked state against truth)."""
    Rn, Vn, LP = DLV[DV_RN], DLV[DV_VN], DLV[DV_LP]
    WM = (0.0, P.OMEGA, 0.0)
    upt = unit(R)
    alt_site = norm(R) - P.R_SITE
    nav_alt = norm(Rn) - norm(LP)
    nav_alt_err = nav_alt - alt_site
    vrel_truth = sub(V, cross(WM, R))
    vrel_nav = sub(Vn, cross(WM, Rn))
    SIM[N_NAVRATE] = dot(vrel_nav, unit(Rn)) - dot(vrel_truth, upt)
    dvh = sub(vrel_nav, vrel_truth)
    SIM[N_NAVVH] = norm(axpy(-dot(dvh, upt), upt, dvh))
    SIM[N_NAVERR] = nav_alt_err
    SIM[N_NAVALT] = nav_alt
    if DL[DL_NAV_PHASE] == 64 and DL[DL_NAV_PROGRAM] == 63:
        INFO[I_NAV_ALT_P64] = nav_alt_err
    if alt_site < 100.0 and np.isnan(INFO[I_NAV_ALT_100]) and DL[DL_NAV_PHASE] > 0:
        INFO[I_NAV_ALT_100] = nav_alt_err


@kernel
def log_pass(GL, ngl, DL, DLV, TGB, TGA, t_rel, R, uT):
    """One row of the guidance-pass log from the computer's downlink of its last P63/P64 pass, with the
    truth thrust axis ``uT`` and position ``R`` at the pass."""
    DL[DL_PASS_NEW] = 0.0
    if ngl >= GL.shape[0]:
        return ngl
    phase = DL[DL_PASS_PHASE]
    TT = DL[DL_PASS_TT]
    TG = TGB if phase == 63 else TGA
    # deviation from the reference quartic at the onboard T (Eq 1 with the full targets)
    JTGr, STGr = target_jerk_snap(TG)
    RRG, VRG, _ARG = reference_trajectory(TT, TG[0], TG[1], TG[2], JTGr, STGr)
    GL[ngl, G_T] = t_rel
    GL[ngl, G_PHASE] = phase
    GL[ngl, G_TT] = TT
    for i in range(3):
        GL[ngl, G_RG + i] = DLV[DV_RG, i]
        GL[ngl, G_VG + i] = DLV[DV_VG, i]
        GL[ngl, G_DR + i] = DLV[DV_RG, i] - RRG[i]
        GL[ngl, G_DV + i] = DLV[DV_VG, i] - VRG[i]
    GL[ngl, G_REDES] = DL[DL_PASS_REDES]
    up = unit(R)
    for i in range(3):
        GL[ngl, G_UNFC + i] = DLV[DV_UNFCP, i]
        GL[ngl, G_UT + i] = uT[i]
    GL[ngl, G_CMD_TILT] = math.degrees(math.acos(min(1.0, max(-1.0, dot(unit(DLV[DV_UNFCP]), up)))))
    GL[ngl, G_THR_TILT] = math.degrees(math.acos(min(1.0, max(-1.0, dot(uT, up)))))
    return ngl + 1


@kernel
def move_site(S_TLAND, shift, t, TLAND, P):
    """The crew designated a new point: the truth site moves by the displacement the computer
    applied to its site vector (a navigation error stays an error)."""
    S_now = axpy(1.0, shift, site_now(S_TLAND, t, TLAND, P.OMEGA))
    S_now = scale(P.R_SITE / norm(S_now), S_now)
    put(S_TLAND, rotate_about(S_now, (0.0, 1.0, 0.0), -P.OMEGA * (t - TLAND)))


@kernel(forceinline=True)
def servicer_pass(K, P, PAD, LGC, IO, CARRY, R, V, SIM, INFO, k):
    """The computer's SERVICER pass at a PIPA read: the IMU's whole pulses into PIPA_READ,
    navigation (with the truth comparison of its downlinked state), sequencing, the commander's
    hand controller in P66, guidance. LGC and IO are the computer's memory and boundary arrays
    (lgc.memory.LGCState, lgc.interface.ComputerIO order)."""
    LS, LV, LM, LRS, LRB, LRR, LRRV = LGC
    IN, PIPA, CBP, ACA, OUT, DAPREF, DL, DLV, EVQ, ALQ = IO
    dv = pipa_read(PIPA[PIPA_ACC], CARRY, P.PIPA_QUANT)
    for i in range(3):
        PIPA[PIPA_READ, i] = dv[i]
        PIPA[PIPA_ACC, i] = 0.0
    servicer_navigate(LS, LV, LM, LRS, LRB, LRR, LRRV, IN, PIPA, CBP, OUT, DL, DLV, EVQ, ALQ, K, PAD.ABSC, PAD.SLOPE)
    nav_errors(DL, DLV, R, V, SIM, INFO, P)
    servicer_sequence(LS, LV, IN, PIPA, OUT, DLV, EVQ, K, k)
    if OUT[OUT_PROGRAM] == 66:
        AF, _UNF = manual_horizontal(DLV[DV_VN], DLV[DV_VMOONP], P.PILOT_TAU, K)
        for i in range(3):
            ACA[i] = AF[i]
    servicer_guide(LS, LV, LM, IN, ACA, OUT, DL, DLV, EVQ, ALQ, K, PAD.TGB, PAD.TGA, k)


@kernel(forceinline=True)
def servicer_after(P, RDR, TGB, TGA, OUT, EVQ, ALQ, DL, DLV, W, R, V, uT, S_TLAND, ANT, EV, AL, INFO, GL, SIM, tk,
                   NORB,
                   obs, counts):
    """After a SERVICER pass: the computer's events, alarms, downlink and antenna command taken
    into the recording and the world (snapshots, the crew's view of P64 and the terminal phase, a
    redesignation moving the truth site). Only the arrays it uses are passed (each array argument
    is reference-counted at every call). tk = (t, TIG, TLAND); counts = (nev, nal, ngl)."""
    t, TIG, TLAND = tk
    nev, nal, ngl = counts
    mass = W[W_MASS]
    nev, seen = drain_events(OUT, EVQ, EV, nev, t - TIG, obs, mass, W[W_F], F_RATED)
    nal = drain_alarms(OUT, ALQ, AL, nal, t - TIG)
    if seen & SEEN_THROTTLE_UP:
        snapshot(INFO, I_SNAP_UP, R, V, site_now(S_TLAND, t, TLAND, P.OMEGA), NORB, P.OMEGA, mass, t - TIG)
    if seen & SEEN_P64:
        SIM[N_T_P64] = t
        snapshot(INFO, I_SNAP_P64, R, V, site_now(S_TLAND, t, TLAND, P.OMEGA), NORB, P.OMEGA, mass, t - TIG)
    if seen & SEEN_TERMINAL and SIM[N_T_TERM0] < 0.0:
        SIM[N_T_TERM0] = t
    if seen & SEEN_REDES:
        move_site(S_TLAND, DLV[DV_SITE_SHIFT], t, TLAND, P)
    if DL[DL_PASS_NEW] > 0.5:
        ngl = log_pass(GL, ngl, DL, DLV, TGB, TGA, t - TIG, R, uT)
    if OUT[OUT_ANT_POS2] > 0.5:
        OUT[OUT_ANT_POS2] = 0.0
        antenna_command_position2(ANT, RDR)
    return nev, nal, ngl


@kernel(inline="always")
def onboard_display(OUT, DL):
    """What the history shows of the computer: (GTC %, LPD deg in P64, T in P63/P64, mass
    estimate, THROT policy, Delta-H, LR altitude)."""
    prog = OUT[OUT_PROGRAM]
    lpd = math.degrees(DL[DL_LPD]) if prog == 64 else np.nan
    T_now = DL[DL_TT] if (prog == 63 or prog == 64) else np.nan
    return (DL[DL_GTC], lpd, T_now, DL[DL_MEST], DL[DL_POLICY], DL[DL_DH], DL[DL_HMEAS])


@kernel
def surface_step(P, TR, REC, SIM, TERR, NORB, k, tk, nev, FRATED):
    """Contact light (the probes touch), the crew's engine stop after its delay, touchdown (the
    state at the surface), from the truth at the end of this substep. tk = (t, h, TIG, TLAND).
    Returns (nev, landed)."""
    t, h, TIG, TLAND = tk
    W, INFO = TR.W, REC.INFO
    put(TR.S, site_now(TR.S_TLAND, t + h, TLAND, P.OMEGA))
    alt2, vr2, down2, cr2, rng2, vh2, fwd2 = truth_obs(TR.R, TR.V, TR.S, NORB, P, TERR.XS, TERR.HS)
    obs2 = (alt2, vr2, vh2, rng2)
    if SIM[N_T_CONTACT] < 0.0 and alt2 <= P.PROBE:
        SIM[N_T_CONTACT] = t
        nev = record_event(REC.EV, nev, EV_CONTACT, t + h - TIG, obs2, W[W_MASS], W[W_F], 0.0, FRATED, np.nan)
        SIM[N_K_OFF] = k + int(round(P.ENGINE_OFF_DELAY / h))
    if k == SIM[N_K_OFF]:
        W[W_ENGINE_ON] = 0.0
        nev = record_event(REC.EV, nev, EV_ENGINE_OFF, t + h - TIG, obs2, W[W_MASS], W[W_F], 0.0, FRATED, np.nan)
    if alt2 <= 0.0:
        # touchdown (or impact): the state at the surface
        nev = record_event(REC.EV, nev, EV_TOUCHDOWN, t + h - TIG, obs2, W[W_MASS], W[W_F], 0.0, FRATED, np.nan)
        INFO[I_VV] = vr2
        INFO[I_VH] = vh2
        INFO[I_TILT] = math.degrees(math.acos(min(1.0, max(-1.0, dot(TR.CBPI[0], unit(TR.R))))))
        INFO[I_MISS] = rng2
        snapshot(INFO, I_SNAP_TD, TR.R, TR.V, TR.S, NORB, P.OMEGA, W[W_MASS], t + h - TIG)
        return nev, True
    return nev, False


@kernel
def truth_events(evt, EV, nev, t_rel, obs, W, FRATED):
    """The events of a truth substep: propellant depleted, low-level sensor."""
    if evt & EVT_PROP_OUT:
        nev = record_event(EV, nev, EV_PROP_OUT, t_rel, obs, W[W_MASS], W[W_F], 0.0, FRATED, np.nan)
    if evt & EVT_LOW_LEVEL:
        nev = record_event(EV, nev, EV_LOW_LEVEL, t_rel, obs, W[W_MASS], W[W_F], W[W_PROP], FRATED, np.nan)
    return nev


@kernel
def start_truth(P, RDR, FL, t_start, UNFCP, TR, CBP):
    """The world at the SERVICER start, written into TR (a Truth; what it holds on entry does not
    matter): the conic coast from P63 keying, the ignition attitude the crew set up (XB along the
    ignition algorithm's UNFCP; its matrix into CBP, the computer's CDU attitude), the IMU
    misalignment, the antenna. Returns (aligned, u_thr_B): no misalignment or drift, the thrust
    direction in body axes."""
    R, V, _ = kepler_rv(FL.R0, FL.V0, t_start, P.MU)
    put(TR.R, R)
    put(TR.V, V)
    put_rows(CBP, attitude_from_thrust_rows(UNFCP, unit(R), P.WINDOWS_UP))
    TR.thB[0], TR.thB[1], TR.thB[2] = gimbal_angles(CBP)
    IMU = FL.IMUERR
    small_rotation_into(TR.Mpl, (IMU[4], IMU[5], IMU[6]))
    aligned = norm((IMU[4], IMU[5], IMU[6])) == 0.0 and norm((IMU[7], IMU[8], IMU[9])) == 0.0
    if aligned:
        put_matrix(TR.CBPI, CBP)
    else:
        mxm_into(TR.CBPI, CBP, TR.Mpl)
    W = TR.W
    for i in range(W.shape[0]):
        W[i] = 0.0
    W[W_MASS] = P.MASS0
    W[W_PROP] = P.PROP0
    for i in range(TR.ANT.shape[0]):
        TR.ANT[i] = 0.0
    antenna_init(TR.ANT, RDR)
    u_thr_B = thrust_dir_body(P.TRIM_Y, P.TRIM_Z)
    put(TR.uT, mtxv(TR.CBPI, u_thr_B))
    put(TR.rateB, (0.0, 0.0, 0.0))
    put(TR.aI, (0.0, 0.0, 0.0))
    put(TR.S, FL.S_TLAND)
    put(TR.S_TLAND, FL.S_TLAND)
    put(TR.CARRY, (0.0, 0.0, 0.0))
    antenna_to_body_into(TR.M_NB_A, RDR.ALPHA1, RDR.BETA1)
    TR.FLAGS[0] = 0.0
    TR.FLAGS[1] = 0.0
    gravity_factor(W, TR.R, P.MU)
    return aligned, u_thr_B


@kernel
def downlink_info(INFO, DL):
    """The computer's downlink slots that the flight's INFO keeps (_DL_INFO)."""
    for j in range(len(_DL_INFO)):
        INFO[_DL_INFO[j][1]] = DL[_DL_INFO[j][0]]


@kernel
def finish(P, TR, REC, io, st, SIM, geo, tk, landed, counts):
    """The end of a flight: the last history row, the outcome, the site shift, the totals and the
    computer's downlink into INFO. geo = (NORB, ALONG, S0_TLAND, XS, HS); tk = (t, h, TIG);
    counts = (nh, nev, obs). Returns (nh, nev)."""
    NORB, ALONG, S0_TLAND, XS, HS = geo
    t, h, TIG = tk
    nh, nev, obs = counts
    W, INFO, FR = TR.W, REC.INFO, F_RATED
    if nh < REC.HIST.shape[0]:
        alt, vr, down, crossr, rng, vh, fwd = truth_obs(TR.R, TR.V, TR.S, NORB, P, XS, HS)
        obs = (alt, vr, vh, rng)
        onb = (io.DL[DL_GTC], np.nan, np.nan, io.DL[DL_MEST], io.DL[DL_POLICY], io.DL[DL_DH], io.DL[DL_HMEAS])
        record_history(REC.HIST, nh, t + h - TIG, io.OUT[OUT_PROGRAM], (alt, vr, down, crossr, rng, vh, fwd),
                       W[W_F] / FR, TR.R, TR.CBPI, onb, (W[W_MASS], W[W_PROP]),
                       (SIM[N_NAVERR], SIM[N_NAVRATE], SIM[N_NAVVH], SIM[N_NAVALT]), P.R_SITE)
        nh += 1
    prop = W[W_PROP]
    if landed:
        outcome = OUT_LANDED if prop > 0.0 else OUT_PROP
    else:
        outcome = OUT_PROP if prop <= 0.0 else OUT_ABORT
        if outcome == OUT_ABORT:
            nev = record_event(REC.EV, nev, EV_ABORT, t - TIG, obs, W[W_MASS], W[W_F], 0.0, FR, np.nan)
    INFO[I_OUTCOME] = outcome
    # where the (possibly redesignated) site is relative to the original one, at TLAND
    up0s = unit(S0_TLAND)
    dS = sub(TR.S_TLAND, S0_TLAND)
    INFO[I_SITE_DOWN] = dot(dS, ALONG)
    INFO[I_SITE_CROSS] = dot(dS, cross(ALONG, up0s))
    INFO[I_PROP_LEFT] = prop
    INFO[I_PROP_USED] = P.PROP0 - prop
    INFO[I_MASS] = W[W_MASS]
    INFO[I_T_END] = t - TIG
    INFO[I_MAX_FORBIDDEN] = W[W_FORBIDDEN]
    downlink_final(st.LRS, io.DL)
    downlink_info(INFO, io.DL)
    return nh, nev


def new_work(CREW) -> Work:
    """A flight's own arrays (:class:`Work`) for the crew script CREW (NumPy; compiled where a compiled
    caller makes them, campaign/batch.py); :func:`fly_kernel` fills them itself."""
    n = max(1, CREW.REDES.shape[0], CREW.RODC.shape[0], CREW.LRCMD.shape[0])  # the longest script part
    TR = Truth(np.zeros(N_W), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros((3, 3)), np.zeros((3, 3)),
               np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(N_ANT), np.zeros((3, 3)),
               np.zeros(2))
    return Work(TR, np.zeros(N_SIM), np.zeros((4, n), dtype=np.bool_), np.zeros((4, n, 2)), np.zeros((4, 3)),
                np.zeros(N_RNG))


@kernel
def fly_kernel(K, P, RDR, PAD, FL, CREW, TERR, REC, io, st, wk):
    """Fly one descent. K: the computer's constants; P: PlantParams; RDR: RadarParams; PAD: the
    computer's pad load; FL: the flight at P63 keying (Start); CREW, TERR: the crew script and the
    terrain; REC: the output arrays (filled); io, st: the flight computer's boundary and memory
    (lgc.interface.ComputerIO, lgc.memory.LGCState, fresh); wk: the flight's own arrays (Work, from
    new_work; filled here). Returns (history rows, events, alarms, guidance passes logged). Allocates
    nothing (a CUDA thread flies it, campaign/gpu.py). In the loop the structures are taken apart into
    their arrays (binding a NamedTuple of arrays counts references to each of them, every time)."""
    PAD, FL, CREW, TERR, REC, io, st, wk = borrowed((PAD, FL, CREW, TERR, REC, io, st, wk))  # the caller owns these
    K, P, RDR = by_reference(K), by_reference(P), by_reference(RDR)  # passed on as one pointer each
    TR, SIM, DONE, CT, B_ANT, RNG = wk
    rng_seed(RNG, int(RDR.SEED))
    HIST, EV, AL, INFO, GL = REC
    FR, nev, nal, nh, ngl = K.FRATED, 0, 0, 0, 0
    for i in range(INFO.shape[0]):
        INFO[i] = np.nan
    TLAND = FL.TLAND
    INFO[I_TLAND] = TLAND
    NORB = unit(cross(FL.R0, FL.V0))
    ALONG = unit(cross(NORB, unit(FL.S_TLAND)))
    # ---- P63 keyed: the onboard state uplinked (truth plus the navigation errors), the ignition algorithm
    Rn0, Vn0 = add(FL.R0, FL.DR0), add(FL.V0, FL.DV0)
    LP0 = FL.S_TLAND  # RECONSTRUCTED: the onboard site at TLAND is the true site (no map error)
    opts = (RDR.ENABLED, RDR.LR_PERMIT0, RDR.TERRAIN_MODEL, P.DELAY, P.ROD_DELAY, P.DAP_ALPHA)
    alarm, t_start = lgc_start(st, io, K, Rn0, Vn0, TLAND, LP0, PAD.TGB, PAD.IGN, P.MASS0 + P.MASS_EST_ERR, P.DT_SUB,
                               P.MU, P.OMEGA, opts)
    if alarm != 0:
        nal = record_alarm(AL, nal, alarm, 0.0)
        downlink_info(INFO, io.DL)
        INFO[I_MEST] = np.nan
        INFO[I_OUTCOME] = OUT_IGN_FAIL
        return nh, nev, nal, 0
    TIG = io.DL[DL_TIG]
    alt, vr, down, crossr, rng, vh, fwd = truth_obs(FL.R0, FL.V0, site_now(FL.S_TLAND, 0.0, TLAND, P.OMEGA), NORB, P,
                                                    TERR.XS, TERR.HS)
    nev = record_event(EV, nev, EV_P63_KEYED, -TIG, (alt, vr, vh, rng), P.MASS0, 0.0, 0.0, FR, np.nan)
    # ---- the world at the SERVICER start, the computer's coast to it
    aligned, u_thr_B = start_truth(P, RDR, FL, t_start, io.DLV[DV_UNFCP_IGN], TR, io.CBP)
    init_sim(SIM)
    crew_triggers(CREW.REDES, CREW.RODC, CREW.TAKEOVER, CREW.LRCMD, DONE, CT)
    beams_antenna_into(B_ANT, LAMBDA_BEAM, XI)
    lgc_coast(st, io, Rn0, Vn0, t_start, TR.thB)
    LS, LV, LM, LRS, LRB, LRR, LRRV = st
    IN, PIPA, CBP, ACA, OUT, DAPREF, DL, DLV, EVQ, ALQ = io
    W, R, V, thB, rateB, CBPI, Mpl, uT, aI, S, S_TLAND, CARRY, ANT, M_NB_A, FLAGS = TR
    REDES, RODC, TAKEOVER, LRCMD = CREW
    XS, HS, TGB, TGA, DROP = TERR.XS, TERR.HS, PAD.TGB, PAD.TGA, FL.DROP
    IMU = FL.IMUERR
    phi0, drift, pipa_bias = (IMU[4], IMU[5], IMU[6]), (IMU[7], IMU[8], IMU[9]), (IMU[0], IMU[1], IMU[2])
    pipa_sf = IMU[3]
    geo = (TLAND, P.OMEGA, P.R_SITE, XS, HS)
    # the clock: ticks of DT_SUB; DAP every 0.1 s; SERVICER every 2 s; history every DT_HIST
    h = P.DT_SUB
    n_dap, n_serv = int(round(0.1 / h)), int(round(2.0 / h))
    n_hist = max(1, int(round(P.DT_HIST / h)))
    eng_decay = math.exp(-h / P.ENG_TAU)
    k_zoom = int(round((DL[DL_GUIDTIME] - t_start) / h))
    k_end = int(round((TIG + P.T_MAX - t_start) / h))
    put(S, site_now(S_TLAND, t_start, TLAND, P.OMEGA))
    t = t_start
    near_surface = False
    h_terr = 0.0
    alt = vr = vh = rng = down = crossr = fwd = 0.0
    landed, k = False, 0
    ks = kd = kh = 0  # k modulo n_serv (ticks since the SERVICER time), n_dap, n_hist; see count_mod
    while k <= k_end:
        t = t_start + k * h
        IN[IN_T] = t
        IN[IN_TICK] = k
        hist_due = nh < HIST.shape[0] and kh == 0
        seq = lgc_sequence(LS, OUT, k) if k == OUT[OUT_SEQ] else 0
        if hist_due or ks == 0 or near_surface or seq != 0:
            # truth observables for the history, the SERVICER events and close to the surface
            put(S, site_now(S_TLAND, t, TLAND, P.OMEGA))
            alt, vr, down, crossr, rng, vh, fwd = truth_obs(R, V, S, NORB, P, XS, HS)
            h_terr = terrain_height(down, XS, HS)
            near_surface = alt < P.PROBE + 5.0
        if seq == 1:
            W[W_ULLAGE_ON] = 1.0
            nev = record_event(EV, nev, EV_ULLAGE, t - TIG, (alt, vr, vh, rng), W[W_MASS], W[W_F], 0.0, FR, np.nan)
        elif seq == 2:
            W[W_ULLAGE_ON] = 0.0
            W[W_ENGINE_ON] = 1.0
            nev = record_event(EV, nev, EV_IGNITION, t - TIG, (alt, vr, vh, rng), W[W_MASS], W[W_F], 0.0, FR, np.nan)
            INFO[I_SLANT_TIG] = norm(sub(R, S))
        if kd == 0:
            # between full observations, the altitude from the radius and the last terrain height
            alt = W[W_R_NOW] - P.R_SITE - h_terr
            tt = (t - TIG, t - SIM[N_T_P64] if SIM[N_T_P64] >= 0.0 else -1.0,
                  t - SIM[N_T_TERM0] if SIM[N_T_TERM0] >= 0.0 else -1.0, alt)
            if crew_due(CT, DONE, tt):
                nev = crew_step(REDES, RODC, TAKEOVER, LRCMD, DONE, LS, LRS, IN, OUT, EVQ, EV, nev, tt,
                                (alt, vr, vh, rng), W[W_MASS], W[W_F], FR)
            elif OUT[OUT_NEV] > 0.0:
                nev, _ = drain_events(OUT, EVQ, EV, nev, tt[0], (alt, vr, vh, rng), W[W_MASS], W[W_F], FR)
        if RDR.ENABLED > 0.5:
            if ANT[ANT_SLEWING] >= 0.5:  # the antenna moves only while slewing
                antenna_drive(ANT, M_NB_A, RDR, h, t)
            IN[IN_LR_POS2] = ANT[ANT_POS2]
            reads = lr_read_schedule(LS, ks)
            if reads[0]:
                nev = radar_altimeter(RDR, R, S, S_TLAND, CBPI, ANT, M_NB_A, FLAGS, B_ANT, IN, (t, TIG), NORB, geo,
                                      DROP, EV, nev, (alt, vr, vh, rng), W[W_MASS], W[W_F], FR, RNG)
            for j in range(reads[1], reads[2]):
                nev = radar_velocity(RDR, R, V, aI, CBPI, ANT, M_NB_A, FLAGS, B_ANT, LRR, LRRV, PIPA, CBP,
                                     lr_read_at(LS, j), (t, TIG, P.OMEGA, P.MU), alt, DROP, EV, nev,
                                     (alt, vr, vh, rng), W[W_MASS], W[W_F], FR, RNG)
        if ks == 0:
            servicer_pass(K, P, PAD, st, io, CARRY, R, V, SIM, INFO, k)
            nev, nal, ngl = servicer_after(P, RDR, TGB, TGA, OUT, EVQ, ALQ, DL, DLV, W, R, V, uT, S_TLAND, ANT, EV, AL,
                                           INFO, GL, SIM, (t, TIG, TLAND), NORB, (alt, vr, vh, rng), (nev, nal, ngl))
        if k == OUT[OUT_WAKE]:
            lgc_timers(LS, LV, LM, IN, PIPA, CBP, OUT, DL, ALQ, K, k)
        if OUT[OUT_NAL] > 0.0:
            nal = drain_alarms(OUT, ALQ, AL, nal, t - TIG)
        if OUT[OUT_THR_NEW] > 0.5:
            # the world takes the computer's throttle command: it replaces the DECA's pending pulses
            OUT[OUT_THR_NEW] = 0.0
            W[W_PENDING] = OUT[OUT_THR_PULSES]
        if kd == 0:
            # the DAP's reference, the body following it, the CDUs, the platform
            dap_cycle(LS, LV, DAPREF)
            follow_reference(thB, rateB, DAPREF, 0.1, P)
            gimbal_matrix_into(CBP, thB[0], thB[1], thB[2])
            if ks == 0 and not aligned and (drift[0] != 0.0 or drift[1] != 0.0 or drift[2] != 0.0):
                small_rotation_into(Mpl, axpy(t - t_start, drift, phi0))  # micro-radians per pass
            if aligned:
                put_matrix(CBPI, CBP)
            else:
                mxm_into(CBPI, CBP, Mpl)
            put(uT, mtxv(CBPI, u_thr_B))
        if hist_due:
            record_history(HIST, nh, t - TIG, OUT[OUT_PROGRAM], (alt, vr, down, crossr, rng, vh, fwd), W[W_F] / FR,
                           R, CBPI, onboard_display(OUT, DL), (W[W_MASS], W[W_PROP]),
                           (SIM[N_NAVERR], SIM[N_NAVRATE], SIM[N_NAVVH], SIM[N_NAVALT]), P.R_SITE)
            nh += 1
        evt = truth_substep(W, R, V, aI, uT, CBPI, Mpl, aligned, PIPA, PIPA_ACC, PIPA_ROD, pipa_bias, pipa_sf, P, h,
                            eng_decay)
        if evt != 0:
            nev = truth_events(evt, EV, nev, t - TIG, (alt, vr, vh, rng), W, FR)
        altc = W[W_R_NOW] - P.R_SITE - h_terr
        if k > k_zoom and (altc < P.PROBE + 1.0 or k == SIM[N_K_OFF]):
            nev, landed = surface_step(P, TR, REC, SIM, TERR, NORB, k, (t, h, TIG, TLAND), nev, FR)
            if landed:
                break
        k += 1
        ks, kd, kh = count_mod(ks, n_serv), count_mod(kd, n_dap), count_mod(kh, n_hist)
    nh, nev = finish(P, TR, REC, io, st, SIM, (NORB, ALONG, FL.S_TLAND, XS, HS), (t, h, TIG), landed,
                     (nh, nev, (alt, vr, vh, rng)))
    return nh, nev, nal, ngl
