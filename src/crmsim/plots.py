"""Figures of the K study (seaborn 0.13 + matplotlib, Agg canvas).

Every ``plot_*`` function returns a :class:`matplotlib.figure.Figure`; nothing is
shown or saved, and no pyplot state is touched (figures are created directly on an
Agg canvas, so they never accumulate in pyplot's registry).  :func:`save_figure`
writes ``<stem>.png`` and ``<stem>.pdf`` byte-for-byte reproducibly;
:func:`figure_svg` gives a reproducible inline SVG for HTML reports; :func:`close`
releases a figure.

Readability in grayscale: groups differ by marker, line style and hatch as well as
by gray level; heat maps use a sequential palette with monotone lightness.  Every
axis carries its unit ("dimensionless" for K and probabilities).  A value axis is
logarithmic when the plotted positive values span more than :data:`LOG_SPAN`
(max/min).
"""
from __future__ import annotations

import contextlib
import io
import sys
from pathlib import Path
from typing import Sequence

import matplotlib
import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure

from . import stats
from .fileio import atomic_write

#: max/min ratio of positive values above which a value axis is logarithmic.
LOG_SPAN = 30.0

MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
LINESTYLES = ("-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)))
HATCHES = ("//", "..", "xx", "\\\\", "++", "oo", "--", "**")
#: gray levels (0 = black) for lines; distinct also when printed in black and white.
GRAYS = ("0.0", "0.35", "0.55", "0.2", "0.45", "0.65")
#: sequential palette for heat maps (lightness monotone in the value).
SEQUENTIAL_CMAP = "mako_r"

K_AXIS_LABEL = "K = ω_r2 / ω_r1 (dimensionless)"
RATE_AXIS_LABEL = "ω_r1 (deg/s)"
TIME_AXIS_LABEL = "time t (s)"

#: Default envelope panels: (time-series column, description, unit).
ENVELOPE_PANELS = (("d_roll", "roll error", "deg"),
                   ("dv_3", "velocity error |dV|", "m/s"),
                   ("dp_h", "horizontal position error", "m"))

#: Style applied while a figure is built (does not leak into the caller's rcParams).
STYLE = {**sns.axes_style("ticks"), "axes.grid": True, "grid.color": "0.88", "grid.linewidth": 0.6,
          "font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 8,
          "xtick.labelsize": 8, "ytick.labelsize": 8, "font.family": "DejaVu Sans"}

#: rcParams for reproducible files.
_SAVE_RC = {"svg.hashsalt": "crmsim", "svg.fonttype": "path", "pdf.fonttype": 42}


# =============================================================================== helpers


def use_log_scale(values) -> bool:
    """True when the finite values are all > 0 and span more than LOG_SPAN (max/min)."""
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if v.size < 2 or np.any(v <= 0):
        return False
    return float(v.max() / v.min()) > LOG_SPAN


def _positive_span_log(values) -> bool:
    """Like use_log_scale, ignoring non-positive values (time series start at 0)."""
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v) & (v > 0)]
    return v.size >= 2 and float(v.max() / v.min()) > LOG_SPAN


def new_figure(n_panels: int, *, panel_size=(3.6, 3.0), ncols: int | None = None, sharey: bool = False):
    ncols = ncols or min(n_panels, 3)
    nrows = int(np.ceil(n_panels / ncols))
    fig = Figure(figsize=(panel_size[0] * ncols + 0.4, panel_size[1] * nrows + 0.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharey=sharey).ravel()
    for ax in axes[n_panels:]:
        ax.set_visible(False)
    return fig, list(axes[:n_panels])


@contextlib.contextmanager
def _fixed_global_random(seed: int):
    """Seed numpy's global generator for a block and restore the caller's state afterwards."""
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


def _k_text(k: float) -> str:
    text = f"{float(k):.4g}"
    return f"{text}\n(SRM)" if float(k) == 0.0 else text


def _str(col: pd.Series) -> np.ndarray:
    return col.astype(str).to_numpy()


def _only(runs: pd.DataFrame, column: str, value, what: str):
    """The requested value, or the single value present in the column (else ValueError)."""
    if value is not None:
        return value
    present = sorted(set(_str(runs[column]))) if column != "omega_r1_dps" else sorted(
        set(runs[column].astype(float).tolist()))
    if len(present) != 1:
        raise ValueError(f"plots: several {what} present {present}; choose one with {column}=...")
    return present[0]


def _select(runs: pd.DataFrame, *, imu_model=None, omega_r1_dps=None, K=None, trajectories=None,
            schemes=None) -> pd.DataFrame:
    mask = np.ones(len(runs), dtype=bool)
    if imu_model is not None:
        mask &= _str(runs["imu_model"]) == str(imu_model)
    if omega_r1_dps is not None:
        mask &= np.isclose(runs["omega_r1_dps"].astype(float).to_numpy(), float(omega_r1_dps))
    if K is not None:
        mask &= np.isclose(runs["K"].astype(float).to_numpy(), float(K))
    if trajectories is not None:
        mask &= np.isin(_str(runs["trajectory"]), [str(t) for t in trajectories])
    if schemes is not None:
        mask &= np.isin(_str(runs["scheme"]), list(schemes))
    return runs.loc[mask]


def _trajectories(df: pd.DataFrame, trajectories) -> list[str]:
    if trajectories is not None:
        return [str(t) for t in trajectories]
    return sorted(set(_str(df["trajectory"])))


def _ok(df: pd.DataFrame) -> np.ndarray:
    return _str(df["status"]) == "ok"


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


# =============================================================================== 4. time-series envelopes


def _scheme_runs(runs: pd.DataFrame, trajectory, imu_model, omega_r1_dps, K) -> dict[str, pd.DataFrame]:
    base = _select(runs, imu_model=imu_model, trajectories=[trajectory])
    return {
        "SINS": _select(base, schemes=("sins",)),
        "SRM": _select(base, schemes=("srm",), omega_r1_dps=omega_r1_dps),
        f"CRM K = {K:g}": _select(base, schemes=("crm",), omega_r1_dps=omega_r1_dps, K=K),
    }


def envelopes(runs: pd.DataFrame, timeseries: pd.DataFrame, column: str,
              band: tuple[float, float] = (0.05, 0.95)) -> pd.DataFrame:
    """Median and band quantiles over runs of one time-series column at each t.

    runs selects the run_ids (any rows of the runs table); timeseries has run_id, t
    (s) and the column.  Columns of the result: t, median, low, high, n_runs (the
    number of runs with a value at t; diverged runs stop early).
    """
    ids = set(_str(runs["run_id"]))
    ts = timeseries.loc[np.isin(_str(timeseries["run_id"]), list(ids)), ["run_id", "t", column]]
    if ts.empty:
        return pd.DataFrame({"t": [], "median": [], "low": [], "high": [], "n_runs": []})
    wide = ts.assign(run_id=_str(ts["run_id"]), t=ts["t"].astype(float)).pivot_table(
        index="t", columns="run_id", values=column, aggfunc="first")
    x = wide.to_numpy(dtype=float)
    count = np.isfinite(x).sum(axis=1)
    keep = count > 0
    q = np.nanquantile(x[keep], [0.5, band[0], band[1]], axis=1)
    return pd.DataFrame({"t": wide.index.to_numpy(float)[keep], "median": q[0], "low": q[1], "high": q[2],
                         "n_runs": count[keep]})


def plot_error_envelopes(runs: pd.DataFrame, timeseries: pd.DataFrame, trajectory: str, imu_model=None, *,
                         omega_r1_dps=None, K: float = 2.0, panels: Sequence[tuple] = ENVELOPE_PANELS,
                         band: tuple[float, float] = (0.05, 0.95)) -> Figure:
    """Error envelopes over draws (median line, 5-95 % band) of SINS, SRM and CRM at K on one trajectory.

    runs and timeseries join on run_id.  omega_r1_dps (deg/s) selects the SRM and
    CRM rate (optional when only one rate has time series).  panels: (time-series
    column, description, unit) triples; default attitude (roll, deg), velocity
    (|dV|, m/s) and position (horizontal, m).  Only ok runs are used.
    """
    imu_model = _only(runs, "imu_model", imu_model, "IMU models")
    have_ts = np.isin(_str(runs["run_id"]), list(set(_str(timeseries["run_id"]))))
    runs_ts = runs.loc[have_ts & _ok(runs)]
    if omega_r1_dps is None:
        cand = _select(runs_ts, imu_model=imu_model, trajectories=[trajectory], schemes=("crm",), K=K)
        rates = sorted(set(cand["omega_r1_dps"].astype(float).tolist()))
        if len(rates) > 1:
            raise ValueError(f"plot_error_envelopes: several rates with time series {rates}; choose omega_r1_dps")
        omega_r1_dps = rates[0] if rates else None
    groups = _scheme_runs(runs_ts, trajectory, imu_model, omega_r1_dps, K)
    groups = {name: g for name, g in groups.items() if len(g)}
    if not groups:
        raise ValueError("plot_error_envelopes: no runs with time series for this selection")
    env = {(name, col): envelopes(g, timeseries, col, band) for name, g in groups.items() for col, _, _ in panels}
    rate_text = f", ω_r1 = {float(omega_r1_dps):g} deg/s" if omega_r1_dps is not None else ""
    with matplotlib.rc_context(STYLE):
        fig, axes = new_figure(len(panels), panel_size=(4.0, 3.2), ncols=len(panels))
        for ax, (col, desc, unit) in zip(axes, panels):
            stacked = np.concatenate([env[(n, col)][["median", "low", "high"]].to_numpy(float).ravel()
                                      for n in groups])
            nonneg = stacked.size and np.all(stacked[np.isfinite(stacked)] >= 0)
            medians = np.concatenate([env[(n, col)]["median"].to_numpy(float) for n in groups])
            log = bool(nonneg) and _positive_span_log(medians)
            for i, name in enumerate(groups):
                e = env[(name, col)]
                t = e["t"].to_numpy(float)
                med, lo, hi = (e[c].to_numpy(float) for c in ("median", "low", "high"))
                if log:
                    med, lo, hi = (np.where(v > 0, v, np.nan) for v in (med, lo, hi))
                gray = GRAYS[i % len(GRAYS)]
                ax.fill_between(t, lo, hi, facecolor=gray, alpha=0.15, hatch=HATCHES[i % len(HATCHES)],
                                edgecolor=gray, linewidth=0.0)
                ax.plot(t, med, color=gray, linestyle=LINESTYLES[i % len(LINESTYLES)],
                        marker=MARKERS[i % len(MARKERS)], markevery=max(1, len(t) // 8), markersize=4,
                        label=f"{name} (n = {len(groups[name])})")
            if log:
                ax.set_yscale("log")
            ax.set_xlabel(TIME_AXIS_LABEL)
            ax.set_ylabel(f"{desc} ({unit})")
            ax.set_title(desc)
        axes[0].legend(loc="best", frameon=False)
        fig.suptitle(f"{trajectory}, {imu_model}{rate_text}: median and {band[0]:.0%}-{band[1]:.0%} band over draws")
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


# =============================================================================== 6. theory vs simulation


def plot_theory_vs_simulation(comparison: pd.DataFrame, *, predicted_label: str = "first-order theory",
                              simulated_label: str = "simulated median", unit: str | None = None) -> Figure:
    """Theory prediction and simulated median against K, one panel per group of the comparison.

    comparison: :func:`crmsim.stats.theory_vs_simulation` output (K, predicted,
    simulated, spearman_rho, optional ci_low/ci_high and group keys).  The unit
    (default: the comparison's 'unit' column, else 'm') labels the value axis.
    """
    if comparison.empty:
        raise ValueError("plot_theory_vs_simulation: empty comparison")
    keys = [c for c in ("trajectory", "omega_r1_dps", "imu_model", "measure") if c in comparison.columns]
    parts = list(comparison.groupby(keys, sort=True)) if keys else [((), comparison)]
    if unit is None:
        unit = str(comparison["unit"].iloc[0]) if "unit" in comparison.columns else "m"
    measure = str(comparison["measure"].iloc[0]) if "measure" in comparison.columns else None
    ylabel = stats.measure_label(measure) if measure is not None and stats.measure_unit(measure) == unit \
        else f"error ({unit})"
    with matplotlib.rc_context(STYLE):
        fig, axes = new_figure(len(parts), panel_size=(4.2, 3.2))
        for ax, (key, g) in zip(axes, parts):
            g = g.sort_values("K")
            k = g["K"].to_numpy(float)
            pred, sim = g["predicted"].to_numpy(float), g["simulated"].to_numpy(float)
            span = [pred, sim]
            ax.plot(k, pred, color="0.0", marker="o", linestyle="-", markersize=5, label=predicted_label)
            if "ci_low" in g.columns and "ci_high" in g.columns:
                lo, hi = g["ci_low"].to_numpy(float), g["ci_high"].to_numpy(float)
                err = np.vstack([np.clip(sim - lo, 0, None), np.clip(hi - sim, 0, None)])
                ax.errorbar(k, sim, yerr=err, color="0.45", marker="s", linestyle="--", markersize=5, capsize=3,
                            label=f"{simulated_label} (95 % CI)")
                span += [lo, hi]
            else:
                ax.plot(k, sim, color="0.45", marker="s", linestyle="--", markersize=5, label=simulated_label)
            if "theory_rms_m" in g.columns and np.isfinite(g["theory_rms_m"].to_numpy(float)).any():
                # absolute comparison: RMS over draws, theory with and without the noise floor
                rms = g["simulated_rms_m"].to_numpy(float)
                err = np.vstack([np.clip(rms - g["simulated_rms_low_m"].to_numpy(float), 0, None),
                                 np.clip(g["simulated_rms_high_m"].to_numpy(float) - rms, 0, None)])
                ax.errorbar(k, rms, yerr=err, color="0.25", marker="D", linestyle="none", markersize=4, capsize=2,
                            label="simulated RMS (95 % CI)")
                ax.plot(k, g["theory_rms_m"].to_numpy(float), color="0.0", linestyle=":", marker="x",
                        label="theory RMS with noise")
                ax.plot(k, g["theory_rms_constants_m"].to_numpy(float), color="0.6", linestyle="-.", marker="+",
                        label="theory RMS, constants only")
                span += [rms, g["theory_rms_m"].to_numpy(float), g["theory_rms_constants_m"].to_numpy(float)]
            if use_log_scale(np.concatenate(span)):
                ax.set_yscale("log")
            rho = float(g["spearman_rho"].iloc[0]) if "spearman_rho" in g.columns else float("nan")
            key = key if isinstance(key, tuple) else (key,)
            label = ", ".join(f"{v:g} deg/s" if c == "omega_r1_dps" else str(v)
                              for c, v in zip(keys, key) if c != "measure")
            ax.set_title(f"{label}: Spearman ρ = {rho:.2f}" if np.isfinite(rho) else f"{label}: ρ n/a")
            ax.set_xlabel(K_AXIS_LABEL)
            ax.set_ylabel(ylabel)
            ax.legend(loc="best", frameon=False)
        fig.suptitle("theory against simulation across K")
    return fig


# =============================================================================== output


# =============================================================================== 7. error budget (beyond the paper)

_BUDGET_HATCH = {"bias": "", "scale_factor": "///", "installation": "...", "noise": "xx", "platform": "\\\\",
                 "residual": "--"}
_BUDGET_GREY = {"bias": "0.15", "scale_factor": "0.45", "installation": "0.7", "noise": "0.88", "platform": "0.6",
                "residual": "1.0"}


def plot_error_budget(budget: pd.DataFrame, trajectory: str, method: str = "one_at_a_time") -> Figure:
    """Stacked bars of the share of each error term per K, one panel per channel (horizontal, vertical,
    roll, yaw).  budget: output of crmsim.budget.one_at_a_time or .regression (shares of the mean
    square / variance, dimensionless); grey levels and hatches tell the terms apart in grayscale.
    """
    df = budget[(budget["trajectory"].astype(str) == trajectory) & (budget["method"] == method)
                & (budget["term"] != "total")]
    if df.empty:
        raise ValueError(f"plot_error_budget: no {method} rows for trajectory {trajectory}")
    channels = [c for c in ("horizontal", "vertical", "roll", "yaw") if c in set(df["channel"])]
    terms = [t for t in _BUDGET_HATCH if t in set(df["term"])]
    with matplotlib.rc_context(STYLE):
        fig, axes = new_figure(len(channels), panel_size=(3.4, 3.0), ncols=min(4, len(channels)), sharey=True)
        for ax, ch in zip(axes, channels):
            d = df[df["channel"] == ch]
            ks = sorted(set(d["K"].astype(float)))
            bottom = np.zeros(len(ks))
            for t in terms:
                v = np.array([float(d[(d["K"].astype(float) == k) & (d["term"] == t)]["share"].sum()) for k in ks])
                ax.bar(np.arange(len(ks)), v, bottom=bottom, color=_BUDGET_GREY[t], hatch=_BUDGET_HATCH[t],
                       edgecolor="0.1", linewidth=0.6, label=t.replace("_", " "))
                bottom += v
            ax.set_xticks(np.arange(len(ks)), [_k_text(k) for k in ks])
            ax.set_xlabel(K_AXIS_LABEL)
            ax.set_ylabel("share of mean-square error (-)")
            ax.set_ylim(0, max(1.05, float(bottom.max()) * 1.05))
            ax.set_title(ch)
            ax.yaxis.set_tick_params(labelleft=True)
        axes[-1].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
        label = "one term at a time" if method == "one_at_a_time" else "regression on the drawn errors"
        fig.suptitle(f"Error budget, {trajectory}: {label}")
    return fig


def plot_scheme_comparison(runs: pd.DataFrame, measure: str = "roll_max_abs", imu_model=None, K: float = 2.0) -> Figure:
    """Median and 5-95 % range of a measure over omega_r1 for each scheme (e.g. crm vs crm_reversing)
    at one K, one panel per trajectory; markers differ per scheme (grayscale-safe)."""
    imu_model = _only(runs, "imu_model", imu_model, "IMU models")
    sel = runs[(_str(runs["imu_model"]) == str(imu_model)) & np.isclose(runs["K"].astype(float), K) & _ok(runs)]
    if sel.empty:
        raise ValueError("plot_scheme_comparison: no runs for this selection")
    values = stats.measure_values(sel, measure).to_numpy(float)
    log = use_log_scale(values[np.isfinite(values)])
    trajs = _trajectories(sel, None)
    markers = ["o", "s", "^", "D", "v"]
    with matplotlib.rc_context(STYLE):
        fig, axes = new_figure(len(trajs), panel_size=(4.2, 3.2))
        for ax, traj in zip(axes, trajs):
            in_t = _str(sel["trajectory"]) == traj
            for i, sch in enumerate(sorted(set(_str(sel["scheme"])[in_t]))):
                m = in_t & (_str(sel["scheme"]) == sch)
                g = pd.DataFrame({"w": sel["omega_r1_dps"].astype(float).to_numpy()[m], "v": values[m]})
                q = g.groupby("w")["v"].quantile([0.05, 0.5, 0.95]).unstack()
                ax.errorbar(q.index, q[0.5], yerr=[q[0.5] - q[0.05], q[0.95] - q[0.5]], marker=markers[i % 5],
                            color=f"{0.1 + 0.35 * i:.2f}", capsize=3, linestyle="-" if i == 0 else "--", label=sch)
            if log:
                ax.set_yscale("log")
            ax.set_xlabel("ω_r1 (deg/s)")
            ax.set_ylabel(stats.measure_label(measure))
            ax.set_title(traj)
            ax.legend(frameon=False)
        fig.suptitle(f"{stats.measure_label(measure)} at K = {K:g}: {imu_model} (median, 5-95 %)")
    return fig


def _atomic_savefig(fig: Figure, path: Path, fmt: str, **kwargs) -> None:
    atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, **kwargs))


def freeze_layout(fig: Figure) -> Figure:
    """Compute the figure's (constrained) layout once and keep it.

    matplotlib's constrained layout moves axes by ~1e-6 points on every draw, so
    successive saves of one figure would differ in their last digits.  After this
    call the axes positions are fixed (set a layout engine again to re-enable it).
    """
    engine = fig.get_layout_engine()
    if engine is not None and type(engine).__name__ != "PlaceHolderLayoutEngine":
        fig.draw_without_rendering()
        fig.set_layout_engine("none")
    return fig


def save_figure(fig: Figure, stem_path, dpi: int = 150) -> list[Path]:
    """Write ``<stem>.png`` (dpi) and ``<stem>.pdf``, reproducibly; returns the two paths.

    The layout is frozen first (:func:`freeze_layout`), svg.hashsalt is fixed and
    the PDF carries no creation date, so saving the same figure twice, or the same
    plot built again from the same data, gives identical bytes.  Files are written
    atomically (temporary name + rename).
    """
    freeze_layout(fig)
    stem = Path(stem_path)
    if stem.suffix.lower() in (".png", ".pdf", ".svg"):
        stem = stem.with_suffix("")
    png, pdf = stem.parent / (stem.name + ".png"), stem.parent / (stem.name + ".pdf")
    with matplotlib.rc_context(_SAVE_RC):
        _atomic_savefig(fig, png, "png", dpi=dpi, metadata={"Software": None})
        _atomic_savefig(fig, pdf, "pdf", metadata={"CreationDate": None})
    return [png, pdf]


def figure_svg(fig: Figure) -> str:
    """The figure as a reproducible SVG string (for inline HTML reports; layout frozen as in save_figure)."""
    freeze_layout(fig)
    buf = io.BytesIO()
    with matplotlib.rc_context(_SAVE_RC):
        fig.savefig(buf, format="svg", metadata={"Date": None})
    return buf.getvalue().decode("utf-8")


def close(fig: Figure) -> None:
    """Release a figure (also from pyplot's registry if pyplot happens to manage it)."""
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close(fig)
    fig.clear()
