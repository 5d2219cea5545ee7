"""THROT (R-695 Fig 18, Eqs 18.1-18.15; docs/equations.md#fig-18).

The closed-loop checks use a small DECA/DPS plant written here (docs/equations.md#deca-dps: DECA counter integrating
pulses at 3200/s, clamped at the saturation count; thrust = min(floor + counter, FMAX) through a
first-order lag), so they do not depend on the simulator's world/engine module.
"""

from __future__ import annotations

import math

import pytest

from apollo_descent.lgc.constants import LUMINARY099, R695
from apollo_descent.lgc.throttle import (
    pulses_from_percent,
    throt,
    throttle_policy,
    throttle_rate_percent,
    throttle_up_init,
)

FLOOR = 11.0  # %, DPS thrust at DECA count 0 (manual-throttle floor), docs/equations.md#deca-dps


class DecaDps:
    """Test plant in percent of rated thrust: DECA counter + DPS first-order lag (docs/equations.md#deca-dps).

    The lag is integrated exactly for a piecewise-linear input (first-order hold), so interval
    averages are exact to the step size's effect on the ramp ends only.
    """

    def __init__(self, K, F0, tau=None, floor=FLOOR):
        self.K = K
        self.floor = floor
        self.tau = K.THROTLAG if tau is None else tau
        self.cmax = K.FSAT - floor
        self.C = min(max(F0 - floor, 0.0), self.cmax)
        self.F = min(floor + self.C, K.FMAX)
        self.R = 0.0  # pulses still to be issued, in percent
        self.rate = throttle_rate_percent(K)

    def command(self, npulses):
        """A new THROTTLE output replaces the pulses not yet issued ([L099 THROTTLE])."""
        self.R = npulses * self.K.PULSE * 100.0 / self.K.FRATED

    def advance(self, duration, dt=0.01):
        """Run ``duration`` seconds; return the integral of the actual thrust (percent * s)."""
        n = max(1, int(round(duration / dt)))
        h = duration / n
        integ = 0.0
        for _ in range(n):
            u0 = min(self.floor + self.C, self.K.FMAX)
            move = max(-self.rate * h, min(self.rate * h, self.R))
            self.R -= move
            self.C = min(max(self.C + move, 0.0), self.cmax)
            u1 = min(self.floor + self.C, self.K.FMAX)
            if self.tau > 0.0:
                r = (u1 - u0) / h
                e = math.exp(-h / self.tau)
                c0 = self.F - u0 + r * self.tau
                integ += 0.5 * (u0 + u1) * h - r * self.tau * h + c0 * self.tau * (1.0 - e)
                self.F = u1 - r * self.tau + c0 * e
            else:
                integ += 0.5 * (u0 + u1) * h
                self.F = u1
        return integ


def fly_throt(K, commands, engine, FCOLD, dFApct, t_last_cmd=-1.0e9, pre_pulses=None, MASS=12000.0,
              DT=2.0, delay=0.2, dt=0.01):
    """Run THROT passes against ``engine`` for a list of thrust commands (percent).

    Sample instants t_SI = 0, DT, 2 DT, ...; THROT output ``delay`` s after each. The engine is
    steady before t = -DT, unless ``pre_pulses`` are issued at -DT + delay (throttle-up).
    Returns one dict per pass: policy, FA, FC, npulses, and F_next (true thrust at the next
    sample instant).
    """
    if pre_pulses is None:
        integ_prev = engine.F * DT
    else:
        integ_prev = engine.advance(delay, dt)
        engine.command(pre_pulses)
        t_last_cmd = -DT + delay
        integ_prev += engine.advance(DT - delay, dt)
    out = []
    t_SI = 0.0
    for FCcmd in commands:
        AFP = integ_prev / DT * K.FRATED / 100.0 / MASS
        AFC = FCcmd * K.FRATED / 100.0 / MASS
        integ = engine.advance(delay, dt)
        t = t_SI + delay
        npulses, FC, FCOLD, dFApct, dFA_N, FA, policy = throt(
            AFC, AFP, MASS, dFApct, FCOLD, t_SI, t, DT, t_last_cmd, K
        )
        engine.command(npulses)
        t_last_cmd = t
        integ += engine.advance(DT - delay, dt)
        out.append(dict(policy=policy, FA=FA, FC=FC, npulses=npulses, F_next=engine.F))
        integ_prev = integ
        t_SI += DT
    return out


# ---- policy logic (18.4-18.9) -----------------------------------------------------------------


@pytest.mark.parametrize(
    "K, FC, FCOLD, expected",
    [
        # in the permitted region last pass: go to maximum only above HIGHCRIT
        (R695, 65.0, 40.0, 2),
        (R695, 65.01, 40.0, 1),
        (R695, 64.0, 65.0, 2),
        (LUMINARY099, 63.0, 40.0, 2),
        (LUMINARY099, 63.05, 40.0, 1),
        (LUMINARY099, 64.0, 40.0, 1),
        # at maximum last pass: leave only at or below LOWCRIT
        (R695, 57.01, 93.0, 4),
        (R695, 57.0, 93.0, 3),
        (R695, 64.0, 93.0, 4),
        (LUMINARY099, 57.01, 93.0, 4),
        (LUMINARY099, 56.0, 93.0, 3),
    ],
)
def test_hysteresis_policies(K, FC, FCOLD, expected):
    FA = 92.8
    FCr, FCAUG, policy = throttle_policy(FC, FCOLD, FA, K)
    assert policy == expected
    if policy == 1:
        assert FCr == pytest.approx(93.03, abs=0.01) and FCAUG == pytest.approx(109.9, abs=0.05)
    elif policy == 2:
        assert FCr == FC and FCAUG == 0.0
    elif policy == 3:
        assert FCr == FC and FCAUG == pytest.approx(FA - K.FSAT, abs=1e-12)
    else:
        assert FCr == FA and FCAUG == pytest.approx(109.9, abs=0.05)


def test_constants_in_percent():
    assert R695.FMAX == pytest.approx(93.03, abs=0.01)  # 3467 pulses
    assert R695.FEXT == pytest.approx(109.91, abs=0.01)  # 4096 pulses
    assert LUMINARY099.FSAT == pytest.approx(103.06, abs=0.01)  # 3841 pulses
    assert throttle_rate_percent(R695) == pytest.approx(85.86, abs=0.01)  # 40 102 N/s


def test_throttle_up_init():
    npulses, FCOLD, dFApct = throttle_up_init(R695)
    assert npulses == 4096.0 and FCOLD == 0.0 and dFApct == 0.0


# ---- unwind (18.7), checklist item 12 ---------------------------------------------------------


def test_unwind_pulses_luminary099():
    K = LUMINARY099
    FA = K.FMAX  # DPS at the mechanical stop, 3467 pulses
    _, FCAUG, policy = throttle_policy(50.0, 93.0, FA, K)
    assert policy == 3
    # (FA - FSAT) converted: 3467 - 3841 = -374 pulses
    assert pulses_from_percent(FCAUG, K) == -374.0
    # the whole command takes the counter from saturation to FC: FC - FSAT
    MASS = 12000.0
    AFC = 50.0 * K.FRATED / 100.0 / MASS
    AFP = FA * K.FRATED / 100.0 / MASS
    npulses, FC, FCOLD, *_ = throt(AFC, AFP, MASS, 0.0, 93.0, 0.0, 0.2, 2.0, -10.0, K)
    assert npulses == round((50.0 - K.FSAT) * K.FRATED / 100.0 / K.PULSE)
    assert npulses == pytest.approx(50.0 * 46706.0 / 100.0 / 12.532 - 3841.0, abs=1.0)
    assert FC == 50.0 and FCOLD == 50.0


def test_unwind_pulses_r695():
    K = R695
    _, FCAUG, policy = throttle_policy(50.0, 93.0, 92.0, K)
    assert policy == 3
    # (92 - 99) % of 46 706 N / 12.532 N = -260.9 -> -261 pulses
    assert pulses_from_percent(FCAUG, K) == -261.0


# ---- δFA worked case (18.13-18.15), checklist item 13 -------------------------------------------


def test_dfa_worked_case():
    K = R695
    MASS = 10000.0
    AFC = 0.40 * 46706.0 / MASS  # FC = 40 %
    AFP = 0.30 * 46706.0 / MASS  # FP = 30 %
    t_SI, t, DT = 100.0, 100.2, 2.0
    npulses, FC, FCOLD, dFApct, dFA_N, FA, policy = throt(AFC, AFP, MASS, 0.0, 30.0, t_SI, t, DT, 90.0, K)
    assert policy == 2 and FA == pytest.approx(30.0) and FC == pytest.approx(40.0)
    # by hand: ΔFA = 10 % = 4670.6 N; rate = 3200 pulses/s * 12.532 N = 40 102 N/s
    dFA = 4670.6
    rate = 3200.0 / 0.0797959872
    expected = dFA * ((t - t_SI) + 0.08 + abs(dFA) / (2.0 * rate)) / DT
    assert dFA_N == pytest.approx(expected, rel=1e-12)
    assert dFA_N == pytest.approx(789.88, abs=0.01)
    assert dFApct == pytest.approx(100.0 * expected / 46706.0, rel=1e-12)
    # 10 % of rated thrust in pulses: 4670.6 / 12.532 = 372.7 -> 373
    assert npulses == 373.0


def test_dfa_added_only_after_recent_command():
    K = R695
    MASS = 10000.0
    AFC = 0.40 * 46706.0 / MASS
    AFP = 0.30 * 46706.0 / MASS
    # last command 2 s ago: FA = FP + δFA_prev
    out = throt(AFC, AFP, MASS, 1.5, 30.0, 10.0, 10.2, 2.0, 8.2, K)
    assert out[5] == pytest.approx(31.5)
    # last command 3.2 s ago: no correction
    out = throt(AFC, AFP, MASS, 1.5, 30.0, 10.0, 10.2, 2.0, 7.0, K)
    assert out[5] == pytest.approx(30.0)


def test_negative_step_gives_negative_pulses_and_correction():
    K = R695
    MASS = 10000.0
    out = throt(0.20 * 46706.0 / MASS, 0.30 * 46706.0 / MASS, MASS, 0.0, 30.0, 0.0, 0.2, 2.0, -5.0, K)
    npulses, FC, FCOLD, dFApct, dFA_N, FA, policy = out
    assert npulses == -373.0 and dFApct < 0.0 and dFA_N < 0.0
    assert dFA_N == pytest.approx(-789.88, abs=0.01)


# ---- closed loop with the DECA/DPS plant ----------------------------------------------------------


@pytest.mark.parametrize("K", [R695, LUMINARY099])
def test_dead_beat_inside_permitted_region(K):
    eng = DecaDps(K, 40.0)
    out = fly_throt(K, [50.0, 50.0, 50.0, 30.0, 30.0, 30.0], eng, FCOLD=40.0, dFApct=0.0)
    assert [o["policy"] for o in out] == [2] * 6
    # the step is reached within one pass, and the next pass's sample-instant estimate FA is right
    assert out[0]["F_next"] == pytest.approx(50.0, abs=0.01)
    assert out[1]["FA"] == pytest.approx(50.0, abs=0.02)
    assert abs(out[1]["npulses"]) <= 1.0
    assert out[3]["F_next"] == pytest.approx(30.0, abs=0.01)
    assert out[4]["FA"] == pytest.approx(30.0, abs=0.02)
    assert abs(out[4]["npulses"]) <= 1.0


def test_without_dfa_the_estimate_is_wrong():
    """δFA is what makes it dead-beat: without it FA misses the step by ΔFA·LAG/Δt."""
    K = R695._replace(RECENTTHROT=0.0)
    eng = DecaDps(K, 40.0)
    out = fly_throt(K, [50.0, 50.0], eng, FCOLD=40.0, dFApct=0.0)
    LAG = 0.2 + 0.08 + 10.0 / (2.0 * throttle_rate_percent(K))
    assert out[1]["FA"] == pytest.approx(50.0 - 10.0 * LAG / 2.0, abs=0.02)


@pytest.mark.parametrize("K", [R695, LUMINARY099])
def test_hysteresis_sequence_from_throttle_up(K):
    """Checklist item 11: at max thrust until FC <= 57 %, to max when FC > HIGHCRIT."""
    eng = DecaDps(K, FLOOR)
    npulses, FCOLD, dFApct = throttle_up_init(K)
    hi = K.HIGHCRIT
    at_hi = hi - 1e-9  # HIGHCRIT itself, less the round trip through m/s^2
    cmds = [80.0, 80.0, 60.0, 57.2, 57.0, 57.0, 57.0, 45.0, hi - 0.5, at_hi, hi + 0.5, hi + 0.5, 70.0]
    out = fly_throt(K, cmds, eng, FCOLD, dFApct, pre_pulses=npulses)
    assert [o["policy"] for o in out] == [1, 4, 4, 4, 3, 2, 2, 2, 2, 2, 1, 4, 4]
    # at the mechanical stop (the DPS lag tail after a policy-1 step is below 0.02 %)
    for i in (0, 1, 2, 3, 10, 11, 12):
        assert out[i]["F_next"] == pytest.approx(K.FMAX, abs=0.02)
    # one pass after recovery the estimate FA is off by up to ~2 % (LAG ignores FCAUG), corrected
    # on the next pass; then dead-beat (to the 0.027 % pulse quantum)
    assert out[4]["F_next"] == pytest.approx(57.0, abs=0.03)
    assert abs(out[5]["FA"] - 57.0) < 2.5
    assert out[6]["F_next"] == pytest.approx(57.0, abs=0.03)
    assert out[7]["F_next"] == pytest.approx(45.0, abs=0.03)
    assert out[8]["F_next"] == pytest.approx(hi - 0.5, abs=0.03)
    assert out[9]["F_next"] == pytest.approx(hi, abs=0.03)


def test_policy_three_fa_error_after_recovery():
    """docs/equations.md#fig-18: LAG ignores FCAUG, so the first pass after recovery overestimates the thrust
    (by ~1 % with FSAT = 99 %) and the following passes correct it."""
    K = R695
    eng = DecaDps(K, 93.0)
    eng.C = eng.cmax  # counter saturated
    out = fly_throt(K, [56.0] * 5, eng, FCOLD=93.0, dFApct=0.0)
    assert [o["policy"] for o in out] == [3, 2, 2, 2, 2]
    assert out[0]["F_next"] == pytest.approx(56.0, abs=0.02)  # the unwind itself is exact
    # the counter spends (FSAT - FMAX)/RATE s above the stop: thrust unchanged for that long
    err = out[1]["FA"] - out[0]["F_next"]
    assert err == pytest.approx((56.0 - 93.03) * -((99.0 - 93.03) / 85.86) / 2.0, abs=0.02)
    assert 1.2 < err < 1.4
    assert out[2]["FA"] == pytest.approx(out[1]["F_next"], abs=0.01)  # estimate right again
    assert out[3]["F_next"] == pytest.approx(56.0, abs=0.02)
    assert out[4]["F_next"] == pytest.approx(56.0, abs=0.02)
