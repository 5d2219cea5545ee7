"""The descent flown by the emulated Luminary: a Python scheduler joining the AGC (agc/) to the truth.

Interfaces wired as the LGC saw them (Luminary 099 INPUT_OUTPUT_CHANNEL_BIT_DESCRIPTIONS,
ERASABLE_ASSIGNMENTS): PIPA counters PIPAX/Y/Z (0037-0041, 1 cm/s per pulse: SERVICER's ABDELV
"CM/SEC*2(-14)") from the true non-gravitational velocity change in stable-member axes; CDU
counters CDUX/Y/Z (0032-0034, 2^15 = 360 deg); the engine-on discrete (channel 11 bit 13); the
THRUST output counter (0055) into the project's DECA and engine model (world/engine.py); the
landing radar's reads answered (agc.descent.run_to_ignition's responder) with no data-good
discretes; the crew's prompt answers.

Attitude: by default (``attitude_model="rigid"``) the LM's rigid body (world/rigid_body.py) under
the DAP's RCS jets (channels 5, 6) and trim gimbal (channel 12), the CDUs from its true attitude.
DEVIATION(issue 17, attitude), ``attitude_model="follow"``: the interim model, no rigid-body RCS
dynamics; the body attitude follows the DAP's desired CDU angles CDUXD, CDUYD, CDUZD (3235-3237,
written by the steering FINDCDUW and KALCMANU) at most ``ATT_RATE`` per axis, and the jets only
give the +X ullage.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from ..agc import cpu
from ..agc.descent import RADAR_ACTIVITY, RADAR_DELAY_S
from ..agc.dsky import parse_keys
from ..jit import kernel
from ..world.rigid_body import O_CDU as RB_O_CDU
from ..world.rigid_body import rigid_step as rb_rigid_step

CDUX, PIPAX, THRUST, RNRAD = 0o32, 0o37, 0o55, 0o46
CDUXD = 0o3235
CDU_LSB = 2.0 * math.pi / 32768.0
PIPA_LSB = 0.01          # m/s per PIPA pulse
ATT_RATE = math.radians(10.0)   # rad/s, RECONSTRUCTED: the interim attitude's rate limit per axis
ENGINE_ON = 0o10000      # channel 11 bit 13
LR_POS2_CMD = 0o10000    # channel 12 bit 13
LR_POS1, LR_POS2 = 0o40, 0o100   # channel 33 bits 6, 7 (inverted: 0 = in that position)
CDUT, CDUS = 0o35, 0o36  # rendezvous-radar trunnion and shaft CDU counters
# Apollo 11's 1201/1202: the RR CDUs, their 800 Hz excitation out of phase with the LGC's, counted
# at the maximum rate, 6.4 kpps each (Eyles, "Tales from the lunar module guidance computer", 2004:
# about 15 % of the computer's time; 2 x 6400 x 11.7 us = 15 %)
RR_CDU_PPS_APOLLO11 = 6400.0
ANTENNA_SLEW_S = 10.0    # position 1 -> 2 (world/radar.py: about 10 s at 2.4 deg/s)
ULLAGE_BITS = 0o210      # channel 5: the two +X jets the DAP fires for ullage


def _cdu_angle(w: int) -> float:
    w = int(w) & 0o77777
    return (w - 32768 if w >= 16384 else w) * CDU_LSB


def body_x_in_sm(cx: float, cy: float, cz: float) -> np.ndarray:
    """The body X (thrust) axis in stable-member axes from the gimbal angles (inner Y, middle Z,
    outer X, as Luminary's *NBSM* transformation takes them)."""
    return np.array([math.cos(cy) * math.cos(cz), math.sin(cz), -math.sin(cy) * math.cos(cz)])


def fly_luminary(sc, rope, padload, t_max: float = 1000.0, dt: float = 0.02, hist_dt: float = 1.0,
                 dt_coast: float = 0.1, rr_cdu_pps: float = 0.0, crew_keys=(), attitude_model: str = "rigid"):
    """Fly ``sc`` with Luminary from P63 keying until touchdown (altitude above the site radius
    below zero), ``t_max`` or the computer's crash. ``dt``: the step while the engine or a jet
    burns; ``dt_coast``: the coast's (truth on the exact Kepler orbit, no PIPA counts). Returns a
    dict. ``rr_cdu_pps``: the rendezvous-radar CDUs' spurious counter increments per second and per
    CDU (Apollo 11: about 6400, see RR_CDU_PPS_APOLLO11), alternating in sign on CDUT and CDUS, each
    taking a memory cycle as the hardware's cycle steal did. ``crew_keys``: (scenario time, keys)
    typed in flight, e.g. ((885.0, "V16N68E"),). ``attitude_model``: "rigid" (the LM's rigid body
    driven by the DAP's jets and trim gimbal, world/rigid_body.py) or "follow" (the interim model:
    the CDUs follow the DAP's desired angles). Returns history rows (t, altitude, x, y,
    z, vx, vy, vz, mass, thrust N, PROG), events (t, name), the AGC's alarms and restarts."""
    from ..lgc.ignition import kepler
    from ..units import MU_MOON
    from ..world.engine import deca_step, engine_step
    from .agc_setup import p63_computer
    from .run import initial_state, plant_params

    c, info = p63_computer(sc, rope, padload)
    clock0 = info["clock0"]
    R, V, S, _ = initial_state(sc)
    R, V = np.array(R, float), np.array(V, float)
    P = plant_params(sc)
    m = float(P.MASS0)
    att = _attitude_init(c, sc, P, attitude_model)
    F, N, pending = 0.0, 0.0, 0.0
    dv_sm = np.zeros(3)
    sent = np.zeros(3)
    hist, events = [], []
    seen = set()
    rigid = attitude_model == "rigid"
    crew = {"maneuver": rigid, "maneuvered": rigid}  # rigid body: R60 flies the maneuver (V50N18 PRO), never set
    st = SimpleNamespace(pend=-1.0, was_act=False, act=False, t_pos2=-1.0, rr_pps=rr_cdu_pps, rr_acc=0.0,
                         rr_sign=1, keys=sorted(crew_keys), queue=[], t_key=0.0)
    for key in ("V", "3", "7", "E", "6", "3", "E"):   # V37E63E at scenario time 0 (truth coasts along)
        c.press(key)
        c.run_for(0.04)
        h = 0.04
        r = np.linalg.norm(R)
        V += -MU_MOON * R / r ** 3 * h
        R += V * h
    t = c.clock() - clock0
    next_hist = 0.0
    k = 0
    t_agc = c.time
    coasting = True
    while t < t_max:
        c.run_for(dt_coast if coasting else dt)
        t = c.clock() - clock0
        h = c.time - t_agc              # the AGC time this step took: the truth's step
        t_agc = c.time
        k += 1
        _radar_step(c, st)
        _crew_and_load_step(c, st, t, h)
        _antenna_step(c, st, t, events)
        xb = _attitude_step(c, h, att, F, m)
        # -- engine: THRUST pulses into the DECA, the engine-on discrete -------------------------
        pulses = c.take_pulses().get(THRUST, 0)
        pending += pulses
        N, pending = deca_step(N, pending, h, P.FRATE, P.NSAT)
        on = bool(c.channel(0o11) & ENGINE_ON)
        F = engine_step(F, N, on, math.exp(-h / P.ENG_TAU), P)
        f_ull = P.ULLAGE_F if (c.channel(5) & ULLAGE_BITS) == ULLAGE_BITS else 0.0
        acc = F / m * xb + att.force / m
        # -- truth: point-mass Moon, semi-implicit Euler at dt; Kepler's orbit in the coast -------
        # (with the RR CDU load the coast keeps the short step: a 0.1 s step would inject the
        # increments in 15 ms bursts, and the TC trap would fire)
        coasting = F == 0.0 and f_ull == 0.0 and not on and st.pend < 0 and not st.act and rr_cdu_pps == 0.0
        if coasting:
            Rk, Vk, ok = kepler(R, V, h, MU_MOON)
            R, V = np.array(Rk, float), np.array(Vk, float)
        else:
            r = np.linalg.norm(R)
            V += (acc - MU_MOON * R / r ** 3) * h
            R += V * h
        m -= F / P.VEX * h + att.dm
        # -- PIPAs: stable-member axes = the platform frame ---------------------------------------
        dv_sm += acc * h
        _pipa_step(c, dv_sm, sent)
        # -- crew, records --------------------------------------------------------------------------
        if coasting or k % 10 == 0:
            face = c.dsky()
            key = _answer(c, face, t, crew)
            if key:
                events.append((t, f"{key} at V{face['verb']}N{face['noun']}"))
            for a in c.alarms():
                if a not in seen:
                    seen.add(a)
                    events.append((t, f"alarm {a}"))
            prog = face["prog"]
            if prog not in seen:
                seen.add(prog)
                events.append((t, f"P{prog}"))
            if on and "ignition" not in seen:
                seen.add("ignition")
                events.append((t, "ignition"))
            if "ignition" in seen and "throttle_up" not in seen and N > 1000.0:
                seen.add("throttle_up")
                events.append((t, "throttle_up"))
        alt = np.linalg.norm(R) - float(np.linalg.norm(S))
        if t >= next_hist:
            hist.append((t, alt, *R, *V, m, F, c.dsky()["prog"]))
            next_hist += hist_dt
        if alt <= 0.0:
            events.append((t, "touchdown"))
            break
    return {"history": hist, "events": events, "alarms": c.alarms(), "restarts": c.restarts(),
            "computer": c, "info": info, "R": R, "V": V, "mass": m, "attitude": _attitude_summary(c, att),
            "surface": relative_to_site(R, V, S, t, info["TLAND"])}


def _radar_step(c, st) -> None:
    """The landing radar: answer each raising of the activity bit 80 ms later (RNRAD, RADARUPT)."""
    st.act = bool(c.C[0o13] & RADAR_ACTIVITY)
    if st.act and not st.was_act:
        st.pend = c.time + RADAR_DELAY_S
    st.was_act = st.act
    if st.pend >= 0 and c.time >= st.pend:
        c.E[RNRAD] = 0
        c.C[0o13] &= ~RADAR_ACTIVITY
        c.interrupt(cpu.RADARUPT)
        st.pend, st.was_act = -1.0, False


def _crew_and_load_step(c, st, t, h) -> None:
    """The RR CDUs' counter load (alternating in sign) and the crew's scripted keys (0.3 s apart)."""
    if st.rr_pps > 0.0:
        st.rr_acc += st.rr_pps * h
        n = int(st.rr_acc)
        if n:
            st.rr_acc -= n
            st.rr_sign = -st.rr_sign
            c.count(CDUT, st.rr_sign * n)
            c.count(CDUS, st.rr_sign * n)
    while st.keys and t >= st.keys[0][0]:
        st.queue.extend(parse_keys(st.keys.pop(0)[1]))
    if st.queue and t >= st.t_key:
        c.press(st.queue.pop(0))
        st.t_key = t + 0.3


def _antenna_step(c, st, t, events) -> None:
    """LR antenna: position 1 -> 2 on command, the discretes of channel 33."""
    if st.t_pos2 < 0 and c.channel(0o12) & LR_POS2_CMD:
        st.t_pos2 = t + ANTENNA_SLEW_S
        c.C[0o33] |= LR_POS1                      # leaving position 1
        events.append((t, "antenna_command_position_2"))
    if st.t_pos2 >= 0 and t >= st.t_pos2 and c.C[0o33] & LR_POS2:
        c.C[0o33] &= ~LR_POS2
        events.append((t, "antenna_position_2"))


def _attitude_step(c, h, att=None, F=0.0, m=0.0) -> np.ndarray:
    """The body attitude over the step of h seconds the AGC just ran: the CDU counters, and the
    thrust axis in stable-member axes (returned). ``att`` (from ``_attitude_init``) selects the
    model and takes the RCS jets' force (att.force, N, stable member) and propellant (att.dm, kg)
    of the step; ``F``: the descent engine's thrust (N, the last step's), ``m``: the mass (kg).
    "rigid": ``_rigid_attitude_step``. "follow" (or no ``att``), DEVIATION(attitude): the CDUs
    follow the DAP's desired CDUXD/YD/ZD at most ATT_RATE; only the +X ullage jets act."""
    if att is not None and att.model == "rigid":
        return _rigid_attitude_step(c, h, att, F, m)
    for i in range(3):
        err = (int(c.E[CDUXD + i]) - int(c.E[CDUX + i])) & 0o77777
        err = err - 32768 if err >= 16384 else err
        lim = max(1, int(ATT_RATE * h / CDU_LSB))
        n = max(-lim, min(lim, err))
        if n:
            c.count(CDUX + i, n)
    xb = body_x_in_sm(*(_cdu_angle(c.E[CDUX + i]) for i in range(3)))
    if att is not None:
        f_ull = att.ullage_f if (c.channel(5) & ULLAGE_BITS) == ULLAGE_BITS else 0.0
        att.force = f_ull * xb
        att.dm = f_ull / att.rcs_vex * h
    return xb


def _pipa_step(c, dv_sm, sent) -> None:
    """PIPA pulses (1 cm/s) for the non-gravitational velocity change accumulated in dv_sm."""
    want = np.trunc(dv_sm / PIPA_LSB)
    for i in range(3):
        n = int(want[i] - sent[i])
        if n:
            c.count(PIPAX + i, n)
            sent[i] += n


def relative_to_site(R, V, S_TLAND, t, TLAND):
    """The LM relative to the truth site at t (the Moon spins about +YP, world/moon.py): vertical
    speed (m/s, + up), horizontal speed over the surface, distance along the surface to the site
    (m), and the downrange/crossrange of the site from the LM (m, + = site ahead / to the right)."""
    from ..vec import rotate_about
    from ..world.moon import OMEGA_MOON

    St = np.array(rotate_about(tuple(S_TLAND), (0.0, 1.0, 0.0), OMEGA_MOON * (t - TLAND)))
    u = R / np.linalg.norm(R)
    vrel = V - np.cross([0.0, OMEGA_MOON, 0.0], R)
    vv = float(vrel @ u)
    vh = float(np.linalg.norm(vrel - vv * u))
    rs = float(np.linalg.norm(St))
    dist = rs * math.acos(max(-1.0, min(1.0, float(u @ St) / rs)))
    return {"vertical_speed": vv, "horizontal_speed": vh, "distance_to_site": dist}


def _answer(c, face, t, crew) -> str | None:
    """The crew in the closed loop: as agc.descent.answer_prompt (keys pressed, the loop's time
    running on), once per prompt and at most every 1.5 s. The maneuver to the ignition attitude
    (V50N18): with crew["maneuver"] (the rigid body) the crew keys PRO, as flown, and R60/KALCMANU
    turns the LM to the ignition attitude with the RCS; ENTR when the prompt returns after the
    maneuver. Otherwise it is bypassed as in the flown-sequence test: the interim attitude follows
    the DAP's desired CDUs from the first guidance pass (DEVIATION: the crew let R60 maneuver)."""
    from ..agc.descent import answer_prompt

    if not face["flash"]:
        return None
    prompt = (face["verb"], face["noun"], face["r1"])
    if prompt == crew.get("last") and t - crew.get("t", -9.0) < 1.5:
        return None
    if t - crew.get("t", -9.0) < 0.6:
        return None
    if crew.get("maneuver") and (face["verb"], face["noun"]) == ("50", "18"):
        c.press("PRO")                                # maneuver to the ignition attitude, once
        crew.update(last=prompt, t=t, maneuver=False)
        return "PRO"
    key = answer_prompt(c, face, press=c.press)
    if key:
        crew.update(last=prompt, t=t)
    return key


# ---- the LM's rigid body under the DAP's jets and trim gimbal (world/rigid_body.py) ---------------

ATTITUDE_MODELS = ("rigid", "follow")
ATT_LAMPS = 0o52       # DSKY relay row 12: bit 2 NO DAP, bit 4 NO ATT, bit 6 GIMBAL LOCK (agc/dsky.py)


def _attitude_init(c, sc, P, model: str) -> SimpleNamespace:
    """The attitude model's state for fly_luminary: "rigid" starts at rest at the CDUs' angles."""
    from ..world import rigid_body as rb

    if model not in ATTITUDE_MODELS:
        raise ValueError(f"attitude_model: {model!r} is not one of {', '.join(ATTITUDE_MODELS)}")
    att = SimpleNamespace(model=model, force=np.zeros(3), dm=0.0, ullage_f=float(P.ULLAGE_F),
                          rcs_vex=float(P.RCS_VEX), t0=c.time)       # c.time at scenario time 0
    if model == "rigid":
        X = rb.new_state(*(_cdu_angle(c.E[CDUX + i]) for i in range(3)))
        cg_y, cg_z = rb.cg_offset(float(P.TRIM_Y), float(P.TRIM_Z), float(P.MASS0))
        cpu.account_on_times(c.C, c.S)
        c.S[cpu.ONTIME:cpu.ONTIME + cpu.N_ONBITS] = 0
        att.__dict__.update(X=X, out=np.zeros(rb.NOUT), on=np.zeros(rb.N_ON), errs=np.zeros(3), cg_y=cg_y,
                            cg_z=cg_z, kg=0.0, count0=c.S[cpu.ONCOUNT:cpu.ONCOUNT + cpu.N_ONBITS].copy(),
                            err_max=0.0, err_t=0.0, gim_max=0.0, err_hist=[], err_next=0.0, at_ignition=None,
                            lamps=0)
    return att


def _rigid_attitude_step(c, h, att, F, m) -> np.ndarray:
    """The rigid body over the step: the jets' and trim drives' on-times (to the AGC's tick, from
    channels 5, 6, 12), Euler's equations, the CDU counters (PCDU/MCDU) to the new attitude's
    gimbal angles relative to the stable member (``_rigid_kernel``); returns the engine's thrust
    direction and keeps the record (errors against the DAP's desired angles, the gimbal)."""
    from ..world import rigid_body as rb

    X, out, errs = att.X, att.out, att.errs
    worst = _rigid_kernel(c.E, c.C, c.S, c.P, X, att.on, out, errs, h, F, m, att.cg_y, att.cg_z, att.rcs_vex)
    t = c.time - att.t0
    if t >= att.err_next:
        att.err_hist.append((t, float(errs[0]), float(errs[1]), float(errs[2]), F))
        att.err_next = t + 1.0
    if F > 0.0:
        if worst > att.err_max:
            att.err_max, att.err_t = worst, t
        if att.at_ignition is None:
            att.at_ignition = (t, tuple(float(x) for x in out[rb.O_THRUST:rb.O_THRUST + 3]), tuple(errs))
    att.lamps |= int(c.S[cpu.DSKYROW + 12]) & ATT_LAMPS
    g = max(abs(X[rb.GP]), abs(X[rb.GR]))
    if g > att.gim_max:
        att.gim_max = float(g)
    att.force = out[rb.O_FORCE:rb.O_FORCE + 3]
    att.dm = X[rb.RCS_KG] - att.kg
    att.kg = X[rb.RCS_KG]
    return out[rb.O_THRUST:rb.O_THRUST + 3].copy()


@kernel
def _rigid_kernel(E, C, S, P, X, on, out, errs, h, F, m, cg_y, cg_z, rcs_vex):
    """One compiled call per step: the on-times out of the emulator's S (seconds, then zeroed), the
    rigid body (world.rigid_body.rigid_step), the CDU increments queued in P as Computer.count
    does, the errors CDU - CDUXD/YD/ZD (rad) in ``errs``; returns the largest."""
    cpu.account_on_times(C, S)
    for k in range(cpu.N_ONBITS):
        on[k] = S[cpu.ONTIME + k] / cpu.TICK_HZ
        S[cpu.ONTIME + k] = 0
    rb_rigid_step(X, on, h, F, m, cg_y, cg_z, rcs_vex, out)
    worst = 0.0
    for i in range(3):
        want = int(math.floor(out[RB_O_CDU + i] / CDU_LSB + 0.5)) & 0o77777
        n = (want - E[CDUX + i]) & 0o77777
        if n >= 16384:
            n -= 32768
        if n != 0:
            P[CDUX + i] += n
            S[cpu.NPEND] = 1
        e = (want - E[CDUXD + i]) & 0o77777            # against the DAP's desired angle
        if e >= 16384:
            e -= 32768
        errs[i] = e * CDU_LSB
        if abs(errs[i]) > worst:
            worst = abs(errs[i])
    return worst


def _attitude_summary(c, att) -> dict:
    """The attitude model's record of the flight: for "rigid", the RCS jets' turn-ons (by jet
    number), jet-seconds and propellant, the largest attitude error against the DAP's desired
    angles while the engine burned (and when, s), the trim gimbal's angles (final, largest), the
    error history: (scenario time, CDU - CDUXD, CDUY - CDUYD, CDUZ - CDUZD in rad, engine thrust N)
    every second; at the engine's first thrust: (time, thrust axis in stable-member axes, errors);
    which of the NO DAP, NO ATT, GIMBAL LOCK lamps were ever lit."""
    from ..world import rigid_body as rb

    if att.model != "rigid":
        return {"model": att.model}
    n = c.S[cpu.ONCOUNT:cpu.ONCOUNT + cpu.N_ONBITS] - att.count0
    firings = {int(rb.BIT_JET[b]): int(n[b]) for b in range(16)}
    return {"model": "rigid", "jet_firings": dict(sorted(firings.items())), "firings": int(n[:16].sum()),
            "jet_seconds": float(att.X[rb.JET_S]), "rcs_propellant_kg": float(att.X[rb.RCS_KG]),
            "attitude_error_max_deg": math.degrees(att.err_max), "attitude_error_max_at_s": att.err_t,
            "gimbal_deg": (math.degrees(att.X[rb.GP]), math.degrees(att.X[rb.GR])),
            "gimbal_max_deg": math.degrees(att.gim_max), "trim_drives": int(n[16:].sum()),
            "rates_deg_s": tuple(math.degrees(w) for w in att.X[rb.W0:rb.W0 + 3]),
            "error_history": att.err_hist, "at_ignition": att.at_ignition,
            "lamps_lit": [n for n, b in (("NO DAP", 0o2), ("NO ATT", 0o10), ("GIMBAL LOCK", 0o40)) if att.lamps & b]}
