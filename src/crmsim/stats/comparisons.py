"""The K comparison tables per group and measure: the Friedman test across the levels and the Wilcoxon
signed-rank test of every level against the best (Holm within the family)."""
from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from .blocks import GROUP_KEYS, PairedBlock, _block_counts, paired_blocks
from .measures import _as_measure_list, measure_unit
from .paired_tests import ALPHA, friedman, holm, paired_wilcoxon
from .tables import _fmt, _frame


def friedman_tests(runs: pd.DataFrame, measures=None, *, treatment: str = "K",
                   group_by: Sequence[str] = GROUP_KEYS) -> pd.DataFrame:
    """Friedman test across the treatment levels per group and measure (paired by draw).

    Columns: <group_by...>, measure, unit, treatment, levels (comma-separated),
    n_levels, n_draws_total, n_draws_used, n_draws_dropped_diverged,
    n_draws_dropped_incomplete, n_runs_diverged, statistic (chi-square),
    df (k - 1), p_value, kendall_w (statistic / (n (k - 1)), 0..1),
    best_<treatment>, best_median (measure unit).
    """
    group_by = list(group_by)
    rows = []
    for m in _as_measure_list(measures):
        for b in paired_blocks(runs, m, treatment=treatment, group_by=group_by):
            x = b.table.to_numpy(dtype=float)
            stat, p = friedman(x)
            k = len(b.levels)
            n = b.n_draws_used
            w = stat / (n * (k - 1)) if np.isfinite(stat) and n > 0 and k > 1 else float("nan")
            bi = b.best_index()
            rows.append({**b.key, "measure": m, "unit": measure_unit(m), "treatment": treatment,
                         "levels": ", ".join(_fmt(v) for v in b.levels), "n_levels": k, **_block_counts(b),
                         "statistic": stat, "df": k - 1, "p_value": p, "kendall_w": w,
                         f"best_{treatment}": float(b.levels[bi]) if bi is not None else float("nan"),
                         "best_median": float(b.medians()[bi]) if bi is not None else float("nan")})
    cols = group_by + ["measure", "unit", "treatment", "levels", "n_levels", "n_draws_total", "n_draws_used",
                       "n_draws_dropped_diverged", "n_draws_dropped_incomplete", "n_runs_diverged", "statistic",
                       "df", "p_value", "kendall_w", f"best_{treatment}", "best_median"]
    return _frame(rows, cols)


# =============================================================================== pairwise vs best


def _pairwise_block(b: PairedBlock, alpha: float) -> list[dict]:
    x = b.table.to_numpy(dtype=float)
    med = b.medians()
    bi = b.best_index()
    t = b.treatment
    rows = []
    for j, lv in enumerate(b.levels):
        row = {t: float(lv), f"best_{t}": float(b.levels[bi]) if bi is not None else float("nan"),
               "is_best": bi == j, "n_draws_used": b.n_draws_used, "n_runs": b.n_runs[lv],
               "n_runs_diverged": b.n_runs_diverged[lv], "median": float(med[j]),
               "median_best": float(med[bi]) if bi is not None else float("nan")}
        if bi is None:
            row.update(median_ratio_to_best=float("nan"), median_paired_difference=float("nan"),
                       statistic=float("nan"), p_value=float("nan"))
        else:
            row["median_ratio_to_best"] = float(med[j] / med[bi]) if med[bi] != 0 else float("nan")
            row["median_paired_difference"] = float(np.median(x[:, j] - x[:, bi]))
            if j == bi:
                row.update(statistic=float("nan"), p_value=float("nan"))
            else:
                row["statistic"], row["p_value"] = paired_wilcoxon(x[:, j], x[:, bi])
        rows.append(row)
    adjusted = holm([r["p_value"] for r in rows])
    for r, pa in zip(rows, adjusted):
        r["p_holm"] = float(pa)
        r["significant"] = bool(np.isfinite(pa) and pa < alpha)
    return rows


def pairwise_vs_best(runs: pd.DataFrame, measures=None, *, treatment: str = "K",
                     group_by: Sequence[str] = GROUP_KEYS, alpha: float = ALPHA) -> pd.DataFrame:
    """Wilcoxon signed-rank test of every level against the best level (lowest median), per group.

    Holm correction within each (group, measure) family.  One row per level.
    Columns: <group_by...>, measure, unit, <treatment>, best_<treatment>, is_best,
    n_draws_used, n_runs, n_runs_diverged, median, median_best (measure unit),
    median_ratio_to_best (dimensionless; 1 for the best), median_paired_difference
    (median over draws of value - best value, measure unit), statistic (Wilcoxon
    T), p_value, p_holm (NaN for the best itself), significant (p_holm < alpha).
    """
    group_by = list(group_by)
    rows = []
    for m in _as_measure_list(measures):
        for b in paired_blocks(runs, m, treatment=treatment, group_by=group_by):
            for r in _pairwise_block(b, alpha):
                rows.append({**b.key, "measure": m, "unit": measure_unit(m), **r})
    cols = group_by + ["measure", "unit", treatment, f"best_{treatment}", "is_best", "n_draws_used", "n_runs",
                       "n_runs_diverged", "median", "median_best", "median_ratio_to_best",
                       "median_paired_difference", "statistic", "p_value", "p_holm", "significant"]
    return _frame(rows, cols)

