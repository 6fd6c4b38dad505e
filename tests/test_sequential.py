"""Sequential studies (crmsim.sequential): config rules, round plans, open groups, decisions, batch rounds."""
import copy
import json

import numpy as np
import pandas as pd
import pytest

from crmsim import cli, config, pipeline, sequential, stats, verdicts
from crmsim.errors import ConfigError

#: A study plan only (nothing simulated in most tests): two IMU model names, two rates, K 1 and 3, SINS.
CFG = {
    "seed": 5, "rate_hz": 200, "error_rate_hz": 20, "timeseries_rate_hz": 5,
    "imu_models": {"clear": {"spec": "bias_only", "distribution": "normal"},
                   "tie": {"spec": "paper_table1", "distribution": "normal"}},
    "verdicts": {"n0": 5},
    "studies": {"s": {"trajectories": ["stationary"], "duration_s": {"stationary": 1}, "imu_models": ["clear", "tie"],
                      "sequential": {"block": 10, "max_draws": 30, "futility": 1000},
                      "schemes": [{"scheme": "sins"}, {"scheme": "crm", "omega_r1_dps": [60], "k": [1, 3]}]}},
}


def _cfg(**study):
    c = copy.deepcopy(CFG)
    c["studies"]["s"].update(study)
    return c


@pytest.fixture(scope="module")
def cfg():
    return config.validate_config(copy.deepcopy(CFG))


@pytest.fixture(scope="module")
def full(cfg):
    return pipeline.study_plan(cfg, "s")


# --------------------------------------------------------------------------- config

def test_sequential_config_sets_draws_to_the_budget_and_is_idempotent(cfg):
    st = cfg["studies"]["s"]
    assert st["draws"] == 30 and st["sequential"]["measures"] == ["horizontal_position_final"]
    assert config.validate_config(cfg) == cfg                        # a validated config validates again
    assert config.validate_config(_cfg(draws=30))["studies"]["s"]["draws"] == 30


def test_config_knows_the_kn_first_stage_default():
    assert config.DEFAULT_KN_N0 == verdicts.DEFAULT_N0
    c = _cfg(sequential={"block": verdicts.DEFAULT_N0 - 1, "max_draws": 30})
    del c["verdicts"]
    with pytest.raises(ConfigError) as ei:
        config.validate_config(c)
    assert ei.value.field == "studies.s.sequential.block" and f"n0 = {verdicts.DEFAULT_N0}" in str(ei.value)


def test_schema_measures_are_the_registered_measures():
    items = config.config_schema()["$defs"]["study"]["properties"]["sequential"]["properties"]["measures"]["items"]
    assert items["enum"] == list(stats.PRIMARY_MEASURES)


@pytest.mark.parametrize("study,field", [
    ({"draws": 12}, "studies.s.draws"),
    ({"sequential": {"block": 10, "max_draws": 8}}, "studies.s.sequential.max_draws"),
    ({"sequential": {"block": 4, "max_draws": 30}}, "studies.s.sequential.block"),        # block < n0 = 5
    ({"sequential": {"block": 10}}, "studies.s.sequential.max_draws"),
    ({"sequential": {"block": 1, "max_draws": 30}}, "studies.s.sequential.block"),
    ({"sequential": {"block": 10, "max_draws": 30, "measures": ["bogus"]}}, "studies.s.sequential.measures[0]"),
    ({"sequential": {"block": 10, "max_draws": 30, "pace": 2}}, "studies.s.sequential.pace"),
])
def test_bad_sequential_blocks_are_refused_by_key(study, field):
    with pytest.raises(ConfigError) as ei:
        config.validate_config(_cfg(**study))
    assert ei.value.field == field, str(ei.value)


def test_too_many_rounds_are_refused():
    c = _cfg(sequential={"block": 5, "max_draws": 5 * (config.MAX_SEQUENTIAL_ROUNDS + 1)})
    with pytest.raises(ConfigError) as ei:
        config.validate_config(c)
    assert ei.value.field == "studies.s.sequential.block" and "rounds" in str(ei.value)


# --------------------------------------------------------------------------- plans

def test_full_plan_lists_every_run_up_to_the_budget_chunked_per_round(cfg, full):
    fixed = copy.deepcopy(CFG)
    del fixed["studies"]["s"]["sequential"]
    fixed["studies"]["s"]["draws"] = 30
    ref = pipeline.study_plan(config.validate_config(fixed), "s")
    assert sorted(full.run_id) == sorted(ref.run_id)                 # the same runs, ids and all
    cols = [c for c in ref.columns if c != "chunk"]
    pd.testing.assert_frame_equal(full[cols], ref[cols])             # in the same canonical order
    rounds = full.chunk.map(sequential.chunk_round)
    assert (rounds == full.draw // 10).all()                          # the round is the label's first folder
    assert full.chunk.str.match(r"round~\d{3}/trajectory~[^/]+/imu~[^/]+/omega_r1~[^/]+/block~\d{3}$").all()
    # blocks are numbered within a round: each round starts at block 000
    assert set(full.chunk.str.extract(r"block~(\d+)$")[0]) == {"000"}
    assert sequential.chunk_round("trajectory~stationary/imu~a/omega_r1~60/block~000") is None


def test_uneven_last_round_and_small_chunks():
    c = config.validate_config(_cfg(sequential={"block": 10, "max_draws": 25}))
    c["chunk"]["run_samples"] = 4 * 200 * 2                          # 4 draws of the 2 CRM settings per chunk
    p = pipeline.study_plan(c, "s")
    seq = sequential.settings(c, "s")
    assert seq.n_rounds == 3 and seq.draws(2) == (20, 25)
    assert p.draw.max() == 24
    crm = p[(p.scheme == "crm") & (p.imu_model == "clear")]
    per_round = crm.groupby(crm.chunk.map(sequential.chunk_round)).chunk.unique()
    assert [sorted(c.rsplit("/", 1)[1] for c in v) for v in per_round] == [["block~000", "block~001", "block~002"],
                                                                         ["block~000", "block~001", "block~002"],
                                                                         ["block~000", "block~001"]]
    with pytest.raises(ValueError):
        seq.draws(3)


def test_growing_rounds_double_and_end_at_the_budget():
    """growth 2: rounds of 10, 20, 40 draws, the last cut at max_draws; the plan's round labels, the
    rounds' draws and the verdicts' looks are the same boundaries."""
    c = config.validate_config(_cfg(sequential={"block": 10, "max_draws": 60, "growth": 2}))
    seq = sequential.settings(c, "s")
    assert config.round_bounds(10, 60, 2.0) == (10, 30, 60) and seq.n_rounds == 3
    assert [seq.draws(r) for r in range(3)] == [(0, 10), (10, 30), (30, 60)]
    assert seq.looks.points(45) == (10, 30) and seq.looks.planned == 3
    p = pipeline.study_plan(c, "s")
    rounds = p.chunk.map(sequential.chunk_round).to_numpy()
    for r, (lo, hi) in enumerate(seq.draws(r) for r in range(3)):
        assert set(p.draw[rounds == r]) == set(range(lo, hi))
    assert config.round_bounds(7, 7, 3.0) == (7,) and config.round_bounds(10, 35, 1.0) == (10, 20, 30, 35)
    with pytest.raises(ConfigError, match="growth"):
        config.validate_config(_cfg(sequential={"block": 10, "max_draws": 60, "growth": 0.5}))


def _decision(r, groups, next_round):
    return {"format": sequential.DECISION_FORMAT, "study": "s", "round": r, "draws": [10 * r, 10 * r + 10],
            "block": 10, "max_draws": 30, "measures": ["horizontal_position_final"], "groups": groups,
            "open_groups": sum(g["state"] == "open" for g in groups), "next_round": next_round}


def test_round_plan_keeps_exactly_the_rows_of_open_groups():
    c = config.validate_config(_cfg(schemes=[{"scheme": "sins"},
                                             {"scheme": "crm", "omega_r1_dps": [10, 30, 60], "k": [1, 3]}]))
    full = pipeline.study_plan(c, "s")
    seq = sequential.settings(c, "s")
    r0 = sequential.round_plan(full, seq, 0, None)
    assert len(r0) == (full.draw < 10).sum() and set(r0.draw) == set(range(10))
    groups = [
        {"kind": "K", "trajectory": "stationary", "omega_r1_dps": 10.0, "imu_model": "tie", "state": "open"},
        {"kind": "K", "trajectory": "stationary", "omega_r1_dps": 60.0, "imu_model": "tie", "state": "decided"},
        {"kind": "rate", "trajectory": "stationary", "imu_model": "clear", "K": 3.0, "state": "open"},
        {"kind": "rate", "trajectory": "stationary", "imu_model": "clear", "K": 1.0, "state": "budget"},
    ]
    r1 = sequential.round_plan(full, seq, 1, _decision(0, groups, 1))
    got = set(zip(r1.omega_r1_dps, r1.imu_model, r1.K))
    # the open K group: both K at 10 deg/s; the open rate group: K = 3 at every rate >= 20 deg/s; no SINS
    assert got == {(10.0, "tie", 1.0), (10.0, "tie", 3.0), (30.0, "clear", 3.0), (60.0, "clear", 3.0)}
    assert set(r1.draw) == set(range(10, 20)) and len(r1) == 4 * 10
    with pytest.raises(ValueError):
        sequential.round_plan(full, seq, 2, _decision(0, groups, 1))     # not the decision of round 1
    with pytest.raises(ValueError):
        sequential.round_plan(full, seq, 1, None)


# --------------------------------------------------------------------------- decisions on synthetic runs

def _synthetic(rows: pd.DataFrame) -> pd.DataFrame:
    """Runs with a known answer: 'clear' K = 3 is much better than K = 1 (small noise);
    'tie' K = 1 and 3 have the same mean and a large noise, so KN cannot decide within 30 draws."""
    out = rows.copy()
    val = np.empty(len(rows))
    for i, (m, K, d, sch) in enumerate(zip(rows.imu_model, rows.K, rows.draw, rows.scheme)):
        rng = np.random.default_rng([int(d), int(0 if np.isnan(K) else K), 1 if m == "clear" else 2])
        if m == "clear":
            val[i] = (1.0 if K == 3 else 2.0) + 0.01 * rng.standard_normal()
        else:
            val[i] = 1.0 + 0.5 * rng.standard_normal()
        if sch == "sins":
            val[i] = 5.0
    out["ph_final_m"] = np.abs(val)
    out["status"] = "ok"
    return out


def _run_rounds(cfg, full, order=None):
    seq = sequential.settings(cfg, "s")
    runs, decisions, previous, scheduled = [], [], None, []
    for r in range(seq.n_rounds):
        rows = sequential.round_plan(full, seq, r, previous)
        scheduled.append(rows)
        runs.append(_synthetic(rows))
        allruns = pd.concat(runs, ignore_index=True)
        if order is not None:
            allruns = allruns.sample(frac=1.0, random_state=order).reset_index(drop=True)
        previous = sequential.decide(cfg, "s", r, allruns, previous)
        decisions.append(previous)
        if previous["next_round"] is None:
            break
    return decisions, scheduled


def _state(decision, kind, model):
    return [g for g in decision["groups"] if g["kind"] == kind and g["imu_model"] == model]


def test_a_clear_winner_closes_after_round_0_and_a_near_tie_runs_to_the_budget(cfg, full):
    decisions, scheduled = _run_rounds(cfg, full)
    assert [d["round"] for d in decisions] == [0, 1, 2] and decisions[-1]["next_round"] is None
    (clear,) = _state(decisions[0], "K", "clear")
    assert clear["state"] == "decided" and clear["verdicts"]["horizontal_position_final"]["k2_or_k3_best"] == "yes"
    assert clear["draws"] == 10 and clear["n_draws_used"] == 10
    (tie,) = _state(decisions[0], "K", "tie")
    assert tie["state"] == "open"
    for r in (1, 2):
        rows = scheduled[r]
        assert set(rows.imu_model) == {"tie"} and set(rows.scheme) == {"crm"}     # only the open group
        assert set(rows.draw) == set(range(10 * r, 10 * r + 10)) and len(rows) == 2 * 10
    (tie,) = _state(decisions[-1], "K", "tie")
    assert tie["state"] == "budget" and tie["draws"] == 30 and tie["n_draws_used"] == 30
    assert tie["verdicts"]["horizontal_position_final"]["k2_or_k3_best"] == "undecided"
    assert _state(decisions[-1], "K", "clear") == [clear]                          # closed entries carried over
    # one rate per K here: no rate group to judge
    assert not [g for g in decisions[0]["groups"] if g["kind"] == "rate"]


def test_a_group_that_would_need_far_more_than_the_budget_stops_as_futile(cfg, full):
    """The near tie needs thousands of draws (sd 0.7 of the differences against a 5 % margin of 0.05):
    with the default futility (2 x the 30-draw budget) it stops after round 0, undecided, stating them;
    the clear group is unaffected."""
    cfg2 = config.validate_config(_cfg(sequential={"block": 10, "max_draws": 30}))
    assert cfg2["studies"]["s"]["sequential"]["futility"] == sequential.DEFAULT_FUTILITY == 2
    decisions, scheduled = _run_rounds(cfg2, full)
    assert [d["round"] for d in decisions] == [0] and decisions[-1]["next_round"] is None
    assert len(scheduled) == 1                                     # no round 1: nothing was left open
    (tie,) = _state(decisions[-1], "K", "tie")
    assert tie["state"] == "futile" and tie["draws"] == 10 and tie["draws_needed"] > 2 * 30
    assert tie["verdicts"]["horizontal_position_final"]["k2_or_k3_best"] == "undecided"
    (clear,) = _state(decisions[-1], "K", "clear")
    assert clear["state"] == "decided" and clear["draws"] == 10
    assert "1 stopped as futile" in sequential.summary(decisions[-1])
    # a futility factor beyond what the tie asks for keeps it running to the budget
    (tie,) = _state(_run_rounds(cfg, full)[0][-1], "K", "tie")
    assert tie["state"] == "budget" and tie["draws"] == 30


def test_decisions_are_deterministic_and_independent_of_row_order(cfg, full):
    a, _ = _run_rounds(cfg, full)
    b, _ = _run_rounds(cfg, full, order=3)
    assert [sequential.decision_text(d) for d in a] == [sequential.decision_text(d) for d in b]
    text = sequential.decision_text(a[0])
    assert json.loads(text) == a[0] and sequential.parse_decision(text) == a[0]
    assert sequential.decision_text(json.loads(text)) == text                     # canonical: one layout


def test_a_closed_group_stays_closed(cfg, full):
    seq = sequential.settings(cfg, "s")
    rows0 = sequential.round_plan(full, seq, 0, None)
    d0 = sequential.decide(cfg, "s", 0, _synthetic(rows0), None)
    # pretend the near tie had been decided after round 0: nothing reopens it, and nothing else is open
    forced = copy.deepcopy(d0)
    for g in forced["groups"]:
        g["state"] = "decided" if g["imu_model"] == "tie" else g["state"]
    forced["groups"][0]["state"] = "open"          # the clear group open instead
    forced["next_round"] = 1
    rows1 = sequential.round_plan(full, seq, 1, forced)
    assert set(rows1.imu_model) == {"clear"}
    d1 = sequential.decide(cfg, "s", 1, _synthetic(pd.concat([rows0, rows1])), forced)
    assert [g for g in d1["groups"] if g["imu_model"] == "tie"] == [g for g in forced["groups"]
                                                                     if g["imu_model"] == "tie"]
    assert d1["next_round"] is None
    with pytest.raises(ValueError):
        sequential.decide(cfg, "s", 2, _synthetic(rows0), d0)                   # d0 schedules round 1


def test_rate_groups_open_and_close(cfg):
    c = config.validate_config(_cfg(imu_models=["clear"],
                                    schemes=[{"scheme": "crm", "omega_r1_dps": [30, 60], "k": [1, 3]}]))
    full = pipeline.study_plan(c, "s")
    rows = sequential.round_plan(full, sequential.settings(c, "s"), 0, None)
    runs = _synthetic(rows)
    # K = 3: the same mean at both rates with little noise -> equivalent ('yes'); K = 1: +50 % at 60 deg/s -> 'no'
    runs.loc[(runs.K == 1) & (runs.omega_r1_dps == 60), "ph_final_m"] *= 1.5
    d = sequential.decide(c, "s", 0, runs, None)
    rate = {g["K"]: g for g in d["groups"] if g["kind"] == "rate"}
    assert rate[3.0]["verdicts"]["horizontal_position_final"]["rate_above_20dps_hardly_matters"] == "yes"
    assert rate[1.0]["verdicts"]["horizontal_position_final"]["rate_above_20dps_hardly_matters"] == "no"
    assert all(g["state"] == "decided" for g in rate.values())
    v = stats.verdicts(runs, ["horizontal_position_final"], settings=None, max_draws=30)
    assert len(v[v.claim == sequential.RATE_CLAIM].dropna(subset=["K"])) == len(rate)


def test_plan_of_rounds_needs_a_chain_of_decisions(cfg, full):
    decisions, scheduled = _run_rounds(cfg, full)
    done = sequential.plan_of_rounds(full, sequential.settings(cfg, "s"), decisions[::-1])
    assert sorted(done.run_id) == sorted(pd.concat(scheduled).run_id)
    with pytest.raises(ValueError):
        sequential.plan_of_rounds(full, sequential.settings(cfg, "s"), decisions[:2])     # round 1 schedules 2
    with pytest.raises(ValueError):
        sequential.plan_of_rounds(full, sequential.settings(cfg, "s"), decisions[1:])


def test_decision_files_round_trip_and_bad_files_are_refused(cfg, full, tmp_path):
    decisions, _ = _run_rounds(cfg, full)
    path = sequential.decision_path(tmp_path / "s", 0)
    sequential.write_decision(decisions[0], path)
    assert path.as_posix().endswith("s/rounds/round~000/decision.json")
    assert sequential.read_decision(path) == decisions[0]
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "something else"}')
    with pytest.raises(ConfigError):
        sequential.read_decision(bad)
    bad.write_text("{not json")
    with pytest.raises(ConfigError):
        sequential.read_decision(bad)


# --------------------------------------------------------------------------- real runs (tiny)

def test_a_chunk_job_runs_only_the_rows_the_decision_keeps(cfg, full, tmp_path):
    seq = sequential.settings(cfg, "s")
    d0 = sequential.decide(cfg, "s", 0, _synthetic(sequential.round_plan(full, seq, 0, None)), None)
    dpath = sequential.write_decision(d0, tmp_path / "d0.json")
    chunk = "round~001/trajectory~stationary/imu~tie/omega_r1~60/block~000"
    rows = sequential.scheduled_rows(pipeline.chunk_rows(full, chunk), dpath)
    want = sequential.round_plan(full, seq, 1, d0)
    assert sorted(r["run_id"] for r in rows) == sorted(want.loc[want.chunk == chunk, "run_id"]) and len(rows) == 20
    opts = {"divergence_bound_m": 1e6, "error_rate_hz": 20.0, "timeseries_rate_hz": 5.0}
    n = pipeline.run_chunk(rows, {"tie": cfg["imu_models"]["tie"]}, opts, tmp_path / "r.parquet",
                           tmp_path / "t.parquet")
    assert n == 20 and sorted(pd.read_parquet(tmp_path / "r.parquet").run_id) == sorted(r["run_id"] for r in rows)
    with pytest.raises(ValueError):                  # a round-0 chunk has no decision to follow
        sequential.scheduled_rows(pipeline.chunk_rows(full, chunk.replace("round~001", "round~000")), dpath)
    closed = "round~001/trajectory~stationary/imu~clear/omega_r1~60/block~000"
    with pytest.raises(ValueError):                  # a chunk of closed groups is never a job
        sequential.scheduled_rows(pipeline.chunk_rows(full, closed), dpath)


def test_batch_runs_rounds_splits_and_resumes(capsys, tmp_path):
    import yaml

    c = _cfg(sequential={"block": 5, "max_draws": 10})
    c["studies"]["s"]["schemes"] = [{"scheme": "crm", "omega_r1_dps": [60], "k": [1, 3]}]
    cfgf = tmp_path / "c.yaml"
    cfgf.write_text(yaml.safe_dump(c))
    out = tmp_path / "out"
    # one share of round 0 only: no decision yet, nothing consolidated
    assert cli.main(["batch", str(cfgf), "--out", str(out), "--chunk", "1/2", "--threads", "1"]) == 0
    err = capsys.readouterr().err
    assert "s round 0: 20 runs in 2 chunks; 1 chunks (10 runs) to compute" in err and "missing" in err
    assert not (out / "s" / "rounds").exists() and not (out / "s" / "runs.parquet").exists()
    assert cli.main(["batch", str(cfgf), "--out", str(out), "--threads", "1"]) == 0
    err = capsys.readouterr().err
    assert "s round 0: 20 runs in 2 chunks; 1 chunks (10 runs) to compute" in err   # the other share only
    assert "no further round" in err
    runs = pd.read_parquet(out / "s" / "runs.parquet")
    planned = pd.read_parquet(out / "s" / "plan.parquet")
    assert sorted(runs.run_id) == sorted(planned.run_id)
    decisions = [sequential.read_decision(p) for p in sorted((out / "s" / "rounds").rglob("decision.json"))]
    assert decisions[-1]["next_round"] is None
    before = {p: p.read_bytes() for p in (out / "s").rglob("*") if p.is_file()}
    assert cli.main(["batch", str(cfgf), "--out", str(out), "--threads", "1"]) == 0     # done: nothing to compute
    err = capsys.readouterr().err
    assert "0 chunks (0 runs) to compute" in err and " 1 chunks" not in err
    assert {p: p.read_bytes() for p in (out / "s").rglob("*") if p.is_file()} == before
    assert cli.main(["check", str(cfgf)]) == 0
    assert "s: at most 40 runs in 4 chunks (sequential" in capsys.readouterr().out
