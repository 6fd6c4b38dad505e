"""The candidate rotation schemes of a design (``crmsim design``, a config's ``design`` block).

A design asks which rotation scheme gives the smallest navigation error for one IMU, a set of
flights and motors with limits.  This module turns the ``design`` block (boundary units: deg/s,
deg/s^2, bits, the measure's own unit) into

* the **candidate table** (:func:`candidate_table`): SINS, SRM over a rate grid, CRM over
  (omega_r1, K) with negative and fractional K, and the reversing schemes over dwell lengths,
  every one within the motor limits; per candidate its status and the reason:

  - ``simulate``: it goes to the Monte Carlo selection;
  - ``infeasible``: the theory says the biases are not modulated (K = +-1), or a reversal ramp at
    the motor's acceleration would take longer than the dwell it separates;
  - ``resonant``: the theory leaves unmodulated an error term that the IMU has and that a generic
    ratio would modulate (e.g. the scale-factor cross term at K = +-1/2);
  - ``screened``: the closed forms (crmsim.theory_noise, stationary errors with noise over each
    flight's duration) predict an error above ``theory_keep`` times the best prediction, or it
    ranks beyond ``max_candidates``;

* the **design study** (:func:`expand_design`): a sequential study named ``design`` whose schemes
  are the candidates to simulate, with the design's selection settings, registered in the config so
  that ``crmsim batch``, ``crmsim design`` and the workflow run it as any sequential study;
* the **candidate label** of a plan row (:func:`candidate_labels`), the key the selection uses.

The platforms start at their rates (spun up before navigation starts); a reversing candidate ramps
between rates at ``max_accel_dps2``.  Encoders of ``encoder_bits`` bits per turn read both platforms.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pandas as pd

from . import units
from .errors import ConfigError

#: The study a config's ``design`` block becomes.
DESIGN_STUDY = "design"
#: The IMU model of the design study.
DESIGN_MODEL = "design_imu"
#: Rates (deg/s) of the default grid, cut at the motor limit.
DEFAULT_RATES_DPS = (5.0, 10.0, 15.0, 20.0, 30.0, 45.0, 60.0, 90.0, 120.0, 180.0, 270.0, 360.0, 540.0, 720.0,
                     1080.0, 1440.0, 2160.0, 2880.0, 3600.0)
#: K of the default grid (K = 0 is SRM); +-1 and +-1/2 are listed to show why they are left out.
DEFAULT_K = ("-5", "-4", "-3", "-2", "-3/2", "-1", "-2/3", "-1/2", "-1/3", "1/3", "1/2", "2/3", "1", "3/2", "2",
             "3", "4", "5")
#: Dwell lengths (modulation periods between reversals) of the default reversing candidates.
DEFAULT_DWELL = (1, 2, 4)
#: How many of the best-predicted constant-rate settings get reversing variants (CRM, SRM).
REVERSING_BASES = {"crm": 2, "srm": 1}
OBJECTIVES = ("worst", "mean")
STATUSES = ("simulate", "infeasible", "resonant", "screened")
#: Which IMU error each theory term needs (crmsim.theory.TERM_NAMES) to matter.
_TERM_SOURCES = {"gyro_bias": ("gyro", "bias"), "accel_bias": ("accel", "bias"),
                 "gyro_scale_factor_roll_drift": ("gyro", "scale_factor"),
                 "gyro_scale_factor_east": ("gyro", "scale_factor"),
                 "accel_scale_factor_vertical": ("accel", "scale_factor"),
                 "gyro_installation": ("gyro", "installation"), "accel_installation": ("accel", "installation"),
                 "gyro_nonorthogonality": ("gyro", "nonorthogonality"),
                 "accel_nonorthogonality": ("accel", "nonorthogonality")}
#: An irrational ratio: the terms it leaves unmodulated no constant-rate CRM modulates.
_GENERIC_K = math.e


@dataclass(frozen=True)
class DesignSpec:
    """A validated ``design`` block (boundary units; see the schema's ``design`` entry)."""

    imu: str
    distribution: str
    trajectories: tuple
    max_rate_dps: float
    max_accel_dps2: float
    encoder_bits: int
    measure: str
    objective: str
    delta: float
    alpha: float
    budget_runs: int
    block: int
    growth: float
    max_draws: int
    rates_dps: tuple
    k: tuple
    dwell: tuple
    theory_keep: float
    max_candidates: int
    duration_s: tuple          # ((trajectory, seconds), ...) overrides
    earth: str

    @property
    def selection(self) -> dict:
        """What the round decisions read (the study's ``design`` entry)."""
        return {"measure": self.measure, "objective": self.objective, "delta": self.delta, "alpha": self.alpha,
                "budget_runs": self.budget_runs, "trajectories": list(self.trajectories)}


def design_spec(cfg: dict) -> DesignSpec:
    """The DesignSpec of a config whose ``design`` block passed the schema (defaults filled in)."""
    from .config import parse_k
    from .metrics import stat_columns

    d = cfg["design"]
    where = "design"
    measure = d["measure"]
    if measure not in stat_columns():
        raise ConfigError(f"{where}.measure", measure, "a per-run statistic <quantity>_<final|maxabs|rms>_<unit>, "
                          "e.g. ph_final_m, p3_rms_m, roll_maxabs_deg")
    w_max = float(d["max_rate_dps"])
    rates = tuple(float(r) for r in d.get("rates_dps") or [r for r in DEFAULT_RATES_DPS if r <= w_max])
    for r in rates:
        if not 0.0 < r <= w_max:
            raise ConfigError(f"{where}.rates_dps", r, f"rates in (0, max_rate_dps = {w_max:g}] deg/s")
    if not rates:
        raise ConfigError(f"{where}.max_rate_dps", w_max, f">= {DEFAULT_RATES_DPS[0]:g} deg/s (the slowest rate of "
                          "the default grid), or give rates_dps")
    ks = tuple(parse_k(k, f"{where}.k[{i}]") for i, k in enumerate(d.get("k") or DEFAULT_K))
    for i, k in enumerate(ks):
        if k == 0.0:
            raise ConfigError(f"{where}.k[{i}]", k, "non-zero (K = 0 is SRM, which the design always includes)")
    durations = d.get("duration_s") or {}
    for t in durations:
        if t not in d["trajectories"]:
            raise ConfigError(f"{where}.duration_s.{t}", durations[t], "a duration for one of the design's "
                              "trajectories: " + ", ".join(d["trajectories"]))
    return DesignSpec(imu=str(d["imu"]), distribution=str(d["distribution"]), trajectories=tuple(d["trajectories"]),
                      max_rate_dps=w_max, max_accel_dps2=float(d["max_accel_dps2"]),
                      encoder_bits=int(d["encoder_bits"]), measure=measure, objective=str(d["objective"]),
                      delta=float(d["delta"]), alpha=float(d["alpha"]), budget_runs=int(d["budget_runs"]),
                      block=int(d["block"]), growth=float(d["growth"]), max_draws=int(d["max_draws"]),
                      rates_dps=rates, k=ks, dwell=tuple(int(n) for n in d["dwell"]),
                      theory_keep=float(d["theory_keep"]), max_candidates=int(d["max_candidates"]),
                      duration_s=tuple(sorted((str(t), float(s)) for t, s in durations.items())),
                      earth=str(cfg.get("earth", "full")))


# --------------------------------------------------------------------------- candidate labels

def label(scheme: str, omega_r1_dps: float, omega_r2_dps: float, reverse_every: int = 0) -> str:
    """The name of a candidate, as crmsim.platform.Scheme.label writes it (SINS, SRM 60, CRM 60/180 rev/2T)."""
    rev = f" rev/{int(reverse_every)}T" if reverse_every else ""
    if scheme == "sins":
        return "SINS"
    if scheme.startswith("srm"):
        return f"SRM {float(omega_r1_dps):g}{rev}"
    return f"CRM {float(omega_r1_dps):g}/{float(omega_r2_dps):g}{rev}"


def candidate_labels(rows: pd.DataFrame) -> np.ndarray:
    """The candidate label of every plan or runs row (scheme, rates, the reversal dwell of its options)."""
    keys = pd.MultiIndex.from_arrays([rows["scheme"].astype(str), rows["omega_r1_dps"].astype(float),
                                      rows["omega_r2_dps"].astype(float), rows["scheme_options"].astype(str)])
    codes, uniq = pd.factorize(keys)
    names = np.array([label(s, w1, w2, int(json.loads(o or "{}").get("reverse_every", 0)))
                      for s, w1, w2, o in uniq], dtype=object)
    return names[codes]


def scheduled_mask(rows: pd.DataFrame, decision: dict) -> np.ndarray:
    """The rows of the next round that a design decision (crmsim.design_selection.decide) keeps: the survivors'."""
    return np.isin(candidate_labels(rows), decision["alive"])


# --------------------------------------------------------------------------- the candidate set

def _spec_terms(spec) -> set:
    """The theory terms (crmsim.theory.TERM_NAMES) whose source error the IMU spec has (non-zero)."""
    have = set()
    for term, (triad, kind) in _TERM_SOURCES.items():
        t = getattr(spec, triad)
        if kind == "nonorthogonality":
            v = t.nonorthogonality
            # a skew installation is the antisymmetric part only: the symmetric resonances need a general N
            present = v is not None and bool(np.any(np.asarray(v) + np.asarray(v).T))
        else:
            present = bool(np.any(getattr(t, kind)))
        if present:
            have.add(term)
    return have


def _durations(spec: DesignSpec) -> dict:
    from .plan import default_duration

    own = dict(spec.duration_s)
    return {t: own.get(t, default_duration(t, spec.earth)) for t in spec.trajectories}


def _reason_terms(terms) -> str:
    return ", ".join(sorted(terms))


def _crm_status(w1: float, w2: float, spec_terms: set, generic: set) -> tuple[str, str]:
    from . import theory

    f = theory.feasibility(units.dps(w1), units.dps(w2))
    if not f.feasible:
        lost = [t for t in ("gyro_bias", "accel_bias") if t in f.unmodulated]
        return "infeasible", f"K = {w2 / w1:g} leaves {_reason_terms(lost)} unmodulated"
    extra = (set(f.unmodulated) - generic) & spec_terms
    if extra:
        return "resonant", (f"K = {w2 / w1:g} resonates: {_reason_terms(extra)} of this IMU left unmodulated "
                            "(a generic ratio modulates them)")
    return "simulate", ""


def _ramp_check(w1: float, w2: float, n: int, accel: float, flight_s: float) -> tuple[str, str, float]:
    """(status, reason, ramp s) of a reversing scheme with a dwell of n modulation periods; flight_s: the
    shortest flight (s)."""
    from . import theory

    period = theory.modulation_period(units.dps(w1), units.dps(w2)).period_s
    ramp = 2.0 * max(abs(w1), abs(w2)) / accel
    if period is None:
        return "infeasible", "no common modulation period: the dwell is undefined", ramp
    dwell = n * period
    if dwell >= flight_s:
        return "infeasible", (f"no reversal within the flight: the dwell of {dwell:.3g} s is not shorter than the "
                              f"{flight_s:.3g} s flight"), ramp
    if ramp >= dwell:
        return "infeasible", (f"a reversal ramp at {accel:g} deg/s^2 takes {ramp:.3g} s, not shorter than the "
                              f"dwell of {dwell:.3g} s"), ramp
    return "simulate", "", ramp


def _predict(spec: DesignSpec, imu_spec, w1: float, w2: float, durations: dict) -> dict:
    """Closed-form RMS horizontal error (m) per trajectory: stationary errors with noise over its duration."""
    from .theory_noise import rms_horizontal

    return {t: rms_horizontal(units.dps(w1), units.dps(w2), imu_spec, d) for t, d in durations.items()}


def _combine(values, objective: str) -> float:
    return float(max(values) if objective == "worst" else np.mean(list(values)))


@lru_cache(maxsize=8)
def candidate_table(spec: DesignSpec) -> pd.DataFrame:
    """Every candidate within the motor limits with its status, reason and the closed-form prediction.

    Columns: candidate, scheme, omega_r1_dps, omega_r2_dps, K, reverse_every, accel_dps2, status
    (:data:`STATUSES`), reason, theory_m (the prediction combined over the trajectories by the design's
    objective; NaN where no closed form applies), theory_rank.  Rows in a fixed order: by status, then
    by prediction.
    """
    from .imu import resolve_model

    imu_spec = resolve_model({"spec": spec.imu, "distribution": spec.distribution})
    durations = _durations(spec)
    have = _spec_terms(imu_spec)
    from . import theory

    generic = set(theory.feasibility(units.dps(60.0), units.dps(60.0 * _GENERIC_K)).unmodulated)
    use_theory = spec.measure == "ph_final_m"
    rows = [dict(scheme="sins", omega_r1_dps=0.0, omega_r2_dps=0.0, K=float("nan"), reverse_every=0,
                 status="simulate", reason="reference: platforms locked")]
    for w1 in spec.rates_dps:
        rows.append(dict(scheme="srm", omega_r1_dps=w1, omega_r2_dps=0.0, K=0.0, reverse_every=0,
                         status="simulate", reason="single axis: roll-axis errors stay unmodulated"))
        for K in spec.k:
            w2 = K * w1
            if abs(w2) > spec.max_rate_dps * (1 + 1e-12):
                continue                                   # beyond the motor: not a candidate
            status, reason = _crm_status(w1, w2, have, generic)
            rows.append(dict(scheme="crm", omega_r1_dps=w1, omega_r2_dps=w2, K=K, reverse_every=0,
                             status=status, reason=reason))
    for r in rows:
        if use_theory and r["status"] == "simulate":
            pred = _predict(spec, imu_spec, r["omega_r1_dps"], r["omega_r2_dps"], durations)
            r["theory_m"] = _combine(pred.values(), spec.objective)
        else:
            r["theory_m"] = float("nan")
    df = pd.DataFrame(rows)
    # reversing variants of the best-predicted constant-rate settings (the first ones without theory)
    rev = []
    for kind, n_base in REVERSING_BASES.items():
        base = df[(df.scheme == kind) & (df.status == "simulate")]
        base = base.sort_values("theory_m", kind="mergesort") if use_theory else base
        for r in base.head(n_base).itertuples():
            for n in spec.dwell:
                status, reason, ramp = _ramp_check(r.omega_r1_dps, r.omega_r2_dps, n, spec.max_accel_dps2,
                                                   min(durations.values()))
                rev.append(dict(scheme=f"{kind}_reversing", omega_r1_dps=r.omega_r1_dps,
                                omega_r2_dps=r.omega_r2_dps, K=r.K, reverse_every=n, status=status,
                                reason=reason or f"reverses every {n} modulation period(s); ramps of {ramp:.3g} s; "
                                                 "no closed form (simulated)",
                                theory_m=float("nan")))
    df = pd.concat([df, pd.DataFrame(rev)], ignore_index=True) if rev else df
    df["accel_dps2"] = np.where(df.scheme.str.endswith("_reversing"), spec.max_accel_dps2, 0.0)
    df.insert(0, "candidate", [label(s, w1, w2, n) for s, w1, w2, n in
                               zip(df.scheme, df.omega_r1_dps, df.omega_r2_dps, df.reverse_every)])
    df = _screen_by_theory(df, spec, use_theory)
    order = df.status.map({s: i for i, s in enumerate(STATUSES)})
    df = df.assign(_o=order).sort_values(["_o", "theory_m", "candidate"], kind="mergesort", na_position="last")
    df = df.drop(columns="_o").reset_index(drop=True)
    df["theory_rank"] = df.theory_m.rank(method="first").astype("Int64")
    return df


def _screen_by_theory(df: pd.DataFrame, spec: DesignSpec, use_theory: bool) -> pd.DataFrame:
    df = df.copy()
    sim = df.status == "simulate"
    if use_theory:
        pred = df.theory_m.where(sim)
        best = float(pred.min())
        # the two best-predicted always stay: a selection needs something to compare
        over = sim & (pred > spec.theory_keep * best) & (pred.rank(method="first") > 2)
        df.loc[over, "status"] = "screened"
        df.loc[over, "reason"] = [f"closed form {p:.3g} m > {spec.theory_keep:g} x the best {best:.3g} m"
                                  for p in pred[over]]
    sim = df.status == "simulate"
    n_sim = int(sim.sum())
    if n_sim > spec.max_candidates:
        if not use_theory:
            raise ConfigError("design.max_candidates", spec.max_candidates,
                              f">= {n_sim} (the candidates within the limits: the measure {spec.measure} has no "
                              "closed form to rank them), or narrow design.rates_dps / design.k")
        # keep the reversing variants (no closed form) and the best-predicted of the rest
        ranked = df[sim & df.theory_m.notna()].sort_values("theory_m", kind="mergesort")
        room = spec.max_candidates - int((sim & df.theory_m.isna()).sum())
        drop = ranked.index[max(room, 1):]
        df.loc[drop, "status"] = "screened"
        df.loc[drop, "reason"] = [f"closed form {p:.3g} m ranks beyond the {spec.max_candidates} candidates "
                                  "simulated (design.max_candidates)" for p in df.loc[drop, "theory_m"]]
    return df


def scheme_entry(row, spec: DesignSpec) -> dict:
    """A candidate as a study's scheme entry (crmsim.config)."""
    if row.scheme == "sins":
        return {"scheme": "sins"}
    entry: dict = {"scheme": row.scheme}
    if row.scheme.startswith("srm"):
        entry["omega_r1_dps"] = [float(row.omega_r1_dps)]
    else:
        entry["pairs_dps"] = [[float(row.omega_r1_dps), float(row.omega_r2_dps)]]
    if row.reverse_every:
        entry["reverse_every"] = int(row.reverse_every)
        entry["accel_dps2"] = float(row.accel_dps2)
    if spec.encoder_bits:
        entry["encoder"] = {"A": {"bits": spec.encoder_bits}, "B": {"bits": spec.encoder_bits}}
    return entry


def design_study(spec: DesignSpec) -> dict:
    """The sequential study that simulates the candidates (status ``simulate``) of a design."""
    table = candidate_table(spec)
    sim = table[table.status == "simulate"]
    study = {"description": "crmsim design: the candidates of the design block",
             "trajectories": list(spec.trajectories), "imu_models": [DESIGN_MODEL],
             "schemes": [scheme_entry(r, spec) for r in sim.itertuples()],
             "sequential": {"block": spec.block, "growth": spec.growth, "max_draws": spec.max_draws,
                            "measures": ["horizontal_position_final"]},
             "design": spec.selection}
    if spec.duration_s:
        study["duration_s"] = dict(spec.duration_s)
    first_round = spec.block * len(sim) * len(spec.trajectories)
    if spec.budget_runs < first_round:
        raise ConfigError("design.budget_runs", spec.budget_runs,
                          f">= {first_round} (the first round: block {spec.block} x {len(sim)} candidates x "
                          f"{len(spec.trajectories)} trajectories)")
    return study


def expand_design(cfg: dict) -> None:
    """Register a config's ``design`` block as the IMU model and the sequential study it runs (in place)."""
    spec = design_spec(cfg)
    if DESIGN_STUDY in cfg.get("studies", {}) and "design" not in cfg["studies"][DESIGN_STUDY]:
        raise ConfigError(f"studies.{DESIGN_STUDY}", "a study", f"another study name: '{DESIGN_STUDY}' is the "
                          "study of the design block")
    if DESIGN_MODEL in cfg["imu_models"] and cfg["imu_models"][DESIGN_MODEL] != _model(spec):
        raise ConfigError(f"imu_models.{DESIGN_MODEL}", cfg["imu_models"][DESIGN_MODEL],
                          f"another model name: '{DESIGN_MODEL}' is the IMU of the design block")
    cfg["imu_models"][DESIGN_MODEL] = _model(spec)
    cfg.setdefault("studies", {})[DESIGN_STUDY] = design_study(spec)


def _model(spec: DesignSpec) -> dict:
    return {"spec": spec.imu, "distribution": spec.distribution}
