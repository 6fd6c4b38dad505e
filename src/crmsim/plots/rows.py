"""Choosing the runs a figure shows: one study's IMU model and rate, a K, trajectories and schemes, and the
ok runs among them."""
from __future__ import annotations

import numpy as np
import pandas as pd


def _str(col: pd.Series) -> np.ndarray:
    return col.astype(str).to_numpy()


def _only(runs: pd.DataFrame, column: str, value, what: str):
    """The requested value, or the single value present in the column (else ValueError)."""
    if value is not None:
        return value
    present = sorted(set(_str(runs[column]))) if column != "omega_r1_dps" else sorted(
        set(runs[column].astype(float).tolist()))
    if len(present) != 1:
        raise ValueError(f"plots: several {what} present {present}; choose one with {column}=...")
    return present[0]


def _select(runs: pd.DataFrame, *, imu_model=None, omega_r1_dps=None, K=None, trajectories=None,
            schemes=None) -> pd.DataFrame:
    mask = np.ones(len(runs), dtype=bool)
    if imu_model is not None:
        mask &= _str(runs["imu_model"]) == str(imu_model)
    if omega_r1_dps is not None:
        mask &= np.isclose(runs["omega_r1_dps"].astype(float).to_numpy(), float(omega_r1_dps))
    if K is not None:
        mask &= np.isclose(runs["K"].astype(float).to_numpy(), float(K))
    if trajectories is not None:
        mask &= np.isin(_str(runs["trajectory"]), [str(t) for t in trajectories])
    if schemes is not None:
        mask &= np.isin(_str(runs["scheme"]), list(schemes))
    return runs.loc[mask]


def _trajectories(df: pd.DataFrame, trajectories) -> list[str]:
    if trajectories is not None:
        return [str(t) for t in trajectories]
    return sorted(set(_str(df["trajectory"])))


def _ok(df: pd.DataFrame) -> np.ndarray:
    return _str(df["status"]) == "ok"

