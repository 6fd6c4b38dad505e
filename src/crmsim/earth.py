"""Earth model selection (the numbers live in kernels.geo, shared by truth and navigation).

``full``: WGS-84 radii, normal gravity with height, Earth rate and transport rate.
``simplified``: the paper's model - no Earth rate, no transport rate, g = 9.80665 m/s^2.
Truth and navigation always use the same model, so an ideal IMU navigates perfectly in both.
"""
from __future__ import annotations

from .errors import ConfigError
from .kernels import geo

MODELS = {"full": geo.EARTH_FULL, "simplified": geo.EARTH_SIMPLIFIED}


def model_flag(name: str) -> int:
    try:
        return MODELS[name]
    except KeyError:
        raise ConfigError("earth", name, " | ".join(MODELS)) from None


radii = geo.radii
gravity = geo.gravity
