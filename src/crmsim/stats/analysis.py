"""Every table of a runs table at once (:func:`analyse`)."""
from __future__ import annotations

import pandas as pd

from .bootstrap import MIN_RESAMPLES, bootstrap_medians
from .claims import verdicts
from .comparisons import friedman_tests, pairwise_vs_best
from .paired_tests import ALPHA
from .rate import rate_tests


def analyse(runs: pd.DataFrame, measures=None, *, alpha: float = ALPHA, n_resamples: int = MIN_RESAMPLES,
            seed: int = 0, min_rate_dps: float = 20.0, rate_K=None) -> dict[str, pd.DataFrame]:
    """All tables for a runs table: {'friedman', 'pairwise', 'bootstrap', 'rate', 'verdicts'} (DataFrames)."""
    return {
        "friedman": friedman_tests(runs, measures),
        "pairwise": pairwise_vs_best(runs, measures, alpha=alpha),
        "bootstrap": bootstrap_medians(runs, measures, n_resamples=n_resamples, seed=seed),
        "rate": rate_tests(runs, measures, K=rate_K, min_rate_dps=min_rate_dps, alpha=alpha),
        "verdicts": verdicts(runs, measures, alpha=alpha, rate_K=rate_K),
    }

