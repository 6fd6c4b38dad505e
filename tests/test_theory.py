"""K-value theory: every closed form against numerical quadrature of the error equations.

The reference here is independent of crmsim.theory: the attitude C(t) = R_y(w1 t) R_x(w2 t)
is built from elementary rotations in this file, the S2 rate is checked against a finite
difference of C, and the linear error equations

    phi_dot = -C (eps + M_g omega),  dV_dot = f x phi + C (nabla + M_a C^T f),  dP_dot = dV

are integrated with scipy's DOP853 (rtol 1e-11).  Error vectors are O(1) in SI units: the
equations are linear, so the scale is irrelevant and tolerances stay simple.  Only the
nonlinear check uses realistic (Table 1) magnitudes.
"""
from __future__ import annotations

import argparse
import json
import math
import warnings
from fractions import Fraction

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import logm

from crmsim import theory, theory_cli, units
from crmsim.errors import ConfigError
from crmsim.imu import ImuSpec, TriadSpec, load_imu_spec, skew_installation
import errata_oracles

G = 9.80665
F_N = np.array([0.0, 0.0, G])
W60 = units.dps(60.0)


# ----------------------------------------------------------------------------- reference


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def c_ref(t, w1, w2):
    return rot_y(w1 * t) @ rot_x(w2 * t)


def rate_ref(t, w1, w2):
    """S2 rate [w2, w1 cos w2t, -w1 sin w2t]; test_s2_rate_is_vee_of_ct_dc checks it."""
    return np.array([w2, w1 * math.cos(w2 * t), -w1 * math.sin(w2 * t)])


def quadrature(w1, w2, t_eval, gyro_bias=None, accel_bias=None, gyro_matrix=None, accel_matrix=None):
    """Integrate the linear error equations; returns dict of arrays (len(t_eval), 3).

    Keys: phi, dv, dp and phi_int (= int_0^t phi, for time averages).
    """
    eps = np.zeros(3) if gyro_bias is None else np.asarray(gyro_bias, float)
    nab = np.zeros(3) if accel_bias is None else np.asarray(accel_bias, float)
    mg = np.zeros((3, 3)) if gyro_matrix is None else np.asarray(gyro_matrix, float)
    ma = np.zeros((3, 3)) if accel_matrix is None else np.asarray(accel_matrix, float)

    def rhs(t, y):
        c = c_ref(t, w1, w2)
        phi, dv = y[3:6], y[6:9]
        dphi = -c @ (eps + mg @ rate_ref(t, w1, w2))
        ddv = np.cross(F_N, phi) + c @ (nab + ma @ (c.T @ F_N))
        return np.concatenate([phi, dphi, ddv, dv])

    t_eval = np.atleast_1d(np.asarray(t_eval, float))
    sol = solve_ivp(rhs, (0.0, float(t_eval[-1])), np.zeros(12), t_eval=t_eval, method="DOP853",
                    rtol=1e-11, atol=1e-13)
    assert sol.success
    y = sol.y.T
    return {"phi_int": y[:, 0:3], "phi": y[:, 3:6], "dv": y[:, 6:9], "dp": y[:, 9:12]}


def quadrature_matrix_constants(w1, w2, period):
    """(Cbar, Phi0, Psi0) of C(t) from whole-period averages of its first two integrals."""

    def rhs(t, y):
        i1, i2 = y[0:9], y[9:18]
        return np.concatenate([c_ref(t, w1, w2).ravel(), i1, i1, i2])

    sol = solve_ivp(rhs, (0.0, period), np.zeros(36), method="DOP853", rtol=1e-11, atol=1e-13)
    y = sol.y[:, -1]
    cbar = y[0:9].reshape(3, 3) / period
    # mean of I1 over [0, T] = Cbar T/2 + Phi0; mean of I2 = Cbar T^2/6 + Phi0 T/2 + Psi0
    phi0 = y[18:27].reshape(3, 3) / period - cbar * period / 2
    psi0 = y[27:36].reshape(3, 3) / period - cbar * period ** 2 / 6 - phi0 * period / 2
    return cbar, phi0, psi0


def fit_powers(t, values, powers):
    """Least-squares coefficients of values(t) = sum_p c_p t^p (no constant), with the max residual."""
    a = np.stack([t ** p for p in powers], axis=1)
    coef, *_ = np.linalg.lstsq(a, values, rcond=None)
    return coef, np.max(np.abs(a @ coef - values))


def close(a, b, rtol=1e-7, scale=None):
    """|a - b| <= rtol * (scale or max(|b|, tiny))."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    s = float(np.max(np.abs(b))) if scale is None else scale
    return np.max(np.abs(a - b)) <= rtol * max(s, 1e-300)


def period_of(w1, K):
    return theory.modulation_period(w1, K * w1).period_s


RNG = np.random.default_rng(20240613)
#: Random outer rates (both signs) and rational K (negative ones too), with random error vectors.
GENERIC_CASES = [
    (float(RNG.choice([-1, 1]) * RNG.uniform(0.8, 1.6)), K, RNG.normal(size=3), RNG.normal(size=3))
    for K in (2.0, 3.0, 4.0, -2.0, 0.5, 5 / 3, -1.5, 2 / 3, -3.0, 0.25)
]


def offdiag(rng):
    n = rng.normal(size=(3, 3))
    np.fill_diagonal(n, 0.0)
    return n


# ----------------------------------------------------------------------------- kinematics (Eq. 1, 2, 8)


def test_attitude_trigpoly_is_ry_rx_and_eq2_sign():
    """Eq. 1 as R_y R_x; Eq. 2's (1,2) element is (cos bt - cos at)/2 (the paper prints the negative)."""
    c_poly = theory.attitude_trigpoly()
    w1, w2 = 1.3, -0.45
    a, b = w1 + w2, w1 - w2
    for t in (0.0, 0.37, 2.9, 11.1):
        ref = c_ref(t, w1, w2)
        assert np.allclose(c_poly.evaluate(t, w1, w2), ref, atol=1e-14)
        assert np.allclose(theory.attitude_matrix(w1, w2, t), ref, atol=1e-14)
        assert ref[0, 1] == pytest.approx((math.cos(b * t) - math.cos(a * t)) / 2, abs=1e-14)
        assert ref[0, 2] == pytest.approx(math.sin(w1 * t) * math.cos(w2 * t), abs=1e-14)  # Eq. 1's missing t
        if t > 0:
            assert abs(ref[0, 1] - (math.cos(a * t) - math.cos(b * t)) / 2) > 1e-3  # printed Eq. 2 is wrong


def test_s2_rate_is_vee_of_ct_dc():
    """Eq. 8 is the negative of the rate that fits Eq. 1: vee(C^T dC/dt) = [w2, w1 c2, -w1 s2]."""
    w1, w2 = 0.9, 1.7
    h = 1e-6
    for t in (0.2, 1.1, 4.0):
        dc = (c_ref(t + h, w1, w2) - c_ref(t - h, w1, w2)) / (2 * h)
        omega_skew = c_ref(t, w1, w2).T @ dc
        vee = np.array([omega_skew[2, 1], omega_skew[0, 2], omega_skew[1, 0]])
        assert np.allclose(vee, rate_ref(t, w1, w2), atol=1e-8)
        assert np.allclose(theory.body_rate_s2(w1, w2, t), vee, atol=1e-8)
        paper_eq8 = np.array([-w2, -w1 * math.cos(w2 * t), w1 * math.sin(w2 * t)])
        assert np.allclose(paper_eq8, -vee, atol=1e-8)


# ----------------------------------------------------------------------------- Cbar, Phi0, Psi0 (§3)


@pytest.mark.parametrize("K", [2.0, 3.0, -2.0, 0.5, 5 / 3, 0.0, 1.0, -1.0])
def test_matrix_constants_against_quadrature(K):
    w1 = 1.1
    period = period_of(w1, K)
    ref = quadrature_matrix_constants(w1, K * w1, period)
    mach = theory.matrix_constants(w1, K)
    errata = errata_oracles.errata_matrix_constants(w1, K)
    for r, m, e in zip(ref, mach, errata):
        assert close(m, r, 1e-8, scale=1.0)
        assert close(e, r, 1e-8, scale=1.0)


# ----------------------------------------------------------------------------- bias chain (Eq. 30-36, 42-43)


@pytest.mark.parametrize("case", range(len(GENERIC_CASES)))
def test_bias_closed_forms_against_quadrature(case):
    w1, K, eps, nab = GENERIC_CASES[case]
    period = period_of(w1, K)
    t = np.array([1.0, 2.0, 3.0]) * period
    q = quadrature(w1, K * w1, t, gyro_bias=eps, accel_bias=nab)
    # quadrature-derived quantities: E[phi] = time average; A, B by fitting the values at nT
    mean_phi_q = q["phi_int"][-1] / t[-1]
    a_q, res_a = fit_powers(t, q["dv"], [1])
    coef, res_b = fit_powers(t, q["dp"], [2, 1])
    assert res_a < 1e-7 * np.abs(q["dv"]).max() and res_b < 1e-7 * np.abs(q["dp"]).max()
    assert np.allclose(coef[0], a_q[0] / 2, rtol=1e-7, atol=1e-9)  # dP = A t^2/2 + B t
    A_q, B_q = a_q[0], coef[1]

    pred = theory.predict(w1, K, gyro_bias=eps, accel_bias=nab)
    assert close(pred.mean_phi, mean_phi_q, 1e-8)
    assert close(pred.velocity_slope, A_q, 1e-7)
    assert close(pred.position_slope, B_q, 1e-7)
    assert close(theory.mean_attitude_error(w1, K, gyro_bias=eps), mean_phi_q, 1e-8)
    assert close(theory.velocity_slope(w1, K, gyro_bias=eps), A_q, 1e-7)
    assert close(theory.position_slope(w1, K, gyro_bias=eps, accel_bias=nab), B_q, 1e-7)
    # errata transcriptions against the same quadrature
    assert close(errata_oracles.errata_mean_phi_bias(w1, K, eps), mean_phi_q, 1e-8)
    assert close(errata_oracles.errata_velocity_slope_bias(w1, K, eps), A_q, 1e-7)
    assert close(errata_oracles.errata_position_slope_bias(w1, K, eps, nab), B_q, 1e-7)
    # phi(nT) = 0 for generic K (no secular attitude term)
    assert np.abs(q["phi"]).max() < 1e-8 * np.abs(mean_phi_q).max()


@pytest.mark.parametrize("K", [2.0, -2.0, 0.5, 5 / 3, 3.0])
def test_mean_velocity_of_accel_bias_eq34(K):
    """E[dV_nabla] = Phi0 nabla: the whole-period mean of dV = dP(nT)/(nT) (accelerometer bias only)."""
    w1, nab = -1.2, np.array([0.4, -1.1, 0.7])
    t = np.array([2.0]) * period_of(w1, K)
    q = quadrature(w1, K * w1, t, accel_bias=nab)
    mean_dv = q["dp"][-1] / t[-1]
    assert close(theory.mean_velocity_accel_bias(w1, K, nab), mean_dv, 1e-8)
    assert close(errata_oracles.errata_mean_velocity_accel_bias(w1, K, nab), mean_dv, 1e-8)


@pytest.mark.parametrize("case", [0, 3, 5])
def test_position_increment_per_period(case):
    """dP(nT) - dP((n-1)T) = A T^2 (n - 1/2) + B T (corrected Eq. 42-43: grows with n)."""
    w1, K, eps, nab = GENERIC_CASES[case]
    period = period_of(w1, K)
    t = np.arange(1, 5) * period
    q = quadrature(w1, K * w1, t, gyro_bias=eps, accel_bias=nab)
    pred = theory.predict(w1, K, gyro_bias=eps, accel_bias=nab)
    dp_q = np.vstack([np.zeros(3), q["dp"]])
    for n in range(1, 5):
        inc_q = dp_q[n] - dp_q[n - 1]
        inc = theory.position_increment(pred.velocity_slope, pred.position_slope, period, n)
        assert close(inc, inc_q, 1e-7, scale=np.abs(q["dp"]).max())
        assert close(pred.position_increment(n, period), inc_q, 1e-7, scale=np.abs(q["dp"]).max())


def test_f_cross_phi_sign_from_nonlinear_strapdown():
    """Eq. 25/26/32 sign: a nonlinear attitude/velocity integration agrees with f x phi, not phi x f.

    The computed attitude integrates the biased gyro exactly (C_hat' = C_hat [omega_hat x]); the
    computed velocity integrates C_hat (f^S2 + nabla) - f^n.  Realistic (Table 1) magnitudes:
    the linear prediction must agree to second order (< 1 %).
    """
    w1, K = W60, 2.0
    w2 = K * w1

    def run(bias, nab, dur):
        def rhs(t, y):
            ch = y[:9].reshape(3, 3)
            om = rate_ref(t, w1, w2) + bias
            f_s2 = c_ref(t, w1, w2).T @ F_N + nab
            dch = ch @ np.array([[0, -om[2], om[1]], [om[2], 0, -om[0]], [-om[1], om[0], 0]])
            return np.concatenate([dch.ravel(), ch @ f_s2 - F_N, y[9:12]])

        sol = solve_ivp(rhs, (0, dur), np.concatenate([np.eye(3).ravel(), np.zeros(6)]), method="DOP853",
                        rtol=1e-12, atol=1e-14)
        y = sol.y[:, -1]
        err = logm(y[:9].reshape(3, 3) @ c_ref(dur, w1, w2).T).real  # = -[phi x] for C_hat = exp(-[phi x]) C
        return -np.array([err[2, 1], err[0, 2], err[1, 0]]), y[9:12], y[12:15]

    eps, nab = np.full(3, units.dph(24.0)), np.full(3, units.mg(2.0))
    dur = 31.0  # not a whole number of periods, so the linear phi is not zero
    phi_nl, dv_nl, dp_nl = run(eps, nab, dur)
    phi_l, dv_l, dp_l = theory.predict(w1, K, gyro_bias=eps, accel_bias=nab).at(dur)
    for nl, lin in ((phi_nl, phi_l), (dv_nl, dv_l), (dp_nl, dp_l)):
        assert np.linalg.norm(nl - lin) < 0.01 * np.linalg.norm(lin)
    # docs/corrections.md §5: eps_z alone at K = 2 gives dV_E < 0, = -g eps_z t/(K w1) at t = nT; phi x f would flip it
    eps_z = np.array([0.0, 0.0, units.dph(24.0)])
    _, dv_z, _ = run(eps_z, np.zeros(3), 30.0)
    expected = -G * eps_z[2] * 30.0 / (K * w1)
    assert theory.predict(w1, K, gyro_bias=eps_z).dv.at(30.0)[0] == pytest.approx(expected, rel=1e-9)
    assert dv_z[0] < 0
    assert dv_z[0] == pytest.approx(expected, rel=0.01)


# ----------------------------------------------------------------------------- special schemes (§4, §7)


@pytest.mark.parametrize("K", [0.0, 1.0, -1.0])
def test_special_schemes_against_quadrature(K):
    """SRM and K = +-1: closed forms (t, t^2, t^3 growth) from both the machinery and docs/corrections.md §7."""
    w1 = 1.05
    eps, nab = np.array([0.7, -1.3, 0.4]), np.array([-0.6, 0.9, 1.2])
    period = period_of(w1, K)
    t = np.arange(1, 4) * period
    q = quadrature(w1, K * w1, t, gyro_bias=eps, accel_bias=nab)
    pred = theory.predict(w1, K, gyro_bias=eps, accel_bias=nab)
    phi, dv, dp = pred.at_periods(np.arange(1, 4), period)
    for mine, key in ((phi, "phi"), (dv, "dv"), (dp, "dp")):
        assert close(mine, q[key], 1e-7)
    assert close(pred.mean_phi_over(t[-1]), q["phi_int"][-1] / t[-1], 1e-8)
    assert pred.growth_orders() == {"phi": 1, "dv": 2, "dp": 3}
    if K in (0.0, 1.0):
        e = errata_oracles.errata_scheme_closed_form(w1, K, eps, nab, t[-1])
        for key in ("phi", "dv", "dp"):
            assert close(e[key], q[key][-1], 1e-7)
        assert close(e["mean_phi"], q["phi_int"][-1] / t[-1], 1e-8)
    else:
        assert close(errata_oracles.errata_mean_phi_bias(w1, K, eps, t[-1]), q["phi_int"][-1] / t[-1], 1e-8)


def test_srm_roll_axis_growth_orders():
    """SRM with eps_y only: phi_N ~ t, dV_E ~ t^2, dP_E ~ t^3 (cubic fit of the quadrature)."""
    w1, eps = 0.9, np.array([0.0, 1.0, 0.0])
    t = np.arange(1, 5) * period_of(w1, 0.0)
    q = quadrature(w1, 0.0, t, gyro_bias=eps)
    coef, res = fit_powers(t, q["dp"][:, 0], [3, 2, 1])
    assert res < 1e-8 * np.abs(q["dp"]).max()
    assert coef[0] == pytest.approx(G / 6, rel=1e-7)
    pred = theory.predict(w1, 0.0, gyro_bias=eps)
    assert pred.dp.coefficient(3)[0] == pytest.approx(coef[0], rel=1e-7)
    assert pred.phi_rate[1] == pytest.approx(-1.0)


@pytest.mark.parametrize("K", ["1/2", "2", "3", "4", "-2"])
def test_errata_table7_reproduced_by_machinery(K):
    """docs/corrections.md §7 rows (an independent derivation) equal the general machinery, and quadrature."""
    K = float(Fraction(K))
    w1 = W60
    eps, nab = np.array([1.3, -0.8, 0.55]), np.array([0.2, 0.9, -1.4])
    row = errata_oracles.errata_table7(w1, K, eps, nab)
    pred = theory.predict(w1, K, gyro_bias=eps, accel_bias=nab)
    assert close(pred.mean_phi, row["mean_phi"], 1e-12)
    assert close(pred.velocity_slope, row["A"], 1e-12)
    assert close(pred.position_slope, row["B"], 1e-12)
    t = np.array([1.0, 2.0]) * period_of(w1, K)
    q = quadrature(w1, K * w1, t, gyro_bias=eps, accel_bias=nab)
    assert close(row["mean_phi"], q["phi_int"][-1] / t[-1], 1e-8)
    a_q, _ = fit_powers(t, q["dv"], [1])
    assert close(row["A"], a_q[0], 1e-7)


# ----------------------------------------------------------------------------- full model at arbitrary t


@pytest.mark.parametrize("K", [2.0, -2.0, 5 / 3, 0.5, -0.5, 0.0, 1.0, -1.0, 3.0, math.sqrt(2.0)])
def test_full_first_order_prediction_at_arbitrary_times(K):
    """Bias + scale factor + general misalignment on both triads, at non-period times."""
    rng = np.random.default_rng(int(1000 * abs(K)) + 7)
    w1 = float(rng.choice([-1, 1]) * rng.uniform(0.7, 1.5))
    eps, nab = rng.normal(size=3), rng.normal(size=3)
    mg, ma = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    t = np.sort(rng.uniform(0.5, 25.0, 6))
    q = quadrature(w1, K * w1, t, eps, nab, mg, ma)
    errors = theory.SensorErrors(eps, nab, np.diag(mg), np.diag(ma), mg - np.diag(np.diag(mg)),
                                 ma - np.diag(np.diag(ma)))
    phi, dv, dp = theory.predict(w1, K, errors).at(t)
    assert close(phi, q["phi"], 1e-8)
    assert close(dv, q["dv"], 1e-8)
    assert close(dp, q["dp"], 1e-8)


# ----------------------------------------------------------------------------- scale factor (Eq. 10-15, 37-40)


@pytest.mark.parametrize("K", [0.0, 0.5, -0.5, 1.0, -1.0, 2.0, 3.0, -2.0, 5 / 3])
def test_gyro_scale_factor_secular_rate(K):
    """Roll-axis drift w1 (dS_y+dS_z)/2 for every K != 0 (w1 dS_y for SRM); East term at K = +-1/2."""
    w1, ds = 1.2, np.array([0.9, 0.4, -0.7])
    period = period_of(w1, K)
    t = np.array([1.0, 2.0, 3.0]) * period
    q = quadrature(w1, K * w1, t, gyro_matrix=np.diag(ds))
    rate_q, res = fit_powers(t, q["phi"], [1])
    assert res < 1e-8 * np.abs(q["phi"]).max()
    mean_rate_q = -rate_q[0]  # phi_dot = -mean of C dS omega
    assert close(theory.gyro_scale_factor_drift_rate(w1, K, ds), mean_rate_q, 1e-8)
    assert close(errata_oracles.errata_gyro_sf_mean_rate(w1, K, ds), mean_rate_q, 1e-8)
    assert abs(mean_rate_q[1]) > 0.1 * w1 * abs(ds).max()  # never modulated (Eq. 14/15 claim zero)
    if K not in (0.0, 0.5, -0.5, 1.0, -1.0):
        # bounded phi_U constant: mean of phi_U over whole periods
        assert errata_oracles.errata_gyro_sf_phi_u_constant(K, ds) == pytest.approx(
            q["phi_int"][-1][2] / t[-1], rel=1e-7)
        assert theory.predict(w1, K, gyro_scale_factor=ds).mean_phi[2] == pytest.approx(
            q["phi_int"][-1][2] / t[-1], rel=1e-7)


def test_gyro_sf_roll_drift_magnitude_50ppm():
    """50 ppm at 60 deg/s: 10.8 deg/h about the roll axis; phi_N(60 s) = -3.14 mrad (docs/corrections.md §8)."""
    ds = np.full(3, 50e-6)
    rate = theory.gyro_scale_factor_drift_rate(W60, 2.0, ds)
    assert units.to_dph(rate[1]) == pytest.approx(10.8, rel=1e-9)
    t = np.array([60.0])
    q = quadrature(W60, 2 * W60, t, gyro_matrix=np.diag(ds))
    assert q["phi"][0][1] == pytest.approx(-3.14159e-3, rel=1e-5)
    phi, dv, dp = theory.predict(W60, 2.0, gyro_scale_factor=ds).at(60.0)
    assert close(dv, q["dv"][0], 1e-7) and close(dp, q["dp"][0], 1e-7)
    # an earlier estimate was dV_E = 0.89 m/s and dP_E = 17 m (docs/corrections.md §8);
    # first order gives g r t^2/2 and g r t^3/6:
    assert dv[0] == pytest.approx(G * rate[1] * 60 ** 2 / 2, rel=1e-6)  # 0.924 m/s
    assert dp[0] == pytest.approx(G * rate[1] * 60 ** 3 / 6, rel=1e-2)  # 18.5 m


@pytest.mark.parametrize("K", [0.0, 1.0, -1.0, 2.0, 3.0, 0.5, -2.0, 5 / 3])
def test_accel_scale_factor_vertical_and_constants(K):
    """Vertical g(2dx+dy+dz)/4 for every K (other values at K = 0, +-1); Eq. 39 constants; Eq. 40 increment."""
    w1, dsa = 0.95, np.array([0.8, -0.3, 0.6])
    period = period_of(w1, K)
    t = np.array([1.0, 2.0, 3.0]) * period
    q = quadrature(w1, K * w1, t, accel_matrix=np.diag(dsa))
    rate_q, _ = fit_powers(t, q["dv"], [1])
    assert close(theory.accel_secular_specific_force(w1, K, dsa), rate_q[0], 1e-8)
    assert errata_oracles.errata_accel_sf_vertical_rate(K, dsa) == pytest.approx(rate_q[0][2], rel=1e-8)
    assert close(rate_q[0][:2], np.zeros(2), 1e-7, scale=abs(rate_q[0][2]))  # horizontal: no secular term
    # dP_U(T) = rate T^2/2 + B_U T (Eq. 40 lacks g and the 1/2)
    pred = theory.predict(w1, K, accel_scale_factor=dsa)
    assert pred.dp.secular(period)[2] == pytest.approx(q["dp"][0][2], rel=1e-7)
    assert pred.dp.coefficient(2)[2] * period ** 2 == pytest.approx(rate_q[0][2] * period ** 2 / 2, rel=1e-7)
    if K not in (0.0, 1.0, -1.0):  # Eq. 40 corrected: t^2 part of the increment is g (2dx+dy+dz) T^2/8
        assert rate_q[0][2] * period ** 2 / 2 == pytest.approx(G * (2 * dsa[0] + dsa[1] + dsa[2]) * period ** 2 / 8,
                                                               rel=1e-7)
    if K not in (0.0, 1.0, -1.0, 0.5, -0.5):
        mean_dv = q["dp"][-1][:2] / t[-1]  # horizontal means (no secular part there)
        assert close(errata_oracles.errata_accel_sf_velocity_constants(w1, K, dsa), mean_dv, 1e-7)
        assert close(pred.mean_velocity[:2], mean_dv, 1e-7)


# ----------------------------------------------------------------------------- installation (Eq. 16-22)


@pytest.mark.parametrize("K", [1.0, -1.0, 2.0, 0.5, 0.0, -3.0])
def test_gyro_skew_installation_is_bounded_for_every_k(K):
    """C N omega = d/dt(C G): phi = (I - C(t)) G, zero net rate over any period (Eq. 19-20 wrong)."""
    w1, g_ang = 1.3, np.array([0.6, -0.9, 0.35])
    n = skew_installation(g_ang)
    t = np.array([0.7, 3.3, 1.0 * period_of(w1, K), 2.0 * period_of(w1, K)])
    t.sort()
    q = quadrature(w1, K * w1, t, gyro_matrix=n)
    assert close(errata_oracles.errata_installation_phi(w1, K, g_ang, t), q["phi"], 1e-8)
    assert close(theory.predict(w1, K, gyro_misalignment=n).phi.at(t), q["phi"], 1e-8)
    assert np.abs(theory.predict(w1, K, gyro_misalignment=n).phi_rate).max() < 1e-12
    # mean offset (I - Cbar) G over whole periods (Eq. 30's installation row lacks the G_x term)
    mean_q = q["phi_int"][-1] / t[-1]
    gx, gy, gz = g_ang
    expected = {1.0: [gx - gy / 2, gy, gz / 2], -1.0: [gx + gy / 2, gy, gz / 2], 0.0: [gx, 0.0, gz]}.get(K, g_ang)
    assert close(mean_q, expected, 1e-8)
    assert close(theory.predict(w1, K, gyro_misalignment=n).mean_phi_over(t[-1]), mean_q, 1e-8)


def test_same_installation_on_both_triads_is_a_leveling_error():
    """Gyro and accelerometer with the same G: dV_dot = f x G exactly (0.86 m/s, 26 m at 60 s for 5')."""
    g_ang = np.full(3, units.arcmin(5.0))
    n = skew_installation(g_ang)
    t = np.array([13.7, 60.0])
    q = quadrature(W60, 2 * W60, t, gyro_matrix=n, accel_matrix=n)
    expected = np.outer(t, np.cross(F_N, g_ang))
    assert close(q["dv"], expected, 1e-8)
    pred = theory.predict(W60, 2.0, gyro_misalignment=n, accel_misalignment=n)
    assert close(pred.dv.at(t), expected, 1e-9)
    assert pred.dv.at(60.0)[1] == pytest.approx(0.8558, abs=1e-3)
    assert pred.dp.at(60.0)[1] == pytest.approx(25.67, abs=0.01)


@pytest.mark.parametrize("K", [0.0, 1.0, -1.0, 2.0])
def test_accel_skew_installation_resonates_where_the_bias_does(K):
    w1, g_ang = 1.1, np.array([0.5, 0.8, -0.4])
    n = skew_installation(g_ang)
    t = np.array([1.0, 2.0]) * period_of(w1, K)
    q = quadrature(w1, K * w1, t, accel_matrix=n)
    rate_q = (q["dv"][1] - q["dv"][0]) / (t[1] - t[0])
    cbar = theory.matrix_constants(w1, K)[0]
    assert close(theory.accel_secular_specific_force(w1, K, accel_misalignment=n), rate_q, 1e-7, scale=1.0)
    assert close(rate_q, np.cross(F_N, cbar @ g_ang), 1e-7, scale=1.0)
    assert (np.abs(rate_q).max() > 1e-3) == (K in (0.0, 1.0, -1.0))


# ----------------------------------------------------------------------------- non-orthogonality (§9)


@pytest.mark.parametrize("K", [0.5, -0.5, 1.0, -1.0, 0.0, 2.0, -2.0, 3.0, 4.0])
def test_nonorthogonality_secular_terms(K):
    """Secular rates of general off-diagonal N: machinery vs quadrature; the errata_ transcriptions where they apply."""
    rng = np.random.default_rng(11)
    w1, n = 1.15, offdiag(rng)
    period = period_of(w1, K)
    t = np.array([1.0, 2.0]) * period
    qg = quadrature(w1, K * w1, t, gyro_matrix=n)
    qa = quadrature(w1, K * w1, t, accel_matrix=n)
    gyro_rate_q = -(qg["phi"][1] - qg["phi"][0]) / period
    accel_rate_q = (qa["dv"][1] - qa["dv"][0]) / period
    assert close(theory.gyro_secular_rate(w1, K, n), gyro_rate_q, 1e-7, scale=w1)
    assert close(theory.accel_secular_specific_force(w1, K, accel_misalignment=n), accel_rate_q, 1e-7, scale=G)
    if K != -0.5 and K != -1.0:  # the errata_ transcriptions give no (or, at K = -1/2, a wrong) gyro expression there
        assert close(errata_oracles.errata_gyro_nonorth_secular(w1, K, n), gyro_rate_q, 1e-7, scale=w1)
    if K not in (-0.5, -1.0):
        assert close(errata_oracles.errata_accel_nonorth_secular(K, n), accel_rate_q, 1e-7, scale=G)


def test_errata_gyro_nonorthogonality_sign_at_minus_half_is_wrong():
    """errata_gyro_nonorth_secular writes [0, 0, +-w1 (n_yz+n_zy)/4] at K = +-1/2 (docs/corrections.md §9);
    quadrature gives the same sign for both."""
    w1 = 1.15
    n = np.zeros((3, 3))
    n[1, 2], n[2, 1] = 0.7, 0.3
    rates = {}
    for K in (0.5, -0.5):
        t = np.array([1.0, 2.0]) * period_of(w1, K)
        q = quadrature(w1, K * w1, t, gyro_matrix=n)
        rates[K] = -(q["phi"][1] - q["phi"][0]) / (t[1] - t[0])
    assert rates[0.5][2] == pytest.approx(w1 * 1.0 / 4, rel=1e-7)
    assert rates[-0.5][2] == pytest.approx(w1 * 1.0 / 4, rel=1e-7)
    assert errata_oracles.errata_gyro_nonorth_secular(w1, -0.5, n)[2] == pytest.approx(-w1 / 4)  # as printed
    assert theory.gyro_secular_rate(w1, -0.5, n)[2] == pytest.approx(rates[-0.5][2], rel=1e-9)


def test_symmetric_accel_nonorthogonality_is_modulated_by_srm():
    """Only the antisymmetric (rotation) part of N resonates at K = 0; a symmetric N does not."""
    w1 = 1.0
    sym = np.array([[0.0, 0.4, 0.9], [0.4, 0.0, -0.5], [0.9, -0.5, 0.0]])
    t = np.array([1.0, 2.0]) * period_of(w1, 0.0)
    q = quadrature(w1, 0.0, t, accel_matrix=sym)
    rate_q = (q["dv"][1] - q["dv"][0]) / (t[1] - t[0])
    assert np.abs(rate_q).max() < 1e-8
    assert np.abs(theory.accel_secular_specific_force(w1, 0.0, accel_misalignment=sym)).max() < 1e-12


def test_accel_nonorthogonality_magnitude_at_k2():
    """n_xz = n_zx = 1 mrad: K = 2 gives dV_E = 0.294 m/s, dP_E = 8.8 m at 60 s; K = 3, 4 give none."""
    n = np.zeros((3, 3))
    n[0, 2] = n[2, 0] = 1e-3
    for K, dv_e in ((2.0, 0.2942), (-2.0, 0.2942), (3.0, 0.0), (4.0, 0.0)):
        pred = theory.predict(W60, K, accel_misalignment=n)
        assert pred.dv.at(60.0)[0] == pytest.approx(dv_e, abs=2e-4)
    assert theory.predict(W60, 2.0, accel_misalignment=n).dp.at(60.0)[0] == pytest.approx(8.826, abs=0.01)


# ----------------------------------------------------------------------------- periods (Eq. 4, 11, 18)


@pytest.mark.parametrize("w1_dps, w2_dps, expected", [
    (60, 120, 6.0), (30, 90, 12.0),
    (180, 45, 8.0), (180, 60, 6.0), (120, 60, 6.0), (120, 120, 3.0), (120, 0, 3.0), (60, 120, 6.0),
    (60, 180, 6.0), (45, 180, 8.0),
    (60, 30, 12.0), (60, -120, 6.0), (60, 240, 6.0), (60, 60, 6.0), (5, 10, 72.0), (40, 80, 9.0),
    (50, 100, 7.2), (100, 200, 3.6), (-60, 120, 6.0),
])
def test_modulation_period_tables(w1_dps, w2_dps, expected):
    mp = theory.modulation_period(units.dps(w1_dps), units.dps(w2_dps))
    assert mp.period_s == pytest.approx(expected, rel=1e-12)


def test_modulation_period_is_a_period_of_every_forcing():
    """T really is a period of C(t) and of the rate/specific-force forcings; the SF forcing has T/2 when q is even."""
    for w1_dps, w2_dps in ((60, 120), (30, 90), (60, 30), (180, 45), (60, -100)):
        w1, w2 = units.dps(w1_dps), units.dps(w2_dps)
        mp = theory.modulation_period(w1, w2)
        period = mp.period_s
        for t in (0.3, 1.7):
            assert np.allclose(c_ref(t + period, w1, w2), c_ref(t, w1, w2), atol=1e-12)
            if mp.per_term["scale_factor"] < period:  # checked independently: gyro SF forcing repeats at T/2
                half = mp.per_term["scale_factor"]
                ds = np.diag([0.3, 0.9, -0.4])
                f = lambda s: c_ref(s, w1, w2) @ ds @ rate_ref(s, w1, w2)
                assert np.allclose(f(t + half), f(t), atol=1e-12)
        assert mp.per_term["bias"] == pytest.approx(period)
        assert mp.per_term["installation"] == pytest.approx(period)
    assert theory.modulation_period(units.dps(60), units.dps(30)).per_term["scale_factor"] == pytest.approx(6.0)


def test_modulation_period_without_common_period():
    none_irr = theory.modulation_period(1.0, math.sqrt(2.0))
    assert none_irr.period_s is None and "p/q" in none_irr.reason
    assert theory.modulation_period(0.0, 1.0).period_s is None
    assert theory.modulation_period(1.0, 1.999999).period_s is None  # q would exceed 1000
    assert theory.modulation_period(1.0, 1.0 + 1e-12).period_s == pytest.approx(2 * math.pi)
    assert theory.modulation_period(2.0, 0.0).period_s == pytest.approx(math.pi)  # SRM
    big = theory.modulation_period(1.0, 997 / 991, max_denominator=1000)
    assert big.period_s == pytest.approx(2 * math.pi * 991) and big.ratio == (997, 991)


# ----------------------------------------------------------------------------- feasibility (§10, Eq. 7, 15, 22, 41)


ALWAYS = {"gyro_scale_factor_roll_drift", "accel_scale_factor_vertical", "earth_rate_uncompensated"}


@pytest.mark.parametrize("K, extra, feasible", [
    (3.0, set(), True), (4.0, set(), True), (-3.0, set(), True), (5 / 3, set(), True), (math.sqrt(2), set(), True),
    (2.0, {"accel_nonorthogonality"}, True), (-2.0, {"accel_nonorthogonality"}, True),
    (0.5, {"gyro_scale_factor_east", "gyro_nonorthogonality", "accel_nonorthogonality"}, True),
    (-0.5, {"gyro_scale_factor_east", "gyro_nonorthogonality", "accel_nonorthogonality"}, True),
    (1.0, {"gyro_bias", "accel_bias", "accel_installation", "gyro_nonorthogonality", "accel_nonorthogonality"}, False),
    (-1.0, {"gyro_bias", "accel_bias", "accel_installation", "gyro_nonorthogonality", "accel_nonorthogonality"}, False),
    (0.0, {"gyro_bias", "accel_bias", "accel_installation", "accel_nonorthogonality"}, False),
])
def test_feasibility_table(K, extra, feasible):
    fz = theory.feasibility(W60, K * W60)
    assert fz.feasible is feasible
    assert set(fz.unmodulated) == ALWAYS | extra
    assert [t.name for t in fz.terms] == list(theory.TERM_NAMES)
    assert fz.term("gyro_installation").modulated  # exact derivative: no condition on K
    for t in fz.terms:
        assert t.reason and isinstance(t.modulated, bool)


def test_feasibility_reasons_name_the_resonance():
    fz = theory.feasibility(W60, 2 * W60)
    assert "K = 2" in fz.term("accel_nonorthogonality").reason
    assert "2 w1 - w2" in fz.term("accel_nonorthogonality").resonances[0]
    assert "K = 1/2" in theory.feasibility(W60, 0.5 * W60).term("gyro_scale_factor_east").reason
    assert theory.feasibility(0.0, W60).feasible is False
    assert theory.feasibility(0.0, 0.0).feasible is False


# ----------------------------------------------------------------------------- resonant and near-resonant K


@pytest.mark.parametrize("K", [0.0, 1.0, -1.0, 0.5, -0.5, 2.0, -2.0, 1.999999, 1.0 + 1e-12, 0.5 + 1e-9, -1e-7])
def test_resonant_and_near_resonant_k_give_finite_answers(K):
    rng = np.random.default_rng(5)
    errors = theory.SensorErrors(rng.normal(size=3), rng.normal(size=3), rng.normal(size=3), rng.normal(size=3),
                                 offdiag(rng), offdiag(rng))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(all="raise"):
            fz = theory.feasibility(W60, K * W60)
            pred = theory.predict(W60, K, errors)
            arrays = [*pred.at(np.array([0.0, 7.3, 60.0])), *pred.trend(60.0), pred.mean_phi, pred.velocity_slope,
                      pred.position_slope, pred.mean_phi_over(60.0)]
            at60 = theory.predict_at_duration(theory.ResponseModel(W60, K * W60), errors, 60.0)
    assert all(np.all(np.isfinite(a)) for a in arrays)
    assert all(np.all(np.isfinite(at60[k])) for k in ("mean_phi", "dv", "dp"))
    assert fz.unmodulated  # never empty: some terms are never modulated


def test_near_resonance_beat_periods():
    # K = 1.999999 within the default tolerance: counted resonant (accel non-orthogonality), beat reported
    fz = theory.feasibility(W60, 1.999999 * W60)
    beat = 2 * math.pi / abs((2 - 1.999999) * W60)
    assert "accel_nonorthogonality" in fz.unmodulated
    assert fz.term("accel_nonorthogonality").beat_period_s == pytest.approx(beat, rel=1e-6)
    # with a tighter tolerance it is near-resonant, not resonant: modulated, with the same beat period
    fz9 = theory.feasibility(W60, 1.999999 * W60, tol=1e-9)
    assert "accel_nonorthogonality" not in fz9.unmodulated
    assert fz9.term("accel_nonorthogonality").beat_period_s == pytest.approx(beat, rel=1e-6)
    assert "beat period" in fz9.term("accel_nonorthogonality").reason
    # K = 1 + 1e-12: resonant bias, beat period 2 pi/(1e-12 w1)
    fz1 = theory.feasibility(W60, (1 + 1e-12) * W60)
    assert not fz1.feasible and "gyro_bias" in fz1.unmodulated
    assert fz1.term("gyro_bias").beat_period_s == pytest.approx(2 * math.pi / (1e-12 * W60), rel=1e-3)
    # exact resonances and generic K report no beat
    assert theory.feasibility(W60, 2 * W60).beat_period_s is None
    assert theory.feasibility(W60, 3 * W60).beat_period_s is None


@pytest.mark.parametrize("K, tol", [(1.999999, 1e-6), (1.999999, 1e-9), (0.5 + 1e-7, 1e-9), (1 + 1e-9, 1e-12)])
def test_near_resonant_prediction_matches_quadrature(K, tol):
    """The resonant approximation (default tol) and the exact slow-frequency evaluation (tight tol) both hold."""
    rng = np.random.default_rng(3)
    mg, ma, eps = rng.normal(size=(3, 3)), rng.normal(size=(3, 3)), rng.normal(size=3)
    t = np.array([10.0, 37.0, 60.0])
    q = quadrature(W60, K * W60, t, gyro_bias=eps, gyro_matrix=mg, accel_matrix=ma)
    errors = theory.SensorErrors(gyro_bias=eps, gyro_scale_factor=np.diag(mg), accel_scale_factor=np.diag(ma),
                                 gyro_misalignment=mg - np.diag(np.diag(mg)),
                                 accel_misalignment=ma - np.diag(np.diag(ma)))
    phi, dv, dp = theory.ResponseModel(W60, K * W60, tol=tol).predict(errors).at(t)
    assert close(phi, q["phi"], 1e-5) and close(dv, q["dv"], 1e-5) and close(dp, q["dp"], 1e-5)


def test_bad_inputs_raise_config_error():
    with pytest.raises(ConfigError):
        theory.predict(0.0, 2.0, gyro_bias=[1, 0, 0])
    with pytest.raises(ConfigError):
        theory.predict(1.0, float("nan"))
    with pytest.raises(ConfigError):
        theory.predict(1.0, 2.0, gyro_bias=[1, 2])
    with pytest.raises(ConfigError):
        theory.feasibility(float("inf"), 1.0)
    with pytest.raises(ConfigError):
        theory.modulation_period(float("nan"), 1.0)


# ----------------------------------------------------------------------------- K scan


def test_k_scan_fixed_bias_only_reproduces_errata_numbers():
    """Bias only, 60 s at w1 = 60 deg/s: horizontal 1.34 / 0.81 / 0.60 m at K = 2 / 3 / 4
    (docs/corrections.md §0, item 9)."""
    df = theory.k_scan(W60, [0.0, 1.0, 2.0, 3.0, 4.0, -2.0, 2.25], "bias_only", 60.0)
    assert list(df["K"]) == [0.0, 1.0, 2.0, 3.0, 4.0, -2.0, 2.25]
    for col in ("K", "omega_r2", "omega_r2_dps", "feasible", "period_s", "beat_period_s", "unmodulated",
                "evaluation"):
        assert col in df.columns
    for term in theory.SCAN_TERMS:
        for q in ("phi_mean_rad", "dP_horizontal_m", "dP_U_m"):
            assert f"{q}_{term}" in df.columns
    row = df.set_index("K")
    assert row.loc[2.0, "dP_horizontal_m_total"] == pytest.approx(1.34, abs=0.005)
    assert row.loc[3.0, "dP_horizontal_m_total"] == pytest.approx(0.81, abs=0.005)
    assert row.loc[4.0, "dP_horizontal_m_total"] == pytest.approx(0.60, abs=0.005)
    assert row.loc[2.0, "dP_U_m_total"] == pytest.approx(-0.375, abs=0.001)
    assert row.loc[-2.0, "dP_U_m_total"] == pytest.approx(-1.87, abs=0.005)
    assert row.loc[2.0, "omega_r2_dps"] == pytest.approx(120.0)
    assert row.loc[2.0, "period_s"] == pytest.approx(6.0)
    assert not row.loc[0.0, "feasible"] and not row.loc[1.0, "feasible"]
    assert row.loc[2.0, "evaluation"] == "exact" and row.loc[2.25, "evaluation"] == "trend"  # T = 24 s
    assert row.loc[2.0, "dP_horizontal_m_scale_factor"] == 0.0
    # the scan agrees with quadrature at 60 s (a whole number of periods)
    eps, nab = np.full(3, units.dph(24.0)), np.full(3, units.mg(2.0))
    q = quadrature(W60, 3 * W60, [60.0], gyro_bias=eps, accel_bias=nab)
    assert row.loc[3.0, "dP_horizontal_m_total"] == pytest.approx(np.hypot(*q["dp"][0][:2]), rel=1e-7)
    assert df.attrs["best_k"] == 4.0
    assert df.attrs["best_k_margin"] == pytest.approx(row.loc[3.0, "dP_horizontal_m_total"] -
                                                      row.loc[4.0, "dP_horizontal_m_total"])


def test_k_scan_trend_between_periods_and_near_resonance():
    """Non-integer periods use the trend; a duration shorter than the slowest oscillation uses the exact value."""
    spec = load_imu_spec("bias_only")
    errors = theory.SensorErrors.from_spec(spec)
    df = theory.k_scan(W60, [2.25, -0.0005], spec, 60.0).set_index("K")
    pred = theory.predict(W60, 2.25, errors)
    assert df.loc[2.25, "dP_U_m_total"] == pytest.approx(pred.dp.trend(60.0)[2], rel=1e-12)
    assert df.loc[-0.0005, "evaluation"] == "exact"
    q = quadrature(W60, -0.0005 * W60, [60.0], gyro_bias=errors.gyro_bias, accel_bias=errors.accel_bias)
    assert df.loc[-0.0005, "dP_horizontal_m_total"] == pytest.approx(np.hypot(*q["dp"][0][:2]), rel=1e-6)
    assert df.loc[-0.0005, "beat_period_s"] == pytest.approx(2 * math.pi / (0.0005 * W60), rel=1e-9)


def test_k_scan_normal_distribution_mean_norm_and_rms():
    spec = ImuSpec(name="n", distribution="normal",
                   gyro=TriadSpec(bias=np.full(3, units.dph(24.0)), scale_factor=np.full(3, 50e-6),
                                  installation=np.full(3, units.arcmin(5.0))),
                   accel=TriadSpec(bias=np.full(3, units.mg(2.0))))
    ks = [2.0, 3.0]
    mc = theory.k_scan(W60, ks, spec, 60.0, n_samples=4000, seed=1)
    rms = theory.k_scan(W60, ks, spec, 60.0, statistic="rms")
    again = theory.k_scan(W60, ks, spec, 60.0, n_samples=4000, seed=1)
    pd.testing.assert_frame_equal(mc, again)  # fixed seed: reproducible
    assert mc.attrs["statistic"] == "mean_norm" and rms.attrs["statistic"] == "rms"
    for col in ("dP_horizontal_m_total", "phi_mean_rad_bias", "dP_U_m_bias"):
        # E|x| <= sqrt(E x^2), and for these near-Gaussian quantities within ~25 %
        assert np.all(mc[col] <= rms[col] * 1.02)
        assert np.all(mc[col] >= 0.6 * rms[col])
    # exact RMS vs Monte-Carlo second moment of the vertical (a linear Gaussian quantity)
    from crmsim.imu import draw_imu
    draws = [theory.SensorErrors.from_draw(draw_imu(spec, 7, i)) for i in range(600)]
    tensors = theory.ResponseModel(W60, 2 * W60).linear_map("dp", 60.0, "exact")
    up = np.array([tensors["gyro_bias"][2] @ d.gyro_bias + tensors["accel_bias"][2] @ d.accel_bias
                   for d in draws])
    assert np.sqrt(np.mean(up ** 2)) == pytest.approx(rms.loc[0, "dP_U_m_bias"], rel=0.15)


def test_best_k_helper():
    df = pd.DataFrame({"K": [1.0, 2.0, 3.0, 4.0], "feasible": [False, True, True, True],
                       "x": [0.1, 3.0, -1.0, 2.0]})
    assert theory.best_k(df, "x") == (3.0, 1.0)
    assert theory.best_k(df, "x", feasible_only=False) == pytest.approx((1.0, 0.9))
    with pytest.raises(ConfigError):
        theory.best_k(df, "nope")


# ----------------------------------------------------------------------------- CLI


@pytest.fixture()
def parser():
    p = argparse.ArgumentParser(prog="crmsim")
    sub = p.add_subparsers(dest="command")
    theory_cli.add_parser(sub)
    return p


def run_cli(parser, argv):
    return theory_cli.run(parser.parse_args(argv))


def test_cli_json_keys_and_values(parser, capsys):
    assert run_cli(parser, ["theory", "--omega-r1", "60", "--k", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out) == ["K", "omega_r1_dps", "omega_r2_dps", "period_s", "feasible", "unmodulated",
                         "mean_phi_rad", "velocity_slope_mps2", "position_slope_mps", "dP_at_duration_m"]
    assert out["K"] == 2.0 and out["omega_r1_dps"] == 60.0 and out["omega_r2_dps"] == 120.0
    assert out["period_s"] == pytest.approx(6.0) and out["feasible"] is True
    assert "accel_nonorthogonality" in out["unmodulated"]  # a property of K = 2, whatever the IMU
    errors = theory.SensorErrors.from_spec(load_imu_spec("paper_table1"))
    pred = theory.predict(W60, 2.0, errors)
    assert np.allclose(out["velocity_slope_mps2"], pred.velocity_slope)
    assert np.allclose(out["position_slope_mps"], pred.position_slope)
    assert np.allclose(out["dP_at_duration_m"], pred.dp.at(60.0), rtol=1e-9)
    assert np.allclose(out["mean_phi_rad"], pred.phi.exact_mean(60.0), rtol=1e-9)


def test_cli_json_special_cases(parser, capsys):
    run_cli(parser, ["theory", "--omega-r1", "60", "--omega-r2", "0", "--imu", "bias_only", "--json",
                     "--duration", "30"])
    out = json.loads(capsys.readouterr().out)
    assert out["K"] == 0.0 and out["feasible"] is False and "gyro_bias" in out["unmodulated"]
    run_cli(parser, ["theory", "--omega-r1", "60", "--k", "1.4142135623730951", "--json", "--imu", "ideal"])
    out = json.loads(capsys.readouterr().out)
    assert out["period_s"] is None and out["dP_at_duration_m"] == [0.0, 0.0, 0.0]


def test_cli_table_output(parser, capsys):
    assert run_cli(parser, ["theory", "--omega-r1", "60", "--k", "2", "--imu", "bias_only"]) == 0
    text = capsys.readouterr().out
    assert "period T: 6 s" in text and "accel_nonorthogonality" in text and "NOT modulated" in text


def test_cli_scan_with_negative_grid_and_csv(parser, capsys, tmp_path):
    csv = tmp_path / "scan.csv"
    assert run_cli(parser, ["theory", "--scan", "--omega-r1", "60", "--k-grid", "-4:4:0.25", "--imu", "bias_only",
                            "--csv", str(csv)]) == 0
    text = capsys.readouterr().out
    assert "best K" in text
    df = pd.read_csv(csv)
    assert len(df) == 33 and df["K"].iloc[0] == -4.0 and df["K"].iloc[-1] == 4.0 and 0.0 in set(df["K"])
    assert theory_cli.parse_k_grid("2,3,-4") == [2.0, 3.0, -4.0]


@pytest.mark.parametrize("argv", [
    ["theory", "--omega-r1", "nan", "--k", "2"],
    ["theory", "--omega-r1", "0", "--k", "2"],
    ["theory", "--omega-r1", "60", "--k", "inf"],
    ["theory", "--omega-r1", "60"],
    ["theory", "--omega-r1", "60", "--k", "2", "--omega-r2", "100"],
    ["theory", "--omega-r1", "60", "--k", "2", "--duration", "-1"],
    ["theory", "--omega-r1", "60", "--k", "2", "--imu", "no_such_imu"],
    ["theory", "--scan", "--k-grid", "1:2"],
    ["theory", "--scan", "--k-grid", "2:1:0.5"],
    ["theory", "--scan", "--k-grid", "0:1:0"],
    ["theory", "--scan", "--k-grid", "a:b:c"],
    ["theory", "--scan", "--k-grid", "1,nan"],
    ["theory", "--scan", "--omega-r1", "0"],
])
def test_cli_bad_input_raises_config_error(parser, argv):
    with pytest.raises(ConfigError):
        run_cli(parser, argv)
