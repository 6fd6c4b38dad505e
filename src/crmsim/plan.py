"""Study -> run table (docs/data.md §3) and its split into chunks.

One row per run: study, trajectory, scheme, K, omega_r1_dps, omega_r2_dps,
imu_model (with its base_imu_model and arm: total, or constants / noise for the
derived models of a study's ``arms``, crmsim.config.study_arms), draw, seed,
run_id, plus the fixed options (earth, rate_hz, duration_s, spin) and whether
the run's error time series is kept.

``run_id`` is a hash of everything that determines the run's result (not its
row number), including a digest of the IMU model's content, so a changed spec
never hides behind an old id; a run of a study's constants or noise arm also
hashes its base model and arm.  Chunks group runs of the same setting
(trajectory, scheme, rates, options) so that a chunk computes each truth once.
"""
from __future__ import annotations

import hashlib
import json
import math
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from .config import _as_list, parse_k, study_arms
from .errors import ConfigError

if TYPE_CHECKING:          # imported where a plan is built: a chunk job, given its rows, needs no pandas
    import pandas as pd

PLAN_COLUMNS = ["study", "trajectory", "scheme", "K", "omega_r1_dps", "omega_r2_dps", "imu_model", "base_imu_model",
                "arm", "draw", "seed", "run_id", "earth", "rate_hz", "duration_s", "spin", "scheme_options",
                "timeseries"]
SETTING_COLUMNS = ["trajectory", "scheme", "omega_r1_dps", "omega_r2_dps", "earth", "rate_hz", "duration_s", "spin",
                   "scheme_options"]
NO_OPTIONS = "{}"


def imu_model_digest(model: dict) -> str:
    """Digest of an IMU model's content (the spec's SI values and the distribution)."""
    from .imu import resolve_model

    from dataclasses import fields

    spec = resolve_model(model)
    parts = [spec.distribution]
    # every field of each triad, in declaration order: a new error term is part of the digest by itself
    for t in (spec.gyro, spec.accel):
        for f in fields(t):
            v = getattr(t, f.name)
            parts.append(None if v is None else np.asarray(v, dtype=float).tolist())
    return hashlib.blake2b(json.dumps(parts).encode(), digest_size=6).hexdigest()


def _run_id_key(row: dict, model_digest: str) -> dict:
    key = {k: row[k] for k in ("trajectory", "scheme", "omega_r1_dps", "omega_r2_dps", "draw", "seed", "earth",
                               "rate_hz", "spin")}
    key["duration_s"] = None if (row["duration_s"] is None or math.isnan(row["duration_s"])) else row["duration_s"]
    key["imu"] = model_digest
    if row.get("scheme_options", NO_OPTIONS) != NO_OPTIONS:
        # only schemes beyond constant rates carry options; plain schemes keep their ids
        key["scheme_options"] = row["scheme_options"]
    if row.get("arm", "total") != "total":
        # arms of two models can have the same content (the same noise levels; no noise: constants arm =
        # total): the base model keeps them apart, so no arm's rows are dropped as duplicates of another's
        key["arm"] = [row["base_imu_model"], row["arm"]]
    return key


def _hash_id(text: str) -> str:
    return hashlib.blake2b(text.encode(), digest_size=8).hexdigest()


def run_id(row: dict, model_digest: str) -> str:
    """Content id of one run: a hash of everything that decides its result (the setting, the IMU model's
    values, the draw and the seed), so equal runs of two studies share it."""
    return _hash_id(json.dumps(_run_id_key(row, model_digest), sort_keys=True))


#: Stand-in draw number in :func:`run_ids`' template (never a real draw: draws are < 10**6 per study).
_DRAW_MARK = 987654321987


def run_ids(row: dict, model_digest: str, draws) -> list[str]:
    """:func:`run_id` of ``row`` at each draw of ``draws``, with the canonical JSON written once per setting
    (a sequential study's plan has up to 10**6 rows)."""
    template = json.dumps(_run_id_key({**row, "draw": _DRAW_MARK}, model_digest), sort_keys=True)
    head, mark, tail = template.partition(f'"draw": {_DRAW_MARK}')
    if not mark or str(_DRAW_MARK) in head + tail:
        return [run_id({**row, "draw": int(d)}, model_digest) for d in draws]
    return [_hash_id(f'{head}"draw": {int(d)}{tail}') for d in draws]


def scheme_options(entry: dict) -> str:
    """Canonical JSON of a scheme entry's options beyond its rates (NO_OPTIONS for plain schemes)."""
    from .config import SCHEME_OPTION_KEYS

    opts = {k: entry[k] for k in SCHEME_OPTION_KEYS if k in entry}
    return json.dumps(opts, sort_keys=True) if opts else NO_OPTIONS


def _scheme_settings(entry: dict, where: str):
    """Expand one scheme entry into (scheme, omega_r1_dps, omega_r2_dps, K) tuples."""
    kind = entry["scheme"]
    if kind == "sins":
        return [("sins", 0.0, 0.0, float("nan"))]
    if kind == "custom":
        segs = entry.get("custom") or []
        if not segs:
            raise ConfigError(f"{where}.custom", segs, "a non-empty list of {duration_s, rate_a_dps, rate_b_dps}")
        w1, w2 = float(segs[0].get("rate_a_dps", 0.0)), float(segs[0].get("rate_b_dps", 0.0))
        return [("custom", w1, w2, w2 / w1 if w1 else float("nan"))]
    srm_kind = "srm_reversing" if kind.endswith("_reversing") else "srm"
    if "pairs_dps" in entry:
        out = []
        for p in _as_list(f"{where}.pairs_dps", entry["pairs_dps"]):
            if not isinstance(p, (list, tuple)) or len(p) != 2:
                raise ConfigError(f"{where}.pairs_dps", p, "pairs [omega_r1_dps, omega_r2_dps]")
            w1, w2 = float(p[0]), float(p[1])
            if w1 == 0:
                raise ConfigError(f"{where}.pairs_dps", p, "omega_r1 != 0")
            out.append((srm_kind if w2 == 0 else kind, w1, w2, w2 / w1))
        return out
    w1s = [float(w) for w in _as_list(f"{where}.omega_r1_dps", entry.get("omega_r1_dps"))]
    for w in w1s:
        if w == 0 or not math.isfinite(w) or abs(w) > 3600:
            raise ConfigError(f"{where}.omega_r1_dps", w, "non-zero, in [-3600, 3600] deg/s")
    if kind.startswith("srm"):
        return [(kind, w1, 0.0, 0.0) for w1 in w1s]
    out = []
    if "omega_r2_dps" in entry:
        for w1 in w1s:
            for w2 in _as_list(f"{where}.omega_r2_dps", entry["omega_r2_dps"]):
                w2 = float(w2)
                out.append((srm_kind if w2 == 0 else kind, w1, w2, w2 / w1))
    for k in _as_list(f"{where}.k", entry.get("k", [])) if "k" in entry else []:
        K = parse_k(k, f"{where}.k")
        for w1 in w1s:
            out.append((srm_kind if K == 0 else kind, w1, K * w1, K))
    return out


def expand_study(cfg: dict, study: str) -> pd.DataFrame:
    """The run table of one study of a validated config."""
    import pandas as pd

    st = cfg["studies"][study]
    models = cfg["imu_models"]
    model_names = _as_list(f"studies.{study}.imu_models", st.get("imu_models", list(models)[:1]))
    digests = {m: imu_model_digest(models[m]) for m in model_names}
    arms = study_arms(cfg, study)       # model -> (base model, arm)
    durations = st.get("duration_s", {}) or {}
    draws = int(st.get("draws", 1))
    ts = st.get("timeseries") or {}
    ts_draws = int(ts.get("draws", 0))
    ts_traj = set(ts.get("trajectories", _as_list("trajectories", st["trajectories"])))
    seed = int(cfg["seed"])
    # a row per setting and model, then repeated for its draws: a row per dict would hold ~1 kB per run, and
    # building the columns from lists of a value per run takes pandas a second on a large plan
    per_draw = ("draw", "run_id", "timeseries")
    settings: dict[str, list] = {c: [] for c in PLAN_COLUMNS if c not in per_draw}
    ids: list[str] = []
    timeseries = []
    for traj in _as_list(f"studies.{study}.trajectories", st["trajectories"]):
        dur = durations.get(traj, float("nan")) if isinstance(durations, dict) else float(durations)
        for i, entry in enumerate(_as_list(f"studies.{study}.schemes", st["schemes"])):
            opts = scheme_options(entry)
            for kind, w1, w2, K in _scheme_settings(entry, f"studies.{study}.schemes[{i}]"):
                for m in model_names:
                    base = dict(study=study, trajectory=traj, scheme=kind, K=K, omega_r1_dps=w1, omega_r2_dps=w2,
                                imu_model=m, base_imu_model=arms[m][0], arm=arms[m][1], draw=0, seed=seed,
                                earth=st.get("earth", cfg["earth"]),
                                rate_hz=float(st.get("rate_hz", cfg["rate_hz"])), duration_s=float(dur),
                                spin=st.get("spin", cfg["spin"]), scheme_options=opts, timeseries=False)
                    for c, values in settings.items():
                        values.append(base[c])
                    ids.extend(run_ids(base, digests[m], range(draws)))
                    timeseries.append(np.arange(draws) < (ts_draws if traj in ts_traj else 0))
    n_settings = len(settings["study"])
    if n_settings == 0 or draws < 1:
        return pd.DataFrame({c: [] for c in PLAN_COLUMNS})
    df = pd.DataFrame(settings).take(np.repeat(np.arange(n_settings), draws)).reset_index(drop=True)
    df["draw"] = np.tile(np.arange(draws, dtype=np.int64), n_settings)
    df["run_id"] = ids
    df["timeseries"] = np.concatenate(timeseries)
    return df[PLAN_COLUMNS].drop_duplicates("run_id").reset_index(drop=True)


def count_runs(cfg: dict, study: str) -> int:
    """Runs :func:`expand_study` would list (before duplicates are dropped), without listing them."""
    st = cfg["studies"][study]
    models = _as_list(f"studies.{study}.imu_models", st.get("imu_models", list(cfg["imu_models"])[:1]))
    settings = sum(len(_scheme_settings(e, f"studies.{study}.schemes[{i}]"))
                   for i, e in enumerate(_as_list(f"studies.{study}.schemes", st["schemes"])))
    return len(_as_list("trajectories", st["trajectories"])) * settings * len(models) * int(st.get("draws", 1))


def expand_config(cfg: dict, studies=None) -> pd.DataFrame:
    """The run tables of the config's studies (``studies``: their names; default all), one after another."""
    import pandas as pd

    names = list(cfg["studies"]) if studies is None else list(studies)
    for s in names:
        if s not in cfg["studies"]:
            raise ConfigError("study", s, "one of " + ", ".join(cfg["studies"]))
    return pd.concat([expand_study(cfg, s) for s in names], ignore_index=True)


@lru_cache(maxsize=64)
def _ballistic_flight_time(traj: str, earth: str) -> float:
    from .platform import make_scheme
    from .run import build_truth
    from .trajectory import load_trajectory

    return build_truth(load_trajectory(traj), make_scheme("sins"), 100.0, None, earth).duration


@lru_cache(maxsize=256)
def default_duration(traj: str, earth: str) -> float:
    from .trajectory import load_trajectory

    tr = load_trajectory(traj)
    return tr.nominal_duration if tr.kind == "segments" else _ballistic_flight_time(traj, earth)


def estimated_samples(plan: pd.DataFrame) -> np.ndarray:
    """IMU samples per run (ballistic flights from a cheap 100 Hz truth)."""
    dur = plan.duration_s.to_numpy(dtype=float)
    rate = plan.rate_hz.to_numpy(dtype=float)
    out = dur * rate
    own = np.isnan(dur)                          # runs of the trajectory's own length
    if own.any():
        traj = plan.trajectory.astype(str).to_numpy()
        earth = plan.earth.astype(str).to_numpy()
        for t, e in sorted(set(zip(traj[own].tolist(), earth[own].tolist()))):
            m = own & (traj == t) & (earth == e)
            out[m] = default_duration(t, e) * rate[m]
    return out


PLAN_ORDER = ["study", "trajectory", "scheme", "omega_r1_dps", "omega_r2_dps", "earth", "rate_hz", "_dur", "spin",
              "scheme_options", "imu_model", "draw", "run_id"]     # _dur: duration_s, the own length (NaN) first
_BLOCK_KEYS = PLAN_ORDER[:-2]          # a setting and IMU model: expand_study emits its draws together, in order
_DRAW_KEYS = PLAN_ORDER[len(_BLOCK_KEYS):]     # the order of the draws inside a block


def sort_plan(plan: pd.DataFrame) -> pd.DataFrame:
    """Canonical order: by setting, then IMU model and draw (chunks then share truths)."""
    key = plan.assign(_dur=plan.duration_s.fillna(-1.0))
    rows = _order_of_blocks(key)
    if rows is None:
        rows = key.reset_index(drop=True).sort_values(PLAN_ORDER, kind="mergesort").index.to_numpy()
    if np.array_equal(rows, np.arange(len(plan))):
        return plan.reset_index(drop=True)      # already in order (batch results are): skip the copy
    return plan.iloc[rows].reset_index(drop=True)


def _order_of_blocks(key: pd.DataFrame) -> np.ndarray | None:
    """The row positions of ``key.sort_values(PLAN_ORDER, kind="mergesort")``, found by moving whole blocks:
    runs of rows equal on _BLOCK_KEYS whose draws (and run ids) are already in order, as expand_study and
    a chunked plan have them; blocks of the same setting and model (a sequential study's rounds) must also
    have their draws in order across blocks.  None where that does not give the sort's order (a missing
    key, rows out of order): the caller then sorts.

    A sort factorises every key column of every row, a second for a plan of half a million runs; here the
    rows are compared with their neighbours and only the blocks' first rows are sorted."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.compute as pc

    n = len(key)
    if n < 2:
        return np.arange(n)
    columns = {}
    for col in PLAN_ORDER:
        values = key[col]
        if values.isna().any():
            return None
        if isinstance(values.dtype, pd.CategoricalDtype):
            values = values.cat.codes                # a sort orders categories by their codes
        if pd.api.types.is_numeric_dtype(values.dtype):
            columns[col] = values.to_numpy()
        elif pd.api.types.is_string_dtype(values.dtype):
            # compared in Arrow: UTF-8 byte order is code point order, the order of a sort of strings
            try:
                columns[col] = pa.array(values, type=pa.large_string())
            except (pa.ArrowInvalid, pa.ArrowTypeError):
                return None
        else:
            return None

    def compare(col, first, second):
        """(row second[i] < row first[i], row second[i] != row first[i]) in column ``col``."""
        v = columns[col]
        if isinstance(v, np.ndarray):
            a, b = v[first], v[second]
            return b < a, b != a
        a, b = v.take(pa.array(first)), v.take(pa.array(second))
        return pc.less(b, a).to_numpy(zero_copy_only=False), pc.not_equal(b, a).to_numpy(zero_copy_only=False)

    def ties(first, second, cols, in_order=False):
        """Which pairs (first[i], second[i]) are equal on ``cols``; None if ``in_order`` and a second row
        comes before its first row in the sort's order."""
        tied = np.ones(len(first), dtype=bool)
        for col in cols:
            undecided = np.flatnonzero(tied)
            if not len(undecided):
                break
            before, differ = compare(col, first[undecided], second[undecided])
            if in_order and before.any():
                return None
            tied[undecided[differ]] = False
        return tied

    rows = np.arange(n - 1)
    same_block = ties(rows, rows + 1, _BLOCK_KEYS)
    starts = np.concatenate([[0], np.flatnonzero(~same_block) + 1])
    lengths = np.diff(np.concatenate([starts, [n]]))
    inside = rows[same_block]
    if ties(inside, inside + 1, _DRAW_KEYS, in_order=True) is None:
        return None
    firsts = key.iloc[starts][_BLOCK_KEYS].reset_index(drop=True)
    block_order = firsts.sort_values(_BLOCK_KEYS, kind="mergesort").index.to_numpy()   # stable: ties in place
    # blocks of one setting and model now follow each other in their order in the plan: the sort's order
    # only if each one's draws come after the last draw of the one before
    first_rows = starts[block_order]
    last_rows = first_rows + lengths[block_order] - 1
    joins = np.flatnonzero(ties(first_rows[:-1], first_rows[1:], _BLOCK_KEYS))
    if ties(last_rows[joins], first_rows[joins + 1], _DRAW_KEYS, in_order=True) is None:
        return None
    moved_by = first_rows - np.concatenate([[0], np.cumsum(lengths[block_order])[:-1]])
    return np.arange(n) + np.repeat(moved_by, lengths[block_order])


CHUNK_GROUP_COLUMNS = ["trajectory", "imu_model", "omega_r1_dps"]


def chunk_label(trajectory: str, imu_model: str, omega_r1_dps: float, block: int) -> str:
    """Relative path of a chunk inside ``runs/`` (and ``timeseries/``), folder names ``key~value``."""
    return f"trajectory~{trajectory}/imu~{imu_model}/omega_r1~{format(float(omega_r1_dps), '.10g')}/block~{int(block):03d}"


def assign_chunks(plan: pd.DataFrame, run_samples_per_chunk: float) -> pd.DataFrame:
    """Add a ``chunk`` column (see chunk_label): runs grouped by (trajectory, IMU model, omega_r1) and
    split into blocks of draws, each block holding every K of its group.

    The block size is the number of draws whose runs fit the run-sample budget,
    so it depends on the run length and on how many schemes share the group,
    never on the machine or on the total number of draws: growing ``draws``
    adds blocks and leaves the existing chunk files valid.
    """
    import pandas as pd

    if not run_samples_per_chunk > 0:
        from .errors import ConfigError
        raise ConfigError("chunk.run_samples", run_samples_per_chunk, "> 0")
    plan = sort_plan(plan)                  # a new frame (copy-on-write): adding its chunk column leaves the caller's alone
    samples = estimated_samples(plan)
    labels = np.empty(len(plan), dtype=object)
    setting = plan.groupby(SETTING_COLUMNS, dropna=False, sort=False).ngroup().to_numpy()
    draw = plan["draw"].to_numpy()
    traj, model, w1 = (plan[c].to_numpy() for c in CHUNK_GROUP_COLUMNS)
    for _, idx in plan.groupby(["study", *CHUNK_GROUP_COLUMNS], sort=False).indices.items():
        n_settings = int(np.unique(setting[idx]).size)
        per_draw = float(samples[idx].max()) * n_settings
        draws_per_block = max(1, int(run_samples_per_chunk // per_draw))
        i0 = idx[0]
        blocks = draw[idx] // draws_per_block
        names = {int(b): chunk_label(traj[i0], model[i0], w1[i0], int(b)) for b in np.unique(blocks)}
        labels[idx] = [names[b] for b in blocks.tolist()]
    plan["chunk"] = pd.array(labels, dtype="str")      # not labels.astype(str): a fixed-width copy of every label
    return plan
