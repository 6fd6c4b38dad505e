"""The CLI contract: JSON keys, output files, one-line errors with exit code 2."""
import json

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from crmsim import cli


def _run(capsys, *argv):
    rc = cli.main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_simulate_json_keys(capsys):
    rc, out, err = _run(capsys, "simulate", "--trajectory", "stationary", "--scheme", "crm", "--omega-r1", "60",
                        "--k", "2", "--imu", "paper_table1", "--duration", "6", "--json")
    assert rc == 0
    d = json.loads(out)
    for key in ("roll_maxabs_deg", "phiN_final_rad", "vE_rms_mps", "pN_final_m", "ph_maxabs_m",
                "duration_s", "samples", "status"):
        assert key in d
    assert d["samples"] == 6000 and d["status"] == "ok"
    assert np.isfinite(d["ph_maxabs_m"]) and d["ph_maxabs_m"] > 0


def test_simulate_fraction_k_and_omega_r2_agree(capsys):
    base = ["simulate", "--trajectory", "stationary", "--scheme", "crm", "--omega-r1", "60", "--imu",
            "paper_table1", "--duration", "3", "--json"]
    _, a, _ = _run(capsys, *base, "--k", "1/3")
    _, b, _ = _run(capsys, *base, "--omega-r2", "20")
    assert json.loads(a) == json.loads(b)


def test_save_timeseries_and_imu(capsys, tmp_path):
    ts = tmp_path / "ts.parquet"
    im = tmp_path / "imu.parquet"
    rc, _, _ = _run(capsys, "simulate", "--trajectory", "accel_decel", "--scheme", "srm", "--omega-r1", "60",
                    "--imu", "paper_table1", "--duration", "4", "--save-timeseries", str(ts),
                    "--timeseries-rate", "10", "--save-imu", str(im))
    assert rc == 0
    df = pd.read_parquet(ts)
    assert list(df.columns[:1]) == ["t"]
    for c in ("phi_E", "phi_N", "phi_U", "dv_E", "dv_N", "dv_U", "dp_E", "dp_N", "dp_U",
              "d_pitch", "d_roll", "d_yaw"):
        assert c in df.columns and df[c].dtype == np.float32
    assert df["t"].iloc[1] == pytest.approx(0.1) and len(df) == 41
    imu = pd.read_parquet(im)
    for c in ("t", "dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z", "lat_deg", "lon_deg", "h_m",
              "vE", "vN", "vU", "s2_pitch_deg", "s2_roll_deg", "s2_yaw_deg", "enc_alpha_deg", "enc_beta_deg"):
        assert c in imu.columns
    assert len(imu) == 4000
    meta = json.loads(pq.read_schema(im).metadata[b"crmsim.initial_state"])
    assert meta["rate_hz"] == 1000.0 and len(meta["C_s2_n"]) == 3


def _independent_navigator(path):
    """A plain single-sample strapdown (numpy, simplified Earth) to show the file is navigable by itself."""
    df = pd.read_parquet(path)
    meta = json.loads(pq.read_schema(path).metadata[b"crmsim.initial_state"])
    from scipy.spatial.transform import Rotation
    C = np.array(meta["C_s2_n"])
    v = np.array([meta["vE"], meta["vN"], meta["vU"]])
    h = 1.0 / meta["rate_hz"]
    g = np.array([0, 0, -9.80665])
    for dth, dvb in zip(df[["dtheta_x", "dtheta_y", "dtheta_z"]].to_numpy(), df[["dv_x", "dv_y", "dv_z"]].to_numpy()):
        v = v + C @ (dvb + 0.5 * np.cross(dth, dvb)) + g * h
        C = C @ Rotation.from_rotvec(np.array(dth)).as_matrix()
    return v, df[["vE", "vN", "vU"]].to_numpy()[-1]


def test_saved_imu_file_is_navigable_by_another_ins(capsys, tmp_path):
    im = tmp_path / "imu.parquet"
    rc, _, _ = _run(capsys, "simulate", "--trajectory", "accel_decel", "--scheme", "crm", "--omega-r1", "60",
                    "--k", "3", "--earth", "simplified", "--duration", "2", "--rate", "1000", "--save-imu", str(im))
    assert rc == 0
    v_nav, v_true = _independent_navigator(im)
    assert np.abs(v_nav - v_true).max() < 1e-3


@pytest.mark.parametrize("argv,field", [
    (["--trajectory", "moon", "--scheme", "crm", "--omega-r1", "60", "--k", "2"], "trajectory"),
    (["--trajectory", "stationary", "--scheme", "crm", "--omega-r1", "60", "--k", "2", "--rate", "0"], "rate"),
    (["--trajectory", "stationary", "--scheme", "crm", "--omega-r1", "60", "--k", "2", "--duration", "-1"], "duration"),
    (["--trajectory", "stationary", "--scheme", "crm", "--omega-r1", "nan", "--k", "2"], "omega_r1"),
    (["--trajectory", "stationary", "--scheme", "crm", "--omega-r1", "60"], "k"),
    (["--trajectory", "stationary", "--scheme", "crm", "--omega-r1", "0", "--k", "2"], "omega_r1"),
    (["--trajectory", "stationary", "--scheme", "crm", "--omega-r1", "60", "--k", "2", "--draw", "-3"], "draw"),
    (["--trajectory", "stationary", "--scheme", "srm", "--omega-r1", "99999"], "omega_r1"),
])
def test_bad_input_one_line_exit_2(capsys, argv, field):
    rc = None
    try:
        rc = cli.main(["simulate", *argv])
    except SystemExit as exc:       # argparse-level errors
        rc = exc.code
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1, err
    assert field in err and ("allowed" in err or "invalid choice" in err)


def test_unknown_scheme_and_bad_yaml_key(capsys, tmp_path):
    with pytest.raises(SystemExit) as ei:
        cli.main(["simulate", "--trajectory", "stationary", "--scheme", "xrm"])
    assert ei.value.code == 2
    assert "scheme" in capsys.readouterr().err
    bad = tmp_path / "imu.yaml"
    bad.write_text("gyro: {bias_dph: [1, 1, 1], arw_dpsh_typo: 0.1}\n")
    rc, _, err = _run(capsys, "simulate", "--trajectory", "stationary", "--scheme", "crm", "--omega-r1", "60",
                      "--k", "2", "--imu", str(bad), "--duration", "1")
    assert rc == 2 and "gyro.arw_dpsh_typo" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("k", ["0.5", "1", "-1", "-1/2"])
def test_infeasible_k_runs_with_a_warning(capsys, k):
    # a negative fraction must be attached (--k=-1/2): argparse reads a lone "-1/2" as an option
    rc, out, err = _run(capsys, "simulate", "--trajectory", "stationary", "--scheme", "crm", "--omega-r1", "60",
                        f"--k={k}", "--duration", "1", "--json")
    assert rc == 0 and json.loads(out)["status"] == "ok"
    assert "warning" in err and "unmodulated" in err


def test_batch_cli_runs_resumes_and_splits(capsys, tmp_path):
    import yaml
    cfgf = tmp_path / "c.yaml"
    cfgf.write_text(yaml.safe_dump({
        "seed": 2, "chunk": {"run_samples": 4000},
        "imu_models": {"t1": {"spec": "paper_table1", "distribution": "normal"}},
        "studies": {"s": {"trajectories": ["stationary"], "duration_s": {"stationary": 2}, "imu_models": ["t1"],
                          "draws": 2, "schemes": [{"scheme": "crm", "omega_r1_dps": [60], "k": [2, 3]}]}}}))
    out = tmp_path / "out"
    assert cli.main(["batch", str(cfgf), "--out", str(out), "--chunk", "1/2", "--threads", "1"]) == 0
    err = capsys.readouterr().err
    assert "4 runs in 2 chunks; 1 chunks (2 runs) to compute" in err
    assert not (out / "s" / "runs.parquet").exists()          # half the chunks: not consolidated yet
    assert cli.main(["batch", str(cfgf), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "1 chunks (2 runs) to compute" in err and "runs.parquet" in err
    df = pd.read_parquet(out / "s" / "runs.parquet")
    assert len(df) == 4 and set(df.K) == {2.0, 3.0}
    assert cli.main(["batch", str(cfgf), "--out", str(out)]) == 0
    assert "0 chunks (0 runs) to compute" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("studies: {s: {trajectories: [stationary], schemes: [{scheme: crm}], draws: 0}}\n")
    assert cli.main(["batch", str(bad)]) == 2
    assert "studies.s.draws" in capsys.readouterr().err


def test_batch_recomputes_a_chunk_of_crmsim_before_0_4_and_refuses_a_stray_one(capsys, tmp_path, as_before_0_4):
    """A chunk file with IMU columns without units counts as absent (computed again, the same bytes); an old
    file that no chunk of the plan rewrites is refused by one line naming it."""
    import yaml

    from crmsim import batch, batch_cli

    cfgf = tmp_path / "c.yaml"
    cfgf.write_text(yaml.safe_dump({
        "seed": 2, "rate_hz": 200, "error_rate_hz": 20, "timeseries_rate_hz": 5, "chunk": {"run_samples": 200},
        "studies": {"s": {"trajectories": ["stationary"], "duration_s": {"stationary": 1}, "draws": 2,
                          "schemes": [{"scheme": "crm", "omega_r1_dps": [60], "k": [2]}]}}}))
    out = tmp_path / "out"
    assert cli.main(["batch", str(cfgf), "--out", str(out), "--threads", "1"]) == 0
    capsys.readouterr()
    study = out / "s"
    chunks = sorted((study / "runs").rglob("*.parquet"))
    before = {f: f.read_bytes() for f in chunks + [study / "runs.parquet"]}
    as_before_0_4(chunks[0])
    plan_df = batch.read_plan(study / "plan.parquet")
    label = str(chunks[0].relative_to(study / "runs").with_suffix(""))
    assert not batch_cli._current(chunks[0]) and batch_cli._current(chunks[1])
    assert not batch_cli._holds(chunks[0], plan_df[plan_df.chunk == label])     # a sequential study's test
    assert cli.main(["batch", str(cfgf), "--out", str(out), "--threads", "1"]) == 0
    assert f"{len(chunks)} chunks; 1 chunks (1 runs) to compute" in capsys.readouterr().err
    assert {f: f.read_bytes() for f in before} == before
    stray = as_before_0_4(chunks[0], study / "runs" / "stray.parquet")
    assert cli.main(["batch", str(cfgf), "--out", str(out), "--threads", "1"]) == 2
    err = capsys.readouterr().err
    last = err.strip().splitlines()[-1]                  # after the progress line
    assert "Traceback" not in err and last.startswith("crmsim: error: runs: ") and str(stray) in last, err
    assert ("runs written by crmsim < 0.4 (IMU columns without units: gyro_bias_x -> gyro_bias_x_radps, "
            "gyro_sf_x -> gyro_sf_x_ratio, ...; docs/data.md §4); rerun the study to rewrite them") in last, last


def test_simulate_reversing_scheme_and_encoders(capsys):
    base = ["simulate", "--trajectory", "stationary", "--omega-r1", "60", "--k", "2", "--duration", "12",
            "--imu", "paper_table1", "--json"]
    rc, out, _ = _run(capsys, *base, "--scheme", "crm_reversing", "--reverse-every", "1", "--accel", "600")
    assert rc == 0 and json.loads(out)["status"] == "ok"
    rc, out2, _ = _run(capsys, *base, "--scheme", "crm", "--encoder-bits", "10")
    assert rc == 0 and json.loads(out2)["roll_rms_deg"] != json.loads(out)["roll_rms_deg"]
    rc, _, err = _run(capsys, "simulate", "--trajectory", "stationary", "--scheme", "crm_reversing",
                      "--omega-r1", "60", "--k", "2")
    assert rc == 2 and "reverse_every" in err and len(err.strip().splitlines()) == 1
