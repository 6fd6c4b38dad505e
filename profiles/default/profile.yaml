# Auto-loaded workflow profile (a top-level Snakefile finds profiles/default/): local laptop runs.
cores: 2
scheduler: greedy          # the ILP scheduler is superlinear in the job count
rerun-incomplete: true
show-failed-logs: true
printshellcmds: true
