"""Statistics of a study set, its figures and the HTML/PDF report.

Three layers, each a plain function of DataFrames, dicts and paths (the workflow's
scripts only read files, call these and write files):

1. **Statistics** (:func:`analyse_studies`): which study answers which question.
   ``k_sweep`` (K at fixed omega_r1, per trajectory, omega_r1, IMU model and
   measure) answers the K claims; the paper's Table 2 rate pairs in
   ``paper_schemes`` (omega_r1 varies with K, per trajectory and IMU model) answer
   them again as the paper set them up; ``same_k`` (K fixed, omega_r1 varied)
   answers the rate claim; the ballistic SINS / SRM / CRM 60/120 runs of
   ``paper_schemes`` give our Table 7 (:func:`ballistic_table`).  The first-order
   theory is compared with the stationary runs of ``k_sweep`` only (its closed
   forms assume a stationary carrier).  Every table is tidy (one row per test or
   per level) and carries ``study`` and ``comparison`` columns.
2. **Figures** (:func:`figure_plan`, :func:`make_figure`): the six figure kinds of
   :mod:`crmsim.plots`, one figure per IMU model where the kind needs a single model.
3. **Report** (:func:`build_html`, :func:`write_pdf`, :func:`write_report`): a
   self-contained HTML file (figures embedded as base64 PNG data URIs, CSS inline)
   and a PDF rendered from the same HTML by WeasyPrint (matplotlib PdfPages when
   WeasyPrint cannot be imported).  Captions state what each figure shows in
   numbers computed from the tables.  Nothing depends on the wall clock: the same
   inputs give the same HTML text.

The modules, one job each (this package only re-exports their public names, so
``from crmsim import report; report.X(...)`` is the way to call them):

* :mod:`.roles`: study roles, comparison labels, table names, shared column tests;
* :mod:`.analysis`: the statistics tables (what the workflow's stats step calls);
* :mod:`.figures`: the figure kinds, one registry entry each (plan, drawing, title, caption, Snakemake
  report entry), and the functions that use them;
* :mod:`.formatting`: numbers, K, p-values and intervals as text;
* :mod:`.captions`: what the numeric captions share (:class:`CaptionError`, selections);
* :mod:`.claims`: the plain-language answers to the claims;
* :mod:`.tables`: the verdict and Table 7 tables as template rows;
* :mod:`.provenance`: package versions, study set-up, diverged runs;
* :mod:`.html`: the HTML page (template and stylesheet in ``crmsim/templates/``);
* :mod:`.pdf`: the PDF (WeasyPrint, or the matplotlib fallback);
* :mod:`.files`: reading the tables, writing the report files;
* :mod:`.workflow`: file names and rule parameters of the analysis rules.

A test that patches a name must patch it in the module that uses it (for example
``crmsim.report.html.figure_caption``): patching the name re-exported here does not
reach that module.

Units: errors in m (position), m/s (velocity), deg (attitude); rotation rates in
deg/s; durations in s; p-values, probabilities, K and ratios are dimensionless.
"""
from __future__ import annotations

from ..table7 import PAPER_TABLE7, TABLE7_SCHEMES
from .analysis import (RMS_COLUMNS, analyse_studies, ballistic_table, imu_specs, k_statistics, paper_pairs,
                       rate_statistics, rms_comparison, select_pairs, sort_verdicts, stationary_runs,
                       theory_comparison)
from .captions import CaptionError
from .claims import VERDICT_LEVELS, answer_class, claim_statements, verdict_counts
from .figures import (FIGURE_KINDS, FIGURES, FigureData, FigureKind, figure_caption, figure_plan, figure_stems,
                      figure_title, make_figure, register, write_figures)
from .files import read_tables, write_report
from .formatting import MEASURE_SHORT, ci_text, k_text, num, p_text
from .html import (CSS_FILE, FIGURE_DPI, LANDSCAPE_TEXT_WIDTH_IN, TEMPLATE, TEMPLATE_DIR, WIDE_FIGURE_IN, build_html,
                   png_data_uri)
from .pdf import write_pdf, write_pdf_fallback
from .provenance import diverged_runs, package_versions, study_setup
from .roles import (COMPARISONS, K_STUDY, MAIN_MEASURE, PAPER_RATE_DPS, PAPER_STUDY, RATE_STUDY, STATS_TABLES,
                    TABLE7_STUDY)
from .tables import listed_imu_model, table7_model_view, table7_ratios, table7_rows, verdict_matrix, verdict_rows
from .workflow import AnalysisFiles, canonical_json

__all__ = [
    # study roles and table names
    "COMPARISONS", "K_STUDY", "MAIN_MEASURE", "PAPER_RATE_DPS", "PAPER_STUDY", "RATE_STUDY", "STATS_TABLES",
    "TABLE7_STUDY", "PAPER_TABLE7", "TABLE7_SCHEMES",
    # statistics
    "RMS_COLUMNS", "analyse_studies", "ballistic_table", "imu_specs", "k_statistics", "paper_pairs",
    "rate_statistics", "rms_comparison", "select_pairs", "sort_verdicts", "stationary_runs", "theory_comparison",
    # figures and captions
    "FIGURE_KINDS", "FIGURES", "FigureData", "FigureKind", "figure_plan", "figure_stems", "make_figure", "register",
    "write_figures", "CaptionError", "figure_caption", "figure_title",
    # text
    "MEASURE_SHORT", "ci_text", "k_text", "num", "p_text",
    "VERDICT_LEVELS", "answer_class", "claim_statements", "verdict_counts",
    "listed_imu_model", "table7_model_view", "table7_ratios", "table7_rows", "verdict_matrix", "verdict_rows",
    "diverged_runs", "package_versions", "study_setup",
    # HTML, PDF and files
    "CSS_FILE", "FIGURE_DPI", "LANDSCAPE_TEXT_WIDTH_IN", "TEMPLATE", "TEMPLATE_DIR", "WIDE_FIGURE_IN", "build_html",
    "png_data_uri", "write_pdf", "write_pdf_fallback", "read_tables", "write_report",
    # workflow wiring
    "AnalysisFiles", "canonical_json",
]
