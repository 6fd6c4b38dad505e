"""Rotation helpers against scipy's Rotation (an independent implementation)."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from crmsim.kernels import rotation as rot


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def test_euler_to_dcm_matches_scipy_zxy(rng):
    for _ in range(50):
        th, ga, ps = rng.uniform(-1.5, 1.5), rng.uniform(-3, 3), rng.uniform(-3, 3)
        C = np.empty((3, 3))
        rot.euler_to_dcm(th, ga, ps, C)
        ref = Rotation.from_euler("ZXY", [ps, th, ga]).as_matrix()   # Rz(psi) Rx(theta) Ry(gamma)
        np.testing.assert_allclose(C, ref, atol=1e-14)
        out = np.empty(3)
        rot.dcm_to_euler(C, out)
        np.testing.assert_allclose(out, [th, ga, ps], atol=1e-12)


def test_platform_dcm_is_ry_times_rx(rng):
    for _ in range(20):
        a, b = rng.uniform(-7, 7, 2)
        C = np.empty((3, 3))
        rot.platform_dcm(a, b, C)
        ref = Rotation.from_euler("YX", [a, b]).as_matrix()
        np.testing.assert_allclose(C, ref, atol=1e-14)


@pytest.mark.parametrize("scale", [1e-9, 1e-5, 0.3, 2.5])
def test_rotvec_roundtrip_against_scipy(rng, scale):
    for _ in range(20):
        v = rng.normal(size=3)
        v *= scale / np.linalg.norm(v)
        C = np.empty((3, 3))
        rot.rotvec_to_dcm(v, C)
        np.testing.assert_allclose(C, Rotation.from_rotvec(v).as_matrix(), atol=1e-15, rtol=0)
        back = np.empty(3)
        rot.dcm_to_rotvec(C, back)
        np.testing.assert_allclose(back, v, atol=1e-15 + 1e-12 * scale)


def test_wrap_pi():
    xs = np.array([0.0, np.pi, -np.pi, 3 * np.pi, -3 * np.pi + 1e-3, 7.0, -7.0, 1e3])
    for x in xs:
        y = rot.wrap_pi(x)
        assert -np.pi < y <= np.pi
        assert abs(np.sin(y) - np.sin(x)) < 1e-9 and abs(np.cos(y) - np.cos(x)) < 1e-9


def test_orthonormalize_restores_orthogonality(rng):
    C = Rotation.random(random_state=1).as_matrix() + 1e-6 * rng.normal(size=(3, 3))
    rot.orthonormalize(C, np.empty((3, 3)), np.empty((3, 3)))
    np.testing.assert_allclose(C @ C.T, np.eye(3), atol=1e-11)


def test_rot_small_both_branches_against_mpmath():
    """rot_small: the series below ROT_SERIES_MAX and libm above it, each exact to a few ulp."""
    import mpmath
    from numba import njit

    @njit
    def _rot(c, s, xs):
        out = np.empty((xs.shape[0], 2))
        for i in range(xs.shape[0]):
            out[i, 0], out[i, 1] = rot.rot_small(c, s, xs[i])
        return out

    mpmath.mp.dps = 40
    a = 2.3
    lim = rot.ROT_SERIES_MAX
    xs = np.concatenate([np.linspace(-lim, lim, 201)[1:-1], [-0.5, -lim * 1.01, lim * 1.01, 0.3, 1.7]])
    got = _rot(np.cos(a), np.sin(a), xs)
    for i, x in enumerate(xs):
        ref_c = mpmath.cos(mpmath.mpf(a) + mpmath.mpf(x))
        ref_s = mpmath.sin(mpmath.mpf(a) + mpmath.mpf(x))
        # from the double cos/sin(a) (half an ulp each): a few ulp of the unit circle
        assert abs(float(mpmath.mpf(got[i, 0]) - ref_c)) < 1e-15
        assert abs(float(mpmath.mpf(got[i, 1]) - ref_s)) < 1e-15
