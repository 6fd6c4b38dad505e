"""Theory against simulation: the first-order theory's predictions for the groups of a runs table and
their rank correlation with the simulated medians per K."""
from __future__ import annotations

from typing import Iterable, Mapping

import numpy as np
import pandas as pd

from .blocks import _plain, comparison_rows
from .measures import THEORY_COLUMNS


def _k_key(k) -> np.ndarray:
    return np.round(np.asarray(k, dtype=float), 9)


def theory_vs_simulation(predictions: pd.DataFrame, simulated, *, predicted_column: str = "predicted",
                         simulated_column: str = "median") -> pd.DataFrame:
    """Theory predictions and simulated medians side by side per K, with the Spearman rank correlation.

    predictions: columns K and ``predicted_column`` (e.g. theory.k_scan's
    'dP_horizontal_m_total', or 'predicted' from :func:`theory_predictions`),
    optionally omega_r1_dps / imu_model / trajectory.  simulated: a DataFrame with
    K and ``simulated_column`` (e.g. :func:`bootstrap_medians` output) or a Series
    indexed by K.  Rows are joined on K (and on omega_r1_dps, imu_model, trajectory
    where both sides have them); the correlation is computed per remaining group
    (those keys plus 'measure' when present).
    Columns: <keys...>, K, predicted, simulated (both in their own units; compare
    orderings, not values, unless the units agree), predicted_rank, simulated_rank
    (1 = smallest), n_K, spearman_rho, spearman_p, plus ci_low / ci_high when the
    simulated side has them.
    """
    from scipy import stats as sps  # on first use: the DAG build imports this module
    if isinstance(simulated, pd.Series):
        simulated = pd.DataFrame({"K": simulated.index.astype(float), simulated_column: simulated.to_numpy(float)})
    pred = predictions.copy()
    sim = simulated.copy()
    for name, frame in (("predictions", pred), ("simulated", sim)):
        if "K" not in frame.columns:
            raise KeyError(f"{name}: needs a column 'K'")
    if predicted_column not in pred.columns:
        raise KeyError(f"predictions: no column {predicted_column!r}")
    if simulated_column not in sim.columns:
        raise KeyError(f"simulated: no column {simulated_column!r}")
    join = [c for c in ("trajectory", "omega_r1_dps", "imu_model") if c in pred.columns and c in sim.columns]
    for frame in (pred, sim):
        for c in join:
            frame[c] = _plain(frame[c])
        frame["_k"] = _k_key(frame["K"])
    keep_sim = join + ["_k", "K", simulated_column] + [c for c in ("measure", "unit", "ci_low", "ci_high")
                                                      if c in sim.columns]
    merged = pd.merge(pred[join + ["_k", predicted_column]], sim[keep_sim], on=join + ["_k"], how="inner")
    merged = merged.rename(columns={predicted_column: "predicted", simulated_column: "simulated"})
    if predicted_column == "simulated" or simulated_column == "predicted":
        raise ValueError("theory_vs_simulation: column names 'predicted'/'simulated' would collide")
    groups = join + [c for c in ("measure",) if c in merged.columns]
    out = []
    parts = merged.groupby(groups, sort=True, dropna=False) if groups else [((), merged)]
    for _, g in parts:
        g = g.sort_values("_k").copy()
        g["predicted_rank"] = sps.rankdata(g["predicted"].to_numpy(float))
        g["simulated_rank"] = sps.rankdata(g["simulated"].to_numpy(float))
        n = len(g)
        a, s = g["predicted"].to_numpy(float), g["simulated"].to_numpy(float)
        if n >= 3 and np.ptp(a) > 0 and np.ptp(s) > 0:
            res = sps.spearmanr(a, s)
            rho, p = float(res.statistic), float(res.pvalue)
        else:
            rho = p = float("nan")
        g["n_K"] = n
        g["spearman_rho"] = rho
        g["spearman_p"] = p
        out.append(g)
    extra = [c for c in ("measure", "unit", "ci_low", "ci_high") if c in merged.columns]
    cols = join + [c for c in extra if c in ("measure", "unit")] + ["K", "predicted", "simulated", "predicted_rank",
                                                                    "simulated_rank", "n_K", "spearman_rho",
                                                                    "spearman_p"] + \
        [c for c in extra if c in ("ci_low", "ci_high")]
    if not out:
        return pd.DataFrame({c: [] for c in cols})
    res = pd.concat(out, ignore_index=True)
    return res[cols].reset_index(drop=True)


def theory_predictions(runs: pd.DataFrame, imu_specs: Mapping, measure: str = "horizontal_position_final", *,
                       k_grid: Iterable[float] | None = None, **k_scan_options) -> pd.DataFrame:
    """First-order theory (crmsim.theory.k_scan) for each (trajectory, omega_r1_dps, imu_model) of the runs.

    imu_specs: imu_model name -> ImuSpec (or a spec name/path accepted by
    crmsim.imu.load_imu_spec).  measure: a primary measure with a theory
    counterpart (:data:`THEORY_COLUMNS`) or a k_scan column name.  The duration
    is the group's duration_s (s); K values are the group's K (SINS excluded)
    unless k_grid is given.  The theory assumes a stationary carrier with the roll
    axis North: for other trajectories it is a reference ordering, not a forecast.
    Identical (omega_r1, imu_model, duration, K set) scans are computed once.
    Columns: trajectory, omega_r1_dps, imu_model, duration_s, theory_column,
    predicted (the theory column, m), then every k_scan column (K, omega_r2,
    omega_r2_dps, feasible, period_s, ...).
    """
    from .. import theory, units

    column = THEORY_COLUMNS.get(measure, measure)
    df = comparison_rows(runs)
    keys = pd.DataFrame({"trajectory": _plain(df["trajectory"]), "omega_r1_dps": df["omega_r1_dps"].astype(float),
                         "imu_model": _plain(df["imu_model"]), "duration_s": df["duration_s"].astype(float),
                         "K": df["K"].astype(float)})
    cache: dict = {}
    parts = []
    for (traj, w1, model), g in keys.groupby(["trajectory", "omega_r1_dps", "imu_model"], sort=True):
        durations = sorted(set(g["duration_s"].tolist()))
        if len(durations) != 1:
            raise ValueError(f"theory_predictions: {traj}, {w1} deg/s, {model}: several durations {durations}")
        if model not in imu_specs:
            raise KeyError(f"theory_predictions: no ImuSpec for imu_model {model!r} (have {sorted(imu_specs)})")
        ks = tuple(float(k) for k in (k_grid if k_grid is not None else sorted(set(g["K"].tolist()))))
        ck = (float(w1), model, durations[0], ks)
        if ck not in cache:
            cache[ck] = theory.k_scan(units.dps(float(w1)), list(ks), imu_specs[model], durations[0],
                                      **k_scan_options)
        scan = cache[ck]
        if column not in scan.columns:
            raise KeyError(f"theory_predictions: k_scan has no column {column!r}")
        part = scan.copy()
        part.attrs = {}
        part.insert(0, "predicted", part[column].astype(float))
        part.insert(0, "theory_column", column)
        part.insert(0, "duration_s", durations[0])
        part.insert(0, "imu_model", model)
        part.insert(0, "omega_r1_dps", float(w1))
        part.insert(0, "trajectory", traj)
        parts.append(part)
    if not parts:
        return pd.DataFrame({c: [] for c in ("trajectory", "omega_r1_dps", "imu_model", "duration_s",
                                             "theory_column", "predicted", "K")})
    return pd.concat(parts, ignore_index=True)

