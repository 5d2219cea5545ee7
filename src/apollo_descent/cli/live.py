"""The live view of the command line (``fly --live``): a DSKY view of a descent, flown at real time or faster, with the
commander's inputs from the keyboard.

How it stays exact: a flight is deterministic (same scenario, same inputs, same seed: the same
flight) and takes about 15 ms to compute, so the live view flies the whole descent again whenever
the pilot acts, with every input so far added to the scenario's crew script as a timed action, and
shows the flight's state at the current simulated time. The flight up to the moment of a key press
is unchanged by it. The final scenario, inputs included, is the record that ``replay`` flies again.

Keys (``--pilot``): in P64 the arrows redesignate the landing site, one click per press (up = +EL,
farther; down = -EL, nearer; right/left = +/-AZ); ``p`` takes over in P66 (from P64 or P65); in P66
up/down step the rate-of-descent switch (+/-0.3 m/s); ``+``/``-`` change the speed; ``q`` quits.
"""

from __future__ import annotations

import copy
import math
import time

import numpy as np

from ..units import FT

KEYS_HELP = "arrows: redesignate (P64) | p: take over (P66) | up/down: ROD (P66) | +/-: speed | q: quit"


class LiveFlight:
    """A descent flown again on every crew input; ``state(t)`` is what the crew sees at time t."""

    def __init__(self, scenario_raw: dict, source: str = "<live>"):
        self.raw = copy.deepcopy(scenario_raw)
        self.source = source
        self.inputs: list[dict] = []  # {"t", "kind": redesignate|rod|takeover, "az", "el", "clicks"}
        self.result = None
        self._fly()

    # -- flying -------------------------------------------------------------------------------
    def scenario_raw(self) -> dict:
        """The scenario with the inputs so far as timed crew actions (the replay record)."""
        raw = copy.deepcopy(self.raw)
        crew = raw.setdefault("crew", {})
        red = list(crew.get("redesignations", []))
        rod = list(crew.get("rod_clicks", []))
        for a in self.inputs:
            t = round(a["t"], 1)
            if a["kind"] == "redesignate":
                red.append({"time": t, "az": a["az"], "el": a["el"]})
            elif a["kind"] == "rod":
                rod.append({"time": t, "clicks": a["clicks"]})
            elif a["kind"] == "takeover" and crew.get("p66_takeover") is None:
                crew["p66_takeover"] = {"time": t}
        crew["redesignations"] = red
        crew["rod_clicks"] = rod
        return raw

    def _fly(self):
        from .common import api

        a = api()
        self.result = a.fly(a.build_scenario(self.scenario_raw(), self.source))
        self.result.info["crew_inputs"] = [dict(a) for a in self.inputs]
        self.result.info["scenario_raw"] = self.scenario_raw()
        self._h = self.result.history_arrays
        self._t = np.asarray(self._h["t"], float)

    def act(self, kind: str, t: float, **kw) -> str:
        """Record one input at simulated time t (s from ignition) and fly again. Returns a message."""
        st = self.state(t)
        prog = st["program"]
        if kind == "redesignate":
            if prog != 64 or st["redes_left_s"] is None or st["redes_left_s"] <= 0:
                return "redesignation not permitted now (P64 only, while the LGC accepts it)"
            self.inputs.append({"t": t, "kind": kind, "az": kw.get("az", 0), "el": kw.get("el", 0)})
        elif kind == "rod":
            if prog != 66:
                return "ROD switch acts in P66 (press p to take over)"
            self.inputs.append({"t": t, "kind": kind, "clicks": kw["clicks"]})
        elif kind == "takeover":
            if prog not in (64, 65):
                return "takeover: P66 can be entered from P64 or P65"
            if any(a["kind"] == "takeover" for a in self.inputs):
                return "already taken over"
            self.inputs.append({"t": t, "kind": kind})
        else:
            raise ValueError(kind)
        self._fly()
        return {"redesignate": "site redesignated (the LGC applies it on its next 2-s pass)", "rod": "ROD click",
                "takeover": "P66: commander in control"}[kind]

    # -- what the crew sees ----------------------------------------------------------------------
    @property
    def t_end(self) -> float:
        return float(self._t[-1])

    def state(self, t: float) -> dict:
        h, i = self._h, int(max(0, min(np.searchsorted(self._t, t, side="right") - 1, len(self._t) - 1)))

        def g(name):
            v = float(np.asarray(h[name])[i])
            return v if math.isfinite(v) else None

        prog = int(np.asarray(h["phase"])[i])
        K = self.result.info  # noqa: N806
        T = g("T_s")  # noqa: N806
        redes = None
        if prog == 64 and T is not None:
            tend = float(self.raw.get("constants_override", {}).get("TENDAPPR", 12.0))
            redes = max(0.0, -T - tend)
        alarms = [a for a in self.result.alarms if a["t"] <= t]
        events = [e for e in self.result.events if e["t"] <= t]
        return {
            "t": float(self._t[i]), "program": prog, "altitude_m": g("altitude_m"),
            "nav_altitude_m": g("nav_altitude_m"),
            "altitude_rate_mps": g("altitude_rate_mps"), "delta_h_m": g("lr_delta_h_m"),
            "forward_mps": g("forward_velocity_mps"), "horizontal_mps": g("horizontal_velocity_mps"),
            "range_m": g("range_to_site_m"), "downrange_m": g("downrange_m"), "crossrange_m": g("crossrange_m"),
            "thrust_pct": g("thrust_pct"), "propellant_kg": g("propellant_kg"), "lpd_deg": g("lpd_deg"),
            "pitch_deg": g("pitch_deg"), "T": T, "redes_left_s": redes, "alarms": alarms,
            "last_event": events[-1]["name"] if events else "", "outcome": self.result.outcome if t >= self.t_end
            else None, "info": K,
        }


def dsky(st: dict) -> tuple[str, str, list[str]]:
    """(PROG, NOUN, registers R1-R3) as Luminary displayed them in this program (ft, ft/s)."""
    prog = st["program"]

    def sgn(v, width, scale=1.0):
        if v is None:
            return " " * (width + 1)
        n = int(round(v * scale))
        s = "+" if n >= 0 else "-"
        return s + f"{min(abs(n), 10 ** width - 1):0{width}d}"

    h = st["nav_altitude_m"] if st["nav_altitude_m"] is not None else st["altitude_m"]
    hdot = st["altitude_rate_mps"]
    if prog == 64:
        left = st["redes_left_s"]
        lpd = st["lpd_deg"]
        r1 = "+" + (f"{min(int(left), 99):02d}" if left is not None else "  ") + " " + (
            f"{min(int(round(lpd)), 99):02d}" if lpd is not None else "  ")
        return "64", "64", [r1, sgn(hdot / FT if hdot is not None else None, 5, 10.0),
                            sgn(h / FT if h is not None else None, 5)]
    if prog in (65, 66):
        fwd = st["forward_mps"]
        return (str(prog), "60", [sgn(fwd / FT if fwd is not None else None, 5, 10.0),
                                 sgn(hdot / FT if hdot is not None else None, 5, 10.0),
                                 sgn(h / FT if h is not None else None, 5)])
    dh = st["delta_h_m"]
    return ("63" if prog == 63 else "63", "63", [sgn(dh / FT if dh is not None else None, 5),
                                                  sgn(hdot / FT if hdot is not None else None, 5, 10.0),
                                                  sgn(h / FT if h is not None else None, 5)])


def cross_pointer(v, full=3.0, width=21) -> str:
    """A horizontal bar for a velocity (m/s), centre = 0, full scale +/- ``full``."""
    if v is None:
        return " " * width
    mid = width // 2
    k = int(round(max(-1.0, min(1.0, v / full)) * mid))
    cells = [" "] * width
    cells[mid] = "|"
    lo, hi = sorted((mid, mid + k))
    for j in range(lo, hi + 1):
        cells[j] = "=" if j != mid else "|"
    cells[mid + k] = "#"
    return "".join(cells)


def approach_picture(flight: LiveFlight, t: float, width: int = 60, height: int = 8) -> list[str]:
    """A small altitude-over-range picture of the last 10 km, the LM as 'A', the site as 'X'."""
    h = flight.result.history_arrays
    x = -np.asarray(h["range_to_site_m"], float)
    y = np.asarray(h["altitude_m"], float)
    tt = np.asarray(h["t"], float)
    xmin, ymax = -10000.0, 3000.0
    grid = [[" "] * width for _ in range(height)]
    for xi, yi, ti in zip(x, y, tt, strict=False):
        if ti > t or not (math.isfinite(xi) and math.isfinite(yi)) or xi < xmin or yi > ymax:
            continue
        c = int((xi - xmin) / -xmin * (width - 1))
        r = height - 1 - int(max(0.0, yi) / ymax * (height - 1))
        grid[r][c] = "."
    st = flight.state(t)
    visible = st["range_m"] is not None and st["altitude_m"] is not None
    if visible and -st["range_m"] >= xmin and st["altitude_m"] <= ymax:
        c = int((-st["range_m"] - xmin) / -xmin * (width - 1))
        r = height - 1 - int(max(0.0, st["altitude_m"]) / ymax * (height - 1))
        grid[r][c] = "A"
    grid[height - 1][width - 1] = "X"
    return ["".join(row) for row in grid] + ["-" * width, f"{'10 km':<10}{'range to the site':^40}{'0':>10}"]


def screen_lines(flight: LiveFlight, t: float, speed: float, message: str, pilot: bool) -> list[str]:
    st = flight.state(t)
    prog, noun, regs = dsky(st)
    alarms = ", ".join(a["code"] for a in st["alarms"]) or "none"
    prop = st["propellant_kg"]
    redes = f"{st['redes_left_s']:.0f} s left" if st["redes_left_s"] else "not available"
    lines = [
        f" APOLLO-DESCENT LIVE   t = {t:+8.1f} s from ignition   speed x{speed:g}   [{flight.result.scenario}]",
        f" {message}",
        f" {KEYS_HELP if pilot else 'watching (add --pilot to fly it yourself) | q: quit'}",
        " +----------- DSKY -----------+",
        f" |  PROG {prog}    VERB 06  NOUN {noun} |",
        f" |  R1 {regs[0]:>8}                |",
        f" |  R2 {regs[1]:>8}                |",
        f" |  R3 {regs[2]:>8}                |",
        " +----------------------------+",
        f" PROG ALARM: {alarms}",
        f" cross-pointers  forward {_f(st['forward_mps'], 7.1)} m/s [{cross_pointer(st['forward_mps'], 30.0)}]",
        f"                 lateral {_f(_lateral(flight, t), 7.2)} m/s [{cross_pointer(_lateral(flight, t), 3.0)}]",
        f" altitude {_f(st['altitude_m'], 8.1)} m "
        f"[{_f(None if st['altitude_m'] is None else st['altitude_m'] / FT, 7.0)} ft]"
        f"   rate {_f(st['altitude_rate_mps'], 6.2)} m/s   range {_f(st['range_m'], 8.0)} m",
        f" thrust {_f(st['thrust_pct'], 5.1)} %   propellant {_f(prop, 6.0)} kg"
        + ("   LOW LEVEL" if any(e["name"] == "low_level" and e["t"] <= t for e in flight.result.events) else ""),
        f" LPD angle {_f(st['lpd_deg'], 5.1)} deg   redesignation {redes}   pitch {_f(st['pitch_deg'], 5.1)} deg",
        f" last event: {st['last_event']}",
        *(" " + ln for ln in approach_picture(flight, t, height=6)),
    ]
    if st["outcome"]:
        td = flight.result.touchdown
        lines.insert(1, f" >>> {st['outcome'].upper()}: vertical {td['vertical_velocity_mps']:.2f} m/s, horizontal "
                        f"{td['horizontal_velocity_mps']:.2f} m/s, {td['miss_distance_m']:.1f} m from the site <<<")
    return lines


def _lateral(flight, t):
    h = flight.result.history_arrays
    tt = np.asarray(h["t"], float)
    i = int(max(1, min(np.searchsorted(tt, t, side="right") - 1, len(tt) - 1)))
    dt = tt[i] - tt[i - 1]
    if dt <= 0:
        return None
    c = np.asarray(h["crossrange_m"], float)
    v = (c[i] - c[i - 1]) / dt
    return float(v) if math.isfinite(v) else None


def _f(v, spec: float) -> str:
    """``v`` in a field of width.decimals ``spec`` (7.1: 7 wide, 1 decimal); n/a for None or NaN,
    never '-0.0'."""
    from .common import fmt

    w, p = (int(x) for x in str(spec).split("."))
    return fmt(v, p).rjust(w)


def run_live(flight: LiveFlight, speed: float = 1.0, pilot: bool = False, t_start: float = -10.0,
             stream=None, tty: bool = True, clock=time.monotonic) -> LiveFlight:
    """Show the flight at ``speed`` times real time from ``t_start`` (s from ignition). Curses on a
    terminal; plain lines (one every 10 simulated seconds, and the events) otherwise."""
    if not tty:
        return _run_lines(flight, speed, t_start, stream, clock)
    import curses

    def main(scr):
        curses.curs_set(0)
        scr.nodelay(True)
        scr.keypad(True)
        sp = speed
        t_sim = t_start
        wall = clock()
        message = "flight software running"
        end_wall = None
        while True:
            now = clock()
            t_sim += (now - wall) * sp
            wall = now
            if t_sim >= flight.t_end:
                t_sim = flight.t_end
                if end_wall is None:
                    end_wall = now
                    message = f"flight ended: {flight.result.outcome} (q to quit)"
            scr.erase()
            rows, cols = scr.getmaxyx()
            for r, line in enumerate(screen_lines(flight, t_sim, sp, message, pilot)[: rows - 1]):
                try:
                    scr.addstr(r, 0, line[: cols - 1])
                except curses.error:
                    pass
            scr.refresh()
            ch = scr.getch()
            if ch in (ord("q"), ord("Q")):
                return
            if end_wall is not None and not pilot and now - end_wall > 3.0:
                return
            if ch == ord("+"):
                sp = min(sp * 2, 512.0)
            elif ch == ord("-"):
                sp = max(sp / 2, 0.125)
            elif pilot and ch != -1 and end_wall is None:
                prog = flight.state(t_sim)["program"]
                if ch in (curses.KEY_UP, curses.KEY_DOWN) and prog == 66:
                    message = flight.act("rod", t_sim, clicks=1 if ch == curses.KEY_UP else -1)
                elif ch in (curses.KEY_UP, curses.KEY_DOWN, curses.KEY_LEFT, curses.KEY_RIGHT):
                    az = {curses.KEY_LEFT: -1, curses.KEY_RIGHT: 1}.get(ch, 0)
                    el = {curses.KEY_UP: 1, curses.KEY_DOWN: -1}.get(ch, 0)
                    message = flight.act("redesignate", t_sim, az=az, el=el)
                elif ch in (ord("p"), ord("P")):
                    message = flight.act("takeover", t_sim)
            time.sleep(0.03)

    curses.wrapper(main)
    return flight


def _run_lines(flight, speed, t_start, stream, clock):
    import sys

    out = stream or sys.stdout
    t_next = t_start
    seen = set()
    wall0 = clock()
    while True:
        t = min(t_start + (clock() - wall0) * speed, flight.t_end)
        for e in flight.result.events:
            if e["t"] <= t and (e["name"], e["t"]) not in seen:
                seen.add((e["name"], e["t"]))
                if e["t"] >= t_start:
                    out.write(f"t {e['t']:+8.1f} s  event {e['name']}\n")
        if t >= t_next or t >= flight.t_end:
            st = flight.state(t)
            prog, noun, regs = dsky(st)
            out.write(f"t {t:+8.1f} s  PROG {prog} NOUN {noun}  R1 {regs[0]} R2 {regs[1]} R3 {regs[2]}  "
                      f"alt {_f(st['altitude_m'], 8.1)} m  thrust {_f(st['thrust_pct'], 5.1)} %\n")
            out.flush()
            t_next += 10.0
        if t >= flight.t_end:
            out.write(f"flight ended: {flight.result.outcome}\n")
            return flight
        time.sleep(0.05)
