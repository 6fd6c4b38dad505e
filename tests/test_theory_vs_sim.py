"""Simulation against the K-value theory (issue 3, last "must show").

The stationary ``earth: simplified`` simulation (nonlinear strapdown navigation of
exact kinematic increments, corrupted by constant biases) is compared with the
first-order predictions of ``crmsim.theory`` -- the Fourier bookkeeping of the
linear error equations, an independent computation -- for bias-only fixed IMU
specs at K in {1/2, 2, 3, 4, -2} and omega_r1 = 60 deg/s, over 60 s (10 periods,
5 for K = 1/2, so every prediction is evaluated in 'exact' mode).

Compared quantities (2 % of the predicted magnitude):

* k_scan: horizontal position error and dP_U at 60 s, |mean phi| over whole periods
  (k_scan's ``phi_mean_rad`` is the norm of the time-averaged phi vector);
* predict: the dP vector (E, N, U) at 60 s, the whole-period mean phi vector, and
  the whole-period mean of the attitude error norm |phi(t)|.

The simulation differs from first order by terms of second order in the errors
(0.1-0.8 % of the scalars here).  ``test_residual_is_second_order`` shows that at
1/10 of the errors every comparison passes and the relative residual shrinks ~10x
(a first-order mismatch would not shrink); ``test_north_residual_is_the_phi_cross_c_nabla_term``
identifies its gyro x accelerometer part as the term -phi x (C nabla).  That term
(~3.7 mm North) is 2.2-2.4 % of the small dP_N component at K = 3 and 4 for the
mixed spec: those two component checks are strict xfails (see SECOND_ORDER_DP_N).
"""
from functools import lru_cache

import numpy as np
import pytest

from crmsim import imu, platform, run, theory, trajectory

K_VALUES = (0.5, 2.0, 3.0, 4.0, -2.0)
OMEGA_R1_DPS = 60.0
DURATION = 60.0
TS_RATE_HZ = 500.0
TOL = 0.02

#: Bias-only fixed specs: gyro bias (deg/h) and accelerometer bias (mg) per S2 axis.
SPECS = {
    "equal": ([24.0, 24.0, 24.0], [2.0, 2.0, 2.0]),
    "mixed": ([24.0, -12.0, 18.0], [2.0, -1.0, 1.5]),
}

#: A vector component whose predicted magnitude is below NEAR_ZERO times the vector's norm is
#: compared with 2 % of the vector norm instead of 2 % of itself (e.g. dP_N at K = 2: 1.7 mm of
#: a 1.39 m error for the equal spec, where the second-order residual is a few mm).
NEAR_ZERO = 0.1


def _spec(name: str, scale: float = 1.0) -> imu.ImuSpec:
    gyro, accel = SPECS[name]
    return imu.parse_imu_spec({"gyro": {"bias_dph": [scale * v for v in gyro]},
                               "accel": {"bias_mg": [scale * v for v in accel]}})


def _scheme(K: float):
    return platform.make_scheme("crm", OMEGA_R1_DPS, k=K)


def _whole_periods_end(K: float) -> float:
    """Largest whole number of modulation periods within DURATION (s)."""
    sch = _scheme(K)
    T = theory.modulation_period(sch.omega_r1, sch.omega_r2).period_s
    return np.floor(DURATION / T + 1e-9) * T


def _window_mean(t: np.ndarray, y: np.ndarray, t_end: float) -> np.ndarray:
    """Trapezoidal time average of samples y(t) over [0, t_end]."""
    sel = t <= t_end + 1e-9
    assert abs(t[sel][-1] - t_end) < 1e-9 and t[0] == 0.0
    return np.trapezoid(y[sel], t[sel], axis=0) / t_end


@lru_cache(maxsize=None)
def _scan(name: str, scale: float = 1.0):
    w1 = _scheme(2.0).omega_r1
    return theory.k_scan(w1, K_VALUES, _spec(name, scale), DURATION).set_index("K")


@lru_cache(maxsize=None)
def _sim(name: str, K: float, scale: float = 1.0) -> dict:
    res = run.simulate(trajectory.load_trajectory("stationary"), _scheme(K), imu=_spec(name, scale),
                       duration=DURATION, earth_model="simplified", timeseries_rate_hz=TS_RATE_HZ)
    assert res.status == "ok" and res.duration == pytest.approx(DURATION)
    s, ts = res.stats, res.timeseries
    t = ts["t"].to_numpy()
    phi = ts[["phi_E", "phi_N", "phi_U"]].to_numpy()
    t_end = _whole_periods_end(K)
    return {"t": t, "phi": phi, "t_end": t_end,
            "dp": np.array([s["pE_final_m"], s["pN_final_m"], s["pU_final_m"]]),
            "dp_h": s["ph_final_m"], "dp_u": s["pU_final_m"],
            "mean_phi": _window_mean(t, phi, t_end),
            "mean_phi_norm": float(_window_mean(t, np.linalg.norm(phi, axis=1), t_end))}


@lru_cache(maxsize=None)
def _pred(name: str, K: float, scale: float = 1.0) -> dict:
    sch = _scheme(K)
    p = theory.predict(sch.omega_r1, sch.K, _spec(name, scale))
    sim = _sim(name, K, scale)
    t_end = sim["t_end"]
    phi_t = p.phi.at(sim["t"])  # first-order phi at the simulation's sample times
    return {"dp": p.dp.at(DURATION), "mean_phi": p.phi.exact_mean(t_end),
            "mean_phi_norm": float(_window_mean(sim["t"], np.linalg.norm(phi_t, axis=1), t_end))}


def _rel(sim: float, pred: float) -> float:
    return abs(sim - pred) / abs(pred)


def _component_rel(sim: np.ndarray, pred: np.ndarray) -> np.ndarray:
    """Per-component |sim - pred| / reference, reference = |pred_i|, or |pred| for near-zero components."""
    norm = np.linalg.norm(pred)
    ref = np.where(np.abs(pred) < NEAR_ZERO * norm, norm, np.abs(pred))
    return np.abs(sim - pred) / ref


CASES = [(name, K) for name in SPECS for K in K_VALUES]
IDS = [f"{name}-K{K:g}" for name, K in CASES]


@pytest.mark.parametrize("name,K", CASES, ids=IDS)
def test_k_scan_predictions_match_simulation(name, K):
    """k_scan's dP horizontal, dP_U (60 s) and |mean phi| (whole periods) agree within 2 %."""
    row = _scan(name).loc[K]
    assert bool(row["feasible"]) and row["evaluation"] == "exact"
    assert _whole_periods_end(K) == pytest.approx(DURATION)  # 60 s is a whole number of periods
    sim = _sim(name, K)
    checks = {
        "dP_horizontal": (sim["dp_h"], row["dP_horizontal_m_bias"]),
        "dP_U": (sim["dp_u"], row["dP_U_m_bias"]),  # signed for a fixed spec
        "|mean phi|": (float(np.linalg.norm(sim["mean_phi"])), row["phi_mean_rad_bias"]),
    }
    for label, (s, p) in checks.items():
        assert _rel(s, p) <= TOL, f"{label}: sim {s:.6g}, k_scan {p:.6g}, rel {_rel(s, p):.3%}"
    # bias-only spec: the 'total' columns are the bias columns
    for col in ("dP_horizontal_m", "dP_U_m", "phi_mean_rad"):
        assert row[f"{col}_total"] == pytest.approx(row[f"{col}_bias"], rel=1e-12, abs=1e-15)



#: dP_N at K = 3 and 4 for the mixed spec is a small component (12-13 % of |dP|, by cancellation
#: between the gyro and accelerometer terms of A_N t^2/2 + B_N t) and misses 2 % of itself by the
#: second-order gyro x accelerometer cross term -phi x (C nabla) (+3.7 / +3.8 mm, see
#: test_north_residual_is_the_phi_cross_c_nabla_term): sim -0.1528 / -0.1701 m vs first order
#: -0.1566 / -0.1740 m, i.e. 2.4 % / 2.2 %.  At 1/10 of the errors they agree to 0.24 % / 0.22 %.
SECOND_ORDER_DP_N = {("mixed", 3.0), ("mixed", 4.0)}
DP_CASES = [pytest.param(name, K, id=f"{name}-K{K:g}", marks=pytest.mark.xfail(
    strict=True, reason="dP_N: first-order theory vs second-order gyro x accel cross term -phi x (C nabla)"))
    if (name, K) in SECOND_ORDER_DP_N else pytest.param(name, K, id=f"{name}-K{K:g}") for name, K in CASES]


def _check_dp_components(name, K, scale=1.0):
    sim, pred = _sim(name, K, scale), _pred(name, K, scale)
    rel = _component_rel(sim["dp"], pred["dp"])
    assert np.all(rel <= TOL), f"dP sim {sim['dp']}, predict {pred['dp']}, rel {rel}"


def _check_phi_components(name, K, scale=1.0):
    sim, pred = _sim(name, K, scale), _pred(name, K, scale)
    rel = _component_rel(sim["mean_phi"], pred["mean_phi"])
    assert np.all(rel <= TOL), f"mean phi sim {sim['mean_phi']}, predict {pred['mean_phi']}, rel {rel}"
    r = _rel(sim["mean_phi_norm"], pred["mean_phi_norm"])
    assert r <= TOL, f"mean |phi| sim {sim['mean_phi_norm']:.6g}, predict {pred['mean_phi_norm']:.6g}, rel {r:.3%}"


@pytest.mark.parametrize("name,K", DP_CASES)
def test_predict_position_components_match_simulation(name, K):
    """predict: dP (E, N, U) at 60 s within 2 % per component (near-zero components: 2 % of |dP|)."""
    _check_dp_components(name, K)


@pytest.mark.parametrize("name,K", CASES, ids=IDS)
def test_predict_attitude_match_simulation(name, K):
    """predict: whole-period mean phi (E, N, U) and whole-period mean of |phi(t)| within 2 %."""
    _check_phi_components(name, K)
    # predict and k_scan are the same first-order numbers
    pred, row = _pred(name, K), _scan(name).loc[K]
    assert np.hypot(*pred["dp"][:2]) == pytest.approx(row["dP_horizontal_m_bias"], rel=1e-9)
    assert pred["dp"][2] == pytest.approx(row["dP_U_m_bias"], rel=1e-9)
    assert np.linalg.norm(pred["mean_phi"]) == pytest.approx(row["phi_mean_rad_bias"], rel=1e-9)


@pytest.mark.parametrize("name,K", CASES, ids=IDS)
def test_residual_is_second_order(name, K):
    """At 1/10 of the errors every component agrees within 2 %, and the relative sim - theory residual
    (vectors, relative to their norm) shrinks by more than 4x -- a first-order mismatch would not."""
    _check_dp_components(name, K, 0.1)
    _check_phi_components(name, K, 0.1)
    res = {}
    for scale in (1.0, 0.1):
        sim, pred = _sim(name, K, scale), _pred(name, K, scale)
        res[scale] = max(np.linalg.norm(sim["dp"] - pred["dp"]) / np.linalg.norm(pred["dp"]),
                         np.linalg.norm(sim["mean_phi"] - pred["mean_phi"]) / np.linalg.norm(pred["mean_phi"]))
    assert res[0.1] < 0.25 * res[1.0], res


def _cumtrapz(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    out = np.zeros_like(y)
    out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t)[:, None], axis=0)
    return out


@pytest.mark.parametrize("K", K_VALUES, ids=[f"K{K:g}" for K in K_VALUES])
def test_north_residual_is_the_phi_cross_c_nabla_term(K):
    """The gyro x accelerometer part of the sim - theory residual in dP (mixed spec) is the second-order
    term dV_dot = -phi x (C nabla) (the tilted attitude rotating the accelerometer bias), integrated
    twice with the first-order phi(t) of the gyro bias.  It is ~3.4-3.8 mm North for every K here."""
    gyro, accel = SPECS["mixed"]
    sims = {}
    for key, g, a in (("both", gyro, accel), ("gyro", gyro, [0.0] * 3), ("accel", [0.0] * 3, accel)):
        spec = imu.parse_imu_spec({"gyro": {"bias_dph": g}, "accel": {"bias_mg": a}})
        res = run.simulate(trajectory.load_trajectory("stationary"), _scheme(K), imu=spec, duration=DURATION,
                           earth_model="simplified")
        s = res.stats
        dp = np.array([s["pE_final_m"], s["pN_final_m"], s["pU_final_m"]])
        sims[key] = dp - theory.predict(_scheme(K).omega_r1, K, spec).dp.at(DURATION)
    cross_sim = sims["both"] - sims["gyro"] - sims["accel"]

    sch, spec = _scheme(K), _spec("mixed")
    t = np.linspace(0.0, DURATION, 60001)
    phi = theory.predict(sch.omega_r1, K, gyro_bias=spec.gyro.bias).phi.at(t)
    c_nabla = theory.attitude_matrix(sch.omega_r1, sch.omega_r2, t) @ spec.accel.bias
    cross_theory = _cumtrapz(_cumtrapz(-np.cross(phi, c_nabla), t), t)[-1]
    assert np.linalg.norm(cross_sim - cross_theory) <= 0.05 * np.linalg.norm(cross_theory), (cross_sim, cross_theory)
    assert cross_theory[1] > 3e-3  # the North component dominates
