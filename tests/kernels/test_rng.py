"""The per-draw noise generator: reproducible, independent streams, standard normal statistics."""
import numpy as np
from scipy import stats

from crmsim.imu import noise_seed
from crmsim.kernels.rng import fill_normals


def _draw(seed_words, n):
    s = seed_words.copy()
    out = np.empty(n)
    fill_normals(s, out, n)
    return out


def test_same_seed_same_stream_and_different_seeds_differ():
    a = _draw(noise_seed(0, 3), 1000)
    b = _draw(noise_seed(0, 3), 1000)
    c = _draw(noise_seed(0, 4), 1000)
    d = _draw(noise_seed(1, 3), 1000)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c) and not np.allclose(a, d)


def test_normal_statistics():
    x = _draw(noise_seed(42, 0), 200_000)
    assert abs(x.mean()) < 5 * 1 / np.sqrt(x.size)
    assert abs(x.std() - 1) < 0.01
    # Kolmogorov-Smirnov against N(0,1) and no lag-1 correlation
    assert stats.kstest(x, "norm").pvalue > 1e-3
    assert abs(np.corrcoef(x[:-1], x[1:])[0, 1]) < 0.01


def test_ziggurat_layers_close():
    # every layer has area v, and the top cap [0, x_top] x [f(x_top), 1] too: the constants close the recursion
    from crmsim.kernels.rng import _ZF, _ZX, ZIGGURAT_LAYERS, ZIGGURAT_R, ZIGGURAT_V

    top = _ZX[ZIGGURAT_LAYERS - 1]
    assert abs(top * (1 - _ZF[ZIGGURAT_LAYERS - 1]) - ZIGGURAT_V) < 1e-11 * ZIGGURAT_V
    base = ZIGGURAT_R * np.exp(-0.5 * ZIGGURAT_R ** 2) + np.sqrt(np.pi / 2) * stats.norm.sf(ZIGGURAT_R) * 2
    assert abs(base - ZIGGURAT_V) < 1e-14
    assert _ZX[ZIGGURAT_LAYERS] == 0.0 and np.all(np.diff(_ZX[1:]) < 0)


def test_tail_and_wedge_paths_have_the_normal_probabilities():
    # 4e6 variates: beyond r = 4.039 (tail path only) p = 5.4e-5; |z| in (2, 3) p = 0.0428; |z| < 0.5
    from crmsim.kernels.rng import ZIGGURAT_R

    x = _draw(noise_seed(7, 1), 4_000_000)
    for lo, hi in ((ZIGGURAT_R, np.inf), (2.0, 3.0), (0.0, 0.5), (3.0, ZIGGURAT_R)):
        p = 2 * (stats.norm.sf(lo) - stats.norm.sf(hi))
        k = int(((np.abs(x) > lo) & (np.abs(x) <= hi)).sum())
        sd = np.sqrt(x.size * p * (1 - p))
        assert abs(k - x.size * p) < 5 * sd, (lo, hi, k, x.size * p)


def test_main_stream_advances_one_word_per_normal():
    # the property the lock-step lanes rely on: slow draws take their extra words from the auxiliary stream
    from crmsim.kernels.rng import next_u64
    import numba

    @numba.njit
    def advance(s, n):
        for _ in range(n):
            next_u64(s)

    s = noise_seed(3, 2)
    n = 50_000
    t = s.copy()
    out = np.empty(n)
    fill_normals(t, out, n)
    ref = s.copy()
    advance(ref, n)
    np.testing.assert_array_equal(t[:4], ref[:4])
    assert not np.array_equal(t[4:], s[4:])      # some draws did need the auxiliary stream
