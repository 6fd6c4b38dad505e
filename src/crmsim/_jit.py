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


def in_cache(dispatcher, args) -> bool:
    """Whether machine code of the jitted ``dispatcher`` for the types of ``args`` is loaded in this process
    or stored in numba's cache (``NUMBA_CACHE_DIR``), without loading or compiling anything.

    True where there is nothing to find: a function that does not cache, or no dispatcher at all
    (``NUMBA_DISABLE_JIT``).  Reads numba's index the way its dispatcher does before it compiles (the same
    key: argument types, CPU and code hashes), through numba's cache object: numba has no public call for it.
    """
    cache = getattr(dispatcher, "_cache", None)
    if cache is None or not hasattr(cache, "_index_key"):          # no dispatcher, or caching off
        return True
    sig = tuple(dispatcher.typeof_pyval(a) for a in args)
    if sig in dispatcher.overloads:
        return True
    key = cache._index_key(sig, dispatcher.targetctx.codegen())
    return key in cache._cache_file._load_index()
