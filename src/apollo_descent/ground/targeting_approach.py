"""Approach-phase (P64) targeting: R-695 Figure 21 and the ground program's (TAPM, TAPI) sweep.

R-695 section "Braking-phase and approach-phase targeting program", "Constraints" and
"Approach-phase Targeting"; docs/equations.md#quartic (quartic, Φ) and #fig-21 (Figure 21, Eqs 21.1-21.7,
the selection checked in closed loop).

The P64 constraint set (ten constraints in X and Z, Y planar) fixes the approach-phase quartic:

* four at the terminus TAPF: altitude RAPFG_X, altitude rate VAPFG_X, and the P66 compatibility
  constraints RAPFG_Z = AAPFG_Z τ², VAPFG_Z = -AAPFG_Z τ;
* four at the midpoint TAPM: RAPMG, VAPMG (altitude, altitude rate, on the approach path);
* two at the initial point TAPI: RAPIG (on the approach path, at the approach length).

``approach_targets`` is Figure 21 for given (TAPF, TAPM, TAPI); ``evaluate_case`` flies the
quartic open-loop (thrust along A + gravity, a-priori mass) to judge thrust and landing-point-
designator (LPD) visibility; ``sweep_approach`` runs the two-dimensional sweep and picks a case.

Ground program: plain numpy, SI inside (m, s, kg, rad); thrusts in percent of rated thrust, as
R-695 gives them. Frame: guidance frame G, site at the origin, X up, Z forward (downrange),
T target-referenced time (negative before the target point). Never imports ``world``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from apollo_descent.errors import InputError
from apollo_descent.tomlfiles import parse_table
from apollo_descent.units import DEG, F_RATED, MU_MOON

# ---- constants (ground-program defaults) ------------------------------------------------------
R_SITE = 1735418.0  # m, Apollo 11 landing-site radius [PAD11 RLS]
GM_SURFACE = MU_MOON / R_SITE**2  # m/s^2 = 1.62792, R-695 "GM ... valid at the lunar surface"
VEX_DPS = 2955.9  # m/s, DPS exhaust velocity [L099 DPSVEX 2955.89]

_COND_MAX = 1e13  # 2-norm condition number above which a 3x3 system counts as singular
_BLOCK = 1024  # cases per vectorized block in the sweep


# =================================================================================================
# Quartic state transition matrix (R-695 text after Eq 14; docs/equations.md#quartic)
# =================================================================================================
def phi(dt) -> np.ndarray:
    """Φ(T1, T0) of a quartic with Δ = T1 - T0: X(T1) = Φ(Δ) · X(T0), X rows R, V, A, J, S.

    Φ = e^{αΔ} = I + αΔ + α²Δ²/2 + α³Δ³/6 + α⁴Δ⁴/24 (the printed matrix is garbled in row 4; this
    is the only consistent form, docs/equations.md#quartic).
    """
    d = float(dt)
    d2 = d * d / 2.0
    d3 = d * d * d / 6.0
    d4 = d * d * d * d / 24.0
    return np.array([
        [1.0, d, d2, d3, d4],
        [0.0, 1.0, d, d2, d3],
        [0.0, 0.0, 1.0, d, d2],
        [0.0, 0.0, 0.0, 1.0, d],
        [0.0, 0.0, 0.0, 0.0, 1.0],
    ])


# =================================================================================================
# The P64 constraint set
# =================================================================================================
# field -> (dimension for parse_quantity, description of what is allowed)
_FIELDS = {
    "RAPFG_X": ("length", "terminal altitude, > 0"),
    "VAPFG_X": ("speed", "terminal altitude rate, <= 0"),
    "TAU": ("time", "P66 compatibility time constant, > 0"),
    "RAPMG_X": ("length", "midpoint altitude, above RAPFG_X and below the initial altitude"),
    "VAPMG_X": ("speed", "midpoint altitude rate, < 0"),
    "path_angle": ("angle", "approach path angle below horizontal, 0 < angle < 45 deg"),
    "approach_length": ("length", "approach ground range at TAPI, > 0"),
    "TAPF": ("time", "approach-phase terminal time, < 0"),
    "mass_P64": ("mass", "a-priori P64 initial mass, > 0"),
    "GM": ("acceleration", "lunar surface gravity, > 0"),
    "thrust_rated": ("force", "rated DPS thrust, > 0"),
    "VEX": ("speed", "exhaust velocity, > 0"),
    "thrust_min_pct": ("percent", "minimum permitted thrust, 0 <= min < max"),
    "thrust_max_pct": ("percent", "maximum permitted thrust, min < max <= 100"),
    "thrust_start_pct": ("percent", "desired P64 start thrust, within the permitted region"),
    "thrust_start_tol_pct": ("percent", "start-thrust tolerance, > 0"),
    "LPD_limit": ("angle", "LPD visibility limit, 0 < limit < 180 deg"),
    "visibility_lead": ("time", "desired end of visibility before TAPF, >= 0 s"),
}


@dataclass(frozen=True)
class ApproachConstraints:
    """The P64 constraint set and the selection criteria of the sweep (R-695 "Constraints").

    Defaults are R-695's typical values. Midpoint and initial points lie on the approach path
    depressed ``path_angle`` below horizontal through the site:
    RAPMG = (RAPMG_X, 0, -RAPMG_X/tan γ), VAPMG = (VAPMG_X, 0, -VAPMG_X/tan γ),
    RAPIG = (approach_length·tan γ, 0, -approach_length) (7.5 km read as ground range, docs/equations.md#fig-21).
    """

    RAPFG_X: float = 30.0  # m, terminal altitude
    VAPFG_X: float = -1.0  # m/s, terminal altitude rate
    TAU: float = 8.0  # s, effective P66 horizontal time constant (compatibility)
    RAPMG_X: float = 150.0  # m, midpoint altitude
    VAPMG_X: float = -5.0  # m/s, midpoint altitude rate
    path_angle: float = 16.0 * DEG  # rad, approach path below horizontal
    approach_length: float = 7500.0  # m, ground range of the P64 initial point
    TAPF: float = -10.0  # s, approach-phase terminal time
    mass_P64: float = 8700.0  # kg, a-priori P64 initial mass
    GM: float = GM_SURFACE  # m/s^2, = MU/r_site^2 = 1.6279
    thrust_rated: float = F_RATED  # N, 46 706
    VEX: float = VEX_DPS  # m/s
    thrust_min_pct: float = 11.0  # % of rated, permitted region
    thrust_max_pct: float = 65.0
    thrust_start_pct: float = 57.0  # % desired at P64 start
    thrust_start_tol_pct: float = 1.0  # ± % accepted around it by the sweep
    LPD_limit: float = 65.0 * DEG  # rad, site visible while the LPD angle is below this
    visibility_lead: float = 5.0  # s, visibility should end about this long before TAPF

    def __post_init__(self):
        for name in _FIELDS:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise InputError(f"approach.{name}: {v!r} is not a number; allowed: {_FIELDS[name][1]}")
            if not math.isfinite(float(v)):
                raise InputError(f"approach.{name}: {v!r} is not finite; allowed: {_FIELDS[name][1]}")
            object.__setattr__(self, name, float(v))

        def bad(name, why=None):
            v = getattr(self, name)
            shown = f"{v!r}"
            if _FIELDS[name][0] == "angle":
                shown = f"{v!r} rad ({v / DEG:.6g} deg)"
            raise InputError(f"approach.{name}: {shown} {why or 'is not allowed'}; allowed: {_FIELDS[name][1]}")

        positive = ("RAPFG_X", "TAU", "approach_length", "mass_P64", "GM", "thrust_rated", "VEX",
                    "thrust_start_tol_pct")
        for name in positive:
            if getattr(self, name) <= 0.0:
                bad(name)
        if self.VAPFG_X > 0.0:
            bad("VAPFG_X")
        if self.VAPMG_X >= 0.0:
            bad("VAPMG_X")
        if self.TAPF >= 0.0:
            bad("TAPF", "is not before the target point (T = 0)")
        if not (0.0 < self.path_angle < 45.0 * DEG):
            bad("path_angle", "is outside (0, 45) deg (plain numbers are radians; write e.g. '16 deg')")
        if not (0.0 < self.LPD_limit < math.pi):
            bad("LPD_limit", "is outside (0, 180) deg (plain numbers are radians; write e.g. '65 deg')")
        if self.visibility_lead < 0.0:
            bad("visibility_lead")
        if self.RAPMG_X <= self.RAPFG_X:
            bad("RAPMG_X", f"is not above the terminal altitude RAPFG_X = {self.RAPFG_X!r} m")
        RAPIG_X = self.approach_length * math.tan(self.path_angle)
        if self.RAPMG_X >= RAPIG_X:
            bad("RAPMG_X", f"is not below the initial altitude RAPIG_X = {RAPIG_X:.6g} m "
                           "(midpoint must lie between initial and terminal points)")
        if not (0.0 <= self.thrust_min_pct < self.thrust_max_pct):
            bad("thrust_min_pct")
        if self.thrust_max_pct > 100.0:
            bad("thrust_max_pct")
        if not (self.thrust_min_pct < self.thrust_start_pct < self.thrust_max_pct):
            bad("thrust_start_pct", f"is outside the permitted region ({self.thrust_min_pct!r}, "
                                    f"{self.thrust_max_pct!r}) %")

    # ---- derived constraint vectors (guidance frame, Y = 0) ------------------------------------
    @property
    def RAPMG(self) -> np.ndarray:
        """Midpoint position on the approach path, m."""
        return np.array([self.RAPMG_X, 0.0, -self.RAPMG_X / math.tan(self.path_angle)])

    @property
    def VAPMG(self) -> np.ndarray:
        """Midpoint velocity along the approach path, m/s."""
        return np.array([self.VAPMG_X, 0.0, -self.VAPMG_X / math.tan(self.path_angle)])

    @property
    def RAPIG(self) -> np.ndarray:
        """P64 initial position on the approach path at the approach ground range, m."""
        return np.array([self.approach_length * math.tan(self.path_angle), 0.0, -self.approach_length])

    @classmethod
    def from_dict(cls, d) -> ApproachConstraints:
        """Build from a mapping of field -> SI number or unit string ("150 m", "16 deg", "57 %").

        Plain numbers are SI (angles in radians); the ``*_pct`` fields take plain numbers in percent
        of rated thrust, or strings with a ``%`` unit. Unknown keys and bad values raise
        ``InputError`` with a one-line message naming the field.
        """
        return cls(**parse_table(d, {k: dim for k, (dim, _) in _FIELDS.items()}, "approach",
                                 allowed={k: a for k, (_, a) in _FIELDS.items()}))


# =================================================================================================
# Figure 21: Approach-phase Targeting Routine
# =================================================================================================
@dataclass(frozen=True)
class ApproachTargets:
    """Output of Figure 21. State arrays are 5x3, rows R, V, A, J, S (guidance frame)."""

    TAPF: float
    TAPM: float
    TAPI: float
    XAPFG: np.ndarray  # terminal state at TAPF
    XAPTG: np.ndarray  # target state at T = 0: RAPTG, VAPTG, AAPTG, JAPTG, SAPTG
    XAPIG: np.ndarray  # P64 initial state at TAPI

    @property
    def RTG(self) -> np.ndarray:
        """RAPTG, m (to the LGC)."""
        return self.XAPTG[0].copy()

    @property
    def VTG(self) -> np.ndarray:
        """VAPTG, m/s (to the LGC)."""
        return self.XAPTG[1].copy()

    @property
    def ATG(self) -> np.ndarray:
        """AAPTG, m/s^2 (to the LGC)."""
        return self.XAPTG[2].copy()

    @property
    def JTG_Z(self) -> float:
        """JAPTG_Z, m/s^3 (to the LGC; only the Z jerk is used on board)."""
        return float(self.XAPTG[3, 2])

    def state(self, T) -> np.ndarray:
        """The 5x3 state on the approach-phase quartic at target-referenced time T."""
        return phi(T) @ self.XAPTG


def _check_times(TAPF, TAPM, TAPI):
    TAPF, TAPM, TAPI = (float(x) for x in (TAPF, TAPM, TAPI))
    if not all(math.isfinite(x) for x in (TAPF, TAPM, TAPI)):
        raise InputError(f"approach times: (TAPI, TAPM, TAPF) = ({TAPI!r}, {TAPM!r}, {TAPF!r}) s are not all "
                         "finite; allowed: TAPI < TAPM < TAPF < 0")
    if not (TAPI < TAPM < TAPF < 0.0):
        raise InputError(f"approach times: (TAPI, TAPM, TAPF) = ({TAPI!r}, {TAPM!r}, {TAPF!r}) s are not ordered; "
                         "allowed: TAPI < TAPM < TAPF < 0")
    return TAPF, TAPM, TAPI


def _solve3(M, b, axis, times):
    if np.linalg.cond(M) > _COND_MAX:
        TAPF, TAPM, TAPI = times
        raise InputError(f"approach times: (TAPI, TAPM, TAPF) = ({TAPI!r}, {TAPM!r}, {TAPF!r}) s make the {axis}-axis "
                         "system of Eq 21 singular; allowed: distinct, well separated TAPI < TAPM < TAPF < 0")
    return np.linalg.solve(M, b)


def approach_targets(c: ApproachConstraints, TAPF, TAPM, TAPI) -> ApproachTargets:
    """Approach-phase Targeting Routine (R-695 Fig 21, Eqs 21.1-21.7).

    Given the constraint set ``c`` and the terminal, midpoint and initial target-referenced times,
    returns the terminal state XAPFG, the targets XAPTG (at T = 0) and the P64 initial state XAPIG.
    """
    TAPF, TAPM, TAPI = _check_times(TAPF, TAPM, TAPI)
    tau = c.TAU
    RAPMG, VAPMG, RAPIG = c.RAPMG, c.VAPMG, c.RAPIG
    RAPFG_X, VAPFG_X = c.RAPFG_X, c.VAPFG_X

    # (21.1) midpoint and initial terminus-referenced times
    TMF = TAPM - TAPF
    TIF = TAPI - TAPF

    # (21.2) X axis: Eq 14 with RAPFG_X, VAPFG_X known, solved for AAPFG_X, JAPFG_X, SAPFG_X
    # form of 21.2 read off the printed Eq 14 (docs/equations.md#fig-21: high, layout ours)
    MX = np.array([
        [TMF**2 / 2.0, TMF**3 / 6.0, TMF**4 / 24.0],
        [TMF, TMF**2 / 2.0, TMF**3 / 6.0],
        [TIF**2 / 2.0, TIF**3 / 6.0, TIF**4 / 24.0],
    ])
    bX = np.array([
        RAPMG[0] - RAPFG_X - VAPFG_X * TMF,
        VAPMG[0] - VAPFG_X,
        RAPIG[0] - RAPFG_X - VAPFG_X * TIF,
    ])
    AAPFG_X, JAPFG_X, SAPFG_X = _solve3(MX, bX, "X", (TAPF, TAPM, TAPI))

    # (21.3) Y axis: position and all derivatives zero (planar nominal trajectory)

    # (21.4) Z axis: Eq 14 with RAPFG_Z = AAPFG_Z τ², VAPFG_Z = -AAPFG_Z τ substituted
    # RECONSTRUCTED: form of 21.4 derived from the text (docs/equations.md#fig-21; medium, agrees with a third party)
    MZ = np.array([
        [tau**2 - tau * TMF + TMF**2 / 2.0, TMF**3 / 6.0, TMF**4 / 24.0],
        [TMF - tau, TMF**2 / 2.0, TMF**3 / 6.0],
        [tau**2 - tau * TIF + TIF**2 / 2.0, TIF**3 / 6.0, TIF**4 / 24.0],
    ])
    bZ = np.array([RAPMG[2], VAPMG[2], RAPIG[2]])
    AAPFG_Z, JAPFG_Z, SAPFG_Z = _solve3(MZ, bZ, "Z", (TAPF, TAPM, TAPI))
    # (21.5)
    RAPFG_Z = AAPFG_Z * tau**2
    # (21.6)
    VAPFG_Z = -AAPFG_Z * tau

    # (21.7) terminal state, targets (T = 0) and P64 initial state
    XAPFG = np.array([
        [RAPFG_X, 0.0, RAPFG_Z],
        [VAPFG_X, 0.0, VAPFG_Z],
        [AAPFG_X, 0.0, AAPFG_Z],
        [JAPFG_X, 0.0, JAPFG_Z],
        [SAPFG_X, 0.0, SAPFG_Z],
    ])
    XAPTG = phi(0.0 - TAPF) @ XAPFG
    XAPIG = phi(TAPI - 0.0) @ XAPTG
    return ApproachTargets(TAPF=TAPF, TAPM=TAPM, TAPI=TAPI, XAPFG=XAPFG, XAPTG=XAPTG, XAPIG=XAPIG)


# =================================================================================================
# Selection: thrust and visibility along the quartic (docs/equations.md#fig-21, the selection checked in closed loop)
# =================================================================================================
@dataclass(frozen=True)
class CaseEvaluation:
    """Thrust and LPD visibility along one approach-phase quartic, from TAPI to TAPF.

    Angles in radians (``*_deg`` properties for display), thrust in percent of rated thrust.
    ``T_visibility_end`` is the last T at which the LPD angle is below the limit, with the
    crossing located to 1e-6 s between samples (TAPF if the site is visible at TAPF, NaN if it is
    never visible).
    """

    TAPF: float
    TAPM: float
    TAPI: float
    thrust_start_pct: float
    thrust_min_pct: float
    thrust_max_pct: float
    thrust_end_pct: float
    pitch_start: float  # rad, thrust pitch from local vertical at TAPI, atan2(-AF_Z, AF_X)
    LPD_start: float  # rad
    LPD_min: float  # rad
    T_visibility_end: float  # s
    thrust_ok: bool  # thrust within the permitted region throughout
    visibility_ok: bool  # LPD below the limit from TAPI without a break until T_visibility_end
    acceptable: bool
    reason: str  # "" when acceptable, else why not
    T: np.ndarray = field(repr=False)  # s, sample times
    thrust_pct: np.ndarray = field(repr=False)
    LPD: np.ndarray = field(repr=False)  # rad
    pitch: np.ndarray = field(repr=False)  # rad
    mass: np.ndarray = field(repr=False)  # kg

    @property
    def pitch_start_deg(self) -> float:
        return self.pitch_start / DEG

    @property
    def LPD_start_deg(self) -> float:
        return self.LPD_start / DEG

    @property
    def LPD_min_deg(self) -> float:
        return self.LPD_min / DEG


def _sample_times(TAPI, TAPF, dt):
    """Sample grid TAPI, TAPI + dt, ..., ending exactly at TAPF; shape (N, K), padded with TAPF."""
    TAPI = np.atleast_1d(np.asarray(TAPI, dtype=float))
    n = np.ceil((TAPF - TAPI) / dt - 1e-9).astype(int) + 1
    k = np.arange(int(n.max()))
    T = TAPI[:, None] + k[None, :] * dt
    return np.minimum(T, TAPF)


def _quartic(XT, T, order, axis):
    """Component ``axis`` of row ``order`` (0 = R, 2 = A) of Φ(T)·XT, vectorized: XT (N, 5, 3), T (N, K)."""
    x = [XT[:, i, axis][:, None] for i in range(5)]
    if order == 0:
        return x[0] + T * (x[1] + T * (x[2] / 2.0 + T * (x[3] / 6.0 + T * (x[4] / 24.0))))
    return x[2] + T * (x[3] + T * (x[4] / 2.0))


def _lpd_pitch(XT, T, GM):
    """LPD angle arccos(LOSP·ZB), pitch from vertical and |AF| on the planar quartic at T (N, K).

    Thrust along AF = A + (GM, 0, 0). Y components are zero by (21.3) and are left out.
    """
    RX = _quartic(XT, T, 0, 0)
    RZ = _quartic(XT, T, 0, 2)
    AFX = _quartic(XT, T, 2, 0) + GM
    AFZ = _quartic(XT, T, 2, 2)
    AFN = np.sqrt(AFX * AFX + AFZ * AFZ)
    # ZB in the trajectory (X-Z) plane, perpendicular to AF, pointing forward (toward +Z)
    ZBX = -AFZ / AFN
    ZBZ = AFX / AFN
    # LOSP = unit(-R), the site being at the origin of the guidance frame
    RN = np.sqrt(RX * RX + RZ * RZ)
    cosLPD = -(RX * ZBX + RZ * ZBZ) / RN
    LPD = np.arccos(np.clip(cosLPD, -1.0, 1.0))
    pitch = np.arctan2(-AFZ, AFX)
    return LPD, pitch, AFN


def _evaluate_batch(c, XT, TAPI, TAPF, dt):
    """Vectorized core of evaluate_case for N cases sharing TAPF. Returns a dict of arrays."""
    T = _sample_times(TAPI, TAPF, dt)
    LPD, pitch, AFN = _lpd_pitch(XT, T, c.GM)
    # mass by the rocket equation, dm/dt = -m|AF|/VEX, trapezoidal ∫|AF| dt (padding adds nothing)
    dT = np.diff(T, axis=1)
    dv = np.concatenate([np.zeros((T.shape[0], 1)), np.cumsum(0.5 * (AFN[:, 1:] + AFN[:, :-1]) * dT, axis=1)],
                        axis=1)
    mass = c.mass_P64 * np.exp(-dv / c.VEX)
    thrust_pct = 100.0 * mass * AFN / c.thrust_rated

    visible = LPD < c.LPD_limit
    # first sample at which the site is hidden (K if never)
    K = T.shape[1]
    hidden = ~visible
    first_hidden = np.where(hidden.any(axis=1), hidden.argmax(axis=1), K)
    # visible from start without a break until the last visible sample
    last_visible = np.where(visible.any(axis=1), K - 1 - visible[:, ::-1].argmax(axis=1), -1)
    visibility_ok = (first_hidden == K) | ((first_hidden > 0) & (last_visible == first_hidden - 1))

    # T_visibility_end: bisection for the crossing between the last visible and the next sample
    N = T.shape[0]
    rows = np.arange(N)
    T_end = np.full(N, np.nan)
    never = first_hidden == K
    T_end[last_visible == K - 1] = TAPF  # visible at TAPF (NaN stays where never visible)
    cross = (~never) & (last_visible >= 0) & (last_visible < K - 1)
    if cross.any():
        idx = rows[cross]
        lo = T[idx, last_visible[idx]]
        hi = T[idx, last_visible[idx] + 1]
        XTc = XT[idx]
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            L, _, _ = _lpd_pitch(XTc, mid[:, None], c.GM)
            vis = L[:, 0] < c.LPD_limit
            lo = np.where(vis, mid, lo)
            hi = np.where(vis, hi, mid)
            if np.all(hi - lo < 1e-7):
                break
        T_end[idx] = lo
    thrust_min = thrust_pct.min(axis=1)
    thrust_max = thrust_pct.max(axis=1)
    thrust_ok = (thrust_min >= c.thrust_min_pct) & (thrust_max <= c.thrust_max_pct)
    return dict(T=T, thrust_pct=thrust_pct, LPD=LPD, pitch=pitch, mass=mass,
                thrust_start=thrust_pct[:, 0], thrust_min=thrust_min, thrust_max=thrust_max,
                thrust_end=thrust_pct[:, -1], pitch_start=pitch[:, 0], LPD_start=LPD[:, 0],
                LPD_min=LPD.min(axis=1), T_visibility_end=T_end, thrust_ok=thrust_ok,
                visibility_ok=visibility_ok)


def _reason(c, b, i):
    why = []
    if not b["thrust_ok"][i]:
        why.append(f"thrust {b['thrust_min'][i]:.1f}-{b['thrust_max'][i]:.1f} % leaves "
                   f"{c.thrust_min_pct:g}-{c.thrust_max_pct:g} %")
    if b["LPD_start"][i] >= c.LPD_limit:
        why.append(f"LPD angle {b['LPD_start'][i] / DEG:.1f} deg at start is not below {c.LPD_limit / DEG:g} deg")
    elif not b["visibility_ok"][i]:
        why.append("site hidden and visible again before the end (visibility broken)")
    return "; ".join(why)


def evaluate_case(c: ApproachConstraints, targets: ApproachTargets, TAPI=None, dt: float = 1.0) -> CaseEvaluation:
    """Thrust and LPD visibility along the quartic from TAPI to TAPF (docs/equations.md#fig-21, selection).

    Thrust along AF = A + (GM, 0, 0); mass by the rocket equation from ``c.mass_P64`` at TAPI;
    body ZB in the trajectory plane perpendicular to AF, forward; LPD angle = arccos(LOSP·ZB),
    LOSP = unit(-R). Samples every ``dt`` s and at TAPF. Acceptable: thrust within
    [thrust_min_pct, thrust_max_pct] at every sample and LPD < LPD_limit from TAPI without a
    break until visibility is lost (or until TAPF). The start-thrust window is the sweep's choice,
    not part of acceptability.
    """
    if TAPI is None:
        TAPI = targets.TAPI
    TAPI = float(TAPI)
    if not (dt > 0.0 and math.isfinite(dt)):
        raise InputError(f"evaluate_case.dt: {dt!r} is not allowed; allowed: a finite step > 0 s")
    if not (TAPI < targets.TAPF):
        raise InputError(f"evaluate_case.TAPI: {TAPI!r} s is not before TAPF = {targets.TAPF!r} s; "
                         "allowed: TAPI < TAPF")
    b = _evaluate_batch(c, targets.XAPTG[None], np.array([TAPI]), targets.TAPF, dt)
    n = int(np.searchsorted(b["T"][0], targets.TAPF) + 1)  # drop padding (none for one case)
    acceptable = bool(b["thrust_ok"][0] and b["visibility_ok"][0])
    return CaseEvaluation(
        TAPF=targets.TAPF, TAPM=targets.TAPM, TAPI=TAPI,
        thrust_start_pct=float(b["thrust_start"][0]), thrust_min_pct=float(b["thrust_min"][0]),
        thrust_max_pct=float(b["thrust_max"][0]), thrust_end_pct=float(b["thrust_end"][0]),
        pitch_start=float(b["pitch_start"][0]), LPD_start=float(b["LPD_start"][0]),
        LPD_min=float(b["LPD_min"][0]), T_visibility_end=float(b["T_visibility_end"][0]),
        thrust_ok=bool(b["thrust_ok"][0]), visibility_ok=bool(b["visibility_ok"][0]),
        acceptable=acceptable, reason="" if acceptable else _reason(c, b, 0),
        T=b["T"][0, :n].copy(), thrust_pct=b["thrust_pct"][0, :n].copy(), LPD=b["LPD"][0, :n].copy(),
        pitch=b["pitch"][0, :n].copy(), mass=b["mass"][0, :n].copy(),
    )


# =================================================================================================
# The two-dimensional sweep over (TAPM, TAPI)
# =================================================================================================
def _targets_batch(c, TAPF, TAPM, TAPI):
    """Eqs 21.1-21.7 for N cases at once (same arithmetic as approach_targets). Returns XAPTG (N, 5, 3)."""
    tau = c.TAU
    RAPMG, VAPMG, RAPIG = c.RAPMG, c.VAPMG, c.RAPIG
    TMF = TAPM - TAPF  # (21.1)
    TIF = TAPI - TAPF
    N = TMF.shape[0]
    MX = np.empty((N, 3, 3))
    MX[:, 0] = np.stack([TMF**2 / 2.0, TMF**3 / 6.0, TMF**4 / 24.0], axis=1)
    MX[:, 1] = np.stack([TMF, TMF**2 / 2.0, TMF**3 / 6.0], axis=1)
    MX[:, 2] = np.stack([TIF**2 / 2.0, TIF**3 / 6.0, TIF**4 / 24.0], axis=1)
    bX = np.stack([RAPMG[0] - c.RAPFG_X - c.VAPFG_X * TMF, np.full(N, VAPMG[0] - c.VAPFG_X),
                   RAPIG[0] - c.RAPFG_X - c.VAPFG_X * TIF], axis=1)
    MZ = MX.copy()
    MZ[:, 0, 0] = tau**2 - tau * TMF + TMF**2 / 2.0
    MZ[:, 1, 0] = TMF - tau
    MZ[:, 2, 0] = tau**2 - tau * TIF + TIF**2 / 2.0
    bZ = np.tile([RAPMG[2], VAPMG[2], RAPIG[2]], (N, 1))
    if N and (np.linalg.cond(MX).max() > _COND_MAX or np.linalg.cond(MZ).max() > _COND_MAX):
        raise InputError("sweep_approach: a (TAPM, TAPI) pair of the grid makes Eq 21 singular; "
                         "allowed: well separated TAPI < TAPM < TAPF < 0")
    sx = np.linalg.solve(MX, bX[..., None])[..., 0]  # (21.2)
    sz = np.linalg.solve(MZ, bZ[..., None])[..., 0]  # (21.4)
    XF = np.zeros((N, 5, 3))
    XF[:, 0, 0] = c.RAPFG_X
    XF[:, 1, 0] = c.VAPFG_X
    XF[:, 2:, 0] = sx
    XF[:, 2:, 2] = sz
    XF[:, 0, 2] = sz[:, 0] * tau**2  # (21.5)
    XF[:, 1, 2] = -sz[:, 0] * tau  # (21.6)
    return np.einsum("ij,njk->nik", phi(0.0 - TAPF), XF)  # (21.7)


def sweep_approach(c: ApproachConstraints, TAPM_grid=None, TAPI_grid=None, dt: float = 1.0):
    """Run Figure 21 over a (TAPM, TAPI) grid and pick a case (R-695 "Constraints"; docs/equations.md#fig-21).

    Default grid: integer seconds, TAPM in [-120, -40], TAPI in [-260, TAPM - 20] for each TAPM.
    A given ``TAPI_grid`` is paired with every TAPM of ``TAPM_grid`` where TAPI < TAPM.

    Choice rule (deterministic): among the acceptable cases (``evaluate_case``) whose start thrust
    lies within ``thrust_start_pct ± thrust_start_tol_pct``, pick the one whose visibility ends
    closest to TAPF - visibility_lead; ties (equal to 1e-6 s) go to the start thrust closest to
    ``thrust_start_pct``, then to the later TAPM, then to the later TAPI.

    Returns ``(best, table)``: best = (TAPM, TAPI, ApproachTargets, CaseEvaluation); table = one
    dict per case run (times in s, thrust in %, angles in deg, flags).
    """
    TAPF = c.TAPF
    if TAPM_grid is None:
        TAPM_grid = np.arange(-120.0, -39.0)
    TAPM_grid = np.asarray(TAPM_grid, dtype=float).ravel()
    pairs = []
    for TAPM in TAPM_grid:
        if TAPI_grid is None:
            TAPIs = np.arange(-260.0, TAPM - 20.0 + 0.5)
        else:
            TAPIs = np.asarray(TAPI_grid, dtype=float).ravel()
        pairs.extend((TAPM, TAPI) for TAPI in TAPIs if TAPI < TAPM < TAPF)
    if not pairs:
        raise InputError(f"sweep_approach: the grid holds no pair with TAPI < TAPM < TAPF = {TAPF!r} s; "
                         "allowed: TAPM_grid before TAPF, TAPI_grid before TAPM")
    P = np.array(pairs)
    if not np.all(np.isfinite(P)):
        raise InputError("sweep_approach: the grid holds a non-finite time; allowed: finite seconds")
    TAPM_a, TAPI_a = P[:, 0], P[:, 1]
    XT = _targets_batch(c, TAPF, TAPM_a, TAPI_a)
    # in blocks of _BLOCK cases: the (cases x samples) arrays then stay in cache (5x faster)
    keys = ("thrust_start", "thrust_min", "thrust_max", "thrust_end", "pitch_start", "LPD_start", "LPD_min",
            "T_visibility_end", "thrust_ok", "visibility_ok")
    blocks = [_evaluate_batch(c, XT[s:s + _BLOCK], TAPI_a[s:s + _BLOCK], TAPF, dt) for s in range(0, len(P), _BLOCK)]
    b = {k: np.concatenate([blk[k] for blk in blocks]) for k in keys}
    acceptable = b["thrust_ok"] & b["visibility_ok"]
    start_ok = np.abs(b["thrust_start"] - c.thrust_start_pct) <= c.thrust_start_tol_pct
    T_goal = TAPF - c.visibility_lead

    table = [
        dict(TAPM=float(TAPM_a[i]), TAPI=float(TAPI_a[i]), thrust_start_pct=float(b["thrust_start"][i]),
             thrust_min_pct=float(b["thrust_min"][i]), thrust_max_pct=float(b["thrust_max"][i]),
             thrust_end_pct=float(b["thrust_end"][i]), pitch_start_deg=float(b["pitch_start"][i] / DEG),
             LPD_start_deg=float(b["LPD_start"][i] / DEG), LPD_min_deg=float(b["LPD_min"][i] / DEG),
             T_visibility_end=float(b["T_visibility_end"][i]), acceptable=bool(acceptable[i]),
             start_thrust_ok=bool(start_ok[i]))
        for i in range(len(P))
    ]

    if not acceptable.any():
        raise InputError(f"sweep_approach: no (TAPM, TAPI) in the grid keeps thrust within "
                         f"{c.thrust_min_pct:g}-{c.thrust_max_pct:g} % and the site visible; "
                         f"widen the grid or relax the constraint set ({len(P)} cases run)")
    cand = np.flatnonzero(acceptable & start_ok)
    if cand.size == 0:
        acc = np.flatnonzero(acceptable)
        j = acc[np.argmin(np.abs(b["thrust_start"][acc] - c.thrust_start_pct))]
        raise InputError(f"sweep_approach: no acceptable (TAPM, TAPI) in the grid starts within "
                         f"{c.thrust_start_pct:g} ± {c.thrust_start_tol_pct:g} % thrust for mass_P64 = "
                         f"{c.mass_P64:g} kg (closest: {b['thrust_start'][j]:.1f} % at TAPM = {TAPM_a[j]:g}, "
                         f"TAPI = {TAPI_a[j]:g} s); widen the grid or revise mass_P64")
    # RECONSTRUCTED: R-695 leaves the pick to judgement ("one is picked that exhibits suitable attitude
    # and thrust behavior"); this rule is the closed-loop-checked selection of docs/equations.md#fig-21, ties ours.
    miss = np.round(np.abs(b["T_visibility_end"][cand] - T_goal), 6)
    dthr = np.abs(b["thrust_start"][cand] - c.thrust_start_pct)
    # lexsort: last key is primary
    order = np.lexsort((-TAPI_a[cand], -TAPM_a[cand], dthr, miss))
    i = cand[order[0]]
    TAPM, TAPI = float(TAPM_a[i]), float(TAPI_a[i])
    targets = approach_targets(c, TAPF, TAPM, TAPI)
    evaluation = evaluate_case(c, targets, TAPI, dt=dt)
    return (TAPM, TAPI, targets, evaluation), table


__all__ = [
    "ApproachConstraints", "ApproachTargets", "CaseEvaluation", "approach_targets", "evaluate_case", "phi",
    "sweep_approach", "GM_SURFACE", "MU_MOON", "R_SITE", "VEX_DPS",
]
