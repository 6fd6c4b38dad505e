"""Rotation schemes beyond constant rates: reversal, ramps, motor and encoder imperfections."""
import math

import numpy as np
import pytest

from crmsim import imu, platform, run, trajectory, units
from crmsim.errors import ConfigError

W1 = units.dps(60.0)


def _max_att_pos(res):
    s = res.stats
    att = max(abs(s[f"{q}_maxabs_rad"]) for q in ("phiE", "phiN", "phiU"))
    eul = max(abs(s[f"{q}_maxabs_deg"]) for q in ("pitch", "roll", "yaw")) * units.DEG
    return max(att, eul), abs(s["p3_maxabs_m"])


def test_programs_are_continuous_and_follow_the_schedule():
    sch = platform.make_scheme("crm_reversing", 60, k=2, reverse_every=1, accel_dps2=600)
    (ta, tha, wa, aa), (tb, thb, wb, ab), sw = sch.programs(30.0)
    T = 6.0                                       # modulation period of 60/120 deg/s
    ramp = 2 * 120 / 600                          # B (120 -> -120 deg/s) sets the ramp: 0.4 s at 600 deg/s^2
    assert ta[1] == pytest.approx(T) and ta[2] == pytest.approx(T + ramp) and ta[3] == pytest.approx(2 * T + ramp)
    np.testing.assert_allclose(wa[[0, 2, 4]], [W1, -W1, W1])
    np.testing.assert_allclose(wb[[0, 2]], [2 * W1, -2 * W1])
    # angles continuous at every switch; rates continuous through ramps
    for t0, th0, w0, acc in ((ta, tha, wa, aa), (tb, thb, wb, ab)):
        tau = np.diff(t0)
        np.testing.assert_allclose(th0[:-1] + w0[:-1] * tau + 0.5 * acc[:-1] * tau**2, th0[1:], atol=1e-12)
        np.testing.assert_allclose(w0[:-1] + acc[:-1] * tau, w0[1:], atol=1e-12)
    assert np.all((sw > 0) & (sw < 30))


def test_reversal_removes_the_scale_factor_roll_drift():
    """docs/corrections.md §8: continuous CRM drifts about the roll axis at w1 (dSy + dSz)/2 for any K;
    reversing both platforms every period cancels it (it is odd in w1)."""
    spec = imu.parse_imu_spec({"gyro": {"scale_factor_ppm": [50, 50, 50]}})
    st = trajectory.load_trajectory("stationary")
    cont = run.simulate(st, platform.make_scheme("crm", 60, k=2), imu=spec, duration=60.0, earth_model="simplified")
    drift = W1 * (50e-6 + 50e-6) / 2 * 60.0
    assert abs(cont.stats["roll_final_deg"] * units.DEG) == pytest.approx(drift, rel=0.02)
    rate = W1 * (50e-6 + 50e-6) / 2
    dwell = 6.0                                   # one modulation period of 60/120 deg/s
    for accel, duration in ((0.0, 60.0), (0.0, 120.0), (600.0, 60.0)):
        rev = run.simulate(st, platform.make_scheme("crm_reversing", 60, k=2, reverse_every=1, accel_dps2=accel),
                           imu=spec, duration=duration, earth_model="simplified")
        roll_max = abs(rev.stats["roll_maxabs_deg"] * units.DEG)
        # a saw-tooth: grows for one dwell, returns in the next; bounded whatever the duration
        assert roll_max <= 1.02 * rate * dwell, (accel, roll_max, rate * dwell)
        assert roll_max < 0.11 * drift * duration / 60.0
    # after an even number of dwells (ideal steps) the drift has cancelled
    rev = run.simulate(st, platform.make_scheme("crm_reversing", 60, k=2, reverse_every=1), imu=spec, duration=60.0,
                       earth_model="simplified")
    assert abs(rev.stats["roll_final_deg"] * units.DEG) < 0.05 * rate * dwell


@pytest.mark.parametrize("name,bound_pos", [("stationary", 1e-3), ("accel_decel", 1e-2), ("ballistic", 1e-2)])
def test_ideal_imu_round_trip_with_ramps_and_motor_ripple(name, bound_pos):
    sch = platform.make_scheme("crm_reversing", 60, k=3, reverse_every=1, accel_dps2=300,
                               motor={"A": {"rate_offset_dps": 0.3, "ripple_dps": 0.5, "ripple_hz": 7.0},
                                      "B": {"ripple_dps": 0.2, "ripple_hz": 3.0, "ripple_phase_deg": 40}})
    res = run.simulate(trajectory.load_trajectory(name), sch, duration=60.0 if name == "stationary" else None)
    att, pos = _max_att_pos(res)
    assert pos < bound_pos and att < (1e-7 if name == "stationary" else 1e-6), (att, pos)


def test_custom_program_round_trip():
    sch = platform.make_scheme("custom", custom=[{"duration_s": 4, "rate_a_dps": 60, "rate_b_dps": 120},
                                                 {"duration_s": 3, "rate_a_dps": -45, "rate_b_dps": 180},
                                                 {"duration_s": 2, "rate_a_dps": 0, "rate_b_dps": -90}],
                               accel_dps2=900)
    res = run.simulate(trajectory.load_trajectory("accel_decel"), sch, duration=40.0)
    att, pos = _max_att_pos(res)
    assert pos < 1e-2 and att < 1e-6


@pytest.mark.parametrize("bits", [8, 12])
def test_encoder_quantisation_bounds_the_roll_error(bits):
    st = trajectory.load_trajectory("stationary")
    sch = platform.make_scheme("crm", 60, k=2, encoder={"A": {"bits": bits}, "B": {"bits": bits}})
    res = run.simulate(st, sch, duration=12.0)
    q = 2 * math.pi / 2**bits
    err = [abs(res.stats[f"{a}_maxabs_deg"]) * units.DEG for a in ("roll", "pitch", "yaw")]
    # A quantises the roll axis directly; B's error reaches pitch/yaw through the rotation
    assert err[0] <= 1.01 * (q / 2 + q / 2) and err[0] > 0.2 * q / 2
    assert max(err) <= 1.01 * q
    # the navigation itself (in the IMU frame) is untouched by encoders
    assert abs(res.stats["p3_maxabs_m"]) < 1e-3


def test_encoder_noise_has_its_own_stream():
    st = trajectory.load_trajectory("stationary")
    spec = imu.load_imu_spec("paper_table1")
    plain = run.simulate(st, platform.make_scheme("crm", 60, k=2), imu=spec, duration=5.0, draw=2)
    noisy = run.simulate(st, platform.make_scheme("crm", 60, k=2, encoder={"A": {"noise_arcsec": 30}}), imu=spec,
                         duration=5.0, draw=2)
    # position and velocity (IMU-frame navigation) identical; only the projectile attitude (phi, Euler) changes
    for key in ("pE_final_m", "vN_rms_mps", "pU_maxabs_m"):
        assert noisy.stats[key] == plain.stats[key]
    assert noisy.stats["roll_rms_deg"] != plain.stats["roll_rms_deg"]


def test_perfect_encoder_and_motor_equal_the_core_bit_for_bit():
    st = trajectory.load_trajectory("accel_decel")
    spec = imu.load_imu_spec("paper_table1")
    base = run.simulate(st, platform.make_scheme("crm", 60, k=2), imu=spec, duration=10.0, draw=1)
    explicit = run.simulate(st, platform.make_scheme(
        "crm", 60, k=2, motor={"A": {"rate_offset_dps": 0, "ripple_dps": 0}, "B": {}},
        encoder={"A": {"bits": 0, "noise_arcsec": 0}, "B": {"bits": 0}}), imu=spec, duration=10.0, draw=1)
    assert explicit.stats == base.stats


@pytest.mark.parametrize("kwargs,field", [
    (dict(kind="crm_reversing", omega_r1_dps=60, k=2), "reverse_every"),
    (dict(kind="crm_reversing", omega_r1_dps=60, k=2, reverse_every=1, reverse_platforms="C"), "reverse_platforms"),
    (dict(kind="crm", omega_r1_dps=60, k=2, encoder={"A": {"bits": 40}}), "encoder.A.bits"),
    (dict(kind="crm", omega_r1_dps=60, k=2, motor={"A": {"ripple_dps": 1}}), "motor.A.ripple_hz"),
    (dict(kind="custom", custom=[]), "custom"),
    (dict(kind="crm", omega_r1_dps=60, k=2, accel_dps2=-5), "accel_dps2"),
])
def test_bad_scheme_options_are_named(kwargs, field):
    kind = kwargs.pop("kind")
    with pytest.raises(ConfigError) as ei:
        platform.make_scheme(kind, **kwargs)
    assert ei.value.field == field


def test_the_config_schema_lists_the_scheme_kinds_of_the_platform():
    """One home for the scheme kinds (crmsim.platform.SCHEMES): the schema and the CLI agree with it."""
    from crmsim import cli, config, platform

    assert tuple(config.config_schema()["$defs"]["scheme"]["properties"]["scheme"]["enum"]) == platform.SCHEMES
    sub = cli.build_parser()._subparsers._group_actions[0].choices["simulate"]
    scheme = next(a for a in sub._actions if a.dest == "scheme")
    assert list(scheme.choices) == [k for k in platform.SCHEMES if k != "custom"]   # custom: configs only
