"""What a design writes: the ranking and candidate tables, the recommendation, the HTML + PDF report.

:func:`write_design` is the one entry point of ``crmsim design`` and of the workflow's design rule, so
both give the same files from the same runs.  Files, under ``out_dir``:

* ``ranking.parquet`` (crmsim.design_selection.ranking), ``candidates.parquet`` (crmsim.candidates.candidate_table:
  every candidate within the motor limits with its status and reason), ``history.parquet``;
* ``recommended.txt``: the selected scheme as ready ``crmsim simulate`` command lines, one per trajectory;
* ``recommended.yaml``: a study config comparing the selected set with SINS on the design's flights;

and under ``report_dir``: ``design.html`` (self-contained) and ``design.pdf``, figures in
``figures/design_*.png|pdf``.  No wall-clock time is written: the same runs give the same bytes.
"""
from __future__ import annotations

import html
import shlex
from pathlib import Path

import pandas as pd

from . import design_plots, design_selection, plots
from .candidates import DESIGN_MODEL, candidate_table, design_spec, scheme_entry
from .fileio import atomic_write_text, make_folder
from .report import package_versions, png_data_uri, write_pdf
from .report_beyond import CSS, html_table

#: Draws of the study in recommended.yaml (a confirmation study of fixed size).
CONFIRM_DRAWS = 1000
RANKING_COLUMNS_SHOWN = ["rank", "candidate", "state", "objective", "ci_low", "ci_high", "p_best", "draws",
                         "worst_over_trajectories", "rank_worst", "mean_over_trajectories", "rank_mean", "theory_m"]


def _state_sentence(decision: dict, ranking: pd.DataFrame) -> str:
    d = decision["design"]
    sel = ranking[ranking.selected]
    conf = f"{100 * (1 - float(d['alpha'])):g} %"
    names = ", ".join(sel.candidate)
    state = decision["state"]
    if state == "best":
        return f"Selected: {names}, the best candidate with probability >= {conf}."
    if state == "within_delta":
        return (f"Selected set of {len(sel)}: {names}. They are within delta = {d['delta']:g} of each other "
                f"(paired equivalence tests) and contain the best candidate with probability >= {conf}; any of "
                "them will do, the first has the smallest mean.")
    why = ("the run budget would be exceeded by the next round" if state == "budget"
           else "the largest number of draws was reached")
    return (f"Not resolved ({why}): the best candidate is among these {len(sel)} with probability >= {conf}: "
            f"{names}. More draws (design.budget_runs / max_draws) or a larger delta would narrow the set.")


def recommended_commands(best: pd.Series, spec, rate_hz: float = 1000.0) -> list[str]:
    """``crmsim simulate`` lines that run the recommended candidate on each of the design's flights."""
    durations = dict(spec.duration_s)
    out = []
    for traj in spec.trajectories:
        args = ["crmsim", "simulate", "--trajectory", traj, "--scheme", str(best.scheme), "--imu", spec.imu]
        if best.scheme != "sins":
            args += ["--omega-r1", f"{best.omega_r1_dps:g}"]
        if str(best.scheme).startswith("crm"):
            args += ["--omega-r2", f"{best.omega_r2_dps:.10g}"]
        if int(best.reverse_every):
            args += ["--reverse-every", str(int(best.reverse_every)), "--accel", f"{best.accel_dps2:g}"]
        if spec.encoder_bits:
            args += ["--encoder-bits", str(spec.encoder_bits)]
        if traj in durations:
            args += ["--duration", f"{durations[traj]:g}"]
        if float(rate_hz) != 1000.0:
            args += ["--rate", f"{float(rate_hz):g}"]
        out.append(shlex.join(args))
    return out


def recommended_config(cfg: dict, ranking: pd.DataFrame, spec) -> dict:
    """A study config that runs the selected set and SINS on the design's flights, CONFIRM_DRAWS draws."""
    sel = ranking[ranking.selected]
    schemes = [{"scheme": "sins"}] + [scheme_entry(r, spec) for r in sel.itertuples() if r.scheme != "sins"]
    study = {"description": "confirmation of the design's selected set against SINS",
             "trajectories": list(spec.trajectories), "imu_models": [DESIGN_MODEL], "draws": CONFIRM_DRAWS,
             "schemes": schemes}
    if spec.duration_s:
        study["duration_s"] = dict(spec.duration_s)
    return {"seed": int(cfg["seed"]), "rate_hz": float(cfg["rate_hz"]), "earth": cfg["earth"],
            "error_rate_hz": float(cfg["error_rate_hz"]), "timeseries_rate_hz": float(cfg["timeseries_rate_hz"]),
            "imu_models": {DESIGN_MODEL: dict(cfg["imu_models"][DESIGN_MODEL])}, "studies": {"recommended": study}}


def _figure(fig, stem: Path, caption: str) -> str:
    """Save a figure (PNG + PDF) and return it as an HTML figure with its caption."""
    plots.save_figure(fig, stem)
    plots.close(fig)
    return (f"<figure><img src='{png_data_uri(str(stem) + '.png')}' alt='{html.escape(caption)}'>"
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def build_html(cfg: dict, decision: dict, ranking: pd.DataFrame, candidates: pd.DataFrame, hist: pd.DataFrame,
               commands: list[str], figures_dir) -> str:
    """The design report as self-contained HTML; its figures are written to figures_dir (PNG and PDF)."""
    spec = design_spec(cfg)
    d = decision["design"]
    figures_dir = Path(figures_dir)
    make_folder(figures_dir, "figures")
    label = f"|{spec.measure}| ({spec.objective} over the flights)"
    parts = [f"<h1>crmsim design: {html.escape(spec.imu)} on {html.escape(', '.join(spec.trajectories))}</h1>",
             f"<p><b>{html.escape(_state_sentence(decision, ranking))}</b></p>"]
    sel = ranking[ranking.selected]
    by_worst = sel.sort_values(["worst_over_trajectories", "candidate"]).iloc[0]
    by_mean = sel.sort_values(["mean_over_trajectories", "candidate"]).iloc[0]
    parts.append(f"<p>Among the selected: best by the worst case over the flights {html.escape(by_worst.candidate)} "
                 f"({by_worst.worst_over_trajectories:.4g}); best by their mean {html.escape(by_mean.candidate)} "
                 f"({by_mean.mean_over_trajectories:.4g}). The decision used the {spec.objective} objective.</p>")
    parts.append("<p>Run the recommended scheme:</p><pre>" + html.escape("\n".join(commands)) + "</pre>")
    counts = candidates.status.value_counts()
    parts.append("<h2>1. Set-up</h2><p>" + html.escape(
        f"IMU {spec.imu} ({spec.distribution} draws); flights {', '.join(spec.trajectories)}; motor limits "
        f"{spec.max_rate_dps:g} deg/s on either platform, {spec.max_accel_dps2:g} deg/s^2 (reversal ramps); "
        f"encoders {spec.encoder_bits or 'perfect'}{' bits' if spec.encoder_bits else ''}. Measure {spec.measure}, "
        f"objective {spec.objective}, delta {spec.delta:g}, alpha {spec.alpha:g}. Candidates within the limits: "
        f"{len(candidates)} ({', '.join(f'{int(counts.get(s, 0))} {s}' for s in counts.index)}). "
        f"Runs spent: {decision['runs_spent']} of a budget of {d['budget_runs']}, in {decision['round'] + 1} "
        f"round(s) up to {decision['draws'][1]} draws. Versions: "
        + ", ".join(f"{k} {v}" for k, v in package_versions().items()) + ".") + "</p>")
    parts.append("<h2>2. Ranking</h2>")
    parts.append(_figure(design_plots.plot_ranking(ranking, label), figures_dir / "design_ranking",
                         f"Mean {label} with its two-sided {100 * (1 - spec.alpha):g} % confidence interval; filled: "
                         "the selected set. Each interval is of one mean alone: the selection compares paired "
                         "differences (the same IMU draws in every candidate), which are far tighter, so "
                         "overlapping intervals do not mean the candidates are indistinguishable."))
    parts.append(html_table(ranking.head(40), RANKING_COLUMNS_SHOWN, left=("candidate", "state")))
    parts.append("<p>p_best: share of 2,000 paired bootstrap resamples of the draws in which the candidate has the "
                 "smallest mean. rank_worst / rank_mean: rank by the worst flight / the mean over the flights. "
                 "theory_m: the closed form used to screen (stationary errors with noise, over each flight's "
                 "duration).</p>")
    parts.append("<h2>3. Error over (omega_r1, K)</h2>")
    parts.append(_figure(design_plots.plot_surface(candidates, ranking, label), figures_dir / "design_surface",
                         "CRM candidates within the motor limits: the closed-form "
                         "prediction of each feasible one, and the simulated mean of those simulated."))
    parts.append("<h2>4. Selection history</h2>")
    parts.append(_figure(design_plots.plot_history(hist, ranking, label), figures_dir / "design_history",
                         "Each candidate's mean at every look; a candidate stops "
                         "getting draws once a survivor beats it."))
    parts.append("<h2>5. Candidates not simulated</h2>")
    out = candidates[candidates.status != "simulate"]
    reasons = (out.groupby(["status", "reason"], sort=True).candidate.apply(lambda c: ", ".join(c.head(8))
               + (f" (+{len(c) - 8})" if len(c) > 8 else "")).reset_index())
    parts.append(html_table(reasons, ["status", "candidate", "reason"], left=("status", "candidate", "reason")))
    parts.append("<h2>6. Method</h2><p>" + html.escape(
        "Candidates: SINS, SRM over the rate grid, CRM over (omega_r1, K) with negative and fractional K, and "
        "reversing variants of the best-predicted settings over the dwell lengths, all within the motor limits. "
        "The theory removes those whose biases are not modulated (K = +-1), those whose resonance leaves an error "
        "of this IMU unmodulated, and reversals whose ramp at the motor's acceleration outlasts the dwell; the "
        "closed forms then keep the candidates predicted within theory_keep times the best (at most "
        "max_candidates). The rest run paired Monte Carlo draws in rounds (block x growth^r draws): after each "
        "round a candidate that a survivor beats by a one-sided paired t bound at alpha / (L (k - 1)) is "
        "screened out (L rounds planned, k candidates); the selection stops when one is left, when all survivors "
        "are within delta of each other (paired TOST at alpha / L for every pair), at the last round or when the "
        "next round would exceed the run budget. The survivors contain the best candidate with probability "
        ">= 1 - alpha whenever the selection stops.") + "</p>")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>crmsim design</title>"
            f"<style>{CSS}</style></head><body>{''.join(parts)}</body></html>")


def write_design(cfg: dict, runs: pd.DataFrame, decision: dict, out_dir, report_dir) -> dict:
    """Write every output of a finished design (module docstring); returns {name: path}."""
    import pyarrow as pa
    import yaml

    from .results import write_table_atomic

    spec = design_spec(cfg)
    out_dir, report_dir = Path(out_dir), Path(report_dir)
    make_folder(out_dir, "out")
    make_folder(report_dir, "report")
    cands = candidate_table(spec)
    rank = design_selection.ranking(runs, cfg, decision, cands)
    hist = design_selection.history(runs, cfg)
    paths = {"ranking": out_dir / "ranking.parquet", "candidates": out_dir / "candidates.parquet",
             "history": out_dir / "history.parquet", "commands": out_dir / "recommended.txt",
             "config": out_dir / "recommended.yaml", "html": report_dir / "design.html",
             "pdf": report_dir / "design.pdf"}
    for name, df in (("ranking", rank), ("candidates", cands), ("history", hist)):
        write_table_atomic(pa.Table.from_pandas(df, preserve_index=False), paths[name])
    commands = recommended_commands(rank.iloc[0], spec, float(cfg["rate_hz"]))
    atomic_write_text(paths["commands"], "\n".join(commands) + "\n", "recommended")
    atomic_write_text(paths["config"], yaml.safe_dump(recommended_config(cfg, rank, spec), sort_keys=False), "recommended")
    text = build_html(cfg, decision, rank, cands, hist, commands, report_dir / "figures")
    atomic_write_text(paths["html"], text, "report")
    write_pdf(text, paths["pdf"])
    return {**paths, "ranking_table": rank}

