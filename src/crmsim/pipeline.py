"""Library side of the Snakemake workflow: every rule's work, called by thin scripts.

Each function takes plain values and explicit file paths (the rule's declared
inputs and outputs), so a job runs from its declared inputs alone in a fresh
process, under any executor.

Sequential studies: :func:`study_plan` is the full plan up to the budget, chunked
per round (:func:`round_chunks`); which of its rows a round runs, and the
decisions, are crmsim.sequential's (a layer above: it judges with the statistics).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import batch, metrics, plan, results
from .config import round_bounds

if TYPE_CHECKING:                      # not imported by a chunk job (run_chunk): a third of its start-up
    import pandas as pd


def study_plan(config: dict, study: str, upto: int | None = None) -> pd.DataFrame:
    """The chunked run table of one study (deterministic; also used at DAG-building time).

    Of a sequential study: every run it may do, up to its budget, chunked per round (:func:`round_chunks`);
    ``upto``: only its first ``upto`` draws (the rounds run so far), with the same ids and chunk labels.
    """
    from .config import validate_config

    cfg = validate_config(config)
    if upto is not None:
        cfg = {**cfg, "studies": {**cfg["studies"], study: {**cfg["studies"][study], "draws": int(upto)}}}
    table = plan.expand_study(cfg, study)
    seq = cfg["studies"][study].get("sequential")
    if seq:
        bounds = round_bounds(int(seq["block"]), int(seq["max_draws"]), float(seq.get("growth", 1.0)))
        return round_chunks(table, bounds, batch.default_run_samples_per_chunk(cfg))
    return plan.assign_chunks(table, batch.default_run_samples_per_chunk(cfg))


def round_id(r: int) -> str:
    """A round of a sequential study as it appears in file names and chunk labels (``round~{round_id}``)."""
    return f"{int(r):03d}"


def chunk_round(chunk: str) -> int | None:
    """The round of a sequential study's chunk label (None for a fixed study's label)."""
    head = chunk.split("/", 1)[0]
    return int(head.removeprefix("round~")) if head.startswith("round~") else None


def round_chunks(table: pd.DataFrame, bounds, run_samples_per_chunk: float) -> pd.DataFrame:
    """A sequential study's run table chunked per round (``bounds``: the draw count at the end of each
    round, crmsim.config.round_bounds): labels ``round~RRR/`` + crmsim.plan.chunk_label, blocks numbered
    within the round (so no chunk spans two rounds)."""
    import pandas as pd

    parts = []
    ends = np.asarray(bounds, dtype=np.int64)
    rounds = np.searchsorted(ends, table["draw"].to_numpy(), side="right")
    for r in sorted(set(rounds.tolist())):
        lo = int(ends[r - 1]) if r else 0
        sub = table.loc[rounds == r]
        # the round's draws shifted to start at 0 for the block numbers, then put back
        chunked = plan.assign_chunks(sub.assign(draw=sub["draw"] - lo), run_samples_per_chunk)
        chunked["draw"] = chunked["draw"] + lo
        chunked["chunk"] = f"round~{round_id(r)}/" + chunked["chunk"]     # one string op, not a loop of rows
        parts.append(chunked)
    return plan.sort_plan(pd.concat(parts, ignore_index=True))


def chunk_rows(study_plan_df: pd.DataFrame, chunk: str) -> list[dict]:
    """The plan rows of one chunk as JSON-able dicts (a job's params: they change iff the chunk does)."""
    rows = study_plan_df[study_plan_df.chunk == chunk]
    out = json.loads(rows.to_json(orient="records"))
    for r in out:
        if r["duration_s"] is None:
            r["duration_s"] = float("nan")
        if r["K"] is None:
            r["K"] = float("nan")
    return out


def write_study_plan(config: dict, study: str, out):
    batch.write_plan(study_plan(config, study), out)


def read_runs_files(files) -> pd.DataFrame:
    """The rows of some chunk files, in the consolidated order."""
    import pyarrow as pa

    tables = [results.read_runs_table(f) for f in sorted(map(str, files))]
    df = pa.concat_tables(tables).to_pandas() if tables else results.RUNS_SCHEMA.empty_table().to_pandas()
    return results.sort_runs(df)


def warm_kernels(out, processes: int = 2) -> dict:
    """Compile (or load from the numba cache) every kernel a chunk job runs, then touch ``out``: the truth
    of both trajectory kinds and the lane navigation, in ``processes`` processes at once (crmsim.warmup),
    then one tiny batch here, which loads them all from the cache.  Group name -> seconds."""
    from . import warmup
    from .config import validate_config

    took = warmup.compile_all(processes)
    cfg = {"seed": 0, "imu_models": {"m": {"spec": "paper_table1"}},
           "studies": {"w": {"trajectories": ["stationary"], "duration_s": {"stationary": 0.02}, "imu_models": ["m"],
                             "draws": 2, "schemes": [{"scheme": "crm", "omega_r1_dps": [60], "k": [2]}]}}}
    c = validate_config(cfg)
    batch.run(plan.expand_config(c), batch.options_from_config(c, threads=1))
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text("numba kernels compiled\n")
    return took


def run_chunk(rows: list[dict], imu_models: dict, options: dict, runs_out, timeseries_out, threads: int = 1):
    """Simulate the runs of one chunk and write its two Parquet files (atomically, runs file last).

    rows: the chunk's plan rows in the plan's order (chunk_rows; of a later round of a sequential study,
    those its last decision keeps: crmsim.sequential.scheduled_rows); imu_models: name -> {spec,
    distribution} for the models the rows use; options: batch.run_options of the config.  Nothing else is
    read, and pandas is not imported.
    """
    runs, ts = batch.run_plan(results.plan_columns(rows), batch.make_options(imu_models, options, threads=threads))
    results.write_chunk(runs, ts, runs_out, timeseries_out)
    return runs.num_rows


#: summary name -> (runs column, absolute value?) of every measure (crmsim.metrics.MEASURES)
SUMMARY_MEASURES = {metrics.summary_name(m): spec[:2] for m, spec in metrics.MEASURES.items()}
GRID_COLUMNS = ["study", "trajectory", "imu_model", "scheme", "K", "omega_r1_dps", "omega_r2_dps"]
#: the runs columns summarize reads
SUMMARY_INPUT_COLUMNS = GRID_COLUMNS + ["status"] + sorted({column for column, _ in SUMMARY_MEASURES.values()})


def summarize(runs: pd.DataFrame) -> pd.DataFrame:
    """Per grid point: run counts (ok, diverged) and median, 5 % and 95 % quantiles of each measure
    over the runs that did not diverge."""
    import pandas as pd

    df = runs.copy()
    for c in ("study", "trajectory", "imu_model", "scheme"):
        df[c] = df[c].astype(str)
    ok = df.status.astype(str) == "ok"
    rows = []
    for key, g in df.groupby(GRID_COLUMNS, dropna=False, sort=True):
        r = dict(zip(GRID_COLUMNS, key))
        gok = g[ok.loc[g.index]]
        r["n_runs"] = len(g)
        r["n_diverged"] = int((~ok.loc[g.index]).sum())
        for name, (column, absolute) in SUMMARY_MEASURES.items():
            v = gok[column].to_numpy(float)
            v = np.abs(v) if absolute else v
            r[f"{name}_median"] = float(np.median(v)) if len(v) else float("nan")
            r[f"{name}_p05"] = float(np.quantile(v, 0.05)) if len(v) else float("nan")
            r[f"{name}_p95"] = float(np.quantile(v, 0.95)) if len(v) else float("nan")
        rows.append(r)
    return pd.DataFrame(rows)


def consolidate_runs(runs_files, runs_out):
    """The consolidated runs.parquet of exactly these chunk files (the aggregate rule's runs output), written
    a row group at a time (results.consolidate_files: memory bounded whatever the size of the study)."""
    results.consolidate_files(runs_files, runs_out)
    return runs_out


def aggregate_study(runs_files, timeseries_files, runs_out, summary_out, timeseries_out):
    """Consolidate a study's chunk files into runs.parquet, summary.parquet and timeseries.parquet."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    consolidate_runs(runs_files, runs_out)
    summ = summarize(pq.read_table(runs_out, columns=SUMMARY_INPUT_COLUMNS).to_pandas())
    results.write_table_atomic(pa.Table.from_pandas(summ, preserve_index=False), summary_out)
    ts = [pq.read_table(f, schema=results.TIMESERIES_SCHEMA) for f in sorted(map(str, timeseries_files))]
    tst = pa.concat_tables(ts) if ts else results.TIMESERIES_SCHEMA.empty_table()
    tst = tst.sort_by([("run_id", "ascending"), ("t", "ascending")])
    results.write_table_atomic(tst, timeseries_out, row_group_size=131072)
