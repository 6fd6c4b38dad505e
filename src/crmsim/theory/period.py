"""Common modulation period of a rotation scheme (rates in rad/s, periods in s), overall and per error group."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from functools import reduce

import numpy as np

from ..errors import ConfigError
from ..imu import skew_installation
from .forcing import _PROBE_OFFDIAG, _PROBE_VEC, _rate, build_forcing


@dataclass(frozen=True)
class ModulationPeriod:
    """Common period T (s) of the rotation scheme, or None with a reason.

    ratio: (p, q) with K = p/q in lowest terms; per_term: fundamental period (s)
    of each error group's forcing, computed from its frequency set (a group
    with no oscillating component is given the common period T);
    component_periods_s: 2 pi/|nu| for nu in (w1, w2, w1 + w2, w1 - w2), None where nu = 0.
    """

    period_s: float | None
    reason: str
    ratio: tuple | None = None
    per_term: dict = field(default_factory=dict)
    component_periods_s: tuple = ()


_PERIOD_GROUPS = {
    "bias": (("gyro_bias", _PROBE_VEC), ("accel_bias", _PROBE_VEC)),
    "scale_factor": (("gyro_matrix", np.diag(_PROBE_VEC)), ("accel_matrix", np.diag(_PROBE_VEC))),
    "installation": (("gyro_matrix", skew_installation(_PROBE_VEC)), ("accel_matrix", skew_installation(_PROBE_VEC))),
    "nonorthogonality": (("gyro_matrix", _PROBE_OFFDIAG), ("accel_matrix", _PROBE_OFFDIAG)),
}


def modulation_period(omega_r1: float, omega_r2: float, max_denominator: int = 1000,
                      tol: float = 1e-9) -> ModulationPeriod:
    """T = 2 pi / gcd(|w1|, |w2|) = 2 pi q / |w1| for K = p/q in lowest terms (rates in rad/s).

    K is recognised as rational when Fraction(K).limit_denominator(max_denominator)
    reproduces it within tol*max(1, |K|).  Returns period_s = None (with a
    reason) when w1 = 0 or no such fraction exists (irrational K or q too large).
    """
    w1, w2 = _rate("omega_r1", omega_r1), _rate("omega_r2", omega_r2)
    if not isinstance(max_denominator, int) or max_denominator < 1:
        raise ConfigError("max_denominator", max_denominator, "an integer >= 1")
    comps = tuple(None if nu == 0.0 else 2.0 * math.pi / abs(nu) for nu in (w1, w2, w1 + w2, w1 - w2))
    if w1 == 0.0:
        why = ("no rotation (w1 = w2 = 0)" if w2 == 0.0 else
               "w1 = 0: K is undefined and the outer axis never turns (bias along X_S2 stays unmodulated)")
        return ModulationPeriod(None, why, None, {}, comps)
    k = w2 / w1
    frac = Fraction(k).limit_denominator(max_denominator)
    if abs(float(frac) - k) > tol * max(1.0, abs(k)):
        return ModulationPeriod(None, f"K = {k!r} is not a ratio p/q with q <= {max_denominator} "
                                      f"(within {tol:g}): no common period within the bound", None, {}, comps)
    p, q = frac.numerator, frac.denominator
    period = 2.0 * math.pi * q / abs(w1)
    # Per-term periods from the frequency sets: nu = (m q + n p) |w1|/q, so the term's
    # fundamental period is T / gcd of the integers |m q + n p| over its non-resonant labels.
    forcings = build_forcing(w1, w1 * p / q)
    per_term = {}
    for group, sources in _PERIOD_GROUPS.items():
        ints = []
        for source, probe in sources:
            forcing = forcings[source].map(lambda a, pr=probe: np.tensordot(a, pr, axes=pr.ndim))
            # Labels with the same integer frequency m q + n p are one oscillation: sum before pruning.
            by_freq: dict = {}
            for (m, n), c in forcing.terms.items():
                by_freq[m * q + n * p] = by_freq.get(m * q + n * p, 0.0) + c
            scale = max((float(np.max(np.abs(c))) for c in by_freq.values()), default=0.0)
            ints += [abs(f) for f, c in by_freq.items() if f and np.max(np.abs(c)) > 1e-12 * scale]
        g = reduce(math.gcd, ints, 0)
        per_term[group] = period / g if g else period
    reason = f"K = {p}/{q}: T = 2 pi q/|w1|"
    return ModulationPeriod(period, reason, (p, q), per_term, comps)
