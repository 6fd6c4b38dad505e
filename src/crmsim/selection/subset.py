"""Single-stage subset screening after Nelson, Swann, Goldsman & Song (2001, Operations Research 49(6)),
CRN form: pairwise difference variances and a Bonferroni t quantile; with ``delta = 0`` the subset contains
the best with probability >= 1 - alpha in every configuration of the means."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .inputs import _as_draws, _check_alpha, _check_delta_spec
from .paired import _difference_variances, _margins


@dataclass(frozen=True)
class SubsetResult:
    """Subset from :func:`subset_select`: ``subset`` contains the best w.p. >= 1 - alpha."""

    subset: tuple[int, ...]
    n_draws: int
    means: tuple[float, ...]
    t_quantile: float
    delta: float
    alpha: float


def _subset_core(Y: np.ndarray, alpha: float, delta):
    from scipy import stats as sps  # on first use: the DAG build imports this module
    R, n, k = Y.shape
    m = Y.mean(axis=1)
    dl = _margins(delta, m)
    S2 = _difference_variances(Y, m)
    t = float(sps.t.ppf(1.0 - alpha / (k - 1), n - 1))
    W = np.maximum(t * np.sqrt(S2 / n) - dl[:, None, None], 0.0)
    keep = (m[:, :, None] <= m[:, None, :] + W).all(axis=2)
    return keep, m, t, dl


def subset_batch(y, alpha: float = 0.05, delta=0.0) -> np.ndarray:
    """:func:`subset_select` on ``y[repetition, draw, alternative]``: boolean mask (R, k)."""
    Y = _as_draws(y, ndim=3)
    alpha = _check_alpha(alpha)
    delta = _check_delta_spec(delta, allow_zero=True)
    return _subset_core(Y, alpha, delta)[0]


def subset_select(y, alpha: float = 0.05, delta=0.0) -> SubsetResult:
    """Screening subset of ``y[draw, alternative]`` that contains the best (smallest mean).

    After Nelson, Swann, Goldsman & Song (2001), CRN form: with n draws, sample means
    m_i, S^2_il the sample variance of the paired differences y_i - y_l, and
    t = t(1 - alpha/(k - 1), n - 1) (Bonferroni), keep i iff for every l != i
    m_i <= m_l + max(0, t S_il / sqrt(n) - delta).

    ``delta = 0`` (default): P(best in subset) >= 1 - alpha whatever the means and the
    correlation of the columns (normal rows).  ``delta > 0`` shrinks the subset; the
    guarantee then needs the best to be at least ``delta`` better than every other.
    A fixed-sample procedure: call it once at the planned number of draws.
    """
    Y = _as_draws(y)
    alpha = _check_alpha(alpha)
    delta = _check_delta_spec(delta, allow_zero=True)
    keep, m, t, dl = _subset_core(Y[None], alpha, delta)
    return SubsetResult(tuple(int(i) for i in np.flatnonzero(keep[0])), Y.shape[0],
                        tuple(float(v) for v in m[0]), t, float(dl[0]), alpha)

