"""Exceptions with messages that name the bad field and its allowed range."""
from __future__ import annotations


class CrmsimError(Exception):
    """Base class for all crmsim errors."""


class ConfigError(CrmsimError, ValueError):
    """A user-supplied value is invalid.

    The message always names the field, the offending value and the allowed
    range or set, so that a one-line report is enough to fix the input.
    """

    def __init__(self, field: str, value, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field}: got {value!r}; allowed: {allowed}")


def check_finite(field: str, value, allowed: str = "a finite number") -> float:
    """Return ``float(value)`` or raise ConfigError if it is not a finite number."""
    import math

    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(field, value, allowed) from None
    if not math.isfinite(v):
        raise ConfigError(field, value, allowed)
    return v


def check_range(field: str, value, lo=None, hi=None, *, lo_open=False, hi_open=False, unit="") -> float:
    """Validate a finite scalar inside [lo, hi] (bounds optional, open if asked)."""
    lo_s = "-inf" if lo is None else repr(lo)
    hi_s = "inf" if hi is None else repr(hi)
    allowed = f"{'(' if lo_open or lo is None else '['}{lo_s}, {hi_s}{')' if hi_open or hi is None else ']'}{(' ' + unit) if unit else ''}"
    v = check_finite(field, value, allowed)
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise ConfigError(field, value, allowed)
    if hi is not None and (v > hi or (hi_open and v == hi)):
        raise ConfigError(field, value, allowed)
    return v
