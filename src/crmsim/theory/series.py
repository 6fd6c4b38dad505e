"""Trigonometric polynomials and series in t: the exact algebra of the first-order theory.

:class:`TrigPoly` holds a signal by integer frequency labels (m, n) of ``m omega_r1 + n omega_r2``
(rates in rad/s); :func:`is_resonant` decides when a label's frequency vanishes; :class:`Series`
holds ``x(t) = sum_k a_k t^k + periodic(t)`` (t in s), closed under integration.  Coefficients carry
the units of the quantity.  The model, frames and vocabulary are described in :mod:`crmsim.theory`.
"""
from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

#: Default relative resonance tolerance: K within tol*max(1, |K|) of a resonance is resonant.
RESONANCE_TOL = 1e-6

Key = tuple  # (m, n): frequency m*omega_r1 + n*omega_r2


def skew(v) -> np.ndarray:
    """Cross-product matrix [v x] (so that skew(v) @ w = v x w)."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


# =============================================================================== trig polynomials


class TrigPoly:
    """Array-valued trigonometric polynomial in th1 = omega_r1 t and th2 = omega_r2 t.

    ``value(t) = Re sum_(m,n) coef[(m,n)] * exp(i (m th1 + n th2))``.  The
    coefficients are complex arrays of a common shape; real signals carry
    conjugate pairs, so the real part is exact.  Frequency labels stay integers,
    which makes resonances a property of the labels plus the numerical rates.
    """

    __slots__ = ("terms", "shape")

    def __init__(self, terms: Mapping[Key, np.ndarray], shape: tuple):
        self.shape = tuple(shape)
        self.terms = {k: np.asarray(v, dtype=complex).reshape(self.shape) for k, v in terms.items()}

    # --- builders
    @classmethod
    def constant(cls, value) -> "TrigPoly":
        value = np.asarray(value, dtype=complex)
        return cls({(0, 0): value}, value.shape)

    @classmethod
    def cos(cls, m: int, n: int) -> "TrigPoly":
        """cos(m th1 + n th2) as a scalar TrigPoly."""
        if (m, n) == (0, 0):
            return cls.constant(1.0)
        return cls({(m, n): 0.5, (-m, -n): 0.5}, ())

    @classmethod
    def sin(cls, m: int, n: int) -> "TrigPoly":
        """sin(m th1 + n th2) as a scalar TrigPoly."""
        if (m, n) == (0, 0):
            return cls.constant(0.0)
        return cls({(m, n): -0.5j, (-m, -n): 0.5j}, ())

    @classmethod
    def stack(cls, items: Sequence["TrigPoly"]) -> "TrigPoly":
        """Stack scalar (or equal-shape) TrigPolys along a new leading axis."""
        shape = items[0].shape
        keys = set().union(*(p.terms for p in items))
        zero = np.zeros(shape, dtype=complex)
        return cls({k: np.stack([p.terms.get(k, zero) for p in items]) for k in keys},
                   (len(items),) + shape)

    # --- algebra
    def __add__(self, other: "TrigPoly") -> "TrigPoly":
        out = dict(self.terms)
        for k, v in other.terms.items():
            out[k] = out[k] + v if k in out else v
        return TrigPoly(out, np.broadcast_shapes(self.shape, other.shape))

    def __neg__(self) -> "TrigPoly":
        return TrigPoly({k: -v for k, v in self.terms.items()}, self.shape)

    def __sub__(self, other: "TrigPoly") -> "TrigPoly":
        return self + (-other)

    def scale(self, factor) -> "TrigPoly":
        return TrigPoly({k: v * factor for k, v in self.terms.items()}, self.shape)

    def map(self, fn) -> "TrigPoly":
        """Apply a linear map to every coefficient (indexing, einsum with a constant, ...)."""
        terms = {k: fn(v) for k, v in self.terms.items()}
        shape = next(iter(terms.values())).shape if terms else fn(np.zeros(self.shape)).shape
        return TrigPoly(terms, shape)

    def __getitem__(self, index) -> "TrigPoly":
        return self.map(lambda v: v[index])

    @staticmethod
    def einsum(subscripts: str, *polys: "TrigPoly") -> "TrigPoly":
        """Product of TrigPolys combined with np.einsum; frequency labels add."""
        # label -> list of coefficient tuples (one coefficient per factor multiplied so far)
        terms = {(0, 0): [()]}
        for p in polys:
            new = {}
            for k0, tuples in terms.items():
                for k1, c in p.terms.items():
                    new.setdefault((k0[0] + k1[0], k0[1] + k1[1]), []).extend(cs + (c,) for cs in tuples)
            terms = new
        out = {}
        for k, coef_lists in terms.items():
            out[k] = sum(np.einsum(subscripts, *cs) for cs in coef_lists)
        shape = next(iter(out.values())).shape
        return TrigPoly(out, shape)

    def prune(self, rtol: float = 1e-14) -> "TrigPoly":
        """Drop coefficients that are zero to round-off (keeps frequency sets honest)."""
        scale = max((float(np.max(np.abs(v))) for v in self.terms.values()), default=0.0)
        keep = {k: v for k, v in self.terms.items() if np.max(np.abs(v), initial=0.0) > rtol * scale}
        return TrigPoly(keep or {(0, 0): np.zeros(self.shape)}, self.shape)

    def frequencies(self, rtol: float = 1e-12) -> list:
        """Labels (m, n) with a coefficient that is not zero to round-off."""
        return sorted(self.prune(rtol).terms)

    def evaluate(self, t, omega_r1: float, omega_r2: float) -> np.ndarray:
        """Real value at time(s) t (s): shape t.shape + self.shape."""
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape + self.shape, dtype=complex)
        for (m, n), c in self.terms.items():
            out += np.multiply.outer(np.exp(1j * (m * omega_r1 + n * omega_r2) * t), c)
        return out.real


# =============================================================================== resonance rule


def _relative_offset(key: Key, omega_r1: float, omega_r2: float) -> float:
    """|m w1 + n w2| relative to its resonance scale.

    For n != 0 this is |K - K_res| / max(1, |K|) with K_res = -m/n; for n = 0 it
    is the same measure for the 'K = infinity' resonance (w1 = 0).  Returns 0
    for the (0, 0) label and inf when nothing rotates but the label is not DC.
    """
    m, n = key
    if m == 0 and n == 0:
        return 0.0
    scale = max(abs(omega_r1), abs(omega_r2)) * (abs(n) if n else abs(m))
    nu = abs(m * omega_r1 + n * omega_r2)
    if scale == 0.0:
        return 0.0  # nothing rotates: every term is constant
    return nu / scale


def is_resonant(key: Key, omega_r1: float, omega_r2: float, tol: float = RESONANCE_TOL) -> bool:
    """True if frequency m*omega_r1 + n*omega_r2 is zero within the relative tolerance."""
    return _relative_offset(key, omega_r1, omega_r2) <= tol


# =============================================================================== series


def _iterated_exponential(nu: float, depth: int, t: np.ndarray) -> np.ndarray:
    """E_d(nu, t): the d-fold integral from 0 of exp(i nu s), evaluated without cancellation.

    E_0 = exp(i nu t), E_d = (exp(z) - sum_{j<d} z^j/j!)/(i nu)^d with z = i nu t.
    For |z| < 1 the power series t^d sum_j z^j/(j+d)! is used, so that a slow
    (near-resonant) frequency keeps full precision; E_d -> t^d/d! as nu -> 0.
    """
    t = np.asarray(t, dtype=float)
    z = 1j * nu * t
    if depth == 0:
        return np.exp(z)
    small = np.abs(z) < 1.0
    out = np.empty(t.shape, dtype=complex)
    if np.any(small):
        zs = z[small]
        acc = np.zeros(zs.shape, dtype=complex)
        term = np.full(zs.shape, 1.0 / math.factorial(depth), dtype=complex)
        for j in range(1, 30):  # |z| < 1: 30 terms reach round-off for depth <= 3
            acc += term
            term = term * zs / (j + depth)
        out[small] = acc * t[small] ** depth
    if np.any(~small):
        zl = z[~small]
        head = sum(zl ** j / math.factorial(j) for j in range(depth))
        out[~small] = (np.exp(zl) - head) / (1j * nu) ** depth
    return out


class Series:
    """x(t) = sum_k a_k t^k + Re sum_(label, d) c * E_d(nu_label, t), array-valued (leading axis ENU).

    ``poly`` holds the polynomial coming from resonant (constant) forcing terms;
    ``osc`` maps (frequency label (m, n), integration depth d) to a coefficient,
    where E_d is the d-fold integral of exp(i nu t) from 0 (see
    :func:`_iterated_exponential`).  Integration only shifts depths, so nothing is
    divided until a value or a trend is asked for, and every label in ``osc`` is
    non-resonant (nu != 0 beyond the tolerance).  Units follow the quantity.
    """

    __slots__ = ("poly", "osc", "shape", "omega_r1", "omega_r2", "_trend")

    def __init__(self, poly: list, osc: Mapping, shape: tuple, omega_r1: float, omega_r2: float):
        self.shape = tuple(shape)
        self.poly = [np.asarray(a, dtype=complex).reshape(self.shape) for a in poly] or [np.zeros(self.shape, complex)]
        self.osc = {k: np.asarray(v, dtype=complex).reshape(self.shape) for k, v in osc.items()}
        self.omega_r1 = omega_r1
        self.omega_r2 = omega_r2
        self._trend = None

    @classmethod
    def from_forcing(cls, forcing: TrigPoly, omega_r1: float, omega_r2: float,
                     tol: float = RESONANCE_TOL) -> "Series":
        """Split a TrigPoly into its resonant (constant, secular on integration) and oscillating parts."""
        mean = np.zeros(forcing.shape, dtype=complex)
        osc = {}
        for k, c in forcing.terms.items():
            if is_resonant(k, omega_r1, omega_r2, tol):
                # A near-resonant term is treated as constant: exp(i nu t) ~ 1 for |nu| t << 1.
                mean = mean + c
            else:
                osc[(k, 0)] = c
        return cls([mean], osc, forcing.shape, omega_r1, omega_r2)

    def _nu(self, label: Key) -> float:
        return label[0] * self.omega_r1 + label[1] * self.omega_r2

    def integrate(self) -> "Series":
        """Integral from 0 to t (zero initial value)."""
        poly = [np.zeros(self.shape, complex)] + [a / (k + 1) for k, a in enumerate(self.poly)]
        osc = {(label, d + 1): c for (label, d), c in self.osc.items()}
        return Series(poly, osc, self.shape, self.omega_r1, self.omega_r2)

    def map(self, fn) -> "Series":
        """Apply a linear map to every coefficient."""
        poly = [fn(a) for a in self.poly]
        osc = {k: fn(v) for k, v in self.osc.items()}
        return Series(poly, osc, poly[0].shape, self.omega_r1, self.omega_r2)

    def cross_left(self, vector) -> "Series":
        """vector x (this), acting on the leading (ENU) axis."""
        s = skew(vector)
        return self.map(lambda a: np.tensordot(s, a, axes=(1, 0)))

    def __add__(self, other: "Series") -> "Series":
        shape = np.broadcast_shapes(self.shape, other.shape)
        n = max(len(self.poly), len(other.poly))
        zero = np.zeros(shape, dtype=complex)
        poly = [(self.poly[k] if k < len(self.poly) else zero) + (other.poly[k] if k < len(other.poly) else zero)
                for k in range(n)]
        osc = dict(self.osc)
        for k, v in other.osc.items():
            osc[k] = osc[k] + v if k in osc else v
        return Series(poly, osc, shape, self.omega_r1, self.omega_r2)

    def __neg__(self) -> "Series":
        return self.map(lambda a: -a)

    # --- trend decomposition
    def trend_coefficients(self) -> list:
        """Complex polynomial coefficients [a_0, a_1, ...] of the trend (secular + constant part).

        E_d(nu, t) = exp(i nu t)/(i nu)^d - sum_{j<d} t^j (i nu)^(j-d)/j!: the sum is
        the term's contribution to the trend, the first part is purely periodic.
        """
        if self._trend is None:
            depth = max([d for (_, d) in self.osc] + [0])
            n = max(len(self.poly), depth)
            coef = [np.zeros(self.shape, complex) for _ in range(n)]
            for k, a in enumerate(self.poly):
                coef[k] = coef[k] + a
            for (label, d), c in self.osc.items():
                inu = 1j * self._nu(label)
                for j in range(d):
                    coef[j] = coef[j] - c * inu ** (j - d) / math.factorial(j)
            self._trend = coef
        return self._trend

    def coefficients(self) -> list:
        """Real polynomial coefficients [a_0, a_1, ...] of the trend."""
        return [a.real.copy() for a in self.trend_coefficients()]

    def coefficient(self, k: int) -> np.ndarray:
        coef = self.trend_coefficients()
        return coef[k].real.copy() if k < len(coef) else np.zeros(self.shape)

    def _poly_eval(self, t, weights) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape + self.shape)
        for k, a in enumerate(self.trend_coefficients()):
            w = weights(k, t)
            if w is not None:
                out += np.multiply.outer(w, a.real)
        return out

    def trend(self, t) -> np.ndarray:
        """Secular + constant part at t (s)."""
        return self._poly_eval(t, lambda k, t: t ** k)

    def secular(self, t) -> np.ndarray:
        """Secular part only (powers t^k, k >= 1): the exact value at whole periods t = nT."""
        return self._poly_eval(t, lambda k, t: t ** k if k else None)

    def trend_mean(self, t) -> np.ndarray:
        """Mean of the trend over [0, t]; the exact time average when t is a whole number of periods."""
        return self._poly_eval(t, lambda k, t: t ** k / (k + 1))

    def at(self, t) -> np.ndarray:
        """Exact first-order value at t (s)."""
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape + self.shape, dtype=complex)
        for k, a in enumerate(self.poly):
            out += np.multiply.outer(t ** k, a)
        for (label, d), c in self.osc.items():
            out += np.multiply.outer(_iterated_exponential(self._nu(label), d, t), c)
        return out.real

    def exact_mean(self, t: float) -> np.ndarray:
        """Exact time average of the first-order value over [0, t] (t > 0)."""
        return self.integrate().at(t) / t

    def slowest_period(self) -> float:
        """Longest period 2 pi/|nu| among the oscillating terms (s); 0 when there are none."""
        nus = [abs(self._nu(label)) for (label, _) in self.osc]
        return 2.0 * math.pi / min(nus) if nus else 0.0

    def growth_order(self, rtol: float = 1e-9) -> int:
        """Highest power of t with a non-negligible trend coefficient (relative to all coefficients)."""
        mags = [float(np.max(np.abs(a.real), initial=0.0)) for a in self.trend_coefficients()]
        scale = max(mags + [0.0])
        order = 0
        for k, mag in enumerate(mags):
            if k > 0 and mag > rtol * scale:
                order = k
        return order


def _zero_series(shape, omega_r1, omega_r2) -> Series:
    return Series([np.zeros(shape)], {}, shape, omega_r1, omega_r2)
