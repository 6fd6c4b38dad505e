"""Exceptions with messages that name the bad field or path and its allowed range or cause.

Two kinds reach the user, each as one line on stderr:

* :class:`ConfigError` (exit code 2): a value or an input file the user gave is
  not acceptable; the message names the field, the value (shortened) and what
  is allowed.
* :class:`OutputError` (exit code 1): an output could not be written (folder,
  permission, disk full ...); the message names the path and the cause.
"""
from __future__ import annotations

import errno
import math
import os

#: Longest rendering of a user's value inside a message (a 10 MB value must not become a 10 MB line).
MAX_VALUE_CHARS = 100
#: The same for a path: real ones are longer than a value and must be shown whole to be of use
MAX_PATH_CHARS = 1024


def short_repr(value, limit: int = MAX_VALUE_CHARS) -> str:
    """``repr(value)`` cut to ``limit`` characters, on one line."""
    try:
        text = repr(value)
    except Exception:                                    # a value whose repr fails must not hide the error
        text = f"<{type(value).__name__}>"
    text = text.replace("\n", "\\n").replace("\r", "\\r")
    if len(text) > limit:
        text = text[: limit - 15] + f"... ({len(text)} chars)"
    return text


class CrmsimError(Exception):
    """Base class for all crmsim errors."""

    exit_code = 1


class ConfigError(CrmsimError, ValueError):
    """A user-supplied value is invalid.

    The message always names the field, the offending value and the allowed
    range or set, so that a one-line report is enough to fix the input.
    """

    exit_code = 2

    def __init__(self, field: str, value, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field}: got {short_repr(value)}; allowed: {allowed}")


class InputPathError(ConfigError):
    """An input file the user named cannot be used (not found, a folder, not UTF-8 text, not valid YAML ...)."""

    def __init__(self, field: str, path, cause: str):
        self.field = field
        self.value = str(path)
        self.allowed = cause
        self.path = str(path)
        self.cause = cause
        ValueError.__init__(self, f"{field}: {short_repr(str(path), MAX_PATH_CHARS)}: {cause}")


class OutputError(CrmsimError, OSError):
    """An output could not be written; names the path and the cause."""

    exit_code = 1

    def __init__(self, field: str, path, cause: str):
        self.field = field
        self.path = str(path)
        self.cause = cause
        Exception.__init__(self, f"{field}: {short_repr(str(path), MAX_PATH_CHARS)}: {cause}")

    def __str__(self):
        return self.args[0]


_CAUSES = {
    errno.ENOENT: "not found",
    errno.EISDIR: "is a folder",
    errno.ENOTDIR: "a parent of the path is not a folder",
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
    errno.EROFS: "read-only file system",
    errno.ENOSPC: "disk full (no space left on device)",
    errno.EDQUOT: "disk quota exceeded",
    errno.EFBIG: "file too large for this file system or limit",
    errno.ENAMETOOLONG: "file name too long",
    errno.ELOOP: "too many levels of symbolic links",
    errno.EIO: "input/output error",
    errno.EEXIST: "already exists",
}


def describe_oserror(exc: BaseException) -> str:
    """A short cause for an OS error (pyarrow's I/O errors often carry no errno: use their text)."""
    code = getattr(exc, "errno", None)
    if code in _CAUSES:
        return _CAUSES[code]
    text = str(exc)
    for code, cause in _CAUSES.items():
        if os.strerror(code) in text:
            return cause
    return short_repr(text).strip("'\"")


def check_finite(field: str, value, allowed: str = "a finite number") -> float:
    """Return ``float(value)`` or raise ConfigError if it is not a finite number."""
    if isinstance(value, bool):
        raise ConfigError(field, value, allowed)
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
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


def check_int(field: str, value, lo=None, hi=None) -> int:
    """Validate an integer (not a bool) inside [lo, hi]."""
    allowed = "an integer" + (f" in [{lo}, {hi}]" if lo is not None and hi is not None else
                              f" >= {lo}" if lo is not None else f" <= {hi}" if hi is not None else "")
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(field, value, allowed)
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ConfigError(field, value, allowed)
    return value
