# Statistics, figures and report (filled in by the statistics/report work).


def analysis_targets(wildcards):
    return []
