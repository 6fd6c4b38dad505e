"""Snakemake adapter: the HTML and PDF report (crmsim.report.write_report)."""
import json
import time

from crmsim import report, results

with open(snakemake.log[0], "w") as log:
    t0 = time.perf_counter()
    inputs = dict(snakemake.input.items())
    params = json.loads(snakemake.params.report)
    runs = {name[len("runs_"):]: results.load(p) for name, p in inputs.items() if name.startswith("runs_")}
    tables = report.read_tables({name[len("stats_"):]: p for name, p in inputs.items() if name.startswith("stats_")})
    figures = params["figures"]
    files = {f["stem"]: inputs[f"figure_{f['stem']}"] for f in figures}
    res = report.write_report(snakemake.output.html, snakemake.output.pdf, title=params["title"],
                              config=params["config"], runs=runs, tables=tables, figures=figures,
                              figure_files=files, n_resamples=params["n_resamples"], alpha=params["alpha"])
    print(f"HTML {res['html_bytes']} bytes; PDF by {res['pdf_engine']}; {time.perf_counter() - t0:.2f} s", file=log)
