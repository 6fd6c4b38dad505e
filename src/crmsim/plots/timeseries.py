"""Error envelopes over time: median and band over the draws of a time-series column, for SINS, SRM and
CRM at one K on one trajectory."""
from __future__ import annotations

from typing import Sequence

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .rows import _ok, _only, _select, _str
from .style import GRAYS, HATCHES, LINESTYLES, MARKERS, STYLE, TIME_AXIS_LABEL, _positive_span_log, new_figure


#: Default envelope panels: (time-series column, description, unit).
ENVELOPE_PANELS = (("d_roll", "roll error", "deg"),
                   ("dv_3", "velocity error |dV|", "m/s"),
                   ("dp_h", "horizontal position error", "m"))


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

