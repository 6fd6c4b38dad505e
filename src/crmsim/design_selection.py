"""The selection of a design study: which candidates get more draws, and the ranking at the end.

A design study (crmsim.candidates) is a sequential study whose groups are its candidates.  After
each round, :func:`decide` reads every run so far and applies crmsim.selection.select_batch to the
paired draws of the design's objective:

* per draw d and candidate c the error |measure| of each trajectory, combined over the
  trajectories by the objective: ``worst`` (the largest) or ``mean``; draw d uses the same IMU
  errors in every candidate and trajectory, so the comparison is paired;
* a candidate that a survivor beats (one-sided paired t at alpha / (L (k - 1)), L the rounds the
  study may take) is screened out for good and gets no more draws;
* the design stops when one candidate is left (``best``), when the survivors are all within
  ``delta`` of each other (``within_delta``: paired TOST, intersection-union), at the last round
  (``undecided``), or when the next round would spend more than ``budget_runs`` (``budget``).

Whenever it stops, the survivors contain the best candidate with probability >= 1 - alpha.

:func:`ranking` is the result table; :func:`history` the survivors' means at every look.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
import scipy.stats as sps

from .candidates import DESIGN_STUDY, candidate_labels
from .selection import SELECT_STATUS, select_batch
from .sequential import DESIGN_DECISION_FORMAT, settings

#: Bootstrap resamples of the probability of being best.
P_BEST_RESAMPLES = 2000


def objective_draws(runs: pd.DataFrame, design: dict) -> tuple[list, np.ndarray, dict]:
    """(candidate labels, Y[draw, candidate] of the objective, {trajectory: Y_t}) from a design's runs.

    Y is NaN where a candidate has no run (screened out before that draw); |measure| is used, as the
    maxabs statistics are signed.
    """
    measure = design["measure"]
    df = pd.DataFrame({"candidate": candidate_labels(runs), "trajectory": runs["trajectory"].astype(str).to_numpy(),
                       "draw": runs["draw"].to_numpy(np.int64),
                       "y": np.abs(runs[measure].to_numpy(np.float64))})
    labels = sorted(df.candidate.unique())
    n = int(df.draw.max()) + 1
    per = {}
    for t in design["trajectories"]:
        sub = df[df.trajectory == t]
        wide = sub.pivot(index="draw", columns="candidate", values="y").reindex(index=range(n), columns=labels)
        per[t] = wide.to_numpy()
    stack = np.stack([per[t] for t in design["trajectories"]])
    Y = stack.max(axis=0) if design["objective"] == "worst" else stack.mean(axis=0)
    return labels, Y, per


def decide(cfg: dict, study: str, r: int, runs: pd.DataFrame, previous: dict | None) -> dict:
    """The decision of round r of a design study from the runs of rounds 0..r (crmsim.sequential.decide)."""
    design = cfg["studies"][study]["design"]
    seq = settings(cfg, study)
    bounds = seq.bounds()
    lo, hi = seq.draws(r)
    if (r == 0) != (previous is None) or (previous is not None and previous["next_round"] != r):
        raise ValueError(f"round {r}: needs the decision of round {r - 1} that schedules it (and only then)")
    labels, Y, _ = objective_draws(runs, design)
    res = select_batch(Y[None], float(design["delta"]), float(design["alpha"]), seq.looks)
    if Y.shape[0] != hi:
        raise ValueError(f"round {r}: runs up to draw {Y.shape[0] - 1}, the round ends at draw {hi - 1}")
    code = SELECT_STATUS[int(res.status[0])]
    alive = [lab for lab, a in zip(labels, res.alive[0]) if a]
    spent = int(len(runs))
    n_traj = len(design["trajectories"])
    nxt = None
    if code == "open":
        cost = len(alive) * n_traj * (bounds[r + 1] - hi)
        if spent + cost <= int(design["budget_runs"]):
            nxt = r + 1
        else:
            code = "budget"
    elim = {lab: int(e) for lab, e in zip(labels, res.eliminated_at[0])}
    return {"format": DESIGN_DECISION_FORMAT, "study": study, "round": r, "draws": [lo, hi],
            "block": seq.block, "growth": seq.growth, "max_draws": seq.max_draws,
            "design": dict(design), "state": code, "alive": alive, "eliminated_at": elim,
            "delta": float(res.delta[0]), "alpha_look": float(res.alpha_look), "runs_spent": spent,
            "next_round": nxt}


def summary(decision: dict) -> str:
    lo, hi = decision["draws"]
    nxt = "no further round" if decision["next_round"] is None else f"round {decision['next_round']} next"
    return (f"{decision['study']} round {decision['round']} (draws {lo}..{hi - 1}): {len(decision['alive'])} "
            f"candidate(s) left, state {decision['state']}, {decision['runs_spent']} runs spent of "
            f"{decision['design']['budget_runs']}; {nxt}")


def _p_best(Y: np.ndarray, n_each: np.ndarray, seed: int) -> np.ndarray:
    """Paired bootstrap share of resamples in which each candidate has the smallest mean.

    Draws are resampled with replacement from all the draws any candidate has; a candidate's mean uses
    the resampled draws it has (its draws are the first n_each[c], as a screened-out candidate stops).
    """
    n, k = Y.shape
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x5E1EC7]))
    counts = rng.multinomial(n, np.full(n, 1.0 / n), size=P_BEST_RESAMPLES).astype(np.float64)
    means = np.empty((P_BEST_RESAMPLES, k))
    for c in range(k):
        m = int(n_each[c])
        w = counts[:, :m]
        tot = w.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            means[:, c] = np.where(tot > 0, w @ Y[:m, c] / tot, np.inf)
    best = means.argmin(axis=1)
    return np.bincount(best, minlength=k) / P_BEST_RESAMPLES


def ranking(runs: pd.DataFrame, cfg: dict, decision: dict, candidates: pd.DataFrame) -> pd.DataFrame:
    """The ranked candidates of a finished (or stopped) design.

    Columns: rank, candidate, selected (a survivor), state (selected | screened out), objective (mean of the
    design's objective, in the measure's unit), ci_low / ci_high (two-sided 1 - alpha t interval), p_best,
    draws, runs, screened_out_at (draws; 0 = never), worst_over_trajectories, mean_over_trajectories,
    rank_worst, rank_mean, one ``mean_<trajectory>`` per trajectory, and the candidate's scheme, rates,
    K, dwell and closed-form prediction.  Sorted: survivors first, then by objective.
    """
    st = cfg["studies"][DESIGN_STUDY]
    design = st["design"]
    labels, Y, per = objective_draws(runs, design)
    n_each = np.isfinite(Y).sum(axis=0)
    alive = set(decision["alive"])
    alpha = float(design["alpha"])
    rows = []
    for c, lab in enumerate(labels):
        m = int(n_each[c])
        y = Y[:m, c]
        mean = float(y.mean())
        half = float(sps.t.ppf(1 - alpha / 2, m - 1) * y.std(ddof=1) / np.sqrt(m)) if m > 1 else float("nan")
        row = {"candidate": lab, "selected": lab in alive, "objective": mean, "ci_low": mean - half,
               "ci_high": mean + half, "draws": m, "runs": m * len(design["trajectories"]),
               "screened_out_at": int(decision["eliminated_at"].get(lab, 0))}
        traj_means = {t: float(np.mean(per[t][:m, c])) for t in design["trajectories"]}
        row["worst_over_trajectories"] = float(np.mean(np.max([per[t][:m, c] for t in per], axis=0)))
        row["mean_over_trajectories"] = float(np.mean([traj_means[t] for t in per]))
        row.update({f"mean_{t}": v for t, v in traj_means.items()})
        rows.append(row)
    df = pd.DataFrame(rows)
    df["p_best"] = _p_best(np.nan_to_num(Y, nan=0.0), n_each, int(cfg.get("seed", 0)))
    df["state"] = np.where(df.selected, "selected", "screened out")
    df["rank_worst"] = df.worst_over_trajectories.rank(method="min").astype(int)
    df["rank_mean"] = df.mean_over_trajectories.rank(method="min").astype(int)
    info = candidates.set_index("candidate")[["scheme", "omega_r1_dps", "omega_r2_dps", "K", "reverse_every",
                                              "accel_dps2", "theory_m"]]
    df = df.join(info, on="candidate")
    df = df.sort_values(["selected", "objective", "candidate"], ascending=[False, True, True], kind="mergesort")
    df.insert(0, "rank", np.arange(1, len(df) + 1))
    return df.reset_index(drop=True)


def history(runs: pd.DataFrame, cfg: dict) -> pd.DataFrame:
    """Each candidate's mean objective at every look it took part in: look (draws), candidate, mean, alive after."""
    design = cfg["studies"][DESIGN_STUDY]["design"]
    labels, Y, _ = objective_draws(runs, design)
    looks = settings(cfg, DESIGN_STUDY).looks
    out = []
    for nl in looks.points(Y.shape[0]):
        res = select_batch(Y[None, :nl], float(design["delta"]), float(design["alpha"]), looks)
        for c, lab in enumerate(labels):
            e = int(res.eliminated_at[0, c])
            if e and e < nl:
                continue                                 # gone before this look
            out.append({"look_draws": nl, "candidate": lab, "mean": float(np.mean(Y[:nl, c])),
                        "alive": bool(res.alive[0, c])})
    return pd.DataFrame(out)
