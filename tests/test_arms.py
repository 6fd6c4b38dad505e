"""Study arms (issue 15, item 4): constant errors and noise apart, on the same draws.

A study with ``arms: [constants, noise]`` also runs, per IMU model M, ``M_constants`` (every drawn
constant, no noise) and ``M_noise`` (the noise alone).  Checked here on the output of ``crmsim batch``:
the constants arm carries the total run's drawn constants bit for bit and zero noise levels, the noise
arm zero constants and the total run's noise levels, and each arm's navigation error equals a run of
the same draw computed without the config machinery, from an IMU spec written out by hand with only
that arm's terms.
"""
import copy

import numpy as np
import pandas as pd
import pytest
import yaml

from crmsim import cli, config, imu, metrics, plan, platform, run, trajectory
from crmsim.errors import ConfigError
from crmsim.results import IMU_COLUMNS, NOISE_COLUMNS

SEED = 5
RATE = 200.0
DURATION = 3.0
DRAWS = 3

#: paper Table 1 (config/imu/paper_table1.yaml) written out again, split by hand into its two parts
TABLE1_CONSTANTS = {"gyro": {"bias_dph": [24, 24, 24], "scale_factor_ppm": [50, 50, 50], "installation_arcmin": [5, 5, 5]},
                    "accel": {"bias_mg": [2, 2, 2], "scale_factor_ppm": [50, 50, 50], "installation_arcmin": [5, 5, 5]}}
TABLE1_NOISE = {"gyro": {"arw_dpsh": 0.28}, "accel": {"vrw_ug_rthz": 50}}
#: a second model with Gauss-Markov bias instability, so that both kinds of noise are switched off and on
GM_CONSTANTS = {"gyro": {"bias_dph": [10, 12, 8], "scale_factor_ppm": [30, 20, 40], "installation_arcmin": [2, 3, 1]},
                "accel": {"bias_mg": [1, 0.5, 1.5], "scale_factor_ppm": [20, 20, 20], "installation_arcmin": [3, 3, 3]}}
GM_NOISE = {"gyro": {"arw_dpsh": 0.1, "bias_instability_dph": 5.0, "bias_corr_time_s": 2.0},
            "accel": {"vrw_ug_rthz": 30, "bias_instability_ug": 200.0, "bias_corr_time_s": 2.0}}


def _merge(a, b):
    return {s: {**a.get(s, {}), **b.get(s, {})} for s in ("gyro", "accel")}


def _hand_spec(parts: dict) -> imu.ImuSpec:
    return imu.parse_imu_spec({"distribution": "normal", **parts})


@pytest.fixture(scope="module")
def arms_study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("arms")
    gm_file = tmp / "gm.yaml"
    gm_file.write_text(yaml.safe_dump({"name": "gm", **_merge(GM_CONSTANTS, GM_NOISE)}))
    raw = {
        "seed": SEED, "rate_hz": RATE, "error_rate_hz": 100, "chunk": {"run_samples": 20000},
        "imu_models": {"table1": {"spec": "paper_table1", "distribution": "normal"},
                       "gm": {"spec": str(gm_file), "distribution": "normal"}},
        "studies": {"s": {"trajectories": ["stationary"], "duration_s": {"stationary": DURATION},
                          "imu_models": ["table1", "gm"], "draws": DRAWS, "arms": ["constants", "noise"],
                          "schemes": [{"scheme": "sins"}, {"scheme": "crm", "omega_r1_dps": [60], "k": [2, 3]}]}},
    }
    cfgf = tmp / "c.yaml"
    cfgf.write_text(yaml.safe_dump(raw))
    out = tmp / "out"
    assert cli.main(["batch", str(cfgf), "--out", str(out), "--threads", "1"]) == 0
    runs = pd.read_parquet(out / "s" / "runs.parquet")
    for c in ("imu_model", "base_imu_model", "arm", "scheme", "trajectory"):
        runs[c] = runs[c].astype(str)
    return raw, runs, pd.read_parquet(out / "s" / "plan.parquet")


def _arm_triples(runs):
    """{(scheme, K, base, draw): {arm: row}} over the runs."""
    out = {}
    for _, r in runs.iterrows():
        K = None if np.isnan(r.K) else float(r.K)                   # SINS: no K (NaN is no dict key)
        out.setdefault((r.scheme, K, r.base_imu_model, int(r.draw)), {})[r.arm] = r
    return out


def test_plan_lists_every_arm_of_every_model_on_the_same_draws(arms_study):
    raw, runs, plan_df = arms_study
    assert len(runs) == len(plan_df) == 3 * 2 * 3 * DRAWS            # settings x base models x arms x draws
    assert (runs.status == "ok").all()
    names = {"table1": ("table1", "total"), "table1_constants": ("table1", "constants"),
             "table1_noise": ("table1", "noise"), "gm": ("gm", "total"), "gm_constants": ("gm", "constants"),
             "gm_noise": ("gm", "noise")}
    got = {m: (b, a) for m, b, a in runs[["imu_model", "base_imu_model", "arm"]].drop_duplicates().itertuples(False)}
    assert got == names
    assert set(plan_df.arm.astype(str)) == {"total", "constants", "noise"}
    for key, arms in _arm_triples(runs).items():
        assert set(arms) == {"total", "constants", "noise"}, key
        ids = {arms[a].run_id for a in arms}
        assert len(ids) == 3                                         # the arms are different runs
    # the total arm keeps the run ids it has without arms (existing results stay valid)
    plain = copy.deepcopy(raw)
    del plain["studies"]["s"]["arms"]
    ids_plain = set(plan.expand_study(config.validate_config(plain), "s").run_id)
    assert ids_plain == set(runs[runs.arm == "total"].run_id)


def test_constants_arm_has_the_draws_constants_bit_for_bit_and_no_noise(arms_study):
    _, runs, _ = arms_study
    for key, arms in _arm_triples(runs).items():
        tot, con, noi = arms["total"], arms["constants"], arms["noise"]
        t_bits = tot[IMU_COLUMNS].to_numpy(np.float64).view(np.uint64)
        assert np.count_nonzero(tot[IMU_COLUMNS].to_numpy(np.float64)) == len(IMU_COLUMNS), key   # all drawn
        np.testing.assert_array_equal(con[IMU_COLUMNS].to_numpy(np.float64).view(np.uint64), t_bits)
        assert (con[NOISE_COLUMNS].to_numpy(np.float64) == 0).all(), key
        assert (noi[IMU_COLUMNS].to_numpy(np.float64) == 0).all(), key
        np.testing.assert_array_equal(noi[NOISE_COLUMNS].to_numpy(np.float64), tot[NOISE_COLUMNS].to_numpy(np.float64))
        assert tot.gyro_arw_radrts > 0 and tot.accel_vrw_mpsrts > 0
        assert (tot.gyro_bi_sigma_radps > 0) == (key[2] == "gm")


def test_drawn_constants_are_those_of_the_draw_alone(arms_study):
    """The constants columns are the draw's, realised from (seed, draw) alone by crmsim.imu.draw_imu."""
    _, runs, _ = arms_study
    for (scheme, K, base, d), arms in _arm_triples(runs).items():
        if base != "table1":
            continue
        want = imu.draw_imu(_hand_spec(_merge(TABLE1_CONSTANTS, TABLE1_NOISE)), SEED, int(d)).columns()
        np.testing.assert_array_equal(arms["constants"][IMU_COLUMNS].to_numpy(np.float64),
                                      np.array([want[c] for c in IMU_COLUMNS]))


def _independent(scheme, K, parts, d):
    sch = platform.make_scheme("sins") if scheme == "sins" else platform.make_scheme("crm", 60.0, k=float(K))
    return run.simulate(trajectory.load_trajectory("stationary"), sch, _hand_spec(parts), draw=int(d),
                        study_seed=SEED, rate_hz=RATE, duration=DURATION).stats


@pytest.mark.parametrize("base, constants, noise", [("table1", TABLE1_CONSTANTS, TABLE1_NOISE),
                                                    ("gm", GM_CONSTANTS, GM_NOISE)])
def test_each_arm_navigates_like_a_hand_written_spec_of_its_terms(arms_study, base, constants, noise):
    _, runs, _ = arms_study
    cols = metrics.stat_columns()
    for (scheme, K, b, d), arms in _arm_triples(runs).items():
        if b != base:
            continue
        for arm, parts in (("total", _merge(constants, noise)), ("constants", constants), ("noise", noise)):
            want = _independent(scheme, K, parts, d)
            got = arms[arm]
            for c in cols:
                assert got[c] == want[c] or (np.isnan(got[c]) and np.isnan(want[c])), (scheme, K, d, arm, c)
        # the noise does move the result: the constants arm is not the total run under another name
        assert arms["total"].ph_final_m != arms["constants"].ph_final_m
        assert arms["noise"].ph_final_m > 0


# ----------------------------------------------------------------------------- config

BASE = {"imu_models": {"t": {"spec": "paper_table1", "distribution": "normal"}},
        "studies": {"s": {"trajectories": ["stationary"], "imu_models": ["t"], "arms": ["constants", "noise"],
                          "schemes": [{"scheme": "sins"}]}}}


def _with(models=None, **study):
    raw = copy.deepcopy(BASE)
    if models is not None:
        raw["imu_models"].update(models)
    raw["studies"]["s"].update(study)
    return raw


def test_validation_registers_the_derived_models_once():
    cfg = config.validate_config(BASE)
    assert cfg["studies"]["s"]["imu_models"] == ["t", "t_constants", "t_noise"]
    assert cfg["imu_models"]["t_constants"] == {"spec": "paper_table1", "distribution": "normal",
                                                "terms": ["bias", "scale_factor", "installation"]}
    assert cfg["imu_models"]["t_noise"]["terms"] == ["noise"]
    assert config.validate_config(cfg) == cfg                       # validated again: nothing added
    assert config.study_arms(cfg, "s") == {"t": ("t", "total"), "t_constants": ("t", "constants"),
                                           "t_noise": ("t", "noise")}
    one = config.validate_config(_with(arms=["noise"]))
    assert one["studies"]["s"]["imu_models"] == ["t", "t_noise"] and "t_constants" not in one["imu_models"]
    # a study without imu_models takes the first model, and its arms
    no_list = copy.deepcopy(BASE)
    del no_list["studies"]["s"]["imu_models"]
    assert config.validate_config(no_list)["studies"]["s"]["imu_models"] == ["t", "t_constants", "t_noise"]
    # a user's model identical to the derived one is the same model, listed once
    same = config.validate_config(_with({"t_noise": {"spec": "paper_table1", "distribution": "normal",
                                                     "terms": ["noise"]}}, imu_models=["t", "t_noise"]))
    assert same["studies"]["s"]["imu_models"] == ["t", "t_noise", "t_constants"]
    # a study without arms sees every model as its own total
    plain = copy.deepcopy(BASE)
    del plain["studies"]["s"]["arms"]
    plain = config.validate_config(plain)
    assert config.study_arms(plain, "s") == {"t": ("t", "total")}


def test_arms_with_the_same_content_keep_their_own_rows():
    """bias_only and paper_table1 have the same noise levels, so their noise arms have the same content;
    each base model still has its own rows (run ids apart), and the total runs keep their ids."""
    raw = _with({"b": {"spec": "bias_only", "distribution": "normal"}}, imu_models=["t", "b"], draws=2)
    cfg = config.validate_config(raw)
    assert plan.imu_model_digest(cfg["imu_models"]["t_noise"]) == plan.imu_model_digest(cfg["imu_models"]["b_noise"])
    p = plan.expand_study(cfg, "s")
    counts = p.groupby(["base_imu_model", "arm"]).size().to_dict()
    assert counts == {(b, a): 2 for b in ("t", "b") for a in ("total", "constants", "noise")}
    assert p.run_id.is_unique
    del raw["studies"]["s"]["arms"]
    assert set(plan.expand_study(config.validate_config(raw), "s").run_id) == set(p[p.arm == "total"].run_id)


@pytest.mark.parametrize("raw, field", [
    (_with({"t_constants": {"spec": "bias_only", "distribution": "normal"}}), "imu_models.t_constants"),
    (_with({"t_noise": {"spec": "paper_table1", "distribution": "fixed", "terms": ["noise"]}}), "imu_models.t_noise"),
    (_with({"b": {"spec": "paper_table1", "terms": ["bias"]}}, imu_models=["t", "b"]), "studies.s.arms"),
    (_with(arms=["constants", "bias"]), "studies.s.arms[1]"),
    (_with(arms=["noise", "noise"]), "studies.s.arms"),
    (_with(arms=[]), "studies.s.arms"),
    (_with(arms="noise"), "studies.s.arms"),
])
def test_bad_arms_are_refused_naming_the_key(raw, field):
    with pytest.raises(ConfigError) as e:
        config.validate_config(raw)
    assert e.value.field == field, str(e.value)
    assert str(e.value).startswith(field + ":")


def test_bad_arms_stop_batch_with_exit_code_2(tmp_path, capsys):
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(_with({"t_constants": {"spec": "ideal"}})))
    assert cli.main(["batch", str(f), "--out", str(tmp_path / "out")]) == 2
    assert "imu_models.t_constants" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
