"""Batch speed: run-samples per second per core, 2-thread scaling, per-chunk process overhead.

Mini-study: D draws x 4 schemes (SINS, SRM 60, CRM 60/120, CRM 60/180) on the stationary (60 s)
and ballistic (36.5 s) trajectories at 1 kHz, paper Table 1 IMU drawn from its distribution.
Prints medians of --reps repetitions of the navigation of all draws (the truth is built once per
setting and reported separately), for 1 and 2 threads, and the single-run path for comparison.

Usage: python benchmarks/bench_batch.py [--draws 256] [--reps 5]
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

import machine  # benchmarks/machine.py: where this ran


def _timed(f) -> float:
    a = time.perf_counter()
    f()
    return time.perf_counter() - a


def _interleaved_medians(work, set_threads, reps) -> dict:
    """Median seconds of work() at 1 and 2 threads, the repetitions interleaved so that a drift of the
    shared machine's speed hits both alike and the speed-up ratio stays fair (a warm-up at each first)."""
    ts = {1: [], 2: []}
    for threads in ts:
        set_threads(threads)
        work(warm_up=True)
    for _ in range(reps):
        for threads in ts:
            set_threads(threads)
            ts[threads].append(_timed(work))
    return {t: statistics.median(v) for t, v in ts.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--draws", type=int, default=256)
    ap.add_argument("--reps", type=int, default=5)
    args = ap.parse_args()

    import numba

    from crmsim import batch, config, plan, run
    from crmsim.kernels import lanes

    cfg = config.validate_config({
        "seed": 1, "imu_models": {"t1": {"spec": "paper_table1", "distribution": "normal"}},
        "studies": {"mini": {"trajectories": ["stationary", "ballistic"], "duration_s": {"stationary": 60},
                             "imu_models": ["t1"], "draws": args.draws,
                             "schemes": [{"scheme": "sins"}, {"scheme": "srm", "omega_r1_dps": [60]},
                                         {"scheme": "crm", "omega_r1_dps": [60], "k": [2, 3]}]}}})
    table = plan.expand_config(cfg)
    print(machine.describe())
    print(f"{len(table)} runs; lanes per tile {lanes.LANES}; numba threads available {numba.config.NUMBA_NUM_THREADS}")
    # truth once per setting (what every chunk pays once)
    t0 = time.perf_counter()
    truths = {}
    for key, g in table.groupby(["trajectory", "scheme", "omega_r2_dps"]):
        truths[key] = batch._setting_truth(g.iloc[0])
    t_truth = time.perf_counter() - t0
    run_samples = int(sum(len(g) * truths[k].n for k, g in table.groupby(["trajectory", "scheme", "omega_r2_dps"])))
    print(f"truth for {len(truths)} settings: {t_truth:.2f} s")
    opts = batch.options_from_config(cfg)
    # the navigation kernel alone (truth prepared): what the <= 20 ns target is about
    from crmsim import imu
    spec = batch._spec_for(cfg["imu_models"], "t1")
    draws = [imu.draw_imu(spec, 1, d) for d in range(args.draws)]
    def navigate_all(warm_up=False):
        if warm_up:
            run.navigate_draws(next(iter(truths.values())), draws[:2])      # JIT load
            return
        for tr in truths.values():
            run.navigate_draws(tr, draws)

    kernel = _interleaved_medians(navigate_all, numba.set_num_threads, args.reps)
    for threads in (1, 2):
        print(f"navigation kernel, {threads} thread(s): {kernel[threads]:.2f} s median of {args.reps} -> "
              f"{1e9 * kernel[threads] * threads / run_samples:.1f} ns per run-sample per core")
    print(f"navigation kernel 2-thread speed-up: {kernel[1] / kernel[2]:.2f}x")
    # where the kernel's time goes: one setting (ballistic CRM 60/120), 1 thread, min of reps
    numba.set_num_threads(1)
    key = next(k for k in truths if k[0] == "ballistic" and k[1] == "crm" and k[2] == 120)
    tr = truths[key]
    quiet = [imu.draw_imu(spec.only("bias", "scale_factor", "installation"), 1, d) for d in range(args.draws)]

    def per_run_sample(ds, **kw):
        run.navigate_draws(tr, ds[:2], **kw)
        best = min(_timed(lambda: run.navigate_draws(tr, ds, **kw)) for _ in range(args.reps))
        return 1e9 * best / (len(ds) * tr.n)

    full = per_run_sample(draws)
    no_err = per_run_sample(draws, error_rate_hz=1.0)
    bare = per_run_sample(quiet, error_rate_hz=1.0)
    print(f"breakdown (ballistic CRM 60/120, 1 thread, min of {args.reps}): {full:.1f} ns per run-sample = "
          f"navigation {bare:.1f} + white noise (6 normals) {no_err - bare:.1f} + errors at 100 Hz {full - no_err:.1f}")
    def run_table(warm_up=False):
        batch.run(table[table.draw < 2] if warm_up else table, opts)

    def set_batch_threads(threads):
        opts.threads = threads

    timings = _interleaved_medians(run_table, set_batch_threads, args.reps)
    for threads in (1, 2):
        print(f"batch.run (truth + navigation + tables), {threads} thread(s): {timings[threads]:.2f} s median of "
              f"{args.reps} -> {1e9 * timings[threads] * threads / run_samples:.1f} ns per run-sample per core, "
              f"{run_samples / timings[threads] / 1e6:.1f} M run-samples/s")
    print(f"batch.run 2-thread speed-up: {timings[1] / timings[2]:.2f}x (truths built on threads too)")
    # single-run path on the same runs (a few of them)
    from crmsim import platform, trajectory
    sample = table.sample(8, random_state=0)
    ts = []
    for _, r in sample.iterrows():
        sch = platform.make_scheme(r.scheme, None if r.scheme == "sins" else r.omega_r1_dps,
                                   omega_r2_dps=r.omega_r2_dps if r.scheme == "crm" else None)
        a = time.perf_counter()
        res = run.simulate(trajectory.load_trajectory(r.trajectory), sch, imu=spec, draw=int(r.draw),
                           study_seed=1, duration=None if np.isnan(r.duration_s) else r.duration_s)
        ts.append((time.perf_counter() - a) / res.samples)
    print(f"single-run path (truth + navigation per run): {1e9 * statistics.median(ts):.1f} ns per sample")
    # per-chunk process overhead: a fresh interpreter doing what a workflow chunk job does
    # (workflow/scripts/simulate.py: imports, freeze_heap, pipeline.run_chunk on one tiny chunk whose rows it
    # is given, as the job gets them as params; it loads the cached kernels and writes both Parquet files),
    # timed from start to exit. Snakemake's own preamble (about 0.2 s) is not in it
    with tempfile.TemporaryDirectory() as d:
        from crmsim import pipeline

        chunk_cfg = config.validate_config({
            "seed": 1, "imu_models": {"t1": {"spec": "paper_table1"}},
            "studies": {"o": {"trajectories": ["stationary"], "duration_s": {"stationary": 0.01}, "imu_models": ["t1"],
                              "draws": 1, "schemes": [{"scheme": "crm", "omega_r1_dps": [60], "k": [2]}]}}})
        p = plan.assign_chunks(plan.expand_config(chunk_cfg), 1e9)
        job = Path(d) / "job.json"
        job.write_text(json.dumps({"rows": pipeline.chunk_rows(p, p.chunk.iloc[0]),
                                   "imu_models": chunk_cfg["imu_models"], "options": batch.run_options(chunk_cfg)}))
        code = textwrap.dedent(f"""
            import json
            from crmsim import pipeline, process
            process.freeze_heap()
            job = json.loads(open({str(job)!r}).read())
            pipeline.run_chunk(job["rows"], job["imu_models"], job["options"], {d!r} + "/runs.parquet",
                               {d!r} + "/ts.parquet", threads=1)
            process.freeze_heap()
        """)
        # what a process pays that runs one numba function from numba's own cache: numba's import and
        # the initialisation of its compiler context, which numba performs before a cache hit too (it
        # imports scipy.linalg where scipy is installed). crmsim's kernels load without that
        # initialisation (crmsim._jit), so the per-chunk figure can lie below this one
        floor_module = Path(d) / "floor_kernel.py"
        floor_module.write_text("import numba\n\n\n@numba.njit(cache=True)\ndef one(x):\n    return x + 1.0\n")
        floor_code = f"import sys; sys.path.insert(0, {d!r}); import floor_kernel; floor_kernel.one(1.0)"
        for c in (code, floor_code):
            subprocess.run([sys.executable, "-c", c], check=True)  # warm the caches
        over, floor = [], []
        for _ in range(5):              # interleaved: a drift of the machine's speed hits both alike
            for c, ts in ((code, over), (floor_code, floor)):
                a = time.perf_counter()
                subprocess.run([sys.executable, "-c", c], check=True)
                ts.append(time.perf_counter() - a)
    print(f"per-chunk process overhead (imports, cached JIT load, one tiny chunk, Parquet write, exit): "
          f"{statistics.median(over):.2f} s median of 5; one function from numba's own cache (import, call, "
          f"exit): {statistics.median(floor):.2f} s")


if __name__ == "__main__":
    main()
