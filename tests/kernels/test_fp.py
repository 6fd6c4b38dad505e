"""Bit casts and fused multiply-add (kernels.fp) against numpy's views and exact rational arithmetic."""
from fractions import Fraction

import numba
import numpy as np

from crmsim.kernels import fp


@numba.njit
def _bits(x):
    out_bits = np.empty(x.shape[0], dtype=np.uint64)
    back = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out_bits[i] = fp.f64_to_bits(x[i])
        back[i] = fp.bits_to_f64(out_bits[i])
    return out_bits, back


@numba.njit
def _fma(a, b, c):
    f = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        f[i] = fp.fma(a[i], b[i], c[i])
    return f


def test_bit_casts_are_numpys_views():
    x = np.array([0.0, -0.0, 1.0, -2.5, np.pi, 1e-310, np.inf, -np.inf, 2.0 ** 53])
    bits, back = _bits(x)
    np.testing.assert_array_equal(bits, x.view(np.uint64))
    np.testing.assert_array_equal(back.view(np.uint64), x.view(np.uint64))


def test_fma_rounds_once():
    # exact rational a * b + c, rounded once by float(Fraction), is the reference
    r = np.random.default_rng(1)
    a = r.uniform(-1, 1, 2000)
    b = r.uniform(-1, 1, 2000)
    c = -a * b + r.uniform(-1e-17, 1e-17, 2000)           # cancellation: a second rounding would show
    f = _fma(a, b, c)
    exact = np.array([float(Fraction(ai) * Fraction(bi) + Fraction(ci)) for ai, bi, ci in zip(a, b, c)])
    np.testing.assert_array_equal(f, exact)
    assert np.any(f != a * b + c)                           # the test can tell one rounding from two


@numba.njit
def _bits32(x):
    out_bits = np.empty(x.shape[0], dtype=np.uint32)
    back = np.empty(x.shape[0], dtype=np.float32)
    for i in range(x.shape[0]):
        out_bits[i] = fp.f32_to_bits(x[i])
        back[i] = fp.bits_to_f32(out_bits[i])
    return out_bits, back


@numba.njit
def _fma32(a, b, c):
    f = np.empty(a.shape[0], dtype=np.float32)
    for i in range(a.shape[0]):
        f[i] = fp.fma32(a[i], b[i], c[i])
    return f


def test_single_precision_bit_casts_are_numpys_views():
    x = np.array([0.0, -0.0, 1.0, -2.5, np.pi, 1e-40, np.inf, -np.inf, 2.0 ** 24], dtype=np.float32)
    bits, back = _bits32(x)
    np.testing.assert_array_equal(bits, x.view(np.uint32))
    np.testing.assert_array_equal(back.view(np.uint32), x.view(np.uint32))


def test_single_precision_fma_rounds_once():
    # the exact a * b + c as a Fraction, rounded once to the nearest float32 (_round_to_f32) is the reference
    r = np.random.default_rng(4)
    a = r.uniform(-1, 1, 2000).astype(np.float32)
    b = r.uniform(-1, 1, 2000).astype(np.float32)
    c = (-(a.astype(np.float64) * b) + r.uniform(-1e-8, 1e-8, 2000)).astype(np.float32)
    f = _fma32(a, b, c)
    exact = [Fraction(float(ai)) * Fraction(float(bi)) + Fraction(float(ci)) for ai, bi, ci in zip(a, b, c)]
    ref = np.array([_round_to_f32(e) for e in exact], dtype=np.float32)
    np.testing.assert_array_equal(f, ref)
    assert np.any(f != (a * b + c))                         # the test can tell one rounding from two


def _round_to_f32(q):
    """The float32 nearest to the rational q (ties to even), by exact comparison of the two neighbours."""
    x = np.float32(float(q))                                # within one float32 step of q
    lo, hi = (np.nextafter(x, np.float32(-np.inf)), x) if Fraction(float(x)) > q else (x, np.nextafter(x, np.float32(np.inf)))
    d_lo, d_hi = q - Fraction(float(lo)), Fraction(float(hi)) - q
    if d_lo != d_hi:
        return lo if d_lo < d_hi else hi
    return lo if (lo.view(np.uint32) & 1) == 0 else hi
