"""Per-draw noise generator for numba kernels: xoshiro256** with ziggurat normals.

Each run owns its 4-word state, seeded from numpy's SeedSequence keyed by
(study seed, draw id), so a run's noise depends on nothing but its draw: not on
the order of execution, the chunking or the thread count.
"""
import math

import numpy as np

from .._jit import njit

_TWO_PI = 2.0 * math.pi
_INV_2_53 = 1.0 / 9007199254740992.0


@njit(inline="always")
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@njit(inline="always")
def next_u64(s):
    """Advance the xoshiro256** state s (uint64[4]) and return 64 random bits."""
    result = _rotl(s[1] * np.uint64(5), 7) * np.uint64(9)
    t = s[1] << np.uint64(17)
    s[2] ^= s[0]
    s[3] ^= s[1]
    s[1] ^= s[2]
    s[0] ^= s[3]
    s[2] ^= t
    s[3] = _rotl(s[3], 45)
    return result


@njit(inline="always")
def uniform(s):
    """Uniform double in [0, 1) with 53 random bits."""
    return float(next_u64(s) >> np.uint64(11)) * _INV_2_53


def _ziggurat_tables(n_layers=128, r=3.442619855899, v=9.91256303526217e-3):
    """Layer edges x_i of the normal ziggurat (Marsaglia & Tsang's 128-layer constants).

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
_ZR = 3.442619855899


@njit(inline="always")
def normal(s):
    """One N(0, 1) variate (ziggurat; ~99 % of calls take the fast path: one draw, one compare)."""
    while True:
        bits = next_u64(s)
        i = int(bits & np.uint64(127))
        sign = 1.0 if (bits >> np.uint64(7)) & np.uint64(1) else -1.0
        u = float(bits >> np.uint64(11)) * _INV_2_53
        if u < _ZRATIO[i]:
            return sign * u * _ZX[i]
        x = u * _ZX[i]
        if i == 0:
            # tail beyond r (Marsaglia's method)
            while True:
                xt = -math.log(1.0 - uniform(s)) / _ZR
                yt = -math.log(1.0 - uniform(s))
                if 2.0 * yt > xt * xt:
                    return sign * (_ZR + xt)
        # wedge between x_{i+1} and x_i
        y = _ZF[i] + uniform(s) * (_ZF[i + 1] - _ZF[i])
        if y < math.exp(-0.5 * x * x):
            return sign * x


@njit
def fill_normals(s, out, n):
    """out[0:n] = independent N(0, 1) variates."""
    for i in range(n):
        out[i] = normal(s)
