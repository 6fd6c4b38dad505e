"""The one numba decorator used by every kernel.

Defaults are held here so that no kernel sets its own: ``cache=True`` (compiled
code is reused across processes; the cache key is the source file's content),
``nogil=True`` (threads can run kernels side by side) and ``fastmath`` *off*:
fastmath's ``nnan``/``ninf`` flags silently delete the ``isnan``/``isinf``
checks that divergence detection relies on.  If fastmath is ever wanted, use
only ``SAFE_FASTMATH``.
"""
from __future__ import annotations

import numba

SAFE_FASTMATH = frozenset({"nsz", "arcp", "contract", "afn", "reassoc"})

_DEFAULTS = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")


def njit(*args, **kwargs):
    """``numba.njit`` with crmsim's defaults (see module docstring)."""
    opts = dict(_DEFAULTS)
    opts.update(kwargs)
    if args and callable(args[0]) and len(args) == 1 and not kwargs:
        return numba.njit(**opts)(args[0])
    return numba.njit(*args, **opts)
