"""The one numba decorator used by every kernel.

Defaults are held here so that no kernel sets its own: ``cache=True`` (compiled
code is reused across processes; the cache key is the source file's content),
``nogil=True`` (threads can run kernels side by side) and ``fastmath`` *off*:
fastmath's ``nnan``/``ninf`` flags silently delete the ``isnan``/``isinf``
checks that divergence detection relies on.  If fastmath is ever wanted, use
only ``SAFE_FASTMATH``.
"""
from __future__ import annotations

import contextlib
import hashlib
import importlib.abc
import sys
from pathlib import Path

import numba

SAFE_FASTMATH = frozenset({"nsz", "arcp", "contract", "afn", "reassoc"})

_DEFAULTS = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")
_PACKAGE = Path(__file__).resolve().parent


def _kernel_sources_digest() -> str:
    """A digest of every source the kernels are compiled from: this file and kernels/*.py."""
    h = hashlib.sha256()
    for p in [_PACKAGE / "_jit.py", *sorted((_PACKAGE / "kernels").glob("*.py"))]:
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    return h.hexdigest()[:16]


# numba keys a cached function on its own source file only: a kernel whose callee in another file changed
# (the noise generator in rng.py, called by the lane kernel in lanes.py) would be loaded as compiled
# before the change. So the kernels cache in a folder named after a digest of all their sources, inside
# NUMBA_CACHE_DIR where it is set, else in the package's __pycache__ (where that cannot be written, numba
# falls back to its own locations); any change of a kernel source then compiles every kernel again.
KERNEL_CACHE_DIR = str(Path(numba.config.CACHE_DIR or _PACKAGE / "__pycache__")
                       / f"crmsim-kernels-{_kernel_sources_digest()}")


@contextlib.contextmanager
def _kernel_cache():
    """numba's cache folder while a kernel is decorated: its cache locator is chosen then, once."""
    saved = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = KERNEL_CACHE_DIR
    try:
        yield
    finally:
        numba.config.CACHE_DIR = saved


class _HideScipyLinalg(importlib.abc.MetaPathFinder):
    """An import finder under which ``import scipy.linalg`` (and its submodules) fails."""

    def find_spec(self, name, path=None, target=None):
        if name == "scipy.linalg" or name.startswith("scipy.linalg."):
            raise ModuleNotFoundError(f"{name} is not imported while numba's array functions load")
        return None


def _import_numba_array_functions() -> None:
    """Import numba's array implementations (``numba.np.arraymath``) without scipy.linalg.

    A process that runs a kernel, even one loaded from the cache, first has numba import all
    its implementations, and ``numba.np.arraymath`` imports scipy.linalg there to learn whether a
    BLAS is available: about 0.2 s of every workflow job (docs/performance.md, section 4), for a
    library no kernel uses (they call no np.dot, np.linalg or np.correlate).  Imported with
    scipy.linalg hidden, numba records that it has no BLAS, which only its compiled
    np.correlate and np.convolve consult (they then loop instead of calling BLAS); np.dot and
    np.linalg look for BLAS again when they are compiled, when scipy.linalg imports as usual.
    Nothing is hidden where scipy.linalg or numba's array functions are imported already.
    """
    if "numba.np.arraymath" in sys.modules or "scipy.linalg" in sys.modules:
        return
    finder = _HideScipyLinalg()
    sys.meta_path.insert(0, finder)
    try:
        import numba.np.arraymath  # noqa: F401
    finally:
        sys.meta_path.remove(finder)


_import_numba_array_functions()


def njit(*args, **kwargs):
    """``numba.njit`` with crmsim's defaults (see module docstring), cached in ``KERNEL_CACHE_DIR``."""
    opts = dict(_DEFAULTS)
    opts.update(kwargs)
    if args and callable(args[0]) and len(args) == 1 and not kwargs:
        with _kernel_cache():
            return numba.njit(**opts)(args[0])
    decorator = numba.njit(*args, **opts)

    def decorate(func):
        with _kernel_cache():
            return decorator(func)
    return decorate


def in_cache(dispatcher, args) -> bool:
    """Whether machine code of the jitted ``dispatcher`` for the types of ``args`` is loaded in this process
    or stored in numba's cache (``KERNEL_CACHE_DIR``), without loading or compiling anything.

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
