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
from .geo import gravity, position_rates, radii_sc, rates_tuple
from .rotation import rot_small as _rot_small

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

# Gauss-Legendre 3-point nodes and weights on [-1, 1]
_GL_X = np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)])
_GL_W = np.array([5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0])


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
    ie0, ie1, ie2, en0, en1, en2 = rates_tuple(lat, h, vE, vN, model)
    speed = math.sqrt(vE * vE + vN * vN + vU * vU)
    k = 0.0
    if bp[BP_DRAG_ON] > 0.0 and speed > 0.0:
        k = 0.5 * air_density(h, bp) * speed * bp[BP_CDS] / bp[BP_MASS]
    wx = 2.0 * ie0 + en0
    wy = 2.0 * ie1 + en1
    wz = 2.0 * ie2 + en2
    g = gravity(lat, h, model)
    return (-k * vE - (wy * vU - wz * vN),
            -k * vN - (wz * vE - wx * vU),
            -k * vU - (wx * vN - wy * vE) - g)


@njit(inline="always")
def _ballistic_deriv(y, model, bp, dy):
    """y = (vE, vN, vU, lat, lon, h)."""
    ax, ay, az = ballistic_accel_xyz(y[0], y[1], y[2], y[3], y[5], model, bp)
    dlat, dlon, dh = position_rates(y[3], y[5], y[0], y[1], y[2])
    dy[0] = ax
    dy[1] = ay
    dy[2] = az
    dy[3] = dlat
    dy[4] = dlon
    dy[5] = dh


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
    y[0:3] = V0
    y[3:6] = pos0
    vel[0, :] = V0
    pos[0, :] = pos0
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
        vel[k + 1, :] = y[0:3]
        pos[k + 1, :] = y[3:6]
    return n_max, -1.0


@njit(inline="always")
def _segment_index(seg_t0, t):
    n = seg_t0.shape[0] - 1
    i = np.searchsorted(seg_t0, t, side="right") - 1
    if i < 0:
        i = 0
    if i > n - 1:
        i = n - 1
    return i


@njit(inline="always")
def segment_motion(t, seg_t0, seg_v0, seg_a, seg_att0, seg_rate, euler, erate, V, Vdot):
    """Closed-form motion of a segment trajectory at time t.

    euler = (theta, gamma, psi), erate their time derivatives (rad, rad/s),
    V = speed * forward axis (ENU m/s), Vdot its derivative (m/s^2).
    """
    i = _segment_index(seg_t0, t)
    tau = t - seg_t0[i]
    for j in range(3):
        erate[j] = seg_rate[i, j]
        euler[j] = seg_att0[i, j] + seg_rate[i, j] * tau
    a = seg_a[i]
    v = seg_v0[i] + a * tau
    th, ps = euler[0], euler[2]
    dth, dps = erate[0], erate[2]
    ct, st = math.cos(th), math.sin(th)
    cp, sp = math.cos(ps), math.sin(ps)
    ux, uy, uz = -sp * ct, cp * ct, st
    V[0] = v * ux
    V[1] = v * uy
    V[2] = v * uz
    Vdot[0] = a * ux + v * (-cp * ct * dps + sp * st * dth)
    Vdot[1] = a * uy + v * (-sp * ct * dps - cp * st * dth)
    Vdot[2] = a * uz + v * (ct * dth)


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
def _pos_rates_sc(sl, cl, h, vE, vN, vU):
    """(dlat/dt, dlon/dt, dh/dt) from sin/cos of the latitude (no trig call)."""
    rm, rn = radii_sc(sl)
    return vN / (rm + h), vE / ((rn + h) * cl), vU


@njit
def segment_positions(seg_t0, seg_v0, seg_a, seg_att0, seg_rate, bnd, pos0, h, n, pos):
    """RK4 integration of (lat, lon, h) with the analytic segment velocity.

    Each sample interval is split at the segment boundaries ``bnd`` (sorted) so
    that every RK4 step sees smooth motion.
    """
    euler = np.empty(3)
    erate = np.empty(3)
    V = np.empty(3)
    Vd = np.empty(3)
    y = np.empty(3)
    y[:] = pos0
    pos[0, :] = pos0
    ib = 0
    nb = bnd.shape[0]
    k1 = np.empty(3)
    k2 = np.empty(3)
    k3 = np.empty(3)
    k4 = np.empty(3)
    V1 = np.empty(3)
    segment_motion(0.0, seg_t0, seg_v0, seg_a, seg_att0, seg_rate, euler, erate, V1, Vd)
    for k in range(n):
        ta = k * h
        tb = (k + 1) * h
        while ib < nb and bnd[ib] <= ta:
            ib += 1
        t0 = ta
        j = ib
        while True:
            t1 = _piece_end(bnd, j, tb)
            dt = t1 - t0
            if dt > 0.0:
                # V(t0) is the previous step's V(t1): the velocity is continuous across segments
                sl0 = math.sin(y[0])
                cl0 = math.cos(y[0])
                k1[0], k1[1], k1[2] = _pos_rates_sc(sl0, cl0, y[2], V1[0], V1[1], V1[2])
                tm = t0 + 0.5 * dt
                segment_motion(tm, seg_t0, seg_v0, seg_a, seg_att0, seg_rate, euler, erate, V, Vd)
                cl, sl = _rot_small(cl0, sl0, 0.5 * dt * k1[0])
                k2[0], k2[1], k2[2] = _pos_rates_sc(sl, cl, y[2] + 0.5 * dt * k1[2], V[0], V[1], V[2])
                cl, sl = _rot_small(cl0, sl0, 0.5 * dt * k2[0])
                k3[0], k3[1], k3[2] = _pos_rates_sc(sl, cl, y[2] + 0.5 * dt * k2[2], V[0], V[1], V[2])
                segment_motion(t1, seg_t0, seg_v0, seg_a, seg_att0, seg_rate, euler, erate, V1, Vd)
                cl, sl = _rot_small(cl0, sl0, dt * k3[0])
                k4[0], k4[1], k4[2] = _pos_rates_sc(sl, cl, y[2] + dt * k3[2], V1[0], V1[1], V1[2])
                for i in range(3):
                    y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if t1 >= tb:
                break
            t0 = t1
            j += 1
        pos[k + 1, :] = y


@njit(inline="always")
def _ballistic_motion(t, k, s, h, vel, pos, acc, prate, model, bp, euler, erate, V, Vdot, lh):
    """Ballistic state at t = (k + s) h inside sample interval k.

    Velocity and (lat, h) are cubic Hermite interpolants of the stored RK4
    states (acc, prate: their derivatives at the samples); the acceleration at
    the node is the physics evaluated at the node state.
    """
    for i in range(3):
        V[i] = _hermite(vel[k, i], vel[k + 1, i], acc[k, i], acc[k + 1, i], h, s)
    lat = _hermite(pos[k, 0], pos[k + 1, 0], prate[k, 0], prate[k + 1, 0], h, s)
    hh = _hermite(pos[k, 2], pos[k + 1, 2], prate[k, 2], prate[k + 1, 2], h, s)
    lh[0] = lat
    lh[1] = hh
    Vdot[0], Vdot[1], Vdot[2] = ballistic_accel_xyz(V[0], V[1], V[2], lat, hh, model, bp)
    _velocity_attitude(t, V, Vdot, bp, euler, erate)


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
def _prog_index(p_t0, t):
    i = np.searchsorted(p_t0, t, side="right") - 1
    if i < 0:
        i = 0
    return i


@njit(inline="always")
def prog_angle(p_t0, p_th0, p_w0, p_acc, rip, t):
    """(angle, rate) of a platform program at time t (rad, rad/s)."""
    i = _prog_index(p_t0, t)
    tau = t - p_t0[i]
    ang = p_th0[i] + p_w0[i] * tau + 0.5 * p_acc[i] * tau * tau
    rate = p_w0[i] + p_acc[i] * tau
    if rip[0] != 0.0:
        ang += rip[0] / rip[1] * (math.cos(rip[2]) - math.cos(rip[1] * t + rip[2]))
        rate += rip[0] * math.sin(rip[1] * t + rip[2])
    return ang, rate


@njit(inline="always")
def prog_step(p_t0, p_w0, p_acc, rip, i, t_mid, delta):
    """(angle change from t_mid to t_mid + delta, rate at t_mid + delta) inside program segment i."""
    tau = t_mid - p_t0[i]
    w_mid = p_w0[i] + p_acc[i] * tau
    dang = w_mid * delta + 0.5 * p_acc[i] * delta * delta
    rate = w_mid + p_acc[i] * delta
    if rip[0] != 0.0:
        t = t_mid + delta
        dang += rip[0] / rip[1] * (math.cos(rip[1] * t_mid + rip[2]) - math.cos(rip[1] * t + rip[2]))
        rate += rip[0] * math.sin(rip[1] * t + rip[2])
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


@njit
def generate_truth(motion, h, n, model, prog_a, prog_b, decoupled, out):
    """Fill the truth arrays ``out`` (kernels.records.TruthOut) for n sample intervals (n+1 samples).

    motion: kernels.records.Motion; h: sample interval (s); model: Earth model flag.
    prog_a, prog_b: kernels.records.PlatformProgram, the angle programs of platforms A and B (see
    prog_angle); in decoupled mode motor A adds the cancellation of the body roll to program A.
    ``bnd`` holds every interior time where the trajectory or a program changes
    segment, so that each quadrature piece is smooth.

    For KIND_BALLISTIC, ``vel`` and ``pos`` must already hold the RK4 flight
    (see ballistic_integrate); for KIND_SEGMENTS they are computed here.

    Speed: per quadrature piece the trig of every angle is evaluated once at
    the middle node; the outer nodes rotate it by the (small) angle change.
    Gravity, Earth and transport rates and air density vary by parts in 1e-9
    over a sample: they are evaluated at the samples and interpolated linearly
    at the nodes (interpolation error ~1e-13 relative at 1 kHz).
    """
    kind, seg_t0, seg_v0, seg_a, seg_att0, seg_rate, bnd, bp, pos0 = motion
    pa_t0, pa_th0, pa_w0, pa_acc, rip_a = prog_a
    pb_t0, pb_th0, pb_w0, pb_acc, rip_b = prog_b
    att, vel, pos, enc, dth, dv = out
    euler = np.empty(3)
    erate = np.empty(3)
    V = np.empty(3)
    Vd = np.empty(3)
    # per-sample slowly varying terms: g, w_ie (3), w_en (3), air density
    slow = np.zeros((n + 1, 8))
    acc = np.zeros((n + 1, 3))
    gamma0 = 0.0
    if kind == KIND_SEGMENTS:
        segment_positions(seg_t0, seg_v0, seg_a, seg_att0, seg_rate, bnd, pos0, h, n, pos)
        gamma0 = seg_att0[0, 1]
    else:
        gamma0 = bp[BP_GAMMA0]
    for k in range(n + 1):
        t = k * h
        if kind == KIND_SEGMENTS:
            segment_motion(t, seg_t0, seg_v0, seg_a, seg_att0, seg_rate, euler, erate, V, Vd)
            vel[k, :] = V
        else:
            Vd[0], Vd[1], Vd[2] = ballistic_accel_xyz(vel[k, 0], vel[k, 1], vel[k, 2], pos[k, 0], pos[k, 2], model, bp)
            _velocity_attitude(t, vel[k], Vd, bp, euler, erate)
            slow[k, 7] = air_density(pos[k, 2], bp)
        for i in range(3):
            acc[k, i] = Vd[i]
        att[k, :] = euler
        al_p, _ = prog_angle(pa_t0, pa_th0, pa_w0, pa_acc, rip_a, t)
        be_p, _ = prog_angle(pb_t0, pb_th0, pb_w0, pb_acc, rip_b, t)
        if decoupled:
            enc[k, 0] = al_p - (euler[1] - gamma0)
        else:
            enc[k, 0] = al_p
        enc[k, 1] = be_p
        slow[k, 0] = gravity(pos[k, 0], pos[k, 2], model)
        (slow[k, 1], slow[k, 2], slow[k, 3], slow[k, 4], slow[k, 5],
         slow[k, 6]) = rates_tuple(pos[k, 0], pos[k, 2], vel[k, 0], vel[k, 1], model)
    drag_on = bp[BP_DRAG_ON] > 0.0
    kdrag = 0.5 * bp[BP_CDS] / bp[BP_MASS]
    spin_decay = bp[BP_SPIN_DECAY]
    gl_d = math.sqrt(0.6)
    inv_h = 1.0 / h
    ib = 0
    nb = bnd.shape[0]
    for k in range(n):
        ta = k * h
        tb = (k + 1) * h
        while ib < nb and bnd[ib] <= ta:
            ib += 1
        sth0 = 0.0
        sth1 = 0.0
        sth2 = 0.0
        sv0 = 0.0
        sv1 = 0.0
        sv2 = 0.0
        t0 = ta
        j = ib
        while True:
            t1 = _piece_end(bnd, j, tb)
            half = 0.5 * (t1 - t0)
            mid = 0.5 * (t1 + t0)
            if half > 0.0:
                d = half * gl_d
                ia = _prog_index(pa_t0, mid)
                ib_ = _prog_index(pb_t0, mid)
                if kind == KIND_SEGMENTS:
                    i = _segment_index(seg_t0, mid)
                    tau = mid - seg_t0[i]
                    dth_r, dga_r, dps_r = seg_rate[i, 0], seg_rate[i, 1], seg_rate[i, 2]
                    th_m = seg_att0[i, 0] + dth_r * tau
                    ga_m = seg_att0[i, 1] + dga_r * tau
                    ps_m = seg_att0[i, 2] + dps_r * tau
                    ct_m, st_m = math.cos(th_m), math.sin(th_m)
                    cg_m, sg_m = math.cos(ga_m), math.sin(ga_m)
                    cp_m, sp_m = math.cos(ps_m), math.sin(ps_m)
                    v_m = seg_v0[i] + seg_a[i] * tau
                    a_seg = seg_a[i]
                    ga_rate_m = dga_r
                else:
                    ga_m = bp[BP_GAMMA0] + bp[BP_SPIN0] * mid - 0.5 * spin_decay * mid * mid
                    ga_rate_m = bp[BP_SPIN0] - spin_decay * mid
                    cg_m, sg_m = math.cos(ga_m), math.sin(ga_m)
                al_p, _ = prog_angle(pa_t0, pa_th0, pa_w0, pa_acc, rip_a, mid)
                be_m, _ = prog_angle(pb_t0, pb_th0, pb_w0, pb_acc, rip_b, mid)
                if decoupled:
                    al_m = al_p - (ga_m - gamma0)
                else:
                    al_m = al_p
                ca_m, sa_m = math.cos(al_m), math.sin(al_m)
                cb_m, sb_m = math.cos(be_m), math.sin(be_m)
                for q in range(3):
                    x = _GL_X[q] / gl_d          # -1, 0, +1
                    delta = x * d                # node offset from mid (s)
                    t = mid + delta
                    s = (t - ta) * inv_h
                    # roll angle change over delta (quadratic for the decaying spin)
                    if kind == KIND_SEGMENTS:
                        dgam = dga_r * delta
                        dga_node = dga_r
                    else:
                        dgam = ga_rate_m * delta - 0.5 * spin_decay * delta * delta
                        dga_node = ga_rate_m - spin_decay * delta
                    cg, sg = _rot_small(cg_m, sg_m, dgam)
                    dal_p, dalpha_p = prog_step(pa_t0, pa_w0, pa_acc, rip_a, ia, mid, delta)
                    dbe, dbeta = prog_step(pb_t0, pb_w0, pb_acc, rip_b, ib_, mid, delta)
                    if decoupled:
                        dal = dal_p - dgam
                        dalpha = dalpha_p - dga_node
                    else:
                        dal = dal_p
                        dalpha = dalpha_p
                    ca, sa = _rot_small(ca_m, sa_m, dal)
                    cb, sb = _rot_small(cb_m, sb_m, dbe)
                    # slowly varying terms, linear in s between the samples
                    gq = slow[k, 0] + s * (slow[k + 1, 0] - slow[k, 0])
                    ie0 = slow[k, 1] + s * (slow[k + 1, 1] - slow[k, 1])
                    ie1 = slow[k, 2] + s * (slow[k + 1, 2] - slow[k, 2])
                    ie2 = slow[k, 3] + s * (slow[k + 1, 3] - slow[k, 3])
                    en0 = slow[k, 4] + s * (slow[k + 1, 4] - slow[k, 4])
                    en1 = slow[k, 5] + s * (slow[k + 1, 5] - slow[k, 5])
                    en2 = slow[k, 6] + s * (slow[k + 1, 6] - slow[k, 6])
                    if kind == KIND_SEGMENTS:
                        ct, st = _rot_small(ct_m, st_m, dth_r * delta)
                        cp, sp = _rot_small(cp_m, sp_m, dps_r * delta)
                        v = v_m + a_seg * delta
                        ux, uy, uz = -sp * ct, cp * ct, st
                        vE, vN, vU = v * ux, v * uy, v * uz
                        aE = a_seg * ux + v * (-cp * ct * dps_r + sp * st * dth_r)
                        aN = a_seg * uy + v * (-sp * ct * dps_r - cp * st * dth_r)
                        aU = a_seg * uz + v * (ct * dth_r)
                        dth_n, dps_n = dth_r, dps_r
                    else:
                        vE = _hermite(vel[k, 0], vel[k + 1, 0], acc[k, 0], acc[k + 1, 0], h, s)
                        vN = _hermite(vel[k, 1], vel[k + 1, 1], acc[k, 1], acc[k + 1, 1], h, s)
                        vU = _hermite(vel[k, 2], vel[k + 1, 2], acc[k, 2], acc[k + 1, 2], h, s)
                        speed = math.sqrt(vE * vE + vN * vN + vU * vU)
                        kk = 0.0
                        if drag_on:
                            rho = slow[k, 7] + s * (slow[k + 1, 7] - slow[k, 7])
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
                    wsx, wsy, wsz, fsx, fsy, fsz = _sensor_trig(
                        ct, st, cg, sg, cp, sp, dth_n, dga_node, dps_n, vE, vN, vU, aE, aN, aU,
                        gq, ie0, ie1, ie2, en0, en1, en2, ca, sa, cb, sb, dalpha, dbeta)
                    w = half * _GL_W[q]
                    sth0 += w * wsx
                    sth1 += w * wsy
                    sth2 += w * wsz
                    sv0 += w * fsx
                    sv1 += w * fsy
                    sv2 += w * fsz
            if t1 >= tb:
                break
            t0 = t1
            j += 1
        dth[k, 0] = sth0
        dth[k, 1] = sth1
        dth[k, 2] = sth2
        dv[k, 0] = sv0
        dv[k, 1] = sv1
        dv[k, 2] = sv2
