"""Sequential studies: draws are added in rounds, only where a claim is still open.

A study with ``sequential: {block: B, max_draws: N, measures: [...]}`` runs its
draws in rounds; round r holds the draws [r B, min((r + 1) B, N)).  Round 0 runs
every row of the study's plan at its draws.  After each round the verdicts
(:func:`crmsim.stats.verdicts` on the runs of every round so far, with the study's
budget N as ``max_draws``, so an open KN procedure reports 'undecided') say which
*groups* still need draws:

* a K group (trajectory, omega_r1_dps, imu_model) or a rate group (trajectory,
  imu_model, K) is **open** after round r while one of its verdicts on the
  sequential measures is 'undecided' and the round did not reach N;
* a group that closed stays closed ('decided': no verdict undecided, 'n/a'
  included, which more draws would not change; 'budget': undecided at N draws;
  'futile': after any round, undecided and the power calculation of its
  verdicts asks for more than ``futility`` x N draws (default 2), so that the budget
  is spent where it can settle something; the report states the draws it would need).
  KN's answers are final once it stops; the rate claim's fixed-sample tests are
  not looked at again after they answered;
* round r + 1 runs a plan row iff its K group or its rate group (rates >= 20 deg/s,
  crmsim.config.MIN_RATE_DPS) is open: every K of an open K group and every rate
  of an open rate group, so the draws of each open group stay paired.  SINS rows
  belong to no group and run in round 0 only.

Draw d's IMU errors depend only on (seed, d), so the rows of a round are the rows
of the full plan at the round's draws that the last decision keeps: the same
config gives the same rounds, the same files and the same bytes.

Files (the functions below the first ones take and return values; :func:`decide_round`,
:func:`scheduled_rows` and :func:`write_study_plan` are the workflow's and the batch's
file-level steps, paths as arguments):

* the plan of a sequential study (crmsim.pipeline.study_plan, :func:`full_plan`) lists
  every run up to N draws; its chunk labels start with the round, ``round~RRR/`` +
  crmsim.plan.chunk_label, blocks numbered within the round (crmsim.pipeline.round_chunks).
  The chunk file of a round-r label holds the rows :func:`scheduled` keeps after the
  decision of round r - 1;
* the decision of round r (:func:`decide`) is canonical JSON
  ``<study>/rounds/round~RRR/decision.json`` (:func:`decision_path`): the round,
  its draws, and per group its state (open | decided | budget), the last round it
  was judged in, its draws, ``n_draws_used`` and the verdicts per measure and claim
  at that look; ``next_round`` is None when no group is open.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .config import MIN_RATE_DPS, round_bounds
from .pipeline import chunk_round, read_runs_files, round_id, study_plan

#: Version tag of the decision file (a design study's decisions: crmsim.design, their own tag).
DECISION_FORMAT = "crmsim.sequential.decision/1"
DESIGN_DECISION_FORMAT = "crmsim.design.decision/1"
K_CLAIMS = ("k2_or_k3_best", "k_in_pm1_worse")
RATE_CLAIM = "rate_above_20dps_hardly_matters"
STATES = ("open", "decided", "budget", "futile")
#: Default futility factor: a group stops once it would need more than this many times the budget.
DEFAULT_FUTILITY = 2.0
K_KEY = ("trajectory", "omega_r1_dps", "imu_model")
RATE_KEY = ("trajectory", "imu_model", "K")


@dataclass(frozen=True)
class Sequential:
    """A study's ``sequential`` block: draws per round, budget per group, the deciding measures."""

    block: int
    max_draws: int
    measures: tuple[str, ...]
    futility: float = DEFAULT_FUTILITY
    growth: float = 1.0

    @property
    def looks(self):
        """The round boundaries as the verdicts' looks (crmsim.selection.Looks; imported here only, so that a
        simulate job, which reads the rounds but judges nothing, does not load scipy and statsmodels)."""
        from .selection import Looks

        return Looks(max_draws=self.max_draws, block=self.block, growth=self.growth)

    def bounds(self) -> tuple[int, ...]:
        """Draw counts at the end of each round (crmsim.config.round_bounds)."""
        return round_bounds(self.block, self.max_draws, self.growth)

    def describe(self) -> str:
        """The rounds in words, e.g. 'rounds of 200 draws' or '4 rounds ending at 200, 600, 1400, 3000 draws'."""
        if self.growth == 1.0:
            return f"rounds of {self.block} draws, at most {self.max_draws} per group"
        b = self.bounds()
        return f"{len(b)} rounds ending at {', '.join(map(str, b))} draws, at most {self.max_draws} per group"

    @property
    def n_rounds(self) -> int:
        return len(self.bounds())

    def draws(self, r: int) -> tuple[int, int]:
        """[lo, hi) of round r."""
        bounds = self.bounds()
        if not 0 <= r < len(bounds):
            raise ValueError(f"round {r}: a sequential study of {self.max_draws} draws in rounds from {self.block} "
                             f"has rounds 0..{len(bounds) - 1}")
        return (bounds[r - 1] if r else 0), bounds[r]


def settings(cfg: dict, study: str) -> Sequential | None:
    """The ``sequential`` block of a study of a validated config, or None for a study of fixed size."""
    seq = cfg["studies"][study].get("sequential")
    if not seq:
        return None
    return Sequential(block=int(seq["block"]), max_draws=int(seq["max_draws"]),
                      measures=tuple(seq.get("measures") or ("horizontal_position_final",)),
                      futility=float(seq.get("futility", DEFAULT_FUTILITY)),
                      growth=float(seq.get("growth", 1.0)))


def decision_path(study_dir, r: int) -> Path:
    return Path(study_dir) / "rounds" / f"round~{round_id(r)}" / "decision.json"


# --------------------------------------------------------------------------- plans

def full_plan(cfg: dict, study: str, upto: int | None = None) -> pd.DataFrame:
    """Every run a sequential study may do (draws 0..max_draws-1; with ``upto``, 0..upto-1), chunked per round."""
    if settings(cfg, study) is None:
        raise ValueError(f"{study}: not a sequential study")
    return study_plan(cfg, study, upto)


def _open_keys(decision: dict) -> tuple[set, set]:
    k_open, rate_open = set(), set()
    for g in decision["groups"]:
        if g["state"] != "open":
            continue
        if g["kind"] == "K":
            k_open.add((str(g["trajectory"]), float(g["omega_r1_dps"]), str(g["imu_model"])))
        else:
            rate_open.add((str(g["trajectory"]), str(g["imu_model"]), float(g["K"])))
    return k_open, rate_open


def scheduled(rows: pd.DataFrame, decision: dict | None) -> pd.DataFrame:
    """The rows a decision keeps for the next round (all of them without a decision: round 0)."""
    if decision is None:
        return rows
    if decision.get("format") == DESIGN_DECISION_FORMAT:
        from .candidates import scheduled_mask

        return rows.loc[scheduled_mask(rows, decision)]
    k_open, rate_open = _open_keys(decision)
    traj = rows["trajectory"].astype(str).to_numpy()
    model = rows["imu_model"].astype(str).to_numpy()
    w = rows["omega_r1_dps"].astype(float).to_numpy()
    K = rows["K"].astype(float).to_numpy()
    compared = rows["scheme"].astype(str).to_numpy() != "sins"
    none = np.zeros(len(rows), dtype=bool)
    in_k = pd.MultiIndex.from_arrays([traj, w, model]).isin(list(k_open)) if k_open else none
    in_rate = pd.MultiIndex.from_arrays([traj, model, K]).isin(list(rate_open)) if rate_open else none
    return rows.loc[compared & (in_k | ((w >= MIN_RATE_DPS) & in_rate))]


def round_plan(plan_df: pd.DataFrame, seq: Sequential, r: int, previous: dict | None) -> pd.DataFrame:
    """The plan rows of round r: the full plan's rows at the round's draws that ``previous`` (the
    decision of round r - 1; None for round 0) keeps."""
    if (r == 0) != (previous is None):
        raise ValueError(f"round {r}: the decision of round {r - 1} is needed (and only for rounds > 0)")
    if previous is not None and (previous["round"] != r - 1 or previous["next_round"] != r):
        raise ValueError(f"round {r}: the decision of round {previous['round']} schedules round "
                         f"{previous['next_round']}")
    lo, hi = seq.draws(r)
    draw = plan_df["draw"].to_numpy()
    rows = plan_df.loc[(draw >= lo) & (draw < hi)]
    return scheduled(rows, previous).reset_index(drop=True)


def rounds_upto(plan_df: pd.DataFrame, seq: Sequential, decision_of, last: int | None = None) -> list:
    """[(r, rows of round r)] for the rounds 0, 1, ... that the decisions schedule.

    ``decision_of(r)`` returns the decision of round r (in the workflow it goes through the
    decide checkpoint, so it raises until that round is decided).  With ``last`` the walk stops
    at round ``last`` without reading its decision; without, it stops at the round whose
    decision schedules no further round.
    """
    out, previous, r = [], None, 0
    while True:
        out.append((r, round_plan(plan_df, seq, r, previous)))
        if last is not None and r >= last:
            return out
        previous = decision_of(r)
        if previous["next_round"] is None:
            if last is not None:
                raise ValueError(f"round {last} is not run: the decision of round {r} scheduled no further round")
            return out
        r = previous["next_round"]


def plan_of_rounds(plan_df: pd.DataFrame, seq: Sequential, decisions) -> pd.DataFrame:
    """The rows of every round run, from the decisions of rounds 0..R (R's schedules nothing more)."""
    from .plan import sort_plan

    by_round = {int(d["round"]): d for d in decisions}
    if sorted(by_round) != list(range(len(by_round))) or not by_round:
        raise ValueError(f"decisions of rounds {sorted(by_round)}: need rounds 0..R, each once")
    last = max(by_round)
    if by_round[last]["next_round"] is not None or any(by_round[r]["next_round"] != r + 1 for r in range(last)):
        raise ValueError("the decisions do not chain: each round but the last schedules the next")
    rounds = rounds_upto(plan_df, seq, by_round.__getitem__)
    return sort_plan(pd.concat([rows for _, rows in rounds], ignore_index=True))


# --------------------------------------------------------------------------- decisions

def _key_of(kind: str, g: dict) -> tuple:
    if kind == "K":
        return "K", str(g["trajectory"]), float(g["omega_r1_dps"]), str(g["imu_model"])
    return "rate", str(g["trajectory"]), str(g["imu_model"]), float(g["K"])


def judge(cfg: dict, study: str, runs: pd.DataFrame) -> dict[tuple, dict]:
    """The groups of the runs so far with their verdicts on the sequential measures.

    {(kind, ...key): {kind, key fields, verdicts: {measure: {claim: verdict}}, n_draws_used,
    draws_needed}}; kind 'K' for the K claims, 'rate' for the rate claim at one K.
    """
    from .stats import verdicts
    from .verdicts import VerdictSettings

    seq = settings(cfg, study)
    v = verdicts(runs, list(seq.measures), settings=VerdictSettings.from_config(cfg), looks=seq.looks)
    groups: dict[tuple, dict] = {}
    for row in v.to_dict("records"):
        if row["claim"] in K_CLAIMS:
            kind, fields = "K", {c: row[c] for c in K_KEY}
        elif row["claim"] == RATE_CLAIM and math.isfinite(float(row["K"])):
            kind, fields = "rate", {c: row[c] for c in RATE_KEY}
        else:
            continue                                     # 'no same-K study' rows: no group to draw for
        fields = {c: (float(x) if c in ("omega_r1_dps", "K") else str(x)) for c, x in fields.items()}
        g = groups.setdefault(_key_of(kind, fields), {"kind": kind, **fields, "verdicts": {}, "n_draws_used": 0,
                                                      "draws_needed": None})
        g["verdicts"].setdefault(str(row["measure"]), {})[str(row["claim"])] = str(row["verdict"])
        g["n_draws_used"] = max(g["n_draws_used"], int(row["n_draws_used"]))
        need = row.get("draws_needed")
        if row["verdict"] == "undecided" and need is not None and not pd.isna(need):
            g["draws_needed"] = max(int(need), g["draws_needed"] or 0)
    return groups


def _undecided(g: dict) -> bool:
    return any(v == "undecided" for claims in g["verdicts"].values() for v in claims.values())


def _state(g: dict, r: int, hi: int, seq: Sequential) -> str:
    """open | decided | budget | futile of a judged group after round r (draws up to hi)."""
    if not _undecided(g):
        return "decided"
    if hi >= seq.max_draws:
        return "budget"
    need = g.get("draws_needed")
    if need is None or need > seq.futility * seq.max_draws:
        return "futile"
    return "open"


def decide(cfg: dict, study: str, r: int, runs: pd.DataFrame, previous: dict | None) -> dict:
    """The decision after round r from the runs of rounds 0..r and the decision of round r - 1.

    Only the groups open after round r - 1 (every group after round 0) are judged again; a closed
    group keeps its entry.  ``next_round`` is r + 1 if a group is still open, else None.
    """
    if cfg["studies"][study].get("design"):
        from .design_selection import decide as decide_design

        return decide_design(cfg, study, r, runs, previous)
    seq = settings(cfg, study)
    lo, hi = seq.draws(r)
    if (r == 0) != (previous is None) or (previous is not None and previous["next_round"] != r):
        raise ValueError(f"round {r}: needs the decision of round {r - 1} that schedules it (and only then)")
    judged = judge(cfg, study, runs)
    before = {} if previous is None else {_key_of(g["kind"], g): g for g in previous["groups"]}
    if previous is not None and set(judged) - set(before):
        raise ValueError(f"round {r}: groups without an entry in the decision of round {r - 1}: "
                         f"{sorted(set(judged) - set(before))[:3]} (runs of another plan?)")
    groups = []
    for key in sorted(set(judged) | set(before)):
        old = before.get(key)
        if old is not None and old["state"] != "open":
            groups.append(old)                           # closed for good
            continue
        if key not in judged:
            raise ValueError(f"round {r}: the open group {key} has no runs (runs of another plan?)")
        g = judged[key]
        state = _state(g, r, hi, seq)
        groups.append({**g, "state": state, "round": r, "draws": hi})
    n_open = sum(g["state"] == "open" for g in groups)
    return {"format": DECISION_FORMAT, "study": study, "round": r, "draws": [lo, hi], "block": seq.block, "growth": seq.growth,
            "max_draws": seq.max_draws, "measures": list(seq.measures), "groups": groups,
            "open_groups": n_open, "next_round": r + 1 if n_open else None}


def decision_text(decision: dict) -> str:
    """Canonical JSON of a decision (sorted keys, one layout): the same decision, the same bytes."""
    return json.dumps(decision, sort_keys=True, indent=1, allow_nan=False) + "\n"


def parse_decision(text: str, where: str = "decision") -> dict:
    from .errors import ConfigError

    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(where, f"line {exc.lineno}", "a decision file of crmsim.sequential (JSON)") from None
    if not isinstance(d, dict) or d.get("format") not in (DECISION_FORMAT, DESIGN_DECISION_FORMAT):
        raise ConfigError(where, d.get("format") if isinstance(d, dict) else type(d).__name__,
                          f"a decision file of format {DECISION_FORMAT} or {DESIGN_DECISION_FORMAT}")
    return d


def read_decision(path) -> dict:
    from .fileio import read_text

    return parse_decision(read_text(path, "decision"), str(path))


def write_decision(decision: dict, path) -> Path:
    from .fileio import atomic_write_text

    return atomic_write_text(path, decision_text(decision), "decision")


def summary(decision: dict) -> str:
    """One line per round for logs: draws, open / decided / budget counts."""
    if decision.get("format") == DESIGN_DECISION_FORMAT:
        from .design_selection import summary as design_summary

        return design_summary(decision)
    counts = {s: sum(g["state"] == s for g in decision["groups"]) for s in STATES}
    nxt = "no further round" if decision["next_round"] is None else f"round {decision['next_round']} next"
    lo, hi = decision["draws"]
    return (f"{decision['study']} round {decision['round']} (draws {lo}..{hi - 1}): {counts['open']} group(s) open, "
            f"{counts['decided']} decided, {counts['budget']} at the budget of {decision['max_draws']} draws, "
            f"{counts['futile']} stopped as futile; {nxt}")


# --------------------------------------------------------------------------- file-level steps

def decide_round(config: dict, study: str, round_: int, runs_files, previous, out) -> dict:
    """Write the decision of round ``round_`` (:func:`decide`) and return it.

    config: what the decision depends on (the study's ``sequential`` block and the ``verdicts``
    block of a validated config); runs_files: the chunk files of rounds 0..round_; previous: the
    decision file of the round before (None for round 0).
    """
    prev = None if previous is None else read_decision(previous)
    decision = decide(config, study, int(round_), read_runs_files(runs_files), prev)
    write_decision(decision, out)
    return decision


def scheduled_rows(rows: list[dict], decision_file) -> list[dict]:
    """The rows of one chunk of round r > 0 (crmsim.pipeline.chunk_rows) that the decision of round r - 1
    keeps: what its job simulates."""
    decision = read_decision(decision_file)
    rounds = {chunk_round(r["chunk"]) for r in rows}
    if rounds != {decision["next_round"]}:
        raise ValueError(f"rows of round(s) {sorted(rounds, key=str)}; the decision of round {decision['round']} "
                         f"schedules round {decision['next_round']}")
    kept = scheduled(pd.DataFrame(rows), decision)
    if kept.empty:
        raise ValueError(f"the decision of round {decision['round']} keeps no row of this chunk")
    return [rows[i] for i in kept.index]


def write_study_plan(config: dict, study: str, out, decisions) -> pd.DataFrame:
    """plan.parquet of a sequential study: the rows of the rounds run, from every round's decision file."""
    from .batch import write_plan
    from .config import validate_config

    cfg = validate_config(config)
    paths = [decisions] if isinstance(decisions, (str, Path)) else list(decisions)
    if not paths:
        raise ValueError(f"{study}: a sequential study's plan needs the decision files of its rounds")
    decided = [read_decision(p) for p in paths]
    upto = max(int(d["draws"][1]) for d in decided)             # the rounds run end there
    done = plan_of_rounds(full_plan(cfg, study, upto), settings(cfg, study), decided)
    write_plan(done, out)
    return done
