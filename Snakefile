# crmsim workflow: plan -> compile_kernels -> simulate (one job per chunk) -> aggregate -> stats -> figures -> report.
# Run: snakemake --cores 2  (profiles/default is loaded automatically). Rules only wire files; all work
# is in the crmsim package, called by the thin scripts in workflow/scripts/.
from snakemake.utils import min_version

min_version("9.0")


# The default study unless --configfile names another (which then replaces it, not merges into it).
if not workflow.overwrite_configfiles:

    configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/beyond.smk"
include: "workflow/rules/design.smk"


rule all:
    default_target: True
    input:
        all_targets,
