"""Synthetic-truth tests of crmsim.selection (KN, subset screening, TOST, power, verdict).

Every coverage check is a one-sided exact binomial bound (scipy.stats.binomtest) at
confidence 99.9 %: "rate >= target" fails only when the observed frequency is so low
that the exact test rejects "true rate >= target" at level 0.001.  That is the Monte
Carlo allowance: about 3.1 standard errors, e.g. 0.015 for a target 0.95 with 2,000
repetitions.  Each check is paired with a deliberately broken variant that must fail
the same check, to show the check can fail.  All generators are seeded.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats
from statsmodels.stats.power import TTestPower

from crmsim import selection as sel
from crmsim.errors import ConfigError

ALPHA = 0.05
CONF = 0.999          # confidence of the one-sided binomial bounds


def upper_bound(successes: int, n: int) -> float:
    """One-sided 99.9 % upper confidence bound on a rate (exact binomial)."""
    return stats.binomtest(int(successes), n, alternative="less").proportion_ci(CONF).high


def lower_bound(successes: int, n: int) -> float:
    """One-sided 99.9 % lower confidence bound on a rate (exact binomial)."""
    return stats.binomtest(int(successes), n, alternative="greater").proportion_ci(CONF).low


def correlated_draws(rng, mu, sigma, rho, reps, n):
    """y[rep, draw, alt]: normal rows with means mu, sds sigma, equal correlation rho (CRN)."""
    sigma = np.asarray(sigma, float)
    cov = rho * np.outer(sigma, sigma)
    np.fill_diagonal(cov, sigma**2)
    L = np.linalg.cholesky(cov)
    return np.asarray(mu, float) + rng.standard_normal((reps, n, len(sigma))) @ L.T


# Slippage configuration: alternative 0 is best, exactly delta better than the other four;
# unequal variances (the best neither the most nor the least noisy).
SIGMA = [2.0, 1.2, 2.8, 1.6, 2.4]
DELTA = 1.0
MU_SLIP = [10.0, 11.0, 11.0, 11.0, 11.0]
N_REPS = 2000


# --------------------------------------------------------------------------------- KN
@pytest.fixture(scope="module", params=[0.0, 0.9], ids=["rho0", "rho0.9"])
def slippage(request):
    rho = request.param
    rng = np.random.default_rng(20010 + int(10 * rho))
    return rho, correlated_draws(rng, MU_SLIP, SIGMA, rho, N_REPS, 600)


def test_kn_probability_of_correct_selection(slippage):
    rho, Y = slippage
    b = sel.kn_batch(Y, DELTA, ALPHA, n0=10)
    assert b.done.all()                      # 600 draws were enough for every repetition
    correct = int((b.selected == 0).sum())
    pcs = correct / N_REPS
    print(f"\nKN rho={rho}: PCS = {pcs:.4f} ({correct}/{N_REPS}), "
          f"mean draws {b.n_draws.mean():.1f}, max {b.n_draws.max()}, "
          f"99.9% upper bound {upper_bound(correct, N_REPS):.4f}")
    assert upper_bound(correct, N_REPS) >= 1 - ALPHA


def test_kn_check_has_teeth():
    """eta 50 times too small: KN stops at about n0 draws; the same check must fail."""
    rng = np.random.default_rng(20010)
    Y = correlated_draws(rng, MU_SLIP, SIGMA, 0.0, N_REPS, 600)
    eta = sel.kn_eta(ALPHA, 5, 10) / 50
    b = sel.kn_batch(Y, DELTA, ALPHA, n0=10, eta=eta)
    correct = int((b.selected == 0).sum())
    print(f"\nbroken KN (eta/50): PCS = {correct / N_REPS:.4f}, "
          f"99.9% upper bound {upper_bound(correct, N_REPS):.4f}")
    assert upper_bound(correct, N_REPS) < 1 - ALPHA


def _kn_reference(y, delta, alpha, n0):
    """Plain-loop KN (minimisation) for one repetition, written from the procedure's steps."""
    n, k = y.shape
    eta = 0.5 * ((2 * alpha / (k - 1)) ** (-2 / (n0 - 1)) - 1)
    h2 = 2 * eta * (n0 - 1)
    S2 = np.zeros((k, k))
    for i in range(k):
        for l in range(k):
            if i != l:
                S2[i, l] = np.var(y[:n0, i] - y[:n0, l], ddof=1)
    N = max(math.floor(h2 * S2[i, l] / delta**2) for i in range(k) for l in range(k) if i != l)
    alive = list(range(k))
    r = n0
    while True:
        m = y[:r].mean(axis=0)
        if r >= N + 1:
            return min(alive, key=lambda i: (m[i], i)), r
        keep = []
        for i in alive:
            if all(m[i] <= m[l] + max(0.0, delta / (2 * r) * (h2 * S2[i, l] / delta**2 - r))
                   for l in alive if l != i):
                keep.append(i)
        alive = keep
        if len(alive) == 1:
            return alive[0], r
        r += 1


def test_kn_batch_matches_plain_loop_reference():
    rng = np.random.default_rng(7)
    Y = correlated_draws(rng, MU_SLIP, SIGMA, 0.3, 40, 600)
    b = sel.kn_batch(Y, DELTA, ALPHA, n0=10)
    for r in range(40):
        assert (int(b.selected[r]), int(b.n_draws[r])) == _kn_reference(Y[r], DELTA, ALPHA, 10)


def test_kn_step_blocks_and_determinism():
    rng = np.random.default_rng(11)
    y = correlated_draws(rng, MU_SLIP, SIGMA, 0.5, 1, 600)[0]
    full = sel.kn_step(y, DELTA, ALPHA, n0=10)
    assert full.status == "selected"
    assert sel.kn_step(y, DELTA, ALPHA, n0=10) == full            # same data, same result
    assert sel.kn_step(y.copy(), DELTA, ALPHA, n0=10) == full
    prev = set(range(5))
    for n in range(10, 600, 25):                                  # blocks of 25 draws
        res = sel.kn_step(y[:n], DELTA, ALPHA, n0=10)
        assert set(res.survivors) <= prev
        prev = set(res.survivors)
        if res.status == "selected":
            assert res == full                                    # more draws change nothing
        else:
            assert res.status == "open" and res.n_draws == n and res.draws_more > 0
    # Later draws of an eliminated alternative are not used: NaN there changes nothing.
    y_nan = y.copy()
    for j, e in enumerate(full.eliminated_at):
        if e is not None:
            y_nan[e:, j] = np.nan
    assert sel.kn_step(y_nan, DELTA, ALPHA, n0=10) == full
    j = next(j for j, e in enumerate(full.eliminated_at) if e is not None)
    y_bad = y.copy()
    y_bad[full.eliminated_at[j] - 1, j] = np.nan                  # a draw that was used
    with pytest.raises(ConfigError, match="y"):
        sel.kn_step(y_bad, DELTA, ALPHA, n0=10)


def test_kn_truncation_reports_undecided():
    rng = np.random.default_rng(5)
    y = correlated_draws(rng, [10.0, 10.0, 10.0], [3.0, 3.0, 3.0], 0.0, 1, 200)[0]
    res = sel.kn_step(y, 0.2, ALPHA, n0=10, max_draws=100)       # equal means: no decision
    assert res.status == "undecided" and res.n_draws == 100 and res.selected is None
    assert len(res.survivors) >= 2 and res.n_bound > 100 and res.draws_more == res.n_bound - 100
    assert sel.kn_step(y[:60], 0.2, ALPHA, n0=10, max_draws=100).status == "open"


def test_kn_relative_margin_uses_first_stage_and_larger_of_both():
    rng = np.random.default_rng(3)
    y = correlated_draws(rng, MU_SLIP, SIGMA, 0.5, 1, 300)[0]
    best0 = y[:10].mean(axis=0).min()
    assert sel.kn_step(y, sel.Margin(relative=0.05)).delta == pytest.approx(0.05 * best0)
    both = sel.kn_step(y, sel.Margin(absolute=0.1, relative=0.05)).delta
    assert both == pytest.approx(max(0.1, 0.05 * best0))
    assert sel.kn_step(y, sel.Margin(absolute=2.0, relative=0.05)).delta == 2.0


# ----------------------------------------------------------------------------- subset
@pytest.mark.parametrize("rho", [0.0, 0.9])
def test_subset_contains_best_least_favourable(rho):
    """All means equal (least favourable for delta = 0): every alternative is a best one,
    and each must be kept with frequency >= 1 - alpha."""
    rng = np.random.default_rng(31 + int(10 * rho))
    Y = correlated_draws(rng, [5.0] * 5, SIGMA, rho, N_REPS, 20)
    keep = sel.subset_batch(Y, ALPHA)
    kept = keep.sum(axis=0)
    worst = int(kept.min())
    print(f"\nsubset LFC rho={rho}: P(kept) per alternative {np.round(kept / N_REPS, 4)}, "
          f"mean size {keep.sum(axis=1).mean():.2f}, 99.9% upper bound of worst "
          f"{upper_bound(worst, N_REPS):.4f}")
    assert upper_bound(worst, N_REPS) >= 1 - ALPHA
    # teeth: without the Bonferroni factor (alpha * (k - 1) gives t(1 - alpha)) it fails
    loose = sel.subset_batch(Y, ALPHA * 4).sum(axis=0)
    print(f"broken subset (no Bonferroni): worst P(kept) {loose.min() / N_REPS:.4f}")
    assert upper_bound(int(loose.min()), N_REPS) < 1 - ALPHA


def test_subset_slippage_with_margin():
    rng = np.random.default_rng(41)
    Y = correlated_draws(rng, MU_SLIP, SIGMA, 0.5, N_REPS, 30)
    keep = sel.subset_batch(Y, ALPHA, DELTA)
    kept = int(keep[:, 0].sum())
    print(f"\nsubset slippage delta={DELTA}: P(best kept) {kept / N_REPS:.4f}, "
          f"mean size {keep.sum(axis=1).mean():.2f}")
    assert upper_bound(kept, N_REPS) >= 1 - ALPHA
    r = sel.subset_select(Y[0], ALPHA, DELTA)
    assert r.subset == tuple(np.flatnonzero(keep[0])) and r.n_draws == 30


# ------------------------------------------------------------------------ equivalence
def test_tost_rejection_rate_at_margin_and_power_inside():
    rng = np.random.default_rng(51)
    R, n = 3000, 30
    base = rng.normal(20.0, 3.0, (R, n))
    at_margin = base + rng.normal(DELTA, 1.0, (R, n))            # true difference = delta
    inside = base + rng.normal(0.0, 1.0, (R, n))                 # true difference = 0
    rej = sum(sel.tost_paired(np.column_stack([base[r], at_margin[r]]), 0, 1, DELTA).equivalent
              for r in range(R))
    pw = sum(sel.tost_paired(np.column_stack([base[r], inside[r]]), 0, 1, DELTA).equivalent
             for r in range(R))
    print(f"\nTOST at margin: rejection rate {rej / R:.4f} (99.9% lower bound "
          f"{lower_bound(rej, R):.4f}); power at 0: {pw / R:.4f}")
    assert lower_bound(rej, R) <= ALPHA
    assert pw / R >= 0.95
    # teeth: a TOST run at twice the level exceeds alpha at the margin and fails the check
    rej2 = sum(sel.tost_paired(np.column_stack([base[r], at_margin[r]]), 0, 1, DELTA,
                               alpha=2 * ALPHA).equivalent for r in range(R))
    print(f"broken TOST (level 2 alpha): rejection rate {rej2 / R:.4f}")
    assert lower_bound(rej2, R) > ALPHA


def test_equivalence_holm_all_pairs_at_margin(monkeypatch):
    """Three contenders, one pair exactly delta apart: 'all equivalent' is false and must be
    claimed with frequency <= alpha; with all three equal it is claimed nearly always."""
    # statsmodels' Holm branch of multipletests runs gc.collect() on every call (about
    # 0.1 s in this process); made a no-op for this test only, to keep 3,000 calls fast.
    import gc
    monkeypatch.setattr(gc, "collect", lambda *a: 0)
    rng = np.random.default_rng(61)
    R, n = 1500, 30
    Y = correlated_draws(rng, [0.0, DELTA, 0.0], [1.0, 1.0, 1.0], 0.5, R, n)
    Y0 = correlated_draws(rng, [0.0, 0.0, 0.0], [1.0, 1.0, 1.0], 0.5, R, n)
    false_all = sum(sel.equivalence_test(Y[r], None, DELTA).all_equivalent for r in range(R))
    true_all = sum(sel.equivalence_test(Y0[r], None, DELTA).all_equivalent for r in range(R))
    print(f"\nHolm TOST, 3 contenders: 'all equivalent' at margin {false_all / R:.4f}, "
          f"all equal {true_all / R:.4f}")
    assert lower_bound(false_all, R) <= ALPHA
    assert true_all / R >= 0.9
    e = sel.equivalence_test(Y0[0], [0, 2], DELTA)
    assert e.pairs == ((0, 2),) and e.pvalues == e.pvalues_adjusted


# ----------------------------------------------------------------------------- power
def test_draws_to_detect_gives_stated_power():
    n = sel.draws_to_detect(0.5, 1.0, ALPHA, 0.8)
    tp = TTestPower()
    assert tp.power(0.5, n, ALPHA, alternative="larger") >= 0.8
    assert tp.power(0.5, n - 1, ALPHA, alternative="larger") < 0.8  # the smallest such n
    rng = np.random.default_rng(71)
    R = 4000
    d = rng.normal(0.5, 1.0, (R, n))
    hits = int((stats.ttest_1samp(d, 0.0, axis=1, alternative="greater").pvalue < ALPHA).sum())
    print(f"\ndraws_to_detect(0.5, 1): n = {n}, simulated power {hits / R:.4f}")
    assert lower_bound(hits, R) <= 0.85 and upper_bound(hits, R) >= 0.8


def test_draws_to_show_equivalence_gives_stated_power():
    n = sel.draws_to_show_equivalence(0.2, 1.0, 0.5, ALPHA, 0.8)
    rng = np.random.default_rng(72)
    R = 4000
    d = rng.normal(0.2, 1.0, (R, n))
    m, se = d.mean(axis=1), d.std(axis=1, ddof=1) / math.sqrt(n)
    t = stats.t.ppf(1 - ALPHA, n - 1)
    hits = int((((m + 0.5) / se > t) & ((m - 0.5) / se < -t)).sum())
    print(f"\ndraws_to_show_equivalence(0.2, 1, delta=0.5): n = {n}, simulated power {hits / R:.4f}")
    assert upper_bound(hits, R) >= 0.8 and lower_bound(hits, R) <= 0.9
    assert sel.draws_to_show_equivalence(0.6, 1.0, 0.5) == math.inf
    assert sel.draws_to_detect(0.0, 1.0) == math.inf
    assert sel.draws_to_decide(0.0, 1.0, 0.5) == sel.draws_to_show_equivalence(0.0, 1.0, 0.5)
    assert sel.draws_to_decide(0.6, 1.0, 0.5) == sel.draws_to_detect(0.6, 1.0)


# ---------------------------------------------------------------------------- verdict
LABELS = [1, 2, 3, 4]


def _one(rng, mu, sigma, rho, n):
    return correlated_draws(rng, mu, sigma, rho, 1, n)[0]


@pytest.mark.parametrize("procedure", ["kn", "subset"])
def test_verdict_yes_and_no(procedure):
    rng = np.random.default_rng(81)
    y_yes = _one(rng, [12.0, 10.0, 12.0, 12.0], [1.0] * 4, 0.5, 200)
    v, d = sel.verdict(y_yes, [2, 3], 0.5, procedure=procedure, labels=LABELS, unit="m")
    assert v == "yes" and d["selected_set"] == [2]
    assert d["statement"].startswith("With probability ≥ 95 %, the best K is in {2, 3}")
    assert "δ = 0.5 m" in d["statement"]
    y_no = _one(rng, [12.0, 12.0, 12.0, 10.0], [1.0] * 4, 0.5, 200)
    v, d = sel.verdict(y_no, [2, 3], 0.5, procedure=procedure, labels=LABELS)
    assert v == "no" and d["selected_set"] == [4] and "not in {2, 3}" in d["statement"]
    assert sel.verdict(y_no, [2, 3], 0.5, procedure=procedure, labels=LABELS) == (v, d)


def _tie_data(rng, n, offset=0.0, c=2.75):
    """K=2 and K=4 have the same mean (plus ``offset`` for K=4): their paired difference is
    ``offset`` + c * (+1, -1, +1, ...), so its sample mean is exactly ``offset`` after an even
    number of draws and its spread c keeps KN's last stage (h^2 S^2 / delta^2) beyond 200
    draws for delta = 0.5.  K=1 and K=3 are 4 worse and noisy (sd 3), soon eliminated."""
    z = rng.standard_normal((n, 4))
    y = np.empty((n, 4))
    y[:, 1] = 10.0 + z[:, 1]
    y[:, 3] = y[:, 1] + offset + c * np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    y[:, 0] = 14.0 + 3.0 * z[:, 0]
    y[:, 2] = 14.0 + 3.0 * z[:, 2]
    return y


def test_verdict_equivalent():
    rng = np.random.default_rng(82)
    y = _tie_data(rng, 200)
    assert sel.kn_step(y, 0.5).n_bound > 200
    v, d = sel.verdict(y, [2, 3], 0.5, labels=LABELS, max_draws=200)
    assert v == "equivalent", d["statement"]
    assert d["status"] == "undecided" and d["selected_set"] == [2, 4]
    assert d["equivalence"]["all_equivalent"] and d["draws_used"] == 200
    assert "all within ±0.5 of each other (paired TOST, Holm, α = 5 %)" in d["statement"]
    v, d = sel.verdict(y, [2, 3], 0.5, labels=LABELS, procedure="subset")
    assert v == "equivalent" and d["selected_set"] == [2, 4]
    # while a KN run is open, no TOST is done: the same draws without max_draws are undecided
    v, d = sel.verdict(y, [2, 3], 0.5, labels=LABELS)
    assert v == "undecided" and d["equivalence"] is None and d["status"] == "open"


def test_verdict_undecided_states_draws_needed():
    rng = np.random.default_rng(83)
    y = _tie_data(rng, 40, offset=0.25)                     # K=4 0.25 worse: inside delta
    for proc in ("kn", "subset"):
        v, d = sel.verdict(y, [2, 3], 0.5, labels=LABELS, procedure=proc)
        assert v == "undecided", d["statement"]
        assert 2 in d["selected_set"] and 4 in d["selected_set"]
        assert d["draws_needed"] is not None and d["draws_needed"] > 40
        assert f"about {d['draws_needed']} draws in all would decide it" in d["statement"]
        print(f"\n{proc}: {d['statement']}")
    # the KN answer never asks for more than KN's own last stage
    assert sel.verdict(y, [2, 3], 0.5, labels=LABELS)[1]["draws_needed"] <= \
        sel.kn_step(y, 0.5).n_bound


def test_verdict_relative_margin_and_details():
    rng = np.random.default_rng(84)
    y = _one(rng, [12.0, 10.0, 12.0, 12.0], [1.0] * 4, 0.5, 200)
    v, d = sel.verdict(y, [2, 3], sel.Margin(absolute=0.1, relative=0.05), labels=LABELS)
    assert v == "yes"
    assert d["delta"] == pytest.approx(max(0.1, 0.05 * y[:10].mean(axis=0).min()))
    assert d["delta_spec"] == "0.1 absolute or 5 % of the best level (the larger)"
    assert set(d) >= {"procedure", "delta", "alpha", "draws_used", "selected_set", "statement"}


# ------------------------------------------------------------------ sequential screening
LOOKS = sel.Looks(max_draws=60, block=10)          # six looks: 10, 20, ..., 60 draws


def test_looks_schedule():
    assert LOOKS.planned == 6 and LOOKS.points(35) == (10, 20, 30) and not LOOKS.final(50) and LOOKS.final(60)
    odd = sel.Looks(max_draws=45, block=20)
    assert odd.planned == 3 and odd.points(45) == (20, 40, 45)
    assert sel.Looks().planned == 1 and sel.Looks().points(17) == (17,) and sel.Looks(max_draws=12).points(17) == (12,)
    with pytest.raises(ConfigError, match="max_draws"):
        sel.Looks(block=10)
    with pytest.raises(ConfigError, match="block"):
        sel.Looks(max_draws=10, block=1)


@pytest.mark.parametrize("rho", [0.0, 0.9])
def test_screen_keeps_the_best_over_all_looks_least_favourable(rho):
    """All five means equal: each alternative is a best one and may be screened out at any of
    the six looks with total frequency <= alpha (Bonferroni over looks and comparisons)."""
    rng = np.random.default_rng(61 + int(10 * rho))
    Y = correlated_draws(rng, [5.0] * 5, SIGMA, rho, N_REPS, 60)
    b = sel.screen_batch(Y, [True, False, False, False, False], 1e-9, ALPHA, LOOKS)
    lost = int((b.eliminated_at[:, 0] > 0).sum())
    print(f"\nscreen LFC rho={rho}: P(alternative 0 screened out) {lost / N_REPS:.4f} "
          f"(99.9% lower bound {lower_bound(lost, N_REPS):.4f}); statuses "
          f"{np.bincount(b.status, minlength=5)}")
    assert lower_bound(lost, N_REPS) <= ALPHA
    # teeth: one look's error rate spent at every look (no Bonferroni over looks) loses the best too often
    broken = sel.screen_batch(Y, [True, False, False, False, False], 1e-9, ALPHA * LOOKS.planned, LOOKS)
    lost2 = int((broken.eliminated_at[:, 0] > 0).sum())
    print(f"broken screen (alpha per look): P(screened out) {lost2 / N_REPS:.4f}")
    assert lower_bound(lost2, N_REPS) > ALPHA


def test_screen_claims_equivalence_at_the_margin_rarely():
    """Two alternatives exactly delta apart, each side of the claim: 'equivalent' is false and
    must be said with frequency <= alpha over the looks; two equal ones are said equivalent."""
    rng = np.random.default_rng(62)
    R = 3000
    base = rng.normal(20.0, 3.0, (R, 60))
    at_margin = np.stack([base, base + rng.normal(DELTA, 0.8, (R, 60))], axis=2)
    b = sel.screen_batch(at_margin, [True, False], DELTA, ALPHA, LOOKS)
    said = int((b.status == sel.SCREEN_STATUS.index("equivalent")).sum())
    print(f"\nscreen at the margin: P(equivalent) {said / R:.4f} (99.9% lower bound {lower_bound(said, R):.4f})")
    assert lower_bound(said, R) <= ALPHA
    equal = np.stack([base, base + rng.normal(0.0, 0.8, (R, 60))], axis=2)
    e = sel.screen_batch(equal, [True, False], DELTA, ALPHA, LOOKS)
    share = (e.status == sel.SCREEN_STATUS.index("equivalent")).mean()
    print(f"screen at 0: P(equivalent) {share:.4f}")
    assert share >= 0.9


def test_screen_decides_early_whatever_the_margin():
    """An alternative far worse than the rest goes at the first look however small delta is
    (no indifference zone), and a clear best gives 'yes' or 'no' at once."""
    rng = np.random.default_rng(63)
    Y = correlated_draws(rng, [10.0, 10.3, 40.0, 25.0], [1.0, 1.0, 20.0, 10.0], 0.3, 500, 60)
    b = sel.screen_batch(Y, [True, True, False, False], 1e-6, ALPHA, LOOKS)
    assert (b.status == sel.SCREEN_STATUS.index("yes")).mean() >= 0.95
    assert np.median(b.n_draws) == 10
    no = sel.screen_batch(Y, [False, False, True, True], 1e-6, ALPHA, LOOKS)
    assert (no.status == sel.SCREEN_STATUS.index("no")).mean() >= 0.95
    # KN with the same tiny margin cannot stop this early: its continuation region scales as 1/delta
    assert sel.kn_step(Y[0], 1e-6, ALPHA, 10).n_draws == 60


def test_screen_tost_matches_statsmodels():
    """The vectorised TOST p-values of the screening equal statsmodels' ttost_paired."""
    from statsmodels.stats.weightstats import ttost_paired
    rng = np.random.default_rng(64)
    for n in (5, 17, 60):
        x = rng.normal(3.0, 1.0, n)
        z = x + rng.normal(0.2, 0.5, n)
        d = z - x
        p = sel._tost_p_batch(np.array(d.mean()), np.array(d.std(ddof=1) / math.sqrt(n)), np.array(0.4), n - 1)
        assert float(p) == pytest.approx(ttost_paired(z, x, -0.4, 0.4)[0], rel=1e-10)


def test_screen_verdict_replays_looks_and_states_them():
    rng = np.random.default_rng(65)
    y = _tie_data(rng, 60, offset=0.25)               # K = 2 and 4 0.25 apart, delta 0.5: neither screened out
    v, d = sel.verdict(y, [2, 3], 0.5, labels=LABELS, procedure="screen", looks=LOOKS)
    assert v in ("equivalent", "undecided") and set(d["selected_set"]) == {2, 4}
    assert "6 looks, α/6 each" in d["statement"] and d["draws_used"] <= 60
    # the answer after a look is the answer of the draws up to it: extra rows beyond the budget change nothing
    more = np.vstack([y, _tie_data(rng, 40, offset=0.25)])
    assert sel.verdict(more, [2, 3], 0.5, labels=LABELS, procedure="screen", looks=LOOKS) == (v, d)
    # before the budget is reached the answer is that of the looks so far
    v2, d2 = sel.verdict(y[:30], [2, 3], 0.5, labels=LABELS, procedure="screen", looks=LOOKS)
    assert d2["draws_used"] <= 30 and v2 in ("equivalent", "undecided")
    with pytest.raises(ConfigError, match="y"):
        sel.verdict(np.where(np.arange(60)[:, None] == 3, np.nan, y), [2, 3], 0.5, labels=LABELS,
                    procedure="screen", looks=LOOKS)


# -------------------------------------------------------------------------- validation
def test_validation_errors():
    y = np.random.default_rng(0).normal(size=(30, 3))
    for bad in (0.0, -1.0, math.nan, "0.5"):
        with pytest.raises(ConfigError, match="delta"):
            sel.kn_step(y, bad)
    with pytest.raises(ConfigError, match="delta"):
        sel.Margin()
    with pytest.raises(ConfigError, match="delta.relative"):
        sel.Margin(relative=-0.1)
    for bad in (0.0, 0.6, 1.0, -0.1):
        with pytest.raises(ConfigError, match="alpha"):
            sel.kn_step(y, 0.5, alpha=bad)
        with pytest.raises(ConfigError, match="alpha"):
            sel.subset_select(y, alpha=bad)
    with pytest.raises(ConfigError, match="y"):
        sel.kn_step(y[:, :1], 0.5)                      # one alternative
    with pytest.raises(ConfigError, match="n0"):
        sel.kn_step(y, 0.5, n0=1)
    with pytest.raises(ConfigError, match="y"):
        sel.kn_step(y[:5], 0.5, n0=10)                  # fewer draws than the first stage
    with pytest.raises(ConfigError, match="max_draws"):
        sel.kn_step(y, 0.5, n0=10, max_draws=5)
    y_nan = y.copy()
    y_nan[3, 1] = np.nan
    for f in (lambda: sel.kn_step(y_nan, 0.5), lambda: sel.subset_select(y_nan),
              lambda: sel.tost_paired(y_nan, 0, 1, 0.5),
              lambda: sel.verdict(y_nan, [0], 0.5, procedure="subset")):
        with pytest.raises(ConfigError, match="y"):
            f()
    with pytest.raises(ConfigError, match="claim"):
        sel.verdict(y, [7], 0.5)
    with pytest.raises(ConfigError, match="procedure"):
        sel.verdict(y, [0], 0.5, procedure="bogus")
    with pytest.raises(ConfigError, match="delta.relative"):
        sel.kn_step(-np.abs(y) - 1.0, sel.Margin(relative=0.05))   # no positive best level
