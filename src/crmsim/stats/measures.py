"""The error measures: registered names (:data:`PRIMARY_MEASURES`: values per run, unit, description),
their theory counterparts, and the values, unit and axis label of a measure or a raw column."""
from __future__ import annotations

from typing import Callable, NamedTuple

import pandas as pd

from ..metrics import MEASURES


class Measure(NamedTuple):
    """A named error measure: ``values(runs) -> Series`` (one value per run), its unit and a description."""

    values: Callable[[pd.DataFrame], pd.Series]
    unit: str
    description: str


def _column(name: str, absolute: bool = False) -> Callable[[pd.DataFrame], pd.Series]:
    def values(runs: pd.DataFrame) -> pd.Series:
        col = runs[name].astype(float)
        return col.abs() if absolute else col
    values.__name__ = f"abs_{name}" if absolute else name
    return values


#: name -> Measure, from crmsim.metrics.MEASURES (the one home of the measures).
PRIMARY_MEASURES: dict[str, Measure] = {
    name: Measure(_column(column, absolute), unit, description)
    for name, (column, absolute, unit, description) in MEASURES.items()
}

#: Primary measure -> the matching column of crmsim.theory.k_scan.
THEORY_COLUMNS = {
    "horizontal_position_final": "dP_horizontal_m_total",
    "vertical_position_final_abs": "dP_U_m_total",
}

_UNIT_SUFFIXES = (("_mps", "m/s"), ("_rad", "rad"), ("_deg", "deg"), ("_m", "m"), ("_s", "s"))


def measure_values(runs: pd.DataFrame, measure: str) -> pd.Series:
    """Values of a registered measure name or of a raw column, one float per run (index kept)."""
    if measure in PRIMARY_MEASURES:
        return PRIMARY_MEASURES[measure].values(runs).astype(float)
    if measure in runs.columns:
        return runs[measure].astype(float)
    raise KeyError(f"measure {measure!r}: neither a registered measure ({', '.join(PRIMARY_MEASURES)}) "
                   "nor a column of the runs table")


def measure_unit(measure: str) -> str:
    """Unit of a registered measure, or the unit implied by a column's suffix ('' if none)."""
    if measure in PRIMARY_MEASURES:
        return PRIMARY_MEASURES[measure].unit
    for suffix, unit in _UNIT_SUFFIXES:
        if measure.endswith(suffix):
            return unit
    return ""


def measure_label(measure: str) -> str:
    """Axis label with unit, e.g. 'final horizontal position error (m)'."""
    desc = PRIMARY_MEASURES[measure].description if measure in PRIMARY_MEASURES else measure
    unit = measure_unit(measure)
    return f"{desc} ({unit})" if unit else f"{desc} (dimensionless)"


def _as_measure_list(measures) -> list[str]:
    if measures is None:
        return list(PRIMARY_MEASURES)
    if isinstance(measures, str):
        return [measures]
    return list(measures)

