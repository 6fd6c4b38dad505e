"""The per-draw noise generator: reproducible streams, exact-to-rounding Box-Muller parts, N(0, 1) statistics."""
import mpmath
import numba
import numpy as np
from scipy import stats

from crmsim import imu
from crmsim.imu import noise_seed
from crmsim.kernels import rng
from crmsim.kernels.rng import fill_normals

mpmath.mp.dps = 40
ULP1 = 2.0 ** -52          # one unit in the last place of a number in [1, 2)


def _draw(seed_words, n):
    s = seed_words.copy()
    out = np.empty(n)
    fill_normals(s, out, n)
    return out


@numba.njit
def _parts(words):
    out = np.empty((words.shape[0], 3))
    for i in range(words.shape[0]):
        out[i, 0] = rng.neg_log_unit(words[i])
        out[i, 1], out[i, 2] = rng.sincos_turn(words[i])
    return out


def _edge_words():
    """Words at the generator's boundaries: extreme u, mantissa near sqrt(2), quadrant and half edges."""
    w = [0, 2 ** 64 - 1, 2 ** 11, 2 ** 63, 2 ** 62, 2 ** 61, 3 * 2 ** 62, 2 ** 62 - 2 ** 11, 2 ** 61 - 2 ** 11]
    k_sqrt2 = int(np.sqrt(2.0) * 2 ** 52)              # k + 1 with mantissa just below and above sqrt(2)
    for k in (k_sqrt2 - 2, k_sqrt2 - 1, k_sqrt2, k_sqrt2 + 1, 2 ** 52 - 1, 2 ** 52, 2 ** 53 - 1):
        w.append(k << 11)
    return np.array(w, dtype=np.uint64)


def test_state_size_matches_the_seeds():
    assert imu._RNG_WORDS == rng.STATE_WORDS
    assert noise_seed(0, 0).shape == (rng.STATE_WORDS,)


def _xoshiro256starstar_reference(state, n):
    """The published xoshiro256** algorithm on Python integers (mod 2^64), written from its definition."""
    mask = 2 ** 64 - 1

    def rotl(x, k):
        return ((x << k) | (x >> (64 - k))) & mask

    s0, s1, s2, s3 = (int(x) for x in state)
    out = []
    for _ in range(n):
        out.append((rotl((s1 * 5) & mask, 7) * 9) & mask)
        t = (s1 << 17) & mask
        s2 ^= s0
        s3 ^= s1
        s1 ^= s2
        s0 ^= s3
        s2 ^= t
        s3 = rotl(s3, 45)
    return out


def test_words_are_xoshiro256starstar():
    @numba.njit
    def words(s, n):
        out = np.empty(n, np.uint64)
        for i in range(n):
            out[i] = rng.next_u64(s)
        return out

    seed = noise_seed(5, 9)
    assert [int(w) for w in words(seed.copy(), 2000)] == _xoshiro256starstar_reference(seed, 2000)


def test_same_seed_same_stream_and_different_seeds_differ():
    a = _draw(noise_seed(0, 3), 1000)
    b = _draw(noise_seed(0, 3), 1000)
    c = _draw(noise_seed(0, 4), 1000)
    d = _draw(noise_seed(1, 3), 1000)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c) and not np.allclose(a, d)


def test_log_and_sincos_are_exact_to_rounding():
    words = np.concatenate([np.random.default_rng(2).integers(0, 2 ** 64, 3000, dtype=np.uint64, endpoint=False),
                            _edge_words()])
    got = _parts(words)
    worst_log = worst_trig = 0.0
    for i, w in enumerate(words):
        w = int(w)
        u = mpmath.mpf((w >> 11) + 1) / 2 ** 53
        ref = -mpmath.log(u)
        if ref != 0:
            worst_log = max(worst_log, abs(float((mpmath.mpf(got[i, 0]) - ref) / ref)))
        else:
            assert got[i, 0] == 0.0
        theta = 2 * mpmath.pi * mpmath.mpf(w >> 11) / 2 ** 53
        worst_trig = max(worst_trig, abs(float(mpmath.sin(theta)) - got[i, 1]),
                         abs(float(mpmath.cos(theta)) - got[i, 2]))
    assert worst_log < 2 * ULP1, worst_log / ULP1           # measured: 1.5 ulp
    assert worst_trig < 1.5 * ULP1 / 2, worst_trig / ULP1   # absolute, on values of magnitude <= 1


def test_normal_statistics():
    x = _draw(noise_seed(42, 0), 200_000)
    assert abs(x.mean()) < 5 * 1 / np.sqrt(x.size)
    assert abs(x.std() - 1) < 0.01
    # Kolmogorov-Smirnov against N(0,1) and no lag-1 correlation (inside and across pairs)
    assert stats.kstest(x, "norm").pvalue > 1e-3
    assert abs(np.corrcoef(x[0::2], x[1::2])[0, 1]) < 0.01
    assert abs(np.corrcoef(x[1:-1:2], x[2::2])[0, 1]) < 0.01
    # the pair's squared radius is chi-squared with 2 degrees of freedom, its angle uniform
    r2 = x[0::2] ** 2 + x[1::2] ** 2
    assert stats.kstest(r2, "expon", args=(0, 2)).pvalue > 1e-3
    assert stats.kstest(np.arctan2(x[1::2], x[0::2]), "uniform", args=(-np.pi, 2 * np.pi)).pvalue > 1e-3


def test_tails_and_centre_have_the_normal_probabilities():
    # 4e6 variates: |z| > 4: p = 6.3e-5; |z| in (2, 3): 0.0428; |z| < 0.5: 0.383; (3, 4): 2.6e-3
    x = _draw(noise_seed(7, 1), 4_000_000)
    for lo, hi in ((4.0, np.inf), (2.0, 3.0), (0.0, 0.5), (3.0, 4.0)):
        p = 2 * (stats.norm.sf(lo) - stats.norm.sf(hi))
        k = int(((np.abs(x) > lo) & (np.abs(x) <= hi)).sum())
        sd = np.sqrt(x.size * p * (1 - p))
        assert abs(k - x.size * p) < 5 * sd, (lo, hi, k, x.size * p)
    assert np.abs(x).max() <= np.sqrt(2 * 53 * np.log(2))


def test_stream_advances_one_word_per_normal_and_odd_counts():
    @numba.njit
    def advance(s, n):
        for _ in range(n):
            rng.next_u64(s)

    s = noise_seed(3, 2)
    n = 50_000
    t = s.copy()
    out = np.empty(n)
    fill_normals(t, out, n)
    ref = s.copy()
    advance(ref, n)
    np.testing.assert_array_equal(t, ref)
    # an odd count takes a whole pair for its last variate and drops the pair's second
    odd = np.empty(7)
    t = s.copy()
    fill_normals(t, odd, 7)
    np.testing.assert_array_equal(odd, out[:7])
    ref = s.copy()
    advance(ref, 8)
    np.testing.assert_array_equal(t, ref)
