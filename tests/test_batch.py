"""Batch engine: equals the single-run path, independent of execution, paired draws, divergence."""
import copy
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from crmsim import batch, config, plan, platform, run, trajectory

CFG = {
    "seed": 7,
    "imu_models": {"t1": {"spec": "paper_table1", "distribution": "normal"}},
    "studies": {"s": {"trajectories": ["stationary", "accel_decel"],
                      "duration_s": {"stationary": 4, "accel_decel": 4},
                      "imu_models": ["t1"], "draws": 5,
                      "schemes": [{"scheme": "sins"}, {"scheme": "srm", "omega_r1_dps": [60]},
                                  {"scheme": "crm", "omega_r1_dps": [60], "k": [2, "-1/2"]}],
                      "timeseries": {"draws": 2}}},
}


@pytest.fixture(scope="module")
def cfg():
    return config.validate_config(copy.deepcopy(CFG))


@pytest.fixture(scope="module")
def table(cfg):
    return plan.expand_config(cfg)


@pytest.fixture(scope="module")
def results(cfg, table):
    return batch.run(table, batch.options_from_config(cfg, threads=2))


def test_batch_equals_single_run_bit_for_bit(cfg, results):
    res, _ = results
    spec = batch._spec_for(cfg["imu_models"], "t1")
    for _, r in res.sample(6, random_state=0).iterrows():
        sch = platform.make_scheme(r.scheme, None if r.scheme == "sins" else r.omega_r1_dps,
                                   omega_r2_dps=r.omega_r2_dps if r.scheme == "crm" else None)
        single = run.simulate(trajectory.load_trajectory(r.trajectory), sch, imu=spec, draw=int(r.draw),
                              study_seed=int(r.seed), duration=r.duration_s)
        for k, v in single.stats.items():
            assert r[k] == v, k                      # exact, not approximate
        assert r.status == single.status


def test_independent_of_threads_and_chunking(cfg, table, tmp_path):
    opts1 = batch.options_from_config(cfg, threads=1)
    opts2 = batch.options_from_config(cfg, threads=2)
    ref, ref_ts = batch.run(table, opts1)
    for budget in (1, 7 * 4000, 100 * 4000):          # 1 run, 7 runs, 100 runs per chunk (4 s at 1 kHz each)
        p = plan.assign_chunks(table, budget)
        parts, ts_parts = [], []
        for c in sorted(p.chunk.unique()):
            r, t = batch.run(p[p.chunk == c], opts2)
            parts.append(r)
            ts_parts.append(t)
        got = plan.sort_plan(pd.concat(parts, ignore_index=True))
        pd.testing.assert_frame_equal(got.reset_index(drop=True), ref.reset_index(drop=True))
        ts = pd.concat(ts_parts).sort_values(["run_id", "t"]).reset_index(drop=True)
        pd.testing.assert_frame_equal(ts, ref_ts.sort_values(["run_id", "t"]).reset_index(drop=True))


def test_parquet_bytes_do_not_depend_on_chunks(cfg, table, tmp_path):
    from crmsim.results import consolidate

    digests = []
    for budget in (1, 7 * 4000):
        d = tmp_path / f"b{budget}"
        p = plan.assign_chunks(table, budget)
        opts = batch.options_from_config(cfg, threads=2)
        for c in sorted(p.chunk.unique()):
            batch.run_chunk_to_files(p, c, opts, d)
        out = consolidate(d)
        digests.append(out.read_bytes())
    assert digests[0] == digests[1]


def test_a_chunk_job_imports_no_pandas_and_writes_the_files_of_the_batch(cfg, table, tmp_path):
    """A fresh interpreter running pipeline.run_chunk on chunks' rows, as a workflow job does, imports no
    pandas (nor pyarrow.compute, a twentieth of the job's start-up); its files are, byte for byte, those
    the DataFrame path writes for the chunks, and those pyarrow's own converters write for the same values
    (results.to_table: nulls, dictionaries)."""
    import json
    import subprocess
    import sys

    import pyarrow.parquet as pq

    from crmsim import pipeline, results

    p = plan.assign_chunks(table, 1e9)
    chunks = [p[p.scheme == "sins"].chunk.iloc[0], p[p.scheme == "crm"].chunk.iloc[0]]   # K missing; several schemes
    jobs = [{"rows": pipeline.chunk_rows(p, c), "runs": str(tmp_path / f"job{i}" / "runs.parquet"),
             "timeseries": str(tmp_path / f"job{i}" / "ts.parquet")} for i, c in enumerate(chunks)]
    (tmp_path / "jobs.json").write_text(json.dumps({"jobs": jobs, "imu_models": cfg["imu_models"],
                                                    "options": batch.run_options(cfg)}))
    code = """if True:
        import json, sys
        from crmsim import pipeline
        spec = json.load(open(sys.argv[1]))
        for job in spec["jobs"]:
            print(pipeline.run_chunk(job["rows"], spec["imu_models"], spec["options"], job["runs"], job["timeseries"]))
        print([m for m in sys.modules if m in ("pandas", "pyarrow.compute") or m.startswith("pandas.")])
    """
    done = subprocess.run([sys.executable, "-c", code, str(tmp_path / "jobs.json")], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.split() == [str(int((p.chunk == c).sum())) for c in chunks] + ["[]"]
    opts = batch.options_from_config(cfg, threads=1)
    for i, (c, job) in enumerate(zip(chunks, jobs)):
        runs, ts = batch.run_chunk_to_files(p, c, opts, tmp_path / "batch")
        assert pq.read_metadata(ts).num_rows > 0
        assert Path(job["runs"]).read_bytes() == runs.read_bytes()
        assert Path(job["timeseries"]).read_bytes() == ts.read_bytes()
        for path, schema in ((runs, results.RUNS_SCHEMA), (ts, results.TIMESERIES_SCHEMA)):
            again = tmp_path / f"again{i}.parquet"
            results.write_table_atomic(results.to_table(results.frame_of(pq.read_table(path)), schema), again)
            assert again.read_bytes() == path.read_bytes(), path
    assert pq.read_table(jobs[0]["runs"]).column("K").null_count == int((p.chunk == chunks[0]).sum())


def test_paired_draws_share_imu_errors(results):
    res, _ = results
    from crmsim.results import IMU_COLUMNS
    for d, g in res.groupby("draw"):
        vals = g[IMU_COLUMNS].to_numpy()
        assert (vals == vals[0]).all()
    assert not (res[res.draw == 0][IMU_COLUMNS].to_numpy()[0] == res[res.draw == 1][IMU_COLUMNS].to_numpy()[0]).all()


def test_timeseries_subset(results, table):
    res, ts = results
    assert set(ts.run_id) == set(table[table.timeseries].run_id)
    assert ts.dtypes["dp_h"] == np.float32 and ts.t.max() == pytest.approx(4.0)


def test_diverged_runs_are_flagged_and_batch_goes_on():
    raw = copy.deepcopy(CFG)
    raw["divergence_bound_m"] = 2.0
    raw["imu_models"]["big"] = {"spec": "bias_only", "distribution": "normal"}
    raw["studies"]["s"]["imu_models"] = ["big"]
    raw["studies"]["s"]["duration_s"] = {"stationary": 20, "accel_decel": 20}
    c = config.validate_config(raw)
    res, _ = batch.run(plan.expand_config(c), batch.options_from_config(c, threads=2))
    div = res[res.status == "diverged"]
    ok = res[res.status == "ok"]
    assert len(div) > 0 and len(ok) > 0
    assert (div.t_stop_s < 20.0).all() and np.allclose(ok.t_stop_s, 20.0)
    assert (div.p3_final_m > 2.0).all()
