"""A sequential study through the Snakemake workflow (decide checkpoint per round) and `crmsim batch`:
rounds add draws to exactly the groups still open, each round runs once, a finished run has nothing to
redo, an interrupted second run resumes to the same files, and the batch CLI gives the same runs."""
import hashlib
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml
from session_runs import once_per_session, session_log, shared_temp, write_shared

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
STUDY = "k_sweep"
#: Stationary, 2 s at 200 Hz; blocks of 10 draws up to 30, no futility stop (so the open groups run to the
#: budget).  With this seed some groups decide after round 0 and the others run on.
CONFIG = {
    "seed": 3, "rate_hz": 200, "error_rate_hz": 20, "timeseries_rate_hz": 5,
    "imu_models": {"bias_only": {"spec": "bias_only", "distribution": "normal"},
                   "table1": {"spec": "paper_table1", "distribution": "normal"}},
    "verdicts": {"n0": 5},
    "report": {"name": "sequential_test", "title": "sequential workflow test"},
    "studies": {STUDY: {"trajectories": ["stationary"], "duration_s": {"stationary": 2},
                        "imu_models": ["bias_only", "table1"], "sequential": {"block": 10, "max_draws": 30,
                                                                                  "futility": 1000},
                        "schemes": [{"scheme": "sins"}, {"scheme": "crm", "omega_r1_dps": [30, 60], "k": [1, 3]}]}},
}
TARGETS = [f"results/{STUDY}/{f}.parquet" for f in ("plan", "runs", "summary", "timeseries")] + \
    ["results/stats/verdicts.parquet"]


@pytest.fixture(scope="session")
def config_file(tmp_path_factory):
    """The study's config in the session's shared temporary folder: both xdist workers run the same file."""
    return write_shared(shared_temp(tmp_path_factory) / "sequential.yaml", yaml.safe_dump(CONFIG))


def smk_cmd(workdir, config_file, *args):
    return [SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(workdir), *args, *TARGETS,
            "--configfile", str(config_file)]


def smk(workdir, config_file, *args, check=True):
    return subprocess.run(smk_cmd(workdir, config_file, *args), cwd=workdir, capture_output=True, text=True,
                          check=check)


def digests(workdir):
    """sha256 of every file under results/ (chunks, decisions, plan, consolidated tables, statistics)."""
    root = Path(workdir) / "results"
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file() and p.name != ".kernels_compiled"}


@pytest.fixture(scope="session")
def reference_run(tmp_path_factory, config_file):
    """The study from scratch on two cores, once per session (tests/session_runs.py): its folder and
    Snakemake's log."""
    wd = once_per_session(tmp_path_factory, "sequential_reference",
                          lambda wd: smk_cmd(wd, config_file, "--cores", "2"))
    return wd, session_log(tmp_path_factory, "sequential_reference")


@pytest.fixture(scope="session")
def reference(reference_run):
    return reference_run[0]


def _decisions(wd):
    from crmsim import sequential
    files = sorted((Path(wd) / "results" / STUDY / "rounds").glob("round~*/decision.json"))
    return [sequential.read_decision(f) for f in files]


def _round_runs(wd, r):
    from crmsim import results
    return results.load(Path(wd) / "results" / STUDY / "runs" / f"round~{r:03d}")


def _full_plan():
    from crmsim import config, pipeline
    return pipeline.study_plan(config.validate_config(CONFIG), STUDY)


def test_rounds_add_draws_to_exactly_the_open_groups(reference):
    from crmsim import stats
    from crmsim.verdicts import VerdictSettings
    from crmsim.selection import Looks

    decisions = _decisions(reference)
    assert [d["round"] for d in decisions] == list(range(len(decisions)))
    assert all(d["next_round"] == d["round"] + 1 for d in decisions[:-1]) and decisions[-1]["next_round"] is None
    # the test means something: one group closes after round 0, one runs to the budget
    states0 = {g["state"] for g in decisions[0]["groups"]}
    assert {"open", "decided"} <= states0
    assert any(g["state"] == "budget" and g["draws"] == 30 for g in decisions[-1]["groups"])
    assert len(decisions) == 3
    full = _full_plan()
    runs0 = _round_runs(reference, 0)
    assert sorted(runs0.run_id) == sorted(full[full.draw < 10].run_id)                  # round 0: everything
    settings = VerdictSettings.from_config(CONFIG)
    for prev, cur in zip(decisions, decisions[1:]):
        r = cur["round"]
        k_open = {(g["trajectory"], g["omega_r1_dps"], g["imu_model"]) for g in prev["groups"]
                  if g["kind"] == "K" and g["state"] == "open"}
        rate_open = {(g["trajectory"], g["imu_model"], g["K"]) for g in prev["groups"]
                     if g["kind"] == "rate" and g["state"] == "open"}
        at = full[(full.draw >= 10 * r) & (full.draw < 10 * r + 10) & (full.scheme != "sins")]
        want = {rid for rid, t, w, m, K in zip(at.run_id, at.trajectory, at.omega_r1_dps, at.imu_model, at.K)
                if (t, w, m) in k_open or (w >= 20 and (t, m, K) in rate_open)}
        got = _round_runs(reference, r)
        assert want and sorted(got.run_id) == sorted(want), r                       # exactly the open groups
        # and the open groups are exactly those whose verdict was still undecided after the round before
        so_far = pd.concat([_round_runs(reference, q) for q in range(r)], ignore_index=True)
        v = stats.verdicts(so_far, ["horizontal_position_final"], settings=settings,
                           looks=Looks(max_draws=30, block=10))           # the rounds' looks: alpha / 3 each
        undecided = v[v.verdict == "undecided"]
        still_k = {(t, w, m) for t, w, m, c in zip(undecided.trajectory, undecided.omega_r1_dps,
                                                    undecided.imu_model, undecided.claim)
                   if c != "rate_above_20dps_hardly_matters"}
        still_rate = {(t, m, K) for t, m, K, c in zip(undecided.trajectory, undecided.imu_model, undecided.K,
                                                      undecided.claim)
                      if c == "rate_above_20dps_hardly_matters" and not math.isnan(K)}
        if r == 1:                                        # after round 0 every group was judged
            assert k_open == still_k and rate_open == still_rate
        else:                                             # later only those open before; closed stays closed
            judged = {(g["trajectory"], g["omega_r1_dps"], g["imu_model"]) for g in decisions[r - 2]["groups"]
                      if g["kind"] == "K" and g["state"] == "open"}
            assert k_open == still_k & judged
    # SINS is in no group: round 0 only; plan.parquet lists exactly the runs that were done
    runs = pd.read_parquet(reference / "results" / STUDY / "runs.parquet")
    assert set(runs.loc[runs.scheme == "sins", "draw"]) == set(range(10))
    planned = pd.read_parquet(reference / "results" / STUDY / "plan.parquet")
    assert sorted(planned.run_id) == sorted(runs.run_id) and len(runs) < len(full)
    # the report's verdicts: every round's draws; each group states the draws it used, as its decision did
    v = pd.read_parquet(reference / "results" / "stats" / "verdicts.parquet")
    v = v[v.measure == "horizontal_position_final"]
    last = {(g["trajectory"], g["omega_r1_dps"], g["imu_model"]): g for g in decisions[-1]["groups"]
            if g["kind"] == "K"}
    for row in v.itertuples():
        g = last[(row.trajectory, row.omega_r1_dps, row.imu_model)]
        assert row.n_draws_used == g["n_draws_used"] == g["draws"]
        assert row.verdict == g["verdicts"]["horizontal_position_final"][row.claim]
        assert f"{g['draws']} draws" in row.reason
    assert {10, 30} <= set(v.n_draws_used)


def test_each_round_runs_once_and_a_rerun_has_nothing_to_do(reference_run, config_file):
    reference, log = reference_run
    chunks = len(list((reference / "results" / STUDY / "runs").rglob("*.parquet")))
    assert _count_finished(log, "simulate") == chunks == 12
    assert _count_finished(log, "decide") == 3
    r = smk(reference, config_file, "--cores", "2", "-n")
    assert "Nothing to be done" in r.stdout + r.stderr


def _count_finished(log, rule):
    """Jobs of ``rule`` that ran (the job table printed first lacks the jobs a checkpoint adds later)."""
    return sum(1 for line in log.splitlines() if line.strip().startswith("Finished jobid") and
               line.rstrip().endswith(f"(Rule: {rule})"))


def test_interrupted_run_resumes_to_identical_results(reference, config_file, tmp_path):
    """A second run from scratch, on one core until interrupted inside round 1 and then on two: every file
    byte-identical to the reference's (two cores throughout)."""
    cmd = [SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(tmp_path), "--cores", "1", *TARGETS,
           "--configfile", str(config_file)]
    # SIGINT back to its default in the child (see tests/workflow/test_workflow.py)
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    runs_dir = tmp_path / "results" / STUDY / "runs"
    deadline = time.time() + 300
    while time.time() < deadline:
        # interrupt inside round 1: its decision of round 0 is written and one of its chunks is done
        if list(runs_dir.glob("round~001/**/*.parquet")):
            break
        time.sleep(0.2)
    assert proc.poll() is None, "workflow finished before it could be interrupted"
    os.killpg(proc.pid, signal.SIGINT)
    proc.wait(timeout=120)
    assert not (tmp_path / "results" / STUDY / "runs.parquet").exists()
    n_done = len(list(runs_dir.rglob("*.parquet")))
    total = len(list((reference / "results" / STUDY / "runs").rglob("*.parquet")))
    assert 7 <= n_done < total                             # round 0 (6 chunks) and part of round 1
    for f in (tmp_path / "results").rglob("*.parquet"):
        pd.read_parquet(f)                                 # no partial file survives
    r = smk(tmp_path, config_file, "--cores", "2")
    assert digests(tmp_path) == digests(reference)
    redone = _count_finished(r.stdout + r.stderr, "simulate")
    assert total - n_done <= redone <= total - n_done + 1, (redone, total, n_done)


def test_batch_cli_gives_the_same_runs(reference, config_file, tmp_path):
    out = tmp_path / "out"
    r = subprocess.run([str(Path(sys.executable).with_name("crmsim")), "batch", str(config_file), "--out", str(out),
                        "--threads", "1"], capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr[-2000:]
    a = pd.read_parquet(reference / "results" / STUDY / "runs.parquet")
    b = pd.read_parquet(out / STUDY / "runs.parquet")
    assert set(a.run_id) == set(b.run_id) and len(a) == len(b)
    pd.testing.assert_frame_equal(a, b)
    for rel in ["plan.parquet", "runs.parquet"] + [str(p.relative_to(reference / "results" / STUDY))
                                                   for p in (reference / "results" / STUDY / "rounds").rglob("*.json")]:
        assert (out / STUDY / rel).read_bytes() == (reference / "results" / STUDY / rel).read_bytes(), rel
