# Studies beyond the paper (config/reversal.yaml, config/budget.yaml): one report of their own.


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
