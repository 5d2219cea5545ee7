"""The outputs of a flight, defined once: history columns, events, alarms, the guidance-pass log,
the info slots and the campaign row.

The closed loop (:mod:`apollo_descent.sim.loop`) writes these arrays through the record functions
below; :mod:`apollo_descent.sim.run` turns them into a :class:`~apollo_descent.sim.result.Result`
(``Result`` and the plots take the column names and units from here) and
:mod:`apollo_descent.campaign.runner` takes a campaign row from a Result with :func:`result_row`.
A new history column is one row of :data:`HISTORY` and the line of :func:`record_history` that
fills it.
"""

from __future__ import annotations

import math

from ..jit import kernel
from ..vec import cross, dot, norm, sub, unit

# ---------------------------------------------------------------------------------------------
# history: one row every sim.history_interval; (name, unit and meaning), in column order
# ---------------------------------------------------------------------------------------------
HISTORY = (
    ("t", "s from DPS ignition"),
    ("phase", "program: 63, 64, 65, 66 (0 before throttle-up)"),
    ("altitude_m", "m above the landing-site radius (truth)"),
    ("altitude_rate_mps", "m/s (truth)"),
    ("downrange_m", "m, along-track surface distance to the current site, negative before it (truth)"),
    ("crossrange_m", "m, + = LM to the right of the site (along YG) (truth)"),
    ("range_to_site_m", "m, ground range to the current site (truth)"),
    ("horizontal_velocity_mps", "m/s over the surface (truth)"),
    ("forward_velocity_mps", "m/s over the surface toward the site (truth)"),
    ("thrust_pct", "% of rated thrust, actual"),
    ("thrust_cmd_pct", "% of rated thrust, guidance thrust command FC of THROT"),
    ("pitch_deg", "deg, thrust axis XB from the local vertical (truth)"),
    ("lpd_deg", "deg, LPD angle (onboard, P64)"),
    ("T_s", "s, target-referenced time of the current phase (onboard)"),
    ("mass_kg", "kg (truth)"),
    ("mass_est_kg", "kg (onboard estimate)"),
    ("propellant_kg", "kg remaining (truth)"),
    ("nav_alt_err_m", "m, navigated minus true altitude above the site radius (at PIPA times)"),
    ("throttle_policy", "THROT policy 1-4 of the last pass"),
    ("lr_delta_h_m", "m, displayed Delta-H: landing-radar minus computed altitude (last reading)"),
    ("lr_altitude_m", "m, altitude measured by the landing radar along the vertical (last reading)"),
    ("nav_alt_rate_err_mps", "m/s, navigated minus true altitude rate"),
    ("nav_hvel_err_mps", "m/s, magnitude of the navigated minus true horizontal velocity"),
    ("nav_altitude_m", "m, navigated altitude above the landing-site radius (HCALC)"),
    ("altitude_above_site_radius_m", "m, true altitude above the landing-site radius"),
)
HISTORY_NAMES = [name for name, _ in HISTORY]
HISTORY_COLUMNS = dict(HISTORY)
#: history columns stored as integers in a Result
HISTORY_INT = ("phase", "throttle_policy")
_H = {name: i for i, name in enumerate(HISTORY_NAMES)}
H_T, H_PHASE, H_ALT, H_ALTRATE = _H["t"], _H["phase"], _H["altitude_m"], _H["altitude_rate_mps"]
H_DOWN, H_CROSS, H_RANGE = _H["downrange_m"], _H["crossrange_m"], _H["range_to_site_m"]
H_VH, H_VFWD, H_THRUST = _H["horizontal_velocity_mps"], _H["forward_velocity_mps"], _H["thrust_pct"]
H_FC, H_PITCH, H_LPD, H_TT = _H["thrust_cmd_pct"], _H["pitch_deg"], _H["lpd_deg"], _H["T_s"]
H_MASS, H_MEST, H_PROP, H_NAVERR = _H["mass_kg"], _H["mass_est_kg"], _H["propellant_kg"], _H["nav_alt_err_m"]
H_POLICY, H_DH, H_LRALT = _H["throttle_policy"], _H["lr_delta_h_m"], _H["lr_altitude_m"]
H_NAVRATEERR, H_NAVVHERR = _H["nav_alt_rate_err_mps"], _H["nav_hvel_err_mps"]
H_NAVALT, H_ALTSITE = _H["nav_altitude_m"], _H["altitude_above_site_radius_m"]
H_NCOL = len(HISTORY)

# ---------------------------------------------------------------------------------------------
# events: code -> name (the codes are the loop's; a Result carries the names)
# ---------------------------------------------------------------------------------------------
EVENTS = (
    "p63_keyed", "ullage", "ignition", "throttle_up", "throttle_recovery", "p64", "p65", "p66", "low_level",
    "contact_light", "engine_off", "touchdown", "propellant_depleted", "redesignation", "rod_click", "aborted",
    "impact", "high_gate", "antenna_position_2", "lr_altitude_update", "lr_velocity_update",
    "lr_altitude_data_good", "lr_velocity_data_good", "v57_lr_permit", "v58_lr_inhibit",
)
EVENT_NAMES = dict(enumerate(EVENTS))
_E = {name: i for i, name in enumerate(EVENTS)}
EV_P63_KEYED, EV_ULLAGE, EV_IGNITION, EV_THROTTLE_UP = _E["p63_keyed"], _E["ullage"], _E["ignition"], _E["throttle_up"]
EV_THROTTLE_RECOVERY, EV_P64, EV_P65, EV_P66 = _E["throttle_recovery"], _E["p64"], _E["p65"], _E["p66"]
EV_LOW_LEVEL, EV_CONTACT, EV_ENGINE_OFF = _E["low_level"], _E["contact_light"], _E["engine_off"]
EV_TOUCHDOWN, EV_PROP_OUT, EV_REDESIGNATION = _E["touchdown"], _E["propellant_depleted"], _E["redesignation"]
EV_ROD_CLICK, EV_ABORT, EV_IMPACT, EV_HIGH_GATE = _E["rod_click"], _E["aborted"], _E["impact"], _E["high_gate"]
EV_ANT_POS2, EV_LR_ALT_USED = _E["antenna_position_2"], _E["lr_altitude_update"]
EV_LR_VEL_USED = _E["lr_velocity_update"]
EV_LR_ALT_GOOD, EV_LR_VEL_GOOD = _E["lr_altitude_data_good"], _E["lr_velocity_data_good"]
EV_V57, EV_V58 = _E["v57_lr_permit"], _E["v58_lr_inhibit"]
#: columns of the event array: code, t, then these (truth values at the event), detail, detail2
EV_NCOL = 10
#: the fields of an event in ``fly --json`` (Result.summary)
EVENT_FIELDS = (
    "name", "t", "altitude_m", "altitude_rate_mps", "horizontal_velocity_mps", "range_to_site_m",
    "mass_kg", "thrust_pct",
)
TOUCHDOWN_FIELDS = (
    "vertical_velocity_mps", "horizontal_velocity_mps", "tilt_deg", "miss_distance_m",
    "propellant_remaining_kg",
)
#: events whose time is a column ``t.NAME`` of a campaign row
CAMPAIGN_EVENT_COLUMNS = ("ignition", "throttle_up", "throttle_recovery", "p64", "high_gate", "antenna_position_2",
                          "p65", "p66", "lr_altitude_update", "lr_velocity_update", "low_level", "contact_light",
                          "touchdown", "impact", "propellant_depleted")

# ---------------------------------------------------------------------------------------------
# guidance-pass log (one row per P63/P64 pass; fly_scenario(..., guidance_log=True)): t from
# ignition, phase, T, RG, VG (guidance frame, onboard) and their deviation from the reference quartic
# of the phase's targets at T (Eq 1; relative to the current, possibly redesignated, site), 1.0 on
# the pass that applied a redesignation; the pass's commanded attitude: its unit thrust command
# UNFCP (platform axes, onboard; what ATT points the thrust at, after the computation delay) and the
# actual thrust axis at the pass's PIPA time (truth, inertial platform axes), and the angles of both
# from the true local vertical
# ---------------------------------------------------------------------------------------------
GUIDANCE_LOG_NAMES = [
    "t", "phase", "T_s", "RG_X_m", "RG_Y_m", "RG_Z_m", "VG_X_mps", "VG_Y_mps", "VG_Z_mps",
    "dR_X_m", "dR_Y_m", "dR_Z_m", "dV_X_mps", "dV_Y_mps", "dV_Z_mps", "redesignated",
    "UNFC_X", "UNFC_Y", "UNFC_Z", "thrust_axis_X", "thrust_axis_Y", "thrust_axis_Z", "cmd_tilt_deg",
    "thrust_tilt_deg",
]
G_T, G_PHASE, G_TT, G_RG, G_VG, G_DR, G_DV, G_REDES = 0, 1, 2, 3, 6, 9, 12, 15
G_UNFC, G_UT, G_CMD_TILT, G_THR_TILT = 16, 19, 22, 23
G_NCOL = len(GUIDANCE_LOG_NAMES)

# ---------------------------------------------------------------------------------------------
# info slots (one float array per flight; sim/run.py build_result names them)
# ---------------------------------------------------------------------------------------------
I_GUIDTIME, I_TIG, I_IGN_ITERS, I_IGN_ALARM, I_TLAND, I_OUTCOME, I_VV, I_VH, I_TILT, I_MISS = range(10)
I_PROP_LEFT, I_PROP_USED, I_MEST, I_MASS, I_T_END, I_SLANT_TIG, I_IGN_UNFCP_PITCH, I_FIRST_PASS_DTH = range(10, 18)
I_MAX_FORBIDDEN, I_RBRIG_X, I_RBRIG_Z, I_VBRIG, I_T_LAST_P63, I_P63_RG_X, I_P63_RG_Z, I_P63_VG_X = range(18, 26)
I_P63_VG_Z, I_P63_MASS, I_P63_T, I_TTHROTA, I_TTHROTA_INTERP, I_SITE_DOWN, I_SITE_CROSS = range(26, 33)
I_LR_NREJ_H, I_LR_NREJ_V, I_LR_NUSED_H, I_LR_NUSED_V, I_NAV_ALT_P64, I_NAV_ALT_100 = range(33, 39)
I_P63_RG_Y, I_P63_VG_Y, I_IGN_RG_Y, I_IGN_VG_X, I_IGN_VG_Y, I_IGN_VG_Z = range(39, 45)
# truth state snapshots, site-centred local axes (up, downrange, right), surface-relative velocity, mass, t
I_SNAP_UP, I_SNAP_P64, I_SNAP_TD = 48, 56, 64  # 8 slots each
I_N = 72

OUT_LANDED = 0.0
OUT_PROP = 1.0
OUT_ABORT = 2.0
OUT_IGN_FAIL = 3.0


# ---------------------------------------------------------------------------------------------
# recording (compiled)
# ---------------------------------------------------------------------------------------------
@kernel
def record_event(EV, nev, code, t, obs, mass, F, extra, FRATED, extra2):
    """Event ``code`` at t (s from ignition) with the truth observables ``obs`` = (alt, vr, vh, rng),
    mass and thrust F (N) at that moment and two detail values (NaN: none). Returns the new count.
    (No default argument: numba's CUDA target does not fill in a device function's defaults, and a
    NaN default would make a CPU version that is never found in the compile cache again.)"""
    if nev < EV.shape[0]:
        EV[nev, 0] = code
        EV[nev, 1] = t
        EV[nev, 2] = obs[0]
        EV[nev, 3] = obs[1]
        EV[nev, 4] = obs[2]
        EV[nev, 5] = obs[3]
        EV[nev, 6] = mass
        EV[nev, 7] = 100.0 * F / FRATED
        EV[nev, 8] = extra
        EV[nev, 9] = extra2
        nev += 1
    return nev


@kernel
def record_alarm(AL, nal, code, t):
    """Program alarm ``code`` at t (s from ignition). Returns the new count."""
    if nal < AL.shape[0]:
        AL[nal, 0] = code
        AL[nal, 1] = t
        nal += 1
    return nal


@kernel
def record_history(HIST, i, t, program, obs, thrust_frac, R, CBPI, onboard, truth_mass, nav, R_SITE):
    """One history row (columns :data:`HISTORY`).

    obs: truth observables (alt, vr, down, crossr, rng, vh, fwd); thrust_frac: actual thrust over
    rated; R, CBPI: truth position and body matrix; onboard: the flight computer's displayed values
    (GTC %, LPD deg, T, mass estimate, THROT policy, Delta-H, LR altitude); truth_mass: (mass,
    propellant); nav: navigated minus true (altitude, altitude rate, horizontal velocity) and the
    navigated altitude."""
    HIST[i, H_T] = t
    HIST[i, H_PHASE] = program
    HIST[i, H_ALT] = obs[0]
    HIST[i, H_ALTRATE] = obs[1]
    HIST[i, H_DOWN] = obs[2]
    HIST[i, H_CROSS] = obs[3]
    HIST[i, H_RANGE] = obs[4]
    HIST[i, H_VH] = obs[5]
    HIST[i, H_VFWD] = obs[6]
    HIST[i, H_THRUST] = 100.0 * thrust_frac
    HIST[i, H_FC] = onboard[0]
    HIST[i, H_PITCH] = math.degrees(math.acos(min(1.0, max(-1.0, dot(CBPI[0], unit(R))))))
    HIST[i, H_LPD] = onboard[1]
    HIST[i, H_TT] = onboard[2]
    HIST[i, H_MASS] = truth_mass[0]
    HIST[i, H_MEST] = onboard[3]
    HIST[i, H_PROP] = truth_mass[1]
    HIST[i, H_NAVERR] = nav[0]
    HIST[i, H_POLICY] = onboard[4]
    HIST[i, H_DH] = onboard[5]
    HIST[i, H_LRALT] = onboard[6]
    HIST[i, H_NAVRATEERR] = nav[1]
    HIST[i, H_NAVVHERR] = nav[2]
    HIST[i, H_NAVALT] = nav[3]
    HIST[i, H_ALTSITE] = norm(R) - R_SITE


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


# ---------------------------------------------------------------------------------------------
# the campaign row (one per dispersed run)
# ---------------------------------------------------------------------------------------------
def _f(x) -> float:
    try:
        return float(x) if x is not None else math.nan
    except (TypeError, ValueError):
        return math.nan


def _event_t(r, name) -> float:
    e = r.event(name)
    return float(e["t"]) if e is not None else math.nan


def result_row(r) -> dict:
    """The outcome columns of a campaign row from a flown Result."""
    td = r.touchdown
    st = r.info.get("state_at_touchdown", {})
    pos = st.get("position_m", [math.nan] * 3)
    row = {
        "outcome": r.outcome, "error": "",
        "vertical_velocity_mps": _f(td["vertical_velocity_mps"]),
        "horizontal_velocity_mps": _f(td["horizontal_velocity_mps"]),
        "tilt_deg": _f(td["tilt_deg"]), "miss_distance_m": _f(td["miss_distance_m"]),
        "landing_downrange_m": _f(pos[1]), "landing_crossrange_m": _f(pos[2]),
        "propellant_remaining_kg": _f(td["propellant_remaining_kg"]), "propellant_used_kg": _f(r.propellant_used_kg),
        "alarms": ",".join(sorted({a["code"] for a in r.alarms})),
        "n_alarms": len(r.alarms),
        "nav_alt_err_p64_m": _f(r.info.get("nav_alt_err_at_p64_m")),
        "throttle_duration_s": _f(_event_t(r, "p64") - _event_t(r, "throttle_recovery")),
    }
    for name in CAMPAIGN_EVENT_COLUMNS:
        row[f"t.{name}"] = _event_t(r, name)
    return row
