"""Ranking and selection of the best alternative (the best K) with stated error rates.

Input everywhere is a 2-D array ``y[draw, alternative]`` of *paired* observations of one
measure: row ``i`` holds the results of every alternative on the same IMU error
realisation (common random numbers, CRN), so the columns may be strongly correlated.
Smaller is better (a navigation error): the *best* alternative is the one with the
smallest true mean.  Nothing here reads files or depends on numba.

Procedures
----------
* :func:`kn_step` / :func:`kn_batch`: the fully sequential indifference-zone procedure
  KN of Kim & Nelson (2001, ACM TOMACS 11(3)).  It uses the variances of the pairwise
  *differences* from a first stage of ``n0`` draws, which is what makes it valid under
  CRN.  Its guarantee: if the best mean is at least ``delta`` below every other mean and
  the rows are multivariate normal, the probability of correct selection is >= 1 - alpha;
  and (the same argument) the best is never eliminated with probability >= 1 - alpha, so
  the survivors at *any* truncation contain the best with that probability.
  :func:`kn_step` is a pure function of the draws so far: the workflow can add draws in
  blocks and call it again; it replays the procedure from the first draw, so the answer
  after ``n`` draws does not depend on how the draws were blocked.
* :func:`subset_select` / :func:`subset_batch`: single-stage screening in the manner of
  Nelson, Swann, Goldsman & Song (2001, Operations Research 49(6)) with pairwise
  difference variances and a Bonferroni t quantile ``t(1 - alpha/(k-1), n-1)``.  With
  ``delta = 0`` the subset contains the best with probability >= 1 - alpha in *every*
  configuration of the means and any correlation between the columns (Bonferroni over
  the k - 1 comparisons of the best; each is a one-sided paired t bound); with
  ``delta > 0`` only when the best is at least ``delta`` better than the rest.
* :func:`tost_paired` / :func:`equivalence_test`: paired two one-sided tests (Schuirmann
  1987) of ``|mean_j - mean_i| < delta`` with statsmodels' ``ttost_paired``, and a
  multiple-comparison correction across pairs with statsmodels' ``multipletests``
  (Holm 1979 by default).
* :func:`draws_to_detect`, :func:`draws_to_show_equivalence`, :func:`draws_to_decide`:
  paired t sample sizes (statsmodels ``TTestPower``), used to say how many draws would
  settle an undecided comparison.
* :func:`verdict`: one verdict for the claim "the best alternative is in the set C".

Indifference margin ``delta``
-----------------------------
A float is an absolute margin in the unit of the measure.  :class:`Margin` gives an
absolute margin, a relative one (a fraction of the *best level*, the smallest sample
mean), or both, in which case the **larger** of the two is used.  Where the best level is
taken from: KN uses the first-stage (``n0`` draw) means, so that its boundaries are
fixed once the first stage is in (the procedure assumes a known ``delta``; a margin
estimated from 10-20 draws is an approximation the caller accepts by asking for a
relative margin); the subset screening and the equivalence tests use the means over the
draws they are given.

Errors
------
Bad inputs raise :class:`crmsim.errors.ConfigError` (a ``ValueError``) naming the field:
``delta``, ``alpha`` (must be in (0, 0.5]), ``y`` (2-D, at least 2 alternatives, finite),
``n0`` (integer >= 2), ``max_draws``, ``claim``.

Modules (one job each)
----------------------
This package re-exports their public names, so ``from crmsim import selection; selection.X(...)`` is the
way to call them; a test that patches a name must patch it in the module that uses it.

* :mod:`.inputs`: the checks of the margin, the error rate and the draws every procedure shares;
* :mod:`.paired`: the margin per repetition and the paired-difference variances the procedures compute alike;
* :mod:`.kn`: the KN procedure (:func:`kn_step`, :func:`kn_batch`);
* :mod:`.subset`: the single-stage subset screening (:func:`subset_select`, :func:`subset_batch`);
* :mod:`.equivalence`: paired TOST, one pair or all pairs corrected (:func:`tost_paired`,
  :func:`equivalence_test`);
* :mod:`.screening`: the sequential screening at planned looks (:class:`Looks`, :func:`screen_batch`,
  :func:`select_batch`);
* :mod:`.power`: paired t sample sizes (:func:`draws_to_detect`, :func:`draws_to_show_equivalence`,
  :func:`draws_to_decide`);
* :mod:`.claim`: the verdict on a claim (:func:`verdict`; the module is not named after the function,
  which would hide it).
"""
from __future__ import annotations

from .claim import VERDICTS, verdict
from .equivalence import EquivalenceResult, TostResult, equivalence_test, tost_paired
from .inputs import Margin, resolve_delta
from .kn import KNBatch, KNResult, kn_batch, kn_eta, kn_step
from .power import draws_to_decide, draws_to_detect, draws_to_show_equivalence
from .screening import SCREEN_STATUS, SELECT_STATUS, Looks, ScreenBatch, screen_batch, select_batch
from .screening import _tost_p_batch as _tost_p_batch  # tests/test_selection.py checks it against the TOST
from .subset import SubsetResult, subset_batch, subset_select

__all__ = [
    "Margin", "resolve_delta", "kn_eta", "KNResult", "KNBatch", "kn_step", "kn_batch",
    "SubsetResult", "subset_select", "subset_batch", "TostResult", "tost_paired",
    "EquivalenceResult", "equivalence_test", "draws_to_detect", "draws_to_show_equivalence",
    "draws_to_decide", "verdict", "VERDICTS", "Looks", "SCREEN_STATUS", "ScreenBatch", "screen_batch",
    "SELECT_STATUS", "select_batch",
]

