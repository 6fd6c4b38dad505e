"""crmsim.stats on synthetic paired data with known answers."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from crmsim import stats

K_GRID = (-1.0, 0.0, 0.5, 1.0, 2.0, 3.0, 4.0)
STAT_COLUMNS = ("ph_final_m", "pU_final_m", "roll_maxabs_deg", "pitch_maxabs_deg", "yaw_maxabs_deg", "v3_final_mps")


def synthetic_runs(log_median_by_k, *, n_draws=30, trajectories=("stationary",), rates=(60.0,), draw_sd=0.8,
                   noise_sd=0.25, seed=0, imu_model="bias_only", with_sins=True, rate_exponent=0.0):
    """A runs table whose values are exp(log_median(K) + draw effect + noise) (lognormal, paired by draw).

    The median of each K's marginal distribution is exactly exp(log_median(K)) (times
    (rate / 60)^rate_exponent), which the tests use as the truth.  Draw effects are shared by every K
    and rate of a trajectory: that is the pairing.  Other statistic columns are fixed multiples.
    """
    rng = np.random.default_rng(seed)
    parts = []
    for traj in trajectories:
        draw_effect = rng.normal(0.0, draw_sd, n_draws)
        for w1 in rates:
            for k, mu in log_median_by_k.items():
                value = np.exp(mu + rate_exponent * np.log(w1 / 60.0) + draw_effect + rng.normal(0, noise_sd, n_draws))
                parts.append(_rows(traj, "srm" if k == 0 else "crm", float(k), w1, imu_model, value))
        if with_sins:
            parts.append(_rows(traj, "sins", float("nan"), 0.0, imu_model, np.exp(4.0 + draw_effect)))
    df = pd.concat(parts, ignore_index=True)
    for c in ("study", "trajectory", "scheme", "imu_model", "status"):
        cats = sorted(set(df[c]) | ({"ok", "diverged"} if c == "status" else set()))
        df[c] = pd.Categorical(df[c], categories=cats)
    return df


def _rows(traj, scheme, k, w1, imu_model, value):
    n = len(value)
    draws = np.arange(n)
    return pd.DataFrame({
        "study": "synthetic", "trajectory": traj, "scheme": scheme, "K": k, "omega_r1_dps": w1,
        "omega_r2_dps": (0.0 if math.isnan(k) else k * w1), "imu_model": imu_model, "draw": draws,
        "seed": 7, "run_id": [f"{traj}/{scheme}/{k:g}/{w1:g}/{d}" for d in draws], "duration_s": 60.0,
        "status": "ok", "ph_final_m": value, "pU_final_m": -0.3 * value, "roll_maxabs_deg": -0.01 * value,
        "pitch_maxabs_deg": 0.02 * value, "yaw_maxabs_deg": 0.05 * value, "v3_final_mps": 0.03 * value,
    })


PLANTED = {-1.0: 1.2, 0.0: 2.5, 0.5: 1.0, 1.0: 1.3, 2.0: 0.5, 3.0: 0.0, 4.0: 0.35}


@pytest.fixture(scope="module")
def planted():
    return synthetic_runs(PLANTED, n_draws=40, trajectories=("stationary", "ballistic"), seed=11)


# ----------------------------------------------------------------------------- small functions


def test_holm_hand_worked_example():
    # m = 4; sorted: 0.005*4 = 0.02, 0.01*3 = 0.03, 0.03*2 = 0.06, 0.04*1 = 0.04 -> running max 0.06
    p = [0.01, 0.04, 0.03, 0.005]
    np.testing.assert_allclose(stats.holm(p), [0.03, 0.06, 0.06, 0.02])
    # clipped at 1, and monotone in the raw order
    np.testing.assert_allclose(stats.holm([0.5, 0.6]), [1.0, 1.0])
    np.testing.assert_allclose(stats.holm([0.02, 0.2, 0.9]), [0.06, 0.4, 0.9])
    # NaN stays NaN and does not count in m
    out = stats.holm([0.01, np.nan, 0.04])
    assert np.isnan(out[1])
    np.testing.assert_allclose(out[[0, 2]], [0.02, 0.04])
    assert stats.holm([]).shape == (0,)


def test_friedman_matches_scipy_and_handles_two_levels_and_ties():
    rng = np.random.default_rng(3)
    for k in (3, 5):
        x = rng.normal(size=(12, k))
        x[:, 1] = x[:, 0]  # ties inside every block
        stat, p = stats.friedman(x)
        ref = sps.friedmanchisquare(*x.T)
        assert stat == pytest.approx(ref.statistic, rel=1e-12)
        assert p == pytest.approx(ref.pvalue, rel=1e-12)
    stat, p = stats.friedman(rng.normal(size=(10, 2)))
    assert np.isfinite(stat) and 0.0 <= p <= 1.0
    assert stats.friedman(np.ones((5, 3))) == (0.0, 1.0)
    assert all(np.isnan(stats.friedman(np.ones((1, 3)))))


def test_paired_wilcoxon_identical_samples():
    assert stats.paired_wilcoxon([1.0, 2.0, 3.0], [1.0, 2.0, 3.0]) == (0.0, 1.0)
    _, p = stats.paired_wilcoxon(np.arange(1.0, 11.0), np.arange(1.0, 11.0) + 1.0)
    assert p < 0.01


def test_measures_registered_raw_and_units(planted):
    roll = stats.measure_values(planted, "roll_max_abs")
    assert (roll >= 0).all()
    np.testing.assert_allclose(roll, planted["roll_maxabs_deg"].abs())
    np.testing.assert_allclose(stats.measure_values(planted, "vertical_position_final_abs"),
                               planted["pU_final_m"].abs())
    np.testing.assert_allclose(stats.measure_values(planted, "v3_final_mps"), planted["v3_final_mps"])
    assert stats.measure_unit("velocity_final") == "m/s"
    assert stats.measure_unit("v3_final_mps") == "m/s"
    assert stats.measure_unit("roll_maxabs_deg") == "deg"
    assert stats.measure_unit("phiE_final_rad") == "rad"
    assert stats.measure_unit("ph_final_m") == "m"
    assert stats.measure_label("horizontal_position_final") == "final horizontal position error (m)"
    with pytest.raises(KeyError):
        stats.measure_values(planted, "no_such_measure")
    for name, (fn, unit, desc) in stats.PRIMARY_MEASURES.items():
        assert len(fn(planted)) == len(planted) and unit and desc


# ----------------------------------------------------------------------------- planted optimum


def test_planted_optimum_found_with_ci_and_argmin_probability(planted):
    measure = "horizontal_position_final"
    fr = stats.friedman_tests(planted, measure)
    assert len(fr) == 2 and (fr["best_K"] == 3.0).all()
    assert (fr["p_value"] < 1e-6).all()
    assert (fr["levels"] == "-1, 0, 0.5, 1, 2, 3, 4").all()  # SINS is not a level
    assert (fr["n_draws_used"] == 40).all() and (fr["n_draws_dropped_diverged"] == 0).all()

    pw = stats.pairwise_vs_best(planted, measure)
    assert set(pw.loc[pw["is_best"], "K"]) == {3.0}
    best_rows = pw[pw["is_best"]]
    assert best_rows["p_holm"].isna().all() and (best_rows["median_ratio_to_best"] == 1.0).all()
    assert (pw.loc[~pw["is_best"], "median_ratio_to_best"] > 1.0).all()
    # K far from the optimum are significantly worse after Holm
    far = pw[pw["K"].isin([-1.0, 0.0, 0.5, 1.0])]
    assert far["significant"].all()

    boot = stats.bootstrap_medians(planted, measure, n_resamples=2000, seed=5)
    for traj, g in boot.groupby("trajectory"):
        g = g.set_index("K")
        assert g["p_best"].sum() == pytest.approx(1.0)
        assert g["p_best"].idxmax() == 3.0
        true_median = math.exp(PLANTED[3.0])
        assert g.loc[3.0, "ci_low"] <= true_median <= g.loc[3.0, "ci_high"]
        assert (g["ci_low"] <= g["median"]).all() and (g["median"] <= g["ci_high"]).all()
    # seeded: the same call gives the same numbers
    again = stats.bootstrap_medians(planted, measure, n_resamples=2000, seed=5)
    pd.testing.assert_frame_equal(boot, again)


def test_bootstrap_resamples_draws_jointly_for_every_k():
    df = synthetic_runs({2.0: 0.0, 3.0: 0.5}, n_draws=25, seed=2, with_sins=False)
    # make K = 3 an exact copy of K = 2: a paired bootstrap gives identical CIs and a 50/50 arg-min split
    df.loc[df["K"] == 3.0, "ph_final_m"] = df.loc[df["K"] == 2.0, "ph_final_m"].to_numpy()
    boot = stats.bootstrap_medians(df, "horizontal_position_final", n_resamples=2000, seed=1).set_index("K")
    assert boot.loc[2.0, "ci_low"] == boot.loc[3.0, "ci_low"]
    assert boot.loc[2.0, "ci_high"] == boot.loc[3.0, "ci_high"]
    assert boot.loc[2.0, "p_best"] == pytest.approx(0.5) and boot.loc[3.0, "p_best"] == pytest.approx(0.5)
    with pytest.raises(ValueError):
        stats.bootstrap_medians(df, "horizontal_position_final", n_resamples=500)


# ----------------------------------------------------------------------------- null: nominal rates


def test_no_difference_rejects_at_nominal_rate():
    reps, n_draws, ks = 200, 20, (2.0, 3.0, 4.0)
    rng = np.random.default_rng(2024)
    draws = np.arange(n_draws)
    parts = []
    for r in range(reps):
        effect = rng.normal(0, 0.8, n_draws)
        for k in ks:
            parts.append(pd.DataFrame({"trajectory": f"rep{r:03d}", "scheme": "crm", "K": k, "omega_r1_dps": 60.0,
                                       "imu_model": "m", "draw": draws, "status": "ok",
                                       "ph_final_m": np.exp(effect + rng.normal(0, 0.3, n_draws))}))
    df = pd.concat(parts, ignore_index=True)
    tolerance = 3.0 * math.sqrt(0.05 * 0.95 / reps)  # three binomial standard deviations

    fr = stats.friedman_tests(df, "horizontal_position_final")
    assert len(fr) == reps
    assert abs((fr["p_value"] < 0.05).mean() - 0.05) <= tolerance

    # a single pre-specified pair (K = 3 against K = 2) on the same blocks
    blocks = stats.paired_blocks(df, "horizontal_position_final")
    p_pair = np.array([stats.paired_wilcoxon(b.table[3.0], b.table[2.0])[1] for b in blocks])
    assert abs((p_pair < 0.05).mean() - 0.05) <= tolerance

    # the Holm-corrected family against the (data-chosen) best K: familywise rate near alpha
    pw = stats.pairwise_vs_best(df, "horizontal_position_final")
    family = pw.groupby("trajectory")["significant"].any()
    assert abs(family.mean() - 0.05) <= tolerance


# ----------------------------------------------------------------------------- divergence and pairing


def test_diverged_runs_drop_their_draw_and_are_counted():
    df = synthetic_runs({0.0: 1.0, 2.0: 0.2, 3.0: 0.0}, n_draws=20, seed=4)
    crm = df["scheme"].astype(str) != "sins"
    # three diverged runs in two draws (draw 3 at K = 2 and K = 3, draw 7 at K = 0), with absurd values
    for k, d in ((2.0, 3), (3.0, 3), (0.0, 7)):
        i = df.index[crm & (df["K"] == k) & (df["draw"] == d)]
        df.loc[i, "status"] = "diverged"
        df.loc[i, "ph_final_m"] = 1e9
    # one missing run (draw 11 at K = 3) and a diverged SINS run, which must not matter
    df = df.drop(df.index[crm & (df["K"] == 3.0) & (df["draw"] == 11)])
    df.loc[df.index[(df["scheme"].astype(str) == "sins") & (df["draw"] == 0)], "status"] = "diverged"

    fr = stats.friedman_tests(df, "horizontal_position_final").iloc[0]
    assert fr["n_draws_total"] == 20
    assert fr["n_draws_dropped_diverged"] == 2
    assert fr["n_draws_dropped_incomplete"] == 1
    assert fr["n_draws_used"] == 17
    assert fr["n_runs_diverged"] == 3

    pw = stats.pairwise_vs_best(df, "horizontal_position_final").set_index("K")
    assert pw.loc[2.0, "n_runs_diverged"] == 1 and pw.loc[0.0, "n_runs_diverged"] == 1
    kept = df[crm.loc[df.index] & ~df["draw"].isin([3, 7, 11])]
    for k in (0.0, 2.0, 3.0):
        expected = np.median(kept.loc[kept["K"] == k, "ph_final_m"])
        assert pw.loc[k, "median"] == pytest.approx(expected)
        assert pw.loc[k, "n_draws_used"] == 17

    boot = stats.bootstrap_medians(df, "horizontal_position_final")
    assert (boot["n_draws_used"] == 17).all() and (boot["ci_high"] < 1e6).all()

    v = stats.verdicts(df, "horizontal_position_final")
    assert (v.loc[v["claim"] != "rate_above_20dps_hardly_matters", "n_draws_dropped_diverged"] == 2).all()


def test_duplicate_runs_in_a_block_are_an_error():
    df = synthetic_runs({2.0: 0.0, 3.0: 0.0}, n_draws=5, with_sins=False)
    twice = pd.concat([df, df.assign(study="other")], ignore_index=True)
    with pytest.raises(ValueError, match="duplicate"):
        stats.friedman_tests(twice, "horizontal_position_final")
    out = stats.friedman_tests(twice, "horizontal_position_final", group_by=("study",) + stats.GROUP_KEYS)
    assert len(out) == 2


# ----------------------------------------------------------------------------- verdicts


def _verdict(df, claim, measure="horizontal_position_final"):
    v = stats.verdicts(df, measure)
    row = v[v["claim"] == claim]
    assert len(row) == 1, row
    return row.iloc[0]


def _tight(log_median_by_k, **kw):
    """Paired draws tight enough for KN to decide in tens of draws (the truth is the log-medians)."""
    return synthetic_runs(log_median_by_k, **{"draw_sd": 0.1, "noise_sd": 0.05, "n_draws": 40, **kw})


def test_verdict_best_k2_is_yes_and_inner_all_worse_is_yes():
    df = _tight({-1.0: 1.5, 0.0: 2.5, 0.5: 1.2, 1.0: 1.6, 2.0: 0.0, 3.0: 0.6, 4.0: 0.8}, seed=21)
    row = _verdict(df, "k2_or_k3_best")
    assert row["best_K"] == 2.0 and row["selected_set"] == "{2}"
    assert row["verdict"] == "yes" and row["reason"].startswith("With probability ≥ 95 %, the best K is in")
    assert row["procedure"].startswith("sequential screening") and row["alpha"] == 0.05
    assert row["delta"] == pytest.approx(0.05 * row["best_mean"], rel=0.2)     # 5 % of the best level
    inner = _verdict(df, "k_in_pm1_worse")
    assert inner["verdict"] == "yes"


def test_verdict_no_equivalent_undecided_and_na():
    # best K = 4, K = 2 and 3 clearly worse -> no
    row = _verdict(_tight({2.0: 1.0, 3.0: 0.8, 4.0: 0.0}, seed=5), "k2_or_k3_best")
    assert row["verdict"] == "no" and "not in" in row["reason"] and row["selected_set"] == "{4}"
    assert _verdict(_tight({2.0: 1.0, 4.0: 0.0}, seed=5), "k_in_pm1_worse")["verdict"] == "n/a"
    # K = 0.5 and K = 3 share one true level, K = 0 far worse -> equivalent (not a KN pick between ties)
    row = _verdict(_tight({0.0: 2.0, 0.5: 0.0, 3.0: 0.0}, seed=6), "k_in_pm1_worse")
    assert row["verdict"] == "equivalent" and "within" in row["reason"]
    # the best K is in [-1, 1] by far more than the margin -> no
    assert _verdict(_tight({0.5: 0.0, 1.0: -0.3, 3.0: 0.0}, seed=6), "k_in_pm1_worse")["verdict"] == "no"
    # K = 4 best by a few %, noisy, few draws: K = 2, 3 not screened out, not within 5 % -> undecided
    row = _verdict(synthetic_runs({2.0: 0.05, 3.0: 0.02, 4.0: 0.0}, seed=7, draw_sd=0.1, noise_sd=0.3, n_draws=12),
                   "k2_or_k3_best")
    assert row["verdict"] == "undecided" and row["draws_needed"] > 12
    assert f"about {int(row['draws_needed'])} draws" in row["reason"]
    # neither 2 nor 3 tested -> n/a
    assert _verdict(_tight({0.0: 1.0, 4.0: 0.0}, seed=6), "k2_or_k3_best")["verdict"] == "n/a"


def test_verdict_margin_from_the_config():
    df = _tight({2.0: 0.0, 3.0: 0.02, 4.0: 0.6}, seed=3, n_draws=60)
    wide = stats.VerdictSettings.from_config({"verdicts": {"margins": {"horizontal_position_final": {"absolute": 0.5}}}})
    row = stats.verdicts(df, "horizontal_position_final", settings=wide).query("claim == 'k2_or_k3_best'").iloc[0]
    assert row["delta"] == 0.5 and row["delta_spec"].startswith("0.5")
    assert row["verdict"] == "yes"


def test_rate_claim_from_a_same_k_study():
    rates = (10.0, 20.0, 40.0, 80.0, 160.0)
    flat = synthetic_runs({2.0: 0.0}, rates=rates, n_draws=30, seed=9, with_sins=False)
    rt = stats.rate_tests(flat, "horizontal_position_final").iloc[0]
    assert rt["rates_dps"] == "20, 40, 80, 160"  # 10 deg/s is below the threshold
    assert rt["n_rates"] == 4 and rt["verdict"] == "yes"
    # the new verdict asks for equivalence within the margin: these noisy 30 draws cannot show it
    row = _verdict(flat, "rate_above_20dps_hardly_matters")
    assert row["verdict"] == "undecided" and row["draws_needed"] > 30
    tight = _tight({2.0: 0.0}, rates=rates, n_draws=30, seed=9, with_sins=False)
    row = _verdict(tight, "rate_above_20dps_hardly_matters")
    assert row["verdict"] == "yes" and row["K"] == 2.0 and np.isnan(row["omega_r1_dps"])
    assert "within ±" in row["reason"]
    # K claims need several K: n/a for a same-K study
    assert (stats.verdicts(flat, "horizontal_position_final").query("claim == 'k2_or_k3_best'")["verdict"]
            == "n/a").all()
    # error proportional to 1/omega_r1: 8x from 20 to 160 deg/s -> no, and the reason gives the numbers
    falling = synthetic_runs({2.0: 0.0}, rates=rates, n_draws=30, seed=9, with_sins=False, rate_exponent=-1.0)
    rt = stats.rate_tests(falling, "horizontal_position_final").iloc[0]
    assert rt["verdict"] == "no"
    assert _verdict(falling, "rate_above_20dps_hardly_matters")["verdict"] == "no"
    assert rt["ratio_max_to_min"] == pytest.approx(8.0, rel=0.3)
    assert rt["rate_at_min_dps"] == 160.0 and rt["rate_at_max_dps"] == 20.0
    assert "Friedman p < 0.001" in rt["reason"] and "ratio" in rt["reason"]
    # no same-K study in a K scan at one rate -> one n/a row
    kscan = synthetic_runs({2.0: 0.0, 3.0: 0.0}, seed=1)
    assert _verdict(kscan, "rate_above_20dps_hardly_matters")["verdict"] == "n/a"


# ----------------------------------------------------------------------------- theory vs simulation, output


def test_theory_vs_simulation_side_by_side_with_spearman():
    pred = pd.DataFrame({"K": [0.0, 2.0, 3.0, 4.0], "predicted": [50.0, 1.3, 0.8, 0.6]})
    sim = pd.Series([30.0, 2.0, 1.1, 0.9], index=[0.0, 2.0, 3.0, 4.0])
    out = stats.theory_vs_simulation(pred, sim)
    assert list(out["K"]) == [0.0, 2.0, 3.0, 4.0]
    assert out["spearman_rho"].iloc[0] == pytest.approx(1.0) and out["n_K"].iloc[0] == 4
    reversed_sim = pd.DataFrame({"K": [0.0, 2.0, 3.0, 4.0], "median": [0.1, 0.2, 0.3, 0.4]})
    assert stats.theory_vs_simulation(pred, reversed_sim)["spearman_rho"].iloc[0] == pytest.approx(-1.0)
    ref = sps.spearmanr([50.0, 1.3, 0.8, 0.6], [1.0, 3.0, 2.0, 0.5]).statistic
    mixed = pd.Series([1.0, 3.0, 2.0, 0.5], index=[0.0, 2.0, 3.0, 4.0])
    assert stats.theory_vs_simulation(pred, mixed)["spearman_rho"].iloc[0] == pytest.approx(ref)


def test_theory_predictions_wrapper_uses_k_scan_with_the_data_duration(planted):
    from crmsim import imu, theory, units

    spec = imu.load_imu_spec("bias_only")
    stationary = planted[planted["trajectory"].astype(str) == "stationary"]
    pred = stats.theory_predictions(stationary, {"bias_only": spec})
    assert list(pred["K"]) == list(K_GRID) and (pred["duration_s"] == 60.0).all()
    direct = theory.k_scan(units.dps(60.0), list(K_GRID), spec, 60.0)
    np.testing.assert_allclose(pred["predicted"], direct["dP_horizontal_m_total"])
    boot = stats.bootstrap_medians(stationary, "horizontal_position_final")
    cmp = stats.theory_vs_simulation(pred, boot)
    assert len(cmp) == len(K_GRID) and {"ci_low", "ci_high", "spearman_rho"} <= set(cmp.columns)
    with pytest.raises(KeyError):
        stats.theory_predictions(stationary, {})


def test_tables_write_to_parquet(tmp_path, planted):
    tables = stats.analyse(planted, ["horizontal_position_final", "roll_max_abs"], n_resamples=2000)
    assert set(tables) == {"friedman", "pairwise", "bootstrap", "rate", "verdicts"}
    for name, table in tables.items():
        path = tmp_path / f"{name}.parquet"
        stats.write_parquet(table, path)
        back = pd.read_parquet(path)
        assert list(back.columns) == list(table.columns) and len(back) == len(table)
    v = tables["verdicts"]
    assert set(v["verdict"]) <= {"yes", "no", "equivalent", "undecided", "n/a"}
    assert set(v["claim"]) == set(stats.CLAIMS)


def test_noise_arm_is_the_floor_not_a_test_of_k():
    total = _tight({2.0: 0.0, 3.0: 0.6, 4.0: 0.8}, seed=4)
    noise = _tight({2.0: 0.0, 3.0: 0.6, 4.0: 0.8}, seed=4, imu_model="m_noise")
    runs = pd.concat([total.assign(arm="total"), noise.assign(arm="noise")], ignore_index=True)
    for c in ("imu_model", "arm"):
        runs[c] = runs[c].astype(str)
    v = stats.verdicts(runs, "horizontal_position_final")
    k = v[v.claim != "rate_above_20dps_hardly_matters"]
    floor = k[k.imu_model == "m_noise"]
    assert (floor.verdict == "n/a").all() and floor.reason.str.startswith("noise arm (noise alone)").all()
    judged = k[(k.imu_model == "bias_only") & (k.claim == "k2_or_k3_best")]
    assert judged.verdict.iloc[0] == "yes"                       # the same values, judged on the total arm
    # the rate claim likewise: K = 2 at 20 and 60 deg/s, far apart (rate_exponent 1: a factor 3)
    total = _tight({2.0: 0.0}, seed=5, rates=(20.0, 60.0), rate_exponent=1.0, with_sins=False)
    noise = _tight({2.0: 0.0}, seed=5, rates=(20.0, 60.0), rate_exponent=1.0, with_sins=False, imu_model="m_noise")
    runs = pd.concat([total.assign(arm="total"), noise.assign(arm="noise")], ignore_index=True)
    for c in ("imu_model", "arm"):
        runs[c] = runs[c].astype(str)
    v = stats.verdicts(runs, "horizontal_position_final")
    rate = v[(v.claim == "rate_above_20dps_hardly_matters")].set_index("imu_model")
    assert rate.loc["bias_only", "verdict"] == "no"
    assert rate.loc["m_noise", "verdict"] == "n/a" and rate.loc["m_noise", "reason"].startswith("noise arm")


def test_one_home_for_the_measures():
    """crmsim.metrics.MEASURES is the list: the statistics, the summaries and the config schema agree with it."""
    from crmsim import config, metrics, pipeline, stats

    assert list(stats.PRIMARY_MEASURES) == list(metrics.MEASURES)
    schema = config.config_schema()["$defs"]["study"]["properties"]["sequential"]["properties"]["measures"]
    assert schema["items"]["enum"] == list(metrics.MEASURES)
    assert list(pipeline.SUMMARY_MEASURES) == ["ph_final_m", "abs_pU_final_m", "abs_roll_maxabs_deg",
                                               "abs_pitch_maxabs_deg", "abs_yaw_maxabs_deg", "v3_final_mps"]


def test_bootstrap_and_verdicts_in_forked_processes_are_the_same_tables():
    # several groups (two trajectories x two rates) so that the groups really are split between processes
    runs = synthetic_runs(PLANTED, n_draws=25, trajectories=("stationary", "ballistic"), rates=(30.0, 60.0), seed=5)
    one = stats.bootstrap_medians(runs, seed=3)
    two = stats.bootstrap_medians(runs, seed=3, processes=2)
    pd.testing.assert_frame_equal(one, two, check_exact=True)
    assert one["trajectory"].nunique() == 2 and one["omega_r1_dps"].nunique() == 2
    v_one = stats.verdicts(runs)
    v_two = stats.verdicts(runs, processes=2)
    pd.testing.assert_frame_equal(v_one, v_two, check_exact=True)
    assert set(v_one["verdict"]) - {"n/a"}        # judged rows, not only placeholders
