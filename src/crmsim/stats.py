"""Paired statistics of Monte Carlo runs: which K is best, by how much, and how sure we are.

Input is the per-run results table (one row per run, as :func:`crmsim.results.load`
returns it).  A *paired block* is one IMU draw: the same ``draw`` id is the same IMU
realisation for every K (and every omega_r1) of a study, so the comparisons below
are within-draw (Friedman, Wilcoxon signed-rank, paired bootstrap).

Conventions
-----------
* Groups: by default one comparison per (trajectory, omega_r1_dps, imu_model) and
  measure (:data:`GROUP_KEYS`).  The *treatment* is the column compared within a
  group: ``K`` for the K comparison; ``omega_r1_dps`` for the same-K rate study.
* SINS (scheme 'sins') is a baseline and never part of a comparison; SRM is K = 0.
* A run whose status is not 'ok' is *diverged*.  A draw with a diverged run anywhere
  in the group is dropped from that group's block (for every treatment level, so all
  levels keep the same draws), and counted in ``n_draws_dropped_diverged``.  A draw
  that lacks a level or has a non-finite value for it is dropped and counted in
  ``n_draws_dropped_incomplete``.  Dropping diverged draws favours the level that
  diverged; the counts are reported so that a reader can judge it.
* Measures are magnitudes (non-negative), smaller is better; "best" is the level
  with the lowest median over the used draws.
* Values keep the unit of the measure (see :data:`PRIMARY_MEASURES` or the column
  suffix ``_m``, ``_mps``, ``_deg``, ``_rad``); p-values, probabilities and ratios
  are dimensionless; rates are in deg/s.

Every public function returns a tidy DataFrame (one row per test or per level),
with plain column types that :func:`write_parquet` stores as they are.

Note on the vs-best family: the best level is chosen from the same data that the
pairwise tests then use, so under a complete null (no difference at all) the
familywise rate of "some level is significantly worse than the best" is somewhat
above alpha (our simulations: about 0.05 for 3 levels, 0.07 for 5-8 and 0.08 for
12 levels at alpha = 0.05), while each single pre-specified Wilcoxon comparison and
the Friedman test hold their nominal rate.  The Friedman p-value is reported
next to every verdict for that reason.
"""
from __future__ import annotations

import contextlib
import dataclasses
import math
import zlib
from dataclasses import dataclass
from typing import Callable, Iterable, Mapping, NamedTuple, Sequence

import numpy as np
import pandas as pd
from scipy import stats as sps

from . import verdicts as _verdicts
from .selection import Looks
from .verdicts import VerdictSettings

#: Default grouping of the K comparison (one test per group and measure).
GROUP_KEYS = ("trajectory", "omega_r1_dps", "imu_model")

#: Grouping of the same-K rate study (the treatment is omega_r1_dps).
RATE_GROUP_KEYS = ("trajectory", "imu_model", "K")

#: Significance level of every test (two-sided).
ALPHA = 0.05

#: Smallest number of bootstrap resamples accepted.
MIN_RESAMPLES = 2000

#: Claim identifiers -> the paper's claim as worded in the verdict table (home: crmsim.verdicts).
CLAIMS = _verdicts.CLAIMS


# =============================================================================== measures


class Measure(NamedTuple):
    """A named error measure: ``values(runs) -> Series`` (one value per run), its unit and a description."""

    values: Callable[[pd.DataFrame], pd.Series]
    unit: str
    description: str


def _column(name: str, absolute: bool = False) -> Callable[[pd.DataFrame], pd.Series]:
    def values(runs: pd.DataFrame) -> pd.Series:
        col = runs[name].astype(float)
        return col.abs() if absolute else col
    values.__name__ = f"abs_{name}" if absolute else name
    return values


#: name -> Measure.  Max-abs statistics in the runs table carry the sign of the extreme
#: value, so the attitude measures take their absolute value.
PRIMARY_MEASURES: dict[str, Measure] = {
    "horizontal_position_final": Measure(_column("ph_final_m"), "m",
                                         "final horizontal position error"),
    "vertical_position_final_abs": Measure(_column("pU_final_m", True), "m",
                                           "final |vertical position error|"),
    "roll_max_abs": Measure(_column("roll_maxabs_deg", True), "deg", "max |roll error|"),
    "pitch_max_abs": Measure(_column("pitch_maxabs_deg", True), "deg", "max |pitch error|"),
    "yaw_max_abs": Measure(_column("yaw_maxabs_deg", True), "deg", "max |yaw error|"),
    "velocity_final": Measure(_column("v3_final_mps"), "m/s", "final |velocity error|"),
}

#: Primary measure -> the matching column of crmsim.theory.k_scan.
THEORY_COLUMNS = {
    "horizontal_position_final": "dP_horizontal_m_total",
    "vertical_position_final_abs": "dP_U_m_total",
}

_UNIT_SUFFIXES = (("_mps", "m/s"), ("_rad", "rad"), ("_deg", "deg"), ("_m", "m"), ("_s", "s"))


def measure_values(runs: pd.DataFrame, measure: str) -> pd.Series:
    """Values of a registered measure name or of a raw column, one float per run (index kept)."""
    if measure in PRIMARY_MEASURES:
        return PRIMARY_MEASURES[measure].values(runs).astype(float)
    if measure in runs.columns:
        return runs[measure].astype(float)
    raise KeyError(f"measure {measure!r}: neither a registered measure ({', '.join(PRIMARY_MEASURES)}) "
                   "nor a column of the runs table")


def measure_unit(measure: str) -> str:
    """Unit of a registered measure, or the unit implied by a column's suffix ('' if none)."""
    if measure in PRIMARY_MEASURES:
        return PRIMARY_MEASURES[measure].unit
    for suffix, unit in _UNIT_SUFFIXES:
        if measure.endswith(suffix):
            return unit
    return ""


def measure_label(measure: str) -> str:
    """Axis label with unit, e.g. 'final horizontal position error (m)'."""
    desc = PRIMARY_MEASURES[measure].description if measure in PRIMARY_MEASURES else measure
    unit = measure_unit(measure)
    return f"{desc} ({unit})" if unit else f"{desc} (dimensionless)"


def _as_measure_list(measures) -> list[str]:
    if measures is None:
        return list(PRIMARY_MEASURES)
    if isinstance(measures, str):
        return [measures]
    return list(measures)


# =============================================================================== tests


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
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.size < 1:
        return float("nan"), float("nan")
    d = x - y
    if not np.any(d != 0):
        return 0.0, 1.0
    res = sps.wilcoxon(x, y)
    return float(res.statistic), float(res.pvalue)


# =============================================================================== paired blocks


@dataclass
class PairedBlock:
    """One group's paired data.

    key: group column -> value; table: used draws (index, 'draw') x treatment levels
    (columns, sorted), values in the measure's unit; the other fields are counts.
    """

    key: dict
    measure: str
    treatment: str
    table: pd.DataFrame
    levels: list
    n_draws_total: int
    n_draws_dropped_diverged: int
    n_draws_dropped_incomplete: int
    n_runs_diverged: dict          # level -> number of diverged runs at that level
    n_runs: dict                   # level -> number of runs at that level

    @property
    def n_draws_used(self) -> int:
        return int(len(self.table))

    def medians(self) -> np.ndarray:
        """Median per level over the used draws (NaN when no draw is left)."""
        if self.n_draws_used == 0:
            return np.full(len(self.levels), np.nan)
        return np.median(self.table.to_numpy(dtype=float), axis=0)

    def best_index(self) -> int | None:
        med = self.medians()
        if not np.any(np.isfinite(med)):
            return None
        return int(np.nanargmin(med))


def _plain(col: pd.Series) -> pd.Series:
    """Categorical/string columns as Python str objects, numeric columns as they are."""
    if isinstance(col.dtype, pd.CategoricalDtype) or col.dtype == object or pd.api.types.is_string_dtype(col):
        return col.astype(str).astype(object)
    return col


def _fmt(x) -> str:
    """Compact number formatting for level lists and reasons (K = 2, 0.5, -1; 60 deg/s)."""
    x = float(x)
    if math.isnan(x):
        return "nan"
    return f"{x:.4g}"


def _fmt_p(p) -> str:
    """'= 0.213', '< 0.001' or '= n/a', to follow 'p' or 'Holm p' in a reason."""
    p = float(p)
    if math.isnan(p):
        return "= n/a"
    return "< 0.001" if p < 0.001 else f"= {p:.3f}"


def comparison_rows(runs: pd.DataFrame) -> pd.DataFrame:
    """Runs that take part in comparisons: every scheme but the SINS baseline."""
    scheme = runs["scheme"].astype(str)
    return runs.loc[scheme.to_numpy() != "sins"]


#: Paired blocks already split, while :func:`reuse_blocks` is active: (id of the runs table, measure,
#: treatment, group columns) -> (the table itself, kept alive so that its id stays its own; the blocks).
_BLOCKS: dict | None = None


@contextlib.contextmanager
def reuse_blocks():
    """Within the block, :func:`paired_blocks` of the same runs table, measure, treatment and groups is split
    once: the verdicts, Friedman, Wilcoxon and bootstrap tables of one comparison share the pivots.  The
    tables must not be changed inside the block (they are not, by anything here)."""
    global _BLOCKS
    outer = _BLOCKS
    _BLOCKS = {} if outer is None else outer
    try:
        yield
    finally:
        _BLOCKS = outer


def paired_blocks(runs: pd.DataFrame, measure: str, *, treatment: str = "K",
                  group_by: Sequence[str] = GROUP_KEYS) -> list[PairedBlock]:
    """Split the runs (SINS excluded) into paired blocks per group, one column per treatment level.

    Raises ValueError when a (group, level, draw) occurs twice (e.g. two studies
    mixed: filter by study or add 'study' to group_by).
    """
    if _BLOCKS is not None:
        key = (id(runs), measure, treatment, tuple(group_by))
        hit = _BLOCKS.get(key)
        if hit is None or hit[0] is not runs:
            hit = _BLOCKS[key] = (runs, _split_blocks(runs, measure, treatment, group_by))
        return hit[1]
    return _split_blocks(runs, measure, treatment, group_by)


def _split_blocks(runs: pd.DataFrame, measure: str, treatment: str, group_by: Sequence[str]) -> list[PairedBlock]:
    group_by = list(group_by)
    df = comparison_rows(runs)
    frame = pd.DataFrame({c: _plain(df[c]) for c in group_by})
    frame["_level"] = df[treatment].astype(float).to_numpy()
    frame["_draw"] = df["draw"].astype("int64").to_numpy()
    frame["_value"] = measure_values(df, measure).to_numpy(dtype=float)
    frame["_ok"] = (df["status"].astype(str).to_numpy() == "ok")
    blocks = []
    if frame.empty:
        return blocks
    grouped = frame.groupby(group_by, sort=True, dropna=False) if group_by else [((), frame)]
    for key, g in grouped:
        key = key if isinstance(key, tuple) else (key,)
        keyd = {c: (v.item() if isinstance(v, np.generic) else v) for c, v in zip(group_by, key)}
        dup = g.duplicated(["_level", "_draw"])
        if dup.any():
            raise ValueError(f"stats: duplicate runs for {keyd}, {treatment} = {_fmt(g.loc[dup, '_level'].iloc[0])}, "
                             f"draw {int(g.loc[dup, '_draw'].iloc[0])}; filter by study or add 'study' to group_by")
        levels = sorted(set(g["_level"].tolist()))
        values = g.pivot(index="_draw", columns="_level", values="_value").reindex(columns=levels)
        ok = g.pivot(index="_draw", columns="_level", values="_ok").reindex(columns=levels)
        present = ok.notna()
        diverged_draw = (present & (ok == False)).any(axis=1)  # noqa: E712 (element-wise)
        complete = present.all(axis=1) & np.isfinite(values.to_numpy(dtype=float)).all(axis=1)
        used = complete & ~diverged_draw
        table = values.loc[used].astype(float)
        table.index.name = "draw"
        table.columns.name = treatment
        n_runs_div = (~g["_ok"]).groupby(g["_level"]).sum()
        n_runs = g.groupby("_level").size()
        blocks.append(PairedBlock(
            key=keyd, measure=measure, treatment=treatment, table=table, levels=levels,
            n_draws_total=int(len(values)),
            n_draws_dropped_diverged=int(diverged_draw.sum()),
            n_draws_dropped_incomplete=int((~complete & ~diverged_draw).sum()),
            n_runs_diverged={lv: int(n_runs_div.get(lv, 0)) for lv in levels},
            n_runs={lv: int(n_runs.get(lv, 0)) for lv in levels},
        ))
    return blocks


def _block_counts(b: PairedBlock) -> dict:
    return {"n_draws_total": b.n_draws_total, "n_draws_used": b.n_draws_used,
            "n_draws_dropped_diverged": b.n_draws_dropped_diverged,
            "n_draws_dropped_incomplete": b.n_draws_dropped_incomplete,
            "n_runs_diverged": int(sum(b.n_runs_diverged.values()))}


def _frame(rows: list[dict], columns: list[str]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=columns) if rows else pd.DataFrame({c: [] for c in columns})


# =============================================================================== Friedman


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


# =============================================================================== bootstrap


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
                      confidence: float = 0.95, seed: int = 0) -> pd.DataFrame:
    """Paired bootstrap over draws: percentile CI of each level's median and P(level is best).

    Draw ids are resampled with replacement, the same resample for every level of
    a group; the generator is seeded from (seed, group key), so results do not
    depend on which other groups are present.  One row per level.
    Columns: <group_by...>, measure, unit, <treatment>, n_draws_used, median,
    ci_low, ci_high (measure unit), p_best (probability the level has the lowest
    median, 0..1; sums to 1 per group), n_resamples, confidence, seed.
    """
    if int(n_resamples) < MIN_RESAMPLES:
        raise ValueError(f"n_resamples = {n_resamples}: at least {MIN_RESAMPLES} resamples")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence}: must be in (0, 1)")
    group_by = list(group_by)
    lo_q, hi_q = (1.0 - confidence) / 2.0, 1.0 - (1.0 - confidence) / 2.0
    rows = []
    for m in _as_measure_list(measures):
        for b in paired_blocks(runs, m, treatment=treatment, group_by=group_by):
            med = b.medians()
            k = len(b.levels)
            if b.n_draws_used >= 1:
                res = bootstrap_matrix(b.table.to_numpy(dtype=float), int(n_resamples), _group_generator(seed, b.key))
                lo, hi = np.quantile(res, [lo_q, hi_q], axis=0)
                pbest = argmin_probability(res)
            else:
                lo = hi = pbest = np.full(k, np.nan)
            for j, lv in enumerate(b.levels):
                rows.append({**b.key, "measure": m, "unit": measure_unit(m), treatment: float(lv),
                             "n_draws_used": b.n_draws_used, "median": float(med[j]), "ci_low": float(lo[j]),
                             "ci_high": float(hi[j]), "p_best": float(pbest[j]), "n_resamples": int(n_resamples),
                             "confidence": float(confidence), "seed": int(seed)})
    cols = group_by + ["measure", "unit", treatment, "n_draws_used", "median", "ci_low", "ci_high", "p_best",
                       "n_resamples", "confidence", "seed"]
    return _frame(rows, cols)


# =============================================================================== same-K rate study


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


# =============================================================================== verdicts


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
             looks: Looks | None = None, alpha: float | None = None) -> pd.DataFrame:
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
    alpha against the best, descriptive only).
    """
    if looks is not None and looks.block is not None:
        max_draws = int(looks.max_draws)
    settings = settings or VerdictSettings()
    if alpha is not None:
        settings = dataclasses.replace(settings, alpha=alpha)
    group_by = list(group_by)
    rows = []
    nan = float("nan")
    noise_arm = _noise_arm_models(runs)
    for m in _as_measure_list(measures):
        unit = measure_unit(m)
        for b in paired_blocks(runs, m, treatment="K", group_by=group_by):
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
            for claim, res in claims.items():
                rows.append({**common, **res, "claim": claim, "claim_text": CLAIMS[claim]})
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


# =============================================================================== everything at once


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


# =============================================================================== theory vs simulation


def _k_key(k) -> np.ndarray:
    return np.round(np.asarray(k, dtype=float), 9)


def theory_vs_simulation(predictions: pd.DataFrame, simulated, *, predicted_column: str = "predicted",
                         simulated_column: str = "median") -> pd.DataFrame:
    """Theory predictions and simulated medians side by side per K, with the Spearman rank correlation.

    predictions: columns K and ``predicted_column`` (e.g. theory.k_scan's
    'dP_horizontal_m_total', or 'predicted' from :func:`theory_predictions`),
    optionally omega_r1_dps / imu_model / trajectory.  simulated: a DataFrame with
    K and ``simulated_column`` (e.g. :func:`bootstrap_medians` output) or a Series
    indexed by K.  Rows are joined on K (and on omega_r1_dps, imu_model, trajectory
    where both sides have them); the correlation is computed per remaining group
    (those keys plus 'measure' when present).
    Columns: <keys...>, K, predicted, simulated (both in their own units; compare
    orderings, not values, unless the units agree), predicted_rank, simulated_rank
    (1 = smallest), n_K, spearman_rho, spearman_p, plus ci_low / ci_high when the
    simulated side has them.
    """
    if isinstance(simulated, pd.Series):
        simulated = pd.DataFrame({"K": simulated.index.astype(float), simulated_column: simulated.to_numpy(float)})
    pred = predictions.copy()
    sim = simulated.copy()
    for name, frame in (("predictions", pred), ("simulated", sim)):
        if "K" not in frame.columns:
            raise KeyError(f"{name}: needs a column 'K'")
    if predicted_column not in pred.columns:
        raise KeyError(f"predictions: no column {predicted_column!r}")
    if simulated_column not in sim.columns:
        raise KeyError(f"simulated: no column {simulated_column!r}")
    join = [c for c in ("trajectory", "omega_r1_dps", "imu_model") if c in pred.columns and c in sim.columns]
    for frame in (pred, sim):
        for c in join:
            frame[c] = _plain(frame[c])
        frame["_k"] = _k_key(frame["K"])
    keep_sim = join + ["_k", "K", simulated_column] + [c for c in ("measure", "unit", "ci_low", "ci_high")
                                                      if c in sim.columns]
    merged = pd.merge(pred[join + ["_k", predicted_column]], sim[keep_sim], on=join + ["_k"], how="inner")
    merged = merged.rename(columns={predicted_column: "predicted", simulated_column: "simulated"})
    if predicted_column == "simulated" or simulated_column == "predicted":
        raise ValueError("theory_vs_simulation: column names 'predicted'/'simulated' would collide")
    groups = join + [c for c in ("measure",) if c in merged.columns]
    out = []
    parts = merged.groupby(groups, sort=True, dropna=False) if groups else [((), merged)]
    for _, g in parts:
        g = g.sort_values("_k").copy()
        g["predicted_rank"] = sps.rankdata(g["predicted"].to_numpy(float))
        g["simulated_rank"] = sps.rankdata(g["simulated"].to_numpy(float))
        n = len(g)
        a, s = g["predicted"].to_numpy(float), g["simulated"].to_numpy(float)
        if n >= 3 and np.ptp(a) > 0 and np.ptp(s) > 0:
            res = sps.spearmanr(a, s)
            rho, p = float(res.statistic), float(res.pvalue)
        else:
            rho = p = float("nan")
        g["n_K"] = n
        g["spearman_rho"] = rho
        g["spearman_p"] = p
        out.append(g)
    extra = [c for c in ("measure", "unit", "ci_low", "ci_high") if c in merged.columns]
    cols = join + [c for c in extra if c in ("measure", "unit")] + ["K", "predicted", "simulated", "predicted_rank",
                                                                    "simulated_rank", "n_K", "spearman_rho",
                                                                    "spearman_p"] + \
        [c for c in extra if c in ("ci_low", "ci_high")]
    if not out:
        return pd.DataFrame({c: [] for c in cols})
    res = pd.concat(out, ignore_index=True)
    return res[cols].reset_index(drop=True)


def theory_predictions(runs: pd.DataFrame, imu_specs: Mapping, measure: str = "horizontal_position_final", *,
                       k_grid: Iterable[float] | None = None, **k_scan_options) -> pd.DataFrame:
    """First-order theory (crmsim.theory.k_scan) for each (trajectory, omega_r1_dps, imu_model) of the runs.

    imu_specs: imu_model name -> ImuSpec (or a spec name/path accepted by
    crmsim.imu.load_imu_spec).  measure: a primary measure with a theory
    counterpart (:data:`THEORY_COLUMNS`) or a k_scan column name.  The duration
    is the group's duration_s (s); K values are the group's K (SINS excluded)
    unless k_grid is given.  The theory assumes a stationary carrier with the roll
    axis North: for other trajectories it is a reference ordering, not a forecast.
    Identical (omega_r1, imu_model, duration, K set) scans are computed once.
    Columns: trajectory, omega_r1_dps, imu_model, duration_s, theory_column,
    predicted (the theory column, m), then every k_scan column (K, omega_r2,
    omega_r2_dps, feasible, period_s, ...).
    """
    from . import theory, units

    column = THEORY_COLUMNS.get(measure, measure)
    df = comparison_rows(runs)
    keys = pd.DataFrame({"trajectory": _plain(df["trajectory"]), "omega_r1_dps": df["omega_r1_dps"].astype(float),
                         "imu_model": _plain(df["imu_model"]), "duration_s": df["duration_s"].astype(float),
                         "K": df["K"].astype(float)})
    cache: dict = {}
    parts = []
    for (traj, w1, model), g in keys.groupby(["trajectory", "omega_r1_dps", "imu_model"], sort=True):
        durations = sorted(set(g["duration_s"].tolist()))
        if len(durations) != 1:
            raise ValueError(f"theory_predictions: {traj}, {w1} deg/s, {model}: several durations {durations}")
        if model not in imu_specs:
            raise KeyError(f"theory_predictions: no ImuSpec for imu_model {model!r} (have {sorted(imu_specs)})")
        ks = tuple(float(k) for k in (k_grid if k_grid is not None else sorted(set(g["K"].tolist()))))
        ck = (float(w1), model, durations[0], ks)
        if ck not in cache:
            cache[ck] = theory.k_scan(units.dps(float(w1)), list(ks), imu_specs[model], durations[0],
                                      **k_scan_options)
        scan = cache[ck]
        if column not in scan.columns:
            raise KeyError(f"theory_predictions: k_scan has no column {column!r}")
        part = scan.copy()
        part.attrs = {}
        part.insert(0, "predicted", part[column].astype(float))
        part.insert(0, "theory_column", column)
        part.insert(0, "duration_s", durations[0])
        part.insert(0, "imu_model", model)
        part.insert(0, "omega_r1_dps", float(w1))
        part.insert(0, "trajectory", traj)
        parts.append(part)
    if not parts:
        return pd.DataFrame({c: [] for c in ("trajectory", "omega_r1_dps", "imu_model", "duration_s",
                                             "theory_column", "predicted", "K")})
    return pd.concat(parts, ignore_index=True)


# =============================================================================== output


def write_parquet(df: pd.DataFrame, path) -> None:
    """Write a stats table to Parquet atomically (crmsim.results.write_table_atomic)."""
    import pyarrow as pa

    from .results import write_table_atomic

    clean = df.copy()
    clean.attrs = {}
    table = pa.Table.from_pandas(clean, preserve_index=False)
    write_table_atomic(table, path)
