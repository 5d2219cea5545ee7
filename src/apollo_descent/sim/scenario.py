"""Scenario files: TOML -> a validated, typed :class:`Scenario` (SI inside).

A scenario names the onboard constant set, the orbit, the landing site and terrain, the LM, the
targets and ignition inputs, the crew's scripted inputs and the simulation settings. Quantities may
carry units (``"30000 ft"``, ``"0.3 deg"``). Every error names the field, the bad value and what
is allowed, on one line (:class:`apollo_descent.errors.InputError`).

The schema is the table ``SCHEMA`` below; ``apollo-descent fly --help`` and the README list it.
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from ..errors import InputError
from ..lgc.constants import CONSTANT_SETS, LGCConstants, constant_set

# key: (dimension or type, default). Dimensions are those of units.parse_quantity;
# "int", "bool", "str", "vec3:<dim>", "pair:<dim>" are structural.
SCHEMA: dict[str, dict[str, tuple[str, object]]] = {
    "site": {
        "radius": ("length", 1735418.0),  # [PAD11] Apollo 11 RLS magnitude
        "crossrange": ("length", 0.0),  # site offset from the orbit plane, + = right of track
        "terrain": ("profile", []),  # [[downrange, height], ...], downrange negative before the site
    },
    "orbit": {
        "perilune_altitude": ("length", 15000.0),  # [R695] about 15 km
        "apolune_altitude": ("length", 110000.0),  # spec guidance.md §9.2: 15 x 110 km
        "perilune_before_site": ("angle", 15.0 * math.pi / 180.0),  # spec §9.2
        "keyed_before_ignition": ("time", 600.0),  # [R695] P63 keyed about 10 min before ignition
        "tland_after_ignition": ("time", 714.1),  # spec §9.4: TIG = TLAND - 714.1 s
    },
    "vehicle": {
        "mass": ("mass", 15100.0),  # spec §9.2: 15 100 kg at ignition
        "propellant": ("mass", 8150.0),  # spec control_and_radar §7.8: usable DPS load 8 150 kg
        "low_level_propellant": ("mass", 5.6 / 100.0 * 8150.0),  # low-level sensor, about 5.6 % of load
        "exhaust_velocity": ("speed", 2955.9),  # [L099 DPSVEX]
        "engine_lag": ("time", None),  # default: THROTLAG of the constant set (0.08 s / 0.2 s)
        "thrust_floor_pct": ("float", 11.0),  # [R695] 11 % at DECA command 0
        "max_thrust_pct": ("float", None),  # default: FMAX of the constant set (93 %)
        "deca_saturation_pct": ("float", None),  # default: FSAT of the constant set
        "thrust_scale_error": ("fraction", 0.0),
        "deca_scale_error": ("fraction", 0.0),
        "trim_offset": ("pair:angle", [0.3 * math.pi / 180.0, 0.5 * math.pi / 180.0]),  # spec §9.4
        "mass_estimate_error": ("mass", 0.0),
        "ullage_thrust": ("force", 2.0 * 444.8),  # two +X RCS jets [L099 FRCS2]
        "rcs_exhaust_velocity": ("speed", 2844.0),  # Isp 290 s
        "windows_up": ("bool", True),
        "probe_length": ("length", 1.7),  # [R695] contact probes 1.7 m below the footpads
        "attitude_max_rate": ("rate", 15.0 * math.pi / 180.0),
        "attitude_max_accel": ("angular_accel", 5.0 * math.pi / 180.0),
        "attitude_gain": ("float", 2.0),  # 1/s
        "dap_accel": ("angular_accel", 5.0 * math.pi / 180.0),
    },
    "targets": {
        "set": ("str", "apollo11"),  # a named built-in target set, or "custom"
        "braking_RTG": ("vec3:length", None),
        "braking_VTG": ("vec3:speed", None),
        "braking_ATG": ("vec3:acceleration", None),
        "braking_JTG_Z": ("float", None),  # m/s^3
        "approach_RTG": ("vec3:length", None),
        "approach_VTG": ("vec3:speed", None),
        "approach_ATG": ("vec3:acceleration", None),
        "approach_JTG_Z": ("float", None),
        # optional full jerk and snap of the reference quartics (m/s^3, m/s^4), as the ground
        # targeting program computes them: used only by the never-flown implicit guidance equation
        # and alternate T criterion (constants GUIDMODE_*, TCRIT_*). Absent: JTG = (0, 0, JTG_Z),
        # STG = 0 (the flown Apollo 11 load has JTG_Z only). JTG_Z may then be omitted.
        "braking_JTG": ("vec3:float", None),
        "braking_STG": ("vec3:float", None),
        "approach_JTG": ("vec3:float", None),
        "approach_STG": ("vec3:float", None),
    },
    "ignition": {
        "RBRIG_X": ("length", None),
        "RBRIG_Z": ("length", None),
        "VBRIG": ("speed", None),
        "K_X": ("float", None),
        "K_Y": ("float", None),  # 1/m
        "K_V": ("time", None),
    },
    "crew": {
        "redesignations": ("actions", []),  # [{after_p64 = "20 s", az = 1, el = -1}, ...]
        "rod_clicks": ("actions", []),  # [{after_p66 = "4 s", clicks = -1}, ...]
        "v57": ("trigger", None),  # permit LR incorporation at this trigger
        "v58": ("trigger", None),  # inhibit LR incorporation at this trigger
        "p66_takeover": ("trigger", None),  # {altitude = "150 m"} or {after_p64 = "100 s"}
        # s from contact light to engine stop: Apollo 11 called "Shutdown" about 3 s after "Contact
        # light", i.e. after the footpads touched (ATL transcript 102:45:40 / 102:45:43 GET)
        "engine_off_delay": ("time", 3.0),
        "pilot_tau": ("time", 5.0),  # s, manual P66 horizontal nulling (Luminary 099)
    },
    "navigation": {
        # onboard (navigated) minus true state, in local vertical / along-track axes, at the nominal
        # ignition time ("ignition", as spec control_and_radar.md §7.8) or at P63 keying ("p63")
        "errors_at": ("str", "ignition"),
        "initial_altitude_error": ("length", 0.0),
        "initial_downrange_error": ("length", 0.0),  # the true state rotated about the orbit normal
        "initial_crossrange_error": ("length", 0.0),
        "initial_altitude_rate_error": ("speed", 0.0),
        "initial_downrange_rate_error": ("speed", 0.0),
        "initial_crossrange_rate_error": ("speed", 0.0),
        "pipa_bias": ("vec3:acceleration", [0.0, 0.0, 0.0]),  # platform axes, e.g. "100 ug"
        "pipa_scale_factor": ("fraction", 0.0),  # e.g. "100 ppm"
        "platform_misalignment": ("vec3:angle", [0.0, 0.0, 0.0]),  # small rotation platform vs inertial
        "platform_drift": ("vec3:rate", [0.0, 0.0, 0.0]),  # e.g. "0.05 deg/h"
        "lr_permitted": ("bool", True),  # V57 keyed before the radar acquires (False: V58 throughout)
        "terrain_model": ("bool", False),  # L210 terrain model in the altitude update (pad = site.terrain)
    },
    "radar": {
        "enabled": ("bool", True),
        "velocity_noise": ("speed", 0.15),  # 1 sigma per beam (spec §7.8)
        "velocity_bias": ("speed", 0.0),  # along each beam
        "velocity_scale_error": ("fraction", 0.0),
        "range_noise": ("fraction", 0.01),  # 1 sigma, fraction of the slant range (spec §7.8)
        "range_bias": ("length", 0.0),
        "range_scale_error": ("fraction", 0.0),
        "acquisition_delay": ("time", 1.0),  # tracker search and lock after entering the window
        "near_zero_doppler": ("speed", 0.05),  # a beam loses lock below this along-beam speed
        "dust_altitude": ("length", 0.0),  # below it, each velocity sample drops with dust_probability
        "dust_probability": ("fraction", 0.0),
        "dropouts": ("windows", []),  # [[t0, t1], ...] s after ignition: no signal on any beam
        "antenna_fails": ("bool", False),  # never reaches position 2 (alarm 523)
        "alpha_error": ("angle", 0.0),  # true antenna mounting minus the pad values
        "beta_error": ("angle", 0.0),
        "slew_rate": ("rate", 2.4 * math.pi / 180.0),  # [NASSP] 2.4 deg/s: 10 s between positions
        # take velocity_noise, range_noise and a range scale bias from the signal-level radar model
        # (radar_signal.stats) instead of the values above
        "noise_from_signal_model": ("bool", False),
    },
    "sim": {
        "seed": ("int", 0),  # noise seed of the flight
        "substep": ("time", 0.05),  # truth integration step (converged: 0.01 s changes propellant by ~1 kg)
        "history_interval": ("time", 0.2),
        "computation_delay": ("time", 0.3),  # spec §9.4: 0.3 s from PIPA read to outputs
        "rod_delay": ("time", 0.2),  # spec §9.4: 0.2 s in the ROD pass
        "max_flight_time": ("time", 1100.0),
        "pipa_quantum": ("speed", 0.01),  # LM PIPA pulse 1 cm/s
    },
}

#: targets keys that may be absent whatever the target set (the full reference quartic)
OPTIONAL_TARGETS = ("braking_JTG", "braking_STG", "approach_JTG", "approach_STG")

TOP_KEYS = {"name", "description", "constants", "constants_override", *SCHEMA}

TRIGGER_KEYS = {"time": "time", "after_p64": "time", "after_p66": "time", "altitude": "length"}

# Apollo 11 flown targets and ignition inputs, spec guidance.md §8.1-8.2 [PAD11]
APOLLO11_TARGETS = {
    "braking_RTG": [52.375, 0.0, -3254.81],
    "braking_VTG": [-32.2712, 0.0, -0.31699],
    "braking_ATG": [0.190226, 0.0, -2.775021],
    "braking_JTG_Z": -0.0057384,
    "approach_RTG": [33.875, 0.0, -8.1875],
    "approach_VTG": [-1.52187, 0.0, 0.075590],
    "approach_ATG": [-0.079980, 0.0, -0.156058],
    "approach_JTG_Z": 0.00055099,
}
APOLLO11_IGNITION = {
    "RBRIG_X": -39782.4, "RBRIG_Z": -436655.7, "VBRIG": 1690.256,
    "K_X": -0.617631, "K_Y": -2.47703e-6, "K_V": -410.0,
}
TARGET_SETS = {"apollo11": (APOLLO11_TARGETS, APOLLO11_IGNITION)}


@dataclass
class Scenario:
    """A validated scenario. ``values[section][key]`` hold SI values; ``K`` the onboard constants."""

    name: str
    description: str
    constants_name: str
    K: LGCConstants
    values: dict
    source: str = "<built-in>"
    raw: dict = field(default_factory=dict, repr=False)

    def __getitem__(self, dotted: str):
        sec, key = dotted.split(".", 1)
        return self.values[sec][key]


def builtin_names() -> list[str]:
    files = resources.files("apollo_descent") / "scenarios"
    return sorted(p.name[:-5] for p in files.iterdir()
                  if p.name.endswith(".toml") and not p.name.endswith("-dispersions.toml"))


def read_scenario_file(name_or_path: str) -> tuple[dict, str]:
    """The raw TOML table of a built-in scenario name or a file path."""
    from ..tomlfiles import read_toml

    d = resources.files("apollo_descent") / "scenarios"
    return read_toml(name_or_path, {n: d / f"{n}.toml" for n in builtin_names()}, "scenario", "built-in scenario")


def parse_override(text: str) -> tuple[list[str], object]:
    """``"vehicle.mass=15000 kg"`` -> (["vehicle", "mass"], "15000 kg"); values are read as TOML
    when they parse (numbers, booleans, arrays, inline tables), else as strings."""
    if "=" not in text:
        raise InputError(f"--set: {text!r} is not KEY=VALUE (e.g. --set vehicle.mass='15000 kg')")
    key, val = text.split("=", 1)
    key = key.strip()
    if not key:
        raise InputError(f"--set: {text!r} has an empty key")
    try:
        value = tomllib.loads(f"v = {val}")["v"]
    except tomllib.TOMLDecodeError:
        value = val.strip()
    return key.split("."), value


def apply_overrides(raw: dict, overrides) -> dict:
    raw = copy.deepcopy(raw)
    for item in overrides or []:
        path, value = parse_override(item) if isinstance(item, str) else item
        node = raw
        for p in path[:-1]:
            if not isinstance(node.get(p, {}), dict):
                raise InputError(f"--set: {'.'.join(path)}: {p!r} is not a table")
            node = node.setdefault(p, {})
        node[path[-1]] = value
    return raw


def _quantity(field_name: str, value, dim: str) -> float:
    from ..tomlfiles import convert  # the one table-value parser (one-line errors)

    return convert(field_name, value, dim)


def _trigger(field_name: str, tbl) -> tuple[str, float]:
    if not isinstance(tbl, dict):
        raise InputError(f"{field_name}: {tbl!r} is not a table such as {{altitude = '150 m'}}")
    keys = [k for k in tbl if k in TRIGGER_KEYS]
    if len(keys) != 1:
        raise InputError(
            f"{field_name}: {tbl!r} needs exactly one trigger of {', '.join(TRIGGER_KEYS)}"
        )
    k = keys[0]
    v = _quantity(f"{field_name}.{k}", tbl[k], TRIGGER_KEYS[k])
    if k != "altitude" and v < 0:
        raise InputError(f"{field_name}.{k}: {tbl[k]!r} is negative; times are seconds after the event")
    return k, v


def _convert(section: str, key: str, value, kind: str):
    name = f"{section}.{key}"
    if kind in ("str", "bool", "int"):
        return _quantity(name, value, kind)
    if kind.startswith("vec3:") or kind.startswith("pair:"):
        n = 3 if kind.startswith("vec3") else 2
        if not isinstance(value, list) or len(value) != n:
            raise InputError(f"{name}: {value!r} is not a list of {n} values")
        return [_quantity(f"{name}[{i}]", v, kind[5:]) for i, v in enumerate(value)]
    if kind == "profile":
        if not isinstance(value, list):
            raise InputError(f"{name}: {value!r} is not a list of [downrange, height] pairs")
        pts = []
        for i, pair in enumerate(value):
            if not isinstance(pair, list) or len(pair) != 2:
                raise InputError(f"{name}[{i}]: {pair!r} is not a [downrange, height] pair")
            pts.append((_quantity(f"{name}[{i}][0]", pair[0], "length"),
                        _quantity(f"{name}[{i}][1]", pair[1], "length")))
        xs = [p[0] for p in pts]
        if any(b <= a for a, b in zip(xs, xs[1:], strict=False)):
            raise InputError(f"{name}: downrange values must increase strictly, got {xs}")
        return pts
    if kind == "windows":
        if not isinstance(value, list):
            raise InputError(f"{name}: {value!r} is not a list of [start, end] pairs")
        out = []
        for i, pair in enumerate(value):
            if not isinstance(pair, list) or len(pair) != 2:
                raise InputError(f"{name}[{i}]: {pair!r} is not a [start, end] pair (s after ignition)")
            a, b = (_quantity(f"{name}[{i}][{j}]", pair[j], "time") for j in range(2))
            if b <= a:
                raise InputError(f"{name}[{i}]: end {b} is not after start {a}")
            out.append((a, b))
        return out
    if kind == "trigger":
        return None if value is None else _trigger(name, value)
    if kind == "actions":
        if not isinstance(value, list):
            raise InputError(f"{name}: {value!r} is not a list of tables")
        out = []
        for i, a in enumerate(value):
            trig = _trigger(f"{name}[{i}]", a)
            if key == "redesignations":
                extra = set(a) - set(TRIGGER_KEYS) - {"az", "el"}
                if extra:
                    raise InputError(f"{name}[{i}]: unknown key {sorted(extra)[0]!r}; allowed: az, el and a trigger")
                az, el = a.get("az", 0), a.get("el", 0)
                for nm, v in (("az", az), ("el", el)):
                    if isinstance(v, bool) or not isinstance(v, int) or abs(v) > 50:
                        raise InputError(f"{name}[{i}].{nm}: {v!r} is not a click count (integer, |n| <= 50)")
                out.append((trig, az, el))
            else:
                extra = set(a) - set(TRIGGER_KEYS) - {"clicks"}
                if extra:
                    raise InputError(f"{name}[{i}]: unknown key {sorted(extra)[0]!r}; allowed: clicks and a trigger")
                c = a.get("clicks", None)
                if isinstance(c, bool) or not isinstance(c, int) or c == 0 or abs(c) > 50:
                    raise InputError(f"{name}[{i}].clicks: {c!r} is not a non-zero click count (+ up, - down)")
                out.append((trig, c))
        return out
    return _quantity(name, value, kind)


def build_scenario(raw: dict, source: str = "<dict>") -> Scenario:
    """Validate a raw scenario table into a :class:`Scenario`."""
    if not isinstance(raw, dict):
        raise InputError(f"scenario: {raw!r} is not a table")
    unknown = set(raw) - TOP_KEYS
    if unknown:
        allowed = ", ".join(sorted(TOP_KEYS))
        raise InputError(f"scenario: unknown section or key {sorted(unknown)[0]!r}; allowed: {allowed}")
    name = raw.get("name", Path(source).stem if not source.startswith("<") else "scenario")
    cname = raw.get("constants", "r695")
    if cname not in CONSTANT_SETS:
        raise InputError(f"constants: {cname!r} is not a constant set; allowed: {', '.join(CONSTANT_SETS)}")
    over = raw.get("constants_override", {})
    if not isinstance(over, dict):
        raise InputError(f"constants_override: {over!r} is not a table")
    for k, v in over.items():
        if k not in LGCConstants._fields:
            raise InputError(f"constants_override.{k}: unknown constant; allowed: {', '.join(LGCConstants._fields)}")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(f"constants_override.{k}: {v!r} is not a finite number (SI, percent for thrusts)")
    K = constant_set(cname, **over)
    values: dict = {}
    for sec, spec in SCHEMA.items():
        tbl = raw.get(sec, {})
        if not isinstance(tbl, dict):
            raise InputError(f"{sec}: {tbl!r} is not a table")
        bad = set(tbl) - set(spec)
        if bad:
            raise InputError(f"{sec}.{sorted(bad)[0]}: unknown key; allowed: {', '.join(spec)}")
        values[sec] = {}
        for key, (kind, default) in spec.items():
            if key in tbl:
                values[sec][key] = _convert(sec, key, tbl[key], kind)
            else:
                values[sec][key] = copy.deepcopy(default) if isinstance(default, (list, dict)) else default
    _fill_targets(values)
    _check_physics(values, K)
    return Scenario(name=str(name), description=str(raw.get("description", "")), constants_name=cname,
                    K=K, values=values, source=source, raw=raw)


def _fill_targets(values: dict) -> None:
    tg, ig = values["targets"], values["ignition"]
    sname = tg["set"]
    if sname != "custom" and sname not in TARGET_SETS:
        raise InputError(f"targets.set: {sname!r} is not a target set; allowed: custom, {', '.join(TARGET_SETS)}")
    base_t, base_i = TARGET_SETS.get(sname, ({}, {}))
    for pre in ("braking", "approach"):
        J, JZ = tg[f"{pre}_JTG"], tg[f"{pre}_JTG_Z"]
        if J is not None:
            if JZ is None:
                tg[f"{pre}_JTG_Z"] = J[2]
            elif abs(JZ - J[2]) > 1e-9 * max(abs(JZ), abs(J[2]), 1e-300):
                raise InputError(f"targets.{pre}_JTG: Z component {J[2]!r} differs from targets.{pre}_JTG_Z = {JZ!r}; "
                                 "give one or make them equal")
    for k in SCHEMA["targets"]:
        if k == "set" or k in OPTIONAL_TARGETS:
            continue
        if tg[k] is None:
            if k not in base_t:
                raise InputError(f"targets.{k}: missing (required with targets.set = 'custom')")
            tg[k] = copy.deepcopy(base_t[k])
    for k in SCHEMA["ignition"]:
        if ig[k] is None:
            if k not in base_i:
                raise InputError(f"ignition.{k}: missing (required with targets.set = 'custom')")
            ig[k] = base_i[k]


def _check_physics(v: dict, K: LGCConstants) -> None:
    def need(cond, name, value, allowed):
        if not cond:
            raise InputError(f"{name}: {value!r} is out of range; allowed: {allowed}")

    s, o, veh, sim = v["site"], v["orbit"], v["vehicle"], v["sim"]
    need(1.0e6 < s["radius"] < 2.0e6, "site.radius", s["radius"], "a lunar radius, 1e6-2e6 m")
    need(abs(s["crossrange"]) < 100e3, "site.crossrange", s["crossrange"], "|crossrange| < 100 km")
    need(5e3 <= o["perilune_altitude"] <= 60e3, "orbit.perilune_altitude", o["perilune_altitude"], "5-60 km")
    need(o["apolune_altitude"] >= o["perilune_altitude"], "orbit.apolune_altitude", o["apolune_altitude"],
         ">= perilune_altitude")
    need(o["apolune_altitude"] <= 500e3, "orbit.apolune_altitude", o["apolune_altitude"], "<= 500 km")
    need(0 <= o["perilune_before_site"] <= math.radians(40), "orbit.perilune_before_site",
         o["perilune_before_site"], "0-40 deg")
    need(60 <= o["keyed_before_ignition"] <= 3000, "orbit.keyed_before_ignition", o["keyed_before_ignition"],
         "60-3000 s")
    need(300 <= o["tland_after_ignition"] <= 1200, "orbit.tland_after_ignition", o["tland_after_ignition"],
         "300-1200 s")
    need(3000 < veh["mass"] < 20000, "vehicle.mass", veh["mass"], "3 000-20 000 kg")
    need(0 < veh["propellant"] < veh["mass"] - 2000, "vehicle.propellant", veh["propellant"],
         "positive and below mass - 2000 kg (the ascent stage and dry descent stage)")
    need(0 <= veh["low_level_propellant"] < veh["propellant"], "vehicle.low_level_propellant",
         veh["low_level_propellant"], "0 to propellant")
    need(1500 < veh["exhaust_velocity"] < 4000, "vehicle.exhaust_velocity", veh["exhaust_velocity"], "1500-4000 m/s")
    if veh["engine_lag"] is None:
        veh["engine_lag"] = K.THROTLAG
    need(0.005 <= veh["engine_lag"] <= 2.0, "vehicle.engine_lag", veh["engine_lag"], "0.005-2 s")
    if veh["max_thrust_pct"] is None:
        veh["max_thrust_pct"] = K.FMAX
    if veh["deca_saturation_pct"] is None:
        veh["deca_saturation_pct"] = K.FSAT
    need(5 <= veh["thrust_floor_pct"] <= 30, "vehicle.thrust_floor_pct", veh["thrust_floor_pct"], "5-30 %")
    need(veh["thrust_floor_pct"] < veh["max_thrust_pct"] <= 110, "vehicle.max_thrust_pct",
         veh["max_thrust_pct"], "above the floor, at most 110 %")
    need(veh["thrust_floor_pct"] < veh["deca_saturation_pct"] <= 130, "vehicle.deca_saturation_pct",
         veh["deca_saturation_pct"], "above the floor, at most 130 %")
    for key in ("thrust_scale_error", "deca_scale_error"):
        need(abs(veh[key]) <= 0.5, f"vehicle.{key}", veh[key], "-0.5 to 0.5 (fraction)")
    for i, a in enumerate(veh["trim_offset"]):
        need(abs(a) <= math.radians(6.0), f"vehicle.trim_offset[{i}]", a, "within the 6 deg trim-gimbal travel")
    need(abs(veh["mass_estimate_error"]) < 2000, "vehicle.mass_estimate_error", veh["mass_estimate_error"],
         "|error| < 2000 kg")
    need(0.3 <= veh["probe_length"] <= 3.0, "vehicle.probe_length", veh["probe_length"], "0.3-3 m")
    need(veh["attitude_max_rate"] > 0 and veh["attitude_max_accel"] > 0 and veh["dap_accel"] > 0,
         "vehicle.attitude_max_rate/attitude_max_accel/dap_accel", veh["attitude_max_rate"], "positive")
    need(0.001 <= sim["substep"] <= 0.1 and abs(0.1 / sim["substep"] - round(0.1 / sim["substep"])) < 1e-9,
         "sim.substep", sim["substep"], "a divisor of 0.1 s between 0.001 and 0.1 s")
    need(0 <= sim["computation_delay"] < 1.5, "sim.computation_delay", sim["computation_delay"], "0-1.5 s")
    need(0 <= sim["rod_delay"] < 0.8, "sim.rod_delay", sim["rod_delay"], "0-0.8 s")
    need(200 <= sim["max_flight_time"] <= 3000, "sim.max_flight_time", sim["max_flight_time"], "200-3000 s")
    need(0.01 <= sim["history_interval"] <= 10, "sim.history_interval", sim["history_interval"], "0.01-10 s")
    need(0 <= sim["pipa_quantum"] <= 1, "sim.pipa_quantum", sim["pipa_quantum"], "0-1 m/s")
    need(sim["seed"] < 2**32, "sim.seed", sim["seed"], "0 to 2^32 - 1 (larger seeds would alias smaller ones)")
    need(0.05 <= veh["attitude_gain"] <= 50.0, "vehicle.attitude_gain", veh["attitude_gain"], "0.05-50 1/s")
    for key in ("GUIDMODE_BRAK", "GUIDMODE_APPR", "TCRIT_BRAK", "TCRIT_APPR"):  # switches: 0 or 1
        need(getattr(K, key) in (0.0, 1.0), f"constants_override.{key}", getattr(K, key),
             "0 (as flown) or 1 (R-695's unflown alternative)")
    nav, rad = v["navigation"], v["radar"]
    need(nav["errors_at"] in ("ignition", "p63"), "navigation.errors_at", nav["errors_at"], "ignition, p63")
    need(abs(nav["initial_altitude_error"]) <= 10e3, "navigation.initial_altitude_error",
         nav["initial_altitude_error"], "|error| <= 10 km")
    need(abs(nav["initial_downrange_error"]) <= 30e3, "navigation.initial_downrange_error",
         nav["initial_downrange_error"], "|error| <= 30 km")
    need(abs(nav["initial_crossrange_error"]) <= 30e3, "navigation.initial_crossrange_error",
         nav["initial_crossrange_error"], "|error| <= 30 km")
    for key in ("initial_altitude_rate_error", "initial_downrange_rate_error", "initial_crossrange_rate_error"):
        need(abs(nav[key]) <= 30.0, f"navigation.{key}", nav[key], "|error| <= 30 m/s")
    need(max(abs(b) for b in nav["pipa_bias"]) <= 0.05, "navigation.pipa_bias", nav["pipa_bias"],
         "each |bias| <= 0.05 m/s^2 (5000 ug)")
    need(abs(nav["pipa_scale_factor"]) <= 0.01, "navigation.pipa_scale_factor", nav["pipa_scale_factor"],
         "|error| <= 1 % (10 000 ppm)")
    need(max(abs(a) for a in nav["platform_misalignment"]) <= math.radians(2.0), "navigation.platform_misalignment",
         nav["platform_misalignment"], "each |angle| <= 2 deg")
    need(max(abs(a) for a in nav["platform_drift"]) <= math.radians(1.0) / 60.0, "navigation.platform_drift",
         nav["platform_drift"], "each |rate| <= 1 deg/min")
    for key in ("velocity_noise", "velocity_bias"):
        need(0 <= abs(rad[key]) <= 20.0 and (key != "velocity_noise" or rad[key] >= 0), f"radar.{key}", rad[key],
             "0-20 m/s")
    for key in ("range_noise", "range_scale_error", "velocity_scale_error"):
        need(abs(rad[key]) <= 0.5 and (key != "range_noise" or rad[key] >= 0), f"radar.{key}", rad[key],
             "a fraction of at most 0.5")
    need(abs(rad["range_bias"]) <= 1000.0, "radar.range_bias", rad["range_bias"], "|bias| <= 1000 m")
    need(0 <= rad["acquisition_delay"] <= 60.0, "radar.acquisition_delay", rad["acquisition_delay"], "0-60 s")
    need(0 <= rad["near_zero_doppler"] <= 5.0, "radar.near_zero_doppler", rad["near_zero_doppler"], "0-5 m/s")
    need(0 <= rad["dust_probability"] <= 1.0, "radar.dust_probability", rad["dust_probability"], "0-1")
    need(0 <= rad["dust_altitude"] <= 1000.0, "radar.dust_altitude", rad["dust_altitude"], "0-1000 m")
    need(rad["slew_rate"] > 0, "radar.slew_rate", rad["slew_rate"], "a positive rate")
    for key in ("alpha_error", "beta_error"):
        need(abs(rad[key]) <= math.radians(10), f"radar.{key}", rad[key], "|error| <= 10 deg")
    need(0 <= v["crew"]["engine_off_delay"] <= 10, "crew.engine_off_delay", v["crew"]["engine_off_delay"], "0-10 s")
    need(0.5 <= v["crew"]["pilot_tau"] <= 60, "crew.pilot_tau", v["crew"]["pilot_tau"], "0.5-60 s")


def load_scenario(name_or_path: str = "apollo11", overrides=None, targets: str | None = None) -> Scenario:
    """Read a built-in scenario (``apollo11``, ``r695``...) or a TOML file, apply ``--set`` style
    overrides (``["vehicle.mass=15000 kg", ...]``) and an optional targets file, and validate."""
    raw, source = read_scenario_file(name_or_path)
    if targets is not None:
        from ..tomlfiles import read_toml

        traw, tsrc = read_toml(targets, {}, "--targets", "targets file")
        unknown = set(traw) - {"targets", "ignition", "constants_override", "targeting"}
        if unknown:
            raise InputError(f"--targets: {tsrc} has an unknown table {sorted(unknown)[0]!r}; allowed: targets, "
                             "ignition, constants_override, targeting")
        if "targets" not in traw and "ignition" not in traw:
            raise InputError(f"--targets: {tsrc} has no [targets] or [ignition] table")
        for sec in ("targets", "ignition", "constants_override"):
            if sec in traw:
                if not isinstance(traw[sec], dict):
                    raise InputError(f"--targets: {tsrc}: {sec} is not a table")
                raw.setdefault(sec, {}).update(traw[sec])
    raw = apply_overrides(raw, overrides)
    return build_scenario(raw, source)
