"""True motion and exact IMU increments (numba).

The truth is built from kinematics, never from the navigation algorithm:

* segment trajectories: Euler angles and forward speed are piecewise linear in
  time (closed form); velocity is speed along the forward axis Y_b (zero angle
  of attack and sideslip); position comes from a 4th-order Runge-Kutta
  integration of the geodetic position equations with that analytic velocity;
* ballistic flight: a point mass with drag in a standard atmosphere, integrated
  with RK4 at the sample interval; attitude along the velocity; roll from a
  linearly decaying spin.

IMU increments are the integrals over each sample interval of the inertial
angular rate and of the specific force resolved in the moving IMU frame S2,
as a real IMU outputs them: 3-point Gauss-Legendre quadrature per interval,
split at segment boundaries so that every piece is smooth.

Array layouts (k = sample index, t_k = k*h):
  att[k] = (pitch theta, roll gamma, yaw psi) of C_b^n (rad)
  vel[k] = V^n ENU (m/s);  pos[k] = (lat rad, lon rad, h m)
  enc[k] = (alpha, beta) platform angles A and B (rad)
  dth[k], dv[k] = increments over [t_k, t_{k+1}] in S2 (rad, m/s)
"""
import math

import numpy as np

from .._jit import njit
from .geo import gravity_sc, position_rates_sc, rates_tuple_sc
from .rotation import rot_small as _rot_small, rotate
from .trig import sincos, sincos_rows, small_sincos_rows

KIND_SEGMENTS = 0
KIND_BALLISTIC = 1

# Ballistic parameter vector layout
BP_MASS = 0          # kg
BP_CDS = 1           # drag coefficient x reference area (m^2)
BP_P_REF = 2         # air pressure at h_ref (Pa)
BP_T_REF = 3         # air temperature at h_ref (K)
BP_H_REF = 4         # reference height (m)
BP_SPIN0 = 5         # initial roll rate (rad/s)
BP_SPIN_DECAY = 6    # roll-rate decay (rad/s^2)
BP_GAMMA0 = 7        # initial roll angle (rad)
BP_DRAG_ON = 8       # 1.0 drag on, 0.0 vacuum
N_BP = 9

_LAPSE = 0.0065        # K/m, ISA troposphere
_R_AIR = 287.05287     # J/(kg K)
_G_ISA = 9.80665
_ISA_EXP = _G_ISA / (_R_AIR * _LAPSE)


@njit(inline="always")
def air_density(h, bp):
    """ISA troposphere referenced to (p_ref, T_ref) at h_ref (kg/m^3)."""
    T = bp[BP_T_REF] - _LAPSE * (h - bp[BP_H_REF])
    if T < 150.0:
        T = 150.0
    p = bp[BP_P_REF] * (T / bp[BP_T_REF]) ** _ISA_EXP
    return p / (_R_AIR * T)


@njit(inline="always")
def ballistic_accel_xyz(vE, vN, vU, lat, h, model, bp):
    """dV^n/dt of the drag point mass: drag - (2 w_ie + w_en) x V + g^n (m/s^2, ENU)."""
    return _ballistic_accel_sc(vE, vN, vU, math.sin(lat), math.cos(lat), h, air_density(h, bp), model, bp)


@njit(inline="always")
def _ballistic_accel_sc(vE, vN, vU, sl, cl, h, rho, model, bp):
    """ballistic_accel_xyz from sin, cos of the latitude and the air density rho (kg/m^3) at h."""
    ie0, ie1, ie2, en0, en1, en2 = rates_tuple_sc(sl, cl, h, vE, vN, model)
    speed = math.sqrt(vE * vE + vN * vN + vU * vU)
    k = 0.0
    if bp[BP_DRAG_ON] > 0.0 and speed > 0.0:
        k = 0.5 * rho * speed * bp[BP_CDS] / bp[BP_MASS]
    wx = 2.0 * ie0 + en0
    wy = 2.0 * ie1 + en1
    wz = 2.0 * ie2 + en2
    g = gravity_sc(sl, h, model)
    return (-k * vE - (wy * vU - wz * vN),
            -k * vN - (wz * vE - wx * vU),
            -k * vU - (wx * vN - wy * vE) - g)


@njit(inline="always")
def _ballistic_deriv(y, model, bp, dy):
    """y = (vE, vN, vU, lat, lon, h); the latitude's sine and cosine once for both parts."""
    sl = math.sin(y[3])
    cl = math.cos(y[3])
    ax, ay, az = _ballistic_accel_sc(y[0], y[1], y[2], sl, cl, y[5], air_density(y[5], bp), model, bp)
    dy[0] = ax
    dy[1] = ay
    dy[2] = az
    dy[3], dy[4], dy[5] = position_rates_sc(sl, cl, y[5], y[0], y[1], y[2])


@njit
def ballistic_integrate(V0, pos0, h, n_max, model, bp, vel, pos):
    """RK4 flight from (V0, pos0) with step h, stored at samples 0..n.

    Stops at the last sample before the projectile descends through its launch
    height, or at n_max samples.  Returns (n, t_impact): n samples stored
    after the initial one, and the interpolated time of the crossing (s; -1 if
    it did not fall back within n_max).
    """
    y = np.empty(6)
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    tmp = np.empty(6)
    # element loops, not slice assignments: numba compiles a slice assignment's shape check with its
    # formatted error message, whose string machinery costs seconds of every cold compile
    for i in range(3):
        y[i] = V0[i]
        y[3 + i] = pos0[i]
        vel[0, i] = V0[i]
        pos[0, i] = pos0[i]
    h0 = pos0[2]
    for k in range(n_max):
        _ballistic_deriv(y, model, bp, k1)
        for i in range(6):
            tmp[i] = y[i] + 0.5 * h * k1[i]
        _ballistic_deriv(tmp, model, bp, k2)
        for i in range(6):
            tmp[i] = y[i] + 0.5 * h * k2[i]
        _ballistic_deriv(tmp, model, bp, k3)
        for i in range(6):
            tmp[i] = y[i] + h * k3[i]
        _ballistic_deriv(tmp, model, bp, k4)
        hprev = y[5]
        for i in range(6):
            tmp[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if tmp[2] < 0.0 and tmp[5] < h0:
            # linear interpolation of the crossing inside this step
            frac = (hprev - h0) / (hprev - tmp[5])
            return k, (k + frac) * h
        for i in range(6):
            y[i] = tmp[i]
        for i in range(3):
            vel[k + 1, i] = y[i]
            pos[k + 1, i] = y[3 + i]
    return n_max, -1.0


@njit(inline="always")
def _advance(t0s, i, last, t):
    """Segment index of time t, given that of an earlier time: the last i <= ``last`` with t0s[i] <= t
    (searchsorted(t0s, t, side="right") - 1 kept >= 0, for non-decreasing t)."""
    while i < last and t0s[i + 1] <= t:
        i += 1
    return i


@njit(inline="always")
def _segment_state(seg_t0, seg_v0, seg_a, seg_att0, seg_rate, i, t):
    """(pitch, roll, yaw, speed) of a segment trajectory at time t in its segment i (rad, m/s): the
    Euler angles and the speed are linear in time within a segment."""
    return _segment_state_sc(_segment_row(seg_t0, seg_v0, seg_a, seg_att0, seg_rate, i), t)


@njit(inline="always")
def _segment_state_sc(sg, t):
    """_segment_state from the segment's scalars (_segment_row)."""
    s_t0, s_v0, s_a, th0, ga0, ps0, dth_r, ga_rate, dps_r = sg
    tau = t - s_t0
    return th0 + dth_r * tau, ga0 + ga_rate * tau, ps0 + dps_r * tau, s_v0 + s_a * tau


@njit(inline="always")
def _segment_row(seg_t0, seg_v0, seg_a, seg_att0, seg_rate, i):
    """Segment i of the table as scalars: (start time, speed, acceleration, pitch, roll, yaw at the start,
    their rates)."""
    return (seg_t0[i], seg_v0[i], seg_a[i], seg_att0[i, 0], seg_att0[i, 1], seg_att0[i, 2], seg_rate[i, 0],
            seg_rate[i, 1], seg_rate[i, 2])


@njit(inline="always")
def _hermite(p0, p1, d0, d1, h, s):
    s2 = s * s
    s3 = s2 * s
    return ((2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * h * d0
            + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * h * d1)


@njit(inline="always")
def _piece_end(bnd, j, tb):
    """End of the quadrature/RK4 piece that starts a sample interval ending at tb: the next switch
    time bnd[j] if it falls inside, else tb (bnd sorted)."""
    if j < bnd.shape[0] and bnd[j] < tb:
        return bnd[j]
    return tb


@njit(inline="always")
def _velocity_attitude(t, V, Vdot, bp, euler, erate):
    """Attitude along the velocity (zero angle of attack) and its rates; roll from the spin law."""
    vh2 = V[0] * V[0] + V[1] * V[1]
    vh = math.sqrt(vh2)
    v2 = vh2 + V[2] * V[2]
    euler[0] = math.atan2(V[2], vh)
    euler[2] = math.atan2(-V[0], V[1])
    vhdot = (V[0] * Vdot[0] + V[1] * Vdot[1]) / vh
    erate[0] = (vh * Vdot[2] - V[2] * vhdot) / v2
    erate[2] = (V[0] * Vdot[1] - V[1] * Vdot[0]) / vh2
    p0 = bp[BP_SPIN0]
    c = bp[BP_SPIN_DECAY]
    euler[1] = bp[BP_GAMMA0] + p0 * t - 0.5 * c * t * t
    erate[1] = p0 - c * t


# Platform angle programs: per platform, segments of constant angular acceleration
#   angle(t) = th0_i + w0_i tau + acc_i tau^2 / 2,  tau = t - t0_i,  t0_i <= t < t0_{i+1}
# plus an optional motor rate ripple amp * sin(omega t + phase) (rip = [amp, omega, phase]).
# A constant-rate scheme is one segment with acc = 0 and no ripple.


@njit(inline="always")
def prog_angle(t0, th0, w0, acc, r_amp, r_omega, r_phase, t):
    """(angle, rate) of a platform program at time t (rad, rad/s), in its segment that starts at t0
    with angle th0, rate w0 and acceleration acc, with the motor ripple (amplitude, frequency, phase);
    scalars only, so that no array reference is counted in the kernels' loops."""
    tau = t - t0
    ang = th0 + w0 * tau + 0.5 * acc * tau * tau
    rate = w0 + acc * tau
    if r_amp != 0.0:
        ang += r_amp / r_omega * (math.cos(r_phase) - math.cos(r_omega * t + r_phase))
        rate += r_amp * math.sin(r_omega * t + r_phase)
    return ang, rate


@njit(inline="always")
def _program_row(prog_t0, prog_th0, prog_w0, prog_acc, rip, i):
    """Segment i of a platform program and its motor ripple as scalars (prog_angle's arguments)."""
    return prog_t0[i], prog_th0[i], prog_w0[i], prog_acc[i], rip[0], rip[1], rip[2]


@njit(inline="always")
def _no_ripple(pr):
    """A program segment (_program_row) with its ripple amplitude the constant 0.0, so that the
    compiler drops the ripple's trig from the loop that uses it."""
    return pr[0], pr[1], pr[2], pr[3], 0.0, pr[5], pr[6]


@njit(inline="always")
def prog_step(t0, w0, acc, r_amp, r_omega, r_phase, t_mid, delta):
    """(angle change from t_mid to t_mid + delta, rate at t_mid + delta) in the program segment of
    prog_angle."""
    tau = t_mid - t0
    w_mid = w0 + acc * tau
    dang = w_mid * delta + 0.5 * acc * delta * delta
    rate = w_mid + acc * delta
    if r_amp != 0.0:
        t = t_mid + delta
        dang += r_amp / r_omega * (math.cos(r_omega * t_mid + r_phase) - math.cos(r_omega * t + r_phase))
        rate += r_amp * math.sin(r_omega * t + r_phase)
    return dang, rate


@njit(inline="always")
def _sensor_trig(ct, st, cg, sg, cp, sp, dth, dga, dps, vE, vN, vU, aE, aN, aU,
                 g, ie0, ie1, ie2, en0, en1, en2, ca, sa, cb, sb, dalpha, dbeta):
    """Inertial rate and specific force in S2 from the trig of the attitude and platform angles.

    (theta, gamma, psi) attitude of C_b^n with rates (dth, dga, dps); V, dV/dt (ENU);
    g and the Earth/transport rates at that instant; (alpha, beta) platform angles with
    d(alpha)/dt = dalpha and d(beta)/dt = dbeta.  Returns (wx, wy, wz, fx, fy, fz) in S2.
    """
    # C_b^n = Rz(psi) Rx(theta) Ry(gamma)
    c00 = cp * cg - sp * st * sg
    c01 = -sp * ct
    c02 = cp * sg + sp * st * cg
    c10 = sp * cg + cp * st * sg
    c11 = cp * ct
    c12 = sp * sg - cp * st * cg
    c20 = -ct * sg
    c21 = st
    c22 = ct * cg
    # omega_ib^b = omega_nb^b (Euler rates) + C_n^b (w_ie + w_en)
    i0, i1, i2 = ie0 + en0, ie1 + en1, ie2 + en2
    wbx = cg * dth - sg * ct * dps + c00 * i0 + c10 * i1 + c20 * i2
    wby = dga + st * dps + c01 * i0 + c11 * i1 + c21 * i2
    wbz = sg * dth + cg * ct * dps + c02 * i0 + c12 * i1 + c22 * i2
    # f^n = dV/dt + (2 w_ie + w_en) x V - g^n,  g^n = (0, 0, -g)
    wx = 2.0 * ie0 + en0
    wy = 2.0 * ie1 + en1
    wz = 2.0 * ie2 + en2
    fnx = aE + (wy * vU - wz * vN)
    fny = aN + (wz * vE - wx * vU)
    fnz = aU + (wx * vN - wy * vE) + g
    fbx = c00 * fnx + c10 * fny + c20 * fnz
    fby = c01 * fnx + c11 * fny + c21 * fnz
    fbz = c02 * fnx + c12 * fny + c22 * fnz
    # x^S2 = (C_S2^b)^T x^b with C_S2^b = Ry(alpha) Rx(beta); plus omega_bS2^S2
    wsx = ca * wbx - sa * wbz + dbeta
    wsy = sa * sb * wbx + cb * wby + ca * sb * wbz + dalpha * cb
    wsz = sa * cb * wbx - sb * wby + ca * cb * wbz - dalpha * sb
    fsx = ca * fbx - sa * fbz
    fsy = sa * sb * fbx + cb * fby + ca * sb * fbz
    fsz = sa * cb * fbx - sb * fby + ca * cb * fbz
    return wsx, wsy, wsz, fsx, fsy, fsz


@njit(python_callable=False)
def split_pieces(bnd, h, n):
    """The quadrature pieces: sample intervals [k h, (k + 1) h] cut at the interior times ``bnd`` (s, sorted).

    Returns (piece_k, t0, t1): the interval of each piece of positive length and its start and end
    (s), in time order, so that every piece sees smooth motion and a constant platform program.
    """
    nb = bnd.shape[0]
    piece_k = np.empty(n + nb, np.int64)
    piece_t0 = np.empty(n + nb)
    piece_t1 = np.empty(n + nb)
    p = 0
    ib = 0
    for k in range(n):
        ta = k * h
        tb = (k + 1) * h
        while ib < nb and bnd[ib] <= ta:
            ib += 1
        t0 = ta
        j = ib
        while True:
            t1 = _piece_end(bnd, j, tb)
            if 0.5 * (t1 - t0) > 0.0:
                piece_k[p] = k
                piece_t0[p] = t0
                piece_t1[p] = t1
                p += 1
            if t1 >= tb:
                break
            t0 = t1
            j += 1
    return piece_k[:p], piece_t0[:p], piece_t1[:p]


# How generate_truth works on a block of pieces (whole sample intervals, at most _W pieces):
# 1. a pass writes each piece's angles and rates at its Gauss-Legendre nodes (the angle at the middle
#    node, the change from it to each node) into rows of the block (vectorised where the block lies in
#    one segment of the trajectory and of both programs, without motor ripple);
# 2. kernels.trig evaluates their sines and cosines row by row, four lanes at a time: the middle-node
#    angles by trig.sincos, the changes by the short series of rotation.rot_small;
# 3. (segment trajectories) RK4 positions, unless the track is given (generate_truth), then the Earth
#    terms and platform angles at the piece ends in loops that vectorise, copied to the samples;
# 4. a pass without branches or calls evaluates the rate and specific force at the nodes: it
#    vectorises across pieces; the node values are then summed into the increments in time order.
SPIN_LIBM_RATE = 1.0            # rad/s: roll rate from which the angles' trig is libm's (generate_truth)
_XQ = (-1.0, 0.0, 1.0)          # 3-point Gauss-Legendre nodes on [-1, 1], in units of sqrt(3/5)
_WQ = (5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0)   # and their weights

# angle rows (of _ANG, _SIN, _COS below)
_A_GA, _A_AL, _A_BE = 0, 1, 2   # roll, platform A and platform B angle at the middle node (rad)
_A_TH, _A_PS = 3, 4             # segments: pitch and yaw at the middle node (rad)
_A_NODE = 5                     # + 3 q + (0, 1, 2): change of roll, A, B from the middle node to node q (rad)
_A_SNODE = 14                   # + 2 q + (0, 1): segments: change of pitch, yaw to node q (rad)
_N_ANG = 20
# rows of the other per-piece inputs (of _PIN)
_P_MID, _P_D, _P_HALF = 0, 1, 2     # middle time, node offset, half length (s)
_P_NODE = 3                         # + 3 q + (0, 1, 2): d(alpha)/dt, d(beta)/dt, d(gamma)/dt at node q (rad/s)
_P_TA = 12                          # start of the piece's sample interval, k h (s)
_P_DTH, _P_DPS, _P_V, _P_A = 13, 14, 15, 16   # segments: pitch, yaw rate; speed at the middle; acceleration
_N_PIN = 17
# rows of the per-sample table: g, w_ie (3), w_en (3), air density, and (ballistic) V and dV/dt (3 each)
_S_G, _S_IE, _S_EN, _S_RHO, _S_VEL, _S_ACC = 0, 1, 4, 7, 8, 11
_N_SAMP = 14
N_SAMPLE_ROWS = _N_SAMP              # rows of generate_truth's samp
TRACK_ROWS = _S_RHO                 # of which a segment trajectory's track (a flight's: all)

# The block: one flat array of rows of _W columns (a column per piece), so that every row lies a
# constant distance from every other and the node passes need no run-time aliasing checks to vectorise.
_W = 320                        # columns: pieces per block (a block ends where a sample interval ends)
MAX_PIECES_PER_SAMPLE = _W      # quadrature pieces of one sample interval: at most _W - 1 switches in it
_ANG = 0                        # per-piece angles (_A_* rows)
_SIN = _ANG + _N_ANG            # their sines
_COS = _SIN + _N_ANG            # and cosines
_PIN = _COS + _N_ANG            # other per-piece inputs (_P_* rows)
_PK = _PIN + _N_PIN             # the sample table at both ends of each piece's interval (_gather_samples)
_POUT = _PK + 2 * _N_SAMP       # weighted rate (3) and specific force (3) at each of the three nodes
_EANG = _POUT + 18              # segments, at each piece end: pitch, yaw, roll, speed
_ESIN = _EANG + 4               # sines and cosines of that pitch and yaw
_ECOS = _ESIN + 2
_EPOS = _ECOS + 2               # segments, at each piece end: sin, cos of the latitude, height, V E, V N
_ESLOW = _EPOS + 5              # and there gravity, w_ie (3), w_en (3) (the _S_G .. _S_EN + 2 order)
_EENC = _ESLOW + 7              # and the platform angles A and B
_N_ROWS = _EENC + 2


@njit(inline="always")
def _turn(blk, a, x, c):
    """(cos(a + x), sin(a + x)) at piece column c from the block's cosine and sine rows of angles a and x."""
    return rotate(blk[(_COS + a) * _W + c], blk[(_SIN + a) * _W + c], blk[(_COS + x) * _W + c],
                  blk[(_SIN + x) * _W + c])


@njit(inline="always")
def _slow_terms(sl, cl, hgt, vE, vN, model):
    """Gravity (m/s^2), w_ie and w_en (rad/s, ENU) from sin, cos of the latitude, the height (m) and
    the velocity east and north (m/s): the sample table's rows _S_G .. _S_EN + 2 in order."""
    ie0, ie1, ie2, en0, en1, en2 = rates_tuple_sc(sl, cl, hgt, vE, vN, model)
    return gravity_sc(sl, hgt, model), ie0, ie1, ie2, en0, en1, en2


@njit(inline="always")
def _put_slow(samp, k, sl, cl, hgt, vE, vN, model):
    """Gravity and the Earth and transport rates at sample k (_slow_terms)."""
    (samp[_S_G, k], samp[_S_IE, k], samp[_S_IE + 1, k], samp[_S_IE + 2, k], samp[_S_EN, k], samp[_S_EN + 1, k],
     samp[_S_EN + 2, k]) = _slow_terms(sl, cl, hgt, vE, vN, model)


@njit(inline="always")
def _put_piece(blk, c, t0, t1, ta, segments, sg, spin, decoupled, gamma0, pa, pb):
    """Step 1 for one piece [t0, t1] of the sample interval that starts at ta (s), into column c.

    sg: the trajectory segment's scalars (_segment_row; unused for a flight), spin: (roll at 0, roll
    rate at 0, roll-rate decay) of a flight, pa, pb: the platform programs' segments (_program_row).
    Scalars only: the loop that calls it for a block in one segment of everything vectorises.
    """
    gl_d = math.sqrt(0.6)
    half = 0.5 * (t1 - t0)
    mid = 0.5 * (t1 + t0)
    d = half * gl_d
    a_t0, a_th0, a_w0, a_acc, ra0, ra1, ra2 = pa
    b_t0, b_th0, b_w0, b_acc, rb0, rb1, rb2 = pb
    s_a, dth_r, ga_rate_s, dps_r = sg[2], sg[6], sg[7], sg[8]
    gamma_0, spin0, spin_decay = spin
    if segments:
        th_m, ga_m, ps_m, v_m = _segment_state_sc(sg, mid)
        ga_rate_m = ga_rate_s
        blk[(_ANG + _A_TH) * _W + c] = th_m
        blk[(_ANG + _A_PS) * _W + c] = ps_m
        blk[(_PIN + _P_DTH) * _W + c] = dth_r
        blk[(_PIN + _P_DPS) * _W + c] = dps_r
        blk[(_PIN + _P_V) * _W + c] = v_m
        blk[(_PIN + _P_A) * _W + c] = s_a
    else:
        ga_m = gamma_0 + spin0 * mid - 0.5 * spin_decay * mid * mid
        ga_rate_m = spin0 - spin_decay * mid
    al_p, _ = prog_angle(a_t0, a_th0, a_w0, a_acc, ra0, ra1, ra2, mid)
    be_m, _ = prog_angle(b_t0, b_th0, b_w0, b_acc, rb0, rb1, rb2, mid)
    blk[(_ANG + _A_GA) * _W + c] = ga_m
    blk[(_ANG + _A_AL) * _W + c] = al_p - (ga_m - gamma0) if decoupled else al_p
    blk[(_ANG + _A_BE) * _W + c] = be_m
    blk[(_PIN + _P_MID) * _W + c] = mid
    blk[(_PIN + _P_TA) * _W + c] = ta
    blk[(_PIN + _P_D) * _W + c] = d
    blk[(_PIN + _P_HALF) * _W + c] = half
    for q in range(3):
        # _XQ[q] as arithmetic (the same -1.0, 0.0, 1.0): indexing the tuple with the loop's variable
        # would keep the caller's loop from vectorising
        delta = (q - 1.0) * d
        if segments:
            dgam = ga_rate_m * delta
            dga_node = ga_rate_m
            blk[(_ANG + _A_SNODE + 2 * q) * _W + c] = dth_r * delta
            blk[(_ANG + _A_SNODE + 2 * q + 1) * _W + c] = dps_r * delta
        else:
            dgam = ga_rate_m * delta - 0.5 * spin_decay * delta * delta
            dga_node = ga_rate_m - spin_decay * delta
        dal, dalpha = prog_step(a_t0, a_w0, a_acc, ra0, ra1, ra2, mid, delta)
        dbe, dbeta = prog_step(b_t0, b_w0, b_acc, rb0, rb1, rb2, mid, delta)
        if decoupled:
            dal -= dgam
            dalpha -= dga_node
        blk[(_ANG + _A_NODE + 3 * q) * _W + c] = dgam
        blk[(_ANG + _A_NODE + 3 * q + 1) * _W + c] = dal
        blk[(_ANG + _A_NODE + 3 * q + 2) * _W + c] = dbe
        blk[(_PIN + _P_NODE + 3 * q) * _W + c] = dalpha
        blk[(_PIN + _P_NODE + 3 * q + 1) * _W + c] = dbeta
        blk[(_PIN + _P_NODE + 3 * q + 2) * _W + c] = dga_node


@njit(inline="always")
def _block_programs(prog_a, prog_b, i_a, i_b, t_first, t_last):
    """Both programs' running indices advanced to t_first, and whether a block from t_first to t_last
    (increasing times) lies in one segment of each without motor ripple: the case of the fast loops."""
    pa_t0, rip_a = prog_a[0], prog_a[4]
    pb_t0, rip_b = prog_b[0], prog_b[4]
    last_a, last_b = pa_t0.shape[0] - 1, pb_t0.shape[0] - 1
    i_a = _advance(pa_t0, i_a, last_a, t_first)
    i_b = _advance(pb_t0, i_b, last_b, t_first)
    fast = (rip_a[0] == 0.0 and rip_b[0] == 0.0 and _advance(pa_t0, i_a, last_a, t_last) == i_a
            and _advance(pb_t0, i_b, last_b, t_last) == i_b)
    return i_a, i_b, fast


@njit(python_callable=False)
def _piece_inputs(motion, prog_a, prog_b, decoupled, gamma0, h, piece_k, piece_t0, piece_t1, p0, m, idx, blk):
    """Step 1 for pieces p0 .. p0 + m - 1 (columns 0 .. m - 1 of the _ANG and _PIN rows of ``blk``).

    idx = running (segment, program A, program B) indices, carried from block to block.
    """
    kind, seg_t0, seg_v0, seg_a, seg_att0, seg_rate, bnd, bp, pos0 = motion
    pa_t0, pa_th0, pa_w0, pa_acc, rip_a = prog_a
    pb_t0, pb_th0, pb_w0, pb_acc, rip_b = prog_b
    segments = kind == KIND_SEGMENTS
    spin = (bp[BP_GAMMA0], bp[BP_SPIN0], bp[BP_SPIN_DECAY])
    last_seg = seg_t0.shape[0] - 2
    last_a = pa_t0.shape[0] - 1
    last_b = pb_t0.shape[0] - 1
    # The indices at the block's first and last middle times; where they are equal (the middle times
    # increase), every piece of the block lies in one segment of the trajectory and of each program.
    mid_first = 0.5 * (piece_t1[p0] + piece_t0[p0])
    mid_last = 0.5 * (piece_t1[p0 + m - 1] + piece_t0[p0 + m - 1])
    i_s = _advance(seg_t0, idx[0], last_seg, mid_first) if segments else idx[0]
    i_a, i_b, fast = _block_programs(prog_a, prog_b, idx[1], idx[2], mid_first, mid_last)
    if fast and (not segments or _advance(seg_t0, i_s, last_seg, mid_last) == i_s):
        idx[0], idx[1], idx[2] = i_s, i_a, i_b
        sg = _segment_row(seg_t0, seg_v0, seg_a, seg_att0, seg_rate, i_s)
        pa = _no_ripple(_program_row(pa_t0, pa_th0, pa_w0, pa_acc, rip_a, i_a))
        pb = _no_ripple(_program_row(pb_t0, pb_th0, pb_w0, pb_acc, rip_b, i_b))
        # views: their indices are known to be >= 0, which the vectoriser needs
        k_v, t0_v, t1_v = piece_k[p0:p0 + m], piece_t0[p0:p0 + m], piece_t1[p0:p0 + m]
        for c in range(m):
            _put_piece(blk, c, t0_v[c], t1_v[c], k_v[c] * h, segments, sg, spin, decoupled, gamma0, pa, pb)
        return
    for c in range(m):
        t0 = piece_t0[p0 + c]
        t1 = piece_t1[p0 + c]
        mid = 0.5 * (t1 + t0)
        idx[1] = _advance(pa_t0, idx[1], last_a, mid)
        idx[2] = _advance(pb_t0, idx[2], last_b, mid)
        if segments:
            idx[0] = _advance(seg_t0, idx[0], last_seg, mid)
        _put_piece(blk, c, t0, t1, piece_k[p0 + c] * h, segments,
                   _segment_row(seg_t0, seg_v0, seg_a, seg_att0, seg_rate, idx[0]), spin, decoupled, gamma0,
                   _program_row(pa_t0, pa_th0, pa_w0, pa_acc, rip_a, idx[1]),
                   _program_row(pb_t0, pb_th0, pb_w0, pb_acc, rip_b, idx[2]))


@njit(python_callable=False)
def _segment_samples(motion, prog_a, prog_b, decoupled, gamma0, model, piece_k, piece_t0, piece_t1, p0, m,
                     blk, idx, state, out, samp, use_libm, track_given):
    """Step 3 of a segment trajectory: RK4 positions over pieces p0 .. p0 + m - 1, and at each sample
    they complete the attitude, velocity, position, platform angles and the Earth terms (``samp``).

    The velocity at the ends of the pieces comes from the segment table (its trig through sincos_rows
    like the nodes'); at the middle it is the middle node's.  ``state`` carries, from block to block,
    (lat, lon, h), the velocity at the current time and sin, cos of the latitude.  ``track_given``:
    the attitude, velocity, position and Earth terms are there already (see generate_truth), only the
    platform angles are left to do.
    """
    kind, seg_t0, seg_v0, seg_a, seg_att0, seg_rate, bnd, bp, pos0 = motion
    att, vel, pos, enc, dth, dv = out
    last_seg = seg_t0.shape[0] - 2
    for c in range(m):                       # pitch and yaw at every piece end
        t1 = piece_t1[p0 + c]
        idx[3] = _advance(seg_t0, idx[3], last_seg, t1)
        th, ga, ps, v = _segment_state(seg_t0, seg_v0, seg_a, seg_att0, seg_rate, idx[3], t1)
        blk[_EANG * _W + c] = th
        blk[(_EANG + 1) * _W + c] = ps
        blk[(_EANG + 2) * _W + c] = ga
        blk[(_EANG + 3) * _W + c] = v
    if track_given:
        _encoder_cols(prog_a, prog_b, decoupled, gamma0, piece_t1, p0, m, idx, blk)
        _put_sample_cols(piece_k, p0, m, blk, samp, enc, False)
        return
    sincos_rows(blk, _EANG * _W, _ESIN * _W, _ECOS * _W, np.int64(2), m, _W, use_libm)
    lat, lon, hgt, vE0, vN0, vU0, sl0, cl0 = (state[0], state[1], state[2], state[3], state[4], state[5],
                                            state[6], state[7])
    for c in range(m):
        p = p0 + c
        dt = piece_t1[p] - piece_t0[p]
        ct, st = blk[(_COS + _A_TH) * _W + c], blk[(_SIN + _A_TH) * _W + c]
        cp, sp = blk[(_COS + _A_PS) * _W + c], blk[(_SIN + _A_PS) * _W + c]
        v = blk[(_PIN + _P_V) * _W + c]
        vEm, vNm, vUm = v * (-sp * ct), v * (cp * ct), v * st
        ct, st = blk[_ECOS * _W + c], blk[_ESIN * _W + c]
        cp, sp = blk[(_ECOS + 1) * _W + c], blk[(_ESIN + 1) * _W + c]
        v = blk[(_EANG + 3) * _W + c]
        vE1, vN1, vU1 = v * (-sp * ct), v * (cp * ct), v * st
        # At rest every RK4 slope is zero and adding them leaves the position as it is, to the bit: skip
        # the step, whose divisions and square roots are a chain the processor cannot overlap.
        if not (vE0 == 0.0 and vN0 == 0.0 and vU0 == 0.0 and v == 0.0 and vEm == 0.0 and vNm == 0.0
                and vUm == 0.0):
            k1a, k1b, k1c = position_rates_sc(sl0, cl0, hgt, vE0, vN0, vU0)
            cl, sl = _rot_small(cl0, sl0, 0.5 * dt * k1a)
            k2a, k2b, k2c = position_rates_sc(sl, cl, hgt + 0.5 * dt * k1c, vEm, vNm, vUm)
            cl, sl = _rot_small(cl0, sl0, 0.5 * dt * k2a)
            k3a, k3b, k3c = position_rates_sc(sl, cl, hgt + 0.5 * dt * k2c, vEm, vNm, vUm)
            cl, sl = _rot_small(cl0, sl0, dt * k3a)
            k4a, k4b, k4c = position_rates_sc(sl, cl, hgt + dt * k3c, vE1, vN1, vU1)
            lat += dt / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a)
            lon += dt / 6.0 * (k1b + 2.0 * k2b + 2.0 * k3b + k4b)
            hgt += dt / 6.0 * (k1c + 2.0 * k2c + 2.0 * k3c + k4c)
            sl0 = math.sin(lat)
            cl0 = math.cos(lat)
        vE0, vN0, vU0 = vE1, vN1, vU1
        blk[_EPOS * _W + c] = sl0
        blk[(_EPOS + 1) * _W + c] = cl0
        blk[(_EPOS + 2) * _W + c] = hgt
        blk[(_EPOS + 3) * _W + c] = vE1
        blk[(_EPOS + 4) * _W + c] = vN1
        if p + 1 == piece_k.shape[0] or piece_k[p + 1] != piece_k[p]:   # the end of interval k: sample k + 1
            k = piece_k[p] + 1
            pos[k, 0], pos[k, 1], pos[k, 2] = lat, lon, hgt
            vel[k, 0], vel[k, 1], vel[k, 2] = vE1, vN1, vU1
            att[k, 0] = blk[_EANG * _W + c]
            att[k, 1] = blk[(_EANG + 2) * _W + c]
            att[k, 2] = blk[(_EANG + 1) * _W + c]
    state[0], state[1], state[2], state[3], state[4], state[5], state[6], state[7] = (
        lat, lon, hgt, vE0, vN0, vU0, sl0, cl0)
    # The Earth terms and platform angles at every piece end, in loops without a chain or a branch (they
    # vectorise), then copied to the samples the block completes.
    for c in range(m):
        _put_slow_col(blk, c, model)
    _encoder_cols(prog_a, prog_b, decoupled, gamma0, piece_t1, p0, m, idx, blk)
    _put_sample_cols(piece_k, p0, m, blk, samp, enc, True)


@njit(python_callable=False)
def _put_sample_cols(piece_k, p0, m, blk, samp, enc, earth_terms):
    """Copy the platform angles (and, if ``earth_terms``, the Earth terms) of the block's columns that
    end a sample interval to that sample."""
    for c in range(m):
        p = p0 + c
        if p + 1 == piece_k.shape[0] or piece_k[p + 1] != piece_k[p]:
            k = piece_k[p] + 1
            if earth_terms:
                for j in range(_S_RHO - _S_G):
                    samp[_S_G + j, k] = blk[(_ESLOW + j) * _W + c]
            enc[k, 0] = blk[_EENC * _W + c]
            enc[k, 1] = blk[(_EENC + 1) * _W + c]


@njit(inline="always")
def _put_slow_col(blk, c, model):
    """_put_slow for the piece end of column c, from its _EPOS rows into its _ESLOW rows."""
    (blk[_ESLOW * _W + c], blk[(_ESLOW + 1) * _W + c], blk[(_ESLOW + 2) * _W + c], blk[(_ESLOW + 3) * _W + c],
     blk[(_ESLOW + 4) * _W + c], blk[(_ESLOW + 5) * _W + c], blk[(_ESLOW + 6) * _W + c]) = _slow_terms(
        blk[_EPOS * _W + c], blk[(_EPOS + 1) * _W + c], blk[(_EPOS + 2) * _W + c], blk[(_EPOS + 3) * _W + c],
        blk[(_EPOS + 4) * _W + c], model)


@njit(inline="always")
def _encoder_angles(pa, pb, decoupled, gamma0, t, gamma):
    """True platform angles (rad) at time t with roll gamma, from the programs' segments (_program_row)."""
    al_p, _ = prog_angle(pa[0], pa[1], pa[2], pa[3], pa[4], pa[5], pa[6], t)
    be_p, _ = prog_angle(pb[0], pb[1], pb[2], pb[3], pb[4], pb[5], pb[6], t)
    return (al_p - (gamma - gamma0) if decoupled else al_p), be_p


@njit(python_callable=False)
def _encoder_cols(prog_a, prog_b, decoupled, gamma0, piece_t1, p0, m, idx, blk):
    """The true platform angles at the end of each piece of the block (rows _EENC, _EENC + 1), the roll
    from row _EANG + 2; idx[4], idx[5]: running program indices (a piece's end is its sample's time
    where it ends a sample interval)."""
    pa_t0, pa_th0, pa_w0, pa_acc, rip_a = prog_a
    pb_t0, pb_th0, pb_w0, pb_acc, rip_b = prog_b
    last_a, last_b = pa_t0.shape[0] - 1, pb_t0.shape[0] - 1
    t1_v = piece_t1[p0:p0 + m]
    i_a, i_b, fast = _block_programs(prog_a, prog_b, idx[4], idx[5], t1_v[0], t1_v[m - 1])
    if fast:
        idx[4], idx[5] = i_a, i_b
        pa = _no_ripple(_program_row(pa_t0, pa_th0, pa_w0, pa_acc, rip_a, i_a))
        pb = _no_ripple(_program_row(pb_t0, pb_th0, pb_w0, pb_acc, rip_b, i_b))
        for c in range(m):
            blk[_EENC * _W + c], blk[(_EENC + 1) * _W + c] = _encoder_angles(
                pa, pb, decoupled, gamma0, t1_v[c], blk[(_EANG + 2) * _W + c])
        return
    for c in range(m):
        t = t1_v[c]
        idx[4] = _advance(pa_t0, idx[4], last_a, t)
        idx[5] = _advance(pb_t0, idx[5], last_b, t)
        blk[_EENC * _W + c], blk[(_EENC + 1) * _W + c] = _encoder_angles(
            _program_row(pa_t0, pa_th0, pa_w0, pa_acc, rip_a, idx[4]),
            _program_row(pb_t0, pb_th0, pb_w0, pb_acc, rip_b, idx[5]), decoupled, gamma0, t,
            blk[(_EANG + 2) * _W + c])


@njit(inline="always")
def _put_encoders(a_t0, a_th0, a_w0, a_acc, rip_a, b_t0, b_th0, b_w0, b_acc, rip_b, decoupled, gamma0, idx,
                  t, gamma, enc, k):
    """True platform angles at sample k (time t, roll gamma); idx[4], idx[5]: running program indices.

    The programs come as their arrays, not as records: a record unpacked inside a loop costs
    reference counting at every pass.
    """
    idx[4] = _advance(a_t0, idx[4], a_t0.shape[0] - 1, t)
    idx[5] = _advance(b_t0, idx[5], b_t0.shape[0] - 1, t)
    enc[k, 0], enc[k, 1] = _encoder_angles(_program_row(a_t0, a_th0, a_w0, a_acc, rip_a, idx[4]),
                                           _program_row(b_t0, b_th0, b_w0, b_acc, rip_b, idx[5]), decoupled, gamma0,
                                           t, gamma)


@njit
def _ballistic_samples(motion, prog_a, prog_b, decoupled, gamma0, model, h, n, idx, out, samp, track_given):
    """Attitude, platform angles, acceleration and the Earth and air terms at the samples of a flight
    (``track_given``: all but the platform angles are there already, see generate_truth)."""
    bp = motion.bp
    att, vel, pos, enc, dth, dv = out
    pa_t0, pa_th0, pa_w0, pa_acc, rip_a = prog_a
    pb_t0, pb_th0, pb_w0, pb_acc, rip_b = prog_b
    if track_given:
        for k in range(n + 1):
            _put_encoders(pa_t0, pa_th0, pa_w0, pa_acc, rip_a, pb_t0, pb_th0, pb_w0, pb_acc, rip_b, decoupled, gamma0,
                          idx, k * h, att[k, 1], enc, k)
        return
    euler = np.empty(3)
    erate = np.empty(3)
    Vd = np.empty(3)
    for k in range(n + 1):
        t = k * h
        sl, cl, rho = math.sin(pos[k, 0]), math.cos(pos[k, 0]), air_density(pos[k, 2], bp)
        Vd[0], Vd[1], Vd[2] = _ballistic_accel_sc(vel[k, 0], vel[k, 1], vel[k, 2], sl, cl, pos[k, 2], rho, model, bp)
        _velocity_attitude(t, vel[k], Vd, bp, euler, erate)
        for i in range(3):
            att[k, i] = euler[i]
        for i in range(3):
            samp[_S_VEL + i, k] = vel[k, i]
            samp[_S_ACC + i, k] = Vd[i]
        samp[_S_RHO, k] = rho
        _put_slow(samp, k, sl, cl, pos[k, 2], vel[k, 0], vel[k, 1], model)
        _put_encoders(pa_t0, pa_th0, pa_w0, pa_acc, rip_a, pb_t0, pb_th0, pb_w0, pb_acc, rip_b, decoupled, gamma0, idx,
                      t, euler[1], enc, k)


@njit(python_callable=False)
def _gather_samples(piece_k, p0, m, samp, rows, blk):
    """Rows _PK + 2 j and _PK + 2 j + 1 of column c = samp[j, k], samp[j, k + 1] (k: the interval of
    piece p0 + c; j < rows).  The node passes then read the block without indirection, which lets
    them vectorise (an indirect load has no bounds for the compiler's aliasing check)."""
    if _one_piece_each(piece_k, p0, m):     # then k = k0 + c: copies of contiguous runs
        k0 = piece_k[p0]
        for j in range(rows):
            b0 = (_PK + 2 * j) * _W
            b1 = (_PK + 2 * j + 1) * _W
            for c in range(m):
                blk[b0 + c] = samp[j, k0 + c]
            for c in range(m):
                blk[b1 + c] = samp[j, k0 + 1 + c]
        return
    for j in range(rows):
        for c in range(m):
            k = piece_k[p0 + c]
            blk[(_PK + 2 * j) * _W + c] = samp[j, k]
            blk[(_PK + 2 * j + 1) * _W + c] = samp[j, k + 1]


@njit(inline="always")
def _one_piece_each(piece_k, p0, m):
    """Whether pieces p0 .. p0 + m - 1 are whole sample intervals, one each (no switch inside a
    sample): every interval has at least one piece, so m pieces over m intervals are one each."""
    return piece_k[p0 + m - 1] - piece_k[p0] == m - 1


@njit(python_callable=False)
def _add_nodes(piece_k, p0, m, blk, dth, dv):
    """Add the weighted node values of the block's pieces to their intervals' increments, node by node
    in time order (one running sum per interval, the same additions whichever loop does them)."""
    if _one_piece_each(piece_k, p0, m):     # a loop over pieces per component, which vectorises
        k0 = piece_k[p0]
        for i in range(3):
            dth_i = dth[k0:k0 + m, i]
            dv_i = dv[k0:k0 + m, i]
            for c in range(m):
                dth_i[c] = (((dth_i[c] + blk[(_POUT + i) * _W + c]) + blk[(_POUT + 6 + i) * _W + c])
                            + blk[(_POUT + 12 + i) * _W + c])
                dv_i[c] = (((dv_i[c] + blk[(_POUT + 3 + i) * _W + c]) + blk[(_POUT + 9 + i) * _W + c])
                           + blk[(_POUT + 15 + i) * _W + c])
        return
    for c in range(m):
        k = piece_k[p0 + c]
        for q in range(3):
            for i in range(3):
                dth[k, i] += blk[(_POUT + 6 * q + i) * _W + c]
                dv[k, i] += blk[(_POUT + 6 * q + 3 + i) * _W + c]


@njit(inline="always")
def _lerp(blk, j, c, s):
    """Row j of the sample table, linear in s = (t - t_k) / h between the two samples of piece c."""
    return blk[(_PK + 2 * j) * _W + c] + s * (blk[(_PK + 2 * j + 1) * _W + c] - blk[(_PK + 2 * j) * _W + c])


@njit(inline="always")
def _lerp_earth(blk, c, s):
    """g, w_ie and w_en at s between the samples of piece c."""
    return (_lerp(blk, _S_G, c, s), _lerp(blk, _S_IE, c, s), _lerp(blk, _S_IE + 1, c, s), _lerp(blk, _S_IE + 2, c, s),
            _lerp(blk, _S_EN, c, s), _lerp(blk, _S_EN + 1, c, s), _lerp(blk, _S_EN + 2, c, s))


@njit(inline="always")
def _hermite_row(blk, j, c, h, s):
    """Velocity row j (ballistic) by the cubic Hermite interpolant of the flight, with dV/dt its slope."""
    jd = j - _S_VEL + _S_ACC
    return _hermite(blk[(_PK + 2 * j) * _W + c], blk[(_PK + 2 * j + 1) * _W + c],
                    blk[(_PK + 2 * jd) * _W + c], blk[(_PK + 2 * jd + 1) * _W + c], h, s)


@njit(inline="always")
def _segment_node(q, xq, wq, c, h, inv_h, blk):
    """Node q (offset xq, weight wq) of piece column c of a segment trajectory (see _segment_nodes)."""
    ta = blk[(_PIN + _P_TA) * _W + c]
    delta = xq * blk[(_PIN + _P_D) * _W + c]
    s = (blk[(_PIN + _P_MID) * _W + c] + delta - ta) * inv_h
    dth_r = blk[(_PIN + _P_DTH) * _W + c]
    dps_r = blk[(_PIN + _P_DPS) * _W + c]
    a_seg = blk[(_PIN + _P_A) * _W + c]
    r = _A_NODE + 3 * q
    cg, sg = _turn(blk, _A_GA, r, c)
    ca_, sa_ = _turn(blk, _A_AL, r + 1, c)
    cb, sb = _turn(blk, _A_BE, r + 2, c)
    r = _A_SNODE + 2 * q
    ct, st = _turn(blk, _A_TH, r, c)
    cp, sp = _turn(blk, _A_PS, r + 1, c)
    gq, ie0, ie1, ie2, en0, en1, en2 = _lerp_earth(blk, c, s)
    v = blk[(_PIN + _P_V) * _W + c] + a_seg * delta
    ux, uy, uz = -sp * ct, cp * ct, st
    aE = a_seg * ux + v * (-cp * ct * dps_r + sp * st * dth_r)
    aN = a_seg * uy + v * (-sp * ct * dps_r - cp * st * dth_r)
    aU = a_seg * uz + v * (ct * dth_r)
    r = _P_NODE + 3 * q
    wsx, wsy, wsz, fsx, fsy, fsz = _sensor_trig(
        ct, st, cg, sg, cp, sp, dth_r, blk[(_PIN + r + 2) * _W + c], dps_r, v * ux, v * uy, v * uz, aE, aN, aU,
        gq, ie0, ie1, ie2, en0, en1, en2, ca_, sa_, cb, sb, blk[(_PIN + r) * _W + c], blk[(_PIN + r + 1) * _W + c])
    _put_node(q, c, blk[(_PIN + _P_HALF) * _W + c] * wq, wsx, wsy, wsz, fsx, fsy, fsz, blk)


@njit(inline="always")
def _put_node(q, c, w, wsx, wsy, wsz, fsx, fsy, fsz, blk):
    blk[(_POUT + 6 * q) * _W + c] = w * wsx
    blk[(_POUT + 6 * q + 1) * _W + c] = w * wsy
    blk[(_POUT + 6 * q + 2) * _W + c] = w * wsz
    blk[(_POUT + 6 * q + 3) * _W + c] = w * fsx
    blk[(_POUT + 6 * q + 4) * _W + c] = w * fsy
    blk[(_POUT + 6 * q + 5) * _W + c] = w * fsz


@njit(python_callable=False)
def _segment_nodes(h, m, blk):
    """Step 4 of a segment trajectory: rate and specific force in S2 at the three nodes q of each piece,
    times the Gauss-Legendre weights: rows _POUT + 6 q + (0, 1, 2) (rad) and + (3, 4, 5) (m/s).

    Node by node, each a loop over the pieces of the block: the compiler vectorises that loop."""
    inv_h = 1.0 / h
    for q in range(3):
        xq, wq = _XQ[q], _WQ[q]
        for c in range(m):
            _segment_node(q, xq, wq, c, h, inv_h, blk)


@njit(inline="always")
def _ballistic_node(q, xq, wq, c, h, inv_h, kdrag, blk):
    """Node q (offset xq, weight wq) of piece column c of a ballistic flight (see _ballistic_nodes)."""
    ta = blk[(_PIN + _P_TA) * _W + c]
    delta = xq * blk[(_PIN + _P_D) * _W + c]
    s = (blk[(_PIN + _P_MID) * _W + c] + delta - ta) * inv_h
    r = _A_NODE + 3 * q
    cg, sg = _turn(blk, _A_GA, r, c)
    ca_, sa_ = _turn(blk, _A_AL, r + 1, c)
    cb, sb = _turn(blk, _A_BE, r + 2, c)
    gq, ie0, ie1, ie2, en0, en1, en2 = _lerp_earth(blk, c, s)
    vE = _hermite_row(blk, _S_VEL, c, h, s)
    vN = _hermite_row(blk, _S_VEL + 1, c, h, s)
    vU = _hermite_row(blk, _S_VEL + 2, c, h, s)
    speed = math.sqrt(vE * vE + vN * vN + vU * vU)
    rho = _lerp(blk, _S_RHO, c, s)
    kk = kdrag * rho * speed
    wx = 2.0 * ie0 + en0
    wy = 2.0 * ie1 + en1
    wz = 2.0 * ie2 + en2
    aE = -kk * vE - (wy * vU - wz * vN)
    aN = -kk * vN - (wz * vE - wx * vU)
    aU = -kk * vU - (wx * vN - wy * vE) - gq
    # attitude along the velocity, without trig (two divisions, not seven)
    vh2 = vE * vE + vN * vN
    vh = math.sqrt(vh2)
    inv_speed = 1.0 / speed
    inv_vh = 1.0 / vh
    ct, st = vh * inv_speed, vU * inv_speed
    cp, sp = vN * inv_vh, -vE * inv_vh
    vhdot = (vE * aE + vN * aN) * inv_vh
    dth_n = (vh * aU - vU * vhdot) * (inv_speed * inv_speed)
    dps_n = (vE * aN - vN * aE) * (inv_vh * inv_vh)
    r = _P_NODE + 3 * q
    wsx, wsy, wsz, fsx, fsy, fsz = _sensor_trig(
        ct, st, cg, sg, cp, sp, dth_n, blk[(_PIN + r + 2) * _W + c], dps_n, vE, vN, vU, aE, aN, aU,
        gq, ie0, ie1, ie2, en0, en1, en2, ca_, sa_, cb, sb, blk[(_PIN + r) * _W + c], blk[(_PIN + r + 1) * _W + c])
    _put_node(q, c, blk[(_PIN + _P_HALF) * _W + c] * wq, wsx, wsy, wsz, fsx, fsy, fsz, blk)


@njit(python_callable=False)
def _ballistic_nodes(h, kdrag, m, blk):
    """Step 4 of a ballistic flight (see _segment_nodes): velocity from the Hermite interpolant of the
    flight, attitude along it, drag with the air density linear between the samples (kdrag = 0: none)."""
    inv_h = 1.0 / h
    for q in range(3):
        xq, wq = _XQ[q], _WQ[q]
        for c in range(m):
            _ballistic_node(q, xq, wq, c, h, inv_h, kdrag, blk)


@njit
def generate_truth(motion, h, n, model, prog_a, prog_b, decoupled, track_given, samp, out):
    """Fill the truth arrays ``out`` (kernels.records.TruthOut) for n sample intervals (n+1 samples).

    motion: kernels.records.Motion; h: sample interval (s); model: Earth model flag.
    prog_a, prog_b: kernels.records.PlatformProgram, the angle programs of platforms A and B (see
    prog_angle); in decoupled mode motor A adds the cancellation of the body roll to program A.
    ``bnd`` holds every interior time where the trajectory or a program changes
    segment, so that each quadrature piece is smooth.

    For KIND_BALLISTIC, ``vel`` and ``pos`` must already hold the RK4 flight
    (see ballistic_integrate); for KIND_SEGMENTS they are computed here, unless ``track_given``.
    ``samp``: the per-sample table, (TRACK_ROWS, n + 1) for a segment trajectory (the Earth terms),
    (N_SAMPLE_ROWS, n + 1) for a flight; only read if ``track_given``.

    The track (``att``, ``vel``, ``pos`` and of ``samp`` the first TRACK_ROWS rows of a segment
    trajectory, all of a flight) depends on the motion, h, n, the Earth model and (segments) whether
    the angles' trig is libm's (decoupled, on a spinning carrier), not on the platform programs:
    ``track_given`` = True takes it as an earlier call with the same of all these left it in those
    arrays and computes only the rest, to the same bits (the RK4 position chain is most of a moving
    segment trajectory's time, attitude and air along the flight a third of a ballistic one's).

    Per quadrature piece the trig of every angle is evaluated once, at the middle node; the outer
    nodes rotate it by the angle change, whose sine and cosine are a short series.  Gravity, Earth
    and transport rates and air density vary by parts in 1e-9 over a sample: they are evaluated at
    the samples and interpolated linearly at the nodes (interpolation error ~1e-13 relative at
    1 kHz).  The work goes in blocks of pieces (see _W), so the scratch arrays stay small.
    """
    kind = motion.kind
    bp = motion.bp
    att, vel, pos, enc, dth, dv = out
    piece_k, piece_t0, piece_t1 = split_pieces(motion.bnd, h, n)
    n_pieces = piece_k.shape[0]
    blk = np.zeros(_N_ROWS * _W)
    idx = np.zeros(6, np.int64)
    if kind == KIND_SEGMENTS:
        gamma0 = motion.seg_att0[0, 1]
        seg_t0 = motion.seg_t0
        # sample 0
        i0 = _advance(seg_t0, 0, seg_t0.shape[0] - 2, 0.0)
        th0, ga0, ps0, v0 = _segment_state(seg_t0, motion.seg_v0, motion.seg_a, motion.seg_att0, motion.seg_rate,
                                           i0, 0.0)
        st0, ct0 = sincos(th0)
        sp0, cp0 = sincos(ps0)
        pos0 = motion.pos0
        att[0, 0], att[0, 1], att[0, 2] = th0, ga0, ps0
        vel[0, 0], vel[0, 1], vel[0, 2] = v0 * (-sp0 * ct0), v0 * (cp0 * ct0), v0 * st0
        pos[0, 0], pos[0, 1], pos[0, 2] = pos0[0], pos0[1], pos0[2]
        sl0, cl0 = math.sin(pos0[0]), math.cos(pos0[0])
        if not track_given:              # a given track's table may be shared: it is only read
            _put_slow(samp, 0, sl0, cl0, pos0[2], vel[0, 0], vel[0, 1], model)
        pa_t0, pa_th0, pa_w0, pa_acc, rip_a = prog_a
        pb_t0, pb_th0, pb_w0, pb_acc, rip_b = prog_b
        _put_encoders(pa_t0, pa_th0, pa_w0, pa_acc, rip_a, pb_t0, pb_th0, pb_w0, pb_acc, rip_b, decoupled, gamma0, idx,
                      0.0, att[0, 1], enc, 0)
        state = np.array([pos0[0], pos0[1], pos0[2], vel[0, 0], vel[0, 1], vel[0, 2], sl0, cl0])
        mid_rows, node_rows = _A_NODE, _N_ANG
        roll_rate_max = 0.0              # a loop, not np.max(np.abs(...)): those two compile for a second
        for i in range(motion.seg_rate.shape[0]):
            roll_rate_max = max(roll_rate_max, abs(motion.seg_rate[i, 1]))
    else:
        gamma0 = bp[BP_GAMMA0]
        _ballistic_samples(motion, prog_a, prog_b, decoupled, gamma0, model, h, n, idx, out, samp, track_given)
        mid_rows, node_rows = _A_TH, _A_SNODE
        roll_rate_max = max(abs(bp[BP_SPIN0]), abs(bp[BP_SPIN0] - bp[BP_SPIN_DECAY] * n * h))
    # On a spinning carrier, decoupled platform A cancels the roll: the S2 rate is then the difference of
    # two large terms, and an ulp in the trig of the roll, A or B angle is worth up to |roll rate| / |S2
    # rate| ulps of the increment.  There every angle's trig is libm's (sincos differs by one ulp in ~3 %).
    spinning = decoupled and roll_rate_max >= SPIN_LIBM_RATE
    kdrag = 0.5 * bp[BP_CDS] / bp[BP_MASS] if bp[BP_DRAG_ON] > 0.0 else 0.0
    # np.int64, not the literal 0 or a module constant: numba would compile the callees once more for
    # every literal argument type it meets (up to four versions of one pass)
    p0 = np.int64(0)
    sample_rows = np.int64(_S_RHO) if kind == KIND_SEGMENTS else np.int64(_N_SAMP)
    while p0 < n_pieces:
        p1 = min(p0 + _W, n_pieces)
        while p1 < n_pieces and p1 > p0 and piece_k[p1] == piece_k[p1 - 1]:
            p1 -= 1
        if p1 == p0:
            raise ValueError("a sample interval holds more quadrature pieces than a block (MAX_PIECES_PER_SAMPLE)")
        m = p1 - p0
        _piece_inputs(motion, prog_a, prog_b, decoupled, gamma0, h, piece_k, piece_t0, piece_t1, p0, m, idx, blk)
        sincos_rows(blk, _ANG * _W, _SIN * _W, _COS * _W, mid_rows, m, _W, spinning)
        small_sincos_rows(blk, (_ANG + _A_NODE) * _W, (_SIN + _A_NODE) * _W, (_COS + _A_NODE) * _W,
                          node_rows - _A_NODE, m, _W)
        if kind == KIND_SEGMENTS:
            _segment_samples(motion, prog_a, prog_b, decoupled, gamma0, model, piece_k, piece_t0, piece_t1, p0, m,
                             blk, idx, state, out, samp, spinning, track_given)
            _gather_samples(piece_k, p0, m, samp, sample_rows, blk)
            _segment_nodes(h, m, blk)
        else:
            _gather_samples(piece_k, p0, m, samp, sample_rows, blk)
            _ballistic_nodes(h, kdrag, m, blk)
        _add_nodes(piece_k, p0, m, blk, dth, dv)
        p0 = p1
