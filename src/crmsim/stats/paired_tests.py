"""The tests on arrays of paired values: Holm's adjustment, the Friedman test on (blocks, treatments)
and the two-sided Wilcoxon signed-rank test; the significance level every table uses."""
from __future__ import annotations

import numpy as np


#: Significance level of every test (two-sided).
ALPHA = 0.05


def holm(pvalues) -> np.ndarray:
    """Holm step-down adjusted p-values (same order as the input).

    The i-th smallest of m p-values is multiplied by (m - i + 1), a running maximum
    makes the sequence monotone, and values are clipped at 1.  NaN entries stay NaN
    and do not count in m.
    """
    p = np.asarray(pvalues, dtype=float)
    out = np.full(p.shape, np.nan)
    ok = np.isfinite(p)
    m = int(ok.sum())
    if m == 0:
        return out
    vals = p[ok]
    order = np.argsort(vals, kind="stable")
    scaled = vals[order] * (m - np.arange(m))
    adjusted = np.minimum(np.maximum.accumulate(scaled), 1.0)
    res = np.empty(m)
    res[order] = adjusted
    out[ok] = res
    return out


def friedman(matrix) -> tuple[float, float]:
    """Friedman chi-square test on a (blocks, treatments) array: (statistic, p-value).

    Ranks within each block (average ranks for ties), tie-corrected statistic,
    chi-square reference with (k - 1) degrees of freedom.  Works for k >= 2
    treatments; (NaN, NaN) with fewer than 2 blocks or 2 treatments, and
    (0, 1) when every block is all ties.
    """
    from scipy import stats as sps  # on first use: the DAG build imports this module
    x = np.asarray(matrix, dtype=float)
    if x.ndim != 2 or x.shape[0] < 2 or x.shape[1] < 2:
        return float("nan"), float("nan")
    n, k = x.shape
    ranks = sps.rankdata(x, axis=1)
    rank_sums = ranks.sum(axis=0)
    ties = 0.0
    for row in np.sort(x, axis=1):
        _, counts = np.unique(row, return_counts=True)
        ties += float(np.sum(counts ** 3 - counts))
    denominator = 1.0 - ties / (n * (k ** 3 - k))
    if denominator <= 0:
        return 0.0, 1.0
    statistic = (12.0 / (n * k * (k + 1)) * float(np.sum(rank_sums ** 2)) - 3.0 * n * (k + 1)) / denominator
    return float(statistic), float(sps.chi2.sf(statistic, k - 1))


def paired_wilcoxon(x, y) -> tuple[float, float]:
    """Two-sided Wilcoxon signed-rank test of x - y (paired arrays): (statistic, p-value).

    scipy's defaults (exact null distribution for small samples without zero
    differences, normal approximation otherwise).  Identical samples give (0, 1);
    fewer than one pair gives (NaN, NaN).
    """
    from scipy import stats as sps  # on first use: the DAG build imports this module
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.size < 1:
        return float("nan"), float("nan")
    d = x - y
    if not np.any(d != 0):
        return 0.0, 1.0
    res = sps.wilcoxon(x, y)
    return float(res.statistic), float(res.pvalue)

