"""Snakemake adapter: compile (or load from cache) the numba kernels once before the simulate jobs."""
import time

from crmsim import pipeline

with open(snakemake.log[0], "w") as log:
    t0 = time.perf_counter()
    pipeline.warm_kernels(snakemake.output[0])
    print(f"kernels ready in {time.perf_counter() - t0:.2f} s", file=log)
