"""Snakemake adapter: simulate one chunk (its rows come as params, so the job needs nothing else)."""
import json
import time

import numba

from crmsim import pipeline, process

process.freeze_heap()                       # the imports' objects: out of every later collection
numba.set_num_threads(snakemake.threads)    # snakemake sets OMP/BLAS threads, not numba's
with open(snakemake.log[0], "w") as log:
    t0 = time.perf_counter()
    rows = snakemake.params.rows
    if snakemake.input.get("decision") is not None:   # a later round of a sequential study: the rows it keeps
        from crmsim import sequential                 # (with pandas and the statistics: only such a job needs them)

        rows = sequential.scheduled_rows(rows, snakemake.input.decision)
    n = pipeline.run_chunk(rows, json.loads(snakemake.params.imu_models),
                           json.loads(snakemake.params.options),
                           snakemake.output.runs, snakemake.output.timeseries, threads=snakemake.threads)
    print(f"{n} runs of {snakemake.wildcards.chunk} in {time.perf_counter() - t0:.2f} s", file=log)
process.freeze_heap()                       # and the rest: the exit then skips the heap walk
