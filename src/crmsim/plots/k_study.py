"""Figures of the K study: the error distribution per K, the median heat map over (K, omega_r1), the
same-K rate dependence and the probability that each K has the lowest median."""
from __future__ import annotations

import matplotlib
import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure

from .. import stats
from .rows import _ok, _only, _select, _str, _trajectories
from .style import (GRAYS, HATCHES, K_AXIS_LABEL, LINESTYLES, MARKERS, RATE_AXIS_LABEL, SEQUENTIAL_CMAP, STYLE,
                    _fixed_global_random, _k_text, new_figure, use_log_scale)


# =============================================================================== 1. distribution per K


def plot_error_distribution(runs: pd.DataFrame, measure: str = "horizontal_position_final", imu_model=None,
                            omega_r1_dps=None, *, trajectories=None, show_sins: bool = True) -> Figure:
    """Box plot with the individual draws (strip) of a measure per K, one panel per trajectory.

    Boxes span the quartiles with the median marked; whiskers reach the 5th and
    95th percentiles; every ok draw is a dot.
    runs: per-run results; measure: a registered measure or a column (its unit
    labels the axis); imu_model / omega_r1_dps (deg/s) select the study (optional
    when only one is present).  Diverged runs are left out and counted in the panel
    title.  The SINS median is drawn as a dashed line when show_sins.
    """
    imu_model = _only(runs, "imu_model", imu_model, "IMU models")
    comp = stats.comparison_rows(runs)
    omega_r1_dps = _only(comp, "omega_r1_dps", omega_r1_dps, "rates omega_r1_dps")
    sel = _select(comp, imu_model=imu_model, omega_r1_dps=omega_r1_dps)
    sins = _select(runs, imu_model=imu_model, schemes=("sins",))
    trajs = _trajectories(sel, trajectories)
    if not trajs:
        raise ValueError("plot_error_distribution: no runs for this selection")
    values = stats.measure_values(sel, measure).to_numpy(float)
    ok = _ok(sel) & np.isfinite(values)
    sins_vals = stats.measure_values(sins, measure).to_numpy(float)
    sins_ok = _ok(sins) & np.isfinite(sins_vals)
    span_vals = np.concatenate([values[ok], sins_vals[sins_ok]]) if show_sins else values[ok]
    log = use_log_scale(span_vals)
    with matplotlib.rc_context(STYLE):
        fig, axes = new_figure(len(trajs), panel_size=(4.2, 3.2), sharey=True)
        for ax, traj in zip(axes, trajs):
            in_traj = _str(sel["trajectory"]) == traj
            ks = sorted(set(sel["K"].astype(float).to_numpy()[in_traj].tolist()))
            order = [_k_text(k) for k in ks]
            use = in_traj & ok
            data = pd.DataFrame({"K": [_k_text(k) for k in sel["K"].astype(float).to_numpy()[use]],
                                 "value": values[use]})
            n_div = int((in_traj & ~_ok(sel)).sum())
            if log:
                ax.set_yscale("log")
            if len(data):
                # Boxes by matplotlib (quartiles, whiskers at the 5th/95th percentiles, which do not depend
                # on the axis scale); the individual draws by seaborn on the same category positions.
                groups = [data["value"].to_numpy(float)[data["K"].to_numpy() == lab] for lab in order]
                ax.boxplot(groups, positions=np.arange(len(order)), widths=0.6, whis=(5, 95), showfliers=False,
                           patch_artist=True, orientation="vertical", tick_labels=order, zorder=1,
                           boxprops={"facecolor": "0.88", "edgecolor": "0.15", "linewidth": 0.9},
                           medianprops={"color": "0.0", "linewidth": 1.4},
                           whiskerprops={"color": "0.15", "linewidth": 0.9},
                           capprops={"color": "0.15", "linewidth": 0.9})
                with _fixed_global_random(0):  # seaborn's jitter draws from numpy's global generator
                    sns.stripplot(data=data, x="K", y="value", order=order, color="0.1", size=2.2, alpha=0.55,
                                  jitter=0.22, marker="o", log_scale=log, zorder=3, ax=ax)
            if show_sins:
                t_sins = sins_ok & (_str(sins["trajectory"]) == traj)
                if t_sins.any():
                    ax.axhline(float(np.median(sins_vals[t_sins])), color="0.3", linestyle="--", linewidth=1.0,
                               label=f"SINS median (n = {int(t_sins.sum())})")
                    ax.legend(loc="best", frameon=False)
            title = traj if n_div == 0 else f"{traj} ({n_div} diverged run{'s' if n_div != 1 else ''} excluded)"
            ax.set_title(title)
            ax.set_xlabel(K_AXIS_LABEL)
            ax.set_ylabel(stats.measure_label(measure))
            ax.yaxis.set_tick_params(labelleft=True)
        fig.suptitle(f"{stats.measure_label(measure)} per K: {imu_model}, ω_r1 = {float(omega_r1_dps):g} deg/s")
    return fig


# =============================================================================== 2. heat map (K, omega_r1)


def median_grid(runs: pd.DataFrame, measure: str = "horizontal_position_final", imu_model=None,
                trajectory=None) -> pd.DataFrame:
    """Median of a measure over the ok runs per (omega_r1_dps rows, K columns); SINS excluded."""
    sel = _select(stats.comparison_rows(runs), imu_model=imu_model,
                  trajectories=None if trajectory is None else [trajectory])
    vals = stats.measure_values(sel, measure).to_numpy(float)
    ok = _ok(sel) & np.isfinite(vals)
    frame = pd.DataFrame({"omega_r1_dps": sel["omega_r1_dps"].astype(float).to_numpy()[ok],
                          "K": sel["K"].astype(float).to_numpy()[ok], "value": vals[ok]})
    grid = frame.pivot_table(index="omega_r1_dps", columns="K", values="value", aggfunc="median")
    return grid.sort_index().sort_index(axis=1)


def plot_median_heatmap(runs: pd.DataFrame, measure: str = "horizontal_position_final", imu_model=None, *,
                        trajectories=None, annotate: bool = True) -> Figure:
    """Heat map of the median of a measure (default: final horizontal position error, m) over (K, omega_r1).

    One panel per trajectory, a shared colour scale (logarithmic when the medians
    span more than LOG_SPAN); empty cells are (K, omega_r1) pairs not simulated.
    """
    imu_model = _only(runs, "imu_model", imu_model, "IMU models")
    comp = stats.comparison_rows(runs)
    trajs = _trajectories(_select(comp, imu_model=imu_model), trajectories)
    grids = {t: median_grid(runs, measure, imu_model, t) for t in trajs}
    grids = {t: g for t, g in grids.items() if g.size}
    if not grids:
        raise ValueError("plot_median_heatmap: no runs for this selection")
    allv = np.concatenate([g.to_numpy(float).ravel() for g in grids.values()])
    allv = allv[np.isfinite(allv)]
    log = use_log_scale(allv)
    norm = LogNorm(vmin=allv.min(), vmax=allv.max()) if log else Normalize(vmin=allv.min(), vmax=allv.max())
    with matplotlib.rc_context(STYLE):
        fig, axes = new_figure(len(grids), panel_size=(5.0, 3.6))
        for ax, (traj, g) in zip(axes, grids.items()):
            shown = g.iloc[::-1]  # fastest rate at the top
            shown = shown.rename(index=lambda w: f"{w:g}", columns=lambda k: f"{k:g}")
            sns.heatmap(shown, ax=ax, cmap=SEQUENTIAL_CMAP, norm=norm, annot=annotate, fmt=".3g",
                        annot_kws={"fontsize": 7}, linewidths=0.5, linecolor="white",
                        cbar_kws={"label": stats.measure_label(measure) + (" (log colour scale)" if log else "")})
            ax.set_xlabel(K_AXIS_LABEL)
            ax.set_ylabel(RATE_AXIS_LABEL)
            ax.set_title(f"{traj}: median over draws")
            ax.tick_params(axis="y", rotation=0)
        fig.suptitle(f"median {stats.measure_label(measure)}: {imu_model}")
    return fig


# =============================================================================== 3. same-K rate dependence


def plot_rate_dependence(runs: pd.DataFrame, measure: str = "horizontal_position_final", K: float = 2.0,
                         imu_model=None, *, trajectories=None, n_resamples: int = stats.MIN_RESAMPLES,
                         confidence: float = 0.95, seed: int = 0, threshold_dps: float = 20.0) -> Figure:
    """Median of a measure against omega_r1 (deg/s) at fixed K, with paired-bootstrap CI bands.

    The bootstrap resamples draws (the same resample for every rate) as in
    :func:`crmsim.stats.bootstrap_medians`; one line per trajectory (distinct
    marker, line style and hatch).  A dotted vertical line marks threshold_dps.
    """
    imu_model = _only(runs, "imu_model", imu_model, "IMU models")
    sel = _select(stats.comparison_rows(runs), imu_model=imu_model, K=K, trajectories=trajectories)
    if sel.empty:
        raise ValueError(f"plot_rate_dependence: no runs at K = {K:g} for {imu_model}")
    boot = stats.bootstrap_medians(sel, measure, treatment="omega_r1_dps",
                                   group_by=("trajectory", "imu_model", "K"), n_resamples=n_resamples,
                                   confidence=confidence, seed=seed)
    boot = boot[boot["n_draws_used"] > 0]
    if boot.empty:
        raise ValueError("plot_rate_dependence: no complete draws across the rates")
    logy = use_log_scale(boot[["median", "ci_low", "ci_high"]].to_numpy(float))
    logx = use_log_scale(boot["omega_r1_dps"].to_numpy(float))
    with matplotlib.rc_context(STYLE):
        fig, (ax,) = new_figure(1, panel_size=(5.6, 3.8))
        for i, (traj, g) in enumerate(boot.groupby("trajectory", sort=True)):
            g = g.sort_values("omega_r1_dps")
            w = g["omega_r1_dps"].to_numpy(float)
            gray = GRAYS[i % len(GRAYS)]
            ax.fill_between(w, g["ci_low"].to_numpy(float), g["ci_high"].to_numpy(float), facecolor=gray,
                            alpha=0.15, hatch=HATCHES[i % len(HATCHES)], edgecolor=gray, linewidth=0.0)
            ax.plot(w, g["median"].to_numpy(float), color=gray, marker=MARKERS[i % len(MARKERS)],
                    linestyle=LINESTYLES[i % len(LINESTYLES)], markersize=5,
                    label=f"{traj} (n = {int(g['n_draws_used'].iloc[0])} draws)")
        ax.axvline(threshold_dps, color="0.4", linestyle=":", linewidth=1.0,
                   label=f"{threshold_dps:g} deg/s (paper's threshold)")
        if logy:
            ax.set_yscale("log")
        if logx:
            ax.set_xscale("log")
        ax.set_xlabel(RATE_AXIS_LABEL)
        ax.set_ylabel(f"median {stats.measure_label(measure)}")
        ax.set_title(f"K = {K:g}, {imu_model}: median and {confidence:.0%} paired-bootstrap CI")
        ax.legend(loc="best", frameon=False)
    return fig


# =============================================================================== 5. arg-min probability


def plot_best_k_probability(bootstrap: pd.DataFrame, measure: str = "horizontal_position_final", imu_model=None,
                            omega_r1_dps=None, *, trajectories=None) -> Figure:
    """Bars of P(K has the lowest median) from :func:`crmsim.stats.bootstrap_medians`, one panel per trajectory.

    The most probable K is drawn dark and hatched; values are written above the bars.
    """
    b = bootstrap.loc[_str(bootstrap["measure"]) == measure]
    imu_model = _only(b, "imu_model", imu_model, "IMU models")
    b = b.loc[_str(b["imu_model"]) == str(imu_model)]
    omega_r1_dps = _only(b, "omega_r1_dps", omega_r1_dps, "rates omega_r1_dps")
    b = b.loc[np.isclose(b["omega_r1_dps"].astype(float).to_numpy(), float(omega_r1_dps))]
    trajs = _trajectories(b, trajectories)
    if not trajs:
        raise ValueError("plot_best_k_probability: no bootstrap rows for this selection")
    with matplotlib.rc_context(STYLE):
        fig, axes = new_figure(len(trajs), panel_size=(4.0, 3.0), sharey=True)
        for ax, traj in zip(axes, trajs):
            g = b.loc[_str(b["trajectory"]) == traj].sort_values("K")
            ks = g["K"].to_numpy(float)
            p = g["p_best"].to_numpy(float)
            x = np.arange(len(ks))
            top = int(np.nanargmax(p)) if len(p) and np.any(np.isfinite(p)) else -1
            faces = ["0.25" if i == top else "0.8" for i in range(len(ks))]
            hatches = ["//" if i == top else "" for i in range(len(ks))]
            bars = ax.bar(x, np.nan_to_num(p), color=faces, edgecolor="0.1", linewidth=0.8)
            for bar, h in zip(bars, hatches):
                bar.set_hatch(h)
            for xi, pi in zip(x, p):
                if np.isfinite(pi):
                    ax.text(xi, pi + 0.02, f"{pi:.2f}", ha="center", va="bottom", fontsize=7)
            ax.set_xticks(x, [_k_text(k) for k in ks])
            ax.set_ylim(0.0, 1.1)
            ax.set_xlabel(K_AXIS_LABEL)
            ax.set_ylabel("P(lowest median) (probability, 0-1)")
            ax.yaxis.set_tick_params(labelleft=True)
            n = int(g["n_resamples"].iloc[0]) if len(g) else 0
            ax.set_title(f"{traj} ({n} paired resamples)")
        fig.suptitle(f"which K is best for {stats.measure_label(measure)}: {imu_model}, "
                     f"ω_r1 = {float(omega_r1_dps):g} deg/s")
    return fig

