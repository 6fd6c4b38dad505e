"""Names and units of the per-run error statistics.

Kernels hold errors in SI (rad, m/s, m) in the order of ``QUANTITIES``; at the
output boundary each becomes ``<quantity>_<stat>_<unit>``, e.g.
``roll_maxabs_deg``, ``phiN_final_rad``, ``vE_rms_mps``, ``ph_maxabs_m``.
"""
from __future__ import annotations

import numpy as np

from . import units

#: (name, output unit, factor from SI) in kernel order (kernels.ins Q_*)
QUANTITIES = (
    ("phiE", "rad", 1.0), ("phiN", "rad", 1.0), ("phiU", "rad", 1.0),
    ("pitch", "deg", 1.0 / units.DEG), ("roll", "deg", 1.0 / units.DEG), ("yaw", "deg", 1.0 / units.DEG),
    ("vE", "mps", 1.0), ("vN", "mps", 1.0), ("vU", "mps", 1.0), ("v3", "mps", 1.0),
    ("pE", "m", 1.0), ("pN", "m", 1.0), ("pU", "m", 1.0), ("ph", "m", 1.0), ("p3", "m", 1.0),
)
STATS = ("final", "maxabs", "rms")

#: Time-series column names (SI apart from the Euler errors, in degrees).
TIMESERIES_COLUMNS = ("phi_E", "phi_N", "phi_U", "d_pitch", "d_roll", "d_yaw",
                      "dv_E", "dv_N", "dv_U", "dv_3", "dp_E", "dp_N", "dp_U", "dp_h", "dp_3")


def stat_columns() -> list[str]:
    return [f"{q}_{s}_{u}" for q, u, _ in QUANTITIES for s in STATS]


def stats_columns(stats: np.ndarray) -> dict:
    """(D, NQ, 3) SI statistics of D runs -> {name_stat_unit: float64[D] in output units}, in
    ``stat_columns()`` order."""
    stats = np.asarray(stats, dtype=np.float64)
    out = {}
    for i, (q, u, f) in enumerate(QUANTITIES):
        for j, s in enumerate(STATS):
            out[f"{q}_{s}_{u}"] = stats[:, i, j] * f
    return out


def stats_to_dict(stats: np.ndarray) -> dict:
    """(NQ, 3) SI statistics of one run -> {name_stat_unit: value}."""
    return {k: float(v[0]) for k, v in stats_columns(np.asarray(stats)[None]).items()}


def timeseries_scale() -> np.ndarray:
    """Per-column factor from SI kernel values to the time-series units."""
    return np.array([f for _, _, f in QUANTITIES])


#: The error measures the statistics, the verdicts and the summaries use, one home for all of them:
#: name -> (runs column, absolute value?, unit, description).  Max-abs statistics carry the sign of the
#: extreme value (and the final vertical error its sign), so those measures take the absolute value.
#: crmsim.stats.PRIMARY_MEASURES and crmsim.pipeline.SUMMARY_MEASURES derive from it; the config schema's
#: ``sequential.measures`` lists the same names (tests/test_stats.py holds them together).
MEASURES = {
    "horizontal_position_final": ("ph_final_m", False, "m", "final horizontal position error"),
    "vertical_position_final_abs": ("pU_final_m", True, "m", "final |vertical position error|"),
    "roll_max_abs": ("roll_maxabs_deg", True, "deg", "max |roll error|"),
    "pitch_max_abs": ("pitch_maxabs_deg", True, "deg", "max |pitch error|"),
    "yaw_max_abs": ("yaw_maxabs_deg", True, "deg", "max |yaw error|"),
    "velocity_final": ("v3_final_mps", False, "m/s", "final |velocity error|"),
}


def summary_name(measure: str) -> str:
    """The summary table's name of a measure: its column, prefixed ``abs_`` when the measure takes |x|."""
    column, absolute = MEASURES[measure][:2]
    return f"abs_{column}" if absolute else column
