"""One verdict ('yes', 'no', 'equivalent', 'undecided') on the claim "the best alternative is in the set
C" by the sequential screening, KN or the subset screening, with one sentence in words stating the
probability (:func:`verdict`)."""
from __future__ import annotations

import math
from typing import Iterable, Sequence

import numpy as np

from ..errors import ConfigError
from .equivalence import equivalence_test
from .inputs import Margin, _as_draws, _check_alpha, _check_delta_spec, resolve_delta
from .kn import kn_step
from .power import _check_power, draws_to_decide
from .screening import SCREEN_STATUS, Looks, screen_batch
from .subset import subset_select


#: The four verdicts of :func:`verdict`.
VERDICTS = ("yes", "no", "equivalent", "undecided")


def _pct(alpha: float) -> str:
    return f"{100 * (1 - alpha):g} %"


def _fmt_set(labels) -> str:
    """Labels in braces; float labels (K values) compactly: 2, -0.5, 0.3333 rather than 2.0, 0.3333333333."""
    return "{" + ", ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in labels) + "}"


def _fmt_delta(delta: float, unit: str) -> str:
    return f"{delta:.3g}" + (f" {unit}" if unit else "")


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

