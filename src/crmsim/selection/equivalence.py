"""Paired two one-sided tests (TOST, Schuirmann 1987) of ``|mean_j - mean_i| < delta`` with statsmodels'
``ttost_paired``: one pair (:func:`tost_paired`) or every pair of a set with a multiple-comparison
correction across the pairs (:func:`equivalence_test`, Holm 1979 by default)."""
from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from typing import Sequence

import numpy as np

from ..errors import ConfigError
from .inputs import _as_draws, _check_alpha, _check_delta_spec, resolve_delta


@dataclass(frozen=True)
class TostResult:
    """Paired TOST of |mean(y_j - y_i)| < delta: ``equivalent`` iff ``pvalue < alpha``."""

    i: int
    j: int
    diff: float
    pvalue: float
    delta: float
    alpha: float
    equivalent: bool


def _tost_p(d: np.ndarray, delta: float) -> float:
    from statsmodels.stats.weightstats import ttost_paired  # on first use: the DAG build imports this module
    if np.ptp(d) == 0.0:                     # no spread: the mean difference is exact
        return 0.0 if abs(float(d[0])) < delta else 1.0
    p = ttost_paired(d, np.zeros_like(d), -delta, delta)[0]
    return float(p)


def tost_paired(y, i: int, j: int, delta, alpha: float = 0.05) -> TostResult:
    """Paired TOST (Schuirmann 1987) that alternatives j and i are within +-delta.

    H0: |mu_j - mu_i| >= delta against H1: |mu_j - mu_i| < delta, on the paired
    differences y[:, j] - y[:, i], with statsmodels' ``ttost_paired``.  A relative
    margin uses the smaller of the two sample means as the best level.
    """
    Y = _as_draws(y)
    alpha = _check_alpha(alpha)
    spec = _check_delta_spec(delta)
    k = Y.shape[1]
    for f, v in (("i", i), ("j", j)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 <= v < k or i == j:
            raise ConfigError(f, v, f"two different column indices in [0, {k - 1}]")
    dl = resolve_delta(spec, min(Y[:, i].mean(), Y[:, j].mean()))
    d = Y[:, j] - Y[:, i]
    p = _tost_p(d, dl)
    return TostResult(int(i), int(j), float(d.mean()), p, dl, alpha, p < alpha)


@dataclass(frozen=True)
class EquivalenceResult:
    """All pairs among ``members`` tested by paired TOST, p-values corrected together.

    ``all_equivalent``: every pair rejected non-equivalence after the correction,
    i.e. every two members are within +-delta of each other.
    """

    members: tuple[int, ...]
    pairs: tuple[tuple[int, int], ...]
    diffs: tuple[float, ...]
    pvalues: tuple[float, ...]
    pvalues_adjusted: tuple[float, ...]
    equivalent: tuple[bool, ...]
    all_equivalent: bool
    delta: float
    alpha: float
    correction: str


def equivalence_test(y, members: Sequence[int] | None, delta, alpha: float = 0.05,
                     correction: str = "holm") -> EquivalenceResult:
    """Paired TOST of every pair in ``members`` (default: all columns), corrected.

    ``correction`` is a statsmodels ``multipletests`` method (default ``"holm"``,
    Holm 1979), applied to the TOST p-values of the m = s(s - 1)/2 pairs, so that the
    per-pair statements "i and j are within +-delta" hold together at familywise rate
    alpha.  ``"none"`` is also accepted: for the joint claim "all pairs are within
    +-delta" alone, the uncorrected tests are already a level-alpha intersection-union
    test (Berger 1982), so Holm is the conservative choice.  A relative margin uses the
    smallest sample mean among the members as the best level.
    """
    Y = _as_draws(y)
    alpha = _check_alpha(alpha)
    spec = _check_delta_spec(delta)
    k = Y.shape[1]
    mem = tuple(range(k)) if members is None else tuple(int(v) for v in members)
    if len(mem) < 2 or len(set(mem)) != len(mem) or not all(0 <= v < k for v in mem):
        raise ConfigError("members", members, f"at least 2 different column indices in [0, {k - 1}]")
    dl = resolve_delta(spec, float(Y[:, list(mem)].mean(axis=0).min()))
    pairs = tuple(combinations(sorted(mem), 2))
    diffs, ps = [], []
    for a, b in pairs:
        d = Y[:, b] - Y[:, a]
        diffs.append(float(d.mean()))
        ps.append(_tost_p(d, dl))
    if correction == "none" or len(ps) == 1:
        padj = list(ps)
        rej = [p < alpha for p in ps]
    else:
        from statsmodels.stats.multitest import multipletests  # on first use: the DAG build imports this module
        try:
            rej_a, padj_a, _, _ = multipletests(ps, alpha=alpha, method=correction)
        except ValueError:
            raise ConfigError("correction", correction,
                              "'none' or a statsmodels multipletests method, e.g. 'holm'") from None
        padj = [float(v) for v in padj_a]
        rej = [bool(v) for v in rej_a]
    return EquivalenceResult(mem, pairs, tuple(diffs), tuple(ps), tuple(padj), tuple(rej),
                             all(rej), dl, alpha, correction)

