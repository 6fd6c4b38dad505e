"""Snakemake adapter: the ranking, recommendation and report of a design (crmsim.design_report)."""
import json
from pathlib import Path

from crmsim import design_report, results, sequential

with open(snakemake.log[0], "w") as log:
    decisions = [sequential.read_decision(p) for p in snakemake.input.decisions]
    final = max(decisions, key=lambda d: d["round"])
    files = design_report.write_design(json.loads(snakemake.params.config), results.load(snakemake.input.runs),
                                       final, Path(snakemake.output.ranking).parent,
                                       Path(snakemake.output.html).parent)
    print(sequential.summary(final), file=log)
