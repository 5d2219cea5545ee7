"""Fuel-optimal powered descent: the reference against which the flown guidance is judged.

R-695 ("Braking-Phase Targeting Objectives") states that, with a total propellant consumption of
over 6 600 kg, Yang's study shows the Apollo guidance and targeting to be within 16 kg of an
optimal trajectory satisfying the same throttling constraint. This module computes that optimum
for a simulated flight: from the flight's own state shortly after the 26 s minimum-thrust hold to
the flight's own state at the P64 terminus (or at touchdown), with the DPS thrust limits of the
Throttle Routine section (maximum-thrust point about 93 %, permitted region 11-65 %, forbidden
65-93 %), the mass dynamics and lunar gravity.

Method: lossless convexification (Acikmese and Ploen, 2007).
  * Control: thrust acceleration ``u = T/m`` with a slack ``sigma >= |u|`` (a second-order cone);
    ``z = ln m`` so that ``dz/dt = -sigma / ve`` is linear.
  * Thrust bounds ``T_lo <= m sigma <= T_hi`` become ``T_lo e^-z <= sigma <= T_hi e^-z``; both are
    linearised about the previous iterate ``z_ref`` (the upper bound by its tangent, which is
    conservative). Fuel: maximise ``z`` at the final node.
  * Discretisation: N intervals, acceleration linear in time on each interval (first-order hold):
    ``v+ = v + h (a + a+)/2``, ``r+ = r + h v + h^2 (2 a + a+)/6``, ``z+ = z - h (sigma + sigma+)/(2 ve)``.
  * The relaxation is "lossless" when ``|u| = sigma`` at the optimum; every solution reports the
    largest slack ``(sigma - |u|) m / T_max`` (``relaxation_gap``: thrust lost, as a fraction of the
    maximum thrust) so that this is checked, not assumed. On the
    flights it is below 1e-4. Where a slack shows (in practice: one node at the start of a
    minimum-thrust arc, where the thrust direction barely matters), the propellant is still that of
    ``sigma`` (the floor thrust burns), and the delivered ``|u| < sigma`` is the average over the
    node interval of a flyable thrust of magnitude ``sigma`` whose direction varies: the
    propellant is honest; ``thrust_N`` reports the delivered (average) thrust.
  * Each fixed-final-time problem is one second-order cone programme (cvxpy, Clarabel solver);
    the final time is found by a golden-section search on the propellant of those problems.

Gravity models (``Options.gravity``):
  * ``"uniform"``: flat Moon, constant ``g = mu / R_site^2`` along -up, no rotation. Exact and
    linear; good over a few km (P64 terminus to touchdown, the one-dimensional test problem).
  * ``"central"``: the point-mass field ``-mu rho / |rho|^3`` (``rho`` from the Moon's centre),
    linearised about a reference path (the flown path mapped onto normalised time, then each
    solution in turn) and iterated to convergence, in the Moon-fixed rotating frame, with the exact
    Coriolis ``-2 w x v`` and centrifugal ``-w x (w x rho)`` terms. Over the ~440 km of the braking
    phase this is what the simulator flies; the flat model misses the centrifugal relief
    ``v^2/r`` (~1.5 m/s^2 at orbital speed) and is not comparable with a flight there.

Frame (both models): Cartesian, origin at the landing site, axes of the site's local frame as the
flight snapshots give them: ``[up, downrange, right]`` (up radial through the site, downrange
along the track, negative before the site). Note that this triad is left-handed (right =
downrange x up); cross products are taken in the right-handed ``[up, downrange, -right]`` and
mapped back. The Moon spins about ``+right`` (the simulator's +YP) at 2.66169947e-6 rad/s, and
velocities are relative to the surface. The simulator erects the snapshot axes at the site at each
snapshot time; they rotate with the Moon to within (crossrange / R) x (spin angle over the
descent), about 1e-5 rad for a 5 km crossrange: the frame is taken as Moon-fixed. Times are
seconds from the initial state.

Constraint options (see :class:`Options` and :data:`CONSTRAINT_SETS`):
  * ``throttle="bounds"``: ``T_min <= |T| <= T_max`` (11 % to the 93 % maximum-thrust point): the
    classic convexified problem, forbidden band ignored (a lower bound for the others).
  * ``throttle="band"``: ``|T|`` in ``[T_min, T_band] U {T_max}`` (R-695's permitted region and
    maximum-thrust point). Not convex. Approach chosen: SEQUENTIAL. Solve the ``bounds`` problem;
    assign each node to the maximum-thrust point (thrust above the middle of the forbidden band,
    ``(65 + 93)/2`` %) or to the permitted region (below it); re-solve with every node held on its
    side (``sigma = T_max e^-z`` or ``T_min e^-z <= sigma <= T_band e^-z``: convex again), final
    time searched again (the assignment is re-made from that solution until it no longer changes).
    The result satisfies the band at every node (the thrust passes through the band only inside
    the one node interval of a switch, as the real DPS does while its throttle moves). It is a
    feasible point of the band problem, so at least the true band optimum, and the relaxed optimum
    is a lower bound: ``propellant_kg - lower_bound_kg`` certifies how close it is (0.0 kg on the
    built-in flights, whose relaxed optimum is bang-bang, maximum thrust with a short
    minimum-thrust arc). A mixed-integer programme was not used: Clarabel is not a mixed-integer
    solver, no mixed-integer conic solver is among the dependencies, and the certificate shows
    that none is needed here.
  * ``throttle="apollo"``: R-695's throttling constraint: the maximum-thrust point until
    ``tf - throttle_window_s`` (120 s, "the final two minutes"), the permitted region after it.
    The time grid has a node at ``tf - throttle_window_s`` and a short throttle-down interval
    (``throttle_down_s``, 1 s) after it, like the flown DPS.
  * ``pointing_max_deg``: thrust within that angle of the local vertical (``u . n >= sigma cos``).
  * ``glide_slope_deg``: elevation seen from the terminal point (the touchdown point, or the P64
    terminus) at least that angle: a cone with its apex there, ``(r - r_f)_up >= tan(gamma)
    |(r - r_f)_(downrange, right)|``, at the interior nodes whose reference path is within
    ``glide_slope_range_m`` of it horizontally (far out the curvature puts the LM below the apex's
    horizon plane, where the cone has no meaning).
  * ``min_altitude_m``: the path stays above the site's radius (interior nodes; ``rho . n_ref >=
    R + h``, conservative since ``|rho| >= rho . n`` for any unit ``n``).

Entry points: :func:`optimal_descent` (any initial and terminal state), :func:`compare_with_flight`
(a flown :class:`~apollo_descent.sim.result.Result` against the optimum for each constraint set),
:func:`propagate` (integrates the optimal thrust through the exact nonlinear dynamics: the check
that discretisation and linearisation errors are small).

cvxpy and Clarabel are imported inside the functions that need them (optional extra ``optimal``).
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..ground.targeting_approach import R_SITE, VEX_DPS  # landing-site radius, DPS exhaust velocity
from ..units import F_RATED, MU_MOON, OMEGA_MOON  # OMEGA_MOON: sidereal rotation, about +right (+YP)

FMAX_PCT = 93.0250933863453  # %, maximum-thrust point [L099 FMAXPOS = 3467 pulses], R-695 "about 93 %"
FMIN_PCT = 11.0  # %, minimum thrust (manual throttle floor), bottom of R-695's permitted region
FBAND_PCT = 65.0  # %, top of R-695's permitted region; 65-93 % is forbidden
YANG_GAP_KG = 16.0  # kg, R-695: Apollo guidance + targeting within 16 kg of the optimum (Yang)

_PHI = (math.sqrt(5.0) - 1.0) / 2.0  # golden ratio conjugate, 0.618...


class InfeasibleDescentError(InputError):
    """No thrust history within the bounds reaches the terminal state (for any final time searched).

    A subclass of :class:`~apollo_descent.errors.InputError`: the CLI prints its one-line message and
    exits with status 2.
    """


# -- inputs ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Vehicle:
    """The DPS and its throttle limits. Thrusts in percent of the 46 706 N rated thrust."""

    exhaust_velocity_mps: float = VEX_DPS
    max_thrust_pct: float = FMAX_PCT
    min_thrust_pct: float = FMIN_PCT
    permitted_max_pct: float = FBAND_PCT
    rated_thrust_N: float = F_RATED

    def __post_init__(self):
        def bad(name, value, allowed):
            raise InputError(f"optimal vehicle.{name}: {value!r} is not allowed; {allowed}")

        for name in ("exhaust_velocity_mps", "max_thrust_pct", "rated_thrust_N"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                bad(name, v, "need a positive finite number")
        lo, band, hi = self.min_thrust_pct, self.permitted_max_pct, self.max_thrust_pct
        if not (math.isfinite(lo) and lo >= 0 and lo < hi):
            bad("min_thrust_pct", lo, f"need 0 <= min < max thrust ({hi:g} %)")
        if not (math.isfinite(band) and lo <= band <= hi):
            bad("permitted_max_pct", band, f"need min ({lo:g} %) <= permitted max <= max thrust ({hi:g} %)")

    @property
    def thrust_max_N(self) -> float:
        return self.max_thrust_pct / 100.0 * self.rated_thrust_N

    @property
    def thrust_min_N(self) -> float:
        return self.min_thrust_pct / 100.0 * self.rated_thrust_N

    @property
    def thrust_band_N(self) -> float:
        return self.permitted_max_pct / 100.0 * self.rated_thrust_N

    @classmethod
    def from_scenario(cls, scenario) -> Vehicle:
        """The DPS of a :class:`~apollo_descent.sim.scenario.Scenario`: exhaust velocity, the maximum-thrust
        point (the mechanical stop, not scaled) and the thrust floor (scaled by the thrust scale error,
        as the simulated engine does)."""
        v = scenario.values["vehicle"]
        k = 1.0 + float(v.get("thrust_scale_error", 0.0))
        return cls(exhaust_velocity_mps=float(v["exhaust_velocity"]), max_thrust_pct=float(v["max_thrust_pct"]),
                   min_thrust_pct=k * float(v["thrust_floor_pct"]))


@dataclass(frozen=True)
class Options:
    """What the optimum is allowed to do, and how it is computed. See the module docstring."""

    gravity: str = "central"  # "central" (linearised, iterated, rotating Moon) or "uniform" (flat)
    throttle: str = "bounds"  # "bounds", "band" (forbidden band, sequential) or "apollo"
    throttle_window_s: float = 120.0  # apollo: permitted region during the last ... s
    throttle_down_s: float = 1.0  # apollo: duration of the throttle-down from maximum thrust
    pointing_max_deg: float | None = None  # thrust within this angle of the local vertical
    glide_slope_deg: float | None = None  # elevation from the terminal point at least this angle ...
    glide_slope_range_m: float = 20000.0  # ... at nodes within this horizontal range of it
    min_altitude_m: float | None = 0.0  # interior nodes above the site radius + this (None: off)
    nodes: int = 150  # number of intervals N (N + 1 nodes)
    tf_bounds: tuple[float, float] | None = None  # final-time search interval (s); None: around tf_guess
    # golden-section tolerance on the final time; None: 2e-4 of the first guess (0.1 s on the braking
    # phase, where +-0.5 s about the optimum change the propellant by < 0.01 kg)
    tf_tol_s: float | None = None
    site_radius_m: float = R_SITE
    mu: float = MU_MOON
    omega: float = OMEGA_MOON  # rad/s about +right; central model only
    g_uniform: float | None = None  # uniform model; None: mu / site_radius^2
    max_iterations: int = 8  # linearisation updates (and band re-assignments)
    # linearisation converged when the path moves less than path_tol_m and ln(mass) less than mass_tol
    # from the reference it was linearised about: the gravity error is then ~3 mu/r^4 dr^2 < 1e-8 m/s^2
    # and the thrust-bound error ~dz^2/2 < 1e-8 relative
    path_tol_m: float = 50.0
    mass_tol: float = 1e-4

    def __post_init__(self):
        def bad(name, value, allowed):
            raise InputError(f"optimal options.{name}: {value!r} is not allowed; {allowed}")

        if self.gravity not in ("central", "uniform"):
            bad("gravity", self.gravity, "choose central or uniform")
        if self.throttle not in ("bounds", "band", "apollo"):
            bad("throttle", self.throttle, "choose bounds, band or apollo")
        if not (isinstance(self.nodes, int) and 10 <= self.nodes <= 2000):
            bad("nodes", self.nodes, "need an integer from 10 to 2000")
        if not (math.isfinite(self.throttle_window_s) and self.throttle_window_s > 0):
            bad("throttle_window_s", self.throttle_window_s, "need a positive number of seconds")
        if not (math.isfinite(self.throttle_down_s) and 0 < self.throttle_down_s < self.throttle_window_s):
            bad("throttle_down_s", self.throttle_down_s, "need 0 < throttle_down_s < throttle_window_s")
        if self.pointing_max_deg is not None and not (0 < self.pointing_max_deg <= 180):
            bad("pointing_max_deg", self.pointing_max_deg, "need 0 < angle <= 180 deg, or None")
        if self.glide_slope_deg is not None and not (0 < self.glide_slope_deg < 90):
            bad("glide_slope_deg", self.glide_slope_deg, "need 0 < angle < 90 deg, or None")
        if self.tf_bounds is not None:
            lo, hi = self.tf_bounds
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
                bad("tf_bounds", self.tf_bounds, "need 0 < lo < hi seconds")
        if self.tf_tol_s is not None and not (math.isfinite(self.tf_tol_s) and self.tf_tol_s > 0):
            bad("tf_tol_s", self.tf_tol_s, "need a positive number of seconds, or None")
        if not (self.site_radius_m > 0 and self.mu > 0 and math.isfinite(self.omega)):
            bad("site_radius_m/mu/omega", (self.site_radius_m, self.mu, self.omega), "need positive radius and mu")

    @property
    def g0(self) -> float:
        return self.g_uniform if self.g_uniform is not None else self.mu / self.site_radius_m**2


#: The constraint sets compared with a flight: name -> (description, Options fields).
#: The pointing limit (100 deg: thrust at most 10 deg below the local horizontal) and the glide
#: slope (5 deg above the terminal point within 20 km of it) are chosen so that the flown R-695 and
#: Apollo 11 descents satisfy them, keeping the comparison like with like: the flown thrust axis
#: reaches 98.4 deg from the vertical early in P63; the flown path stays at least 7.5 deg above the
#: P64 terminus (9.9 deg for Apollo 11) and 11.6 deg above the touchdown point within 20 km.
CONSTRAINT_SETS: dict[str, tuple[str, dict]] = {
    "bounds": ("11 % <= thrust <= 93 % (forbidden band ignored)", {"throttle": "bounds"}),
    "band": ("thrust 11-65 % or at the 93 % point (forbidden band, sequential)", {"throttle": "band"}),
    "apollo": ("R-695 throttling: 93 % until the last window, then 11-65 %", {"throttle": "apollo"}),
    "apollo+cones": ("apollo + thrust <= 100 deg from vertical + 5 deg glide slope",
                     {"throttle": "apollo", "pointing_max_deg": 100.0, "glide_slope_deg": 5.0}),
}


# -- output ---------------------------------------------------------------------------------------


@dataclass
class OptimalSolution:
    """A fuel-optimal descent. Arrays have one row per node; ``t`` is seconds from the initial state."""

    status: str
    propellant_kg: float
    tf: float
    t: np.ndarray
    position_m: np.ndarray  # (n, 3) [up, downrange, right] from the site
    velocity_mps: np.ndarray  # (n, 3) relative to the surface
    mass_kg: np.ndarray
    thrust_N: np.ndarray  # (n, 3) thrust vector
    solve_time_s: float
    options: Options
    vehicle: Vehicle
    initial: dict
    terminal: dict
    n_socp: int = 0
    iterations: int = 0
    relaxation_gap: float = 0.0  # max over nodes of slack: 0 = lossless
    slack: np.ndarray | None = None  # (sigma - |u|) m / T_max at each node
    tf_search: list = field(default_factory=list)  # (tf, propellant or inf) of every evaluation
    t0: float = 0.0  # time of the initial state on the caller's clock (e.g. s from ignition)
    # band: the optimum with the band relaxed, a lower bound on the true band optimum; the gap
    # propellant_kg - lower_bound_kg bounds how far the sequential answer can be from the optimum
    lower_bound_kg: float | None = None

    @property
    def thrust_magnitude_N(self) -> np.ndarray:
        return np.linalg.norm(self.thrust_N, axis=1)

    @property
    def thrust_pct(self) -> np.ndarray:
        """Thrust magnitude in percent of the rated thrust."""
        return 100.0 * self.thrust_magnitude_N / self.vehicle.rated_thrust_N

    @property
    def altitude_m(self) -> np.ndarray:
        """Height above the site radius (central model) or above the site's plane (uniform)."""
        if self.options.gravity == "uniform":
            return self.position_m[:, 0].copy()
        R = self.options.site_radius_m
        rho = self.position_m + np.array([R, 0.0, 0.0])
        return np.linalg.norm(rho, axis=1) - R

    @property
    def downrange_m(self) -> np.ndarray:
        """Downrange along the surface (central) or along the plane (uniform), negative before the site."""
        if self.options.gravity == "uniform":
            return self.position_m[:, 1].copy()
        R = self.options.site_radius_m
        return R * np.arctan2(self.position_m[:, 1], R + self.position_m[:, 0])

    def summary(self) -> dict:
        return {"status": self.status, "propellant_kg": self.propellant_kg, "tf_s": self.tf,
                "solve_time_s": self.solve_time_s, "n_socp": self.n_socp, "iterations": self.iterations,
                "relaxation_gap": self.relaxation_gap, "lower_bound_kg": self.lower_bound_kg,
                "throttle": self.options.throttle, "gravity": self.options.gravity}


# -- geometry and models --------------------------------------------------------------------------

_FLIP = np.array([1.0, 1.0, -1.0])  # [up, downrange, right] <-> right-handed [up, downrange, -right]


def _skew(w) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _rotation_matrices(omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Coriolis ``C`` (a = C v) and centrifugal ``K`` (a = K rho) in [up, downrange, right] axes for a
    spin ``omega`` about +right."""
    J = np.diag(_FLIP)
    W = _skew(np.array([0.0, 0.0, -omega]))  # +right = -e3 of the right-handed triad
    return J @ (-2.0 * W) @ J, J @ (-(W @ W)) @ J


def _central_accel(r, v, opt: Options) -> np.ndarray:
    """Exact acceleration (no thrust) of the central model at site-relative r, v (rows)."""
    C, K = _rotation_matrices(opt.omega)
    rho = np.atleast_2d(r) + np.array([opt.site_radius_m, 0.0, 0.0])
    d = np.linalg.norm(rho, axis=1)[:, None]
    return -opt.mu * rho / d**3 + np.atleast_2d(v) @ C.T + rho @ K.T


def _local_vertical(r, opt: Options) -> np.ndarray:
    if opt.gravity == "uniform":
        return np.tile([1.0, 0.0, 0.0], (len(r), 1))
    rho = r + np.array([opt.site_radius_m, 0.0, 0.0])
    return rho / np.linalg.norm(rho, axis=1)[:, None]


@dataclass
class _Reference:
    """A path on normalised time tau in [0, 1]: positions (m) and z = ln(m / m0)."""

    tau: np.ndarray
    r: np.ndarray
    z: np.ndarray

    def at(self, tau) -> tuple[np.ndarray, np.ndarray]:
        r = np.column_stack([np.interp(tau, self.tau, self.r[:, i]) for i in range(3)])
        return r, np.interp(tau, self.tau, self.z)


def _as_state(d, what: str, need_mass: bool) -> tuple[np.ndarray, np.ndarray, float | None]:
    if not isinstance(d, dict):
        raise InputError(f"optimal {what}: {type(d).__name__} is not a state dict with position_m and velocity_mps")
    try:
        r = np.asarray(d["position_m"], float).reshape(3)
        v = np.asarray(d["velocity_mps"], float).reshape(3)
    except (KeyError, ValueError, TypeError):
        raise InputError(f"optimal {what}: need position_m and velocity_mps, 3 numbers each "
                         "([up, downrange, right], m and m/s)") from None
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(v))):
        raise InputError(f"optimal {what}: position and velocity must be finite")
    m = None
    if need_mass:
        m = d.get("mass_kg")
        if not (isinstance(m, int | float) and math.isfinite(m) and m > 0):
            raise InputError(f"optimal {what}.mass_kg: {m!r} is not a positive mass in kg")
        m = float(m)
    return r, v, m


# -- one convex programme -------------------------------------------------------------------------


class _Problem:
    """The scaled data of one descent problem and the SOCP for a given final time."""

    def __init__(self, r0, v0, m0, rf, vf, veh: Vehicle, opt: Options, classes_n=None):
        self.opt, self.veh = opt, veh
        self.m0 = m0
        self.N = opt.nodes
        self.n = self.N + 1
        self.Lu = max(float(np.linalg.norm(rf - r0)), 100.0)
        g0 = opt.g0
        self.Tu = math.sqrt(self.Lu / g0)
        self.Au = self.Lu / self.Tu**2
        self.Vu = self.Lu / self.Tu
        self.r0, self.v0, self.rf, self.vf = r0, v0, rf, vf
        self.ve = veh.exhaust_velocity_mps
        self.C, self.K = _rotation_matrices(opt.omega)
        self.classes = classes_n  # band: per-node True = maximum-thrust point, False = permitted region
        self.n_socp = 0
        self.socp_time = 0.0

    # grid -------------------------------------------------------------------------------------
    def split(self, tf_guess: float) -> tuple[int, int]:
        """apollo: intervals before tf - W (N1) and after the throttle-down interval (N2)."""
        W = self.opt.throttle_window_s
        N1 = int(round((self.N - 1) * max(tf_guess - W, 1.0) / tf_guess))
        N1 = min(max(N1, 2), self.N - 3)
        return N1, self.N - 1 - N1

    def grid(self, tf: float, split=None) -> np.ndarray:
        """Node times (s)."""
        if self.opt.throttle != "apollo":
            return np.linspace(0.0, tf, self.n)
        N1, N2 = split
        W, d = self.opt.throttle_window_s, self.opt.throttle_down_s
        a = np.linspace(0.0, tf - W, N1 + 1)
        b = np.linspace(tf - W + d, tf, N2 + 1)
        return np.concatenate([a, b])

    def thrust_limits(self, split) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-node (lower N, upper N, fixed at the maximum-thrust point)."""
        v = self.veh
        n = self.n
        lo = np.full(n, v.thrust_min_N)
        hi = np.full(n, v.thrust_max_N)
        fixed = np.zeros(n, bool)
        if self.opt.throttle == "apollo":
            N1, _ = split
            fixed[: N1 + 1] = True
            hi[N1 + 1:] = v.thrust_band_N
        elif self.opt.throttle == "band" and self.classes is not None:
            fixed[:] = self.classes
            hi[~self.classes] = v.thrust_band_N
        return lo, hi, fixed

    # the SOCP -----------------------------------------------------------------------------------
    def solve(self, tf: float, ref: _Reference, split=None):
        """Solve the convex problem for final time ``tf`` linearised about ``ref``; None if infeasible."""
        import cvxpy as cp
        import scipy.sparse as sp

        opt, n, N = self.opt, self.n, self.N
        if opt.throttle == "apollo" and tf <= opt.throttle_window_s + 1.0:
            return None
        t = self.grid(tf, split)
        h = np.diff(t) / self.Tu
        tau = t / tf
        rbar, zbar = ref.at(tau)
        Lu, Au, Vu, Tu = self.Lu, self.Au, self.Vu, self.Tu
        R = opt.site_radius_m
        e_up = np.array([1.0, 0.0, 0.0])

        # acceleration a_k = M_k r_k + Cs v_k + u_k + c_k (scaled)
        if opt.gravity == "central":
            rho = rbar + R * e_up
            d = np.linalg.norm(rho, axis=1)
            rh = rho / d[:, None]
            k3 = opt.mu / d**3
            G = k3[:, None, None] * (3.0 * rh[:, :, None] * rh[:, None, :] - np.eye(3)[None])
            g = -k3[:, None] * rho
            M = G + self.K[None]
            c = g - np.einsum("kij,kj->ki", G, rbar) + (self.K @ (R * e_up))[None]
            Cm = self.C
        else:
            M = np.zeros((n, 3, 3))
            c = np.tile(-opt.g0 * e_up, (n, 1))
            Cm = np.zeros((3, 3))
        Ms = M * Tu**2
        Cs = Cm * Tu
        cs = c / Au
        ve = self.ve / Vu

        # variable layout: r (3n) | v (3n) | z (n) | u (3n) | s (n), component-major
        oR, oV, oZ, oU, oS = 0, 3 * n, 6 * n, 7 * n, 10 * n
        nx = 11 * n
        k = np.arange(N)
        rows, cols, vals, rhs = [], [], [], []
        row = [0]

        def eq_block(count):
            r0_ = row[0]
            row[0] += count
            return r0_ + np.arange(count)

        def add(rr, cc, vv):
            rr, cc = np.broadcast_arrays(np.asarray(rr), np.asarray(cc))
            rows.append(rr.ravel())
            cols.append(cc.ravel())
            vals.append(np.broadcast_to(vv, rr.shape).ravel().astype(float))

        def add_accel(rr, i, kk, alpha, b):
            """alpha * a_{kk,i} on rows rr; its constant goes to b."""
            for j in range(3):
                add(rr, oR + j * n + kk, alpha * Ms[kk, i, j])
                if Cs[i, j] != 0.0:
                    add(rr, oV + j * n + kk, alpha * Cs[i, j])
            add(rr, oU + i * n + kk, alpha)
            b -= alpha * cs[kk, i]
            return b

        for i in range(3):
            rr = eq_block(N)  # velocity
            add(rr, oV + i * n + k + 1, 1.0)
            add(rr, oV + i * n + k, -1.0)
            b = np.zeros(N)
            b = add_accel(rr, i, k, -h / 2, b)
            b = add_accel(rr, i, k + 1, -h / 2, b)
            rhs.append(b)
            rr = eq_block(N)  # position
            add(rr, oR + i * n + k + 1, 1.0)
            add(rr, oR + i * n + k, -1.0)
            add(rr, oV + i * n + k, -h)
            b = np.zeros(N)
            b = add_accel(rr, i, k, -(h**2) / 3, b)
            b = add_accel(rr, i, k + 1, -(h**2) / 6, b)
            rhs.append(b)
        rr = eq_block(N)  # mass
        add(rr, oZ + k + 1, 1.0)
        add(rr, oZ + k, -1.0)
        add(rr, oS + k, h / (2 * ve))
        add(rr, oS + k + 1, h / (2 * ve))
        rhs.append(np.zeros(N))
        # boundary conditions
        for off, idx, val in ((oR, 0, self.r0 / Lu), (oV, 0, self.v0 / Vu), (oR, N, self.rf / Lu),
                              (oV, N, self.vf / Vu)):
            rr = eq_block(3)
            add(rr, off + np.arange(3) * n + idx, 1.0)
            rhs.append(val)
        rr = eq_block(1)
        add(rr, oZ, 1.0)
        rhs.append(np.zeros(1))
        # thrust at the maximum-thrust point: sigma = T_hi e^-zbar (1 - (z - zbar))
        lo, hi, fixed = self.thrust_limits(split)
        ehi = hi / (self.m0 * Au) * np.exp(-zbar)
        elo = lo / (self.m0 * Au) * np.exp(-zbar)
        fk = np.flatnonzero(fixed)
        if fk.size:
            rr = eq_block(fk.size)
            add(rr, oS + fk, 1.0)
            add(rr, oZ + fk, ehi[fk])
            rhs.append(ehi[fk] * (1.0 + zbar[fk]))
        n_eq = row[0]
        A_eq = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n_eq, nx))
        b_eq = np.concatenate(rhs)

        # inequalities G x <= hvec
        rows, cols, vals, rhs = [], [], [], []
        row[0] = 0
        free = np.flatnonzero(~fixed)
        if free.size:
            rr = eq_block(free.size)  # upper bound
            add(rr, oS + free, 1.0)
            add(rr, oZ + free, ehi[free])
            rhs.append(ehi[free] * (1.0 + zbar[free]))
            if np.any(lo[free] > 0):
                rr = eq_block(free.size)  # lower bound
                add(rr, oS + free, -1.0)
                add(rr, oZ + free, -elo[free])
                rhs.append(-elo[free] * (1.0 + zbar[free]))
        nrm = _local_vertical(rbar, opt)
        if opt.pointing_max_deg is not None:
            ca = math.cos(math.radians(opt.pointing_max_deg))
            kk = np.arange(n)
            rr = eq_block(n)
            for i in range(3):
                add(rr, oU + i * n + kk, -nrm[:, i])
            add(rr, oS + kk, ca)
            rhs.append(np.zeros(n))
        if opt.min_altitude_m is not None and N > 1:
            kk = np.arange(1, N)
            rr = eq_block(kk.size)
            for i in range(3):
                add(rr, oR + i * n + kk, -nrm[kk, i])
            if opt.gravity == "central":
                bnd = (R + opt.min_altitude_m) - R * nrm[kk, 0]
            else:
                bnd = np.full(kk.size, opt.min_altitude_m)
            rhs.append(-bnd / Lu)
        # z never above its start (no mass gained)
        kk = np.arange(1, n)
        rr = eq_block(kk.size)
        add(rr, oZ + kk, 1.0)
        rhs.append(np.zeros(kk.size))
        n_in = row[0]
        G_in = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n_in, nx))
        h_in = np.concatenate(rhs)

        x = cp.Variable(nx)
        U = cp.vstack([x[oU + i * n: oU + (i + 1) * n] for i in range(3)])
        cons = [A_eq @ x == b_eq, G_in @ x <= h_in, cp.SOC(x[oS: oS + n], U, axis=0)]
        if opt.glide_slope_deg is not None:
            # cone with its apex at the terminal point, at interior nodes near it
            a = self.rf / Lu
            near = np.flatnonzero(np.hypot(rbar[:, 1] - self.rf[1], rbar[:, 2] - self.rf[2]) <= opt.glide_slope_range_m)
            near = near[(near > 0) & (near < N)]
            if near.size:
                tg = math.tan(math.radians(opt.glide_slope_deg))
                H = cp.vstack([x[oR + n + near] - a[1], x[oR + 2 * n + near] - a[2]])
                cons.append(cp.SOC((x[oR + near] - a[0]) / tg, H, axis=0))
        prob = cp.Problem(cp.Maximize(x[oZ + N]), cons)
        t_start = time.perf_counter()
        try:
            with warnings.catch_warnings():  # an inaccurate solve is reported in the status instead
                warnings.simplefilter("ignore")
                prob.solve(solver=cp.CLARABEL)
        except cp.error.SolverError:
            self.n_socp += 1
            self.socp_time += time.perf_counter() - t_start
            return None
        self.n_socp += 1
        self.socp_time += time.perf_counter() - t_start
        if prob.status not in ("optimal", "optimal_inaccurate") or x.value is None:
            return None
        X = x.value
        r = np.column_stack([X[oR + i * n: oR + (i + 1) * n] for i in range(3)]) * Lu
        v = np.column_stack([X[oV + i * n: oV + (i + 1) * n] for i in range(3)]) * Vu
        z = X[oZ: oZ + n].copy()
        u = np.column_stack([X[oU + i * n: oU + (i + 1) * n] for i in range(3)]) * Au
        s = X[oS: oS + n] * Au
        return {"t": t, "r": r, "v": v, "z": z, "u": u, "sigma": s, "tf": tf, "split": split,
                "propellant": self.m0 * (1.0 - math.exp(z[-1])), "status": prob.status}


# -- final-time search ----------------------------------------------------------------------------


def _golden(f, a, b, c, fb, tol):
    """Golden-section search for a minimum inside the bracket a < b < c with f(b) <= f(a), f(c)
    (infinite values allowed for infeasible final times). Returns (x, f(x))."""
    while c - a > tol:
        if c - b > b - a:
            x = b + (1 - _PHI) * (c - b)
            fx = f(x)
            if fx < fb:
                a, b, fb = b, x, fx
            else:
                c = x
        else:
            x = b - (1 - _PHI) * (b - a)
            fx = f(x)
            if fx < fb:
                c, b, fb = b, x, fx
            else:
                a = x
    return b, fb


def _bracket(f, guess, step, lo_limit, hi_limit):
    """Walk downhill from ``guess`` to a bracket (a, b, c) of a minimum of f; None if f is infinite
    everywhere tried."""
    fg = f(guess)
    if not math.isfinite(fg):
        # look for any feasible final time on a coarse grid around the guess
        grid = np.linspace(max(lo_limit, 0.5 * guess), min(hi_limit, 2.0 * guess), 13)
        vals = [f(x) for x in grid]
        i = int(np.argmin(vals))
        if not math.isfinite(vals[i]):
            return None
        guess, fg = float(grid[i]), vals[i]
        step = max(step, float(grid[1] - grid[0]) / 2)
    a, fa = max(lo_limit, guess - step), None
    c, fc = min(hi_limit, guess + step), None
    fa, fc = f(a), f(c)
    b, fb = guess, fg
    for _ in range(40):
        if fa >= fb and fc >= fb:
            return a, b, c, fb
        if fa < fb:  # go down toward shorter times
            c, fc, b, fb = b, fb, a, fa
            step *= 1.6
            a = max(lo_limit, b - step)
            if a >= b:
                return a, b, c, fb
            fa = f(a)
        else:
            a, fa, b, fb = b, fb, c, fc
            step *= 1.6
            c = min(hi_limit, b + step)
            if c <= b:
                return a, b, c, fb
            fc = f(c)
    return a, b, c, fb


def _search_tf(prob: _Problem, ref: _Reference, tf_guess: float, step: float, limits, split, tol):
    """Minimum-propellant final time for a fixed linearisation: (best solution, evaluations)."""
    cache: dict[float, dict | None] = {}
    evals = []

    def f(tf):
        tf = float(tf)
        if tf not in cache:
            cache[tf] = prob.solve(tf, ref, split)
            sol = cache[tf]
            evals.append((tf, sol["propellant"] if sol else math.inf))
        sol = cache[tf]
        return sol["propellant"] if sol else math.inf

    br = _bracket(f, tf_guess, step, *limits)
    if br is None:
        return None, evals
    a, b, c, fb = br
    x, fx = _golden(f, a, b, c, fb, tol)
    return (cache[x] if math.isfinite(fx) else None), evals


# -- the public solver ----------------------------------------------------------------------------


def _default_reference(r0, rf) -> _Reference:
    tau = np.linspace(0.0, 1.0, 11)
    r = r0[None] + tau[:, None] * (rf - r0)[None]
    # mass: a guess between the minimum- and maximum-thrust flows, refined by the iterations
    z = np.log(np.maximum(1.0 - 0.3 * tau, 1e-3))
    return _Reference(tau, r, z)


def _reference_from_path(path: dict, m0: float) -> _Reference:
    t = np.asarray(path["t"], float)
    r = np.asarray(path["position_m"], float)
    m = np.asarray(path["mass_kg"], float)
    tau = (t - t[0]) / (t[-1] - t[0])
    return _Reference(tau, r, np.log(m / m0))


def _reference_from_solution(sol: dict) -> _Reference:
    return _Reference(sol["t"] / sol["tf"], sol["r"], sol["z"])


def _changes(sol: dict, ref: _Reference) -> tuple[float, float]:
    rb, zb = ref.at(sol["t"] / sol["tf"])
    return float(np.max(np.abs(sol["r"] - rb))), float(np.max(np.abs(sol["z"] - zb)))


def _solve_linearised(prob: _Problem, ref: _Reference, tf_guess: float, limits, split):
    """Search the final time, update the linearisation, repeat until the path stops moving."""
    opt = prob.opt
    evals_all = []
    tol = opt.tf_tol_s if opt.tf_tol_s is not None else max(2e-4 * tf_guess, 1e-4)
    step = max(0.04 * tf_guess, 4 * tol)
    best = None
    it = 0
    for it in range(1, opt.max_iterations + 1):
        sol, evals = _search_tf(prob, ref, tf_guess, step, limits, split, tol)
        evals_all += evals
        if sol is None:
            return None, evals_all, it
        dr, dz = _changes(sol, ref)
        best = sol
        ref = _reference_from_solution(sol)
        tf_guess = sol["tf"]
        if dr < opt.path_tol_m and dz < opt.mass_tol:
            break
        step = max(0.002 * tf_guess, 4 * tol)
    return best, evals_all, it


def optimal_descent(initial: dict, terminal: dict, vehicle: Vehicle | None = None, options: Options | None = None,
                    reference: dict | None = None, tf_guess: float | None = None) -> OptimalSolution:
    """The fuel-optimal descent from ``initial`` to ``terminal`` (free final time).

    ``initial``: {"position_m", "velocity_mps", "mass_kg"[, "t"]}, ``terminal``: {"position_m",
    "velocity_mps"} (its mass is free): site-local [up, downrange, right] (m, m/s relative to the
    surface), as the flight snapshots ``Result.info["state_at_..."]`` give them. ``reference``:
    optional path {"t", "position_m", "mass_kg"} (e.g. the flown one) to linearise the central field
    and the mass bounds about at first, and whose duration is the first final-time guess.
    ``tf_guess`` / ``options.tf_bounds``: where to search the final time (one of them, or
    ``reference``, is needed).

    Raises :class:`InfeasibleDescentError` when no final time searched gives a feasible problem.
    """
    veh = vehicle or Vehicle()
    opt = options or Options()
    _import_cvxpy()  # not timed: importing cvxpy takes about 2 s once per process
    t_start = time.perf_counter()
    r0, v0, m0 = _as_state(initial, "initial", True)
    rf, vf, _ = _as_state(terminal, "terminal", False)
    if reference is not None:
        ref0 = _reference_from_path(reference, m0)
        if tf_guess is None:
            tf_guess = float(reference["t"][-1] - reference["t"][0])
    else:
        ref0 = _default_reference(r0, rf)
    if opt.tf_bounds is not None:
        limits = (float(opt.tf_bounds[0]), float(opt.tf_bounds[1]))
        if tf_guess is None or not (limits[0] < tf_guess < limits[1]):
            tf_guess = _coarse_guess(r0, v0, m0, rf, vf, veh, opt, ref0, limits)
    else:
        if tf_guess is None or not (math.isfinite(tf_guess) and tf_guess > 0):
            raise InputError("optimal: give tf_guess, options.tf_bounds or a reference path to search the final time")
        limits = (0.3 * tf_guess, 3.0 * tf_guess)
    if opt.throttle == "apollo":
        limits = (max(limits[0], opt.throttle_window_s + 2.0), limits[1])
        if limits[0] >= limits[1]:
            raise InfeasibleDescentError(f"optimal: the final-time interval {limits} is shorter than the "
                                         f"{opt.throttle_window_s:g} s throttling window")
        tf_guess = min(max(tf_guess, limits[0] + 1e-3), limits[1] - 1e-3)

    n_socp = 0
    iterations = 0
    evals = []
    lower_bound = None
    if opt.throttle == "band":
        relaxed = dataclasses.replace(opt, throttle="bounds")
        prob = _Problem(r0, v0, m0, rf, vf, veh, relaxed)
        sol, ev, it = _solve_linearised(prob, ref0, tf_guess, limits, None)
        n_socp += prob.n_socp
        iterations += it
        evals += ev
        lower_bound = sol["propellant"] if sol is not None else None
        classes = None
        for _ in range(opt.max_iterations):
            if sol is None:
                break
            T = np.linalg.norm(sol["u"], axis=1) * m0 * np.exp(sol["z"])
            new = T > 0.5 * (veh.thrust_band_N + veh.thrust_max_N)
            if classes is not None and np.array_equal(new, classes):
                break
            classes = new
            prob = _Problem(r0, v0, m0, rf, vf, veh, opt, classes)
            sol, ev, it = _solve_linearised(prob, _reference_from_solution(sol), sol["tf"], limits, None)
            n_socp += prob.n_socp
            iterations += it
            evals += ev
    else:
        prob = _Problem(r0, v0, m0, rf, vf, veh, opt)
        split = prob.split(tf_guess) if opt.throttle == "apollo" else None
        sol, evals, iterations = _solve_linearised(prob, ref0, tf_guess, limits, split)
        n_socp = prob.n_socp
    if sol is None:
        tried = [e[0] for e in evals]
        span = f"{min(tried):.1f}-{max(tried):.1f} s" if tried else "none"
        raise InfeasibleDescentError(
            f"optimal: no thrust history within {veh.min_thrust_pct:g}-{veh.max_thrust_pct:.4g} % "
            f"({opt.throttle} throttling) reaches the terminal state from the initial state for any final "
            f"time tried ({span}, {len(tried)} tries); check the states, the mass and the constraints")
    m = m0 * np.exp(sol["z"])
    thrust = sol["u"] * m[:, None]
    un = np.linalg.norm(sol["u"], axis=1)
    s = sol["sigma"]
    slack = (s - un) * m / veh.thrust_max_N  # thrust the relaxation loses, in units of the maximum thrust
    gap = float(np.max(slack))
    return OptimalSolution(
        status=sol["status"], propellant_kg=float(sol["propellant"]), tf=float(sol["tf"]), t=sol["t"],
        position_m=sol["r"], velocity_mps=sol["v"], mass_kg=m, thrust_N=thrust,
        solve_time_s=time.perf_counter() - t_start, options=opt, vehicle=veh,
        initial={"position_m": r0.tolist(), "velocity_mps": v0.tolist(), "mass_kg": m0},
        terminal={"position_m": rf.tolist(), "velocity_mps": vf.tolist()}, n_socp=n_socp,
        iterations=iterations, relaxation_gap=gap, slack=slack, tf_search=evals, t0=float(initial.get("t", 0.0)),
        lower_bound_kg=lower_bound,
    )


def _import_cvxpy():
    try:
        import cvxpy as cp
    except ImportError:
        raise InputError("optimal: needs cvxpy and the Clarabel solver; install them with "
                         "pip install 'apollo-descent[optimal]'") from None
    if "CLARABEL" not in cp.installed_solvers():
        raise InputError("optimal: cvxpy cannot find the Clarabel solver; pip install clarabel")
    return cp


def _coarse_guess(r0, v0, m0, rf, vf, veh, opt, ref0, limits) -> float:
    """A feasible final time inside ``limits`` from a coarse scan (best propellant), for searches
    given bounds only."""
    prob = _Problem(r0, v0, m0, rf, vf, veh, dataclasses.replace(opt, throttle="bounds"))
    grid = np.linspace(limits[0], limits[1], 9)[1:-1]
    best, best_tf = math.inf, float(grid[len(grid) // 2])
    for tf in grid:
        sol = prob.solve(float(tf), ref0, None)
        if sol is not None and sol["propellant"] < best:
            best, best_tf = sol["propellant"], float(tf)
    return best_tf


# -- verification -----------------------------------------------------------------------------------


def propagate(sol: OptimalSolution, rtol: float = 1e-9) -> dict:
    """Fly the optimal thrust history (thrust vector linear between nodes) through the exact
    dynamics of the solution's model (point-mass central field in the rotating Moon-fixed frame,
    or uniform gravity) and report the terminal miss against the solution's terminal state.

    Returns {"position_error_m", "velocity_error_mps", "propellant_kg"} (3-vectors and the
    propellant the integrated mass equation gives).
    """
    from scipy.integrate import solve_ivp

    opt, veh = sol.options, sol.vehicle
    t, T = sol.t, sol.thrust_N
    dT = np.diff(T, axis=0) / np.maximum(np.diff(t), 1e-12)[:, None]
    C, K = _rotation_matrices(opt.omega)
    central = opt.gravity == "central"
    Rvec = np.array([opt.site_radius_m, 0.0, 0.0])
    g_flat = np.array([-opt.g0, 0.0, 0.0])
    ve = veh.exhaust_velocity_mps

    def rhs(tt, y):
        r, v, m = y[:3], y[3:6], y[6]
        k = min(max(int(np.searchsorted(t, tt, side="right")) - 1, 0), len(dT) - 1)
        F = T[k] + (tt - t[k]) * dT[k]
        if central:
            rho = r + Rvec
            d = math.sqrt(rho @ rho)
            a = -opt.mu / (d * d * d) * rho + C @ v + K @ rho
        else:
            a = g_flat
        dy = np.empty(7)
        dy[:3] = v
        dy[3:6] = a + F / m
        dy[6] = -math.sqrt(F @ F) / ve
        return dy

    y0 = np.concatenate([sol.initial["position_m"], sol.initial["velocity_mps"], [sol.initial["mass_kg"]]])
    out = solve_ivp(rhs, (0.0, sol.tf), y0, method="DOP853", rtol=rtol, atol=1e-8, t_eval=[sol.tf],
                    max_step=max(float(np.min(np.diff(t))), 1e-3))
    y = out.y[:, -1]
    return {"position_error_m": (y[:3] - np.asarray(sol.terminal["position_m"])).tolist(),
            "velocity_error_mps": (y[3:6] - np.asarray(sol.terminal["velocity_mps"])).tolist(),
            "propellant_kg": float(sol.initial["mass_kg"] - y[6])}


# -- flights ------------------------------------------------------------------------------------------


def flight_path(result, t0: float, t1: float, site_radius_m: float = R_SITE) -> dict:
    """The flown truth path between ``t0`` and ``t1`` (s from ignition) from the history, in the
    site-local Cartesian axes of the snapshots: {"t", "position_m" (n, 3), "velocity_mps", "mass_kg",
    "thrust_pct", "pitch_deg", "altitude_m" (above the site radius), "downrange_m"}.

    Exact inversion of the simulator's truth observables: direction from the downrange and
    crossrange angles, radius from the altitude above the site radius, velocity from the altitude
    rate, the along-track horizontal speed and the horizontal speed (the sign of the small
    cross-track component is taken from the nearest state snapshot).
    """
    h = result.history_arrays
    t = np.asarray(h["t"], float)
    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    if sel.sum() < 2:
        raise InputError(f"optimal: the flight history has no samples between {t0:g} s and {t1:g} s")
    R = site_radius_m
    alt = np.asarray(h["altitude_above_site_radius_m"], float)[sel]
    ad = np.asarray(h["downrange_m"], float)[sel] / R
    ac = np.asarray(h["crossrange_m"], float)[sel] / R
    u = np.column_stack([np.ones_like(ad), np.tan(ad), np.tan(ac)])
    u /= np.linalg.norm(u, axis=1)[:, None]
    pos = (R + alt)[:, None] * u - np.array([R, 0.0, 0.0])
    along = np.array([0.0, 1.0, 0.0])
    right = np.array([0.0, 0.0, 1.0])
    ef = along[None] - (u @ along)[:, None] * u
    ef /= np.linalg.norm(ef, axis=1)[:, None]
    ec = right[None] - (u @ right)[:, None] * u - np.sum(right[None] * ef, axis=1)[:, None] * ef
    ec /= np.linalg.norm(ec, axis=1)[:, None]
    vr = np.asarray(h["altitude_rate_mps"], float)[sel]
    fw = np.asarray(h["forward_velocity_mps"], float)[sel]
    vh = np.asarray(h["horizontal_velocity_mps"], float)[sel]
    snap = result.info.get("state_at_throttle_up") or {}
    sgn = 1.0 if float((snap.get("velocity_mps") or [0, 0, 0])[2]) >= 0 else -1.0
    vc = sgn * np.sqrt(np.maximum(vh**2 - fw**2, 0.0))
    vel = vr[:, None] * u + fw[:, None] * ef + vc[:, None] * ec
    return {"t": t[sel], "position_m": pos, "velocity_mps": vel, "mass_kg": np.asarray(h["mass_kg"], float)[sel],
            "thrust_pct": np.asarray(h["thrust_pct"], float)[sel], "pitch_deg": np.asarray(h["pitch_deg"], float)[sel],
            "altitude_m": alt, "downrange_m": np.asarray(h["downrange_m"], float)[sel]}


def flight_segment(result, terminal: str = "p64", vehicle: Vehicle | None = None,
                   site_radius_m: float = R_SITE) -> dict:
    """The flown segment the optimum is compared with.

    Start: the first history sample after the throttle-up event at which the DPS sits at the
    maximum-thrust point (within 0.01 % of rated thrust; about 1.8 s after the 26 s minimum-thrust
    hold ends): from there the flight and the optimum fly under the same constraints (the flown
    throttle-up ramp passes through the forbidden band and would otherwise be a freedom the
    ``apollo`` optimum does not have). End: the P64 terminus (``Result.info["state_at_p64"]``) or
    touchdown. Returns {"initial", "terminal" (state dicts, "t" from ignition), "path"
    (:func:`flight_path`), "propellant_kg" (flown, mass difference), "tf" (s), "throttle_window_s"
    (time from the flown throttle recovery to the end: R-695's two minutes at P64)}.
    """
    veh = vehicle or Vehicle()
    if terminal not in ("p64", "touchdown"):
        raise InputError(f"optimal --terminal: {terminal!r} is not allowed; choose p64 or touchdown")
    info = getattr(result, "info", {}) or {}
    key = "state_at_p64" if terminal == "p64" else "state_at_touchdown"
    end = info.get(key)
    up = result.event("throttle_up")
    rec = result.event("throttle_recovery")
    if not end or not math.isfinite(float(end.get("t", math.nan))) or up is None:
        raise InputError(f"optimal: the flight ({result.outcome}) has no {terminal} state or throttle-up to compare")
    if rec is None:
        raise InputError("optimal: the flight never left the maximum-thrust point (no throttle recovery)")
    h = result.history_arrays
    t = np.asarray(h["t"], float)
    F = np.asarray(h["thrust_pct"], float)
    ok = np.flatnonzero((t >= up["t"]) & (F >= veh.max_thrust_pct - 0.01))
    if ok.size == 0:
        raise InputError("optimal: the flight never reached the maximum-thrust point after throttle-up")
    t_start = float(t[ok[0]])
    t_end = float(end["t"])
    path = flight_path(result, t_start, t_end, site_radius_m)
    i0 = 0
    initial = {"position_m": path["position_m"][i0].tolist(), "velocity_mps": path["velocity_mps"][i0].tolist(),
               "mass_kg": float(path["mass_kg"][i0]), "t": t_start}
    term = {"position_m": list(map(float, end["position_m"])), "velocity_mps": list(map(float, end["velocity_mps"])),
            "mass_kg": float(end["mass_kg"]), "t": t_end}
    # the path's last sample should be the terminal snapshot itself; append it exactly
    path["position_m"] = np.vstack([path["position_m"][path["t"] < t_end - 1e-6], term["position_m"]])
    path["velocity_mps"] = np.vstack([path["velocity_mps"][path["t"] < t_end - 1e-6], term["velocity_mps"]])
    for k in ("mass_kg", "thrust_pct", "pitch_deg", "altitude_m", "downrange_m"):
        keep = path[k][path["t"] < t_end - 1e-6]
        last = {"mass_kg": term["mass_kg"]}.get(k, path[k][-1])
        path[k] = np.append(keep, last)
    path["t"] = np.append(path["t"][path["t"] < t_end - 1e-6], t_end)
    return {"initial": initial, "terminal": term, "path": path, "terminal_name": terminal,
            "propellant_kg": initial["mass_kg"] - term["mass_kg"], "tf": t_end - t_start,
            "throttle_window_s": t_end - float(rec["t"]), "t_throttle_recovery": float(rec["t"])}


def flown_violations(seg: dict, opt: Options, veh: Vehicle) -> list[str]:
    """Constraints of ``opt`` that the flown segment breaks (beyond the switching transients that
    the optimum is allowed too): an empty list means the flown path is a candidate of the same
    problem, so the optimum cannot need more propellant."""
    p = seg["path"]
    out = []
    F = p["thrust_pct"]
    t = p["t"] - p["t"][0]
    tf = seg["tf"]
    if np.any(F > veh.max_thrust_pct + 0.01) or np.any(F < veh.min_thrust_pct - 0.01):
        out.append("thrust outside the bounds")
    if opt.throttle in ("band", "apollo"):
        inband = (F > veh.permitted_max_pct + 0.01) & (F < veh.max_thrust_pct - 0.01)
        dt = float(np.sum(inband) * np.median(np.diff(t))) if len(t) > 1 else 0.0
        if dt > 3.0:
            out.append(f"{dt:.1f} s in the forbidden band")
    if opt.throttle == "apollo":
        W = opt.throttle_window_s
        pre = t < tf - W - 1e-6
        if np.any(F[pre] < veh.max_thrust_pct - 0.01):
            out.append(f"below the maximum-thrust point before the last {W:g} s")
        post = t > tf - W + opt.throttle_down_s + 1e-6
        if np.any(F[post] > veh.permitted_max_pct + 0.01):
            out.append(f"above {veh.permitted_max_pct:g} % in the last {W:g} s")
    if opt.pointing_max_deg is not None and np.max(p["pitch_deg"]) > opt.pointing_max_deg:
        out.append(f"thrust {np.max(p['pitch_deg']):.1f} deg from the vertical")
    if opt.glide_slope_deg is not None:
        d = p["position_m"][:-1] - np.asarray(seg["terminal"]["position_m"])[None]
        hr = np.hypot(d[:, 1], d[:, 2])
        near = hr <= opt.glide_slope_range_m
        if np.any(near):
            el = np.degrees(np.arctan2(d[near, 0], hr[near]))
            if np.min(el) < opt.glide_slope_deg:
                out.append(f"elevation {np.min(el):.1f} deg below the glide slope")
    if opt.min_altitude_m is not None and np.any(p["altitude_m"][1:-1] < opt.min_altitude_m - 0.5):
        out.append("below the minimum altitude")
    return out


def _scenario_of(result):
    from ..sim.scenario import builtin_names, load_scenario

    if getattr(result, "scenario", None) in builtin_names():
        return load_scenario(result.scenario)
    return None


def compare_with_flight(result, terminal: str = "p64", constraint_sets=None, vehicle: Vehicle | None = None,
                        nodes: int = 150, scenario=None, include_uniform: bool = True, progress=None) -> list[dict]:
    """The flown propellant against the optimum for each constraint set, like with like.

    ``result``: a flown :class:`~apollo_descent.sim.result.Result` (perfect navigation is best:
    ``api.fly(name, ["radar.enabled=false"])``). ``terminal``: "p64" or "touchdown".
    ``constraint_sets``: names from :data:`CONSTRAINT_SETS` (default: all) or {name: (description,
    Options fields)}. The ``apollo`` throttling window is the flight's own (throttle recovery to the
    end: 120 s at the P64 terminus). ``vehicle``: default from ``scenario`` (default: the built-in
    scenario of the result's name, else the LM's nominal DPS). ``include_uniform``: also one row of the
    flat-Moon model (``bounds`` set), which is not comparable over the braking phase (it has no
    centrifugal relief) and is shown for that reason only.

    Returns one dict per row: constraint_set, description, gravity, terminal, flown_kg, optimal_kg,
    difference_kg (flown - optimal), tf_flown_s, tf_optimal_s, solve_time_s, n_socp, relaxation_gap,
    lower_bound_kg (band: the relaxed optimum), flown_violations (list: the set's constraints the
    flight breaks; empty = like with like), terminal_miss_m / terminal_miss_mps (the optimal thrust
    propagated through the exact dynamics), solution (:class:`OptimalSolution`), segment
    (:func:`flight_segment`).
    """
    if vehicle is None:
        sc = scenario if scenario is not None else _scenario_of(result)
        vehicle = Vehicle.from_scenario(sc) if sc is not None else Vehicle()
        site_radius = float(sc.values["site"]["radius"]) if sc is not None else R_SITE
    else:
        site_radius = float(scenario.values["site"]["radius"]) if scenario is not None else R_SITE
    seg = flight_segment(result, terminal, vehicle, site_radius)
    if constraint_sets is None:
        sets = dict(CONSTRAINT_SETS)
    elif isinstance(constraint_sets, dict):
        sets = dict(constraint_sets)
    else:
        sets = {}
        for name in constraint_sets:
            if name not in CONSTRAINT_SETS:
                raise InputError(f"optimal: constraint set {name!r} is unknown; choose from "
                                 f"{', '.join(CONSTRAINT_SETS)}")
            sets[name] = CONSTRAINT_SETS[name]
    rows = []
    runs = [(name, desc, fields, "central") for name, (desc, fields) in sets.items()]
    if include_uniform:
        runs.append(("bounds", CONSTRAINT_SETS["bounds"][0], CONSTRAINT_SETS["bounds"][1], "uniform"))
    for name, desc, fields, grav in runs:
        fields = dict(fields)
        fields.setdefault("throttle_window_s", seg["throttle_window_s"])
        opt = Options(gravity=grav, nodes=nodes, site_radius_m=site_radius, **fields)
        if grav == "uniform":
            ini, ter, ref = _flat(seg["initial"], site_radius), _flat(seg["terminal"], site_radius), None
            ref = _flat_path(seg["path"], site_radius)
        else:
            ini, ter, ref = seg["initial"], seg["terminal"], seg["path"]
        sol = optimal_descent(ini, ter, vehicle, opt, reference=ref, tf_guess=seg["tf"])
        chk = propagate(sol)
        row = {"constraint_set": name, "description": desc, "gravity": grav, "terminal": terminal,
               "flown_kg": seg["propellant_kg"], "optimal_kg": sol.propellant_kg,
               "difference_kg": seg["propellant_kg"] - sol.propellant_kg, "tf_flown_s": seg["tf"],
               "tf_optimal_s": sol.tf, "solve_time_s": sol.solve_time_s, "n_socp": sol.n_socp,
               "relaxation_gap": sol.relaxation_gap, "lower_bound_kg": sol.lower_bound_kg,
               "flown_violations": flown_violations(seg, opt, vehicle) if grav == "central" else ["flat-Moon model"],
               "terminal_miss_m": float(np.linalg.norm(chk["position_error_m"])),
               "terminal_miss_mps": float(np.linalg.norm(chk["velocity_error_mps"])),
               "solution": sol, "segment": seg}
        rows.append(row)
        if progress is not None:
            progress(row)
    return rows


def _flat(state: dict, R: float) -> dict:
    """A site-local Cartesian state mapped onto the flat Moon: [altitude above the site radius,
    downrange and crossrange along the surface], velocity [altitude rate, horizontal components]."""
    r = np.asarray(state["position_m"], float)
    v = np.asarray(state["velocity_mps"], float)
    rho = r + np.array([R, 0.0, 0.0])
    d = np.linalg.norm(rho)
    u = rho / d
    e_d = np.array([0.0, 1.0, 0.0]) - u[1] * u
    e_d /= np.linalg.norm(e_d)
    e_c = np.array([0.0, 0.0, 1.0]) - u[2] * u - e_d[2] * e_d
    e_c /= np.linalg.norm(e_c)
    pos = [d - R, R * math.atan2(rho[1], rho[0]), R * math.atan2(rho[2], rho[0])]
    vel = [float(v @ u), float(v @ e_d), float(v @ e_c)]
    out = dict(state)
    out["position_m"], out["velocity_mps"] = pos, vel
    return out


def _flat_path(path: dict, R: float) -> dict:
    r = path["position_m"]
    pos = np.column_stack([path["altitude_m"], path["downrange_m"],
                           R * np.arctan2(r[:, 2], R + r[:, 0])])
    return {"t": path["t"], "position_m": pos, "mass_kg": path["mass_kg"]}


__all__ = [
    "CONSTRAINT_SETS", "FBAND_PCT", "FMAX_PCT", "FMIN_PCT", "InfeasibleDescentError", "MU_MOON", "OMEGA_MOON",
    "OptimalSolution", "Options", "R_SITE", "VEX_DPS", "Vehicle", "YANG_GAP_KG", "compare_with_flight",
    "flight_path", "flight_segment", "flown_violations", "optimal_descent", "propagate",
]
