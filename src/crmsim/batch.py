"""Run table -> per-run statistics, at batch speed.

Structure: the truth (true motion and exact IMU increments) is built once per
setting (trajectory, scheme, rates, options) and shared by every draw of that
setting; the draws are navigated in lock-step SIMD lanes, tiles of lanes in
parallel (``run.navigate_draws``, kernels.lanes), each draw with its own noise
stream keyed by (study seed, draw id).  A draw's arithmetic does not depend on
its lane, tile or companions, and the single-run path runs the same kernel, so
results are bit-identical to ``crmsim.run.simulate`` whatever the thread count
or chunking.

Errors are accumulated on the fly (no full-rate error arrays are kept); a run
whose errors go non-finite or beyond ``divergence_bound_m`` is stopped and
kept with status "diverged" and the time it happened, and the batch goes on.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pyarrow as pa

from . import __version__, metrics, results
from .imu import draw_imu
from .platform import Scheme, make_scheme
from .plan import SETTING_COLUMNS, sort_plan
from .run import DEFAULT_DIVERGENCE_M, DEFAULT_ERROR_RATE_HZ, STATUS_NAMES, build_truth, navigate_draws
from .trajectory import load_trajectory
from .warmup import start_lanes_compile

if TYPE_CHECKING:                      # a chunk job (run_plan) never imports pandas: a third of its start-up
    import pandas as pd

DEFAULT_TIMESERIES_RATE_HZ = 10.0


@dataclass
class BatchOptions:
    imu_models: dict                      # name -> {spec, distribution}
    divergence_bound_m: float = DEFAULT_DIVERGENCE_M
    error_rate_hz: float = DEFAULT_ERROR_RATE_HZ
    timeseries_rate_hz: float = DEFAULT_TIMESERIES_RATE_HZ
    threads: int | None = None
    config_digest: str = ""


def _spec_for(models: dict, name: str):
    from .imu import resolve_model

    return resolve_model(models[name])


def scheme_of(row) -> "Scheme":
    """The rotation scheme of a plan row (a mapping: rates in deg/s plus the JSON scheme options)."""
    import json

    opts = json.loads(row.get("scheme_options", "{}") or "{}")
    kind = row["scheme"]
    if kind == "custom":
        return make_scheme(kind, spin_mode=row["spin"], **opts)
    return make_scheme(kind, None if kind == "sins" else row["omega_r1_dps"],
                       omega_r2_dps=row["omega_r2_dps"] if kind in ("crm", "crm_reversing") else None,
                       spin_mode=row["spin"], **opts)


def _setting_truth(row):
    sch = scheme_of(row)
    dur = None if math.isnan(row["duration_s"]) else row["duration_s"]
    return build_truth(load_trajectory(row["trajectory"]), sch, row["rate_hz"], dur, row["earth"])


def _setting_rows(columns: dict) -> list[np.ndarray]:
    """The row positions of each setting (SETTING_COLUMNS) of a plan's columns, settings in the order they
    first appear, positions ascending."""
    keys = zip(*(columns[c].tolist() for c in SETTING_COLUMNS))
    groups: dict = {}
    for i, key in enumerate(keys):
        # NaN (a trajectory's own length) equals itself here, as a missing value of a group key
        groups.setdefault(tuple(None if v != v else v for v in key), []).append(i)
    return [np.asarray(g, dtype=np.int64) for g in groups.values()]


def _settings_with_truth(columns: dict, threads: int):
    """(row positions, truth) per setting of a plan's columns, the truths built ``threads`` at a time.

    The truth kernels release the GIL, so building them on threads keeps every
    core busy through the serial part of a chunk; a few settings at a time bound
    the memory (a truth of 60 s at 1 kHz is ~8 MB).
    """
    from concurrent.futures import ThreadPoolExecutor

    groups = _setting_rows(columns)
    threads = max(1, int(threads))

    def truth_of(idx):
        return _setting_truth({c: columns[c][idx[0]] for c in SETTING_COLUMNS})

    with ThreadPoolExecutor(max_workers=threads) as pool:
        for i in range(0, len(groups), threads):
            batch_rows = groups[i:i + threads]
            yield from zip(batch_rows, pool.map(truth_of, batch_rows))


def run_plan(columns: dict, options: BatchOptions, progress=None) -> tuple[pa.Table, pa.Table]:
    """Simulate every run of a plan given as ``columns``, a numpy array per field of
    crmsim.results.PLAN_ROWS_SCHEMA (results.plan_columns, :func:`plan_rows`); return (runs, time series),
    tables of RUNS_SCHEMA and TIMESERIES_SCHEMA.

    The runs come in the plan's row order, each with its plan columns, the drawn IMU error values, the
    statistics columns, status, t_stop_s, samples and provenance; the time series setting by setting.
    ``progress(n_done)`` is called after each setting.  No pandas: what a chunk job runs.
    """
    import numba

    if options.threads:
        numba.set_num_threads(int(options.threads))
    start_lanes_compile()                 # on a cold cache, alongside the truths' compile
    columns = {f.name: columns[f.name] for f in results.PLAN_ROWS_SCHEMA}
    n = len(columns["run_id"])
    specs = {m: _spec_for(options.imu_models, m) for m in dict.fromkeys(columns["imu_model"].tolist())}
    imu_names = results.IMU_COLUMNS + results.NOISE_COLUMNS
    imu_values = np.full((n, len(imu_names)), np.nan)
    stats = np.full((n, len(metrics.QUANTITIES), len(metrics.STATS)), np.nan)
    status = np.empty(n, dtype=object)
    t_stop = np.full(n, np.nan)
    samples = np.zeros(n, dtype=np.int64)
    ts_parts = []                         # (run id, t, errors in output units) of each kept time series
    # a draw is the same in every setting (paired draws): realise it, and its result columns, once
    drawn: dict = {}                      # (imu_model, seed, draw) -> (ImuDraw, its column values)
    for idx, truth in _settings_with_truth(columns, numba.get_num_threads()):
        keys = list(zip(columns["imu_model"][idx].tolist(), columns["seed"][idx].tolist(),
                        columns["draw"][idx].tolist()))
        for key in keys:
            if key not in drawn:
                d = draw_imu(specs[key[0]], int(key[1]), int(key[2]))
                values = d.columns()
                drawn[key] = (d, [values[c] for c in imu_names])
        ts_mask = columns["timeseries"][idx].astype(bool)
        lr = navigate_draws(truth, [drawn[key][0] for key in keys], ts_mask=ts_mask,
                            timeseries_rate_hz=min(options.timeseries_rate_hz, truth.rate_hz / 2),
                            divergence_bound_m=float(options.divergence_bound_m), error_rate_hz=options.error_rate_hz)
        imu_values[idx] = [drawn[key][1] for key in keys]
        stats[idx] = lr.stats
        status[idx] = [STATUS_NAMES[int(s)] for s in lr.status]
        t_stop[idx] = lr.t_stop
        samples[idx] = truth.n
        scale = metrics.timeseries_scale()
        for d in np.flatnonzero(ts_mask):
            slot, m = lr.ts_slot[d], int(lr.n_ts[d])
            ts_parts.append((columns["run_id"][idx[d]], lr.ts_t[slot, :m], lr.ts_e[slot, :m] * scale))
        if progress is not None:
            progress(len(idx))
    out = dict(columns)
    out.update(zip(imu_names, imu_values.T))
    out.update(metrics.stats_columns(stats))
    out.update(status=status, t_stop_s=t_stop, samples=samples,
               config_digest=np.full(n, options.config_digest, dtype=object),
               crmsim_version=np.full(n, __version__, dtype=object))
    return results.table_of(out, results.RUNS_SCHEMA), results.timeseries_of(ts_parts)


def run(table: pd.DataFrame, options: BatchOptions, progress=None):
    """Simulate every run of ``table`` (plan rows); return (results DataFrame, time-series DataFrame).

    The frames of :func:`run_plan`'s tables, the rows in the table's canonical order (crmsim.plan.sort_plan),
    text as plain strings.
    """
    runs, tseries = run_plan(plan_rows(table), options, progress)
    return results.frame_of(runs), results.frame_of(tseries)


def plan_rows(table: pd.DataFrame) -> dict:
    """The rows of a plan DataFrame in canonical order (crmsim.plan.sort_plan), as :func:`run_plan` takes them."""
    return results.frame_columns(sort_plan(table), results.PLAN_ROWS_SCHEMA)


def default_run_samples_per_chunk(cfg: dict) -> float:
    """Run-sample budget per chunk from the config (``chunk.run_samples``; default 1e9 ~ 25 s at 25 ns)."""
    return float((cfg.get("chunk") or {}).get("run_samples", 1.0e9))


RUN_OPTION_KEYS = ("divergence_bound_m", "error_rate_hz", "timeseries_rate_hz")


def run_options(cfg: dict) -> dict:
    """The config values (besides the plan rows and IMU models) that change a run's result."""
    return {"divergence_bound_m": float(cfg["divergence_bound_m"]), "error_rate_hz": float(cfg["error_rate_hz"]),
            "timeseries_rate_hz": float(cfg.get("timeseries_rate_hz", DEFAULT_TIMESERIES_RATE_HZ))}


def provenance_digest(imu_models: dict, options: dict) -> str:
    """Digest of what, beyond the run's own parameters (its run_id), produced a result row:
    the IMU models' definitions and the run options.  Identical from the CLI and the workflow."""
    import hashlib
    import json

    blob = json.dumps({"imu_models": imu_models, "options": options}, sort_keys=True, default=str).encode()
    return hashlib.blake2b(blob, digest_size=8).hexdigest()


def make_options(imu_models: dict, options: dict, threads=None) -> BatchOptions:
    return BatchOptions(imu_models=imu_models, divergence_bound_m=options["divergence_bound_m"],
                        error_rate_hz=options["error_rate_hz"], timeseries_rate_hz=options["timeseries_rate_hz"],
                        threads=threads, config_digest=provenance_digest(imu_models, options))


def options_from_config(cfg: dict, threads=None, models=None) -> BatchOptions:
    """Batch options for the IMU models ``models`` (default: all of the config's)."""
    names = list(cfg["imu_models"]) if models is None else list(models)
    return make_options({m: cfg["imu_models"][m] for m in names}, run_options(cfg), threads)


def write_plan(plan_df: pd.DataFrame, path):
    results.write_table_atomic(results.to_table(plan_df, results.PLAN_SCHEMA), path)


def read_plan(path) -> pd.DataFrame:
    import pyarrow.parquet as pq

    df = pq.read_table(path, schema=results.PLAN_SCHEMA).to_pandas()
    for c in ("study", "trajectory", "scheme", "imu_model", "earth", "spin"):
        df[c] = df[c].astype(str)
    return df


def run_chunk_to_files(plan_df: pd.DataFrame, chunk: str, options: BatchOptions, study_dir, progress=None):
    """Simulate one chunk of a study's plan and write its runs and time-series files atomically.

    Returns (runs path, time-series path).  The time series is written first and
    the runs file last, each by rename, so a runs file exists only when its
    chunk is complete.
    """
    from .errors import ConfigError

    rows = plan_df[plan_df.chunk == chunk]
    if rows.empty:
        raise ConfigError("chunk", chunk, "a chunk label of the plan")
    runs, ts = run_plan(plan_rows(rows), options, progress=progress)
    ts_path = results.chunk_path(study_dir, chunk, "timeseries")
    runs_path = results.chunk_path(study_dir, chunk, "runs")
    results.write_chunk(runs, ts, runs_path, ts_path)
    return runs_path, ts_path
