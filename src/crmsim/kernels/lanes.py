"""Lock-step navigation of many draws on one truth: SIMD lanes over draws (numba).

The algorithm is the one of ``kernels.ins.navigate`` (read its docstring for
the strapdown equations, frames and units); this module runs it for a *tile*
of ``LANES`` draws at once.  Every per-draw quantity lives in a flat array
indexed ``[variable * LANES + lane]``, and each step of the navigation is one
loop over the lanes with a compile-time trip count, so LLVM turns it into
vector instructions (one draw per SIMD lane).  What keeps those loops
vectorisable:

* no libm call in the lane loops: the rotation-vector exponential, the
  latitude's sine and cosine (carried as state and advanced by the tiny
  per-epoch angle), the attitude-error logarithm and the Euler-angle errors use
  series that are exact to rounding inside their ranges, with the ranges
  checked per lane; a lane outside them (large errors, a diverging run) is
  finished by the exact scalar code of ``kernels.ins``;
* normals: six at a time for all lanes at once, by the generator's own
  branch-free Box-Muller code (``kernels.rng``: no table, no rejection, explicit
  fused multiply-adds), so every draw gets exactly the variates of the scalar
  generator;
* everything the lane loops read or write lives in one buffer (and a uint64
  view of it): the compiler proves the rows independent and needs no runtime
  alias checks; the one exception is the generator's float32 scratch
  (``_make_group``), an array of its own, checked at run time;
* divergence: a stopped lane is masked (its statistics freeze), not branched
  around.

Each lane's arithmetic depends on nothing but its own draw, so a run's result
does not depend on which tile or lane it lands in, on the thread count or on
the chunking: batch results equal single-run results bit for bit (the single
run is a tile too).  Against the scalar reference ``ins.navigate`` results
agree to rounding (series vs libm; tests bound the difference).
"""
import math

import numpy as np

from .._jit import njit
from .geo import nav_terms, radii, radii_sc
from .ins import (EP_GM_A_SIG, EP_GM_G_SIG, EP_SIG_AW, EP_SIG_GW, NQ, Q_P3, S_FINAL, S_MAXABS, S_RMS,
                  STATUS_DIVERGED, encoder_dcm, evaluation_due, init_gauss_markov, markov_step, noise_setup,
                  run_errors, sensor_axis)
from .rng import STATE_WORDS, normal_pair, normal_pair_from_halves, xoshiro_step
from .rotation import _R6, _R20, _R30, _R42, _R56, _R72, euler_to_dcm, orthonormalize, platform_dcm, rot_series

LANES = 8              # draws per tile: AVX-512 holds 8 doubles (AVX2: two vectors of 4)

# per-lane state W[var * LANES + lane]
X_C = 0                # C_S2^n, row-major (9)
X_V = 9                # velocity ENU (m/s) (3)
X_VO = 12              # velocity at the previous epoch (3)
X_P = 15               # lat, lon (rad), h (m) (3)
X_PO = 18              # position at the previous epoch (3)
X_SL = 21              # sin(lat), cos(lat) of X_P[0], advanced with the latitude
X_CL = 22
X_GMG = 23             # Gauss-Markov gyro bias (rad/s) (3)
X_GMA = 26             # Gauss-Markov accel bias (m/s^2) (3)
NX = 29

# per-lane constants
P_MG = NX + 0          # gyro matrix, row-major (9)
P_MA = NX + 9          # accel matrix (9)
P_BG = NX + 18         # gyro bias (rad/s) (3)
P_BA = NX + 21         # accel bias (m/s^2) (3)
P_SGW = NX + 24        # white-noise sigmas per sample (rad, m/s)
P_SAW = NX + 25
P_GPHI = NX + 26       # Gauss-Markov factors and drives
P_APHI = NX + 27
P_GDRV = NX + 28
P_ADRV = NX + 29
# normals of one epoch: per sample 6 white (gyro xyz, accel xyz) then 6 Gauss-Markov drives
R_Z = NX + 30
Z_PER_SAMPLE = 12
NZ = 2 * Z_PER_SAMPLE
R_CSB = R_Z + NZ       # C_S2^b from the encoders (9)
R_EQ = R_CSB + 9       # errors of the epoch (NQ)
R_OK = R_EQ + NQ       # 1: the series forms hold for this lane
R_SSQ = R_OK + 1       # statistics accumulators (NQ each)
R_MAXA = R_SSQ + NQ
R_FIN = R_MAXA + NQ
R_MAXS = R_FIN + NQ
R_ACT = R_MAXS + NQ    # 1 while the run goes on, 0 once diverged
R_NERR = R_ACT + 1     # error evaluations so far
R_STAT = R_NERR + 1
R_TSTOP = R_STAT + 1
# uint64 rows (through a uint64 view of the same buffer)
R_S = R_TSTOP + 1       # xoshiro256** noise state, STATE_WORDS words
NW = R_S + STATE_WORDS

# shared truth of the i-th evaluation epoch, ET[i, .] (rows in evaluation order, nothing else:
# the lanes read them front to back, so they stream from memory instead of missing the cache)
E_CBN = 0              # true C_b^n (9)
E_SC = 9               # sin, cos of true pitch, roll, yaw (6)
E_RNH = 15             # R_N + h, cos(lat), R_M + h at the true position
E_COSLAT = 16
E_RMH = 17
E_CSB = 18             # C_S2^b from the (noise-free, possibly quantised) encoder angles (9)
E_VEL = 27             # true velocity ENU (m/s) (3)
E_POS = 30             # true lat, lon (rad), h (m) (3)
NET = 33

ROTVEC_SERIES_MAX = 1.0     # |phi|^2 (rad^2) up to which the exponential series is exact to rounding
SMALL_ERROR_MAX = 0.01      # tan^2 of an error angle up to which the atan series is exact to rounding
RESYNC_EVERY = 1000         # epochs between re-orthonormalisation and exact sin/cos(lat)


# reciprocals of the series denominators: a multiply is several times cheaper than a vector divide
# (rotation holds those of rot_series; these are the Rodrigues series' higher terms)
_R110, _R156, _R210, _R272 = 1.0 / 110.0, 1.0 / 156.0, 1.0 / 210.0, 1.0 / 272.0
_R24, _R90, _R132, _R182, _R240, _R306 = (1.0 / 24.0, 1.0 / 90.0, 1.0 / 132.0, 1.0 / 182.0, 1.0 / 240.0,
                                          1.0 / 306.0)


@njit(inline="always")
def rodrigues_ab(t2):
    """(sin t / t, (1 - cos t) / t^2) from t^2 by their Taylor series.

    Truncation after t^16: the first omitted terms are t^18/19! and t^18/20!,
    below 1e-17 for t^2 <= ROTVEC_SERIES_MAX = 1: exact to rounding there.
    """
    a = 1.0 - t2 * _R6 * (1.0 - t2 * _R20 * (1.0 - t2 * _R42 * (1.0 - t2 * _R72 * (
        1.0 - t2 * _R110 * (1.0 - t2 * _R156 * (1.0 - t2 * _R210 * (1.0 - t2 * _R272)))))))
    b = 0.5 - t2 * _R24 * (1.0 - t2 * _R30 * (1.0 - t2 * _R56 * (1.0 - t2 * _R90 * (
        1.0 - t2 * _R132 * (1.0 - t2 * _R182 * (1.0 - t2 * _R240 * (1.0 - t2 * _R306)))))))
    return a, b


@njit(inline="always")
def atan_over_x(r2):
    """atan(r) / r from r^2 by its series; truncation r^18/19 < 1e-19 for r^2 <= SMALL_ERROR_MAX."""
    return 1.0 - r2 * (1.0 / 3.0 - r2 * (1.0 / 5.0 - r2 * (1.0 / 7.0 - r2 * (1.0 / 9.0 - r2 * (
        1.0 / 11.0 - r2 * (1.0 / 13.0 - r2 * (1.0 / 15.0 - r2 * (1.0 / 17.0))))))))


@njit(inline="always")
def angle_error(y, x, s_true, c_true):
    """(wrap(atan2(y, x) - a_true), ok) without atan2, for (y, x) any positive multiple of (sin, cos).

    The difference angle has (sin, cos) proportional to (y c - x s, x c + y s); its atan
    series is exact to rounding while tan^2 < SMALL_ERROR_MAX (ok); else ok is False.
    """
    ys = y * c_true - x * s_true
    xs = x * c_true + y * s_true
    r = ys / xs
    r2 = r * r
    return r * atan_over_x(r2), (xs > 0.0) & (r2 < SMALL_ERROR_MAX)


@njit(inline="always")
def exp_so3(px, py, pz, a, b):
    """The nine entries (row-major) of exp([p x]) = I + a [p x] + b [p x]^2 (Rodrigues)."""
    return (1.0 - b * (py * py + pz * pz), -a * pz + b * px * py, a * py + b * px * pz,
            a * pz + b * px * py, 1.0 - b * (px * px + pz * pz), -a * px + b * py * pz,
            -a * py + b * px * pz, a * px + b * py * pz, 1.0 - b * (px * px + py * py))


@njit(inline="always")
def load3(W, row, j):
    """Rows row..row+2 of lane j (a 3-vector)."""
    L = LANES
    return W[row * L + j], W[(row + 1) * L + j], W[(row + 2) * L + j]


@njit(inline="always")
def measured3(m00, m01, m02, m10, m11, m12, m20, m21, m22, x, y, z, bx, by, bz, h, sigma, W, zrow, j):
    """One sensor triad's increment as ins.measure_sample forms it (ins.sensor_axis, the same bits).

    (bx, by, bz): constant plus Gauss-Markov bias; z: the lane's normals in rows zrow..zrow+2.
    """
    L = LANES
    return (sensor_axis(m00, m01, m02, x, y, z, bx, h, sigma, W[zrow * L + j]),
            sensor_axis(m10, m11, m12, x, y, z, by, h, sigma, W[(zrow + 1) * L + j]),
            sensor_axis(m20, m21, m22, x, y, z, bz, h, sigma, W[(zrow + 2) * L + j]))


@njit(inline="always")
def markov3(phi, drive, bx, by, bz, W, zrow, j):
    """One step of a triad's first-order Gauss-Markov bias, driven by normals in rows zrow..zrow+2."""
    L = LANES
    return (markov_step(phi, bx, drive, W[zrow * L + j]), markov_step(phi, by, drive, W[(zrow + 1) * L + j]),
            markov_step(phi, bz, drive, W[(zrow + 2) * L + j]))


@njit(inline="always")
def load9(W, row, j):
    """Rows row..row+8 of lane j (a 3x3 matrix, row-major)."""
    L = LANES
    return (W[row * L + j], W[(row + 1) * L + j], W[(row + 2) * L + j], W[(row + 3) * L + j],
            W[(row + 4) * L + j], W[(row + 5) * L + j], W[(row + 6) * L + j], W[(row + 7) * L + j],
            W[(row + 8) * L + j])


@njit(python_callable=False)
def _three_words(s0, s1, s2, s3):
    """Three xoshiro256** steps from the state (s0..s3): (w0, w1, w2, s0, s1, s2, s3)."""
    w0, s0, s1, s2, s3 = xoshiro_step(s0, s1, s2, s3)
    w1, s0, s1, s2, s3 = xoshiro_step(s0, s1, s2, s3)
    w2, s0, s1, s2, s3 = xoshiro_step(s0, s1, s2, s3)
    return w0, w1, w2, s0, s1, s2, s3


@njit(inline="always")
def _park_words(U, row, j, w0, w1, w2):
    """Lane j's three words of the group of rows row..row+5, parked in its sine rows row+3..row+5."""
    L = LANES
    U[(row + 3) * L + j] = w0
    U[(row + 4) * L + j] = w1
    U[(row + 5) * L + j] = w2


@njit(inline="always")
def _make_group(U, F, row):
    """Rows row..row+5 of every lane = the group of six normals of the words parked in rows row+3..row+5
    (``rng.fill_normals``' order: the three cosine variates, then the three sine ones).

    One loop over the 24 words of the tile, 32-bit halves in and float32 out, so
    a 256-bit vector holds eight of them: with the float64 rows as its output
    LLVM would size the vectors for doubles, four to a vector.  F (float32[6 *
    LANES]) is an array of its own, not a view of the work buffer: LLVM cannot
    order the loads and stores of two differently typed views of one buffer and
    would not vectorise the loop (little-endian: a word's lower half comes first).
    """
    L = LANES
    V = U.view(np.uint32)
    W = U.view(np.float64)
    first = 2 * (row + 3) * L
    for p in range(3 * L):
        F[p], F[3 * L + p] = normal_pair_from_halves(np.uint64(V[first + 2 * p + 1]), np.uint64(V[first + 2 * p]))
    for q in range(6 * L):
        W[row * L + q] = np.float64(F[q])


@njit(inline="always")
def lane_normals6(U, F, row):
    """W[(row + m) * LANES + lane], m = 0..5 = the next six N(0, 1) of each lane's stream (one group).

    All lanes at once (vectorised; U is the work buffer's uint64 view, F a float32[6 * LANES] scratch):
    the same words and arithmetic as ``rng.fill_normals``, so the variates are exactly the scalar
    generator's.
    """
    L = LANES
    for j in range(L):
        w0, w1, w2, s0, s1, s2, s3 = _three_words(
            U[(R_S + 0) * L + j], U[(R_S + 1) * L + j], U[(R_S + 2) * L + j], U[(R_S + 3) * L + j])
        U[(R_S + 0) * L + j] = s0
        U[(R_S + 1) * L + j] = s1
        U[(R_S + 2) * L + j] = s2
        U[(R_S + 3) * L + j] = s3
        _park_words(U, row, j, w0, w1, w2)
    _make_group(U, F, row)


@njit(inline="always")
def lane_normals12(U, F, row_a, row_b):
    """The next twelve N(0, 1) of each lane's stream: the first group in rows row_a..row_a+5, the next in
    rows row_b..row_b+5 (the words of both in one lane loop)."""
    L = LANES
    for j in range(L):
        w0, w1, w2, s0, s1, s2, s3 = _three_words(
            U[(R_S + 0) * L + j], U[(R_S + 1) * L + j], U[(R_S + 2) * L + j], U[(R_S + 3) * L + j])
        w3, w4, w5, s0, s1, s2, s3 = _three_words(s0, s1, s2, s3)
        U[(R_S + 0) * L + j] = s0
        U[(R_S + 1) * L + j] = s1
        U[(R_S + 2) * L + j] = s2
        U[(R_S + 3) * L + j] = s3
        _park_words(U, row_a, j, w0, w1, w2)
        _park_words(U, row_b, j, w3, w4, w5)
    _make_group(U, F, row_a)
    _make_group(U, F, row_b)


# Where navigate_tile draws normals, each its own compiled function (not inlined: one copy of the
# generator per call site inside navigate_tile made it the largest part of the kernel's compile). Each
# takes the uint64 view and derives the float view from it, so the compiler sees one object and
# constant rows, and vectorises the lane loops. Per sample a stream gives white 6, then Gauss-Markov 6;
# an epoch of two samples draws both samples' normals in calls of twelve.
@njit(fastmath={"contract"}, python_callable=False)
def _normals_white_1(U, F):
    lane_normals6(U, F, R_Z)


@njit(fastmath={"contract"}, python_callable=False)
def _normals_gm_1(U, F):
    lane_normals6(U, F, R_Z + 6)


@njit(fastmath={"contract"}, python_callable=False)
def _normals_white_12(U, F):
    lane_normals12(U, F, R_Z, R_Z + Z_PER_SAMPLE)


@njit(fastmath={"contract"}, python_callable=False)
def _normals_gm_12(U, F):
    lane_normals12(U, F, R_Z + 6, R_Z + Z_PER_SAMPLE + 6)


@njit(fastmath={"contract"}, python_callable=False)
def _normals_both_1(U, F):
    lane_normals12(U, F, R_Z, R_Z + 6)


@njit(fastmath={"contract"}, python_callable=False)
def _normals_both_2(U, F):
    lane_normals12(U, F, R_Z + Z_PER_SAMPLE, R_Z + Z_PER_SAMPLE + 6)


@njit(python_callable=False)
def draw_epoch_normals(U, F, has_white, has_gm, two):
    """This epoch's normals of every lane, in each stream's order (see above); rows R_Z..
    (F: float32[6 * LANES] scratch)."""
    if has_white and has_gm:
        _normals_both_1(U, F)
        if two:
            _normals_both_2(U, F)
    elif has_white:
        if two:
            _normals_white_12(U, F)
        else:
            _normals_white_1(U, F)
    elif has_gm:
        if two:
            _normals_gm_12(U, F)
        else:
            _normals_gm_1(U, F)


@njit(inline="always")
def _stat_update(W, q, j, act, first):
    """Fold error q of lane j into its statistics (if the lane is active); 1.0 if the error is not finite."""
    L = LANES
    # every row loaded before any select: a load inside the ternary's else is conditional, and LLVM then
    # emits masked loads and stores (vmaskmovpd), which cost about 12 cycles each on Zen 2/3
    x = W[(R_EQ + q) * L + j]
    max_abs, max_signed, final = W[(R_MAXA + q) * L + j], W[(R_MAXS + q) * L + j], W[(R_FIN + q) * L + j]
    ax_ = abs(x)
    new_max = act & ((ax_ > max_abs) | first)
    W[(R_SSQ + q) * L + j] += x * x if act else 0.0
    W[(R_MAXA + q) * L + j] = ax_ if new_max else max_abs
    W[(R_MAXS + q) * L + j] = x if new_max else max_signed
    W[(R_FIN + q) * L + j] = x if act else final
    return 0.0 if x - x == 0.0 else 1.0        # x - x is 0 exactly when x is finite


@njit(inline="always")
def _load_tile(lane_draw, Mg, bg, Ma, ba, ep, rng_states, W, U):
    """Per-lane constants and noise states of a tile; padding lanes (-1) copy lane 0's draw."""
    L = LANES
    for j in range(L):
        d = lane_draw[j] if lane_draw[j] >= 0 else lane_draw[0]
        for r in range(3):
            for c in range(3):
                W[(P_MG + 3 * r + c) * L + j] = Mg[d, r, c]
                W[(P_MA + 3 * r + c) * L + j] = Ma[d, r, c]
            W[(P_BG + r) * L + j] = bg[d, r]
            W[(P_BA + r) * L + j] = ba[d, r]
        W[P_SGW * L + j] = ep[d, EP_SIG_GW]
        W[P_SAW * L + j] = ep[d, EP_SIG_AW]
        gphi, gsig, aphi, asig, g_drive, a_drive, has_white, has_gm = noise_setup(ep[d])
        W[P_GPHI * L + j] = gphi
        W[P_APHI * L + j] = aphi
        W[P_GDRV * L + j] = g_drive
        W[P_ADRV * L + j] = a_drive
        for w in range(STATE_WORDS):
            U[(R_S + w) * L + j] = rng_states[d, w]


@njit(python_callable=False)
def evaluation_samples(n, err_every, ts_every):
    """The last sample k of every evaluation epoch (statistics or time series due), in order (int64)."""
    ks = np.empty(n // 2 + 2, dtype=np.int64)
    m = 0
    n_ep = 0
    k = 0
    while k < n:
        k += 2 if k + 2 <= n else 1
        n_ep += 1
        err_due, ts_due = evaluation_due(n_ep, k, n, err_every, ts_every)
        if err_due or ts_due:
            ks[m] = k
            m += 1
    return ks[:m]


@njit
def error_epoch_truth(att, vel, pos, enc_nav, enc_model, n, err_every, ts_every):
    """ET[i]: what the i-th error evaluation (error or time-series epoch) needs of the truth (E_* layout).

    The same for every draw, so computed once per setting instead of once per
    tile.  The epoch schedule is the navigation's (two samples an epoch, a
    trailing single sample); rows follow it in order, one per evaluation epoch.
    """
    ks = evaluation_samples(n, err_every, ts_every)
    ET = np.zeros((max(ks.shape[0], 1), NET))
    Cb = np.empty((3, 3))
    Cs = np.empty((3, 3))
    for i_ev in range(ks.shape[0]):
        k = ks[i_ev]
        euler_to_dcm(att[k, 0], att[k, 1], att[k, 2], Cb)
        encoder_dcm(enc_nav[k, 0], enc_nav[k, 1], enc_model, Cs)
        for r in range(3):
            for c in range(3):
                ET[i_ev, E_CBN + 3 * r + c] = Cb[r, c]
                ET[i_ev, E_CSB + 3 * r + c] = Cs[r, c]
        for i in range(3):
            ET[i_ev, E_SC + 2 * i] = math.sin(att[k, i])
            ET[i_ev, E_SC + 2 * i + 1] = math.cos(att[k, i])
            ET[i_ev, E_VEL + i] = vel[k, i]
            ET[i_ev, E_POS + i] = pos[k, i]
        rm_t, rn_t = radii(pos[k, 0])
        ET[i_ev, E_RNH] = rn_t + pos[k, 2]
        ET[i_ev, E_COSLAT] = math.cos(pos[k, 0])
        ET[i_ev, E_RMH] = rm_t + pos[k, 2]
    return ET


@njit(fastmath={"contract"}, python_callable=False)
def _noisy_encoder_csb(U, ENC, alpha, beta, enc_model, Csb):
    """C_S2^b of every lane (rows R_CSB of the work buffer, ``U`` its uint64 view) from the encoder
    readings alpha, beta (rad) plus each lane's encoder noise (streams ENC[j], advanced; Csb: scratch).
    Out of line: its scalar generator would otherwise be one more inlined copy in navigate_tile."""
    W = U.view(np.float64)
    L = LANES
    for j in range(L):
        z_a, z_b = normal_pair(ENC[j])
        encoder_dcm(alpha + enc_model[2] * z_a, beta + enc_model[3] * z_b, enc_model, Csb)
        for r in range(3):
            for c in range(3):
                W[(R_CSB + 3 * r + c) * L + j] = Csb[r, c]


@njit(fastmath={"contract"}, python_callable=False)
def _lane_errors(U, ET, e):
    """The fifteen errors of every lane at error epoch e (rows R_EQ..; R_OK: the series forms hold),
    from the lanes' state and C_S2^b (rows X_*, R_CSB of the work buffer, ``U`` its uint64 view) and the
    shared truth row ET[e].  Compiled out of line (called once per error epoch, not per sample): inlined,
    it lengthened navigate_tile's compile by more than it saves at run time."""
    W = U.view(np.float64)
    L = LANES
    t00, t01, t02 = ET[e, E_CBN + 0], ET[e, E_CBN + 1], ET[e, E_CBN + 2]
    t10, t11, t12 = ET[e, E_CBN + 3], ET[e, E_CBN + 4], ET[e, E_CBN + 5]
    t20, t21, t22 = ET[e, E_CBN + 6], ET[e, E_CBN + 7], ET[e, E_CBN + 8]
    sth, cth = ET[e, E_SC + 0], ET[e, E_SC + 1]
    sga, cga = ET[e, E_SC + 2], ET[e, E_SC + 3]
    sps, cps = ET[e, E_SC + 4], ET[e, E_SC + 5]
    vtE, vtN, vtU = ET[e, E_VEL + 0], ET[e, E_VEL + 1], ET[e, E_VEL + 2]
    lat_t, lon_t, h_t = ET[e, E_POS + 0], ET[e, E_POS + 1], ET[e, E_POS + 2]
    rnh = ET[e, E_RNH]
    coslat = ET[e, E_COSLAT]
    rmh = ET[e, E_RMH]
    for j in range(L):
        c00, c01, c02, c10, c11, c12, c20, c21, c22 = load9(W, X_C, j)
        s00, s01, s02, s10, s11, s12, s20, s21, s22 = load9(W, R_CSB, j)
        # C_b^n computed = C_S2^n (C_S2^b)^T
        b00 = c00 * s00 + c01 * s01 + c02 * s02
        b01 = c00 * s10 + c01 * s11 + c02 * s12
        b02 = c00 * s20 + c01 * s21 + c02 * s22
        b10 = c10 * s00 + c11 * s01 + c12 * s02
        b11 = c10 * s10 + c11 * s11 + c12 * s12
        b12 = c10 * s20 + c11 * s21 + c12 * s22
        b20 = c20 * s00 + c21 * s01 + c22 * s02
        b21 = c20 * s10 + c21 * s11 + c22 * s12
        b22 = c20 * s20 + c21 * s21 + c22 * s22
        # E = C_nav C_true^T = exp([psi x]), phi = -psi; psi = atan2(s, c)/s * axis-vector
        e00 = b00 * t00 + b01 * t01 + b02 * t02
        e11 = b10 * t10 + b11 * t11 + b12 * t12
        e22 = b20 * t20 + b21 * t21 + b22 * t22
        e01 = b00 * t10 + b01 * t11 + b02 * t12
        e02 = b00 * t20 + b01 * t21 + b02 * t22
        e10 = b10 * t00 + b11 * t01 + b12 * t02
        e12 = b10 * t20 + b11 * t21 + b12 * t22
        e20 = b20 * t00 + b21 * t01 + b22 * t02
        e21 = b20 * t10 + b21 * t11 + b22 * t12
        ca = 0.5 * (e00 + e11 + e22 - 1.0)
        wvx = 0.5 * (e21 - e12)
        wvy = 0.5 * (e02 - e20)
        wvz = 0.5 * (e10 - e01)
        r2 = (wvx * wvx + wvy * wvy + wvz * wvz) / (ca * ca)
        f = atan_over_x(r2) / ca
        ok = (ca > 0.0) & (r2 < SMALL_ERROR_MAX)
        W[(R_EQ + 0) * L + j] = -(f * wvx)
        W[(R_EQ + 1) * L + j] = -(f * wvy)
        W[(R_EQ + 2) * L + j] = -(f * wvz)
        # Euler errors as the angles of the differences (wrapped by construction)
        cpn = math.sqrt((1.0 - b21) * (1.0 + b21))
        e_p, ok_p = angle_error(b21, cpn, sth, cth)
        e_r, ok_r = angle_error(-b20, b22, sga, cga)
        e_y, ok_y = angle_error(-b01, b11, sps, cps)
        W[(R_EQ + 3) * L + j] = e_p
        W[(R_EQ + 4) * L + j] = e_r
        W[(R_EQ + 5) * L + j] = e_y
        ok = ok & ok_p & ok_r & ok_y
        W[R_OK * L + j] = 1.0 if ok else 0.0
        dvE = W[(X_V + 0) * L + j] - vtE
        dvN = W[(X_V + 1) * L + j] - vtN
        dvU = W[(X_V + 2) * L + j] - vtU
        W[(R_EQ + 6) * L + j] = dvE
        W[(R_EQ + 7) * L + j] = dvN
        W[(R_EQ + 8) * L + j] = dvU
        W[(R_EQ + 9) * L + j] = math.sqrt(dvE * dvE + dvN * dvN + dvU * dvU)
        dpE = (W[(X_P + 1) * L + j] - lon_t) * rnh * coslat
        dpN = (W[(X_P + 0) * L + j] - lat_t) * rmh
        dpU = W[(X_P + 2) * L + j] - h_t
        W[(R_EQ + 10) * L + j] = dpE
        W[(R_EQ + 11) * L + j] = dpN
        W[(R_EQ + 12) * L + j] = dpU
        W[(R_EQ + 13) * L + j] = math.sqrt(dpE * dpE + dpN * dpN)
        W[(R_EQ + 14) * L + j] = math.sqrt(dpE * dpE + dpN * dpN + dpU * dpU)


@njit(fastmath={"contract"}, python_callable=False)
def _lane_statistics(U, t_k, div_bound_m):
    """Fold the errors of this epoch (rows R_EQ..) into the statistics of every lane of the tile, stop the
    lanes that diverged (status, stop time t_k); the number of lanes still active.  Out of line, as
    ``_lane_errors``.  Padding lanes are folded too (their statistics are never read)."""
    W = U.view(np.float64)
    L = LANES
    # one loop over the lanes, the fifteen quantities unrolled inside it, as in _lane_errors: a body this
    # large is not unrolled across lanes first, so LLVM vectorises the lane loop (a pass per quantity over
    # the lanes was unrolled into scalar code instead)
    n_active = 0         # an integer count: a float sum across lanes would need reassociation
    for j in range(L):
        active, status, t_stop = W[R_ACT * L + j], W[R_STAT * L + j], W[R_TSTOP * L + j]
        act = active != 0.0
        nerr = W[R_NERR * L + j] + (1.0 if act else 0.0)
        W[R_NERR * L + j] = nerr
        first = nerr == 1.0
        nonfinite = 0.0
        for q in range(NQ):
            nonfinite += _stat_update(W, q, j, act, first)
        bad = act & ((nonfinite > 0.0) | (W[(R_EQ + Q_P3) * L + j] > div_bound_m))
        W[R_STAT * L + j] = float(STATUS_DIVERGED) if bad else status
        W[R_TSTOP * L + j] = t_k if bad else t_stop
        still = 0.0 if bad else active
        W[R_ACT * L + j] = still
        n_active += 1 if still != 0.0 else 0
    return n_active


# contract: multiply-adds may fuse (one rounding instead of two; the step ran ~20 % faster in A/B timing).
# Results then differ from the scalar reference by rounding only, as the series already make them;
# the noise generator is unaffected (its arithmetic is explicit fma), so its variates stay exact.
@njit(fastmath={"contract"})
def navigate_tile(truth, draws, settings, out, ET, lane_draw):
    """Navigate the draws ``lane_draw`` (int64[LANES], -1 = padding) of one setting in lock-step.

    truth, draws, settings, out: kernels.records TruthArrays, DrawInputs, NavSettings, NavOutputs (the
    arguments of ``ins.navigate``, with a leading draw axis on the per-draw ones); the draws' generator
    states are advanced.  ET: ``error_epoch_truth``.  out.ts_slot[d] >= 0 selects the time-series rows
    ts_t[slot], ts_e[slot] of draw d.  The noise flags (white, Gauss-Markov) must be the same for every
    draw of the tile.
    """
    dth, dv, att, vel, pos, enc, enc_nav = truth
    Mg, bg, Ma, ba, ep, rng_states, enc_rngs = draws
    h, model, enc_model, div_bound_m, err_every, ts_every = settings
    ts_slot, ts_t, ts_e, stats, status, t_stop, n_ts = out
    L = LANES
    n = dth.shape[0]
    # one buffer for everything the lane loops touch: the compiler then proves the
    # rows independent (constant offsets into one object) and vectorises the loops
    W = np.zeros(NW * L)
    F = np.empty(6 * L, dtype=np.float32)     # the generator's scratch (_make_group)
    U = W.view(np.uint64)
    for j in range(L):
        W[R_ACT * L + j] = 1.0
        W[R_TSTOP * L + j] = n * h
    NTS = np.zeros(L, dtype=np.int64)
    Cm = np.empty((3, 3))
    Cbn_true = np.empty((3, 3))
    Cbn_nav = np.empty((3, 3))
    Csb = np.empty((3, 3))
    S1 = np.empty((3, 3))
    S2 = np.empty((3, 3))
    Es = np.empty((3, 3))
    Vs = np.empty(3)
    Ps = np.empty(3)
    es = np.empty(NQ)
    eul = np.empty(3)

    _load_tile(lane_draw, Mg, bg, Ma, ba, ep, rng_states, W, U)
    # encoder-noise streams: private copies, so a padding lane never advances a real draw's stream
    ENC = np.zeros((L, STATE_WORDS), dtype=np.uint64)
    for j in range(L):
        for w in range(STATE_WORDS):
            ENC[j, w] = enc_rngs[lane_draw[j] if lane_draw[j] >= 0 else lane_draw[0], w]
    d0 = lane_draw[0]
    has_white, has_gm = noise_setup(ep[d0])[6:8]
    enc_noise = enc_model[2] > 0.0 or enc_model[3] > 0.0
    tile_ts = False
    for j in range(L):
        if lane_draw[j] >= 0 and ts_slot[lane_draw[j]] >= 0:
            tile_ts = True
    if has_gm:
        # stationary start, drawn first from each stream (ins.init_gauss_markov, lane by lane: once per
        # tile, and a fifth inlined copy of the vector generator would only lengthen the compile)
        state = np.empty(STATE_WORDS, dtype=np.uint64)
        z = np.empty(6)
        gm_g = np.empty(3)
        gm_a = np.empty(3)
        for j in range(L):
            d = lane_draw[j] if lane_draw[j] >= 0 else d0
            for w in range(STATE_WORDS):
                state[w] = U[(R_S + w) * L + j]
            init_gauss_markov(state, z, ep[d, EP_GM_G_SIG], ep[d, EP_GM_A_SIG], gm_g, gm_a)
            for w in range(STATE_WORDS):
                U[(R_S + w) * L + j] = state[w]
            for i in range(3):
                W[(X_GMG + i) * L + j] = gm_g[i]
                W[(X_GMA + i) * L + j] = gm_a[i]

    # initial state = truth, the same for every lane
    euler_to_dcm(att[0, 0], att[0, 1], att[0, 2], Cbn_true)
    platform_dcm(enc[0, 0], enc[0, 1], Csb)
    for r in range(3):
        for c in range(3):
            Cm[r, c] = Cbn_true[r, 0] * Csb[0, c] + Cbn_true[r, 1] * Csb[1, c] + Cbn_true[r, 2] * Csb[2, c]
    sl0 = math.sin(pos[0, 0])
    cl0 = math.cos(pos[0, 0])
    for j in range(L):
        for r in range(3):
            for c in range(3):
                W[(X_C + 3 * r + c) * L + j] = Cm[r, c]
            W[(X_V + r) * L + j] = vel[0, r]
            W[(X_VO + r) * L + j] = vel[0, r]
            W[(X_P + r) * L + j] = pos[0, r]
            W[(X_PO + r) * L + j] = pos[0, r]
        W[X_SL * L + j] = sl0
        W[X_CL * L + j] = cl0
    if ts_every > 0 and tile_ts:
        for j in range(L):
            d = lane_draw[j]
            if d >= 0 and ts_slot[d] >= 0:
                ts_t[ts_slot[d], 0] = 0.0
                for q in range(NQ):
                    ts_e[ts_slot[d], 0, q] = 0.0
                NTS[j] = 1

    c23 = 2.0 / 3.0
    i_ev = np.int64(0)           # not the literal 0: numba would compile _lane_errors for Literal[int](0) too
    n_ep = 0
    k = 0
    while k < n:
        step = 2 if k + 2 <= n else 1
        two = step == 2
        T = step * h
        first_order = step == 1 or n_ep == 0
        # --- noise of this epoch, in each stream's order: per sample white 6, then Gauss-Markov 6
        # (constant rows at every call: a runtime row would hide from the compiler that the
        # normals' rows never overlap the generator state, and the loop would stay scalar)
        if has_white or has_gm:      # a noise-free tile skips the call (about 1 ns per run-sample)
            draw_epoch_normals(U, F, has_white, has_gm, two)
        # ideal increments of the epoch, shared by all lanes
        d1x, d1y, d1z = dth[k, 0], dth[k, 1], dth[k, 2]
        u1x, u1y, u1z = dv[k, 0], dv[k, 1], dv[k, 2]
        k2 = k + 1 if two else k
        d2x, d2y, d2z = dth[k2, 0], dth[k2, 1], dth[k2, 2]
        u2x, u2y, u2z = dv[k2, 0], dv[k2, 1], dv[k2, 2]

        for j in range(L):
            # --- measured increments (ins.measure_sample, sample 1 then 2)
            g00, g01, g02, g10, g11, g12, g20, g21, g22 = load9(W, P_MG, j)
            f00, f01, f02, f10, f11, f12, f20, f21, f22 = load9(W, P_MA, j)
            bgx, bgy, bgz = load3(W, P_BG, j)
            bax, bay, baz = load3(W, P_BA, j)
            sgw = W[P_SGW * L + j]
            saw = W[P_SAW * L + j]
            gphi = W[P_GPHI * L + j]
            aphi = W[P_APHI * L + j]
            gdrv = W[P_GDRV * L + j]
            adrv = W[P_ADRV * L + j]
            mgx, mgy, mgz = load3(W, X_GMG, j)
            max_, may, maz = load3(W, X_GMA, j)

            a1x, a1y, a1z = measured3(g00, g01, g02, g10, g11, g12, g20, g21, g22, d1x, d1y, d1z,
                                      bgx + mgx, bgy + mgy, bgz + mgz, h, sgw, W, R_Z + 0, j)
            v1x, v1y, v1z = measured3(f00, f01, f02, f10, f11, f12, f20, f21, f22, u1x, u1y, u1z,
                                      bax + max_, bay + may, baz + maz, h, saw, W, R_Z + 3, j)
            if has_gm:
                mgx, mgy, mgz = markov3(gphi, gdrv, mgx, mgy, mgz, W, R_Z + 6, j)
                max_, may, maz = markov3(aphi, adrv, max_, may, maz, W, R_Z + 9, j)
            a2x, a2y, a2z = measured3(g00, g01, g02, g10, g11, g12, g20, g21, g22, d2x, d2y, d2z,
                                      bgx + mgx, bgy + mgy, bgz + mgz, h, sgw, W, R_Z + 12, j)
            v2x, v2y, v2z = measured3(f00, f01, f02, f10, f11, f12, f20, f21, f22, u2x, u2y, u2z,
                                      bax + max_, bay + may, baz + maz, h, saw, W, R_Z + 15, j)
            if has_gm and two:
                mgx, mgy, mgz = markov3(gphi, gdrv, mgx, mgy, mgz, W, R_Z + 18, j)
                max_, may, maz = markov3(aphi, adrv, max_, may, maz, W, R_Z + 21, j)
            if not two:
                a2x = 0.0
                a2y = 0.0
                a2z = 0.0
                v2x = 0.0
                v2y = 0.0
                v2z = 0.0
            W[(X_GMG + 0) * L + j] = mgx
            W[(X_GMG + 1) * L + j] = mgy
            W[(X_GMG + 2) * L + j] = mgz
            W[(X_GMA + 0) * L + j] = max_
            W[(X_GMA + 1) * L + j] = may
            W[(X_GMA + 2) * L + j] = maz

            # --- rotation vector and velocity increment in S2(k-2)
            ax = a1x + a2x
            ay = a1y + a2y
            az = a1z + a2z
            vx = v1x + v2x
            vy = v1y + v2y
            vz = v1z + v2z
            px = ax + c23 * (a1y * a2z - a1z * a2y)
            py = ay + c23 * (a1z * a2x - a1x * a2z)
            pz = az + c23 * (a1x * a2y - a1y * a2x)
            cx = ay * vz - az * vy
            cy = az * vx - ax * vz
            cz = ax * vy - ay * vx
            ccx = ay * cz - az * cy
            ccy = az * cx - ax * cz
            ccz = ax * cy - ay * cx
            sx = (a1y * v2z - a1z * v2y) + (v1y * a2z - v1z * a2y)
            sy = (a1z * v2x - a1x * v2z) + (v1z * a2x - v1x * a2z)
            sz = (a1x * v2y - a1y * v2x) + (v1x * a2y - v1y * a2x)
            dsx = vx + 0.5 * cx + c23 * sx + ccx * _R6
            dsy = vy + 0.5 * cy + c23 * sy + ccy * _R6
            dsz = vz + 0.5 * cz + c23 * sz + ccz * _R6

            # --- mid-point state
            VE, VN, VU = load3(W, X_V, j)
            OE, ON, OU = load3(W, X_VO, j)
            P0, P1, P2 = load3(W, X_P, j)
            Q0 = W[(X_PO + 0) * L + j]
            Q2 = W[(X_PO + 2) * L + j]
            sl = W[X_SL * L + j]
            cl = W[X_CL * L + j]
            vEm = 1.5 * VE - 0.5 * OE
            vNm = 1.5 * VN - 0.5 * ON
            vUm = 1.5 * VU - 0.5 * OU
            latm = 1.5 * P0 - 0.5 * Q0
            hm = 1.5 * P2 - 0.5 * Q2
            if first_order:
                vEm = VE
                vNm = VN
                vUm = VU
                latm = P0
                hm = P2
            clm, slm = rot_series(cl, sl, latm - P0)
            rm, rn, g, ie1, ie2, en0, en1, en2 = nav_terms(slm, clm, hm, vEm, vNm, model)
            zx = (0.0 + en0) * T
            zy = (ie1 + en1) * T
            zz = (ie2 + en2) * T

            # --- velocity
            c00, c01, c02, c10, c11, c12, c20, c21, c22 = load9(W, X_C, j)
            dnx = c00 * dsx + c01 * dsy + c02 * dsz
            dny = c10 * dsx + c11 * dsy + c12 * dsz
            dnz = c20 * dsx + c21 * dsy + c22 * dsz
            ex = dnx - 0.5 * (zy * dnz - zz * dny)
            ey = dny - 0.5 * (zz * dnx - zx * dnz)
            ez = dnz - 0.5 * (zx * dny - zy * dnx)
            wx = 2.0 * 0.0 + en0
            wy = 2.0 * ie1 + en1
            wz = 2.0 * ie2 + en2
            nVE = VE + ex - (wy * vUm - wz * vNm) * T
            nVN = VN + ey - (wz * vEm - wx * vUm) * T
            nVU = VU + ez - (wx * vNm - wy * vEm) * T - g * T

            # --- attitude: C <- exp(-[zeta x]) C exp([phi x])
            t2 = px * px + py * py + pz * pz
            ra, rb = rodrigues_ab(t2)
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = exp_so3(px, py, pz, ra, rb)
            q00 = c00 * r00 + c01 * r10 + c02 * r20
            q01 = c00 * r01 + c01 * r11 + c02 * r21
            q02 = c00 * r02 + c01 * r12 + c02 * r22
            q10 = c10 * r00 + c11 * r10 + c12 * r20
            q11 = c10 * r01 + c11 * r11 + c12 * r21
            q12 = c10 * r02 + c11 * r12 + c12 * r22
            q20 = c20 * r00 + c21 * r10 + c22 * r20
            q21 = c20 * r01 + c21 * r11 + c22 * r21
            q22 = c20 * r02 + c21 * r12 + c22 * r22
            nx = -zx
            ny = -zy
            nz = -zz
            # |zeta| = (Earth + transport rate) T < 1e-5 rad: two terms are exact to rounding
            t2 = nx * nx + ny * ny + nz * nz
            ra = 1.0 - t2 * _R6
            rb = 0.5 - t2 * _R24
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = exp_so3(nx, ny, nz, ra, rb)
            W[(X_C + 0) * L + j] = r00 * q00 + r01 * q10 + r02 * q20
            W[(X_C + 1) * L + j] = r00 * q01 + r01 * q11 + r02 * q21
            W[(X_C + 2) * L + j] = r00 * q02 + r01 * q12 + r02 * q22
            W[(X_C + 3) * L + j] = r10 * q00 + r11 * q10 + r12 * q20
            W[(X_C + 4) * L + j] = r10 * q01 + r11 * q11 + r12 * q21
            W[(X_C + 5) * L + j] = r10 * q02 + r11 * q12 + r12 * q22
            W[(X_C + 6) * L + j] = r20 * q00 + r21 * q10 + r22 * q20
            W[(X_C + 7) * L + j] = r20 * q01 + r21 * q11 + r22 * q21
            W[(X_C + 8) * L + j] = r20 * q02 + r21 * q12 + r22 * q22

            # --- position (trapezoidal, mid-point radii)
            nP2 = P2 + 0.5 * (VU + nVU) * T
            hbar = 0.5 * (P2 + nP2)
            nP0 = P0 + 0.5 * (VN + nVN) * T / (rm + hbar)
            clb, slb = rot_series(clm, slm, 0.5 * (P0 + nP0) - latm)
            rmb, rnb = radii_sc(slb)
            nP1 = P1 + 0.5 * (VE + nVE) * T / ((rnb + hbar) * clb)
            ncl, nsl = rot_series(clm, slm, nP0 - latm)

            W[(X_VO + 0) * L + j] = VE
            W[(X_VO + 1) * L + j] = VN
            W[(X_VO + 2) * L + j] = VU
            W[(X_PO + 0) * L + j] = P0
            W[(X_PO + 1) * L + j] = P1
            W[(X_PO + 2) * L + j] = P2
            W[(X_V + 0) * L + j] = nVE
            W[(X_V + 1) * L + j] = nVN
            W[(X_V + 2) * L + j] = nVU
            W[(X_P + 0) * L + j] = nP0
            W[(X_P + 1) * L + j] = nP1
            W[(X_P + 2) * L + j] = nP2
            W[X_SL * L + j] = nsl
            W[X_CL * L + j] = ncl

        k += step
        n_ep += 1
        if n_ep % RESYNC_EVERY == 0:
            # rare, scalar: re-orthonormalise C and take sin/cos(lat) afresh (bounds their drift)
            for j in range(L):
                for r in range(3):
                    for c in range(3):
                        Cm[r, c] = W[(X_C + 3 * r + c) * L + j]
                orthonormalize(Cm, S1, S2)
                for r in range(3):
                    for c in range(3):
                        W[(X_C + 3 * r + c) * L + j] = Cm[r, c]
                W[X_SL * L + j] = math.sin(W[X_P * L + j])
                W[X_CL * L + j] = math.cos(W[X_P * L + j])

        err_due, ts_due = evaluation_due(n_ep, k, n, err_every, ts_every)
        if not (err_due or ts_due):
            continue
        e = i_ev                     # ET's rows count every evaluation epoch, with or without this tile's
        i_ev += 1
        ts_due = ts_due and tile_ts
        if not (err_due or ts_due):
            continue

        # --- errors at epoch k: shared truth, then all lanes, then the lanes outside the series ranges
        if not enc_noise:
            for j in range(L):
                for m in range(9):
                    W[(R_CSB + m) * L + j] = ET[e, E_CSB + m]
        else:
            _noisy_encoder_csb(U, ENC, enc_nav[k, 0], enc_nav[k, 1], enc_model, Csb)
        _lane_errors(U, ET, e)
        for j in range(L):
            if W[R_OK * L + j] == 0.0 and W[R_ACT * L + j] != 0.0:
                # outside the series ranges (large errors, non-finite state): the exact scalar forms
                for r in range(3):
                    for c in range(3):
                        Cbn_true[r, c] = ET[e, E_CBN + 3 * r + c]
                        Cm[r, c] = W[(X_C + 3 * r + c) * L + j]
                        Csb[r, c] = W[(R_CSB + 3 * r + c) * L + j]
                for r in range(3):
                    for c in range(3):
                        Cbn_nav[r, c] = Cm[r, 0] * Csb[c, 0] + Cm[r, 1] * Csb[c, 1] + Cm[r, 2] * Csb[c, 2]
                    Vs[r] = W[(X_V + r) * L + j]
                    Ps[r] = W[(X_P + r) * L + j]
                run_errors(Cbn_true, Cbn_nav, att[k], vel[k], pos[k], Vs, Ps, es, Es, eul)
                for q in range(NQ):
                    W[(R_EQ + q) * L + j] = es[q]
        if ts_due:
            for j in range(L):
                d = lane_draw[j]
                if d >= 0 and W[R_ACT * L + j] != 0.0 and ts_slot[d] >= 0 and NTS[j] < ts_t.shape[1]:
                    ts_t[ts_slot[d], NTS[j]] = k * h
                    for q in range(NQ):
                        ts_e[ts_slot[d], NTS[j], q] = W[(R_EQ + q) * L + j]
                    NTS[j] += 1
        if not err_due:
            continue
        if _lane_statistics(U, k * h, div_bound_m) == 0:
            break

    for j in range(L):
        d = lane_draw[j]
        if d < 0:
            continue
        for q in range(NQ):
            stats[d, q, S_FINAL] = W[(R_FIN + q) * L + j]
            stats[d, q, S_MAXABS] = W[(R_MAXS + q) * L + j]
            nerr = W[R_NERR * L + j]
            stats[d, q, S_RMS] = math.sqrt(W[(R_SSQ + q) * L + j] / nerr) if nerr > 0.0 else 0.0
        status[d] = int(W[R_STAT * L + j])
        t_stop[d] = W[R_TSTOP * L + j]
        n_ts[d] = NTS[j]
        for w in range(STATE_WORDS):
            rng_states[d, w] = U[(R_S + w) * L + j]
        for w in range(STATE_WORDS):
            enc_rngs[d, w] = ENC[j, w]


@njit
def navigate_tiles(truth, draws, settings, out, ET, tiles, first, stop):
    """Tiles ``first`` to ``stop - 1`` (rows of ``tiles``: int64[n_tiles, LANES] draw indices, -1 =
    padding), one after the other; ET: ``error_epoch_truth`` of the truth and settings; the other
    arguments as :func:`navigate_tile`.

    A tile writes only its own draws' outputs, so threads may run disjoint spans of the same call side
    by side (the kernels release the GIL); ``run.navigate_draws`` hands the tiles out one at a time.
    """
    for t in range(first, stop):
        navigate_tile(truth, draws, settings, out, ET, tiles[t])
