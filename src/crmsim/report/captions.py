"""Figure titles and captions: each caption states what its figure shows in numbers computed from the
statistics tables.

One writer per figure kind (:data:`_CAPTIONS`).  :func:`figure_caption` raises
:class:`CaptionError`, naming the figure, when its writer fails: a caption that silently lost
its numbers would let a broken report pass for a finished one.
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import pandas as pd

from .. import stats
from .formatting import _rate_text, ci_text, k_text, num, p_text
from .roles import _bootstrap_rows, _close, _is, _str_col


class CaptionError(RuntimeError):
    """A figure's caption could not be written; the message names the figure (stem and kind) and the cause."""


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
    """Caption text of one planned figure, with the numbers it shows computed from the runs and tables.

    Raises :class:`CaptionError` naming the figure (its stem and kind) when the kind has no caption
    writer or the writer fails; the writer's exception is chained as the cause.
    """
    kind = spec["kind"]
    name = f"figure {spec.get('stem', kind)!r} (kind {kind!r})"
    if kind not in _CAPTIONS:
        raise CaptionError(f"{name}: no caption writer for this kind")
    try:
        return _CAPTIONS[kind](spec, runs, tables)
    except Exception as exc:
        # re-raised, not replaced by a stub caption: the report must not ship a figure without its numbers
        raise CaptionError(f"{name}: caption failed: {type(exc).__name__}: {exc}") from exc


def figure_title(spec: Mapping) -> str:
    extra = f": {spec['imu_model']}" if "imu_model" in spec and spec["kind"] != "error_envelopes" else ""
    return _FIGURE_TITLES[spec["kind"]] + extra
