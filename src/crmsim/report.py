"""Statistics of a study set, its figures and the HTML/PDF report.

Three layers, each a plain function of DataFrames, dicts and paths (the workflow's
scripts only read files, call these and write files):

1. **Statistics** (:func:`analyse_studies`): which study answers which question.
   ``k_sweep`` (K at fixed omega_r1, per trajectory, omega_r1, IMU model and
   measure) answers the K claims; the paper's Table 2 rate pairs in
   ``paper_schemes`` (omega_r1 varies with K, per trajectory and IMU model) answer
   them again as the paper set them up; ``same_k`` (K fixed, omega_r1 varied)
   answers the rate claim; the ballistic SINS / SRM / CRM 60/120 runs of
   ``paper_schemes`` give our Table 7 (:func:`ballistic_table`).  The first-order
   theory is compared with the stationary runs of ``k_sweep`` only (its closed
   forms assume a stationary carrier).  Every table is tidy (one row per test or
   per level) and carries ``study`` and ``comparison`` columns.
2. **Figures** (:func:`figure_plan`, :func:`make_figure`): the six figure kinds of
   :mod:`crmsim.plots`, one figure per IMU model where the kind needs a single model.
3. **Report** (:func:`build_html`, :func:`write_pdf`, :func:`write_report`): a
   self-contained HTML file (figures embedded as base64 PNG data URIs, CSS inline)
   and a PDF rendered from the same HTML by WeasyPrint (matplotlib PdfPages when
   WeasyPrint cannot be imported).  Captions state what each figure shows in
   numbers computed from the tables.  Nothing depends on the wall clock: the same
   inputs give the same HTML text.

Units: errors in m (position), m/s (velocity), deg (attitude); rotation rates in
deg/s; durations in s; p-values, probabilities, K and ratios are dimensionless.
"""
from __future__ import annotations

import base64
import contextlib
import json
import math
import os
import warnings
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from . import stats
from .table7 import PAPER_TABLE7, TABLE7_SCHEMES
from . import table7 as _table7
from .verdicts import VerdictSettings
from .selection import Looks
from .fileio import atomic_write, atomic_write_text

# =============================================================================== study roles

#: Study names (in the config) that answer each question.
K_STUDY = "k_sweep"
RATE_STUDY = "same_k"
PAPER_STUDY = "paper_schemes"
#: The study that runs the Table 7 schemes for several IMU error models (one column each in the report).
TABLE7_STUDY = "table7"

#: Comparison labels (the 'comparison' column of every statistics table).
COMPARISONS = {
    "k_fixed_rate": "K at fixed omega_r1",
    "k_paper_pairs": "K over the paper's Table 2 rate pairs",
    "rate_fixed_k": "omega_r1 at fixed K",
    "ballistic_table7": "SINS, SRM and CRM 60/120 on the ballistic trajectory (paper Table 7)",
    "table7_models": "SRM and CRM 60/120 on the ballistic trajectory per IMU error model (paper Table 7)",
}

#: Statistics tables written by the stats rule (results/stats/<name>.parquet).
STATS_TABLES = ("friedman", "pairwise", "bootstrap", "rate", "verdicts", "theory_vs_simulation", "table7",
                "table7_models")

#: The measure the figures show and the captions quote first.
MAIN_MEASURE = "horizontal_position_final"

#: omega_r1 (deg/s) the paper uses for its CRM 60/120 scheme; the single-rate figures use it when present.
PAPER_RATE_DPS = 60.0

def _str_col(col: pd.Series) -> np.ndarray:
    return col.astype(str).to_numpy()


def _is(col: pd.Series, value) -> np.ndarray:
    return _str_col(col) == str(value)


# =============================================================================== IMU specs


def imu_specs(config: Mapping, models: Iterable[str] | None = None) -> dict:
    """imu_model name -> crmsim.imu.ImuSpec as the workflow resolves it (crmsim.imu.resolve_model).

    Each config model {spec, distribution?, terms?} loads its spec (a built-in name
    or a YAML path) with the config's distribution and term selection, exactly as
    the batch engine does.  models: the names wanted (default all).
    """
    from .imu import resolve_model

    defs = config["imu_models"]
    return {m: resolve_model(defs[m]) for m in (list(defs) if models is None else list(models))}


# =============================================================================== selections


def _close(a, b) -> np.ndarray:
    return np.isclose(np.asarray(a, dtype=float), float(b), rtol=0, atol=1e-9)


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


# =============================================================================== statistics


def k_statistics(runs: pd.DataFrame, *, group_by: Sequence[str] = stats.GROUP_KEYS, measures=None,
                 alpha: float = stats.ALPHA, n_resamples: int = stats.MIN_RESAMPLES,
                 seed: int = 0, settings: VerdictSettings | None = None,
                 max_draws: int | None = None, looks: Looks | None = None) -> dict[str, pd.DataFrame]:
    """K comparison of one set of runs: Friedman, Wilcoxon-Holm vs best, paired bootstrap, K verdicts.

    group_by: the group columns (K is the treatment).  The verdicts (crmsim.verdicts, at
    ``settings``; ``max_draws`` the study's draw budget, ``looks`` its rounds if
    sequential) keep the two K claims only (the rate claim is judged on the same-K study).
    """
    group_by = list(group_by)
    with stats.reuse_blocks():
        verdicts = stats.verdicts(runs, measures, settings=settings, group_by=group_by, max_draws=max_draws,
                                  looks=looks)
        verdicts = verdicts[verdicts["claim"] != "rate_above_20dps_hardly_matters"].reset_index(drop=True)
        boot = stats.bootstrap_medians(runs, measures, group_by=group_by, n_resamples=n_resamples, seed=seed)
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
                    max_draws: int | None = None, looks: Looks | None = None) -> dict[str, pd.DataFrame]:
    """Same-K rate study: rate tests (omega_r1 >= min_rate_dps, deg/s), bootstrap over every rate, rate verdicts."""
    verdicts = stats.verdicts(runs, measures, settings=settings, max_draws=max_draws, looks=looks)
    verdicts = verdicts[verdicts["claim"] == "rate_above_20dps_hardly_matters"].reset_index(drop=True)
    boot = stats.bootstrap_medians(runs, measures, treatment="omega_r1_dps", group_by=stats.RATE_GROUP_KEYS,
                                   n_resamples=n_resamples, seed=seed)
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
    from . import theory_noise, units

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


_CLAIM_ORDER = {c: i for i, c in enumerate(stats.CLAIMS)}
_COMPARISON_ORDER = {v: i for i, v in enumerate(COMPARISONS.values())}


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
                    min_rate_dps: float = 20.0) -> dict[str, pd.DataFrame]:
    """Every statistics table of the report from the studies' runs (study name -> runs DataFrame).

    Studies named :data:`K_STUDY`, :data:`RATE_STUDY` and :data:`PAPER_STUDY` answer
    their questions (see the module docstring); a missing study leaves its rows out.
    config: the validated config (IMU models for the theory, the paper study's
    rate pairs).  Returns {name: DataFrame} for every name of :data:`STATS_TABLES`;
    bootstrap resamples are seeded by ``seed`` and each group's key.
    """
    parts: dict[str, list[pd.DataFrame]] = {name: [] for name in STATS_TABLES}
    settings = VerdictSettings.from_config(config)
    opts = {"alpha": settings.alpha, "n_resamples": n_resamples, "seed": seed, "settings": settings}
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


# =============================================================================== figures


def _main_rate(rates: Iterable[float]) -> float | None:
    rates = sorted(set(float(r) for r in rates if float(r) != 0.0))
    if not rates:
        return None
    return PAPER_RATE_DPS if any(math.isclose(r, PAPER_RATE_DPS) for r in rates) else rates[-1]


def _models(plan: pd.DataFrame) -> list[str]:
    return sorted(set(_str_col(plan["imu_model"])))


#: Figure kinds in report order.
FIGURE_KINDS = ("error_distribution", "median_heatmap", "best_k_probability", "theory_vs_simulation",
                "rate_dependence", "error_envelopes")


def figure_plan(plans: Mapping[str, pd.DataFrame]) -> list[dict]:
    """The figures of a study set: a list of JSON-able dicts (stem, kind, study and the selection).

    plans: study name -> run table (crmsim.pipeline.study_plan or the runs).  Kinds
    (:data:`FIGURE_KINDS`): per IMU model of the K study at omega_r1 = 60 deg/s
    (else its fastest rate) the K distribution, the (K, omega_r1) heat map and the
    best-K probabilities; one theory-vs-simulation figure when the K study has
    stationary runs; per IMU model of the same-K study its rate dependence; one
    SINS/SRM/CRM envelope figure for the paper study's trajectory with time series
    (ballistic preferred).  The list depends only on the plans (deterministic).
    """
    figs = []
    if K_STUDY in plans:
        p = plans[K_STUDY]
        comp = stats.comparison_rows(p)
        for m in _models(comp):
            rate = _main_rate(comp.loc[_is(comp["imu_model"], m), "omega_r1_dps"])
            if rate is None:
                continue
            base = {"study": K_STUDY, "imu_model": m, "measure": MAIN_MEASURE}
            figs.append({**base, "kind": "error_distribution", "stem": f"error_distribution_{m}",
                         "omega_r1_dps": rate})
            figs.append({**base, "kind": "median_heatmap", "stem": f"median_heatmap_{m}"})
            figs.append({**base, "kind": "best_k_probability", "stem": f"best_k_probability_{m}",
                         "omega_r1_dps": rate})
        if len(stats.comparison_rows(stationary_runs(p))):
            figs.append({"study": K_STUDY, "kind": "theory_vs_simulation", "stem": "theory_vs_simulation",
                         "trajectory": "stationary", "measure": MAIN_MEASURE})
    if RATE_STUDY in plans:
        comp = stats.comparison_rows(plans[RATE_STUDY])
        for m in _models(comp):
            g = comp.loc[_is(comp["imu_model"], m)]
            ks = [k for k, gk in g.groupby(g["K"].astype(float)) if gk["omega_r1_dps"].nunique() >= 2]
            if ks:
                figs.append({"study": RATE_STUDY, "kind": "rate_dependence", "stem": f"rate_dependence_{m}",
                             "imu_model": m, "K": float(ks[0]), "measure": MAIN_MEASURE})
    if PAPER_STUDY in plans:
        p = plans[PAPER_STUDY]
        ts = p.loc[p["timeseries"].astype(bool)] if "timeseries" in p.columns else p.iloc[0:0]
        trajs = sorted(set(_str_col(ts["trajectory"])))
        crm = ts.loc[_is(ts["scheme"], "crm") & _close(ts["omega_r1_dps"], PAPER_RATE_DPS)
                     & _close(ts["K"].astype(float).fillna(-99), 2.0)]
        if trajs and len(crm):
            traj = "ballistic" if "ballistic" in trajs else trajs[0]
            figs.append({"study": PAPER_STUDY, "kind": "error_envelopes", "stem": "error_envelopes",
                         "trajectory": traj, "imu_model": _models(crm)[0], "omega_r1_dps": PAPER_RATE_DPS,
                         "K": 2.0})
    order = {k: i for i, k in enumerate(FIGURE_KINDS)}
    return sorted(figs, key=lambda f: (order[f["kind"]], f["stem"]))


def figure_stems(plan: Sequence[Mapping], kind: str | None = None) -> list[str]:
    """Stems of the planned figures (of one kind when given), in plan order."""
    return [f["stem"] for f in plan if kind is None or f["kind"] == kind]


def make_figure(spec: Mapping, runs: Mapping[str, pd.DataFrame], *, timeseries: pd.DataFrame | None = None,
                bootstrap: pd.DataFrame | None = None, theory: pd.DataFrame | None = None,
                n_resamples: int = stats.MIN_RESAMPLES, seed: int = 0):
    """Build one planned figure (a matplotlib Figure) from the runs and statistics tables.

    runs: study -> runs DataFrame; timeseries: the paper study's error time series
    (for 'error_envelopes'); bootstrap / theory: the stats tables 'bootstrap' and
    'theory_vs_simulation' (for 'best_k_probability' / 'theory_vs_simulation').
    The rate bands are bootstrapped with the same seed as the statistics, so they
    match the bootstrap table.
    """
    from . import plots

    kind = spec["kind"]
    measure = spec.get("measure", MAIN_MEASURE)
    if kind == "error_distribution":
        return plots.plot_error_distribution(runs[spec["study"]], measure, spec["imu_model"], spec["omega_r1_dps"])
    if kind == "median_heatmap":
        return plots.plot_median_heatmap(runs[spec["study"]], measure, spec["imu_model"])
    if kind == "best_k_probability":
        b = _bootstrap_rows(bootstrap, spec["study"], "K")
        return plots.plot_best_k_probability(b, measure, spec["imu_model"], spec["omega_r1_dps"])
    if kind == "theory_vs_simulation":
        t = theory.loc[_is(theory["measure"], measure) & _is(theory["study"], spec["study"])]
        t = t.drop(columns=[c for c in ("study", "comparison", "theory_column") if c in t.columns])
        return plots.plot_theory_vs_simulation(t, unit=stats.measure_unit(measure))
    if kind == "rate_dependence":
        return plots.plot_rate_dependence(runs[spec["study"]], measure, spec["K"], spec["imu_model"],
                                          n_resamples=n_resamples, seed=seed)
    if kind == "error_envelopes":
        return plots.plot_error_envelopes(runs[spec["study"]], timeseries, spec["trajectory"], spec["imu_model"],
                                          omega_r1_dps=spec["omega_r1_dps"], K=spec["K"])
    raise ValueError(f"make_figure: unknown kind {kind!r}")


def write_figures(plan: Sequence[Mapping], outdir, runs: Mapping[str, pd.DataFrame], **data) -> list[dict]:
    """Build and save every planned figure as ``<outdir>/<stem>.png`` and ``.pdf`` (crmsim.plots.save_figure).

    data: keyword arguments of :func:`make_figure` (timeseries, bootstrap, theory,
    n_resamples, seed).  Warnings raised while a figure is built or saved are
    recorded, not shown.  Returns one dict per figure: stem, files, seconds (s of
    CPU-bound work, for the log only), warnings (list of 'Category: message').
    """
    import time

    from . import plots

    out = []
    for spec in plan:
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            fig = make_figure(spec, runs, **data)
            files = plots.save_figure(fig, Path(outdir) / spec["stem"])
            plots.close(fig)
        out.append({"stem": spec["stem"], "files": [str(f) for f in files],
                    "seconds": time.perf_counter() - t0,
                    "warnings": [f"{w.category.__name__}: {w.message}" for w in caught]})
    return out


def _bootstrap_rows(bootstrap: pd.DataFrame, study: str, treatment: str) -> pd.DataFrame:
    b = bootstrap.loc[_is(bootstrap["study"], study)]
    if "treatment" in b.columns:
        b = b.loc[_is(b["treatment"], treatment)]
    return b


# =============================================================================== number formatting


def num(x, sig: int = 3) -> str:
    """A number with `sig` significant digits in plain notation ('5.43', '0.0123', '1234'); 'n/a' if not finite."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return "n/a"
    if not math.isfinite(x):
        return "n/a"
    if x == 0:
        return "0"
    digits = max(0, sig - 1 - int(math.floor(math.log10(abs(x)))))
    text = f"{x:.{min(digits, 12)}f}"
    return "0" if float(text) == 0 else text


def k_text(k) -> str:
    """K as a short text ('2', '0.5', '-1/3' shown as '-0.333'); K = 0 is marked SRM."""
    k = float(k)
    s = f"{k:.3g}"
    return f"{s} (SRM)" if k == 0 else s


def p_text(p) -> str:
    p = float(p)
    if not math.isfinite(p):
        return "n/a"
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def ci_text(median, lo, hi, unit: str) -> str:
    """'5.43 m [CI 4.9–6.01]'."""
    return f"{num(median)} {unit} [CI {num(lo)}–{num(hi)}]"


def _rate_text(w) -> str:
    return f"{float(w):g} deg/s"


# =============================================================================== captions


def _final_time_text(runs: pd.DataFrame, trajectory: str) -> str:
    t = runs.loc[_is(runs["trajectory"], trajectory) & _is(runs["status"], "ok"), "t_stop_s"].astype(float)
    return f"{num(np.median(t), 3)} s" if len(t) else "n/a"


def _boot_group(bootstrap: pd.DataFrame, study: str, treatment: str, measure: str, **keys) -> pd.DataFrame:
    b = _bootstrap_rows(bootstrap, study, treatment)
    b = b.loc[_is(b["measure"], measure)]
    for c, v in keys.items():
        b = b.loc[_close(b[c], v)] if c in ("omega_r1_dps", "K") else b.loc[_is(b[c], v)]
    return b


def _caption_distribution(spec, runs, tables) -> str:
    r = runs[spec["study"]]
    m, w = spec["imu_model"], spec["omega_r1_dps"]
    unit = stats.measure_unit(spec["measure"])
    desc = stats.PRIMARY_MEASURES[spec["measure"]].description
    parts = []
    for traj in sorted(set(_str_col(r["trajectory"]))):
        b = _boot_group(tables["bootstrap"], spec["study"], "K", spec["measure"], trajectory=traj, imu_model=m,
                        omega_r1_dps=w).sort_values("K")
        if b.empty:
            continue
        best = b.loc[b["median"].astype(float).idxmin()]
        items = [f"best K = {k_text(best['K'])}: {ci_text(best['median'], best['ci_low'], best['ci_high'], unit)}"]
        for k in (2.0, 3.0, 4.0, 0.0):
            row = b.loc[_close(b["K"], k)]
            if len(row) and not math.isclose(float(best["K"]), k):
                q = row.iloc[0]
                items.append(f"K = {k_text(k)}: {ci_text(q['median'], q['ci_low'], q['ci_high'], unit)}")
        sins = r.loc[_is(r["scheme"], "sins") & _is(r["imu_model"], m) & _is(r["trajectory"], traj)
                     & _is(r["status"], "ok")]
        if len(sins):
            items.append(f"SINS {num(np.median(stats.measure_values(sins, spec['measure'])))} {unit}")
        n = int(b["n_draws_used"].iloc[0])
        parts.append(f"{traj} (at {_final_time_text(r, traj)}, n = {n} draws): " + "; ".join(items))
    head = (f"Median {desc} per K, IMU model {m}, ω_r1 = {_rate_text(w)} (boxes: quartiles; whiskers: "
            f"5–95 %; dots: draws; 95 % paired-bootstrap CI of the median in brackets). ")
    return head + ". ".join(parts) + "."


def _caption_heatmap(spec, runs, tables) -> str:
    unit = stats.measure_unit(spec["measure"])
    desc = stats.PRIMARY_MEASURES[spec["measure"]].description
    b = _boot_group(tables["bootstrap"], spec["study"], "K", spec["measure"], imu_model=spec["imu_model"])
    parts = []
    for traj, g in b.groupby(_str_col(b["trajectory"]), sort=True):
        g = g.loc[np.isfinite(g["median"].astype(float))]
        if g.empty:
            continue
        lo, hi = g.loc[g["median"].astype(float).idxmin()], g.loc[g["median"].astype(float).idxmax()]
        best_per_rate = []
        for w, gw in g.groupby(g["omega_r1_dps"].astype(float), sort=True):
            bw = gw.loc[gw["median"].astype(float).idxmin()]
            best_per_rate.append(f"best K at {w:g} deg/s: {k_text(bw['K'])} ({num(bw['median'])} {unit})")
        parts.append(f"{traj}: lowest median {num(lo['median'])} {unit} at K = {k_text(lo['K'])}, "
                     f"ω_r1 = {_rate_text(lo['omega_r1_dps'])}; highest {num(hi['median'])} {unit} at "
                     f"K = {k_text(hi['K'])}, ω_r1 = {_rate_text(hi['omega_r1_dps'])} "
                     f"(ratio {num(float(hi['median']) / float(lo['median'])) if float(lo['median']) > 0 else 'n/a'}); "
                     + "; ".join(best_per_rate))
    return (f"Median {desc} over draws for every simulated (K, ω_r1), IMU model {spec['imu_model']}. "
            + ". ".join(parts) + ".")


def _caption_best_k(spec, runs, tables) -> str:
    b = _boot_group(tables["bootstrap"], spec["study"], "K", spec["measure"], imu_model=spec["imu_model"],
                    omega_r1_dps=spec["omega_r1_dps"])
    parts = []
    for traj, g in b.groupby(_str_col(b["trajectory"]), sort=True):
        g = g.sort_values("K")
        top = g.loc[g["p_best"].astype(float).idxmax()]
        p23 = float(g.loc[_close(g["K"], 2.0) | _close(g["K"], 3.0), "p_best"].astype(float).sum())
        parts.append(f"{traj}: most often best K = {k_text(top['K'])} (P = {num(top['p_best'], 2)}), "
                     f"P(K = 2 or 3 best) = {num(p23, 2)}")
    n = int(b["n_resamples"].iloc[0]) if len(b) else 0
    desc = stats.PRIMARY_MEASURES[spec["measure"]].description
    return (f"Probability that each K has the lowest median {desc} over {n} paired bootstrap resamples of the "
            f"draws, IMU model {spec['imu_model']}, ω_r1 = {_rate_text(spec['omega_r1_dps'])}. "
            + "; ".join(parts) + ".")


def _caption_theory(spec, runs, tables) -> str:
    t = tables["theory_vs_simulation"]
    t = t.loc[_is(t["measure"], spec["measure"]) & _is(t["study"], spec["study"])]
    unit = stats.measure_unit(spec["measure"])
    parts = []
    for (m, w), g in t.groupby([_str_col(t["imu_model"]), t["omega_r1_dps"].astype(float)], sort=True):
        g = g.sort_values("K")
        bt = g.loc[g["predicted"].astype(float).idxmin()]
        bs = g.loc[g["simulated"].astype(float).idxmin()]
        k2 = g.loc[_close(g["K"], 2.0)]
        extra = ""
        if len(k2):
            q = k2.iloc[0]
            extra = f"; at K = 2 theory {num(q['predicted'])} {unit}, simulation {num(q['simulated'])} {unit}"
        parts.append(f"{m}, ω_r1 = {_rate_text(w)}: Spearman ρ = {num(g['spearman_rho'].iloc[0], 2)} "
                     f"(p = {p_text(g['spearman_p'].iloc[0])}); lowest theory K = {k_text(bt['K'])}, lowest "
                     f"simulated median K = {k_text(bs['K'])}{extra}")
    desc = stats.PRIMARY_MEASURES[spec["measure"]].description
    return (f"First-order theory (expected {desc} over IMU draws, crmsim.theory.k_scan) against the simulated "
            f"median with its 95 % bootstrap CI, stationary trajectory only: the closed forms assume a stationary "
            f"carrier (roll axis North, Earth rate off), so the moving trajectories have no theory counterpart; they have "
            f"no white-noise term, so where the random walks dominate the simulation lies above the theory. "
            + "; ".join(parts) + ".")


def _caption_rate(spec, runs, tables) -> str:
    unit = stats.measure_unit(spec["measure"])
    desc = stats.PRIMARY_MEASURES[spec["measure"]].description
    b = _boot_group(tables["bootstrap"], spec["study"], "omega_r1_dps", spec["measure"],
                    imu_model=spec["imu_model"], K=spec["K"])
    rt = tables["rate"]
    rt = rt.loc[_is(rt["study"], spec["study"]) & _is(rt["measure"], spec["measure"])
                & _is(rt["imu_model"], spec["imu_model"]) & _close(rt["K"], spec["K"])]
    parts = []
    for traj, g in b.groupby(_str_col(b["trajectory"]), sort=True):
        g = g.sort_values("omega_r1_dps")
        vals = "; ".join(f"{w:g} deg/s: {ci_text(md, lo, hi, unit)}" for w, md, lo, hi in
                         zip(g["omega_r1_dps"].astype(float), g["median"], g["ci_low"], g["ci_high"]))
        text = f"{traj}: {vals}"
        r = rt.loc[_is(rt["trajectory"], traj)]
        if len(r):
            q = r.iloc[0]
            text += (f". Above {num(q['min_rate_dps'])} deg/s: Friedman p = {p_text(q['p_value'])}, medians "
                     f"{num(q['median_min'])}–{num(q['median_max'])} {unit} (ratio {num(q['ratio_max_to_min'])}); "
                     f"verdict '{q['verdict']}'")
        parts.append(text)
    return (f"Median {desc} against ω_r1 at K = {float(spec['K']):g}, IMU model {spec['imu_model']}, with the 95 % "
            f"paired-bootstrap band; the dotted line marks the paper's 20 deg/s. " + ". ".join(parts) + ".")


def _caption_envelopes(spec, runs, tables) -> str:
    r = runs[spec["study"]]
    r = r.loc[_is(r["trajectory"], spec["trajectory"]) & _is(r["imu_model"], spec["imu_model"])
              & _is(r["status"], "ok")]
    groups = {"SINS": r.loc[_is(r["scheme"], "sins")],
              "SRM": r.loc[_is(r["scheme"], "srm") & _close(r["omega_r1_dps"], spec["omega_r1_dps"])],
              f"CRM K = {float(spec['K']):g}": r.loc[_is(r["scheme"], "crm")
                                                    & _close(r["omega_r1_dps"], spec["omega_r1_dps"])
                                                    & _close(r["K"], spec["K"])]}
    quantities = (("roll_maxabs_deg", "max |roll error|", "deg", True), ("v3_maxabs_mps", "max |dV|", "m/s", False),
                  ("ph_maxabs_m", "max horizontal position error", "m", False))
    parts = []
    for col, desc, unit, absolute in quantities:
        items = []
        for name, g in groups.items():
            if g.empty:
                continue
            v = g[col].astype(float).to_numpy()
            v = np.abs(v) if absolute else v
            items.append(f"{name} {num(np.median(v))} {unit} [5–95 %: {num(np.quantile(v, 0.05))}–"
                         f"{num(np.quantile(v, 0.95))}]")
        parts.append(f"{desc}: " + ", ".join(items))
    return (f"Error time series on the {spec['trajectory']} trajectory (flight {_final_time_text(r, spec['trajectory'])}), "
            f"IMU model {spec['imu_model']}, ω_r1 = {_rate_text(spec['omega_r1_dps'])}: median over the draws with "
            f"stored time series and the 5–95 % band. Medians over all draws: " + "; ".join(parts) + ".")


_CAPTIONS = {
    "error_distribution": _caption_distribution,
    "median_heatmap": _caption_heatmap,
    "best_k_probability": _caption_best_k,
    "theory_vs_simulation": _caption_theory,
    "rate_dependence": _caption_rate,
    "error_envelopes": _caption_envelopes,
}

_FIGURE_TITLES = {
    "error_distribution": "Distribution over draws per K",
    "median_heatmap": "Median over (K, ω_r1)",
    "best_k_probability": "Which K is best: bootstrap probabilities",
    "theory_vs_simulation": "Theory against simulation",
    "rate_dependence": "Same K, different ω_r1",
    "error_envelopes": "SINS, SRM and CRM error envelopes",
}


def figure_caption(spec: Mapping, runs: Mapping[str, pd.DataFrame], tables: Mapping[str, pd.DataFrame]) -> str:
    """Caption text of one planned figure, with the numbers it shows computed from the runs and tables."""
    try:
        return _CAPTIONS[spec["kind"]](spec, runs, tables)
    except (KeyError, ValueError, IndexError) as exc:  # a caption must never stop the report
        return f"{_FIGURE_TITLES.get(spec['kind'], spec['kind'])} (numbers unavailable: {exc})."


def figure_title(spec: Mapping) -> str:
    extra = f": {spec['imu_model']}" if "imu_model" in spec and spec["kind"] != "error_envelopes" else ""
    return _FIGURE_TITLES[spec["kind"]] + extra


# =============================================================================== verdict summaries

VERDICT_LEVELS = ("yes", "no", "equivalent", "undecided", "n/a")
_VERDICT_WORDS = {lv: lv for lv in VERDICT_LEVELS}


def verdict_counts(verdicts: pd.DataFrame) -> pd.DataFrame:
    """Counts of each verdict (VERDICT_LEVELS) per (claim, comparison, IMU model), in report order."""
    rows = []
    if verdicts.empty:
        return pd.DataFrame(columns=["claim", "claim_text", "comparison", "imu_model", *VERDICT_LEVELS, "total"])
    v = verdicts.assign(imu_model=_str_col(verdicts["imu_model"]))
    for (claim, comp, model), g in v.groupby(["claim", "comparison", "imu_model"], sort=False):
        counts = g["verdict"].astype(str).value_counts()
        rows.append({"claim": claim, "claim_text": g["claim_text"].iloc[0], "comparison": comp, "imu_model": model,
                     **{lv: int(counts.get(lv, 0)) for lv in VERDICT_LEVELS}, "total": int(len(g))})
    out = pd.DataFrame(rows)
    out["_c"] = out["claim"].map(_CLAIM_ORDER)
    out["_p"] = out["comparison"].map(_COMPARISON_ORDER)
    return out.sort_values(["_c", "_p", "imu_model"], kind="mergesort").drop(columns=["_c", "_p"]).reset_index(
        drop=True)


def _count_phrase(counts: Mapping[str, int], total: int) -> str:
    bits = [f"{_VERDICT_WORDS[lv]} in {counts[lv]}" for lv in VERDICT_LEVELS if counts.get(lv)]
    return ", ".join(bits) + f" of {total}"


_SUMMARY = {
    "k2_or_k3_best": ("Of {n} groups, the best K (smallest mean) is 2 or 3 in {yes} and is not in {no}; in "
                      "{equivalent} K = 2 or 3 and another K are within the margin of each other; {undecided} "
                      "remain undecided."),
    "k_in_pm1_worse": ("Of {n} groups, every tested K in [−1, 1] is worse than the best K outside it in {yes}; in "
                       "{no} the best K lies in [−1, 1]; in {equivalent} the best inside and outside are within the "
                       "margin; {undecided} remain undecided."),
    "rate_above_20dps_hardly_matters": ("Of {n} groups, the means at every rate ≥ 20 deg/s are within the margin "
                                        "of each other in {yes}, differ by more than it in {no}; {undecided} "
                                        "remain undecided."),
}


def _answer(verdicts: pd.Series) -> str:
    """Overall word for a claim from its group verdicts (n/a ignored).

    A verdict level when every judged group has it; 'mostly <level>' when more than
    half do; 'depends on the group' otherwise (each group's own verdict is decided:
    the claim holds for some settings and not for others); 'not judged' without any
    judged group.
    """
    judged = verdicts[verdicts != "n/a"]
    if judged.empty:
        return "not judged"
    for level in VERDICT_LEVELS[:-1]:
        if (judged == level).all():
            return level
    for level in VERDICT_LEVELS[:-1]:
        if float((judged == level).mean()) > 0.5:
            return f"mostly {level}"
    return "depends on the group"


def answer_class(answer: str) -> str:
    """CSS class of an answer word ('v-yes', 'v-no', 'v-equivalent', 'v-undecided', 'v-na')."""
    word = answer.split()[-1]
    return {"yes": "v-yes", "no": "v-no", "equivalent": "v-equivalent", "undecided": "v-undecided",
            "group": "v-mixed"}.get(word, "v-na")


def claim_statements(verdicts: pd.DataFrame, measure: str = MAIN_MEASURE) -> list[dict]:
    """Plain-language answers per claim, computed from the verdicts.

    Returns [{'claim', 'claim_text', 'answer', 'answer_class', 'summary', 'sentences'}]:
    'answer' is the overall word on the main measure over the judged groups
    (:func:`_answer`); 'summary' counts the verdicts and says how sure they are; 'sentences' give the
    counts and the best K per comparison and IMU model, and the measures where the
    answer was 'no'.
    """
    out = []
    if verdicts.empty:
        return out
    desc = stats.PRIMARY_MEASURES[measure].description if measure in stats.PRIMARY_MEASURES else measure
    for claim, text in stats.CLAIMS.items():
        v = verdicts.loc[verdicts["claim"] == claim]
        if v.empty:
            continue
        main = v.loc[_is(v["measure"], measure)]
        verdict = main["verdict"].astype(str)
        judged = verdict[verdict != "n/a"]
        counts = {lv: int((judged == lv).sum()) for lv in VERDICT_LEVELS}
        summary = (_SUMMARY[claim].format(n=len(judged), **counts) if len(judged)
                   else "No group could be judged on this measure.")
        if len(judged):
            alphas = main.loc[verdict != "n/a", "alpha"].astype(float).dropna()
            specs = sorted(set(main.loc[verdict != "n/a", "delta_spec"].astype(str)) - {""})
            procs = sorted(set(main.loc[verdict != "n/a", "procedure"].astype(str)) - {""})
            if len(alphas):
                summary += (f" Each decided verdict holds with probability ≥ {100 * (1 - alphas.max()):g} % "
                            f"({'; '.join(procs)}; margin δ: {'; '.join(specs)}).")
            need = pd.to_numeric(main.loc[verdict == "undecided", "draws_needed"], errors="coerce").dropna()
            if len(need):
                summary += f" The undecided groups would need up to {int(need.max())} draws each to be decided."
        if int((verdict == "n/a").sum()):
            summary += f" {int((verdict == 'n/a').sum())} group(s) could not be judged (n/a)."
        sentences = []
        for (comp, model), g in main.groupby([main["comparison"], _str_col(main["imu_model"])], sort=False):
            reasons = g["reason"].astype(str)
            if len(g) and reasons.str.startswith("noise arm").all():
                sentences.append(f"{comp}, {model}: " + "; ".join(
                    f"{r.trajectory}: {r.reason.split(': ', 1)[1].split('; ')[0]}" for r in g.itertuples()))
                continue
            gc = g["verdict"].astype(str).value_counts()
            s = f"{comp}, {model}: {_count_phrase(gc, len(g))} groups"
            if claim != "rate_above_20dps_hardly_matters":
                best = g.loc[g["verdict"] != "n/a", "best_K"].dropna().astype(float)
                if len(best):
                    freq = best.value_counts()
                    s += "; best K: " + ", ".join(f"{k_text(k)} ({n}×)" for k, n in freq.items())
            else:
                s += "; " + ", ".join(f"K = {_short(r.K)} on {r.trajectory}: {r.verdict}" for r in g.itertuples()
                                      if math.isfinite(float(r.K)))
            sentences.append(s)
        all_counts = v["verdict"].astype(str).value_counts()
        tail = f"All {len(v)} tests (every measure): {_count_phrase(all_counts, len(v))}"
        no = v.loc[v["verdict"] == "no"]
        if len(no):
            per = no["measure"].astype(str).value_counts()
            tail += "; 'no' for " + ", ".join(f"{MEASURE_SHORT.get(m, m)} ({n})" for m, n in per.items())
        sentences.append(tail + ".")
        answer = _answer(verdict)
        out.append({"claim": claim, "claim_text": text, "answer": answer, "answer_class": answer_class(answer),
                    "summary": summary,
                    "measure": desc, "sentences": sentences})
    return out


# =============================================================================== set-up


def package_versions(names: Sequence[str] = ("crmsim", "numpy", "numba", "scipy", "pandas", "pyarrow",
                                             "matplotlib", "seaborn", "snakemake", "jinja2", "weasyprint")) -> dict:
    """Installed versions of the packages behind the numbers (importlib.metadata; 'not installed' if absent).

    crmsim's own is ``crmsim.__version__``: an editable install's metadata keeps the version it was
    installed with.
    """
    from importlib import metadata

    from . import __version__

    out = {}
    for n in names:
        if n == "crmsim":
            out[n] = __version__
            continue
        try:
            out[n] = metadata.version(n)
        except metadata.PackageNotFoundError:
            out[n] = "not installed"
    return out


def study_setup(runs: Mapping[str, pd.DataFrame], config: Mapping) -> list[dict]:
    """Per study: description, trajectories, IMU models, draws, run counts (total, ok, diverged), config digests."""
    out = []
    for name, r in runs.items():
        st = config.get("studies", {}).get(name, {})
        status = _str_col(r["status"])
        digests = sorted(set(_str_col(r["config_digest"]))) if "config_digest" in r.columns else []
        per_model = []
        if "config_digest" in r.columns:
            for m, g in r.groupby(_str_col(r["imu_model"]), sort=True):
                per_model.append(f"{m}: {', '.join(sorted(set(_str_col(g['config_digest']))))}")
        versions = sorted(set(_str_col(r["crmsim_version"]))) if "crmsim_version" in r.columns else []
        schemes = []
        for (sch, w1, k), g in r.groupby([_str_col(r["scheme"]), r["omega_r1_dps"].astype(float),
                                          r["K"].astype(float).fillna(np.nan)], sort=True, dropna=False):
            schemes.append((sch, w1, k))
        out.append({
            "study": name, "description": st.get("description", ""),
            "trajectories": ", ".join(sorted(set(_str_col(r["trajectory"])))),
            "imu_models": ", ".join(sorted(set(_str_col(r["imu_model"])))),
            "draws": int(r["draw"].nunique()) if len(r) else 0,
            "n_settings": len(schemes),
            "n_runs": int(len(r)), "n_ok": int((status == "ok").sum()), "n_diverged": int((status != "ok").sum()),
            "config_digests": "; ".join(per_model) if per_model else ", ".join(digests),
            "crmsim_versions": ", ".join(versions),
        })
    return out


def diverged_runs(runs: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """Diverged runs (status not 'ok') counted per study, trajectory, IMU model, scheme, omega_r1 (deg/s) and K."""
    rows = []
    for name, r in runs.items():
        bad = r.loc[~_is(r["status"], "ok")]
        if bad.empty:
            continue
        keys = pd.DataFrame({"trajectory": _str_col(bad["trajectory"]), "imu_model": _str_col(bad["imu_model"]),
                             "scheme": _str_col(bad["scheme"]), "omega_r1_dps": bad["omega_r1_dps"].astype(float),
                             "K": bad["K"].astype(float), "status": _str_col(bad["status"])})
        for key, g in keys.groupby(list(keys.columns), sort=True, dropna=False):
            rows.append({"study": name, **dict(zip(keys.columns, key)), "n_runs": int(len(g))})
    return pd.DataFrame(rows, columns=["study", "trajectory", "imu_model", "scheme", "omega_r1_dps", "K", "status",
                                       "n_runs"])


# =============================================================================== HTML


#: Resolution of the figure PNGs (crmsim.plots.save_figure's default, dots per inch).
FIGURE_DPI = 150
#: Figures wider than this (in) are marked 'wide' (CSS class).
WIDE_FIGURE_IN = 9.0
#: Text width (in) of the report's landscape A4 pages (figures section): 297 mm - 2 x 12 mm margins.
LANDSCAPE_TEXT_WIDTH_IN = 10.75

TEMPLATE_DIR = Path(__file__).parent / "templates"
TEMPLATE = "report.html.j2"
CSS_FILE = "report.css"


def png_data_uri(path) -> str:
    """A PNG file as a 'data:image/png;base64,...' URI (for self-contained HTML)."""
    data = Path(path).read_bytes()
    if not data.startswith(b"\x89PNG"):
        raise ValueError(f"{path}: not a PNG file")
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def _png_size(path) -> tuple[int, int]:
    data = Path(path).read_bytes()[:24]
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def _fmt_cell(x) -> str:
    """A value as data-attribute text: '' for NaN, floats exactly (17 significant digits), else str."""
    if isinstance(x, (float, np.floating)):
        return "" if not math.isfinite(float(x)) else format(float(x), ".17g")
    return str(x)


def _short(x) -> str:
    """K or a rate for display: 3 significant digits ('0.333', '2', '-4')."""
    return f"{float(x):.3g}"


def verdict_rows(verdicts: pd.DataFrame) -> list[dict]:
    """Rows of the HTML verdict table: raw values (data attributes) and display texts."""
    rows = []
    for r in verdicts.to_dict("records"):
        scope = [str(r["study"]), str(r["trajectory"])]
        if math.isfinite(float(r["omega_r1_dps"])):
            scope.append(f"ω_r1 = {_short(r['omega_r1_dps'])} deg/s")
        scope.append(str(r["imu_model"]))
        if math.isfinite(float(r["K"])):
            scope.append(f"K = {_short(r['K'])}")
        if r["claim"] == "rate_above_20dps_hardly_matters":
            best = f"lowest median {num(r['best_median'])} {r['unit']}" if math.isfinite(
                float(r["best_median"])) else ""
        else:
            best = (f"K = {_short(r['best_K'])}: {num(r['best_median'])} {r['unit']}"
                    if math.isfinite(float(r["best_K"])) else "")
        rows.append({
            "data": {c: _fmt_cell(r[c]) for c in ("study", "comparison", "trajectory", "omega_r1_dps", "imu_model",
                                                  "K", "measure", "claim", "verdict")},
            "scope": " · ".join(scope), "comparison": r["comparison"],
            "measure": stats.PRIMARY_MEASURES[r["measure"]].description if r["measure"] in stats.PRIMARY_MEASURES
            else str(r["measure"]),
            "claim_text": r["claim_text"], "verdict": r["verdict"], "best": best,
            "friedman_p": p_text(r["friedman_p"]), "reason": r["reason"],
        })
    return rows


#: Short column headings of the measures in the verdict matrix.
MEASURE_SHORT = {
    "horizontal_position_final": "horizontal position, final (m)",
    "vertical_position_final_abs": "|vertical position|, final (m)",
    "roll_max_abs": "max |roll| (deg)",
    "pitch_max_abs": "max |pitch| (deg)",
    "yaw_max_abs": "max |yaw| (deg)",
    "velocity_final": "|velocity|, final (m/s)",
}


def verdict_matrix(verdicts: pd.DataFrame) -> list[dict]:
    """The verdicts as one compact table per claim: rows = groups (study, trajectory, omega_r1, IMU model, K),
    columns = measures, cells = verdict and the best K (K claims) or the Friedman p (rate claim).

    Every verdict row appears in exactly one cell.  Returns [{'claim', 'claim_text',
    'measures': [(name, heading)], 'rows': [{'scope', 'cells': {measure: cell}}]}].
    """
    out = []
    rows = verdict_rows(verdicts)
    records = verdicts.to_dict("records")
    for claim, text in stats.CLAIMS.items():
        idx = [i for i, r in enumerate(records) if r["claim"] == claim]
        if not idx:
            continue
        measures = [m for m in stats.PRIMARY_MEASURES if any(records[i]["measure"] == m for i in idx)]
        measures += sorted({records[i]["measure"] for i in idx} - set(measures))
        groups: dict[tuple, dict] = {}
        for i in idx:
            r, shown = records[i], rows[i]
            key = tuple(shown["data"][c] for c in ("study", "comparison", "trajectory", "omega_r1_dps", "imu_model", "K"))
            g = groups.setdefault(key, {"scope": shown["scope"], "cells": {}})
            if claim == "rate_above_20dps_hardly_matters":
                detail = f"Friedman p {p_text(r['friedman_p'])}"
            else:
                detail = f"best K = {_short(r['best_K'])}" if math.isfinite(float(r["best_K"])) else ""
            g["cells"][r["measure"]] = {"verdict": r["verdict"], "detail": detail, "data": shown["data"]}
        out.append({"claim": claim, "claim_text": text,
                    "measures": [(m, MEASURE_SHORT.get(m, m)) for m in measures], "rows": list(groups.values())})
    return out


def table7_rows(table7: pd.DataFrame) -> list[dict]:
    """Rows of the side-by-side Table 7 (paper SRM/CRM against our medians and 5–95 % ranges)."""
    out = []
    if table7.empty:
        return out
    for q, (label, unit, col, _, _) in PAPER_TABLE7.items():
        g = table7.loc[table7["quantity"] == q]
        row = {"quantity": q, "label": label, "unit": unit, "cells": {}}
        for scheme_label in TABLE7_SCHEMES:
            s = g.loc[g["scheme_label"] == scheme_label]
            if s.empty:
                continue
            s = s.iloc[0]
            row["cells"][scheme_label] = {
                "paper": f"{float(s['paper']):g}" if math.isfinite(float(s["paper"])) else "—",
                "median": num(s["median"]), "range": f"{num(s['p05'])} to {num(s['p95'])}",
                "median_abs": num(s["median_abs"]), "n_ok": int(s["n_ok"]),
            }
        out.append(row)
    return out


def table7_ratios(table7: pd.DataFrame) -> list[dict]:
    """|SRM| / |CRM 60/120| per Table 7 quantity: the paper's and ours (ratio of the medians of |maximum|)."""
    out = []
    if table7.empty:
        return out
    for q, (label, unit, *_rest) in PAPER_TABLE7.items():
        g = table7.loc[table7["quantity"] == q].set_index("scheme_label")
        if not {"SRM", "CRM 60/120"} <= set(g.index):
            continue
        srm, crm = g.loc["SRM"], g.loc["CRM 60/120"]
        paper = abs(float(srm["paper"])) / abs(float(crm["paper"])) if float(crm["paper"]) != 0 else float("nan")
        ours = float(srm["median_abs"]) / float(crm["median_abs"]) if float(crm["median_abs"]) > 0 else float("nan")
        out.append({"quantity": q, "label": label, "paper": num(paper, 2), "ours": num(ours, 2)})
    return out


def listed_imu_model(config: Mapping) -> str | None:
    """The config's model of the IMU the paper lists: Table 1, every term, constants drawn."""
    for name, m in (config.get("imu_models") or {}).items():
        if m.get("spec") == "paper_table1" and not m.get("terms") and m.get("distribution") == "normal":
            return name
    return None


def table7_model_view(t7m: pd.DataFrame, config: Mapping) -> dict:
    """Template data of the Table 7 error-model comparison: one column per IMU model, nine rows of three lines
    (SRM, CRM, gain |SRM|/|CRM| with its 95 % interval), the distances and the finding."""
    if t7m.empty:
        return {"models": [], "rows": [], "distances": [], "finding": ""}
    models = list(dict.fromkeys(t7m["imu_model"].astype(str)))
    rows = []
    for q, (label, unit, *_rest) in PAPER_TABLE7.items():
        g = t7m.loc[t7m["quantity"] == q].set_index(t7m.loc[t7m["quantity"] == q, "imu_model"].astype(str))
        if g.empty:
            continue
        first = g.iloc[0]

        def gain(r):
            if not math.isfinite(float(r["gain"])):
                return "—"
            ci = "" if r["gain_low"] == r["gain_high"] else f" [{num(r['gain_low'], 2)}, {num(r['gain_high'], 2)}]"
            return f"{num(r['gain'], 2)}{ci}"
        rows.append({"quantity": q, "label": label, "unit": unit, "lines": [
            {"what": "SRM", "paper": f"{first['paper_srm']:g}", "cells": [num(g.loc[m, "srm"]) for m in models]},
            {"what": "CRM 60/120", "paper": f"{first['paper_crm']:g}", "cells": [num(g.loc[m, "crm"]) for m in models]},
            {"what": "|SRM| / |CRM|", "paper": num(first["paper_gain"], 2), "cells": [gain(g.loc[m]) for m in models]},
        ]})
    dist = _table7.model_distances(t7m)
    return {"models": models, "rows": rows,
            "distances": [{"imu_model": r.imu_model, "distance": num(r.distance, 2), "srm": num(r.distance_srm, 2),
                           "crm": num(r.distance_crm, 2), "n_draws": int(r.n_draws)} for r in dist.itertuples()],
            "finding": _table7.finding(t7m, listed_imu_model(config))}


def _setup_value(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def _setup_config(config: Mapping) -> list[tuple[str, str]]:
    keys = (("seed", "study seed"), ("rate_hz", "IMU rate (Hz)"), ("earth", "Earth model (truth and navigation)"),
            ("spin", "spin mode"), ("error_rate_hz", "error evaluation rate (Hz)"),
            ("timeseries_rate_hz", "time-series rate (Hz)"), ("divergence_bound_m", "divergence bound (m)"))
    return [(label, _setup_value(config[k])) for k, label in keys if k in config]


def build_html(*, title: str, config: Mapping, runs: Mapping[str, pd.DataFrame], tables: Mapping[str, pd.DataFrame],
               figures: Sequence[Mapping], figure_files: Mapping[str, str | Path],
               versions: Mapping[str, str] | None = None, n_resamples: int = stats.MIN_RESAMPLES,
               alpha: float = stats.ALPHA) -> str:
    """The report as one self-contained HTML text.

    title: the report title; config: the validated config (set-up and method
    sections); runs: study -> runs DataFrame; tables: the statistics tables
    (:data:`STATS_TABLES`; missing ones count as empty); figures: the figure plan
    (:func:`figure_plan`); figure_files: stem -> PNG path (embedded as data URIs);
    versions: package -> version (default :func:`package_versions`).  Sections, in
    order: verdicts (the answer), study set-up, figures, Table 7, method.
    """
    import jinja2

    tables = {name: tables.get(name, pd.DataFrame()) for name in STATS_TABLES}
    verdicts = tables["verdicts"]
    if verdicts.empty:
        verdicts = pd.DataFrame(columns=["study", "comparison", "trajectory", "omega_r1_dps", "imu_model", "K",
                                         "measure", "unit", "claim", "claim_text", "verdict", "reason", "best_K",
                                         "best_median", "friedman_p"])
    figs = []
    for i, spec in enumerate(figures, start=1):
        path = figure_files[spec["stem"]]
        width, height = _png_size(path)
        width_in = width / FIGURE_DPI
        wide = width_in > WIDE_FIGURE_IN
        # figures sit on landscape pages, each at (at most) its own size: fonts keep their size unless the
        # figure is wider than the page
        pct = min(100.0, 100.0 * width_in / LANDSCAPE_TEXT_WIDTH_IN)
        figs.append({"number": i, "stem": spec["stem"], "kind": spec["kind"], "title": figure_title(spec),
                     "caption": figure_caption(spec, runs, tables), "src": png_data_uri(path),
                     "wide": wide, "width_pct": f"{pct:.0f}", "alt": f"{figure_title(spec)} ({spec['stem']})"})
    models = [{"name": m, "spec": str(d.get("spec")), "distribution": str(d.get("distribution", "spec's own"))}
              for m, d in config.get("imu_models", {}).items()]
    css = (TEMPLATE_DIR / CSS_FILE).read_text()
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)), autoescape=True,
                             undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    t7 = tables["table7"]
    t7_meta = {}
    if not t7.empty:
        t7_meta = {"trajectory": str(t7["trajectory"].iloc[0]), "imu_model": str(t7["imu_model"].iloc[0]),
                   "t_flight": {s: num(g["t_flight_s"].iloc[0]) for s, g in t7.groupby("scheme_label", sort=False)},
                   "n_ok": {s: int(g["n_ok"].iloc[0]) for s, g in t7.groupby("scheme_label", sort=False)}}
    tvs = tables["theory_vs_simulation"]
    context = {
        "title": title, "css": css,
        "claims": claim_statements(verdicts), "counts": verdict_counts(verdicts).to_dict("records"),
        "verdict_levels": VERDICT_LEVELS, "verdicts": verdict_rows(verdicts), "n_verdicts": int(len(verdicts)),
        "matrix": verdict_matrix(verdicts),
        "setup_config": _setup_config(config), "models": models, "studies": study_setup(runs, config),
        "versions": dict(versions) if versions is not None else package_versions(),
        "diverged": diverged_runs(runs).to_dict("records"),
        "figures": figs, "figures_dir": str(Path(next(iter(figure_files.values()))).parent) if figure_files else "",
        "table7": table7_rows(t7), "table7_ratios": table7_ratios(t7), "table7_schemes": [s for s in TABLE7_SCHEMES if s != "SINS"],
        "table7_meta": t7_meta, "table7_models": table7_model_view(tables["table7_models"], config),
        "n_resamples": int(n_resamples), "alpha": alpha,
        "main_measure": stats.PRIMARY_MEASURES[MAIN_MEASURE].description,
        "measures": [(m, v.description, v.unit) for m, v in stats.PRIMARY_MEASURES.items()],
        "theory_n": int(len(tvs)), "comparisons": COMPARISONS, "studies_roles": {
            "k": K_STUDY, "rate": RATE_STUDY, "paper": PAPER_STUDY},
    }
    return env.get_template(TEMPLATE).render(**context)


# =============================================================================== PDF


@contextlib.contextmanager
def _fixed_source_date(epoch: str = "0"):
    """SOURCE_DATE_EPOCH set while the PDF is written, unless the caller set it.

    WeasyPrint subsets the fonts with fontTools, which stamps each subset's 'head'
    table with the current time unless SOURCE_DATE_EPOCH is set: without it two
    renderings of the same HTML differ in those bytes.
    """
    old = os.environ.get("SOURCE_DATE_EPOCH")
    if old is None:
        os.environ["SOURCE_DATE_EPOCH"] = epoch
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("SOURCE_DATE_EPOCH", None)


def write_pdf(html_text: str, path) -> str:
    """Render the HTML to a PDF with WeasyPrint (offline; no external resources); returns the engine used.

    The same HTML gives the same PDF bytes (no creation date; font subsets stamped
    with SOURCE_DATE_EPOCH, see :func:`_fixed_source_date`).

    Falls back to :func:`write_pdf_fallback` (matplotlib PdfPages, figures and plain
    text) when WeasyPrint cannot be imported.  Written atomically.
    """
    path = Path(path)
    try:
        with warnings.catch_warnings():
            # an optional system library (HarfBuzz subsetting) missing: fontTools subsets instead
            warnings.filterwarnings("ignore", message="HarfBuzz-Subset", category=DeprecationWarning)
            import weasyprint
    except (ImportError, OSError):
        weasyprint = None

    def render(tmp):
        with _fixed_source_date():
            if weasyprint is None:
                write_pdf_fallback(html_text, tmp)
            else:
                weasyprint.HTML(string=html_text, base_url=str(path.parent)).write_pdf(str(tmp))

    atomic_write(path, render)
    return "matplotlib" if weasyprint is None else f"weasyprint {weasyprint.__version__}"


class _TextAndImages:
    """Minimal HTML reader for the PDF fallback: headings, paragraphs, captions and data-URI images in order."""

    def __init__(self, html_text: str):
        from html.parser import HTMLParser

        items: list[tuple[str, str]] = []
        skip = {"style", "script", "table"}

        class P(HTMLParser):
            def __init__(self):
                super().__init__()
                self.depth_skip = 0
                self.buf: list[str] = []
                self.kind = "p"

            def flush(self):
                text = " ".join("".join(self.buf).split())
                if text:
                    items.append((self.kind, text))
                self.buf = []

            def handle_starttag(self, tag, attrs):
                if tag in skip:
                    self.depth_skip += 1
                if tag in ("h1", "h2", "h3", "p", "li", "figcaption"):
                    self.flush()
                    self.kind = tag
                if tag == "img" and not self.depth_skip:
                    src = dict(attrs).get("src", "")
                    if src.startswith("data:image/png;base64,"):
                        self.flush()
                        items.append(("img", src))

            def handle_endtag(self, tag):
                if tag in skip:
                    self.depth_skip = max(0, self.depth_skip - 1)
                if tag in ("h1", "h2", "h3", "p", "li", "figcaption"):
                    self.flush()
                    self.kind = "p"

            def handle_data(self, data):
                if not self.depth_skip:
                    self.buf.append(data)

        parser = P()
        parser.feed(html_text)
        parser.flush()
        self.items = items


def write_pdf_fallback(html_text: str, path) -> None:
    """A plain PDF from the report HTML with matplotlib PdfPages: text pages and one page per figure (A4)."""
    import io
    import textwrap

    import matplotlib.image as mpimg
    from matplotlib.backends.backend_pdf import PdfPages
    from matplotlib.figure import Figure

    items = _TextAndImages(html_text).items
    a4 = (8.27, 11.69)
    with PdfPages(str(path), metadata={"CreationDate": None}) as pdf:
        fig, y = None, 0.0

        def new_page():
            f = Figure(figsize=a4)
            return f, 0.95

        fig, y = new_page()
        for kind, value in items:
            if kind == "img":
                pdf.savefig(fig)
                fig = Figure(figsize=a4)
                ax = fig.add_axes([0.06, 0.3, 0.88, 0.65])
                ax.imshow(mpimg.imread(io.BytesIO(base64.b64decode(value.split(",", 1)[1])), format="png"))
                ax.axis("off")
                y = 0.27
                continue
            size = {"h1": 14, "h2": 12, "h3": 10}.get(kind, 8)
            lines = textwrap.wrap(value, 110 if size == 8 else 80)
            for line in lines:
                if y < 0.05:
                    pdf.savefig(fig)
                    fig, y = new_page()
                fig.text(0.06, y, line, fontsize=size, family="DejaVu Sans", va="top",
                         weight="bold" if kind.startswith("h") else "normal")
                y -= 0.018 * size / 8
            y -= 0.008
        pdf.savefig(fig)


# =============================================================================== files


def read_tables(paths: Mapping[str, str | Path]) -> dict[str, pd.DataFrame]:
    """Statistics tables from Parquet files (name -> path); string columns as Python str."""
    out = {}
    for name, p in paths.items():
        df = pd.read_parquet(p)
        for c in df.columns:
            if isinstance(df[c].dtype, pd.CategoricalDtype) or pd.api.types.is_string_dtype(df[c]):
                df[c] = df[c].astype(object)
        out[name] = df
    return out


def write_report(html_path, pdf_path, **build_args) -> dict:
    """Build the HTML (:func:`build_html` arguments), write it and its PDF; returns {'html_bytes', 'pdf_engine'}."""
    text = build_html(**build_args)
    atomic_write_text(html_path, text)
    engine = write_pdf(text, pdf_path)
    return {"html_bytes": len(text.encode("utf-8")), "pdf_engine": engine}


def canonical_json(value) -> str:
    """JSON text with sorted keys (rule params that do not depend on YAML key order)."""
    return json.dumps(value, sort_keys=True)


# =============================================================================== workflow wiring


class AnalysisFiles:
    """File names and rule parameters of the analysis rules (workflow/rules/analysis.smk).

    Built once when the DAG is built from the validated config, the studies' plans
    (study -> run table) and the report folder.  Methods that take ``wildcards``
    are the rules' named input/params functions; every params value is canonical
    JSON, so YAML key order never triggers a rerun, and each rule gets only what it
    uses.
    """

    def __init__(self, config: Mapping, plans: Mapping[str, pd.DataFrame], report_dir: str, *,
                 stats_dir: str = "results/stats", n_resamples: int = stats.MIN_RESAMPLES,
                 alpha: float = stats.ALPHA, min_rate_dps: float = 20.0):
        self.config = config
        self.plans = plans
        self.report_dir = str(report_dir)
        self.stats_dir = str(stats_dir)
        self.n_resamples = int(n_resamples)
        self.alpha = float(alpha)
        self.min_rate_dps = float(min_rate_dps)
        #: the studies that answer the report's questions, in role order
        self.studies = [s for s in (K_STUDY, RATE_STUDY, PAPER_STUDY, TABLE7_STUDY) if s in plans]
        #: the figures (they depend on the plans only)
        self.figures = figure_plan({s: plans[s] for s in self.studies})

    # ---------------------------------------------------------------- files
    def stats_file(self, name: str) -> str:
        return f"{self.stats_dir}/{name}.parquet"

    def stats_outputs(self) -> dict:
        return {n: self.stats_file(n) for n in STATS_TABLES}

    def figure_files(self, kind: str | None, ext: str) -> list[str]:
        """Figure files of one kind (all kinds when kind is None) under the report folder."""
        return [f"{self.report_dir}/figures/{stem}.{ext}" for stem in figure_stems(self.figures, kind)]

    def report_files(self) -> dict:
        return {"html": f"{self.report_dir}/report.html", "pdf": f"{self.report_dir}/report.pdf"}

    def _runs(self, prefix: str = "") -> dict:
        return {f"{prefix}{s}": f"results/{s}/runs.parquet" for s in self.studies}

    # ---------------------------------------------------------------- input functions
    def stats_inputs(self, wildcards) -> dict:
        return self._runs()

    def figures_inputs(self, wildcards) -> dict:
        files = {**self._runs("runs_"), "bootstrap": self.stats_file("bootstrap"),
                 "theory": self.stats_file("theory_vs_simulation")}
        if PAPER_STUDY in self.studies:
            files["timeseries"] = f"results/{PAPER_STUDY}/timeseries.parquet"
        return files

    def report_inputs(self, wildcards) -> dict:
        files = self._runs("runs_")
        files.update({f"stats_{n}": self.stats_file(n) for n in STATS_TABLES})
        files.update({f"figure_{f['stem']}": f"{self.report_dir}/figures/{f['stem']}.png" for f in self.figures})
        return files

    def targets(self, wildcards) -> list[str]:
        """The report files, or nothing when the config has none of the report's studies."""
        return list(self.report_files().values()) if self.studies else []

    # ---------------------------------------------------------------- params functions
    def stats_params(self, wildcards) -> str:
        """What the statistics depend on: IMU models (theory), the paper study's rate pairs, test settings."""
        used = sorted({m for s in self.studies for m in _str_col(self.plans[s]["imu_model"])})
        return canonical_json({
            "config": {"imu_models": {m: self.config["imu_models"][m] for m in used},
                       "studies": {s: self.config["studies"][s] for s in self.studies
                                   if s in (PAPER_STUDY, TABLE7_STUDY)},
                       "verdicts": self.config.get("verdicts") or {},
                       "max_draws": {s: int((self.config["studies"][s].get("sequential") or {}).get(
                                         "max_draws", self.config["studies"][s]["draws"])) for s in self.studies
                                     if "draws" in self.config["studies"][s]},
                       "looks": {s: {"block": int(seq["block"]), "max_draws": int(seq["max_draws"]),
                                     "growth": float(seq.get("growth", 1.0))}
                                 for s in self.studies if (seq := self.config["studies"][s].get("sequential"))}},
            "seed": int(self.config["seed"]), "alpha": self.alpha, "n_resamples": self.n_resamples,
            "min_rate_dps": self.min_rate_dps,
        })

    def figures_params(self, wildcards) -> str:
        return canonical_json({"figures": self.figures, "seed": int(self.config["seed"]),
                               "n_resamples": self.n_resamples})

    def report_params(self, wildcards) -> str:
        keys = ("seed", "rate_hz", "earth", "spin", "error_rate_hz", "timeseries_rate_hz", "divergence_bound_m",
                "imu_models")
        cfg = {k: self.config[k] for k in keys if k in self.config}
        cfg["studies"] = {s: self.config["studies"][s] for s in self.studies}
        return canonical_json({
            "title": self.config.get("report", {}).get("title", "crmsim report"), "config": cfg,
            "figures": self.figures, "n_resamples": self.n_resamples, "alpha": self.alpha,
        })
