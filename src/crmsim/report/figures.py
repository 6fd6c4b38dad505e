"""The report's figures, one registry entry per kind (:data:`FIGURES`): which figures a study set
gets (:func:`figure_plan`), drawing them (:func:`make_figure`, :func:`write_figures`), their titles
and numeric captions (:func:`figure_title`, :func:`figure_caption`) and how Snakemake's ``--report``
files them (:meth:`crmsim.report.AnalysisFiles.figure_outputs`).

A figure kind is one :class:`FigureKind` record, registered in report order next to its planning,
drawing and caption functions.  The plan depends only on the studies' plans, so the workflow knows
every figure file when it builds the DAG.  The plot functions live in :mod:`crmsim.plots`; they are
imported from their modules when a figure is drawn (building the DAG never imports matplotlib).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from .. import stats
from .analysis import stationary_runs
from .captions import CaptionError, _boot_group, _final_time_text
from .formatting import _rate_text, ci_text, k_text, num, p_text
from .roles import (K_STUDY, MAIN_MEASURE, PAPER_RATE_DPS, PAPER_STUDY, RATE_STUDY, _bootstrap_rows,
                    _close, _is, _str_col)


@dataclass(frozen=True)
class FigureData:
    """What the drawing functions read: runs (study -> runs DataFrame), the paper study's error time
    series, the statistics tables 'bootstrap' and 'theory_vs_simulation', and the bootstrap settings
    (the same seed as the statistics, so rate bands match the bootstrap table)."""

    runs: Mapping[str, pd.DataFrame]
    timeseries: pd.DataFrame | None = None
    bootstrap: pd.DataFrame | None = None
    theory: pd.DataFrame | None = None
    n_resamples: int = stats.MIN_RESAMPLES
    seed: int = 0


@dataclass(frozen=True)
class FigureKind:
    """One figure kind: everything the report and the workflow need to know about it.

    name: the kind (figure stems start with it); title: the report's figure title (': <IMU model>' is
    appended when ``model_in_title`` and the spec names one); plan: study plans (study -> run table)
    -> list of specs (JSON-able dicts with 'stem' and what ``draw`` and ``caption`` read; 'kind' is
    added), from the plans only; draw: (spec, :class:`FigureData`) -> matplotlib Figure; caption:
    (spec, runs, tables) -> the report's caption with the numbers the figure shows; category,
    subcategory and report_caption (reStructuredText): how Snakemake's ``--report`` files the PNGs.
    """

    name: str
    title: str
    plan: Callable[[Mapping[str, pd.DataFrame]], list[dict]]
    draw: Callable[[Mapping, FigureData], object]
    caption: Callable[[Mapping, Mapping[str, pd.DataFrame], Mapping[str, pd.DataFrame]], str]
    subcategory: str
    report_caption: str
    category: str = "Figures"
    model_in_title: bool = True


#: Figure kinds by name, in report order (the order of registration).
FIGURES: dict[str, FigureKind] = {}


def register(kind: FigureKind) -> FigureKind:
    """Add a figure kind to :data:`FIGURES` (after the ones registered before it)."""
    if kind.name in FIGURES:
        raise ValueError(f"figure kind {kind.name!r} registered twice")
    FIGURES[kind.name] = kind
    return kind


def _measure(spec: Mapping) -> str:
    return spec.get("measure", MAIN_MEASURE)


def _main_rate(rates: Iterable[float]) -> float | None:
    rates = sorted(set(float(r) for r in rates if float(r) != 0.0))
    if not rates:
        return None
    return PAPER_RATE_DPS if any(math.isclose(r, PAPER_RATE_DPS) for r in rates) else rates[-1]


def _models(plan: pd.DataFrame) -> list[str]:
    return sorted(set(_str_col(plan["imu_model"])))


def _k_study_models(plans: Mapping[str, pd.DataFrame]) -> list[tuple[str, float]]:
    """(IMU model, omega_r1) of the K study's per-model figures: 60 deg/s when simulated, else its fastest rate."""
    if K_STUDY not in plans:
        return []
    # one row per (model, rate) first: the DAG build calls this on plans of up to 10**6 rows
    comp = stats.comparison_rows(plans[K_STUDY][["scheme", "imu_model", "omega_r1_dps"]]).drop_duplicates()
    out = []
    for m in _models(comp):
        rate = _main_rate(comp.loc[_is(comp["imu_model"], m), "omega_r1_dps"])
        if rate is not None:
            out.append((m, rate))
    return out


# ---------------------------------------------------------------- error_distribution
def _plan_distribution(plans):
    return [{"study": K_STUDY, "imu_model": m, "measure": MAIN_MEASURE, "stem": f"error_distribution_{m}",
             "omega_r1_dps": rate} for m, rate in _k_study_models(plans)]


def _draw_distribution(spec, data):
    from ..plots.k_study import plot_error_distribution

    return plot_error_distribution(data.runs[spec["study"]], _measure(spec), spec["imu_model"], spec["omega_r1_dps"])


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


register(FigureKind(
    "error_distribution", "Distribution over draws per K", _plan_distribution, _draw_distribution,
    _caption_distribution, subcategory="K sweep", report_caption="""\
Final horizontal position error per K at a fixed platform-A rate ω_r1 (60 deg/s when simulated),
one panel per trajectory and one figure per IMU model (the file name ends with the model).
Boxes span the quartiles with the median marked, whiskers reach the 5th and 95th percentiles,
dots are the individual IMU draws; the dashed line is the SINS median. K = ω_r2/ω_r1, K = 0 is SRM.
Units: m. The report's caption (reports/…/report.html) quotes the medians with bootstrap intervals.
"""))


# ---------------------------------------------------------------- median_heatmap
def _plan_heatmap(plans):
    return [{"study": K_STUDY, "imu_model": m, "measure": MAIN_MEASURE, "stem": f"median_heatmap_{m}"}
            for m, _rate in _k_study_models(plans)]


def _draw_heatmap(spec, data):
    from ..plots.k_study import plot_median_heatmap

    return plot_median_heatmap(data.runs[spec["study"]], _measure(spec), spec["imu_model"])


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


register(FigureKind(
    "median_heatmap", "Median over (K, ω_r1)", _plan_heatmap, _draw_heatmap, _caption_heatmap,
    subcategory="K sweep", report_caption="""\
Median final horizontal position error (m) over the IMU draws for every simulated pair
(K, ω_r1), one panel per trajectory, one figure per IMU model. Empty cells were not simulated;
the colour scale is logarithmic when the medians span more than a factor of 30.
"""))


# ---------------------------------------------------------------- best_k_probability
def _plan_best_k(plans):
    return [{"study": K_STUDY, "imu_model": m, "measure": MAIN_MEASURE, "stem": f"best_k_probability_{m}",
             "omega_r1_dps": rate} for m, rate in _k_study_models(plans)]


def _draw_best_k(spec, data):
    from ..plots.k_study import plot_best_k_probability

    b = _bootstrap_rows(data.bootstrap, spec["study"], "K")
    return plot_best_k_probability(b, _measure(spec), spec["imu_model"], spec["omega_r1_dps"])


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


register(FigureKind(
    "best_k_probability", "Which K is best: bootstrap probabilities", _plan_best_k, _draw_best_k, _caption_best_k,
    subcategory="K sweep", report_caption="""\
Probability (0–1) that each K has the lowest median final horizontal position error, from
2000 paired bootstrap resamples of the IMU draws (the same resample for every K), at a fixed
ω_r1, one panel per trajectory and one figure per IMU model. The most probable K is dark and hatched.
"""))


# ---------------------------------------------------------------- theory_vs_simulation
def _plan_theory(plans):
    if K_STUDY not in plans or not len(stats.comparison_rows(stationary_runs(plans[K_STUDY]))):
        return []
    return [{"study": K_STUDY, "stem": "theory_vs_simulation", "trajectory": "stationary", "measure": MAIN_MEASURE}]


def _draw_theory(spec, data):
    from ..plots.theory_compare import plot_theory_vs_simulation

    measure, theory = _measure(spec), data.theory
    t = theory.loc[_is(theory["measure"], measure) & _is(theory["study"], spec["study"])]
    t = t.drop(columns=[c for c in ("study", "comparison", "theory_column") if c in t.columns])
    return plot_theory_vs_simulation(t, unit=stats.measure_unit(measure))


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


register(FigureKind(
    "theory_vs_simulation", "Theory against simulation", _plan_theory, _draw_theory, _caption_theory,
    subcategory="Theory", report_caption="""\
First-order closed-form theory (expected final horizontal position error over IMU draws, m)
against the simulated median with its 95 % bootstrap interval, across K, for the stationary
trajectory only: the closed forms assume a stationary carrier (roll axis North, Earth rate off).
Panel titles give the Spearman rank correlation between theory and simulation.
"""))


# ---------------------------------------------------------------- rate_dependence
def _plan_rate(plans):
    if RATE_STUDY not in plans:
        return []
    comp = stats.comparison_rows(plans[RATE_STUDY])
    figs = []
    for m in _models(comp):
        g = comp.loc[_is(comp["imu_model"], m)]
        ks = [k for k, gk in g.groupby(g["K"].astype(float)) if gk["omega_r1_dps"].nunique() >= 2]
        if ks:
            figs.append({"study": RATE_STUDY, "stem": f"rate_dependence_{m}", "imu_model": m, "K": float(ks[0]),
                         "measure": MAIN_MEASURE})
    return figs


def _draw_rate(spec, data):
    from ..plots.k_study import plot_rate_dependence

    return plot_rate_dependence(data.runs[spec["study"]], _measure(spec), spec["K"], spec["imu_model"],
                                n_resamples=data.n_resamples, seed=data.seed)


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


register(FigureKind(
    "rate_dependence", "Same K, different ω_r1", _plan_rate, _draw_rate, _caption_rate,
    subcategory="Same K", report_caption="""\
Same-K study: median final horizontal position error (m) against the platform-A rate ω_r1 (deg/s)
at fixed K, with 95 % paired-bootstrap bands; one figure per IMU model. The dotted line marks the
20 deg/s above which the paper says the rate hardly matters.
"""))


# ---------------------------------------------------------------- error_envelopes
def _plan_envelopes(plans):
    if PAPER_STUDY not in plans:
        return []
    p = plans[PAPER_STUDY]
    ts = p.loc[p["timeseries"].astype(bool)] if "timeseries" in p.columns else p.iloc[0:0]
    trajs = sorted(set(_str_col(ts["trajectory"])))
    crm = ts.loc[_is(ts["scheme"], "crm") & _close(ts["omega_r1_dps"], PAPER_RATE_DPS)
                 & _close(ts["K"].astype(float).fillna(-99), 2.0)]
    if not (trajs and len(crm)):
        return []
    traj = "ballistic" if "ballistic" in trajs else trajs[0]
    return [{"study": PAPER_STUDY, "stem": "error_envelopes", "trajectory": traj, "imu_model": _models(crm)[0],
             "omega_r1_dps": PAPER_RATE_DPS, "K": 2.0}]


def _draw_envelopes(spec, data):
    from ..plots.timeseries import plot_error_envelopes

    return plot_error_envelopes(data.runs[spec["study"]], data.timeseries, spec["trajectory"], spec["imu_model"],
                                omega_r1_dps=spec["omega_r1_dps"], K=spec["K"])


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


register(FigureKind(
    "error_envelopes", "SINS, SRM and CRM error envelopes", _plan_envelopes, _draw_envelopes, _caption_envelopes,
    subcategory="Paper schemes", report_caption="""\
Error time series of SINS, SRM and CRM (K = 2, ω_r1 = 60 deg/s, the paper's CRM 60/120) on the
ballistic trajectory: median over the draws with stored time series and the 5–95 % band, for the
roll error (deg), the velocity error norm (m/s) and the horizontal position error (m).
""", model_in_title=False))


# ---------------------------------------------------------------- the registry's users
#: Figure kinds in report order.
FIGURE_KINDS = tuple(FIGURES)


def figure_plan(plans: Mapping[str, pd.DataFrame]) -> list[dict]:
    """The figures of a study set: a list of JSON-able dicts (stem, kind, study and the selection).

    plans: study name -> run table (crmsim.pipeline.study_plan or the runs).  Each kind of
    :data:`FIGURES` plans its own figures: per IMU model of the K study at omega_r1 = 60 deg/s
    (else its fastest rate) the K distribution, the (K, omega_r1) heat map and the
    best-K probabilities; one theory-vs-simulation figure when the K study has
    stationary runs; per IMU model of the same-K study its rate dependence; one
    SINS/SRM/CRM envelope figure for the paper study's trajectory with time series
    (ballistic preferred).  Sorted by kind (report order) and stem; the list depends
    only on the plans (deterministic).
    """
    figs = [{**spec, "kind": kind.name} for kind in FIGURES.values() for spec in kind.plan(plans)]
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
    kind = spec["kind"]
    if kind not in FIGURES:
        raise ValueError(f"make_figure: unknown kind {kind!r}")
    data = FigureData(runs, timeseries=timeseries, bootstrap=bootstrap, theory=theory, n_resamples=n_resamples,
                      seed=seed)
    return FIGURES[kind].draw(spec, data)


def _draw_and_save(spec: Mapping, outdir, runs: Mapping[str, pd.DataFrame], data: Mapping) -> dict:
    """Build one planned figure, save it (PNG and PDF) and release it; its write_figures record."""
    import time

    from ..plots.output import close, save_figure

    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fig = make_figure(spec, runs, **data)
        files = save_figure(fig, Path(outdir) / spec["stem"])
        close(fig)
    return {"stem": spec["stem"], "files": [str(f) for f in files], "seconds": time.perf_counter() - t0,
            "warnings": [f"{w.category.__name__}: {w.message}" for w in caught]}


def write_figures(plan: Sequence[Mapping], outdir, runs: Mapping[str, pd.DataFrame], *, processes: int = 1,
                  **data) -> list[dict]:
    """Build and save every planned figure as ``<outdir>/<stem>.png`` and ``.pdf`` (crmsim.plots.save_figure).

    data: keyword arguments of :func:`make_figure` (timeseries, bootstrap, theory,
    n_resamples, seed).  Warnings raised while a figure is built or saved are
    recorded, not shown.  Returns one dict per figure, in plan order: stem, files,
    seconds (s of CPU-bound work, for the log only), warnings (list of
    'Category: message').

    processes > 1: the figures are drawn side by side in that many forked processes
    (crmsim.process.forked_map; each figure depends only on its spec and the data, so the
    files are the same bytes as drawn one after the other).  Rendering, above all the
    PDF's font subsetting, is most of a figure's time and runs on one core.
    """
    from ..process import forked_map

    plan = list(plan)
    return forked_map(lambda i: _draw_and_save(plan[i], outdir, runs, data), len(plan), processes)


def figure_caption(spec: Mapping, runs: Mapping[str, pd.DataFrame], tables: Mapping[str, pd.DataFrame]) -> str:
    """Caption text of one planned figure, with the numbers it shows computed from the runs and tables.

    Raises :class:`CaptionError` naming the figure (its stem and kind) when the kind has no caption
    writer or the writer fails; the writer's exception is chained as the cause.
    """
    kind = spec["kind"]
    name = f"figure {spec.get('stem', kind)!r} (kind {kind!r})"
    if kind not in FIGURES:
        raise CaptionError(f"{name}: no caption writer for this kind")
    try:
        return FIGURES[kind].caption(spec, runs, tables)
    except Exception as exc:
        # re-raised, not replaced by a stub caption: the report must not ship a figure without its numbers
        raise CaptionError(f"{name}: caption failed: {type(exc).__name__}: {exc}") from exc


def figure_title(spec: Mapping) -> str:
    kind = FIGURES[spec["kind"]]
    extra = f": {spec['imu_model']}" if "imu_model" in spec and kind.model_in_title else ""
    return kind.title + extra


def report_caption_file(kind: str, folder) -> str:
    """Write the kind's Snakemake ``--report`` caption (reStructuredText) to ``<folder>/<kind>.rst`` (only when
    its text changed) and return the file's absolute path (``report(..., caption=...)`` wants a file)."""
    path = Path(folder).absolute() / f"{kind}.rst"
    text = FIGURES[kind].report_caption
    if not path.is_file() or path.read_text(encoding="utf-8") != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
    return str(path)
