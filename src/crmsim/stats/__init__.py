"""Paired statistics of Monte Carlo runs: which K is best, by how much, and how sure we are.

Input is the per-run results table (one row per run, as :func:`crmsim.results.load`
returns it).  A *paired block* is one IMU draw: the same ``draw`` id is the same IMU
realisation for every K (and every omega_r1) of a study, so the comparisons below
are within-draw (Friedman, Wilcoxon signed-rank, paired bootstrap).

Conventions
-----------
* Groups: by default one comparison per (trajectory, omega_r1_dps, imu_model) and
  measure (:data:`GROUP_KEYS`).  The *treatment* is the column compared within a
  group: ``K`` for the K comparison; ``omega_r1_dps`` for the same-K rate study.
* SINS (scheme 'sins') is a baseline and never part of a comparison; SRM is K = 0.
* A run whose status is not 'ok' is *diverged*.  A draw with a diverged run anywhere
  in the group is dropped from that group's block (for every treatment level, so all
  levels keep the same draws), and counted in ``n_draws_dropped_diverged``.  A draw
  that lacks a level or has a non-finite value for it is dropped and counted in
  ``n_draws_dropped_incomplete``.  Dropping diverged draws favours the level that
  diverged; the counts are reported so that a reader can judge it.
* Measures are magnitudes (non-negative), smaller is better; "best" is the level
  with the lowest median over the used draws.
* Values keep the unit of the measure (see :data:`PRIMARY_MEASURES` or the column
  suffix ``_m``, ``_mps``, ``_deg``, ``_rad``); p-values, probabilities and ratios
  are dimensionless; rates are in deg/s.

Every public function returns a tidy DataFrame (one row per test or per level),
with plain column types that :func:`write_parquet` stores as they are.

Note on the vs-best family: the best level is chosen from the same data that the
pairwise tests then use, so under a complete null (no difference at all) the
familywise rate of "some level is significantly worse than the best" is somewhat
above alpha (our simulations: about 0.05 for 3 levels, 0.07 for 5-8 and 0.08 for
12 levels at alpha = 0.05), while each single pre-specified Wilcoxon comparison and
the Friedman test hold their nominal rate.  The Friedman p-value is reported
next to every verdict for that reason.

Modules (one job each)
----------------------
This package re-exports their public names, so ``from crmsim import stats; stats.X(...)`` is the way to
call them; a test that patches a name must patch it in the module that uses it.

* :mod:`.measures`: the registered measures, their units, labels and theory counterparts;
* :mod:`.paired_tests`: Holm, Friedman and Wilcoxon on arrays, and the significance level :data:`ALPHA`;
* :mod:`.tables`: what every table shares (numbers as text, rows to a DataFrame, the Parquet file);
* :mod:`.blocks`: the paired blocks per group (:func:`paired_blocks`, :func:`reuse_blocks`);
* :mod:`.comparisons`: the Friedman and the pairwise-vs-best tables of the K comparison;
* :mod:`.bootstrap`: the paired bootstrap of the medians and P(level is best);
* :mod:`.rate`: the same-K rate study;
* :mod:`.claims`: the verdict table of the paper's claims (:func:`verdicts`);
* :mod:`.analysis`: every table at once (:func:`analyse`);
* :mod:`.theory_compare`: the theory's predictions and their comparison with the simulation.
"""
from __future__ import annotations

from ..verdicts import VerdictSettings
from .analysis import analyse
from .blocks import GROUP_KEYS, RATE_GROUP_KEYS, PairedBlock, comparison_rows, paired_blocks, reuse_blocks
from .bootstrap import MIN_RESAMPLES, argmin_probability, bootstrap_matrix, bootstrap_medians
from .claims import CLAIMS, VERDICT_COLUMNS, verdicts
from .comparisons import friedman_tests, pairwise_vs_best
from .measures import PRIMARY_MEASURES, THEORY_COLUMNS, Measure, measure_label, measure_unit, measure_values
from .paired_tests import ALPHA, friedman, holm, paired_wilcoxon
from .rate import rate_tests
from .tables import write_parquet
from .theory_compare import theory_predictions, theory_vs_simulation

__all__ = [
    # settings and measures
    "ALPHA", "CLAIMS", "GROUP_KEYS", "MIN_RESAMPLES", "PRIMARY_MEASURES", "RATE_GROUP_KEYS", "THEORY_COLUMNS",
    "VERDICT_COLUMNS", "Measure", "VerdictSettings", "measure_label", "measure_unit", "measure_values",
    # tests on arrays and paired blocks
    "friedman", "holm", "paired_wilcoxon", "PairedBlock", "comparison_rows", "paired_blocks", "reuse_blocks",
    # tables
    "analyse", "argmin_probability", "bootstrap_matrix", "bootstrap_medians", "friedman_tests",
    "pairwise_vs_best", "rate_tests", "verdicts", "write_parquet",
    # theory against simulation
    "theory_predictions", "theory_vs_simulation",
]
