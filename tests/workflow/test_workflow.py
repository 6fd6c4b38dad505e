"""The Snakemake workflow on config/test.yaml in temporary folders: outputs, reproducibility,
resumption after an interrupt, a non-local executor, lint and config validation."""
import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from hostile_yaml import BOMB

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
TEST_CONFIG = REPO / "config" / "test.yaml"
STUDIES = ["k_sweep", "same_k", "paper_schemes"]


def smk(workdir, *args, config=TEST_CONFIG, check=True, **kw):
    # --configfile takes several values: it goes last so that it cannot swallow a target
    cmd = [SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(workdir), *args, "--configfile", str(config)]
    return subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, check=check, **kw)


def outputs(workdir):
    """Digest of every final data file (runs, summary, time series, plans)."""
    out = {}
    for s in STUDIES:
        for name in ("plan.parquet", "runs.parquet", "summary.parquet", "timeseries.parquet"):
            p = Path(workdir) / "results" / s / name
            out[f"{s}/{name}"] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


#: the files outputs() compares: a run meant only for that comparison builds just these
DATA_TARGETS = [f"results/{s}/{name}" for s in STUDIES
                for name in ("plan.parquet", "runs.parquet", "summary.parquet", "timeseries.parquet")]


@pytest.fixture
def reference(tiny_study):
    """The session's finished run of config/test.yaml, snakemake --cores 2 (tests/conftest.py); read-only."""
    return tiny_study


def _plans():
    from crmsim import config, pipeline
    cfg = config.load_config(TEST_CONFIG)
    return {s: pipeline.study_plan(cfg, s) for s in STUDIES}


def test_outputs_complete_and_readable(reference):
    plans = _plans()
    for s in STUDIES:
        d = reference / "results" / s
        plan = pd.read_parquet(d / "plan.parquet")
        assert len(plan) == len(plans[s])
        chunks = sorted(plans[s].chunk.unique())
        files = sorted(str(p.relative_to(d / "runs"))[:-len(".parquet")] for p in (d / "runs").rglob("*.parquet"))
        assert files == chunks                               # one Parquet per chunk
        runs = pd.read_parquet(d / "runs.parquet")
        assert set(runs.run_id) == set(plan.run_id) and len(runs) == len(plan)   # no run lost
        assert (runs.status.astype(str) == "ok").all()
        summary = pd.read_parquet(d / "summary.parquet")
        assert summary.n_runs.sum() == len(runs) and "ph_final_m_median" in summary
        assert len(pd.read_parquet(d / "runs")) == len(runs)  # the chunk folder reads in one call
        assert (reference / "logs" / s / "aggregate.log").exists()


def test_rerun_of_a_finished_run_has_nothing_to_do(reference):
    r = smk(reference, "--cores", "2", "-n")
    assert "Nothing to be done" in r.stdout + r.stderr


def test_interrupted_run_resumes_to_identical_results(reference, tmp_path):
    """A second run from scratch in its own folder, on one core until interrupted and then on two: its files
    are byte-identical to the reference's (which ran on two cores throughout), so the results depend on
    neither the core count, the job order nor an interrupt."""
    cmd = [SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(tmp_path), "--configfile",
           str(TEST_CONFIG), "--cores", "1"]
    # SIGINT back to its default in the child: a test run started in the background by a non-interactive
    # shell inherits SIGINT ignored, Python then installs no KeyboardInterrupt handler, and the interrupt
    # would be lost (the workflow ran to the end in two background CI runs)
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 240
    while time.time() < deadline:
        done = list((tmp_path / "results").rglob("runs/**/*.parquet")) if (tmp_path / "results").exists() else []
        if len(done) >= 2:
            break
        time.sleep(0.2)
    assert proc.poll() is None, "workflow finished before it could be interrupted"
    os.killpg(proc.pid, signal.SIGINT)
    proc.wait(timeout=120)
    n_done = len(list((tmp_path / "results").rglob("runs/**/*.parquet")))
    total = sum(len(p.chunk.unique()) for p in _plans().values())
    assert 2 <= n_done < total
    # no partial Parquet survives: every chunk file that exists is complete and readable
    for f in (tmp_path / "results").rglob("*.parquet"):
        pd.read_parquet(f)
    assert not [f for f in (tmp_path / "results").rglob("*") if f.name.endswith(".tmp")]
    r = smk(tmp_path, "--cores", "2", *DATA_TARGETS)
    assert outputs(tmp_path) == outputs(reference)
    # only the missing chunks were redone, plus at most the one job that was in flight when interrupted
    # (its file may be complete, but snakemake had not recorded the job as finished: it reruns it)
    redone = _count_jobs(r.stdout + r.stderr, "simulate")
    assert total - n_done <= redone <= total - n_done + 1, (redone, total, n_done)


def _count_jobs(log, rule):
    for line in log.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0] == rule and parts[1].isdigit():
            return int(parts[1])
    return -1


def test_config_change_reruns_only_what_it_affects(reference, tmp_path):
    """More draws in one study: only that study's changed or new chunks rerun (plus its plan/aggregate)."""
    wd = tmp_path / "wd"
    shutil.copytree(reference, wd, symlinks=True)
    import yaml
    cfg = yaml.safe_load(TEST_CONFIG.read_text())
    cfg["studies"]["same_k"]["draws"] = 25
    f = tmp_path / "more.yaml"
    f.write_text(yaml.safe_dump(cfg))
    r = smk(wd, "-n", config=f)
    from crmsim import config, pipeline
    old = _plans()["same_k"]
    new = pipeline.study_plan(config.load_config(f), "same_k")
    changed = [c for c in new.chunk.unique()
               if set(new[new.chunk == c].run_id) != set(old[old.chunk == c].run_id)]
    log = r.stdout + r.stderr
    assert len(changed) > len(old.chunk.unique())            # grown chunks and new chunks
    assert _count_jobs(log, "simulate") == len(changed)      # nothing of k_sweep or paper_schemes
    assert _count_jobs(log, "aggregate") == 1


def test_cluster_generic_executor_runs_self_contained_jobs(reference, tmp_path):
    pytest.importorskip("snakemake_executor_plugin_cluster_generic")
    submit = tmp_path / "submit.sh"
    submit.write_text('#!/usr/bin/env bash\n# stand-in for a batch system: run the job script detached\n'
                      f'echo "$1" >> {tmp_path / "submitted.log"}\n'
                      'nohup bash "$1" > "$1.out" 2>&1 &\necho $!\n')
    submit.chmod(0o755)
    wd = tmp_path / "wd"
    wd.mkdir()
    # one study is enough to show that jobs run from their declared inputs in fresh processes
    target = "results/same_k/runs.parquet"
    smk(wd, target, "--executor", "cluster-generic", "--cluster-generic-submit-cmd", str(submit), "--jobs", "3",
        "--latency-wait", "30", "--workflow-profile", "none", "--scheduler", "greedy",
        "--seconds-between-status-checks", "1")        # its jobs take seconds: not Snakemake's default 10 s
    assert (wd / target).read_bytes() == (reference / target).read_bytes()
    submitted = (tmp_path / "submitted.log").read_text().split()
    assert len(submitted) >= 1 + 3 + 1          # compile_kernels, three simulate chunks, aggregate


def test_lint_snakefmt_and_slurm_profile_parse():
    r = subprocess.run([SNAKEMAKE, "--lint"], cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    fmt = shutil.which("snakefmt") or str(Path(sys.executable).with_name("snakefmt"))
    r = subprocess.run([fmt, "--check", "Snakefile", "workflow/rules"], cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    pytest.importorskip("snakemake_executor_plugin_slurm")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(REPO / ".numba_cache"))
    r = subprocess.run([SNAKEMAKE, "--workflow-profile", "profiles/slurm", "-n", "--configfile", str(TEST_CONFIG)],
                       cwd=REPO, capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]


def test_default_config_plans_the_expected_jobs(tmp_path):
    from crmsim import config, pipeline
    cfg = config.load_config(REPO / "config" / "config.yaml")
    # a sequential study's later rounds wait for the checkpoint: a dry run lists the chunks of round 0
    chunks = [c for s in cfg["studies"] for c in pipeline.study_plan(cfg, s).chunk.unique()]
    n_chunks = sum(pipeline.chunk_round(c) in (None, 0) for c in chunks)
    assert any(pipeline.chunk_round(c) == 0 for c in chunks)
    # an empty working directory: results a user already has in the checkout must not change the plan
    r = subprocess.run([SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(tmp_path), "-n",
                        "--configfile", str(REPO / "config" / "config.yaml")], cwd=tmp_path, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    log = r.stdout + r.stderr
    assert _count_jobs(log, "simulate") == n_chunks
    assert _count_jobs(log, "aggregate") == len(cfg["studies"])
    assert 20 <= n_chunks <= 500


#: what only the stats, figures and report jobs need (about 1.5 s to import; Snakemake itself loads jinja2)
ANALYSIS_ONLY_MODULES = ("scipy.stats", "statsmodels", "matplotlib", "seaborn", "weasyprint")


def test_building_the_dag_imports_no_statistics_or_plotting(tmp_path):
    """Every Snakemake process builds the DAG (each dry run, and on a cluster each job again): doing so must
    not import the analysis' libraries. Checked in a real dry run, from the modules it had loaded at exit."""
    probe = ("import atexit, sys\n"
             f"watch = {ANALYSIS_ONLY_MODULES!r}\n"
             "atexit.register(lambda: print('LOADED', sorted(w for w in watch if w in sys.modules), file=sys.stderr))\n"
             "from snakemake.cli import main\n"
             "main(sys.argv[1:])\n")
    r = subprocess.run([sys.executable, "-c", probe, "-s", str(REPO / "Snakefile"), "--directory", str(tmp_path),
                        "-n", "--configfile", str(TEST_CONFIG)], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    assert _count_jobs(r.stdout + r.stderr, "report") == 1            # the whole DAG was built
    loaded = [line for line in r.stderr.splitlines() if line.startswith("LOADED")]
    assert loaded == ["LOADED []"], loaded


@pytest.mark.parametrize("edit,needle", [
    (lambda c: c["studies"]["k_sweep"].update(trajectories=["moon"]), "moon"),
    (lambda c: c["studies"]["k_sweep"]["schemes"][1].update(k=[]), "[]"),
    (lambda c: c["studies"]["k_sweep"].update(draws=-3), "-3"),
    (lambda c: c.update(rate_hz=0), "rate_hz"),
    (lambda c: c["studies"]["k_sweep"].update(drawz=3), "drawz"),
])
def test_bad_config_stops_before_any_job(tmp_path, edit, needle):
    import yaml
    cfg = yaml.safe_load(TEST_CONFIG.read_text())
    edit(cfg)
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(cfg))
    r = smk(tmp_path, "--cores", "1", config=f, check=False)
    assert r.returncode != 0
    msg = r.stdout + r.stderr
    assert "validat" in msg.lower() and needle in msg
    assert not (tmp_path / "results").exists()


# ---- hostile configs: one line naming the key, before any job, nothing of an earlier run touched

def _tiny_text():
    return TEST_CONFIG.read_text()


def _edited(edit):
    import yaml
    cfg = yaml.safe_load(_tiny_text())
    edit(cfg)
    return yaml.safe_dump(cfg)



HOSTILE_CONFIGS = {
    "duplicate-key": (lambda: _tiny_text() + "seed: 8\n", "given twice"),
    "alias-bomb": (lambda: BOMB, "aliases"),
    "top-key-typo": (lambda: _tiny_text().replace("spin:", "spinn:"), "spinn"),
    "duration-key-typo": (lambda: _tiny_text().replace("ballistic: 4}", "balistic: 4}", 1), "duration_s.balistic"),
    "timeseries-draws": (lambda: _tiny_text().replace("timeseries: {draws: 3}", "timeseries: {draws: 300}"),
                         "timeseries.draws"),
    "study-name-path": (lambda: _tiny_text().replace("  same_k:", "  ../x:"), "../x"),
    "rate-too-low": (lambda: _edited(lambda c: c.update(rate_hz=3, error_rate_hz=1, timeseries_rate_hz=1)),
                     "studies.k_sweep.rate_hz"),
    "ballistic-too-long": (lambda: _tiny_text().replace("ballistic: 4}", "ballistic: 4000}"), "flight time"),
    "omega-1e9": (lambda: _tiny_text().replace("omega_r1_dps: [60]", "omega_r1_dps: [1e9]"), "[-3600, 3600]"),
    "not-a-mapping": (lambda: "- 1\n- 2\n", "Config file must be given as JSON or YAML with keys at top level"),
}


def _check_refused(r, needle):
    err = r.stderr + r.stdout                # Snakemake's own messages go to stdout
    assert r.returncode != 0 and "Traceback" not in err, err[-3000:]
    ours = [ln for ln in err.splitlines() if ln.startswith("crmsim: ")]
    assert (len(ours) == 1 and needle in ours[0]) or needle in err, err[-3000:]


@pytest.mark.parametrize("name", sorted(HOSTILE_CONFIGS))
def test_hostile_config_refused_by_a_dry_run(tmp_path, name):
    text, needle = HOSTILE_CONFIGS[name]
    f = tmp_path / "bad.yaml"
    f.write_text(text())
    r = smk(tmp_path, "-n", config=f, check=False, timeout=120)
    _check_refused(r, needle)
    assert not (tmp_path / "results").exists()


def _tree(root):
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(Path(root).rglob("*")) if p.is_file()}


def test_hostile_configs_after_a_real_run_leave_its_results_identical(reference, tmp_path):
    """A finished study, then real runs (not -n) of broken configs: each stops before any job and no
    result file of the finished run changes (before the fix, Snakemake deleted valid chunks)."""
    wd = tmp_path / "wd"
    shutil.copytree(reference, wd, symlinks=True, ignore=shutil.ignore_patterns(".snakemake"))
    before = _tree(wd / "results")
    for name in ("rate-too-low", "ballistic-too-long", "timeseries-draws", "duplicate-key"):
        text, needle = HOSTILE_CONFIGS[name]
        f = tmp_path / f"{name}.yaml"
        f.write_text(text())
        r = smk(wd, "--cores", "1", config=f, check=False, timeout=300)
        assert r.returncode == 2, (name, r.stderr[-2000:])
        _check_refused(r, needle)
        assert _tree(wd / "results") == before, name
