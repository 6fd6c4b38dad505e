"""Test oracles: independent transcriptions of the corrected closed forms in docs/corrections.md.

SI units, S2-frame errors, ENU results.  Each is valid only for the K it names; they exist to be
checked against quadrature and against the general machinery of crmsim.theory, which derives the
same quantities without these formulas.  They are test code: nothing in src/ uses them.
"""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from crmsim.errors import ConfigError
from crmsim.theory import STANDARD_GRAVITY, attitude_matrix
from crmsim.theory.model import _mat3, _vec3


def _special_k(K: float) -> str:
    if K == 0:
        return "srm"
    if K == 1:
        return "k1"
    if K == -1:
        return "km1"
    return "generic"


def errata_matrix_constants(omega_r1: float, K: float) -> tuple:
    """docs/corrections.md §3 table: (Cbar, Phi0, Psi0) for generic K, K = 0 and K = +-1."""
    w1 = omega_r1
    kind = _special_k(K)
    if kind == "generic":
        d = 1.0 - K * K
        cbar = np.zeros((3, 3))
        phi0 = np.array([[0, 0, 1 / d], [0, 0, -1 / K], [-1, -K / d, 0]]) / w1
        psi0 = np.array([[1, 2 * K / d ** 2, 0], [0, 1 / K ** 2, 0], [0, 0, (1 + K ** 2) / d ** 2]]) / w1 ** 2
    elif kind == "srm":
        cbar = np.diag([0.0, 1.0, 0.0])
        phi0 = np.array([[0, 0, 1], [0, 0, 0], [-1, 0, 0]]) / w1
        psi0 = np.diag([1.0, 0.0, 1.0]) / w1 ** 2
    else:
        s = 1.0 if kind == "k1" else -1.0
        cbar = np.array([[0, s / 2, 0], [0, 0, 0], [0, 0, 0.5]])
        phi0 = np.array([[0, 0, 0.25], [0, 0, -s], [-1, s / 4, 0]]) / w1
        psi0 = np.array([[1, -s / 8, 0], [0, 1, 0], [0, 0, 1 / 8]]) / w1 ** 2
    return cbar, phi0, psi0


def errata_mean_phi_bias(omega_r1: float, K: float, gyro_bias, t: float | None = None) -> np.ndarray:
    """docs/corrections.md §4: mean phi from the gyro bias (rad).

    Generic K; SRM and K = 1 need t (mean over [0, t]).
    """
    ex, ey, ez = _vec3("gyro_bias", gyro_bias)
    w1 = omega_r1
    kind = _special_k(K)
    if kind == "generic":
        return np.array([-ez / (1 - K * K), ez / K, ex + K * ey / (1 - K * K)]) / w1
    if kind == "srm":
        return np.array([-ez / w1, -ey * t / 2, ex / w1])
    if kind == "k1":
        return np.array([-ey * t / 4 - ez / (4 * w1), ez / w1, -ez * t / 4 + (ex - ey / 4) / w1])
    cbar, phi0, _ = errata_matrix_constants(omega_r1, K)
    return -(cbar * t / 2 + phi0) @ np.array([ex, ey, ez])


def errata_velocity_slope_bias(omega_r1: float, K: float, gyro_bias, gravity: float = STANDARD_GRAVITY):
    """docs/corrections.md §5: A = -(g/w1) [eps_z/K, eps_z/(1-K^2), 0] (m/s^2), generic K."""
    ez = _vec3("gyro_bias", gyro_bias)[2]
    return -(gravity / omega_r1) * np.array([ez / K, ez / (1 - K * K), 0.0])


def errata_position_slope_bias(omega_r1: float, K: float, gyro_bias, accel_bias,
                               gravity: float = STANDARD_GRAVITY) -> np.ndarray:
    """docs/corrections.md §6: B (m/s), generic K."""
    ex, ey, ez = _vec3("gyro_bias", gyro_bias)
    nx, ny, nz = _vec3("accel_bias", accel_bias)
    w1, g, d = omega_r1, gravity, 1 - K * K
    return np.array([nz / d + g * ey / (K * K * w1),
                     -nz / K - g * (ex + 2 * K * ey / d ** 2) / w1,
                     -(nx + K * ny / d)]) / w1


def errata_mean_velocity_accel_bias(omega_r1: float, K: float, accel_bias) -> np.ndarray:
    """docs/corrections.md §5 (paper Eq. 34): constant dV from the accelerometer bias (m/s), generic K."""
    nx, ny, nz = _vec3("accel_bias", accel_bias)
    d = 1 - K * K
    return np.array([nz / d, -nz / K, -(nx + K * ny / d)]) / omega_r1


def errata_scheme_closed_form(omega_r1: float, K: float, gyro_bias, accel_bias, t: float,
                              gravity: float = STANDARD_GRAVITY) -> dict:
    """docs/corrections.md §7 rows for SRM (K = 0) and K = 1: phi, dV, dP at t = nT, and mean phi over [0, t]."""
    ex, ey, ez = _vec3("gyro_bias", gyro_bias)
    nx, ny, nz = _vec3("accel_bias", accel_bias)
    w1, g = omega_r1, gravity
    if K == 0:
        phi = np.array([0.0, -ey * t, 0.0])
        dv = np.array([g * ey * t ** 2 / 2, (ny - g * ez / w1) * t, 0.0])
        dp = np.array([g * ey * t ** 3 / 6 + nz * t / w1,
                       ny * t ** 2 / 2 - g * ez * t ** 2 / (2 * w1) - g * ex * t / w1 ** 2,
                       -nx * t / w1])
    elif K == 1:
        phi = -np.array([ey, 0.0, ez]) * t / 2
        dv = np.array([(ny / 2 - g * ez / w1) * t, -g * ey * t ** 2 / 4 - g * ez * t / (4 * w1), nz * t / 2])
        dp = np.array([ny * t ** 2 / 4 - g * ez * t ** 2 / (2 * w1) + (g * ey / w1 + nz / 4) * t / w1,
                       -g * ey * t ** 3 / 12 - g * ez * t ** 2 / (8 * w1) - (g * (ex - ey / 8) / w1 + nz) * t / w1,
                       nz * t ** 2 / 4 - (nx - ny / 4) * t / w1])
    else:
        raise ConfigError("K", K, "0 or 1 (docs/corrections.md §7 special rows)")
    return {"phi": phi, "dv": dv, "dp": dp, "mean_phi": errata_mean_phi_bias(omega_r1, K, gyro_bias, t)}


#: docs/corrections.md §7 table, rows K = 1/2, 2, 3, 4, -2, as rational coefficients (transcribed as printed):
#: mean phi * w1 = [a1 ez, a2 ez, ex + a3 ey]; A * w1/g = -[b1 ez, b2 ez, 0];
#: B * w1 = [c1 nz + c2 g ey/w1, c3 nz - g (ex + c4 ey)/w1, -(nx + c5 ny)].
ERRATA_TABLE7 = {
    Fraction(1, 2): dict(a=(Fraction(-4, 3), 2, Fraction(2, 3)), b=(2, Fraction(4, 3)),
                         c=(Fraction(4, 3), 4, -2, Fraction(16, 9), Fraction(2, 3))),
    Fraction(2): dict(a=(Fraction(1, 3), Fraction(1, 2), Fraction(-2, 3)), b=(Fraction(1, 2), Fraction(-1, 3)),
                      c=(Fraction(-1, 3), Fraction(1, 4), Fraction(-1, 2), Fraction(4, 9), Fraction(-2, 3))),
    Fraction(3): dict(a=(Fraction(1, 8), Fraction(1, 3), Fraction(-3, 8)), b=(Fraction(1, 3), Fraction(-1, 8)),
                      c=(Fraction(-1, 8), Fraction(1, 9), Fraction(-1, 3), Fraction(3, 32), Fraction(-3, 8))),
    Fraction(4): dict(a=(Fraction(1, 15), Fraction(1, 4), Fraction(-4, 15)), b=(Fraction(1, 4), Fraction(-1, 15)),
                      c=(Fraction(-1, 15), Fraction(1, 16), Fraction(-1, 4), Fraction(8, 225), Fraction(-4, 15))),
    Fraction(-2): dict(a=(Fraction(1, 3), Fraction(-1, 2), Fraction(2, 3)), b=(Fraction(-1, 2), Fraction(-1, 3)),
                       c=(Fraction(-1, 3), Fraction(1, 4), Fraction(1, 2), Fraction(-4, 9), Fraction(2, 3))),
}


def errata_table7(omega_r1: float, K, gyro_bias, accel_bias, gravity: float = STANDARD_GRAVITY) -> dict:
    """docs/corrections.md §7 rows for K in {1/2, 2, 3, 4, -2}: mean phi (rad), A (m/s^2), B (m/s)."""
    key = Fraction(K).limit_denominator(100)
    if key not in ERRATA_TABLE7 or abs(float(key) - float(K)) > 1e-12:
        raise ConfigError("K", K, "one of 1/2, 2, 3, 4, -2")
    row = {n: tuple(float(x) for x in v) for n, v in ERRATA_TABLE7[key].items()}
    ex, ey, ez = _vec3("gyro_bias", gyro_bias)
    nx, ny, nz = _vec3("accel_bias", accel_bias)
    w1, g = omega_r1, gravity
    a, b, c = row["a"], row["b"], row["c"]
    return {
        "mean_phi": np.array([a[0] * ez, a[1] * ez, ex + a[2] * ey]) / w1,
        "A": -(g / w1) * np.array([b[0] * ez, b[1] * ez, 0.0]),
        "B": np.array([c[0] * nz + c[1] * g * ey / w1, c[2] * nz - g * (ex + c[3] * ey) / w1,
                       -(nx + c[4] * ny)]) / w1,
    }


def errata_gyro_sf_mean_rate(omega_r1: float, K: float, gyro_scale_factor) -> np.ndarray:
    """docs/corrections.md §8: mean of C diag(dS) omega (rad/s, ENU)."""
    dx, dy, dz = _vec3("gyro_scale_factor", gyro_scale_factor)
    w1 = omega_r1
    if K == 0:
        return np.array([0.0, w1 * dy, 0.0])
    out = np.array([0.0, w1 * (dy + dz) / 2, 0.0])
    if K in (0.5, -0.5):
        out[0] = math.copysign(1.0, K) * (dy - dz) * w1 / 4
    return out


def errata_gyro_sf_phi_u_constant(K: float, gyro_scale_factor) -> float:
    """docs/corrections.md §8: bounded constant of phi_U from the gyro scale factor (rad), generic K."""
    dx, dy, dz = _vec3("gyro_scale_factor", gyro_scale_factor)
    return K * dx + K * (dy - dz) / (1 - 4 * K * K)


def errata_accel_sf_vertical_rate(K: float, accel_scale_factor, gravity: float = STANDARD_GRAVITY) -> float:
    """docs/corrections.md §8: unmodulated vertical specific-force error from the accelerometer SF (m/s^2)."""
    dx, dy, dz = _vec3("accel_scale_factor", accel_scale_factor)
    if K == 0:
        return gravity * (dx + dz) / 2
    if K in (1, -1):
        return gravity * (4 * dx + dy + 3 * dz) / 8
    return gravity * (2 * dx + dy + dz) / 4


def errata_accel_sf_velocity_constants(omega_r1: float, K: float, accel_scale_factor,
                                       gravity: float = STANDARD_GRAVITY) -> np.ndarray:
    """docs/corrections.md §8: constant parts of dV_E and dV_N from the accelerometer SF (m/s), generic K."""
    dx, dy, dz = _vec3("accel_scale_factor", accel_scale_factor)
    w1, g = omega_r1, gravity
    e = g * (K * K * (2 * dx - dy - dz) - 2 * dx + 2 * dz) / (8 * w1 * (1 - K * K))
    n = g * K * (dy - dz) / (w1 * (4 * K * K - 1))
    return np.array([e, n])


def errata_installation_phi(omega_r1: float, K: float, installation, t) -> np.ndarray:
    """docs/corrections.md §9: phi from a gyro skew installation G (rad): (I - C(t)) G."""
    g = _vec3("installation", installation)
    c = attitude_matrix(omega_r1, K * omega_r1, t)
    return g - c @ g


def errata_gyro_nonorth_secular(omega_r1: float, K: float, misalignment) -> np.ndarray:
    """docs/corrections.md §9: mean of C N omega (rad/s) for an off-diagonal gyro N, at the K it lists."""
    n = _mat3("misalignment", misalignment)
    w1 = omega_r1
    if K in (0.5, -0.5):
        return np.array([0.0, 0.0, math.copysign(1.0, K) * w1 * (n[1, 2] + n[2, 1]) / 4])
    if K == 1:
        return np.array([w1 * (n[0, 1] + n[1, 0]) / 2, 0.0, w1 * (n[0, 2] + n[2, 0]) / 2])
    return np.zeros(3)


def errata_accel_nonorth_secular(K: float, misalignment, gravity: float = STANDARD_GRAVITY) -> np.ndarray:
    """docs/corrections.md §9: mean of C N C^T f^n (m/s^2) for an off-diagonal accelerometer N, at the K it lists."""
    n = _mat3("misalignment", misalignment)
    g = gravity
    if K in (2, -2):
        return np.array([g * (n[0, 2] + n[2, 0]) / 4, 0.0, -math.copysign(1.0, K) * g * (n[0, 1] + n[1, 0]) / 4])
    if K == 0.5:
        return np.array([0.0, g * (n[1, 2] + n[2, 1]) / 4, 0.0])
    if K == 1:
        return np.array([g * (n[1, 2] + n[2, 1]) / 8, g * n[2, 0] / 2, 0.0])
    if K == 0:
        return np.array([g * (n[0, 2] - n[2, 0]) / 2, 0.0, 0.0])
    return np.zeros(3)
