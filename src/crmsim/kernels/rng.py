"""Per-draw noise generator for numba kernels: xoshiro256** with Box-Muller normals.

Each run owns its 4-word state, seeded from numpy's SeedSequence keyed by
(study seed, draw id), so a run's noise depends on nothing but its draw: not on
the order of execution, the chunking or the thread count.
"""
import math

import numpy as np

from .._jit import njit

_TWO_PI = 2.0 * math.pi
_INV_2_53 = 1.0 / 9007199254740992.0


@njit
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@njit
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


@njit
def uniform(s):
    """Uniform double in [0, 1) with 53 random bits."""
    return float(next_u64(s) >> np.uint64(11)) * _INV_2_53


@njit
def fill_normals(s, out, n):
    """out[0:n] = independent N(0, 1) variates (Box-Muller, pairs; an odd tail uses one of a pair)."""
    i = 0
    while i < n:
        u1 = 1.0 - uniform(s)          # (0, 1]: log is finite
        u2 = uniform(s)
        r = math.sqrt(-2.0 * math.log(u1))
        a = _TWO_PI * u2
        out[i] = r * math.cos(a)
        if i + 1 < n:
            out[i + 1] = r * math.sin(a)
        i += 2
