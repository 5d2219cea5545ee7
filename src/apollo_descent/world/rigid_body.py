"""TRUTH: the LM's rotational dynamics for the flown DAP: rigid body, the sixteen RCS jets, the
descent engine's trim gimbal and its thrust-offset torque.

Body axes are the LM's (X along the descent engine's nominal thrust, up; Y and Z the pitch and
roll axes of the DAP's Q and R); the attitude is the quaternion of the body in stable-member
(platform) axes, the inertial frame the world flies in. Euler's equations with a diagonal inertia
that follows the mass, four RK4 stages per step with the step's torques held constant.

Where each number comes from (Luminary 099 = the Apollo 11 rope, Virtual AGC transcription):

- **Inertia as a function of mass.** Luminary 099's DAP models the one-jet angular acceleration
  about P (X), Q (Y), R (Z) as ``1JACC = A/(mass + C) + B`` (AOSTASK_AND_AOSJOB, 1/ACCS, descent
  coefficients INERCONA/B/C; A at pi/4 rad/s^2 x 2^16 kg, B at pi/4 rad/s^2, C at 2^16 kg) and
  its one-jet torque as 550 lbf ft (CONTROLLED_CONSTANTS TORKJET1 "550 / .2": the torque divided
  by the 0.2 deg/s trim-gimbal rate, used in 1/ACCS as I = TORKJET1 / 1JACC). So the inertia the
  flown DAP assumed is I = 550 lbf ft / 1JACC(mass): about 34 000 kg m^2 on each axis at
  15 000 kg. RECONSTRUCTED: those are the true inertias here, no products of inertia (the DAP
  has none), no d(I)/dt term.
- **Pivot to centre of mass** ``L,PVT-CG = A/(mass + C) + B`` at 8 ft (the same routine, the
  fifth descent fit): 0.87 m at 15 000 kg, 1.6 m at 7 000 kg, the centre of mass rising as
  propellant burns. RECONSTRUCTED: the centre of mass lies on the X axis at that distance above
  the pivot, offset sideways by a fixed amount such that the thrust through it needs the
  scenario's ``vehicle.trim_offset`` at the initial mass (``cg_offset``).
- **Jets.** 100 lbf = 444.8 N each (FRCS2 = 200 lbf for two jets). Quads at (Y, Z) = (+a, +a)
  (quad 1), (+a, -a) (2), (-a, -a) (3), (-a, +a) (4) with a = 5.5 ft = 1.676 m (RECONSTRUCTED:
  the 550 lbf ft one-jet torque of TORKJET1 over 100 lbf), jets 4q-3 .. 4q on quad q: two firing
  along X (forces -X, +X), two sideways. The channel bits and each jet's force direction are the
  listing's: the Q,R jet tables ALLJETS/TYPEPOLY (channel 5: -U 6 13, -V 2 9, +U 5 14, +V 1 10,
  -X 1 5 9 13, +X 2 6 10 14), the P-axis tables JETSALL/TYPEP (channel 6: +P, -P, +-Y, +-Z,
  quads 1-3, 2-4) and the failure tables 5FAILTAB/6FAILTAB with channel 32's "THRUSTERS 2 & 4 ..."
  (RCS_FAILURE_MONITOR, INPUT_OUTPUT_CHANNEL_BIT_DESCRIPTIONS); U = (Q + R)/sqrt 2, V = (R - Q)/sqrt 2
  as ROT-TOUV forms them. Only this placement gives every table's sign (tests/test_rigid_body.py
  checks each). The quads' height above the pivot, ``QUAD_X`` = 2.6 m, is RECONSTRUCTED (it only
  couples a single side jet into pitch or yaw; the DAP fires side jets in pairs). Propellant: the
  scenario's RCS exhaust velocity (Isp 290 s).
- **Trim gimbal.** Channel 12 bits 9/10 = -/+ pitch, 11/12 = -/+ roll bell motion (the channel
  list); 0.2 deg/s (TORKJET1, and the DAP's ACCDOT = T L/I x 0.2 deg/s), +-6 deg (R-695, trim-gimbal
  maximum displacement). A positive pitch (roll) drive turns the engine positively about body Y
  (Z), which with the pivot below the centre of mass gives a negative Q (R) angular acceleration
  rate: 1/ACCS's "POSITIVE ROTATION, NEGATIVE Q(R)ACCDOT". RECONSTRUCTED: the gimbal at zero when
  the flight starts.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel

LBF = 4.4482216152605      # N
FT = 0.3048                # m
JET_THRUST = 100.0 * LBF   # N per jet (Luminary 099 FRCS2 = 200 lbf for two jets)
JET_TORQUE = 550.0 * LBF * FT   # N m, the DAP's one-jet torque (TORKJET1 = 550 lbf ft / 0.2 deg/s)
QUAD_ARM = JET_TORQUE / JET_THRUST   # m, 5.5 ft: the quads' Y and Z offsets (RECONSTRUCTED)
QUAD_X = 2.6               # m above the engine pivot, RECONSTRUCTED
GIMBAL_RATE = math.radians(0.2)   # rad/s (TORKJET1's 0.2 deg/s)
GIMBAL_LIMIT = math.radians(6.0)  # rad (R-695: trim gimbal maximum displacement 6 deg)

# 1/ACCS descent fits, value = A / (mass / 2^16 + C) + B; rows P, Q, R (x pi/4 rad/s^2), then
# L,PVT-CG (x 8 ft) [Luminary 099 AOSTASK_AND_AOSJOB INERCONA, INERCONB, INERCONC]
INERTIA_FIT = np.array([
    [0.0059347674, 0.002989, 0.008721],
    [0.0014979264, 0.018791, -0.068163],
    [0.0010451889, 0.021345, -0.066027],
    [0.0410511917, 0.155044, -0.025233],
])

# the sixteen jets, 1-16: quad, force direction in body axes
# quad positions (Y, Z) in units of QUAD_ARM
QUAD_YZ = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, -1.0], [-1.0, 1.0]])
JET_DIR = np.array([
    [-1, 0, 0], [1, 0, 0], [0, 0, -1], [0, -1, 0],      # quad 1: jets 1-4
    [-1, 0, 0], [1, 0, 0], [0, 0, 1], [0, -1, 0],       # quad 2: jets 5-8
    [-1, 0, 0], [1, 0, 0], [0, 0, 1], [0, 1, 0],        # quad 3: jets 9-12
    [-1, 0, 0], [1, 0, 0], [0, 0, -1], [0, 1, 0],       # quad 4: jets 13-16
], dtype=np.float64)
# the jet each output bit fires: channel 5 bits 1-8, then channel 6 bits 1-8
BIT_JET = np.array([1, 2, 5, 6, 9, 10, 13, 14, 7, 3, 15, 11, 12, 8, 4, 16], dtype=np.int64)
N_ON = 20   # on-time slots: 16 jet bits, then channel 12 bits 9, 10, 11, 12 (-pitch, +pitch, -roll, +roll)

# state vector X
Q0, W0, GP, GR, RCS_KG, JET_S = 0, 4, 7, 8, 9, 10
NX = 11
# outputs of rigid_step
O_THRUST, O_FORCE, O_CDU, O_TORQUE = 0, 3, 6, 9
NOUT = 12


@kernel
def dap_fit(k, mass):
    """Luminary 099's 1/ACCS descent fit k (0-2: one-jet acceleration about P, Q, R in rad/s^2;
    3: L,PVT-CG in m) at ``mass`` kg."""
    v = INERTIA_FIT[k, 0] / (mass / 65536.0 + INERTIA_FIT[k, 2]) + INERTIA_FIT[k, 1]
    if k == 3:
        return v * 8.0 * FT
    return v * math.pi / 4.0


@kernel
def inertia(k, mass):
    """Moment of inertia about body axis k (kg m^2): the DAP's one-jet torque over its 1JACC."""
    return JET_TORQUE / dap_fit(k, mass)


@kernel
def pivot_to_cg(mass):
    """Engine pivot to centre of mass along X (m), Luminary 099's L,PVT-CG."""
    return dap_fit(3, mass)


def cg_offset(trim_y: float, trim_z: float, mass: float) -> tuple[float, float]:
    """The centre of mass's fixed sideways offset (Y, Z in m) that makes the thrust through it lie
    ``trim_y``, ``trim_z`` (rad) from body X toward +Y, +Z at ``mass``: the scenario's trim offset
    at the start. RECONSTRUCTED (no source for the LM's lateral centre of mass)."""
    L = float(pivot_to_cg(mass))
    return L * math.tan(trim_y), L * math.tan(trim_z)


@kernel
def engine_dir(gp, gr):
    """Unit thrust direction in body axes for trim angles gp (about Y) and gr (about Z)."""
    cp = math.cos(gp)
    return math.cos(gr) * cp, math.sin(gr) * cp, -math.sin(gp)


@kernel
def quat_rotate(q0, q1, q2, q3, x, y, z):
    """The body vector (x, y, z) in stable-member axes (q: body to stable member)."""
    tx = 2.0 * (q2 * z - q3 * y)
    ty = 2.0 * (q3 * x - q1 * z)
    tz = 2.0 * (q1 * y - q2 * x)
    return (x + q0 * tx + q2 * tz - q3 * ty,
            y + q0 * ty + q3 * tx - q1 * tz,
            z + q0 * tz + q1 * ty - q2 * tx)


@kernel
def cdu_angles(q0, q1, q2, q3):
    """Gimbal angles (outer X, inner Y, middle Z; rad) of the body attitude q: the angles whose
    matrix Rx(X) Rz(Z) Ry(Y) (R-695 Eq 13, Luminary's *NBSM*) takes stable-member components to
    body components."""
    bx = quat_rotate(q0, q1, q2, q3, 1.0, 0.0, 0.0)   # rows of that matrix: body axes in SM
    by = quat_rotate(q0, q1, q2, q3, 0.0, 1.0, 0.0)
    bz = quat_rotate(q0, q1, q2, q3, 0.0, 0.0, 1.0)
    s = bx[1]
    if s > 1.0:
        s = 1.0
    elif s < -1.0:
        s = -1.0
    zm = math.asin(s)
    yi = math.atan2(-bx[2], bx[0])
    xo = math.atan2(-bz[1], by[1])
    return xo, yi, zm


def quat_from_cdus(xo: float, yi: float, zm: float) -> np.ndarray:
    """The body-to-stable-member quaternion (scalar first) of gimbal angles X, Y, Z (rad)."""
    def rx(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])

    def ry(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])

    def rz(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])

    R = (rx(xo) @ rz(zm) @ ry(yi)).T          # body -> SM
    t = np.trace(R)
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        q = np.array([s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = np.zeros(4)
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = s / 4
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    return q / np.linalg.norm(q)


def new_state(xo: float = 0.0, yi: float = 0.0, zm: float = 0.0) -> np.ndarray:
    """A rigid-body state at rest at gimbal angles X, Y, Z, trim gimbal at zero."""
    X = np.zeros(NX)
    X[Q0:Q0 + 4] = quat_from_cdus(xo, yi, zm)
    return X


@kernel
def _deriv(q0, q1, q2, q3, wx, wy, wz, Ix, Iy, Iz, Mx, My, Mz):
    """Time derivatives of the quaternion and the body rates (Euler's equations)."""
    dq0 = 0.5 * (-q1 * wx - q2 * wy - q3 * wz)
    dq1 = 0.5 * (q0 * wx + q2 * wz - q3 * wy)
    dq2 = 0.5 * (q0 * wy + q3 * wx - q1 * wz)
    dq3 = 0.5 * (q0 * wz + q1 * wy - q2 * wx)
    dwx = (Mx - (Iz - Iy) * wy * wz) / Ix
    dwy = (My - (Ix - Iz) * wz * wx) / Iy
    dwz = (Mz - (Iy - Ix) * wx * wy) / Iz
    return dq0, dq1, dq2, dq3, dwx, dwy, dwz


@kernel
def integrate(X, h, Ix, Iy, Iz, Mx, My, Mz):
    """Advance attitude and rates in X by h under the constant body torque M (one RK4 step)."""
    s0 = (X[0], X[1], X[2], X[3], X[4], X[5], X[6])
    k1 = _deriv(s0[0], s0[1], s0[2], s0[3], s0[4], s0[5], s0[6], Ix, Iy, Iz, Mx, My, Mz)
    a = 0.5 * h
    k2 = _deriv(s0[0] + a * k1[0], s0[1] + a * k1[1], s0[2] + a * k1[2], s0[3] + a * k1[3],
                s0[4] + a * k1[4], s0[5] + a * k1[5], s0[6] + a * k1[6], Ix, Iy, Iz, Mx, My, Mz)
    k3 = _deriv(s0[0] + a * k2[0], s0[1] + a * k2[1], s0[2] + a * k2[2], s0[3] + a * k2[3],
                s0[4] + a * k2[4], s0[5] + a * k2[5], s0[6] + a * k2[6], Ix, Iy, Iz, Mx, My, Mz)
    k4 = _deriv(s0[0] + h * k3[0], s0[1] + h * k3[1], s0[2] + h * k3[2], s0[3] + h * k3[3],
                s0[4] + h * k3[4], s0[5] + h * k3[5], s0[6] + h * k3[6], Ix, Iy, Iz, Mx, My, Mz)
    for i in range(7):
        X[i] = s0[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    n = math.sqrt(X[0] * X[0] + X[1] * X[1] + X[2] * X[2] + X[3] * X[3])
    for i in range(4):
        X[i] /= n


@kernel
def rigid_step(X, on, h, thrust, mass, cg_y, cg_z, rcs_vex, OUT):
    """One step of h seconds. ``on``: seconds each output bit was set during the step (N_ON slots:
    channel 5 bits 1-8, channel 6 bits 1-8, channel 12 bits 9-12); ``thrust``: the descent
    engine's thrust (N); ``mass`` (kg); the centre of mass's sideways offset (m); the RCS exhaust
    velocity (m/s). Updates X (attitude, rates, trim angles, RCS propellant and jet-seconds used)
    and writes OUT: the engine's unit thrust direction (stable member), the jets' mean force over
    the step (N, stable member), the gimbal angles X, Y, Z of the new attitude, the mean body
    torque (N m)."""
    # trim gimbal: driven while its bits are set, stopped at the limit
    gp0, gr0 = X[GP], X[GR]
    gp = gp0 + GIMBAL_RATE * (on[17] - on[16])
    gr = gr0 + GIMBAL_RATE * (on[19] - on[18])
    gp = min(max(gp, -GIMBAL_LIMIT), GIMBAL_LIMIT)
    gr = min(max(gr, -GIMBAL_LIMIT), GIMBAL_LIMIT)
    X[GP] = gp
    X[GR] = gr
    L = pivot_to_cg(mass)
    # engine: thrust along the (mean) trimmed direction through the pivot
    d = engine_dir(0.5 * (gp0 + gp), 0.5 * (gr0 + gr))
    rx, ry, rz = -L, -cg_y, -cg_z                      # pivot relative to the centre of mass
    Mx = (ry * d[2] - rz * d[1]) * thrust
    My = (rz * d[0] - rx * d[2]) * thrust
    Mz = (rx * d[1] - ry * d[0]) * thrust
    # jets: each bit's mean force over the step at its quad
    fx = fy = fz = 0.0
    js = 0.0
    for b in range(16):
        t_on = on[b]
        if t_on <= 0.0:
            continue
        if t_on > h:
            t_on = h
        j = BIT_JET[b] - 1
        q = j // 4
        f = JET_THRUST * t_on / h
        ux, uy, uz = JET_DIR[j, 0] * f, JET_DIR[j, 1] * f, JET_DIR[j, 2] * f
        px = QUAD_X - L
        py = QUAD_YZ[q, 0] * QUAD_ARM - cg_y
        pz = QUAD_YZ[q, 1] * QUAD_ARM - cg_z
        Mx += py * uz - pz * uy
        My += pz * ux - px * uz
        Mz += px * uy - py * ux
        fx += ux
        fy += uy
        fz += uz
        js += t_on
    X[JET_S] += js
    X[RCS_KG] += JET_THRUST * js / rcs_vex
    fsm = quat_rotate(X[0], X[1], X[2], X[3], fx, fy, fz)
    integrate(X, h, inertia(0, mass), inertia(1, mass), inertia(2, mass), Mx, My, Mz)
    dsm = quat_rotate(X[0], X[1], X[2], X[3], d[0], d[1], d[2])
    ang = cdu_angles(X[0], X[1], X[2], X[3])
    for i in range(3):
        OUT[O_THRUST + i] = dsm[i]
        OUT[O_FORCE + i] = fsm[i]
        OUT[O_CDU + i] = ang[i]
    OUT[O_TORQUE] = Mx
    OUT[O_TORQUE + 1] = My
    OUT[O_TORQUE + 2] = Mz


def angular_momentum_sm(X: np.ndarray, mass: float) -> np.ndarray:
    """The body's angular momentum (kg m^2/s) in stable-member axes."""
    I = np.array([float(inertia(k, mass)) for k in range(3)])
    h = I * X[W0:W0 + 3]
    return np.array(quat_rotate(X[0], X[1], X[2], X[3], h[0], h[1], h[2]))


def kinetic_energy(X: np.ndarray, mass: float) -> float:
    """Rotational kinetic energy (J)."""
    I = np.array([float(inertia(k, mass)) for k in range(3)])
    w = X[W0:W0 + 3]
    return 0.5 * float(I @ (w * w))
