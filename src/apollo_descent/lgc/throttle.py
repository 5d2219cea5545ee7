"""THROT, the Throttle Routine (R-695 Figure 18, Eqs 18.1-18.15; docs/equations.md#fig-18).

THROT turns the guidance thrust-acceleration command into a signed count of DECA pulses, keeps the
thrust out of the forbidden band (HIGHCRIT, FMAX) by a four-policy hysteresis, and gives dead-beat
response inside the throttleable region by estimating the thrust at the sample instant
(FA = FP + δFA, Eq 18.3) and predicting the part of the next change the next interval average will
miss (δFA, Eqs 18.13-18.14).

Units: thrusts in percent of rated thrust K.FRATED (the report's notation), accelerations m/s^2,
mass kg, times s, the correction δFA also in newtons for the P66 ROD channel (Eq 13.1). The pulse
count is a float (signed; + raises thrust). Memory carried between passes (FCOLD, δFA%, time of the
last command) is returned to the caller, never kept here. The equation numbers inside the lost
figure are reconstructed to fit the report's prose (confidence medium); the content follows
the flown THROTTLE routine of Luminary 099/210.
"""

from __future__ import annotations

import math

from ..jit import kernel


@kernel
def pulses_from_percent(dpct, K):
    """Signed DECA pulse count (float) for a thrust increment ``dpct`` in percent of rated thrust.

    Rounded half away from zero (never -0.0).
    """
    # RECONSTRUCTED: R-695 says only "pulses" and the AGC's fixed-point conversion is not
    # reproduced; rounding to the nearest pulse keeps the error below half a pulse (0.013 %).
    x = dpct * K.FRATED / 100.0 / K.PULSE
    n = float(math.floor(abs(x) + 0.5))
    if x < 0.0 and n > 0.0:
        return -n
    return n


@kernel
def throttle_rate_percent(K):
    """DECA pulse rate in percent of rated thrust per second (RATE% of Eq 18.13, 85.86 %/s)."""
    return 100.0 * K.FRATE * K.PULSE / K.FRATED


@kernel
def throttle_policy(FC, FCOLD, FA, K):
    """Pick the thrusting policy of THROT (R-695 Fig 18, Eqs 18.4-18.9).

    All thrusts in percent of rated thrust. Returns the thrust command reset to what the
    engine will really do, the augment FCAUG that drives the DECA in or out of saturation, and the
    policy number (1 initiate maximum thrust, 2 continue throttling, 3 initiate throttling,
    4 retain maximum thrust).
    """
    if FCOLD <= K.HIGHCRIT:             # last pass: throttling in the permitted region
        if FC > K.HIGHCRIT:             # policy 1: initiate maximum thrust
            FC = K.FMAX                 # (18.4)
            FCAUG = K.FEXT              # (18.5)
            policy = 1
        else:                           # policy 2: continue throttling
            FCAUG = 0.0                 # (18.6)
            policy = 2
    else:                               # last pass: at maximum thrust
        if FC <= K.LOWCRIT:             # policy 3: initiate throttling
            FCAUG = FA - K.FSAT         # (18.7) unwind the count above the mechanical stop
            policy = 3
        else:                           # policy 4: retain maximum thrust
            FC = FA                     # (18.8)
            FCAUG = K.FEXT              # (18.9)
            policy = 4
    return FC, FCAUG, policy


@kernel
def throt(AFC, AFP, MASS, dFApct_prev, FCOLD, t_SI, t, DT, t_last_cmd, K):
    """One THROT pass (R-695 Fig 18, Eqs 18.1-18.15).

    Inputs:
      AFC          |AFCP|, guidance thrust-acceleration magnitude command, m/s^2
      AFP          measured thrust acceleration magnitude, |ΔV_pipa|/DT averaged over the last
                   sample interval, m/s^2
      MASS         mass estimate, kg
      dFApct_prev  δFA% of the previous pass, percent of rated thrust
      FCOLD        thrust command of the previous pass, percent
      t_SI         sample instant (PIPA read) of AFP and of the navigated state, s
      t            time the pulse train starts (THROT output time), s
      DT           guidance sample interval, 2 s (1 s in P66), s
      t_last_cmd   time of the last throttle command, s
      K            LGCConstants

    Returns ``(npulses, FC, FCOLD_new, dFApct, dFA_N, FA, policy)``: the signed DECA pulse count of
    ΔFC (float), the command after the policy reset (percent), the new FCOLD (percent), δFA in
    percent and in newtons (the P66 ROD input, Eq 13.1), the sample-instant thrust FA (percent) and
    the policy number 1..4.
    """
    # (18.1) FC% = 100 MASS AFCP / F_RATED, guidance thrust command (GTC)
    FC = 100.0 * MASS * AFC / K.FRATED
    # (18.2) FP% = 100 MASS AFP / F_RATED, measured (interval-average) thrust
    FP = 100.0 * MASS * AFP / K.FRATED
    # (18.3) FA% = FP% + δFA%_prev, sample-instant thrust; the correction only belongs to a
    #        recent throttle change ([L099] adds it only if the last command is younger than 3 s)
    if t - t_last_cmd < K.RECENTTHROT:
        FA = FP + dFApct_prev
    else:
        FA = FP
    # (18.4)-(18.9) policy selection
    FC, FCAUG, policy = throttle_policy(FC, FCOLD, FA, K)
    # (18.10) ΔFA% = FC% - FA%, actual thrust increment expected
    dFA = FC - FA
    # (18.11) FCOLD% = FC%
    FCOLD_new = FC
    # (18.12) ΔFC% = ΔFA% + FCAUG%, thrust increment command, sent as pulses at K.FRATE
    dFC = dFA + FCAUG
    npulses = pulses_from_percent(dFC, K)
    # (18.13) LAG = (t - t_SI) + τ_DPS + |ΔFA%|/(2 RATE%)   (LAG ignores FCAUG, as R-695 notes)
    LAG = (t - t_SI) + K.THROTLAG + abs(dFA) / (2.0 * throttle_rate_percent(K))
    # (18.14) δFA% = ΔFA% LAG/Δt
    dFApct = dFA * LAG / DT
    # (18.15) δFA = δFA% F_RATED/100, newtons
    dFA_N = dFApct * K.FRATED / 100.0
    return npulses, FC, FCOLD_new, dFApct, dFA_N, FA, policy


@kernel
def throttle_up_init(K):
    """What the LGC does at throttle-up (GUIDTIME = TIG + 26 s; [L099/L210 FLATOUT], docs/equations.md#sequencing).

    Returns ``(npulses, FCOLD, dFApct)``: FEXT worth of DECA pulses (4096, driving the DECA into
    saturation from minimum thrust), FCOLD = 0 % and δFA% = 0, so that the first guided THROT pass
    takes policy 1 and the following ones policy 4. The caller records the command time.
    """
    return pulses_from_percent(K.FEXT, K), 0.0, 0.0
