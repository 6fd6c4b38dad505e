"""Sequential screening at planned looks (:class:`Looks`): :func:`screen_batch` for the claim "the best
alternative is in C" and :func:`select_batch` for selecting the best without a claim.  Each look screens
out every alternative a survivor beats by a one-sided paired t bound at alpha / (looks (k - 1)) and tests
the survivors for equivalence (paired TOST, intersection-union)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..config import round_bounds
from ..errors import ConfigError
from .inputs import _as_draws, _check_alpha, _check_delta_spec, _check_int
from .paired import _difference_variances, _margins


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
    from scipy import stats as sps  # on first use: the DAG build imports this module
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
    from scipy import stats as sps  # on first use: the DAG build imports this module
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
    def decide(alive, equiv):
        in_c = (alive & in_claim).any(axis=1)
        out_c = (alive & ~in_claim).any(axis=1)
        return np.select([~out_c, out_c & ~in_c, out_c & in_c & equiv], [1, 2, 3], 0)

    return _run_looks(Y, delta, alpha / looks.planned, looks, decide, undecided=4)


def _run_looks(Y: np.ndarray, delta, a: float, looks: Looks, decide, undecided: int) -> ScreenBatch:
    """The looks of a sequential screening: at each look the beaten alternatives go (:func:`_look`, at a),
    then ``decide(alive, equiv)`` gives every repetition still open its outcome code (0: still open); at
    the last look those still open get ``undecided``."""
    R, n, k = Y.shape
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
        status[act] = decide(alive, equiv)[act]
    if looks.final(n):
        status[status == 0] = undecided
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
    def decide(alive, equiv):
        one = alive.sum(axis=1) == 1
        return np.select([one, ~one & equiv], [1, 2], 0)

    return _run_looks(Y, delta, _check_alpha(alpha) / looks.planned, looks, decide, undecided=3)

