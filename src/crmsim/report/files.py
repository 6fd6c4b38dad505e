"""The report's files: reading the statistics tables back from Parquet and writing the HTML and its PDF
(what the workflow's report script calls)."""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

import pandas as pd

from ..fileio import atomic_write_text
from .html import build_html
from .pdf import write_pdf


def read_tables(paths: Mapping[str, str | Path]) -> dict[str, pd.DataFrame]:
    """Statistics tables from Parquet files (name -> path); string columns as Python str."""
    out = {}
    for name, p in paths.items():
        df = pd.read_parquet(p)
        for c in df.columns:
            if isinstance(df[c].dtype, pd.CategoricalDtype) or pd.api.types.is_string_dtype(df[c]):
                df[c] = df[c].astype(object)
        out[name] = df
    return out


def write_report(html_path, pdf_path, **build_args) -> dict:
    """Build the HTML (:func:`build_html` arguments), write it and its PDF; returns {'html_bytes', 'pdf_engine'}."""
    text = build_html(**build_args)
    atomic_write_text(html_path, text)
    engine = write_pdf(text, pdf_path)
    return {"html_bytes": len(text.encode("utf-8")), "pdf_engine": engine}
