# Statistics, figures and report: stats -> figures -> report (HTML + PDF). All work is in crmsim.report;
# the scripts only read the declared inputs and write the declared outputs. File names and the named
# input/params functions come from crmsim.report.AnalysisFiles (built once from the config and the plans).

from crmsim.report import AnalysisFiles

ANALYSIS = AnalysisFiles(CONFIG, PLANS, REPORT_DIR)
# rule all builds the report (common.smk's all_targets calls analysis_targets)
analysis_targets = ANALYSIS.targets


rule stats:
    input:
        unpack(ANALYSIS.stats_inputs),
    output:
        **ANALYSIS.stats_outputs(),
    log:
        "logs/stats.log",
    benchmark:
        "logs/benchmarks/stats.tsv"
    conda:
        "../envs/crmsim.yaml"
    threads: 2  # verdict and bootstrap groups side by side (crmsim.process.forked_map)
    resources:
        mem_mb=4000,
    params:
        analysis=ANALYSIS.stats_params,
    script:
        "../scripts/stats.py"


# One PNG output per figure kind, each marked for --report, from the registry crmsim.report.figures.FIGURES
# (a new kind needs no change here).
rule figures:
    input:
        unpack(ANALYSIS.figures_inputs),
    output:
        **ANALYSIS.figure_outputs(report),
        pdf=ANALYSIS.figure_files(None, "pdf"),
    log:
        "logs/figures.log",
    benchmark:
        "logs/benchmarks/figures.tsv"
    conda:
        "../envs/crmsim.yaml"
    threads: 2  # figures drawn side by side (crmsim.report.write_figures)
    resources:
        mem_mb=4000,
    params:
        figures=ANALYSIS.figures_params,
    script:
        "../scripts/figures.py"


rule report:
    input:
        unpack(ANALYSIS.report_inputs),
    output:
        **ANALYSIS.report_files(),
    log:
        "logs/report.log",
    benchmark:
        "logs/benchmarks/report.tsv"
    conda:
        "../envs/crmsim.yaml"
    resources:
        mem_mb=2000,
    params:
        report=ANALYSIS.report_params,
    script:
        "../scripts/report.py"
