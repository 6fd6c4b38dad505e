"""Snakemake adapter: consolidate a study's chunk files."""
from crmsim import pipeline

with open(snakemake.log[0], "w") as log:
    pipeline.aggregate_study(snakemake.input.runs, snakemake.input.timeseries, snakemake.output.runs,
                             snakemake.output.summary, snakemake.output.timeseries)
    print(f"{len(snakemake.input.runs)} chunk files consolidated", file=log)
