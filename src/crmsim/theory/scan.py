"""K scans: predicted errors of an IMU spec over a grid of K at fixed omega_r1 (rad/s), and the best K.

Angles in rad, positions in m, ENU; the IMU spec's errors are in S2 axes (crmsim.imu).
"""
from __future__ import annotations

from typing import Iterable

import numpy as np

from ..errors import ConfigError, check_finite
from ..imu import ImuSpec, skew_installation
from .feasibility import feasibility
from .forcing import STANDARD_GRAVITY, _rate
from .model import EVALUATION_MODES, ResponseModel, SensorErrors
from .period import modulation_period
from .series import RESONANCE_TOL

SCAN_TERMS = ("bias", "scale_factor", "installation", "total")


def _spec_components(spec: ImuSpec) -> list:
    """One SensorErrors per independent standard-normal variate of a 'normal' spec (its sigma)."""
    out = []
    for triad_name in ("gyro", "accel"):
        triad = getattr(spec, triad_name)
        for i in range(3):
            for attr, vec in (("bias", triad.bias), ("scale_factor", triad.scale_factor)):
                if vec[i]:
                    v = np.zeros(3)
                    v[i] = vec[i]
                    out.append(SensorErrors(**{f"{triad_name}_{attr}": v}))
        if triad.nonorthogonality is not None:
            for i in range(3):
                for j in range(3):
                    if triad.nonorthogonality[i][j]:
                        m = np.zeros((3, 3))
                        m[i, j] = triad.nonorthogonality[i][j]
                        out.append(SensorErrors(**{f"{triad_name}_misalignment": m}))
        else:
            for i in range(3):
                if triad.installation[i]:
                    g = np.zeros(3)
                    g[i] = triad.installation[i]
                    out.append(SensorErrors(**{f"{triad_name}_misalignment": skew_installation(g)}))
    return out


def _stack_errors(errs: list) -> dict:
    """Stack a list of SensorErrors into arrays with a leading sample axis."""
    return {"gyro_bias": np.array([e.gyro_bias for e in errs]),
            "accel_bias": np.array([e.accel_bias for e in errs]),
            "gyro_sf": np.array([e.gyro_scale_factor for e in errs]),
            "accel_sf": np.array([e.accel_scale_factor for e in errs]),
            "gyro_mis": np.array([e.gyro_misalignment for e in errs]),
            "accel_mis": np.array([e.accel_misalignment for e in errs])}


def _term_weights(stacked: dict, term: str) -> dict:
    """Per-source weight arrays (leading sample axis) of one error group, or of all ('total')."""
    n = len(stacked["gyro_bias"])
    zeros_v, zeros_m = np.zeros((n, 3)), np.zeros((n, 3, 3))

    def diag(v):
        out = np.zeros((n, 3, 3))
        out[:, [0, 1, 2], [0, 1, 2]] = v
        return out

    use = {"bias", "scale_factor", "installation"} if term == "total" else {term}
    return {
        "gyro_bias": stacked["gyro_bias"] if "bias" in use else zeros_v,
        "accel_bias": stacked["accel_bias"] if "bias" in use else zeros_v,
        "gyro_matrix": (diag(stacked["gyro_sf"]) if "scale_factor" in use else zeros_m)
        + (stacked["gyro_mis"] if "installation" in use else zeros_m),
        "accel_matrix": (diag(stacked["accel_sf"]) if "scale_factor" in use else zeros_m)
        + (stacked["accel_mis"] if "installation" in use else zeros_m),
    }


def _apply_maps(maps: dict, weights: dict) -> np.ndarray:
    """(n_samples, 3) outputs from per-source tensors and per-source weight arrays."""
    total = 0.0
    for name, tensor in maps.items():
        w = weights[name]  # (S, ...)
        sub = "abc,sbc->sa" if w.ndim == 3 else "ab,sb->sa"
        total = total + np.einsum(sub, tensor, w)
    return total


def k_scan(omega_r1: float, k_grid: Iterable[float], imu_spec, duration: float, n_samples: int = 2000,
           *, statistic: str = "mean_norm", seed: int = 0, evaluate: str = "auto",
           gravity: float = STANDARD_GRAVITY, tol: float = RESONANCE_TOL,
           best_column: str = "dP_horizontal_m_total"):
    """Predicted errors over a grid of K at fixed omega_r1 (rad/s), as a pandas DataFrame.

    Columns: K, omega_r2 (rad/s), omega_r2_dps, feasible, period_s (NaN when no
    common period exists), beat_period_s (NaN unless near a resonance),
    unmodulated (comma-separated term names), evaluation (mode used) and, for
    each term group in (bias, scale_factor, installation, total):
    ``phi_mean_rad_<term>`` (|mean phi over [0, duration]|, rad),
    ``dP_horizontal_m_<term>`` (sqrt(dP_E^2 + dP_N^2) at duration, m) and
    ``dP_U_m_<term>`` (m).

    "At duration" (evaluate='auto'): when duration is a whole number of periods
    the exact first-order value (= its secular part, A t^2/2 + B t for
    non-resonant K); for non-integer periods the secular + constant part (the
    trend) evaluated at t = duration; near a resonance, where the duration is
    shorter than the slowest oscillation, the exact first-order value.  Force one
    rule with evaluate='trend' | 'exact' | 'secular'.

    Fixed specs use their values (dP_U signed).  'normal' specs: with
    statistic='mean_norm' the columns are expected values of the norms (dP_U:
    of |dP_U|) over ``n_samples`` draws of crmsim.imu.draw_imu(spec, seed, i) --
    the same draws for every K (paired); with statistic='rms' they are the exact
    root-mean-square values.  df.attrs holds best_k, best_k_margin (see :func:`best_k`).
    """
    import pandas as pd

    from .. import units
    from ..imu import draw_imu, load_imu_spec

    w1 = _rate("omega_r1", omega_r1)
    if w1 == 0.0:
        raise ConfigError("omega_r1", omega_r1, "non-zero rad/s (K is undefined at 0)")
    dur = check_finite("duration", duration)
    if dur <= 0:
        raise ConfigError("duration", duration, "a duration > 0 s")
    if statistic not in ("mean_norm", "rms"):
        raise ConfigError("statistic", statistic, "mean_norm | rms")
    if evaluate not in EVALUATION_MODES:
        raise ConfigError("evaluate", evaluate, " | ".join(EVALUATION_MODES))
    spec = load_imu_spec(imu_spec)
    ks = [check_finite("k_grid", k, "finite K values") for k in k_grid]
    if not ks:
        raise ConfigError("k_grid", list(k_grid), "at least one K value")

    nominal = SensorErrors.from_spec(spec)
    if spec.distribution == "fixed":
        stat = "fixed"
        samples = [nominal]
        weights = {term: _term_weights(_stack_errors(samples), term) for term in SCAN_TERMS}
    elif statistic == "rms":
        # Exact RMS: the outputs are linear in independent N(0, 1) variates, one per error constant,
        # so the mean square is the sum of the squared responses to each constant at its sigma.
        stat = "rms"
        stacked = _stack_errors(_spec_components(spec) or [SensorErrors()])
        weights = {term: _term_weights(stacked, term) for term in SCAN_TERMS}
    else:
        stat = "mean_norm"
        if not isinstance(n_samples, int) or n_samples < 1:
            raise ConfigError("n_samples", n_samples, "an integer >= 1")
        stacked = _stack_errors([SensorErrors.from_draw(draw_imu(spec, seed, i)) for i in range(n_samples)])
        weights = {term: _term_weights(stacked, term) for term in SCAN_TERMS}

    rows = []
    for k in ks:
        w2 = k * w1
        model = ResponseModel(w1, w2, gravity, tol)
        feas = feasibility(w1, w2, tol)
        per = modulation_period(w1, w2)
        mode = model.evaluation_mode(dur, evaluate)
        row = {"K": k, "omega_r2": w2, "omega_r2_dps": units.to_dps(w2), "feasible": feas.feasible,
               "period_s": per.period_s if per.period_s is not None else float("nan"),
               "beat_period_s": feas.beat_period_s if feas.beat_period_s is not None else float("nan"),
               "unmodulated": ",".join(feas.unmodulated), "evaluation": mode}
        phi_map = model.linear_map("phi_mean", dur, mode)
        dp_map = model.linear_map("dp", dur, mode)
        for term in SCAN_TERMS:
            phi = _apply_maps(phi_map, weights[term])
            dp = _apply_maps(dp_map, weights[term])
            phi_n = np.linalg.norm(phi, axis=1)
            hor = np.hypot(dp[:, 0], dp[:, 1])
            up = dp[:, 2]
            if stat == "fixed":
                vals = (phi_n[0], hor[0], up[0])
            elif stat == "rms":
                vals = (np.sqrt(np.sum(phi_n ** 2)), np.sqrt(np.sum(hor ** 2)), np.sqrt(np.sum(up ** 2)))
            else:
                vals = (phi_n.mean(), hor.mean(), np.abs(up).mean())
            row[f"phi_mean_rad_{term}"] = float(vals[0])
            row[f"dP_horizontal_m_{term}"] = float(vals[1])
            row[f"dP_U_m_{term}"] = float(vals[2])
        rows.append(row)
    df = pd.DataFrame(rows)
    df.attrs.update({"omega_r1": w1, "omega_r1_dps": units.to_dps(w1), "duration_s": dur,
                     "imu": spec.name, "distribution": spec.distribution, "statistic": stat,
                     "evaluate": evaluate, "n_samples": n_samples if stat == "mean_norm" else None,
                     "seed": seed})
    bk, margin = best_k(df, best_column)
    df.attrs.update({"best_k": bk, "best_k_margin": margin, "best_k_column": best_column})
    return df


def best_k(df, column: str = "dP_horizontal_m_total", feasible_only: bool = True) -> tuple:
    """(K with the smallest |column|, margin = second smallest |column| - smallest).

    Only feasible rows count unless feasible_only=False.  The margin is in the
    column's unit; it is NaN when fewer than two candidates remain, and
    (NaN, NaN) is returned when there is none.
    """
    if column not in df.columns:
        raise ConfigError("column", column, "one of " + ", ".join(map(str, df.columns)))
    sub = df[df["feasible"]] if feasible_only and "feasible" in df.columns else df
    vals = np.abs(sub[column].to_numpy(dtype=float))
    ok = np.isfinite(vals)
    if not ok.any():
        return float("nan"), float("nan")
    ks = sub["K"].to_numpy(dtype=float)[ok]
    vals = vals[ok]
    order = np.argsort(vals, kind="stable")
    margin = float(vals[order[1]] - vals[order[0]]) if len(order) > 1 else float("nan")
    return float(ks[order[0]]), margin
