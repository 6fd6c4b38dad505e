"""What the figure captions share: :class:`CaptionError` and the selections the caption writers quote.

Each caption states what its figure shows in numbers computed from the statistics tables; the
writers are registered with their figure kinds (:data:`crmsim.report.figures.FIGURES`), and
:func:`crmsim.report.figure_caption` raises :class:`CaptionError`, naming the figure, when a writer
fails: a caption that silently lost its numbers would let a broken report pass for a finished one.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .formatting import num
from .roles import _bootstrap_rows, _close, _is


class CaptionError(RuntimeError):
    """A figure's caption could not be written; the message names the figure (stem and kind) and the cause."""


def _final_time_text(runs: pd.DataFrame, trajectory: str) -> str:
    t = runs.loc[_is(runs["trajectory"], trajectory) & _is(runs["status"], "ok"), "t_stop_s"].astype(float)
    return f"{num(np.median(t), 3)} s" if len(t) else "n/a"


def _boot_group(bootstrap: pd.DataFrame, study: str, treatment: str, measure: str, **keys) -> pd.DataFrame:
    b = _bootstrap_rows(bootstrap, study, treatment)
    b = b.loc[_is(b["measure"], measure)]
    for c, v in keys.items():
        b = b.loc[_close(b[c], v)] if c in ("omega_r1_dps", "K") else b.loc[_is(b[c], v)]
    return b
