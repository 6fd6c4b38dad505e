"""Process-level settings for crmsim's short-lived worker processes (a workflow chunk job, the CLI).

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


def freeze_heap() -> None:
    """Move every object alive now into the collector's permanent generation (``gc.freeze``).

    Call it where a process's long-lived state is complete (after the imports
    and kernel loads of a job) and once more just before the process ends.
    Objects created later are collected as usual.  (No collection first: a full
    collection over the heap is the very cost this avoids.)
    """
    gc.freeze()
