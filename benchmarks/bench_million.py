"""A million-run study end to end: `crmsim batch`, consolidation, and reading it back with pandas and DuckDB.

The grid: the four trajectories (stationary, yaw_manoeuvre, accel_decel, ballistic) at their default
lengths, SINS, SRM 60 deg/s and CRM 60 deg/s at 23 values of K: 100 settings, ``--runs`` / 100 paired
draws of the paper's Table 1 IMU drawn from its distribution.  Default: 10^6 runs (about 1.5e11
run-samples); ``--runs 100000 --duration 10`` is the scaled-down version (every trajectory 10 s long),
a few minutes on 2 cores.

Runs ``crmsim batch CONFIG --out DIR --threads N`` in a fresh process, which writes one Parquet file
per chunk as it goes (memory bounded by a chunk, not by the study) and consolidates them into
``runs.parquet``; then reads that file back with pandas (every row, checked) and with DuckDB (a
median per K without loading the table).  Prints the machine line, wall times and the peak resident
set of the batch process and of the readers.

Usage: python benchmarks/bench_million.py [--runs 1000000] [--duration S] [--threads 2] [--keep DIR]
"""
from __future__ import annotations

import argparse
import resource
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import machine  # benchmarks/machine.py: where this ran
from study_run import batch_command

TRAJECTORIES = ["stationary", "yaw_manoeuvre", "accel_decel", "ballistic"]
K_VALUES = [-5, -4, -3, -2, "-3/2", "-2/3", "-1/3", "1/3", "2/3", "3/2", 2, 3, 4, 5, "5/2", "7/2", "9/2", 6, 7, 8,
            -6, -7, -8]
SETTINGS_PER_TRAJECTORY = 2 + len(K_VALUES)          # SINS, SRM 60 and the CRM grid


def million_config(runs: int, duration: float | None) -> dict:
    draws = max(1, runs // (SETTINGS_PER_TRAJECTORY * len(TRAJECTORIES)))
    study = {"trajectories": TRAJECTORIES, "imu_models": ["t1"], "draws": draws,
             "schemes": [{"scheme": "sins"}, {"scheme": "srm", "omega_r1_dps": [60]},
                         {"scheme": "crm", "omega_r1_dps": [60], "k": K_VALUES}]}
    if duration is not None:
        study["duration_s"] = {t: float(duration) for t in TRAJECTORIES}
    return {"seed": 1, "imu_models": {"t1": {"spec": "paper_table1", "distribution": "normal"}},
            "studies": {"million": study}}


def _peak_mb(who) -> float:
    """Peak resident set (MB) of this process or of its finished children (Linux reports kB)."""
    return resource.getrusage(who).ru_maxrss / 1024.0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=1_000_000)
    ap.add_argument("--duration", type=float, default=None, help="length of every trajectory (s); default its own")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--keep", default=None, help="write the results here instead of a temporary folder")
    args = ap.parse_args()

    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="crmsim_million_"))
    work.mkdir(parents=True, exist_ok=True)
    cfg = million_config(args.runs, args.duration)
    n_runs = SETTINGS_PER_TRAJECTORY * len(TRAJECTORIES) * cfg["studies"]["million"]["draws"]
    cmd, out = batch_command(cfg, work, "million", args.threads)
    print(machine.describe(args.threads))
    print(f"{n_runs} runs: {len(TRAJECTORIES)} trajectories x {SETTINGS_PER_TRAJECTORY} settings x "
          f"{cfg['studies']['million']['draws']} draws; " + " ".join(cmd[1:]))
    a = time.perf_counter()
    subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - a
    batch_peak = _peak_mb(resource.RUSAGE_CHILDREN)
    path = out / "million" / "runs.parquet"
    chunks = len(list((out / "million" / "runs").rglob("*.parquet")))
    print(f"crmsim batch: {wall:.1f} s ({wall / 60:.2f} min) wall on {args.threads} thread(s), {chunks} chunk files, "
          f"runs.parquet {path.stat().st_size / 1e6:.1f} MB; peak resident set of the batch process "
          f"{batch_peak:.0f} MB")

    import pandas as pd

    a = time.perf_counter()
    runs = pd.read_parquet(path)
    t_pandas = time.perf_counter() - a
    if len(runs) != n_runs or runs.run_id.nunique() != n_runs:
        raise SystemExit(f"expected {n_runs} distinct runs, read {len(runs)} ({runs.run_id.nunique()} distinct)")
    run_samples = float(runs.samples.sum())
    print(f"pandas: {len(runs)} rows x {runs.shape[1]} columns in {t_pandas:.1f} s "
          f"({(runs.status == 'ok').sum()} ok, {(runs.status == 'diverged').sum()} diverged), "
          f"{run_samples:.3g} run-samples: {1e9 * wall * args.threads / run_samples:.1f} ns per run-sample per "
          "core, everything included")
    del runs
    try:
        import duckdb
    except ImportError:
        print("duckdb: not installed (it is in the [test] extra)")
    else:
        a = time.perf_counter()
        med = duckdb.sql(f"SELECT trajectory, K, median(ph_final_m) AS m FROM read_parquet('{path}') "
                         "WHERE scheme = 'crm' GROUP BY trajectory, K ORDER BY trajectory, m").df()
        t_duck = time.perf_counter() - a
        best = med.groupby("trajectory").head(1)
        print(f"duckdb: median final horizontal error per (trajectory, K) in {t_duck:.2f} s; best K: "
              + ", ".join(f"{r.trajectory} {r.K:g} ({r.m:.3g} m)" for r in best.itertuples()))
    print(f"peak resident set of this process (pandas and DuckDB reading): {_peak_mb(resource.RUSAGE_SELF):.0f} MB")
    if not args.keep:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
