# Simulation: plan, kernel warm-up, one simulate job per chunk, aggregation per study.
# A sequential study (crmsim.sequential) runs in rounds: the checkpoint decide of round r reads the chunks of
# rounds 0..r and says which groups get the draws of round r + 1; aggregate and plan walk the rounds.


rule plan:
    input:
        unpack(plan_inputs),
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
    threads: 2  # the kernel groups compile in parallel processes (crmsim.warmup)
    script:
        "../scripts/compile_kernels.py"


rule simulate:
    input:
        unpack(chunk_decision),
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
        runs_schema=runs_schema,
    script:
        "../scripts/simulate.py"


checkpoint decide:
    input:
        unpack(round_inputs),
    output:
        "results/{study}/rounds/round~{round}/decision.json",
    log:
        "logs/{study}/decide/round~{round}.log",
    benchmark:
        "logs/benchmarks/{study}/decide/round~{round}.tsv"
    conda:
        "../envs/crmsim.yaml"
    resources:
        mem_mb=4000,
    params:
        config=decision_config,
    script:
        "../scripts/decide.py"


rule aggregate:
    input:
        runs=chunk_runs_files,
        timeseries=chunk_timeseries_files,
        decisions=study_decision_files,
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
