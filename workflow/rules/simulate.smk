# Simulation: plan, kernel warm-up, one simulate job per chunk, aggregation per study.


rule plan:
    output:
        "results/{study}/plan.parquet",
    log:
        "logs/{study}/plan.log",
    conda:
        "../envs/crmsim.yaml"
    params:
        study_config=study_config,
    script:
        "../scripts/plan.py"


rule compile_kernels:
    output:
        "results/.kernels_compiled",
    log:
        "logs/compile_kernels.log",
    benchmark:
        "logs/benchmarks/compile_kernels.tsv"
    conda:
        "../envs/crmsim.yaml"
    script:
        "../scripts/compile_kernels.py"


rule simulate:
    input:
        kernels="results/.kernels_compiled",
    output:
        runs="results/{study}/runs/{chunk}.parquet",
        timeseries="results/{study}/timeseries/{chunk}.parquet",
    log:
        "logs/{study}/simulate/{chunk}.log",
    benchmark:
        "logs/benchmarks/{study}/simulate/{chunk}.tsv"
    conda:
        "../envs/crmsim.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=chunk_runtime_min,
    params:
        rows=chunk_rows,
        imu_models=chunk_imu_models,
        options=run_options,
    script:
        "../scripts/simulate.py"


rule aggregate:
    input:
        runs=chunk_runs_files,
        timeseries=chunk_timeseries_files,
    output:
        runs="results/{study}/runs.parquet",
        summary="results/{study}/summary.parquet",
        timeseries="results/{study}/timeseries.parquet",
    log:
        "logs/{study}/aggregate.log",
    benchmark:
        "logs/benchmarks/{study}/aggregate.tsv"
    conda:
        "../envs/crmsim.yaml"
    resources:
        mem_mb=4000,
    script:
        "../scripts/aggregate.py"
