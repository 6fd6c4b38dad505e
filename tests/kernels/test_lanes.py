"""Lock-step lanes (kernels.lanes) against independent references.

* the series that replace libm in the lane loops, against 40-digit mpmath;
* the lane normal generator against the scalar generator, variate for variate (with and
  without the compiler's multiply-add contraction);
* the whole lane navigation against the scalar reference ``ins.navigate``
  (libm instead of series, one draw at a time): equal to rounding;
* a draw's result does not depend on its lane, its tile or its companions.
"""
import mpmath
import numba
import numpy as np
import pytest

from crmsim import earth, imu, platform, run, trajectory
from crmsim.errors import ConfigError
from crmsim.kernels import ins as kins
from crmsim.kernels import lanes, rotation
from crmsim.kernels.rng import STATE_WORDS, fill_normals

mpmath.mp.dps = 40


@numba.njit
def _series(t2s, r2s, xs):
    out = np.empty((t2s.shape[0], 5))
    for i in range(t2s.shape[0]):
        a, b = lanes.rodrigues_ab(t2s[i])
        out[i, 0] = a
        out[i, 1] = b
        out[i, 2] = lanes.atan_over_x(r2s[i])
        c, s = rotation.rot_series(np.cos(0.7), np.sin(0.7), xs[i])
        out[i, 3] = c
        out[i, 4] = s
    return out


def test_series_are_exact_to_rounding_in_their_ranges():
    t = np.concatenate([np.geomspace(1e-9, 1.0, 300), [1.0]])
    t2 = t * t
    r2 = np.linspace(0.0, lanes.SMALL_ERROR_MAX, t.size) * 0.999
    x = np.linspace(-0.05, 0.05, t.size)
    got = _series(t2, r2, x)
    worst = np.zeros(5)
    for i in range(t.size):
        tm = mpmath.sqrt(mpmath.mpf(t2[i]))
        rm = mpmath.sqrt(mpmath.mpf(r2[i]))
        ref = [mpmath.sin(tm) / tm, (1 - mpmath.cos(tm)) / tm ** 2,
               mpmath.atan(rm) / rm if r2[i] > 0 else mpmath.mpf(1),
               mpmath.cos(mpmath.mpf(0.7) + mpmath.mpf(x[i])), mpmath.sin(mpmath.mpf(0.7) + mpmath.mpf(x[i]))]
        for q in range(5):
            worst[q] = max(worst[q], abs(float((mpmath.mpf(got[i, q]) - ref[q]) / ref[q])))
    # a few units in the last place (2.2e-16): truncation is below rounding everywhere in range
    assert worst[:3].max() < 1e-15, worst
    # rot_series starts from the double sin/cos(0.7) (each within half an ulp)
    assert worst[3:].max() < 1e-15, worst


def _lane_stream_impl(states, n_blocks):
    """Six normals per block per lane through lanes.lane_normals6; states: (LANES, STATE_WORDS) uint64."""
    L = lanes.LANES
    W = np.zeros(lanes.NW * L)
    U = W.view(np.uint64)
    F = np.empty(6 * L, np.float32)
    for j in range(L):
        for w in range(STATE_WORDS):
            U[(lanes.R_S + w) * L + j] = states[j, w]
    out = np.empty((L, 6 * n_blocks))
    for b in range(n_blocks):
        lanes.lane_normals6(U, F, lanes.R_Z)
        for j in range(L):
            for m in range(6):
                out[j, 6 * b + m] = W[(lanes.R_Z + m) * L + j]
    return out


# as navigate_tile compiles it (multiply-adds may fuse) and without that flag
_lane_stream = numba.njit(_lane_stream_impl)
_lane_stream_contract = numba.njit(fastmath={"contract"})(_lane_stream_impl)


def test_lane_normals_are_the_scalar_generators_variates():
    states = np.stack([imu.noise_seed(5, d) for d in range(lanes.LANES)])
    n_blocks = 20000
    got = _lane_stream(states.copy(), n_blocks)
    got_c = _lane_stream_contract(states.copy(), n_blocks)
    for j in range(lanes.LANES):
        ref = np.empty(6 * n_blocks)
        fill_normals(states[j].copy(), ref, ref.size)
        np.testing.assert_array_equal(got[j], ref)
        np.testing.assert_array_equal(got_c[j], ref)
    # the comparison covered the whole range: both tails beyond 4 sigma
    assert (got > 4.0).sum() >= 2 and (got < -4.0).sum() >= 2


def _setting(traj, scheme, duration, rate=1000.0):
    return run.build_truth(trajectory.load_trajectory(traj), scheme, rate, duration, "full")


def _scalar_reference(truth, draw, bound=run.DEFAULT_DIVERGENCE_M, ts_every=0):
    stats = np.zeros((kins.NQ, 3))
    n_rows = truth.n // (2 * max(ts_every, 1)) + 3
    ts_t = np.zeros(n_rows)
    ts_e = np.zeros((n_rows, kins.NQ))
    status, t_stop, n_ts = kins.navigate(
        truth.dth, truth.dv, truth.att, truth.vel, truth.pos, truth.enc, truth.enc, truth.h,
        earth.model_flag(truth.earth),
        draw.gyro_sensor_matrix(), draw.gyro_bias, draw.accel_sensor_matrix(), draw.accel_bias, run.error_params(draw, truth.h),
        draw.noise_seed.copy(), run.encoder_model(truth.scheme), run.encoder_seed(draw), float(bound),
        run.error_every(truth.rate_hz, run.DEFAULT_ERROR_RATE_HZ), ts_every, ts_t, ts_e, stats)
    return stats, status, t_stop, ts_t[:n_ts], ts_e[:n_ts]


#: rounding floor per quantity: attitude (rad), velocity (m/s), position (m).  The errors are
#: differences of navigated and true states, so their rounding is that of the states: a position
#: error is a difference of latitudes and longitudes whose last place is ~3e-9 m on the ground.
_ATOL = np.array([1e-12] * 6 + [1e-9] * 4 + [1e-6] * 5)


def _assert_close(lane_stats, ref_stats):
    """Equal to rounding: within 1e-9 of the quantity's largest magnitude over the draws, or its floor."""
    scale = np.maximum(np.abs(ref_stats).max(axis=(0, 2)), 1e-300)[None, :, None]
    excess = np.abs(lane_stats - ref_stats) - np.maximum(1e-9 * scale, _ATOL[None, :, None])
    assert excess.max() <= 0, (excess.max(), np.unravel_index(excess.argmax(), excess.shape))


GM_SPEC = imu.parse_imu_spec({
    "distribution": "normal",
    "gyro": {"bias_dph": [24, 24, 24], "scale_factor_ppm": [50, 50, 50], "installation_arcmin": [5, 5, 5],
             "arw_dpsh": 0.28, "bias_instability_dph": 10, "bias_corr_time_s": 100},
    "accel": {"bias_mg": [2, 2, 2], "vrw_ug_rthz": 50, "bias_instability_ug": 300, "bias_corr_time_s": 50}})


@pytest.mark.parametrize("case", ["ballistic_crm", "yaw_gm_encoders_odd"])
def test_lanes_equal_the_scalar_reference_to_rounding(case):
    if case == "ballistic_crm":
        truth = _setting("ballistic", platform.make_scheme("crm", 60.0, omega_r2_dps=120.0), 12.0)
        spec = imu.resolve_model({"spec": "paper_table1", "distribution": "normal"})
    else:
        sch = platform.make_scheme("crm", 90.0, k=3, encoder={"A": {"bits": 14, "noise_arcsec": 20},
                                                              "B": {"bits": 16}})
        truth = _setting("yaw_manoeuvre", sch, 8.0015)       # 8001 samples: a trailing one-sample update
        spec = GM_SPEC
        assert truth.n % 2 == 1
    draws = [imu.draw_imu(spec, 3, d) for d in range(lanes.LANES + 3)]   # one full tile and a padded one
    ts_mask = np.zeros(len(draws), bool)
    ts_mask[[1, lanes.LANES + 1]] = True
    got = run.navigate_draws(truth, draws, ts_mask=ts_mask, timeseries_rate_hz=10.0)
    ts_every = int(round(truth.rate_hz / 2 / 10.0))
    refs = [_scalar_reference(truth, d, ts_every=ts_every if ts_mask[i] else 0) for i, d in enumerate(draws)]
    _assert_close(got.stats, np.stack([r[0] for r in refs]))
    assert (got.status == kins.STATUS_OK).all() and all(r[1] == kins.STATUS_OK for r in refs)
    for i in np.flatnonzero(ts_mask):
        slot = got.ts_slot[i]
        n = got.n_ts[i]
        np.testing.assert_array_equal(got.ts_t[slot, :n], refs[i][3])
        scale = np.abs(refs[i][4]).max(axis=0)
        assert (np.abs(got.ts_e[slot, :n] - refs[i][4]) <= np.maximum(1e-9 * scale, _ATOL)).all()


def test_a_draws_result_does_not_depend_on_lane_tile_or_companions():
    truth = _setting("stationary", platform.make_scheme("crm", 60.0, k=2), 6.0)
    spec = imu.resolve_model({"spec": "paper_table1", "distribution": "normal"})
    draws = [imu.draw_imu(spec, 9, d) for d in range(2 * lanes.LANES + 5)]
    full = run.navigate_draws(truth, draws)
    order = np.random.default_rng(0).permutation(len(draws))[:7]
    part = run.navigate_draws(truth, [draws[i] for i in order])
    np.testing.assert_array_equal(part.stats, full.stats[order])
    single = run.navigate_draw(truth, draws[order[3]])
    np.testing.assert_array_equal(single.stats_si, full.stats[order[3]])


def test_diverging_lanes_stop_and_freeze_as_in_the_scalar_reference():
    truth = _setting("stationary", platform.make_scheme("srm", 60.0), 20.0)
    spec = imu.resolve_model({"spec": "paper_table1", "distribution": "normal"})
    draws = [imu.draw_imu(spec, 4, d) for d in range(lanes.LANES)]
    free = run.navigate_draws(truth, draws)
    # a bound between the draws' peak position errors: some lanes stop, the others go on
    peaks = np.abs(free.stats[:, kins.Q_P3, kins.S_MAXABS])
    bound = float(np.median(peaks))
    got = run.navigate_draws(truth, draws, divergence_bound_m=bound)
    diverged = got.status == kins.STATUS_DIVERGED
    assert 0 < diverged.sum() < len(draws)
    for i, d in enumerate(draws):
        stats, status, t_stop, _, _ = _scalar_reference(truth, d, bound=bound)
        assert got.status[i] == status and got.t_stop[i] == t_stop
        _assert_close(got.stats[i:i + 1], stats[None])
    assert (got.t_stop[diverged] < truth.duration).all()
    assert (np.abs(got.stats[diverged, kins.Q_P3, kins.S_FINAL]) > bound).all()


def test_too_large_a_rotation_per_update_names_the_rate():
    truth = _setting("stationary", platform.make_scheme("crm", 60.0, k=2), 0.1)
    run.check_update_angle(truth)
    truth.dth = truth.dth * 2000.0
    with pytest.raises(ConfigError, match="rate_hz"):
        run.navigate_draws(truth, [imu.draw_imu(imu.IDEAL, 0, 0)])
