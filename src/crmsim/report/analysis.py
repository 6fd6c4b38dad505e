"""Statistics of a study set (:func:`analyse_studies`, what the workflow's stats step calls).

Which study answers which question: ``k_sweep`` (K at fixed omega_r1, per trajectory,
omega_r1, IMU model and measure) answers the K claims; the paper's Table 2 rate pairs in
``paper_schemes`` (omega_r1 varies with K, per trajectory and IMU model) answer them again
as the paper set them up; ``same_k`` (K fixed, omega_r1 varied) answers the rate claim; the
ballistic SINS / SRM / CRM 60/120 runs of ``paper_schemes`` give our Table 7
(:func:`ballistic_table`).  The first-order theory is compared with the stationary runs of
``k_sweep`` only (its closed forms assume a stationary carrier).  Every table is tidy (one
row per test or per level) and carries ``study`` and ``comparison`` columns.

Units: errors in m (position), m/s (velocity), deg (attitude); rotation rates in deg/s;
durations in s; p-values, probabilities, K and ratios are dimensionless.
"""
from __future__ import annotations

import math
from typing import Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from .. import stats
from ..table7 import PAPER_TABLE7, TABLE7_SCHEMES
from .. import table7 as _table7
from ..verdicts import VerdictSettings
from ..selection import Looks
from .roles import (COMPARISONS, K_STUDY, MAIN_MEASURE, PAPER_STUDY, RATE_STUDY, STATS_TABLES, TABLE7_STUDY,
                    _CLAIM_ORDER, _COMPARISON_ORDER, _close, _is, _str_col)


def imu_specs(config: Mapping, models: Iterable[str] | None = None) -> dict:
    """imu_model name -> crmsim.imu.ImuSpec as the workflow resolves it (crmsim.imu.resolve_model).

    Each config model {spec, distribution?, terms?} loads its spec (a built-in name
    or a YAML path) with the config's distribution and term selection, exactly as
    the batch engine does.  models: the names wanted (default all).
    """
    from ..imu import resolve_model

    defs = config["imu_models"]
    return {m: resolve_model(defs[m]) for m in (list(defs) if models is None else list(models))}


def paper_pairs(study_config: Mapping) -> list[tuple[float, float]]:
    """The (omega_r1, omega_r2) rate pairs (deg/s) listed under ``pairs_dps`` in a study's schemes."""
    pairs = []
    for s in study_config.get("schemes", []):
        for p in s.get("pairs_dps", []) or []:
            pairs.append((float(p[0]), float(p[1])))
    return pairs


def select_pairs(runs: pd.DataFrame, pairs: Sequence[tuple[float, float]]) -> pd.DataFrame:
    """Runs (SINS excluded) whose (omega_r1_dps, omega_r2_dps) is one of the pairs (deg/s)."""
    comp = stats.comparison_rows(runs)
    w1 = comp["omega_r1_dps"].astype(float).to_numpy()
    w2 = comp["omega_r2_dps"].astype(float).to_numpy()
    mask = np.zeros(len(comp), dtype=bool)
    for a, b in pairs:
        mask |= _close(w1, a) & _close(w2, b)
    return comp.loc[mask]


def _tag(df: pd.DataFrame, study: str, comparison: str) -> pd.DataFrame:
    df = df.copy()
    df.insert(0, "comparison", COMPARISONS[comparison])
    df.insert(0, "study", study)
    return df


def _concat(frames: list[pd.DataFrame]) -> pd.DataFrame:
    frames = [f for f in frames if f is not None and len(f.columns)]
    if not frames:
        return pd.DataFrame({"study": pd.Series([], dtype=object), "comparison": pd.Series([], dtype=object)})
    nonempty = [f for f in frames if len(f)]
    if not nonempty:
        return frames[0].iloc[0:0].copy()
    out = pd.concat(nonempty, ignore_index=True, sort=False)
    # column order: union in order of first appearance
    cols: list[str] = []
    for f in frames:
        cols += [c for c in f.columns if c not in cols]
    return out.reindex(columns=cols)


def k_statistics(runs: pd.DataFrame, *, group_by: Sequence[str] = stats.GROUP_KEYS, measures=None,
                 alpha: float = stats.ALPHA, n_resamples: int = stats.MIN_RESAMPLES,
                 seed: int = 0, settings: VerdictSettings | None = None,
                 max_draws: int | None = None, looks: Looks | None = None,
                 processes: int = 1) -> dict[str, pd.DataFrame]:
    """K comparison of one set of runs: Friedman, Wilcoxon-Holm vs best, paired bootstrap, K verdicts.

    group_by: the group columns (K is the treatment).  The verdicts (crmsim.verdicts, at
    ``settings``; ``max_draws`` the study's draw budget, ``looks`` its rounds if
    sequential) keep the two K claims only (the rate claim is judged on the same-K study).
    processes: of the verdicts and the bootstrap (crmsim.stats.verdicts, bootstrap_medians).
    """
    group_by = list(group_by)
    with stats.reuse_blocks():
        verdicts = stats.verdicts(runs, measures, settings=settings, group_by=group_by, max_draws=max_draws,
                                  looks=looks, processes=processes)
        verdicts = verdicts[verdicts["claim"] != "rate_above_20dps_hardly_matters"].reset_index(drop=True)
        boot = stats.bootstrap_medians(runs, measures, group_by=group_by, n_resamples=n_resamples, seed=seed,
                                       processes=processes)
        boot.insert(0, "treatment", "K")
        return {
            "friedman": stats.friedman_tests(runs, measures, group_by=group_by),
            "pairwise": stats.pairwise_vs_best(runs, measures, group_by=group_by, alpha=alpha),
            "bootstrap": boot,
            "verdicts": verdicts,
        }


def rate_statistics(runs: pd.DataFrame, *, measures=None, alpha: float = stats.ALPHA,
                    n_resamples: int = stats.MIN_RESAMPLES, seed: int = 0,
                    min_rate_dps: float = 20.0, settings: VerdictSettings | None = None,
                    max_draws: int | None = None, looks: Looks | None = None,
                    processes: int = 1) -> dict[str, pd.DataFrame]:
    """Same-K rate study: rate tests (omega_r1 >= min_rate_dps, deg/s), bootstrap over every rate, rate verdicts
    (processes: of the verdicts and the bootstrap)."""
    verdicts = stats.verdicts(runs, measures, settings=settings, max_draws=max_draws, looks=looks,
                              processes=processes)
    verdicts = verdicts[verdicts["claim"] == "rate_above_20dps_hardly_matters"].reset_index(drop=True)
    boot = stats.bootstrap_medians(runs, measures, treatment="omega_r1_dps", group_by=stats.RATE_GROUP_KEYS,
                                   n_resamples=n_resamples, seed=seed, processes=processes)
    boot.insert(0, "treatment", "omega_r1_dps")
    return {
        "rate": stats.rate_tests(runs, measures, min_rate_dps=min_rate_dps, alpha=alpha),
        "bootstrap": boot,
        "verdicts": verdicts,
    }


def stationary_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs on the stationary trajectory (the only one the closed-form theory describes)."""
    return runs.loc[_is(runs["trajectory"], "stationary")]


def theory_comparison(runs: pd.DataFrame, bootstrap: pd.DataFrame, specs: Mapping) -> pd.DataFrame:
    """First-order theory against the simulated medians across K, stationary runs only.

    runs: the K study's runs; bootstrap: its bootstrap rows (treatment K); specs:
    imu_model -> ImuSpec.  One block per (omega_r1, imu_model) and measure with a
    theory counterpart (final horizontal position error and final |vertical
    position error|, m): the theory value is the expected norm over draws of the
    spec (crmsim.theory.k_scan), the simulated one the median over draws with its
    95 % paired-bootstrap CI.  Compare orderings (Spearman rho), not values.
    """
    st = stationary_runs(runs)
    if stats.comparison_rows(st).empty:
        return stats.theory_vs_simulation(pd.DataFrame({"K": [], "predicted": []}),
                                          pd.DataFrame({"K": [], "median": []}))
    models = sorted(set(_str_col(st["imu_model"])))
    pred = stats.theory_predictions(st, {m: specs[m] for m in models}, MAIN_MEASURE)
    parts = []
    for measure, column in stats.THEORY_COLUMNS.items():
        sim = bootstrap.loc[_is(bootstrap["measure"], measure) & _is(bootstrap["trajectory"], "stationary")]
        if "treatment" in sim.columns:
            sim = sim.loc[_is(sim["treatment"], "K")]
        if sim.empty:
            continue
        part = stats.theory_vs_simulation(pred, sim, predicted_column=column)
        part.insert(part.columns.get_loc("K"), "theory_column", column)
        if measure == MAIN_MEASURE:
            part = part.merge(rms_comparison(st, specs), on=["trajectory", "omega_r1_dps", "imu_model", "K"],
                              how="left")
        parts.append(part)
    return _concat(parts)


#: Columns of :func:`rms_comparison` (m).
RMS_COLUMNS = ["theory_rms_m", "theory_rms_constants_m", "simulated_rms_m", "simulated_rms_low_m",
               "simulated_rms_high_m"]


def rms_comparison(runs: pd.DataFrame, specs: Mapping, z: float = 1.959964) -> pd.DataFrame:
    """Absolute comparison of the final horizontal position error: theory RMS (crmsim.theory_noise, with and
    without the noise floor) against the simulated RMS over the ok draws with its 95 % interval.

    The interval is the normal interval of the mean of the squared errors (n draws), square-rooted.
    One row per (trajectory, omega_r1_dps, imu_model, K) of the stationary runs (SINS excluded).
    """
    from .. import theory_noise, units

    df = stats.comparison_rows(stationary_runs(runs))
    df = df.loc[df["status"].astype(str).to_numpy() == "ok"]
    rows = []
    keys = ["trajectory", "omega_r1_dps", "imu_model", "K"]
    frame = pd.DataFrame({k: (_str_col(df[k]) if k in ("trajectory", "imu_model") else df[k].astype(float))
                          for k in keys})
    frame["x2"] = df["ph_final_m"].astype(float).to_numpy() ** 2
    frame["duration_s"] = df["duration_s"].astype(float).to_numpy()
    for (traj, w1, model, k), g in frame.groupby(keys, sort=True):
        n = len(g)
        m2 = float(g["x2"].mean())
        se = float(g["x2"].std(ddof=1)) / math.sqrt(n) if n > 1 else float("nan")
        w1r, w2r = units.dps(w1), units.dps(w1 * k)
        dur = float(g["duration_s"].iloc[0])
        rows.append({"trajectory": traj, "omega_r1_dps": w1, "imu_model": model, "K": k,
                     "theory_rms_m": theory_noise.rms_horizontal(w1r, w2r, specs[model], dur, noise=True),
                     "theory_rms_constants_m": theory_noise.rms_horizontal(w1r, w2r, specs[model], dur, noise=False),
                     "simulated_rms_m": math.sqrt(m2), "simulated_rms_low_m": math.sqrt(max(m2 - z * se, 0.0)),
                     "simulated_rms_high_m": math.sqrt(m2 + z * se)})
    return pd.DataFrame(rows, columns=keys + RMS_COLUMNS)


def ballistic_table(runs: pd.DataFrame, *, trajectory: str = "ballistic", imu_model: str | None = None,
                    low: float = 0.05, high: float = 0.95) -> pd.DataFrame:
    """Our Table 7: per scheme (SINS, SRM 60, CRM 60/120) and quantity, the signed maximum errors over draws.

    For each quantity of :data:`PAPER_TABLE7` (pitch, roll, yaw in deg; vE, vN, vU
    in m/s; pE, pN, pU in m) the signed ``*_maxabs_*`` value of every ok run (the
    value where |error| peaks, as the paper's table) gives: median, the low/high
    quantiles (5 % and 95 %), the median of |value|; next to the paper's value
    (NaN for SINS).  imu_model: default the single model of the runs.
    Columns: scheme, scheme_label, omega_r1_dps, omega_r2_dps, quantity, label,
    unit, column, paper, median, p05, p95, median_abs, n_runs, n_ok, trajectory,
    imu_model, t_flight_s (median run length, s).
    """
    sel = runs.loc[_is(runs["trajectory"], trajectory)]
    if imu_model is None:
        models = sorted(set(_str_col(sel["imu_model"])))
        imu_model = models[0] if models else ""
    sel = sel.loc[_is(sel["imu_model"], imu_model)]
    rows = []
    for label, (scheme, w1, w2) in TABLE7_SCHEMES.items():
        g = sel.loc[_is(sel["scheme"], scheme)]
        if w1 is not None:
            g = g.loc[_close(g["omega_r1_dps"], w1) & _close(g["omega_r2_dps"], w2)]
        ok = g.loc[_is(g["status"], "ok")]
        t_flight = float(np.median(ok["t_stop_s"].astype(float))) if len(ok) else float("nan")
        for q, (qlabel, unit, col, p_srm, p_crm) in PAPER_TABLE7.items():
            v = ok[col].astype(float).to_numpy() if len(ok) else np.array([])
            v = v[np.isfinite(v)]
            paper = {"SRM": p_srm, "CRM 60/120": p_crm}.get(label, float("nan"))
            rows.append({"scheme": scheme, "scheme_label": label,
                         "omega_r1_dps": float("nan") if w1 is None else w1,
                         "omega_r2_dps": float("nan") if w2 is None else w2, "quantity": q, "label": qlabel,
                         "unit": unit, "column": col, "paper": paper,
                         "median": float(np.median(v)) if v.size else float("nan"),
                         "p05": float(np.quantile(v, low)) if v.size else float("nan"),
                         "p95": float(np.quantile(v, high)) if v.size else float("nan"),
                         "median_abs": float(np.median(np.abs(v))) if v.size else float("nan"),
                         "n_runs": int(len(g)), "n_ok": int(len(ok)), "trajectory": trajectory,
                         "imu_model": str(imu_model), "t_flight_s": t_flight})
    return pd.DataFrame(rows)


def sort_verdicts(v: pd.DataFrame) -> pd.DataFrame:
    """Verdict rows in report order: claim, comparison, trajectory, IMU model, omega_r1, K, measure."""
    if v.empty:
        return v.reset_index(drop=True)
    measures = {m: i for i, m in enumerate(stats.PRIMARY_MEASURES)}
    key = pd.DataFrame({
        "c": v["claim"].map(_CLAIM_ORDER).fillna(99).to_numpy(),
        "p": v["comparison"].map(_COMPARISON_ORDER).fillna(99).to_numpy(),
        "t": _str_col(v["trajectory"]), "m": _str_col(v["imu_model"]),
        "w": v["omega_r1_dps"].astype(float).fillna(-1).to_numpy(),
        "k": v["K"].astype(float).fillna(-99).to_numpy(),
        "q": v["measure"].map(measures).fillna(99).to_numpy(),
    })
    order = key.sort_values(list(key.columns), kind="mergesort").index
    return v.loc[order].reset_index(drop=True)


def analyse_studies(runs: Mapping[str, pd.DataFrame], config: Mapping, *, alpha: float = stats.ALPHA,
                    n_resamples: int = stats.MIN_RESAMPLES, seed: int = 0,
                    min_rate_dps: float = 20.0, processes: int = 1) -> dict[str, pd.DataFrame]:
    """Every statistics table of the report from the studies' runs (study name -> runs DataFrame).

    Studies named :data:`K_STUDY`, :data:`RATE_STUDY` and :data:`PAPER_STUDY` answer
    their questions (see the module docstring); a missing study leaves its rows out.
    config: the validated config (IMU models for the theory, the paper study's
    rate pairs).  Returns {name: DataFrame} for every name of :data:`STATS_TABLES`;
    bootstrap resamples are seeded by ``seed`` and each group's key.  processes > 1: the verdicts' and
    bootstraps' groups are worked on side by side in that many forked processes (the same tables).
    """
    parts: dict[str, list[pd.DataFrame]] = {name: [] for name in STATS_TABLES}
    settings = VerdictSettings.from_config(config)
    opts = {"alpha": settings.alpha, "n_resamples": n_resamples, "seed": seed, "settings": settings,
            "processes": processes}
    budget = config.get("max_draws") or {}
    rounds = {s: Looks(**v) for s, v in (config.get("looks") or {}).items()}
    k_boot = None
    if K_STUDY in runs:
        res = k_statistics(runs[K_STUDY], max_draws=budget.get(K_STUDY), looks=rounds.get(K_STUDY), **opts)
        for name, df in res.items():
            parts[name].append(_tag(df, K_STUDY, "k_fixed_rate"))
        k_boot = res["bootstrap"]
        models = sorted(set(_str_col(stationary_runs(runs[K_STUDY])["imu_model"])))
        if models:
            tvs = theory_comparison(runs[K_STUDY], k_boot, imu_specs(config, models))
            parts["theory_vs_simulation"].append(_tag(tvs, K_STUDY, "k_fixed_rate"))
    if PAPER_STUDY in runs:
        pairs = paper_pairs(config["studies"].get(PAPER_STUDY, {}))
        t2 = select_pairs(runs[PAPER_STUDY], pairs)
        if len(t2):
            res = k_statistics(t2, group_by=("trajectory", "imu_model"), max_draws=budget.get(PAPER_STUDY),
                               looks=rounds.get(PAPER_STUDY), **opts)
            for name, df in res.items():
                parts[name].append(_tag(df, PAPER_STUDY, "k_paper_pairs"))
        parts["table7"].append(_tag(ballistic_table(runs[PAPER_STUDY]), PAPER_STUDY, "ballistic_table7"))
    t7_study = TABLE7_STUDY if TABLE7_STUDY in runs else PAPER_STUDY if PAPER_STUDY in runs else None
    if t7_study is not None:
        order = (config.get("studies", {}).get(t7_study) or {}).get("imu_models")
        parts["table7_models"].append(_tag(_table7.model_table(runs[t7_study], seed=seed, models=order), t7_study,
                                           "table7_models"))
    if RATE_STUDY in runs:
        res = rate_statistics(runs[RATE_STUDY], min_rate_dps=min_rate_dps, max_draws=budget.get(RATE_STUDY),
                                  looks=rounds.get(RATE_STUDY), **opts)
        for name, df in res.items():
            parts[name].append(_tag(df, RATE_STUDY, "rate_fixed_k"))
    out = {name: _concat(parts[name]) for name in STATS_TABLES}
    out["verdicts"] = sort_verdicts(out["verdicts"])
    return out
