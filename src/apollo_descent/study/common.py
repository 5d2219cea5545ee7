"""What the studies share: the r695 descent with its complete reference quartics, the guidance
variants, one flight with its guidance-pass log, and the deviation from the reference trajectory.

The descent is the built-in ``r695`` scenario (the report's constant set and typical targets) with
perfect navigation (``radar.enabled = false``, no initial state errors), so that every difference
between two flights is guidance. Its targets come from the ground targeting program
(:func:`apollo_descent.api.target` with the ``r695`` constraint set): the scenario file carries
RTG, VTG, ATG and JTG_Z only, the implicit equation and the alternate T criterion need the whole
quartic (JTG and STG), which the targeting result holds (``XBRTG``, ``approach.XAPTG``).

The variants change P64 (the approach phase, where redesignations happen) only; P63 is flown as
Apollo flew it in all of them.
"""

# R-695 symbols keep the report's spelling (RG, VG, TG, T, K_R, K_V), as in lgc/ and sim/
# ruff: noqa: N803, N806

from __future__ import annotations

import copy
import functools
import json
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..lgc.guidance import gains_from_period_damping, period_damping_from_gains
from .defaults import (  # noqa: F401  (re-exported: the studies' names live in defaults)
    DEFAULT_DAMPING,
    DEFAULT_PERIOD_RATIO,
    EXPLICIT_DAMPING,
    EXPLICIT_PERIOD_RATIO,
    VARIANTS,
)

#: TAPM, TAPI of the r695 constraint set's swept optimum (scenarios/r695.toml says so; the study
#: checks that targeting with them reproduces the scenario's targets, and sweeps when it does not).
R695_TAPM = -73.0
R695_TAPI = -180.0

VARIANT_COLORS = {"explicit": "#1f77b4", "implicit": "#d62728", "alternate": "#2ca02c",
                  "implicit_alternate": "#9467bd"}


def variant_constants(name: str, KR: float = 12.0, KV: float = -6.0) -> dict:
    """``constants_override`` entries of a variant for P64 (approach phase); P63 is as flown."""
    if name not in VARIANTS:
        raise InputError(f"variant: {name!r} is unknown; allowed: {', '.join(VARIANTS)}")
    eq, crit, _ = VARIANTS[name]
    c = {}
    if eq == "Eq 3":
        c.update(GUIDMODE_APPR=1.0, KR_APPR=float(KR), KV_APPR=float(KV))
    if crit == "position":
        c["TCRIT_APPR"] = 1.0
    return c


def implicit_gains(period_ratio: float, damping: float) -> tuple[float, float]:
    """K_R, K_V from P/T and zeta (Eqs 5-6), with the one-line InputError of the CLI."""
    try:
        return gains_from_period_damping(period_ratio, damping)
    except ValueError as e:
        raise InputError(f"implicit gains: {e}") from None


# ---------------------------------------------------------------------------------------------
# the study's descent: r695 with the complete reference quartics
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StudyTargets:
    """Full 5-row target states (rows R, V, A, J, S; guidance frame) of P63 and P64."""

    braking: np.ndarray
    approach: np.ndarray
    TAPM: float
    TAPI: float
    source: str  # how they were obtained

    def tables(self) -> dict:
        """The [targets] entries the scenario gains (the rest of r695's targets are unchanged)."""
        return {"braking_JTG": [float(x) for x in self.braking[3]], "braking_STG": [float(x) for x in self.braking[4]],
                "approach_JTG": [float(x) for x in self.approach[3]],
                "approach_STG": [float(x) for x in self.approach[4]]}


def _matches(res_rows: np.ndarray, tg: dict, pre: str) -> bool:
    ref = np.array([tg[f"{pre}_RTG"], tg[f"{pre}_VTG"], tg[f"{pre}_ATG"]], float)
    ok = np.allclose(res_rows[:3], ref, rtol=1e-6, atol=1e-9)
    return bool(ok and math.isclose(res_rows[3, 2], tg[f"{pre}_JTG_Z"], rel_tol=1e-6))


def _disk_cache_path():
    from .. import jit

    try:
        return jit.cache_dir() / f"study-r695-targets-{jit.source_hash()}.json"
    except OSError:
        return None


@functools.lru_cache(maxsize=2)
def study_targets(full_sweep: bool = False) -> StudyTargets:
    """The r695 targets with their jerk and snap, from the ground targeting program.

    Cached in memory and on disk (next to the compiled kernels, keyed on the package sources).
    ``full_sweep=False`` targets with r695's TAPM = -73 s, TAPI = -180 s (0.7 s instead of about
    half a minute for the sweep) and sweeps only if that does not reproduce the scenario's targets.
    """
    from .. import api
    from ..sim.scenario import load_scenario

    path = None if full_sweep else _disk_cache_path()
    if path is not None and path.is_file():
        try:
            d = json.loads(path.read_text(encoding="utf-8"))
            return StudyTargets(np.array(d["braking"], float), np.array(d["approach"], float), d["TAPM"], d["TAPI"],
                                d["source"])
        except (OSError, ValueError, KeyError):
            pass
    tg = load_scenario("r695").values["targets"]
    res = None
    if not full_sweep:
        raw = _constraints_raw("r695")
        raw["sweep"] = {"TAPM": R695_TAPM, "TAPI": R695_TAPI}
        res = api.target(raw, fit_coefficients=False)
        source = f"api.target('r695') with TAPM {R695_TAPM:g} s, TAPI {R695_TAPI:g} s (the swept optimum)"
        if not (res.converged and _matches(res.XBRTG, tg, "braking") and _matches(res.approach.XAPTG, tg, "approach")):
            res = None
    if res is None:
        res = api.target("r695", fit_coefficients=False)
        source = "api.target('r695') (TAPM, TAPI swept)"
        if not (_matches(res.XBRTG, tg, "braking") and _matches(res.approach.XAPTG, tg, "approach")):
            raise InputError("study: the targeting program no longer reproduces the r695 scenario's targets; "
                             "update scenarios/r695.toml (apollo-descent target r695 --out ...)")
    out = StudyTargets(np.array(res.XBRTG, float), np.array(res.approach.XAPTG, float), float(res.TAPM),
                       float(res.TAPI), source)
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps({"braking": out.braking.tolist(), "approach": out.approach.tolist(),
                                        "TAPM": out.TAPM, "TAPI": out.TAPI, "source": out.source}), encoding="utf-8")
        except OSError:
            pass
    return out


def _constraints_raw(name: str) -> dict:
    import tomllib
    from importlib import resources

    f = resources.files("apollo_descent") / "scenarios" / "constraints" / f"{name}.toml"
    return tomllib.loads(f.read_text(encoding="utf-8"))


def study_raw(targets: StudyTargets | None = None) -> dict:
    """The raw r695 scenario table of the studies: full targets, perfect navigation."""
    from ..sim.scenario import read_scenario_file

    targets = targets or study_targets()
    raw, _ = read_scenario_file("r695")
    raw = copy.deepcopy(raw)
    raw.setdefault("targets", {}).update(targets.tables())
    raw.setdefault("radar", {})["enabled"] = False
    raw["name"] = "r695-study"
    return raw


def fly_case(raw: dict, constants: dict | None = None, redesignations: list | None = None):
    """Fly the study descent with ``constants_override`` additions and scripted redesignations
    ([{after_p64 = t, az = n, el = m}, ...]); the Result carries the guidance-pass log."""
    from ..sim.run import fly_scenario
    from ..sim.scenario import build_scenario

    r = copy.deepcopy(raw)
    r.setdefault("constants_override", {}).update(constants or {})
    r.setdefault("crew", {})["redesignations"] = list(redesignations or [])
    return fly_scenario(build_scenario(r, "<study>"), guidance_log=True)


# ---------------------------------------------------------------------------------------------
# deviation from the reference trajectory
# ---------------------------------------------------------------------------------------------


def reference_state(TG: np.ndarray, T) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq 1 and its derivatives for an array of times: RRG, VRG, ARG, each (n, 3)."""
    T = np.asarray(T, float)[:, None]
    R, V, A, J, S = (np.asarray(TG[i], float)[None, :] for i in range(5))
    RRG = R + T * (V + T * (A / 2.0 + T * (J / 6.0 + T * S / 24.0)))
    VRG = V + T * (A + T * (J / 2.0 + T * S / 6.0))
    ARG = A + T * (J + T * S / 2.0)
    return RRG, VRG, ARG


def closest_reference_time(TG: np.ndarray, RG: np.ndarray, T_lo: float) -> np.ndarray:
    """For each position RG (n, 3), the time T* in [T_lo, 0] of the nearest point of the reference
    path (Eq 1): the criterion-independent measure of where the LM is along the reference."""
    RG = np.atleast_2d(np.asarray(RG, float))
    if len(RG) == 0:
        return np.zeros(0)
    grid = np.arange(T_lo, 0.0 + 1e-9, 1.0)
    Rg, _, _ = reference_state(TG, grid)
    d2 = ((RG[:, None, :] - Rg[None, :, :]) ** 2).sum(axis=2)
    T = grid[np.argmin(d2, axis=1)]
    for _ in range(6):  # Newton on g(T) = (RRG(T) - RG) . VRG(T) = 0
        Rr, Vr, Ar = reference_state(TG, T)
        D = Rr - RG
        g = (D * Vr).sum(axis=1)
        gp = (Vr * Vr).sum(axis=1) + (D * Ar).sum(axis=1)
        step = np.where(gp > 0.0, g / np.where(gp > 0.0, gp, 1.0), 0.0)
        T = np.clip(T - np.clip(step, -5.0, 5.0), T_lo, 0.0)
    return T


def deviation_series(result, TG: np.ndarray, phase: int = 64) -> dict:
    """The P64 (``phase``) passes of a flight with their deviation from the reference quartic.

    Returns arrays: ``t`` (s from ignition), ``T`` (onboard), ``dR``/``dV`` (n, 3) deviations at the
    onboard T (what the guidance equation feeds back), ``T_star`` and ``eR``/``eV`` (n, 3) at the
    nearest point of the reference path (independent of the T criterion), ``redesignated`` (bool).
    Relative to the current (redesignated) site: the reference is displaced with it.
    """
    g = result.info.get("guidance_passes")
    if g is None:
        raise ValueError("deviation_series: the flight has no guidance-pass log (fly with guidance_log=True)")
    ph = np.asarray(g["phase"], float)
    sel = ph == phase
    t = np.asarray(g["t"], float)[sel]
    T = np.asarray(g["T_s"], float)[sel]
    RG = np.column_stack([np.asarray(g[f"RG_{a}_m"], float)[sel] for a in "XYZ"])
    VG = np.column_stack([np.asarray(g[f"VG_{a}_mps"], float)[sel] for a in "XYZ"])
    dR = np.column_stack([np.asarray(g[f"dR_{a}_m"], float)[sel] for a in "XYZ"])
    dV = np.column_stack([np.asarray(g[f"dV_{a}_mps"], float)[sel] for a in "XYZ"])
    T_lo = min(-300.0, 1.5 * float(np.nanmin(T)) if len(T) else -300.0)
    Ts = closest_reference_time(TG, RG, T_lo)
    Rr, Vr, _ = reference_state(TG, Ts) if len(Ts) else (np.zeros((0, 3)),) * 3
    return {"t": t, "T": T, "dR": dR, "dV": dV, "T_star": Ts, "eR": RG - Rr, "eV": VG - Vr,
            "redesignated": np.asarray(g["redesignated"], float)[sel] > 0.5}


def excess_over(series: dict, base: dict, key: str) -> tuple[np.ndarray, np.ndarray]:
    """(t, |series[key] - base[key]|) at the pass times both flights share (same 2-s grid): the
    deviation a redesignation added to what the unredesignated flight of the variant already had."""
    tb = np.round(base["t"], 6)
    idx = {v: i for i, v in enumerate(tb)}
    rows = [(i, idx[v]) for i, v in enumerate(np.round(series["t"], 6)) if v in idx]
    if not rows:
        return np.zeros(0), np.zeros(0)
    i_s = np.array([r[0] for r in rows])
    i_b = np.array([r[1] for r in rows])
    d = series[key][i_s] - base[key][i_b]
    return series["t"][i_s], np.sqrt((d * d).sum(axis=1))


def decay_time(t: np.ndarray, mag: np.ndarray, t0: float, floor: float = 0.0,
               peak_window: float = 10.0) -> tuple[float, float]:
    """The 1/e time of a deviation that appears at ``t0``: (tau, peak).

    ``peak`` is the largest ``mag`` within ``peak_window`` s from t0 (the deviation may appear or
    grow over the first passes: a crossrange redesignation shows in VG only once the guidance frame
    has been re-erected toward the new site, one pass later); ``tau`` is the time from that peak
    until ``mag`` first falls to peak/e (log-linear interpolation between passes). tau is NaN when
    the peak is not above ``floor`` or when the deviation never falls that far in the samples
    (e.g. before the phase ends)."""
    t = np.asarray(t, float)
    mag = np.asarray(mag, float)
    k0 = int(np.searchsorted(t, t0 - 1e-6))
    if k0 >= len(t):
        return math.nan, math.nan
    win = np.flatnonzero((t >= t[k0]) & (t <= t[k0] + peak_window) & np.isfinite(mag))
    if len(win) == 0:
        return math.nan, math.nan
    kp = int(win[np.argmax(mag[win])])
    a0 = float(mag[kp])
    if a0 <= floor:
        return math.nan, a0
    goal = a0 / math.e
    for k in range(kp + 1, len(t)):
        if mag[k] <= goal:
            m1, m2 = mag[k - 1], mag[k]
            if m2 > 0.0 and m1 > 0.0 and m1 != m2:
                f = (math.log(m1) - math.log(goal)) / (math.log(m1) - math.log(m2))
            else:
                f = (m1 - goal) / (m1 - m2) if m1 != m2 else 1.0
            return float(t[k - 1] + f * (t[k] - t[k - 1]) - t[kp]), a0
    return math.nan, a0


def gains_label(KR: float, KV: float) -> str:
    pt, z = period_damping_from_gains(KR, KV)
    return f"K_R = {KR:.2f}, K_V = {KV:.2f} (P/T = {pt:.3f}, zeta = {z:.3f})"


# ---------------------------------------------------------------------------------------------
# text tables
# ---------------------------------------------------------------------------------------------

TEXT_WIDTH = 100  # columns: study tables are split into blocks no wider than this


def number_text(x, decimals: int) -> str:
    """A table cell: fixed decimals, 'n/a' for NaN/None/infinite, never '-0.0'."""
    try:
        xf = float(x)
    except (TypeError, ValueError):
        return str(x)
    if not math.isfinite(xf):
        return "n/a"
    text = f"{xf:.{decimals}f}"
    return text[1:] if text.startswith("-") and not text.strip("-0.") else text


def text_table(df, decimals: int, keys: int = 1, width: int = TEXT_WIDTH) -> str:
    """``df`` as aligned text: numbers by :func:`number_text`, and, where the table is wider than
    ``width``, split into blocks of columns, each repeating the first ``keys`` columns."""
    cells = {c: [number_text(v, decimals) if isinstance(v, (float, np.floating)) else
                 ("n/a" if v is None else str(v)) for v in df[c]] for c in df.columns}

    def render(block):
        w = {c: max([len(str(c))] + [len(v) for v in cells[c]]) for c in block}
        lines = ["  ".join(str(c).rjust(w[c]) for c in block)]
        for i in range(len(df)):
            lines.append("  ".join(cells[c][i].rjust(w[c]) for c in block))
        return lines

    head, rest = list(df.columns[:keys]), list(df.columns[keys:])
    blocks, cur = [], []
    for c in rest:
        if cur and max(len(line) for line in render(head + cur + [c])) > width:
            blocks.append(cur)
            cur = []
        cur.append(c)
    blocks.append(cur)
    return "\n\n".join("\n".join(render(head + b)) for b in blocks)
