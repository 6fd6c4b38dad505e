"""Sine and cosine of angles in radians without libm, so that loops over many angles vectorise.

numba calls libm for ``math.sin`` and ``math.cos``, one scalar call per value: a loop that contains
one is never vectorised (llvmlite ships no vector math library).  ``sincos`` is plain arithmetic:

* reduction: k = nearest integer to x 2/pi (by the round-to-nearest of adding 1.5 * 2^52, whose low
  mantissa bits then hold k, so the quadrant needs no float-to-integer conversion, which AVX2 cannot
  do on four lanes); x - k pi/2 = r + y in two doubles, with pi/2 in three parts and the product
  k pi/2 made exact by a fused multiply-add, for |x| <= SINCOS_MAX_ARG;
* sin and cos of r + y on |r| <= pi/4 by the minimax polynomials of fdlibm's kernels (degree 13 and
  14), y entering to first order;
* the quadrant selects and signs the pair by bit operations, not branches.

Error against the exact value: <= 0.75 ulp over |x| <= SINCOS_MAX_ARG, <= 1.1 ulp for a result
below ~1e-12 (x within that of a multiple of pi/2; tests: against mpmath).  It rounds differently
from libm in about 3 % of values, by one ulp.  ``sincos_rows`` applies it to
rows of a flat array.
"""
import math

import numpy as np

from .._jit import njit
from .fp import bits_to_f64, f64_to_bits, fma
from .rotation import ROT_SERIES_MAX, series_cos_sin, small_cos_sin

#: Largest |x| (rad) for which the reduction is exact to rounding (tested up to it; k < 2^22).
SINCOS_MAX_ARG = 4.0e6

_INV_PIO2 = 0.6366197723675814           # 2/pi
_PIO2_A = 1.5707963267948966             # pi/2 = A + B + C to 160 bits
_PIO2_B = 6.123233995736766e-17
_PIO2_C = -1.4973849048591698e-33
_ROUND = 6755399441055744.0              # 1.5 * 2^52: x + _ROUND rounds x to an integer (|x| < 2^51)

_S1 = -1.66666666666666324348e-01        # fdlibm __kernel_sin
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02         # fdlibm __kernel_cos
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11
# the same two polynomials as constant tuples, highest power first (kernels.rng evaluates them by Horner):
# (sin r / r - 1) / r^2 and (cos r - 1 + r^2 / 2) / r^4, both in z = r^2, minimax on |r| <= pi/4
SIN_POLY = (_S6, _S5, _S4, _S3, _S2, _S1)
COS_POLY = (_C6, _C5, _C4, _C3, _C2, _C1)

_ONE = np.uint64(1)
_TWO = np.uint64(2)


@njit(inline="always")
def sincos(x):
    """(sin x, cos x) for |x| <= SINCOS_MAX_ARG (rad); branch-free, <= 0.75 ulp."""
    shifted = x * _INV_PIO2 + _ROUND
    q = f64_to_bits(shifted)                 # low bits: k mod 2^m (2^51 is a multiple of 4)
    k = shifted - _ROUND
    # r + y = x - k pi/2 to ~2^-106 relative: k A = p_hi + p_lo exactly (a fused multiply-add gives the
    # rounding error of the product), x - p_hi is exact (the two are within a factor of two), and the
    # reduced argument is split into r and the part y it could not hold
    p_hi = k * _PIO2_A
    p_lo = fma(k, _PIO2_A, -p_hi)
    t = x - p_hi
    corr = fma(k, _PIO2_B, p_lo) + k * _PIO2_C
    r = t - corr
    b = r - t                                # y = (t - corr) - r exactly (Knuth's two-sum)
    y = (t - (r - b)) - (corr + b)
    z = r * r
    hz = 0.5 * z
    # sin(r + y) = sin r + y cos r,  cos(r + y) = cos r - y sin r, to first order in y (|y| < 2^-53 |r|)
    s = r + (z * r * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6))))) + y * (1.0 - hz))
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + (z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
                                 - r * y))
    # quadrant k mod 4: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s)
    swap = np.uint64(0) - (q & _ONE)         # all ones in odd quadrants
    sb = f64_to_bits(s)
    cb = f64_to_bits(c)
    sin_b = (sb & ~swap) | (cb & swap)
    cos_b = (cb & ~swap) | (sb & swap)
    sin_b ^= (q & _TWO) << np.uint64(62)                     # quadrants 2, 3
    cos_b ^= ((q + _ONE) & _TWO) << np.uint64(62)            # quadrants 1, 2
    return bits_to_f64(sin_b), bits_to_f64(cos_b)


@njit
def sincos_rows(buf, x0, s0, c0, rows, m, stride, use_libm):
    """Sines and cosines of rows of angles (rad) held in one flat array ``buf``.

    Row i < rows: angles buf[x0 + i stride + j], j < m; sines to buf[s0 + i stride + j], cosines to
    buf[c0 + i stride + j].  The arithmetic ``sincos``, four lanes at a time, for a row whose angles
    are all finite and within SINCOS_MAX_ARG; libm for any other row, or for every row if
    ``use_libm`` (one pass counts the row's angles out of range, so that neither loop has a branch).
    """
    for i in range(rows):
        # views: their indices are known to be >= 0, which the vectoriser needs
        x = buf[x0 + i * stride: x0 + i * stride + m]
        s = buf[s0 + i * stride: s0 + i * stride + m]
        c = buf[c0 + i * stride: c0 + i * stride + m]
        if not use_libm and _count_beyond(x, SINCOS_MAX_ARG, True) == 0:
            for j in range(m):
                s[j], c[j] = sincos(x[j])
        else:
            for j in range(m):
                s[j] = math.sin(x[j])
                c[j] = math.cos(x[j])


@njit
def small_sincos_rows(buf, x0, s0, c0, rows, m, stride):
    """sincos_rows for angle changes, value by value as rotation.rot_small chooses
    (rotation.small_cos_sin: the short series below ROT_SERIES_MAX, libm above it).  A row with no
    angle above it (the usual case: a change over part of a sample) is one loop without branches."""
    for i in range(rows):
        x = buf[x0 + i * stride: x0 + i * stride + m]
        s = buf[s0 + i * stride: s0 + i * stride + m]
        c = buf[c0 + i * stride: c0 + i * stride + m]
        if _count_beyond(x, ROT_SERIES_MAX, False) == 0:
            for j in range(m):
                c[j], s[j] = series_cos_sin(x[j])
        else:
            for j in range(m):
                c[j], s[j] = small_cos_sin(x[j])


@njit(inline="always")
def _count_beyond(x, limit, inclusive):
    """How many x[j] are not |x[j]| <= limit (inclusive) or < limit: NaN counts, being neither.

    An integer sum, which vectorises; a running maximum with NaN handling would not (it was as
    slow as the series it guards)."""
    n = 0
    if inclusive:
        for j in range(x.shape[0]):
            n += not abs(x[j]) <= limit
    else:
        for j in range(x.shape[0]):
            n += not abs(x[j]) < limit
    return n
