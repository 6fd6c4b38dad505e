"""Rotation schemes of the two platforms and the encoder model.

Platform A turns about the roll axis Y_b by alpha, platform B (carrying the
IMU) about X_S1 by beta: C_S2^b = R_y(alpha) R_x(beta) (DESIGN section 2).

* ``sins``: both locked (omega_r1 = omega_r2 = 0);
* ``srm``: single-axis modulation (omega_r2 = 0, K = 0);
* ``crm``: compound modulation, omega_r2 = K omega_r1.

Spin modes: ``decoupled`` (default) - motor A also cancels the body roll,
alpha = alpha0 + omega_r1 t - (gamma(t) - gamma0), so the IMU turns at omega_r1
relative to the non-spinning frame; ``strapped`` - alpha = alpha0 + omega_r1 t
on the spinning body, so the IMU sees the full projectile spin.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from . import units
from .errors import ConfigError, check_range

SCHEMES = ("sins", "srm", "crm")
SPIN_MODES = ("decoupled", "strapped")
MAX_RATE_DPS = 3600.0


class InfeasibleSchemeWarning(UserWarning):
    """A rotation scheme leaves error terms unmodulated (errata section 10)."""


@dataclass(frozen=True)
class Scheme:
    """A rotation scheme (SI): rates in rad/s, initial platform angles in rad."""

    kind: str = "sins"
    omega_r1: float = 0.0
    omega_r2: float = 0.0
    spin_mode: str = "decoupled"
    alpha0: float = 0.0
    beta0: float = 0.0

    @property
    def K(self) -> float:
        """omega_r2 / omega_r1 (0 for SRM and SINS)."""
        return self.omega_r2 / self.omega_r1 if self.omega_r1 != 0 else 0.0

    @property
    def decoupled(self) -> bool:
        return self.spin_mode == "decoupled"

    @property
    def label(self) -> str:
        if self.kind == "sins":
            return "SINS"
        if self.kind == "srm":
            return f"SRM {units.to_dps(self.omega_r1):g}"
        return f"CRM {units.to_dps(self.omega_r1):g}/{units.to_dps(self.omega_r2):g}"


def make_scheme(kind: str, omega_r1_dps=None, k=None, omega_r2_dps=None, spin_mode: str = "decoupled",
                alpha0_deg: float = 0.0, beta0_deg: float = 0.0) -> Scheme:
    """Build a Scheme from boundary units (deg/s), validating every field."""
    if kind not in SCHEMES:
        raise ConfigError("scheme", kind, " | ".join(SCHEMES))
    if spin_mode not in SPIN_MODES:
        raise ConfigError("spin", spin_mode, " | ".join(SPIN_MODES))
    a0 = units.deg(check_range("alpha0_deg", alpha0_deg, -360, 360, unit="deg"))
    b0 = units.deg(check_range("beta0_deg", beta0_deg, -360, 360, unit="deg"))
    if k is not None and omega_r2_dps is not None:
        raise ConfigError("k", k, "give either --k or --omega-r2, not both")
    if kind == "sins":
        for name, v in (("omega_r1", omega_r1_dps), ("omega_r2", omega_r2_dps), ("k", k)):
            if v is not None and float(v) != 0.0:
                raise ConfigError(name, v, "0 (or unset) for scheme sins")
        return Scheme("sins", 0.0, 0.0, spin_mode, a0, b0)
    if omega_r1_dps is None:
        raise ConfigError("omega_r1", None, f"a non-zero rate in [-{MAX_RATE_DPS}, {MAX_RATE_DPS}] deg/s for scheme {kind}")
    w1 = check_range("omega_r1", omega_r1_dps, -MAX_RATE_DPS, MAX_RATE_DPS, unit="deg/s")
    if w1 == 0.0:
        raise ConfigError("omega_r1", omega_r1_dps, f"non-zero, in [-{MAX_RATE_DPS}, {MAX_RATE_DPS}] deg/s for scheme {kind}")
    if kind == "srm":
        for name, v in (("omega_r2", omega_r2_dps), ("k", k)):
            if v is not None and float(v) != 0.0:
                raise ConfigError(name, v, "0 (or unset) for scheme srm")
        return Scheme("srm", units.dps(w1), 0.0, spin_mode, a0, b0)
    if k is None and omega_r2_dps is None:
        raise ConfigError("k", None, "--k K or --omega-r2 DPS is required for scheme crm")
    if k is not None:
        kk = check_range("k", k, -MAX_RATE_DPS / abs(w1), MAX_RATE_DPS / abs(w1))
        w2 = kk * w1
    else:
        w2 = check_range("omega_r2", omega_r2_dps, -MAX_RATE_DPS, MAX_RATE_DPS, unit="deg/s")
    return Scheme("crm", units.dps(w1), units.dps(w2), spin_mode, a0, b0)


#: The ratios the brief calls infeasible (errata section 10): K = 0 and +-1 leave the biases
#: unmodulated, +-1/2 the gyro scale-factor cross term and the non-orthogonality terms.
INFEASIBLE_K = (0.0, 1.0, -1.0, 0.5, -0.5)


def unmodulated_terms(scheme: Scheme) -> list[str]:
    """Error terms the scheme leaves unmodulated (crmsim.theory.feasibility, errata section 10)."""
    if scheme.kind == "sins":
        return ["everything (no rotation)"]
    from . import theory

    return list(theory.feasibility(scheme.omega_r1, scheme.omega_r2).unmodulated)


def warn_if_infeasible(scheme: Scheme, tol: float = 1e-9) -> list[str]:
    """Warn (InfeasibleSchemeWarning) when K is 0, +-1 or +-1/2; return the unmodulated terms."""
    if scheme.kind == "sins":
        return []
    K = scheme.K
    if not any(abs(K - k0) <= tol * max(1.0, abs(k0)) for k0 in INFEASIBLE_K):
        return []
    terms = unmodulated_terms(scheme)
    warnings.warn(
        f"K = {K:g} is not a complete-modulation ratio (K in {{0, +-1, +-1/2}} is resonant); "
        f"unmodulated: {', '.join(terms)}",
        InfeasibleSchemeWarning, stacklevel=2,
    )
    return terms
