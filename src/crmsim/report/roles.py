"""Study roles, the report's table names and the column tests every part of the report shares.

Which study (by its name in the config) answers which question, the labels of the comparisons and
the names of the statistics tables live here, so that the statistics, the figure plan, the captions
and the workflow wiring agree on them.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .. import stats


#: Study names (in the config) that answer each question.
K_STUDY = "k_sweep"
RATE_STUDY = "same_k"
PAPER_STUDY = "paper_schemes"
#: The study that runs the Table 7 schemes for several IMU error models (one column each in the report).
TABLE7_STUDY = "table7"

#: Comparison labels (the 'comparison' column of every statistics table).
COMPARISONS = {
    "k_fixed_rate": "K at fixed omega_r1",
    "k_paper_pairs": "K over the paper's Table 2 rate pairs",
    "rate_fixed_k": "omega_r1 at fixed K",
    "ballistic_table7": "SINS, SRM and CRM 60/120 on the ballistic trajectory (paper Table 7)",
    "table7_models": "SRM and CRM 60/120 on the ballistic trajectory per IMU error model (paper Table 7)",
}

#: Statistics tables written by the stats rule (results/stats/<name>.parquet).
STATS_TABLES = ("friedman", "pairwise", "bootstrap", "rate", "verdicts", "theory_vs_simulation", "table7",
                "table7_models")

#: The measure the figures show and the captions quote first.
MAIN_MEASURE = "horizontal_position_final"

#: omega_r1 (deg/s) the paper uses for its CRM 60/120 scheme; the single-rate figures use it when present.
PAPER_RATE_DPS = 60.0


# Column tests on text (category, object or string columns alike) and on floats (rates and K): every module
# of the report selects rows with these, so a study's rows are picked the same way in tables, figures and
# captions.


def _str_col(col: pd.Series) -> np.ndarray:
    return col.astype(str).to_numpy()


def _is(col: pd.Series, value) -> np.ndarray:
    return _str_col(col) == str(value)


def _close(a, b) -> np.ndarray:
    return np.isclose(np.asarray(a, dtype=float), float(b), rtol=0, atol=1e-9)


#: Report order of the claims and of the comparisons (verdict tables and counts).
_CLAIM_ORDER = {c: i for i, c in enumerate(stats.CLAIMS)}
_COMPARISON_ORDER = {v: i for i, v in enumerate(COMPARISONS.values())}


def _bootstrap_rows(bootstrap: pd.DataFrame, study: str, treatment: str) -> pd.DataFrame:
    """The bootstrap rows of one study and treatment ('K' or 'omega_r1_dps'); figures and captions share it."""
    b = bootstrap.loc[_is(bootstrap["study"], study)]
    if "treatment" in b.columns:
        b = b.loc[_is(b["treatment"], treatment)]
    return b
