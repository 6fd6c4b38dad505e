"""The report as one self-contained HTML text (:func:`build_html`).

The jinja template and the stylesheet are package data in ``crmsim/templates/``; figures are
embedded as base64 PNG data URIs and the CSS inline, so the file needs nothing beside it.
Nothing depends on the wall clock: the same inputs give the same HTML text.
"""
from __future__ import annotations

import base64
from pathlib import Path
from typing import Mapping, Sequence

import pandas as pd

from .. import stats
from ..table7 import TABLE7_SCHEMES
from .claims import VERDICT_LEVELS, claim_statements, verdict_counts
from .figures import figure_caption, figure_title
from .formatting import num
from .provenance import _setup_config, diverged_runs, package_versions, study_setup
from .roles import COMPARISONS, K_STUDY, MAIN_MEASURE, PAPER_STUDY, RATE_STUDY, STATS_TABLES
from .tables import table7_model_view, table7_ratios, table7_rows, verdict_matrix, verdict_rows


#: Resolution of the figure PNGs (crmsim.plots.save_figure's default, dots per inch).
FIGURE_DPI = 150
#: Figures wider than this (in) are marked 'wide' (CSS class).
WIDE_FIGURE_IN = 9.0
#: Text width (in) of the report's landscape A4 pages (figures section): 297 mm - 2 x 12 mm margins.
LANDSCAPE_TEXT_WIDTH_IN = 10.75

# the template and stylesheet are package data of crmsim itself (crmsim/templates/), one folder above
# this package
TEMPLATE_DIR = Path(__file__).parent.parent / "templates"
TEMPLATE = "report.html.j2"
CSS_FILE = "report.css"


def png_data_uri(path) -> str:
    """A PNG file as a 'data:image/png;base64,...' URI (for self-contained HTML)."""
    data = Path(path).read_bytes()
    if not data.startswith(b"\x89PNG"):
        raise ValueError(f"{path}: not a PNG file")
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def _png_size(path) -> tuple[int, int]:
    data = Path(path).read_bytes()[:24]
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def build_html(*, title: str, config: Mapping, runs: Mapping[str, pd.DataFrame], tables: Mapping[str, pd.DataFrame],
               figures: Sequence[Mapping], figure_files: Mapping[str, str | Path],
               versions: Mapping[str, str] | None = None, n_resamples: int = stats.MIN_RESAMPLES,
               alpha: float = stats.ALPHA) -> str:
    """The report as one self-contained HTML text.

    title: the report title; config: the validated config (set-up and method
    sections); runs: study -> runs DataFrame; tables: the statistics tables
    (:data:`STATS_TABLES`; missing ones count as empty); figures: the figure plan
    (:func:`figure_plan`); figure_files: stem -> PNG path (embedded as data URIs);
    versions: package -> version (default :func:`package_versions`).  Sections, in
    order: verdicts (the answer), study set-up, figures, Table 7, method.
    """
    import jinja2

    tables = {name: tables.get(name, pd.DataFrame()) for name in STATS_TABLES}
    verdicts = tables["verdicts"]
    if verdicts.empty:
        verdicts = pd.DataFrame(columns=["study", "comparison", "trajectory", "omega_r1_dps", "imu_model", "K",
                                         "measure", "unit", "claim", "claim_text", "verdict", "reason", "best_K",
                                         "best_median", "friedman_p"])
    figs = []
    for i, spec in enumerate(figures, start=1):
        path = figure_files[spec["stem"]]
        width, height = _png_size(path)
        width_in = width / FIGURE_DPI
        wide = width_in > WIDE_FIGURE_IN
        # figures sit on landscape pages, each at (at most) its own size: fonts keep their size unless the
        # figure is wider than the page
        pct = min(100.0, 100.0 * width_in / LANDSCAPE_TEXT_WIDTH_IN)
        figs.append({"number": i, "stem": spec["stem"], "kind": spec["kind"], "title": figure_title(spec),
                     "caption": figure_caption(spec, runs, tables), "src": png_data_uri(path),
                     "wide": wide, "width_pct": f"{pct:.0f}", "alt": f"{figure_title(spec)} ({spec['stem']})"})
    models = [{"name": m, "spec": str(d.get("spec")), "distribution": str(d.get("distribution", "spec's own"))}
              for m, d in config.get("imu_models", {}).items()]
    css = (TEMPLATE_DIR / CSS_FILE).read_text()
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)), autoescape=True,
                             undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    t7 = tables["table7"]
    t7_meta = {}
    if not t7.empty:
        t7_meta = {"trajectory": str(t7["trajectory"].iloc[0]), "imu_model": str(t7["imu_model"].iloc[0]),
                   "t_flight": {s: num(g["t_flight_s"].iloc[0]) for s, g in t7.groupby("scheme_label", sort=False)},
                   "n_ok": {s: int(g["n_ok"].iloc[0]) for s, g in t7.groupby("scheme_label", sort=False)}}
    tvs = tables["theory_vs_simulation"]
    context = {
        "title": title, "css": css,
        "claims": claim_statements(verdicts), "counts": verdict_counts(verdicts).to_dict("records"),
        "verdict_levels": VERDICT_LEVELS, "verdicts": verdict_rows(verdicts), "n_verdicts": int(len(verdicts)),
        "matrix": verdict_matrix(verdicts),
        "setup_config": _setup_config(config), "models": models, "studies": study_setup(runs, config),
        "versions": dict(versions) if versions is not None else package_versions(),
        "diverged": diverged_runs(runs).to_dict("records"),
        "figures": figs, "figures_dir": str(Path(next(iter(figure_files.values()))).parent) if figure_files else "",
        "table7": table7_rows(t7), "table7_ratios": table7_ratios(t7), "table7_schemes": [s for s in TABLE7_SCHEMES if s != "SINS"],
        "table7_meta": t7_meta, "table7_models": table7_model_view(tables["table7_models"], config),
        "n_resamples": int(n_resamples), "alpha": alpha,
        "main_measure": stats.PRIMARY_MEASURES[MAIN_MEASURE].description,
        "measures": [(m, v.description, v.unit) for m, v in stats.PRIMARY_MEASURES.items()],
        "theory_n": int(len(tvs)), "comparisons": COMPARISONS, "studies_roles": {
            "k": K_STUDY, "rate": RATE_STUDY, "paper": PAPER_STUDY},
    }
    return env.get_template(TEMPLATE).render(**context)
