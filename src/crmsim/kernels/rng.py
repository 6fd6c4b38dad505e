"""Per-draw noise generator for numba kernels: xoshiro256** with ziggurat normals.

Each run owns an 8-word state, seeded from numpy's SeedSequence keyed by
(study seed, draw id), so a run's noise depends on nothing but its draw: not on
the order of execution, the chunking or the thread count.

The state holds two xoshiro256** streams.  Every normal takes exactly one
64-bit word of the main stream (words 0-3): layer index, sign and abscissa of
the ziggurat.  The rare draws that miss the fast path (0.43 %) take whatever
else they need (wedge test, tail, restart) from the auxiliary stream (words
4-7).  So the main stream advances one word per normal whatever happens, and
the lock-step lanes of ``kernels.lanes`` can draw the fast path of every lane
at once and repair the few slow draws afterwards, in place, with results
identical to this scalar generator.  Each normal is a function of fresh,
independent uniform bits, so the variates are exactly N(0, 1) and independent.
"""
import math

import numpy as np

from .._jit import njit

_TWO_PI = 2.0 * math.pi
_INV_2_53 = 1.0 / 9007199254740992.0


@njit(inline="always")
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


STATE_WORDS = 8     # main stream (0-3), auxiliary stream (4-7)
AUX = 4             # offset of the auxiliary stream


@njit(inline="always")
def next_u64(s, o=0):
    """Advance the xoshiro256** state s[o:o+4] (uint64) and return 64 random bits."""
    result = _rotl(s[o + 1] * np.uint64(5), 7) * np.uint64(9)
    t = s[o + 1] << np.uint64(17)
    s[o + 2] ^= s[o + 0]
    s[o + 3] ^= s[o + 1]
    s[o + 1] ^= s[o + 2]
    s[o + 0] ^= s[o + 3]
    s[o + 2] ^= t
    s[o + 3] = _rotl(s[o + 3], 45)
    return result


@njit(inline="always")
def uniform(s, o=0):
    """Uniform double in [0, 1) with 53 random bits from the stream s[o:o+4]."""
    return float(next_u64(s, o) >> np.uint64(11)) * _INV_2_53


# A 1024-layer ziggurat: 99.57 % of draws take the fast path (256 layers: 98.5 %), which matters
# to the lock-step lanes, where every slow draw is finished by scalar code.  r and v close the
# recursion below (top cap area = v); found by bisection in 40-digit arithmetic (the same
# solver reproduces Marsaglia & Tsang's 256-layer r = 3.6541528853610088).
ZIGGURAT_LAYERS = 1024
ZIGGURAT_R = 4.0388498461095045227
ZIGGURAT_V = 1.2263246463530880729e-3


def _ziggurat_tables(n_layers=ZIGGURAT_LAYERS, r=ZIGGURAT_R, v=ZIGGURAT_V):
    """Layer edges x_i of the normal ziggurat with n_layers layers of area v each.

    Layer 0 is the base strip (width v/f(r), tail beyond r); layer i >= 1 spans
    heights f(x_i)..f(x_i+1) over [0, x_i]; every layer has area v.
    """
    f = lambda x: math.exp(-0.5 * x * x)  # noqa: E731
    x = np.zeros(n_layers + 1)
    x[0] = v / f(r)
    x[1] = r
    for i in range(1, n_layers - 1):
        x[i + 1] = math.sqrt(-2.0 * math.log(v / x[i] + f(x[i])))
    x[n_layers] = 0.0
    fx = np.exp(-0.5 * x * x)
    ratio = x[1:] / x[:-1]
    return x, fx, ratio


_ZX, _ZF, _ZRATIO = _ziggurat_tables()
_ZR = ZIGGURAT_R
_ZMASK = ZIGGURAT_LAYERS - 1     # layer index: bits 0-9; sign: bit 10; abscissa: bits 11-63


@njit(inline="always")
def fast_normal(bits):
    """(value, accepted) of the ziggurat's fast path for one 64-bit word.

    Bits 0-9 pick the layer, bit 10 the sign, bits 11-63 the abscissa; accepted
    (99.57 %) means the point lies inside the layer's rectangle and the value is final.
    """
    i = bits & np.uint64(_ZMASK)
    u = float(bits >> np.uint64(11)) * _INV_2_53
    sign = 1.0 if (bits >> np.uint64(10)) & np.uint64(1) else -1.0
    return sign * u * _ZX[i], u < _ZRATIO[i]


@njit
def slow_normal(s, bits, base=0):
    """Finish a draw whose main-stream word ``bits`` missed the fast path, with the auxiliary stream.

    The state is s[base:base + STATE_WORDS] (base lets lanes keep all their states in one flat
    array: no array view, hence no reference counting, per slow draw).
    """
    o = base + AUX
    while True:
        i = int(bits & np.uint64(_ZMASK))
        sign = 1.0 if (bits >> np.uint64(10)) & np.uint64(1) else -1.0
        u = float(bits >> np.uint64(11)) * _INV_2_53
        if u < _ZRATIO[i]:
            return sign * u * _ZX[i]
        x = u * _ZX[i]
        if i == 0:
            # tail beyond r (Marsaglia's method)
            while True:
                xt = -math.log(1.0 - uniform(s, o)) / _ZR
                yt = -math.log(1.0 - uniform(s, o))
                if 2.0 * yt > xt * xt:
                    return sign * (_ZR + xt)
        # wedge between x_{i+1} and x_i
        y = _ZF[i] + uniform(s, o) * (_ZF[i + 1] - _ZF[i])
        if y < math.exp(-0.5 * x * x):
            return sign * x
        bits = next_u64(s, o)


@njit(inline="always")
def normal(s):
    """One N(0, 1) variate from the 8-word state s (see the module docstring)."""
    bits = next_u64(s)
    z, ok = fast_normal(bits)
    if ok:
        return z
    return slow_normal(s, bits)


@njit
def fill_normals(s, out, n):
    """out[0:n] = independent N(0, 1) variates."""
    for i in range(n):
        out[i] = normal(s)
