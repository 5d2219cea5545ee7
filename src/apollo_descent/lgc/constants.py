"""The onboard constant sets, selected by name: ``r695``, ``luminary099``, ``luminary116``,
``luminary178`` and ``luminary210``.

``r695``        the values R-695 (Klumpp, June 1971) states; where the report is silent, the
                later flight program it describes (Luminary 1D/1E, Luminary 210 listing).
``luminary099`` Apollo 11's flight program (Luminary 099) and its flown erasable load.
``luminary116`` Apollo 12 (Luminary 116); ``luminary178`` Apollo 14 (Luminary 1D, no listing:
                reconstructed from Luminary 210); ``luminary210`` Apollo 15-17 (Luminary 1E).

Sources (docs/equations.md#conventions): [R695] report text; [L099] Luminary 099 listing; [L210] Luminary 210;
[PAD11] flown Apollo 11 erasable load (docs/equations.md#apollo11-load); [NASSP] community pad loads.
Every field is a float so the set crosses into compiled code as a NamedTuple (boolean switches are
0.0/1.0). SI units throughout; thrusts that R-695 gives in percent of rated thrust are in percent.
"""

from __future__ import annotations

import math
from typing import NamedTuple

DEG = math.pi / 180.0
F_RATED = 46706.0  # N, [R695] rated DPS thrust 46 706 N
PULSE_N = 1.0 / 0.0797959872  # N per DECA pulse = 12.532 N, [L099 SCALEFAC]; R-695 "about 12.5 N"
GM_SITE_P66 = 1.62292  # m/s^2, lunar gravity used by P66, [L210 GHZ]


class LGCConstants(NamedTuple):
    # ---- P63/P64 guidance (Fig 6) -------------------------------------------------------------
    LEADTIME: float  # s, transport-lag lead added to T (6.14), positive in R-695's sign
    DAZ: float  # rad per azimuth redesignation count (6.3)
    DEL: float  # rad per elevation redesignation count (6.3)
    DEPRCRIT: float  # LOS X-component limit (6.5), no redesignation beyond the horizon
    PROJMAX: float  # cos 65 deg: pure line of sight at or below this LPD angle (6.21)
    PROJMIN: float  # cos 75 deg: pure forward at or above this LPD angle (6.21)
    PRECROOT: float  # Newton tolerance on T, relative to the starting guess (6.13)
    MAXROOTITER: float  # Newton iteration cap (6.13); alarm 1406 when exceeded
    HORIZ_LIMIT: float  # 1.0: LGC horizontal-priority limiting of AFCP_Z (6.17 refinement)
    HIGHESTF: float  # N, FMAX of that limiting
    GAINBRAK: float  # K in P63 (6.23)
    GAINAPPR: float  # K in P64 (6.23)
    TCGFBRAK: float  # s, frame erected only while TCGF < |T| < TCGI (P63)
    TCGIBRAK: float
    TCGFAPPR: float  # s, same for P64
    TCGIAPPR: float
    TENDBRAK: float  # s, P63 ends when T > -TENDBRAK
    TENDAPPR: float  # s, P64 ends when T > -TENDAPPR
    DELTTFAP: float  # s, added to T at the P63 -> P64 switch
    REDES_UNTIL_P66: float  # 1.0: redesignation allowed until P66; 0.0: L099 TREDES gate
    TREDES_MARGIN: float  # s, L099 TREDES reaches 0 at |T| = TCGFAPPR + this
    # ---- guidance-equation and T-criterion selection, per phase (NEVER FLOWN; R-695 Eqs 2-6 and the
    # alternate criterion for T; see lgc/guidance.py). Defaults reproduce the flight program exactly.
    GUIDMODE_BRAK: float  # P63 guidance equation: 0 = explicit Eq 11 (as flown), 1 = implicit Eq 3
    GUIDMODE_APPR: float  # P64, same
    KR_BRAK: float  # implicit position gain K_R of P63 (Eq 2); 12 = the explicit special case
    KV_BRAK: float  # implicit velocity gain K_V of P63 (Eq 2); -6 = the explicit special case
    KR_APPR: float  # same for P64
    KV_APPR: float
    TCRIT_BRAK: float  # P63 criterion for T: 0 = Eq 12 downrange jerk (as flown), 1 = zero downrange position error
    TCRIT_APPR: float  # P64, same
    # ---- P63 ignition algorithm (Fig 11) ----------------------------------------------------------
    ZOOMTIME: float  # s, minimum-thrust hold after ignition (trim gimbal settles)
    AFTRIM: float  # m/s^2, acceleration assumed during the hold (TRIMACCL)
    GUIDDURN: float  # s, first guess TLAND - GUIDTIME
    DDUMCRIT: float  # s, convergence of the GUIDTIME iteration
    IGN_MAXITER: float  # outer iterations before alarm 1412
    ULLAGE: float  # s, RCS ullage before ignition
    # ---- terminal descent (Figs 12, 13; P65) --------------------------------------------------------
    P66_AUTO_HORIZONTAL: float  # 1.0: Fig 12 automatic horizontal nulling in P66
    P65_AUTO: float  # 1.0: P64 ends into P65 (automatic velocity nulling), as Luminary 099 did
    V2FG_X: float  # m/s, P65 vertical-velocity target
    TAUVERT: float  # s, P65 time constant
    TAUHZ: float  # s, P66 horizontal time constant (12.2-12.3)
    QHZ: float  # P66 previous-command feedback fraction
    AHZLIM: float  # m/s^2 per axis, GM tan 20 deg (12.4-12.5)
    GHZ: float  # m/s^2, lunar gravity of P66 (12.1)
    TAUROD: float  # s, ROD time constant (13.5)
    LAGROD: float  # s, ROD lag compensation (13.2)
    RODSCALE: float  # m/s per ROD click (13.3)
    FMAX66: float  # N, ROD upper thrust limit (13.6)
    FMIN66: float  # N, ROD lower thrust limit (13.7)
    # ---- THROT (Fig 18) -----------------------------------------------------------------------------
    FRATED: float  # N
    LOWCRIT: float  # %, leave maximum thrust when FC <= LOWCRIT
    HIGHCRIT: float  # %, go to maximum thrust when FC > HIGHCRIT
    FMAX: float  # %, maximum-thrust point (mechanical stop)
    FSAT: float  # %, DECA saturation (unwind, 18.7)
    FEXT: float  # %, augment that drives the DECA into saturation (18.5, 18.9)
    THROTLAG: float  # s, DPS thrust time constant assumed in LAG (18.13)
    PULSE: float  # N per DECA pulse
    FRATE: float  # pulses per second
    RECENTTHROT: float  # s, dFA is added only if the last throttle command is younger than this
    DPSVEX: float  # m/s, exhaust velocity of the mass update
    # ---- ATT (Fig 15) -------------------------------------------------------------------------------
    GAINFLTR: float  # thrust-direction filter gain (15.3-15.4)
    DUNFVLIM: float  # rad, per-pass limit of the filter (trim-gimbal travel in 2 s)
    UNFVLIM: float  # rad, total limit of the filter
    DOTSWFMX: float  # cos^2 15 deg: window/thrust collinearity test (15.7)
    GIMBAL_LIMIT: float  # rad, middle-gimbal limit (15.20), alarm 00401
    DAMAX: float  # rad per 2 s, rate limit about each axis (15.24-15.26)
    FLAGCRIT: float  # rad, |dG_Y| or |dG_Z| above which rotation about X is inhibited (15.22-15.23)
    DELERLIM: float  # rad, permitted lag-angle limit (15.31)
    XOVERRIDE_ALT: float  # m, X-axis override permitted above this altitude (30 000 ft)
    # ---- landing-radar incorporation (SERVICER R12; docs/equations.md#r12) -----------------------------
    LR_READ_ALT: float  # m, LR reading enabled below this HCALC (50 000 ft)
    LR_VEL_SPEED: float  # m/s, velocity readings below this speed (2000 ft/s)
    LRHMAX: float  # m, altitude weight zero above this
    LRWH: float  # altitude-update weight at zero altitude
    DELQFIX: float  # m, base of the altitude reasonableness test
    ALT_TEST_DIV: float  # the test allows DELQFIX + HCALC/ALT_TEST_DIV (8 in L099, 4 in L210)
    LRVMAX: float  # m/s, velocity weight zero above this speed
    LRVF: float  # m/s, constant weight below this speed
    LRWV: float  # velocity weight scale (each axis)
    LRWVF: float  # velocity weight below LRVF
    LRWVFF: float  # velocity weight in P65/P66
    VELTEST_BASE: float  # m/s, base of the velocity reasonableness test (L099 7.5 ft/s; L210 VELBIAS)
    HSCAL: float  # m per low-scale altitude count
    VXSCAL: float  # m/s per X count (signed: the X count is reversed)
    VYSCAL: float
    VZSCAL: float
    LRALPHA: float  # rad, antenna X rotation (pad load)
    LRBETA1: float  # rad, antenna Y rotation in position 1
    LRALPHA2: float  # rad, position 2
    LRBETA2: float
    RPCRTIME: float  # s, reposition the antenna when the braking time-to-go falls below this
    STILBAD: float  # good readings to discard after bad data (2 readings = 4 s)
    POS2_TIMEOUT: float  # s, alarm 523 if position 2 is not reached in this time
    HLROFF: float  # m, LR incorporation off below this altitude (L131+); 0 = never (L099)


_COMMON = dict(
    DEPRCRIT=-0.02,  # [R695] "-0.02", [L099 DEPRCRIT]
    PROJMAX=math.sin(25.0 * DEG),  # 0.42262 [L099 PROJMAX]
    PROJMIN=math.sin(15.0 * DEG),  # 0.25882 [L099 PROJMIN]
    PRECROOT=1.0 / 128.0,  # [L099 PRECROOT = BIT8]
    MAXROOTITER=8.0,  # [L099 ROOTPSRS]
    HORIZ_LIMIT=1.0,  # [L099/L131/L210 AFCCALC2]
    HIGHESTF=43454.7,  # N [L099 HIGHESTF]
    GAINBRAK=1.0,  # [R695] K = 1 in P63; [PAD11] 0.99999999
    GAINAPPR=0.0,  # [R695] K = 0 in P64; [PAD11]
    TCGFBRAK=30.0, TCGIBRAK=900.0,  # s [PAD11]
    TCGFAPPR=30.0, TCGIAPPR=200.0,  # s [PAD11]
    TREDES_MARGIN=4.0,  # s [L099] TREDES = 0 at |T| = TCGFAPPR + 4 s
    # DEVIATION(R-695 "Guidance Equation Derivation"): switches for what R-695 derives but no LGC
    # program flew -- the implicit guidance equation (Eq 3) and the alternate criterion for T (zero
    # downrange position error, a quartic). RECONSTRUCTED: the report gives no constants for them;
    # the defaults select the flown explicit Eq 11 and Eq 12, and K_R = 12, K_V = -6 are the values
    # for which Eq 3 *is* the explicit equation (P/T = -pi/sqrt 3, zeta = sqrt 3/2, Eqs 5-6).
    GUIDMODE_BRAK=0.0, GUIDMODE_APPR=0.0,  # explicit Eq 11, as flown [R695, L099]
    KR_BRAK=12.0, KV_BRAK=-6.0,  # [R695] Eq 7: the explicit gains (never flown as implicit gains)
    KR_APPR=12.0, KV_APPR=-6.0,
    TCRIT_BRAK=0.0, TCRIT_APPR=0.0,  # Eq 12 jerk criterion, as flown [R695, L099]
    ZOOMTIME=26.0,  # s [R695] 26 s; [PAD11]
    AFTRIM=0.350133,  # m/s^2 [L099 TRIMACCL]
    GUIDDURN=664.4,  # s [L099]
    DDUMCRIT=0.08,  # s [L099]
    IGN_MAXITER=40.0,  # [L099], alarm 1412
    ULLAGE=7.5,  # s [R695] RCS ullage 7.5 s
    V2FG_X=-0.9144,  # m/s [PAD11] -3 ft/s
    TAUVERT=10.0,  # s [PAD11]
    TAUHZ=5.0,  # s [R695] "5 seconds used by the P66 algorithm"; [NASSP] 500 cs
    QHZ=0.40,  # [NASSP] pad word 0o14632 = 0.40002 (Luminary 131-210)
    AHZLIM=GM_SITE_P66 * math.tan(20.0 * DEG),  # m/s^2 [R695] 20 deg tilt limit
    GHZ=GM_SITE_P66,  # m/s^2 [L210 GHZ]
    TAUROD=1.5,  # s [R695], [PAD11]
    RODSCALE=0.3048,  # m/s per click [R695] 0.3 m/s; [PAD11 RODSCALE] 1 ft/s
    FRATED=F_RATED,
    LOWCRIT=57.0,  # % [R695] 57 %; [PAD11] 2124 pulses = 57.0 %
    FMAX=100.0 * 3467.0 * PULSE_N / F_RATED,  # % = 93.0 [L099 FMAXPOS = 3467 pulses]; [R695] 93 %
    FEXT=100.0 * 4096.0 * PULSE_N / F_RATED,  # % = 109.9 [L099 FEXTRA = 4096 pulses]
    PULSE=PULSE_N,
    FRATE=3200.0,  # pulses/s [R695], [L099] 32 per cs
    RECENTTHROT=3.0,  # s [L099]
    DPSVEX=2955.89,  # m/s [L099 DPSVEX]
    GAINFLTR=0.2,  # [L099/L210 GAINFLTR], LM alone
    DUNFVLIM=0.007,  # rad [R695] 7 mr; [L099 DUNFVLIM]
    UNFVLIM=0.129,  # rad [R695] 129 mr; [L099 UNFVLIM]
    DOTSWFMX=math.cos(15.0 * DEG) ** 2,  # [L099 DOTSWFMX] decodes to 15 deg
    GIMBAL_LIMIT=70.0 * DEG,  # [R695] 70 deg
    DAMAX=20.0 * DEG,  # rad per 2 s [R695]
    FLAGCRIT=45.0 * DEG,  # [R695] 45 deg rule
    DELERLIM=10.0 * DEG,  # [L210 comment] 10 deg
    XOVERRIDE_ALT=30000.0 * 0.3048,  # m [L099 SERVICER 30KFT]
    LR_READ_ALT=50000.0 * 0.3048,  # m [L099 ALTCRIT 50KFT]
    LR_VEL_SPEED=2000.0 * 0.3048,  # m/s [L099 2KFT/SEC]
    LRHMAX=15240.0,  # m [PAD11]
    LRWH=0.35,  # [PAD11]
    DELQFIX=60.96,  # m [NASSP] Apollo 11-13 (200 ft)
    LRVF=60.96,  # m/s [PAD11] 200 ft/s
    LRWV=0.3, LRWVF=0.2, LRWVFF=0.1,  # [PAD11]
    HSCAL=0.32888,  # m/count [L099 HSCAL 1.079 ft]
    VXSCAL=-0.196291, VYSCAL=0.369418, VZSCAL=0.264201,  # m/s per count [L099 CONTROLLED_CONSTANTS]
    RPCRTIME=62.0,  # s [PAD11]
    STILBAD=2.0,  # [L099 SETPOS1]
    POS2_TIMEOUT=22.0,  # s [L099 POS2CHK]
)

#: The report's values. RECONSTRUCTED where R-695 is silent (taken from the later programs it
#: describes, Luminary 210).
R695 = LGCConstants(
    LEADTIME=2.2,  # s [R695] "about 2.2 s"
    DAZ=1.0 * DEG, DEL=1.0 * DEG,  # [R695] 1 deg per click; [L210 AZEACH = ELEACH]
    TENDBRAK=62.0,  # s: 2 - TBRF with TBRF = -60 s (docs/equations.md#sequencing)
    TENDAPPR=12.0,  # s: 2 - TAPF with TAPF = -10 s; [R695] P66 begins 10 s before the target point
    DELTTFAP=-120.0,  # s: TAPI - TBRF for the typical set (docs/equations.md#sequencing)
    REDES_UNTIL_P66=1.0,  # [R695] redesignation "can be continued until initiation of P66"
    P66_AUTO_HORIZONTAL=1.0,  # [R695] Fig 12; [L210] P66HZ
    P65_AUTO=0.0,
    LAGROD=0.35,  # s [R695] "effective transport lag (0.35 s)"; [L210] LAG/TAU = 0.23333
    FMAX66=0.65 * F_RATED,  # N [R695] permitted region upper bound 65 % (docs/equations.md#fig-13)
    FMIN66=0.11 * F_RATED,  # N [R695] 11 %
    HIGHCRIT=65.0,  # % [R695] 65 %
    # issue 18: R-695's "about 99 %" lies too close to the 93 % stop: a -8 % DECA scale error holds the engine
    # in the forbidden band. The flown FMAXODD (3841 pulses = 103.1 %, L099/L116/L210) is the fix, left to the
    # lead: it changes the r695 targets (scenarios/r695.toml must be re-targeted with it).
    FSAT=99.0,  # % [R695] "about 99 %"
    THROTLAG=0.08,  # s [R695] 0.08 s; [L210 THROTLAG]
    ALT_TEST_DIV=4.0,  # [L210] DELQFIX + HCALC/4
    LRVMAX=762.0,  # m/s [NASSP] Apollo 14-17 (2500 ft/s)
    VELTEST_BASE=0.762,  # m/s [L210 VELBIAS pad load]
    LRALPHA=6.0 * DEG, LRBETA1=24.0 * DEG, LRALPHA2=6.0 * DEG, LRBETA2=0.0,  # [L069PAD/NASSP] nominal
    HLROFF=15.24,  # m [TIND; L210] LR incorporation off below 50 ft
    **_COMMON,
)

#: Apollo 11: Luminary 099 and the flown erasable load (docs/equations.md#apollo11-load).
LUMINARY099 = LGCConstants(
    LEADTIME=2.24,  # s [PAD11] -2.24 s stored (LGC sign negative)
    DAZ=2.0 * DEG, DEL=0.5 * DEG,  # [L099 AZEACH/ELEACH] 2 deg azimuth, 0.5 deg elevation
    TENDBRAK=62.0,  # s [PAD11]
    TENDAPPR=12.0,  # s [PAD11]
    DELTTFAP=-110.0,  # s [PAD11]
    REDES_UNTIL_P66=0.0,  # [L099] TREDES gate
    P66_AUTO_HORIZONTAL=0.0,  # [L099] no automatic horizontal channel in P66 (added for Apollo 13)
    P65_AUTO=1.0,  # [L099] P64 -> P65 automatic velocity nulling
    LAGROD=0.62,  # s [PAD11] LAG/TAU = 0.41333 x 1.5 s
    FMAX66=28023.8,  # N [PAD11/NASSP] MAXFORCE
    FMIN66=4359.3,  # N [PAD11/NASSP] MINFORCE
    HIGHCRIT=100.0 * 2348.0 * PULSE_N / F_RATED,  # % = 63.0 [PAD11] 2348 pulses
    FSAT=100.0 * 3841.0 * PULSE_N / F_RATED,  # % = 103.1 [L099 FMAXODD = 3841 pulses]
    THROTLAG=0.20,  # s [L099 THROTLAG]
    ALT_TEST_DIV=8.0,  # [L099] DELQFIX + HCALC/8
    LRVMAX=609.6,  # m/s [PAD11] 2000 ft/s
    VELTEST_BASE=2.286,  # m/s [L099] 7.5 ft/s
    LRALPHA=5.88 * DEG, LRBETA1=23.95 * DEG, LRALPHA2=5.82 * DEG, LRBETA2=0.044 * DEG,  # [PAD11] LM-5
    HLROFF=0.0,  # [L099] no cut-off: updates continue to touchdown
    **_COMMON,
)

#: Apollo 12: Luminary 116 and the flown Apollo 12 erasable load ([L116] virtualagc Luminary116 listing;
#: [PAD12] ../shared/rope/padloads/apollo12-lgc-padload.txt decoded by ground/padload.py, cross-checked
#: against equations.md#missions). The program is Luminary 099's with Apollo 12's pad words: P65 still follows
#: P64, no automatic P66 horizontal channel, no TAUHZ/terrain-model words in the load.
LUMINARY116 = LUMINARY099._replace(
    LEADTIME=2.24,  # s [PAD12] LEADTIME word 77743 = -224 cs stored (LGC sign negative)
    DELTTFAP=-90.0,  # s [PAD12] 75632 = -9000 cs; equations.md#missions -90 s
    LAGROD=0.41333 * 1.5,  # s [PAD12] LAG/TAU 15164 01420 = 0.41333 times TAUROD 1.5 s (as Apollo 11)
    TAUVERT=8.0,  # s [PAD12] TAUVERT 01440 = 800 cs (Apollo 11: 10 s)
    TCGFAPPR=6.0,  # s [PAD12] TCGFAPPR 00113 = 75 x 8 cs (Apollo 11: 30 s)
    THROTLAG=0.20,  # s [L116 CONTROLLED_CONSTANTS] THROTLAG DEC +20 (cs)
    FSAT=100.0 * 3841.0 * PULSE_N / F_RATED,  # % = 103.1 [L116] FMAXODD DEC +3841
    DELQFIX=60.94,  # m [PAD12] DELQFIX 00000 01717 = 975 x 2^-4 m; equations.md#missions 60.9 m
    LRVMAX=609.4,  # m/s [PAD12] LRVMAX 01414 = 780 x 2^-7 m/cs; equations.md#missions 609.4 m/s
    LRALPHA=6.0 * DEG, LRBETA1=24.01 * DEG, LRALPHA2=6.0 * DEG, LRBETA2=0.0,  # [PAD12] 01042/04211/01042/0 (LM-6)
    # RECONSTRUCTED: not read in the L116 listing here, kept as L099 (same program line, 1969):
    # DAZ/DEL 2/0.5 deg, TREDES gate, ALT_TEST_DIV 8, VELTEST_BASE 7.5 ft/s, HLROFF 0 (L131 added it).
)

#: Apollo 15-17: Luminary 210 ("Luminary 1E") and the Apollo 15 erasable load ([L210] virtualagc
#: Luminary210 listing; [PAD15] apollo15-lgc-padload.txt; equations.md#missions). Mission words that differ
#: (DELTTFAP -70 s for Apollo 16/17, DELQFIX, MASS, terrain model) are pad inputs of the scenarios.
LUMINARY210 = R695._replace(
    LEADTIME=2.24,  # s [PAD15] 77743 = -224 cs stored (LGC sign negative); [R695] "about 2.2 s"
    DAZ=1.0 * DEG, DEL=1.0 * DEG,  # [L210 AZEACH = ELEACH] 1 deg per click
    TENDBRAK=62.0, TENDAPPR=12.0,  # s [PAD15] 01407 / 00226 in TTF/8 units (x 8 cs)
    TCGFAPPR=6.0,  # s [PAD15] TCGFAPPR 00113 = 75 x 8 cs
    DELTTFAP=-90.0,  # s [PAD15] 75632 = -9000 cs ("INCREMENT ADDED TO TTF/8 WHEN SWITCHING FROM P63 TO P64")
    REDES_UNTIL_P66=1.0,  # [R695] redesignation until P66 (the report describes this program)
    P66_AUTO_HORIZONTAL=1.0,  # [L210] P66HZ: TAUHZ/QHZ/AHZLIM pad words present
    P65_AUTO=0.0,  # [L210/R695] P64 ends into P66
    TAUHZ=5.0,  # s [PAD15] TAUHZ 07640 = 500 cs (B11)
    QHZ=0.40002,  # [PAD15] QHZ 14632
    LAGROD=0.23333 * 1.5,  # s [PAD15] LAG/TAU 07356 34075 = 0.23333 times TAUROD 1.5 s = 0.35 s ([R695] 0.35 s)
    FMAX66=28023.8, FMIN66=4359.3,  # N [PAD15] MAXFORCE 00013 06551, MINFORCE 00001 27631 (B12 kg m/cs^2)
    HIGHCRIT=100.0 * 2348.0 * PULSE_N / F_RATED,  # % = 63.0 [PAD15] HIGHCRIT 04454 = 2348 pulses
    LOWCRIT=100.0 * 2124.0 * PULSE_N / F_RATED,  # % = 57.0 [PAD15] LOWCRIT 04114 = 2124 pulses
    FSAT=100.0 * 3841.0 * PULSE_N / F_RATED,  # % = 103.1 [L210 CONTROLLED_CONSTANTS] FMAXODD DEC +3841
    THROTLAG=0.08,  # s [L210] THROTLAG DEC +8 (cs), "+0.08 SECONDS"
    DELQFIX=30.5,  # m [PAD15] 00000 00750 = 488 x 2^-4 m; equations.md#missions 30.5 m
    LRVMAX=761.7,  # m/s [PAD15] LRVMAX 01717 = 975 x 2^-7 m/cs; equations.md#missions 761.7 m/s
    VELTEST_BASE=0.7620,  # m/s [PAD15] VELBIAS 00001 36331 (B6 m/cs) = 2.5 ft/s
    LRALPHA=6.0 * DEG, LRBETA1=24.0 * DEG, LRALPHA2=6.0 * DEG, LRBETA2=0.0,  # [L210] HBEAMNB/V*BEAMNB fixed
    HLROFF=15.24,  # m [L210] HLROFF: no LR updates below 50 ft
)

#: Apollo 14: Luminary 178 ("Luminary 1D") and the flown Apollo 14 load. RECONSTRUCTED: no Luminary 178
#: listing is available (../shared/rope/README.md); its erasable layout is Luminary 210's (the Apollo 14
#: load decodes word for word with the 1E assignments, checked against equations.md#missions), and the program
#: constants are taken from Luminary 210, with the Apollo 14 pad words.
LUMINARY178 = LUMINARY210._replace(
    DELTTFAP=-90.0,  # s [PAD14] 75632
    DELQFIX=152.4,  # m [PAD14] 00000 04606 = 2438 x 2^-4 m; equations.md#missions 152.4 m
    LRVMAX=761.7,  # m/s [PAD14] 01717
)

CONSTANT_SETS = {"r695": R695, "luminary099": LUMINARY099, "luminary116": LUMINARY116,
                 "luminary178": LUMINARY178, "luminary210": LUMINARY210}


def constant_set(name: str, **overrides: float) -> LGCConstants:
    """The constant set ``name`` (a key of :data:`CONSTANT_SETS`), with optional field overrides."""
    try:
        base = CONSTANT_SETS[name]
    except KeyError:
        raise ValueError(
            f"constants: unknown constant set {name!r}; allowed: {', '.join(CONSTANT_SETS)}"
        ) from None
    bad = [k for k in overrides if k not in LGCConstants._fields]
    if bad:
        raise ValueError(f"constants: unknown constant {bad[0]!r}; allowed: {', '.join(LGCConstants._fields)}")
    return base._replace(**{k: float(v) for k, v in overrides.items()})
