"""Progress display (tqdm) shared by the CLI commands."""
from __future__ import annotations

import contextlib
import sys


class _Bar:
    def __init__(self, bar):
        self._bar = bar

    def advance(self, n: int = 1):
        if self._bar is not None:
            self._bar.update(n)


@contextlib.contextmanager
def stages(names, enabled: bool = True, desc: str = "crmsim"):
    """A tqdm bar over named stages (a single numba call cannot report from inside)."""
    bar = None
    if enabled:
        from tqdm import tqdm
        bar = tqdm(total=len(names), desc=desc, unit="stage", file=sys.stderr, leave=False)
    try:
        yield _Bar(bar)
    finally:
        if bar is not None:
            bar.close()
