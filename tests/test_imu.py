import numpy as np
import pytest

from crmsim import imu, units
from crmsim.errors import ConfigError


def test_paper_table1_units():
    s = imu.load_imu_spec("paper_table1")
    np.testing.assert_allclose(s.gyro.bias, units.dph(24.0))
    assert s.gyro.bias[0] == pytest.approx(24 * np.pi / 180 / 3600)
    np.testing.assert_allclose(s.accel.bias, 2e-3 * 9.80665)
    np.testing.assert_allclose(s.gyro.scale_factor, 50e-6)
    np.testing.assert_allclose(s.gyro.installation, 5 * np.pi / 180 / 60)
    assert s.gyro.white == pytest.approx(0.28 * np.pi / 180 / 60)
    assert s.accel.white == pytest.approx(50e-6 * 9.80665)


def test_skew_installation_is_paper_eq16():
    N = imu.skew_installation([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(N, [[0, 3, -2], [-3, 0, 1], [2, -1, 0]])
    # N = -[G x]
    G = np.array([1.0, 2.0, 3.0])
    v = np.array([0.3, -0.7, 1.1])
    np.testing.assert_allclose(N @ v, -np.cross(G, v))


def test_sensor_matrix_reads_as_the_error_model_and_stacks_to_the_bit():
    """M = I + diag(scale factor) + N: a reading of a known rate is (1 + s_i) w_i + sum_j N_ij w_j; the
    stacked form (a study's every draw of a setting at once) equals each draw's own matrix exactly."""
    spec = imu.resolve_model({"spec": "paper_table1", "distribution": "normal"})
    draws = [imu.draw_imu(spec, 3, d) for d in range(50)]
    w = np.array([0.2, -1.3, 0.7])
    d = draws[0]
    s, N = d.gyro_scale_factor, d.gyro_misalignment
    expected = np.array([(1.0 + s[i]) * w[i] + sum(N[i, j] * w[j] for j in range(3)) for i in range(3)])
    np.testing.assert_allclose(d.gyro_sensor_matrix() @ w, expected, rtol=0, atol=1e-15)
    assert np.all(s != 0.0) and np.all(N[~np.eye(3, dtype=bool)] != 0.0)    # both parts drawn, so both read
    stacked = imu.sensor_matrix(np.stack([d.accel_scale_factor for d in draws]),
                                np.stack([d.accel_misalignment for d in draws]))
    assert stacked.shape == (50, 3, 3)
    for k, d in enumerate(draws):
        assert stacked[k].tobytes() == d.accel_sensor_matrix().tobytes()

def test_fixed_draws_use_the_values_and_normal_draws_scatter():
    fixed = imu.load_imu_spec("paper_table1")
    d = imu.draw_imu(fixed, 0, 9)
    np.testing.assert_allclose(d.gyro_bias, fixed.gyro.bias)
    normal = imu.parse_imu_spec({"distribution": "normal", "gyro": {"bias_dph": [24, 24, 24]}})
    b = np.array([imu.draw_imu(normal, 0, i).gyro_bias for i in range(4000)])
    assert b.std() == pytest.approx(units.dph(24), rel=0.05)
    assert abs(b.mean()) < 4 * units.dph(24) / np.sqrt(b.size)


def test_draw_constants_do_not_depend_on_other_terms():
    a = imu.parse_imu_spec({"distribution": "normal", "gyro": {"bias_dph": [24] * 3}})
    b = imu.parse_imu_spec({"distribution": "normal", "gyro": {"bias_dph": [24] * 3, "scale_factor_ppm": [50] * 3}})
    np.testing.assert_array_equal(imu.draw_imu(a, 5, 1).gyro_bias, imu.draw_imu(b, 5, 1).gyro_bias)


@pytest.mark.parametrize("raw,field", [
    ({"gyro": {"bias_dps": [1, 1, 1]}}, "gyro.bias_dps"),
    ({"gyro": {"bias_dph": [1, 1]}}, "gyro.bias_dph"),
    ({"gyro": {"bias_dph": 1e9}}, "gyro.bias_dph[0]"),
    ({"accel": {"vrw_ug_rthz": -1}}, "accel.vrw_ug_rthz"),
    ({"distribution": "uniform"}, "imu.distribution"),
    ({"gyros": {}}, "imu.gyros"),
])
def test_bad_imu_fields_are_named(raw, field):
    with pytest.raises(ConfigError) as ei:
        imu.parse_imu_spec(raw)
    assert ei.value.field == field


def test_only_keeps_terms():
    s = imu.load_imu_spec("paper_table1").only("bias")
    assert not np.any(s.gyro.scale_factor) and not np.any(s.gyro.installation) and s.gyro.white == 0
    assert np.all(s.gyro.bias > 0)


def test_result_columns_carry_their_si_units():
    """ImuDraw.columns() names its SI values by crmsim.imu.COLUMN_UNITS, which the runs schema reads too."""
    from crmsim import results

    d = imu.draw_imu(imu.resolve_model({"spec": "paper_table1", "distribution": "normal"}), 4, 2)
    cols = d.columns()
    assert list(cols) == imu.IMU_COLUMNS + imu.NOISE_COLUMNS == results.IMU_COLUMNS + results.NOISE_COLUMNS
    assert set(cols) <= set(results.RUNS_SCHEMA.names) and not set(imu.UNITLESS_COLUMNS) & set(results.RUNS_SCHEMA.names)
    units_ = {"radps", "mps2", "ratio", "rad", "radrts", "mpsrts"}
    assert all(c.rsplit("_", 1)[1] in units_ for c in cols)
    assert cols["gyro_bias_y_radps"] == d.gyro_bias[1] and cols["accel_bias_z_mps2"] == d.accel_bias[2]
    assert cols["gyro_sf_x_ratio"] == d.gyro_scale_factor[0] and cols["accel_sf_y_ratio"] == d.accel_scale_factor[1]
    assert cols["gyro_mis_xy_rad"] == d.gyro_misalignment[0, 1] and cols["accel_mis_zx_rad"] == d.accel_misalignment[2, 0]
    assert (cols["gyro_arw_radrts"], cols["accel_vrw_mpsrts"]) == (d.gyro_white, d.accel_white)
    assert (cols["gyro_bi_sigma_radps"], cols["accel_bi_sigma_mps2"]) == (d.gyro_bias_instability,
                                                                          d.accel_bias_instability)
    assert len(imu.UNITLESS_COLUMNS) == len(cols) and imu.UNITLESS_COLUMNS["gyro_mis_yz"] == "gyro_mis_yz_rad"
    assert imu.UNITLESS_COLUMNS["accel_vrw"] == "accel_vrw_mpsrts"
