"""One run end to end against independent references.

Round trip: an error-free IMU reproduces the truth (the truth is kinematics,
the navigation a discrete strapdown algorithm - two different computations).
Closed forms: the corrected first-order formulas of docs/corrections.md §3-§7,
which are derived by Fourier analysis, not by simulation.
"""
import math

import numpy as np
import pytest

from crmsim import earth, imu, platform, run, trajectory, units

SCHEMES = [("sins", None, None), ("srm", 60, None), ("crm", 60, 2)]


def _max_errors(res):
    s = res.stats
    att = max(abs(s[f"{q}_maxabs_rad"]) for q in ("phiE", "phiN", "phiU"))
    eul = max(abs(s[f"{q}_maxabs_deg"]) for q in ("pitch", "roll", "yaw")) * units.DEG
    return max(att, eul), abs(s["p3_maxabs_m"]), abs(s["v3_maxabs_mps"])


@pytest.mark.parametrize("kind,w1,k", SCHEMES)
def test_round_trip_stationary_120s(stationary, kind, w1, k):
    res = run.simulate(stationary, platform.make_scheme(kind, w1, k=k), duration=120.0)
    att, pos, vel = _max_errors(res)
    assert res.status == "ok" and res.duration == pytest.approx(120.0)
    assert att < 1e-7 and pos < 1e-3


@pytest.mark.parametrize("name", ["yaw_manoeuvre", "accel_decel", "ballistic"])
@pytest.mark.parametrize("kind,w1,k", SCHEMES)
def test_round_trip_dynamic(name, kind, w1, k):
    res = run.simulate(trajectory.load_trajectory(name), platform.make_scheme(kind, w1, k=k))
    att, pos, vel = _max_errors(res)
    assert res.status == "ok"
    assert att < 1e-6 and pos < 1e-2


def test_round_trip_ballistic_strapped_sees_the_spin():
    tr = trajectory.load_trajectory("ballistic")
    sch = platform.make_scheme("crm", 60, k=2, spin_mode="strapped")
    res = run.simulate(tr, sch)
    att, pos, vel = _max_errors(res)
    assert pos < 5e-2 and att < 1e-5
    # the IMU really spins: roll-axis increments carry the 45 rad/s spin
    t = run.build_truth(tr, sch, 1000.0)
    assert np.abs(t.dth).max() * 1000.0 > 40.0


def test_round_trip_simplified_earth(stationary):
    res = run.simulate(stationary, platform.make_scheme("crm", 60, k=3), duration=60.0, earth_model="simplified")
    att, pos, _ = _max_errors(res)
    assert att < 1e-7 and pos < 1e-3


# ----------------------------------------------------------------------------- closed forms

EPS = units.dph(24.0)
NAB = units.mg(2.0)
G = 9.80665
W1 = units.dps(60.0)


def _closed_form(K):
    """docs/corrections.md §4-§6 (generic K, all S2 axes equal): E[phi], dP(60 s)."""
    mean_phi = np.array([-EPS / (1 - K**2), EPS / K, EPS + K * EPS / (1 - K**2)]) / W1
    A = -(G / W1) * np.array([EPS / K, EPS / (1 - K**2), 0.0])
    B = np.array([NAB / (1 - K**2) + G * EPS / (K**2 * W1),
                  -NAB / K - G * (EPS + 2 * K * EPS / (1 - K**2) ** 2) / W1,
                  -(NAB + K * NAB / (1 - K**2))]) / W1
    t = 60.0
    return mean_phi, A * t**2 / 2 + B * t


def _bias_run(spec, stationary, kind, k=None, ts=500.0):
    sch = platform.make_scheme(kind, 60, k=k)
    return run.simulate(stationary, sch, imu=spec, duration=60.0, earth_model="simplified", timeseries_rate_hz=ts)


@pytest.mark.parametrize("K", [0.5, 2.0, 3.0, 4.0, -2.0])
def test_bias_closed_forms(bias_only_spec, stationary, K):
    res = _bias_run(bias_only_spec, stationary, "crm", K)
    ts = res.timeseries
    # mean over whole periods: 60 s is 10 (or 5, K = 1/2) periods; drop the end point
    phi = ts[["phi_E", "phi_N", "phi_U"]].to_numpy()[:-1]
    mean_phi = phi.mean(axis=0)
    exp_phi, exp_dp = _closed_form(K)
    np.testing.assert_allclose(mean_phi, exp_phi, rtol=0.01)
    dp = np.array([res.stats["pE_final_m"], res.stats["pN_final_m"], res.stats["pU_final_m"]])
    assert np.linalg.norm(dp - exp_dp) <= 0.01 * np.linalg.norm(exp_dp), (dp, exp_dp)


def test_srm_roll_axis_diverges_linearly(bias_only_spec, stationary):
    res = _bias_run(bias_only_spec, stationary, "srm")
    assert res.stats["phiN_final_rad"] == pytest.approx(-EPS * 60.0, rel=0.01)
    # E and U stay bounded at ~eps/w1
    assert abs(res.stats["phiE_maxabs_rad"]) < 3 * EPS / W1


def test_k1_diverges_in_east_and_up(bias_only_spec, stationary):
    res = _bias_run(bias_only_spec, stationary, "crm", 1.0)
    assert res.stats["phiE_final_rad"] == pytest.approx(-EPS * 60.0 / 2, rel=0.01)
    assert res.stats["phiU_final_rad"] == pytest.approx(-EPS * 60.0 / 2, rel=0.01)
    assert abs(res.stats["phiN_maxabs_rad"]) < 3 * EPS / W1


def test_sign_of_velocity_coupling_f_cross_phi(stationary):
    """docs/corrections.md §5: for K = 2 and eps_z > 0, dV_E(60 s) = -g eps_z t/(K w1) (the paper's sign is +)."""
    spec = imu.parse_imu_spec({"gyro": {"bias_dph": [0, 0, 24]}})
    res = _bias_run(spec, stationary, "crm", 2.0, ts=None)
    assert res.stats["vE_final_mps"] == pytest.approx(-G * EPS * 60.0 / (2 * W1), rel=0.01)


def test_gyro_scale_factor_roll_drift_is_not_modulated(stationary):
    """docs/corrections.md §8: the SF roll-axis drift w1 (dS_y + dS_z)/2 remains for every K != 0."""
    spec = imu.parse_imu_spec({"gyro": {"scale_factor_ppm": [50, 50, 50]}})
    for K in (2.0, 3.0):
        res = _bias_run(spec, stationary, "crm", K, ts=None)
        expected = -W1 * (50e-6 + 50e-6) / 2 * 60.0
        assert res.stats["phiN_final_rad"] == pytest.approx(expected, rel=0.02)


# ----------------------------------------------------------------------------- draws and noise

def test_same_draw_same_realisation_across_schemes_and_trajectories():
    spec = imu.load_imu_spec("paper_table1")
    spec = imu.parse_imu_spec({"distribution": "normal", "gyro": {"bias_dph": [24] * 3, "arw_dpsh": 0.28},
                               "accel": {"bias_mg": [2] * 3, "vrw_ug_rthz": 50}})
    noises = []
    for name, kind, k in (("stationary", "crm", 2), ("accel_decel", "srm", None), ("stationary", "crm", -3)):
        t = run.build_truth(trajectory.load_trajectory(name), platform.make_scheme(kind, 60, k=k), 1000.0, 2.0)
        d = imu.draw_imu(spec, 11, 5)
        mdth, mdv = run.measured_increments(t, d)
        noise_g = mdth - t.dth @ d.gyro_sensor_matrix().T - d.gyro_bias * t.h
        noise_a = mdv - t.dv @ d.accel_sensor_matrix().T - d.accel_bias * t.h
        noises.append((d.columns(), noise_g, noise_a))
    for cols, ng, na in noises[1:]:
        assert cols == noises[0][0]
        np.testing.assert_allclose(ng, noises[0][1], atol=1e-15)
        np.testing.assert_allclose(na, noises[0][2], atol=1e-15)
    other = imu.draw_imu(spec, 11, 6)
    assert other.columns() != noises[0][0]
    assert not np.array_equal(other.noise_seed, imu.draw_imu(spec, 11, 5).noise_seed)


def test_noise_statistics_random_walk_slopes():
    """ARW => var(phi(t)) = ARW^2 t; VRW => var(dv(t)) = VRW^2 t (SINS, short run, many draws)."""
    arw, vrw = 10.0, 2000.0        # deg/sqrt(h), ug/sqrt(Hz): large so that noise dominates everything
    spec = imu.parse_imu_spec({"gyro": {"arw_dpsh": arw}, "accel": {"vrw_ug_rthz": vrw}})
    st = trajectory.load_trajectory("stationary")
    t = run.build_truth(st, platform.make_scheme("sins"), 200.0, 1.0, "simplified")
    phi, dv = [], []
    for d in range(400):
        r = run.navigate_draw(t, imu.draw_imu(spec, 3, d))
        phi.append([r.stats[f"phi{a}_final_rad"] for a in "ENU"])
        dv.append([r.stats[f"v{a}_final_mps"] for a in "EN"] + [r.stats["vU_final_mps"]])
    phi = np.array(phi)
    var_phi = phi.var(axis=0).mean()
    assert var_phi == pytest.approx(units.dpsh(arw) ** 2 * 1.0, rel=0.15)
    # vertical channel: only VRW (the tilt coupling g*phi adds to E/N)
    var_vu = np.array(dv)[:, 2].var()
    assert var_vu == pytest.approx(units.ug_rthz(vrw) ** 2 * 1.0, rel=0.2)


def test_navigating_the_saved_increments_reproduces_the_run(stationary):
    """The --save-imu increments are exactly what the navigation saw."""
    spec = imu.load_imu_spec("paper_table1")
    sch = platform.make_scheme("crm", 60, k=2)
    t = run.build_truth(stationary, sch, 1000.0, 5.0)
    d = imu.draw_imu(spec, 0, 2)
    direct = run.navigate_draw(t, d)
    mdth, mdv = run.measured_increments(t, d)
    t2 = run.Truth(t.trajectory, t.scheme, t.rate_hz, t.earth, t.att, t.vel, t.pos, t.enc, mdth, mdv)
    replay = run.navigate_draw(t2, imu.draw_imu(imu.IDEAL, 0, 2))
    assert replay.stats == direct.stats


def test_divergence_is_flagged(stationary):
    spec = imu.parse_imu_spec({"accel": {"bias_mg": [0, 0, 500]}})
    res = run.simulate(stationary, platform.make_scheme("sins"), imu=spec, duration=60.0, divergence_bound_m=50.0)
    assert res.status == "diverged" and 0 < res.t_stop < 60.0


def test_ballistic_flight_is_shared_across_schemes_and_never_aliased():
    """The flight is integrated once per trajectory (run._ballistic_flight); each truth gets its own copy."""
    from crmsim.kernels import truth as ktruth

    traj = trajectory.load_trajectory("ballistic")
    run._ballistic_flight.cache_clear()
    a = run.build_truth(traj, platform.make_scheme("srm", 60), duration=2.0)
    a.vel[:] = np.nan                                      # a caller scribbling on its truth ...
    b = run.build_truth(traj, platform.make_scheme("crm", 60, k=3), duration=2.0)
    assert run._ballistic_flight.cache_info().hits == 1
    assert np.all(np.isfinite(b.vel))                      # ... does not reach the next setting's
    # the shared flight is the integrator's own, bit for bit (independent call, no cache)
    st = traj.start
    V0 = st.speed * np.array([-math.sin(st.yaw) * math.cos(st.pitch), math.cos(st.yaw) * math.cos(st.pitch),
                              math.sin(st.pitch)])
    n_max = 2000                                           # 2 s at 1 kHz
    vel = np.zeros((n_max + 1, 3))
    pos = np.zeros((n_max + 1, 3))
    n, _ = ktruth.ballistic_integrate(V0, np.array([st.lat, st.lon, st.h]), 1e-3, n_max, earth.model_flag(b.earth),
                                      run._ballistic_params(traj), vel, pos)
    assert np.array_equal(b.vel, vel[: b.n + 1]) and np.array_equal(b.pos, pos[: b.n + 1])


@pytest.mark.parametrize("name,duration", [("stationary", 2.0), ("yaw_manoeuvre", 3.0), ("accel_decel", 3.0),
                                           ("ballistic", 2.0)])
def test_a_truth_built_on_a_kept_track_equals_a_fresh_build(name, duration):
    """The settings of one trajectory share its track (run._tracks): a truth built on the track another
    scheme left is, bit for bit, the truth built with nothing kept; a scheme whose switches cut the
    samples into other pieces does not take it; and a caller writing on its truth reaches no other."""
    traj = trajectory.load_trajectory(name)
    ripple = {"A": {"ripple_dps": 0.5, "ripple_hz": 7.0}, "B": {}}
    first = platform.make_scheme("crm", 60, k=2)
    second = platform.make_scheme("crm", 20, k=-2, motor=ripple)
    seg = {"duration_s": 0.2505, "rate_a_dps": 60.0, "rate_b_dps": 120.0}     # switches inside samples
    reversing = platform.make_scheme("custom", custom=[seg, dict(seg, rate_a_dps=-60.0, rate_b_dps=-120.0)])
    fresh = {}
    for sch in (second, reversing):
        run._tracks.clear()
        fresh[sch.kind] = run.build_truth(traj, sch, duration=duration)
    run._tracks.clear()
    a = run.build_truth(traj, first, duration=duration)
    for arr in (a.att, a.vel, a.pos):
        arr[:] = np.nan
    hits = run._tracks.hits
    b = run.build_truth(traj, second, duration=duration)
    assert run._tracks.hits == hits + 1
    c = run.build_truth(traj, reversing, duration=duration)
    assert run._tracks.hits == hits + 1
    for got, want in ((b, fresh[second.kind]), (c, fresh[reversing.kind])):
        for field in ("att", "vel", "pos", "enc", "dth", "dv"):
            assert np.array_equal(getattr(got, field), getattr(want, field)), field


def test_a_track_too_big_for_the_memory_left_is_not_kept(stationary, monkeypatch):
    """A run near the memory limit must not hold a second copy of its track: with 10 x (track size) - 1
    bytes available the track is not kept, with 10 x its size + 1 it is."""
    sch = platform.make_scheme("crm", 60, k=2)
    run._tracks.clear()
    t = run.build_truth(stationary, sch, duration=1.0)
    size = t.att.nbytes + t.vel.nbytes + t.pos.nbytes + (t.n + 1) * 8 * run.ktruth.TRACK_ROWS
    for avail, kept in ((10 * size - 1, False), (10 * size + 1, True)):
        run._tracks.clear()
        monkeypatch.setattr(run, "available_memory_bytes", lambda a=avail: a)
        run.build_truth(stationary, sch, duration=1.0)
        hits = run._tracks.hits
        run.build_truth(stationary, platform.make_scheme("srm", 60), duration=1.0)
        assert (run._tracks.hits == hits + 1) is kept


def test_too_many_switches_within_one_sample_is_a_config_error(stationary):
    """The truth integrates a sample in at most MAX_PIECES_PER_SAMPLE smooth pieces; more switches than that
    (here a custom program of 2 us segments at 1 kHz) is refused by name, before any work."""
    from crmsim.errors import ConfigError
    from crmsim.kernels.truth import MAX_PIECES_PER_SAMPLE
    seg = {"duration_s": 2e-6, "rate_a_dps": 60.0, "rate_b_dps": 0.0}
    sch = platform.make_scheme("custom", custom=[seg, dict(seg, rate_a_dps=-60.0)])
    with pytest.raises(ConfigError, match=f"fewer than {MAX_PIECES_PER_SAMPLE} per sample"):
        run.build_truth(stationary, sch, 1000.0, 0.01)


def test_navigating_on_two_threads_equals_one_thread(stationary):
    import numba

    spec = imu.load_imu_spec("paper_table1")
    truth = run.build_truth(stationary, platform.make_scheme("crm", 60, k=2), 1000.0, 1.0)
    draws = [imu.draw_imu(spec, 7, d) for d in range(37)]                # 5 tiles, the last one part-full
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = run.navigate_draws(truth, draws, ts_mask=np.arange(37) % 5 == 0, timeseries_rate_hz=50.0)
        numba.set_num_threads(2)
        two = run.navigate_draws(truth, draws, ts_mask=np.arange(37) % 5 == 0, timeseries_rate_hz=50.0)
    finally:
        numba.set_num_threads(before)
    for name in ("stats", "status", "t_stop", "n_ts", "ts_slot", "ts_t", "ts_e"):
        assert np.array_equal(getattr(one, name), getattr(two, name)), name
    assert np.isfinite(one.stats).all() and (one.n_ts[one.ts_slot >= 0] > 0).all()
