"""The fully sequential indifference-zone procedure KN of Kim & Nelson (2001, ACM TOMACS 11(3)):
:func:`kn_step` on the draws so far (replayed from the first draw, so blocking does not matter) and
:func:`kn_batch` on many independent repetitions at once (coverage studies)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import ConfigError
from .inputs import _as_draws, _check_alpha, _check_delta_spec, _check_int
from .paired import _difference_variances, _margins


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

