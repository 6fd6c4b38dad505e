"""What the numbers came from, for the report's set-up section: the package versions, each study's
draws, runs and config digests, the diverged runs and the config settings that shape every run."""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from .roles import _is, _str_col


def package_versions(names: Sequence[str] = ("crmsim", "numpy", "numba", "scipy", "pandas", "pyarrow",
                                             "matplotlib", "seaborn", "snakemake", "jinja2", "weasyprint")) -> dict:
    """Installed versions of the packages behind the numbers (importlib.metadata; 'not installed' if absent).

    crmsim's own is ``crmsim.__version__``: an editable install's metadata keeps the version it was
    installed with.
    """
    from importlib import metadata

    from .. import __version__

    out = {}
    for n in names:
        if n == "crmsim":
            out[n] = __version__
            continue
        try:
            out[n] = metadata.version(n)
        except metadata.PackageNotFoundError:
            out[n] = "not installed"
    return out


def study_setup(runs: Mapping[str, pd.DataFrame], config: Mapping) -> list[dict]:
    """Per study: description, trajectories, IMU models, draws, run counts (total, ok, diverged), config digests."""
    out = []
    for name, r in runs.items():
        st = config.get("studies", {}).get(name, {})
        status = _str_col(r["status"])
        digests = sorted(set(_str_col(r["config_digest"]))) if "config_digest" in r.columns else []
        per_model = []
        if "config_digest" in r.columns:
            for m, g in r.groupby(_str_col(r["imu_model"]), sort=True):
                per_model.append(f"{m}: {', '.join(sorted(set(_str_col(g['config_digest']))))}")
        versions = sorted(set(_str_col(r["crmsim_version"]))) if "crmsim_version" in r.columns else []
        schemes = []
        for (sch, w1, k), g in r.groupby([_str_col(r["scheme"]), r["omega_r1_dps"].astype(float),
                                          r["K"].astype(float).fillna(np.nan)], sort=True, dropna=False):
            schemes.append((sch, w1, k))
        out.append({
            "study": name, "description": st.get("description", ""),
            "trajectories": ", ".join(sorted(set(_str_col(r["trajectory"])))),
            "imu_models": ", ".join(sorted(set(_str_col(r["imu_model"])))),
            "draws": int(r["draw"].nunique()) if len(r) else 0,
            "n_settings": len(schemes),
            "n_runs": int(len(r)), "n_ok": int((status == "ok").sum()), "n_diverged": int((status != "ok").sum()),
            "config_digests": "; ".join(per_model) if per_model else ", ".join(digests),
            "crmsim_versions": ", ".join(versions),
        })
    return out


def diverged_runs(runs: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """Diverged runs (status not 'ok') counted per study, trajectory, IMU model, scheme, omega_r1 (deg/s) and K."""
    rows = []
    for name, r in runs.items():
        bad = r.loc[~_is(r["status"], "ok")]
        if bad.empty:
            continue
        keys = pd.DataFrame({"trajectory": _str_col(bad["trajectory"]), "imu_model": _str_col(bad["imu_model"]),
                             "scheme": _str_col(bad["scheme"]), "omega_r1_dps": bad["omega_r1_dps"].astype(float),
                             "K": bad["K"].astype(float), "status": _str_col(bad["status"])})
        for key, g in keys.groupby(list(keys.columns), sort=True, dropna=False):
            rows.append({"study": name, **dict(zip(keys.columns, key)), "n_runs": int(len(g))})
    return pd.DataFrame(rows, columns=["study", "trajectory", "imu_model", "scheme", "omega_r1_dps", "K", "status",
                                       "n_runs"])


def _setup_value(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def _setup_config(config: Mapping) -> list[tuple[str, str]]:
    keys = (("seed", "study seed"), ("rate_hz", "IMU rate (Hz)"), ("earth", "Earth model (truth and navigation)"),
            ("spin", "spin mode"), ("error_rate_hz", "error evaluation rate (Hz)"),
            ("timeseries_rate_hz", "time-series rate (Hz)"), ("divergence_bound_m", "divergence bound (m)"))
    return [(label, _setup_value(config[k])) for k, label in keys if k in config]
