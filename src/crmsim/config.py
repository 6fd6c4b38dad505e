"""Study configuration: one YAML file holds shared options, IMU models and named studies.

Shape (see config/config.yaml for the commented default)::

    seed: 2022                 # study seed; draws come from SeedSequence(seed, spawn_key=(draw, ...))
    rate_hz: 1000              # IMU sample rate
    earth: full                # full | simplified
    spin: decoupled            # decoupled | strapped
    imu_models:                # name -> {spec: built-in name or YAML path, distribution: fixed|normal}
      bias_only: {spec: bias_only, distribution: normal}
    studies:
      k_sweep:
        trajectories: [stationary, ballistic]
        duration_s: {stationary: 60}     # optional per-trajectory override
        imu_models: [bias_only]
        draws: 50
        schemes:
          - {scheme: sins}
          - {scheme: crm, omega_r1_dps: [30, 60], k: [-2, "1/2", 2, 3]}
          - {scheme: crm, pairs_dps: [[60, 120], [30, 90]]}
        timeseries: {draws: 3, rate_hz: 10}

Validation happens here (for the ``crmsim batch`` CLI) and, for the workflow,
also against ``workflow/schemas/config.schema.yaml``; both name the bad key.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import yaml

from .errors import ConfigError

_TOP_KEYS = {"seed", "rate_hz", "earth", "spin", "imu_models", "studies", "divergence_bound_m", "error_rate_hz",
             "timeseries_rate_hz", "chunk", "report"}
_STUDY_KEYS = {"trajectories", "duration_s", "imu_models", "draws", "schemes", "timeseries", "description",
               "rate_hz", "earth", "spin", "budget"}
_SCHEME_KEYS = {"scheme", "omega_r1_dps", "k", "pairs_dps", "omega_r2_dps", "reverse_every", "reverse_platforms",
                "accel_dps2", "custom", "motor", "encoder", "label"}
#: keys of a scheme entry passed on to crmsim.platform.make_scheme (beyond the rates)
SCHEME_OPTION_KEYS = ("reverse_every", "reverse_platforms", "accel_dps2", "custom", "motor", "encoder")
SCHEME_KINDS = ("sins", "srm", "crm", "srm_reversing", "crm_reversing", "custom")


def parse_k(value, field="k") -> float:
    """K as a number or a 'p/q' string."""
    if isinstance(value, bool):
        raise ConfigError(field, value, "a number or a fraction string 'p/q'")
    if isinstance(value, (int, float)):
        v = float(value)
    else:
        try:
            v = float(Fraction(str(value).strip()))
        except (ValueError, ZeroDivisionError):
            raise ConfigError(field, value, "a number or a fraction string 'p/q'") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise ConfigError(field, value, "a finite number")
    return v


def load_config(path) -> dict:
    with open(path) as fh:
        try:
            raw = yaml.safe_load(fh)
        except yaml.YAMLError as exc:
            raise ConfigError("config", str(path), f"valid YAML ({exc.__class__.__name__})") from None
    return validate_config(raw)


def _as_list(field, v):
    if isinstance(v, (list, tuple)):
        if not v:
            raise ConfigError(field, v, "a non-empty list")
        return list(v)
    return [v]


def validate_config(raw) -> dict:
    """Check keys and value types; return the config with defaults filled in."""
    if not isinstance(raw, dict):
        raise ConfigError("config", raw, "a mapping")
    bad = set(raw) - _TOP_KEYS
    if bad:
        k = sorted(bad)[0]
        raise ConfigError(k, raw[k], "one of the keys " + ", ".join(sorted(_TOP_KEYS)))
    cfg = dict(raw)
    cfg.setdefault("seed", 0)
    cfg.setdefault("rate_hz", 1000.0)
    cfg.setdefault("earth", "full")
    cfg.setdefault("spin", "decoupled")
    cfg.setdefault("divergence_bound_m", 1.0e6)
    cfg.setdefault("error_rate_hz", 100.0)
    cfg.setdefault("imu_models", {"ideal": {"spec": "ideal"}})
    if not isinstance(cfg["seed"], int) or cfg["seed"] < 0:
        raise ConfigError("seed", cfg["seed"], "an integer >= 0")
    if cfg["earth"] not in ("full", "simplified"):
        raise ConfigError("earth", cfg["earth"], "full | simplified")
    if cfg["spin"] not in ("decoupled", "strapped"):
        raise ConfigError("spin", cfg["spin"], "decoupled | strapped")
    models = cfg["imu_models"]
    if not isinstance(models, dict) or not models:
        raise ConfigError("imu_models", models, "a non-empty mapping name -> {spec, distribution}")
    for name, m in models.items():
        if not isinstance(m, dict) or "spec" not in m or set(m) - {"spec", "distribution", "terms"}:
            raise ConfigError(f"imu_models.{name}", m, "{spec: NAME|PATH, distribution: fixed|normal, terms: [...]}")
        if m.get("distribution", "fixed") not in ("fixed", "normal"):
            raise ConfigError(f"imu_models.{name}.distribution", m.get("distribution"), "fixed | normal")
    studies = cfg.get("studies")
    if not isinstance(studies, dict) or not studies:
        raise ConfigError("studies", studies, "a non-empty mapping name -> study")
    for sname, st in studies.items():
        where = f"studies.{sname}"
        if not isinstance(st, dict):
            raise ConfigError(where, st, "a mapping")
        bad = set(st) - _STUDY_KEYS
        if bad:
            k = sorted(bad)[0]
            raise ConfigError(f"{where}.{k}", st[k], "one of the keys " + ", ".join(sorted(_STUDY_KEYS)))
        for key in ("trajectories", "schemes"):
            if key not in st:
                raise ConfigError(f"{where}.{key}", None, "required")
            _as_list(f"{where}.{key}", st[key])
        d = st.get("draws", 1)
        if not isinstance(d, int) or isinstance(d, bool) or d < 1:
            raise ConfigError(f"{where}.draws", d, "an integer >= 1")
        for m in _as_list(f"{where}.imu_models", st.get("imu_models", list(models)[:1])):
            if m not in models:
                raise ConfigError(f"{where}.imu_models", m, "one of " + ", ".join(models))
        for i, sc in enumerate(_as_list(f"{where}.schemes", st["schemes"])):
            sw = f"{where}.schemes[{i}]"
            if not isinstance(sc, dict) or "scheme" not in sc:
                raise ConfigError(sw, sc, "{scheme: sins|srm|crm, omega_r1_dps: [...], k: [...] | pairs_dps: [[w1, w2], ...]}")
            bad = set(sc) - _SCHEME_KEYS
            if bad:
                k = sorted(bad)[0]
                raise ConfigError(f"{sw}.{k}", sc[k], "one of the keys " + ", ".join(sorted(_SCHEME_KEYS)))
            if sc["scheme"] not in SCHEME_KINDS:
                raise ConfigError(f"{sw}.scheme", sc["scheme"], " | ".join(SCHEME_KINDS))
            if sc["scheme"] in ("crm", "crm_reversing") and "pairs_dps" not in sc:
                if "k" not in sc and "omega_r2_dps" not in sc:
                    raise ConfigError(f"{sw}.k", None, "a non-empty list of K (or pairs_dps / omega_r2_dps)")
                if "k" in sc:
                    for k in _as_list(f"{sw}.k", sc["k"]):
                        parse_k(k, f"{sw}.k")
    return cfg


def config_digest(cfg: dict) -> str:
    """Stable digest of a (validated) config: provenance column of every result row."""
    blob = json.dumps(cfg, sort_keys=True, default=str).encode()
    return hashlib.blake2b(blob, digest_size=8).hexdigest()
