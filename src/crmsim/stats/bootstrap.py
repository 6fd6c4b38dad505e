"""The paired bootstrap over draws: percentile intervals of each level's median and the probability
that a level has the lowest median, seeded per group."""
from __future__ import annotations

import zlib
from typing import Sequence

import numpy as np
import pandas as pd

from .blocks import GROUP_KEYS, paired_blocks
from .measures import _as_measure_list, measure_unit
from .tables import _frame


#: Smallest number of bootstrap resamples accepted.
MIN_RESAMPLES = 2000


def _group_generator(seed: int, key: dict) -> np.random.Generator:
    """A Generator that depends only on the seed and the group's key values (not on other groups)."""
    tag = zlib.crc32(repr(tuple((k, key[k]) for k in sorted(key))).encode())
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(tag,)))


def bootstrap_matrix(x: np.ndarray, n_resamples: int, rng: np.random.Generator) -> np.ndarray:
    """Medians of every column over paired resamples of the rows: (n_resamples, columns).

    Each resample draws n rows with replacement; the same rows serve every column.
    """
    x = np.asarray(x, dtype=float)
    n, k = x.shape
    out = np.empty((n_resamples, k))
    chunk = max(1, int(4_000_000 // max(1, n * k)))
    for start in range(0, n_resamples, chunk):
        stop = min(n_resamples, start + chunk)
        idx = rng.integers(0, n, size=(stop - start, n))
        out[start:stop] = np.median(x[idx], axis=1)
    return out


def argmin_probability(resampled_medians: np.ndarray) -> np.ndarray:
    """Fraction of resamples in which each column has the lowest median (ties share equally)."""
    r = np.asarray(resampled_medians, dtype=float)
    is_min = r == r.min(axis=1, keepdims=True)
    return (is_min / is_min.sum(axis=1, keepdims=True)).mean(axis=0)


def bootstrap_medians(runs: pd.DataFrame, measures=None, *, treatment: str = "K",
                      group_by: Sequence[str] = GROUP_KEYS, n_resamples: int = MIN_RESAMPLES,
                      confidence: float = 0.95, seed: int = 0, processes: int = 1) -> pd.DataFrame:
    """Paired bootstrap over draws: percentile CI of each level's median and P(level is best).

    Draw ids are resampled with replacement, the same resample for every level of
    a group; the generator is seeded from (seed, group key), so results do not
    depend on which other groups are present.  One row per level.
    Columns: <group_by...>, measure, unit, <treatment>, n_draws_used, median,
    ci_low, ci_high (measure unit), p_best (probability the level has the lowest
    median, 0..1; sums to 1 per group), n_resamples, confidence, seed.
    processes > 1: the groups are resampled side by side in forked processes
    (crmsim.process.forked_map); the table is the same.
    """
    from ..process import forked_map

    if int(n_resamples) < MIN_RESAMPLES:
        raise ValueError(f"n_resamples = {n_resamples}: at least {MIN_RESAMPLES} resamples")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence}: must be in (0, 1)")
    group_by = list(group_by)
    lo_q, hi_q = (1.0 - confidence) / 2.0, 1.0 - (1.0 - confidence) / 2.0
    blocks = [(m, b) for m in _as_measure_list(measures)
              for b in paired_blocks(runs, m, treatment=treatment, group_by=group_by)]

    def intervals(i):
        """(ci_low, ci_high, p_best) per level of the i-th block."""
        b = blocks[i][1]
        if b.n_draws_used < 1:
            nan = np.full(len(b.levels), np.nan)
            return nan, nan, nan
        res = bootstrap_matrix(b.table.to_numpy(dtype=float), int(n_resamples), _group_generator(seed, b.key))
        lo, hi = np.quantile(res, [lo_q, hi_q], axis=0)
        return lo, hi, argmin_probability(res)

    rows = []
    for (m, b), (lo, hi, pbest) in zip(blocks, forked_map(intervals, len(blocks), processes)):
        med = b.medians()
        for j, lv in enumerate(b.levels):
            rows.append({**b.key, "measure": m, "unit": measure_unit(m), treatment: float(lv),
                         "n_draws_used": b.n_draws_used, "median": float(med[j]), "ci_low": float(lo[j]),
                         "ci_high": float(hi[j]), "p_best": float(pbest[j]), "n_resamples": int(n_resamples),
                         "confidence": float(confidence), "seed": int(seed)})
    cols = group_by + ["measure", "unit", treatment, "n_draws_used", "median", "ci_low", "ci_high", "p_best",
                       "n_resamples", "confidence", "seed"]
    return _frame(rows, cols)
