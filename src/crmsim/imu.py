"""IMU error specifications and per-draw realisations.

An IMU spec (YAML, see ``config/imu/*.yaml``) lists per-axis errors of the
gyro and accelerometer triads in the IMU frame S2, in datasheet units.  It is
converted to SI exactly once, here, into :class:`ImuSpec`.

Sensor model (per triad, S2 axes)::

    reading = (I + diag(scale_factor) + N) @ true + bias(t) + white noise

with ``N`` the paper's Eq. 16 skew installation matrix
``[[0, Gz, -Gy], [-Gz, 0, Gx], [Gy, -Gx, 0]]`` (applied linearly, as the
paper does) unless a general ``nonorthogonality`` 3x3 replaces it.  ``bias(t)``
is the constant bias plus an optional first-order Gauss-Markov bias
instability.

Draws: ``distribution: fixed`` uses the values as they are; ``normal`` draws
every constant per axis as N(0, value^2).  A draw is fixed by
(study seed, draw id) through ``numpy.random.SeedSequence``; it does not depend
on the scheme, the trajectory or the rotation rate, so comparisons across K are
paired (common random numbers).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import units
from .errors import ConfigError, check_range
from .fileio import load_yaml_mapping

#: Allowed keys of an IMU YAML file, per section, with (converter, max |value|, unit text).
_GYRO_KEYS = {
    "bias_dph": (units.dph, 36000.0, "deg/h"),
    "scale_factor_ppm": (units.ppm, 1e5, "ppm"),
    "installation_arcmin": (units.arcmin, 600.0, "arcmin"),
    "nonorthogonality_mrad": (units.mrad, 100.0, "mrad"),
    "arw_dpsh": (units.dpsh, 100.0, "deg/sqrt(h)"),
    "bias_instability_dph": (units.dph, 36000.0, "deg/h"),
    "bias_corr_time_s": (float, 1e6, "s"),
}
_ACCEL_KEYS = {
    "bias_mg": (units.mg, 1000.0, "mg"),
    "scale_factor_ppm": (units.ppm, 1e5, "ppm"),
    "installation_arcmin": (units.arcmin, 600.0, "arcmin"),
    "nonorthogonality_mrad": (units.mrad, 100.0, "mrad"),
    "vrw_ug_rthz": (units.ug_rthz, 1e5, "ug/sqrt(Hz)"),
    "bias_instability_ug": (units.ug, 1e6, "ug"),
    "bias_corr_time_s": (float, 1e6, "s"),
}
_TOP_KEYS = {"name", "distribution", "gyro", "accel", "description"}
DISTRIBUTIONS = ("fixed", "normal")

#: Names of the per-draw constant error columns, in the order of ``ImuDraw.as_vector``.
AXES = ("x", "y", "z")


def skew_installation(G) -> np.ndarray:
    """Paper Eq. 16: N = [[0, Gz, -Gy], [-Gz, 0, Gx], [Gy, -Gx, 0]] = -[G x] (rad)."""
    gx, gy, gz = G
    return np.array([[0.0, gz, -gy], [-gz, 0.0, gx], [gy, -gx, 0.0]])


def sensor_matrix(scale_factor, misalignment) -> np.ndarray:
    """M = I + diag(scale factor) + N (dimensionless, S2 axes) of one draw (shapes (3,) and (3, 3)) or of
    many at once (shapes (D, 3) and (D, 3, 3)): the same sums in the same order either way, so a stacked
    matrix equals the single draw's to the bit (studies stack thousands of draws per setting)."""
    sf = np.asarray(scale_factor, dtype=float)
    diagonal = np.zeros(sf.shape + (3,))
    axis = np.arange(3)
    diagonal[..., axis, axis] = sf
    return (np.eye(3) + diagonal) + misalignment


@dataclass(frozen=True)
class TriadSpec:
    """Errors of one sensor triad, SI units, S2 axes.

    bias: rad/s (gyro) or m/s^2 (accel); scale_factor: dimensionless;
    installation: skew angles G (rad); nonorthogonality: 3x3 (dimensionless) or
    None; white: gyro ARW rad/sqrt(s) or accel VRW m/s/sqrt(s);
    bias_instability: Gauss-Markov sigma (rad/s or m/s^2); bias_corr_time: s.
    """

    bias: np.ndarray = field(default_factory=lambda: np.zeros(3))
    scale_factor: np.ndarray = field(default_factory=lambda: np.zeros(3))
    installation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    nonorthogonality: np.ndarray | None = None
    white: float = 0.0
    bias_instability: float = 0.0
    bias_corr_time: float = 100.0

    def misalignment_matrix(self) -> np.ndarray:
        """The 3x3 N (skew from installation, or the general matrix)."""
        if self.nonorthogonality is not None:
            return np.array(self.nonorthogonality, dtype=float)
        return skew_installation(self.installation)


@dataclass(frozen=True)
class ImuSpec:
    """A complete IMU error specification (SI)."""

    name: str = "ideal"
    distribution: str = "fixed"
    gyro: TriadSpec = field(default_factory=TriadSpec)
    accel: TriadSpec = field(default_factory=TriadSpec)

    @property
    def is_ideal(self) -> bool:
        return all(
            not np.any(t.bias) and not np.any(t.scale_factor) and not np.any(t.installation)
            and (t.nonorthogonality is None or not np.any(t.nonorthogonality))
            and t.white == 0.0 and t.bias_instability == 0.0
            for t in (self.gyro, self.accel)
        )

    @property
    def has_noise(self) -> bool:
        return any(t.white > 0 or t.bias_instability > 0 for t in (self.gyro, self.accel))

    def only(self, *terms: str) -> "ImuSpec":
        """A copy keeping only the named terms (bias, scale_factor, installation, noise).

        Used for one-term-at-a-time error budgets and for the closed-form tests.
        """
        allowed = {"bias", "scale_factor", "installation", "noise"}
        bad = set(terms) - allowed
        if bad:
            raise ConfigError("terms", sorted(bad), f"subset of {sorted(allowed)}")

        def keep(t: TriadSpec) -> TriadSpec:
            return TriadSpec(
                bias=t.bias if "bias" in terms else np.zeros(3),
                scale_factor=t.scale_factor if "scale_factor" in terms else np.zeros(3),
                installation=t.installation if "installation" in terms else np.zeros(3),
                nonorthogonality=t.nonorthogonality if "installation" in terms else None,
                white=t.white if "noise" in terms else 0.0,
                bias_instability=t.bias_instability if "noise" in terms else 0.0,
                bias_corr_time=t.bias_corr_time,
            )

        return replace(self, gyro=keep(self.gyro), accel=keep(self.accel))


IDEAL = ImuSpec()


def _vector(field_name: str, value, conv, vmax, unit) -> np.ndarray:
    if np.isscalar(value):
        value = [value] * 3
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ConfigError(field_name, value, f"a number or a list of 3 numbers, each in [-{vmax}, {vmax}] {unit}")
    out = [check_range(f"{field_name}[{i}]", v, -vmax, vmax, unit=unit) for i, v in enumerate(value)]
    return np.array([conv(v) for v in out], dtype=float)


def _matrix(field_name: str, value, conv, vmax, unit) -> np.ndarray:
    if not isinstance(value, (list, tuple)) or len(value) != 3 or any(
        not isinstance(r, (list, tuple)) or len(r) != 3 for r in value
    ):
        raise ConfigError(field_name, value, f"a 3x3 list of lists, each entry in [-{vmax}, {vmax}] {unit}")
    return np.array(
        [[conv(check_range(f"{field_name}[{i}][{j}]", v, -vmax, vmax, unit=unit)) for j, v in enumerate(r)]
         for i, r in enumerate(value)],
        dtype=float,
    )


def _triad(section: str, raw, keys) -> TriadSpec:
    if raw is None:
        return TriadSpec()
    if not isinstance(raw, dict):
        raise ConfigError(section, raw, f"a mapping with keys {sorted(keys)}")
    unknown = set(raw) - set(keys)
    if unknown:
        raise ConfigError(f"{section}.{sorted(unknown)[0]}", raw[sorted(unknown)[0]],
                          f"one of the keys {sorted(keys)}")
    kw = {}
    for key, value in raw.items():
        conv, vmax, unit = keys[key]
        name = f"{section}.{key}"
        if key in ("bias_dph", "bias_mg"):
            kw["bias"] = _vector(name, value, conv, vmax, unit)
        elif key == "scale_factor_ppm":
            kw["scale_factor"] = _vector(name, value, conv, vmax, unit)
        elif key == "installation_arcmin":
            kw["installation"] = _vector(name, value, conv, vmax, unit)
        elif key == "nonorthogonality_mrad":
            kw["nonorthogonality"] = _matrix(name, value, conv, vmax, unit)
        elif key in ("arw_dpsh", "vrw_ug_rthz"):
            kw["white"] = conv(check_range(name, value, 0.0, vmax, unit=unit))
        elif key in ("bias_instability_dph", "bias_instability_ug"):
            kw["bias_instability"] = conv(check_range(name, value, 0.0, vmax, unit=unit))
        elif key == "bias_corr_time_s":
            kw["bias_corr_time"] = check_range(name, value, 0.0, vmax, lo_open=True, unit=unit)
    return TriadSpec(**kw)


def parse_imu_spec(raw: dict, name: str = "custom") -> ImuSpec:
    """Build an ImuSpec from a YAML mapping (datasheet units); raise ConfigError on bad input."""
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError("imu", raw, "a mapping with keys " + ", ".join(sorted(_TOP_KEYS)))
    unknown = set(raw) - _TOP_KEYS
    if unknown:
        k = sorted(unknown)[0]
        raise ConfigError(f"imu.{k}", raw[k], "one of the keys " + ", ".join(sorted(_TOP_KEYS)))
    dist = raw.get("distribution", "fixed")
    if dist not in DISTRIBUTIONS:
        raise ConfigError("imu.distribution", dist, " | ".join(DISTRIBUTIONS))
    return ImuSpec(
        name=str(raw.get("name", name)),
        distribution=dist,
        gyro=_triad("gyro", raw.get("gyro"), _GYRO_KEYS),
        accel=_triad("accel", raw.get("accel"), _ACCEL_KEYS),
    )


def builtin_imu_dir() -> Path:
    return Path(__file__).parent / "data" / "imu"


def load_imu_spec(name_or_path) -> ImuSpec:
    """Load 'ideal', a built-in spec name (e.g. 'paper_table1') or a YAML file path."""
    if isinstance(name_or_path, ImuSpec):
        return name_or_path
    s = str(name_or_path)
    if s == "ideal":
        return IDEAL
    p = Path(s)
    if not (p.exists() or p.is_symlink()):
        cand = builtin_imu_dir() / f"{s}.yaml"
        if cand.exists():
            p = cand
        else:
            names = sorted(q.stem for q in builtin_imu_dir().glob("*.yaml"))
            raise ConfigError("imu", s, "'ideal', an existing YAML file, or one of " + ", ".join(names))
    return parse_imu_spec(load_yaml_mapping(p, "imu", allow_empty=True), name=p.stem)


# --------------------------------------------------------------------------- draws

#: spawn-key tags so constants and noise come from independent streams of one draw
_TAG_CONSTANTS = 0
_TAG_NOISE = 1
_TAG_ENCODER = 2
_RNG_WORDS = 4       # kernels.rng.STATE_WORDS (one xoshiro256** state; not imported: no numba at import)


def draw_seed_sequence(study_seed: int, draw: int, tag: int) -> np.random.SeedSequence:
    if draw < 0:
        raise ConfigError("draw", draw, "an integer >= 0")
    return np.random.SeedSequence(int(study_seed), spawn_key=(int(draw), int(tag)))


def noise_seed(study_seed: int, draw: int) -> np.ndarray:
    """The uint64 words (rng.STATE_WORDS) seeding the kernel's per-draw noise generator."""
    return draw_seed_sequence(study_seed, draw, _TAG_NOISE).generate_state(_RNG_WORDS, np.uint64)


def encoder_noise_seed(study_seed: int, draw: int) -> np.ndarray:
    """The uint64 words (rng.STATE_WORDS) seeding the per-draw encoder-noise generator."""
    return draw_seed_sequence(study_seed, draw, _TAG_ENCODER).generate_state(_RNG_WORDS, np.uint64)


#: The one place the results' IMU columns are named: (stem, SI unit suffix, ImuDraw field, shape), in column
#: order; a column is ``<stem>_<entry>_<unit>``, the entry an axis of a vector (``gyro_bias_x_radps``) or an
#: off-diagonal (row, column) entry of a misalignment matrix N (``gyro_mis_xy_rad``), none for a scalar
#: (``gyro_arw_radrts``).  Units: radps rad/s, mps2 m/s^2, ratio dimensionless, rad radians (small angles),
#: radrts rad/sqrt(s), mpsrts m/s/sqrt(s).  The first six rows are the drawn constants (IMU_COLUMNS), the
#: last four the noise levels a run used (NOISE_COLUMNS).
COLUMN_UNITS = (
    ("gyro_bias", "radps", "gyro_bias", "vector"),
    ("gyro_sf", "ratio", "gyro_scale_factor", "vector"),
    ("accel_bias", "mps2", "accel_bias", "vector"),
    ("accel_sf", "ratio", "accel_scale_factor", "vector"),
    ("gyro_mis", "rad", "gyro_misalignment", "off_diagonal"),
    ("accel_mis", "rad", "accel_misalignment", "off_diagonal"),
    ("gyro_arw", "radrts", "gyro_white", "scalar"),
    ("accel_vrw", "mpsrts", "accel_white", "scalar"),
    ("gyro_bi_sigma", "radps", "gyro_bias_instability", "scalar"),
    ("accel_bi_sigma", "mps2", "accel_bias_instability", "scalar"),
)
_ENTRIES = {     # shape -> (name part, index into the value) of each column
    "vector": [(f"_{a}", i) for i, a in enumerate(AXES)],
    "off_diagonal": [(f"_{a}{b}", (i, j)) for i, a in enumerate(AXES) for j, b in enumerate(AXES) if i != j],
    "scalar": [("", ())],
}


def _columns(rows, units: bool = True) -> list[tuple[str, str, object]]:
    """(name, ImuDraw field, index into its value) of each column of some COLUMN_UNITS rows (``units=False``:
    the names of crmsim < 0.4, which had no unit)."""
    return [(f"{stem}{part}" + (f"_{unit}" if units else ""), attr, index)
            for stem, unit, attr, shape in rows for part, index in _ENTRIES[shape]]


#: The drawn constant errors (SI, S2 axes) and the noise levels of a run, as results columns.
IMU_COLUMNS = [name for name, _, _ in _columns(COLUMN_UNITS[:6])]
NOISE_COLUMNS = [name for name, _, _ in _columns(COLUMN_UNITS[6:])]
#: Name in a runs file of crmsim < 0.4 -> the name since 0.4.0.
UNITLESS_COLUMNS = {old: new for (old, _, _), new in zip(_columns(COLUMN_UNITS, units=False),
                                                          IMU_COLUMNS + NOISE_COLUMNS)}


@dataclass(frozen=True)
class ImuDraw:
    """One realisation of an IMU's constant errors (SI, S2 axes) plus its noise seed."""

    draw: int
    gyro_bias: np.ndarray
    gyro_scale_factor: np.ndarray
    gyro_misalignment: np.ndarray  # 3x3 N
    accel_bias: np.ndarray
    accel_scale_factor: np.ndarray
    accel_misalignment: np.ndarray  # 3x3 N
    gyro_white: float
    accel_white: float
    gyro_bias_instability: float
    accel_bias_instability: float
    gyro_bias_corr_time: float
    accel_bias_corr_time: float
    noise_seed: np.ndarray
    seed_study: int = 0

    def gyro_sensor_matrix(self) -> np.ndarray:
        """M_g = I + diag(scale factor) + N: reading = M_g @ true + bias (S2 axes).  Not the error matrix
        diag + N that crmsim.theory's SensorErrors.gyro_matrix holds: this one includes the identity."""
        return sensor_matrix(self.gyro_scale_factor, self.gyro_misalignment)

    def accel_sensor_matrix(self) -> np.ndarray:
        """M_a = I + diag(scale factor) + N: reading = M_a @ true + bias (S2 axes)."""
        return sensor_matrix(self.accel_scale_factor, self.accel_misalignment)

    def columns(self) -> dict:
        """The drawn constants, then the noise levels used, as flat SI columns for the results table, named
        by COLUMN_UNITS (IMU_COLUMNS, then NOISE_COLUMNS)."""
        return {name: float(np.asarray(getattr(self, attr))[index]) for name, attr, index in _columns(COLUMN_UNITS)}


def draw_imu(spec: ImuSpec, study_seed: int, draw: int) -> ImuDraw:
    """Realise the spec's constant errors for one draw id.

    ``fixed``: the constants are the spec's values (every draw alike apart from
    its noise).  ``normal``: each constant drawn per axis as N(0, value^2), in a
    fixed order, so a draw id gives the same constants whatever else changes.
    """
    rng = np.random.Generator(np.random.PCG64(draw_seed_sequence(study_seed, draw, _TAG_CONSTANTS)))

    def realise(t: TriadSpec):
        # Always consume the same number of variates in the same order so that
        # the constants of one term do not depend on which other terms are set.
        z = rng.standard_normal(3 + 3 + 3 + 9)
        if spec.distribution == "fixed":
            z = np.ones_like(z)
        bias = t.bias * z[0:3]
        sf = t.scale_factor * z[3:6]
        if t.nonorthogonality is not None:
            mis = np.asarray(t.nonorthogonality) * z[9:18].reshape(3, 3)
        else:
            mis = skew_installation(t.installation * z[6:9])
        return bias, sf, mis

    gb, gsf, gmis = realise(spec.gyro)
    ab, asf, amis = realise(spec.accel)
    return ImuDraw(
        draw=int(draw), gyro_bias=gb, gyro_scale_factor=gsf, gyro_misalignment=gmis,
        accel_bias=ab, accel_scale_factor=asf, accel_misalignment=amis,
        gyro_white=spec.gyro.white, accel_white=spec.accel.white,
        gyro_bias_instability=spec.gyro.bias_instability, accel_bias_instability=spec.accel.bias_instability,
        gyro_bias_corr_time=spec.gyro.bias_corr_time, accel_bias_corr_time=spec.accel.bias_corr_time,
        noise_seed=noise_seed(study_seed, draw),
        seed_study=int(study_seed),
    )


def resolve_model(model: dict) -> ImuSpec:
    """The ImuSpec of a config IMU model {spec, distribution?, terms?}."""
    spec = load_imu_spec(model["spec"])
    if "distribution" in model:
        if model["distribution"] not in DISTRIBUTIONS:
            raise ConfigError("distribution", model["distribution"], " | ".join(DISTRIBUTIONS))
        spec = replace(spec, distribution=model["distribution"])
    if model.get("terms"):
        spec = spec.only(*model["terms"])
    return spec
