"""Terminal descent: P66 horizontal (R-695 Figure 12, Eqs 12.1-12.6), P66 vertical ROD channel
(Figure 13, Eqs 13.1-13.7) and, for Apollo 11 (Luminary 099), P65 automatic velocity nulling
(docs/equations.md#fig-12, #fig-13, #p65).

P66 works in platform coordinates, taking XP as the local vertical near the landing site (R-695).
SI units: m/s, m/s^2, kg, N. Memory (the previous horizontal command, the ROD reference VDG_X) is
returned to the caller, never kept here. Equation numbers inside the lost figures are reconstructed
to fit the report's prose (content high, numbering medium).
"""

from __future__ import annotations

from ..jit import kernel
from ..vec import limit, unit, vec3


@kernel
def p66_horizontal(VP, VMOONP, AFCP_prev, K):
    """P66 horizontal guidance pass, every 2 s (R-695 Fig 12, Eqs 12.1-12.6).

    VP: navigated velocity, platform frame, m/s. VMOONP: surface velocity at the LM (WMOONP x RP,
    computed at P66 entry), m/s. AFCP_prev: thrust-acceleration command vector of the previous pass
    (the last P64 command on the first pass), m/s^2. Returns ``(AFCP, UNFCP)``: the limited command
    (X = GM), to be stored as the next AFCP_prev, and the unit thrust command for ATT (no window
    command). Each horizontal component is limited separately to GM tan 20 deg (combined tilt up
    to 27.2 deg), as R-695 and the code do.
    """
    # (12.1) AFCP_X = GM
    AFCP_X = K.GHZ
    # (12.2) AFCP_Y = -(VP_Y - VMOONP_Y)/τ_HZ - Q AFCP_Y,prev
    AFCP_Y = -(VP[1] - VMOONP[1]) / K.TAUHZ - K.QHZ * AFCP_prev[1]
    # (12.3) AFCP_Z = -(VP_Z - VMOONP_Z)/τ_HZ - Q AFCP_Z,prev
    AFCP_Z = -(VP[2] - VMOONP[2]) / K.TAUHZ - K.QHZ * AFCP_prev[2]
    # (12.4) AFCP_Y = LIMIT(AFCP_Y, GM tan 20 deg)
    AFCP_Y = limit(AFCP_Y, K.AHZLIM)
    # (12.5) AFCP_Z = LIMIT(AFCP_Z, GM tan 20 deg)
    AFCP_Z = limit(AFCP_Z, K.AHZLIM)
    AFCP = vec3(AFCP_X, AFCP_Y, AFCP_Z)
    # (12.6) UNFCP = UNIT(AFCP)
    UNFCP = unit(AFCP)
    return AFCP, UNFCP


@kernel
def rod_pass(AFP_X, GP_X, dFA, MASS, CBP_XX, VP_X, VDG_X, NROD, K):
    """P66 vertical (rate-of-descent) pass, about every 1 s (R-695 Fig 13, Eqs 13.1-13.7).

    All inputs valid at the ROD sample instant: AFP_X vertical component of the interval-average
    measured thrust acceleration, m/s^2; GP_X vertical gravity (negative), m/s^2; dFA THROT's
    thrust correction δFA (Eq 18.15), N; MASS kg; CBP_XX cosine of the tilt of XB from vertical;
    VP_X sample-instant vertical velocity, m/s; VDG_X the altitude-rate reference, m/s; NROD net
    ROD clicks since the last pass (+ up). Returns ``(AFC, VDG_X)``: the thrust-acceleration
    magnitude command for THROT, m/s^2, limited to [FMIN66, FMAX66]/MASS, and the new reference.
    The caller clears its click counter (13.4).
    """
    # (13.1) ATOT_X = AFP_X + GP_X + (δFA/MASS) CBP_XX, sample-instant total vertical acceleration
    ATOT_X = AFP_X + GP_X + (dFA / MASS) * CBP_XX
    # (13.2) VXE = VP_X + ATOT_X LAG, velocity extrapolated over the effective transport lag
    VXE = VP_X + ATOT_X * K.LAGROD
    # (13.3) VDG_X = VDG_X + ΔV_ROD NROD
    VDG_X = VDG_X + K.RODSCALE * NROD
    # (13.4) NROD = 0
    # DEVIATION(R-695 13.4): the click counter is crew input owned by the caller, which clears it
    # after this pass; a pure function cannot reset it.
    # (13.5) AFCP = [(VDG_X - VXE)/τ_ROD - GP_X]/CBP_XX
    AFC = ((VDG_X - VXE) / K.TAUROD - GP_X) / CBP_XX
    # (13.6) AFCP = MINIMUM(AFCP, FMAX66/MASS)
    AFC = min(AFC, K.FMAX66 / MASS)
    # (13.7) AFCP = MAXIMUM(AFCP, FMIN66/MASS)
    AFC = max(AFC, K.FMIN66 / MASS)
    return AFC, VDG_X


@kernel
def rod_code_form(ABSAF, ABSG, dF, MASS, COSTHETA, HDOT, VDG, NROD, K):
    """The flown-code form of the ROD command ([L099/L210 RODCOMP], docs/equations.md#fig-13), for checking.

    AFC = [(VDG - HDOT)/τ + |g|]/cosθ + (LAG/τ)(|g|/cosθ - δF/m - |AF|), then the same click update
    (before the command) and thrust limits as Eqs 13.3, 13.6, 13.7. ABSAF = |AF| measured thrust
    acceleration magnitude, ABSG = |g|, dF = δF (N), COSTHETA = XB · vertical. Returns
    ``(AFC, VDG)``; identical to :func:`rod_pass` with AFP_X = |AF| cosθ and GP_X = -|g|.
    """
    VDG = VDG + K.RODSCALE * NROD
    AFC = ((VDG - HDOT) / K.TAUROD + ABSG) / COSTHETA + (K.LAGROD / K.TAUROD) * (
        ABSG / COSTHETA - dF / MASS - ABSAF
    )
    AFC = min(AFC, K.FMAX66 / MASS)
    AFC = max(AFC, K.FMIN66 / MASS)
    return AFC, VDG


@kernel
def p65_velocity_nulling(VG, K):
    """P65 automatic velocity nulling, Apollo 11 ([L099 P65VERT], docs/equations.md#p65).

    VG: velocity in guidance-frame coordinates, m/s. Returns the guidance-frame acceleration
    command ACG = (V2FG - VG)/TAUVERT with V2FG = (V2FG_X, 0, 0), m/s^2 (thrust acceleration is
    then formed as in P63/P64).
    """
    return vec3(
        (K.V2FG_X - VG[0]) / K.TAUVERT,
        (0.0 - VG[1]) / K.TAUVERT,
        (0.0 - VG[2]) / K.TAUVERT,
    )
