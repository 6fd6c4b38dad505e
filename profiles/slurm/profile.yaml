# SLURM cluster profile: snakemake --workflow-profile profiles/slurm
# (needs `pip install -e ".[cluster]"`: snakemake-executor-plugin-slurm).
executor: slurm
jobs: 100
scheduler: greedy
rerun-incomplete: true
show-failed-logs: true
latency-wait: 60
default-resources:
  mem_mb: 2000
  runtime: 30            # minutes
  slurm_partition: ""    # set your partition
set-resources:
  simulate:
    mem_mb: 4000          # runtime comes from the rule (scaled from each chunk's run-samples)
# Bundle simulate jobs so that each cluster job holds minutes of work; numba's cache must sit on the
# shared file system so that every node loads the compiled kernels instead of recompiling them.
groups:
  simulate: sims
group-components:
  sims: 20
envvars:
  - NUMBA_CACHE_DIR
