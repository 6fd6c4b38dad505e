"""crmsim design: the selection procedure, and the command end to end against the closed forms.

The known-answer case: a stationary IMU with constant biases and no noise.  Every draw is then the
same, so the simulation's ranking of the constant-rate candidates is deterministic, and the closed
forms (crmsim.theory_noise, an independent derivation) say which is best: the residue falls with the
platform rates, so the best sits at the rate limit.
"""
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import crmsim
from crmsim import cli, selection
from crmsim.errors import ConfigError

CRMSIM = [sys.executable, "-m", "crmsim.cli"]


# --------------------------------------------------------------------------- the selection procedure

def test_select_batch_keeps_the_best_with_probability_one_minus_alpha():
    """Means 0, 0.05, ..., one unit of noise, six looks: the best is screened out in at most alpha of the
    repetitions (Bonferroni over looks and pairs is conservative), and the procedure has teeth."""
    rng = np.random.default_rng(11)
    R, n, k = 2000, 310, 6
    Y = rng.standard_normal((R, n, k)) + 0.05 * np.arange(k)
    looks = selection.Looks(max_draws=310, block=10, growth=2)
    res = selection.select_batch(Y, delta=1e-6, alpha=0.05, looks=looks)
    lost = ~res.alive[:, 0]
    assert lost.mean() <= 0.05
    # a single look spending all of alpha loses the best more often: the looks' correction is doing work
    one = selection.select_batch(Y, delta=1e-6, alpha=0.05 * looks.planned, looks=looks)
    assert (~one.alive[:, 0]).mean() > lost.mean()


def test_select_batch_stops_on_one_survivor_or_a_set_within_delta():
    rng = np.random.default_rng(3)
    Y = rng.standard_normal((1, 400, 5))
    Y[0, :, 2] -= 5.0                                            # far better: alone at the first look
    res = selection.select_batch(Y, delta=0.1, looks=selection.Looks(max_draws=400, block=20))
    assert selection.SELECT_STATUS[res.status[0]] == "best" and res.n_draws[0] == 20
    assert res.alive[0].tolist() == [False, False, True, False, False]
    Y = rng.standard_normal((1, 400, 4)) * 0.1                   # equal, margin 1: within delta at once
    res = selection.select_batch(Y, delta=1.0, looks=selection.Looks(max_draws=400, block=20))
    assert selection.SELECT_STATUS[res.status[0]] == "within_delta" and res.alive[0].all()


def test_select_batch_refuses_bad_input():
    with pytest.raises(ConfigError):
        selection.select_batch(np.ones((1, 10, 1)), delta=1.0)
    with pytest.raises(ConfigError):
        selection.select_batch(np.ones((1, 10, 3)), delta=-1.0)


# --------------------------------------------------------------------------- the command end to end

@pytest.fixture(scope="module")
def constant_bias_spec(tmp_path_factory):
    p = tmp_path_factory.mktemp("imu") / "bias.yaml"
    p.write_text("name: bias_const\ndistribution: fixed\ngyro: {bias_dph: [24, 24, 24]}\n"
                 "accel: {bias_mg: [2, 2, 2]}\n")
    return p


def _design_args(out, **kw):
    args = {"--trajectory": "stationary", "--duration": "20", "--rate": "100", "--max-rate-dps": "120",
            "--max-accel-dps2": "500", "--seed": "5", "--out": str(out), **kw}
    argv = ["design"]
    for k, v in args.items():
        argv += [k, v]
    return argv


def test_known_answer_selects_the_candidate_the_theory_says(constant_bias_spec, tmp_path, capsys):
    out = tmp_path / "d"
    rc = cli.main(_design_args(out, **{"--imu": str(constant_bias_spec), "--distribution": "fixed",
                                       "--rates-dps": "20,30,60", "--k": "2,3,4,-2,-4,1", "--dwell": "",
                                       "--block": "4", "--max-draws": "8", "--budget-runs": "1000"}))
    assert rc == 0
    rank = pd.read_parquet(out / "ranking.parquet")
    cands = pd.read_parquet(out / "candidates.parquet")
    theory = cands[cands.status == "simulate"].sort_values("theory_m")
    assert rank.selected.sum() == 1                               # no noise: one look decides
    assert rank.candidate.iloc[0] == theory.candidate.iloc[0] == "CRM 30/-120"   # |K| = 4 at the 120 deg/s limit
    # the simulated order of every candidate is the closed form's order, and the levels agree within 2 %
    assert rank.candidate.tolist() == theory.candidate.tolist()
    merged = rank.merge(theory[["candidate", "theory_m"]], on="candidate", suffixes=("", "_t"))
    assert np.allclose(merged.objective, merged.theory_m_t, rtol=0.02)
    # within the motor limits, K = 1 listed as infeasible and not run
    assert (cands.omega_r1_dps.abs() <= 120).all() and (cands.omega_r2_dps.abs() <= 120).all()
    assert set(cands.candidate[cands.status == "infeasible"]) == {"CRM 20/20", "CRM 30/30", "CRM 60/60"}
    text = capsys.readouterr().out
    assert "CRM 30/-120" in text and "recommended: crmsim simulate" in text
    cmd = (out / "recommended.txt").read_text().splitlines()[0]
    assert "--omega-r1 30 --omega-r2 -120" in cmd
    # the recommended command reproduces the design's number for that candidate
    r = subprocess.run(CRMSIM + cmd.split()[1:] + ["--json"], capture_output=True, text=True, check=True)
    import json

    assert np.isclose(json.loads(r.stdout)["ph_final_m"], rank.objective.iloc[0], rtol=1e-12)


@pytest.fixture(scope="module")
def noisy_design(tmp_path_factory):
    """paper_table1 drawn per unit (normal), with noise, the default delta: >= 30 candidates, twice."""
    outs = []
    for name in ("a", "b"):
        out = tmp_path_factory.mktemp(f"design_{name}")
        argv = _design_args(out, **{"--imu": "paper_table1", "--duration": "10", "--rates-dps": "10,20,30,45,60,90",
                                    "--block": "10", "--max-draws": "150", "--budget-runs": "12000"})
        assert cli.main(argv) == 0
        outs.append(out)
    return outs


def test_noisy_design_within_budget_selects_a_set_with_its_probability(noisy_design):
    out = noisy_design[0]
    rank = pd.read_parquet(out / "ranking.parquet")
    assert len(rank) >= 30
    assert rank.runs.sum() <= 12000
    assert rank.selected.any() and (rank.state[rank.selected] == "selected").all()
    assert np.isclose(rank.p_best.sum(), 1.0)
    html = (out / "design.html").read_text()
    assert "with probability &gt;= 95 %" in html or "with probability >= 95 %" in html
    # survivors first, then by objective; every CI holds its mean
    assert rank.selected.tolist() == sorted(rank.selected.tolist(), reverse=True)
    assert ((rank.ci_low <= rank.objective) & (rank.objective <= rank.ci_high)).all()
    conf = pd.read_parquet(out / "candidates.parquet")
    assert set(rank.candidate) == set(conf.candidate[conf.status == "simulate"])


def test_noisy_design_is_byte_identical_on_rerun(noisy_design):
    a, b = noisy_design
    names = ["ranking.parquet", "candidates.parquet", "history.parquet", "recommended.txt", "recommended.yaml",
             "design.html", "design.pdf", "design/runs.parquet"]
    for n in names:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n


def test_an_interrupted_design_continues_from_its_draws(noisy_design, tmp_path):
    import shutil

    src = noisy_design[0]
    out = tmp_path / "resumed"
    shutil.copytree(src, out)
    rounds = sorted((out / "design" / "rounds").iterdir())
    last = rounds[-1].name                                         # round~RRR of the last round
    assert len(rounds) >= 2
    for f in (out / "design" / "runs" / last).rglob("*.parquet"):
        f.unlink()
    (rounds[-1] / "decision.json").unlink()
    for n in ("ranking.parquet", "design.html", "design/runs.parquet"):
        (out / n).unlink()
    kept = {p: p.stat().st_mtime_ns for p in (out / "design" / "runs" / rounds[0].name).rglob("*.parquet")}
    argv = _design_args(out, **{"--imu": "paper_table1", "--duration": "10", "--rates-dps": "10,20,30,45,60,90",
                                "--block": "10", "--max-draws": "150", "--budget-runs": "12000"})
    assert cli.main(argv) == 0
    assert all(p.stat().st_mtime_ns == t for p, t in kept.items())   # the earlier rounds were not rerun
    assert (out / "ranking.parquet").read_bytes() == (src / "ranking.parquet").read_bytes()


def test_python_entry_point_returns_the_ranking(noisy_design, tmp_path):
    """crmsim.design continues the CLI's design from its files (same config), returning the same table."""
    import shutil

    out = tmp_path / "api"
    shutil.copytree(noisy_design[0], out)
    rank = crmsim.design("paper_table1", "stationary", 120, 500, out=out, rate_hz=100, seed=5,
                         duration_s={"stationary": 10.0}, rates_dps=[10, 20, 30, 45, 60, 90], block=10,
                         max_draws=150, budget_runs=12000)
    assert isinstance(rank, pd.DataFrame)
    pd.testing.assert_frame_equal(rank, pd.read_parquet(noisy_design[0] / "ranking.parquet"))


@pytest.mark.parametrize("extra, field", [
    ({"--max-rate-dps": "2"}, "--max-rate-dps"),                 # limits that admit no candidate
    ({"--measure": "speed_m"}, "--measure"),
    ({"--budget-runs": "-5"}, "--budget-runs"),
    ({"--budget-runs": "30"}, "--budget-runs"),                  # less than the first round
    ({"--max-accel-dps2": "0"}, "--max-accel-dps2"),
    ({"--trajectory": "nowhere"}, "--trajectory"),
    ({"--imu": "no_such_imu.yaml"}, "--imu"),
    ({"--trajectory": "ballistic", "--duration": "1000"}, "--duration"),    # beyond the flight
    ({"--rate": "-5"}, "--rate"),
])
def test_bad_input_is_one_line_naming_the_option(extra, field, tmp_path):
    argv = _design_args(tmp_path / "x", **{"--imu": "paper_table1", **extra})
    r = subprocess.run(CRMSIM + argv, capture_output=True, text=True, env={**os.environ, "COLUMNS": "200"})
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0], r.stderr
    assert not (tmp_path / "x").exists()                          # nothing written before the check
