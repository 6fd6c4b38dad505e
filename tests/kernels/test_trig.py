"""kernels.trig: the arithmetic sine and cosine against mpmath, and the row functions' choice of method."""
import math

import mpmath
import numpy as np
import pytest

from crmsim.kernels import trig
from crmsim.kernels.rotation import ROT_SERIES_MAX

mpmath.mp.dps = 40


def _rows(x, fn=trig.sincos_rows, use_libm=False):
    """Run a row function on the 1-D array x as one row of a flat buffer; returns (sin, cos)."""
    m = x.size
    buf = np.zeros(3 * m)
    buf[:m] = x
    if fn is trig.sincos_rows:
        fn(buf, 0, m, 2 * m, 1, m, m, use_libm)
    else:
        fn(buf, 0, m, 2 * m, 1, m, m)
    return buf[m:2 * m].copy(), buf[2 * m:].copy()


def _worst_ulp(x, got_s, got_c):
    worst = 0.0
    for xi, si, ci in zip(x, got_s, got_c):
        xm = mpmath.mpf(float(xi))
        for got, ref in ((si, mpmath.sin(xm)), (ci, mpmath.cos(xm))):
            worst = max(worst, float(abs(mpmath.mpf(float(got)) - ref)) / math.ulp(abs(float(ref))))
    return worst


@pytest.mark.parametrize("lo, hi", [(-math.pi / 4, math.pi / 4), (-10.0, 10.0), (-1e4, 1e4),
                                    (-trig.SINCOS_MAX_ARG, trig.SINCOS_MAX_ARG)])
def test_sincos_within_three_quarters_of_an_ulp_of_mpmath(lo, hi):
    x = np.random.default_rng(7).uniform(lo, hi, 2000)
    s, c = _rows(x)
    assert _worst_ulp(x, s, c) <= 0.75


def test_sincos_near_multiples_of_half_pi_keeps_relative_accuracy():
    """Where the reduced argument is tiny the three-part pi/2 must carry it: relative, not absolute, error
    (the rounding of the reduction's correction term then counts, hence 1.1 and not 0.75 ulp)."""
    k = np.arange(1, 2001)
    x = k * (math.pi / 2) * (1.0 + np.random.default_rng(8).uniform(-1e-15, 1e-15, k.size))
    s, c = _rows(x)
    assert _worst_ulp(x, s, c) <= 1.1


def test_sincos_quadrants_and_signs():
    x = np.array([0.0, math.pi / 2, math.pi, 1.5 * math.pi, -math.pi / 2, 2 * math.pi, 0.3, -0.3, 2.0, -2.0])
    s, c = _rows(x)
    assert s[0] == 0.0 and c[0] == 1.0
    np.testing.assert_allclose(s, np.sin(x), rtol=0, atol=4e-16)
    np.testing.assert_allclose(c, np.cos(x), rtol=0, atol=4e-16)
    assert np.array_equal(np.sign(s[6:]), np.sign(np.sin(x[6:])))
    assert np.array_equal(np.sign(c[6:]), np.sign(np.cos(x[6:])))


def test_sincos_rows_leave_what_they_cannot_reduce_to_libm():
    x = np.linspace(-3.0, 3.0, 17)
    for odd in (2.0 * trig.SINCOS_MAX_ARG, math.inf, math.nan):
        y = x.copy()
        y[5] = odd
        s, c = _rows(y)
        ok = np.arange(y.size) != 5
        assert np.array_equal(s[ok], np.array([math.sin(v) for v in y[ok]]))
        assert np.array_equal(c[ok], np.array([math.cos(v) for v in y[ok]]))
        assert math.isnan(s[5]) == (not math.isfinite(odd))
    s, c = _rows(x, use_libm=True)
    assert np.array_equal(s, np.array([math.sin(v) for v in x]))
    assert np.array_equal(c, np.array([math.cos(v) for v in x]))


def test_small_sincos_rows_series_below_the_threshold_libm_above():
    rng = np.random.default_rng(9)
    small = rng.uniform(-ROT_SERIES_MAX, ROT_SERIES_MAX, 500) * 0.999
    s, c = _rows(small, fn=trig.small_sincos_rows)
    assert _worst_ulp(small, s, c) <= 1.0
    mixed = np.concatenate([small[:50], [0.06, -0.5, 3.0]])
    s, c = _rows(mixed, fn=trig.small_sincos_rows)
    big = np.abs(mixed) >= ROT_SERIES_MAX
    assert np.array_equal(s[big], np.array([math.sin(v) for v in mixed[big]]))
    assert np.array_equal(c[big], np.array([math.cos(v) for v in mixed[big]]))
    assert _worst_ulp(mixed[~big], s[~big], c[~big]) <= 1.0


def test_rows_leave_other_columns_and_rows_alone():
    """Only rows [0, rows) and columns [0, m) of the strided layout are written."""
    stride, m = 8, 5
    buf = np.full(3 * 2 * stride, -7.0)
    buf[:2 * stride] = 0.25
    trig.sincos_rows(buf, 0, 2 * stride, 4 * stride, 2, m, stride, False)
    sines = buf[2 * stride:4 * stride].reshape(2, stride)
    np.testing.assert_allclose(sines[:, :m], math.sin(0.25), rtol=3e-16, atol=0)
    assert np.all(sines[:, m:] == -7.0)
