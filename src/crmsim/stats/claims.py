"""The verdict table: the paper's claims per group and measure, decided by :mod:`crmsim.verdicts` on the
paired blocks (the module is not named after :func:`verdicts`, which would hide it)."""
from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np
import pandas as pd

from .. import verdicts as _verdicts
from ..selection import Looks
from ..verdicts import VerdictSettings
from .blocks import GROUP_KEYS, RATE_GROUP_KEYS, comparison_rows, paired_blocks
from .comparisons import _pairwise_block
from .measures import _as_measure_list, measure_unit
from .paired_tests import friedman
from .tables import _fmt, _frame


#: Claim identifiers -> the paper's claim as worded in the verdict table (home: crmsim.verdicts).
CLAIMS = _verdicts.CLAIMS


def _k_list(ks) -> str:
    return ", ".join(_fmt(k) for k in ks)


#: Columns every verdict row carries (crmsim.verdicts adds procedure, margin and the sentence).
VERDICT_COLUMNS = ["trajectory", "omega_r1_dps", "imu_model", "K", "measure", "unit", "claim", "claim_text",
                   "verdict", "reason", "procedure", "delta", "delta_spec", "alpha", "draws_needed", "selected_set",
                   "best_K", "best_mean", "best_median", "indistinguishable_K", "n_K", "n_draws_used",
                   "n_draws_dropped_diverged", "friedman_p"]


def _noise_arm_models(runs: pd.DataFrame) -> set:
    """IMU models of the runs that are a study's noise arm (column 'arm', crmsim.config.expand_arms)."""
    if "arm" not in runs.columns:
        return set()
    return set(runs.loc[runs["arm"].astype(str).to_numpy() == "noise", "imu_model"].astype(str))


def verdicts(runs: pd.DataFrame, measures=None, *, settings: VerdictSettings | None = None,
             group_by: Sequence[str] = GROUP_KEYS, rate_K=None, max_draws: int | None = None,
             looks: Looks | None = None, alpha: float | None = None, processes: int = 1) -> pd.DataFrame:
    """The paper's claims per group and measure: 'yes' | 'no' | 'equivalent' | 'undecided' | 'n/a'.

    The decisions are made by :mod:`crmsim.verdicts` (the sequential screening or KN for the two K claims,
    TOST / one-sided t across rates for the rate claim), at ``settings`` (error rate,
    first stage, margin per measure; defaults: alpha 0.05, n0 10, delta 5 % of the best
    level).  ``max_draws``: the study's draw budget (KN at its budget is a final look; by
    default the draws present, as in a study of fixed size); ``looks``: the rounds of a
    sequential study (crmsim.selection.Looks; its max_draws is then the budget; None: one look).
    K claims per (trajectory, omega_r1_dps, imu_model); the rate claim per
    (trajectory, imu_model, K) over omega_r1_dps >= 20 deg/s (rows with
    omega_r1_dps = NaN), with one 'n/a' row per (trajectory, imu_model, measure) that
    has no same-K study.  Columns: :data:`VERDICT_COLUMNS` (best_mean/best_median of
    the K with the smallest mean; indistinguishable_K: the K whose Wilcoxon-Holm p >=
    alpha against the best, descriptive only).  processes > 1: the K claims' groups are judged side by
    side in forked processes (crmsim.process.forked_map); the table is the same.
    """
    from ..process import forked_map

    if looks is not None and looks.block is not None:
        max_draws = int(looks.max_draws)
    settings = settings or VerdictSettings()
    if alpha is not None:
        settings = dataclasses.replace(settings, alpha=alpha)
    group_by = list(group_by)
    rows = []
    nan = float("nan")
    noise_arm = _noise_arm_models(runs)
    blocks = [(m, b) for m in _as_measure_list(measures) for b in paired_blocks(runs, m, treatment="K",
                                                                                   group_by=group_by)]

    def k_rows(i):
        """The K-claim rows of the i-th block."""
        m, b = blocks[i]
        unit = measure_unit(m)
        pw = _pairwise_block(b, settings.alpha)
        means = b.table.to_numpy(dtype=float).mean(axis=0) if b.n_draws_used else np.full(len(b.levels), nan)
        bi = int(np.nanargmin(means)) if np.any(np.isfinite(means)) else None
        _, fp = friedman(b.table.to_numpy(dtype=float))
        same = [lv for lv, r in zip(b.levels, pw) if bi is not None and not r["significant"]]
        common = {**{c: b.key.get(c) for c in group_by}, "K": nan, "measure": m, "unit": unit,
                  "best_K": float(b.levels[bi]) if bi is not None else nan,
                  "best_mean": float(means[bi]) if bi is not None else nan,
                  "best_median": float(b.medians()[bi]) if bi is not None else nan,
                  "indistinguishable_K": _k_list(same), "n_K": len(b.levels), "n_draws_used": b.n_draws_used,
                  "n_draws_dropped_diverged": b.n_draws_dropped_diverged, "friedman_p": fp}
        budget = b.n_draws_used if max_draws is None else max_draws     # a fixed-size study is its own budget
        if str(b.key.get("imu_model")) in noise_arm:
            claims = _verdicts.noise_floor(b.table, unit)
        else:
            claims = _verdicts.k_claims(b.table, m, unit, settings, budget, looks)
        return [{**common, **res, "claim": claim, "claim_text": CLAIMS[claim]} for claim, res in claims.items()]

    for block_rows in forked_map(k_rows, len(blocks), processes):
        rows += block_rows
    claim = "rate_above_20dps_hardly_matters"
    rate_looks = looks or Looks()
    df = comparison_rows(runs)
    df = df.loc[(df["omega_r1_dps"].astype(float) >= _verdicts.MIN_RATE_DPS).to_numpy()]
    if rate_K is not None:
        ks = np.atleast_1d(np.asarray(rate_K, dtype=float))
        df = df.loc[np.any(np.isclose(df["K"].astype(float).to_numpy()[:, None], ks[None, :]), axis=1)]
    judged = set()
    for m in _as_measure_list(measures):
        unit = measure_unit(m)
        for b in paired_blocks(df, m, treatment="omega_r1_dps", group_by=RATE_GROUP_KEYS):
            if len(b.levels) < 2:
                continue
            judged.add((b.key["trajectory"], b.key["imu_model"], m))
            means = b.table.to_numpy(dtype=float).mean(axis=0) if b.n_draws_used else [nan]
            rows.append({"trajectory": b.key["trajectory"], "omega_r1_dps": nan, "imu_model": b.key["imu_model"],
                         "K": float(b.key["K"]), "measure": m, "unit": unit, "claim": claim,
                         "claim_text": CLAIMS[claim],
                         **(_verdicts.noise_floor_rate(b.table, unit) if str(b.key["imu_model"]) in noise_arm
                            else _verdicts.rate_claim(b.table, m, unit, settings, rate_looks)),
                         "best_K": nan, "best_mean": float(np.min(means)), "best_median": nan,
                         "indistinguishable_K": "", "n_K": 1, "n_draws_used": b.n_draws_used,
                         "n_draws_dropped_diverged": b.n_draws_dropped_diverged, "friedman_p": nan})
    groups = comparison_rows(runs)[["trajectory", "imu_model"]].astype(str).drop_duplicates()
    for traj, model in sorted(map(tuple, groups.to_numpy())):
        for m in _as_measure_list(measures):
            if (traj, model, m) in judged:
                continue
            rows.append({"trajectory": traj, "omega_r1_dps": nan, "imu_model": model, "K": nan, "measure": m,
                         "unit": measure_unit(m), "claim": claim, "claim_text": CLAIMS[claim],
                         **_verdicts.na_row(f"no same-K study: no K tested at two or more rates >= "
                                            f"{_fmt(_verdicts.MIN_RATE_DPS)} deg/s"),
                         "best_K": nan, "best_mean": nan, "best_median": nan, "indistinguishable_K": "", "n_K": 0,
                         "n_draws_used": 0, "n_draws_dropped_diverged": 0, "friedman_p": nan})
    extra = [c for c in group_by if c not in VERDICT_COLUMNS]
    return _frame(rows, extra + VERDICT_COLUMNS)

