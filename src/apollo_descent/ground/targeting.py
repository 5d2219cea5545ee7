"""R-695 Figure 22: the braking-phase targeting routine, iterating with the descent simulation in
the loop, and the whole ground targeting program (Fig 21 approach targets + Fig 22 braking targets
+ the ignition inputs RBRIG, VBRIG and the correction coefficients K_X, K_Y, K_V).

Equations, sources and confidence: docs/equations.md#fig-22 (Eqs 22.1-22.18) and #check-targeting (the
iteration checked in closed loop). Guidance-frame components (X up, Z downrange) throughout; the
P63 terminus is ``TBRF`` (target-referenced, negative) and the P64 initial state ``XAPIG``.

The simulation in the loop is the package's closed loop (ignition algorithm, P63/P64 with THROT and
ATT on the DECA/DPS model, P66 to touchdown) with perfect navigation; the ground program never sees
anything but what a flight returns (the state on the LGC's passes), as the targeting engineers did.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..tomlfiles import parse_table
from ..units import F_RATED, MU_MOON
from .targeting_approach import ApproachConstraints, approach_targets, phi, sweep_approach


def achieved_jerk_snap(T, RTG, VTG, ATG, RG, VG):
    """Eq 9 (the same relation the onboard code uses), in plain numpy for the ground program."""
    RTG, VTG, ATG, RG, VG = (np.asarray(x, float) for x in (RTG, VTG, ATG, RG, VG))
    J = -24.0 / T**3 * RTG - 18.0 / T**2 * VTG - 6.0 / T * ATG + 24.0 / T**3 * RG - 6.0 / T**2 * VG
    S = 72.0 / T**4 * RTG + 48.0 / T**3 * VTG + 12.0 / T**2 * ATG - 72.0 / T**4 * RG + 24.0 / T**3 * VG
    return J, S


@dataclass
class BrakingConstraints:
    """Inputs of Figure 22 (SI). Defaults are R-695's typical set (docs/equations.md#fig-22)."""

    TBRF: float = -60.0  # s, braking terminus (target-referenced)
    theta_PBRF: float = math.radians(60.0)  # terminal pitch from vertical, ~60 deg for minimum propellant
    FBRF_pct: float = 57.0  # % of rated, terminal thrust
    MBRF0: float = 8500.0  # kg, first estimate of the terminal mass
    KJ: float = 1.2  # jerk coefficient
    throttle_duration: float = 120.0  # s of throttling before TBRF: TTHROT = TBRF - this
    KTH: float = 220.0  # m/s, ignition-range correction per second of recovery error (22.8)
    VEX: float = 2955.9  # m/s
    tol: float = 3e-3  # e1-e3 (22.15-22.17)
    time_tol: float = 1.0  # s, |TTHROTA - TTHROT| with the interpolated TTHROTA
    max_sims: int = 12

    @classmethod
    def from_dict(cls, d) -> BrakingConstraints:
        """From a [braking] table: numbers in SI (angles in radians) or strings with units."""
        fields = {"TBRF": "time", "terminal_pitch": "angle", "terminal_thrust_pct": "float",
                  "initial_mass_estimate": "mass", "KJ": "float", "throttle_duration": "time",
                  "KTH": "speed", "exhaust_velocity": "speed", "tolerance": "float", "max_simulations": "int"}
        names = {"terminal_pitch": "theta_PBRF", "terminal_thrust_pct": "FBRF_pct", "initial_mass_estimate": "MBRF0",
                 "exhaust_velocity": "VEX", "tolerance": "tol", "max_simulations": "max_sims"}
        kw = parse_table(d, fields, "braking", names)
        b = cls(**kw)
        b.check()
        return b

    @property
    def TTHROT(self) -> float:
        return self.TBRF - self.throttle_duration

    @property
    def FBRF(self) -> float:
        return self.FBRF_pct / 100.0 * F_RATED

    def check(self) -> None:
        def bad(name, value, allowed):
            raise InputError(f"braking.{name}: {value!r} is out of range; allowed: {allowed}")

        if not -200.0 < self.TBRF < 0.0:
            bad("TBRF", self.TBRF, "-200 to 0 s (target-referenced, before the target point)")
        if not math.radians(20.0) <= self.theta_PBRF <= math.radians(85.0):
            bad("terminal_pitch", math.degrees(self.theta_PBRF), "20-85 deg from vertical")
        if not 11.0 < self.FBRF_pct < 65.0:
            bad("terminal_thrust_pct", self.FBRF_pct, "inside the permitted throttle region, 11-65 %")
        if not 3000.0 < self.MBRF0 < 15000.0:
            bad("initial_mass_estimate", self.MBRF0, "3 000-15 000 kg")
        if not 0.5 <= self.KJ <= 2.0:
            bad("KJ", self.KJ, "0.5-2")
        if not 20.0 <= self.throttle_duration <= 400.0:
            bad("throttle_duration", self.throttle_duration, "20-400 s")
        if not 0.0 < self.KTH <= 10000.0:
            bad("KTH", self.KTH, "0-10 000 m/s per s")
        if not 1500.0 < self.VEX < 4000.0:
            bad("exhaust_velocity", self.VEX, "1500-4000 m/s")
        if not 0.0 < self.tol <= 0.1:
            bad("tolerance", self.tol, "0-0.1")
        if not 1 <= self.max_sims <= 100:
            bad("max_simulations", self.max_sims, "1-100")


# ---------------------------------------------------------------------------------------------
# Figure 22
# ---------------------------------------------------------------------------------------------


def braking_design(XAPIG, b: BrakingConstraints, MBRF, JBRFG_X, SBRFG, GM):
    """Eqs 22.1-22.7: the design terminal state XBRFG at TBRF and the targets XBRTG = Phi(-TBRF) XBRFG.

    Returns (XBRFG, XBRTG), each (5, 3): rows R, V, A, J, S.
    """
    XBRFG = np.zeros((5, 3))
    # (22.1) terminal position and velocity = P64 initial state
    XBRFG[0] = XAPIG[0]
    XBRFG[1] = XAPIG[1]
    # (22.2) unit terminal thrust, up and backward. RECONSTRUCTED (form M)
    UNFBRFG = np.array([math.cos(b.theta_PBRF), 0.0, -math.sin(b.theta_PBRF)])
    # (22.3) terminal total acceleration = thrust + gravity. RECONSTRUCTED (form M)
    XBRFG[2] = b.FBRF / MBRF * UNFBRFG - np.array([GM, 0.0, 0.0])
    # (22.4) terminal mass-flow rate (negative). RECONSTRUCTED (form M)
    MDBRF = -b.FBRF / b.VEX
    # (22.5) jerk: X from the last simulation (0 at first), Z "essentially K F Mdot / M^2"
    XBRFG[3] = np.array([JBRFG_X, 0.0, b.KJ * b.FBRF * MDBRF / MBRF**2])
    # (22.6) snap from the last simulation (0 at first)
    XBRFG[4] = np.array([SBRFG[0], 0.0, SBRFG[2]])
    # (22.7) target state
    XBRTG = phi(0.0 - b.TBRF) @ XBRFG
    return XBRFG, XBRTG


@dataclass
class TargetingIteration:
    sim: int
    TTHROTA: float  # interpolated 57 % crossing, target-referenced
    RBRIG_Z: float
    e: tuple[float, float, float]
    dR_X: float  # P63 terminus (22.10) minus P64 start, altitude
    dV_X: float
    MBRF: float
    jerk_ratio: float  # |JBRTGA_Z / JBRTG_Z - 1|
    propellant_kg: float
    outcome: str


@dataclass
class TargetingResult:
    approach: object  # ApproachTargets
    TAPM: float
    TAPI: float
    XBRTG: np.ndarray
    XBRFG: np.ndarray
    MBRF: float
    ignition: dict
    constants_override: dict
    iterations: list[TargetingIteration]
    converged: bool
    flight: object = None  # the Result of the final flight
    coefficients: dict = field(default_factory=dict)  # K_X, K_Y, K_V fit details

    def scenario_tables(self) -> dict:
        """[targets], [ignition] and [constants_override] tables that ``fly`` accepts."""
        A = self.approach
        return {
            "targets": {
                "set": "custom",
                "braking_RTG": [float(v) for v in self.XBRTG[0]],
                "braking_VTG": [float(v) for v in self.XBRTG[1]],
                "braking_ATG": [float(v) for v in self.XBRTG[2]],
                "braking_JTG_Z": float(self.XBRTG[3, 2]),
                "approach_RTG": [float(v) for v in A.XAPTG[0]],
                "approach_VTG": [float(v) for v in A.XAPTG[1]],
                "approach_ATG": [float(v) for v in A.XAPTG[2]],
                "approach_JTG_Z": float(A.XAPTG[3, 2]),
                # the full reference quartics (jerk and snap), for the implicit guidance option
                "braking_JTG": [float(v) for v in self.XBRTG[3]],
                "braking_STG": [float(v) for v in self.XBRTG[4]],
                "approach_JTG": [float(v) for v in A.XAPTG[3]],
                "approach_STG": [float(v) for v in A.XAPTG[4]],
            },
            "ignition": {k: float(v) for k, v in self.ignition.items()},
            "constants_override": {k: float(v) for k, v in self.constants_override.items()},
        }


def braking_targeting(simulate, approach, TAPI: float, b: BrakingConstraints, ignition0: dict,
                      GM: float, TAPF: float, progress=None):
    """Figure 22 iterated with the descent simulation ``simulate(tables, extra=None) -> Result``
    (the caller supplies it: the ground program never touches the simulated world itself).
    Returns (XBRFG, XBRTG, MBRF, ignition, constants_override, iterations, converged, last Result)."""
    b.check()
    XAPIG = approach.XAPIG
    MBRF = b.MBRF0
    JBRFG_X = 0.0
    SBRFG = np.zeros(3)
    ign = dict(ignition0)
    # LGC phase constants from the targets (docs/equations.md#sequencing): the last pass of a phase falls within 2 s
    # before its terminus
    const = {"TENDBRAK": 2.0 - b.TBRF, "DELTTFAP": TAPI - b.TBRF, "TENDAPPR": 2.0 - TAPF}
    iterations: list[TargetingIteration] = []
    converged = False
    r = None
    XBRFG = XBRTG = None
    for sim in range(1, b.max_sims + 1):
        # (22.1)-(22.7)
        XBRFG, XBRTG = braking_design(XAPIG, b, MBRF, JBRFG_X, SBRFG, GM)
        tables = _tables(XBRTG, approach, ign, const)
        # simulate the whole descent with these targets
        r = simulate(tables)
        last = r.info["last_p63_pass"]
        T, RG, VG, MA = last["T"], np.array(last["RG"]), np.array(last["VG"]), last["mass_est"]
        TTHROTA = r.info["T_at_throttle_recovery_interpolated"]
        if not (np.isfinite(T) and np.isfinite(TTHROTA)):
            raise InputError(
                "targeting: the simulated descent never recovered throttle control or never reached the "
                "braking terminus with these constraints (thrust or mass infeasible); check terminal pitch, "
                "thrust and the approach constraints")
        # (22.8) correct the ignition range: late recovery => ignite farther out
        ign["RBRIG_Z"] = ign["RBRIG_Z"] - b.KTH * (TTHROTA - b.TTHROT)
        # (22.9) jerk and snap achieved on the last braking pass
        JA, SA = achieved_jerk_snap(T, XBRTG[0], XBRTG[1], XBRTG[2], RG, VG)
        jerk_ratio = abs(JA[2] / XBRTG[3, 2] - 1.0)
        # (22.10) terminal state exactly at TBRF
        XTG_A = np.vstack([XBRTG[0], XBRTG[1], XBRTG[2], [JA[0], JA[1], XBRTG[3, 2]], SA])
        XBRFGA = phi(b.TBRF - 0.0) @ XTG_A
        # (22.11) terminal mass by the rocket equation from the last pass. RECONSTRUCTED (= 3P)
        MBRF_new = MA * math.exp((np.linalg.norm(XBRFGA[1]) - np.linalg.norm(VG)) / b.VEX)
        # (22.15)-(22.17) achieved vs design values of this iteration. RECONSTRUCTED (L/M)
        An = np.linalg.norm(XBRFG[2])
        e1 = abs(XBRFGA[2, 2] - XBRFG[2, 2]) / An
        e2 = abs(XBRFGA[2, 0] - XBRFG[2, 0]) / An
        e3 = abs(XBRFGA[1, 0] - XBRFG[1, 0]) / np.linalg.norm(XBRFG[1])
        it = TargetingIteration(sim, TTHROTA, ign["RBRIG_Z"], (e1, e2, e3), XBRFGA[0, 0] - XAPIG[0, 0],
                                XBRFGA[1, 0] - XAPIG[1, 0], MBRF, jerk_ratio, r.propellant_used_kg, r.outcome)
        iterations.append(it)
        if progress is not None:
            progress(it)
        if max(e1, e2, e3) < b.tol and abs(TTHROTA - b.TTHROT) < b.time_tol:
            converged = True
            # (22.18) ignition inputs from the converged simulation: the ignition algorithm's last pass
            ip = r.info["ignition_pass"]
            ign["RBRIG_X"] = ip["RG"][0]
            ign["VBRIG"] = float(np.linalg.norm(ip["VG"]))
            ign["RBRIG_Z"] = ip["RG"][2] - b.KTH * (TTHROTA - b.TTHROT)
            break
        # (22.11)-(22.14) the achieved values become the design values of the next iteration
        MBRF = MBRF_new
        # (22.12) is applied in braking_design from MBRF; (22.13) (22.14):
        JBRFG_X = XBRFGA[3, 0]
        SBRFG = np.array([XBRFGA[4, 0], 0.0, XBRFGA[4, 2]])
    return XBRFG, XBRTG, MBRF, ign, const, iterations, converged, r


def _tables(XBRTG, approach, ign, const):
    return {
        "targets": {
            "set": "custom",
            "braking_RTG": list(XBRTG[0]), "braking_VTG": list(XBRTG[1]), "braking_ATG": list(XBRTG[2]),
            "braking_JTG_Z": float(XBRTG[3, 2]),
            "approach_RTG": list(approach.XAPTG[0]), "approach_VTG": list(approach.XAPTG[1]),
            "approach_ATG": list(approach.XAPTG[2]), "approach_JTG_Z": float(approach.XAPTG[3, 2]),
        },
        "ignition": dict(ign),
        "constants_override": dict(const),
    }


def fit_ignition_coefficients(simulate, orbit: dict, tables, b: BrakingConstraints, dalt=1000.0, dapo=10e3,
                              dcross=5e3):
    """K_X, K_Y, K_V of Eq 11.11 by finite differences over simulated descents.

    R-695: "computed using a manual procedure based on descent simulations". RECONSTRUCTED
    procedure: with the corrections off (K = 0, ignition at RG_Z = RBRIG_Z), fly orbits dispersed in
    perilune altitude, apolune altitude and site crossrange; each run's throttle-recovery error dT
    says how much farther out it should have ignited, D = -KTH' dT, with KTH' = -dRBRIG_Z/dTTHROTA
    measured by two more runs. K_X, K_Y, K_V are the least-squares fit of
    D = K_X (RG_X - RBRIG_X) + K_Y RG_Y^2 + K_V (|VG| - VBRIG) over the dispersed runs.
    """
    ign = tables["ignition"]
    t0 = copy.deepcopy(tables)
    t0["ignition"] = dict(ign, K_X=0.0, K_Y=0.0, K_V=0.0)
    nominal = simulate(t0)
    T0 = nominal.info["T_at_throttle_recovery_interpolated"]
    # sensitivity of the recovery time to the ignition range
    dz = 1000.0
    tp = copy.deepcopy(t0)
    tp["ignition"]["RBRIG_Z"] = ign["RBRIG_Z"] - dz
    tm = copy.deepcopy(t0)
    tm["ignition"]["RBRIG_Z"] = ign["RBRIG_Z"] + dz
    Tp = simulate(tp).info["T_at_throttle_recovery_interpolated"]
    Tm = simulate(tm).info["T_at_throttle_recovery_interpolated"]
    dT_dZ = (Tm - Tp) / (2 * dz)  # s per metre of RBRIG_Z (positive: igniting nearer recovers later)
    peri, apo, cross0 = orbit["perilune_altitude"], orbit["apolune_altitude"], orbit["crossrange"]
    cases = [
        {"orbit": {"perilune_altitude": peri + dalt}}, {"orbit": {"perilune_altitude": peri - dalt}},
        {"orbit": {"apolune_altitude": apo + dapo}}, {"orbit": {"apolune_altitude": apo - dapo}},
        {"site": {"crossrange": cross0 + dcross}}, {"site": {"crossrange": cross0 - dcross}},
        {"orbit": {"perilune_altitude": peri + dalt, "apolune_altitude": apo + dapo}},
    ]
    rows, rhs = [], []
    for extra in cases:
        r = simulate(t0, extra)
        ip = r.info["ignition_pass"]
        RG, VG = np.array(ip["RG"]), np.array(ip["VG"])
        dT = r.info["T_at_throttle_recovery_interpolated"] - T0
        rows.append([RG[0] - ign["RBRIG_X"], RG[1] ** 2, np.linalg.norm(VG) - ign["VBRIG"]])
        # the RG_Z at GUIDTIME that would have given the nominal recovery time
        rhs.append(-dT / dT_dZ)
    A, y = np.array(rows), np.array(rhs)
    (KX, KY, KV), *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - A @ np.array([KX, KY, KV])
    return {"K_X": float(KX), "K_Y": float(KY), "K_V": float(KV), "dT_dRBRIG_Z_s_per_m": float(dT_dZ),
            "fit_residual_m": float(np.sqrt(np.mean(resid**2))), "runs": len(cases) + 3}


def run_targeting(simulate, orbit: dict, ac: ApproachConstraints, b: BrakingConstraints, TAPM=None, TAPI=None,
                  ignition0: dict | None = None, fit_coefficients: bool = True, progress=None) -> TargetingResult:
    """The whole ground targeting program: Fig 21 (closed form, sweep over TAPM, TAPI unless both
    are given), Fig 22 (iterated with the simulation), then K_X, K_Y, K_V, and a final flight.

    ``simulate(tables, extra=None) -> Result`` flies the descent with the given [targets],
    [ignition], [constants_override] tables (and scenario sections in ``extra``); ``orbit`` holds
    the nominal perilune_altitude, apolune_altitude, crossrange (m) and site_radius (m);
    ``ignition0`` the first guesses of RBRIG_X, RBRIG_Z, VBRIG, K_X, K_Y, K_V.
    """
    if (TAPM is None) != (TAPI is None):
        raise InputError("approach: give both TAPM and TAPI, or neither (then they are swept)")
    if TAPM is None:
        best, _table = sweep_approach(ac)
        TAPM, TAPI, approach = best[0], best[1], best[2]
    else:
        approach = approach_targets(ac, ac.TAPF, TAPM, TAPI)
    GM = MU_MOON / orbit["site_radius"] ** 2
    if ignition0 is None:
        raise InputError("targeting: first guesses of the ignition inputs are required")
    ign0 = dict(ignition0)
    XBRFG, XBRTG, MBRF, ign, const, iters, converged, r = braking_targeting(
        simulate, approach, TAPI, b, ign0, GM, ac.TAPF, progress)
    coeff = {}
    tables = _tables(XBRTG, approach, ign, const)
    if converged and fit_coefficients:
        coeff = fit_ignition_coefficients(simulate, orbit, tables, b)
        ign.update({k: coeff[k] for k in ("K_X", "K_Y", "K_V")})
        tables = _tables(XBRTG, approach, ign, const)
    final = simulate(tables) if converged else r
    return TargetingResult(approach=approach, TAPM=float(TAPM), TAPI=float(TAPI), XBRTG=XBRTG, XBRFG=XBRFG,
                           MBRF=MBRF, ignition=ign, constants_override=const, iterations=iters,
                           converged=converged, flight=final, coefficients=coeff)


def targets_toml(res: TargetingResult, header: str = "") -> str:
    """The converged targets as a TOML file that ``apollo-descent fly --targets`` reads."""
    t = res.scenario_tables()

    def val(v):
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(repr(float(x)) for x in v) + "]"
        return repr(float(v))

    lines = [f"# {ln}" if ln else "#" for ln in header.splitlines()]
    for sec in ("targets", "ignition", "constants_override"):
        lines += ["", f"[{sec}]"] + [f"{k} = {val(v)}" for k, v in t[sec].items()]
    it = res.iterations[-1]
    lines += ["", "[targeting]  # how they were obtained (informative; fly ignores it)",
              f"TAPM = {float(res.TAPM)!r}", f"TAPI = {float(res.TAPI)!r}", f"simulations = {len(res.iterations)}",
              f"converged = {'true' if res.converged else 'false'}", f"MBRF = {float(res.MBRF)!r}",
              f"TTHROTA = {float(it.TTHROTA)!r}", f"jerk_relative_difference = {float(it.jerk_ratio)!r}"]
    return "\n".join(lines) + "\n"
