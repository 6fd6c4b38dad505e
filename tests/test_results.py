"""Parquet contract: one schema, atomic writes, pandas and DuckDB read the same typed columns."""
import copy

import duckdb
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from crmsim import batch, config, plan, results

CFG = {
    "seed": 1,
    "imu_models": {"t1": {"spec": "paper_table1", "distribution": "normal"}},
    "studies": {"st": {"trajectories": ["stationary"], "duration_s": {"stationary": 2}, "imu_models": ["t1"],
                       "draws": 3, "schemes": [{"scheme": "sins"}, {"scheme": "crm", "omega_r1_dps": [60], "k": [2, 3]}]}},
}


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("res") / "st"
    cfg = config.validate_config(copy.deepcopy(CFG))
    p = plan.assign_chunks(plan.expand_config(cfg), 2 * 2000)
    opts = batch.options_from_config(cfg, threads=1)
    for c in sorted(p.chunk.unique()):
        batch.run_chunk_to_files(p, c, opts, d)
    results.consolidate(d)
    return d


def test_every_reader_sees_the_same_typed_columns(study_dir):
    f = study_dir / "runs.parquet"
    folder = study_dir / "runs"
    a = pd.read_parquet(f)
    b = pd.read_parquet(folder)
    c = results.load(f)
    d = results.load(folder)
    assert len(a) == 9 and len(list(folder.rglob("*.parquet"))) > 1
    for other in (b, c, d):
        assert list(other.columns) == list(a.columns)
        assert (other.dtypes.astype(str).to_numpy() == a.dtypes.astype(str).to_numpy()).all()
    key = ["run_id"]
    pd.testing.assert_frame_equal(a.sort_values(key).reset_index(drop=True), b.sort_values(key).reset_index(drop=True),
                                  check_categorical=False)
    assert str(a.dtypes["trajectory"]) == "category" and a.dtypes["draw"] == np.int64
    assert a.dtypes["ph_final_m"] == np.float64 and c.attrs["config_digest"]
    con = duckdb.connect()
    x = con.execute(f"SELECT * FROM read_parquet('{f}') ORDER BY run_id").df()
    y = con.execute(f"SELECT * FROM read_parquet('{folder}/**/*.parquet') ORDER BY run_id").df()
    assert list(x.columns) == list(a.columns) == list(y.columns)
    assert (x.dtypes.astype(str).to_numpy() == y.dtypes.astype(str).to_numpy()).all()
    np.testing.assert_array_equal(x.ph_final_m.to_numpy(), a.sort_values("run_id").ph_final_m.to_numpy())
    assert x.draw.dtype == np.int64 and x.K.dtype == np.float64


def test_consolidated_file_is_sorted_and_has_provenance(study_dir):
    df = pd.read_parquet(study_dir / "runs.parquet")
    keys = df[results.SORT_KEYS].astype({c: str for c in ("study", "trajectory", "imu_model", "scheme")})
    assert keys.equals(keys.sort_values(results.SORT_KEYS, kind="mergesort"))
    assert df.crmsim_version.nunique() == 1 and df.config_digest.nunique() == 1
    schema = pq.read_schema(study_dir / "runs.parquet")
    assert schema.remove_metadata().equals(results.RUNS_SCHEMA)


def test_consolidation_merges_interleaved_files_a_row_group_at_a_time(study_dir, tmp_path, monkeypatch):
    """Rows whose order is known by construction (draw 0..59, scattered over five files in a shuffled
    order), consolidated in row groups of 7 with a cache too small to keep any file: every row lands at
    its draw, every column intact, the groups of the requested size."""
    base = pq.read_table(study_dir / "runs.parquet").to_pandas()
    rng = np.random.default_rng(5)
    n = 60
    rows = base.iloc[rng.integers(0, len(base), n)].reset_index(drop=True)
    for c in ("study", "trajectory", "imu_model", "scheme"):
        rows[c] = rows[c].astype(str)
    rows["study"], rows["trajectory"], rows["imu_model"], rows["scheme"] = "st", "stationary", "t1", "crm"
    rows["omega_r1_dps"], rows["K"] = 60.0, 2.0
    rows["draw"] = rng.permutation(n)
    rows["run_id"] = [f"r{d:03d}" for d in rows["draw"]]
    rows["ph_final_m"] = rows["draw"] * 0.5            # a value that names its row
    files = []
    for i in range(5):
        f = tmp_path / "runs" / f"part{i}.parquet"
        results.write_runs(rows.iloc[i::5], f)
        files.append(f)
    out = results.consolidate_files(files, tmp_path / "runs.parquet", row_group_size=7, cache_bytes=1)
    meta = pq.ParquetFile(out).metadata
    assert [meta.row_group(g).num_rows for g in range(meta.num_row_groups)] == [7] * 8 + [4]
    got = pd.read_parquet(out)
    np.testing.assert_array_equal(got["draw"].to_numpy(), np.arange(n))
    np.testing.assert_array_equal(got["ph_final_m"].to_numpy(), np.arange(n) * 0.5)
    want = rows.sort_values("draw").reset_index(drop=True)
    for c in results.RUNS_SCHEMA.names:
        a, b = got[c], want[c]
        if isinstance(a.dtype, pd.CategoricalDtype):
            a, b = a.astype(str), b.astype(str)
        pd.testing.assert_series_equal(a, b, check_names=False, check_dtype=False)
    # with room to keep them, each file is decoded once, and the file is the same
    reads = []
    real_read = pq.read_table
    monkeypatch.setattr(pq, "read_table", lambda f, **kw: reads.append((f, "columns" in kw)) or real_read(f, **kw))
    again = results.consolidate_files(files[::-1], tmp_path / "again.parquet", row_group_size=7)
    assert again.read_bytes() == out.read_bytes()
    assert sorted(f for f, keys_only in reads if not keys_only) == sorted(map(str, files))


def test_consolidating_no_files_writes_an_empty_table(tmp_path):
    out = results.consolidate_files([], tmp_path / "runs.parquet")
    assert pq.read_schema(out).remove_metadata().equals(results.RUNS_SCHEMA) and pq.read_metadata(out).num_rows == 0


def test_interrupted_write_leaves_nothing_readable(study_dir, monkeypatch, tmp_path):
    target = tmp_path / "runs" / "chunk~0009.parquet"
    table = pq.read_table(study_dir / "runs.parquet")

    def dying_write(tbl, where, **kw):
        with open(where, "wb") as fh:        # half a file, then the process "dies"
            fh.write(b"PAR1" + b"\0" * 100)
        raise KeyboardInterrupt

    monkeypatch.setattr(pq, "write_table", dying_write)
    with pytest.raises(KeyboardInterrupt):
        results.write_table_atomic(table, target)
    monkeypatch.undo()
    assert not target.exists()
    assert not list((tmp_path / "runs").iterdir())        # the temporary file was removed
    # a stray temporary file (e.g. after SIGKILL) is never read
    (tmp_path / "runs" / ".chunk~0003.parquet.abc.tmp").write_bytes(b"PAR1garbage")
    results.write_table_atomic(table, tmp_path / "runs" / "chunk~0000.parquet")
    assert len(results.load(tmp_path / "runs")) == len(table)


def test_schema_cast_rejects_missing_columns():
    with pytest.raises(ValueError, match="missing columns"):
        results.to_table(pd.DataFrame({"study": ["x"]}), results.RUNS_SCHEMA)


def test_runs_of_crmsim_before_0_4_are_refused_naming_the_path_and_the_new_names(study_dir, tmp_path, as_before_0_4):
    """A runs file whose IMU columns have no unit (crmsim < 0.4) would read as nulls: every reader refuses it."""
    import pyarrow as pa

    import crmsim
    from crmsim import pipeline
    from crmsim.errors import InputPathError

    (tmp_path / "old").mkdir()
    old_file = as_before_0_4(study_dir / "runs.parquet", tmp_path / "old" / "runs.parquet")
    tiny = tmp_path / "tiny.parquet"                     # one old column is enough
    pq.write_table(pa.table({"run_id": ["a"], "gyro_arw": [1e-5]}), tiny)
    folder = tmp_path / "mixed" / "runs"                 # current chunks and one old chunk
    for i, f in enumerate(sorted((study_dir / "runs").rglob("*.parquet"))):
        (folder / f"c{i}").mkdir(parents=True)
        (folder / f"c{i}" / f.name).write_bytes(f.read_bytes())
    old_chunk = as_before_0_4(next(folder.rglob("*.parquet")))
    for read, path, named, new in [
            (results.load, old_file, old_file, "gyro_bias_x -> gyro_bias_x_radps"),
            (results.read_runs_table, tiny, tiny, "gyro_arw -> gyro_arw_radrts"),
            (results.load, folder, old_chunk, "gyro_bias_x -> gyro_bias_x_radps"),
            (crmsim.load, folder.parent, old_chunk, "gyro_bias_x -> gyro_bias_x_radps"),
            (crmsim.load, old_file.parent, old_file, "gyro_bias_x -> gyro_bias_x_radps"),
            (pipeline.read_runs_files, [study_dir / "runs.parquet", old_file], old_file, "_radps")]:
        with pytest.raises(InputPathError) as ei:
            read(path)
        msg = str(ei.value)
        assert str(named) in msg and new in msg and "crmsim < 0.4" in msg and "rerun the study" in msg, msg
        assert "\n" not in msg and ei.value.exit_code == 2
    assert set(pq.read_schema(old_file).names) >= set(crmsim.imu.UNITLESS_COLUMNS)
    assert results.outdated_format(study_dir / "runs.parquet") is None
