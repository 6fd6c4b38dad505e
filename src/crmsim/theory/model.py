"""The first-order error model: sensor errors, the linear response of phi, dV and dP, and predictions.

Sensor errors are constant, in S2 axes, SI units (rad/s, m/s^2, dimensionless); phi (rad), dV (m/s)
and dP (m) are ENU, as :class:`~crmsim.theory.series.Series` of t (s).  The named closed forms at the
end (``matrix_constants``, ``velocity_slope``, ...) are derived by this machinery, not transcribed.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError, check_finite
from ..imu import ImuDraw, ImuSpec
from .forcing import STANDARD_GRAVITY, _rate, build_forcing
from .period import modulation_period
from .series import RESONANCE_TOL, Series, _zero_series


def _vec3(name: str, value) -> np.ndarray:
    if value is None:
        return np.zeros(3)
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ConfigError(name, value, "3 finite numbers (S2 axes x, y, z; SI units)")
    return arr


def _mat3(name: str, value) -> np.ndarray:
    if value is None:
        return np.zeros((3, 3))
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise ConfigError(name, value, "a 3x3 matrix of finite numbers (dimensionless)")
    return arr


# =============================================================================== errors and predictions


@dataclass(frozen=True)
class SensorErrors:
    """Constant sensor errors in S2 axes, SI units.

    gyro_bias rad/s; accel_bias m/s^2; scale factors dimensionless (diagonal);
    misalignments are the 3x3 matrices N of ``reading = (I + diag(sf) + N) true``
    (skew installation from :func:`crmsim.imu.skew_installation`, or a general
    non-orthogonality), dimensionless.
    """

    gyro_bias: np.ndarray = field(default_factory=lambda: np.zeros(3))
    accel_bias: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gyro_scale_factor: np.ndarray = field(default_factory=lambda: np.zeros(3))
    accel_scale_factor: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gyro_misalignment: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    accel_misalignment: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def __post_init__(self):
        for name in ("gyro_bias", "accel_bias", "gyro_scale_factor", "accel_scale_factor"):
            object.__setattr__(self, name, _vec3(name, getattr(self, name)))
        for name in ("gyro_misalignment", "accel_misalignment"):
            object.__setattr__(self, name, _mat3(name, getattr(self, name)))

    @classmethod
    def from_draw(cls, draw: ImuDraw) -> "SensorErrors":
        return cls(draw.gyro_bias, draw.accel_bias, draw.gyro_scale_factor, draw.accel_scale_factor,
                   draw.gyro_misalignment, draw.accel_misalignment)

    @classmethod
    def from_spec(cls, spec: ImuSpec) -> "SensorErrors":
        """The spec's nominal values (for ``distribution: fixed`` these are the errors themselves)."""
        return cls(spec.gyro.bias, spec.accel.bias, spec.gyro.scale_factor, spec.accel.scale_factor,
                   spec.gyro.misalignment_matrix(), spec.accel.misalignment_matrix())

    def only(self, term: str) -> "SensorErrors":
        """Keep one error group: 'bias', 'scale_factor' or 'installation' (misalignment matrices)."""
        if term == "bias":
            return SensorErrors(gyro_bias=self.gyro_bias, accel_bias=self.accel_bias)
        if term == "scale_factor":
            return SensorErrors(gyro_scale_factor=self.gyro_scale_factor,
                                accel_scale_factor=self.accel_scale_factor)
        if term == "installation":
            return SensorErrors(gyro_misalignment=self.gyro_misalignment,
                                accel_misalignment=self.accel_misalignment)
        raise ConfigError("term", term, "bias | scale_factor | installation")

    @property
    def gyro_matrix(self) -> np.ndarray:
        """diag(dS_g) + N_g: the part of the gyro error proportional to the true rate."""
        return np.diag(self.gyro_scale_factor) + self.gyro_misalignment

    @property
    def accel_matrix(self) -> np.ndarray:
        return np.diag(self.accel_scale_factor) + self.accel_misalignment


def _as_errors(errors=None, **kw) -> SensorErrors:
    if errors is not None and kw:
        raise ConfigError("errors", "both", "either a SensorErrors object or keyword error vectors")
    if errors is None:
        return SensorErrors(**kw)
    if isinstance(errors, SensorErrors):
        return errors
    if isinstance(errors, ImuDraw):
        return SensorErrors.from_draw(errors)
    if isinstance(errors, ImuSpec):
        return SensorErrors.from_spec(errors)
    raise ConfigError("errors", type(errors).__name__, "SensorErrors, ImuDraw or ImuSpec")


@dataclass(frozen=True)
class Prediction:
    """First-order phi (rad), dV (m/s) and dP (m), ENU, as :class:`Series` of t (s).

    ``phi.at(t)`` is the exact linear-model value, ``phi.trend(t)`` its
    secular + constant part.  Convenience properties follow the names of docs/corrections.md.
    """

    omega_r1: float
    omega_r2: float
    phi: Series
    dv: Series
    dp: Series

    @property
    def K(self) -> float:
        return self.omega_r2 / self.omega_r1

    # --- quantities named as in docs/corrections.md
    @property
    def mean_phi(self) -> np.ndarray:
        """Constant part of phi (rad, ENU): E[phi] over whole periods when phi has no secular term."""
        return self.phi.coefficient(0)

    def mean_phi_over(self, duration: float) -> np.ndarray:
        """Mean of phi over [0, duration] (rad), via the trend; exact at whole periods."""
        return self.phi.trend_mean(duration)

    @property
    def phi_rate(self) -> np.ndarray:
        """Secular attitude drift rate (rad/s, ENU): the t-coefficient of phi."""
        return self.phi.coefficient(1)

    @property
    def velocity_slope(self) -> np.ndarray:
        """A (m/s^2, ENU): t-coefficient of dV."""
        return self.dv.coefficient(1)

    @property
    def position_slope(self) -> np.ndarray:
        """B (m/s, ENU): t-coefficient of dP."""
        return self.dp.coefficient(1)

    @property
    def mean_velocity(self) -> np.ndarray:
        """Constant part of dV (m/s, ENU) (e.g. Phi0 nabla for the accelerometer bias)."""
        return self.dv.coefficient(0)

    def at(self, t) -> tuple:
        """(phi, dV, dP) exact first-order values at t (s)."""
        return self.phi.at(t), self.dv.at(t), self.dp.at(t)

    def trend(self, t) -> tuple:
        """(phi, dV, dP) secular + constant parts at t (s)."""
        return self.phi.trend(t), self.dv.trend(t), self.dp.trend(t)

    def at_periods(self, n, period: float) -> tuple:
        """(phi, dV, dP) at t = n*period from the secular coefficients only.

        Exact when ``period`` is a common period of the motion (the periodic part
        then returns to its t = 0 value, cancelling the constants).
        """
        t = np.asarray(n, dtype=float) * period

        return self.phi.secular(t), self.dv.secular(t), self.dp.secular(t)

    def position_increment(self, n: int, period: float) -> np.ndarray:
        """dP(nT) - dP((n-1)T) (m) from the secular coefficients (any growth order)."""
        return self.at_periods(n, period)[2] - self.at_periods(n - 1, period)[2]

    def growth_orders(self) -> dict:
        """Highest power of t in phi, dV, dP (0 = bounded)."""
        return {"phi": self.phi.growth_order(), "dv": self.dv.growth_order(), "dp": self.dp.growth_order()}


class ResponseModel:
    """Linear response of phi, dV, dP to unit sensor errors for one rotation scheme.

    omega_r1, omega_r2 in rad/s (either may be zero; K is not needed here),
    gravity in m/s^2, tol the relative resonance tolerance.  The responses are
    tensors: the gyro-bias series has shape (3, 3) (ENU x S2 axis), the gyro
    rate-error series (3, 3, 3) (ENU x row x column of diag(dS)+N), and likewise
    for the accelerometer, so one model serves any number of error draws.
    """

    def __init__(self, omega_r1: float, omega_r2: float, gravity: float = STANDARD_GRAVITY,
                 tol: float = RESONANCE_TOL):
        self.omega_r1 = _rate("omega_r1", omega_r1)
        self.omega_r2 = _rate("omega_r2", omega_r2)
        self.gravity = check_finite("gravity", gravity)
        self.tol = check_finite("tol", tol)
        if not 0.0 <= self.tol < 0.5:
            raise ConfigError("tol", tol, "a relative tolerance in [0, 0.5)")
        w1, w2 = self.omega_r1, self.omega_r2
        self.forcing = build_forcing(w1, w2, self.gravity)
        f_n = np.array([0.0, 0.0, self.gravity])
        self.response = {}
        for name, forcing in self.forcing.items():
            base = Series.from_forcing(forcing, w1, w2, self.tol)
            if name.startswith("gyro"):
                phi = -base.integrate()
                dv = phi.cross_left(f_n).integrate()
            else:
                phi = _zero_series(forcing.shape, w1, w2)
                dv = base.integrate()
            self.response[name] = (phi, dv, dv.integrate())

    def forcing_series(self, name: str) -> Series:
        """The forcing itself (before integration) split into mean and periodic parts."""
        return Series.from_forcing(self.forcing[name], self.omega_r1, self.omega_r2, self.tol)

    def predict(self, errors=None, **error_vectors) -> Prediction:
        """Prediction for one set of sensor errors (SensorErrors, ImuDraw, ImuSpec or keywords)."""
        e = _as_errors(errors, **error_vectors)
        weights = {"gyro_bias": e.gyro_bias, "gyro_matrix": e.gyro_matrix,
                   "accel_bias": e.accel_bias, "accel_matrix": e.accel_matrix}
        out = []
        for i in range(3):
            total = _zero_series((3,), self.omega_r1, self.omega_r2)
            for name, w in weights.items():
                if not np.any(w):
                    continue
                total = total + self.response[name][i].map(
                    lambda a, w=w: np.tensordot(a, w, axes=w.ndim))
            out.append(total)
        return Prediction(self.omega_r1, self.omega_r2, *out)

    @property
    def slowest_period_s(self) -> float:
        """Longest oscillation period present in any response (s); 0 if nothing oscillates."""
        return max(series[2].slowest_period() for series in self.response.values())

    def evaluation_mode(self, duration: float, evaluate: str = "auto") -> str:
        """Resolve 'auto' to 'exact' or 'trend' for a prediction at t = duration (s).

        'auto' gives 'exact' when duration is a whole number of common periods (the
        first-order value there is the secular part, as docs/corrections.md quotes its numbers) or
        when duration is shorter than the slowest oscillation (near a resonance:
        there is nothing to average over, the trend's constants grow like 1/nu);
        otherwise 'trend' (secular + constant part).
        """
        if evaluate not in EVALUATION_MODES:
            raise ConfigError("evaluate", evaluate, " | ".join(EVALUATION_MODES))
        if evaluate != "auto":
            return evaluate
        per = modulation_period(self.omega_r1, self.omega_r2).period_s
        if per is not None:
            n = round(duration / per)
            if n >= 1 and abs(duration / per - n) <= 1e-9 * max(1.0, n):
                return "exact"
        return "exact" if self.slowest_period_s > duration else "trend"

    def linear_map(self, quantity: str, t: float, kind: str = "trend") -> dict:
        """Tensors mapping each error source to a 3-vector at t (s).

        quantity: 'phi', 'dv', 'dp' or 'phi_mean' (mean of phi over [0, t]);
        kind: 'trend' (secular + constant), 'secular' (powers t^k, k >= 1) or
        'exact' (full first-order value; for phi_mean the exact time average).
        Used by :func:`k_scan`.
        """
        idx = {"phi": 0, "phi_mean": 0, "dv": 1, "dp": 2}[quantity]
        out = {}
        for name, series in self.response.items():
            s = series[idx]
            if quantity == "phi_mean":
                out[name] = s.exact_mean(t) if kind == "exact" else s.trend_mean(t)
            elif kind == "exact":
                out[name] = s.at(t)
            elif kind == "secular":
                out[name] = s.secular(t)
            else:
                out[name] = s.trend(t)
        return out


#: Ways to evaluate a prediction at a given duration (see ResponseModel.evaluation_mode).
EVALUATION_MODES = ("auto", "trend", "exact", "secular")


def predict_at_duration(model: ResponseModel, errors, duration: float, evaluate: str = "auto") -> dict:
    """Mean phi over [0, duration] (rad), dV and dP at duration (m/s, m), ENU, and the mode used."""
    mode = model.evaluation_mode(duration, evaluate)
    pred = model.predict(errors)
    if mode == "exact":
        phi_mean, dv, dp = pred.phi.exact_mean(duration), pred.dv.at(duration), pred.dp.at(duration)
    elif mode == "secular":
        phi_mean, dv, dp = pred.phi.trend_mean(duration), pred.dv.secular(duration), pred.dp.secular(duration)
    else:
        phi_mean, dv, dp = pred.phi.trend_mean(duration), pred.dv.trend(duration), pred.dp.trend(duration)
    return {"mean_phi": phi_mean, "dv": dv, "dp": dp, "mode": mode}


def _omega_r2_from_k(omega_r1: float, K: float) -> float:
    w1 = _rate("omega_r1", omega_r1)
    if w1 == 0.0:
        raise ConfigError("omega_r1", omega_r1, "non-zero (K = omega_r2/omega_r1 is undefined at 0); "
                          "use ResponseModel(0, omega_r2) for a pure inner-axis rotation")
    k = check_finite("K", K, "a finite ratio omega_r2/omega_r1")
    return k * w1


def predict(omega_r1: float, K: float, errors=None, *, gravity: float = STANDARD_GRAVITY,
            tol: float = RESONANCE_TOL, **error_vectors) -> Prediction:
    """First-order prediction for omega_r1 (rad/s), K, and S2-frame errors (SI).

    ``errors`` may be a :class:`SensorErrors`, an ImuDraw or an ImuSpec (its
    nominal values); or pass keywords gyro_bias, accel_bias, gyro_scale_factor,
    accel_scale_factor, gyro_misalignment, accel_misalignment.
    """
    return ResponseModel(omega_r1, _omega_r2_from_k(omega_r1, K), gravity, tol).predict(errors, **error_vectors)


# ---------------------------------------------------------------- named closed forms (machinery)


def matrix_constants(omega_r1: float, K: float, tol: float = RESONANCE_TOL) -> tuple:
    """(Cbar, Phi0, Psi0) of C(t): mean, constant of int_0^t C, constant of the double integral.

    Cbar dimensionless, Phi0 in s, Psi0 in s^2 (3x3 each; rows ENU, columns S2).
    """
    model = ResponseModel(omega_r1, _omega_r2_from_k(omega_r1, K), tol=tol)
    s = model.forcing_series("gyro_bias")
    i1 = s.integrate()
    i2 = i1.integrate()
    return s.coefficient(0), i1.coefficient(0), i2.coefficient(0)


def mean_attitude_error(omega_r1: float, K: float, gyro_bias=None, gyro_scale_factor=None,
                        gyro_misalignment=None, duration: float | None = None,
                        tol: float = RESONANCE_TOL) -> np.ndarray:
    """E[phi] (rad, ENU).  Without duration: the constant part (whole-period mean for
    non-resonant errors); with duration (s): the mean over [0, duration] (secular terms included)."""
    p = predict(omega_r1, K, gyro_bias=gyro_bias, gyro_scale_factor=gyro_scale_factor,
                gyro_misalignment=gyro_misalignment, tol=tol)
    return p.mean_phi if duration is None else p.mean_phi_over(duration)


def velocity_slope(omega_r1: float, K: float, gyro_bias=None, accel_bias=None, tol: float = RESONANCE_TOL,
                   **other_errors) -> np.ndarray:
    """A (m/s^2, ENU): dV(t) = A t + (higher secular terms at resonance) + bounded."""
    return predict(omega_r1, K, gyro_bias=gyro_bias, accel_bias=accel_bias, tol=tol, **other_errors).velocity_slope


def position_slope(omega_r1: float, K: float, gyro_bias=None, accel_bias=None, tol: float = RESONANCE_TOL,
                   **other_errors) -> np.ndarray:
    """B (m/s, ENU): dP(t) = A t^2/2 + B t + bounded (non-resonant K)."""
    return predict(omega_r1, K, gyro_bias=gyro_bias, accel_bias=accel_bias, tol=tol, **other_errors).position_slope


def mean_velocity_accel_bias(omega_r1: float, K: float, accel_bias, tol: float = RESONANCE_TOL) -> np.ndarray:
    """Constant part of dV from the accelerometer bias (m/s, ENU) = Phi0 nabla (paper Eq. 34)."""
    return predict(omega_r1, K, accel_bias=accel_bias, tol=tol).mean_velocity


def gyro_scale_factor_drift_rate(omega_r1: float, K: float, gyro_scale_factor,
                                 tol: float = RESONANCE_TOL) -> np.ndarray:
    """Mean (unmodulated) n-frame rate error C diag(dS) omega (rad/s, ENU); phi drifts at minus this."""
    model = ResponseModel(omega_r1, _omega_r2_from_k(omega_r1, K), tol=tol)
    return np.tensordot(model.forcing_series("gyro_matrix").coefficient(0),
                        np.diag(_vec3("gyro_scale_factor", gyro_scale_factor)), axes=2)


def accel_secular_specific_force(omega_r1: float, K: float, accel_scale_factor=None,
                                 accel_misalignment=None, gravity: float = STANDARD_GRAVITY,
                                 tol: float = RESONANCE_TOL) -> np.ndarray:
    """Mean n-frame specific-force error C (diag(dSa) + N_a) C^T f^n (m/s^2, ENU)."""
    model = ResponseModel(omega_r1, _omega_r2_from_k(omega_r1, K), gravity, tol)
    m = np.diag(_vec3("accel_scale_factor", accel_scale_factor)) + _mat3("accel_misalignment", accel_misalignment)
    return np.tensordot(model.forcing_series("accel_matrix").coefficient(0), m, axes=2)


def gyro_secular_rate(omega_r1: float, K: float, gyro_misalignment, tol: float = RESONANCE_TOL) -> np.ndarray:
    """Mean n-frame rate error C N omega (rad/s, ENU) of a gyro misalignment matrix N."""
    model = ResponseModel(omega_r1, _omega_r2_from_k(omega_r1, K), tol=tol)
    return np.tensordot(model.forcing_series("gyro_matrix").coefficient(0),
                        _mat3("gyro_misalignment", gyro_misalignment), axes=2)


def position_increment(velocity_slope_A, position_slope_B, period: float, n: int) -> np.ndarray:
    """dP(nT) - dP((n-1)T) = A T^2 (n - 1/2) + B T (m), for non-resonant K (no t^3 term)."""
    a = np.asarray(velocity_slope_A, dtype=float)
    b = np.asarray(position_slope_B, dtype=float)
    return a * period ** 2 * (n - 0.5) + b * period
