# A design block (config/design.yaml, crmsim.candidates): its study runs through plan, simulate, decide and
# aggregate like any sequential study; this rule writes the ranking, the recommendation and the report.


rule design:
    input:
        runs="results/design/runs.parquet",
        decisions=design_decision_files,
    output:
        ranking="results/design/ranking.parquet",
        candidates="results/design/candidates.parquet",
        history="results/design/history.parquet",
        commands="results/design/recommended.txt",
        config="results/design/recommended.yaml",
        html=f"{REPORT_DIR}/design/design.html",
        pdf=f"{REPORT_DIR}/design/design.pdf",
        figures=directory(f"{REPORT_DIR}/design/figures"),
    log:
        "logs/design.log",
    benchmark:
        "logs/benchmarks/design.tsv"
    conda:
        "../envs/crmsim.yaml"
    resources:
        mem_mb=4000,
    params:
        config=design_config,
    script:
        "../scripts/design.py"
