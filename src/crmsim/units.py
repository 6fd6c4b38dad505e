"""Unit conversions at the configuration boundary.

Everything inside crmsim is SI (rad, rad/s, m, m/s, m/s^2, s).  Degrees, deg/h,
ppm, mg, ug, arcmin and deg/sqrt(h) appear only in YAML files, CLI flags and
report tables; this module is the one place where they are converted.
"""
from __future__ import annotations

import math

#: Standard gravity used for mg / ug conversions (m/s^2).  It is a unit
#: definition, not the local gravity of the navigation model.
G0 = 9.80665

DEG = math.pi / 180.0
ARCMIN = DEG / 60.0
HOUR = 3600.0

def deg(x):
    """degrees -> rad"""
    return x * DEG


def to_deg(x):
    """rad -> degrees"""
    return x / DEG


def dps(x):
    """deg/s -> rad/s"""
    return x * DEG


def to_dps(x):
    """rad/s -> deg/s"""
    return x / DEG


def dph(x):
    """deg/h -> rad/s"""
    return x * DEG / HOUR


def to_dph(x):
    """rad/s -> deg/h"""
    return x * HOUR / DEG


def ppm(x):
    """parts per million -> dimensionless"""
    return x * 1e-6


def to_ppm(x):
    return x * 1e6


def mg(x):
    """milli-g -> m/s^2"""
    return x * 1e-3 * G0


def to_mg(x):
    return x / (1e-3 * G0)


def ug(x):
    """micro-g -> m/s^2"""
    return x * 1e-6 * G0


def to_ug(x):
    return x / (1e-6 * G0)


def arcmin(x):
    """arc minutes -> rad"""
    return x * ARCMIN


def to_arcmin(x):
    return x / ARCMIN


def mrad(x):
    """milliradian -> rad (dimensionless for small cross-axis couplings)"""
    return x * 1e-3


def dpsh(x):
    """angle random walk deg/sqrt(h) -> rad/sqrt(s)"""
    return x * DEG / math.sqrt(HOUR)


def to_dpsh(x):
    return x * math.sqrt(HOUR) / DEG


def ug_rthz(x):
    """velocity random walk ug/sqrt(Hz) -> (m/s^2)/sqrt(Hz) = m/s/sqrt(s)"""
    return x * 1e-6 * G0


def to_ug_rthz(x):
    return x / (1e-6 * G0)


def arcsec(x):
    """arc seconds -> rad"""
    return x * ARCMIN / 60.0


def dps2(x):
    """deg/s^2 -> rad/s^2"""
    return x * DEG
