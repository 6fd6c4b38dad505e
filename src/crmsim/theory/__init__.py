"""K-value theory of compound rotation modulation (CRM): first-order closed forms.

Model (stationary carrier, Earth rate off, first order in the sensor errors)
---------------------------------------------------------------------------
Frames: n = ENU; the carrier frame b coincides with n (``C_b^n = I``, roll axis
Y_b pointing North); S2 is the IMU frame with

    C(t) = C_S2^n(t) = C_S2^b(t) = R_y(omega_r1 t) R_x(omega_r2 t),   K = omega_r2 / omega_r1.

The IMU turns relative to n with the S2-frame rate
``omega(t) = [omega_r2, omega_r1 cos(omega_r2 t), -omega_r1 sin(omega_r2 t)]`` (rad/s) and
senses the specific force ``f^S2 = C^T f^n`` with ``f^n = [0, 0, g]`` (m/s^2).
Sensor errors in S2 (SI): gyro bias ``eps`` (rad/s), accelerometer bias
``nabla`` (m/s^2), scale factors ``dS`` (diagonal, dimensionless) and
misalignment matrices ``N`` (skew installation or general non-orthogonality,
dimensionless), so that

    delta_omega^S2 = eps + (diag(dS_g) + N_g) omega,      delta_f^S2 = nabla + (diag(dS_a) + N_a) f^S2.

With ``C_computed = (I - [phi x]) C_true`` the linear error equations are

    phi_dot = -C delta_omega^S2,    dV_dot = f^n x phi + C delta_f^S2,    dP_dot = dV,

all starting from zero.  phi in rad (ENU), dV in m/s, dP in m (local level).

Method: torus Fourier bookkeeping
---------------------------------
Every forcing ``F(t)`` above is a trigonometric polynomial in ``th1 = omega_r1 t``
and ``th2 = omega_r2 t``: ``F = sum_(m,n) c_mn exp(i (m th1 + n th2))``.  The class
:class:`TrigPoly` stores the coefficients exactly by integer frequency label
``(m, n)``, so no frequency is ever divided by before it is known to be non-zero.
When a frequency ``nu = m omega_r1 + n omega_r2`` vanishes (a *resonance*, decided
with a relative tolerance), its term is constant and becomes a polynomial
(secular) part on integration; every other term integrates to a periodic term
plus a constant.  :class:`Series` holds ``x(t) = sum_k a_k t^k + periodic(t)``,
which is closed under integration, so phi, dV and dP are obtained *exactly* for
the linear model at every t, for every K, including K = 0 (SRM) and K = +-1.

Vocabulary used throughout:

* *secular* part: the polynomial terms of degree >= 1 (growth ~ t, t^2, t^3);
* *constant* part: the degree-0 polynomial coefficient (``Phi0``-, ``Psi0``-type);
* *trend*: secular + constant part, i.e. the value around which the error
  oscillates.  At ``t = nT`` the exact first-order value equals the trend minus
  its constant (the periodic part returns to its value at t = 0);
* *mean over [0, t]*: mean of the trend over [0, t]; equal to the exact time
  average of the first-order solution when t is a whole number of periods.

``E[phi]`` (paper Eq. 30-31) is the constant part of phi; the velocity slope
``A`` is the t-coefficient of dV and the position slope ``B`` the t-coefficient
of dP, so that for non-resonant K ``dP(nT) = A (nT)^2/2 + B nT``.

The test oracles ``errata_*`` (tests/errata_oracles.py) transcribe the corrected closed forms of
docs/corrections.md independently of the machinery; the tests check both against numerical
quadrature.

Modules (one job each)
----------------------
* :mod:`.series` -- TrigPoly and Series, the exact algebra, and the resonance rule;
* :mod:`.forcing` -- the carrier's attitude and rate, the forcing of the error equations, the probe errors;
* :mod:`.period` -- the common modulation period of a scheme and of each error group;
* :mod:`.model` -- sensor errors, the response model, predictions and the named closed forms;
* :mod:`.feasibility` -- which error terms a scheme modulates, and what a platform reversal removes;
* :mod:`.scan` -- predicted errors over a grid of K for an IMU spec, and the best K.
"""
from __future__ import annotations

from .feasibility import NEAR_RESONANCE, TERM_NAMES, Feasibility, ReversalEffect, TermStatus, feasibility, reversal_effect
from .forcing import (STANDARD_GRAVITY, attitude_matrix, attitude_trigpoly, body_rate_s2, body_rate_trigpoly,
                      build_forcing)
from .model import (EVALUATION_MODES, Prediction, ResponseModel, SensorErrors, accel_secular_specific_force,
                    gyro_scale_factor_drift_rate, gyro_secular_rate, matrix_constants, mean_attitude_error,
                    mean_velocity_accel_bias, position_increment, position_slope, predict, predict_at_duration,
                    velocity_slope)
from .period import ModulationPeriod, modulation_period
from .scan import SCAN_TERMS, _spec_components as _spec_components, best_k, k_scan  # theory_noise uses the helper
from .series import RESONANCE_TOL, Key, Series, TrigPoly, is_resonant, skew

__all__ = [
    "accel_secular_specific_force", "attitude_matrix", "attitude_trigpoly", "best_k", "body_rate_s2",
    "body_rate_trigpoly", "build_forcing", "EVALUATION_MODES", "Feasibility", "feasibility",
    "gyro_scale_factor_drift_rate", "gyro_secular_rate", "is_resonant", "k_scan", "Key", "matrix_constants",
    "mean_attitude_error", "mean_velocity_accel_bias", "modulation_period", "ModulationPeriod",
    "NEAR_RESONANCE", "position_increment", "position_slope", "predict", "predict_at_duration", "Prediction",
    "RESONANCE_TOL", "ResponseModel", "reversal_effect", "ReversalEffect", "SCAN_TERMS", "SensorErrors",
    "Series", "skew", "STANDARD_GRAVITY", "TERM_NAMES", "TermStatus", "TrigPoly", "velocity_slope",
]
