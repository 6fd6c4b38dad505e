"""Theory against simulation across K: the first-order prediction and the simulated median (with its
interval, and the absolute RMS comparison when present), one panel per group."""
from __future__ import annotations

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .. import stats
from .style import K_AXIS_LABEL, STYLE, new_figure, use_log_scale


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

