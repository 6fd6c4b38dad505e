"""Compile the numba kernels ahead of their first use, the independent groups in parallel processes.

numba compiles a process's kernels one after the other, and the lane navigation
kernel alone takes most of a cold start.  The truth kernels do not call it and
it does not call them, so each group is compiled in a process of its own: the
cold start then lasts as long as its longest group, not their sum.  Each process
writes its machine code to the numba cache (``NUMBA_CACHE_DIR`` if set, which the
processes inherit), where every later process loads it.

The lane kernel is compiled on a synthetic truth (arrays of the types and
layouts ``run.build_truth`` makes), so it needs no truth kernel.
"""
from __future__ import annotations

import subprocess
import sys
import time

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


def compile_lanes() -> float:
    """Compile the lane navigation kernel (batch and single runs); seconds taken."""
    from . import imu, run

    t0 = time.perf_counter()
    spec = imu.load_imu_spec("paper_table1")
    run.navigate_draws(_synthetic_truth(), [imu.draw_imu(spec, 0, d) for d in range(2)])
    return time.perf_counter() - t0


GROUPS = {"lanes": compile_lanes, "truth": compile_truth}   # longest first


def compile_all(processes: int = 2) -> dict:
    """Compile (or load from the cache) every kernel group; name -> seconds, as each process measured it.

    processes: how many groups compile at once (1: one after the other, in this process).  The others run
    as fresh interpreters (``python -m crmsim.warmup GROUP``), not multiprocessing children: a spawned
    child re-runs the parent's main script, which in a Snakemake job is the job itself."""
    if processes <= 1:
        return {name: f() for name, f in GROUPS.items()}
    names = list(GROUPS)
    here, others = names[0], names[1:]
    procs = {name: subprocess.Popen([sys.executable, "-m", "crmsim.warmup", name], stdout=subprocess.PIPE,
                                    text=True) for name in others[: processes - 1]}
    took = {here: GROUPS[here]()}
    for name in others[processes - 1:]:
        took[name] = GROUPS[name]()
    for name, p in procs.items():
        out, _ = p.communicate()
        if p.returncode != 0:
            raise RuntimeError(f"compiling the {name} kernels failed (exit status {p.returncode})")
        took[name] = float(out.split()[-1])
    return took


if __name__ == "__main__":
    print(f"{GROUPS[sys.argv[1]]():.3f}")
