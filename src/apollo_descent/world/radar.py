"""TRUTH: the LM landing radar as a sensor (Electronics, May 1967; docs/equations.md#landing-radar).

Three c-w Doppler velocity beams and one FM-CW altimeter beam, fixed in the antenna; the antenna
sits on a pedestal under the descent stage and turns about the LM Y axis between position 1
(descent, tilted 24 deg) and position 2 (hover, 0 deg), about 10 s apart (2.4 deg/s).

Antenna axes A: XA along the centre line of the velocity beams, pointing away from the surface (the
beams point toward -XA), YA lateral, ZA forward. Body (navigation base) NB: v_NB = Rx'(a) Ry'(b) v_A
([L099 SETPOS]). The radar outputs, as the LGC reads them: altitude counts along the altimeter
beam (low scale 1.079 ft per count below about 2500 ft, high scale 5x above) and, for each antenna
axis, a velocity count biased at 12288 (the X count sign-reversed), summed over five samples.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel
from ..lr_geometry import antenna_to_body, antenna_to_body_rows, beams_antenna  # noqa: F401  (re-exported)
from ..vec import axpy, cross, dot, mtxv, mxv, unit
from .moon import terrain_height
from .rng import rng_normal, rng_random

LAMBDA_V = 0.028524  # m, velocity sensor wavelength (10.51 GHz) [ELEC]
LAMBDA_A = 0.031294  # m, altimeter wavelength (9.58 GHz) [ELEC]
XI = math.radians(20.38)  # beam 3 antenna angle; beams 1-2 bisector along the altimeter beam [L099 HBEAMANT]
LAMBDA_BEAM = math.radians(13.98)  # beam 1 antenna angle (RECONSTRUCTED from the LSBs, docs/equations.md#landing-radar)
VEL_BIAS_COUNT = 12288.0  # counts = zero velocity [L099 LVELBIAS]
LSB_X = 0.196281  # m/s per count, X (count reversed) [NASSP lm_lr; equations.md#landing-radar]
LSB_Y = 0.369410
LSB_Z = 0.264203
H_LSB_LOW = 0.32888  # m per count, low scale [L099 HSCAL 1.079 ft]
HI_SCALE_FACTOR = 5.0  # high-scale counts are 5 low-scale counts
HISCALIM_COUNTS = 460.0  # high-scale counts where the radar switches scale (2481.7 ft)


@kernel
def dopplers(V_A, LAM, XI_, lam):
    """Per-beam Doppler D_i = (2/lambda) V_A . b_i (Hz, closing positive), i = 1..3."""
    B = beams_antenna(LAM, XI_)
    D = np.empty(3)
    for i in range(3):
        D[i] = 2.0 / lam * (V_A[0] * B[i, 0] + V_A[1] * B[i, 1] + V_A[2] * B[i, 2])
    return D


@kernel
def converter(D, LAM, XI_, lam):
    """Data converters: antenna-axis velocity from the three Dopplers.

    Vxa is the article's Eq 1; Vya, Vza are RECONSTRUCTED (docs/equations.md#landing-radar) for the symmetric layout.
    """
    cL, sL, cx, sx = math.cos(LAM), math.sin(LAM), math.cos(XI_), math.sin(XI_)
    return (-lam / (2.0 * cL * cx) * (D[0] + D[2]) / 2.0,  # [ELEC] Eq (1)
            lam / (4.0 * sL) * (D[0] - D[1]),
            lam / (4.0 * cL * sx) * (D[2] - D[1]))


@kernel
def velocity_counts(V_A):
    """Counts as the LGC reads them for one sample: X reversed, Y and Z direct, biased at 12288."""
    return (VEL_BIAS_COUNT - math.floor(V_A[0] / LSB_X + 0.5), VEL_BIAS_COUNT + math.floor(V_A[1] / LSB_Y + 0.5),
            VEL_BIAS_COUNT + math.floor(V_A[2] / LSB_Z + 0.5))


@kernel
def altitude_counts(slant, low_scale):
    """Altitude counts: low scale 0.32888 m per count, high scale 5 times coarser."""
    if low_scale:
        return math.floor(slant / H_LSB_LOW + 0.5)
    return math.floor(slant / (H_LSB_LOW * HI_SCALE_FACTOR) + 0.5)


@kernel
def slant_range(R, u, R_SITE, S, NORB, XS, HS):
    """Distance along the unit beam direction u (platform) from R to the terrain (the sphere of the
    site radius plus the along-track profile). Returns -1 when the beam does not reach the surface
    (pointing up or grazing)."""
    h = 0.0
    s = -1.0
    up_s = unit(S)
    ALONG = unit(cross(NORB, up_s))
    for _ in range(4):
        rt = R_SITE + h
        b = dot(R, u)
        c = dot(R, R) - rt * rt
        disc = b * b - c
        if disc < 0.0:
            return -1.0
        s = -b - math.sqrt(disc)
        if s <= 0.0:
            return -1.0
        P = axpy(s, u, R)
        uP = unit(P)
        x = R_SITE * math.atan2(dot(uP, ALONG), dot(uP, up_s))
        hn = terrain_height(x, XS, HS)
        if abs(hn - h) < 1e-3:
            break
        h = hn
    return s


@kernel
def in_velocity_capability(V_A):
    """The article's velocity capability: Vxa -2000..+500 ft/s, Vya +/-500, Vza -500..+3000 ft/s."""
    ft = 0.3048
    return (-2000.0 * ft <= V_A[0] <= 500.0 * ft and -500.0 * ft <= V_A[1] <= 500.0 * ft
            and -500.0 * ft <= V_A[2] <= 3000.0 * ft)


@kernel
def body_to_antenna_velocity(Vrel_P, CBP, M_NB_A):
    """Surface-relative velocity in antenna axes: V_A = M^T CBP V_P."""
    return mtxv(M_NB_A, mxv(CBP, Vrel_P))


# The noise. Each sample draws its normals (and the dust draw) in a fixed order, from the flight's
# generator state ``RNG`` (world/rng.py: numba's np.random reproduced draw for draw, with its state in
# an array, as a CUDA thread needs) in the ``*_rng`` forms (sim/loop.py), or from numba's global
# np.random (seeded by the caller) in the plain forms, which sim/agc_loop.py, holding no state, uses.
# The measurement itself is shared: the two forms give the same numbers for the same seed
# (tests/test_rng.py).
@kernel
def _beam_doppler(V_A, B, i, ok, RDR, noise):
    """Measured Doppler of velocity beam i (Hz) with its standard normal ``noise``, and ``ok`` cleared
    when the beam sees no signal."""
    vb = V_A[0] * B[i, 0] + V_A[1] * B[i, 1] + V_A[2] * B[i, 2]
    if abs(vb) < RDR.NEARZERO:
        ok = False
    vm = (vb + RDR.BIAS_V) * (1.0 + RDR.SF_V) + RDR.SIG_V * noise
    return 2.0 / LAMBDA_V * vm, ok


@kernel
def _velocity_in_window(Vrel_P, CBPI, M_NB_A, alt, usable):
    """The surface-relative velocity in antenna axes, and whether a velocity sample is possible."""
    V_A = body_to_antenna_velocity(Vrel_P, CBPI, M_NB_A)
    return V_A, usable and 5.0 * 0.3048 <= alt <= 25000.0 * 0.3048 and in_velocity_capability(V_A)


@kernel
def _velocity_sample(V_A, B, ok, RDR, n0, n1, n2, dust):
    """The counts of a velocity sample from the beams' noises n0..n2; ``dust``: the return lost in dust."""
    D0, ok = _beam_doppler(V_A, B, 0, ok, RDR, n0)
    D1, ok = _beam_doppler(V_A, B, 1, ok, RDR, n1)
    D2, ok = _beam_doppler(V_A, B, 2, ok, RDR, n2)
    if dust:
        ok = False
    Vm = converter((D0, D1, D2), LAMBDA_BEAM, XI, LAMBDA_V)
    return velocity_counts(Vm), ok


@kernel
def sample_velocity(Vrel_P, CBPI, M_NB_A, B, alt, usable, RDR):
    """One velocity sample: counts of the three antenna axes, and whether every beam's tracker
    has a return (the data-good window before the acquisition delay, which the caller applies).
    Noise from numba's global np.random (:func:`sample_velocity_rng`: from a generator state).

    ``B``: the beams in antenna axes (beams_antenna(LAMBDA_BEAM, XI), computed once by the caller).
    ``usable``: False while the antenna slews or settles, or in a scripted dropout. Also no signal
    outside 5-25 000 ft altitude, outside the article's velocity capability, when a beam's Doppler is
    near zero, or (with probability dust_probability) below dust_altitude.
    """
    V_A, ok = _velocity_in_window(Vrel_P, CBPI, M_NB_A, alt, usable)
    n0 = np.random.standard_normal()
    n1 = np.random.standard_normal()
    n2 = np.random.standard_normal()
    dust = alt < RDR.DUST_ALT and np.random.random() < RDR.DUST_P
    return _velocity_sample(V_A, B, ok, RDR, n0, n1, n2, dust)


@kernel
def sample_velocity_rng(Vrel_P, CBPI, M_NB_A, B, alt, usable, RDR, RNG):
    """:func:`sample_velocity` drawing its noise from the generator state ``RNG`` (world/rng.py)."""
    V_A, ok = _velocity_in_window(Vrel_P, CBPI, M_NB_A, alt, usable)
    n0 = rng_normal(RNG)
    n1 = rng_normal(RNG)
    n2 = rng_normal(RNG)
    dust = alt < RDR.DUST_ALT and rng_random(RNG) < RDR.DUST_P
    return _velocity_sample(V_A, B, ok, RDR, n0, n1, n2, dust)


@kernel
def _altimeter_slant(R, CBPI, M_NB_A, B, S, NORB, XS, HS, R_SITE):
    """The true slant range along the altimeter beam to the terrain (-1: the beam misses it)."""
    hb = mxv(M_NB_A, (B[3, 0], B[3, 1], B[3, 2]))
    u = mtxv(CBPI, hb)  # the beam in platform axes
    return slant_range(R, u, R_SITE, S, NORB, XS, HS)


@kernel
def _altimeter_reading(s, usable, RDR, noise):
    """(counts, low_scale, in_window, s) of the slant range s > 0 with its standard normal ``noise``."""
    sm = s * (1.0 + RDR.SF_R) + RDR.BIAS_R + RDR.SIG_R * s * noise
    ok = usable and 10.0 * 0.3048 <= sm <= 40000.0 * 0.3048
    low = sm < HISCALIM_COUNTS * HI_SCALE_FACTOR * H_LSB_LOW
    return altitude_counts(sm, low), low, ok, s


@kernel
def sample_altimeter(R, CBPI, M_NB_A, B, S, NORB, XS, HS, R_SITE, usable, RDR):
    """One altimeter reading: (counts, low_scale, in_window, true slant range). Noise from numba's
    global np.random (:func:`sample_altimeter_rng`: from a generator state).

    The slant range is measured along the altimeter beam to the terrain; the range converter's
    K(D1 + D2) term removes the beam Doppler, so the output is the range with its errors
    (docs/equations.md#landing-radar). In the window for 10-40 000 ft slant range.
    """
    s = _altimeter_slant(R, CBPI, M_NB_A, B, S, NORB, XS, HS, R_SITE)
    if s <= 0.0:
        return 0.0, False, False, -1.0
    return _altimeter_reading(s, usable, RDR, np.random.standard_normal())


@kernel
def sample_altimeter_rng(R, CBPI, M_NB_A, B, S, NORB, XS, HS, R_SITE, usable, RDR, RNG):
    """:func:`sample_altimeter` drawing its noise from the generator state ``RNG`` (world/rng.py)."""
    s = _altimeter_slant(R, CBPI, M_NB_A, B, S, NORB, XS, HS, R_SITE)
    if s <= 0.0:
        return 0.0, False, False, -1.0
    return _altimeter_reading(s, usable, RDR, rng_normal(RNG))


# ---------------------------------------------------------------------------------------------
# the antenna drive and the trackers' acquisition (state: float array ANT with named slots)
# ---------------------------------------------------------------------------------------------
ANT_BETA = 0  # rad, true antenna angle about the pedestal axis
ANT_ALPHA = 1  # rad
ANT_GOAL = 2  # rad, the angle being slewed to
ANT_SLEWING = 3  # 1.0 while slewing
ANT_POS2 = 4  # 1.0: the position-2 discrete (set when the slew ends)
ANT_T_SLEW_END = 5  # s, when the last slew ended
ANT_T_ALT_IN = 6  # s, when the altimeter signal came into its window (-1: outside it)
ANT_T_VEL_IN = 7  # s, the same for the velocity sensor
N_ANT = 8


@kernel
def antenna_init(ANT, RDR):
    """The antenna in position 1, no slew, no signal acquired."""
    ANT[ANT_BETA] = RDR.BETA1
    ANT[ANT_ALPHA] = RDR.ALPHA1
    ANT[ANT_GOAL] = RDR.BETA1
    ANT[ANT_SLEWING] = 0.0
    ANT[ANT_POS2] = 0.0
    ANT[ANT_T_SLEW_END] = -1e9
    ANT[ANT_T_ALT_IN] = -1.0
    ANT[ANT_T_VEL_IN] = -1.0


@kernel
def antenna_command_position2(ANT, RDR):
    """The computer's position-2 command: the slew starts (unless the antenna is scripted to fail)."""
    if RDR.ANT_FAIL < 0.5:
        ANT[ANT_GOAL] = RDR.BETA2
        ANT[ANT_SLEWING] = 1.0
        ANT[ANT_POS2] = 0.0


@kernel(inline="always")
def antenna_drive(ANT, M_NB_A, RDR, h, t):
    """Advance a slew by h at the slew rate; at its end the antenna takes position 2's angles and
    sets the position-2 discrete. M_NB_A (antenna to body) is updated in place while slewing."""
    if ANT[ANT_SLEWING] < 0.5:
        return
    step = RDR.SLEW * h
    beta_goal = ANT[ANT_GOAL]
    beta_t = ANT[ANT_BETA]
    if abs(beta_goal - beta_t) <= step:
        ANT[ANT_BETA] = beta_goal
        ANT[ANT_ALPHA] = RDR.ALPHA2
        ANT[ANT_SLEWING] = 0.0
        ANT[ANT_POS2] = 1.0
        ANT[ANT_T_SLEW_END] = t
    else:
        ANT[ANT_BETA] = beta_t + (step if beta_goal > beta_t else -step)
    r0, r1, r2 = antenna_to_body_rows(ANT[ANT_ALPHA], ANT[ANT_BETA])
    M_NB_A[0, 0], M_NB_A[0, 1], M_NB_A[0, 2] = r0
    M_NB_A[1, 0], M_NB_A[1, 1], M_NB_A[1, 2] = r1
    M_NB_A[2, 0], M_NB_A[2, 1], M_NB_A[2, 2] = r2


@kernel
def antenna_usable(ANT, RDR, t, t_ign, DROP):
    """Radar data possible now: not slewing, settled after the last slew, outside the scripted
    dropout windows (DROP rows: from, to, s after ignition)."""
    usable = ANT[ANT_SLEWING] < 0.5 and t - ANT[ANT_T_SLEW_END] >= RDR.SETTLE
    for j in range(DROP.shape[0]):
        if DROP[j, 0] <= t_ign <= DROP[j, 1]:
            usable = False
    return usable


@kernel
def acquired(inwin, t_in, t, ACQ):
    """A tracker's acquisition: (time the signal came into the window, -1 outside it; data good,
    i.e. in the window for at least ACQ s)."""
    if not inwin:
        return -1.0, False
    if t_in < 0.0:
        t_in = t
    return t_in, t - t_in >= ACQ
