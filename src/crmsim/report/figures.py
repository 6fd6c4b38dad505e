"""The report's figures: which figures a study set gets (:func:`figure_plan`) and drawing them
(:func:`make_figure`, :func:`write_figures`).

The six figure kinds of :mod:`crmsim.plots`, one figure per IMU model where the kind needs a
single model.  The plan depends only on the studies' plans, so the workflow knows every figure
file when it builds the DAG.
"""
from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import pandas as pd

from .. import stats
from .analysis import stationary_runs
from .roles import (K_STUDY, MAIN_MEASURE, PAPER_RATE_DPS, PAPER_STUDY, RATE_STUDY, _bootstrap_rows,
                    _close, _is, _str_col)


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
    from .. import plots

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

    from .. import plots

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
