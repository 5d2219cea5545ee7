"""The R-695 flight computer's memory: float arrays with named slots (numba- and GPU-friendly).

:class:`LGCState` holds everything the reconstructed LGC carries between its passes; only
:mod:`apollo_descent.lgc` reads it. What crosses to the rest of the vehicle is in
:mod:`apollo_descent.lgc.interface`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

# ---- LGCState.S: scalar memory ----
S_PHASE = 0  # program in force for the next pass: 0 before throttle-up, 63, 64, 65, 66
S_TOLD, S_TT = 1, 2  # guidance memory: time of the last pass, T
S_FCOLD, S_DFAPCT, S_DFA_N, S_T_LAST_CMD = 3, 4, 5, 6  # THROT memory
S_UNFRB_Y, S_UNFRB_Z = 7, 8  # ATT thrust-direction filter memory
S_NROD = 9  # ROD clicks counted since the last ROD pass
S_VDG_X = 10  # P66 desired altitude rate
S_RECOVERED = 11  # 1.0 once THROT took policy 3 (throttle recovery)
S_OUT_PENDING, S_OUT_FLAG, S_OUT_PULSES, S_OUT_ATT, S_OUT_THR = 12, 13, 14, 15, 16  # SERVICER outputs
S_ROD_PULSES, S_T_ROD_PREV = 17, 18
S_TO_P66 = 19  # the crew asked for P66 (takeover or ROD switch in P64/P65)
S_FIRST_PASS = 20
S_GTC_PREV, S_T_PREV_PASS = 21, 22  # the last P63 pass's GTC and T (for the recovery interpolation)
S_T_PIP_LAST = 23
S_RAMP_LEFT = 24  # DAP cycles left of the current ATT increment
S_K_OUT, S_K_ROD, S_K_ROD_OUT = 25, 26, 27  # ticks of the next SERVICER output, ROD pass, ROD output
S_K_ULLAGE, S_K_IGN, S_K_ZOOM = 28, 29, 30
S_N_SERV, S_N_DAP, S_N_DELAY, S_N_ROD_DELAY, S_N_ROD = 31, 32, 33, 34, 35
S_T_START = 36
S_LR_ON, S_TERRAIN = 37, 38  # landing radar installed; terrain model in the altitude update
S_DAP_ALPHA = 39
S_MU = 40
S_DELAY, S_ROD_DELAY = 41, 42
S_SALT = 44  # ticks: the altimeter read before the PIPA read (slot 43 unused)
S_LRV_SAME = 45  # 1.0: velocity reads used in the pass they surround (L210 form), 0.0: on the next pass (L099)
S_LRV_KS = 46  # slots 46..50: the tick of the pass (0 = the PIPA read) at which velocity read j is taken
S_LRV_DT = 51  # slots 51..55: read j's time after that tick, s (the truth is carried to it)
N_S = 56
# ---- LGCState.V: vectors ----
V_RN, V_VN, V_GPN, V_LP, V_AFCP, V_VMOONP = 0, 1, 2, 3, 4, 5
V_OUT_UNFCP, V_OUT_UNWCP, V_AFP, V_THRB, V_DGRAMP, V_WM = 6, 7, 8, 9, 10, 11
N_V = 12
# ---- LGCState.M: matrices ----
M_CGP, M_CBP_PIP = 0, 1
N_M = 2
# ---- LGCState.LRR: the landing-radar read routine (five velocity reads per pass) ----
LRR_VN = 0  # velocity reads this pass
LRR_ALLGOOD = 1  # 1.0: every read this pass had data good
LRR_T_U = 2  # time of the mid-sampling read
LRR_T_PREV = 3  # time of the previous PIPA read (-1: none)
N_LRR = 4
# ---- LGCState.LRRV rows ----
LRRV_VSUM, LRRV_DVU, LRRV_VPREV, LRRV_GPREV = 0, 1, 2, 3  # sum of (count - 12288); PIPA at mid; state
LRRV_CBP_U = 4  # rows 4..6: the CDU attitude at the mid-sampling read
N_LRRV = 7
N_LRS = 24  # navigation.LR_N


class LGCState(NamedTuple):
    """The R-695 computer's memory: S scalars (S_*), V vectors (V_*), M 3x3 matrices (M_*), the
    landing-radar memory LRS (navigation.LR_*), the onboard beam vectors LRB (rows HBEAM, VX, VY,
    VZ) and the radar-read memory LRR (LRR_*) with its vectors LRRV (LRRV_*)."""

    S: np.ndarray
    V: np.ndarray
    M: np.ndarray
    LRS: np.ndarray
    LRB: np.ndarray
    LRR: np.ndarray
    LRRV: np.ndarray


def new_state() -> LGCState:
    """Blank memory (:func:`apollo_descent.lgc.servicer.lgc_start` fills it)."""
    LRR = np.zeros(N_LRR)
    LRR[LRR_ALLGOOD] = 1.0
    LRR[LRR_T_PREV] = -1.0
    return LGCState(np.zeros(N_S), np.zeros((N_V, 3)), np.zeros((N_M, 3, 3)), np.zeros(N_LRS), np.zeros((4, 3)),
                    LRR, np.zeros((N_LRRV, 3)))
