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

import numpy as np
import pandas as pd

from . import __version__, metrics
from .imu import draw_imu
from .platform import Scheme, make_scheme
from .plan import SETTING_COLUMNS, sort_plan
from .run import DEFAULT_DIVERGENCE_M, DEFAULT_ERROR_RATE_HZ, STATUS_NAMES, build_truth, navigate_draws
from .trajectory import load_trajectory
from .warmup import start_lanes_compile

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
    """The rotation scheme of a plan row (rates in deg/s plus the JSON scheme options)."""
    import json

    opts = json.loads(getattr(row, "scheme_options", "{}") or "{}")
    kind = row.scheme
    if kind == "custom":
        return make_scheme(kind, spin_mode=row.spin, **opts)
    return make_scheme(kind, None if kind == "sins" else row.omega_r1_dps,
                       omega_r2_dps=row.omega_r2_dps if kind in ("crm", "crm_reversing") else None,
                       spin_mode=row.spin, **opts)


def _setting_truth(row):
    sch = scheme_of(row)
    dur = None if math.isnan(row.duration_s) else row.duration_s
    return build_truth(load_trajectory(row.trajectory), sch, row.rate_hz, dur, row.earth)


def _settings_with_truth(table: pd.DataFrame, threads: int):
    """(rows, truth) per setting of the table, the truths built ``threads`` at a time.

    The truth kernels release the GIL, so building them on threads keeps every
    core busy through the serial part of a chunk; a few settings at a time bound
    the memory (a truth of 60 s at 1 kHz is ~8 MB).
    """
    from concurrent.futures import ThreadPoolExecutor

    groups = [table.iloc[np.sort(idx)] for idx in
              table.groupby(SETTING_COLUMNS, sort=False, dropna=False).indices.values()]
    threads = max(1, int(threads))
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for i in range(0, len(groups), threads):
            batch_rows = groups[i:i + threads]
            for rows, truth in zip(batch_rows, pool.map(lambda r: _setting_truth(r.iloc[0]), batch_rows)):
                yield rows, truth


def run(table: pd.DataFrame, options: BatchOptions, progress=None):
    """Simulate every run of ``table`` (plan rows); return (results DataFrame, time-series DataFrame).

    The results have the plan columns, the drawn IMU error values, the
    statistics columns, status, t_stop_s, samples and provenance; rows come
    back in the table's canonical order.  ``progress(n_done)`` is called after
    each setting.
    """
    import numba

    if options.threads:
        numba.set_num_threads(int(options.threads))
    start_lanes_compile()                 # on a cold cache, alongside the truths' compile
    table = sort_plan(table.drop(columns=[c for c in ("chunk",) if c in table.columns]))
    specs = {m: _spec_for(options.imu_models, m) for m in table.imu_model.unique()}
    out_frames = []
    ts_frames = []
    # a draw is the same in every setting (paired draws): realise it, and its result columns, once
    drawn: dict = {}                      # (imu_model, seed, draw) -> (ImuDraw, its columns())
    for rows, truth in _settings_with_truth(table, numba.get_num_threads()):
        D = len(rows)
        keys = list(zip(rows.imu_model, rows.seed.astype(int), rows.draw.astype(int)))
        for key in keys:
            if key not in drawn:
                d = draw_imu(specs[key[0]], key[1], key[2])
                drawn[key] = (d, d.columns())
        draws = [drawn[key][0] for key in keys]
        ts_mask = rows.timeseries.to_numpy(bool)
        lr = navigate_draws(truth, draws, ts_mask=ts_mask,
                            timeseries_rate_hz=min(options.timeseries_rate_hz, truth.rate_hz / 2),
                            divergence_bound_m=float(options.divergence_bound_m), error_rate_hz=options.error_rate_hz)
        stats, status, t_stop, n_ts, ts_slot = lr.stats, lr.status, lr.t_stop, lr.n_ts, lr.ts_slot
        imu_cols = pd.DataFrame([list(drawn[key][1].values()) for key in keys], columns=list(drawn[keys[0]][1]),
                                index=rows.index)
        stat_cols = pd.DataFrame(metrics.stats_columns(stats), index=rows.index)
        res = pd.concat([rows, imu_cols, stat_cols], axis=1)
        res["status"] = [STATUS_NAMES[int(s)] for s in status]
        res["t_stop_s"] = t_stop
        res["samples"] = truth.n
        res["config_digest"] = options.config_digest
        res["crmsim_version"] = __version__
        out_frames.append(res)
        scale = metrics.timeseries_scale()
        for d in np.flatnonzero(ts_mask):
            slot = ts_slot[d]
            m = int(n_ts[d])
            tsd = pd.DataFrame((lr.ts_e[slot, :m] * scale).astype(np.float32),
                               columns=list(metrics.TIMESERIES_COLUMNS))
            tsd.insert(0, "t", lr.ts_t[slot, :m].astype(np.float32))
            tsd.insert(0, "run_id", rows.run_id.iat[d])
            ts_frames.append(tsd)
        if progress is not None:
            progress(D)
    results = pd.concat(out_frames, ignore_index=True) if out_frames else pd.DataFrame()
    results = sort_plan(results) if len(results) else results
    if ts_frames:
        tseries = pd.concat(ts_frames, ignore_index=True)
    else:
        from .results import TIMESERIES_SCHEMA
        tseries = TIMESERIES_SCHEMA.empty_table().to_pandas()
    return results, tseries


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
    from .results import PLAN_SCHEMA, to_table, write_table_atomic

    write_table_atomic(to_table(plan_df, PLAN_SCHEMA), path)


def read_plan(path) -> pd.DataFrame:
    import pyarrow.parquet as pq

    from .results import PLAN_SCHEMA

    df = pq.read_table(path, schema=PLAN_SCHEMA).to_pandas()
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
    from .results import chunk_path, write_chunk

    rows = plan_df[plan_df.chunk == chunk]
    if rows.empty:
        raise ConfigError("chunk", chunk, "a chunk label of the plan")
    res, ts = run(rows, options, progress=progress)
    ts_path = chunk_path(study_dir, chunk, "timeseries")
    runs_path = chunk_path(study_dir, chunk, "runs")
    write_chunk(res, ts, runs_path, ts_path)
    return runs_path, ts_path
