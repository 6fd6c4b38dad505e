"""crmsim.candidates: the candidate set of a design within the motor limits, and the design study it becomes."""
import math

import numpy as np
import pytest

from crmsim import candidates, config, units
from crmsim.errors import ConfigError
from crmsim.platform import make_scheme


def _cfg(**design):
    block = {"imu": "paper_table1", "trajectories": ["stationary"], "duration_s": {"stationary": 30.0},
             "max_rate_dps": 120, "max_accel_dps2": 400, **design}
    return config.validate_config({"rate_hz": 200, "design": block})


def test_every_candidate_within_the_motor_limits():
    cfg = _cfg(max_rate_dps=90, max_accel_dps2=300, dwell=[1, 3])
    table = candidates.candidate_table(candidates.design_spec(cfg))
    assert (table.omega_r1_dps.abs() <= 90).all() and (table.omega_r2_dps.abs() <= 90).all()
    kinds = set(table.scheme)
    assert {"sins", "srm", "crm", "crm_reversing", "srm_reversing"} <= kinds
    assert (table.K < 0).any() and ((table.K % 1) != 0).any()          # negative and fractional K
    # the schemes the study runs ramp within the motor's acceleration: check the angle programs themselves
    for entry in cfg["studies"]["design"]["schemes"]:
        if entry["scheme"] == "sins":
            continue
        w1, w2 = entry.get("pairs_dps", [[entry.get("omega_r1_dps", [0])[0], 0.0]])[0]
        sch = make_scheme(entry["scheme"], w1, omega_r2_dps=w2 if entry["scheme"].startswith("crm") else None,
                          reverse_every=entry.get("reverse_every", 0), accel_dps2=entry.get("accel_dps2", 0.0))
        prog_a, prog_b, _ = sch.programs(30.0)
        for t0, th0, w0, acc in (prog_a, prog_b):
            assert np.all(np.abs(w0) <= units.dps(90) * (1 + 1e-12))
            assert np.all(np.abs(acc) <= units.dps2(300) * (1 + 1e-12))
        if entry.get("reverse_every"):                 # it does ramp: the faster platform at the limit
            fastest = max(np.abs(prog_a[3]).max(), np.abs(prog_b[3]).max())
            assert np.isclose(fastest, units.dps2(300))


def test_infeasible_and_resonant_candidates_listed_with_a_reason_and_not_run():
    cfg = _cfg(rates_dps=[30, 60], k=["1", "-1", "1/2", "2", "3"], dwell=[])
    table = candidates.candidate_table(candidates.design_spec(cfg)).set_index("candidate")
    assert table.loc["CRM 30/30", "status"] == "infeasible" and "gyro_bias" in table.loc["CRM 30/30", "reason"]
    assert table.loc["CRM 60/-60", "status"] == "infeasible"
    # paper_table1 has gyro scale factors: K = 1/2 leaves the cross term unmodulated
    assert table.loc["CRM 60/30", "status"] == "resonant"
    assert "gyro_scale_factor_east" in table.loc["CRM 60/30", "reason"]
    run = {candidates.label("crm", *e["pairs_dps"][0]) for e in cfg["studies"]["design"]["schemes"]
           if e["scheme"] == "crm"}
    assert not run & set(table.index[table.status.isin(["infeasible", "resonant"])])


def test_resonance_matters_only_for_errors_the_imu_has(tmp_path):
    spec = tmp_path / "bias.yaml"
    spec.write_text("name: b\ngyro: {bias_dph: [10, 10, 10]}\naccel: {bias_mg: [1, 1, 1]}\n")
    cfg = _cfg(imu=str(spec), rates_dps=[60], k=["1/2"], dwell=[])
    table = candidates.candidate_table(candidates.design_spec(cfg)).set_index("candidate")
    assert table.loc["CRM 60/30", "status"] in ("simulate", "screened")


def test_reversal_whose_ramp_outlasts_the_dwell_is_infeasible():
    # 120 deg/s at K = 1/3 ... K = 3: period 2 pi q / w1; a slow motor needs 2 w / a per reversal
    cfg = _cfg(rates_dps=[40], k=["3"], dwell=[1], max_accel_dps2=10, duration_s={"stationary": 600})
    table = candidates.candidate_table(candidates.design_spec(cfg)).set_index("candidate")
    rev = table.loc["CRM 40/120 rev/1T"]
    assert rev.status == "infeasible" and "ramp" in rev.reason          # 24 s ramp, 9 s dwell
    cfg = _cfg(rates_dps=[40], k=["3"], dwell=[1], max_accel_dps2=1000, duration_s={"stationary": 5})
    table = candidates.candidate_table(candidates.design_spec(cfg)).set_index("candidate")
    assert "no reversal within the flight" in table.loc["CRM 40/120 rev/1T", "reason"]


def test_theory_screen_keeps_the_best_predicted():
    cfg = _cfg(theory_keep=1.5, max_candidates=5, dwell=[])
    table = candidates.candidate_table(candidates.design_spec(cfg))
    sim = table[table.status == "simulate"]
    assert len(sim) == 5
    rest = table[table.status == "screened"]
    assert sim.theory_m.max() <= rest.theory_m.min()
    assert (sim.theory_m <= 1.5 * sim.theory_m.min()).all()


def test_candidate_labels_of_plan_rows_match_the_table():
    from crmsim import pipeline

    cfg = _cfg(rates_dps=[60], k=["2", "-3"], dwell=[2], max_accel_dps2=5000)
    plan = pipeline.study_plan(cfg, "design")
    labels = set(candidates.candidate_labels(plan))
    table = candidates.candidate_table(candidates.design_spec(cfg))
    assert labels == set(table.candidate[table.status == "simulate"])


@pytest.mark.parametrize("design, field", [
    ({"max_rate_dps": 1}, "design.max_rate_dps"),
    ({"measure": "speed"}, "design.measure"),
    ({"budget_runs": -5}, "design.budget_runs"),
    ({"budget_runs": 10}, "design.budget_runs"),         # below the first round
    ({"rates_dps": [500]}, "design.rates_dps"),
    ({"k": ["0"]}, "design.k[0]"),
    ({"objective": "median"}, "design.objective"),
])
def test_bad_design_blocks_name_the_field(design, field):
    with pytest.raises(ConfigError) as exc:
        _cfg(**design)
    assert exc.value.field == field
    assert "\n" not in str(exc.value)


def test_the_design_study_is_a_sequential_study_of_the_candidates():
    cfg = _cfg(dwell=[], block=20, max_draws=100, growth=1.5)
    st = cfg["studies"]["design"]
    assert st["sequential"]["block"] == 20 and st["draws"] == 100
    assert st["imu_models"] == [candidates.DESIGN_MODEL]
    assert cfg["imu_models"][candidates.DESIGN_MODEL] == {"spec": "paper_table1", "distribution": "normal"}
    assert math.isclose(st["design"]["delta"], 0.5)
