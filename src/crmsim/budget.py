"""Error budget: the share of each final error caused by each error term, two independent ways.

(a) one term at a time: runs of the same draws with only one term switched on
    (IMU models restricted with ``terms``; the platform/encoder term with an
    ideal IMU on the imperfect scheme); share_j = E[e_j^2] / E[e^2];
(b) variance decomposition of the all-terms runs: ordinary least squares of the
    final error on the drawn error values the results carry (the IMU columns),
    share_j = var(X_j b_j) / var(e); what no column explains (white noise,
    encoder noise, nonlinearity) is the residual share.

Both need zero-mean random constants (``distribution: normal``): for such
independent contributions the mean squares add, E[e^2] = sum_j E[e_j^2], so the
one-at-a-time shares sum to one when the error is linear in the terms.  The
measures are signed final errors, combined per channel: horizontal = (pE, pN),
vertical = pU, roll, yaw (a norm such as ph is not additive).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .results import IMU_COLUMNS

#: channel -> signed columns whose mean squares are summed
CHANNELS = {
    "horizontal": ("pE_final_m", "pN_final_m"),
    "vertical": ("pU_final_m",),
    "roll": ("roll_final_deg",),
    "yaw": ("yaw_final_deg",),
}
CHANNEL_UNITS = {"horizontal": "m^2", "vertical": "m^2", "roll": "deg^2", "yaw": "deg^2"}

#: drawn-value columns of each IMU term (installation covers skew and non-orthogonal matrices)
TERM_COLUMNS = {
    "bias": [c for c in IMU_COLUMNS if "_bias_" in c],
    "scale_factor": [c for c in IMU_COLUMNS if "_sf_" in c],
    "installation": [c for c in IMU_COLUMNS if "_mis_" in c],
}
GROUP = ["trajectory", "omega_r1_dps", "K"]


def _ms(df: pd.DataFrame, cols) -> float:
    """Mean square of a channel (sum over its columns)."""
    return float(sum(np.mean(df[c].to_numpy(float) ** 2) for c in cols))


def _paired(a: pd.DataFrame, b: pd.DataFrame):
    """Rows of a and b for the draws both have, in draw order."""
    common = np.intersect1d(a.draw.to_numpy(), b.draw.to_numpy())
    return (a.set_index("draw").loc[common].reset_index(), b.set_index("draw").loc[common].reset_index())


def _bootstrap_se(values_by_draw: list[np.ndarray], stat, n=500, seed=0) -> float:
    rng = np.random.default_rng(seed)
    m = len(values_by_draw[0])
    out = []
    for _ in range(n):
        idx = rng.integers(0, m, m)
        out.append(stat([v[idx] for v in values_by_draw]))
    return float(np.std(out, ddof=1))


def select_runs(runs: pd.DataFrame, roles: dict):
    """Split a budget study's runs into (total, {term: runs}) per the study's ``budget`` roles.

    roles = {total: model, terms: {term: model}, platform: model (optional)}.  The total and the
    platform term run on the scheme with platform imperfections when the study has one
    (non-empty scheme_options), the IMU terms on the perfect scheme.
    """
    df = runs[runs.status.astype(str) == "ok"].copy()
    for c in ("imu_model", "scheme", "trajectory"):
        df[c] = df[c].astype(str)
    opts = df.scheme_options.astype(str)
    imperfect = opts != "{}"
    has_imperfect = bool(imperfect.any())
    total = df[(df.imu_model == roles["total"]) & (imperfect if has_imperfect else ~imperfect)]
    terms = {t: df[(df.imu_model == m) & ~imperfect] for t, m in roles["terms"].items()}
    if roles.get("platform") and has_imperfect:
        terms["platform"] = df[(df.imu_model == roles["platform"]) & imperfect]
    return total, terms


def one_at_a_time(total: pd.DataFrame, terms: dict, n_boot: int = 500) -> pd.DataFrame:
    """Method (a): rows (trajectory, omega_r1_dps, K, channel, term, mean_square, share, share_se)."""
    rows = []
    for key, tot in total.groupby(GROUP, dropna=False):
        for ch, cols in CHANNELS.items():
            ms_total = _ms(tot, cols)
            sum_share = 0.0
            for term, tr in terms.items():
                g = tr
                for k, v in zip(GROUP, key):
                    g = g[g[k] == v] if not (isinstance(v, float) and np.isnan(v)) else g[g[k].isna()]
                if g.empty:
                    continue
                a, b = _paired(tot, g)
                num = [sum(b[c].to_numpy(float) ** 2 for c in cols)]
                den = [sum(a[c].to_numpy(float) ** 2 for c in cols)]
                share = float(num[0].mean() / den[0].mean()) if den[0].mean() > 0 else float("nan")
                se = _bootstrap_se([num[0], den[0]], lambda v: v[0].mean() / v[1].mean(), n=n_boot)
                sum_share += share
                rows.append(dict(zip(GROUP, key), channel=ch, unit=CHANNEL_UNITS[ch], term=term, method="one_at_a_time",
                                 mean_square=float(num[0].mean()), share=share, share_se=se, n_draws=len(a)))
            rows.append(dict(zip(GROUP, key), channel=ch, unit=CHANNEL_UNITS[ch], term="total", method="one_at_a_time",
                             mean_square=ms_total, share=sum_share, share_se=float("nan"), n_draws=len(tot)))
    return pd.DataFrame(rows)


def regression(total: pd.DataFrame, n_boot: int = 500, seed: int = 0) -> pd.DataFrame:
    """Method (b): OLS of each signed error on the drawn IMU values; shares of var(e) per term and residual.

    Columns with no spread (terms switched off) are dropped; the 'total' row's share is the sum of the
    term shares and the residual share (1 up to the sample covariance between terms).
    """
    rows = []
    for key, tot in total.groupby(GROUP, dropna=False):
        present = {t: [c for c in cols if tot[c].std() > 0] for t, cols in TERM_COLUMNS.items()}
        cols_all = [c for cs in present.values() for c in cs]
        X = tot[cols_all].to_numpy(float)
        n = len(tot)
        if n < 2 * (len(cols_all) + 1):
            # too few draws for the number of drawn values: the fit would interpolate (residual 0,
            # shares above 1); report no shares rather than misleading ones
            for ch in CHANNELS:
                for t in list(present) + ["residual", "total"]:
                    rows.append(dict(zip(GROUP, key), channel=ch, unit=CHANNEL_UNITS[ch], term=t, method="regression",
                                     mean_square=float("nan"), share=float("nan"), share_se=float("nan"), n_draws=n,
                                     note=f"underdetermined: {n} draws for {len(cols_all)} drawn values"))
            continue
        for ch, ecols in CHANNELS.items():
            parts = {t: 0.0 for t in present}
            parts["residual"] = 0.0
            var_e = 0.0
            for ec in ecols:
                e = tot[ec].to_numpy(float)
                A = np.column_stack([np.ones(n), X])
                beta, *_ = np.linalg.lstsq(A, e, rcond=None)
                fitted = A @ beta
                var_e += e.var()
                parts["residual"] += (e - fitted).var()
                j = 1
                for t, cs in present.items():
                    contrib = X[:, j - 1:j - 1 + len(cs)] @ beta[j:j + len(cs)] if cs else np.zeros(n)
                    parts[t] += contrib.var()
                    j += len(cs)
            total_share = 0.0
            for t, v in parts.items():
                share = v / var_e if var_e > 0 else float("nan")
                total_share += share
                rows.append(dict(zip(GROUP, key), channel=ch, unit=CHANNEL_UNITS[ch], term=t, method="regression",
                                 mean_square=float(v), share=float(share), share_se=float("nan"), n_draws=n))
            rows.append(dict(zip(GROUP, key), channel=ch, unit=CHANNEL_UNITS[ch], term="total", method="regression",
                             mean_square=float(var_e), share=float(total_share), share_se=float("nan"), n_draws=n))
    out = pd.DataFrame(rows)
    if "note" not in out:
        out["note"] = ""
    out["note"] = out["note"].fillna("")
    if n_boot and out.share.notna().any():
        out = _regression_se(total, out, n_boot, seed)
    return out


def _regression_se(total, out, n_boot, seed):
    """Bootstrap standard errors of the regression shares (resampling draws)."""
    rng = np.random.default_rng(seed)
    samples = {}
    for _ in range(n_boot):
        parts = []
        for key, tot in total.groupby(GROUP, dropna=False):
            idx = rng.integers(0, len(tot), len(tot))
            parts.append(tot.iloc[idx])
        res = regression(pd.concat(parts), n_boot=0)
        for r in res.itertuples():
            samples.setdefault((r.trajectory, r.omega_r1_dps, r.K, r.channel, r.term), []).append(r.share)
    se = [float(np.nanstd(samples.get((r.trajectory, r.omega_r1_dps, r.K, r.channel, r.term), [np.nan]), ddof=1))
          if r.term != "total" else float("nan") for r in out.itertuples()]
    out = out.copy()
    out["share_se"] = se
    return out


def compare(oat: pd.DataFrame, reg: pd.DataFrame) -> pd.DataFrame:
    """Side by side per (group, channel, term): both shares, their difference and its combined standard error.

    The regression's residual is set against the one-at-a-time terms no column describes (noise, platform).
    """
    a = oat[oat.term != "total"].copy()
    a["term_b"] = a.term.where(a.term.isin(list(TERM_COLUMNS)), "residual")
    a = a.groupby(GROUP + ["channel", "term_b"], dropna=False).agg(share_a=("share", "sum"),
                                                                  se_a=("share_se", lambda s: float(np.sqrt((s**2).sum()))))
    b = reg[reg.term != "total"].set_index(GROUP + ["channel", "term"])[["share", "share_se"]]
    b.index = b.index.set_names(GROUP + ["channel", "term_b"])
    b.columns = ["share_b", "se_b"]
    out = a.join(b, how="outer").reset_index().rename(columns={"term_b": "term"})
    out["difference"] = out.share_a - out.share_b
    out["se"] = np.sqrt(out.se_a.fillna(0) ** 2 + out.se_b.fillna(0) ** 2)
    return out
