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
