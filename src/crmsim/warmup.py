"""Compile the numba kernels ahead of their first use, the independent groups in parallel processes.

numba compiles a process's kernels one after the other, and the lane navigation
kernel alone takes most of a cold start.  The truth kernels do not call it and
it does not call them, so each group is compiled in a process of its own: the
cold start then lasts as long as its longest group, not their sum.  Each process
writes its machine code to the numba cache (``NUMBA_CACHE_DIR`` if set, which the
processes inherit), where every later process loads it.

The lane kernel is compiled on a synthetic truth (arrays of the types and
layouts ``run.build_truth`` makes), so it needs no truth kernel.

A process that navigates loads the lane kernel from the cache and leaves its
compilation to a fresh process (``run_lanes_from_cache``): where the lane kernel
was compiled, it runs its noise generator about four times slower than where
it was loaded (docs/performance.md, section 4).
"""
from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np


def compile_truth() -> float:
    """Compile the truth kernels of both trajectory kinds (segments, ballistic); seconds taken."""
    from . import platform, run, trajectory

    t0 = time.perf_counter()
    for name in ("stationary", "ballistic"):
        run.build_truth(trajectory.load_trajectory(name), platform.make_scheme("crm", 60, k=2), 1000.0, 0.02)
    return time.perf_counter() - t0


def _synthetic_truth(n: int = 20):
    """A Truth of n samples at rest at 45 deg latitude: the array types the lane kernel is compiled for."""
    from . import platform, run, trajectory

    rows = np.zeros((n + 1, 3))
    pos = rows.copy()
    pos[:, 0] = np.radians(45.0)
    return run.Truth(trajectory=trajectory.load_trajectory("stationary"), scheme=platform.make_scheme("crm", 60, k=2),
                     rate_hz=1000.0, earth="full", att=rows.copy(), vel=rows.copy(), pos=pos,
                     enc=np.zeros((n + 1, 2)), dth=np.zeros((n, 3)), dv=np.zeros((n, 3)))


def _synthetic_draws():
    """Two draws of the paper's Table 1 IMU: the draw inputs the lane kernel is compiled for."""
    from . import imu

    spec = imu.load_imu_spec("paper_table1")
    return [imu.draw_imu(spec, 0, d) for d in range(2)]


@contextlib.contextmanager
def _one_lanes_compile_at_a_time():
    """An exclusive lock on ``lanes.lock`` in the kernels' cache folder while the lane kernel compiles.

    Several processes may find the lane kernel missing at once (a workflow's DAG build has started one
    compile, and its ``compile_kernels`` job starts another; two batches on a cold cache): each would
    spend the whole compile on the same machine code.  Under this lock the first compiles, and the others,
    once it is theirs, load what it stored.  Where the folder cannot be made or locks are not available
    (no ``fcntl``), compiles go on side by side as before.
    """
    from ._jit import KERNEL_CACHE_DIR

    try:
        import fcntl

        os.makedirs(KERNEL_CACHE_DIR, exist_ok=True)
        lock = open(os.path.join(KERNEL_CACHE_DIR, "lanes.lock"), "a")
    except (ImportError, OSError):
        yield
        return
    with lock:                              # closing the file releases the lock, by an error too
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield


def compile_lanes() -> float:
    """Compile the lane navigation kernel (batch and single runs) in this process, or load it where another
    process compiled it while this one waited (``_one_lanes_compile_at_a_time``); seconds taken."""
    from . import run

    global _compiling_lanes
    t0 = time.perf_counter()
    with _one_lanes_compile_at_a_time():
        _compiling_lanes = True
        try:
            run.navigate_draws(_synthetic_truth(), _synthetic_draws())
        finally:
            _compiling_lanes = False
    return time.perf_counter() - t0


_compiling_lanes = False        # compile_lanes is running: the lane kernel compiles here
_lanes_process = None           # the process compiling the lane kernel for this one (start_lanes_compile)
_lanes_checked = False          # start_lanes_compile has looked at the cache once in this process
_lanes_ready = False            # run_lanes_from_cache has made sure of the cached kernel in this process


def lanes_cached() -> bool:
    """Whether this process holds, or numba's cache stores, the lane kernel for the types every run
    passes it (those of ``_synthetic_truth``); nothing is loaded or compiled to find out."""
    from . import run
    from ._jit import in_cache
    from .kernels import lanes as klanes

    args, _ = run.lane_kernel_args(_synthetic_truth(), _synthetic_draws(), epoch_truth=False)
    return in_cache(klanes.navigate_tiles, (*args, 0, 0))


def start_lanes_compile() -> bool:
    """Where numba's cache lacks the lane kernel, start compiling it in a fresh process now, so that it
    compiles while this process builds its truths (the truth kernels compile here, side by side with
    it); ``run_lanes_from_cache`` waits for it.  For entry points that will navigate (a batch, a single
    run); True if a process was started."""
    global _lanes_process, _lanes_checked
    if _compiling_lanes or _lanes_checked:
        return False
    _lanes_checked = True
    if lanes_cached():
        return False
    # its output is not read: a process that exits before it navigates (an error in its input) leaves the
    # compile to finish for the next one, and the child must not write to a pipe nobody reads any more
    _lanes_process = _group_process("lanes", stdout=subprocess.DEVNULL)
    return True


def run_lanes_from_cache(kernel, *args):
    """``kernel(*args)`` for the lane navigation kernel, with machine code loaded from numba's cache.

    Where the cache lacks it, a fresh process compiles it first (``python -m crmsim.warmup lanes``), or
    the one ``start_lanes_compile`` started.  In the process that compiles it, the kernel draws its normals
    through the scalar code of the generator's out-of-line functions, not the vectorised copy its cached
    machine code holds (docs/performance.md, section 4): on a 2-core AVX2 machine six normals per
    run-sample took 91 instead of 24 ns.  If that process fails or the cache cannot be written, the
    kernel compiles here (a failure then shows its own error)."""
    global _lanes_process, _lanes_ready
    from ._jit import in_cache

    if not _lanes_ready:
        # once per process: the look at numba's index costs about 0.4 ms, and every call has the types
        # of the first (those of _synthetic_truth, tests/test_warmup.py)
        if _lanes_process is not None:
            _lanes_process.communicate()
            _lanes_process = None
        if not _compiling_lanes and not in_cache(kernel, args):
            _group_process("lanes").communicate()
        _lanes_ready = not _compiling_lanes
    return kernel(*args)


def _group_process(name: str, stdout=subprocess.PIPE) -> subprocess.Popen:
    """``python -m crmsim.warmup NAME`` in a fresh interpreter that imports this very package (its folder
    first on PYTHONPATH) and shares this process's numba cache (the environment is inherited); it prints
    the seconds it took to ``stdout``."""
    env = dict(os.environ)
    here = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([here] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return subprocess.Popen([sys.executable, "-m", "crmsim.warmup", name], stdout=stdout, text=True, env=env)


GROUPS = {"lanes": compile_lanes, "truth": compile_truth}   # longest first


def compile_all(processes: int = 2) -> dict:
    """Compile (or load from the cache) every kernel group; name -> seconds, as each process measured it.

    processes: how many groups compile at once.  1: one after the other, in this process.  More: every
    group in a fresh interpreter of its own (``python -m crmsim.warmup GROUP``), up to ``processes`` at
    a time, so that this process holds no kernel it compiled itself (see ``run_lanes_from_cache``).
    Interpreters, not multiprocessing children: a spawned child re-runs the parent's main script, which
    in a Snakemake job is the job itself.

    Where the cache holds the lane kernel already (a warm cache: every study after the first), the
    groups run here whatever ``processes`` is: they then load rather than compile, which costs less
    than starting an interpreter (a fresh interpreter importing the kernels takes about a second),
    and this process compiles nothing of the lane group.  A truth group missing from such a cache
    compiles here, as long as it would in a process of its own."""
    if processes <= 1 or lanes_cached():
        return {name: f() for name, f in GROUPS.items()}
    names = list(GROUPS)
    took = {}
    for first in range(0, len(names), processes):
        procs = {name: _group_process(name) for name in names[first:first + processes]}
        for name, p in procs.items():
            out, _ = p.communicate()
            if p.returncode != 0:
                raise RuntimeError(f"compiling the {name} kernels failed (exit status {p.returncode})")
            took[name] = float(out.split()[-1])
    return took


if __name__ == "__main__":
    # through the package's module, not this __main__ copy of it: run_lanes_from_cache reads that module's flag
    from crmsim import warmup

    print(f"{warmup.GROUPS[sys.argv[1]]():.3f}")
