"""Strapdown navigation in the IMU frame S2, run errors and their statistics (numba).

Algorithm (per update of T = 2h, two IMU samples):
  attitude  C_S2^n(k) = exp(-[zeta x]) C_S2^n(k-2) exp([phi x]),
            phi = a1 + a2 + (2/3) a1 x a2 (two-sample coning),
            zeta = (w_ie^n + w_en^n) T at the extrapolated mid-point;
  velocity  dv_sf = v + 1/2 a x v + (2/3)(a1 x v2 + v1 x a2) + 1/6 a x (a x v)
            (rotation compensation, two-sample sculling, second-order term),
            V(k) = V(k-2) + (I - 1/2 [zeta x]) C_S2^n(k-2) dv_sf
                   + (g^n - (2 w_ie^n + w_en^n) x V) T;
  position  trapezoidal in (lat, lon, h) with mid-point radii.
A trailing odd sample is navigated with the one-sample forms.

The projectile attitude is recovered through the encoder angles:
C_b^n = C_S2^n (C_S2^b)^T with C_S2^b = R_y(alpha) R_x(beta) (docs/physics.md §2).

Errors (docs/physics.md §9): phi from C_b^n(computed) = exp(-[phi x]) C_b^n(true);
Euler errors computed - true wrapped to (-pi, pi]; dV ENU; dP in metres ENU.
"""
import math

import numpy as np

from .._jit import njit
from .geo import nav_terms, radii, radii_sc
from .fp import fma
from .rng import fill_normals, normal_pair
from .rotation import (dcm_to_euler, dcm_to_rotvec, euler_to_dcm, mat_mul, mat_mul_nt,
                       mat_vec, orthonormalize, platform_dcm, rot_small, rotvec_to_dcm, wrap_pi)

# quantity index in the statistics / time-series arrays (SI: rad, m/s, m)
Q_PHI_E, Q_PHI_N, Q_PHI_U = 0, 1, 2
Q_PITCH, Q_ROLL, Q_YAW = 3, 4, 5
Q_VE, Q_VN, Q_VU, Q_V3 = 6, 7, 8, 9
Q_PE, Q_PN, Q_PU, Q_PH, Q_P3 = 10, 11, 12, 13, 14
NQ = 15

# statistics columns
S_FINAL, S_MAXABS, S_RMS = 0, 1, 2

STATUS_OK = 0
STATUS_DIVERGED = 1

# error-parameter vector layout (per run)
EP_SIG_GW = 0       # per-sample sigma of white gyro noise on dtheta (rad)
EP_SIG_AW = 1       # per-sample sigma of white accel noise on dv (m/s)
EP_GM_G_PHI = 2     # Gauss-Markov gyro bias: exp(-h/tau)
EP_GM_G_SIG = 3     # stationary sigma (rad/s)
EP_GM_A_PHI = 4
EP_GM_A_SIG = 5     # m/s^2
N_EP = 6


@njit(python_callable=False)
def run_errors(Cbn_true, Cbn_nav, att_true, vel_true, pos_true, vel_nav, pos_nav, e, E, eul):
    """Fill e[0:NQ] with the navigation errors at one epoch (SI); E (3x3), eul (3) are scratch."""
    mat_mul_nt(Cbn_nav, Cbn_true, E)
    dcm_to_rotvec(E, eul)
    # C_nav = exp(-[phi x]) C_true  =>  phi = -log(C_nav C_true^T)
    e[Q_PHI_E] = -eul[0]
    e[Q_PHI_N] = -eul[1]
    e[Q_PHI_U] = -eul[2]
    dcm_to_euler(Cbn_nav, eul)
    e[Q_PITCH] = wrap_pi(eul[0] - att_true[0])
    e[Q_ROLL] = wrap_pi(eul[1] - att_true[1])
    e[Q_YAW] = wrap_pi(eul[2] - att_true[2])
    dvE = vel_nav[0] - vel_true[0]
    dvN = vel_nav[1] - vel_true[1]
    dvU = vel_nav[2] - vel_true[2]
    e[Q_VE] = dvE
    e[Q_VN] = dvN
    e[Q_VU] = dvU
    e[Q_V3] = math.sqrt(dvE * dvE + dvN * dvN + dvU * dvU)
    lat = pos_true[0]
    h = pos_true[2]
    rm, rn = radii(lat)
    dpE = (pos_nav[1] - pos_true[1]) * (rn + h) * math.cos(lat)
    dpN = (pos_nav[0] - pos_true[0]) * (rm + h)
    dpU = pos_nav[2] - pos_true[2]
    e[Q_PE] = dpE
    e[Q_PN] = dpN
    e[Q_PU] = dpU
    e[Q_PH] = math.sqrt(dpE * dpE + dpN * dpN)
    e[Q_P3] = math.sqrt(dpE * dpE + dpN * dpN + dpU * dpU)


@njit(inline="always")
def encoder_dcm(a_m, b_m, enc_model, Csb):
    """C_S2^b from measured platform angles (rad), rounded to the encoder quanta enc_model[0:2] (0 = none)."""
    if enc_model[0] > 0.0:
        a_m = enc_model[0] * math.floor(a_m / enc_model[0] + 0.5)
    if enc_model[1] > 0.0:
        b_m = enc_model[1] * math.floor(b_m / enc_model[1] + 0.5)
    platform_dcm(a_m, b_m, Csb)


@njit(inline="always")
def evaluation_due(n_ep, k, n, err_every, ts_every):
    """(statistics due, time series due) after epoch n_ep, whose last sample is k of n.

    Statistics and the divergence check every err_every epochs and at the end;
    time-series rows every ts_every epochs (0: never).  One schedule for every kernel.
    """
    return n_ep % err_every == 0 or k >= n, ts_every > 0 and n_ep % ts_every == 0


@njit(inline="always")
def noise_setup(ep):
    """Noise constants of a run from its error parameters: Gauss-Markov factors and drives, flags."""
    gphi = ep[EP_GM_G_PHI]
    gsig = ep[EP_GM_G_SIG]
    aphi = ep[EP_GM_A_PHI]
    asig = ep[EP_GM_A_SIG]
    g_drive = gsig * math.sqrt(max(0.0, 1.0 - gphi * gphi))
    a_drive = asig * math.sqrt(max(0.0, 1.0 - aphi * aphi))
    has_white = ep[EP_SIG_GW] > 0.0 or ep[EP_SIG_AW] > 0.0
    has_gm = gsig > 0.0 or asig > 0.0
    return gphi, gsig, aphi, asig, g_drive, a_drive, has_white, has_gm


@njit(python_callable=False)
def init_gauss_markov(rng_state, z, gsig, asig, gm_g, gm_a):
    """Start the Gauss-Markov biases in their stationary distribution."""
    fill_normals(rng_state, z, 6)
    for i in range(3):
        gm_g[i] = gsig * z[i]
        gm_a[i] = asig * z[3 + i]


@njit(inline="always")
def sensor_axis(m0, m1, m2, x, y, z, bias, h, sigma, noise):
    """One axis of a sensor increment: (m0, m1, m2) . (x, y, z) + (bias * h + sigma * noise).

    Written in explicit fused multiply-adds, so its rounding is fixed: the lanes
    (compiled with contraction) and the scalar kernels report the same increments
    bit for bit, and --save-imu writes exactly what the navigation saw.
    """
    return fma(m0, x, fma(m1, y, m2 * z)) + fma(sigma, noise, bias * h)


@njit(inline="always")
def markov_step(phi, b, drive, noise):
    """A first-order Gauss-Markov bias one sample on: phi * b + drive * noise (rounding fixed as sensor_axis)."""
    return fma(drive, noise, phi * b)


@njit(inline="always")
def measure_sample(dth_j, dv_j, Mg, bg, Ma, ba, h, sig_gw, sig_aw, has_white, has_gm,
                   gm_g, gm_a, gphi, aphi, g_drive, a_drive, rng_state, z, out_a, out_v):
    """One IMU sample as the sensor reports it: M @ true + bias * h + white noise.

    Consumes the noise stream in a fixed order (white gyro xyz, white accel xyz,
    then the Gauss-Markov drives), so a draw's noise is the same in every run.
    """
    if has_white:
        fill_normals(rng_state, z, 6)
    else:
        for i in range(6):
            z[i] = 0.0
    tx, ty, tz = dth_j[0], dth_j[1], dth_j[2]
    ux, uy, uz = dv_j[0], dv_j[1], dv_j[2]
    for i in range(3):
        out_a[i] = sensor_axis(Mg[i, 0], Mg[i, 1], Mg[i, 2], tx, ty, tz, bg[i] + gm_g[i], h, sig_gw, z[i])
        out_v[i] = sensor_axis(Ma[i, 0], Ma[i, 1], Ma[i, 2], ux, uy, uz, ba[i] + gm_a[i], h, sig_aw, z[3 + i])
    if has_gm:
        fill_normals(rng_state, z, 6)
        for i in range(3):
            gm_g[i] = markov_step(gphi, gm_g[i], g_drive, z[i])
            gm_a[i] = markov_step(aphi, gm_a[i], a_drive, z[3 + i])


@njit
def measure_increments(dth, dv, h, Mg, bg, Ma, ba, ep, rng_state, out_dth, out_dv):
    """The increments ``navigate`` sees, written out (for --save-imu); same noise order."""
    z = np.empty(6)
    gm_g = np.zeros(3)
    gm_a = np.zeros(3)
    gphi, gsig, aphi, asig, g_drive, a_drive, has_white, has_gm = noise_setup(ep)
    if has_gm:
        init_gauss_markov(rng_state, z, gsig, asig, gm_g, gm_a)
    for j in range(dth.shape[0]):
        measure_sample(dth[j], dv[j], Mg, bg, Ma, ba, h, ep[EP_SIG_GW], ep[EP_SIG_AW], has_white, has_gm,
                       gm_g, gm_a, gphi, aphi, g_drive, a_drive, rng_state, z, out_dth[j], out_dv[j])


@njit
def navigate(dth, dv, att, vel, pos, enc, enc_nav, h, model, Mg, bg, Ma, ba, ep, rng_state,
             enc_model, enc_rng, div_bound_m, err_every, ts_every, ts_t, ts_e, stats):
    """Navigate one run from the ideal increments, corrupting them with the run's IMU errors.

    dth, dv : (n, 3) ideal increments in S2 (rad, m/s), interval k = [t_k, t_k+1]
    att, vel, pos, enc : (n+1, .) truth at the samples (see kernels.truth)
    enc_nav : (n+1, 2) true platform angles the encoders read (rad)
    enc_model : (4,) encoder quantum A, B (rad, 0 = none) and white noise sigma A, B (rad);
        the navigation computer's projectile attitude uses the measured angles
    enc_rng : uint64[4] encoder-noise state (rng.STATE_WORDS) (a stream of its own: IMU noise is unchanged by it)
    Mg, Ma : 3x3 sensor matrices I + diag(SF) + N;  bg, ba : constant biases (rad/s, m/s^2)
    ep : error parameters (EP_* layout);  rng_state : uint64[4] noise state (rng.STATE_WORDS) (advanced)
    div_bound_m : position error (m) beyond which the run is declared diverged
    err_every : evaluate the errors (statistics, divergence check) every err_every epochs, and at the end
    ts_every : record the time series every ts_every epochs (0: never) into ts_t, ts_e
    stats : (NQ, 3) output: final, signed max-abs, rms per quantity
    Returns (status, t_stop, n_ts).
    """
    n = dth.shape[0]
    C = np.empty((3, 3))          # C_S2^n computed
    Cp = np.empty((3, 3))
    Rb = np.empty((3, 3))
    Rn = np.empty((3, 3))
    Csb = np.empty((3, 3))
    Cbn_nav = np.empty((3, 3))
    Cbn_true = np.empty((3, 3))
    S1 = np.empty((3, 3))
    S2 = np.empty((3, 3))
    E = np.empty((3, 3))
    a1 = np.empty(3)
    a2 = np.empty(3)
    v1 = np.empty(3)
    v2 = np.empty(3)
    phi = np.empty(3)
    zeta = np.empty(3)
    dvs = np.empty(3)
    dvn = np.empty(3)
    V = np.empty(3)
    Vold = np.empty(3)
    P = np.empty(3)
    Pold = np.empty(3)
    e = np.empty(NQ)
    eul = np.empty(3)
    z = np.empty(6)
    gm_g = np.zeros(3)
    gm_a = np.zeros(3)
    ssq = np.zeros(NQ)
    maxabs = np.zeros(NQ)
    sig_gw = ep[EP_SIG_GW]
    sig_aw = ep[EP_SIG_AW]
    gphi, gsig, aphi, asig, g_drive, a_drive, has_white, has_gm = noise_setup(ep)
    has_enc = enc_model[0] > 0.0 or enc_model[1] > 0.0 or enc_model[2] > 0.0 or enc_model[3] > 0.0
    if has_gm:
        init_gauss_markov(rng_state, z, gsig, asig, gm_g, gm_a)
    for i in range(NQ):
        stats[i, 0] = 0.0
        stats[i, 1] = 0.0
        stats[i, 2] = 0.0

    # initial state = truth
    euler_to_dcm(att[0, 0], att[0, 1], att[0, 2], Cbn_true)
    platform_dcm(enc[0, 0], enc[0, 1], Csb)
    mat_mul(Cbn_true, Csb, C)
    for i in range(3):
        V[i] = vel[0, i]
        P[i] = pos[0, i]
        Vold[i] = V[i]
        Pold[i] = P[i]

    n_ts = 0
    if ts_every > 0:
        for i in range(NQ):
            ts_e[0, i] = 0.0
        ts_t[0] = 0.0
        n_ts = 1

    status = STATUS_OK
    t_stop = n * h
    n_ep = 0
    n_err = 0
    k = 0            # sample index of the current epoch
    while k < n:
        step = 2 if k + 2 <= n else 1
        T = step * h
        # --- measured increments of the (one or two) samples of this update
        for m in range(step):
            if m == 0:
                measure_sample(dth[k], dv[k], Mg, bg, Ma, ba, h, sig_gw, sig_aw, has_white, has_gm,
                               gm_g, gm_a, gphi, aphi, g_drive, a_drive, rng_state, z, a1, v1)
            else:
                measure_sample(dth[k + 1], dv[k + 1], Mg, bg, Ma, ba, h, sig_gw, sig_aw, has_white, has_gm,
                               gm_g, gm_a, gphi, aphi, g_drive, a_drive, rng_state, z, a2, v2)
        if step == 1:
            for i in range(3):
                a2[i] = 0.0
                v2[i] = 0.0
        # --- rotation vector and velocity increment in S2(k-2)
        ax = a1[0] + a2[0]
        ay = a1[1] + a2[1]
        az = a1[2] + a2[2]
        vx = v1[0] + v2[0]
        vy = v1[1] + v2[1]
        vz = v1[2] + v2[2]
        c23 = 2.0 / 3.0
        phi[0] = ax + c23 * (a1[1] * a2[2] - a1[2] * a2[1])
        phi[1] = ay + c23 * (a1[2] * a2[0] - a1[0] * a2[2])
        phi[2] = az + c23 * (a1[0] * a2[1] - a1[1] * a2[0])
        # a x v
        cx = ay * vz - az * vy
        cy = az * vx - ax * vz
        cz = ax * vy - ay * vx
        # a x (a x v)
        ccx = ay * cz - az * cy
        ccy = az * cx - ax * cz
        ccz = ax * cy - ay * cx
        # sculling: a1 x v2 + v1 x a2
        sx = (a1[1] * v2[2] - a1[2] * v2[1]) + (v1[1] * a2[2] - v1[2] * a2[1])
        sy = (a1[2] * v2[0] - a1[0] * v2[2]) + (v1[2] * a2[0] - v1[0] * a2[2])
        sz = (a1[0] * v2[1] - a1[1] * v2[0]) + (v1[0] * a2[1] - v1[1] * a2[0])
        dvs[0] = vx + 0.5 * cx + c23 * sx + ccx / 6.0
        dvs[1] = vy + 0.5 * cy + c23 * sy + ccy / 6.0
        dvs[2] = vz + 0.5 * cz + c23 * sz + ccz / 6.0
        # --- mid-point state (extrapolated from the last two epochs)
        vEm = 1.5 * V[0] - 0.5 * Vold[0]
        vNm = 1.5 * V[1] - 0.5 * Vold[1]
        vUm = 1.5 * V[2] - 0.5 * Vold[2]
        latm = 1.5 * P[0] - 0.5 * Pold[0]
        hm = 1.5 * P[2] - 0.5 * Pold[2]
        if step == 1 or n_ep == 0:
            # no history yet (or half step): first-order mid-point
            vEm, vNm, vUm = V[0], V[1], V[2]
            latm, hm = P[0], P[2]
        slm = math.sin(latm)
        clm = math.cos(latm)
        rm, rn, g, ie1, ie2, en0, en1, en2 = nav_terms(slm, clm, hm, vEm, vNm, model)
        ie0 = 0.0
        zeta[0] = (ie0 + en0) * T
        zeta[1] = (ie1 + en1) * T
        zeta[2] = (ie2 + en2) * T
        # --- velocity
        mat_vec(C, dvs, dvn)
        zx, zy, zz = zeta[0], zeta[1], zeta[2]
        ex = dvn[0] - 0.5 * (zy * dvn[2] - zz * dvn[1])
        ey = dvn[1] - 0.5 * (zz * dvn[0] - zx * dvn[2])
        ez = dvn[2] - 0.5 * (zx * dvn[1] - zy * dvn[0])
        wx = 2.0 * ie0 + en0
        wy = 2.0 * ie1 + en1
        wz = 2.0 * ie2 + en2
        for i in range(3):
            Vold[i] = V[i]
            Pold[i] = P[i]
        V[0] = Vold[0] + ex - (wy * vUm - wz * vNm) * T
        V[1] = Vold[1] + ey - (wz * vEm - wx * vUm) * T
        V[2] = Vold[2] + ez - (wx * vNm - wy * vEm) * T - g * T
        # --- attitude
        rotvec_to_dcm(phi, Rb)
        mat_mul(C, Rb, Cp)
        for i in range(3):
            zeta[i] = -zeta[i]
        rotvec_to_dcm(zeta, Rn)
        mat_mul(Rn, Cp, C)
        # --- position (trapezoidal, mid-point radii)
        P[2] = Pold[2] + 0.5 * (Vold[2] + V[2]) * T
        hbar = 0.5 * (Pold[2] + P[2])
        P[0] = Pold[0] + 0.5 * (Vold[1] + V[1]) * T / (rm + hbar)
        # radii at the mean latitude of the step, from sin/cos(latm) rotated by the (tiny) difference
        clb, slb = rot_small(clm, slm, 0.5 * (Pold[0] + P[0]) - latm)
        rmb, rnb = radii_sc(slb)
        P[1] = Pold[1] + 0.5 * (Vold[0] + V[0]) * T / ((rnb + hbar) * clb)

        k += step
        n_ep += 1
        if n_ep % 1000 == 0:
            orthonormalize(C, S1, S2)

        # --- errors at epoch k: statistics and divergence check every err_every epochs and at the end;
        # time-series epochs record the errors without entering the statistics (so recording a time
        # series never changes a run's statistics)
        err_due, ts_due = evaluation_due(n_ep, k, n, err_every, ts_every)
        if not (err_due or ts_due):
            continue
        euler_to_dcm(att[k, 0], att[k, 1], att[k, 2], Cbn_true)
        if has_enc:
            a_m = enc_nav[k, 0]
            b_m = enc_nav[k, 1]
            if enc_model[2] > 0.0 or enc_model[3] > 0.0:
                z_a, z_b = normal_pair(enc_rng)
                a_m += enc_model[2] * z_a
                b_m += enc_model[3] * z_b
            encoder_dcm(a_m, b_m, enc_model, Csb)
        else:
            platform_dcm(enc_nav[k, 0], enc_nav[k, 1], Csb)
        mat_mul_nt(C, Csb, Cbn_nav)
        run_errors(Cbn_true, Cbn_nav, att[k], vel[k], pos[k], V, P, e, E, eul)
        if ts_due and n_ts < ts_t.shape[0]:
            ts_t[n_ts] = k * h
            for i in range(NQ):
                ts_e[n_ts, i] = e[i]
            n_ts += 1
        if not err_due:
            continue
        n_err += 1
        for i in range(NQ):
            x = e[i]
            ssq[i] += x * x
            if abs(x) > maxabs[i] or n_err == 1:
                maxabs[i] = abs(x)
                stats[i, S_MAXABS] = x
            stats[i, S_FINAL] = x
        # divergence: any non-finite error or a position error beyond the bound
        bad = False
        for i in range(NQ):
            if not math.isfinite(e[i]):
                bad = True
        if bad or e[Q_P3] > div_bound_m:
            status = STATUS_DIVERGED
            t_stop = k * h
            break
    if n_err > 0:
        for i in range(NQ):
            stats[i, S_RMS] = math.sqrt(ssq[i] / n_err)
    return status, t_stop, n_ts
