"""The fuel-optimal descent (study/optimal.py) on problems with known answers; no flights here.

The analytic reference is derived in this file: a one-dimensional vertical descent in uniform
gravity with thrust bounds [Fmin, Fmax]. Pontryagin, maximising the final mass: the thrust points
along the primer vector p = -lambda_v, which is linear in time (d lambda_v/dt = -lambda_r, constant
lambda_r), so it reverses direction at most once; the switching function S = |p|/m - lambda_m/ve has
dS/dt = -lambda_r . p/(m |p|) and the magnitude is bang-bang. For a landing: minimum thrust
("off": zero when Fmin = 0) pointing DOWN for t0 (when the LM starts out rising: it cuts the
climb short; the primer crosses zero at t0), minimum thrust up for t1, maximum thrust up for t2 to
h = 0, v = 0. On a constant-thrust arc (flow q = |F|/ve, F signed) from (h, v, m), over s seconds, with
M = m - q s:

    v(s) = v + sign(F) ve ln(m/M) - g s
    h(s) = h + v s - g s^2/2 + sign(F) ve (s - (M/q) ln(m/M))

(the second from integrating the first; q = 0 is free fall). For each t0, t2 solves v = 0 and t1
solves h = 0 (bracketed root finding); t0 minimises the propellant (a bounded scalar search over
closed forms: t0 = 0 when the LM starts falling). Result: the switching times, the final time and
the propellant, compared with the convex solver's within the issue's 0.5 %.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

pytest.importorskip("cvxpy")
pytest.importorskip("clarabel")

from apollo_descent.errors import InputError  # noqa: E402
from apollo_descent.study import optimal as opt_mod  # noqa: E402

G_MOON = 1.6279
VE = 2955.9
F_RATED = 46706.0


def arc(h, v, m, s, F, ve, g):
    """State after s seconds of constant thrust F (signed: + up) from (h, v, m)."""
    q = abs(F) / ve
    if q == 0.0:
        return h + v * s - 0.5 * g * s * s, v - g * s, m
    sg = math.copysign(1.0, F)
    M = m - q * s
    L = math.log(m / M)
    return h + v * s - 0.5 * g * s * s + sg * ve * (s - (M / q) * L), v + sg * ve * L - g * s, M


def _min_then_max(h0, v0, m0, Fmin, Fmax, ve, g):
    """(t1, t2, final mass) of the minimum-up then maximum-up landing from (h0, v0, m0)."""

    def burn(t1):
        h1, v1, m1 = arc(h0, v0, m0, t1, Fmin, ve, g)

        def vel(s):
            return arc(h1, v1, m1, s, Fmax, ve, g)[1]

        hi = 1.0
        while vel(hi) < 0.0:
            hi *= 1.5
        t2 = brentq(vel, 0.0, hi, xtol=1e-13)
        h2, _, m2 = arc(h1, v1, m1, t2, Fmax, ve, g)
        return h2, t2, m2

    # the burn starts while falling: t1 at least until the minimum-thrust arc has turned v negative
    t_lo = 0.0
    if v0 >= 0.0:
        t_lo = brentq(lambda t: arc(h0, v0, m0, t, Fmin, ve, g)[1], 0.0, 1e3) + 1e-9
    t1 = brentq(lambda t: burn(t)[0], t_lo, 1e3, xtol=1e-12)
    _, t2, m2 = burn(t1)
    return t1, t2, m2


def analytic_vertical_landing(h0, v0, m0, Fmin, Fmax, ve=VE, g=G_MOON):
    """(t0 floor thrust down, t1 floor thrust up, t2 maximum thrust up, propellant kg) of the
    fuel-optimal vertical landing."""

    def total(t0):
        h, v, m = arc(h0, v0, m0, t0, -Fmin, ve, g)
        t1, t2, m2 = _min_then_max(h, v, m, Fmin, Fmax, ve, g)
        return m0 - m2, t1, t2

    def cost(t0):
        try:
            return total(t0)[0]
        except ValueError:  # no minimum-up arc left: not a candidate
            return math.inf

    t0 = 0.0
    if Fmin > 0.0 and v0 > 0.0:  # rising: the floor thrust may point down for a while
        t0 = minimize_scalar(cost, bounds=(0.0, 4.0 * v0 / g), method="bounded", options={"xatol": 1e-9}).x
    prop, t1, t2 = total(t0)
    return t0, t1, t2, prop


def vertical_problem(h0, v0, m0, fmin_pct, nodes=200, **kw):
    fmax_pct = 93.03
    ref = analytic_vertical_landing(h0, v0, m0, fmin_pct / 100 * F_RATED, fmax_pct / 100 * F_RATED)
    tf = ref[0] + ref[1] + ref[2]
    veh = opt_mod.Vehicle(exhaust_velocity_mps=VE, max_thrust_pct=fmax_pct, min_thrust_pct=fmin_pct)
    kw.setdefault("tf_tol_s", 1e-3 * tf)
    opt = opt_mod.Options(gravity="uniform", g_uniform=G_MOON, nodes=nodes, tf_bounds=(0.5 * tf, 2.0 * tf), **kw)
    init = {"position_m": [h0, 0.0, 0.0], "velocity_mps": [v0, 0.0, 0.0], "mass_kg": m0}
    term = {"position_m": [0.0, 0.0, 0.0], "velocity_mps": [0.0, 0.0, 0.0]}
    return ref, veh, opt, init, term


CASES = {
    "falling, 11 % floor": (2000.0, -30.0, 9000.0, 11.0),
    "falling, engine off (0 % floor)": (2000.0, -30.0, 9000.0, 0.0),
    "rising first, 11 % floor": (800.0, 12.0, 8000.0, 11.0),
}


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_vertical_bang_bang_landing_matches_the_analytic_optimum(case):
    (t0, t1, t2, prop), veh, opt, init, term = vertical_problem(*CASES[case])
    sol = opt_mod.optimal_descent(init, term, veh, opt)
    print(f"\n{case}: analytic t0 {t0:.3f} s (down), t1 {t1:.3f} s, t2 {t2:.3f} s, {prop:.3f} kg; optimum "
          f"tf {sol.tf:.3f} s, {sol.propellant_kg:.3f} kg ({sol.solve_time_s:.2f} s, {sol.n_socp} SOCPs)")
    assert sol.status == "optimal"
    assert sol.propellant_kg == pytest.approx(prop, rel=5e-3)  # the 0.5 %; found < 1e-4
    assert sol.tf == pytest.approx(t0 + t1 + t2, rel=5e-3)
    # the switch to maximum thrust sits where the closed form puts it (within 2 node intervals)
    h = sol.tf / opt.nodes
    mid = 0.5 * (veh.min_thrust_pct + veh.max_thrust_pct)
    ts = t0 + t1
    assert abs(sol.t[np.argmax(sol.thrust_pct > mid)] - ts) <= 2 * h
    # floor thrust before it, maximum thrust after it, along the vertical
    # (away from the first node and from the instant t0 where the primer, and the thrust, reverse)
    away = (np.abs(sol.t - t0) > 2 * h) if t0 > 0 else (sol.t > 0)
    before, after = (sol.t < ts - 2 * h) & away, sol.t > ts + 2 * h
    assert np.allclose(sol.thrust_pct[after], veh.max_thrust_pct, rtol=1e-3)
    assert np.allclose(sol.thrust_pct[before], veh.min_thrust_pct, atol=0.1)
    assert np.allclose(sol.thrust_N[:, 1:], 0.0, atol=1e-3 * F_RATED)
    assert np.all(sol.thrust_N[after, 0] > 0)
    if t0 > 0:  # the floor thrust points down while rising, then flips up, as the primer does
        down, up = before & (sol.t < t0), before & (sol.t > t0)
        assert np.all(sol.thrust_N[down, 0] < 0) and np.all(sol.thrust_N[up, 0] > 0)
    # lossless: the relaxation loses no thrust (in units of the maximum thrust) there
    assert np.max(sol.slack[away][:-1]) < 1e-3


def test_propagated_optimal_thrust_lands_where_the_discrete_solution_does():
    _, veh, opt, init, term = vertical_problem(*CASES["falling, 11 % floor"])
    sol = opt_mod.optimal_descent(init, term, veh, opt)
    chk = opt_mod.propagate(sol)
    assert np.linalg.norm(chk["position_error_m"]) < 0.5
    assert np.linalg.norm(chk["velocity_error_mps"]) < 0.05
    assert chk["propellant_kg"] == pytest.approx(sol.propellant_kg, rel=1e-3)


def test_forbidden_band_solution_keeps_out_of_the_band():
    (_, _, _, prop), veh, opt, init, term = vertical_problem(*CASES["falling, 11 % floor"], nodes=120)
    bounds = opt_mod.optimal_descent(init, term, veh, opt)
    band = opt_mod.optimal_descent(init, term, veh, opt_mod.Options(**{**_fields(opt), "throttle": "band"}))
    F = band.thrust_pct
    ok = (F <= veh.permitted_max_pct + 0.05) | (np.abs(F - veh.max_thrust_pct) < 0.05)
    # every node but the one switching interval's is in the permitted region or at the maximum point
    assert np.sum(~ok) <= 1
    assert band.propellant_kg >= bounds.propellant_kg - 1e-3
    assert band.propellant_kg == pytest.approx(prop, rel=5e-3)


def test_apollo_throttling_holds_maximum_thrust_until_the_window():
    veh = opt_mod.Vehicle(exhaust_velocity_mps=VE)
    W = 25.0
    opt = opt_mod.Options(gravity="uniform", g_uniform=G_MOON, nodes=100, throttle="apollo", throttle_window_s=W,
                    tf_bounds=(30.0, 120.0))
    init = {"position_m": [3000.0, -10000.0, 0.0], "velocity_mps": [-30.0, 250.0, 0.0], "mass_kg": 9000.0}
    term = {"position_m": [0.0, 0.0, 0.0], "velocity_mps": [0.0, 0.0, 0.0]}
    sol = opt_mod.optimal_descent(init, term, veh, opt)
    t = sol.t
    pre = t <= sol.tf - W + 1e-9
    post = t >= sol.tf - W + opt.throttle_down_s - 1e-9
    assert np.any(np.isclose(t, sol.tf - W))  # a node at the start of the window
    assert np.allclose(sol.thrust_pct[pre], veh.max_thrust_pct, rtol=1e-4)
    assert np.all(sol.thrust_pct[post] <= veh.permitted_max_pct + 1e-3)
    assert np.all(sol.thrust_pct[post] >= veh.min_thrust_pct - 1e-3)
    assert sol.relaxation_gap < 1e-4  # full thrust is wanted: no slack (direction chattering) on that arc
    relaxed = opt_mod.optimal_descent(init, term, veh, opt_mod.Options(**{**_fields(opt), "throttle": "bounds"}))
    assert sol.propellant_kg >= relaxed.propellant_kg - 1e-3


def test_glide_slope_and_pointing_constraints_hold_at_every_node():
    veh = opt_mod.Vehicle(exhaust_velocity_mps=VE)
    base = opt_mod.Options(gravity="uniform", g_uniform=G_MOON, nodes=100, tf_bounds=(20.0, 150.0))
    init = {"position_m": [1500.0, -4000.0, 300.0], "velocity_mps": [-20.0, 90.0, 0.0], "mass_kg": 9000.0}
    term = {"position_m": [0.0, 0.0, 0.0], "velocity_mps": [0.0, 0.0, 0.0]}
    free = opt_mod.optimal_descent(init, term, veh, base)  # dips to 19.1 deg, tilts the thrust 53 deg
    gs, pt = 20.0, 45.0  # the start is 20.5 deg above the target
    cons = opt_mod.optimal_descent(init, term, veh, opt_mod.Options(**{**_fields(base), "glide_slope_deg": gs,
                                                           "pointing_max_deg": pt}))
    r = cons.position_m[1:-1]
    el = np.degrees(np.arctan2(r[:, 0], np.hypot(r[:, 1], r[:, 2])))
    assert np.min(el) >= gs - 1e-3
    T = cons.thrust_N
    ang = np.degrees(np.arccos(np.clip(T[:, 0] / np.maximum(np.linalg.norm(T, axis=1), 1e-9), -1, 1)))
    assert np.max(ang) <= pt + 1e-2
    # the unconstrained optimum breaks at least one of them here, so the constraints cost propellant
    r0 = free.position_m[1:-1]
    el0 = np.degrees(np.arctan2(r0[:, 0], np.hypot(r0[:, 1], r0[:, 2])))
    T0 = free.thrust_N
    ang0 = np.degrees(np.arccos(np.clip(T0[:, 0] / np.maximum(np.linalg.norm(T0, axis=1), 1e-9), -1, 1)))
    assert np.min(el0) < gs or np.max(ang0) > pt
    assert cons.propellant_kg > free.propellant_kg


def test_infeasible_descent_gives_a_clear_error():
    veh = opt_mod.Vehicle(exhaust_velocity_mps=VE)
    opt = opt_mod.Options(gravity="uniform", g_uniform=G_MOON, nodes=40, tf_bounds=(2.0, 60.0))
    init = {"position_m": [100.0, 0.0, 0.0], "velocity_mps": [-150.0, 0.0, 0.0], "mass_kg": 9000.0}
    term = {"position_m": [0.0, 0.0, 0.0], "velocity_mps": [0.0, 0.0, 0.0]}
    with pytest.raises(opt_mod.InfeasibleDescentError, match="no thrust history") as e:
        opt_mod.optimal_descent(init, term, veh, opt)
    assert isinstance(e.value, InputError)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("bad, match", [
    ({"gravity": "flat"}, "options.gravity"),
    ({"throttle": "max"}, "options.throttle"),
    ({"nodes": 3}, "options.nodes"),
    ({"tf_bounds": (10.0, 5.0)}, "options.tf_bounds"),
    ({"glide_slope_deg": 95.0}, "options.glide_slope_deg"),
])
def test_bad_options_are_refused(bad, match):
    with pytest.raises(InputError, match=match):
        opt_mod.Options(**bad)


def test_bad_states_and_vehicle_are_refused():
    term = {"position_m": [0.0, 0.0, 0.0], "velocity_mps": [0.0, 0.0, 0.0]}
    start = {"position_m": [1, 0, 0], "velocity_mps": [0, 0, 0], "mass_kg": 1e3}
    with pytest.raises(InputError, match="initial.mass_kg"):
        opt_mod.optimal_descent({"position_m": [1, 0, 0], "velocity_mps": [0, 0, 0]}, term, tf_guess=10.0)
    with pytest.raises(InputError, match="terminal"):
        opt_mod.optimal_descent(start, {"position_m": [0]}, tf_guess=10.0)
    with pytest.raises(InputError, match="tf_guess"):
        opt_mod.optimal_descent(start, term)
    with pytest.raises(InputError, match="min_thrust_pct"):
        opt_mod.Vehicle(min_thrust_pct=95.0)


def test_rotating_frame_model_agrees_with_an_inertial_kepler_conic():
    """The central model's frame conventions (left-handed [up, downrange, right], the Moon spinning
    about +right, surface-relative velocity) against an independent inertial propagation: the
    simulator's platform frame, XP through the site, the LM moving toward +ZP, spin about +YP."""
    from apollo_descent.lgc.ignition import kepler

    opt = opt_mod.Options()
    W, R = opt.omega, opt.site_radius_m
    r_loc = np.array([-40000.0, -440000.0, 1500.0])  # up, downrange, right (a braking-phase start)
    v_loc = np.array([420.0, 1635.0, 3.0])
    dt = 60.0

    def to_inertial(r, v, t):
        c, s = math.cos(W * t), math.sin(W * t)
        up = np.array([c, 0.0, -s])  # the site direction after rotating by W t about +YP
        along = np.cross(np.array([0.0, -1.0, 0.0]), up)  # orbit normal -YP cross up
        right = np.cross(along, up)
        Rin = R * up + r[0] * up + r[1] * along + r[2] * right
        w = np.array([0.0, W, 0.0])
        return Rin, v[0] * up + v[1] * along + v[2] * right + np.cross(w, Rin), (up, along, right)

    R0, V0, _ = to_inertial(r_loc, v_loc, 0.0)
    R1, V1, ok = kepler(R0, V0, dt, opt.mu)
    assert ok
    _, _, (up, along, right) = to_inertial(np.zeros(3), np.zeros(3), dt)
    d = R1 - R * up
    vrel = V1 - np.cross(np.array([0.0, W, 0.0]), R1)
    expect_r = np.array([d @ up, d @ along, d @ right])
    expect_v = np.array([vrel @ up, vrel @ along, vrel @ right])

    def rhs(_t, y):
        return np.concatenate([y[3:], opt_mod._central_accel(y[:3], y[3:], opt)[0]])

    out = solve_ivp(rhs, (0.0, dt), np.concatenate([r_loc, v_loc]), rtol=1e-11, atol=1e-6, method="DOP853")
    assert np.allclose(out.y[:3, -1], expect_r, atol=1e-3)
    assert np.allclose(out.y[3:, -1], expect_v, atol=1e-6)


def _fields(opt):
    import dataclasses

    return {f.name: getattr(opt, f.name) for f in dataclasses.fields(opt)}
