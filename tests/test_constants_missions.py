"""The constant sets of the later flight programs (issue 18), each value with its source.

[L116]/[L210] the virtualagc Luminary116/Luminary210 listings (CONTROLLED_CONSTANTS.agc,
ERASABLE_ASSIGNMENTS.agc); [PADnn] the flown Apollo nn erasable load as decoded by ground/padload.py
and tabulated in docs/equations.md#missions; [R695] the report. Values pinned literally: a change
must be deliberate.
"""

import math

import pytest

from apollo_descent.lgc.constants import (
    CONSTANT_SETS,
    F_RATED,
    LUMINARY099,
    LUMINARY116,
    LUMINARY178,
    LUMINARY210,
    PULSE_N,
    R695,
    constant_set,
)

DEG = math.pi / 180.0
FSAT_FLOWN = 100.0 * 3841 * PULSE_N / F_RATED  # FMAXODD DEC +3841 in L099, L116 and L210


def test_names():
    assert {"luminary116", "luminary178", "luminary210"} <= set(CONSTANT_SETS)
    assert constant_set("luminary210") == LUMINARY210
    with pytest.raises(ValueError, match="luminary116"):
        constant_set("luminary999")


def test_luminary116_program_constants():
    assert LUMINARY116.THROTLAG == 0.20  # [L116] THROTLAG DEC +20 (cs)
    assert LUMINARY116.FSAT == pytest.approx(103.06, abs=0.01)  # [L116] FMAXODD 3841 pulses
    assert LUMINARY116.FMAX == pytest.approx(93.03, abs=0.01)  # [L116] FMAXPOS 3467 pulses
    assert LUMINARY116.P65_AUTO == 1.0 and LUMINARY116.P66_AUTO_HORIZONTAL == 0.0  # Luminary 1B: as 099


def test_luminary116_pad_words():
    K = LUMINARY116
    assert K.LEADTIME == 2.24  # [PAD12] 77743 = -224 cs stored
    assert K.DELTTFAP == -90.0  # [PAD12] 75632; equations.md#missions -90 s
    assert K.LAGROD == pytest.approx(0.41333 * 1.5, abs=1e-6)  # [PAD12] LAG/TAU 0.41333, TAUROD 1.5 s
    assert K.TAUVERT == 8.0  # [PAD12] 01440 = 800 cs
    assert K.TCGFAPPR == 6.0  # [PAD12] 00113 x 8 cs
    assert K.DELQFIX == 60.94  # [PAD12]; equations.md#missions 60.9 m
    assert K.LRVMAX == 609.4  # [PAD12]; equations.md#missions 609.4 m/s
    assert K.LRBETA1 == pytest.approx(24.01 * DEG)  # [PAD12] 04211 (LM-6)


def test_luminary210_program_constants():
    K = LUMINARY210
    assert K.THROTLAG == 0.08  # [L210] THROTLAG DEC +8 "+0.08 SECONDS"
    assert K.FSAT == pytest.approx(FSAT_FLOWN)  # [L210] FMAXODD
    assert K.DAZ == K.DEL == pytest.approx(1.0 * DEG)  # [L210 AZEACH = ELEACH]
    assert K.P66_AUTO_HORIZONTAL == 1.0 and K.P65_AUTO == 0.0  # [L210] P66 horizontal channel, no P65
    assert K.HLROFF == 15.24  # [L210] HLROFF 50 ft
    assert (K.LRALPHA, K.LRBETA1, K.LRALPHA2, K.LRBETA2) == pytest.approx((6 * DEG, 24 * DEG, 6 * DEG, 0.0))


def test_luminary210_pad_words():
    K = LUMINARY210
    assert K.LEADTIME == 2.24 and K.TENDBRAK == 62.0 and K.TENDAPPR == 12.0  # [PAD15], equations.md#missions
    assert K.DELTTFAP == -90.0  # [PAD15] (Apollo 16/17: -70 s, scenario pad words)
    assert K.LAGROD == pytest.approx(0.35, abs=1e-4)  # [PAD15] LAG/TAU 0.23333 x 1.5 s = R-695's 0.35 s
    assert K.TAUHZ == 5.0 and K.QHZ == 0.40002  # [PAD15] 07640, 14632; equations.md#missions TAUHZ 5 s
    assert K.DELQFIX == 30.5 and K.LRVMAX == 761.7  # [PAD15]; equations.md#missions
    assert K.VELTEST_BASE == 0.762  # [PAD15] VELBIAS = 2.5 ft/s
    assert K.HIGHCRIT == pytest.approx(63.0, abs=0.05) and K.LOWCRIT == pytest.approx(57.0, abs=0.05)
    assert K.FMAX66 == 28023.8 and K.FMIN66 == 4359.3  # [PAD15] MAXFORCE/MINFORCE
    assert K.TCGFAPPR == 6.0  # [PAD15]


def test_luminary178_is_210_with_apollo14_words():
    # RECONSTRUCTED: no listing of 178; the Apollo 14 load decodes with the 1E assignments
    assert LUMINARY178.DELQFIX == 152.4 and LUMINARY178.LRVMAX == 761.7  # [PAD14]; equations.md#missions
    same = [f for f in LUMINARY210._fields if f not in ("DELQFIX", "LRVMAX", "DELTTFAP")]
    assert all(getattr(LUMINARY178, f) == getattr(LUMINARY210, f) for f in same)


def test_deca_saturation_beyond_the_stop_for_scale_errors():
    """Issue 18: the saturation command must stay beyond the 93 % stop for any expected DECA scale error.
    The flown FMAXODD tolerates -9.7 %; R-695's 'about 99 %' (still the r695 set's value: the change is
    left to the lead, it re-targets r695) only -6 %."""
    for K in (LUMINARY099, LUMINARY116, LUMINARY178, LUMINARY210):
        assert K.FSAT == pytest.approx(FSAT_FLOWN)
        assert K.FSAT * (1 - 0.08) > K.FMAX  # -8 % scale error still reaches the stop
    assert R695.FSAT * (1 - 0.08) < R695.FMAX  # the defect: 99 % x 0.92 = 91 % < 93 %
