"""Figures beyond the paper: the error budget per K (shares of the mean-square error per term) and the
comparison of schemes over omega_r1 at one K."""
from __future__ import annotations

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .. import stats
from .rows import _ok, _only, _str, _trajectories
from .style import K_AXIS_LABEL, STYLE, _k_text, new_figure, use_log_scale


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

