"""Checks of the inputs every procedure shares: the indifference margin (:class:`Margin`, a number or
absolute and/or relative), the error rate ``alpha``, integer settings and the draws ``y[draw, alternative]``.
Bad inputs raise :class:`crmsim.errors.ConfigError` naming the field (see :mod:`crmsim.selection`)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError


@dataclass(frozen=True)
class Margin:
    """Indifference margin: ``absolute`` (unit of the measure) and/or ``relative``.

    ``relative`` is a fraction of the best level (the smallest sample mean).  With both
    given the larger margin is used.  At least one must be given; each must be > 0.
    """

    absolute: float | None = None
    relative: float | None = None

    def __post_init__(self):
        if self.absolute is None and self.relative is None:
            raise ConfigError("delta", self, "Margin(absolute=...) and/or Margin(relative=...)")
        for name, v in (("delta.absolute", self.absolute), ("delta.relative", self.relative)):
            if v is not None and not (isinstance(v, (int, float, np.floating, np.integer))
                                      and math.isfinite(v) and v > 0):
                raise ConfigError(name, v, "a finite number > 0, or None")

    def value(self, best_level: float) -> float:
        """The margin for a best level (smallest mean) ``best_level``."""
        vals = []
        if self.absolute is not None:
            vals.append(float(self.absolute))
        if self.relative is not None:
            rel = float(self.relative) * float(best_level)
            if self.absolute is None and not (math.isfinite(rel) and rel > 0):
                raise ConfigError("delta.relative", self.relative,
                                  f"a relative margin needs a positive best level (got {best_level!r})")
            if math.isfinite(rel):
                vals.append(rel)
        return max(vals)

    def describe(self) -> str:
        parts = []
        if self.absolute is not None:
            parts.append(f"{self.absolute:g} absolute")
        if self.relative is not None:
            parts.append(f"{100 * self.relative:g} % of the best level")
        return " or ".join(parts) + (" (the larger)" if len(parts) == 2 else "")


def _check_delta_spec(delta, *, allow_zero: bool = False):
    if isinstance(delta, Margin):
        return delta
    ok = isinstance(delta, (int, float, np.floating, np.integer)) and not isinstance(delta, bool)
    if ok:
        d = float(delta)
        ok = math.isfinite(d) and (d > 0 or (allow_zero and d == 0))
    if not ok:
        lo = ">= 0" if allow_zero else "> 0"
        raise ConfigError("delta", delta, f"a finite number {lo} (absolute margin) or a Margin")
    return float(delta)


def resolve_delta(delta, best_level: float) -> float:
    """Margin value: ``delta`` itself if a number, else ``Margin.value(best_level)``."""
    spec = _check_delta_spec(delta, allow_zero=True)
    return spec.value(best_level) if isinstance(spec, Margin) else spec


def _check_alpha(alpha) -> float:
    ok = isinstance(alpha, (int, float, np.floating)) and not isinstance(alpha, bool)
    if not ok or not (0.0 < float(alpha) <= 0.5):
        raise ConfigError("alpha", alpha, "a number in (0, 0.5]")
    return float(alpha)


def _check_int(field: str, v, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or int(v) < lo:
        raise ConfigError(field, v, f"an integer >= {lo}")
    return int(v)


def _as_draws(y, *, ndim: int = 2, allow_nan: bool = False) -> np.ndarray:
    try:
        a = np.asarray(y, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError("y", type(y).__name__, "a numeric array y[draw, alternative]") from None
    if a.ndim != ndim:
        shape = "y[draw, alternative]" if ndim == 2 else "y[repetition, draw, alternative]"
        raise ConfigError("y", f"array of shape {a.shape}", f"a {ndim}-D array {shape}")
    if a.shape[-1] < 2:
        raise ConfigError("y", f"{a.shape[-1]} alternative(s)", "at least 2 alternatives (columns)")
    if a.shape[-2] < 2:
        raise ConfigError("y", f"{a.shape[-2]} draw(s)", "at least 2 draws (rows)")
    if not allow_nan and not np.isfinite(a).all():
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ConfigError("y", f"non-finite value at index {tuple(int(b) for b in bad)}",
                          "finite values only")
    return a

