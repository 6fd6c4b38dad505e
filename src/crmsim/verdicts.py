"""The paper's claims, decided: yes / no / equivalent / undecided at stated error rates.

Each verdict is about the **mean** of one measure over paired draws (the same IMU
error realisation at every K of a group: common random numbers), judged by the
ranking-and-selection procedures of :mod:`crmsim.selection`:

* ``k2_or_k3_best`` ("K = 2 or 3 best"), per (trajectory, omega_r1, IMU model):
  by default the sequential screening of :func:`crmsim.selection.verdict`
  (``procedure: screen``; ``kn``: the KN procedure of Kim & Nelson 2001) on the K of
  the group, claim set {2, 3}.
* ``k_in_pm1_worse`` ("K in [-1, 1] worse"): the same procedure, claim set = the K
  outside [-1, 1]; ``yes`` means every tested K in [-1, 1] was screened out as worse.
* ``rate_above_20dps_hardly_matters``, per (trajectory, IMU model, K) over the rates
  >= 20 deg/s: ``yes`` if every pair of rates is within +-delta (paired TOST with
  Holm's correction), ``no`` if the largest paired difference exceeds delta
  significantly (one-sided paired t test of d - delta > 0, Bonferroni over the pairs),
  ``undecided`` otherwise, with the draws a power calculation says would decide it.

Looks: a sequential study looks at its verdicts after every block of draws
(:class:`crmsim.selection.Looks`); every test of every look is then at alpha divided
by the number of looks the study may take (Bonferroni), so the stated probability
holds however many looks were taken.

``delta`` is the indifference margin (:class:`VerdictSettings`): relative to the best
level and/or absolute, per measure, documented in config/config.yaml under ``verdicts``.
What each verdict means is spelled out in :func:`crmsim.selection.verdict` and in
docs/statistics.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
import pandas as pd

from . import selection
from .config import MIN_RATE_DPS

#: The claims, as worded in the verdict tables.
CLAIMS = {
    "k2_or_k3_best": "K = 2 or 3 best",
    "k_in_pm1_worse": "K in [-1, 1] worse",
    "rate_above_20dps_hardly_matters": "above 20 deg/s the rate hardly matters at fixed K",
}
DEFAULT_ALPHA = 0.05
#: First-stage draws of the KN procedure (its pairwise variances come from these).
DEFAULT_N0 = 10
#: Default indifference margin: 5 % of the best level.
DEFAULT_MARGIN = {"relative": 0.05}
#: Procedures for the K claims (crmsim.selection.verdict); the first is the default.
PROCEDURES = ("screen", "kn")


@dataclass(frozen=True)
class VerdictSettings:
    """Error rate, KN first stage and indifference margins (per measure; 'default' for the rest)."""

    alpha: float = DEFAULT_ALPHA
    n0: int = DEFAULT_N0
    margins: dict = field(default_factory=lambda: {"default": dict(DEFAULT_MARGIN)})
    power: float = 0.8
    procedure: str = PROCEDURES[0]

    @classmethod
    def from_config(cls, cfg: dict | None) -> "VerdictSettings":
        """From a validated config's ``verdicts`` block (absent keys take the defaults)."""
        block = (cfg or {}).get("verdicts") or {}
        margins = {"default": dict(DEFAULT_MARGIN)}
        margins.update({k: dict(v) for k, v in (block.get("margins") or {}).items()})
        return cls(alpha=float(block.get("alpha", DEFAULT_ALPHA)), n0=int(block.get("n0", DEFAULT_N0)),
                   margins=margins, procedure=str(block.get("procedure", PROCEDURES[0])))

    def margin(self, measure: str) -> selection.Margin:
        m = self.margins.get(measure, self.margins["default"])
        return selection.Margin(absolute=m.get("absolute"), relative=m.get("relative"))


def _fmt(x) -> str:
    return f"{float(x):.4g}"


def _set(levels) -> str:
    return "{" + ", ".join(_fmt(k) for k in levels) + "}"


def _row(verdict: str, details: dict) -> dict:
    return {"verdict": verdict, "reason": details["statement"], "procedure": details["procedure"],
            "delta": float(details["delta"]), "delta_spec": details["delta_spec"], "alpha": float(details["alpha"]),
            "draws_needed": details.get("draws_needed"),
            "selected_set": _set(details["selected_set"]) if details.get("selected_set") is not None else ""}


def na_row(reason: str) -> dict:
    return {"verdict": "n/a", "reason": reason, "procedure": "", "delta": float("nan"), "delta_spec": "",
            "alpha": float("nan"), "draws_needed": None, "selected_set": ""}


def k_claims(table: pd.DataFrame, measure: str, unit: str, settings: VerdictSettings,
             max_draws: int | None = None, looks: selection.Looks | None = None) -> dict[str, dict]:
    """Verdicts of the two K claims on one group's paired table (draws x K, measure values).

    ``max_draws``: the study's draw budget; ``looks``: its rounds if it is sequential
    (:class:`crmsim.selection.Looks`), None for a study of fixed size (one look)."""
    levels = [float(k) for k in table.columns]
    y = table.to_numpy(dtype=float)
    out = {}
    if len(levels) < 2:
        return {c: na_row(f"only one K tested (K = {_set(levels)})") for c in ("k2_or_k3_best", "k_in_pm1_worse")}
    first = settings.n0 if settings.procedure == "kn" else ((looks.block if looks else None) or 2)
    if len(y) < max(first, 2):
        return {c: na_row(f"{len(y)} complete draw(s), fewer than the first look ({first} draws)")
                for c in ("k2_or_k3_best", "k_in_pm1_worse")}
    sets = {
        "k2_or_k3_best": ([k for k in levels if math.isclose(k, 2.0) or math.isclose(k, 3.0)],
                          "neither K = 2 nor K = 3 tested"),
        "k_in_pm1_worse": ([k for k in levels if not -1.0 - 1e-12 <= k <= 1.0 + 1e-12],
                           "no K outside [-1, 1] tested"),
    }
    for claim, (members, missing) in sets.items():
        if not members:
            out[claim] = na_row(f"{missing} (K = {_set(levels)})")
            continue
        if claim == "k_in_pm1_worse" and len(members) == len(levels):
            out[claim] = na_row("no K in [-1, 1] tested")
            continue
        v, d = selection.verdict(y, members, settings.margin(measure), alpha=settings.alpha,
                                 procedure=settings.procedure, n0=settings.n0, max_draws=max_draws, labels=levels,
                                 unit=unit, power=settings.power, looks=looks)
        if v in ("yes", "no") and settings.procedure == "kn":
            v, d = _unless_equivalent(y, levels, members, v, d, settings, unit)
        out[claim] = _row(v, d)
    return out


def _unless_equivalent(y, levels, members, v, d, settings, unit: str):
    """A yes/no whose best losing K is within +-delta of the winner (paired TOST at alpha) is 'equivalent'.

    KN stops once the contenders are settled *in the indifference-zone sense*: any K
    within delta of the best counts as a correct pick.  When the best K of the losing
    side is in fact within delta of the winning side's best, the claim's answer does
    not matter at this margin, and saying yes or no would overstate it.
    """
    used = int(d["draws_used"])
    yy = y[:used]
    means = yy.mean(axis=0)
    inside = [i for i, k in enumerate(levels) if k in members]
    outside = [i for i in range(len(levels)) if i not in inside]
    win, lose = (inside, outside) if v == "yes" else (outside, inside)
    if not win or not lose:
        return v, d
    i = min(win, key=lambda j: means[j])
    j = min(lose, key=lambda j: means[j])
    t = selection.tost_paired(yy, i, j, d["delta"], settings.alpha)
    if not t.equivalent:
        return v, d
    margin = f"{d['delta']:.3g}" + (f" {unit}" if unit else "")
    text = (f"K = {_fmt(levels[i])} and K = {_fmt(levels[j])}, the best K in and out of {_set(members)}, are within "
            f"±{margin} of each other (paired TOST, p = {t.pvalue:.2g} < α = {100 * settings.alpha:g} %; "
            f"{d['procedure']}, {used} draws): whether the best K is in {_set(members)} does not matter at this "
            f"margin.")
    return "equivalent", {**d, "verdict": "equivalent", "statement": text}


def noise_floor(table: pd.DataFrame, unit: str) -> dict[str, dict]:
    """A noise arm (noise alone, no constant error) is not judged: the K-value method is about how K
    suppresses the constant errors, and the noise arm is the floor under them. Both K claims get 'n/a'
    with the floor's range across K."""
    means = table.to_numpy(dtype=float).mean(axis=0)
    reason = (f"noise arm (noise alone): the floor under the constant-error arm, mean {np.min(means):.3g}–"
              f"{np.max(means):.3g} {unit} across K = {_set(table.columns)} ({len(table)} draws); the K claims are "
              f"judged on the total and constants arms")
    return {c: na_row(reason) for c in ("k2_or_k3_best", "k_in_pm1_worse")}


def noise_floor_rate(table: pd.DataFrame, unit: str) -> dict:
    """The rate claim on a noise arm: 'n/a', with the floor's range across the rates (see :func:`noise_floor`)."""
    means = table.to_numpy(dtype=float).mean(axis=0)
    return na_row(f"noise arm (noise alone): the floor under the constant-error arm, mean {np.min(means):.3g}–"
                  f"{np.max(means):.3g} {unit} across omega_r1 = {_set(table.columns)} deg/s ({len(table)} draws); "
                  f"the rate claim is judged on the total and constants arms")


def rate_claim(table: pd.DataFrame, measure: str, unit: str, settings: VerdictSettings,
               looks: selection.Looks | None = None) -> dict:
    """Verdict of the rate claim on one same-K table (draws x omega_r1_dps >= MIN_RATE_DPS).

    ``looks``: the study's looks (default one); each test is at alpha / looks.planned."""
    from scipy import stats as sps  # on first use: the DAG build imports this module
    rates = [float(w) for w in table.columns]
    y = table.to_numpy(dtype=float)
    if len(rates) < 2:
        return na_row(f"only one rate >= {_fmt(MIN_RATE_DPS)} deg/s tested")
    if len(y) < 2:
        return na_row(f"{len(y)} complete draw(s)")
    n_looks = (looks or selection.Looks()).planned
    pct = f"{100 * (1 - settings.alpha):g} %"
    alpha = settings.alpha / n_looks
    spec = settings.margin(measure)
    delta = selection.resolve_delta(spec, float(np.min(y.mean(axis=0))))
    look = f", {n_looks} looks, α/{n_looks} each" if n_looks > 1 else ""
    tail = (f"(paired TOST and one-sided t tests, Holm/Bonferroni over {len(rates)} rates, δ = {delta:.3g} {unit}, "
            f"α = {100 * settings.alpha:g} %{look}, {len(y)} draws)")
    proc = "paired TOST (Holm) / one-sided t (Bonferroni) across rates"
    eq = selection.equivalence_test(y, None, delta, alpha)
    base = {"procedure": proc, "delta": delta, "delta_spec": spec.describe(), "alpha": settings.alpha,
            "selected_set": ""}
    if eq.all_equivalent:
        return {**base, "verdict": "yes", "draws_needed": None,
                "reason": f"With probability ≥ {pct}, the means at the rates {_set(rates)} deg/s are all within "
                          f"±{delta:.3g} {unit} of each other {tail}."}
    pairs = list(combinations(range(len(rates)), 2))
    a_pair = alpha / len(pairs)
    worst, worst_p, needed = None, 1.0, 0.0
    for i, j in pairs:
        d = y[:, j] - y[:, i]
        d = d if d.mean() >= 0 else -d
        sd = float(d.std(ddof=1))
        if sd == 0.0:
            p = 0.0 if d.mean() > delta else 1.0
        else:
            p = float(sps.t.sf((d.mean() - delta) / (sd / math.sqrt(len(d))), len(d) - 1))
        if p < worst_p:
            worst, worst_p = (i, j), p
        needed = max(needed, selection.draws_to_decide(float(d.mean()), max(sd, 1e-300), delta, a_pair,
                                                       settings.power))
    if worst is not None and worst_p < a_pair:
        i, j = worst
        return {**base, "verdict": "no", "draws_needed": None,
                "reason": f"With probability ≥ {pct}, the means at {_fmt(rates[i])} and {_fmt(rates[j])} deg/s "
                          f"differ by more than δ = {delta:.3g} {unit} {tail}."}
    n = None if math.isinf(needed) else int(max(math.ceil(needed), len(y) + 1))
    how = f"about {n} draws in all would decide it" if n is not None else "no finite number of draws would decide it"
    return {**base, "verdict": "undecided", "draws_needed": n,
            "reason": f"Undecided after {len(y)} draws: neither within nor beyond ±{delta:.3g} {unit} across "
                      f"{_set(rates)} deg/s; at power {100 * settings.power:g} %, {how} {tail}."}
