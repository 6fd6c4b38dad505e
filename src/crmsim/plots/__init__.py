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

Modules (one job each)
----------------------
This package re-exports their public names, so ``from crmsim import plots; plots.X(...)`` is the way to
call them; a test that patches a name must patch it in the module that uses it.

* :mod:`.style`: markers, line styles, gray levels, axis labels, :data:`STYLE`, :func:`use_log_scale`,
  :func:`new_figure`;
* :mod:`.rows`: choosing the runs a figure shows;
* :mod:`.k_study`: the K study's figures (distribution per K, heat map, rate dependence, P(best K));
* :mod:`.timeseries`: the error envelopes over time (:func:`envelopes`, :func:`plot_error_envelopes`);
* :mod:`.theory_compare`: theory against simulation across K;
* :mod:`.beyond`: the error budget and the scheme comparison;
* :mod:`.output`: :func:`save_figure`, :func:`figure_svg`, :func:`close`.
"""
from __future__ import annotations

from .beyond import plot_error_budget, plot_scheme_comparison
from .k_study import (median_grid, plot_best_k_probability, plot_error_distribution, plot_median_heatmap,
                      plot_rate_dependence)
from .output import close, figure_svg, save_figure
from .style import (GRAYS, HATCHES, K_AXIS_LABEL, LINESTYLES, LOG_SPAN, MARKERS, RATE_AXIS_LABEL, SEQUENTIAL_CMAP,
                    STYLE, TIME_AXIS_LABEL, new_figure, use_log_scale)
from .theory_compare import plot_theory_vs_simulation
from .timeseries import ENVELOPE_PANELS, envelopes, plot_error_envelopes

__all__ = [
    # style
    "GRAYS", "HATCHES", "K_AXIS_LABEL", "LINESTYLES", "LOG_SPAN", "MARKERS", "RATE_AXIS_LABEL", "SEQUENTIAL_CMAP",
    "STYLE", "TIME_AXIS_LABEL", "new_figure", "use_log_scale",
    # figures
    "ENVELOPE_PANELS", "envelopes", "median_grid", "plot_best_k_probability", "plot_error_budget",
    "plot_error_distribution", "plot_error_envelopes", "plot_median_heatmap", "plot_rate_dependence",
    "plot_scheme_comparison", "plot_theory_vs_simulation",
    # files
    "close", "figure_svg", "save_figure",
]
