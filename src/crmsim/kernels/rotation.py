"""3x3 rotation helpers for numba kernels (no BLAS: small hand-written loops).

Conventions (docs/physics.md §2): C_a^b maps a-coordinates to b-coordinates.
R_x, R_y, R_z are the right-handed elementary rotations; the projectile
attitude is C_b^n = R_z(psi) R_x(theta) R_y(gamma) with n = ENU, yaw psi
positive counter-clockwise seen from above, pitch theta nose up, roll gamma
about the forward axis Y_b.
"""
import math


from .._jit import njit


@njit(inline="always")
def mat_mul(A, B, out):
    """out = A @ B (out must not alias A or B)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@njit(inline="always")
def mat_mul_tn(A, B, out):
    """out = A.T @ B."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[0, i] * B[0, j] + A[1, i] * B[1, j] + A[2, i] * B[2, j]


@njit(inline="always")
def mat_mul_nt(A, B, out):
    """out = A @ B.T."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[j, 0] + A[i, 1] * B[j, 1] + A[i, 2] * B[j, 2]


@njit(inline="always")
def mat_vec(A, v, out):
    """out = A @ v."""
    x, y, z = v[0], v[1], v[2]
    out[0] = A[0, 0] * x + A[0, 1] * y + A[0, 2] * z
    out[1] = A[1, 0] * x + A[1, 1] * y + A[1, 2] * z
    out[2] = A[2, 0] * x + A[2, 1] * y + A[2, 2] * z


@njit(inline="always")
def mat_t_vec(A, v, out):
    """out = A.T @ v."""
    x, y, z = v[0], v[1], v[2]
    out[0] = A[0, 0] * x + A[1, 0] * y + A[2, 0] * z
    out[1] = A[0, 1] * x + A[1, 1] * y + A[2, 1] * z
    out[2] = A[0, 2] * x + A[1, 2] * y + A[2, 2] * z


@njit(inline="always")
def cross(a, b, out):
    """out = a x b (out must not alias a or b)."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(inline="always")
def euler_to_dcm(theta, gamma, psi, C):
    """C_b^n = R_z(psi) R_x(theta) R_y(gamma) (pitch theta, roll gamma, yaw psi; rad)."""
    ct, st = math.cos(theta), math.sin(theta)
    cg, sg = math.cos(gamma), math.sin(gamma)
    cp, sp = math.cos(psi), math.sin(psi)
    C[0, 0] = cp * cg - sp * st * sg
    C[0, 1] = -sp * ct
    C[0, 2] = cp * sg + sp * st * cg
    C[1, 0] = sp * cg + cp * st * sg
    C[1, 1] = cp * ct
    C[1, 2] = sp * sg - cp * st * cg
    C[2, 0] = -ct * sg
    C[2, 1] = st
    C[2, 2] = ct * cg


@njit
def dcm_to_euler(C, out):
    """Inverse of euler_to_dcm: out = (theta, gamma, psi) in rad."""
    s = C[2, 1]
    if s > 1.0:
        s = 1.0
    elif s < -1.0:
        s = -1.0
    out[0] = math.asin(s)
    out[1] = math.atan2(-C[2, 0], C[2, 2])
    out[2] = math.atan2(-C[0, 1], C[1, 1])


@njit(inline="always")
def platform_dcm(alpha, beta, C):
    """C_S2^b = R_y(alpha) R_x(beta): platform A about Y_b, then B about X_S1 (rad)."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    cb, sb = math.cos(beta), math.sin(beta)
    C[0, 0] = ca
    C[0, 1] = sa * sb
    C[0, 2] = sa * cb
    C[1, 0] = 0.0
    C[1, 1] = cb
    C[1, 2] = -sb
    C[2, 0] = -sa
    C[2, 1] = ca * sb
    C[2, 2] = ca * cb


@njit(inline="always")
def rotvec_to_dcm(phi, C):
    """C = exp([phi x]) (Rodrigues, exact; series near zero)."""
    x, y, z = phi[0], phi[1], phi[2]
    t2 = x * x + y * y + z * z
    if t2 < 1e-4:
        # series to t^6: truncation < t^8/9! ~ 3e-22 here, and no trig call in the hot loop
        a = 1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0))
        b = 0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0))
    else:
        t = math.sqrt(t2)
        a = math.sin(t) / t
        b = (1.0 - math.cos(t)) / t2
    C[0, 0] = 1.0 - b * (y * y + z * z)
    C[1, 1] = 1.0 - b * (x * x + z * z)
    C[2, 2] = 1.0 - b * (x * x + y * y)
    C[0, 1] = -a * z + b * x * y
    C[1, 0] = a * z + b * x * y
    C[0, 2] = a * y + b * x * z
    C[2, 0] = -a * y + b * x * z
    C[1, 2] = -a * x + b * y * z
    C[2, 1] = a * x + b * y * z


@njit
def dcm_to_rotvec(E, out):
    """out = log(E) as a rotation vector (E = exp([out x])), exact for angles < pi."""
    tr = E[0, 0] + E[1, 1] + E[2, 2]
    c = 0.5 * (tr - 1.0)
    vx = 0.5 * (E[2, 1] - E[1, 2])
    vy = 0.5 * (E[0, 2] - E[2, 0])
    vz = 0.5 * (E[1, 0] - E[0, 1])
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    if s < 1e-7:
        # theta/sin(theta) ~ 1 + theta^2/6 with theta ~ s
        f = 1.0 + s * s / 6.0
    else:
        if c > 1.0:
            c = 1.0
        elif c < -1.0:
            c = -1.0
        f = math.atan2(s, c) / s
    out[0] = f * vx
    out[1] = f * vy
    out[2] = f * vz


@njit
def orthonormalize(C, tmp, tmp2):
    """One symmetric (Bjorck) step C <- 1.5 C - 0.5 C C^T C (tmp, tmp2: 3x3 scratch)."""
    mat_mul_nt(C, C, tmp)
    mat_mul(tmp, C, tmp2)
    for i in range(3):
        for j in range(3):
            C[i, j] = 1.5 * C[i, j] - 0.5 * tmp2[i, j]


@njit
def wrap_pi(x):
    """Wrap an angle to (-pi, pi]."""
    if -math.pi < x <= math.pi:
        return x
    y = x - 2.0 * math.pi * math.floor((x + math.pi) / (2.0 * math.pi))
    if y <= -math.pi:
        y += 2.0 * math.pi
    return y


# Reciprocals of the series denominators.  x / 12.0 is a true division (1/12 is not a power of two, so
# the compiler may not turn it into a multiply); at ~4 cycles each, the seven divisions of a series call
# were a fifth of a truth build (15 calls per sample).  The products differ from the quotients by at most
# an ulp of the term they scale, far below the series' own truncation weight.
_R6, _R12, _R20, _R30, _R42, _R56, _R72 = (1.0 / 6.0, 1.0 / 12.0, 1.0 / 20.0, 1.0 / 30.0, 1.0 / 42.0,
                                           1.0 / 56.0, 1.0 / 72.0)
ROT_SERIES_MAX = 0.05       # |x| (rad) up to which rot_series is exact to rounding


@njit(inline="always")
def rot_series(c, s, x):
    """(cos(a + x), sin(a + x)) from (cos a, sin a) for |x| < ROT_SERIES_MAX; no branch, no trig.

    Truncation after x^8 / x^9: the first omitted terms are below x^10/10! < 3e-20.
    """
    cx, sx = series_cos_sin(x)
    return rotate(c, s, cx, sx)


@njit(inline="always")
def series_cos_sin(x):
    """(cos x, sin x) by their series for |x| < ROT_SERIES_MAX (rad); no branch, no trig."""
    x2 = x * x
    cx = 1.0 - 0.5 * x2 * (1.0 - x2 * _R12 * (1.0 - x2 * _R30 * (1.0 - x2 * _R56)))
    sx = x * (1.0 - x2 * _R6 * (1.0 - x2 * _R20 * (1.0 - x2 * _R42 * (1.0 - x2 * _R72))))
    return cx, sx


@njit(inline="always")
def small_cos_sin(x):
    """(cos x, sin x): the series below ROT_SERIES_MAX, libm above it."""
    if abs(x) < ROT_SERIES_MAX:
        return series_cos_sin(x)
    return math.cos(x), math.sin(x)


@njit(inline="always")
def rotate(c, s, cx, sx):
    """(cos(a + x), sin(a + x)) from the cosines and sines of a and x."""
    return c * cx - s * sx, s * cx + c * sx


@njit(inline="always")
def rot_small(c, s, x):
    """(cos(a + x), sin(a + x)) from (cos a, sin a): rot_series for small x, exact trig otherwise."""
    cx, sx = small_cos_sin(x)
    return rotate(c, s, cx, sx)
