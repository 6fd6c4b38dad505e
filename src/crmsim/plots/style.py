"""The look every figure shares: markers, line styles, hatches and gray levels that stay apart in
grayscale, the axis labels with their units, the rcParams applied while a figure is built, the rule for a
logarithmic value axis, and a new figure on an Agg canvas."""
from __future__ import annotations

import contextlib

import numpy as np
import seaborn as sns
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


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


#: Style applied while a figure is built (does not leak into the caller's rcParams).
STYLE = {**sns.axes_style("ticks"), "axes.grid": True, "grid.color": "0.88", "grid.linewidth": 0.6,
          "font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 8,
          "xtick.labelsize": 8, "ytick.labelsize": 8, "font.family": "DejaVu Sans"}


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

