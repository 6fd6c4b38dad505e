# Studies beyond the paper (config/reversal.yaml, config/budget.yaml): one report of their own.


def beyond_studies():
    """Studies with an error-budget block or reversing schemes."""
    out = []
    for s, st in CONFIG["studies"].items():
        kinds = {sc.get("scheme") for sc in st["schemes"]}
        if "budget" in st or "crm_reversing" in kinds or "srm_reversing" in kinds:
            out.append(s)
    return out


def beyond_inputs(wildcards):
    return {s: f"results/{s}/runs.parquet" for s in beyond_studies()}


def beyond_config(wildcards):
    return json.dumps(
        {"studies": {s: CONFIG["studies"][s] for s in beyond_studies()}},
        sort_keys=True,
    )


def beyond_targets(wildcards):
    if not beyond_studies():
        return []
    return [f"{REPORT_DIR}/beyond.html", f"{REPORT_DIR}/beyond.pdf"]


rule beyond_report:
    input:
        unpack(beyond_inputs),
    output:
        html=f"{REPORT_DIR}/beyond.html",
        pdf=f"{REPORT_DIR}/beyond.pdf",
        figures=directory(f"{REPORT_DIR}/figures/beyond"),
    log:
        "logs/beyond_report.log",
    benchmark:
        "logs/benchmarks/beyond_report.tsv"
    conda:
        "../envs/crmsim.yaml"
    resources:
        mem_mb=4000,
    params:
        config=beyond_config,
        title=CONFIG.get("report", {}).get("title", "crmsim: beyond the paper"),
    script:
        "../scripts/beyond_report.py"
