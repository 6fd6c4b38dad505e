"""Figures of a design (``crmsim design``): the ranking, the error surface over (omega_r1, K), the history.

Every function returns a matplotlib Figure on an Agg canvas (crmsim.plots conventions: grayscale-safe
markers, units on every axis, nothing shown); crmsim.plots.save_figure writes them reproducibly.
"""
from __future__ import annotations

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure

from .plots import K_AXIS_LABEL, RATE_AXIS_LABEL, SEQUENTIAL_CMAP, STYLE, new_figure, use_log_scale

#: Most candidates the ranking figure shows (the best ones).
RANKING_SHOWN = 30

def _plain_log(ax, which: str) -> None:
    """Log scale with plain tick labels (10, 100, ...): the default mathtext labels look up fonts the
    system may lack and log a warning for each."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    getattr(ax, f"set_{which}scale")("log")
    axis = getattr(ax, f"{which}axis")
    axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def plot_ranking(ranking: pd.DataFrame, measure_label: str) -> Figure:
    """Mean objective with its confidence interval per candidate, best at the top; survivors filled."""
    df = ranking.head(RANKING_SHOWN).iloc[::-1]
    with matplotlib.rc_context(STYLE):
        fig, (ax,) = new_figure(1, panel_size=(6.4, 0.6 + 0.22 * len(df)))
        y = np.arange(len(df))
        lo = (df.objective - df.ci_low).to_numpy()
        hi = (df.ci_high - df.objective).to_numpy()
        for sel, marker, face, name in ((True, "o", "0.0", "selected (contains the best)"),
                                        (False, "s", "white", "screened out")):
            m = df.selected.to_numpy() == sel
            if m.any():
                ax.errorbar(df.objective.to_numpy()[m], y[m], xerr=[lo[m], hi[m]], fmt=marker, color="0.0",
                            mfc=face, ms=4, capsize=2, lw=0.8, label=name)
        ax.set_yticks(y, df.candidate.tolist())
        ax.set_xlabel(measure_label)
        if use_log_scale(df.objective):
            _plain_log(ax, "x")
        ax.legend(loc="lower right")
        ax.set_title(f"candidates ranked by the mean objective (best {min(len(ranking), RANKING_SHOWN)} of "
                     f"{len(ranking)} simulated)")
    return fig


def surface_grid(candidates: pd.DataFrame, ranking: pd.DataFrame, column: str) -> pd.DataFrame:
    """CRM values per (omega_r1_dps rows, K columns): ``theory_m`` of the candidate table or ``objective``
    of the ranking; NaN where no such candidate (beyond the motor limits, infeasible, resonant)."""
    if column == "theory_m":
        src = candidates[(candidates.scheme == "crm") & candidates.theory_m.notna()]
        vals = src.theory_m
    else:
        src = ranking[ranking.scheme == "crm"]
        vals = src[column]
    frame = pd.DataFrame({"omega_r1_dps": src.omega_r1_dps.astype(float), "K": src.K.astype(float), "v": vals})
    if frame.empty:
        return pd.DataFrame()
    return frame.pivot_table(index="omega_r1_dps", columns="K", values="v", aggfunc="mean").sort_index()


def plot_surface(candidates: pd.DataFrame, ranking: pd.DataFrame, measure_label: str) -> Figure:
    """Error over (omega_r1, K) of the CRM candidates within the motor limits: the closed form of every
    feasible candidate (left) and the Monte Carlo mean of those simulated (right)."""
    import seaborn as sns

    grids = {"closed form (stationary, with noise)": surface_grid(candidates, ranking, "theory_m"),
             "simulated: mean objective": surface_grid(candidates, ranking, "objective")}
    grids = {k: g for k, g in grids.items() if g.size}
    with matplotlib.rc_context(STYLE):
        fig, axes = new_figure(max(1, len(grids)), panel_size=(5.2, 3.8), ncols=max(1, len(grids)))
        if not grids:
            axes[0].text(0.5, 0.5, "no CRM candidate within the limits", ha="center", va="center")
            axes[0].set_axis_off()
            return fig
        allv = np.concatenate([g.to_numpy(float).ravel() for g in grids.values()])
        allv = allv[np.isfinite(allv)]
        log = use_log_scale(allv)
        norm = LogNorm(allv.min(), allv.max()) if log else Normalize(allv.min(), allv.max())
        for ax, (title, g) in zip(axes, grids.items()):
            shown = g.iloc[::-1].rename(index=lambda w: f"{w:g}", columns=lambda k: f"{k:.3g}")
            sns.heatmap(shown, ax=ax, cmap=SEQUENTIAL_CMAP, norm=norm, linewidths=0.4, linecolor="white",
                        cbar_kws={"label": measure_label + (" (log colour scale)" if log else "")})
            ax.set_xlabel(K_AXIS_LABEL)
            ax.set_ylabel(RATE_AXIS_LABEL)
            ax.set_title(title)
            ax.tick_params(axis="y", rotation=0)
        fig.suptitle("error over (omega_r1, K) within the motor limits; blank: not a candidate or not simulated")
    return fig


def plot_history(history: pd.DataFrame, ranking: pd.DataFrame, measure_label: str) -> Figure:
    """Each candidate's mean objective at every look, a line ending where it was screened out; the
    survivors drawn dark."""
    selected = set(ranking.candidate[ranking.selected])
    with matplotlib.rc_context(STYLE):
        fig, (ax,) = new_figure(1, panel_size=(6.4, 3.6))
        for cand, h in history.groupby("candidate", sort=True):
            keep = cand in selected
            ax.plot(h.look_draws, h["mean"], marker="o" if keep else ".", ms=3, lw=1.0 if keep else 0.6,
                    color="0.0" if keep else "0.65", zorder=3 if keep else 2)
            if not keep:
                last = h.iloc[-1]
                ax.plot([last.look_draws], [last["mean"]], marker="x", color="0.4", ms=4)
        _plain_log(ax, "x")
        looks = sorted(set(history.look_draws.tolist()))
        ax.set_xticks(looks, [f"{v:g}" for v in looks])
        if use_log_scale(history["mean"]):
            _plain_log(ax, "y")
        ax.set_xlabel("draws per candidate at the look (log scale)")
        ax.set_ylabel(measure_label)
        ax.set_title(f"selection history: {len(selected)} survivor(s) (dark), x = screened out")
    return fig
