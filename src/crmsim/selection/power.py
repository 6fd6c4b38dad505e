"""Paired t sample sizes (statsmodels ``TTestPower``): how many draws would detect a difference
(:func:`draws_to_detect`), show equivalence within +-delta (:func:`draws_to_show_equivalence`) or settle
the comparison either way (:func:`draws_to_decide`)."""
from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from .inputs import _check_alpha, _check_delta_spec


#: Largest sample size the power helpers search before answering "infinite".
_N_SEARCH_MAX = 10**8


def _check_power(power) -> float:
    if not (isinstance(power, (int, float, np.floating)) and 0.0 < float(power) < 1.0):
        raise ConfigError("power", power, "a number in (0, 1)")
    return float(power)


def _check_sd(sd) -> float:
    if not (isinstance(sd, (int, float, np.floating)) and math.isfinite(sd) and sd >= 0):
        raise ConfigError("sd_diff", sd, "a finite number >= 0")
    return float(sd)


def _one_sided_power(effect: float, n: int, alpha: float) -> float:
    from statsmodels.stats.power import TTestPower  # on first use: the DAG build imports this module
    if effect <= 0:
        return 0.0
    return float(TTestPower().power(effect_size=effect, nobs=n, alpha=alpha, alternative="larger"))


def _smallest_n(power_of_n, target: float) -> float:
    """Smallest integer n >= 2 with power_of_n(n) >= target (power increasing in n)."""
    if power_of_n(2) >= target:
        return 2
    lo, hi = 2, 4
    while power_of_n(hi) < target:
        lo, hi = hi, hi * 2
        if hi > _N_SEARCH_MAX:
            return math.inf
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if power_of_n(mid) >= target:
            hi = mid
        else:
            lo = mid
    return hi


def draws_to_detect(diff: float, sd_diff: float, alpha: float = 0.05, power: float = 0.8) -> float:
    """Paired draws for a one-sided paired t test at ``alpha`` to detect a mean
    difference ``|diff|`` with probability ``power`` (statsmodels ``TTestPower``).

    ``sd_diff`` is the standard deviation of the paired differences.  Returns an
    integer >= 2, or ``math.inf`` when ``diff`` is 0.
    """
    alpha, power, sd = _check_alpha(alpha), _check_power(power), _check_sd(sd_diff)
    diff = abs(float(diff))
    if diff == 0:
        return math.inf
    if sd == 0:
        return 2
    es = diff / sd
    return _smallest_n(lambda n: _one_sided_power(es, n, alpha), power)


def draws_to_show_equivalence(diff: float, sd_diff: float, delta: float, alpha: float = 0.05,
                              power: float = 0.8) -> float:
    """Paired draws for the TOST at ``alpha`` to show ``|mean difference| < delta`` with
    probability ``power`` when the true difference is ``diff`` (|diff| < delta).

    Uses the lower bound P(both one-sided tests reject) >= p_low + p_upp - 1, each a
    one-sided paired t power (statsmodels ``TTestPower``) for the distances
    delta + diff and delta - diff, so the number is on the safe side.  Returns
    ``math.inf`` when |diff| >= delta.
    """
    alpha, power, sd = _check_alpha(alpha), _check_power(power), _check_sd(sd_diff)
    delta = float(_check_delta_spec(delta))
    diff = abs(float(diff))
    if diff >= delta:
        return math.inf
    if sd == 0:
        return 2
    lo_es, hi_es = (delta + diff) / sd, (delta - diff) / sd
    return _smallest_n(lambda n: _one_sided_power(lo_es, n, alpha)
                       + _one_sided_power(hi_es, n, alpha) - 1.0, power)


def draws_to_decide(diff: float, sd_diff: float, delta: float, alpha: float = 0.05,
                    power: float = 0.8) -> float:
    """Draws that settle a paired comparison either way: the fewer of
    :func:`draws_to_detect` (a real difference) and :func:`draws_to_show_equivalence`
    (within +-delta), for the planning difference ``diff``."""
    return min(draws_to_detect(diff, sd_diff, alpha, power),
               draws_to_show_equivalence(diff, sd_diff, delta, alpha, power))

