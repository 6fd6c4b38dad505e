"""Complete-modulation verdicts for a rotation scheme (rates in rad/s).

:func:`feasibility` says which error terms a scheme leaves unmodulated (docs/corrections.md §10, derived
by the Fourier machinery with generic probe errors); :func:`reversal_effect` says what reversing the
platforms does to each term's secular part.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..errors import ConfigError
from ..imu import skew_installation
from .forcing import _PROBE_OFFDIAG, _PROBE_VEC
from .model import ResponseModel
from .period import modulation_period
from .series import RESONANCE_TOL, Key, TrigPoly, _relative_offset, is_resonant

#: Relative distance below which a non-resonant frequency is reported as a near-resonance (beat).
NEAR_RESONANCE = 1e-3

#: Relative size below which a frequency combination is taken as exactly zero (float round-off only).
_EXACT = 1e-13


#: term name -> (forcing source, probe matrix/vector, ENU components examined, short description)
_TERMS = (
    ("gyro_bias", "gyro_bias", _PROBE_VEC, (0, 1, 2),
     "gyro bias: C(t) eps averages to zero unless w1 = 0, w2 = 0 or w1 = +-w2 (paper Eq. 7)"),
    ("accel_bias", "accel_bias", _PROBE_VEC, (0, 1, 2),
     "accelerometer bias: same modulation as the gyro bias"),
    ("gyro_scale_factor_roll_drift", "gyro_matrix", np.diag(_PROBE_VEC), (1,),
     "gyro scale factor x outer-axis rate: constant roll-axis (N) drift w1 (dS_y + dS_z)/2 "
     "(w1 dS_y for SRM) that no constant-rate one-way rotation modulates"),
    ("gyro_scale_factor_east", "gyro_matrix", np.diag(_PROBE_VEC), (0, 2),
     "gyro scale factor cross term: East rate +-(dS_y - dS_z) w1/4 at K = +-1/2 (frequency w1 -+ 2 w2)"),
    ("accel_scale_factor_vertical", "accel_matrix", np.diag(_PROBE_VEC), (2,),
     "accelerometer scale factor x gravity: vertical g (2 dS_x + dS_y + dS_z)/4 for every K "
     "(g (dS_x + dS_z)/2 for SRM, g (4 dS_x + dS_y + 3 dS_z)/8 at K = +-1)"),
    ("gyro_installation", "gyro_matrix", skew_installation(_PROBE_VEC), (0, 1, 2),
     "gyro skew installation: C N omega = d/dt (C G) integrates to zero over every period, any K; "
     "leaves the bounded offset (I - C(t)) G"),
    ("accel_installation", "accel_matrix", skew_installation(_PROBE_VEC), (0, 1, 2),
     "accelerometer skew installation: f^n x (C G), mean f^n x (Cbar G), resonant where the bias is"),
    ("gyro_nonorthogonality", "gyro_matrix", _PROBE_OFFDIAG, (0, 1, 2),
     "gyro non-orthogonality (off-diagonal N): symmetric part resonates at K = +-1/2 and +-1"),
    ("accel_nonorthogonality", "accel_matrix", _PROBE_OFFDIAG, (0, 1, 2),
     "accelerometer non-orthogonality: C N C^T f contains 2 w1 +- w2, so the symmetric part resonates at "
     "K = +-1/2, +-1, +-2; the antisymmetric (rotation) part also at K = 0"),
)

TERM_NAMES = tuple(t[0] for t in _TERMS) + ("earth_rate_uncompensated",)


def _frequency_label(key: Key) -> str:
    m, n = key
    parts = []
    for coef, sym in ((m, "w1"), (n, "w2")):
        if coef == 0:
            continue
        mag = "" if abs(coef) == 1 else f"{abs(coef)} "
        sign = "-" if coef < 0 else "+"
        parts.append((sign, f"{mag}{sym}"))
    text = ("-" if parts[0][0] == "-" else "") + parts[0][1]
    for sign, p in parts[1:]:
        text += f" {sign} {p}"
    return text


def _resonance_label(key: Key) -> str:
    m, n = key
    if (m, n) == (0, 0):
        return "constant (DC) component"
    if n == 0:
        return f"{_frequency_label(key)} = 0 (w1 = 0)"
    return f"{_frequency_label(key)} = 0 (K = {Fraction(-m, n)})"


def _canonical(key: Key) -> Key:
    m, n = key
    return key if (m > 0 or (m == 0 and n >= 0)) else (-m, -n)


@dataclass(frozen=True)
class TermStatus:
    """Modulation status of one error term for a rotation scheme.

    modulated: True if the term leaves no secular (unmodulated) part.
    resonances: frequency combinations treated as zero (DC first).
    beat_period_s: 2 pi/|nu| of the slowest nearly-cancelling non-DC combination
    (relative distance < NEAR_RESONANCE, not exactly zero), else None.
    """

    name: str
    modulated: bool
    reason: str
    resonances: tuple = ()
    beat_period_s: float | None = None

    def as_dict(self) -> dict:
        return {"name": self.name, "modulated": self.modulated, "reason": self.reason,
                "resonances": list(self.resonances), "beat_period_s": self.beat_period_s}


@dataclass(frozen=True)
class Feasibility:
    """Complete-modulation verdict for (omega_r1, omega_r2) in rad/s.

    K is omega_r2/omega_r1 (None when omega_r1 = 0).  feasible: the biases are
    completely modulated (w1 != 0, w2 != 0, w1 != +-w2 within the tolerance).
    """

    omega_r1: float
    omega_r2: float
    K: float | None
    feasible: bool
    terms: tuple
    tol: float
    beat_period_s: float | None = None

    @property
    def unmodulated(self) -> list:
        return [t.name for t in self.terms if not t.modulated]

    def term(self, name: str) -> TermStatus:
        for t in self.terms:
            if t.name == name:
                return t
        raise ConfigError("term", name, " | ".join(TERM_NAMES))

    def as_dict(self) -> dict:
        return {"omega_r1": self.omega_r1, "omega_r2": self.omega_r2, "K": self.K, "feasible": self.feasible,
                "tol": self.tol, "beat_period_s": self.beat_period_s, "unmodulated": self.unmodulated,
                "terms": [t.as_dict() for t in self.terms]}


def _term_forcing(model: ResponseModel, source: str, probe: np.ndarray, components) -> TrigPoly:
    f = model.forcing[source].map(lambda a: np.tensordot(a, probe, axes=probe.ndim)[list(components)])
    return f.prune(1e-12)


def feasibility(omega_r1: float, omega_r2: float, tol: float = RESONANCE_TOL) -> Feasibility:
    """Which error terms a CRM scheme modulates completely (docs/corrections.md §10 table, derived by machinery).

    omega_r1, omega_r2 in rad/s.  A frequency m w1 + n w2 is resonant when K is
    within tol*max(1, |K|) of its resonant ratio -m/n.  For each term, the
    forcing with generic probe errors is expanded into frequencies; the term is
    unmodulated when a resonant frequency carries a non-zero coefficient.
    """
    model = ResponseModel(omega_r1, omega_r2, tol=tol)
    w1, w2 = model.omega_r1, model.omega_r2
    k = None if w1 == 0.0 else w2 / w1
    statuses = []
    for name, source, probe, comps, text in _TERMS:
        forcing = _term_forcing(model, source, probe, comps)
        scale = max((float(np.max(np.abs(c))) for c in forcing.terms.values()), default=0.0)
        resonant = {key: c for key, c in forcing.terms.items() if is_resonant(key, w1, w2, tol)}
        # At a resonance several labels fall on the same (zero) frequency: only their sum counts.
        mean = sum(resonant.values(), np.zeros(len(comps), dtype=complex))
        has_secular = scale > 0.0 and float(np.max(np.abs(mean))) > 1e-9 * scale
        res = sorted({_canonical(key) for key in resonant}) if has_secular else []
        beats = []
        for key in forcing.terms:
            if key == (0, 0):
                continue
            rel = _relative_offset(key, w1, w2)
            nu = abs(key[0] * w1 + key[1] * w2)
            if _EXACT < rel < NEAR_RESONANCE and nu > 0.0:
                beats.append(2.0 * math.pi / nu)
        beat = max(beats) if beats else None
        if w1 == 0.0 and w2 == 0.0 and source.endswith("matrix") and source.startswith("gyro"):
            reason = "no rotation: no rotation-induced error"
            statuses.append(TermStatus(name, True, reason, (), None))
            continue
        modulated = not res
        if modulated:
            reason = f"modulated: no frequency of the forcing vanishes. {text}"
        else:
            labels = "; ".join(_resonance_label(key) for key in res)
            reason = f"not modulated: resonant {labels}. {text}"
        if beat is not None:
            reason += f" Near-resonance: beat period {beat:.6g} s."
        statuses.append(TermStatus(name, modulated, reason, tuple(_resonance_label(key) for key in res), beat))
    statuses.append(TermStatus(
        "earth_rate_uncompensated", False,
        "not modulated: the Earth rate is constant in n, so no IMU rotation modulates it when the "
        "navigation ignores it (docs/corrections.md §15)", ("constant (DC) component",), None))
    by_name = {s.name: s for s in statuses}
    feasible = by_name["gyro_bias"].modulated and by_name["accel_bias"].modulated
    beats = [s.beat_period_s for s in statuses if s.beat_period_s is not None]
    return Feasibility(w1, w2, k, feasible, tuple(statuses), tol, max(beats) if beats else None)


def _secular_means(omega_r1: float, omega_r2: float, tol: float = RESONANCE_TOL) -> dict:
    """term name -> mean (secular) forcing vector for the probe errors (zeros where modulated)."""
    model = ResponseModel(omega_r1, omega_r2, tol=tol)
    w1, w2 = model.omega_r1, model.omega_r2
    out = {}
    for name, source, probe, comps, _ in _TERMS:
        forcing = _term_forcing(model, source, probe, comps)
        resonant = [c for key, c in forcing.terms.items() if is_resonant(key, w1, w2, tol)]
        mean = sum(resonant, np.zeros(len(comps), dtype=complex)).real
        full = np.zeros(3)
        full[list(comps)] = mean
        out[name] = full
    return out


@dataclass(frozen=True)
class ReversalEffect:
    """What reversing the platforms does to each term's secular (unmodulated) part.

    status per term: 'modulated' (no secular part either way), 'removed' (the
    reversed half's secular vector is the negative of the forward one, so it
    averages out over a full cycle and leaves a bounded saw-tooth), 'kept'
    (identical in both halves: reversal does not help), 'changed' (other).
    cycle_s: the full cycle, two dwells of reverse_every periods plus two ramps.
    """

    omega_r1: float
    omega_r2: float
    reverse_every: int
    platforms: str
    dwell_s: float
    ramp_s: float
    cycle_s: float
    status: dict

    @property
    def removed(self) -> list:
        return [k for k, v in self.status.items() if v == "removed"]

    @property
    def remaining(self) -> list:
        return [k for k, v in self.status.items() if v in ("kept", "changed")] + ["earth_rate_uncompensated"]


def reversal_effect(omega_r1: float, omega_r2: float, reverse_every: int = 1, platforms: str = "AB",
                    accel: float = 0.0, tol: float = RESONANCE_TOL) -> ReversalEffect:
    """Effect of reversing platform A and/or B every ``reverse_every`` modulation periods (rates rad/s,
    accel rad/s^2 with 0 for ideal steps).  The secular parts of the forward half (w1, w2) and of the
    reversed half (+-w1, +-w2) are computed by the same Fourier machinery; ramps are short and their
    own (small, bounded) contribution is not modelled here.
    """
    if platforms not in ("A", "B", "AB"):
        raise ConfigError("platforms", platforms, "A | B | AB")
    if reverse_every < 1:
        raise ConfigError("reverse_every", reverse_every, "an integer >= 1")
    period = modulation_period(omega_r1, omega_r2).period_s
    if period is None:
        raise ConfigError("omega_r2", omega_r2, "a rate ratio with a modulation period")
    sa = -1.0 if "A" in platforms else 1.0
    sb = -1.0 if "B" in platforms else 1.0
    fwd = _secular_means(omega_r1, omega_r2, tol)
    rev = _secular_means(sa * omega_r1, sb * omega_r2, tol)
    status = {}
    for name in fwd:
        f, r = fwd[name], rev[name]
        scale = max(np.abs(f).max(), np.abs(r).max())
        if scale < 1e-12:
            status[name] = "modulated"
        elif np.abs(f + r).max() <= 1e-9 * scale:
            status[name] = "removed"
        elif np.abs(f - r).max() <= 1e-9 * scale:
            status[name] = "kept"
        else:
            status[name] = "changed"
    ramp = 0.0 if accel <= 0 else 2.0 * max(abs(omega_r1), abs(omega_r2)) / accel
    dwell = reverse_every * period
    return ReversalEffect(omega_r1, omega_r2, reverse_every, platforms, dwell, ramp, 2.0 * (dwell + ramp), status)
