"""The same-K rate study: whether omega_r1 matters above a rate (Friedman across the rates and the
ratio of the largest to the smallest median)."""
from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from .blocks import RATE_GROUP_KEYS, _block_counts, comparison_rows, paired_blocks
from .measures import _as_measure_list, measure_unit
from .paired_tests import ALPHA, friedman
from .tables import _fmt, _fmt_p, _frame


def rate_tests(runs: pd.DataFrame, measures=None, *, K=None, min_rate_dps: float = 20.0,
               max_ratio: float = 1.25, alpha: float = ALPHA,
               group_by: Sequence[str] = RATE_GROUP_KEYS) -> pd.DataFrame:
    """Same-K study: does omega_r1 matter above ``min_rate_dps`` (deg/s)?

    Per (trajectory, imu_model, K) and measure, over the omega_r1_dps levels
    >= min_rate_dps (paired by draw): Friedman test across the rates and the ratio
    of the largest to the smallest median.  Verdict 'yes' (the rate hardly matters)
    if p >= alpha or ratio <= max_ratio, 'no' otherwise, 'n/a' with fewer than 2
    rates or 2 draws.  K: None for every K with several rates, or a number / list.
    Columns: <group_by...>, measure, unit, min_rate_dps, rates_dps (comma-separated),
    n_rates, n_draws_total, n_draws_used, n_draws_dropped_diverged,
    n_draws_dropped_incomplete, n_runs_diverged, statistic, p_value, median_min,
    median_max (measure unit), rate_at_min_dps, rate_at_max_dps, ratio_max_to_min,
    verdict, reason.
    """
    group_by = list(group_by)
    df = comparison_rows(runs)
    rates = df["omega_r1_dps"].astype(float)
    df = df.loc[(rates >= min_rate_dps).to_numpy()]
    if K is not None:
        ks = np.atleast_1d(np.asarray(K, dtype=float))
        kcol = df["K"].astype(float).to_numpy()
        df = df.loc[np.any(np.isclose(kcol[:, None], ks[None, :]), axis=1)]
    rows = []
    for m in _as_measure_list(measures):
        unit = measure_unit(m)
        for b in paired_blocks(df, m, treatment="omega_r1_dps", group_by=group_by):
            med = b.medians()
            n_rates = len(b.levels)
            stat, p = friedman(b.table.to_numpy(dtype=float)) if n_rates >= 2 else (float("nan"), float("nan"))
            if b.n_draws_used >= 1:
                i_lo, i_hi = int(np.argmin(med)), int(np.argmax(med))
                lo, hi = float(med[i_lo]), float(med[i_hi])
                ratio = hi / lo if lo > 0 else float("inf") if hi > 0 else 1.0
                r_lo, r_hi = float(b.levels[i_lo]), float(b.levels[i_hi])
            else:
                lo = hi = ratio = r_lo = r_hi = float("nan")
            rates_txt = ", ".join(_fmt(v) for v in b.levels)
            if n_rates < 2:
                verdict = "n/a"
                reason = f"only one rate >= {_fmt(min_rate_dps)} deg/s tested ({rates_txt} deg/s)"
            elif b.n_draws_used < 2:
                verdict = "n/a"
                reason = f"{b.n_draws_used} complete draw(s) across the rates {rates_txt} deg/s"
            else:
                numbers = (f"Friedman p {_fmt_p(p)} over {n_rates} rates {rates_txt} deg/s "
                           f"(n = {b.n_draws_used} draws); medians {lo:.3g}-{hi:.3g} {unit} "
                           f"(ratio {ratio:.2f}, lowest at {_fmt(r_lo)} deg/s, highest at {_fmt(r_hi)} deg/s)")
                if p >= alpha or ratio <= max_ratio:
                    verdict = "yes"
                    why = "no significant difference" if p >= alpha else f"ratio <= {max_ratio:g}"
                    reason = f"{why}: {numbers}"
                else:
                    verdict = "no"
                    reason = f"significant and ratio > {max_ratio:g}: {numbers}"
            rows.append({**b.key, "measure": m, "unit": unit, "min_rate_dps": float(min_rate_dps),
                         "rates_dps": rates_txt, "n_rates": n_rates, **_block_counts(b), "statistic": stat,
                         "p_value": p, "median_min": lo, "median_max": hi, "rate_at_min_dps": r_lo,
                         "rate_at_max_dps": r_hi, "ratio_max_to_min": ratio, "verdict": verdict, "reason": reason})
    cols = group_by + ["measure", "unit", "min_rate_dps", "rates_dps", "n_rates", "n_draws_total", "n_draws_used",
                       "n_draws_dropped_diverged", "n_draws_dropped_incomplete", "n_runs_diverged", "statistic",
                       "p_value", "median_min", "median_max", "rate_at_min_dps", "rate_at_max_dps",
                       "ratio_max_to_min", "verdict", "reason"]
    return _frame(rows, cols)

