# Configuration check and the named input functions every rule uses (no lambdas in rules).

import sys

from snakemake.utils import update_config

from crmsim import batch as _batch
from crmsim import pipeline as _pipeline
from crmsim import preflight as _preflight
from crmsim import results as _results
from crmsim import sequential as _sequential
from crmsim import warmup as _warmup
from crmsim.errors import ConfigError as _ConfigError
from crmsim.fileio import load_yaml_mapping as _load_yaml_mapping
from crmsim.report import canonical_json as _canonical_json


def _strict_config():
    """The config as crmsim reads it: every config file again, strictly (a key given twice, alias bombs
    and 1e9 read as text are refused by crmsim.fileio), then the --config values on top.
    """
    raw = {}
    for path in workflow.configfiles:
        update_config(raw, _load_yaml_mapping(path, "configfile"))
    update_config(raw, dict(workflow.config_settings.config))
    return raw


# on a cold cache the lane kernel compiles in a process of its own from here on, while the plans' checks
# compile the truth kernels in this one (as `crmsim batch` does); compile_kernels then finds it done
_warmup.start_lanes_compile()
# the same validation as `crmsim batch`, with every study's chunked plan, before the DAG has a job
try:
    CONFIG, PLANS = _preflight.study_plans(_strict_config())
except _ConfigError as exc:
    # one line, as crmsim's CLI prints it, and the CLI's exit code for bad input (no Snakemake trace)
    print(f"crmsim: config validation failed: {exc}", file=sys.stderr)
    raise SystemExit(exc.exit_code)
STUDIES = list(CONFIG["studies"])
# a study's sequential block (crmsim.sequential), None for a study of fixed size
SEQUENTIAL = {s: _sequential.settings(CONFIG, s) for s in STUDIES}

REPORT_NAME = CONFIG.get("report", {}).get("name", "default")
REPORT_DIR = "reports" if REPORT_NAME == "default" else f"reports/{REPORT_NAME}"


wildcard_constraints:
    study="[A-Za-z0-9_]+",
    chunk="(round~[0-9]+/)?trajectory~[^/]+/imu~[^/]+/omega_r1~[^/]+/block~[0-9]+",
    round="[0-9]+",


# ---- sequential studies: rounds of draws, each decided by the checkpoint decide (crmsim.sequential)


def decision_file(study, r):
    return str(_sequential.decision_path(f"results/{study}", r))


def _decision_of(study):
    """Round -> its decision, through the decide checkpoint (raises until that round is decided)."""

    def read(r):
        out = checkpoints.decide.get(study=study, round=_sequential.round_id(r))
        return _sequential.read_decision(out.output[0])

    return read


def _rounds(study, last=None):
    return _sequential.rounds_upto(
        PLANS[study], SEQUENTIAL[study], _decision_of(study), last
    )


def study_chunks(study):
    """Every chunk of a fixed study; of a sequential study, the chunks of the rounds run so far."""
    if SEQUENTIAL[study] is None:
        return sorted(PLANS[study].chunk.unique())
    return sorted({c for _, rows in _rounds(study) for c in rows.chunk})


def _decision_files(study):
    if SEQUENTIAL[study] is None:
        return []
    return [decision_file(study, r) for r, _ in _rounds(study)]


def study_decision_files(wildcards):
    """The decision of every round of a sequential study (none for a fixed study)."""
    return _decision_files(wildcards.study)


def plan_inputs(wildcards):
    """A sequential study's plan lists the rounds that were run: it needs every decision."""
    if SEQUENTIAL[wildcards.study] is None:
        return {}
    return {"decisions": study_decision_files(wildcards)}


def round_inputs(wildcards):
    """The chunk files of rounds 0..r and the decision of round r - 1 (the decide checkpoint of round r)."""
    study, r = wildcards.study, int(wildcards.round)
    if SEQUENTIAL[study] is None:
        raise ValueError(f"{study} has a fixed size: no rounds to decide")
    rounds = _rounds(study, last=r)
    files = {
        "runs": [
            f"results/{study}/runs/{c}.parquet"
            for _, rows in rounds
            for c in sorted(rows.chunk.unique())
        ]
    }
    if r > 0:
        files["previous"] = decision_file(study, r - 1)
    return files


def chunk_decision(wildcards):
    """A chunk of round r > 0 runs the rows that the decision of round r - 1 keeps."""
    r = _sequential.chunk_round(wildcards.chunk)
    if not r:
        return {}
    return {"decision": decision_file(wildcards.study, r - 1)}


def decision_config(wildcards):
    """What a decision depends on besides the runs: the study's sequential block, its design block (a design
    study's selection settings) and the verdict settings."""
    st = CONFIG["studies"][wildcards.study]
    keep = {k: st[k] for k in ("sequential", "design") if k in st}
    return _canonical(
        {
            "verdicts": CONFIG.get("verdicts") or {},
            "studies": {wildcards.study: keep},
        }
    )


def chunk_runs_files(wildcards):
    return [
        f"results/{wildcards.study}/runs/{c}.parquet"
        for c in study_chunks(wildcards.study)
    ]


def chunk_timeseries_files(wildcards):
    return [
        f"results/{wildcards.study}/timeseries/{c}.parquet"
        for c in study_chunks(wildcards.study)
    ]


def chunk_rows(wildcards):
    return _pipeline.chunk_rows(PLANS[wildcards.study], wildcards.chunk)


def _canonical(value):
    """Params as canonical JSON text: key order in a YAML file must not trigger reruns."""
    return _canonical_json(value)


def chunk_imu_models(wildcards):
    rows = PLANS[wildcards.study]
    used = sorted(set(rows[rows.chunk == wildcards.chunk].imu_model))
    return _canonical({m: CONFIG["imu_models"][m] for m in used})


def run_options(wildcards):
    return _canonical(_batch.run_options(CONFIG))


def runs_schema(wildcards):
    """The runs schema's digest: a chunk file of another schema (crmsim < 0.4: IMU columns without units) is
    rewritten, not aggregated (Snakemake reruns a job whose params changed)."""
    return _results.schema_digest(_results.RUNS_SCHEMA)


def study_config(wildcards):
    """What the plan of one study depends on (its block, the IMU models it uses, the shared options; the
    error and time-series rates only because validation checks them against rate_hz)."""
    st = CONFIG["studies"][wildcards.study]
    keys = (
        "seed",
        "rate_hz",
        "earth",
        "spin",
        "chunk",
        "error_rate_hz",
        "timeseries_rate_hz",
    )
    models = st.get("imu_models", list(CONFIG["imu_models"])[:1])
    return _canonical(
        {
            **{k: CONFIG.get(k) for k in keys},
            "imu_models": {m: CONFIG["imu_models"][m] for m in models},
            "studies": {wildcards.study: st},
        }
    )


def chunk_runtime_min(wildcards):
    rows = PLANS[wildcards.study]
    n = float(
        _pipeline.plan.estimated_samples(rows[rows.chunk == wildcards.chunk]).sum()
    )
    # a conservative 160 ns per run-sample (bench_batch.py measures ~25 ns locally, truth included); 3x margin, at least 5 min
    return max(5, int(3 * n * 160e-9 / 60) + 1)


def all_runs_files(wildcards):
    return expand("results/{study}/runs.parquet", study=STUDIES)


def all_summary_files(wildcards):
    return expand("results/{study}/summary.parquet", study=STUDIES)


def all_timeseries_files(wildcards):
    return expand("results/{study}/timeseries.parquet", study=STUDIES)


def all_targets(wildcards):
    return (
        expand("results/{study}/plan.parquet", study=STUDIES)
        + all_runs_files(wildcards)
        + all_summary_files(wildcards)
        + analysis_targets(wildcards)
        + beyond_targets(wildcards)
        + design_targets(wildcards)
    )


# ---- studies beyond the paper (workflow/rules/beyond.smk)


def beyond_studies():
    """Studies with an error-budget block or reversing schemes (a design study has its own report)."""
    out = []
    for s, st in CONFIG["studies"].items():
        if "design" in st:
            continue
        kinds = {sc.get("scheme") for sc in st["schemes"]}
        if "budget" in st or "crm_reversing" in kinds or "srm_reversing" in kinds:
            out.append(s)
    return out


def beyond_inputs(wildcards):
    return {s: f"results/{s}/runs.parquet" for s in beyond_studies()}


def beyond_config(wildcards):
    return _canonical({"studies": {s: CONFIG["studies"][s] for s in beyond_studies()}})


def beyond_targets(wildcards):
    if not beyond_studies():
        return []
    return [f"{REPORT_DIR}/beyond.html", f"{REPORT_DIR}/beyond.pdf"]


# ---- a design block (crmsim.candidates): its study, then the ranking and report (workflow/rules/design.smk)

DESIGN_STUDY = "design" if "design" in CONFIG else None


def design_decision_files(wildcards):
    return _decision_files(DESIGN_STUDY)


def design_config(wildcards):
    """What the design's outputs depend on: the design block, its study and IMU model, the shared options."""
    keys = ("seed", "rate_hz", "earth", "error_rate_hz", "timeseries_rate_hz")
    st = CONFIG["studies"][DESIGN_STUDY]
    return _canonical(
        {
            **{k: CONFIG.get(k) for k in keys},
            "design": CONFIG["design"],
            "imu_models": {m: CONFIG["imu_models"][m] for m in st["imu_models"]},
            "studies": {DESIGN_STUDY: st},
        }
    )


def design_targets(wildcards):
    if DESIGN_STUDY is None:
        return []
    return [
        "results/design/ranking.parquet",
        f"{REPORT_DIR}/design/design.html",
        f"{REPORT_DIR}/design/design.pdf",
    ]
