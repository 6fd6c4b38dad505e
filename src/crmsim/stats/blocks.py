"""Paired blocks: the runs of one group (SINS excluded) as a table of draws x treatment levels, with the
counts of the draws dropped (diverged, incomplete); :func:`reuse_blocks` splits each table once for the
tables of one comparison."""
from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pandas as pd

from .measures import measure_values
from .tables import _fmt


#: Default grouping of the K comparison (one test per group and measure).
GROUP_KEYS = ("trajectory", "omega_r1_dps", "imu_model")

#: Grouping of the same-K rate study (the treatment is omega_r1_dps).
RATE_GROUP_KEYS = ("trajectory", "imu_model", "K")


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

