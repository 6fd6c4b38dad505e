"""``crmsim batch CONFIG.yaml --out results/``: run studies without Snakemake.

Writes, per study, ``<out>/<study>/plan.parquet``, one ``runs/<chunk>.parquet``
and ``timeseries/<chunk>.parquet`` per chunk (``trajectory~T/imu~M/omega_r1~W/block~B``), and the consolidated
``<out>/<study>/runs.parquet`` once every chunk of the study is present.
Chunks whose file already exists are skipped (an interrupted batch resumes), unless the file is of
crmsim < 0.4 (IMU columns without units): such a chunk is computed again.

A sequential study (``sequential: {block, max_draws}``, crmsim.sequential) runs in
rounds, as the workflow does: the chunks of round r (labels ``round~RRR/...``), then
the round's decision ``<study>/rounds/round~RRR/decision.json``, then the chunks of
the groups still open, until no group is open or the budget is reached; its
plan.parquet lists the rounds run.  A chunk file is reused only if it holds exactly
the round's runs.  With --chunk, a round is decided once all of its chunks exist
(run the other shares, then again).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import check_int


def _chunk_spec(s):
    try:
        i, n = s.split("/")
        i, n = int(i), int(n)
    except ValueError:
        raise argparse.ArgumentTypeError(f"chunk: got {s!r}; allowed: I/N with 1 <= I <= N") from None
    if not 1 <= i <= n:
        raise argparse.ArgumentTypeError(f"chunk: got {s!r}; allowed: I/N with 1 <= I <= N")
    return i, n


def add_parser(sub):
    p = sub.add_parser("batch", help="run the studies of a config file (no Snakemake needed)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("config", help="study config YAML (see config/config.yaml)")
    p.add_argument("--out", default="results", help="output folder")
    p.add_argument("--threads", type=int, default=None, help="numba threads (default: all cores)")
    p.add_argument("--chunk", type=_chunk_spec, default=None,
                   help="I/N: run only every N-th chunk starting at the I-th (split a study across machines)")
    p.add_argument("--study", action="append", default=None, help="only this study (repeatable)")
    p.add_argument("--force", action="store_true", help="recompute chunks whose files exist")
    p.set_defaults(func=run)
    c = sub.add_parser("check", help="validate a study config as the workflow and batch do, and run nothing",
                       description="Read and validate a study config exactly as `crmsim batch` and the Snakemake "
                                   "workflow do before their first job (schema, cross-references, durations, "
                                   "update angles, memory, total work); print what it would run.")
    c.add_argument("config", help="study config YAML (see config/config.yaml)")
    c.add_argument("--study", action="append", default=None, help="only this study (repeatable)")
    c.set_defaults(func=check)
    return p


def check(args) -> int:
    from . import config, preflight, sequential

    cfg, plans = preflight.study_plans(config.load_config(args.config), args.study)
    for study, p in plans.items():
        seq = sequential.settings(cfg, study)
        if seq is None:
            print(f"{study}: {len(p)} runs in {p.chunk.nunique()} chunks")
        else:
            print(f"{study}: at most {len(p)} runs in {p.chunk.nunique()} chunks (sequential: {seq.describe()})")
    print(f"{args.config}: valid")
    return 0


def max_threads() -> int:
    """Most numba threads this process can use (NUMBA_NUM_THREADS, by default the core count)."""
    import numba

    return int(numba.config.NUMBA_NUM_THREADS)


def run(args) -> int:
    from tqdm import tqdm

    from . import batch, config, preflight, sequential, warmup
    from .fileio import make_folder
    from .results import chunk_path, consolidate

    if args.threads is not None:
        check_int("threads", args.threads, 1, max_threads())
    # every check before the first file is written: an invalid config never touches --out
    loaded = config.load_config(args.config)
    warmup.start_lanes_compile()          # on a cold cache, while planning compiles the truth kernels
    cfg, plans = preflight.study_plans(loaded, args.study)
    out = Path(args.out)
    make_folder(out, "out")
    # studies of fixed size: every chunk at once; sequential studies: round after round (run_rounds)
    seq_plans = {s: p for s, p in plans.items() if sequential.settings(cfg, s) is not None}
    fixed = {s: p for s, p in plans.items() if s not in seq_plans}
    jobs = []
    for study, p in fixed.items():
        batch.write_plan(p, out / study / "plan.parquet")
        for c in sorted(p.chunk.unique()):
            jobs.append((study, c))
    n_chunks = len(jobs)
    n_runs = sum(len(p) for p in fixed.values())
    if args.chunk is not None:
        i, n = args.chunk
        jobs = [j for k, j in enumerate(jobs) if k % n == i - 1]
    todo = [(s, c) for s, c in jobs if args.force or not _current(chunk_path(out / s, c))]
    total = int(sum((fixed[s].chunk == c).sum() for s, c in todo))
    if fixed or not seq_plans:
        print(f"crmsim batch: {n_runs} runs in {n_chunks} chunks; {len(todo)} chunks ({total} runs) to compute",
              file=sys.stderr)
    with tqdm(total=total, unit="run", desc="runs", file=sys.stderr, disable=total == 0) as bar:
        for study, c in todo:
            rows = fixed[study][fixed[study].chunk == c]
            opts = batch.options_from_config(cfg, threads=args.threads, models=sorted(set(rows.imu_model)))
            batch.run_chunk_to_files(fixed[study], c, opts, out / study, progress=bar.update)
    for study, p in fixed.items():
        if all(_current(chunk_path(out / study, c)) for c in p.chunk.unique()):
            path = consolidate(out / study)
            print(f"{study}: {len(p)} runs -> {path}", file=sys.stderr)
    for study, p in seq_plans.items():
        run_rounds(cfg, study, p, out / study, args)
    return 0


def _current(path: Path) -> bool:
    """Whether a chunk file exists in the current results format: a chunk of an older one (crmsim < 0.4, IMU
    columns without units) counts as absent and is computed again (a file that cannot be read is left to the
    reader)."""
    from .results import outdated_format

    if not path.exists():
        return False
    try:
        return outdated_format(path) is None
    except (OSError, ValueError):
        return True


def _holds(path: Path, rows) -> bool:
    """Whether a chunk file exists and holds exactly the runs of ``rows`` (run_id), readable and in the
    current results format (a chunk of crmsim < 0.4 is computed again)."""
    import pyarrow.parquet as pq

    from .results import outdated_format

    if not path.exists():
        return False
    try:
        if outdated_format(path) is not None:
            return False
        ids = pq.read_table(path, columns=["run_id"]).column("run_id").to_pylist()
    except (OSError, ValueError):
        return False
    return sorted(ids) == sorted(rows.run_id)


def run_rounds(cfg: dict, study: str, full, study_dir: Path, args) -> bool:
    """The rounds of one sequential study (crmsim.sequential), as the workflow runs them; True when done."""
    from tqdm import tqdm

    from . import batch, pipeline, sequential
    from .results import chunk_path

    seq = sequential.settings(cfg, study)
    print(f"{study}: sequential, at most {len(full)} runs ({seq.describe()})", file=sys.stderr)
    decisions, files, previous, r = [], [], None, 0
    while True:
        rows = sequential.round_plan(full, seq, r, previous)
        chunks = sorted(rows.chunk.unique())
        mine = chunks if args.chunk is None else [c for k, c in enumerate(chunks) if k % args.chunk[1] ==
                                                  args.chunk[0] - 1]
        todo = [c for c in mine if args.force or not _holds(chunk_path(study_dir, c), rows[rows.chunk == c])]
        total = int(rows.chunk.isin(todo).sum())
        print(f"{study} round {r}: {len(rows)} runs in {len(chunks)} chunks; {len(todo)} chunks ({total} runs) to "
              "compute", file=sys.stderr)
        with tqdm(total=total, unit="run", desc=f"round {r}", file=sys.stderr, disable=total == 0) as bar:
            for c in todo:
                models = sorted(set(rows.loc[rows.chunk == c, "imu_model"]))
                opts = batch.options_from_config(cfg, threads=args.threads, models=models)
                batch.run_chunk_to_files(rows, c, opts, study_dir, progress=bar.update)
        missing = [c for c in chunks if not _holds(chunk_path(study_dir, c), rows[rows.chunk == c])]
        if missing:
            print(f"{study} round {r}: {len(missing)} chunk(s) of other --chunk shares missing; run again once they "
                  "exist", file=sys.stderr)
            return False
        files += [chunk_path(study_dir, c) for c in chunks]
        prev_file = None if r == 0 else sequential.decision_path(study_dir, r - 1)
        previous = sequential.decide_round(cfg, study, r, files, prev_file, sequential.decision_path(study_dir, r))
        print(sequential.summary(previous), file=sys.stderr)
        decisions.append(previous)
        if previous["next_round"] is None:
            break
        r = previous["next_round"]
    done = sequential.plan_of_rounds(full, seq, decisions)
    batch.write_plan(done, study_dir / "plan.parquet")
    path = pipeline.consolidate_runs(files, study_dir / "runs.parquet")
    print(f"{study}: {len(done)} runs in {len(decisions)} round(s) -> {path}", file=sys.stderr)
    return True
