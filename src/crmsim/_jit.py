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
import gc
import hashlib
import threading
from pathlib import Path

import numba
from numba.core import event as numba_event
from numba.core.caching import FunctionCache
from numba.core.runtime import rtsys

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


class _KernelCache(FunctionCache):
    """numba's per-function cache, loading machine code without first readying numba's compiler.

    Before it loads a cached function, numba refreshes its compiler contexts: it imports every
    implementation it has (numba.np.arraymath, which imports scipy.linalg; typed containers,
    random generators, polynomials, ...), installs their registries and loads third-party
    extensions.  That is what lowering needs, and it took about 0.2 s of every process that only
    loads the kernels (every workflow job; docs/performance.md, section 4).  Loading a cached
    function needs none of it: its machine code is linked already, and only numba's runtime (the
    reference counting its arrays use) must be set up.  A process that compiles anything later
    still gets the refresh from numba's compiler, which makes it itself.  Only crmsim's kernels use
    this cache, so numba functions of other code load as numba loads them.
    """

    def load_overload(self, sig, target_context):
        if not _CACHE_HOOKS:                   # a numba whose cache is built otherwise: its own way
            return super().load_overload(sig, target_context)
        rtsys.initialize(target_context)
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)


# the two pieces of numba's cache that load_overload calls besides the refresh (numba's own code since
# 0.4x); should a numba release rename them, kernels load the way numba loads them
_CACHE_HOOKS = all(hasattr(FunctionCache, name) for name in ("_guard_against_spurious_io_errors", "_load_overload"))


class _LazyKernelCache:
    """A kernel's :class:`_KernelCache`, made the first time the dispatcher (or :func:`in_cache`) uses it.

    Making one looks up and tries its folder (directory checks and a test file), and the kernel modules
    decorate about a hundred functions while a process calls a few of them: made at import, the caches
    took about 40 ms of every process that imports the kernels (docs/performance.md, section 5).
    Everything else is the made cache's: numba reads ``load_overload``, ``save_overload``, ``flush`` and
    ``cache_path`` through this object as it would on the cache itself.
    """

    __slots__ = ("_py_func", "_made")

    def __init__(self, py_func):
        self._py_func = py_func
        self._made = None

    def _get(self) -> _KernelCache:
        if self._made is None:
            with _LAZY_LOCK:                  # a chunk's threads may reach a kernel's first call together
                if self._made is None:
                    with _kernel_cache():
                        self._made = _KernelCache(self._py_func)
        return self._made

    def __getattr__(self, name):
        return getattr(self._get(), name)


_LAZY_LOCK = threading.Lock()


def _with_kernel_cache(dispatcher):
    """``dispatcher`` caching through :class:`_KernelCache` in ``KERNEL_CACHE_DIR`` (what numba's
    ``cache=True`` would do with its own cache class), the cache made when first used
    (:class:`_LazyKernelCache`); a plain function (``NUMBA_DISABLE_JIT``) as it is."""
    if hasattr(dispatcher, "enable_caching"):
        dispatcher._cache = _LazyKernelCache(dispatcher.py_func)
    return dispatcher


class _CollectorPausedWhileCompiling(numba_event.Listener):
    """CPython's cyclic garbage collector paused while numba compiles a crmsim kernel, callees included.

    numba's compiler makes millions of short-lived objects (IR, types, LLVM IR values), and the collector,
    started by allocation counts, walks them again and again while finding little to free: paused, either
    kernel group's cold compile takes about a tenth less time, for about 100-140 MB more peak memory
    while it runs (docs/performance.md, section 4).  The collector resumes, if it was on, when the outermost
    compile ends, by an error too (numba's compile event ends in a ``finally``).  Compiles hold numba's
    global compiler lock, so the events of a process nest one compile inside the other; compiles of
    other code's numba functions are left as they are unless a kernel's compile calls them.
    """

    def __init__(self):
        self._depth = 0
        self._resume = False

    def on_start(self, event):
        if not self._depth:
            dispatcher = (event.data or {}).get("dispatcher")
            if not getattr(dispatcher, "_crmsim_kernel", False):
                return
            self._resume = gc.isenabled()
            gc.disable()
        self._depth += 1

    def on_end(self, event):
        if not self._depth:
            return
        self._depth -= 1
        if not self._depth and self._resume:
            gc.enable()


_COLLECTOR_PAUSE = _CollectorPausedWhileCompiling()
numba_event.register("numba:compile", _COLLECTOR_PAUSE)


def njit(*args, **kwargs):
    """``numba.njit`` with crmsim's defaults (see module docstring), cached in ``KERNEL_CACHE_DIR``, compiled
    with the garbage collector paused (:class:`_CollectorPausedWhileCompiling`).

    ``python_callable=False`` marks a function that only other kernels call: numba then builds none of
    the wrappers through which Python (and first-class function values) would call it, a few per cent of
    a cold compile (docs/performance.md, section 4).  Calling such a function from Python raises numba's
    error; what kernels compile from it is the same.
    """
    opts = dict(_DEFAULTS)
    opts.update(kwargs)
    cache = opts.pop("cache")
    if not opts.pop("python_callable", True):
        opts.update(no_cpython_wrapper=True, no_cfunc_wrapper=True)

    def decorate(func):
        dispatcher = numba.njit(**opts)(func)
        if hasattr(dispatcher, "py_func"):              # a dispatcher, not NUMBA_DISABLE_JIT's plain function
            dispatcher._crmsim_kernel = True
        return _with_kernel_cache(dispatcher) if cache else dispatcher

    if args and callable(args[0]) and len(args) == 1 and not kwargs:
        return decorate(args[0])
    if args:
        raise TypeError("crmsim's njit takes options by keyword only")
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
