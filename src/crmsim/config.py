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
        arms: [constants, noise]         # optional: also run bias_only_constants and bias_only_noise

Arms (:func:`expand_arms`): a study with ``arms`` also runs, for each IMU model
M it lists, the derived models ``M_constants`` (M's spec with terms
bias, scale_factor, installation: every constant of the draw, white noise and
bias instability off) and ``M_noise`` (terms [noise]: the noise alone), on the
same draws.  :func:`validate_config` registers them in ``imu_models`` and
appends them to the study's ``imu_models``, so the plan, the batch and the
workflow treat them as ordinary models; :func:`study_arms` tells which run of
a study belongs to which base model and arm.

Validation (:func:`validate_config`) is the same for ``crmsim batch`` and the
Snakemake workflow: the JSON schema ``crmsim/data/config.schema.yaml`` (which
also fills in defaults), then the cross-references no schema can express.
The physical limits (durations, update angles, memory, total work) are checked
against the expanded plan by :mod:`crmsim.preflight`, also before any job.
Every failure is one :class:`~crmsim.errors.ConfigError` naming the key path.

A study with ``sequential: {block: 25, max_draws: 1000}`` draws in rounds of
``block`` draws, each round only for the groups still undecided
(:mod:`crmsim.sequential`); its ``draws`` is the budget ``max_draws``
(:func:`_check_sequential`).
"""
from __future__ import annotations

import copy
import hashlib
import json
from fractions import Fraction
from functools import lru_cache
from pathlib import Path

from .errors import ConfigError, short_repr
from .fileio import load_yaml_mapping, parse_yaml

SCHEMA_PATH = Path(__file__).parent / "data" / "config.schema.yaml"
#: keys of a scheme entry passed on to crmsim.platform.make_scheme (beyond the rates)
SCHEME_OPTION_KEYS = ("reverse_every", "reverse_platforms", "accel_dps2", "custom", "motor", "encoder")


@lru_cache(maxsize=1)
def config_schema() -> dict:
    """The study-config JSON schema (package data)."""
    return parse_yaml(SCHEMA_PATH.read_text(encoding="utf-8"), "schema", SCHEMA_PATH)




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
    """Read a study config file strictly (crmsim.fileio) and validate it."""
    return validate_config(load_yaml_mapping(path, "config"))


def _as_list(field, v):
    if isinstance(v, (list, tuple)):
        if not v:
            raise ConfigError(field, v, "a non-empty list")
        return list(v)
    return [v]


# --------------------------------------------------------------------------- schema

@lru_cache(maxsize=1)
def _validator():
    """A Draft 2020-12 validator of the schema that also writes each property's default into the config."""
    from jsonschema import Draft202012Validator, validators

    plain = Draft202012Validator.VALIDATORS["properties"]

    def properties_with_defaults(validator, properties, instance, schema):
        if validator.is_type(instance, "object"):
            for name, sub in properties.items():
                if isinstance(sub, dict) and "default" in sub and name not in instance:
                    instance[name] = copy.deepcopy(sub["default"])
        yield from plain(validator, properties, instance, schema)

    return validators.extend(Draft202012Validator, {"properties": properties_with_defaults})(config_schema())


def _key_path(parts) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "config"


_TYPE_WORDS = {"number": "a number", "integer": "an integer", "string": "a string", "array": "a list",
               "object": "a mapping", "boolean": "true | false", "null": "nothing"}


def _num(x) -> str:
    return "-inf" if x is None else str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else f"{x:g}"


def _range_words(schema: dict) -> str:
    lo, hi = schema.get("minimum", schema.get("exclusiveMinimum")), schema.get("maximum", schema.get("exclusiveMaximum"))
    left = "(" if "exclusiveMinimum" in schema or lo is None else "["
    right = ")" if "exclusiveMaximum" in schema or hi is None else "]"
    kind = "an integer" if schema.get("type") == "integer" else "a number"
    return f"{kind} in {left}{_num(lo)}, {'inf' if hi is None else _num(hi)}{right}"


def _expects(err) -> str:
    """What the schema wanted at the failing key, in words (never the schema itself)."""
    v, sch = err.validator, err.schema if isinstance(err.schema, dict) else {}
    if v == "type":
        types = err.validator_value if isinstance(err.validator_value, list) else [err.validator_value]
        return " or ".join(_TYPE_WORDS.get(t, t) for t in types)
    if v == "enum":
        return " | ".join(str(x) for x in err.validator_value)
    if v in ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum"):
        return _range_words(sch)
    if v == "minItems":
        return f"a list of at least {err.validator_value} item(s)"
    if v == "maxItems":
        return f"a list of at most {err.validator_value} item(s)"
    if v == "minProperties":
        return f"a mapping with at least {err.validator_value} key(s)"
    if v == "uniqueItems":
        return "a list without repeated items"
    if v == "pattern":
        return f"a string matching {err.validator_value}"
    if v == "not":
        return "a non-zero number"
    return short_repr(err.message)


def _schema_error(err) -> ConfigError:
    # an error inside one alternative of a oneOf: the alternatives' common description says more
    while err.parent is not None and err.parent.validator in ("oneOf", "anyOf"):
        err = err.parent
    path = list(err.absolute_path)
    sch = err.schema if isinstance(err.schema, dict) else {}
    if err.validator == "additionalProperties" and isinstance(err.instance, dict):
        known = sorted(sch.get("properties") or {})
        extra = sorted((k for k in err.instance if k not in known), key=str)
        key = extra[0] if extra else "?"
        return ConfigError(_key_path(path + [key]), err.instance.get(key),
                           "one of the keys " + ", ".join(known) if known else "no key here")
    if err.validator == "required":
        missing = [k for k in err.validator_value if k not in err.instance]
        return ConfigError(_key_path(path + missing[:1]), None, "required")
    if "propertyNames" in list(err.relative_schema_path):
        return ConfigError(_key_path(path), err.instance, "names of letters, digits and underscores only")
    if err.validator in ("oneOf", "anyOf"):
        return ConfigError(_key_path(path), err.instance, sch.get("description") or short_repr(err.message))
    return ConfigError(_key_path(path), err.instance, _expects(err))


def check_schema(cfg: dict) -> dict:
    """Validate against the schema, filling defaults in place; the first error as a ConfigError."""
    from jsonschema.exceptions import best_match

    err = best_match(_validator().iter_errors(cfg))
    if err is not None:
        raise _schema_error(err)
    return cfg


# --------------------------------------------------------------------------- semantics

def validate_config(raw) -> dict:
    """Check keys, value types and cross-references; return a copy of the config with defaults filled in."""
    if not isinstance(raw, dict):
        raise ConfigError("config", raw, "a mapping of keys to values")
    cfg = check_schema(copy.deepcopy(raw))
    if "design" in cfg:
        from .candidates import expand_design

        expand_design(cfg)                # the design block becomes a sequential study (crmsim.candidates)
        cfg = check_schema(cfg)
    models = cfg["imu_models"]
    declared = set(models)              # the models the user defined (before any arm is derived)
    rate_top = float(cfg["rate_hz"])
    for key in ("error_rate_hz", "timeseries_rate_hz"):
        _check_sub_rate(key, cfg[key], rate_top)
    for sname, st in cfg["studies"].items():
        where = f"studies.{sname}"
        trajectories = list(st["trajectories"])
        rate = float(st.get("rate_hz", rate_top))
        for key in ("error_rate_hz", "timeseries_rate_hz"):
            _check_sub_rate(f"{where}.rate_hz", cfg[key], rate, key)
        if st.get("sequential"):
            _check_sequential(cfg, sname, st, (raw.get("studies") or {}).get(sname))
        for m in st.get("imu_models", list(models)[:1]):
            if m not in declared:
                raise ConfigError(f"{where}.imu_models", m, "one of " + ", ".join(n for n in models if n in declared))
        if st.get("arms"):
            expand_arms(cfg, sname)
        for traj in (st.get("duration_s") or {}):
            if traj not in trajectories:
                raise ConfigError(f"{where}.duration_s.{traj}", st["duration_s"][traj],
                                  "a duration for one of this study's trajectories: " + ", ".join(trajectories))
        ts = st.get("timeseries") or {}
        if ts.get("draws", 0) > st["draws"]:
            raise ConfigError(f"{where}.timeseries.draws", ts["draws"], f"an integer in [0, {st['draws']}] "
                              f"(at most the study's draws)")
        for traj in ts.get("trajectories", []):
            if traj not in trajectories:
                raise ConfigError(f"{where}.timeseries.trajectories", traj, "one of " + ", ".join(trajectories))
        budget = st.get("budget")
        if budget:
            for role, name in [("total", budget["total"])] + [(f"terms.{t}", n) for t, n in budget["terms"].items()]:
                if name not in st.get("imu_models", list(models)[:1]):
                    raise ConfigError(f"{where}.budget.{role}", name, "one of this study's imu_models")
        for i, sc in enumerate(st["schemes"]):
            sw = f"{where}.schemes[{i}]"
            if sc["scheme"] in ("crm", "crm_reversing") and "pairs_dps" not in sc:
                if "k" not in sc and "omega_r2_dps" not in sc:
                    raise ConfigError(f"{sw}.k", None, "a non-empty list of K (or pairs_dps / omega_r2_dps)")
                for j, k in enumerate(sc.get("k", [])):
                    parse_k(k, f"{sw}.k[{j}]")
            if sc["scheme"] not in ("sins", "custom") and "pairs_dps" not in sc and "omega_r1_dps" not in sc:
                raise ConfigError(f"{sw}.omega_r1_dps", None, "a non-empty list of rates in deg/s (or pairs_dps)")
    return cfg


# --------------------------------------------------------------------------- arms

#: error terms each arm keeps (crmsim.imu.ImuSpec.only); "total" is the model itself
ARM_TERMS = {"constants": ["bias", "scale_factor", "installation"], "noise": ["noise"]}
ARMS = ("total",) + tuple(ARM_TERMS)


def arm_model_name(base: str, arm: str) -> str:
    """Name of the derived model of ``arm`` of the IMU model ``base`` (e.g. table1_constants)."""
    return f"{base}_{arm}"


def arm_model(base_model: dict, arm: str) -> dict:
    """The derived IMU model of one arm: the base's spec and distribution, only the arm's terms."""
    return {"spec": base_model["spec"], "distribution": base_model.get("distribution", "fixed"),
            "terms": list(ARM_TERMS[arm])}


def _derived_of(name: str, listed, models: dict, arms) -> tuple[str, str] | None:
    """(base, arm) if ``name`` is the derived arm model of another listed model, else None."""
    for arm in arms:
        suffix = "_" + arm
        if name.endswith(suffix):
            base = name[: -len(suffix)]
            if base in listed and base in models and models.get(name) == arm_model(models[base], arm):
                return base, arm
    return None


def study_arms(cfg: dict, study: str) -> dict[str, tuple[str, str]]:
    """{imu model of the study: (base model, arm)} for a validated config; arm is total|constants|noise.

    A study without ``arms`` runs every model as its own ``total`` arm.
    """
    st = cfg["studies"][study]
    listed = list(st.get("imu_models", list(cfg["imu_models"])[:1]))
    arms = list(st.get("arms") or [])
    out = {}
    for m in listed:
        out[m] = _derived_of(m, listed, cfg["imu_models"], arms) or (m, "total")
    return out


def expand_arms(cfg: dict, study: str) -> None:
    """Register the derived arm models of one study in ``cfg["imu_models"]`` and append them to the
    study's ``imu_models`` (in place; a second call changes nothing).

    Refused, naming the key: an arm of a model that already has ``terms`` (arms split a full model),
    and a derived name that the config already uses for a different model.
    """
    st = cfg["studies"][study]
    where = f"studies.{study}"
    models = cfg["imu_models"]
    arms = list(st["arms"])
    listed = list(st.get("imu_models", list(models)[:1]))
    bases = [m for m in listed if _derived_of(m, listed, models, arms) is None]
    for b in bases:
        if models[b].get("terms"):
            raise ConfigError(f"{where}.arms", arms, f"arms only of IMU models without terms; "
                              f"imu_models.{b} has terms {models[b]['terms']} (list it in a study without arms)")
    for b in bases:
        for arm in arms:
            name = arm_model_name(b, arm)
            want = arm_model(models[b], arm)
            if name in models and models[name] != want:
                raise ConfigError(f"imu_models.{name}", models[name],
                                  f"another name: {where}.arms derives the model {name} "
                                  f"({arm} arm of {b}, terms {want['terms']})")
            models[name] = want
            if name not in listed:
                listed.append(name)
    st["imu_models"] = listed


def _check_sub_rate(field, value, rate_hz, name=None):
    """error_rate_hz and timeseries_rate_hz are at most half the IMU rate (one value per navigation update)."""
    if float(value) > rate_hz / 2:
        if name is None:
            raise ConfigError(field, value, f"(0, {rate_hz / 2:g}] Hz (at most half of rate_hz = {rate_hz:g})")
        raise ConfigError(field, rate_hz, f">= {2 * float(value):g} Hz (twice {name} = {value:g})")


# --------------------------------------------------------------------------- sequential studies

#: Rates (deg/s) from which the rate claim ("above 20 deg/s the rate hardly matters") is judged: the verdicts
#: read it, and so do a sequential study's round plans (which rates of an open rate group run again).
MIN_RATE_DPS = 20.0

#: Most rounds of a sequential study: each round is one checkpoint of the workflow (and one more look at the
#: DAG), so a budget of many tiny blocks is refused rather than left to crawl.
MAX_SEQUENTIAL_ROUNDS = 1000
#: First stage of the KN procedure when ``verdicts.n0`` is absent: crmsim.verdicts.DEFAULT_N0, repeated here
#: because the statistics sit a layer above the config (tests/test_sequential.py checks they agree).
DEFAULT_KN_N0 = 10


def round_bounds(block: int, max_draws: int, growth: float = 1.0) -> tuple[int, ...]:
    """Draw counts at the end of each round of a sequential study: round r holds round(block growth^r)
    draws (growth 1: every ``block`` draws), the last round ends at ``max_draws``.  The one home of the
    round boundaries: the plan's round chunks, the rounds' decisions and the verdicts' looks read them."""
    out, hi, r = [], 0, 0
    while hi < int(max_draws):
        hi = min(hi + max(1, int(round(int(block) * float(growth) ** r))), int(max_draws))
        out.append(hi)
        r += 1
        if r > MAX_SEQUENTIAL_ROUNDS:
            break
    return tuple(out)


def _check_sequential(cfg: dict, sname: str, st: dict, raw_st) -> None:
    """A study's ``sequential`` block against the rest of the config; sets the study's ``draws`` to the budget.

    ``draws`` of a sequential study is its budget ``max_draws`` (every count of runs, the time-series
    check and the verdicts' budget then read it as they read a fixed study's): leave it out, or give
    the same number.  The first round must hold the KN first stage (``verdicts.n0`` draws).
    """
    seq = st["sequential"]
    # a design study's rounds come from the config's design block: name its keys (no KN stage there)
    where = "design" if "design" in st else f"studies.{sname}.sequential"
    block, most = int(seq["block"]), int(seq["max_draws"])
    if most < block:
        raise ConfigError(f"{where}.max_draws", seq["max_draws"], f"an integer >= block = {block}")
    n0 = int((cfg.get("verdicts") or {}).get("n0", DEFAULT_KN_N0))
    if block < n0 and "design" not in st:
        raise ConfigError(f"{where}.block", seq["block"], f"an integer >= verdicts.n0 = {n0} (the first round "
                          "holds the first stage of the KN procedure)")
    rounds = len(round_bounds(block, most, float(seq.get("growth", 1.0))))
    if rounds > MAX_SEQUENTIAL_ROUNDS:
        raise ConfigError(f"{where}.block", seq["block"], f"an integer >= {-(-most // MAX_SEQUENTIAL_ROUNDS)} "
                          f"(max_draws / block = {rounds} rounds; at most {MAX_SEQUENTIAL_ROUNDS})")
    if isinstance(raw_st, dict) and "draws" in raw_st and raw_st["draws"] != most:
        raise ConfigError(f"studies.{sname}.draws", raw_st["draws"], f"left out in a sequential study (its draws "
                          f"are sequential.max_draws = {most}), or equal to it")
    st["draws"] = most


def config_digest(cfg: dict) -> str:
    """Stable digest of a (validated) config: provenance column of every result row."""
    blob = json.dumps(cfg, sort_keys=True, default=str).encode()
    return hashlib.blake2b(blob, digest_size=8).hexdigest()
