"""Snakemake adapter: the report's statistics tables (crmsim.report.analyse_studies) as Parquet files."""
import json
import time

from crmsim import report, results, stats

with open(snakemake.log[0], "w") as log:
    t0 = time.perf_counter()
    params = json.loads(snakemake.params.analysis)
    runs = {study: results.load(path) for study, path in snakemake.input.items()}
    tables = report.analyse_studies(runs, params["config"], alpha=params["alpha"],
                                    n_resamples=params["n_resamples"], seed=params["seed"],
                                    min_rate_dps=params["min_rate_dps"], processes=snakemake.threads)
    for name, path in snakemake.output.items():
        stats.write_parquet(tables[name], path)
        print(f"{name}: {len(tables[name])} rows -> {path}", file=log)
    print(f"statistics of {', '.join(runs)} in {time.perf_counter() - t0:.2f} s", file=log)
