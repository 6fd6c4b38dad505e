"""The truth against closed forms and against finite differences of itself at another level.

* vacuum flight (drag off, simplified Earth) against the parabola;
* drag on: mechanical energy falls, initial drag deceleration as configured;
* IMU angle increments against the rotation between consecutive true IMU
  attitudes (built from Euler and platform angles, not from rates) - the
  difference is the coning term, O(h^3), so halving h divides it by ~8;
* velocity increments against the change of true velocity, same order check.
"""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from crmsim import platform, run, trajectory, units
from crmsim.kernels.truth import air_density
from crmsim.results import _s2_attitude

G = 9.80665


def _ballistic(drag):
    tr = trajectory.load_trajectory("ballistic")
    raw = dict(kind="ballistic", start=dict(lat_deg=38.1, lon_deg=112.0, h_m=780, speed_mps=400, pitch_deg=30,
                                            yaw_deg=30, roll_deg=0), drag=drag)
    return tr if drag else trajectory.parse_trajectory(raw, "vacuum")


def test_vacuum_flight_is_the_parabola():
    tr = _ballistic(drag=False)
    t = run.build_truth(tr, platform.make_scheme("sins"), 1000.0, None, "simplified")
    v0 = 400.0
    vU0 = v0 * math.sin(units.deg(30))
    time = t.t
    np.testing.assert_allclose(t.vel[:, 2], vU0 - G * time, atol=1e-9)
    np.testing.assert_allclose(t.pos[:, 2], 780.0 + vU0 * time - 0.5 * G * time**2, atol=1e-7)
    np.testing.assert_allclose(t.vel[:, :2], t.vel[0, :2] * np.ones((len(time), 1)), atol=1e-10)
    assert t.flight_time == pytest.approx(2 * vU0 / G, abs=1e-6)
    # attitude along the velocity: pitch = atan(vU / vh)
    vh = np.hypot(t.vel[:, 0], t.vel[:, 1])
    np.testing.assert_allclose(t.att[:, 0], np.arctan2(t.vel[:, 2], vh), atol=1e-12)


def test_drag_dissipates_energy_and_matches_initial_deceleration():
    tr = _ballistic(drag=True)
    t = run.build_truth(tr, platform.make_scheme("sins"), 1000.0, None, "simplified")
    speed = np.linalg.norm(t.vel, axis=1)
    energy = 0.5 * speed**2 + G * t.pos[:, 2]
    assert np.all(np.diff(energy) < 0)
    assert speed[-1] < speed[0]
    bp = run._ballistic_params(tr)
    p = tr.projectile
    decel0 = 0.5 * air_density(780.0, bp) * 400.0**2 * p.drag_coefficient * p.reference_area / p.mass
    assert decel0 == pytest.approx(9.0, rel=0.03)    # the paper's Fig. 9: ~9 m/s^2 at launch
    # specific force along the roll axis at launch = -drag/m (gravity is not sensed)
    # (SINS: S2 = b, so the Y_S2 velocity increment per second is the axial specific force)
    assert t.dv[0, 1] * t.rate_hz == pytest.approx(-decel0, rel=1e-3)
    assert t.flight_time < 2 * 400 * 0.5 / G     # shorter than in vacuum


def _rot_increment_error(rate_hz, kind, spin):
    tr = trajectory.load_trajectory(kind)
    sch = platform.make_scheme("crm", 60, k=2, spin_mode=spin)
    t = run.build_truth(tr, sch, rate_hz, 2.0 if kind == "ballistic" else 3.0, "simplified")
    C, *_ = _s2_attitude(t)
    rel = np.einsum("kji,kjl->kil", C[:-1], C[1:])      # C_k^T C_{k+1}
    fd = Rotation.from_matrix(rel).as_rotvec()
    return np.abs(fd - t.dth).max(), t, C


@pytest.mark.parametrize("kind,spin", [("ballistic", "strapped"), ("yaw_manoeuvre", "decoupled")])
def test_angle_increments_against_attitude_differences(kind, spin):
    e1, t, _ = _rot_increment_error(500.0, kind, spin)
    e2, _, _ = _rot_increment_error(1000.0, kind, spin)
    assert e1 > 0
    ratio = e1 / e2
    assert 6.0 < ratio < 10.0, ratio      # coning term ~ h^3
    # and the increments themselves are the angle: |dtheta| ~ |omega| h
    assert np.abs(t.dth).max() < 50.0 / 1000.0 * 2


def test_velocity_increments_against_velocity_differences():
    errs = []
    for rate in (250.0, 500.0):
        tr = trajectory.load_trajectory("yaw_manoeuvre")
        t = run.build_truth(tr, platform.make_scheme("crm", 60, k=3), rate, 60.0, "simplified")
        C, *_ = _s2_attitude(t)
        # integrate f^n = dV/dt + g e_U over each interval: dV + g h e_U = int C(t) f^s dt
        lhs = np.diff(t.vel, axis=0) + np.array([0, 0, G]) * t.h
        # mid-interval attitude approximation: C_k (dv + 1/2 dtheta x dv) is second order
        rhs = np.einsum("kij,kj->ki", C[:-1], t.dv + 0.5 * np.cross(t.dth, t.dv))
        errs.append(np.abs(lhs - rhs).max())
    assert 6.0 < errs[0] / errs[1] < 10.0, errs
