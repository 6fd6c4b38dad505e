"""Report of the studies beyond the paper: reversing schemes and the error budget.

A study with a ``budget`` block (config/budget.yaml) gets both budget methods per
trajectory and K, their comparison and stacked-bar figures; a study with
``crm_reversing`` schemes (config/reversal.yaml) gets continuous-vs-reversing
tables of the roll-axis error and the theory's verdict on which secular terms a
reversal removes.  HTML is self-contained (PNG data URIs); the PDF is rendered
from the same HTML (crmsim.report.write_pdf).  No wall-clock time is written.
"""
from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np
import pandas as pd

from . import budget, plots, theory, units
from .fileio import atomic_write_text
from .report import package_versions, png_data_uri, write_pdf

CSS = """
body{font-family:"DejaVu Sans",sans-serif;font-size:10pt;margin:0 auto;max-width:60em}
h1{font-size:16pt} h2{font-size:13pt;border-bottom:1px solid #999} h3{font-size:11pt}
table{border-collapse:collapse;margin:0.5em 0;font-size:8.5pt} td,th{border:1px solid #aaa;padding:2px 5px;text-align:right}
th{background:#eee} td.l,th.l{text-align:left}
img{max-width:100%;height:auto} figure{page-break-inside:avoid;margin:0.8em 0} figcaption{font-size:9pt}
@page{size:A4;margin:15mm}
"""


def html_table(df: pd.DataFrame, cols, fmt=None, left=()) -> str:
    fmt = fmt or {}
    head = "".join(f"<th class='{'l' if c in left else ''}'>{html.escape(str(c))}</th>" for c in cols)
    body = []
    for _, r in df.iterrows():
        cells = []
        for c in cols:
            v = r[c]
            s = fmt[c](v) if c in fmt else (f"{v:.4g}" if isinstance(v, (float, np.floating)) else str(v))
            cells.append(f"<td class='{'l' if c in left else ''}'>{html.escape(s)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def budget_tables(runs: pd.DataFrame, roles: dict, n_boot: int = 300) -> dict:
    """One-at-a-time shares, regression shares and their comparison for a budget study's runs."""
    total, terms = budget.select_runs(runs, roles)
    oat = budget.one_at_a_time(total, terms, n_boot=n_boot)
    reg = budget.regression(total, n_boot=min(n_boot, 200))
    return {"one_at_a_time": oat, "regression": reg, "compare": budget.compare(oat, reg)}


def reversal_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Median and 5-95 % of |roll| max and horizontal error per (trajectory, IMU model, K, omega_r1, scheme)."""
    df = runs[runs.status.astype(str) == "ok"].copy()
    for c in ("trajectory", "imu_model", "scheme"):
        df[c] = df[c].astype(str)
    df["roll_abs_deg"] = df["roll_maxabs_deg"].abs()
    rows = []
    for key, g in df.groupby(["trajectory", "imu_model", "K", "omega_r1_dps", "scheme"]):
        r = dict(zip(["trajectory", "imu_model", "K", "omega_r1_dps", "scheme"], key), n=len(g))
        for col in ("roll_abs_deg", "ph_final_m"):
            v = g[col].to_numpy(float)
            r[f"{col}_median"] = float(np.median(v))
            r[f"{col}_p05"], r[f"{col}_p95"] = (float(q) for q in np.quantile(v, [0.05, 0.95]))
        rows.append(r)
    out = pd.DataFrame(rows)
    if out.empty:
        return out
    cont = out[out.scheme == "crm"].set_index(["trajectory", "imu_model", "K", "omega_r1_dps"])
    rev = out[out.scheme == "crm_reversing"].set_index(["trajectory", "imu_model", "K", "omega_r1_dps"])
    ratio = (rev["roll_abs_deg_median"] / cont["roll_abs_deg_median"]).rename("roll_ratio_rev_to_cont")
    return out.join(ratio, on=["trajectory", "imu_model", "K", "omega_r1_dps"])


def reversal_theory(runs: pd.DataFrame) -> pd.DataFrame:
    """theory.reversal_effect for each (K, omega_r1) of the reversing schemes: removed and kept terms."""
    rows = []
    rev = runs[runs.scheme.astype(str) == "crm_reversing"]
    for (K, w1, opts), _ in rev.groupby(["K", "omega_r1_dps", "scheme_options"]):
        o = json.loads(str(opts))
        eff = theory.reversal_effect(units.dps(w1), units.dps(w1 * K), int(o.get("reverse_every", 1)),
                                     o.get("reverse_platforms", "AB"), units.dps2(float(o.get("accel_dps2", 0.0))))
        rows.append(dict(K=K, omega_r1_dps=w1, cycle_s=eff.cycle_s, removed=", ".join(eff.removed),
                         remaining=", ".join(eff.remaining)))
    return pd.DataFrame(rows)


def build_html(title: str, runs: dict, config: dict, figures_dir) -> str:
    """The beyond-the-paper report as self-contained HTML; figures are written to figures_dir as PNG and PDF."""
    figures_dir = Path(figures_dir)
    parts = [f"<h1>{html.escape(title)}</h1>"]
    n_runs = sum(len(r) for r in runs.values())
    n_div = sum(int((r.status.astype(str) != "ok").sum()) for r in runs.values())
    vers = package_versions()
    digests = sorted({d for r in runs.values() for d in r.config_digest.astype(str).unique()})
    parts.append("<h2>1. Study set-up</h2>")
    parts.append(f"<p>{n_runs} runs in {len(runs)} studies ({', '.join(runs)}); {n_div} diverged. "
                 f"Provenance digests: {', '.join(digests)}. Versions: "
                 + ", ".join(f"{k} {v}" for k, v in vers.items()) + ".</p>")
    sec = 2
    for study, df in runs.items():
        st = config["studies"][study]
        if "budget" in st:
            tabs = budget_tables(df, st["budget"])
            parts.append(f"<h2>{sec}. Error budget ({html.escape(study)})</h2>")
            parts.append("<p>Share of the mean-square final error per term, two ways: each term alone on the same "
                         "draws, and a regression of the all-terms error on the drawn error values (what no column "
                         "explains - white noise, encoder noise, nonlinearity - is the residual). Channels: horizontal "
                         "(pE, pN), vertical (pU), roll and yaw (signed final errors). The 'total' row of the "
                         "one-at-a-time method is the sum of the shares: 1 when the terms add.</p>")
            oat = tabs["one_at_a_time"]
            for traj in sorted(set(oat.trajectory.astype(str))):
                for method in ("one_at_a_time", "regression"):
                    if tabs[method].share.isna().all():
                        continue
                    fig = plots.plot_error_budget(tabs[method], traj, method)
                    stem = figures_dir / f"budget_{study}_{traj}_{method}"
                    plots.save_figure(fig, stem)
                    plots.close(fig)
                    sub = tabs[method][(tabs[method].trajectory.astype(str) == traj) & (tabs[method].channel == "horizontal")]
                    biggest = sub[sub.term != "total"].sort_values("share", ascending=False).head(1)
                    cap = (f"Budget, {traj}, {method.replace('_', ' ')}. Horizontal channel: largest share "
                           f"{biggest.term.iloc[0]} ({100 * biggest.share.iloc[0]:.0f} % at K = {biggest.K.iloc[0]:g})."
                           if len(biggest) else f"Budget, {traj}, {method}.")
                    parts.append(f"<figure><img src='{png_data_uri(str(stem) + '.png')}' alt='{html.escape(cap)}'>"
                                 f"<figcaption>{html.escape(cap)}</figcaption></figure>")
            cmp = tabs["compare"]
            notes = sorted(set(tabs["regression"].get("note", pd.Series(dtype=str)).astype(str)) - {""})
            parts.append("<h3>The two methods side by side</h3>")
            if notes:
                parts.append("<p>Regression shares not computed: " + html.escape("; ".join(notes)) + ".</p>")
            parts.append(html_table(cmp.sort_values(["trajectory", "K", "channel", "term"]),
                                ["trajectory", "K", "channel", "term", "share_a", "share_b", "difference", "se"],
                                left=("trajectory", "channel", "term")))
            sec += 1
        if (df.scheme.astype(str) == "crm_reversing").any():
            tab = reversal_table(df)
            parts.append(f"<h2>{sec}. Continuous vs reversing CRM ({html.escape(study)})</h2>")
            th = reversal_theory(df)
            parts.append("<p>Theory (crmsim.theory.reversal_effect): terms whose secular part a reversal cancels, "
                         "and terms it keeps.</p>")
            parts.append(html_table(th, ["K", "omega_r1_dps", "cycle_s", "removed", "remaining"], left=("removed", "remaining")))
            for model in sorted(set(df.imu_model.astype(str))):
                for K in sorted(set(df.K.astype(float))):
                    fig = plots.plot_scheme_comparison(df, "roll_max_abs", imu_model=model, K=K)
                    stem = figures_dir / f"reversal_{study}_{model}_K{K:g}"
                    plots.save_figure(fig, stem)
                    plots.close(fig)
                    t = tab[(tab.imu_model == model) & (tab.K == K) & (tab.scheme == "crm_reversing")]
                    ratios = ", ".join(f"{r.trajectory} {r.omega_r1_dps:g} deg/s: x{r.roll_ratio_rev_to_cont:.2f}"
                                       for r in t.itertuples())
                    cap = (f"Max |roll error| (median, 5-95 %) over omega_r1 at K = {K:g}, {model}: continuous vs "
                           f"reversing. Median ratio reversing/continuous: {ratios}.")
                    parts.append(f"<figure><img src='{png_data_uri(str(stem) + '.png')}' alt='{html.escape(cap)}'>"
                                 f"<figcaption>{html.escape(cap)}</figcaption></figure>")
            parts.append(html_table(tab, ["trajectory", "imu_model", "K", "omega_r1_dps", "scheme", "n", "roll_abs_deg_median",
                                      "roll_abs_deg_p95", "roll_ratio_rev_to_cont"],
                                left=("trajectory", "imu_model", "scheme")))
            sec += 1
    parts.append(f"<h2>{sec}. Method</h2><p>Runs as in the main report (crmsim.batch: exact IMU increments, "
                 "strapdown navigation, paired draws). Budget: crmsim.budget (one term at a time: E[e_j^2]/E[e^2] with "
                 "bootstrap standard errors over draws; regression: OLS shares of var(e)). Reversal: both platforms "
                 "reverse after every modulation period of dwell, with finite motor acceleration; the theory "
                 "column compares the Fourier secular parts of the forward and reversed halves.</p>")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{CSS}</style></head><body>{''.join(parts)}</body></html>")


def write_report(title: str, runs_files: dict, config: dict, html_out, pdf_out, figures_dir):
    """Read each study's runs.parquet, build the HTML, write it and the PDF."""
    from .results import load

    runs = {s: load(p) for s, p in runs_files.items()}
    text = build_html(title, runs, config, figures_dir)
    atomic_write_text(html_out, text)
    write_pdf(text, pdf_out)
