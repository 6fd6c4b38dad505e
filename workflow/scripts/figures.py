"""Snakemake adapter: the report's figures (crmsim.report.write_figures) as PNG and PDF files."""
import json
import time
from pathlib import Path

import pandas as pd

from crmsim import report, results

with open(snakemake.log[0], "w") as log:
    t0 = time.perf_counter()
    params = json.loads(snakemake.params.figures)
    inputs = dict(snakemake.input.items())
    runs = {name[len("runs_"):]: results.load(p) for name, p in inputs.items() if name.startswith("runs_")}
    tables = report.read_tables({"bootstrap": inputs["bootstrap"], "theory": inputs["theory"]})
    timeseries = pd.read_parquet(inputs["timeseries"]) if "timeseries" in inputs else None
    outdir = Path(snakemake.output.pdf[0]).parent if snakemake.output.pdf else Path(".")
    done = report.write_figures(params["figures"], outdir, runs, timeseries=timeseries,
                                bootstrap=tables["bootstrap"], theory=tables["theory"],
                                n_resamples=params["n_resamples"], seed=params["seed"],
                                processes=snakemake.threads)
    n_warnings = 0
    for f in done:
        print(f"{f['stem']}: {f['seconds']:.2f} s, {len(f['warnings'])} warnings", file=log)
        for w in f["warnings"]:
            print(f"  WARNING {w}", file=log)
        n_warnings += len(f["warnings"])
    print(f"{len(done)} figures, {n_warnings} warnings in {time.perf_counter() - t0:.2f} s", file=log)
