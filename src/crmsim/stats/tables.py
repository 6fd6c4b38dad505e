"""What every stats table shares: numbers as text in its level lists and reasons, the tidy DataFrame
built from its rows (empty with its columns), and the Parquet file it is written to."""
from __future__ import annotations

import math

import pandas as pd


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


def _frame(rows: list[dict], columns: list[str]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=columns) if rows else pd.DataFrame({c: [] for c in columns})


def write_parquet(df: pd.DataFrame, path) -> None:
    """Write a stats table to Parquet atomically (crmsim.results.write_table_atomic)."""
    import pyarrow as pa

    from ..results import write_table_atomic

    clean = df.copy()
    clean.attrs = {}
    table = pa.Table.from_pandas(clean, preserve_index=False)
    write_table_atomic(table, path)

