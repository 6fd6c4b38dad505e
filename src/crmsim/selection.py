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
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations
from typing import Iterable, NamedTuple, Sequence

import numpy as np
from scipy import stats as sps
from statsmodels.stats.multitest import multipletests
from statsmodels.stats.power import TTestPower
from statsmodels.stats.weightstats import ttost_paired

from .config import round_bounds
from .errors import ConfigError

__all__ = [
    "Margin", "resolve_delta", "kn_eta", "KNResult", "KNBatch", "kn_step", "kn_batch",
    "SubsetResult", "subset_select", "subset_batch", "TostResult", "tost_paired",
    "EquivalenceResult", "equivalence_test", "draws_to_detect", "draws_to_show_equivalence",
    "draws_to_decide", "verdict", "VERDICTS", "Looks", "SCREEN_STATUS", "ScreenBatch", "screen_batch",
]

#: The four verdicts of :func:`verdict`.
VERDICTS = ("yes", "no", "equivalent", "undecided")

#: Largest sample size the power helpers search before answering "infinite".
_N_SEARCH_MAX = 10**8


# ----------------------------------------------------------------------------- inputs
@dataclass(frozen=True)
class Margin:
    """Indifference margin: ``absolute`` (unit of the measure) and/or ``relative``.

    ``relative`` is a fraction of the best level (the smallest sample mean).  With both
    given the larger margin is used.  At least one must be given; each must be > 0.
    """

    absolute: float | None = None
    relative: float | None = None

    def __post_init__(self):
        if self.absolute is None and self.relative is None:
            raise ConfigError("delta", self, "Margin(absolute=...) and/or Margin(relative=...)")
        for name, v in (("delta.absolute", self.absolute), ("delta.relative", self.relative)):
            if v is not None and not (isinstance(v, (int, float, np.floating, np.integer))
                                      and math.isfinite(v) and v > 0):
                raise ConfigError(name, v, "a finite number > 0, or None")

    def value(self, best_level: float) -> float:
        """The margin for a best level (smallest mean) ``best_level``."""
        vals = []
        if self.absolute is not None:
            vals.append(float(self.absolute))
        if self.relative is not None:
            rel = float(self.relative) * float(best_level)
            if self.absolute is None and not (math.isfinite(rel) and rel > 0):
                raise ConfigError("delta.relative", self.relative,
                                  f"a relative margin needs a positive best level (got {best_level!r})")
            if math.isfinite(rel):
                vals.append(rel)
        return max(vals)

    def describe(self) -> str:
        parts = []
        if self.absolute is not None:
            parts.append(f"{self.absolute:g} absolute")
        if self.relative is not None:
            parts.append(f"{100 * self.relative:g} % of the best level")
        return " or ".join(parts) + (" (the larger)" if len(parts) == 2 else "")


def _check_delta_spec(delta, *, allow_zero: bool = False):
    if isinstance(delta, Margin):
        return delta
    ok = isinstance(delta, (int, float, np.floating, np.integer)) and not isinstance(delta, bool)
    if ok:
        d = float(delta)
        ok = math.isfinite(d) and (d > 0 or (allow_zero and d == 0))
    if not ok:
        lo = ">= 0" if allow_zero else "> 0"
        raise ConfigError("delta", delta, f"a finite number {lo} (absolute margin) or a Margin")
    return float(delta)


def resolve_delta(delta, best_level: float) -> float:
    """Margin value: ``delta`` itself if a number, else ``Margin.value(best_level)``."""
    spec = _check_delta_spec(delta, allow_zero=True)
    return spec.value(best_level) if isinstance(spec, Margin) else spec


def _check_alpha(alpha) -> float:
    ok = isinstance(alpha, (int, float, np.floating)) and not isinstance(alpha, bool)
    if not ok or not (0.0 < float(alpha) <= 0.5):
        raise ConfigError("alpha", alpha, "a number in (0, 0.5]")
    return float(alpha)


def _check_int(field: str, v, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or int(v) < lo:
        raise ConfigError(field, v, f"an integer >= {lo}")
    return int(v)


def _as_draws(y, *, ndim: int = 2, allow_nan: bool = False) -> np.ndarray:
    try:
        a = np.asarray(y, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError("y", type(y).__name__, "a numeric array y[draw, alternative]") from None
    if a.ndim != ndim:
        shape = "y[draw, alternative]" if ndim == 2 else "y[repetition, draw, alternative]"
        raise ConfigError("y", f"array of shape {a.shape}", f"a {ndim}-D array {shape}")
    if a.shape[-1] < 2:
        raise ConfigError("y", f"{a.shape[-1]} alternative(s)", "at least 2 alternatives (columns)")
    if a.shape[-2] < 2:
        raise ConfigError("y", f"{a.shape[-2]} draw(s)", "at least 2 draws (rows)")
    if not allow_nan and not np.isfinite(a).all():
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ConfigError("y", f"non-finite value at index {tuple(int(b) for b in bad)}",
                          "finite values only")
    return a


def _pct(alpha: float) -> str:
    return f"{100 * (1 - alpha):g} %"


def _fmt_set(labels) -> str:
    """Labels in braces; float labels (K values) compactly: 2, -0.5, 0.3333 rather than 2.0, 0.3333333333."""
    return "{" + ", ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in labels) + "}"


def _fmt_delta(delta: float, unit: str) -> str:
    return f"{delta:.3g}" + (f" {unit}" if unit else "")


# ------------------------------------------------------------------------------- KN
def kn_eta(alpha: float, k: int, n0: int) -> float:
    """KN constant eta = ((2 alpha / (k - 1))^(-2/(n0 - 1)) - 1) / 2 (Kim & Nelson 2001)."""
    return 0.5 * ((2.0 * alpha / (k - 1)) ** (-2.0 / (n0 - 1)) - 1.0)


class KNBatch(NamedTuple):
    """KN on many independent repetitions at once (arrays over repetitions ``r``).

    ``done[r]``: the procedure stopped within the given draws; ``selected[r]`` its pick
    (-1 if not done); ``n_draws[r]``: stage reached (draws used by the last survivors);
    ``alive[r, i]``: alternative i still in contention at that stage (for a finished
    run: the set that entered its last stage); ``eliminated_at[r, i]``: stage at which i
    was eliminated (0 = never); ``n_bound[r]``: KN's last possible stage
    max_i N_i + 1, fixed by the first stage; ``delta[r]``: the margin used.
    """

    done: np.ndarray
    selected: np.ndarray
    n_draws: np.ndarray
    alive: np.ndarray
    eliminated_at: np.ndarray
    n_bound: np.ndarray
    delta: np.ndarray
    eta: float
    h2: float


def _margins(delta, means: np.ndarray) -> np.ndarray:
    """delta per repetition (R,): absolute as given, or a Margin resolved at each repetition's best mean."""
    if isinstance(delta, Margin):
        return np.array([delta.value(v) for v in means.min(axis=1)])
    return np.full(means.shape[0], float(delta))


def _difference_variances(Y: np.ndarray, means: np.ndarray) -> np.ndarray:
    """S^2_il (R, k, k): sample variances of the paired differences y_i - y_l over the draws of Y (R, n, k)."""
    dev = Y - means[:, None, :]
    cov = np.einsum("rni,rnj->rij", dev, dev) / (Y.shape[1] - 1)
    var = np.einsum("rii->ri", cov)
    return np.maximum(var[:, :, None] + var[:, None, :] - 2.0 * cov, 0.0)


def _kn_core(Y: np.ndarray, delta, n0: int, h2: float, eta: float) -> KNBatch:
    R, n, k = Y.shape
    first = Y[:, :n0, :]
    m0 = first.mean(axis=1)                                        # (R, k)
    dl = _margins(delta, m0)
    S2 = _difference_variances(first, m0)                          # S^2_il (R, k, k)
    coef = h2 * S2 / dl[:, None, None] ** 2                          # h^2 S^2_il / delta^2
    n_bound = np.floor(coef).reshape(R, -1).max(axis=1).astype(np.int64) + 1
    csum = np.cumsum(np.where(np.isnan(Y), 0.0, Y), axis=1)

    alive = np.ones((R, k), dtype=bool)
    done = np.zeros(R, dtype=bool)
    selected = np.full(R, -1, dtype=np.int64)
    n_draws = np.full(R, n, dtype=np.int64)
    elim = np.zeros((R, k), dtype=np.int64)
    for r in range(n0, n + 1):
        act = ~done
        if not act.any():
            break
        m = csum[:, r - 1, :] / r
        final = act & (r >= n_bound)
        if final.any():                       # last stage: pick the best mean among survivors
            pick = np.where(alive, m, np.inf).argmin(axis=1)
            selected[final] = pick[final]
            n_draws[final] = r
            done |= final
        scr = act & ~final
        if not scr.any():
            continue
        W = np.maximum(0.0, dl[:, None, None] / (2.0 * r) * (coef - r))
        ok = (m[:, :, None] <= m[:, None, :] + W) | ~alive[:, None, :]
        keep = alive & ok.all(axis=2)
        newly = scr[:, None] & alive & ~keep
        elim[newly] = r
        alive = np.where(scr[:, None], keep, alive)
        one = scr & (alive.sum(axis=1) == 1)
        if one.any():
            selected[one] = alive[one].argmax(axis=1)
            n_draws[one] = r
            done |= one
    return KNBatch(done, selected, n_draws, alive, elim, n_bound, dl, float(eta), float(h2))


def _kn_setup(alpha, n0, k, eta):
    alpha = _check_alpha(alpha)
    n0 = _check_int("n0", n0, 2)
    if eta is None:
        eta = kn_eta(alpha, k, n0)
    elif not (isinstance(eta, (int, float, np.floating)) and math.isfinite(eta) and eta > 0):
        raise ConfigError("eta", eta, "None (the KN formula) or a finite number > 0")
    return alpha, n0, float(eta), 2.0 * float(eta) * (n0 - 1)


def kn_batch(y, delta, alpha: float = 0.05, n0: int = 10, *, eta: float | None = None) -> KNBatch:
    """KN (Kim & Nelson 2001) on ``y[repetition, draw, alternative]``, vectorised.

    Each repetition is an independent run of the procedure on its own draws; this is
    the entry point for coverage studies.  ``eta`` overrides the KN constant (for
    sensitivity checks and the tests' deliberately broken variant); None = the formula.
    All values must be finite.  See :func:`kn_step` for the procedure.
    """
    Y = _as_draws(y, ndim=3)
    delta = _check_delta_spec(delta)
    alpha, n0, eta, h2 = _kn_setup(alpha, n0, Y.shape[2], eta)
    if Y.shape[1] < n0:
        raise ConfigError("y", f"{Y.shape[1]} draws", f"at least n0 = {n0} draws")
    return _kn_core(Y, delta, n0, h2, eta)


@dataclass(frozen=True)
class KNResult:
    """State of the KN procedure after the draws given to :func:`kn_step`.

    ``status``: ``"selected"`` (stopped: one survivor left, or KN's last stage
    ``n_bound`` reached and the best mean picked), ``"open"`` (the draws ran out first:
    give it more), ``"undecided"`` (``max_draws`` reached first).  ``survivors``: the
    alternatives in contention at stage ``n_draws`` (for a finished run, the set that
    entered the last stage; ``selected`` is then one of them).  ``eliminated_at[i]``: the
    stage (draw count) at which i was eliminated, None if it survived.
    ``means``: sample means over each alternative's own draws (up to its elimination).
    ``draws_more``: draws after ``n_draws`` that KN may still take (0 when selected).
    """

    status: str
    survivors: tuple[int, ...]
    selected: int | None
    n_draws: int
    n_bound: int
    eliminated_at: tuple[int | None, ...]
    means: tuple[float, ...]
    delta: float
    alpha: float
    n0: int
    eta: float
    h2: float

    @property
    def done(self) -> bool:
        return self.status == "selected"

    @property
    def draws_more(self) -> int:
        return 0 if self.done else max(0, self.n_bound - self.n_draws)


def kn_step(y, delta, alpha: float = 0.05, n0: int = 10, max_draws: int | None = None,
            *, eta: float | None = None) -> KNResult:
    """Run (or resume) KN on the draws so far ``y[draw, alternative]``; minimisation.

    The procedure (Kim & Nelson 2001, with c = 1), for k alternatives:

    1. First stage: the first ``n0`` draws of every alternative.  S^2_il = sample
       variance of the paired differences y_i - y_l over them; eta from :func:`kn_eta`;
       h^2 = 2 eta (n0 - 1); N_il = floor(h^2 S^2_il / delta^2); last stage
       ``n_bound`` = max N_il + 1.
    2. At stage r = n0, n0 + 1, ... (r draws of each survivor), if r >= n_bound pick
       the survivor with the smallest mean and stop; otherwise keep survivor i iff
       mean_i(r) <= mean_l(r) + W_il(r) for every survivor l, with
       W_il(r) = max(0, delta / (2 r) * (h^2 S^2_il / delta^2 - r)); stop when one is
       left.

    Deterministic: the answer depends on the rows only, and ``y[:n]`` after blocks of
    any size gives the same answer.  An eliminated alternative's later draws are not
    used and may be NaN (the workflow need not simulate it any more); a NaN where a
    draw is used raises ConfigError.  ``max_draws`` (>= n0) truncates: if the
    procedure has not stopped by stage ``max_draws`` the status is ``"undecided"``
    (rows beyond it are ignored).  A relative margin is evaluated on the first-stage
    means.  ``eta`` overrides the KN constant (tests, sensitivity only).
    """
    Y = _as_draws(y, allow_nan=True)
    n, k = Y.shape
    delta_spec = _check_delta_spec(delta)
    alpha, n0, eta, h2 = _kn_setup(alpha, n0, k, eta)
    if max_draws is not None:
        max_draws = _check_int("max_draws", max_draws, n0)
        Y = Y[:max_draws]
        n = Y.shape[0]
    if n < n0:
        raise ConfigError("y", f"{n} draws", f"at least n0 = {n0} draws (the first stage)")
    if not np.isfinite(Y[:n0]).all():
        bad = np.argwhere(~np.isfinite(Y[:n0]))[0]
        raise ConfigError("y", f"non-finite value at draw {bad[0]}, alternative {bad[1]}",
                          "finite values in the first stage (first n0 draws)")
    b = _kn_core(Y[None], delta_spec, n0, h2, eta)
    elim = b.eliminated_at[0]
    n_used = int(b.n_draws[0])
    used_to = np.where(elim > 0, elim, n_used)           # draws each alternative used
    rows = np.arange(n)[:, None]
    bad = (rows < used_to[None, :]) & ~np.isfinite(Y)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise ConfigError("y", f"non-finite value at draw {i}, alternative {j}",
                          "finite values wherever the alternative is still in contention")
    means = tuple(float(Y[: used_to[j], j].mean()) for j in range(k))
    if b.done[0]:
        status = "selected"
    elif max_draws is not None and n == max_draws:
        status = "undecided"
    else:
        status = "open"
    return KNResult(
        status=status,
        survivors=tuple(int(i) for i in np.flatnonzero(b.alive[0])),
        selected=int(b.selected[0]) if b.done[0] else None,
        n_draws=n_used,
        n_bound=int(b.n_bound[0]),
        eliminated_at=tuple(int(e) if e > 0 else None for e in elim),
        means=means,
        delta=float(b.delta[0]),
        alpha=alpha,
        n0=n0,
        eta=eta,
        h2=h2,
    )


# --------------------------------------------------------------------------- subset
@dataclass(frozen=True)
class SubsetResult:
    """Subset from :func:`subset_select`: ``subset`` contains the best w.p. >= 1 - alpha."""

    subset: tuple[int, ...]
    n_draws: int
    means: tuple[float, ...]
    t_quantile: float
    delta: float
    alpha: float


def _subset_core(Y: np.ndarray, alpha: float, delta):
    R, n, k = Y.shape
    m = Y.mean(axis=1)
    dl = _margins(delta, m)
    S2 = _difference_variances(Y, m)
    t = float(sps.t.ppf(1.0 - alpha / (k - 1), n - 1))
    W = np.maximum(t * np.sqrt(S2 / n) - dl[:, None, None], 0.0)
    keep = (m[:, :, None] <= m[:, None, :] + W).all(axis=2)
    return keep, m, t, dl


def subset_batch(y, alpha: float = 0.05, delta=0.0) -> np.ndarray:
    """:func:`subset_select` on ``y[repetition, draw, alternative]``: boolean mask (R, k)."""
    Y = _as_draws(y, ndim=3)
    alpha = _check_alpha(alpha)
    delta = _check_delta_spec(delta, allow_zero=True)
    return _subset_core(Y, alpha, delta)[0]


def subset_select(y, alpha: float = 0.05, delta=0.0) -> SubsetResult:
    """Screening subset of ``y[draw, alternative]`` that contains the best (smallest mean).

    After Nelson, Swann, Goldsman & Song (2001), CRN form: with n draws, sample means
    m_i, S^2_il the sample variance of the paired differences y_i - y_l, and
    t = t(1 - alpha/(k - 1), n - 1) (Bonferroni), keep i iff for every l != i
    m_i <= m_l + max(0, t S_il / sqrt(n) - delta).

    ``delta = 0`` (default): P(best in subset) >= 1 - alpha whatever the means and the
    correlation of the columns (normal rows).  ``delta > 0`` shrinks the subset; the
    guarantee then needs the best to be at least ``delta`` better than every other.
    A fixed-sample procedure: call it once at the planned number of draws.
    """
    Y = _as_draws(y)
    alpha = _check_alpha(alpha)
    delta = _check_delta_spec(delta, allow_zero=True)
    keep, m, t, dl = _subset_core(Y[None], alpha, delta)
    return SubsetResult(tuple(int(i) for i in np.flatnonzero(keep[0])), Y.shape[0],
                        tuple(float(v) for v in m[0]), t, float(dl[0]), alpha)


# ---------------------------------------------------------------------- equivalence
@dataclass(frozen=True)
class TostResult:
    """Paired TOST of |mean(y_j - y_i)| < delta: ``equivalent`` iff ``pvalue < alpha``."""

    i: int
    j: int
    diff: float
    pvalue: float
    delta: float
    alpha: float
    equivalent: bool


def _tost_p(d: np.ndarray, delta: float) -> float:
    if np.ptp(d) == 0.0:                     # no spread: the mean difference is exact
        return 0.0 if abs(float(d[0])) < delta else 1.0
    p = ttost_paired(d, np.zeros_like(d), -delta, delta)[0]
    return float(p)


def tost_paired(y, i: int, j: int, delta, alpha: float = 0.05) -> TostResult:
    """Paired TOST (Schuirmann 1987) that alternatives j and i are within +-delta.

    H0: |mu_j - mu_i| >= delta against H1: |mu_j - mu_i| < delta, on the paired
    differences y[:, j] - y[:, i], with statsmodels' ``ttost_paired``.  A relative
    margin uses the smaller of the two sample means as the best level.
    """
    Y = _as_draws(y)
    alpha = _check_alpha(alpha)
    spec = _check_delta_spec(delta)
    k = Y.shape[1]
    for f, v in (("i", i), ("j", j)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 <= v < k or i == j:
            raise ConfigError(f, v, f"two different column indices in [0, {k - 1}]")
    dl = resolve_delta(spec, min(Y[:, i].mean(), Y[:, j].mean()))
    d = Y[:, j] - Y[:, i]
    p = _tost_p(d, dl)
    return TostResult(int(i), int(j), float(d.mean()), p, dl, alpha, p < alpha)


@dataclass(frozen=True)
class EquivalenceResult:
    """All pairs among ``members`` tested by paired TOST, p-values corrected together.

    ``all_equivalent``: every pair rejected non-equivalence after the correction,
    i.e. every two members are within +-delta of each other.
    """

    members: tuple[int, ...]
    pairs: tuple[tuple[int, int], ...]
    diffs: tuple[float, ...]
    pvalues: tuple[float, ...]
    pvalues_adjusted: tuple[float, ...]
    equivalent: tuple[bool, ...]
    all_equivalent: bool
    delta: float
    alpha: float
    correction: str


def equivalence_test(y, members: Sequence[int] | None, delta, alpha: float = 0.05,
                     correction: str = "holm") -> EquivalenceResult:
    """Paired TOST of every pair in ``members`` (default: all columns), corrected.

    ``correction`` is a statsmodels ``multipletests`` method (default ``"holm"``,
    Holm 1979), applied to the TOST p-values of the m = s(s - 1)/2 pairs, so that the
    per-pair statements "i and j are within +-delta" hold together at familywise rate
    alpha.  ``"none"`` is also accepted: for the joint claim "all pairs are within
    +-delta" alone, the uncorrected tests are already a level-alpha intersection-union
    test (Berger 1982), so Holm is the conservative choice.  A relative margin uses the
    smallest sample mean among the members as the best level.
    """
    Y = _as_draws(y)
    alpha = _check_alpha(alpha)
    spec = _check_delta_spec(delta)
    k = Y.shape[1]
    mem = tuple(range(k)) if members is None else tuple(int(v) for v in members)
    if len(mem) < 2 or len(set(mem)) != len(mem) or not all(0 <= v < k for v in mem):
        raise ConfigError("members", members, f"at least 2 different column indices in [0, {k - 1}]")
    dl = resolve_delta(spec, float(Y[:, list(mem)].mean(axis=0).min()))
    pairs = tuple(combinations(sorted(mem), 2))
    diffs, ps = [], []
    for a, b in pairs:
        d = Y[:, b] - Y[:, a]
        diffs.append(float(d.mean()))
        ps.append(_tost_p(d, dl))
    if correction == "none" or len(ps) == 1:
        padj = list(ps)
        rej = [p < alpha for p in ps]
    else:
        try:
            rej_a, padj_a, _, _ = multipletests(ps, alpha=alpha, method=correction)
        except ValueError:
            raise ConfigError("correction", correction,
                              "'none' or a statsmodels multipletests method, e.g. 'holm'") from None
        padj = [float(v) for v in padj_a]
        rej = [bool(v) for v in rej_a]
    return EquivalenceResult(mem, pairs, tuple(diffs), tuple(ps), tuple(padj), tuple(rej),
                             all(rej), dl, alpha, correction)


# ------------------------------------------------------------------- sequential screening
@dataclass(frozen=True)
class Looks:
    """When a study's verdicts are looked at.

    ``block`` None: once, at the draws present (a study of fixed size; ``max_draws``, if
    given, truncates).  Otherwise after each round of a sequential study (crmsim.sequential):
    round r holds round(block growth^r) draws, so the looks are block, block (1 + growth),
    ... and max_draws itself (``growth`` 1: every ``block`` draws; crmsim.config.round_bounds).
    """

    max_draws: int | None = None
    block: int | None = None
    growth: float = 1.0

    def __post_init__(self):
        if self.max_draws is not None:
            _check_int("max_draws", self.max_draws, 2)
        if self.block is not None:
            _check_int("block", self.block, 2)
            if self.max_draws is None or self.max_draws < self.block:
                raise ConfigError("max_draws", self.max_draws, f"an integer >= block = {self.block}")
        g = self.growth
        if isinstance(g, bool) or not isinstance(g, (int, float, np.floating)) or not 1.0 <= float(g) <= 10.0:
            raise ConfigError("growth", g, "a number in [1, 10]")

    def bounds(self) -> tuple[int, ...]:
        """Draw counts at the end of each round: the looks a sequential study may take (last: max_draws)."""
        if self.block is None:
            return () if self.max_draws is None else (int(self.max_draws),)
        return round_bounds(int(self.block), int(self.max_draws), float(self.growth))

    @property
    def planned(self) -> int:
        """Number of looks the study may take (the Bonferroni divisor of every look's error rate)."""
        return 1 if self.block is None else len(self.bounds())

    def points(self, n: int) -> tuple[int, ...]:
        """The looks (draw counts) that ``n`` draws present have reached, in order."""
        if self.block is None:
            return (n if self.max_draws is None else min(n, int(self.max_draws)),)
        return tuple(p for p in self.bounds() if p <= n)

    def final(self, n: int) -> bool:
        """True when ``n`` draws reach the last look (no more draws will come)."""
        return self.block is None or n >= int(self.max_draws)


#: Outcome codes of :func:`screen_batch` (index = code).
SCREEN_STATUS = ("open", "yes", "no", "equivalent", "undecided")


class ScreenBatch(NamedTuple):
    """:func:`screen_batch` per repetition ``r``: ``status[r]`` an index into
    :data:`SCREEN_STATUS`; ``n_draws[r]`` the look at which it was decided (or the last
    look reached); ``alive[r, i]`` the survivors then; ``eliminated_at[r, i]`` the look at
    which i was screened out (0 = never); ``delta[r]`` the margin at that look;
    ``alpha_look`` the error rate of each look (alpha / planned looks)."""

    status: np.ndarray
    n_draws: np.ndarray
    alive: np.ndarray
    eliminated_at: np.ndarray
    delta: np.ndarray
    alpha_look: float


def _tost_p_batch(dbar: np.ndarray, se: np.ndarray, delta: np.ndarray, df: int) -> np.ndarray:
    """TOST p-values max(P(T > (dbar + delta)/se), P(T > (delta - dbar)/se)) with T ~ t(df); se = 0 is exact."""
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = sps.t.sf((dbar + delta) / se, df)
        hi = sps.t.sf((delta - dbar) / se, df)
    p = np.maximum(lo, hi)
    exact = np.where(np.abs(dbar) < delta, 0.0, 1.0)
    return np.where(se > 0, p, exact)


def _look(Y: np.ndarray, alive: np.ndarray, act: np.ndarray, elim: np.ndarray, nl: int, a: float, delta):
    """One look at the first ``nl`` draws: screen out (in place, for the repetitions ``act``) every
    alternative a survivor beats by a one-sided paired t bound at a / (k - 1); return the survivors'
    means, the margin at this look and whether every pair of survivors is within it (paired TOST at a)."""
    k = Y.shape[2]
    X = np.where(alive[:, None, :], Y[:, :nl, :], 0.0)        # screened-out columns may be NaN later
    m = X.mean(axis=1)
    S2 = _difference_variances(X, m)
    se = np.sqrt(S2 / nl)
    t = float(sps.t.ppf(1.0 - a / (k - 1), nl - 1))
    beaten = ((m[:, :, None] > m[:, None, :] + t * se) & alive[:, None, :]).any(axis=2)
    newly = act[:, None] & alive & beaten
    elim[newly] = nl
    alive &= ~newly
    level = np.where(alive, m, np.inf).min(axis=1)
    d_look = _margins(delta, level[:, None])
    dbar = m[:, None, :] - m[:, :, None]                          # mean of y_j - y_i at [i, j]
    p = _tost_p_batch(dbar, se, d_look[:, None, None], nl - 1)
    pairs = alive[:, :, None] & alive[:, None, :] & np.triu(np.ones((k, k), dtype=bool), 1)
    equiv = np.where(pairs, p < a, True).all(axis=(1, 2))      # intersection-union: every pair within delta
    return m, d_look, equiv


def _screen_core(Y: np.ndarray, in_claim: np.ndarray, delta, alpha: float, looks: Looks) -> ScreenBatch:
    R, n, k = Y.shape
    a = alpha / looks.planned
    status = np.zeros(R, dtype=np.int64)
    n_draws = np.zeros(R, dtype=np.int64)
    alive = np.ones((R, k), dtype=bool)
    elim = np.zeros((R, k), dtype=np.int64)
    dl = np.full(R, np.nan)
    for nl in looks.points(n):
        act = status == 0
        if not act.any():
            break
        _, d_look, equiv = _look(Y, alive, act, elim, nl, a, delta)
        n_draws[act] = nl
        dl[act] = d_look[act]
        in_c = (alive & in_claim).any(axis=1)
        out_c = (alive & ~in_claim).any(axis=1)
        status[act & ~out_c] = 1
        status[act & out_c & ~in_c] = 2
        status[act & out_c & in_c & equiv] = 3
    if looks.final(n):
        status[status == 0] = 4
    return ScreenBatch(status, n_draws, alive, elim, dl, a)


def screen_batch(y, claim_mask, delta, alpha: float = 0.05, looks: Looks | None = None) -> ScreenBatch:
    """Sequential screening on ``y[repetition, draw, alternative]`` for the claim
    "the best alternative is in C" (``claim_mask[i]`` True for i in C), vectorised over
    repetitions (the entry point for coverage studies).  See :func:`screen_step`."""
    Y = _as_draws(y, ndim=3, allow_nan=True)
    mask = np.asarray(claim_mask, dtype=bool)
    if mask.shape != (Y.shape[2],) or not mask.any():
        raise ConfigError("claim", claim_mask, f"a mask over the {Y.shape[2]} alternatives with at least one True")
    looks = looks or Looks()
    if not looks.points(Y.shape[1]):
        raise ConfigError("y", f"{Y.shape[1]} draws", f"at least the first look ({looks.block} draws)")
    first = looks.points(Y.shape[1])[0]
    if not np.isfinite(Y[:, :first]).all():
        raise ConfigError("y", "a non-finite value before the first look", "finite values up to the first look")
    return _screen_core(Y, mask, _check_delta_spec(delta), _check_alpha(alpha), looks)


#: Outcome codes of :func:`select_batch` (index = code): still open; one alternative left (the best);
#: the survivors all within the margin of each other; the last look reached with neither.
SELECT_STATUS = ("open", "best", "within_delta", "undecided")


def select_batch(y, delta, alpha: float = 0.05, looks: Looks | None = None) -> ScreenBatch:
    """Select the best alternative (smallest mean) of ``y[repetition, draw, alternative]`` by the same
    sequential screening as :func:`screen_batch`, without a claim: stop when one alternative is left
    ('best') or when every pair of survivors is within ``delta`` by paired TOST ('within_delta').

    The survivors contain the best alternative with probability >= 1 - alpha at every look (the
    elimination is the one of the claim procedure: each look, each pair, at alpha / (L (k - 1))), so the
    set is a valid selection also when the looks stop early (a run budget spent).  ``status`` indexes
    :data:`SELECT_STATUS`; the other fields as in :class:`ScreenBatch`.
    """
    Y = _as_draws(y, ndim=3, allow_nan=True)
    if Y.shape[2] < 2:
        raise ConfigError("y", f"{Y.shape[2]} alternative(s)", "at least 2 alternatives to select from")
    looks = looks or Looks()
    points = looks.points(Y.shape[1])
    if not points:
        raise ConfigError("y", f"{Y.shape[1]} draws", f"at least the first look ({looks.block} draws)")
    if not np.isfinite(Y[:, :points[0]]).all():
        raise ConfigError("y", "a non-finite value before the first look", "finite values up to the first look")
    delta = _check_delta_spec(delta)
    a = _check_alpha(alpha) / looks.planned
    R, n, k = Y.shape
    status = np.zeros(R, dtype=np.int64)
    n_draws = np.zeros(R, dtype=np.int64)
    alive = np.ones((R, k), dtype=bool)
    elim = np.zeros((R, k), dtype=np.int64)
    dl = np.full(R, np.nan)
    for nl in points:
        act = status == 0
        if not act.any():
            break
        _, d_look, equiv = _look(Y, alive, act, elim, nl, a, delta)
        n_draws[act] = nl
        dl[act] = d_look[act]
        one = alive.sum(axis=1) == 1
        status[act & one] = 1
        status[act & ~one & equiv] = 2
    if looks.final(n):
        status[status == 0] = 3
    return ScreenBatch(status, n_draws, alive, elim, dl, a)


# ---------------------------------------------------------------------------- power
def _check_power(power) -> float:
    if not (isinstance(power, (int, float, np.floating)) and 0.0 < float(power) < 1.0):
        raise ConfigError("power", power, "a number in (0, 1)")
    return float(power)


def _check_sd(sd) -> float:
    if not (isinstance(sd, (int, float, np.floating)) and math.isfinite(sd) and sd >= 0):
        raise ConfigError("sd_diff", sd, "a finite number >= 0")
    return float(sd)


def _one_sided_power(effect: float, n: int, alpha: float) -> float:
    if effect <= 0:
        return 0.0
    return float(TTestPower().power(effect_size=effect, nobs=n, alpha=alpha, alternative="larger"))


def _smallest_n(power_of_n, target: float) -> float:
    """Smallest integer n >= 2 with power_of_n(n) >= target (power increasing in n)."""
    if power_of_n(2) >= target:
        return 2
    lo, hi = 2, 4
    while power_of_n(hi) < target:
        lo, hi = hi, hi * 2
        if hi > _N_SEARCH_MAX:
            return math.inf
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if power_of_n(mid) >= target:
            hi = mid
        else:
            lo = mid
    return hi


def draws_to_detect(diff: float, sd_diff: float, alpha: float = 0.05, power: float = 0.8) -> float:
    """Paired draws for a one-sided paired t test at ``alpha`` to detect a mean
    difference ``|diff|`` with probability ``power`` (statsmodels ``TTestPower``).

    ``sd_diff`` is the standard deviation of the paired differences.  Returns an
    integer >= 2, or ``math.inf`` when ``diff`` is 0.
    """
    alpha, power, sd = _check_alpha(alpha), _check_power(power), _check_sd(sd_diff)
    diff = abs(float(diff))
    if diff == 0:
        return math.inf
    if sd == 0:
        return 2
    es = diff / sd
    return _smallest_n(lambda n: _one_sided_power(es, n, alpha), power)


def draws_to_show_equivalence(diff: float, sd_diff: float, delta: float, alpha: float = 0.05,
                              power: float = 0.8) -> float:
    """Paired draws for the TOST at ``alpha`` to show ``|mean difference| < delta`` with
    probability ``power`` when the true difference is ``diff`` (|diff| < delta).

    Uses the lower bound P(both one-sided tests reject) >= p_low + p_upp - 1, each a
    one-sided paired t power (statsmodels ``TTestPower``) for the distances
    delta + diff and delta - diff, so the number is on the safe side.  Returns
    ``math.inf`` when |diff| >= delta.
    """
    alpha, power, sd = _check_alpha(alpha), _check_power(power), _check_sd(sd_diff)
    delta = float(_check_delta_spec(delta))
    diff = abs(float(diff))
    if diff >= delta:
        return math.inf
    if sd == 0:
        return 2
    lo_es, hi_es = (delta + diff) / sd, (delta - diff) / sd
    return _smallest_n(lambda n: _one_sided_power(lo_es, n, alpha)
                       + _one_sided_power(hi_es, n, alpha) - 1.0, power)


def draws_to_decide(diff: float, sd_diff: float, delta: float, alpha: float = 0.05,
                    power: float = 0.8) -> float:
    """Draws that settle a paired comparison either way: the fewer of
    :func:`draws_to_detect` (a real difference) and :func:`draws_to_show_equivalence`
    (within +-delta), for the planning difference ``diff``."""
    return min(draws_to_detect(diff, sd_diff, alpha, power),
               draws_to_show_equivalence(diff, sd_diff, delta, alpha, power))


# -------------------------------------------------------------------------- verdict
def _cross_draws(Y, inside, outside, used, dl, a_pair, power) -> float:
    """Draws a power calculation says would settle every pair across C and not C (max over the pairs)."""
    n_pow = 0.0
    for i in inside:
        for j in outside:
            d = Y[:used, j] - Y[:used, i]
            n_pow = max(n_pow, draws_to_decide(float(d.mean()), float(d.std(ddof=1)), dl, a_pair, power))
    return n_pow


def _screen_verdict(Y, C, labels, spec, alpha, looks: Looks, name, unit, power, claim_s):
    """The 'screen' procedure of :func:`verdict`: (verdict, statement, survivors, draws used, delta, eq, needed)."""
    mask = np.zeros(Y.shape[1], dtype=bool)
    mask[sorted(C)] = True
    b = screen_batch(Y[None], mask, spec, alpha, looks)
    v = SCREEN_STATUS[int(b.status[0])]
    S = [int(i) for i in np.flatnonzero(b.alive[0])]
    used, dl, a = int(b.n_draws[0]), float(b.delta[0]), b.alpha_look
    pct = _pct(alpha)
    S_s, d_s = _fmt_set(labels[i] for i in S), _fmt_delta(dl, unit)
    look = (f"{looks.planned} looks, α/{looks.planned} each" if looks.planned > 1 else "one look")
    tail = f"(sequential screening, δ = {d_s}, α = {100 * alpha:g} %, {look}, {used} draws)"
    eq, needed = None, None
    if v == "yes":
        text = f"With probability ≥ {pct}, the best {name} is in {claim_s}: every {name} outside it is worse {tail}."
    elif v == "no":
        text = f"With probability ≥ {pct}, the best {name} is not in {claim_s}: it is in {S_s} {tail}."
    elif v == "equivalent":
        eq = equivalence_test(Y[:used][:, S], None, dl, a, "none")
        text = (f"With probability ≥ {pct}, the best {name} is in {S_s}, and these are all within ±{d_s} of "
                f"each other (paired TOST, intersection-union), so whether it is in {claim_s} does not matter "
                f"at this margin {tail}.")
    else:
        inside, outside = [i for i in S if i in C], [i for i in S if i not in C]
        n_pow = _cross_draws(Y, inside, outside, used, dl, a / max(1, len(inside) * len(outside)), power)
        needed = None if math.isinf(n_pow) else int(max(math.ceil(n_pow), used + 1))
        how = (f"at power {100 * power:g} %, about {needed} draws in all would decide it"
               if needed is not None else "no finite number of draws is predicted to decide it")
        text = (f"Undecided after {used} draws: the contenders {S_s} include {name} in and out of "
                f"{claim_s}; {how} {tail}.")
        v = "undecided"
    return v, text, S, used, dl, eq, needed


def verdict(y, claim: Iterable, delta, *, alpha: float = 0.05, procedure: str = "kn",
            n0: int = 10, max_draws: int | None = None, labels: Sequence | None = None,
            name: str = "K", unit: str = "", power: float = 0.8,
            correction: str = "holm", looks: Looks | None = None) -> tuple[str, dict]:
    """Verdict on the claim "the best alternative (smallest mean) is in the set C".

    ``y[draw, alternative]``: paired draws; ``labels``: one label per column (e.g. the
    K values, default 0..k-1); ``claim``: the labels in C.  ``procedure``:

    * ``"screen"``: :func:`screen_batch` at ``looks`` (default: one look at the draws
      present, truncated at ``max_draws``).  At each look every alternative that a
      surviving one beats by a one-sided paired t bound at alpha / (looks (k - 1)) is
      screened out for good; the verdict is ``yes`` / ``no`` as soon as the survivors lie
      inside / outside C, ``equivalent`` as soon as they straddle C and are all within
      +-delta of each other (paired TOST at alpha / looks for every pair: an
      intersection-union test), ``undecided`` when the last look passes without either.
      Guarantee unconditional (any means, any correlation; normal rows): the best is
      screened out at some look with probability <= alpha (Bonferroni over the looks and
      the k - 1 comparisons of the best).  No indifference-zone assumption, so an
      obviously worse K goes within a few draws whatever delta is; delta only settles
      near-ties.
    * ``"kn"``: :func:`kn_step` on the draws (``n0``, ``max_draws`` as there); the
      *contenders* S are its survivors.  Guarantee conditional on the best being at least
      delta better than every other (indifference zone).
    * ``"subset"``: :func:`subset_select` with delta = 0 on all the draws; S is the
      subset.  Guarantee unconditional (any configuration of the means).  Single-stage:
      call it once at the planned number of draws.

    Verdicts (``VERDICTS``):

    * ``yes``: S is inside C (every alternative outside C eliminated).  Since S contains
      the best with probability >= 1 - alpha, so does C.  Also ``yes`` when KN ran to its
      last stage ``n_bound`` with contenders in and out of C, they are not shown
      equivalent, and its pick is in C (KN's probability of correct selection).
    * ``no``: S and C are disjoint (every member of C eliminated); the same with the
      pick outside C.
    * ``equivalent``: S has members in and out of C, and every pair in S is within
      +-delta by paired TOST (:func:`equivalence_test`, ``correction`` across the pairs,
      level alpha): which of them is best does not matter at this margin.  The statement
      is then the TOST's (for KN, no claim on the best itself is made: KN's guarantee
      assumes the best is delta better than the rest, which the TOST contradicts; the
      subset screening's containment holds regardless).  For KN the TOST is done only at
      a final look (last stage reached, or ``max_draws``), never while the run is open,
      so that repeated looks do not inflate its error rate.
    * ``undecided``: otherwise: S straddles C and the draws ran out.  ``draws_needed``
      is the total number of draws that a power calculation (:func:`draws_to_decide` at
      ``power`` for every pair of contenders across C and not C, Bonferroni alpha over
      those pairs, the observed differences as planning values) says would decide it;
      for KN never more than its last stage ``n_bound``, at which it always decides.

    delta: a number (absolute margin, unit of the measure) or a :class:`Margin`
    (absolute and/or relative to the best level; with both, the larger margin is used).

    Returns ``(verdict, details)``; details has ``procedure``, ``verdict``, ``claim``,
    ``delta`` (value used), ``delta_spec``, ``alpha``, ``draws_used``, ``selected_set``
    (labels of S), ``selected`` (KN's pick or None), ``status`` (KN's status or
    ``"single-stage"``), ``draws_needed`` (undecided only, None if no finite number),
    ``equivalence`` (when the TOST was run: the pairs of labels, their corrected
    p-values, ``all_equivalent``, ``correction``; else None) and ``statement``, one sentence
    in words with the probability.
    """
    Y = _as_draws(y, allow_nan=(procedure == "kn"))
    k = Y.shape[1]
    labels = list(range(k)) if labels is None else list(labels)
    if len(labels) != k or len(set(labels)) != k:
        raise ConfigError("labels", labels, f"{k} different labels, one per column of y")
    claim_l = list(claim)
    if not claim_l or any(c not in labels for c in claim_l):
        raise ConfigError("claim", claim_l, f"a non-empty set of labels from {labels}")
    C = {labels.index(c) for c in claim_l}
    claim_s = _fmt_set(labels[i] for i in sorted(C))
    alpha = _check_alpha(alpha)
    power = _check_power(power)
    spec = _check_delta_spec(delta)
    pct = _pct(alpha)

    if procedure == "screen":
        if not np.isfinite(Y).all():
            _as_draws(Y)                                    # raises the NaN error
        v, text, S, used, dl, eq, needed = _screen_verdict(
            Y, C, labels, spec, alpha, looks or Looks(max_draws=max_draws), name, unit, power, claim_s)
        return v, _details(v, "sequential screening (Bonferroni over looks)", C, labels, dl, spec, alpha, used, S,
                           None, "screen", needed, eq, text)
    if procedure == "kn":
        res = kn_step(Y, spec, alpha, n0, max_draws)
        S, used, dl = list(res.survivors), res.n_draws, res.delta
        status, pick = res.status, res.selected
        proc = "KN procedure of Kim & Nelson 2001"
        final_look = status in ("selected", "undecided")
        cond = " if the best is at least δ better than every other"
    elif procedure == "subset":
        if not np.isfinite(Y).all():
            _as_draws(Y)                                    # raises the NaN error
        sub = subset_select(Y, alpha, 0.0)
        S, used, status, pick = list(sub.subset), sub.n_draws, "single-stage", None
        dl = resolve_delta(spec, min(sub.means))
        proc = "subset screening of Nelson et al. 2001"
        final_look = True
        cond = ""
    else:
        raise ConfigError("procedure", procedure, "'screen', 'kn' or 'subset'")

    S_s = _fmt_set(labels[i] for i in S)
    d_s = _fmt_delta(dl, unit)
    tail = f"({proc}, δ = {d_s}, α = {100 * alpha:g} %, {used} draws)"
    inside = [i for i in S if i in C]
    outside = [i for i in S if i not in C]
    eq = None
    needed = None
    if not outside:
        v = "yes"
        text = f"With probability ≥ {pct}, the best {name} is in {claim_s}{cond} {tail}."
    elif not inside:
        v = "no"
        text = (f"With probability ≥ {pct}, the best {name} is not in {claim_s}: it is in "
                f"{S_s}{cond} {tail}.")
    else:
        v = None
        if final_look:
            eq = equivalence_test(Y[:used][:, S], None, dl, alpha, correction)
            if eq.all_equivalent:
                v = "equivalent"
                corr = "Holm" if correction == "holm" else correction
                tost = f"paired TOST, {corr}, α = {100 * alpha:g} %"
                if procedure == "subset":
                    text = (f"With probability ≥ {pct}, the best {name} is in {S_s}, and these are "
                            f"all within ±{d_s} of each other ({tost}), so whether it is in "
                            f"{claim_s} does not matter at this margin {tail}.")
                else:
                    text = (f"The contenders {S_s} left by KN are all within ±{d_s} of each "
                            f"other ({tost}) and include {name} in and out of {claim_s}, so whether "
                            f"the best is in {claim_s} does not matter at this margin {tail}.")
        if v is None and status == "selected":
            v = "yes" if pick in C else "no"
            text = (f"With probability ≥ {pct}, the best {name} is {_fmt_set([labels[pick]])[1:-1]}{cond}, "
                    f"so it is {'' if v == 'yes' else 'not '}in {claim_s} {tail}.")
        if v is None:
            v = "undecided"
            n_pow = _cross_draws(Y, inside, outside, used, dl, alpha / (len(inside) * len(outside)), power)
            if procedure == "kn":
                n_pow = min(n_pow, res.n_bound)
            needed = None if math.isinf(n_pow) else int(max(math.ceil(n_pow), used + 1))
            how = (f"at power {100 * power:g} %, about {needed} draws in all would decide it"
                   if needed is not None else
                   "no finite number of draws is predicted to decide it")
            text = (f"Undecided after {used} draws: the contenders {S_s} include {name} in and "
                    f"out of {claim_s}; {how} {tail}.")
    return v, _details(v, proc, C, labels, dl, spec, alpha, used, S, pick, status, needed, eq, text)


def _details(v, proc, C, labels, dl, spec, alpha, used, S, pick, status, needed, eq, text) -> dict:
    return {
        "verdict": v,
        "procedure": proc,
        "claim": [labels[i] for i in sorted(C)],
        "delta": dl,
        "delta_spec": spec.describe() if isinstance(spec, Margin) else f"{spec:g} absolute",
        "alpha": alpha,
        "draws_used": int(used),
        "selected_set": [labels[i] for i in S],
        "selected": None if pick is None else labels[pick],
        "status": status,
        "draws_needed": needed,
        "equivalence": None if eq is None else {
            "pairs": [(labels[S[a]], labels[S[b]]) for a, b in eq.pairs],
            "pvalues_adjusted": list(eq.pvalues_adjusted),
            "all_equivalent": eq.all_equivalent,
            "correction": eq.correction,
        },
        "statement": text,
    }
