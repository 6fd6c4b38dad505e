"""WGS-84 Earth model for numba kernels: radii, normal gravity, Earth and transport rates.

n = ENU. Model flag: EARTH_FULL (WGS-84 normal gravity with height, Earth rate,
transport rate) or EARTH_SIMPLIFIED (the paper's: no Earth rate, no transport
rate, constant g = 9.80665; WGS-84 radii still map metres to latitude and
longitude).  Truth and navigation always use the same flag.
"""
import math

from .._jit import njit

EARTH_FULL = 0
EARTH_SIMPLIFIED = 1

A = 6378137.0                       # semi-major axis (m)
F = 1.0 / 298.257223563             # flattening
E2 = F * (2.0 - F)                  # first eccentricity squared
OMEGA_IE = 7.292115e-5              # Earth rate (rad/s)
GE = 9.7803253359                   # normal gravity at the equator (m/s^2)
K_SOMIGLIANA = 0.00193185265241
M_RATIO = 0.00344978650684          # omega^2 a^2 b / GM
G_SIMPLIFIED = 9.80665


@njit(inline="always")
def radii(lat):
    """(R_M meridian, R_N prime vertical) radii of curvature (m)."""
    s = math.sin(lat)
    w = 1.0 - E2 * s * s
    rn = A / math.sqrt(w)
    rm = rn * (1.0 - E2) / w
    return rm, rn


@njit(inline="always")
def radii_sc(sl):
    """(R_M, R_N) from sin(lat)."""
    w = 1.0 - E2 * sl * sl
    rn = A / math.sqrt(w)
    return rn * (1.0 - E2) / w, rn


@njit(inline="always")
def gravity(lat, h, model):
    """Magnitude of normal gravity (m/s^2), pointing down (-U)."""
    return gravity_sc(math.sin(lat), h, model)


@njit(inline="always")
def gravity_sc(sl, h, model):
    """Normal gravity (m/s^2) from sin(lat) and height h (m)."""
    if model == EARTH_SIMPLIFIED:
        return G_SIMPLIFIED
    s2 = sl ** 2
    g0 = GE * (1.0 + K_SOMIGLIANA * s2) / math.sqrt(1.0 - E2 * s2)
    return g0 * (1.0 - 2.0 / A * (1.0 + F + M_RATIO - 2.0 * F * s2) * h + 3.0 * h * h / (A * A))


@njit
def rates(lat, h, vE, vN, model, w_ie, w_en):
    """Fill w_ie = omega_ie^n and w_en = omega_en^n (rad/s, ENU)."""
    if model == EARTH_SIMPLIFIED:
        for i in range(3):
            w_ie[i] = 0.0
            w_en[i] = 0.0
        return
    rm, rn = radii(lat)
    w_ie[0] = 0.0
    w_ie[1] = OMEGA_IE * math.cos(lat)
    w_ie[2] = OMEGA_IE * math.sin(lat)
    w_en[0] = -vN / (rm + h)
    w_en[1] = vE / (rn + h)
    w_en[2] = vE * math.tan(lat) / (rn + h)


@njit(inline="always")
def position_rates_sc(sl, cl, h, vE, vN, vU):
    """(dlat/dt, dlon/dt, dh/dt) from ENU velocity (rad/s, rad/s, m/s) and sin, cos of the latitude."""
    rm, rn = radii_sc(sl)
    return vN / (rm + h), vE / ((rn + h) * cl), vU


@njit(inline="always")
def rates_tuple(lat, h, vE, vN, model):
    """(w_ie E, N, U, w_en E, N, U) as scalars (rad/s); no array allocation in hot loops."""
    return rates_tuple_sc(math.sin(lat), math.cos(lat), h, vE, vN, model)


@njit(inline="always")
def rates_tuple_sc(sl, cl, h, vE, vN, model):
    """rates_tuple from sin and cos of the latitude (no trig call)."""
    if model == EARTH_SIMPLIFIED:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    w = 1.0 - E2 * sl * sl
    rn = A / math.sqrt(w)
    rm = rn * (1.0 - E2) / w
    return (0.0, OMEGA_IE * cl, OMEGA_IE * sl,
            -vN / (rm + h), vE / (rn + h), vE * sl / (cl * (rn + h)))


@njit(inline="always")
def nav_terms(sl, cl, h, vE, vN, model):
    """Everything the navigation needs from the Earth model at one point, from sin/cos(lat).

    Returns (R_M, R_N, g, w_ie N, w_ie U, w_en E, w_en N, w_en U); one square root,
    no trig (the caller holds sin and cos of the latitude).
    """
    w = 1.0 - E2 * sl * sl
    sw = math.sqrt(w)
    rn = A / sw
    rm = rn * (1.0 - E2) / w
    if model == EARTH_SIMPLIFIED:
        return rm, rn, G_SIMPLIFIED, 0.0, 0.0, 0.0, 0.0, 0.0
    s2 = sl * sl
    g0 = GE * (1.0 + K_SOMIGLIANA * s2) / sw
    g = g0 * (1.0 - 2.0 / A * (1.0 + F + M_RATIO - 2.0 * F * s2) * h + 3.0 * h * h / (A * A))
    return (rm, rn, g, OMEGA_IE * cl, OMEGA_IE * sl,
            -vN / (rm + h), vE / (rn + h), vE * sl / (cl * (rn + h)))

