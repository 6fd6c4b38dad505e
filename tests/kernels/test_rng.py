"""The per-draw noise generator: reproducible streams, Box-Muller parts exact to float32 rounding, N(0, 1) statistics."""
import mpmath
import numba
import numpy as np
from scipy import stats

from crmsim import imu
from crmsim.imu import noise_seed
from crmsim.kernels import rng
from crmsim.kernels.rng import fill_normals

mpmath.mp.dps = 40
ULP1 = 2.0 ** -23          # one unit in the last place of a float32 in [1, 2)
LOW32 = np.uint64(0xFFFFFFFF)


def _draw(seed_words, n):
    s = seed_words.copy()
    out = np.empty(n)
    fill_normals(s, out, n)
    return out


@numba.njit
def _parts(words):
    out = np.empty((words.shape[0], 3))
    for i in range(words.shape[0]):
        out[i, 0] = rng.neg_log_unit(words[i] >> np.uint64(32))
        out[i, 1], out[i, 2] = rng.sincos_turn(words[i] & LOW32)
    return out


def _edge_words():
    """Words at the generator's boundaries: extreme u, float32(k + 1) mantissa near sqrt(2), k + 1 where
    float32 starts rounding, quadrant and half edges of the angle."""
    k_sqrt2 = int(np.sqrt(2.0) * 2 ** 23)              # k + 1 with mantissa just below and above sqrt(2)
    uppers = [0, 1, 2 ** 32 - 1, 2 ** 32 - 2, 2 ** 24 - 2, 2 ** 24 - 1, 2 ** 24, 2 ** 31,
              k_sqrt2 - 2, k_sqrt2 - 1, k_sqrt2, k_sqrt2 + 1, 2 ** 23 - 1, 2 ** 23]
    lowers = [0, 2 ** 32 - 1, 2 ** 5, 2 ** 31, 2 ** 30, 2 ** 29, 3 * 2 ** 30, 2 ** 30 - 2 ** 5, 2 ** 29 - 2 ** 5,
              2 ** 29 + 2 ** 5, 2 ** 31 - 1]
    return np.array([(k << 32) | a for k in uppers for a in lowers], dtype=np.uint64)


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


@numba.njit
def _words(s, n):
    """The next n words of the stream s (advanced)."""
    out = np.empty(n, np.uint64)
    for i in range(n):
        out[i] = rng.next_u64(s)
    return out


def test_words_are_xoshiro256starstar():
    seed = noise_seed(5, 9)
    assert [int(w) for w in _words(seed.copy(), 2000)] == _xoshiro256starstar_reference(seed, 2000)


def test_same_seed_same_stream_and_different_seeds_differ():
    a = _draw(noise_seed(0, 3), 1000)
    b = _draw(noise_seed(0, 3), 1000)
    c = _draw(noise_seed(0, 4), 1000)
    d = _draw(noise_seed(1, 3), 1000)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c) and not np.allclose(a, d)


def test_log_and_sincos_are_exact_to_float32_rounding():
    words = np.concatenate([np.random.default_rng(2).integers(0, 2 ** 64, 3000, dtype=np.uint64, endpoint=False),
                            _edge_words()])
    got = _parts(words)
    worst_log = worst_trig = 0.0
    for i, w in enumerate(words):
        w = int(w)
        # the generator's u: k + 1 rounded once to float32 (exact below 2^24), times 2^-32
        u = mpmath.mpf(float(np.float32(float((w >> 32) + 1)))) / 2 ** 32
        ref = -mpmath.log(u)
        if ref != 0:
            worst_log = max(worst_log, abs(float((mpmath.mpf(got[i, 0]) - ref) / ref)))
        else:
            assert got[i, 0] == 0.0
        theta = 2 * mpmath.pi * mpmath.mpf((w & 0xFFFFFFFF) >> 5) / 2 ** 27
        worst_trig = max(worst_trig, abs(float(mpmath.sin(theta)) - got[i, 1]),
                         abs(float(mpmath.cos(theta)) - got[i, 2]))
    assert worst_log < 1.5 * ULP1, worst_log / ULP1            # relative
    assert worst_trig < 1.5 * ULP1 / 2, worst_trig / ULP1      # absolute, on values of magnitude <= 1


def _groups(x):
    """A stream's variates as (cosine, sine) of each word: groups of six are three cosines, three sines."""
    g = x[: x.size // 6 * 6].reshape(-1, 6)
    return g[:, :3].ravel(), g[:, 3:].ravel()


def test_normal_statistics():
    x = _draw(noise_seed(42, 0), 200_004)
    assert abs(x.mean()) < 5 * 1 / np.sqrt(x.size)
    assert abs(x.std() - 1) < 0.01
    # Kolmogorov-Smirnov against N(0,1), no lag-1 correlation, none between the two variates of a word
    assert stats.kstest(x, "norm").pvalue > 1e-3
    assert abs(np.corrcoef(x[:-1], x[1:])[0, 1]) < 0.01
    c, s = _groups(x)
    assert abs(np.corrcoef(c, s)[0, 1]) < 0.01
    # a word's squared radius is chi-squared with 2 degrees of freedom, its angle uniform
    assert stats.kstest(c ** 2 + s ** 2, "expon", args=(0, 2)).pvalue > 1e-3
    assert stats.kstest(np.arctan2(s, c), "uniform", args=(-np.pi, 2 * np.pi)).pvalue > 1e-3
    # single precision, converted exactly
    np.testing.assert_array_equal(x.astype(np.float32).astype(np.float64), x)


def test_tails_and_centre_have_the_normal_probabilities():
    # 4e6 variates: |z| > 4: p = 6.3e-5; |z| in (2, 3): 0.0428; |z| < 0.5: 0.383; (3, 4): 2.6e-3
    x = _draw(noise_seed(7, 1), 4_000_000)
    for lo, hi in ((4.0, np.inf), (2.0, 3.0), (0.0, 0.5), (3.0, 4.0)):
        p = 2 * (stats.norm.sf(lo) - stats.norm.sf(hi))
        k = int(((np.abs(x) > lo) & (np.abs(x) <= hi)).sum())
        sd = np.sqrt(x.size * p * (1 - p))
        assert abs(k - x.size * p) < 5 * sd, (lo, hi, k, x.size * p)
    assert np.abs(x).max() <= np.sqrt(2 * 32 * np.log(2)) * (1 + 2 * ULP1)


def test_stream_advances_three_words_per_six_normals_and_partial_groups():
    @numba.njit
    def advance(s, n):
        for _ in range(n):
            rng.next_u64(s)

    s = noise_seed(3, 2)
    n = 50_004
    t = s.copy()
    out = np.empty(n)
    fill_normals(t, out, n)
    ref = s.copy()
    advance(ref, n // 2)
    np.testing.assert_array_equal(t, ref)
    # a partial group draws its three words whole and keeps the first variates of the group
    part = np.empty(7)
    t = s.copy()
    fill_normals(t, part, 7)
    np.testing.assert_array_equal(part, out[:7])
    ref = s.copy()
    advance(ref, 6)
    np.testing.assert_array_equal(t, ref)


def test_a_group_is_the_cosines_then_the_sines_of_its_three_words():
    # Box-Muller by numpy's own log, sqrt, sin and cos on the same u and angle: agreement to float32
    s = noise_seed(11, 4)
    w = _words(s.copy(), 3000)
    x = np.empty(1998)                           # 333 groups: 999 words
    fill_normals(s.copy(), x, x.size)
    k = (w >> np.uint64(32)).astype(np.float64)
    u = (k + 1).astype(np.float32).astype(np.float64) / 2 ** 32
    theta = 2 * np.pi * ((w & LOW32) >> np.uint64(5)).astype(np.float64) / 2 ** 27
    r = np.sqrt(-2 * np.log(u))
    ref = np.stack([r * np.cos(theta), r * np.sin(theta)], 1)[:999]           # per word: (cos, sin)
    c, sn = _groups(x)
    np.testing.assert_allclose(c, ref[:, 0], rtol=0, atol=1e-6 * 6.7)
    np.testing.assert_allclose(sn, ref[:, 1], rtol=0, atol=1e-6 * 6.7)
