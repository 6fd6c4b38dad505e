"""The entry points for notebooks and scripts: ``crmsim.simulate`` and ``crmsim.load``.

    import crmsim
    r = crmsim.simulate("ballistic", scheme="crm", omega_r1=60, k=2, imu="paper_table1")
    r.stats["ph_final_m"], r.timeseries.head()
    runs = crmsim.load("results/k_sweep")            # every run of a study, one row each

Units as on the command line: rates in deg/s, K dimensionless, the IMU rate in Hz,
durations in s; statistics are named ``<quantity>_<final|maxabs|rms>_<unit>``
(docs/data.md).  Bad values raise :class:`crmsim.errors.ConfigError` naming the
argument and its allowed range, with the same checks as ``crmsim simulate``.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from .errors import ConfigError, InputPathError, check_int

#: Seeds and draw ids are 63-bit non-negative integers (numpy's SeedSequence takes no negative entropy).
MAX_SEED = 2**63 - 1


@dataclass
class PreparedRun:
    """A run's checked inputs: trajectory, scheme, IMU spec, rate (Hz) and its sample count."""

    trajectory: object
    scheme: object
    spec: object
    rate_hz: float
    duration: float | None
    samples: int


def prepare_run(trajectory, scheme: str, *, omega_r1=None, k=None, omega_r2=None, imu="ideal", draw: int = 0,
                seed: int = 0, rate_hz: float = 1000.0, duration=None, earth: str = "full",
                spin: str = "decoupled", reverse_every: int = 0, reverse_platforms=None, accel_dps2: float = 0.0,
                encoder_bits: int = 0, encoder_noise_arcsec: float = 0.0,
                bytes_per_sample: float | None = None) -> PreparedRun:
    """Every check of a single run before any work (the CLI's and :func:`simulate`'s one home for them)."""
    from . import imu as imu_mod
    from . import platform, run
    from . import trajectory as traj_mod

    check_int("draw", draw, 0, MAX_SEED)
    check_int("seed", seed, 0, MAX_SEED)
    check_int("encoder_bits", encoder_bits, 0, 32)
    check_int("reverse_every", reverse_every, 0, 10**6)
    tr = traj_mod.load_trajectory(trajectory)
    enc = {"bits": encoder_bits, "noise_arcsec": encoder_noise_arcsec}
    sch = platform.make_scheme(scheme, omega_r1, k, omega_r2, spin, reverse_every=reverse_every,
                               reverse_platforms=reverse_platforms, accel_dps2=accel_dps2,
                               encoder={"A": enc, "B": enc})
    spec = imu_mod.load_imu_spec(imu)
    rate = run.check_rate(rate_hz)
    try:
        n = run.sample_count(tr, rate, duration, earth)
        run.check_memory(n, run.RUN_BYTES_PER_SAMPLE if bytes_per_sample is None else bytes_per_sample)
    except ConfigError as exc:
        if exc.field == "rate x duration":
            raise ConfigError("rate x duration", exc.value, exc.allowed) from None
        raise
    return PreparedRun(tr, sch, spec, rate, duration, n)


@dataclass
class Simulation:
    """One simulated run: its statistics (a Series, SI apart from *_deg) and its error time series.

    ``timeseries``: t (s), phi_E/N/U (rad), dv_E/N/U (m/s), dp_E/N/U (m), d_pitch/roll/yaw (deg),
    and the norms, at ``timeseries_rate_hz``; None when not asked for.
    """

    stats: pd.Series
    timeseries: pd.DataFrame | None
    status: str
    samples: int
    duration_s: float
    flight_time_s: float | None
    label: str

    def __repr__(self) -> str:
        ph = self.stats.get("ph_final_m", float("nan"))
        return (f"Simulation({self.label}: {self.samples} samples, {self.duration_s:.3f} s, status {self.status}, "
                f"final horizontal position error {ph:.4g} m)")


def simulate(trajectory, scheme: str = "crm", *, omega_r1=None, k=None, omega_r2=None, imu="ideal", draw: int = 0,
             seed: int = 0, rate_hz: float = 1000.0, duration=None, earth: str = "full", spin: str = "decoupled",
             timeseries_rate_hz: float | None = 10.0, reverse_every: int = 0, reverse_platforms=None,
             accel_dps2: float = 0.0, encoder_bits: int = 0, encoder_noise_arcsec: float = 0.0) -> Simulation:
    """Simulate one run (as ``crmsim simulate``) and return its statistics and time series as pandas objects.

    trajectory: a built-in name (stationary, yaw_manoeuvre, accel_decel, ballistic) or a YAML path;
    scheme: sins | srm | crm | srm_reversing | crm_reversing; omega_r1 / omega_r2 in deg/s, or k;
    imu: 'ideal', a built-in spec (paper_table1, bias_only) or a YAML path; draw, seed: which IMU
    realisation; timeseries_rate_hz: None for no time series.
    """
    from . import run

    p = prepare_run(trajectory, scheme, omega_r1=omega_r1, k=k, omega_r2=omega_r2, imu=imu, draw=draw, seed=seed,
                    rate_hz=rate_hz, duration=duration, earth=earth, spin=spin, reverse_every=reverse_every,
                    reverse_platforms=reverse_platforms, accel_dps2=accel_dps2, encoder_bits=encoder_bits,
                    encoder_noise_arcsec=encoder_noise_arcsec)
    res = run.simulate(p.trajectory, p.scheme, p.spec, draw, seed, p.rate_hz, p.duration, earth, timeseries_rate_hz)
    return Simulation(stats=pd.Series(res.stats, dtype=float), timeseries=res.timeseries, status=res.status,
                      samples=res.samples, duration_s=res.duration, flight_time_s=res.truth.flight_time,
                      label=f"{p.trajectory.name}, {p.scheme.label}, imu {p.spec.name}, draw {draw}")


def load(path) -> pd.DataFrame:
    """Every run of a study as one DataFrame: a study folder (``results/<study>``), its ``runs.parquet``,
    or its ``runs/`` chunk folder (while a study is still running)."""
    from . import results

    p = Path(path)
    for cand in (p / "runs.parquet", p / "runs", p):
        if cand.is_file() and cand.suffix == ".parquet" or cand.is_dir() and cand.name == "runs":
            return results.load(cand)
    raise InputPathError("study", path, "holds no runs.parquet and no runs/ folder (a study folder of "
                         "`crmsim batch` or the workflow, e.g. results/k_sweep)")


def design(imu, trajectories, max_rate_dps: float, max_accel_dps2: float, *, out="design", rate_hz: float = 1000.0,
           seed: int = 0, threads: int | None = None, **options) -> pd.DataFrame:
    """Choose the rotation scheme for an IMU, flights and motor limits (as ``crmsim design``); return the ranking.

    imu: a built-in spec or a YAML path; trajectories: one name or a list; max_rate_dps (deg/s) and
    max_accel_dps2 (deg/s^2): the motors.  Further keywords are the keys of a config's ``design`` block
    (docs/design.md): measure, objective, delta, alpha, budget_runs, block, growth, max_draws, rates_dps,
    k, dwell, encoder_bits, distribution, duration_s ({trajectory: s}), theory_keep, max_candidates.
    Every file of the design is written to ``out``; an interrupted design continues from its chunk files.
    Progress goes to stderr.
    Returns the ranked candidates (crmsim.design_selection.ranking): survivors first, then by the mean objective.
    """
    from .design_cli import design_config, run_design

    trajs = [trajectories] if isinstance(trajectories, (str, Path)) else [str(t) for t in trajectories]
    raw = design_config({"imu": str(imu), "trajectories": trajs, "max_rate_dps": max_rate_dps,
                         "max_accel_dps2": max_accel_dps2, **options}, rate_hz=rate_hz, seed=seed)
    return run_design(raw, out, threads)
