"""Study scale: a 76,800-run study of 60 s runs at 1 kHz through the real CLI, timed end to end.

The grid: stationary 60 s, CRM at 10 values of omega_r1 (15-150 deg/s) x 30 values of K (0.25-7.5),
256 paired draws of the paper's Table 1 IMU drawn from its distribution: 300 settings x 256 draws =
76,800 runs, 4.6e9 run-samples.  Runs ``crmsim batch CONFIG --out TMP --threads N`` in a fresh process
(imports, cached kernels, truth per setting, navigation, per-chunk Parquet files, consolidation),
then reads ``runs.parquet`` back with pandas and checks that every run is there and finished.

Usage: python benchmarks/bench_scale.py [--draws 256] [--threads 2] [--keep DIR]
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import machine  # benchmarks/machine.py: where this ran
from study_run import batch_command

OMEGA_R1_DPS = [15.0 * i for i in range(1, 11)]
K_VALUES = [0.25 * i for i in range(1, 31)]


def scale_config(draws: int) -> dict:
    return {
        "seed": 1,
        "imu_models": {"t1": {"spec": "paper_table1", "distribution": "normal"}},
        "studies": {"scale": {"trajectories": ["stationary"], "duration_s": {"stationary": 60},
                              "imu_models": ["t1"], "draws": int(draws),
                              "schemes": [{"scheme": "crm", "omega_r1_dps": OMEGA_R1_DPS, "k": K_VALUES}]}},
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--draws", type=int, default=256)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--keep", default=None, help="write the results here instead of a temporary folder")
    args = ap.parse_args()

    import pandas as pd

    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="crmsim_scale_"))
    work.mkdir(parents=True, exist_ok=True)
    cmd, out = batch_command(scale_config(args.draws), work, "scale", args.threads)
    print(machine.describe(args.threads))
    print(" ".join(cmd[1:]))
    a = time.perf_counter()
    subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - a
    runs = pd.read_parquet(out / "scale" / "runs.parquet")
    n_runs = len(OMEGA_R1_DPS) * len(K_VALUES) * args.draws
    if len(runs) != n_runs or runs.run_id.nunique() != n_runs:
        raise SystemExit(f"expected {n_runs} distinct runs, read {len(runs)} ({runs.run_id.nunique()} distinct)")
    run_samples = float(runs.samples.sum())
    print(f"{len(runs)} runs ({(runs.status == 'ok').sum()} ok, {(runs.status == 'diverged').sum()} diverged), "
          f"{run_samples:.3g} run-samples, {len(list((out / 'scale' / 'runs').rglob('*.parquet')))} chunk files")
    print(f"wall time {wall:.1f} s ({wall / 60:.2f} min) on {args.threads} thread(s): "
          f"{run_samples / wall / 1e6:.1f} M run-samples/s, "
          f"{1e9 * wall * args.threads / run_samples:.1f} ns per run-sample per core, everything included")
    if not args.keep:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
