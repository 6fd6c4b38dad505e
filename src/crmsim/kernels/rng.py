"""Per-draw noise generator for numba kernels: xoshiro256** words, Box-Muller normals.

Each run owns a 4-word xoshiro256** state, seeded from numpy's SeedSequence
keyed by (study seed, draw id), so a run's noise depends on nothing but its
draw: not on the order of execution, the chunking or the thread count.

One 64-bit word gives two normals (Box-Muller), in single precision:

    r = sqrt(-2 ln u),  u = (k + 1) 2^-32 in (0, 1],  k = the word's upper 32 bits,
    theta = 2 pi a 2^-27,  a = bits 31-5 of the word (its lower half),
    the pair (r cos theta, r sin theta).

Three words make a group of six normals, in the order r0 cos theta0, r1 cos theta1,
r2 cos theta2, r0 sin theta0, r1 sin theta1, r2 sin theta2 (the cosines of the
three words, then their sines): that order lets the lane kernel compute a group of
every lane in one loop over 24 words whose outputs lie in two runs of memory.

The logarithm, sine and cosine are hand-made (no libm, no table, no branch, no
rejection), so the lock-step lanes of ``kernels.lanes`` vectorise them, and in
float32 a 256-bit AVX2 vector holds eight lanes instead of four:

* ln u: k + 1 rounded once to float32 (exact below 2^24), its exponent and
  mantissa by a bit cast, ln m = 2 atanh(f / (2 + f)) by a 3-term polynomial
  for m in [sqrt(1/2), sqrt(2)), the exponent's part with ln 2 in two pieces;
* sin, cos of theta: bits 31-30 of the half are the quadrant, bit 29 which half
  of it, bits 28-5 the angle within that half (24 bits), so there is no range
  reduction; 3-term polynomials on [0, pi/4] (sine) and 3 terms plus -1/2
  (cosine).

The polynomials were fitted to the minimax error with Lawson's reweighted least
squares against 30-digit mpmath values; rounded to float32 and evaluated in
float32, the generator's ln, sin and cos stay within about one unit in the last
place of float32 (tests: against mpmath). The variates are N(0, 1) to single
precision (relative 6e-8, far below any IMU noise figure's own uncertainty),
converted exactly to float64; |z| <= sqrt(2 ln 2^32) = 6.66, and the mass of
N(0, 1) beyond that radius is 2^-32 per pair.

Every multiply-add is an explicit fused multiply-add (``fma32``), so the
rounding is fixed by IEEE arithmetic alone: a scalar caller and a vectorised
one, with or without the compiler's ``contract`` flag, get the same bits.

History: up to crmsim 0.4.2 the generator worked in float64 on two words a pair
(53-bit u and angle); 0.5.0 moved it to float32 on one word a pair, which cut
the normals' cost on AVX2 to about 0.6 (docs/performance.md). Its variates are
new ones, not roundings of the old.
"""
import math

import numpy as np

from .._jit import njit
from .fp import bits_to_f32, f32_to_bits, fma32

STATE_WORDS = 4     # one xoshiro256** stream


# the stream's step is a plain njit function like the arithmetic below: LLVM inlines it, and numba-level
# inlining would type its body again at each of the lane kernel's call sites
@njit(python_callable=False)
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@njit(python_callable=False)
def xoshiro_step(s0, s1, s2, s3):
    """One xoshiro256** step on a state held in four scalars: (64 random bits, new s0..s3)."""
    result = _rotl(s1 * np.uint64(5), 7) * np.uint64(9)
    t = s1 << np.uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, 45)
    return result, s0, s1, s2, s3


@njit(inline="always")
def next_u64(s, o=0):
    """Advance the xoshiro256** state s[o:o+4] (uint64) and return 64 random bits."""
    r, s[o], s[o + 1], s[o + 2], s[o + 3] = xoshiro_step(s[o], s[o + 1], s[o + 2], s[o + 3])
    return r


_F32 = np.float32
_ONE = _F32(1.0)
_TWO = _F32(2.0)
# ln 2 split so that e * _LN2_HI is exact for |e| <= 2^6: _LN2_HI is float32(ln 2) with its last 12 mantissa
# bits cleared
_LN2_HI = (np.array([_F32(math.log(2.0))]).view(np.uint32) & np.uint32(0xFFFFF000)).view(np.float32)[0]
_LN2_LO = _F32(math.log(2.0) - float(_LN2_HI))
_SQRT2 = _F32(math.sqrt(2.0))
_F256 = _F32(256.0)
_MANT_BITS = np.uint32((1 << 23) - 1)
_EXP_ONE = np.uint32(127 << 23)        # exponent field of [1, 2)
_EXP_HALF = np.uint32(126 << 23)       # exponent field of [1/2, 1)
# u = 2^(E - 127 - 32) m: E the exponent field of float32(k + 1), one more when m is halved
_E_HALVED = _F32(158.0)
_E_WHOLE = _F32(159.0)
_LOW8 = np.uint64(255)
_LOW32 = np.uint64(0xFFFFFFFF)
# ln m = 2 s (1 + z p(z)), s = f / (2 + f), z = s^2 <= (3 - 2 sqrt 2)^2 = 0.0294, p(z) ~ 1/3 + z/5 + z^2/7;
# highest power first, for horner
_LOG_POLY = (_F32(0.14935864508152008), _F32(0.1998877078294754), _F32(0.3333338797092438))
# sin t = t + t^3 P(t^2) and cos t = 1 + t^2 Q(t^2) on [0, pi/4]; Q ends in -1/2
_SIN_POLY = (_F32(-0.0001951528392964974), _F32(0.00833216030150652), _F32(-0.16666655242443085))
_COS_POLY = (_F32(2.44331567955669e-05), _F32(-0.0013887316454201937), _F32(0.04166664555668831),
             _F32(-0.5))
_PI4_2_24 = _F32(math.pi / 4.0 * 2.0 ** -24)
_F24 = np.uint64((1 << 24) - 1)
_TWO24 = np.uint64(1 << 24)


# horner, neg_log_unit, sincos_turn and normal_pair_from_halves are plain njit functions, not numba-inlined:
# LLVM still inlines them where they are called (the lane loop vectorises), while numba-level inlining
# would type their bodies again at every call site and lengthen the lane kernel's compile
@njit(python_callable=False)
def horner(x, coeffs):
    """sum coeffs[i] x^(n-1-i) by Horner's rule in float32 fused multiply-adds (coeffs: a constant tuple)."""
    p = coeffs[0]
    for i in range(1, len(coeffs)):
        p = fma32(x, p, coeffs[i])
    return p


@njit
def neg_log_unit(k):
    """-ln(u) in float32 for u = float32(k + 1) 2^-32 in (0, 1] (k: an integer 0 <= k < 2^32, as uint64)."""
    # k + 1 rounded once: its upper 24 bits and its lower 8 plus one, both exact in float32, in one fma
    upper = np.float32(np.int32(k >> np.uint64(8)))
    lower = np.float32(np.int32(k & _LOW8)) + _ONE
    kf = fma32(upper, _F256, lower)
    b = f32_to_bits(kf)
    mant = b & _MANT_BITS
    m = bits_to_f32(mant | _EXP_ONE)                       # float32(k + 1) = 2^E m, m in [1, 2)
    big = m > _SQRT2
    m = bits_to_f32(mant | _EXP_HALF) if big else m        # m in [sqrt(1/2), sqrt(2))
    f = m - _ONE                                           # exact (Sterbenz)
    ef = np.float32(np.int32(b >> np.uint32(23))) - (_E_HALVED if big else _E_WHOLE)
    s = f / (_TWO + f)
    z = s * s
    p = horner(z, _LOG_POLY)
    two_s = _TWO * s
    ln_m = fma32(two_s * z, p, two_s)
    return -fma32(ef, _LN2_HI, fma32(ef, _LN2_LO, ln_m))


@njit
def sincos_turn(a):
    """(sin, cos) in float32 of theta = 2 pi (a >> 5) 2^-27 (a: an integer 0 <= a < 2^32, as uint64).

    Bits 31-30: quadrant; bit 29: which half of it; bits 28-5: the angle within
    the half (24 bits).  In the upper half the angle is measured from the
    quadrant's end (exact integer complement) and sine and cosine swap.
    """
    quadrant = a >> np.uint64(30)
    upper = (a >> np.uint64(29)) & np.uint64(1)
    frac = (a >> np.uint64(5)) & _F24
    frac = (_TWO24 - frac) if upper else frac
    t = np.float32(np.int32(frac)) * _PI4_2_24             # [0, pi/4] (frac <= 2^24: exact)
    t2 = t * t
    sin_t = fma32(t * t2, horner(t2, _SIN_POLY), t)
    cos_t = fma32(t2, horner(t2, _COS_POLY), _ONE)
    s = cos_t if upper else sin_t                          # angle within the quadrant
    c = sin_t if upper else cos_t
    odd = quadrant & np.uint64(1)
    s1 = c if odd else s                                   # + quarter turns
    c1 = -s if odd else c
    flip = (quadrant >> np.uint64(1)) != np.uint64(0)      # + half turn
    return (-s1 if flip else s1), (-c1 if flip else c1)


@njit(python_callable=False)
def normal_pair_from_halves(k, a):
    """(r cos theta, r sin theta) in float32 from a word's upper half k and lower half a (both as uint64)."""
    r = np.sqrt(_TWO * neg_log_unit(k))
    s, c = sincos_turn(a)
    return r * c, r * s


@njit(python_callable=False)
def normal_pair_from_word(w):
    """Two independent N(0, 1), as float64, from one uint64 word (Box-Muller, see the module docstring)."""
    zc, zs = normal_pair_from_halves(w >> np.uint64(32), w & _LOW32)
    return np.float64(zc), np.float64(zs)


@njit(inline="always")
def normal_pair(s):
    """The next two N(0, 1) variates of the stream s (uint64[4], advanced by one word)."""
    return normal_pair_from_word(next_u64(s))


@njit
def fill_normals(s, out, n):
    """out[0:n] = the next n N(0, 1) of the stream s, in groups of six from three words (the three
    cosine variates, then the three sine ones); a last partial group draws its three words whole."""
    for g in range(0, n, 6):
        z0c, z0s = normal_pair(s)
        z1c, z1s = normal_pair(s)
        z2c, z2s = normal_pair(s)
        group = (z0c, z1c, z2c, z0s, z1s, z2s)
        for m in range(min(6, n - g)):
            out[g + m] = group[m]
