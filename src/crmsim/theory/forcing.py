"""The stationary carrier's motion and the forcing of the first-order error equations.

Frames as in :mod:`crmsim.theory`: n = ENU, the carrier frame coincides with n, S2 is the IMU frame
with ``C(t) = C_S2^n(t) = R_y(omega_r1 t) R_x(omega_r2 t)``; rates in rad/s, t in s, gravity in m/s^2.
Also the generic probe errors with which :mod:`.feasibility` and :mod:`.period` read the frequency
content of the forcing.
"""
from __future__ import annotations

import numpy as np

from ..errors import check_finite
from .series import TrigPoly

#: Standard gravity used by the stationary model (m/s^2).
STANDARD_GRAVITY = 9.80665


def _rate(name: str, value) -> float:
    return check_finite(name, value, "a finite angular rate in rad/s")


def attitude_matrix(omega_r1: float, omega_r2: float, t) -> np.ndarray:
    """C_S2^n(t) = R_y(omega_r1 t) R_x(omega_r2 t) for the stationary carrier.

    omega_r1, omega_r2 in rad/s, t in s (scalar or array); returns (..., 3, 3).
    """
    t = np.asarray(t, dtype=float)
    a, b = omega_r1 * t, omega_r2 * t
    c1, s1, c2, s2 = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    zero, one = np.zeros_like(t), np.ones_like(t)
    ry = np.stack([np.stack([c1, zero, s1], -1), np.stack([zero, one, zero], -1),
                   np.stack([-s1, zero, c1], -1)], -2)
    rx = np.stack([np.stack([one, zero, zero], -1), np.stack([zero, c2, -s2], -1),
                   np.stack([zero, s2, c2], -1)], -2)
    return ry @ rx


def body_rate_s2(omega_r1: float, omega_r2: float, t) -> np.ndarray:
    """Rate of S2 relative to n (= inertial here), in S2 axes, rad/s: [w2, w1 cos w2t, -w1 sin w2t]."""
    t = np.asarray(t, dtype=float)
    b = omega_r2 * t
    return np.stack([np.full_like(t, omega_r2), omega_r1 * np.cos(b), -omega_r1 * np.sin(b)], -1)


def attitude_trigpoly() -> TrigPoly:
    """C(t) = R_y(th1) R_x(th2) as a 3x3 TrigPoly (independent of the rates)."""
    one, zero = TrigPoly.constant(1.0), TrigPoly.constant(0.0)
    c1, s1, c2, s2 = TrigPoly.cos(1, 0), TrigPoly.sin(1, 0), TrigPoly.cos(0, 1), TrigPoly.sin(0, 1)
    ry = TrigPoly.stack([TrigPoly.stack([c1, zero, s1]), TrigPoly.stack([zero, one, zero]),
                         TrigPoly.stack([-s1, zero, c1])])
    rx = TrigPoly.stack([TrigPoly.stack([one, zero, zero]), TrigPoly.stack([zero, c2, -s2]),
                         TrigPoly.stack([zero, s2, c2])])
    return TrigPoly.einsum("ij,jk->ik", ry, rx).prune()


def body_rate_trigpoly(omega_r1: float, omega_r2: float) -> TrigPoly:
    """omega_S2 (rad/s, S2 axes) = [w2, w1 cos th2, -w1 sin th2] as a TrigPoly."""
    return TrigPoly.stack([TrigPoly.constant(omega_r2), TrigPoly.cos(0, 1).scale(omega_r1),
                           TrigPoly.sin(0, 1).scale(-omega_r1)])


_ATTITUDE_TRIGPOLY: TrigPoly | None = None


def build_forcing(omega_r1: float, omega_r2: float, gravity: float = STANDARD_GRAVITY) -> dict:
    """The four forcing TrigPolys of the error equations (n-frame rate or specific-force errors).

    gyro_bias (3, 3): C; gyro_matrix (3, 3, 3): C_ij omega_k (rad/s);
    accel_bias (3, 3): C; accel_matrix (3, 3, 3): C_ij f^S2_k (m/s^2).
    Contracting the trailing axes with an error vector/matrix gives the forcing.
    """
    global _ATTITUDE_TRIGPOLY
    if _ATTITUDE_TRIGPOLY is None:
        _ATTITUDE_TRIGPOLY = attitude_trigpoly()
    c = _ATTITUDE_TRIGPOLY
    omega = body_rate_trigpoly(omega_r1, omega_r2)
    f_s2 = c[2, :].scale(gravity)  # C^T f^n with f^n = [0, 0, g]
    return {
        "gyro_bias": c,
        "gyro_matrix": TrigPoly.einsum("ij,k->ijk", c, omega).prune(),
        "accel_bias": c,
        "accel_matrix": TrigPoly.einsum("ij,k->ijk", c, f_s2).prune(),
    }


# Generic probe errors: distinct, non-special values so that no accidental cancellation hides a
# resonance (dS_y != dS_z, dS_y + dS_z != 0, every off-diagonal entry different).
_PROBE_VEC = np.array([0.83, 0.57, -0.31])
_PROBE_OFFDIAG = np.array([[0.0, 0.71, -0.43], [0.29, 0.0, 0.61], [-0.37, 0.53, 0.0]])
