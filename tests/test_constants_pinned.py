"""Every value of every onboard constant set, written out here from its source (NOT read from the code).

Sources (docs/equations.md#conventions): [R695 ...] the R-695 text, section named; [PAD11 addr] the flown
Apollo 11 erasable load, octal address (docs/equations.md#apollo11-load); [L099 name] a Luminary 099 listing
symbol (CONTROLLED_CONSTANTS.agc, SERVICER.agc, THROTTLE_CONTROL_ROUTINES.agc);
[L210 name] the Luminary 210 listing; [NASSP] community pad loads (plausibility only);
[RECON] a reconstruction choice documented in lgc/constants.py (value pinned so that it cannot drift).
Values are given in the source's own units and converted here with exact factors.

The set of constant-set names and the set of fields are pinned too: a new constant set (or a new
field) without a row here fails ``test_every_set_and_field_is_pinned``.
"""

from __future__ import annotations

import math

import pytest

from apollo_descent.lgc import constants as consts

FT = 0.3048  # m, exact
DEG = math.pi / 180.0
F_RATED = 46706.0  # N [R695 Throttle Routine] 10 500 lbf
PULSE = 1.0 / 0.0797959872  # N per DECA bit [L099 SCALEFAC 0.0797960 bit/N]; R-695 "about 12.5 N"
GM_P66 = 1.62292  # m/s^2 [L210 GHZ]


def pulses_pct(n):
    """Percent of rated thrust of n DECA bits."""
    return 100.0 * n * PULSE / F_RATED


#: fields whose value is the same in every set known so far, with the source
COMMON = {
    "DEPRCRIT": (-0.02, "R695 P63,P64 Guidance Algorithm: LOSP_X <= -0.02; L099 DEPRCRIT"),
    "PROJMAX": (math.cos(65.0 * DEG), "R695: pure LOS for theta_LPD <= 65 deg; L099 PROJMAX"),
    "PROJMIN": (math.cos(75.0 * DEG), "R695: pure forward for theta_LPD >= 75 deg; L099 PROJMIN"),
    "PRECROOT": (2.0 ** -7, "L099 PRECROOT = BIT8 (2^-7)"),
    "MAXROOTITER": (8.0, "L099 ROOTPSRS iteration cap"),
    "HORIZ_LIMIT": (1.0, "L099/L131/L210 AFCCALC2 horizontal-priority limiting on"),
    "HIGHESTF": (43454.7, "L099 HIGHESTF (listing comment FMAX 4.34546769E+4 N)"),
    "GAINBRAK": (1.0, "R695 frame erection K = 1 in P63; PAD11 2432 octal 37777 37777"),
    "GAINAPPR": (0.0, "R695 K = 0 in P64"),
    "TCGFBRAK": (30.0, "PAD11 2434: 30 s"),
    "TCGIBRAK": (900.0, "PAD11 2435: 900 s"),
    "TCGFAPPR": (30.0, "PAD11 2470: 30 s"),
    "TCGIAPPR": (200.0, "PAD11 2471: 200 s"),
    "TENDBRAK": (62.0, "PAD11 3423: 62 s (R695: targets projected ~60 s beyond the terminus)"),
    "TENDAPPR": (12.0, "PAD11 3424: 12 s (R695: P66 10 s before the target point)"),
    "TREDES_MARGIN": (4.0, "L099 TREDES = 0 at |T| = TCGFAPPR + 4 s"),
    "GUIDMODE_BRAK": (0.0, "R695/L099: the explicit Eq 11 as flown"),
    "GUIDMODE_APPR": (0.0, "R695/L099: the explicit Eq 11 as flown"),
    "KR_BRAK": (12.0, "R695 Guidance Equation Derivation: K_R = 12"),
    "KV_BRAK": (-6.0, "R695 Guidance Equation Derivation: K_V = -6"),
    "KR_APPR": (12.0, "R695 K_R = 12"),
    "KV_APPR": (-6.0, "R695 K_V = -6"),
    "TCRIT_BRAK": (0.0, "R695 Eq 12 jerk criterion, as flown"),
    "TCRIT_APPR": (0.0, "R695 Eq 12 jerk criterion, as flown"),
    "ZOOMTIME": (26.0, "R695 P63 Ignition Algorithm: 26 s; PAD11 3422"),
    "AFTRIM": (0.350133, "L099 TRIMACCL, m/s^2"),
    "GUIDDURN": (664.4, "L099 GUIDDURN, s"),
    "DDUMCRIT": (0.08, "L099 DDUMCRIT, s"),
    "IGN_MAXITER": (40.0, "L099 ignition iterations before alarm 1412"),
    "ULLAGE": (7.5, "R695 P63 Ignition Algorithm: RCS ullage 7.5 s"),
    "V2FG_X": (-3.0 * FT, "PAD11 2510: -3.0 ft/s"),
    "TAUVERT": (10.0, "PAD11 2516: 10 s"),
    "TAUHZ": (5.0, "R695 Constraints: '5 s used by the P66 algorithm'"),
    "QHZ": (0.40, "NASSP pad word 0o14632 = 0.40002"),
    "AHZLIM": (GM_P66 * math.tan(20.0 * DEG), "R695 P66 Horizontal Guidance: 20 deg tilt limit x L210 GHZ"),
    "GHZ": (GM_P66, "L210 GHZ 1.62292 m/s^2"),
    "TAUROD": (1.5, "R695 P66 Vertical (ROD) Guidance: 1.5 s; PAD11 2540"),
    "RODSCALE": (1.0 * FT, "PAD11 2537: 1 ft/s per click (R695 0.3 m/s)"),
    "FRATED": (F_RATED, "R695 Throttle Routine: 46 706 N"),
    "LOWCRIT": (57.0, "R695 57 %; PAD11 2506 2124 bits = 57.0 %"),
    "FMAX": (pulses_pct(3467), "L099 FMAXPOS 3467 bits = 93.0 % (R695 ~93 %)"),
    "FEXT": (pulses_pct(4096), "L099 FEXTRA 4096 bits"),
    "PULSE": (PULSE, "L099 SCALEFAC 0.0797960 bit/N"),
    "FRATE": (3200.0, "R695 3200 pulse/s; L099 32 per cs"),
    "RECENTTHROT": (3.0, "L099 THROTTLE: dFA only if the last command is younger than 3 s"),
    "DPSVEX": (2955.89, "L099 DPSVEX -2.95588868E+1 B-5 m/cs"),
    "GAINFLTR": (0.2, "L099/L210 GAINFLTR, LM alone"),
    "DUNFVLIM": (0.007, "R695 Powered-flight Attitude-maneuver Routine: 7 mrad per 2 s"),
    "UNFVLIM": (0.129, "R695: 129 mrad total excursion limit"),
    "DOTSWFMX": (math.cos(15.0 * DEG) ** 2, "L099 DOTSWFMX decodes to cos^2 15 deg"),
    "GIMBAL_LIMIT": (70.0 * DEG, "R695: middle-gimbal boundary 70 deg"),
    "DAMAX": (20.0 * DEG, "R695: 20 deg per 2 s per axis"),
    "FLAGCRIT": (45.0 * DEG, "R695: Y/Z gimbal change > 45 deg inhibits X rotation"),
    "DELERLIM": (10.0 * DEG, "L210 comment: 10 deg"),
    "XOVERRIDE_ALT": (30000.0 * FT, "L099 SERVICER 30KFT"),
    "LR_READ_ALT": (50000.0 * FT, "L099 ALTCRIT table 50KFT"),
    "LR_VEL_SPEED": (2000.0 * FT, "L099 2KFT/SEC"),
    "LRHMAX": (50000.0 * FT, "PAD11 3420: 15 240 m (50 000 ft)"),
    "LRWH": (0.35, "PAD11 3421"),
    "DELQFIX": (200.0 * FT, "PAD11 2520 / NASSP A11-13: 200 ft"),
    "LRVF": (200.0 * FT, "PAD11 2527: 200 ft/s"),
    "LRWV": (0.30, "PAD11 2530-32"),
    "LRWVF": (0.20, "PAD11 2533-35"),
    "LRWVFF": (0.10, "PAD11 2536"),
    "HSCAL": (0.32888, "L099 HSCAL 1.079 ft/bit"),
    "VXSCAL": (-0.196291, "L099 VXSCAL 0.644 ft/s/bit, sign reversed"),
    "VYSCAL": (0.369418, "L099 VYSCAL 1.212 ft/s/bit"),
    "VZSCAL": (0.264201, "L099 VZSCAL 0.8668 ft/s/bit"),
    "RPCRTIME": (62.0, "PAD11 3427: 62 s"),
    "STILBAD": (2.0, "L099 SETPOS1: 2 readings (4 s)"),
    "POS2_TIMEOUT": (22.0, "L099 POS2CHK, alarm 523"),
}

#: per set: the fields that differ between the sets, with the source
PINS = {
    "r695": {
        **COMMON,
        "LEADTIME": (2.2, "R695 Nomenclature: LEADTIME about 2.2 s"),
        "DAZ": (1.0 * DEG, "R695 Landing-Site Redesignation: 1 deg per click; L210 AZEACH"),
        "DEL": (1.0 * DEG, "R695 1 deg per click; L210 ELEACH"),
        "DELTTFAP": (-120.0, "equations.md#sequencing: TAPI - TBRF for the typical set"),
        "REDES_UNTIL_P66": (1.0, "R695: redesignation 'can be continued until initiation of P66'"),
        "P66_AUTO_HORIZONTAL": (1.0, "R695 Fig 12 automatic horizontal channel; L210 P66HZ"),
        "P65_AUTO": (0.0, "R695: P64 ends into P66"),
        "LAGROD": (0.35, "R695 P66 Vertical (ROD) Guidance: effective transport lag 0.35 s"),
        "FMAX66": (0.65 * F_RATED, "R695 permitted region upper bound 65 %"),
        "FMIN66": (0.11 * F_RATED, "R695 minimum thrust 11 %"),
        "HIGHCRIT": (65.0, "R695 Throttle Routine: return band to 65 %"),
        "FSAT": (99.0, "R695 Throttle Routine: DECA saturation about 99 %"),
        "THROTLAG": (0.08, "R695 Throttle Routine: DPS thrust time constant 0.08 s"),
        "ALT_TEST_DIV": (4.0, "L210 DELQFIX + HCALC/4"),
        "LRVMAX": (2500.0 * FT, "NASSP/pad loads A14-17: 2500 ft/s"),
        "VELTEST_BASE": (2.5 * FT, "L210 VELBIAS pad load 2.5 ft/s"),
        "LRALPHA": (6.0 * DEG, "NASSP/LM-6 nominal alpha 6 deg"),
        "LRBETA1": (24.0 * DEG, "NASSP antenna tilt 24 deg in position 1"),
        "LRALPHA2": (6.0 * DEG, "NASSP nominal alpha 6 deg"),
        "LRBETA2": (0.0, "NASSP 0 deg in position 2"),
        "HLROFF": (50.0 * FT, "L210 table 50FT: LR incorporation off below 50 ft"),
    },
    "luminary099": {
        **COMMON,
        "LEADTIME": (2.24, "PAD11 3426: -2.24 s stored (LGC sign negative)"),
        "DAZ": (2.0 * DEG, "L099 AZEACH: 2 deg"),
        "DEL": (0.5 * DEG, "L099 ELEACH: 0.5 deg"),
        "DELTTFAP": (-110.0, "PAD11 3425: -110 s"),
        "REDES_UNTIL_P66": (0.0, "L099 TREDES gate"),
        "P66_AUTO_HORIZONTAL": (0.0, "L099: no automatic P66 horizontal channel (added for Apollo 13)"),
        "P65_AUTO": (1.0, "L099 P64 -> P65 automatic velocity nulling"),
        "LAGROD": (0.41333 * 1.5, "PAD11 2542 LAG/TAU = 0.41333 x TAUROD 1.5 s"),
        "FMAX66": (28023.8, "PAD11/NASSP MAXFORCE (raw octal 00013 06551)"),
        "FMIN66": (4359.3, "PAD11/NASSP MINFORCE (raw octal 00001 27631)"),
        "HIGHCRIT": (pulses_pct(2348), "PAD11 2507: 2348 bits = 63.0 %"),
        "FSAT": (pulses_pct(3841), "L099 FMAXODD 3841 bits = 103 %"),
        "THROTLAG": (0.2, "L099 THROTLAG 'TAU (TH)' 0.2 s"),
        "ALT_TEST_DIV": (8.0, "L099 SERVICER: DELQFIX + H/8"),
        "LRVMAX": (2000.0 * FT, "PAD11 2526: 2000 ft/s"),
        "VELTEST_BASE": (7.5 * FT, "L099 SERVICER: 7.5 FT/SEC"),
        "LRALPHA": (5.88 * DEG, "PAD11 2522: 5.88 deg (LM-5)"),
        "LRBETA1": (23.95 * DEG, "PAD11 2523: 23.95 deg"),
        "LRALPHA2": (5.82 * DEG, "PAD11 2524: 5.82 deg"),
        "LRBETA2": (0.044 * DEG, "PAD11 2525: 0.044 deg"),
        "HLROFF": (0.0, "L099: no cut-off, updates continue to touchdown"),
    },
}

# The later programs' sets (issue 18) are their parent's set with these words changed; every other
# field keeps the parent's pin above. Sources: the Luminary 116/210 listings [L116]/[L210] and the
# flown loads of Apollo 12, 14 and 15 [PAD12]/[PAD14]/[PAD15] (decoded by ground/padload.py).
DERIVED = {
    "luminary116": ("luminary099", {
        "TCGFAPPR": (6.0, "PAD12 TCGFAPPR 00113 x 8 cs"),
        "DELTTFAP": (-90.0, "PAD12 DELTTFAP; equations.md#missions -90 s"),
        "TAUVERT": (8.0, "PAD12 TAUVERT 01440 = 800 cs"),
        "LAGROD": (0.41333 * 1.5, "PAD12 LAG/TAU 0.41333 x TAUROD 1.5 s"),
        "DELQFIX": (60.94, "PAD12 DELQFIX; equations.md#missions 60.9 m"),
        "LRVMAX": (609.4, "PAD12 LRVMAX; equations.md#missions 609.4 m/s"),
        "LRALPHA": (6.0 * DEG, "PAD12 LRALPHA (LM-6)"),
        "LRBETA1": (24.01 * DEG, "PAD12 LRBETA1 04211 (LM-6)"),
        "LRALPHA2": (6.0 * DEG, "PAD12 LRALPHA2 (LM-6)"),
        "LRBETA2": (0.0, "PAD12 LRBETA2 (LM-6)"),
    }),
    "luminary210": ("luminary099", {
        "DAZ": (1.0 * DEG, "L210 AZEACH 1 deg"),
        "DEL": (1.0 * DEG, "L210 ELEACH 1 deg"),
        "TCGFAPPR": (6.0, "PAD15 TCGFAPPR"),
        "DELTTFAP": (-90.0, "PAD15 DELTTFAP -90 s (Apollo 16/17: -70 s as scenario pad words)"),
        "REDES_UNTIL_P66": (1.0, "L210 redesignation permitted until P66"),
        "P66_AUTO_HORIZONTAL": (1.0, "L210 P66 automatic horizontal channel"),
        "P65_AUTO": (0.0, "L210: no P65"),
        "QHZ": (0.40002, "PAD15 QHZ 14632"),
        "LAGROD": (0.23333 * 1.5, "PAD15 LAG/TAU 0.23333 x TAUROD 1.5 s"),
        "LOWCRIT": (pulses_pct(2124), "PAD15 LOWCRIT 2124 bits = 57.0 %"),
        "THROTLAG": (0.08, "L210 THROTLAG DEC +8 (+0.08 s)"),
        "DELQFIX": (30.5, "PAD15 DELQFIX; equations.md#missions 30.5 m"),
        "ALT_TEST_DIV": (4.0, "L210 SERVICER altitude reasonableness: DELQFIX + H/4"),
        "LRVMAX": (761.7, "PAD15 LRVMAX; equations.md#missions 761.7 m/s"),
        "VELTEST_BASE": (0.762, "PAD15 VELBIAS 2.5 ft/s"),
        "LRALPHA": (6.0 * DEG, "L210 radar beam angles in fixed memory: 6 deg"),
        "LRBETA1": (24.0 * DEG, "L210: 24 deg"),
        "LRALPHA2": (6.0 * DEG, "L210: 6 deg"),
        "LRBETA2": (0.0, "L210: 0 deg"),
        "HLROFF": (15.24, "L210 HLROFF 50 ft"),
    }),
    "luminary178": ("luminary210", {
        "DELQFIX": (152.4, "PAD14 DELQFIX; equations.md#missions 152.4 m (RECONSTRUCTED: no L178 listing, the load "
                           "decodes with the 1E assignments)"),
    }),
}
for _name, (_parent, _changes) in DERIVED.items():
    PINS[_name] = {**PINS[_parent], **_changes}

# the LAG/TAU word decodes to 0.41333; the code's 0.62 s is that product rounded to 10 ms
TOL = {"LAGROD": 1e-4}


def test_every_set_and_field_is_pinned():
    assert set(consts.CONSTANT_SETS) == set(PINS), "a constant set without pins here (or pins without a set)"
    for name, pins in PINS.items():
        assert set(pins) == set(consts.LGCConstants._fields), f"{name}: fields not pinned or pinned but gone"


@pytest.mark.parametrize("name,field", [(n, f) for n, p in PINS.items() for f in sorted(p)])
def test_constant_matches_its_source(name, field):
    value, source = PINS[name][field]
    got = getattr(consts.CONSTANT_SETS[name], field)
    tol = TOL.get(field, 1e-9)
    assert got == pytest.approx(value, rel=tol, abs=1e-12), f"{name}.{field} = {got!r}, source {source}: {value!r}"


def test_decoded_throttle_points_in_percent():
    """docs/equations.md#apollo11-load states the decoded percentages: 57.0 / 63.0 / 93.0 / 103 % of 46 706 N."""
    L = consts.CONSTANT_SETS["luminary099"]
    assert L.HIGHCRIT == pytest.approx(63.0, abs=0.05)
    assert L.FMAX == pytest.approx(93.0, abs=0.05)
    assert L.FSAT == pytest.approx(103.06, abs=0.05)
    assert L.PULSE == pytest.approx(12.53, abs=0.005)


def test_world_constants_match_their_sources():
    """The Moon of world/moon.py (Luminary 099 CONTROLLED_CONSTANTS)."""
    from apollo_descent.world import moon

    assert moon.MU_MOON == pytest.approx(4.902778e12, rel=1e-12)  # MUM 4.9027780E8 m^3/cs^2
    assert moon.OMEGA_MOON == pytest.approx(2.661699489e-6, rel=1e-8)  # MOONRATE rad/s
    assert moon.R_MOON == 1738090.0  # RSUBM / 504RM, m
