"""Pack a :class:`Scenario` into the compiled loop's inputs, fly it, and build the Result."""

from __future__ import annotations

import functools
import math

import numpy as np

from .. import jit
from ..crew.script import TRIGGER_KINDS
from ..errors import InputError
from ..lgc.interface import new_io
from ..lgc.memory import new_state
from ..units import DEG, F_RATED, MU_MOON
from ..world.moon import OMEGA_MOON
from . import loop as L  # noqa: N812
from . import outputs as O  # noqa: N812  (the output format: slots, columns, names)
from .outputs import EVENT_NAMES, GUIDANCE_LOG_NAMES, HISTORY_INT, HISTORY_NAMES
from .result import Result

#: Landing-gear limits (issue 3): beyond them a touchdown is a hard landing.
GEAR_VERTICAL = 3.05  # m/s (10 ft/s)
GEAR_HORIZONTAL = 1.22  # m/s (4 ft/s)
GEAR_TILT = 12.0  # deg
#: Beyond these the LM is taken as lost (RECONSTRUCTED: about twice the gear limits, tip-over tilt).
CRASH_VERTICAL = 6.0
CRASH_HORIZONTAL = 3.0
CRASH_TILT = 30.0

TRIG_KIND = TRIGGER_KINDS


def initial_state(sc):
    """Truth state at clock 0 (P63 keyed), the site at TLAND and TLAND.

    Platform frame of R-695: XP through the site at TLAND, the orbit parallel to the XP-ZP plane
    with the LM moving toward +ZP, the Moon spinning about +YP. The LM passes perilune, which lies
    ``perilune_before_site`` before the site, at the nominal ignition time.
    """
    from ..lgc.ignition import kepler

    o, s = sc.values["orbit"], sc.values["site"]
    rs = s["radius"]
    rp = rs + o["perilune_altitude"]
    ra = rs + o["apolune_altitude"]
    a = 0.5 * (rp + ra)
    vp = math.sqrt(MU_MOON * (2.0 / rp - 1.0 / a))
    th = o["perilune_before_site"]
    R = rp * np.array([math.cos(th), 0.0, -math.sin(th)])
    V = vp * np.array([math.sin(th), 0.0, math.cos(th)])
    # site to the right of the track (+YP) <=> the orbit plane rotated about ZP toward -YP
    phi = -s["crossrange"] / rs
    cz, sz = math.cos(phi), math.sin(phi)
    Rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    R, V = Rz @ R, Rz @ V
    t_ign = o["keyed_before_ignition"]
    R0, V0, ok = kepler(R, V, -t_ign, MU_MOON)
    if not ok:
        raise InputError("orbit: the initial orbit could not be propagated (check the orbit table)")
    S = np.array([rs, 0.0, 0.0])
    TLAND = t_ign + o["tland_after_ignition"]
    if o.get("tland_after_tig") is not None:
        TLAND = _tland_for_tig(sc, R0, V0, S, TLAND, o["tland_after_tig"])
    return R0, V0, S, TLAND


def _tland_for_tig(sc, R0, V0, S, TLAND, dt_land):
    """TLAND such that the onboard ignition algorithm (true state, the scenario's mass estimate) puts
    TIG = TLAND - dt_land: the loads' design (orbit.tland_after_tig). TLAND moves the site only through
    the Moon's rotation (about 4.6 m/s), so the fixed-point iteration contracts by ~1/370 per step."""
    from ..lgc.ignition import ignition_algorithm

    TGB, _, IGN = target_arrays(sc)
    WM = np.array([0.0, OMEGA_MOON, 0.0])
    v = sc.values["vehicle"]
    mest = v["mass"] + v["mass_estimate_error"]
    for _ in range(6):
        out = ignition_algorithm(0.0, R0, V0, TLAND, S, TGB, IGN[0], IGN[1], IGN[2], IGN[3], IGN[4], IGN[5],
                                 mest, WM, MU_MOON, sc.K)
        if out[-1] != 0:
            return TLAND  # the flight itself reports the ignition alarm
        new = out[0] - sc.K.ZOOMTIME + dt_land
        if abs(new - TLAND) < 1e-4:
            return new
        TLAND = new
    return TLAND


def plant_params(sc) -> L.PlantParams:
    v, sim, crew = sc.values["vehicle"], sc.values["sim"], sc.values["crew"]
    K = sc.K
    pulse = K.PULSE
    floor = v["thrust_floor_pct"] / 100.0 * F_RATED
    nsat = (v["deca_saturation_pct"] / 100.0 * F_RATED - floor) / pulse
    return L.PlantParams(
        MU=MU_MOON, OMEGA=OMEGA_MOON, R_SITE=sc.values["site"]["radius"], MASS0=v["mass"],
        PROP0=v["propellant"], LOW_LEVEL=v["low_level_propellant"], VEX=v["exhaust_velocity"],
        ENG_TAU=v["engine_lag"], FLOOR_N=floor, FMAX_N=v["max_thrust_pct"] / 100.0 * F_RATED, NSAT=nsat,
        PULSE_N=pulse, FRATE=K.FRATE, DECA_SCALE=v["deca_scale_error"], THRUST_SCALE=v["thrust_scale_error"],
        TRIM_Y=v["trim_offset"][0], TRIM_Z=v["trim_offset"][1], ULLAGE_F=v["ullage_thrust"],
        RCS_VEX=v["rcs_exhaust_velocity"], ATT_MAXRATE=v["attitude_max_rate"],
        ATT_MAXACC=v["attitude_max_accel"], ATT_GAIN=v["attitude_gain"], DAP_ALPHA=v["dap_accel"],
        DT_SUB=sim["substep"], DT_HIST=sim["history_interval"], DELAY=sim["computation_delay"],
        ROD_DELAY=sim["rod_delay"], PROBE=v["probe_length"], ENGINE_OFF_DELAY=crew["engine_off_delay"],
        MASS_EST_ERR=v["mass_estimate_error"], T_COAST=sc.values["orbit"]["keyed_before_ignition"],
        T_MAX=sim["max_flight_time"], WINDOWS_UP=1.0 if v["windows_up"] else 0.0,
        PIPA_QUANT=sim["pipa_quantum"], PILOT_TAU=crew["pilot_tau"],
    )


@functools.lru_cache(maxsize=1)
def _signal_model_noise() -> tuple[float, float, float]:
    from ..radar_signal.stats import measurement_noise_from_signal_model

    s = measurement_noise_from_signal_model(seed=0)
    return s["range_noise_fraction"], s["range_bias_fraction"], s["velocity_noise_mps"]


def radar_params(sc) -> L.RadarParams:
    r, nav, K = sc.values["radar"], sc.values["navigation"], sc.K
    sig_r, sf_r, sig_v = r["range_noise"], r["range_scale_error"], r["velocity_noise"]
    if r["noise_from_signal_model"]:
        n_r, b_r, n_v = _signal_model_noise()
        sig_r, sf_r, sig_v = n_r, sf_r + b_r, n_v
    return L.RadarParams(
        ENABLED=1.0 if r["enabled"] else 0.0, SIG_V=sig_v, BIAS_V=r["velocity_bias"],
        SF_V=r["velocity_scale_error"], SIG_R=sig_r, BIAS_R=r["range_bias"], SF_R=sf_r,
        ACQ=r["acquisition_delay"], NEARZERO=r["near_zero_doppler"], DUST_ALT=r["dust_altitude"],
        DUST_P=r["dust_probability"], ANT_FAIL=1.0 if r["antenna_fails"] else 0.0,
        ALPHA1=K.LRALPHA + r["alpha_error"], BETA1=K.LRBETA1 + r["beta_error"],
        ALPHA2=K.LRALPHA2 + r["alpha_error"], BETA2=K.LRBETA2 + r["beta_error"], SLEW=r["slew_rate"],
        SETTLE=0.5, LR_PERMIT0=1.0 if nav["lr_permitted"] else 0.0,
        TERRAIN_MODEL=1.0 if nav["terrain_model"] else 0.0, SEED=float(sc.values["sim"]["seed"]),
    )


def imu_errors(sc) -> np.ndarray:
    nav = sc.values["navigation"]
    return np.array([*nav["pipa_bias"], nav["pipa_scale_factor"], *nav["platform_misalignment"],
                     *nav["platform_drift"]], dtype=float)


def _cross(a, b) -> np.ndarray:
    """a x b of two 3-vectors: np.cross's products and differences, without its ~15 us of overhead."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def initial_nav_errors(sc, R0, V0, S):
    """Onboard minus true state from the scenario's local-axis errors, as the state vector the
    LGC carries at the nominal ignition time (docs/equations.md#check-radar states its cases "at
    TIG"; ``navigation.errors_at = "p63"`` applies them at P63 keying instead). Altitude and
    altitude rate along the vertical, downrange as a rotation of the state about the orbit normal,
    crossrange and the horizontal rate errors along the local axes. Returns (dR, dV) at clock 0."""
    from ..lgc.ignition import kepler

    nav = sc.values["navigation"]
    t_err = sc.values["orbit"]["keyed_before_ignition"] if nav["errors_at"] == "ignition" else 0.0
    Rt, Vt, _ = kepler(R0, V0, t_err, MU_MOON)
    up = Rt / np.linalg.norm(Rt)
    n = _cross(Rt, Vt)
    n /= np.linalg.norm(n)
    along = _cross(n, up)
    right = _cross(along, up)
    ang = nav["initial_downrange_error"] / np.linalg.norm(Rt)
    c, s_ = np.cos(ang), np.sin(ang)

    def rot(v):  # rotate about the orbit normal n by ang (moves the state along the track)
        return v * c + _cross(n, v) * s_ + n * np.dot(n, v) * (1 - c)

    Rn = rot(Rt) + nav["initial_altitude_error"] * up + nav["initial_crossrange_error"] * right
    Vn = (rot(Vt) + nav["initial_altitude_rate_error"] * up + nav["initial_downrange_rate_error"] * along
          + nav["initial_crossrange_rate_error"] * right)
    Rn0, Vn0, _ = kepler(Rn, Vn, -t_err, MU_MOON)
    return Rn0 - R0, Vn0 - V0


def target_arrays(sc):
    """The onboard target arrays TGB, TGA (5, 3): rows RTG, VTG, ATG, JTG, STG; and IGN.

    The flown explicit guidance uses RTG, VTG, ATG and JTG_Z only. The full JTG and STG (the
    reference quartic of the implicit equation and of the alternate criterion for T) come from the
    scenario's optional ``{phase}_JTG``/``{phase}_STG``; when absent (the flown Apollo 11 load has
    only JTG_Z) they are JTG = (0, 0, JTG_Z) and STG = 0 -- RECONSTRUCTED: the implicit modes are
    meant for targets from the ground program (``api.target``), whose quartics are complete.
    """
    tg, ig = sc.values["targets"], sc.values["ignition"]
    TGB = np.zeros((5, 3))
    TGA = np.zeros((5, 3))
    for arr, pre in ((TGB, "braking"), (TGA, "approach")):
        arr[0] = tg[f"{pre}_RTG"]
        arr[1] = tg[f"{pre}_VTG"]
        arr[2] = tg[f"{pre}_ATG"]
        if tg.get(f"{pre}_JTG") is not None:
            arr[3] = tg[f"{pre}_JTG"]
        arr[3, 2] = tg[f"{pre}_JTG_Z"]
        if tg.get(f"{pre}_STG") is not None:
            arr[4] = tg[f"{pre}_STG"]
    IGN = np.array([ig["RBRIG_X"], ig["RBRIG_Z"], ig["VBRIG"], ig["K_X"], ig["K_Y"], ig["K_V"]])
    return TGB, TGA, IGN


def crew_arrays(sc):
    crew = sc.values["crew"]
    red = np.array([[TRIG_KIND[k], v, az, el] for (k, v), az, el in crew["redesignations"]],
                   dtype=float).reshape(-1, 4)
    rod = np.array([[TRIG_KIND[k], v, c] for (k, v), c in crew["rod_clicks"]], dtype=float).reshape(-1, 3)
    to = crew["p66_takeover"]
    take = np.array([-1.0, 0.0]) if to is None else np.array([float(TRIG_KIND[to[0]]), to[1]])
    lr = [[TRIG_KIND[crew[key][0]], crew[key][1], permit] for key, permit in (("v57", 1.0), ("v58", 0.0))
          if crew[key] is not None]
    lrcmd = np.array(lr, dtype=float).reshape(-1, 3)
    return red, rod, take, lrcmd


def terrain_arrays(sc):
    pts = sc.values["site"]["terrain"]
    xs = np.array([p[0] for p in pts], dtype=float)
    hs = np.array([p[1] for p in pts], dtype=float)
    return xs, hs


def terrain_pad_load(xs, hs):
    """The onboard terrain model (L210 ABSC/SLOPE) for the part of the profile before the site,
    taken relative to the height at the site."""
    if len(xs) < 2:
        return np.zeros(0), np.zeros(0)
    h0 = float(np.interp(0.0, xs, hs))
    x = [float(v) for v in xs if v < 0.0] + [0.0]
    hh = [float(np.interp(v, xs, hs)) - h0 for v in x]
    absc = np.array(x[:-1])
    slope = np.diff(hh) / np.diff(x)
    return absc, slope


#: rows of a flight's event and alarm arrays (the most it records; campaign/batch.py allocates the same)
EVENT_ROWS, ALARM_ROWS = 256, 64


def flight_inputs(sc, dr0=None, dv0=None):
    """The compiled loop's inputs of ``sc`` (everything :func:`fly_scenario` hands to ``fly_kernel`` but
    the output arrays and the computer's fresh memory): (K, P, RDR, PAD, FL, CREW, TERR) and the
    number of history rows to allocate. ``dr0``/``dv0`` as for :func:`fly_scenario`. Campaign batches
    (campaign/batch.py) stack these along a run axis."""
    R0, V0, S, TLAND = initial_state(sc)
    P = plant_params(sc)
    TGB, TGA, IGN = target_arrays(sc)
    red, rod, take, lrcmd = crew_arrays(sc)
    xs, hs = terrain_arrays(sc)
    absc, slope = terrain_pad_load(xs, hs)
    nav = sc.values["navigation"]
    if nav.get("terrain_absc") is not None:  # the pad-loaded model ([pad] ABSC/SLOPE), not derived
        absc, slope = np.array(nav["terrain_absc"], float), np.array(nav["terrain_slope"], float)
    if dr0 is None and dv0 is None:
        dr0, dv0 = initial_nav_errors(sc, R0, V0, S)
    dr0 = np.zeros(3) if dr0 is None else np.asarray(dr0, float)
    dv0 = np.zeros(3) if dv0 is None else np.asarray(dv0, float)
    RDR = radar_params(sc)
    drop = np.array(sc.values["radar"]["dropouts"], dtype=float).reshape(-1, 2)
    nh_max = int((P.T_MAX + 120.0) / P.DT_HIST) + 16
    return (sc.K, P, RDR, L.PadLoad(TGB, TGA, IGN, absc, slope),
            L.Start(float(TLAND), S, R0, V0, dr0, dv0, imu_errors(sc), drop), L.Crew(red, rod, take, lrcmd),
            L.Terrain(xs, hs)), nh_max


def fly_scenario(sc, dr0=None, dv0=None, guidance_log: bool = False) -> Result:
    """Fly ``sc`` once. ``dr0``/``dv0``: onboard (navigated minus true) state errors at P63 keying.

    ``guidance_log``: also keep one row per P63/P64 guidance pass in ``Result.info["guidance_passes"]``
    (a dict of lists named by :data:`GUIDANCE_LOG_NAMES`: onboard T, RG, VG and their deviation from
    the reference quartic), for studies of the guidance equation.
    """
    (K, P, RDR, PAD, FL, CREW, TERR), nh_max = flight_inputs(sc, dr0, dv0)
    HIST = np.empty((nh_max, O.H_NCOL))  # the loop writes each of its rows whole; rows past nh are not read
    EV = np.full((EVENT_ROWS, O.EV_NCOL), np.nan)
    AL = np.full((ALARM_ROWS, 2), np.nan)
    INFO = np.full(O.I_N, np.nan)
    GL = np.full((int(P.T_MAX / 2.0) + 64 if guidance_log else 0, O.G_NCOL), np.nan)
    jit.before_flight()
    nh, nev, nal, ngl = L.fly_kernel(K, P, RDR, PAD, FL, CREW, TERR, L.Recording(HIST, EV, AL, INFO, GL), new_io(),
                                     new_state(), L.new_work(CREW))
    result = build_result(sc, HIST[:nh], EV[:nev], AL[:nal], INFO)
    if guidance_log:
        result.info["guidance_passes"] = {name: [float(x) for x in GL[:ngl, i]]
                                          for i, name in enumerate(GUIDANCE_LOG_NAMES)}
    return result


def _snap(INFO, i0) -> dict:
    """A truth-state snapshot: site-centred local axes (up, downrange, right), m and m/s relative
    to the surface, mass kg, t s from ignition."""
    v = INFO[i0:i0 + 8]
    return {"position_m": [float(x) for x in v[0:3]], "velocity_mps": [float(x) for x in v[3:6]],
            "mass_kg": float(v[6]), "t": float(v[7])}



def touchdown_outcome(vv: float, vh: float, tilt: float) -> str:
    """The outcome of a contact with the surface: |vertical|, horizontal speed (m/s), tilt (deg)
    against the gear's limits (hard_landing) and the structure's (crashed)."""
    if vv > CRASH_VERTICAL or vh > CRASH_HORIZONTAL or tilt > CRASH_TILT:
        return "crashed"
    if vv > GEAR_VERTICAL or vh > GEAR_HORIZONTAL or tilt > GEAR_TILT:
        return "hard_landing"
    return "landed"

def build_result(sc, HIST, EV, AL, INFO) -> Result:
    cols = np.ascontiguousarray(HIST.T)  # one transposed copy: each column a contiguous row (25 copies took 2x)
    hist = {name: cols[i] for i, name in enumerate(HISTORY_NAMES)}
    for nm in HISTORY_INT:
        x = hist[nm]
        hist[nm] = np.where(np.isnan(x), 0.0, x).astype(np.int64)
    out = INFO[O.I_OUTCOME]
    td = {
        "vertical_velocity_mps": INFO[O.I_VV], "horizontal_velocity_mps": INFO[O.I_VH],
        "tilt_deg": INFO[O.I_TILT], "miss_distance_m": INFO[O.I_MISS],
        "propellant_remaining_kg": INFO[O.I_PROP_LEFT],
    }
    if out == O.OUT_LANDED:
        outcome = touchdown_outcome(abs(td["vertical_velocity_mps"]), td["horizontal_velocity_mps"], td["tilt_deg"])
    elif out == O.OUT_PROP:
        outcome = "out_of_propellant"
    else:
        outcome = "aborted"
    events = []
    for row in EV:
        name = EVENT_NAMES.get(int(row[0]), f"event_{int(row[0])}")
        if name == "touchdown" and outcome in ("crashed", "out_of_propellant"):
            name = "impact"
        events.append({
            "name": name, "t": float(row[1]), "altitude_m": row[2], "altitude_rate_mps": row[3],
            "horizontal_velocity_mps": row[4], "range_to_site_m": row[5], "mass_kg": row[6],
            "thrust_pct": row[7], "detail": row[8], "detail2": row[9],
        })
    events.sort(key=lambda e: e["t"])  # stable: same-time events keep their order
    alarms = [{"code": f"{int(c):05o}" if int(c) == 401 else f"{int(c)}", "t": float(tt)} for c, tt in AL]
    info = {
        "constants": sc.constants_name,
        "GUIDTIME": INFO[O.I_GUIDTIME], "TIG": INFO[O.I_TIG], "TLAND": INFO[O.I_TLAND],
        "ignition_iterations": int(INFO[O.I_IGN_ITERS]) if np.isfinite(INFO[O.I_IGN_ITERS]) else None,
        "slant_range_at_ignition_m": INFO[O.I_SLANT_TIG],
        "first_pass_attitude_change_rad": INFO[O.I_FIRST_PASS_DTH],
        "time_in_forbidden_band_s": INFO[O.I_MAX_FORBIDDEN],
        "ignition_RG_X": INFO[O.I_RBRIG_X], "ignition_RG_Z": INFO[O.I_RBRIG_Z], "ignition_VG": INFO[O.I_VBRIG],
        "last_p63_pass": {"t": INFO[O.I_T_LAST_P63], "T": INFO[O.I_P63_T],
                          "RG": [INFO[O.I_P63_RG_X], INFO[O.I_P63_RG_Y], INFO[O.I_P63_RG_Z]],
                          "VG": [INFO[O.I_P63_VG_X], INFO[O.I_P63_VG_Y], INFO[O.I_P63_VG_Z]],
                          "mass_est": INFO[O.I_P63_MASS]},
        "ignition_pass": {"RG": [INFO[O.I_RBRIG_X], INFO[O.I_IGN_RG_Y], INFO[O.I_RBRIG_Z]],
                          "VG": [INFO[O.I_IGN_VG_X], INFO[O.I_IGN_VG_Y], INFO[O.I_IGN_VG_Z]]},
        "state_at_throttle_up": _snap(INFO, O.I_SNAP_UP),
        "state_at_p64": _snap(INFO, O.I_SNAP_P64),
        "state_at_touchdown": _snap(INFO, O.I_SNAP_TD),
        "T_at_throttle_recovery": INFO[O.I_TTHROTA],
        "T_at_throttle_recovery_interpolated": INFO[O.I_TTHROTA_INTERP],
        "mass_estimate_final_kg": INFO[O.I_MEST], "mass_final_kg": INFO[O.I_MASS],
        "flight_time_s": INFO[O.I_T_END],
        "site_shift_downrange_m": INFO[O.I_SITE_DOWN], "site_shift_crossrange_m": INFO[O.I_SITE_CROSS],
        "lr_altitude_rejected": INFO[O.I_LR_NREJ_H], "lr_velocity_rejected": INFO[O.I_LR_NREJ_V],
        "lr_altitude_used": INFO[O.I_LR_NUSED_H], "lr_velocity_used": INFO[O.I_LR_NUSED_V],
        "nav_alt_err_at_p64_m": INFO[O.I_NAV_ALT_P64], "nav_alt_err_at_100m_m": INFO[O.I_NAV_ALT_100],
    }
    pad = sc.values.get("pad", {})
    if pad.get("inactive"):  # pad words recorded but without effect in this flight model (issue 18)
        info["inactive_pad_words"] = list(pad["inactive"])
    return Result(scenario=sc.name, outcome=outcome, events=events, touchdown=td,
                  propellant_used_kg=float(INFO[O.I_PROP_USED]), alarms=alarms, history_arrays=hist,
                  info=info)


__all__ = ["fly_scenario", "initial_state", "DEG"]
