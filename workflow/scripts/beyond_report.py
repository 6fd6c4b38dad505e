"""Snakemake adapter: the report of the reversal and error-budget studies."""
import json
from pathlib import Path

from crmsim import report_beyond

with open(snakemake.log[0], "w") as log:
    runs = {name: path for name, path in snakemake.input.items()}
    Path(snakemake.output.figures).mkdir(parents=True, exist_ok=True)
    report_beyond.write_report(snakemake.params.title, runs, json.loads(snakemake.params.config),
                               snakemake.output.html, snakemake.output.pdf, snakemake.output.figures)
    print(f"beyond report for {', '.join(runs)} written", file=log)
