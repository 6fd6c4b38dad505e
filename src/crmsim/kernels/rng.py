"""Per-draw noise generator for numba kernels: xoshiro256** words, Box-Muller normals.

Each run owns a 4-word xoshiro256** state, seeded from numpy's SeedSequence
keyed by (study seed, draw id), so a run's noise depends on nothing but its
draw: not on the order of execution, the chunking or the thread count.

Normals come in pairs, two 64-bit words a pair (Box-Muller):

    z0 = r cos(theta), z1 = r sin(theta),  r = sqrt(-2 ln u1),  theta = 2 pi u2,

with u1 = (k1 + 1) 2^-53 in (0, 1] and u2 = k2 2^-53 in [0, 1) from the top 53
bits k of each word.  The logarithm, sine and cosine are hand-made (no libm, no
table, no branch, no rejection), which is what lets the lock-step lanes of
``kernels.lanes`` vectorise them:

* ln u1: exponent and mantissa of the exactly converted integer k1 + 1 (a bit
  cast), ln m = 2 atanh(f / (2 + f)) by a minimax polynomial for m in
  [sqrt(1/2), sqrt(2)), k ln 2 in two parts; error <= 1.5 ulp (tests: against mpmath);
* sin, cos of theta: the top bits of the word are the quadrant and the half
  quadrant, the next 50 bits the angle within it, so there is no range
  reduction to lose accuracy; minimax polynomials on [0, pi/4] (those of
  ``kernels.trig``); error <= 1 ulp.

Every multiply-add in them is an explicit fused multiply-add (``fma``), so the
generator's rounding is fixed by IEEE arithmetic alone: a scalar caller and a
vectorised one, with or without the compiler's ``contract`` flag, get the same
bits.  The variates are N(0, 1) to double precision; |z| <= sqrt(2 ln 2^53) =
8.57 (the mass beyond is 1e-17).

In crmsim 0.4.2 the polynomials became minimax instead of Taylor series (7, 6
and 7 terms instead of 10, 7 and 8), so the variates differ from 0.4.1's: 98 %
of them are bit-identical, the others move by at most 3 ulp.
"""
import math

import numpy as np

from .._jit import njit
from .fp import bits_to_f64, f64_to_bits, fma, small_u64_to_f64
from .trig import COS_POLY, SIN_POLY

STATE_WORDS = 4     # one xoshiro256** stream
_INV_2_53 = 1.0 / 9007199254740992.0


@njit(inline="always")
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@njit(inline="always")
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


@njit(inline="always")
def uniform(s, o=0):
    """Uniform double in [0, 1) with 53 random bits from the stream s[o:o+4]."""
    return float(next_u64(s, o) >> np.uint64(11)) * _INV_2_53


# ln 2 split so that k * LN2_HI is exact for |k| < 2^11 (fdlibm's split)
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_SQRT2 = 1.4142135623730951
_MANT_BITS = np.uint64((1 << 52) - 1)
_EXP_ONE = np.uint64(1023 << 52)       # exponent field of [1, 2)
_EXP_HALF = np.uint64(1022 << 52)      # exponent field of [1/2, 1)
_TWO21 = 2097152.0
_LOW21 = np.uint64((1 << 21) - 1)
# ln m = 2 atanh(s) = 2 s + 2 s z p(z), z = s^2 <= (3 - 2 sqrt 2)^2 = 0.0294: p(z) ~ 1/3 + z/5 + z^2/7 + ...,
# here fdlibm's minimax polynomial for that range (its Lg1..Lg7, halved: they approximate 2 z p(z)), whose
# error is below 2^-58 of ln m; highest power first, for horner
_LOG_POLY = tuple(0.5 * c for c in (1.479819860511658591e-01, 1.531383769920937332e-01, 1.818357216161805012e-01,
                                    2.222219843214978396e-01, 2.857142874366239149e-01, 3.999999999940941908e-01,
                                    6.666666666666735130e-01))


# horner, neg_log_unit, sincos_turn and normal_pair_from_words are plain njit functions, not numba-inlined:
# LLVM still inlines them where they are called (the lane loop vectorises as before), while numba-level
# inlining typed their bodies again at every call site and made the generator most of the lane kernel's
# compile time
@njit
def horner(x, coeffs):
    """sum coeffs[i] x^(n-1-i) by Horner's rule in fused multiply-adds (coeffs: a constant tuple)."""
    p = coeffs[0]
    for i in range(1, len(coeffs)):
        p = fma(x, p, coeffs[i])
    return p


@njit
def neg_log_unit(w):
    """-ln(u) for u = ((w >> 11) + 1) 2^-53 in (0, 1] (w: a uint64 word)."""
    # k = (w >> 11) + 1, an integer <= 2^53, as a double: its two parts below 2^52 converted by bits and
    # joined in one exact fused multiply-add (the sum is an integer <= 2^53, representable)
    k = fma(small_u64_to_f64(w >> np.uint64(32)), _TWO21,
            small_u64_to_f64((w >> np.uint64(11)) & _LOW21) + 1.0)
    b = f64_to_bits(k)
    mant = b & _MANT_BITS
    m = bits_to_f64(mant | _EXP_ONE)                       # u = 2^e m, m in [1, 2)
    big = m > _SQRT2
    m = bits_to_f64(mant | _EXP_HALF) if big else m        # m in [sqrt(1/2), sqrt(2))
    f = m - 1.0                                            # exact (Sterbenz)
    # e = (exponent field of k) - 1023 - 53 (+ 1 when m was halved), all small integers: exact
    ef = small_u64_to_f64(b >> np.uint64(52)) - (1075.0 if big else 1076.0)
    s = f / (2.0 + f)
    z = s * s
    p = horner(z, _LOG_POLY)
    two_s = 2.0 * s
    ln_m = fma(two_s * z, p, two_s)
    return -fma(ef, _LN2_HI, fma(ef, _LN2_LO, ln_m))


_PI4_2_50 = (math.pi / 4.0) * 2.0 ** -50
_F50 = np.uint64((1 << 50) - 1)
_TWO50 = np.uint64(1 << 50)
# (sin t / t - 1) / t^2 and (cos t - 1) / t^2 in t^2 on [0, pi/4], highest power first: the minimax
# polynomials of kernels.trig (fdlibm's), the second with its constant term -1/2 appended
_SIN = SIN_POLY
_COS = COS_POLY + (-0.5,)


@njit
def sincos_turn(w):
    """(sin, cos) of theta = 2 pi (w >> 11) 2^-53 (w: a uint64 word).

    Bits 63-62: quadrant; bit 61: which half of it; bits 60-11: the angle within
    the half (50 bits).  In the upper half the angle is measured from the
    quadrant's end (exact integer complement) and sine and cosine swap.
    """
    quadrant = w >> np.uint64(62)
    upper = (w >> np.uint64(61)) & np.uint64(1)
    frac = (w >> np.uint64(11)) & _F50
    frac = (_TWO50 - frac) if upper else frac
    t = small_u64_to_f64(frac) * _PI4_2_50                 # [0, pi/4] (frac <= 2^50: exact)
    t2 = t * t
    sin_t = fma(t * t2, horner(t2, _SIN), t)
    cos_t = fma(t2, horner(t2, _COS), 1.0)
    s = cos_t if upper else sin_t                          # angle within the quadrant
    c = sin_t if upper else cos_t
    odd = quadrant & np.uint64(1)
    s1 = c if odd else s                                   # + quarter turns
    c1 = -s if odd else c
    flip = (quadrant >> np.uint64(1)) != np.uint64(0)      # + half turn
    return (-s1 if flip else s1), (-c1 if flip else c1)


@njit
def normal_pair_from_words(w1, w2):
    """Two independent N(0, 1) from two uint64 words (Box-Muller, see the module docstring)."""
    r = math.sqrt(2.0 * neg_log_unit(w1))
    s, c = sincos_turn(w2)
    return r * c, r * s


@njit(inline="always")
def normal_pair(s):
    """The next two N(0, 1) variates of the stream s (uint64[4], advanced by two words)."""
    w1 = next_u64(s)
    w2 = next_u64(s)
    return normal_pair_from_words(w1, w2)


@njit
def fill_normals(s, out, n):
    """out[0:n] = independent N(0, 1) variates, in pairs (an odd n drops the last pair's second)."""
    for i in range(0, n - 1, 2):
        out[i], out[i + 1] = normal_pair(s)
    if n % 2 == 1:
        out[n - 1] = normal_pair(s)[0]
