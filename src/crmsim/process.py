"""Process-level settings for crmsim's short-lived worker processes (a workflow chunk job, the CLI),
:func:`forked_map`, which spreads independent pieces of one job over forked processes, and
:func:`share_out`, which hands pieces that release the GIL to threads as they become free.

A chunk job imports pandas, pyarrow and numba and loads the compiled kernels:
a heap of some hundred thousand long-lived container objects.  CPython's
cyclic garbage collector walks all of them at every full collection, and
once more as the interpreter exits; on these machines that final walk took
0.2-0.3 s of a 1.1-1.4 s chunk job (measured: time from the script's last
statement to the process's exit, 0.25 s before, 0.03 s after
``freeze_heap``).  Freezing does not change what is computed: it only keeps
the objects alive at that moment out of later collections (they live until
the process ends anyway).  Any garbage not yet collected at that moment is
kept too, which is why this is for processes that end after one job, not for
a long-lived session.
"""
from __future__ import annotations

import gc
import multiprocessing
import sys
from typing import Callable


def freeze_heap() -> None:
    """Move every object alive now into the collector's permanent generation (``gc.freeze``).

    Call it where a process's long-lived state is complete (after the imports
    and kernel loads of a job) and once more just before the process ends.
    Objects created later are collected as usual.  (No collection first: a full
    collection over the heap is the very cost this avoids.)
    """
    gc.freeze()


def fork_processes(requested: int, n_items: int) -> int:
    """How many processes :func:`forked_map` uses: at most one per item, and 1 where processes cannot be
    forked (other than on Linux, a forked process that touches the GUI or Objective-C runtimes may crash)."""
    if not sys.platform.startswith("linux") or "fork" not in multiprocessing.get_all_start_methods():
        return 1
    return max(1, min(int(requested), int(n_items)))


# The task of the running forked_map: set just before its workers are forked, so that they inherit it and
# everything it refers to (a study's runs tables: tens of MB) instead of receiving a pickled copy each
_FORKED_TASK: Callable[[int], object] | None = None


def _run_forked(i: int):
    return _FORKED_TASK(i)


def forked_map(task: Callable[[int], object], n_items: int, processes: int = 1) -> list:
    """``[task(0), ..., task(n_items - 1)]``, computed in up to ``processes`` forked processes.

    For pieces of work that depend only on their index and on data already in memory (each figure of a
    report, each group's bootstrap): the results, and their order, are those of the plain loop, which is
    what runs where :func:`fork_processes` gives 1.  Only the index goes to a worker and only the result
    comes back (pickled).  Not re-entrant: inside a task, call it with ``processes=1``.  Fork only a
    process that runs no threads of its own at that moment (numba's parallel kernels have finished).
    """
    global _FORKED_TASK
    n = fork_processes(processes, n_items)
    if n == 1:
        return [task(i) for i in range(n_items)]
    from concurrent.futures import ProcessPoolExecutor

    _FORKED_TASK = task
    # The heap is frozen while the workers run: a worker's collections would otherwise walk, and write to,
    # every object it inherited (pandas, matplotlib, the study's tables), copying their pages from the
    # parent. Thawed again afterwards unless the process had frozen it itself (freeze_heap).
    thaw = gc.get_freeze_count() == 0
    gc.freeze()
    try:
        with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("fork")) as pool:
            return list(pool.map(_run_forked, range(n_items)))
    finally:
        _FORKED_TASK = None
        if thaw:
            gc.unfreeze()


def share_out(task, n: int, threads: int) -> None:
    """``task(i)`` for i = 0 .. n-1, each once, on ``threads`` threads (this one among them), each taking
    the next i as soon as it is done with one.  For tasks that release the GIL.  If a task raises, the
    threads take no more tasks, and the first exception is raised here once every thread has stopped."""
    import itertools
    import threading

    next_index = itertools.count()                    # next() on it is atomic under the GIL
    failures = []

    def work():
        try:
            for i in iter(next_index.__next__, None):
                if i >= n or failures:                # done, or another thread has failed: stop early
                    return
                task(i)
        except BaseException as exc:                  # re-raised in the calling thread
            failures.append(exc)

    helpers = [threading.Thread(target=work, daemon=True) for _ in range(threads - 1)]
    for h in helpers:
        h.start()
    work()
    for h in helpers:
        h.join()
    if failures:
        raise failures[0]
