"""Speed of one fused run (truth + IMU + errors + navigation + statistics).

Prints: cold-compile and cached-load times of the kernels (fresh processes with
a private NUMBA_CACHE_DIR), then ns per IMU sample per core for whole runs,
medians of >= 5 repetitions after warm-up, and the split between truth
generation and navigation.  Usage: python benchmarks/bench_single.py [--reps N]
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import machine  # benchmarks/machine.py: where this ran

WARM = ("from crmsim import run, platform, trajectory, imu;"
        "t=run.build_truth(trajectory.load_trajectory('stationary'), platform.make_scheme('crm',60,k=2),1000.,0.01);"
        "run.navigate_draw(t, imu.draw_imu(imu.load_imu_spec('paper_table1'),0,0));"
        "t=run.build_truth(trajectory.load_trajectory('ballistic'), platform.make_scheme('crm',60,k=2),1000.,0.01);"
        "run.measured_increments(t, imu.draw_imu(imu.IDEAL,0,0))")


def _time_process(code: str, env: dict) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, env=env)
    return time.perf_counter() - t0


def compile_times():
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        base = _time_process("import crmsim.run, crmsim.platform, crmsim.trajectory, crmsim.imu", env)
        cold = _time_process(WARM, env)
        cached = [_time_process(WARM, env) for _ in range(3)]
    return base, cold, statistics.median(cached)


def parallel_compile_time():
    """Cold compile as the workflow's compile_kernels job does it: the kernel groups side by side
    (crmsim.warmup.compile_all, two processes); None where crmsim has no warmup module."""
    try:
        import crmsim.warmup  # noqa: F401
    except ImportError:
        return None
    with tempfile.TemporaryDirectory() as cache:
        return _time_process("from crmsim import warmup; warmup.compile_all(2)", dict(os.environ, NUMBA_CACHE_DIR=cache))


def run_times(reps: int):
    from crmsim import imu, platform, run, trajectory

    spec = imu.load_imu_spec("paper_table1")
    cases = [("stationary", 60.0), ("ballistic", None), ("yaw_manoeuvre", None)]
    rows = []
    for name, dur in cases:
        tr = trajectory.load_trajectory(name)
        sch = platform.make_scheme("crm", 60, k=2)
        run.simulate(tr, sch, imu=spec, duration=dur)  # warm-up
        tt, tn, tot = [], [], []
        for r in range(reps):
            run._ballistic_flight.cache_clear()      # a single run pays for its flight: no reuse across reps
            t0 = time.perf_counter()
            truth = run.build_truth(tr, sch, 1000.0, dur)
            t1 = time.perf_counter()
            run.navigate_draw(truth, imu.draw_imu(spec, 0, r))
            t2 = time.perf_counter()
            tt.append(t1 - t0)
            tn.append(t2 - t1)
            tot.append(t2 - t0)
        n = truth.n
        rows.append((name, n, 1e9 * statistics.median(tt) / n, 1e9 * statistics.median(tn) / n,
                     1e9 * statistics.median(tot) / n))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--skip-compile", action="store_true")
    args = ap.parse_args()
    print(machine.describe())
    if not args.skip_compile:
        base, cold, cached = compile_times()
        print(f"import only: {base:.2f} s; cold compile + import: {cold:.2f} s; cached load + import: {cached:.2f} s "
              f"(kernel compile ~{cold - base:.2f} s, cached kernel load ~{cached - base:.2f} s)")
        par = parallel_compile_time()
        if par is not None:
            print(f"cold compile of the kernel groups in 2 processes (crmsim.warmup, as compile_kernels): {par:.2f} s")
    print(f"{'trajectory':<15}{'samples':>9}{'truth ns/s':>12}{'nav ns/s':>10}{'fused ns/s':>12}   (medians of {args.reps}, paper_table1 IMU, CRM 60/120, 1 kHz)")
    for name, n, a, b, c in run_times(args.reps):
        print(f"{name:<15}{n:>9}{a:>12.1f}{b:>10.1f}{c:>12.1f}")


if __name__ == "__main__":
    main()
