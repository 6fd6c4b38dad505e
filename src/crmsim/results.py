"""Parquet output: atomic writes, time series and IMU files (the batch schema joins here).

Every file is written to a temporary name in the target folder and renamed
into place, so an interrupted write never leaves a partial file that a reader
would take for a result.  No wall-clock time is written into data files.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from . import __version__, imu, metrics, units
from .errors import InputPathError
from .fileio import atomic_write

if TYPE_CHECKING:                      # pandas is not imported to write a chunk (a job's start-up)
    import pandas as pd

# ----------------------------------------------------------------------------- schema

_DICT = pa.dictionary(pa.int32(), pa.string())

#: The draw's IMU error columns (SI, named with their units: gyro_bias_x_radps ...) and the noise levels a run
#: used (all zero when the run has no noise); named in one place, crmsim.imu.COLUMN_UNITS.
IMU_COLUMNS = imu.IMU_COLUMNS
NOISE_COLUMNS = imu.NOISE_COLUMNS

PLAN_FIELDS = [
    pa.field("study", _DICT), pa.field("trajectory", _DICT), pa.field("scheme", _DICT),
    pa.field("K", pa.float64()), pa.field("omega_r1_dps", pa.float64()), pa.field("omega_r2_dps", pa.float64()),
    pa.field("imu_model", _DICT), pa.field("base_imu_model", _DICT), pa.field("arm", _DICT),
    pa.field("draw", pa.int64()), pa.field("seed", pa.int64()),
    pa.field("run_id", pa.string()), pa.field("earth", _DICT), pa.field("rate_hz", pa.float64()),
    pa.field("duration_s", pa.float64()), pa.field("spin", _DICT), pa.field("scheme_options", _DICT),
    pa.field("timeseries", pa.bool_()),
]
PLAN_SCHEMA = pa.schema(PLAN_FIELDS + [pa.field("chunk", pa.string())])
#: The plan rows a batch simulates (PLAN_FIELDS: a run's parameters, without its chunk).
PLAN_ROWS_SCHEMA = pa.schema(PLAN_FIELDS)

#: The one schema of per-run results; every writer casts to it.
RUNS_SCHEMA = pa.schema(
    PLAN_FIELDS
    + [pa.field(c, pa.float64()) for c in IMU_COLUMNS]
    + [pa.field(c, pa.float64()) for c in NOISE_COLUMNS]
    + [pa.field(c, pa.float64()) for c in metrics.stat_columns()]
    + [pa.field("status", _DICT), pa.field("t_stop_s", pa.float64()), pa.field("samples", pa.int64()),
       pa.field("config_digest", _DICT), pa.field("crmsim_version", _DICT)]
)


def schema_digest(schema: pa.Schema) -> str:
    """16 hex digits naming a schema's columns and their types.  The workflow's simulate jobs carry the
    runs schema's as a param: a changed schema reruns them instead of leaving old chunk files to aggregate."""
    import hashlib

    text = json.dumps([[f.name, str(f.type)] for f in schema])
    return hashlib.blake2b(text.encode(), digest_size=8).hexdigest()


#: Decimated error time series of selected runs (float32 values).
TIMESERIES_SCHEMA = pa.schema(
    [pa.field("run_id", pa.string()), pa.field("t", pa.float32())]
    + [pa.field(c, pa.float32()) for c in metrics.TIMESERIES_COLUMNS]
)

SORT_KEYS = ["study", "trajectory", "imu_model", "scheme", "omega_r1_dps", "K", "draw", "run_id"]


#: numpy dtype of each field type of the schemas here (text: object arrays of str)
_NUMPY_TYPES = {pa.float64(): np.float64, pa.float32(): np.float32, pa.int64(): np.int64, pa.bool_(): np.bool_}


def _numpy_type(field: pa.Field):
    return _NUMPY_TYPES.get(field.type, object)


def _validity(valid: np.ndarray):
    return None if valid.all() else pa.py_buffer(np.packbits(valid, bitorder="little"))


def _as_list(values) -> list:
    return values.tolist() if isinstance(values, np.ndarray) else list(values)    # a list iterates fastest


def _text_array(values, name: str) -> pa.Array:
    """A string array of the str in ``values``, anything else null."""
    values = _as_list(values)
    n = len(values)
    valid = np.ones(n, dtype=bool)
    try:
        joined = "\0".join(values)           # one C loop; a TypeError where a value is not a str
    except TypeError:
        valid = np.fromiter((isinstance(v, str) for v in values), dtype=bool, count=n)
        values = [v if ok else "" for v, ok in zip(values, valid.tolist())]
        joined = "\0".join(values)
    data = joined.encode()
    ends = np.flatnonzero(np.frombuffer(data, dtype=np.uint8) == 0)    # in bytes, whatever the characters
    if len(ends) == n - 1:
        offsets = np.concatenate([[0], ends - np.arange(n - 1), [len(data) - max(n - 1, 0)]])
        data = data.replace(b"\0", b"")
    else:                                     # a NUL inside some value: measure each one
        data = "".join(values).encode()
        offsets = np.concatenate([[0], np.cumsum([len(v.encode()) for v in values], dtype=np.int64)])
    if offsets[-1] >= 2**31:
        raise ValueError(f"results: column {name} holds more than 2 GiB of text")
    return pa.Array.from_buffers(pa.string(), n, [_validity(valid), pa.py_buffer(offsets.astype(np.int32)),
                                                  pa.py_buffer(data)])


def _array_of(values: np.ndarray, field: pa.Field) -> pa.Array:
    """One Arrow array from a numpy array: NaN (numbers) and anything not a str (text) as nulls.

    Built from buffers: pyarrow's converters (pa.array, to_numpy) import pandas, a third of a chunk job's
    start-up.  Equal values give the arrays pa.array(..., from_pandas=True) gives, so equal files."""
    n = len(values)
    if field.type == pa.bool_():
        bits = np.packbits(np.asarray(values, dtype=bool), bitorder="little")
        return pa.Array.from_buffers(pa.bool_(), n, [None, pa.py_buffer(bits)])
    kind = _numpy_type(field)
    if kind is not object:
        x = np.ascontiguousarray(values, dtype=kind)
        valid = ~np.isnan(x) if np.issubdtype(kind, np.floating) else np.ones(n, dtype=bool)
        return pa.Array.from_buffers(field.type, n, [_validity(valid), pa.py_buffer(x)])
    if not pa.types.is_dictionary(field.type):
        return _text_array(values, field.name)
    # codes in the order each text first appears, as Array.dictionary_encode gives them (which would
    # import pyarrow.compute, a twentieth of a chunk job's start-up)
    memo: dict = {}
    codes = np.fromiter((memo.setdefault(v, len(memo)) if isinstance(v, str) else -1 for v in _as_list(values)),
                        dtype=np.int32, count=n)
    valid = codes >= 0
    indices = pa.Array.from_buffers(pa.int32(), n, [_validity(valid), pa.py_buffer(np.where(valid, codes, 0))])
    return pa.DictionaryArray.from_arrays(indices, _text_array(list(memo), field.name))


def table_of(arrays: dict, schema: pa.Schema) -> pa.Table:
    """A table of ``schema`` from one numpy array per field (text as object arrays of str): NaN and None
    become nulls, the text of dictionary fields is encoded in the order it first appears, as to_table
    does for a DataFrame, so equal values give equal files (tests/test_batch.py compares the two)."""
    missing = [f.name for f in schema if f.name not in arrays]
    if missing:
        raise ValueError(f"results: missing columns {missing}")
    return pa.Table.from_arrays([_array_of(arrays[f.name], f) for f in schema], schema=schema)


def to_table(df: pd.DataFrame, schema: pa.Schema) -> pa.Table:
    """Cast a DataFrame to a schema (missing columns are an error, named; extra ones are left out) with
    pyarrow's converters (pandas is imported already): the arrays table_of builds for the same values."""
    missing = [f.name for f in schema if f.name not in df.columns]
    if missing:
        raise ValueError(f"results: missing columns {missing}")
    values = frame_columns(df, schema)
    cols = [pa.array(values[f.name], type=pa.string()).dictionary_encode().cast(f.type)
            if pa.types.is_dictionary(f.type) else pa.array(values[f.name], type=f.type, from_pandas=True)
            for f in schema]
    return pa.Table.from_arrays(cols, schema=schema)


def frame_columns(df: pd.DataFrame, schema: pa.Schema) -> dict:
    """The columns of ``df`` that ``schema`` names, as numpy arrays (dictionary fields as text)."""
    return {f.name: (df[f.name].astype(str) if pa.types.is_dictionary(f.type) else df[f.name]).to_numpy()
            for f in schema if f.name in df.columns}


def plan_columns(rows: list[dict]) -> dict:
    """Plan rows as mappings (crmsim.pipeline.chunk_rows) -> a numpy array per field of PLAN_ROWS_SCHEMA
    (other keys left out; text as object arrays, a missing number as NaN)."""
    return {f.name: np.array([row[f.name] for row in rows], dtype=_numpy_type(f)) for f in PLAN_ROWS_SCHEMA}


def frame_of(table: pa.Table) -> pd.DataFrame:
    """A table as a pandas DataFrame, dictionary-encoded text as plain strings (not categories)."""
    return _plain_text(table, table.column_names).to_pandas()


def timeseries_of(parts) -> pa.Table:
    """The TIMESERIES_SCHEMA table of runs' decimated errors, one part after another: parts of (run id,
    t in s (m,), errors (m, len(TIMESERIES_COLUMNS)) in output units, crmsim.metrics.timeseries_scale)."""
    names = metrics.TIMESERIES_COLUMNS
    ids = np.array([run_id for run_id, _, _ in parts], dtype=object)
    t = np.concatenate([t for _, t, _ in parts]) if parts else np.zeros(0)
    errors = np.concatenate([e for _, _, e in parts]) if parts else np.zeros((0, len(names)))
    arrays = {"run_id": np.repeat(ids, [len(t) for _, t, _ in parts]), "t": t.astype(np.float32)}
    arrays.update(zip(names, errors.astype(np.float32).T))
    return table_of(arrays, TIMESERIES_SCHEMA)


def write_table_atomic(table: pa.Table, path, compression: str = "zstd", row_group_size: int | None = None,
                       field: str = "output"):
    """Write a pyarrow Table to ``path`` atomically (crmsim.fileio.atomic_write; ``field`` names it in errors)."""
    atomic_write(path, lambda tmp: pq.write_table(table, tmp, compression=compression,
                                                  row_group_size=row_group_size), field)


def write_timeseries(ts: pd.DataFrame, path, field: str = "output"):
    """Error time series as float32 columns (t in s; SI apart from d_pitch/d_roll/d_yaw in deg)."""
    table = pa.Table.from_pandas(ts.astype("float32"), preserve_index=False)
    write_table_atomic(table, path, field=field)


def _s2_attitude(truth):
    """Euler angles (pitch, roll, yaw; rad) of the IMU attitude C_S2^n = C_b^n C_S2^b at every sample."""
    th, ga, ps = truth.att[:, 0], truth.att[:, 1], truth.att[:, 2]
    al, be = truth.enc[:, 0], truth.enc[:, 1]

    def rx(a):
        c, s = np.cos(a), np.sin(a)
        o, z = np.ones_like(a), np.zeros_like(a)
        return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)

    def ry(a):
        c, s = np.cos(a), np.sin(a)
        o, z = np.ones_like(a), np.zeros_like(a)
        return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)

    def rz(a):
        c, s = np.cos(a), np.sin(a)
        o, z = np.ones_like(a), np.zeros_like(a)
        return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)

    C = rz(ps) @ rx(th) @ ry(ga) @ ry(al) @ rx(be)
    pitch = np.arcsin(np.clip(C[:, 2, 1], -1, 1))
    roll = np.arctan2(-C[:, 2, 0], C[:, 2, 2])
    yaw = np.arctan2(-C[:, 0, 1], C[:, 1, 1])
    return C, pitch, roll, yaw


def write_imu_file(truth, draw, path, field: str = "output"):
    """The navigated IMU increments (S2) and the truth, one row per sample interval.

    Row k holds the increments over [t_k, t_k+1] and the truth at t = t_k+1.
    The initial state (t = 0) is stored in the file's metadata under
    ``crmsim.initial_state`` (JSON): position, velocity, C_S2^n, rate, Earth model.
    """
    import pandas as pd

    from .run import measured_increments

    mdth, mdv = measured_increments(truth, draw)
    C, s2p, s2r, s2y = _s2_attitude(truth)
    n = truth.n
    t = truth.t[1:]
    deg = 1.0 / units.DEG
    df = pd.DataFrame({
        "t": t,
        "dtheta_x": mdth[:, 0], "dtheta_y": mdth[:, 1], "dtheta_z": mdth[:, 2],
        "dv_x": mdv[:, 0], "dv_y": mdv[:, 1], "dv_z": mdv[:, 2],
        "lat_deg": truth.pos[1:, 0] * deg, "lon_deg": truth.pos[1:, 1] * deg, "h_m": truth.pos[1:, 2],
        "vE": truth.vel[1:, 0], "vN": truth.vel[1:, 1], "vU": truth.vel[1:, 2],
        "s2_pitch_deg": s2p[1:] * deg, "s2_roll_deg": s2r[1:] * deg, "s2_yaw_deg": s2y[1:] * deg,
        "pitch_deg": truth.att[1:, 0] * deg, "roll_deg": truth.att[1:, 1] * deg, "yaw_deg": truth.att[1:, 2] * deg,
        "enc_alpha_deg": truth.enc[1:, 0] * deg, "enc_beta_deg": truth.enc[1:, 1] * deg,
    })
    assert len(df) == n
    init = {
        "t": 0.0, "rate_hz": truth.rate_hz, "earth": truth.earth,
        "lat_deg": truth.pos[0, 0] * deg, "lon_deg": truth.pos[0, 1] * deg, "h_m": truth.pos[0, 2],
        "vE": truth.vel[0, 0], "vN": truth.vel[0, 1], "vU": truth.vel[0, 2],
        "C_s2_n": C[0].tolist(),
        "pitch_deg": truth.att[0, 0] * deg, "roll_deg": truth.att[0, 1] * deg, "yaw_deg": truth.att[0, 2] * deg,
        "enc_alpha_deg": truth.enc[0, 0] * deg, "enc_beta_deg": truth.enc[0, 1] * deg,
        "frames": "increments in S2 (IMU); n = ENU; C_b^n = Rz(yaw) Rx(pitch) Ry(roll); C_S2^b = Ry(alpha) Rx(beta)",
        "trajectory": truth.trajectory.name, "scheme": truth.scheme.label, "draw": int(draw.draw),
        "crmsim_version": __version__,
    }
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[b"crmsim.initial_state"] = json.dumps(init).encode()
    write_table_atomic(table.replace_schema_metadata(meta), path, field=field)


# ----------------------------------------------------------------------------- chunks and consolidation

def chunk_path(study_dir, chunk: str, kind: str = "runs") -> Path:
    """Per-job file ``<study>/<kind>/<chunk>.parquet`` with ``chunk`` from crmsim.plan.chunk_label
    (folder names ``key~value``, never ``key=value``: see docs/data.md §2)."""
    return Path(study_dir) / kind / f"{chunk}.parquet"


def write_runs(df: pd.DataFrame, path):
    table = to_table(df, RUNS_SCHEMA)
    write_table_atomic(table, path)


def write_chunk(runs: pa.Table, timeseries: pa.Table, runs_path, timeseries_path):
    """A chunk's two files (tables of RUNS_SCHEMA and TIMESERIES_SCHEMA, crmsim.batch.run_plan), each
    written atomically: the time series first, the runs file last, so that a runs file exists only when
    its chunk is complete (what resuming checks)."""
    for table, schema, kind in ((runs, RUNS_SCHEMA, "runs"), (timeseries, TIMESERIES_SCHEMA, "time series")):
        if not table.schema.equals(schema):
            raise ValueError(f"results: a {kind} table of another schema than the {kind} schema")
    write_table_atomic(timeseries, timeseries_path)
    write_table_atomic(runs, runs_path)


#: Rows per row group of a consolidated runs file.
CONSOLIDATED_ROW_GROUP = 65536


#: Decoded chunk files a consolidation may keep between row groups (bytes of Arrow buffers).
CONSOLIDATION_CACHE_BYTES = 256 * 2**20


class _DecodedFiles:
    """Chunk files decoded for the row groups of a consolidation that need them.

    ``uses[i]`` is the ascending list of row groups that draw on file ``i``; a row group
    takes its files in ascending order.  A file is dropped after its last row group;
    when the decoded files exceed ``cache_bytes``, the one needed again furthest ahead
    goes first (the best choice when every future use is known), so a study whose files
    all feed every row group rereads as few of them as the budget allows.
    """

    def __init__(self, files: list[str], uses: dict[int, list[int]], cache_bytes: int):
        self.files, self.uses, self.cache_bytes = files, uses, cache_bytes
        self.kept: dict[int, pa.Table] = {}
        self.size: dict[int, int] = {}                   # bytes of each kept file (Table.nbytes is not free)

    def _next_use(self, j: int, group: int, i: int) -> int:
        """The next row group needing file j while group ``group`` takes file i."""
        u = self.uses[j]
        k = int(np.searchsorted(u, group if j > i else group + 1, side="left"))
        return u[k] if k < len(u) else 1 << 62

    def get(self, i: int, group: int) -> pa.Table:
        if i not in self.kept:
            table = pq.read_table(self.files[i], schema=RUNS_SCHEMA)
            # plain strings: the files' dictionaries differ; a row group's is built afresh, as to_table does
            self.kept[i] = _plain_text(table, table.column_names).combine_chunks()
            self.size[i] = self.kept[i].nbytes
            others = sorted((j for j in self.kept if j != i), key=lambda j: self._next_use(j, group, i))
            while others and sum(self.size.values()) > self.cache_bytes:
                self._drop(others.pop())
        return self.kept[i]

    def _drop(self, i: int):
        del self.kept[i], self.size[i]

    def done_with(self, group: int):
        for i in [i for i in self.kept if self.uses[i][-1] <= group]:
            self._drop(i)


def consolidate_files(files, out, row_group_size: int = CONSOLIDATED_ROW_GROUP,
                      cache_bytes: int = CONSOLIDATION_CACHE_BYTES) -> Path:
    """Write the rows of chunk files to one runs.parquet in the canonical order, a row group at a time.

    The same rows as sort_runs of all of them, without holding them: the sort keys of every row are read
    first (SORT_KEYS, a few columns), then each row group is gathered from the chunk files it draws on,
    decoded files kept within ``cache_bytes`` for the groups that follow (_DecodedFiles).  Memory is
    bounded by the keys, the budget and one row group whatever the size of the study.  A file of an older
    results format is refused before anything is written (check_runs_format).
    """
    files = sorted(map(str, files))
    for f in files:
        check_runs_format(f)
    key_tables = [pq.read_table(f, columns=SORT_KEYS, schema=RUNS_SCHEMA) for f in files]
    if not key_tables:
        write_table_atomic(RUNS_SCHEMA.empty_table(), out, row_group_size=row_group_size)
        return Path(out)
    starts = np.cumsum([0] + [t.num_rows for t in key_tables])
    order = canonical_order(pa.concat_tables(key_tables))
    del key_tables
    source_file = np.searchsorted(starts, order, side="right") - 1
    source_row = order - starts[source_file]
    bounds = list(range(0, len(order), row_group_size)) + [len(order)]
    groups = [(source_file[s:e], source_row[s:e]) for s, e in zip(bounds[:-1], bounds[1:])]
    uses: dict[int, list[int]] = {}
    for g, (f_ids, _) in enumerate(groups):
        for i in np.unique(f_ids).tolist():
            uses.setdefault(i, []).append(g)
    decoded = _DecodedFiles(files, uses, cache_bytes)

    def write(tmp):
        with pq.ParquetWriter(tmp, RUNS_SCHEMA, compression="zstd") as writer:
            for g, (f_ids, rows) in enumerate(groups):
                parts, positions = [], []
                for i in np.unique(f_ids):
                    at = np.flatnonzero(f_ids == i)
                    parts.append(decoded.get(int(i), g).take(pa.array(rows[at])))
                    positions.append(at)
                decoded.done_with(g)
                group = pa.concat_tables(parts).take(pa.array(np.argsort(np.concatenate(positions), kind="stable")))
                cols = [c.combine_chunks().dictionary_encode().cast(f.type) if pa.types.is_dictionary(f.type)
                        else c for c, f in zip(group.columns, RUNS_SCHEMA)]
                writer.write_table(pa.Table.from_arrays(cols, schema=RUNS_SCHEMA), row_group_size=row_group_size)

    atomic_write(out, write, "output")
    return Path(out)


def outdated_format(path) -> str | None:
    """Why a runs file is of an older results format than this crmsim writes (one line, ending in what to
    do), or None for a file of the current format.  Formats told apart: crmsim < 0.4, whose IMU columns had
    no units (crmsim.imu.UNITLESS_COLUMNS)."""
    old = [c for c in pq.read_schema(path).names if c in imu.UNITLESS_COLUMNS]
    if not old:
        return None
    by_unit = {}                                         # the first old column of each unit, as examples
    for c in old:
        by_unit.setdefault(imu.UNITLESS_COLUMNS[c].rsplit("_", 1)[1], c)
    renamed = ", ".join(f"{c} -> {imu.UNITLESS_COLUMNS[c]}" for c in list(by_unit.values())[:2])
    return (f"runs written by crmsim < 0.4 (IMU columns without units: {renamed}, ...; docs/data.md §4); "
            "rerun the study to rewrite them")


def check_runs_format(path):
    """Refuse a runs file of an older format (InputPathError naming the path and what its columns became):
    read through RUNS_SCHEMA, its renamed columns would silently be nulls."""
    cause = outdated_format(path)
    if cause is not None:
        raise InputPathError("runs", path, cause)


def read_runs_table(path) -> pa.Table:
    """A consolidated file or a folder of chunk files, cast to RUNS_SCHEMA.

    Files whose names start with '.' or '_' (temporary files of an interrupted
    write) are never read; a file of crmsim < 0.4 is refused (check_runs_format).
    """
    import pyarrow.dataset as ds

    p = Path(path)
    if p.is_dir():
        files = runs_files(p)
        if not files:
            return RUNS_SCHEMA.empty_table()
        for f in files:
            check_runs_format(f)
        dataset = ds.dataset(files, format="parquet", schema=RUNS_SCHEMA)
        return dataset.to_table()
    check_runs_format(p)
    return pq.read_table(p, schema=RUNS_SCHEMA)


def load(path) -> pd.DataFrame:
    """One pandas DataFrame of per-run results from a consolidated file or a chunk folder."""
    table = read_runs_table(path)
    df = table.to_pandas()
    if len(df):
        df.attrs["config_digest"] = sorted(set(df["config_digest"].astype(str)))
        df.attrs["crmsim_version"] = sorted(set(df["crmsim_version"].astype(str)))
    return df


def _plain_text(table: pa.Table, names) -> pa.Table:
    """The columns ``names`` of ``table``, dictionary-encoded ones as plain strings (their text, not codes)."""
    cols = [table.column(c) for c in names]
    return pa.Table.from_arrays([c.cast(pa.string()) if pa.types.is_dictionary(c.type) else c for c in cols],
                                names=list(names))


def canonical_order(keys: pa.Table) -> np.ndarray:
    """Positions of the rows of ``keys`` (a table holding SORT_KEYS) in the canonical order of a consolidated
    file: SORT_KEYS ascending, text in code-point order (dictionary columns by their text, not their codes),
    missing values last, ties in their order in ``keys`` (Arrow's sort is stable)."""
    import pyarrow.compute as pc

    return pc.sort_indices(_plain_text(keys, SORT_KEYS), sort_keys=[(c, "ascending") for c in SORT_KEYS]).to_numpy().astype(np.int64)


def sort_runs(df: pd.DataFrame) -> pd.DataFrame:
    """Rows in the canonical order of the consolidated file (canonical_order)."""
    order = canonical_order(pa.Table.from_pandas(df[SORT_KEYS], preserve_index=False))
    return df.iloc[order].reset_index(drop=True)


def runs_files(folder) -> list[str]:
    """The chunk files under a runs folder, sorted (names starting with '.' or '_' are temporary files of an
    interrupted write: never read)."""
    return sorted(str(f) for f in Path(folder).rglob("*.parquet") if not f.name.startswith((".", "_")))


def consolidate(study_dir, out=None, row_group_size: int = CONSOLIDATED_ROW_GROUP) -> Path:
    """Merge ``<study>/runs/`` into the sorted ``<study>/runs.parquet`` (the users' entry point)."""
    study_dir = Path(study_dir)
    out = Path(out) if out is not None else study_dir / "runs.parquet"
    return consolidate_files(runs_files(study_dir / "runs"), out, row_group_size)
