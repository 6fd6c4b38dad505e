"""Snakemake adapter: compile (or load from cache) the numba kernels once before the simulate jobs."""
import time

from crmsim import pipeline

with open(snakemake.log[0], "w") as log:
    t0 = time.perf_counter()
    took = pipeline.warm_kernels(snakemake.output[0], processes=snakemake.threads)
    groups = ", ".join(f"{name} {s:.1f} s" for name, s in took.items())
    print(f"kernels ready in {time.perf_counter() - t0:.2f} s ({groups})", file=log)
